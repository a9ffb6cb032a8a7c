//! One simulation: a derived model compiled (JIT or interpreter), integrated by `solve`, its
//! outputs evaluated on the output grid, with unit-bearing column names.
//!
//! This is glue between the stages (`codegen` gives the callable model, `solve` integrates any
//! `Rhs`); sweeps and optimisation will build on it in the `design` crate.

use crate::Derived;
use codegen::{Backend, CompiledModel, ModelConfig, Workspace};
use solve::{EventAction, EventSpec, Rhs, RhsError, Solver};
use std::cell::RefCell;
use std::collections::BTreeMap;

/// What to simulate and how.
#[derive(Debug, Clone)]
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
    /// JIT (default) or the reference interpreter.
    pub backend: Backend,
    /// After how many RHS evaluations Dormand–Prince switches to the compiled model's fused
    /// stages (default [`FUSE_AFTER_CALLS`]; `None`: never; `Some(0)`: from the first step).
    /// The results are the same bit for bit; only the time changes.
    pub fuse_after: Option<u64>,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        SimulationConfig {
            t_end: 1.0,
            points: 501,
            solver: Solver::Dopri5,
            solve: solve::Config::default(),
            parameters: BTreeMap::new(),
            backend: Backend::Jit,
            fuse_after: Some(FUSE_AFTER_CALLS),
        }
    }
}

/// One column of a simulation result.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Column {
    /// The variable's name.
    pub name: String,
    /// Its SI unit (`Pa`, `m·s^-1`), empty when the model's units do not tell it.
    pub unit: String,
}

/// A simulation's outputs on the time grid.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// The output times, in seconds.
    pub times: Vec<f64>,
    /// The columns after time: every variable of the model.
    pub columns: Vec<Column>,
    /// One row per time, one value per column.
    pub rows: Vec<Vec<f64>>,
    /// The integrator's trajectory of the states (with its statistics and events).
    pub trajectory: solve::Trajectory,
    /// The law behind each event function, by the index in `trajectory.events`.
    pub event_origins: Vec<String>,
}

/// Why a simulation failed.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// A parameter override names no parameter of the model.
    #[error("no parameter `{name}` in the model (parameters: {known})")]
    UnknownParameter {
        /// The name given.
        name: String,
        /// The model's parameters.
        known: String,
    },
    /// The configuration is unusable.
    #[error("{0}")]
    Config(String),
    /// Compiling the model failed.
    #[error("compiling the model: {0}")]
    Compile(#[from] codegen::CodegenError),
    /// The integration failed (it names the state and the time).
    #[error("{0}")]
    Solve(#[from] solve::SolveError),
}

/// The compiled model as a `solve::Rhs`: its parameters fixed, its work space owned.
struct ModelRhs<'m> {
    model: &'m CompiledModel,
    parameters: Vec<f64>,
    workspace: RefCell<Workspace>,
    autonomous: bool,
    /// RHS evaluations so far, and after how many to take the fused stages.
    calls: std::cell::Cell<u64>,
    fuse_after: Option<u64>,
}

/// Dormand–Prince takes the compiled model's fused stages (`CompiledModel::dopri5_stages`)
/// only after this many evaluations in one simulation. Their code compiles on first use, about
/// 1 ms for the valve–cylinder model (`cargo bench --bench rhs`, `state_model_to_jit` against
/// `state_model_to_jit_with_fused_stages`), and saves about 12 ns per evaluation
/// (`bench-peers/diffsol`: 66.3–67.1 µs against 53.9 µs for 2 002 evaluations), so it pays
/// after roughly 10⁵ evaluations; the results are the same bit for bit either way.
pub const FUSE_AFTER_CALLS: u64 = 100_000;

/// Whether the state model's right-hand side reads time: through `t` itself or an input.
fn is_autonomous(state: &algebra::StateModel) -> bool {
    let mut roots: Vec<expr::ExprId> = state.rhs.clone();
    roots.extend(
        state
            .implicit
            .iter()
            .flat_map(|b| b.residuals.iter().copied()),
    );
    let inputs: Vec<&str> = state.inputs.iter().map(|d| d.name.as_str()).collect();
    let reads = state.pool.free_vars_all(&roots);
    !reads.contains("t") && !inputs.iter().any(|name| reads.contains(*name))
}

fn rhs_error(e: codegen::CodegenError) -> RhsError {
    RhsError::new(e.to_string())
}

