//! End-to-end: the book's valve–cylinder–load system (Fig. 5.12d) from its model file, with a
//! ramp of spool displacement, simulated through the JIT and checked against hand calculation.

use hydrobond::codegen::Backend;
use hydrobond::{SimulationConfig, simulate};
use std::path::PathBuf;

fn valve_cylinder() -> hydrobond::Derived {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/valve_cylinder_load.hbm");
    hydrobond::derive_file(&path).expect("the example derives")
}

/// The steady state of Fig. 5.12d, by hand: the load is friction only, so at rest
/// `A·Pa = Kf·v` (no net force) and `Qs = A·v` (no net flow into Ca), with
/// `Qs = K·Xv·√(SP − Pa)`. Eliminating Pa: `(A/(K·Xv))²·v² + (Kf/A)·v − SP = 0`.
fn hand_steady_velocity() -> (f64, f64) {
    let (sp, k, xv, a, kf): (f64, f64, f64, f64, f64) = (14e6, 10.5e-6, 2e-3, 1.14e-3, 1570.0);
    let c = k * xv;
    let qa = (a / c).powi(2);
    let qb = kf / a;
    let v = (-qb + (qb * qb + 4.0 * qa * sp).sqrt()) / (2.0 * qa);
    (v, kf * v / a)
}

#[test]
fn piston_velocity_settles_to_the_flow_limited_value() {
    let derived = valve_cylinder();
    let sim = simulate(
        &derived,
        &SimulationConfig {
            t_end: 1.0,
            points: 1001,
            ..SimulationConfig::default()
        },
    )
    .expect("simulates");
    let v = sim.column("Xm_dot").expect("velocity column");
    let pa = sim.column("Pa").expect("pressure column");
    let (v_hand, pa_hand) = hand_steady_velocity();
    // The flow-limited velocity K·Xv·√SP/A is the upper bound the friction load approaches.
    let v_limit = 10.5e-6 * 2e-3 * 14e6_f64.sqrt() / 1.14e-3;
    let v_end = v[v.len() - 1];
    assert!(
        (v_end - v_hand).abs() < 1e-4 * v_hand,
        "v = {v_end}, by hand {v_hand}"
    );
    assert!(
        v_hand < v_limit && v_hand > 0.99 * v_limit,
        "{v_hand} vs {v_limit}"
    );
    let pa_end = pa[pa.len() - 1];
    assert!(
        (pa_end - pa_hand).abs() < 1e-3 * pa_hand,
        "Pa = {pa_end}, by hand {pa_hand}"
    );
    // Nothing moves before the spool opens at 10 ms; the pressure rises once it does.
    let i_before = sim.times.iter().position(|&t| t >= 0.009).unwrap();
    assert_eq!(v[i_before], 0.0);
    let peak = pa.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    assert!(
        peak > 2.0 * pa_hand,
        "a pressure overshoot as the load accelerates: {peak}"
    );
    // The spool ramp's two corners are stop times that steps land on, not events to search.
    assert!(sim.trajectory.events.is_empty());
    assert_eq!(sim.trajectory.stops, [0.010, 0.010 + 0.050]);
}

#[test]
fn jit_interpreter_and_stiff_solver_agree() {
    let derived = valve_cylinder();
    let run = |backend, solver| {
        let config = SimulationConfig {
            t_end: 0.2,
            points: 201,
            backend,
            solver,
            solve: hydrobond::solve::Config {
                rtol: hydrobond::solve::Tolerance::Scalar(1e-8),
                atol: hydrobond::solve::Tolerance::Scalar(1e-12),
                ..Default::default()
            },
            // The fused stages from the first step (by default only for long runs).
            fuse_after: Some(0),
            ..SimulationConfig::default()
        };
        simulate(&derived, &config).expect("simulates")
    };
    let jit = run(Backend::Jit, hydrobond::solve::Solver::Dopri5);
    let interp = run(Backend::Interpreter, hydrobond::solve::Solver::Dopri5);
    // The interpreter is bit-identical to the JIT, so the whole run is; and the JIT run's
    // Dormand–Prince stages are the fused compiled ones, the interpreter's six calls each.
    assert_eq!(jit.values, interp.values);
    assert!(jit.trajectory.stats.fused_attempts > 0);
    assert_eq!(interp.trajectory.stats.fused_attempts, 0);
    let stiff = run(Backend::Jit, hydrobond::solve::Solver::Stiff);
    let (a, b) = (
        jit.column("Xm_dot").unwrap(),
        stiff.column("Xm_dot").unwrap(),
    );
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < 1e-5 * 0.07,
        "Dopri5 and Rodas4 differ by {worst} m/s"
    );
}

