//! The reduced state model `dx/dt = f(t, x, u, p)`: what codegen compiles.

use crate::equations::{Definition, ParameterValue};
use crate::error::AlgebraError;
use crate::variables::VariableKind;
use expr::units::Dimension;
use expr::{ExprId, ExprPool};
use serde::{Deserialize, Serialize};

/// What a state is.
///
/// **The choice of state variables** follows the book (§5.5, DESIGN.md): the integrator
/// outputs. A C in integral causality contributes its *effort* (a pressure: `dP/dt = ΔQ/C`, and
/// for a chamber whose capacitance is modulated by the piston position,
/// `dP/dt = ΔQ/C(x) = B/V(x)·ΔQ`, never `P = q/C(x)`); an I contributes its *flow* (a velocity:
/// `dv/dt = F/I`). Generalised displacement `q` and momentum `p` states are used only for the
/// nonlinear laws that need them, `E = φ(q)` ([`graph::Law::EffortOfDisplacement`]) and
/// `Q = φ(p)` ([`graph::Law::FlowOfMomentum`]). Positions and momenta integrated for a signal
/// or on request are auxiliary states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StateKind {
    /// The effort of a C in integral causality (a pressure).
    CapacitorEffort,
    /// The flow of an I in integral causality (a velocity).
    InertiaFlow,
    /// The generalised displacement `q` of a C with a law `E = φ(q)`.
    GeneralisedDisplacement,
    /// The generalised momentum `p` of an I with a law `Q = φ(p)`.
    GeneralisedMomentum,
    /// An auxiliary displacement `∫Q dt` (a piston position read by a law or requested).
    Displacement,
    /// An auxiliary momentum `∫E dt`.
    Momentum,
}

/// One state of the model.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct State {
    /// The variable's name (`Pa`, `Xm_dot`, `Xm`).
    pub name: String,
    /// What it is.
    pub kind: StateKind,
    /// The element it belongs to (for an auxiliary integral: the element setting the
    /// integrated variable).
    pub element: String,
    /// The initial value, an expression in [`StateModel::pool`] over the user parameters,
    /// the derived-parameter ([`StateModel::prelude`]) names and numbers (SI): the model's
    /// `init` of the state ([`graph::InitialValue`]), or the number of
    /// [`ReduceConfig::initial`], which overrides it, or the constant 0.
    pub initial: ExprId,
    /// The state's SI dimension, where the model's units tell it
    /// ([`crate::EquationSet::dimensions`]).
    #[serde(default)]
    pub dimension: Option<Dimension>,
}

/// One output: a variable of the equation set as an expression of `t`, the states, the inputs
/// and the parameters (and of implicit-block unknowns when there are nonlinear loops).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Output {
    /// The variable's name.
    pub name: String,
    /// Effort, flow, displacement or momentum.
    pub kind: VariableKind,
    /// Its value.
    pub value: ExprId,
    /// Its SI dimension, where the model's units tell it
    /// ([`crate::EquationSet::dimensions`]).
    #[serde(default)]
    pub dimension: Option<Dimension>,
}

/// A sparse matrix of expressions: the structurally non-zero entries, row-major.
///
/// Only structurally non-zero entries are stored, so a model of 10⁵ segments has a Jacobian of
/// a few 10⁵ entries rather than 10¹⁰; [`SparseMatrix::dense`] gives the dense row-major form.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SparseMatrix {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// `(row, column)` of each structurally non-zero entry, sorted row-major.
    pub pattern: Vec<(u32, u32)>,
    /// The entry at each position of `pattern`.
    pub values: Vec<ExprId>,
    /// The constant `0` in the owning pool, for the dense form.
    pub zero: ExprId,
}

impl SparseMatrix {
    /// The entry at `(row, col)`, or `None` if it is structurally zero.
    pub fn get(&self, row: usize, col: usize) -> Option<ExprId> {
        let key = (row as u32, col as u32);
        self.pattern
            .binary_search(&key)
            .ok()
            .map(|k| self.values[k])
    }

    /// The dense row-major form (`rows · cols` entries, structural zeros as the constant 0).
    pub fn dense(&self) -> Vec<ExprId> {
        let mut out = vec![self.zero; self.rows * self.cols];
        for (&(r, c), &v) in self.pattern.iter().zip(&self.values) {
            out[r as usize * self.cols + c as usize] = v;
        }
        out
    }

    /// Number of structurally non-zero entries.
    pub fn nnz(&self) -> usize {
        self.pattern.len()
    }
}

/// A nonlinear algebraic loop, kept implicit for the compiled RHS to solve by Newton's method:
/// find `z` with `g(z, x, u, p) = 0` before evaluating the right-hand side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImplicitBlock {
    /// The loop's unknowns `z` (names of power variables).
    pub unknowns: Vec<String>,
    /// The residuals `g`, one per unknown.
    pub residuals: Vec<ExprId>,
    /// `∂g/∂z` (rows: residuals, columns: unknowns).
    pub jacobian: SparseMatrix,
    /// `∂g/∂x` (rows: residuals, columns: states), for the total derivative of the RHS.
    pub state_jacobian: SparseMatrix,
    /// A starting point for Newton's method, one per unknown.
    pub initial_guess: Vec<f64>,
    /// The elements whose equations form the loop.
    pub elements: Vec<String>,
}

