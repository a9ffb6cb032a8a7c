//! A parameter sweep in both libraries (issue 9): the (K, Kf) grid of `benches/sweep.rs` in
//! the main workspace, 0–0.5 s, rtol 1e-6, atol 1e-9, 501 output times, summary only.
//!
//! - hydrobond: `design::run_points` on one `design::Simulator` (compiled once, default
//!   configuration as the CLI has it), each point reduced on its worker thread to its
//!   `design::SummaryLayout` row, as `hydrobond sweep … --out file` does.
//! - diffsol: Tsit45 with the stop times (as [`Method::DiffsolTsit45Stops`](crate::Method)),
//!   point by point under rayon on a pool of the same number of threads, driving **the same
//!   compiled RHS** (the simulator's own `CompiledModel`) through the closure API. Each worker
//!   thread builds its diffsol problem once (rayon's `map_init`); per point it runs the
//!   compiled prelude for the point's parameters, sets them with `set_params`, takes the
//!   model's initial state and stop times, creates the solver (`problem.tsit45()`, which
//!   includes diffsol's initial-step selection), solves the pieces between the stop times with
//!   `solve_dense`, and builds the same summary row from its states (the same
//!   `design::response_metrics` of the two states, formatted as `SummaryLayout::row` formats
//!   them).
//!
//! hydrobond does more per point than diffsol here: `Simulator::run` also evaluates the
//! model's 10 output variables at the 501 output times (diffsol's row only needs the two
//! states), and `run_points` hands results over chunk by chunk (256 points) in point order,
//! where the diffsol side simply collects.

use std::cell::RefCell;
use std::fmt::Write as _;
use std::rc::Rc;

use design::{
    CliStudy, MetricsConfig, ResponseMetrics, Simulator, SimulatorConfig, Study, SummaryLayout,
    SweepOptions, Unobserved, response_metrics, run_points,
};
use diffsol::{
    DenseMatrix, MatrixCommon, NalgebraMat, NalgebraVec, OdeBuilder, OdeEquations, OdeSolverMethod,
    OdeSolverStopReason, Vector,
};
use rayon::prelude::*;

use crate::{Equations, Jit};

/// Points of the study.
pub const FULL: usize = 10_000;
/// The study's tolerances.
pub const RTOL: f64 = 1e-6;
/// The study's tolerances.
pub const ATOL: f64 = 1e-9;

/// The (K, Kf) study of `hydrobond sweep examples/valve_cylinder_load.hbm --t-end 0.5 s
/// --vary "K=5e-6..2e-5 m^2/s/Pa^0.5:100" --vary "Kf=0.5..3 kN*s/m:100"` (100 × 100, `K` the
/// slow axis), exactly as the main workspace's `benches/sweep.rs` builds it.
pub fn study(state: &algebra::StateModel) -> Study {
    let cli = CliStudy {
        model: "examples/valve_cylinder_load.hbm".into(),
        t_end: "0.5 s".into(),
        rtol: Some(RTOL),
        atol: Some(ATOL),
        vary: vec![
            "K=5e-6..2e-5 m^2/s/Pa^0.5:100".into(),
            "Kf=0.5..3 kN*s/m:100".into(),
        ],
        ..CliStudy::default()
    };
    let study = cli
        .to_spec()
        .expect("the study parses")
        .resolve(state)
        .expect("the study fits the model");
    assert_eq!(study.len(), FULL);
    study
}

/// The compiled model with its study and summary layout.
pub struct SweepSetup {
    /// Compiled once; its `CompiledModel` is also what diffsol drives.
    pub simulator: Simulator,
    /// The (K, Kf) grid.
    pub study: Study,
    /// The summary's columns (the two states' metrics).
    pub layout: SummaryLayout,
    /// The same model compiled with only the two states as outputs
    /// (`ModelConfig::outputs`): what a run computes on the grid is then just what the
    /// summary reads.
    pub states_only: Simulator,
    /// Its layout (the same columns).
    pub states_only_layout: SummaryLayout,
    /// Column of each state in a `Simulation` (diffsol's row reads the states directly).
    n_states: usize,
    /// Index in the user parameters of each axis's parameter.
    axis_parameters: Vec<usize>,
}

/// What a sweep gave: the rows' bytes and how many points failed, plus, from a checking run,
/// the rows themselves and the RHS evaluations.
#[derive(Debug, Default)]
pub struct SweepResult {
    /// Bytes of all summary rows.
    pub bytes: usize,
    /// Points that failed.
    pub failed: usize,
    /// RHS evaluations over all points (counted by the checking runs only; 0 otherwise).
    pub rhs_calls: u64,
    /// The rows (kept by the checking runs only).
    pub rows: Vec<String>,
}

