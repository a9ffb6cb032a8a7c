//! [`Simulator`]: a state model compiled once and run many times.

use crate::error::SimulateError;
use crate::rhs::{CompiledRhs, FUSE_AFTER_CALLS, fused_tableau};
use crate::simulation::{Column, Simulation};
use algebra::{StateKind, StateModel, VariableKind};
use codegen::{Backend, CompiledModel, ModelConfig, Workspace};
use expr::units::Dimension;
use serde::{Deserialize, Serialize};
use solve::Solver;
use std::collections::BTreeMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// How a [`Simulator`] compiles its model: fixed for all its runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulatorConfig {
    /// Back end (JIT or the reference interpreter), the outputs to compute, divisions kept or
    /// not. Its `fused_stages` is set by the simulator (from `fuse_after`).
    pub model: ModelConfig,
    /// After how many right-hand-side evaluations of the model, counted over all its runs,
    /// Dormand–Prince switches to the compiled model's fused stages (default
    /// [`FUSE_AFTER_CALLS`]; `None`: never; `Some(0)`: from the first step). The results are
    /// the same bit for bit; only the time changes.
    pub fuse_after: Option<u64>,
}

impl Default for SimulatorConfig {
    fn default() -> Self {
        SimulatorConfig {
            model: ModelConfig::default(),
            fuse_after: Some(FUSE_AFTER_CALLS),
        }
    }
}

impl SimulatorConfig {
    /// The default configuration with this back end.
    pub fn with_backend(backend: Backend) -> Self {
        SimulatorConfig {
            model: ModelConfig::with_backend(backend),
            ..SimulatorConfig::default()
        }
    }
}

/// One run: the time span and output grid, the solver, and the parameters and initial values
/// that differ from the model's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInput {
    /// The end time, in seconds (the start is 0).
    pub t_end: f64,
    /// The number of output points on the uniform grid from 0 to `t_end` (at least 2).
    pub points: usize,
    /// The integration method.
    pub solver: Solver,
    /// Tolerances and step limits.
    pub solve: solve::Config,
    /// Parameter values overriding the model's defaults, by name, in SI units. Derived
    /// parameters and initial values that are expressions of parameters follow them.
    pub parameters: BTreeMap<String, f64>,
    /// Initial values by state name, in SI units, overriding the model's `init`s.
    pub initial: BTreeMap<String, f64>,
}

impl RunInput {
    /// A run to `t_end` seconds with 501 output points, Dormand–Prince at the default
    /// tolerances, the model's parameters and initial values.
    pub fn new(t_end: f64) -> Self {
        RunInput {
            t_end,
            points: 501,
            solver: Solver::Dopri5,
            solve: solve::Config::default(),
            parameters: BTreeMap::new(),
            initial: BTreeMap::new(),
        }
    }

    /// The same run with parameter `name` set to `value` (SI).
    #[must_use]
    pub fn with_parameter(mut self, name: &str, value: f64) -> Self {
        self.parameters.insert(name.to_string(), value);
        self
    }

    /// The same run with state `name` starting at `value` (SI).
    #[must_use]
    pub fn with_initial(mut self, name: &str, value: f64) -> Self {
        self.initial.insert(name.to_string(), value);
        self
    }

    /// The same run with `points` output points.
    #[must_use]
    pub fn with_points(mut self, points: usize) -> Self {
        self.points = points;
        self
    }

    /// The same run with another integration method.
    #[must_use]
    pub fn with_solver(mut self, solver: Solver) -> Self {
        self.solver = solver;
        self
    }

    fn check(&self) -> Result<(), SimulateError> {
        if !(self.t_end > 0.0 && self.t_end.is_finite()) {
            return Err(SimulateError::Config(format!(
                "the end time must be positive and finite, not {}",
                self.t_end
            )));
        }
        if self.points < 2 {
            return Err(SimulateError::Config(
                "at least 2 output points are needed".into(),
            ));
        }
        self.check_solver()?;
        let values = self.parameters.iter().map(|(n, v)| ("parameter", n, *v));
        let values = values.chain(self.initial.iter().map(|(n, v)| ("initial value", n, *v)));
        for (what, name, value) in values {
            if !value.is_finite() {
                return Err(SimulateError::NotFinite {
                    what,
                    name: name.clone(),
                    value,
                });
            }
        }
        Ok(())
    }
}

