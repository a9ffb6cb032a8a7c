//! The Complex method on simulations: two parameters of the valve–cylinder model (the orifice
//! coefficient K and the friction Kf) chosen so the piston velocity follows a trapezoidal
//! profile, by ItAE, with an implicit constraint on the peak chamber pressure.

mod common;

use design::optimize::{
    ComplexConfig, Method, Parameter, ResponseObjective, Termination, optimize_response,
};
use design::{Criterion, DesiredResponse, RunInput, Simulator, SimulatorConfig};

#[test]
fn the_piston_velocity_is_fitted_to_a_trapezoid_under_a_pressure_limit() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let base = RunInput::new(0.3).with_points(301);
    // The profile: at rest until the spool starts opening (10 ms), up to 0.09 m/s by 60 ms
    // (the spool ramp's end), then held.
    let v_target = 0.09;
    let desired = DesiredResponse::Table(vec![
        (0.0, 0.0),
        (0.01, 0.0),
        (0.06, v_target),
        (0.3, v_target),
    ]);
    let objective = ResponseObjective {
        output: "Xm_dot".into(),
        desired,
        criterion: Criterion::Itae,
        ts: 0.3,
    };
    let parameters = [
        Parameter {
            name: "K".into(),
            bounds: (5e-6, 2e-5),
        },
        Parameter {
            name: "Kf".into(),
            bounds: (1e3, 3e3),
        },
    ];
    let pa = simulator
        .columns()
        .iter()
        .position(|c| c.name == "Pa")
        .expect("a Pa column");
    let p_limit = 0.5e6;
    let limit = move |_: &[f64], sim: &design::Simulation| {
        let peak = sim.rows().map(|r| r[pa]).fold(f64::NEG_INFINITY, f64::max);
        (peak > p_limit).then(|| format!("peak Pa = {peak:.4e} Pa > {p_limit:.1e} Pa"))
    };
    let start = [1.25e-5, 2e3];
    let method = Method::Complex(ComplexConfig {
        beta: 1e-9,
        seed: 3,
        ..ComplexConfig::default()
    });
    let (outcome, history) = optimize_response(
        &simulator,
        &base,
        &parameters,
        &start,
        &objective,
        Some(&limit),
        &method,
    )
    .expect("the optimisation runs");
    println!(
        "{:?} after {} reflections, {} evaluations: K = {:.4e}, Kf = {:.1}, ItAE = {:.3e}",
        outcome.termination,
        outcome.reflections,
        outcome.evaluations,
        outcome.best[0],
        outcome.best[1],
        outcome.best_value
    );
    assert_eq!(outcome.termination, Termination::Converged);
    let start_value = history[0].value.expect("the start is evaluated");
    assert!(
        outcome.best_value < 0.5 * start_value,
        "{} vs {start_value}",
        outcome.best_value
    );
    // The optimum meets the profile's plateau and the pressure limit.
    let run = base
        .clone()
        .with_parameter("K", outcome.best[0])
        .with_parameter("Kf", outcome.best[1]);
    let sim = simulator.run(&run).expect("the optimum runs");
    let v = sim.column("Xm_dot").expect("a velocity");
    let v_end = *v.last().expect("a last value");
    assert!(
        (v_end - v_target).abs() < 0.02 * v_target,
        "v(0.3 s) = {v_end}"
    );
    assert!(limit(&outcome.best, &sim).is_none());
    // The constraint was active somewhere: some trials were rejected for it, by name.
    assert!(history.iter().any(|h| {
        h.rejection
            .as_ref()
            .is_some_and(|r| format!("{r:?}").contains("peak Pa"))
    }));
    for (p, x) in parameters.iter().zip(&outcome.best) {
        assert!(*x >= p.bounds.0 && *x <= p.bounds.1, "{}", p.name);
    }
}

#[test]
fn a_bad_objective_is_an_error_not_a_failing_trial() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    let base = RunInput::new(0.1);
    let objective = |output: &str, ts: f64| ResponseObjective {
        output: output.into(),
        desired: DesiredResponse::unit_step(),
        criterion: Criterion::Itae,
        ts,
    };
    let k = [Parameter {
        name: "K".into(),
        bounds: (5e-6, 2e-5),
    }];
    let method = Method::default();
    let run = |parameters: &[Parameter], objective: &ResponseObjective| {
        optimize_response(
            &simulator,
            &base,
            parameters,
            &[1e-5],
            objective,
            None,
            &method,
        )
        .map(|_| ())
        .unwrap_err()
        .to_string()
    };
    assert!(run(&k, &objective("Xm_dot", 0.2)).contains("ts = 0.2 s"));
    assert!(run(&k, &objective("Xm", 0.1)).contains("no output `Xm`"));
    let unknown = [Parameter {
        name: "Kq".into(),
        bounds: (0.0, 1.0),
    }];
    assert!(run(&unknown, &objective("Xm_dot", 0.1)).contains("no parameter `Kq`"));
    let empty = [Parameter {
        name: "K".into(),
        bounds: (2e-5, 5e-6),
    }];
    assert!(!run(&empty, &objective("Xm_dot", 0.1)).is_empty());
}
