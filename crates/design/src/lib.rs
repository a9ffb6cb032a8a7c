//! The design stage of hydrobond: it takes a reduced [`StateModel`](algebra::StateModel),
//! compiles it **once** into a [`Simulator`], and runs it any number of times, from any
//! thread, with parameters and initial values as run-time data. It gives each run as a
//! [`Simulation`]: plain serde data (times, columns with their SI units, rows, the solver's
//! statistics and events).
//!
//! It also holds [`CompiledRhs`], the one adapter from a [`codegen::CompiledModel`] to
//! [`solve::Rhs`] (events, stop times, the sparse Jacobian pattern, the fused Dormand–Prince
//! stages), which the benchmarks and the peer benchmarks use too, and connects `solve`'s
//! Dormand–Prince tableau to codegen's fused-stage compiler ([`fused_tableau`]).
//!
//! [`study`] defines parameter studies (a study file in TOML or the command line's `--vary`)
//! and expands them into points, each a [`RunInput`]: the sweeps of Ch. 9. It also reads
//! optimisation studies ([`OptimizationSpec`] → [`OptimizationStudy`]: the optimised parameters,
//! the objective, implicit constraints and the method). The sweep runner, the Ch. 9 error
//! criteria and the searches of [`optimize`] (Box's Complex, Complex-RF and Complex-RFP,
//! Nelder–Mead, golden section, behind one ask–tell [`Search`] trait and chosen by [`Method`])
//! build on the [`Simulator`] and on it.
//!
//! # Example
//!
//! ```
//! use design::{RunInput, Simulator, SimulatorConfig};
//! # fn state_model() -> algebra::StateModel {
//! #     let text = "param R = 2\nparam Cv = 0.5\nSe Ps effort = 1\nR Rl Pr = R*Q\nC Cl C = Cv\n\
//! #         bond Ps -> 1:J [b1: P / Q] -> Rl [b2: Pr / Q]\nbond J -> Cl [b3: Pc / Q]\n";
//! #     let graph = model::build_source("lag.hbm", text).unwrap();
//! #     let causal = causality::assign(&graph);
//! #     algebra::reduce(&algebra::derive(&graph, &causal).unwrap()).unwrap()
//! # }
//! // An RC lag: dPc/dt = (1 − Pc)/(R·C), time constant R·C = 1 s.
//! let simulator = Simulator::new(&state_model(), &SimulatorConfig::default())?;
//! let slow = simulator.run(&RunInput::new(1.0).with_parameter("R", 4.0))?;
//! let fast = simulator.run(&RunInput::new(1.0).with_initial("Pc", 0.5))?;
//! let last = |sim: &design::Simulation| sim.column("Pc").and_then(|c| c.last().copied());
//! let (slow, fast) = (last(&slow).unwrap(), last(&fast).unwrap());
//! assert!((slow - (1.0 - (-0.5f64).exp())).abs() < 1e-6); // τ = 2 s
//! assert!((fast - (1.0 - 0.5 * (-1.0f64).exp())).abs() < 1e-6); // from 0.5, τ = 1 s
//! # Ok::<(), design::SimulateError>(())
//! ```
//!
//! # Crate features
//! None.

#![deny(missing_docs)]

mod criteria;
mod error;
mod metrics;
pub mod optimize;
mod rhs;
mod simulation;
mod simulator;
pub mod study;
mod summary;
mod sweep;

pub use criteria::{CriteriaError, Criterion, DesiredResponse, criterion_value};
pub use error::SimulateError;
pub use metrics::{MetricUnit, MetricsConfig, MetricsError, ResponseMetrics, response_metrics};
pub use optimize::{
    Ask, Complex, ComplexConfig, ComplexError, ComplexOutcome, ComplexRf, ComplexRfConfig,
    Evaluation, GoldenSection, GoldenSectionConfig, HistoryEntry, Method, NelderMead,
    NelderMeadConfig, Outcome, Rejection, Search, SearchError, Stage, Termination, Vertex,
};
pub use rhs::{CompiledRhs, FUSE_AFTER_CALLS, fused_tableau};
pub use simulation::{Column, Simulation};
pub use simulator::{RTOL_RANGE, RunInput, SimulationConfig, Simulator, SimulatorConfig};
pub use study::{
    Axis, AxisValues, Bounds, CliStudy, DEFAULT_MAX_POINTS, Design, Feature, Fingerprint,
    ImplicitConstraint, Located, Location, OptimizationSpec, OptimizationStudy, Point, Position,
    Sample, SampleMethod, SolverKind, Spread, Steps, Study, StudyAxis, StudyError, StudyErrorKind,
    StudySpec, Target, Value,
};
pub use summary::SummaryLayout;
pub use sweep::{
    SweepError, SweepObserver, SweepOptions, SweepOutcome, Unobserved, run_points, run_study,
};
