//! End-to-end: the book's pump sub-system (Dransfield 1981, §8.4, Figs 8.3 and 8.4, Tables 8.2
//! and 8.3; seed-applications.md DR-E8.3) from `examples/pump_subsystem.hbm`: its causality and
//! algebraic loop, its steady states against a hand calculation and the seed's figures, the
//! bulk-modulus study of Fig. 8.4c and the relief valve cracking.
//!
//! The model resolves the seed's ambiguities (Rv as 8.9E6 Pa^½·s/m³ square law; Kf1·ωx² with
//! Kf1 = 0.316E-3; Kf2 viscous; Kf3·Pp); the choices are the model file's, stated in its header,
//! and `coefficients_are_table_8_3_as_resolved` keeps this file's copy in step with it.

use hydrobond::design::{RunInput, Simulation, Simulator, SimulatorConfig};
use hydrobond::solve::{self, Solver};
use std::path::PathBuf;

fn pump() -> hydrobond::Derived {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/pump_subsystem.hbm");
    hydrobond::derive_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn simulator(derived: &hydrobond::Derived) -> Simulator {
    Simulator::new(&derived.state, &SimulatorConfig::default()).expect("compiles")
}

/// A stiff-solver run to `t_end` with `points` output points at tight tolerances (the shaft's
/// torsional mode, about 1.5 kHz, against a Pv time constant of 0.15–0.5 s).
fn run(t_end: f64, points: usize) -> RunInput {
    RunInput {
        solve: solve::Config::with_tolerances(1e-8, 1e-6),
        ..RunInput::new(t_end)
    }
    .with_solver(Solver::Stiff)
    .with_points(points)
}

/// The last value of column `name`.
fn last(sim: &Simulation, name: &str) -> f64 {
    let column = sim
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    *column.last().expect("at least two output points")
}

/// Table 8.3 as the model resolves it, SI units.
struct Coefficients {
    w_sync: f64, // rad/s, Sω
    rm: f64,     // N·m/(rad/s), slip coefficient
    kf1: f64,    // N·m/(rad/s)², windage Kf1·ω² (printed with ω³)
    kf2: f64,    // N·m/(rad/s), shaft viscous friction
    kf3: f64,    // N·m/Pa, pump friction Tfp = Kf3·Pp
    vp1: f64,    // m³/rad/rad, Vp′
    rp: f64,     // Pa/(m³/s), pump leakage
    rr: f64,     // Pa/(m³/s), relief valve above its setting
    pset: f64,   // Pa, relief setting
    rb: f64,     // Pa/(m³/s), line + filter
    rv: f64,     // Pa^½/(m³/s), load valve, square law (printed 8.9E9, read as 8.9E6)
}

const BOOK: Coefficients = Coefficients {
    w_sync: 157.0,
    rm: 53.0,
    kf1: 0.316e-3,
    kf2: 3.2e-9,
    kf3: 5e-9,
    vp1: 19.7e-6,
    rp: 0.5e12,
    rr: 4.1e9,
    pset: 28e6,
    rb: 0.91e9,
    rv: 8.9e6,
};

/// The steady state at a fixed swashplate angle.
#[derive(Debug, Clone, Copy)]
struct Steady {
    pv: f64, // Pa, system discharge pressure
    pp: f64, // Pa, pump outlet pressure
    w: f64,  // rad/s, ωx = ωp
    qr: f64, // m³/s, relief flow
    qp: f64, // m³/s, pump geometric flow Vp·ωp
}

/// Everything at rest follows from Pv: Qv = √Pv/Rv (8.3.13), Pp = Pv + Rb·Qv (8.3.12, 8.3.21),
/// Qr(Pp) (8.3.11), Qp = Qv + Pp/Rp + Qr (8.3.10, 8.3.20, ΔQb = 0), ωp = Qp/Vp (8.3.15); the
/// shaft carries To = Tfp + Tp and the motor must give it: the residual
/// `Rm·(Sω − ω) − Kf1·ω² − Kf2·ω − (Kf3 + Vp)·Pp` (8.3.7–8.3.9, 8.3.14, 8.3.16–8.3.19) falls as
/// Pv rises, so bisection on Pv finds the steady state. With `slip = false` the motor holds
/// ω = Sω (the seed's hand calculation): the residual is then the flow `Vp·Sω − Qp`.
fn steady_state(c: &Coefficients, theta: f64, slip: bool) -> Steady {
    let vp = c.vp1 * theta; // m³/rad
    let at = |pv: f64| {
        let qv = pv.sqrt() / c.rv;
        let pp = pv + c.rb * qv;
        let qr = if pp > c.pset {
            (pp - c.pset) / c.rr
        } else {
            0.0
        };
        let qp = qv + pp / c.rp + qr;
        let w = qp / vp;
        let residual = if slip {
            c.rm * (c.w_sync - w) - c.kf1 * w * w - c.kf2 * w - (c.kf3 + vp) * pp
        } else {
            vp * c.w_sync - qp
        };
        (residual, Steady { pv, pp, w, qr, qp })
    };
    let (mut lo, mut hi) = (0.0_f64, 1e9_f64); // Pa
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if at(mid).0 > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    at(0.5 * (lo + hi)).1
}

#[test]
fn coefficients_are_table_8_3_as_resolved() {
    let derived = pump();
    let value = |name: &str| {
        derived
            .state
            .parameters
            .iter()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("no parameter {name}"))
            .value
    };
    let c = &BOOK;
    for (name, expected) in [
        ("w_sync", c.w_sync),
        ("Rm", c.rm),
        ("Kf1", c.kf1),
        ("Kf2", c.kf2),
        ("Kf3", c.kf3),
        ("Vp1", c.vp1),
        ("Rp", c.rp),
        ("Rr", c.rr),
        ("Pset", c.pset),
        ("Rb", c.rb),
        ("Rv", c.rv),
        ("Ix", 16.5e-3),   // kg·m²
        ("Ip", 1.15e-3),   // kg·m²
        ("Ck", 10e-6),     // rad/(N·m)
        ("Vb", 4.52e-3),   // m³
        ("B", 1380e6),     // Pa
        ("theta_0", 0.10), // rad
        ("theta_1", 0.15), // rad
        ("P_res", 0.0),    // Pa
    ] {
        let got = value(name);
        assert!(
            (got - expected).abs() <= 1e-12 * expected.abs(),
            "{name} = {got}, expected {expected}"
        );
    }
    // Cb is derived, V/B, so a sweep of B moves it (Table 8.3 prints 3.3E-12 m³/Pa).
    let prelude = &derived.state.prelude;
    let cb = prelude.iter().find(|d| d.name == "Cb").expect("Cb derived");
    assert_eq!(derived.state.pool.display(cb.value).to_string(), "Vb/B");
    assert!(derived.state.parameters.iter().all(|p| p.name != "Cb"));
}