/// A zero-crossing function of the model: a law switches branch (or kinks) where `value`
/// crosses zero, so the solver locates that time as an event instead of stepping over it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SwitchingFunction {
    /// The function, an expression of `t`, the states, inputs, parameters and implicit unknowns.
    pub value: ExprId,
    /// The law it comes from, printed (`if(Pp > Pset, (Pp - Pset)/Rr, 0)`).
    pub origin: String,
    /// When `value` is `t − at` with `at` an expression of parameters only (an input step or
    /// ramp corner, `step(t, t0, …)`), the time of the switch: the solver then lands a step
    /// exactly on it instead of searching for a sign change. `None` for a switch that depends
    /// on the states, inputs or unknowns (relief cracking, friction sign).
    #[serde(default)]
    pub at: Option<ExprId>,
}

/// Options of [`crate::reduce_with`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ReduceConfig {
    /// Initial values by state name, in SI units: they override the model's own (its `init`
    /// lines, [`graph::InitialValue`]); the states given neither start at 0.
    pub initial: std::collections::BTreeMap<String, f64>,
    /// Newton starting points by implicit-block unknown (the rest start at 0).
    pub guesses: std::collections::BTreeMap<String, f64>,
}

/// The reduced state model: states, inputs, parameters, outputs, `dx/dt = f(t, x, u, p)` and
/// `∂f/∂x`, all expressions in one owned pool.
///
/// Evaluate it in this order: the parameter prelude (once per parameter set), the inputs at
/// `t`, each implicit block (Newton on its residuals, in order), then `rhs` and `outputs`.
///
/// `jacobian` is `∂f/∂x` with the implicit unknowns held fixed; with implicit blocks the total
/// derivative adds `∂f/∂z · dz/dx`, `dz/dx = −(∂g/∂z)⁻¹ ∂g/∂x` from each block.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StateModel {
    /// Every expression of the model.
    pub pool: ExprPool,
    /// The states `x`, in the equation set's order.
    pub states: Vec<State>,
    /// The inputs `u`, each an expression of `t`.
    pub inputs: Vec<Definition>,
    /// The user's parameters `p` with their SI defaults.
    pub parameters: Vec<ParameterValue>,
    /// Derived parameters in dependency order: each reads parameters and earlier entries only.
    pub prelude: Vec<Definition>,
    /// Every variable of the equation set as an expression of `t, x, u, p`.
    pub outputs: Vec<Output>,
    /// `dx/dt`, one per state.
    pub rhs: Vec<ExprId>,
    /// `∂f/∂x` (rows: `rhs`, columns: states), structurally non-zero entries only, with the
    /// implicit unknowns held fixed.
    pub jacobian: SparseMatrix,
    /// `∂f/∂z` (rows: `rhs`, columns: the unknowns of every implicit block in order); empty
    /// without implicit blocks. With each block's `∂g/∂z` and `∂g/∂x` it gives the total
    /// Jacobian `∂f/∂x + ∂f/∂z · dz/dx`.
    pub unknown_jacobian: SparseMatrix,
    /// Nonlinear algebraic loops, to be solved in this order before `rhs`.
    pub implicit: Vec<ImplicitBlock>,
    /// The algebraic (non-state) variables in execution order, one group per equation or loop.
    pub execution_order: Vec<Vec<String>>,
    /// What was done about algebraic loops, in model terms.
    pub algebraic_loops: Vec<String>,
    /// What was done about storage in derivative causality, in model terms.
    pub eliminations: Vec<String>,
    /// Where the laws switch: zero-crossing functions for event location.
    #[serde(default)]
    pub events: Vec<SwitchingFunction>,
}

impl StateModel {
    /// The index of the state called `name`.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|s| s.name == name)
    }

    /// The output called `name`.
    pub fn output(&self, name: &str) -> Option<&Output> {
        self.outputs.iter().find(|o| o.name == name)
    }

    /// Set the initial value of state `name` to a number (SI).
    pub fn set_initial(&mut self, name: &str, value: f64) -> Result<(), AlgebraError> {
        let index = self
            .state_index(name)
            .ok_or_else(|| AlgebraError::UnknownState {
                name: name.to_string(),
            })?;
        self.states[index].initial = self.pool.num(value);
        Ok(())
    }

    /// The state names, in order.
    pub fn state_names(&self) -> Vec<&str> {
        self.states.iter().map(|s| s.name.as_str()).collect()
    }
}

/// `dx/dt` of each state, one per line (`dPa/dt = …`), the initial values that are not 0
/// (`Pa(0) = Ps/2`), then the implicit blocks and the report lines.
impl std::fmt::Display for StateModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pool: &ExprPool = &self.pool;
        for (state, rhs) in self.states.iter().zip(&self.rhs) {
            writeln!(f, "d{}/dt = {}", state.name, pool.display(*rhs))?;
        }
        for state in &self.states {
            if pool.const_value(state.initial) != Some(0.0) {
                writeln!(f, "{}(0) = {}", state.name, pool.display(state.initial))?;
            }
        }
        for (i, block) in self.implicit.iter().enumerate() {
            writeln!(
                f,
                "implicit block {} in {}:",
                i + 1,
                block.unknowns.join(", ")
            )?;
            for g in &block.residuals {
                writeln!(f, "  0 = {}", pool.display(*g))?;
            }
        }
        for line in self.algebraic_loops.iter().chain(&self.eliminations) {
            writeln!(f, "note: {line}")?;
        }
        for event in &self.events {
            writeln!(
                f,
                "event: {} = 0 (from `{}`)",
                pool.display(event.value),
                event.origin
            )?;
        }
        Ok(())
    }
}
