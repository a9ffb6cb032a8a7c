//! The two simulation problems the searches are compared on, shared by `tests/searches.rs` and
//! `benches/searches.rs` (included with `#[path]`, since `tests/` and `benches/` are separate
//! crates):
//!
//! - **valve–cylinder**: `examples/valve_cylinder_load.hbm` (Fig. 5.12d), the orifice
//!   coefficient K ∈ [5E-6, 2E-5] m²/(s·Pa^½) and the friction Kf ∈ [1E3, 3E3] N·s/m chosen so
//!   the piston velocity Xm_dot follows a trapezoid (0 until 10 ms, 0.09 m/s from 60 ms on)
//!   by ItAE over 0.3 s, with the implicit constraint peak Pa ≤ 0.5 MPa; start (1.25E-5, 2E3),
//!   β = 1E-9 m·s (as `crates/design/tests/optimize.rs`);
//! - **servo**: the §9.5 surrogate `examples/servo_surrogate.hbm`, K1 ∈ [0.01, 0.05],
//!   K2 ∈ [0.3E-3, 0.4E-3] m³ from the midpoints, ItAE of xo against a critically damped step
//!   to 8 mm (τd = 25 ms) over 0.3 s, 601 points, β = 30E-9 m·s² (the book's 30E-6 read in
//!   mm·s², as `tests/optimize_servo.rs`).
#![allow(dead_code)]

use hydrobond::design::optimize::{
    ComplexConfig, ComplexRfConfig, HistoryEntry, Method, NelderMeadConfig, Outcome, Parameter,
    ResponseObjective, optimize_response,
};
use hydrobond::design::{
    Criterion, DesiredResponse, RunInput, Simulation, Simulator, SimulatorConfig,
};
use std::path::PathBuf;

/// An implicit constraint on a trial's simulation.
pub(crate) type Limit = Box<dyn Fn(&[f64], &Simulation) -> Option<String> + Sync>;

/// One optimisation problem on one compiled simulator.
pub(crate) struct Problem {
    /// Its name in printed tables.
    pub(crate) name: &'static str,
    pub(crate) simulator: Simulator,
    pub(crate) base: RunInput,
    pub(crate) parameters: Vec<Parameter>,
    pub(crate) start: Vec<f64>,
    pub(crate) objective: ResponseObjective,
    pub(crate) constraint: Option<Limit>,
    /// β for every search, in the criterion's unit.
    pub(crate) beta: f64,
}

fn simulator(file: &str) -> Simulator {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(file);
    let derived = hydrobond::derive_file(&path).unwrap_or_else(|e| panic!("{e}"));
    Simulator::new(&derived.state, &SimulatorConfig::default()).expect("the model compiles")
}

/// The valve–cylinder trapezoid fit.
pub(crate) fn valve_cylinder() -> Problem {
    let simulator = simulator("valve_cylinder_load.hbm");
    let pa = simulator
        .columns()
        .iter()
        .position(|c| c.name == "Pa")
        .expect("a Pa column");
    let p_limit = 0.5e6;
    let limit: Limit = Box::new(move |_: &[f64], sim: &Simulation| {
        let peak = sim.rows().map(|r| r[pa]).fold(f64::NEG_INFINITY, f64::max);
        (peak > p_limit).then(|| format!("peak Pa = {peak:.4e} Pa > {p_limit:.1e} Pa"))
    });
    let v = 0.09;
    Problem {
        name: "valve-cylinder",
        simulator,
        base: RunInput::new(0.3).with_points(301),
        parameters: vec![
            Parameter {
                name: "K".into(),
                bounds: (5e-6, 2e-5),
            },
            Parameter {
                name: "Kf".into(),
                bounds: (1e3, 3e3),
            },
        ],
        start: vec![1.25e-5, 2e3],
        objective: ResponseObjective {
            output: "Xm_dot".into(),
            desired: DesiredResponse::Table(vec![(0.0, 0.0), (0.01, 0.0), (0.06, v), (0.3, v)]),
            criterion: Criterion::Itae,
            ts: 0.3,
        },
        constraint: Some(limit),
        beta: 1e-9,
    }
}

/// The §9.5 servo surrogate.
pub(crate) fn servo() -> Problem {
    let (ts, points, tau, step) = (0.3, 601, 0.025, 8e-3);
    let desired = DesiredResponse::Table(
        (0..points)
            .map(|i| {
                let t = i as f64 * ts / (points - 1) as f64;
                (t, step * (1.0 - (1.0 + t / tau) * (-t / tau).exp()))
            })
            .collect(),
    );
    Problem {
        name: "servo",
        simulator: simulator("servo_surrogate.hbm"),
        base: RunInput::new(ts).with_points(points),
        parameters: vec![
            Parameter {
                name: "K1".into(),
                bounds: (0.01, 0.05),
            },
            Parameter {
                name: "K2".into(),
                bounds: (0.3e-3, 0.4e-3),
            },
        ],
        start: vec![0.03, 0.35e-3],
        objective: ResponseObjective {
            output: "xo".into(),
            desired,
            criterion: Criterion::Itae,
            ts,
        },
        constraint: None,
        beta: 30e-9,
    }
}

/// The four searches compared, all with β = `beta` and `seed`, otherwise their defaults: the
/// book's Complex, Complex-RF, Complex-RFP (2 candidates: the machine's cores), Nelder–Mead.
pub(crate) fn methods(beta: f64, seed: u64) -> Vec<Method> {
    let rf = ComplexRfConfig {
        beta,
        seed,
        ..ComplexRfConfig::default()
    };
    vec![
        Method::Complex(ComplexConfig {
            beta,
            seed,
            ..ComplexConfig::default()
        }),
        Method::ComplexRf(rf.clone()),
        Method::ComplexRfp(rf),
        Method::NelderMead(NelderMeadConfig {
            beta,
            seed,
            ..NelderMeadConfig::default()
        }),
    ]
}

/// One optimisation of `problem` by `method` (batches in parallel on rayon).
pub(crate) fn solve(problem: &Problem, method: &Method) -> (Outcome, Vec<HistoryEntry>) {
    optimize_response(
        &problem.simulator,
        &problem.base,
        &problem.parameters,
        &problem.start,
        &problem.objective,
        problem.constraint.as_deref(),
        method,
    )
    .unwrap_or_else(|e| panic!("{} by {}: {e}", problem.name, method.name()))
}