/// The bonds b1…b21 of the seed's table: power direction and the stroke end it derives from
/// the book's equation forms; four states; the R–R loop through 0p and 1b.
#[test]
fn causality_is_the_books_with_four_states_and_the_loop_at_pp() {
    let derived = pump();
    let checked = &derived.checked;
    let graph = &checked.graph;
    let bonds: [(&str, &str, &str, &str); 21] = [
        ("b1", "Sw", "J0a", "Sw"),
        ("b2", "J0a", "Re", "J0a"),
        ("b3", "J0a", "J1x", "J1x"),
        ("b4", "J1x", "Rf", "J1x"),
        ("b5", "J1x", "Ix", "Ix"),
        ("b6", "J1x", "J0k", "J1x"),
        ("b7", "J0k", "Ck", "J0k"),
        ("b8", "J0k", "J1p", "J1p"),
        ("b9", "J1p", "Rfp", "J1p"),
        ("b10", "J1p", "Ip", "Ip"),
        ("b11", "J1p", "PUMP", "J1p"),
        ("b12", "PUMP", "J0p", "PUMP"),
        ("b13", "J0p", "Rp", "Rp"),
        ("b14", "J0p", "Rr", "Rr"),
        ("b15", "J0p", "J1b", "J0p"),
        ("b16", "J1b", "Rb", "J1b"),
        ("b17", "J1b", "J0v", "J1b"),
        ("b18", "J0v", "Cb", "J0v"),
        ("b19", "J0v", "J1v", "J1v"),
        ("b20", "J1v", "Rv", "Rv"),
        ("b21", "J1v", "SPe", "J1v"),
    ];
    assert_eq!(graph.bond_count(), bonds.len());
    for (name, from, to, stroke_at) in bonds {
        let bond = graph.bond_by_name(name).expect(name);
        let (f, t) = graph.ends(bond);
        assert_eq!(
            (
                graph.element(f).name.as_str(),
                graph.element(t).name.as_str()
            ),
            (from, to),
            "power direction of {name}"
        );
        let at = checked.causal.stroke_at(bond).expect("stroked");
        assert_eq!(graph.element(at).name, stroke_at, "stroke of {name}");
    }
    // 23 power variables, one equation each (Table 8.2 adds the two auxiliaries 8.3.24–25).
    assert_eq!(graph.distinct_power_variables(), 23);
    assert_eq!(derived.equations.equations.len(), 23);

    let report = checked.causal.report();
    assert!(report.is_valid(), "{report}");
    assert!(report.storage.iter().all(|s| s.is_integral()), "{report}");
    let [algebraic_loop] = report.algebraic_loops.as_slice() else {
        panic!("one algebraic loop expected:\n{report}");
    };
    let mut resistors = algebraic_loop.resistors.clone();
    resistors.sort();
    assert_eq!(resistors, ["Rb", "Rp", "Rr"], "{report}");
    let mut loop_bonds = algebraic_loop.bonds.clone();
    loop_bonds.sort();
    assert_eq!(loop_bonds, ["b13", "b14", "b15", "b16"], "{report}");

    // The states ωx, ωp, To, Pv (8.3.3–8.3.6) and the input θp's travel.
    let state = &derived.state;
    let names: Vec<&str> = state.states.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["wx", "wp", "To", "Pv"]);
    let inputs: Vec<&str> = state.inputs.iter().map(|u| u.name.as_str()).collect();
    assert_eq!(inputs, ["u_sw"]);
    // The loop is nonlinear (the relief's `if`), so it stays an implicit block in Pp, solved
    // by Newton: Pp = Pv + Rb·(Qp − Pp/Rp − Qr(Pp)), the seed's form.
    let [block] = state.implicit.as_slice() else {
        panic!("one implicit block expected: {:?}", state.algebraic_loops);
    };
    assert_eq!(block.unknowns, ["Pp"]);
    for element in ["Rp", "Rr", "Rb"] {
        assert!(block.elements.iter().any(|e| e == element), "{block:?}");
    }
    let residual = state.pool.display(block.residuals[0]).to_string();
    assert_eq!(
        residual,
        "Pp - Pv - Rb*(Vp1*wp*(theta_0 + u_sw*(theta_1 - theta_0)) - Pp/Rp - if(Pp > Pset, (Pp - Pset)/Rr, 0))"
    );
    // The relief's cracking is an event; the ramp's corners are stop times.
    let origins: Vec<&str> = state.events.iter().map(|e| e.origin.as_str()).collect();
    assert!(origins.contains(&"Pp > Pset"), "{origins:?}");
}