impl SweepSetup {
    /// Parse, derive, reduce and compile `examples/valve_cylinder_load.hbm`; the study.
    pub fn new() -> Self {
        let graph =
            model::build_source("valve_cylinder_load.hbm", crate::MODEL).expect("model parses");
        let causal = causality::assign(&graph);
        let set = algebra::derive(&graph, &causal).expect("model derives");
        let state = algebra::reduce(&set).expect("model reduces");
        let simulator =
            Simulator::new(&state, &SimulatorConfig::default()).expect("model compiles");
        let study = study(&state);
        let axes = layout_axes(&study);
        let outputs: Vec<String> = state.states.iter().map(|s| s.name.clone()).collect();
        let layout = SummaryLayout::new(&simulator, axes, &outputs, MetricsConfig::default())
            .expect("the states are outputs");
        let states_only = Simulator::new(
            &state,
            &SimulatorConfig {
                model: codegen::ModelConfig {
                    outputs: Some(outputs.clone()),
                    ..codegen::ModelConfig::default()
                },
                ..SimulatorConfig::default()
            },
        )
        .expect("model compiles");
        let states_only_layout = SummaryLayout::new(
            &states_only,
            layout_axes(&study),
            &outputs,
            MetricsConfig::default(),
        )
        .expect("the states are outputs");
        assert_eq!(states_only_layout.header(), layout.header());
        let model = simulator.model();
        let axis_parameters = study
            .axes()
            .iter()
            .map(|a| {
                let i = model.parameter_index(a.target.name()).expect("a parameter");
                assert!(i < model.n_user_parameters());
                i
            })
            .collect();
        SweepSetup {
            n_states: model.n_states(),
            simulator,
            study,
            layout,
            states_only,
            states_only_layout,
            axis_parameters,
        }
    }

    /// hydrobond: `run_points` over `indices` on `threads` threads, summary rows only
    /// (`states_only`: on the simulator that computes only the two states on the grid).
    pub fn hydrobond(
        &self,
        indices: &[usize],
        threads: usize,
        states_only: bool,
        keep: bool,
    ) -> SweepResult {
        let study = &self.study;
        let (simulator, layout) = if states_only {
            (&self.states_only, &self.states_only_layout)
        } else {
            (&self.simulator, &self.layout)
        };
        let mut result = SweepResult::default();
        let outcome = run_points(
            simulator,
            indices,
            |k| study.point(k).expect("a point of the study").run,
            |k, _run, sim| {
                let calls = sim.as_ref().map_or(0, |s| s.trajectory.stats.rhs_calls);
                let values = study.point(k).map(|p| p.values).unwrap_or_default();
                let (row, ok) = layout.row(k, &values, &sim);
                ((row, calls), ok)
            },
            |_k, (row, calls): (String, u64)| {
                result.bytes += std::hint::black_box(&row).len();
                if keep {
                    result.rhs_calls += calls;
                    result.rows.push(row);
                }
                Ok::<(), std::convert::Infallible>(())
            },
            &SweepOptions {
                threads: Some(threads),
                ..SweepOptions::default()
            },
            &Unobserved,
        )
        .expect("the sweep runs");
        assert_eq!(outcome.completed, indices.len());
        result.failed = outcome.failed;
        result
    }

