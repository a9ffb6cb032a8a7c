//! [`CompiledRhs`]: a compiled model as the integrators' [`solve::Rhs`], and the tableau that
//! connects codegen's fused stages to `solve`'s Dormand–Prince method.

use codegen::{CodegenError, CompiledModel, FusedStage, FusedTableau, Workspace};
use solve::{EventAction, EventSpec, Rhs, RhsError};
use std::cell::{Cell, RefCell};

/// Dormand–Prince takes the compiled model's fused stages
/// ([`CompiledModel::dopri5_stages`]) only after this many evaluations of one compiled model
/// (counted over every run of a [`Simulator`](crate::Simulator)). Their code compiles on first
/// use, about 1 ms for the valve–cylinder model (`cargo bench --bench rhs`,
/// `state_model_to_jit` against `state_model_to_jit_with_fused_stages`), and saves about
/// 12 ns per evaluation (`bench-peers/diffsol`), so it pays after roughly 10⁵ evaluations;
/// the results are the same bit for bit either way.
pub const FUSE_AFTER_CALLS: u64 = 100_000;

/// `solve`'s Dormand–Prince tableau (its one copy, [`solve::DOPRI5_TABLEAU`]) in the form
/// codegen's fused-stage compiler takes ([`codegen::ModelConfig::fused_stages`]), with the
/// operation order of its sums, so the fused stages agree bit for bit with six evaluations.
pub fn fused_tableau() -> FusedTableau {
    let t = &solve::DOPRI5_TABLEAU;
    FusedTableau {
        stages: t
            .stages
            .iter()
            .map(|row| FusedStage {
                node: row.node,
                prefix: row.prefix.to_vec(),
                split_first: row.split_first,
                last: row.last,
            })
            .collect(),
        error_prefix: t.error_prefix.to_vec(),
        error_last: t.error_last,
    }
}

/// A [`CompiledModel`] with one parameter vector and one work space, as a [`solve::Rhs`]:
/// the derivatives, the Jacobian (dense, and sparse on the model's pattern), the model's
/// state-dependent switches as restart events, its input steps, ramp corners and table
/// breakpoints as stop times, and, once enough evaluations have been made to pay for their
/// compile, the fused Dormand–Prince stages.
///
/// This is the one adapter between codegen and solve: the [`Simulator`](crate::Simulator),
/// the benchmarks and the peer benchmarks all integrate through it. Errors of the compiled
/// model reach the solver as [`RhsError::from_source`], so the [`codegen::CodegenError`]
/// (which block, which residual) comes back with [`RhsError::downcast_ref`].
pub struct CompiledRhs<'a> {
    model: &'a CompiledModel,
    p_all: &'a [f64],
    workspace: RefCell<&'a mut Workspace>,
    /// Evaluations in this solve.
    calls: Cell<u64>,
    /// Evaluations of the same compiled model before this solve (other runs).
    earlier_calls: u64,
    fuse_after: Option<u64>,
}

impl<'a> CompiledRhs<'a> {
    /// `model` with the full parameter vector `p_all` (see [`CompiledModel::prelude`]) and a
    /// work space of that model. The fused stages are taken after [`FUSE_AFTER_CALLS`]
    /// evaluations.
    pub fn new(model: &'a CompiledModel, p_all: &'a [f64], workspace: &'a mut Workspace) -> Self {
        CompiledRhs {
            model,
            p_all,
            workspace: RefCell::new(workspace),
            calls: Cell::new(0),
            earlier_calls: 0,
            fuse_after: Some(FUSE_AFTER_CALLS),
        }
    }

    /// Take the fused Dormand–Prince stages once the model has made `calls` evaluations, this
    /// solve's and `earlier` ones of other solves together (`None`: never; `Some(0)`: from the
    /// first step). The results are the same bit for bit; only the time changes.
    #[must_use]
    pub fn with_fused_stages_after(mut self, calls: Option<u64>, earlier: u64) -> Self {
        self.fuse_after = calls;
        self.earlier_calls = earlier;
        self
    }

    /// Right-hand-side evaluations made so far through this adapter (a fused attempt counts
    /// six).
    pub fn calls(&self) -> u64 {
        self.calls.get()
    }

    /// The model's outputs at `(t, x)` into `y`, with this adapter's parameters and work space.
    pub fn outputs(&self, t: f64, x: &[f64], y: &mut [f64]) -> Result<(), CodegenError> {
        let mut ws = self.workspace.borrow_mut();
        self.model.outputs(t, x, self.p_all, y, &mut ws)
    }
}

impl std::fmt::Debug for CompiledRhs<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CompiledRhs")
            .field("states", &self.model.n_states())
            .field("calls", &self.calls.get())
            .finish_non_exhaustive()
    }
}

impl Rhs for CompiledRhs<'_> {
    fn n_states(&self) -> usize {
        self.model.n_states()
    }

    fn eval(&self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), RhsError> {
        self.calls.set(self.calls.get() + 1);
        let mut ws = self.workspace.borrow_mut();
        self.model
            .rhs(t, x, self.p_all, dxdt, &mut ws)
            .map_err(RhsError::from_source)
    }

    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) -> Option<Result<(), RhsError>> {
        let mut ws = self.workspace.borrow_mut();
        Some(
            self.model
                .jacobian(t, x, self.p_all, jac, &mut ws)
                .map_err(RhsError::from_source),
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
                .jacobian_values(t, x, self.p_all, values, &mut ws)
                .map_err(RhsError::from_source),
        )
    }

    fn is_autonomous(&self) -> bool {
        self.model.is_autonomous()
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
            .events(t, x, self.p_all, g, &mut ws)
            .map_err(RhsError::from_source)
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
        let made = self.earlier_calls.saturating_add(self.calls.get());
        if self.fuse_after.is_none_or(|after| made < after) {
            return None;
        }
        match self
            .model
            .dopri5_stages(times, x, k1, self.p_all, tolerances, out)
        {
            Ok(true) => {
                self.calls.set(self.calls.get() + 6);
                Some(Ok(()))
            }
            Ok(false) => None,
            Err(e) => Some(Err(RhsError::from_source(e))),
        }
    }

    fn stop_times(&self) -> Result<Vec<f64>, RhsError> {
        let mut times = vec![0.0; self.model.n_stop_times()];
        let mut ws = self.workspace.borrow_mut();
        self.model
            .stop_times(self.p_all, &mut times, &mut ws)
            .map_err(RhsError::from_source)?;
        Ok(times)
    }

    fn state_names(&self) -> Vec<String> {
        self.model.state_names().to_vec()
    }
}
