//! End-to-end: operating points, linear models, modes and frequency responses of model files
//! (`hydrobond::analysis`), checked against hand solutions and closed forms.

use hydrobond::analysis::{Analysis, AnalysisConfig, AnalysisError, LinearModel, log_frequencies};
use std::f64::consts::PI;

fn derive(name: &str, text: &str) -> hydrobond::Derived {
    hydrobond::derive_source(name, text).expect("the model derives")
}

fn example(file: &str) -> hydrobond::Derived {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(file);
    hydrobond::derive_file(&path).expect("the example derives")
}

fn analysis(derived: &hydrobond::Derived, config: AnalysisConfig) -> Analysis {
    let config = AnalysisConfig {
        input_dimensions: derived.equations.input_dimensions.clone(),
        ..config
    };
    Analysis::new(&derived.state, &config).expect("the model compiles")
}

fn close(found: f64, expected: f64, rtol: f64) -> bool {
    (found - expected).abs() <= rtol * expected.abs()
}

/// Fig. 5.12d at rest, by hand (as `tests/simulate.rs`): `A·Pa = Kf·v` and `Qs = A·v` with
/// `Qs = K·Xv·√(SP − Pa)`, so `(A/(K·Xv))²·v² + (Kf/A)·v − SP = 0`.
fn hand_steady_velocity() -> (f64, f64) {
    let (sp, k, xv, a, kf): (f64, f64, f64, f64, f64) = (14e6, 10.5e-6, 2e-3, 1.14e-3, 1570.0);
    let qa = (a / (k * xv)).powi(2);
    let qb = kf / a;
    let v = (-qb + (qb * qb + 4.0 * qa * sp).sqrt()) / (2.0 * qa);
    (v, kf * v / a)
}

#[test]
fn valve_cylinder_steady_velocity_is_the_hand_solution() {
    let derived = example("valve_cylinder_load.hbm");
    let analysis = analysis(&derived, AnalysisConfig::default());
    // The default time is the ramp's last corner, 60 ms: the spool is fully open, 2 mm.
    assert!(close(analysis.time(), 0.060, 1e-12), "{}", analysis.time());
    let point = analysis.steady().expect("a steady state");
    let (v, pa) = hand_steady_velocity();
    assert!(close(point.value("Xv").unwrap(), 2e-3, 1e-12));
    assert!(close(point.value("Xm_dot").unwrap(), v, 1e-9), "{point:?}");
    assert!(close(point.value("Pa").unwrap(), pa, 1e-9), "{point:?}");
    for r in &point.residuals {
        assert!(r.value.abs() < 1e-6, "{r:?}");
    }
    let units: Vec<(&str, &str)> = (point.states.iter())
        .map(|q| (q.name.as_str(), q.unit.as_str()))
        .collect();
    assert_eq!(units, [("Xm_dot", "m·s^-1"), ("Pa", "Pa")]);
    // Every power variable is there with its unit: the flow through the valve is A·v.
    let qs = point.variables.iter().find(|v| v.name == "Qs").unwrap();
    assert!(close(qs.value, 1.14e-3 * v, 1e-9));
    assert_eq!(qs.unit, "m^3·s^-1");
    // Held inputs replace the function of time: half the opening, a slower piston.
    let mut config = AnalysisConfig::default();
    config.inputs.insert("Xv".into(), 1e-3);
    let half = self::analysis(&derived, config).steady().unwrap();
    assert!(half.value("Xm_dot").unwrap() < 0.6 * v);
}

/// A symmetric double-acting cylinder with blocked ports: two chambers of V/2 each, a piston
/// of area A and a load of mass M. Each chamber is a spring of stiffness `βA²/(V/2)`, so the
/// hydraulic natural frequency is `ωh = √(4βA²/(V·M))`; the sum of the chamber pressures is
/// free (no leakage), a zero eigenvalue.
const SYMMETRIC: &str = "
title symmetric cylinder, blocked ports
param B  = 1380 MPa
param V  = 5e-4 m^3
param A  = 1.14e-3 m^2
param M  = 141 kg
param Ch = V/(2*B)
C  Ca   C = Ch
C  Cb   C = Ch
TF TFa  modulus = A
TF TFb  modulus = 1/A
I  Im   I = M
bond 0:J0a -> Ca [b0: Pa / Qca]
bond J0a -> TFa [b1: Pa / Qa] -> 1:J1 [b2: Fa / v] -> Im [b3: Fm / v]
bond J1 -> TFb [b4: Fb / v] -> 0:J0b [b5: Pb / Qb] -> Cb [b6: Pb / Qcb]
init Pa = 5 MPa
init Pb = 5 MPa
";