    /// diffsol Tsit45 with the stop times, point by point on `pool`, on the simulator's
    /// compiled model; the same summary rows.
    pub fn diffsol(&self, pool: &rayon::ThreadPool, indices: &[usize], keep: bool) -> SweepResult {
        let model = self.simulator.model();
        let study = &self.study;
        let n = self.n_states;
        let grid = solve::uniform_grid(0.0, crate::T_END, crate::POINTS);
        let grid = grid.as_slice();
        let metrics = MetricsConfig::default();
        let rows: Vec<(String, u64, bool)> = pool.install(|| {
            indices
                .par_iter()
                .map_init(
                    || {
                        // Once per rayon job on this thread: the wrapper with its workspace
                        // and counter, and the problem whose closures call it.
                        let jit = Rc::new(Jit::new(model));
                        let x0 = Rc::new(RefCell::new(vec![0.0; n]));
                        let (f, jv, init) = (jit.clone(), jit.clone(), x0.clone());
                        let problem = OdeBuilder::<NalgebraMat<f64>>::new()
                            .rtol(RTOL)
                            .atol([ATOL])
                            .p(vec![0.0; model.parameter_names().len()])
                            .rhs_implicit(
                                move |x: &[f64], p: &[f64], t: f64, y: &mut [f64]| {
                                    f.rhs(t, x, p, y)
                                },
                                move |x: &[f64], p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
                                    let mut j = [0.0; 4];
                                    jv.jacobian(t, x, p, &mut j);
                                    y[0] = j[0] * v[0] + j[1] * v[1];
                                    y[1] = j[2] * v[0] + j[3] * v[1];
                                },
                            )
                            .init(
                                move |_p: &[f64], _t: f64, y: &mut [f64]| {
                                    y.copy_from_slice(&init.borrow())
                                },
                                n,
                            );
                        let mut problem = problem.build().expect("diffsol problem builds");
                        problem.ode_options.max_number_timesteps = 10_000_000;
                        let buffers = (
                            vec![0.0; model.n_user_parameters()],
                            vec![0.0; model.parameter_names().len()],
                            vec![0.0; model.n_stop_times()],
                            model.workspace(),
                        );
                        (problem, jit, x0, buffers)
                    },
                    |(problem, jit, x0, (p_user, p_all, stops, ws)), &k| {
                        let point = study.point(k).expect("a point of the study");
                        // The point's parameters, the prelude, the initial state, the stops.
                        p_user.copy_from_slice(model.default_parameters());
                        for (&i, &v) in self.axis_parameters.iter().zip(&point.values) {
                            p_user[i] = v;
                        }
                        model.prelude(p_user, p_all, ws).expect("prelude");
                        model
                            .initial_state(p_all, &mut x0.borrow_mut(), ws)
                            .expect("initial state");
                        model.stop_times(p_all, stops, ws).expect("stop times");
                        let ctx = *problem.context();
                        problem
                            .eqn_mut()
                            .set_params(&NalgebraVec::from_slice(p_all, ctx));
                        let before = jit.counters().rhs.get();
                        // Tsit45, one `solve_dense` per piece between stop times.
                        let mut states = Vec::with_capacity(grid.len() * n);
                        let solved = (|| -> Result<(), String> {
                            let mut s = problem.tsit45().map_err(|e| e.to_string())?;
                            let mut from = 0;
                            // The pieces end at the stop times (grid times here, as in
                            // `Method::DiffsolTsit45Stops`) and at the end.
                            let ends = stops
                                .iter()
                                .map(|&stop| {
                                    grid.iter()
                                        .position(|&t| (t - stop).abs() < 1e-12)
                                        .expect("the stop times are grid times")
                                })
                                .chain([grid.len() - 1]);
                            for end in ends {
                                let (piece, stop) = s
                                    .solve_dense(&grid[from..=end])
                                    .map_err(|e| e.to_string())?;
                                if !matches!(stop, OdeSolverStopReason::TstopReached) {
                                    return Err(format!("stopped early: {stop:?}"));
                                }
                                for j in usize::from(from > 0)..piece.ncols() {
                                    for i in 0..n {
                                        states.push(piece.get_index(i, j));
                                    }
                                }
                                from = end;
                            }
                            Ok(())
                        })();
                        let calls = jit.counters().rhs.get() - before;
                        let (row, ok) =
                            summary_row(k, &point.values, grid, &states, n, solved, &metrics);
                        (row, calls, ok)
                    },
                )
                .collect()
        });
        let mut result = SweepResult::default();
        for (row, calls, ok) in rows {
            result.bytes += std::hint::black_box(&row).len();
            result.failed += usize::from(!ok);
            if keep {
                result.rhs_calls += calls;
                result.rows.push(row);
            }
        }
        result
    }
}

impl Default for SweepSetup {
    fn default() -> Self {
        Self::new()
    }
}

/// The summary's axis columns: each axis's name and SI unit.
fn layout_axes(study: &Study) -> Vec<(String, String)> {
    study
        .axes()
        .iter()
        .map(|a| (a.target.name().to_string(), a.unit()))
        .collect()
}

/// The row `SummaryLayout::row` writes, from states on the grid (row-major, `n` per time):
/// point, axis values, `ok`, then each state's [`ResponseMetrics`], then an empty error; or
/// `failed`, empty metrics and the error.
fn summary_row(
    k: usize,
    values: &[f64],
    grid: &[f64],
    states: &[f64],
    n: usize,
    solved: Result<(), String>,
    metrics: &MetricsConfig,
) -> (String, bool) {
    let mut out = k.to_string();
    for v in values {
        let _ = write!(out, ",{v}");
    }
    let all: Result<Vec<ResponseMetrics>, String> = solved.and_then(|()| {
        (0..n)
            .map(|i| {
                let column: Vec<f64> = states.chunks_exact(n).map(|r| r[i]).collect();
                response_metrics(grid, &column, metrics).map_err(|e| e.to_string())
            })
            .collect()
    });
    match all {
        Ok(all) => {
            out.push_str(",ok");
            for m in &all {
                for v in m.values() {
                    out.push(',');
                    if let Some(v) = v {
                        let _ = write!(out, "{v}");
                    }
                }
            }
            out.push_str(",\n");
            (out, true)
        }
        Err(message) => {
            out.push_str(",failed");
            out.push_str(&",".repeat(n * ResponseMetrics::NAMES.len()));
            let _ = writeln!(out, ",\"{}\"", message.replace('"', "'"));
            (out, false)
        }
    }
}