/// θp held at 0.10, 0.14, 0.15 and 0.20 rad: Pv settles at the hand calculation's steady state;
/// the seed's figures (6.9, 13.1, 14.9, 25.4 MPa) are that steady state with the motor at Sω.
#[test]
fn pv_settles_at_the_hand_calculated_steady_state() {
    let derived = pump();
    let sim = simulator(&derived);
    let seed_mpa = [(0.10, 6.9), (0.14, 13.1), (0.15, 14.9), (0.20, 25.4)];
    for (theta, figure) in seed_mpa {
        let exact = steady_state(&BOOK, theta, true);
        assert!(exact.pp < BOOK.pset, "the relief stays shut at {theta} rad");
        assert_eq!(exact.qr, 0.0);

        // The model's init lines start it at this steady state (Pv to 2E-6, ω to 1E-5 rad/s).
        let still = sim
            .run(
                &run(0.5, 2)
                    .with_parameter("theta_0", theta)
                    .with_parameter("theta_1", theta),
            )
            .expect("simulates");
        let row0 = still.trajectory.row(0).unwrap().to_vec(); // wx, wp, To, Pv
        assert!(
            (row0[3] - exact.pv).abs() < 2e-6 * exact.pv,
            "{theta}: Pv(0) = {}",
            row0[3]
        );
        assert!(
            (row0[0] - exact.w).abs() < 1e-5,
            "{theta}: wx(0) = {}",
            row0[0]
        );
        assert!(
            (row0[1] - exact.w).abs() < 1e-5,
            "{theta}: wp(0) = {}",
            row0[1]
        );
        assert!((last(&still, "Pv") - exact.pv).abs() < 2e-6 * exact.pv);

        // From the steady state of 0.08 rad, a ramp to θ over 0.1–0.3 s: Pv settles there.
        let moved = sim
            .run(
                &run(5.0, 2)
                    .with_parameter("theta_0", 0.08)
                    .with_parameter("theta_1", theta),
            )
            .expect("simulates");
        let pv = last(&moved, "Pv");
        assert!(
            (pv - exact.pv).abs() < 1e-6 * exact.pv,
            "{theta} rad: Pv = {pv} Pa, hand {} Pa",
            exact.pv
        );
        assert!((last(&moved, "wp") - exact.w).abs() < 1e-6 * exact.w);
        assert!((last(&moved, "Pp") - exact.pp).abs() < 1e-6 * exact.pp);

        // The seed's figures: its hand calculation at ωp = Sω (no slip) rounds to them; the
        // motor's slip (0.3 rad/s at 0.10 rad, 1.9 rad/s at 0.20 rad) lowers the pump flow
        // and so Pv, by about twice the slip fraction, up to 2.1 % at 0.20 rad.
        let no_slip = steady_state(&BOOK, theta, false);
        assert!(
            (no_slip.pv / 1e6 - figure).abs() <= 0.05,
            "{theta} rad: no-slip Pv = {} MPa, seed {figure} MPa",
            no_slip.pv / 1e6
        );
        let off = pv / (figure * 1e6) - 1.0;
        eprintln!(
            "θp = {theta} rad: Pv = {pv} Pa (hand {} Pa, no slip {} Pa, seed {figure} MPa, {:+.2} %)",
            exact.pv,
            no_slip.pv,
            100.0 * off
        );
        assert!(
            (-0.025..0.0).contains(&off),
            "{theta} rad: Pv = {pv} Pa against the seed's {figure} MPa ({:+.2} %)",
            100.0 * off
        );
        // Pv ∝ Qv² and Qv ∝ ωp less the leakage, which falls with Pv: the deficit is a little
        // less than twice the slip fraction.
        let slip = BOOK.w_sync - exact.w; // rad/s
        let deficit = 1.0 - pv / no_slip.pv;
        let share = deficit / (2.0 * slip / BOOK.w_sync);
        assert!(
            (0.85..1.0).contains(&share),
            "{theta} rad: Pv {deficit} below the no-slip value, slip {slip} rad/s"
        );
    }
    // With a motor that does not slip (Rm 10⁶ N·m/(rad/s)), the simulation gives the seed's
    // no-slip value at 0.20 rad, which rounds to its 25.4 MPa.
    let no_slip = steady_state(&BOOK, 0.20, false);
    let stiff_motor = sim
        .run(
            &run(0.5, 2)
                .with_parameter("theta_0", 0.20)
                .with_parameter("theta_1", 0.20)
                .with_parameter("Rm", 1e6),
        )
        .expect("simulates");
    let pv = last(&stiff_motor, "Pv");
    assert!(
        (pv - no_slip.pv).abs() < 1e-5 * no_slip.pv,
        "{pv} vs {}",
        no_slip.pv
    );
    assert!((pv / 1e6 - 25.4).abs() <= 0.05, "{pv}");
}