#[test]
fn parameters_change_without_recompiling_the_model_text() {
    let derived = valve_cylinder();
    let run = |b: f64| {
        let mut config = SimulationConfig {
            t_end: 0.05,
            points: 51,
            ..SimulationConfig::default()
        };
        config.parameters.insert("B".into(), b);
        simulate(&derived, &config).expect("simulates")
    };
    // The book sweeps the bulk modulus: a softer oil rises more slowly.
    let stiff_oil = run(1380e6).column("Pa").unwrap();
    let soft_oil = run(518e6).column("Pa").unwrap();
    let i = 20; // 20 ms: 10 ms after the spool starts opening
    assert!(
        soft_oil[i] < stiff_oil[i],
        "{} vs {}",
        soft_oil[i],
        stiff_oil[i]
    );
    let mut config = SimulationConfig::default();
    config.parameters.insert("Bx".into(), 1.0);
    let err = simulate(&derived, &config).unwrap_err().to_string();
    assert!(err.starts_with("no parameter `Bx` in the model"), "{err}");
}

#[test]
fn csv_header_names_each_column_with_its_unit() {
    let derived = valve_cylinder();
    let sim = simulate(
        &derived,
        &SimulationConfig {
            t_end: 0.01,
            points: 3,
            ..SimulationConfig::default()
        },
    )
    .unwrap();
    let csv = sim.to_csv();
    let header = csv.lines().next().unwrap();
    for part in [
        "t [s]",
        "Pa [Pa]",
        "Qs [m^3·s^-1]",
        "Fa [N]",
        "Xm_dot [m·s^-1]",
    ] {
        assert!(header.contains(part), "{header}");
    }
    assert_eq!(csv.lines().count(), 4);
}

/// The relief valve of `examples/relief_valve.hbm` cracks at `Cp·Pc/Qp` = 0.5 s: the law's
/// `if(P > Pc, …)` is a switching function, located as an event to 1e-9 s by every method.
#[test]
fn relief_valve_cracks_at_the_analytic_time() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/relief_valve.hbm");
    let derived = hydrobond::derive_file(&path).expect("derives");
    let crack = 2.5e-12 * 20e6 / 1e-4;
    for solver in [
        hydrobond::solve::Solver::Dopri5,
        hydrobond::solve::Solver::Stiff,
        hydrobond::solve::Solver::Rk4 { dt: 1e-3 },
    ] {
        let sim = simulate(
            &derived,
            &SimulationConfig {
                t_end: 1.0,
                points: 101,
                solver,
                ..SimulationConfig::default()
            },
        )
        .expect("simulates");
        let events = &sim.trajectory.events;
        assert_eq!(events.len(), 1, "{solver:?}: {events:?}");
        assert!(
            (events[0].time - crack).abs() < 1e-9,
            "{solver:?}: cracked at {} s, analytic {crack} s",
            events[0].time
        );
        assert_eq!(sim.event_origins[events[0].index], "P > Pc");
        // Above cracking the valve passes the pump flow: P settles at Pc + Rr·Qp.
        let p = sim.column("P").unwrap();
        let settled = 20e6 + 1e10 * 1e-4;
        assert!(
            (p[100] - settled).abs() < 1e-3 * settled,
            "{solver:?}: {}",
            p[100]
        );
    }
}