#[test]
fn hydraulic_natural_frequency_of_a_symmetric_cylinder() {
    let derived = derive("symmetric.hbm", SYMMETRIC);
    let config = AnalysisConfig {
        at_time: Some(0.0),
        ..AnalysisConfig::default()
    };
    let analysis = analysis(&derived, config);
    let point = analysis.simulate_to().unwrap();
    let linear = analysis.linearize(&point, &[], &[]).unwrap();
    let modes = linear.modes().unwrap();
    let (beta, v, a, m): (f64, f64, f64, f64) = (1380e6, 5e-4, 1.14e-3, 141.0);
    let omega_h = (4.0 * beta * a * a / (v * m)).sqrt();
    let oscillating: Vec<_> = modes.modes.iter().filter(|m| m.imag > 0.0).collect();
    assert_eq!(oscillating.len(), 1, "{modes}");
    let mode = oscillating[0];
    let wn = mode.natural_frequency.unwrap();
    assert!(close(wn, omega_h, 1e-9), "ωn = {wn}, by hand {omega_h}");
    assert!(close(
        mode.natural_frequency_hz.unwrap(),
        omega_h / (2.0 * PI),
        1e-9
    ));
    assert!(mode.damping_ratio.unwrap().abs() < 1e-9);
    // The velocity takes half of the mode, the two pressures a quarter each.
    let share = |name: &str| {
        mode.participation
            .iter()
            .find(|(n, _)| n == name)
            .unwrap()
            .1
    };
    assert!(close(share("v"), 0.5, 1e-6) && close(share("Pa"), 0.25, 1e-6));
    // The free mean pressure: a zero eigenvalue, so no steady state is unique.
    let err = analysis.steady().unwrap_err();
    match &err {
        AnalysisError::SingularJacobian { states, .. } => assert_eq!(states, "Pa, Pb"),
        other => panic!("{other}"),
    }
}

#[test]
fn valve_cylinder_hydraulic_mode_is_the_one_chamber_estimate() {
    // One chamber of volume V0 against the load: stiffness βA²/V0, so ωh = √(βA²/(V0·M)) (the
    // 4βA²/(V·M) form with V = 4·V0 by symmetry), raised a little by the valve's
    // flow–pressure coefficient Kc and the friction: ωn² = ωh²·(1 + Kc·Kf/A²).
    let derived = example("valve_cylinder_load.hbm");
    let analysis = analysis(&derived, AnalysisConfig::default());
    let point = analysis.steady().unwrap();
    let linear = analysis
        .linearize(&point, &["Xv".into()], &["Xm_dot".into(), "Pa".into()])
        .unwrap();
    let (beta, v0, a, m, kf): (f64, f64, f64, f64, f64) = (1380e6, 2.5e-4, 1.14e-3, 141.0, 1570.0);
    let omega_h = (beta * a * a / (v0 * m)).sqrt();
    let (_, pa) = hand_steady_velocity();
    let kc = 10.5e-6 * 2e-3 / (2.0 * (14e6 - pa).sqrt());
    let omega_n = omega_h * (1.0 + kc * kf / (a * a)).sqrt();
    let modes = linear.modes().unwrap();
    let mode = modes
        .modes
        .iter()
        .find(|m| m.imag > 0.0)
        .expect("an oscillating mode");
    let wn = mode.natural_frequency.unwrap();
    assert!(close(wn, omega_n, 1e-9), "ωn = {wn}, by hand {omega_n}");
    assert!(
        close(wn, omega_h, 0.01),
        "within 1 % of the estimate without Kc"
    );
    // B = ∂f/∂Xv by hand: only the chamber sees the spool, K·√(SP − Pa)/Ca.
    let ca = v0 / beta;
    assert_eq!(linear.b.rows, ["dXm_dot/dt", "dPa/dt"]);
    assert!(close(
        linear.b.values[1][0],
        10.5e-6 * (14e6 - pa).sqrt() / ca,
        1e-9
    ));
    assert_eq!(linear.b.values[0][0], 0.0);
    // dPa/dt per Xm_dot: Pa/(m·s^-1)/s.
    assert_eq!(linear.a.units[1][0], "kg·m^-2·s^-2");
    assert_eq!(linear.b.row_units, ["m·s^-1/s", "Pa/s"]);
    assert_eq!(linear.c.rows, ["Xm_dot", "Pa"]);
}

