//! Runs of one simulator: initial values at run time, the steady state as a start, and the
//! errors a run reports by name.

mod common;

use design::{RunInput, SimulateError, Simulator, SimulatorConfig};

/// The valve–cylinder model's steady state with the spool open at 2 mm: the flow through the
/// valve, `K·Xv·√(Ps − Pa)`, fills the chamber as fast as the piston empties it, `A·v`, and
/// the chamber pressure holds the friction, `Pa·A = Kf·v`. Bisection on `v`.
fn steady_state() -> (f64, f64) {
    let (ps, k, a, kf, xv) = (14e6, 10.5e-6, 1.14e-3, 1.57e3, 2e-3);
    let excess = |v: f64| a * v - k * xv * (ps - kf * v / a).sqrt();
    let (mut lo, mut hi) = (0.0, a * ps / kf);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let v = 0.5 * (lo + hi);
    (v, kf * v / a)
}

#[test]
fn a_run_from_rest_and_one_from_the_steady_state_agree_at_late_times() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let (v_ss, pa_ss) = steady_state();
    let base = RunInput {
        solve: solve::Config::with_tolerances(1e-9, 1e-12),
        ..RunInput::new(1.0).with_points(1001)
    };
    let rest = simulator.run(&base).expect("runs");
    let steady = simulator
        .run(
            &base
                .clone()
                .with_initial("Xm_dot", v_ss)
                .with_initial("Pa", pa_ss),
        )
        .expect("runs");
    // The first row is the initial state given.
    assert_eq!(steady.column("Xm_dot").map(|c| c[0]), Some(v_ss));
    assert_eq!(steady.column("Pa").map(|c| c[0]), Some(pa_ss));
    assert_eq!(rest.column("Pa").map(|c| c[0]), Some(0.0));
    let (v_rest, v_steady) = (
        rest.column("Xm_dot").expect("a velocity"),
        steady.column("Xm_dot").expect("a velocity"),
    );
    // Early on (the spool still closed, 5 ms) the two are far apart ...
    assert!(
        (v_steady[5] - v_rest[5]).abs() > 0.25 * v_ss,
        "{} {}",
        v_steady[5],
        v_rest[5]
    );
    // ... and by 1 s (the hydraulic mode, decaying as e^(−13 t/s), is gone) both sit at the
    // steady state.
    for v in [v_rest[1000], v_steady[1000]] {
        assert!((v - v_ss).abs() < 1e-5 * v_ss, "{v} vs {v_ss}");
    }
    assert!((v_rest[1000] - v_steady[1000]).abs() < 1e-5 * v_ss);
}

#[test]
fn runs_name_what_is_wrong() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let run = |input: RunInput| simulator.run(&input).map(|_| ()).unwrap_err();

    let e = run(RunInput::new(0.1).with_parameter("kf", 1.0));
    assert!(matches!(e, SimulateError::UnknownParameter { .. }), "{e}");
    assert!(e.to_string().contains("did you mean `Kf`"), "{e}");
    let e = run(RunInput::new(0.1).with_parameter("Ca", 1.0));
    assert!(
        e.to_string().contains("derived from other parameters"),
        "{e}"
    );

    let e = run(RunInput::new(0.1).with_initial("Qs", 1e-4));
    assert!(matches!(e, SimulateError::NotAState { .. }), "{e}");
    assert_eq!(
        e.to_string(),
        "`Qs` is not a state of the model: it is a flow of the model, set by the states \
         through the equations (states: Xm_dot, Pa)"
    );
    let e = run(RunInput::new(0.1).with_initial("pa", 1e6));
    assert!(e.to_string().contains("did you mean `Pa`"), "{e}");

    let e = run(RunInput::new(0.1).with_initial("Pa", f64::NAN));
    assert!(matches!(e, SimulateError::NotFinite { .. }), "{e}");
    let e = run(RunInput::new(-1.0));
    assert!(matches!(e, SimulateError::Config(_)), "{e}");
    let e = run(RunInput::new(0.1).with_points(1));
    assert!(matches!(e, SimulateError::Config(_)), "{e}");
    // A failed run leaves the simulator usable.
    assert!(simulator.run(&RunInput::new(0.01)).is_ok());
}

/// The fused Dormand–Prince stages (compiled from `solve`'s tableau through
/// `design::fused_tableau`) give the run `solve`'s own Dopri5 gives, bit for bit.
#[test]
fn fused_stages_from_solves_tableau_equal_six_evaluations() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let with = |fuse_after| {
        let config = SimulatorConfig {
            fuse_after,
            ..SimulatorConfig::default()
        };
        let simulator = Simulator::new(&state, &config).expect("compiles");
        simulator.run(&RunInput::new(0.2)).expect("runs")
    };
    let (fused, plain) = (with(Some(0)), with(None));
    assert!(fused.stats().fused_attempts > 100);
    assert_eq!(plain.stats().fused_attempts, 0);
    assert_eq!(common::bits(&fused), common::bits(&plain));
    assert_eq!(fused.stats().steps_accepted, plain.stats().steps_accepted);
}

/// A compiled model's own error reaches the caller typed, through the solver.
#[test]
fn the_compiled_models_error_survives_the_solver() {
    // The adapter hands codegen's error to the solver as the RhsError's source; a wrong
    // length is the simplest error to provoke.
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let model = simulator.model();
    let mut ws = model.workspace();
    let p = vec![0.0; model.parameter_names().len()];
    let rhs = design::CompiledRhs::new(model, &p, &mut ws);
    let mut wrong = [0.0; 3];
    let e = solve::Rhs::eval(&rhs, 0.0, &[0.0, 0.0], &mut wrong).unwrap_err();
    let source = e.downcast_ref::<codegen::CodegenError>();
    assert!(
        matches!(source, Some(codegen::CodegenError::LengthMismatch { .. })),
        "{e}"
    );
}

/// An output that turns NaN while the states stay finite stops the run with its name and
/// time, instead of a column of NaN (issue 13: silent NaN).
#[test]
fn a_non_finite_output_is_an_error_naming_the_variable_and_time() {
    // An RC lag (the state Pc), and beside it a flow source ramping from −1 to 1 m³/s through
    // a square-root law: its effort Ex = Kx·√Qx is an output, read by no state, and NaN while
    // the flow is negative (t < 0.5 s).
    let text = "param R = 2 Pa*s/m^3\nparam Cv = 0.5 m^3/Pa\nparam P0 = 1 Pa\n\
                param Kx = 1 Pa*s^0.5/m^1.5\n\
                input q_in = ramp(at: 0 s, over: 1 s, from: -1 m^3/s, to: 1 m^3/s)\n\
                Se Ps effort = P0\nR Rl Pr = R*Q\nC Cl C = Cv\n\
                Sf S2 flow = q_in\nR Rx Ex = Kx*sqrt(Qx)\n\
                bond Ps -> 1:J [b1: P / Q] -> Rl [b2: Pr / Q]\nbond J -> Cl [b3: Pc / Q]\n\
                bond S2 -> Rx [b4: Ex / Qx]\n";
    let state = common::state_model(text);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let e = simulator.run(&RunInput::new(1.0)).map(|_| ()).unwrap_err();
    let SimulateError::NonFiniteOutput { name, t, value } = &e else {
        panic!("{e}")
    };
    assert_eq!((name.as_str(), *t), ("Ex", 0.0));
    assert!(value.is_nan());
    assert!(
        e.to_string().starts_with("output `Ex` is NaN at t = 0e0 s"),
        "{e}"
    );
}