impl RunInput {
    /// The tolerances inside [`RTOL_RANGE`] and non-negative; RK4's step positive, finite and
    /// within the step budget. Checked for every method: a tolerance the method ignores is
    /// still a mistake worth naming.
    fn check_solver(&self) -> Result<(), SimulateError> {
        let config = |why: String| Err(SimulateError::Config(why));
        fn values(t: &solve::Tolerance) -> &[f64] {
            match t {
                solve::Tolerance::Scalar(v) => std::slice::from_ref(v),
                solve::Tolerance::PerState(v) => v,
            }
        }
        let (low, high) = RTOL_RANGE;
        if let Some(rtol) = values(&self.solve.rtol)
            .iter()
            .copied()
            .find(|v| !(*v >= low && *v <= high))
        {
            return config(format!(
                "rtol = {rtol:e} is outside the sensible range [{low:e}, {high}]: below it the \
                 error test asks for more than double precision gives, above it there is no \
                 error control"
            ));
        }
        if let Some(atol) = values(&self.solve.atol)
            .iter()
            .copied()
            .find(|v| !(v.is_finite() && *v >= 0.0))
        {
            return config(format!(
                "atol = {atol}: the absolute tolerance must be finite and at least 0 (in the \
                 states' SI units)"
            ));
        }
        if let Solver::Rk4 { dt } = self.solver {
            if !(dt.is_finite() && dt > 0.0) {
                return config(format!(
                    "the RK4 step dt = {dt} s must be positive and finite"
                ));
            }
            let steps = (self.t_end / dt).ceil();
            if steps > self.solve.max_steps as f64 {
                return config(format!(
                    "RK4 at dt = {dt:e} s needs {steps:e} steps to reach {} s, more than the \
                     budget of {} steps; take a larger dt",
                    self.t_end, self.solve.max_steps
                ));
            }
        }
        Ok(())
    }
}

/// The relative tolerances a run accepts: from 10⁻¹³ (a few hundred ulps, about what double
/// precision can resolve over a run) to 0.1 (beyond which an adaptive method controls nothing).
pub const RTOL_RANGE: (f64, f64) = (1e-13, 0.1);

/// A one-shot simulation's settings: a [`SimulatorConfig`] and a [`RunInput`] in one (what the
/// CLI's `simulate` takes).
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationConfig {
    /// The end time, in seconds (the start is 0).
    pub t_end: f64,
    /// The number of output points on the uniform grid from 0 to `t_end` (at least 2).
    pub points: usize,
    /// The integration method.
    pub solver: Solver,
    /// Tolerances and step limits.
    pub solve: solve::Config,
    /// Parameter values overriding the model's defaults, by name, in SI units.
    pub parameters: BTreeMap<String, f64>,
    /// Initial values by state name, in SI units, overriding the model's `init`s.
    pub initial: BTreeMap<String, f64>,
    /// JIT (default) or the reference interpreter.
    pub backend: Backend,
    /// See [`SimulatorConfig::fuse_after`].
    pub fuse_after: Option<u64>,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        let run = RunInput::new(1.0);
        SimulationConfig {
            t_end: run.t_end,
            points: run.points,
            solver: run.solver,
            solve: run.solve,
            parameters: run.parameters,
            initial: run.initial,
            backend: Backend::Jit,
            fuse_after: Some(FUSE_AFTER_CALLS),
        }
    }
}

impl SimulationConfig {
    /// The compile-time half.
    pub fn simulator_config(&self) -> SimulatorConfig {
        SimulatorConfig {
            fuse_after: self.fuse_after,
            ..SimulatorConfig::with_backend(self.backend)
        }
    }

    /// The run-time half.
    pub fn run_input(&self) -> RunInput {
        RunInput {
            t_end: self.t_end,
            points: self.points,
            solver: self.solver,
            solve: self.solve.clone(),
            parameters: self.parameters.clone(),
            initial: self.initial.clone(),
        }
    }
}

/// A state model compiled once (JIT or interpreter) and run any number of times, from any
/// thread, with parameters and initial values as run-time data.
///
/// A run compiles nothing and allocates nothing that grows with the number of integration
/// steps: its work buffers (the compiled model's [`Workspace`], the parameter and state
/// vectors) are taken from a pool of the simulator and given back after the run, one set per
/// thread running at once; each run starts them afresh (the Newton warm start is reset), so
/// run `k` gives bit for bit what a fresh simulator's first run gives with the same input.
/// What a run does allocate is its output and the integrator's work vectors (once per run).
#[derive(Debug)]
pub struct Simulator {
    model: CompiledModel,
    columns: Vec<Column>,
    /// Every variable of the model and its kind, for the hint when an initial value names one
    /// that is not a state.
    variables: Vec<(String, VariableKind)>,
    pool: Mutex<Vec<RunBuffers>>,
    fuse_after: Option<u64>,
    /// Right-hand-side evaluations over all runs (for the fused-stages policy).
    calls: AtomicU64,
    runs: AtomicU64,
}