/// The strict orifice law `ssqrt(Pv)/Rv` at rest: the stiff method meets the infinite slope at
/// `Pv = 0`, takes that Jacobian by differences, and agrees with the explicit method.
#[test]
fn stiff_method_starts_the_strict_orifice_law_from_rest() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/diagnostics/algebraic_loop.hbm");
    let derived = hydrobond::derive_file(&path).expect("the example derives");
    let run = |solver| {
        let config = SimulationConfig {
            t_end: 0.05,
            points: 51,
            solver,
            ..SimulationConfig::default()
        };
        simulate(&derived, &config).expect("simulates")
    };
    let stiff = run(hydrobond::solve::Solver::Stiff);
    let explicit = run(hydrobond::solve::Solver::Dopri5);
    assert!(stiff.trajectory.stats.difference_fallbacks >= 1);
    let (a, b) = (stiff.column("Pv").unwrap(), explicit.column("Pv").unwrap());
    let peak = b.iter().cloned().fold(0.0, f64::max);
    assert!(peak > 1e6, "the valve pressure builds up: {peak}");
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() < 1e-4 * peak, "{x} vs {y}");
    }
}

/// A chamber `C` with a leak `R` fed by a trapezoidal flow profile (an input table): steps land
/// on the profile's breakpoints, and while the flow holds at `Q` the pressure relaxes as
/// `P = Q·R·(1 − e^(−(t − t1)/τ)) + P(t1)·e^(−(t − t1)/τ)`, `τ = R·C`.
#[test]
fn steps_land_on_the_breakpoints_of_an_input_table() {
    let text = "\
title Chamber fed by a flow profile
param Ca = 1e-12 m^3/Pa
param R = 1e10 Pa*s/m^3
input Qp = table [0 s: 0 m^3/s, 10 ms: 1e-4 m^3/s, 20 ms: 1e-4 m^3/s, 30 ms: 0 m^3/s]
Sf PUMP  flow = Qp
C  C1    C = Ca
R  R1    Q = P/R
bond PUMP -> 0:J [b1: P / Qs]
bond J -> C1 [b2: P / Qc]
bond J -> R1 [b3: P / Q]
";
    let derived = hydrobond::derive_source("profile.hbm", text).expect("derives");
    let config = SimulationConfig {
        t_end: 0.05,
        points: 51,
        solve: hydrobond::solve::Config::with_tolerances(1e-9, 1e-6),
        ..SimulationConfig::default()
    };
    let sim = simulate(&derived, &config).expect("simulates");
    assert_eq!(sim.trajectory.stops, [0.01, 0.02, 0.03]);
    let p = sim.column("P").expect("pressure column");
    let (q, r, tau): (f64, f64, f64) = (1e-4, 1e10, 1e-2);
    let p_at = |t: f64| p[(t * 1000.0_f64).round() as usize];
    for t in [0.012_f64, 0.015, 0.02] {
        let decay = (-(t - 0.01) / tau).exp();
        let exact = q * r * (1.0 - decay) + p_at(0.01) * decay;
        assert!(
            (p_at(t) - exact).abs() < 1e-6 * q * r,
            "t = {t}: {} vs {exact}",
            p_at(t)
        );
    }
}

/// The fused Dormand–Prince stages change the time, never the result: never, from the first
/// step, or switched on mid-run, the trajectory is the same bit for bit.
#[test]
fn fused_stages_from_the_start_midway_or_never_give_the_same_run() {
    let derived = valve_cylinder();
    let run = |fuse_after| {
        let config = SimulationConfig {
            t_end: 0.2,
            points: 201,
            fuse_after,
            ..SimulationConfig::default()
        };
        simulate(&derived, &config).expect("simulates")
    };
    let (never, midway, always) = (run(None), run(Some(500)), run(Some(0)));
    let attempts = |s: &hydrobond::Simulation| s.trajectory.stats.steps_attempted();
    assert_eq!(never.trajectory.stats.fused_attempts, 0);
    let part = midway.trajectory.stats.fused_attempts;
    assert!(
        part > 0 && part < attempts(&midway),
        "{part} of {}",
        attempts(&midway)
    );
    // Every attempt after the first step's start (the initial step costs two single calls).
    assert!(always.trajectory.stats.fused_attempts + 1 >= attempts(&always));
    assert_eq!(never.values, midway.values);
    assert_eq!(never.values, always.values);
    assert_eq!(
        never.trajectory.stats.rhs_calls,
        always.trajectory.stats.rhs_calls
    );
    // A short run does not pay for compiling them by default.
    assert_eq!(
        run(Some(hydrobond::FUSE_AFTER_CALLS))
            .trajectory
            .stats
            .fused_attempts,
        0
    );
}