/// The time at which `values` first reaches `level` (rising), by linear interpolation.
fn time_to_reach(times: &[f64], values: &[f64], level: f64) -> f64 {
    let i = values
        .iter()
        .position(|&v| v >= level)
        .unwrap_or_else(|| panic!("never reaches {level}"));
    assert!(i > 0);
    let (t0, t1, v0, v1) = (times[i - 1], times[i], values[i - 1], values[i]);
    t0 + (level - v0) / (v1 - v0) * (t1 - t0)
}

/// Fig. 8.4c: the swashplate ramp 0.10 → 0.15 rad for B = 1380, 1035 and 518 MPa, one compiled
/// simulator (Cb = Vb/B follows B): the softer the oil, the slower Pv rises; all settle at the
/// same Pv, since B does not enter the steady state.
#[test]
fn lower_bulk_modulus_slows_the_pressure_rise_to_the_same_steady_state() {
    let derived = pump();
    let sim = simulator(&derived);
    let before = steady_state(&BOOK, 0.10, true).pv; // Pa
    let after = steady_state(&BOOK, 0.15, true).pv; // Pa
    let level = before + 0.9 * (after - before);
    let mut t90 = Vec::new();
    for b in [1380e6, 1035e6, 518e6] {
        // Pa
        let result = sim
            .run(&run(6.0, 6001).with_parameter("B", b))
            .expect("simulates");
        let pv = result.column("Pv").unwrap();
        assert!((pv[0] - before).abs() < 2e-6 * before, "B = {b}: {}", pv[0]);
        let settled = pv[pv.len() - 1];
        assert!(
            (settled - after).abs() < 2e-4 * after,
            "B = {b}: Pv(6 s) = {settled} Pa, steady state {after} Pa"
        );
        // Pv rises monotonically to its new level (no overshoot: a first-order lag in Pv).
        assert!(pv.windows(2).all(|w| w[1] >= w[0] - 1.0), "B = {b}");
        t90.push(time_to_reach(&result.times, &pv, level));
    }
    eprintln!("t90 for B = 1380, 1035, 518 MPa: {t90:?} s");
    assert!(t90[0] < t90[1] && t90[1] < t90[2], "{t90:?}");
    // Past the ramp's end (0.3 s) the lag grows with the time constant ∝ Cb = Vb/B, which is
    // 2.66 times larger at 518 MPa than at 1380 MPa. For a first-order lag behind a ramp of
    // length T the 90 % lag past the ramp's end is about τ·ln 10 − T/2, so it grows by a
    // little more than τ does.
    let lag = |t: f64| t - 0.3;
    assert!(lag(t90[0]) > 0.0, "{t90:?}");
    let ratio = lag(t90[2]) / lag(t90[0]);
    assert!((2.66..4.0).contains(&ratio), "{t90:?}: ratio {ratio}");
}