/// m·ẍ + c·ẋ + k·x = F: the force source, the mass, a damper and the spring on one
/// 1-junction.
const MASS_SPRING_DAMPER: &str = "
title mass-spring-damper
param m = 2 kg
param c = 3 N*s/m
param k = 50 N/m
param Cs = 1/k
input F = step(at: 0 s, to: 1 N)
Se SF  effort = F
I  Mm  I = m
R  Dc  Fd = c*v
C  Sk  C = Cs
bond SF -> 1:J [b1: Fin / v] -> Mm [b2: Fm / v]
bond J -> Dc [b3: Fd / v]
bond J -> Sk [b4: Fs / v]
";

/// A series RLC circuit driven by a voltage source; the output is the capacitor voltage.
const RLC: &str = "
title series RLC
param R  = 10 V/A
param L  = 0.05 V*s/A
param Cc = 2e-4 A*s/V
input E = step(at: 0 s, to: 1 V)
Se SE  effort = E
R  Rr  Vr = R*i
I  Ll  I = L
C  Cp  C = Cc
bond SE -> 1:J [b1: Vin / i] -> Ll [b2: VL / i]
bond J -> Rr [b3: Vr / i]
bond J -> Cp [b4: Vc / i]
";

/// A second-order system `a2·s² + a1·s + a0`: its eigenvalues and `G(jω) = num(jω)/den(jω)`.
fn second_order(
    linear: &LinearModel,
    (a2, a1, a0): (f64, f64, f64),
    num: impl Fn(f64) -> (f64, f64),
    input: &str,
    output: &str,
) {
    let modes = linear.modes().expect("the modes");
    assert_eq!(modes.modes.len(), 1, "{modes}");
    let disc = 4.0 * a2 * a0 - a1 * a1;
    assert!(disc > 0.0, "an underdamped case");
    let (re, im) = (-a1 / (2.0 * a2), disc.sqrt() / (2.0 * a2));
    let mode = &modes.modes[0];
    assert!(
        close(mode.real, re, 1e-9) && close(mode.imag, im, 1e-9),
        "{modes}"
    );
    assert!(close(
        mode.natural_frequency.expect("a pair"),
        (a0 / a2).sqrt(),
        1e-9
    ));
    assert!(close(
        mode.damping_ratio.expect("a pair"),
        a1 / (2.0 * (a0 * a2).sqrt()),
        1e-9
    ));
    let frequencies = log_frequencies(0.01, 1000.0, 101).expect("a range");
    let response = linear
        .frequency_response(input, output, &frequencies)
        .expect("a response");
    for p in &response.points {
        let w = 2.0 * PI * p.frequency_hz;
        let (nr, ni) = num(w);
        let (dr, di) = (a0 - a2 * w * w, a1 * w);
        let d2 = dr * dr + di * di;
        let (gr, gi) = ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2);
        let magnitude = gr.hypot(gi);
        assert!(close(p.magnitude, magnitude, 1e-9), "{p:?}");
        assert!(
            (p.magnitude_db - 20.0 * magnitude.log10()).abs() < 1e-9,
            "{p:?}"
        );
        assert!(
            (p.phase_deg - gi.atan2(gr).to_degrees()).abs() < 1e-9,
            "{p:?}"
        );
    }
}

#[test]
fn mass_spring_damper_eigenvalues_and_bode_are_the_closed_forms() {
    let derived = derive("msd.hbm", MASS_SPRING_DAMPER);
    let analysis = analysis(&derived, AnalysisConfig::default());
    let point = analysis.steady().unwrap();
    // At rest under the 1 N step: the spring carries it all.
    assert!(
        close(point.value("Fs").unwrap(), 1.0, 1e-12) && point.value("v").unwrap().abs() < 1e-12
    );
    let linear = analysis
        .linearize(&point, &["F".into()], &["v".into()])
        .unwrap();
    // v/F = s/(m·s² + c·s + k).
    second_order(&linear, (2.0, 3.0, 50.0), |w| (0.0, w), "F", "v");
    assert_eq!(linear.b.units[0][0], "kg^-1", "{:?}", linear.b);
}