impl Rhs for ModelRhs<'_> {
    fn n_states(&self) -> usize {
        self.model.n_states()
    }

    fn eval(&self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), RhsError> {
        self.calls.set(self.calls.get() + 1);
        let mut ws = self.workspace.borrow_mut();
        self.model
            .rhs(t, x, &self.parameters, dxdt, &mut ws)
            .map_err(rhs_error)
    }

    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) -> Option<Result<(), RhsError>> {
        let mut ws = self.workspace.borrow_mut();
        Some(
            self.model
                .jacobian(t, x, &self.parameters, jac, &mut ws)
                .map_err(rhs_error),
        )
    }

    fn jacobian_pattern(&self) -> Option<&[(u32, u32)]> {
        Some(self.model.jacobian_pattern())
    }

    fn jacobian_values(
        &self,
        t: f64,
        x: &[f64],
        values: &mut [f64],
    ) -> Option<Result<(), RhsError>> {
        let mut ws = self.workspace.borrow_mut();
        Some(
            self.model
                .jacobian_values(t, x, &self.parameters, values, &mut ws)
                .map_err(rhs_error),
        )
    }

    fn is_autonomous(&self) -> bool {
        self.autonomous
    }

    fn n_events(&self) -> usize {
        self.model.n_events()
    }

    fn event_spec(&self, _index: usize) -> EventSpec {
        // A law switching branch is located and the integration restarts on the new branch.
        EventSpec::new(solve::Direction::Both, EventAction::Restart)
    }

    fn events(&self, t: f64, x: &[f64], g: &mut [f64]) -> Result<(), RhsError> {
        let mut ws = self.workspace.borrow_mut();
        self.model
            .events(t, x, &self.parameters, g, &mut ws)
            .map_err(rhs_error)
    }

    fn dopri5_stages(
        &self,
        times: (f64, f64, f64),
        x: &[f64],
        k1: &[f64],
        tolerances: (&[f64], &[f64]),
        out: &mut [f64],
    ) -> Option<Result<(), RhsError>> {
        // Not yet (or never): the fused code's compile would not pay for itself.
        if self.fuse_after.is_none_or(|after| self.calls.get() < after) {
            return None;
        }
        match self
            .model
            .dopri5_stages(times, x, k1, &self.parameters, tolerances, out)
        {
            Ok(true) => {
                self.calls.set(self.calls.get() + 6);
                Some(Ok(()))
            }
            Ok(false) => None,
            Err(e) => Some(Err(rhs_error(e))),
        }
    }

    fn stop_times(&self) -> Result<Vec<f64>, RhsError> {
        let mut times = vec![0.0; self.model.n_stop_times()];
        let mut ws = self.workspace.borrow_mut();
        self.model
            .stop_times(&self.parameters, &mut times, &mut ws)
            .map_err(rhs_error)?;
        Ok(times)
    }

    fn state_names(&self) -> Vec<String> {
        self.model.state_names().to_vec()
    }
}

/// Compile `derived`'s state model and simulate it.
pub fn simulate(derived: &Derived, config: &SimulationConfig) -> Result<Simulation, SimulateError> {
    if !(config.t_end > 0.0 && config.t_end.is_finite()) {
        return Err(SimulateError::Config(format!(
            "the end time must be positive and finite, not {}",
            config.t_end
        )));
    }
    if config.points < 2 {
        return Err(SimulateError::Config(
            "at least 2 output points are needed".into(),
        ));
    }
    let model = CompiledModel::new(&derived.state, &ModelConfig::with_backend(config.backend))?;
    let parameters = parameter_vector(&model, &config.parameters)?;
    let rhs = ModelRhs {
        model: &model,
        parameters,
        workspace: RefCell::new(model.workspace()),
        autonomous: is_autonomous(&derived.state),
        calls: std::cell::Cell::new(0),
        fuse_after: config.fuse_after,
    };
    let mut x0 = vec![0.0; model.n_states()];
    model.initial_state(&rhs.parameters, &mut x0, &mut rhs.workspace.borrow_mut())?;
    let grid = solve::uniform_grid(0.0, config.t_end, config.points);
    let trajectory = solve::solve(&rhs, &x0, &grid, config.solver, &config.solve)?;
    let units = derived.equations.dimensions();
    let columns = model
        .output_names()
        .iter()
        .map(|name| Column {
            name: name.clone(),
            unit: units.get(name).map(|d| d.to_string()).unwrap_or_default(),
        })
        .collect::<Vec<_>>();
    let mut rows = Vec::with_capacity(trajectory.times.len());
    let mut ws = rhs.workspace.borrow_mut();
    for (&t, x) in trajectory.times.iter().zip(trajectory.rows()) {
        let mut y = vec![0.0; columns.len()];
        model.outputs(t, x, &rhs.parameters, &mut y, &mut ws)?;
        rows.push(y);
    }
    drop(ws);
    Ok(Simulation {
        times: trajectory.times.clone(),
        columns,
        rows,
        event_origins: model.event_origins().to_vec(),
        trajectory,
    })
}

/// The full parameter vector (user parameters with overrides, then the derived prelude).
fn parameter_vector(
    model: &CompiledModel,
    overrides: &BTreeMap<String, f64>,
) -> Result<Vec<f64>, SimulateError> {
    let n_user = model.n_user_parameters();
    let mut user = model.default_parameters().to_vec();
    for (name, &value) in overrides {
        match model.parameter_index(name) {
            Some(i) if i < n_user => user[i] = value,
            _ => {
                return Err(SimulateError::UnknownParameter {
                    name: name.clone(),
                    known: model.parameter_names()[..n_user].join(", "),
                });
            }
        }
    }
    let mut all = vec![0.0; model.parameter_names().len()];
    let mut ws = model.workspace();
    model.prelude(&user, &mut all, &mut ws)?;
    Ok(all)
}

impl Simulation {
    /// The result as CSV: a header naming each column with its unit (`t [s],Pa [Pa],…`), then
    /// one row per output time, numbers in Rust's shortest round-trip form.
    pub fn to_csv(&self) -> String {
        let mut out = String::from("t [s]");
        for c in &self.columns {
            out.push(',');
            if c.unit.is_empty() {
                out.push_str(&c.name);
            } else {
                out.push_str(&format!("{} [{}]", c.name, c.unit));
            }
        }
        out.push('\n');
        for (t, row) in self.times.iter().zip(&self.rows) {
            out.push_str(&t.to_string());
            for v in row {
                out.push(',');
                out.push_str(&v.to_string());
            }
            out.push('\n');
        }
        out
    }

    /// The values of the column called `name`, one per time.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c.name == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}