/// A swashplate ramp from 0.20 to 0.30 rad asks for more than the load valve passes below the
/// relief's setting: the relief cracks (an event at Pp = Pset) and Pp settles at
/// Pset + Rr·Qr, with Qr the pump flow the leakage and the load valve do not take.
#[test]
fn relief_valve_cracks_and_limits_the_pressure() {
    let derived = pump();
    let sim = simulator(&derived);
    let result = sim
        .run(
            &run(4.0, 401)
                .with_parameter("theta_0", 0.20)
                .with_parameter("theta_1", 0.30),
        )
        .expect("simulates");
    let events = &result.trajectory.events;
    assert_eq!(events.len(), 1, "{events:?}");
    assert_eq!(result.event_origins[events[0].index], "Pp > Pset");
    assert!(
        (0.1..0.3).contains(&events[0].time),
        "cracks during the ramp: {} s",
        events[0].time
    );

    let exact = steady_state(&BOOK, 0.30, true);
    assert!(exact.qr > 0.0);
    let qv = exact.pv.sqrt() / BOOK.rv; // m³/s
    let expected_qr = exact.qp - exact.pp / BOOK.rp - qv; // m³/s: what is left for the relief
    let expected_pp = BOOK.pset + BOOK.rr * expected_qr; // Pa
    assert!((expected_pp - exact.pp).abs() < 1e-6 * exact.pp);
    let (pp, pv, qr) = (
        last(&result, "Pp"),
        last(&result, "Pv"),
        last(&result, "Qr"),
    );
    assert!(
        (pp - expected_pp).abs() < 1e-5 * expected_pp,
        "Pp = {pp} Pa, expected Pset + Rr·Qr = {expected_pp} Pa"
    );
    assert!(
        (qr - expected_qr).abs() < 1e-4 * expected_qr,
        "{qr} vs {expected_qr}"
    );
    assert!(
        (pv - exact.pv).abs() < 1e-5 * exact.pv,
        "{pv} vs {}",
        exact.pv
    );
    // Without the relief, the load valve alone would hold far more pressure.
    let shut = steady_state(
        &Coefficients {
            pset: f64::INFINITY,
            ..BOOK
        },
        0.30,
        true,
    );
    assert!(shut.pv > 1.5 * exact.pv, "{} vs {}", shut.pv, exact.pv);
    eprintln!(
        "relief at 0.30 rad: Pp = {pp} Pa, Pv = {pv} Pa, Qr = {qr} m³/s; shut: Pv = {} Pa",
        shut.pv
    );

    // At every output the implicit block's Newton solution is the seed's closed form of the
    // loop, on the branch the relief is on (seed §1.3):
    // shut Pp = (Pv + Rb·Qp)/(1 + Rb/Rp); open Pp = (Pv + Rb·Qp + Rb·Pset/Rr)/(1 + Rb/Rp + Rb/Rr).
    let column = |name: &str| result.column(name).unwrap();
    let (pp, pv, qp) = (column("Pp"), column("Pv"), column("Qp"));
    let c = &BOOK;
    let mut open = 0;
    for i in 0..pp.len() {
        let shut = (pv[i] + c.rb * qp[i]) / (1.0 + c.rb / c.rp);
        let closed_form = if shut > c.pset {
            open += 1;
            (pv[i] + c.rb * qp[i] + c.rb * c.pset / c.rr) / (1.0 + c.rb / c.rp + c.rb / c.rr)
        } else {
            shut
        };
        assert!(
            (pp[i] - closed_form).abs() < 1e-9 * closed_form,
            "t = {}: Pp = {}, closed form {closed_form}",
            result.times[i],
            pp[i]
        );
    }
    assert!(open > 300, "the relief is open for most of the run: {open}");
}