const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<Simulator>();
};

/// The work buffers of one run.
#[derive(Debug)]
struct RunBuffers {
    workspace: Workspace,
    p_user: Vec<f64>,
    p_all: Vec<f64>,
    x0: Vec<f64>,
}

impl Simulator {
    /// Compile `model`.
    ///
    /// # Errors
    /// [`SimulateError::Compile`] when the model does not compile (see
    /// [`CompiledModel::new`]).
    pub fn new(model: &StateModel, config: &SimulatorConfig) -> Result<Simulator, SimulateError> {
        let mut model_config = config.model.clone();
        model_config.fused_stages = config.fuse_after.map(|_| fused_tableau());
        let compiled = CompiledModel::new(model, &model_config)?;
        let columns = compiled
            .output_names()
            .iter()
            .map(|name| Column {
                name: name.clone(),
                unit: unit_of(model, name),
            })
            .collect();
        Ok(Simulator {
            columns,
            variables: model
                .outputs
                .iter()
                .map(|o| (o.name.clone(), o.kind))
                .collect(),
            pool: Mutex::new(Vec::new()),
            fuse_after: config.fuse_after,
            calls: AtomicU64::new(0),
            runs: AtomicU64::new(0),
            model: compiled,
        })
    }

    /// The compiled model.
    pub fn model(&self) -> &CompiledModel {
        &self.model
    }

    /// The columns every run gives, with their units.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// Runs made so far (successful or not).
    pub fn runs(&self) -> u64 {
        self.runs.load(Ordering::Relaxed)
    }

    /// Integrate once with `input`.
    ///
    /// # Errors
    /// An unknown parameter or state name, a non-finite value, unusable settings
    /// ([`SimulateError::Config`]: an end time that is not positive, fewer than 2 points, an
    /// `rtol` outside [`RTOL_RANGE`], a negative `atol`, an RK4 step that is not positive or
    /// needs more steps than `max_steps`), a failure of the compiled model's prelude or
    /// initial values, or the integrator's failure (which names the state and the time).
    pub fn run(&self, input: &RunInput) -> Result<Simulation, SimulateError> {
        self.runs.fetch_add(1, Ordering::Relaxed);
        input.check()?;
        let mut buffers = self.take_buffers();
        let result = self.run_with(&mut buffers, input);
        self.give_back(buffers);
        result
    }

    fn take_buffers(&self) -> RunBuffers {
        let taken = self.pool.lock().ok().and_then(|mut pool| pool.pop());
        taken.unwrap_or_else(|| RunBuffers {
            workspace: self.model.workspace(),
            p_user: vec![0.0; self.model.n_user_parameters()],
            p_all: vec![0.0; self.model.parameter_names().len()],
            x0: vec![0.0; self.model.n_states()],
        })
    }

    fn give_back(&self, buffers: RunBuffers) {
        // A poisoned pool only costs the next run a fresh set of buffers.
        if let Ok(mut pool) = self.pool.lock() {
            pool.push(buffers);
        }
    }

    fn run_with(
        &self,
        buffers: &mut RunBuffers,
        input: &RunInput,
    ) -> Result<Simulation, SimulateError> {
        let model = &self.model;
        let RunBuffers {
            workspace,
            p_user,
            p_all,
            x0,
        } = buffers;
        model.reset(workspace).map_err(SimulateError::Evaluate)?;
        self.parameters(&input.parameters, p_user)?;
        model
            .prelude(p_user, p_all, workspace)
            .map_err(SimulateError::Evaluate)?;
        self.initial_state(&input.initial, p_all, x0, workspace)?;
        let rhs = CompiledRhs::new(model, p_all, workspace)
            .with_fused_stages_after(self.fuse_after, self.calls.load(Ordering::Relaxed));
        let grid = solve::uniform_grid(0.0, input.t_end, input.points);
        let solved = solve::solve(&rhs, x0, &grid, input.solver, &input.solve);
        self.calls.fetch_add(rhs.calls(), Ordering::Relaxed);
        let trajectory = solved?;
        let m = self.columns.len();
        let mut values = vec![0.0; trajectory.times.len() * m];
        for ((&t, x), y) in trajectory
            .times
            .iter()
            .zip(trajectory.rows())
            .zip(values.chunks_exact_mut(m.max(1)))
        {
            rhs.outputs(t, x, y).map_err(SimulateError::Evaluate)?;
            if let Some((i, &value)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(SimulateError::NonFiniteOutput {
                    name: self.columns[i].name.clone(),
                    t,
                    value,
                });
            }
        }
        Ok(Simulation {
            times: trajectory.times.clone(),
            columns: self.columns.clone(),
            values,
            event_origins: model.event_origins().to_vec(),
            trajectory,
        })
    }

