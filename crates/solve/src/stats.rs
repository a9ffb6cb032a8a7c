//! Work counters of one solve.

use serde::{Deserialize, Serialize};

/// What a solve cost: every counter covers the whole solve, restarts after events included.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    /// Evaluations of [`Rhs::eval`](crate::Rhs::eval), including those spent on initial step
    /// selection, finite-difference Jacobians and `∂f/∂t`.
    pub rhs_calls: u64,
    /// Jacobian evaluations (analytic, or by finite differences when the RHS has none).
    pub jacobian_calls: u64,
    /// Of [`jacobian_calls`](Self::jacobian_calls), those where the analytic (dense) Jacobian
    /// had a non-finite entry and forward differences were used instead: a law with an infinite
    /// slope at the current point, such as the strict orifice law `ssqrt(ΔP)` at `ΔP = 0`, or
    /// the NaN of its 0/0 and 0·∞ forms.
    #[serde(default)]
    pub difference_fallbacks: u64,
    /// Dormand–Prince attempts whose six stages the right-hand side computed in one fused call
    /// ([`Rhs::dopri5_stages`](crate::Rhs::dopri5_stages)); their evaluations are counted in
    /// [`rhs_calls`](Self::rhs_calls) too.
    #[serde(default)]
    pub fused_attempts: u64,
    /// LU factorisations of the stiff method's iteration matrix `I/(hγ) − J`.
    pub lu_factorisations: u64,
    /// Of [`lu_factorisations`](Self::lu_factorisations), those done by the sparse LU (faer, on
    /// the right-hand side's Jacobian pattern); 0 when the solve used the dense LU.
    #[serde(default)]
    pub sparse_factorisations: u64,
    /// Triangular solves with a factorised iteration matrix (six per stiff step).
    pub linear_solves: u64,
    /// Steps accepted.
    pub steps_accepted: u64,
    /// Step attempts not kept: rejected by the error test, retried after a singular iteration
    /// matrix or a non-finite trial stage, or discarded to land the step on an event.
    pub steps_rejected: u64,
    /// Evaluations of the event functions (once per step plus the root searches).
    pub event_calls: u64,
    /// Events located.
    pub events: u64,
}

impl Stats {
    /// Steps attempted: accepted plus rejected.
    pub fn steps_attempted(&self) -> u64 {
        self.steps_accepted + self.steps_rejected
    }
}