#[test]
fn rlc_eigenvalues_and_bode_are_the_closed_forms() {
    let derived = derive("rlc.hbm", RLC);
    let analysis = analysis(&derived, AnalysisConfig::default());
    let point = analysis.steady().unwrap();
    assert!(close(point.value("Vc").unwrap(), 1.0, 1e-12));
    let linear = analysis
        .linearize(&point, &["E".into()], &["Vc".into(), "i".into()])
        .unwrap();
    // Vc/E = 1/(L·C·s² + R·C·s + 1).
    let (r, l, c) = (10.0, 0.05, 2e-4);
    second_order(&linear, (l * c, r * c, 1.0), |_| (1.0, 0.0), "E", "Vc");
    // i/E = C·s/(L·C·s² + R·C·s + 1).
    second_order(&linear, (l * c, r * c, 1.0), |w| (0.0, c * w), "E", "i");
}

#[test]
fn small_signal_sine_matches_the_linear_prediction() {
    let derived = example("valve_cylinder_load.hbm");
    let analysis = analysis(&derived, AnalysisConfig::default());
    let point = analysis.steady().unwrap();
    let linear = analysis
        .linearize(&point, &["Xv".into()], &["Xm_dot".into()])
        .unwrap();
    // Below, near and above the hydraulic mode (about 36 Hz); 0.5 % of the 2 mm opening.
    for f in [5.0, 35.0, 150.0] {
        let check = analysis
            .sine_check(&point, &linear, ("Xv", "Xm_dot"), (f, 1e-5), 2.0)
            .unwrap();
        // The orifice law is curved: a 0.5 % sine leaves distortion of that order.
        assert!(
            close(check.simulated_gain, check.linear_gain, 0.01),
            "{f} Hz: {check:?}"
        );
        assert!(
            (check.simulated_phase_deg - check.linear_phase_deg).abs() < 1.0,
            "{f} Hz: {check:?}"
        );
    }
}

#[test]
fn bad_input_is_a_clear_error() {
    let derived = example("valve_cylinder_load.hbm");
    let analysis = analysis(&derived, AnalysisConfig::default());
    let point = analysis.steady().unwrap();
    let err = analysis.linearize(&point, &["Xw".into()], &[]).unwrap_err();
    assert_eq!(err.to_string(), "no input `Xw`; the inputs are: Xv");
    let err = analysis.linearize(&point, &[], &["Xm".into()]).unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("no output `Xm`; the outputs are: "),
        "{text}"
    );
    assert!(
        text.contains("Xm_dot") && text.contains("Qs") && text.ends_with("Xv"),
        "{text}"
    );
    let err = log_frequencies(1000.0, 0.1, 10).unwrap_err();
    assert_eq!(
        err.to_string(),
        "the frequency range: from 1000 Hz is not below to 0.1 Hz; give --from < --to"
    );
    assert!(log_frequencies(1.0, 1.0, 10).is_err());
    let mut config = AnalysisConfig::default();
    config.inputs.insert("Q".into(), 1.0);
    let err = Analysis::new(&derived.state, &config).unwrap_err();
    assert_eq!(err.to_string(), "no input `Q`; the inputs are: Xv");
}

/// A pump feeding a chamber whose leak saturates below the pump's flow: the pressure rises
/// for ever, so there is no steady state.
const NO_STEADY_STATE: &str = "
title saturating leak
param Q  = 1e-4 m^3/s
param Qm = 5e-5 m^3/s
param P0 = 1 MPa
param Cv = 1e-11 m^3/Pa
Sf PUMP  flow = Q
C  Ch    C = Cv
R  Rl    prefers conductance  Ql = Qm*tanh(P/P0)
bond PUMP -> 0:J0 [b1: P / Qp] -> Ch [b2: P / Qc]
bond J0 -> Rl [b3: P / Ql]
";

#[test]
fn no_steady_state_reports_the_last_residuals() {
    let derived = derive("leak.hbm", NO_STEADY_STATE);
    let analysis = analysis(&derived, AnalysisConfig::default());
    let err = analysis.steady().unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, AnalysisError::NotConverged { .. }), "{text}");
    assert!(
        text.starts_with("no steady state found at t = 0 s after "),
        "{text}"
    );
    // The residual is what the pump puts in beyond the saturated leak: (Q − Qm)/Cv.
    let line = text.lines().find(|l| l.contains("dP/dt = ")).expect(&text);
    let value: f64 = line
        .split("dP/dt = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(close(value, (1e-4 - 5e-5) / 1e-11, 1e-3), "{line}");
    assert!(line.contains("Pa/s"), "{line}");
}