    /// The user parameters: the model's defaults with `overrides`.
    fn parameters(
        &self,
        overrides: &BTreeMap<String, f64>,
        p_user: &mut [f64],
    ) -> Result<(), SimulateError> {
        let model = &self.model;
        let n_user = model.n_user_parameters();
        p_user.copy_from_slice(model.default_parameters());
        for (name, &value) in overrides {
            match model.parameter_index(name) {
                Some(i) if i < n_user => p_user[i] = value,
                found => {
                    let user = &model.parameter_names()[..n_user];
                    let hint = if found.is_some() {
                        " (it is derived from other parameters; set those instead)".to_string()
                    } else {
                        expr::suggest::did_you_mean(&expr::suggest::suggest(
                            name,
                            user.iter().map(String::as_str),
                        ))
                    };
                    return Err(SimulateError::UnknownParameter {
                        name: name.clone(),
                        hint,
                        known: user.join(", "),
                    });
                }
            }
        }
        Ok(())
    }

    /// The initial state: the model's initial values (expressions of the parameters) with
    /// `overrides`.
    fn initial_state(
        &self,
        overrides: &BTreeMap<String, f64>,
        p_all: &[f64],
        x0: &mut [f64],
        workspace: &mut Workspace,
    ) -> Result<(), SimulateError> {
        let model = &self.model;
        model_initial_state(model, p_all, x0, workspace)?;
        for (name, &value) in overrides {
            let Some(i) = model.state_names().iter().position(|s| s == name) else {
                return Err(self.not_a_state(name));
            };
            x0[i] = value;
        }
        let names = model.state_names();
        if let Some((i, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SimulateError::NotFinite {
                what: "initial value",
                name: names[i].clone(),
                value,
            });
        }
        Ok(())
    }

    fn not_a_state(&self, name: &str) -> SimulateError {
        let states = self.model.state_names();
        let hint = match self.variables.iter().find(|(n, _)| n == name) {
            Some((_, kind)) => format!(
                ": it is {} of the model, set by the states through the equations",
                match kind {
                    VariableKind::Effort => "an effort",
                    VariableKind::Flow => "a flow",
                    VariableKind::Displacement => "a displacement",
                    VariableKind::Momentum => "a momentum",
                }
            ),
            None => expr::suggest::did_you_mean(&expr::suggest::suggest(
                name,
                states.iter().map(String::as_str),
            )),
        };
        SimulateError::NotAState {
            name: name.to_string(),
            hint,
            states: states.join(", "),
        }
    }
}

/// The model's own initial state: its `init`s, expressions of the parameters, evaluated with
/// this run's parameters (0 for a state without one).
fn model_initial_state(
    model: &CompiledModel,
    p_all: &[f64],
    x0: &mut [f64],
    workspace: &mut Workspace,
) -> Result<(), SimulateError> {
    model
        .initial_state(p_all, x0, workspace)
        .map_err(SimulateError::Evaluate)
}

/// The SI unit of variable `name` (an output of the model or one of its inputs), empty when
/// the model's units do not tell it, in the name people read: an effort of J is a torque,
/// `N·m`, and a flow of s^-1 an angular speed, `rad/s` (SI writes both without the radian,
/// which makes them look like an energy and a frequency).
fn unit_of(model: &StateModel, name: &str) -> String {
    let output = model.outputs.iter().find(|o| o.name == name);
    let state = || model.states.iter().find(|s| s.name == name);
    let (dimension, kind) = match (output, state()) {
        (Some(o), _) => (o.dimension, Some(o.kind)),
        (None, Some(s)) => (
            s.dimension,
            match s.kind {
                StateKind::CapacitorEffort => Some(VariableKind::Effort),
                StateKind::InertiaFlow => Some(VariableKind::Flow),
                _ => None,
            },
        ),
        (None, None) => (None, None),
    };
    let Some(dimension) = dimension else {
        return String::new();
    };
    readable_unit(dimension, kind)
}

/// `dimension` as a unit symbol, with the rotational names for a torque and an angular speed.
fn readable_unit(dimension: Dimension, kind: Option<VariableKind>) -> String {
    match kind {
        Some(VariableKind::Effort) if dimension == Dimension::ENERGY => "N·m".to_string(),
        Some(VariableKind::Flow) if dimension == Dimension::FREQUENCY => "rad/s".to_string(),
        _ => dimension.to_string(),
    }
}
