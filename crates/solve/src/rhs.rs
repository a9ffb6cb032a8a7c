//! The one interface the integrators see: [`Rhs`], the right-hand side `dx/dt = f(t, x)`.

use std::fmt;
use std::sync::Arc;

use crate::events::EventSpec;

/// Which call of a right-hand side failed: the integrators call several, and the message says
/// which (the derivatives at a stage, the Jacobian, the event functions, the stop times).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RhsCall {
    /// [`Rhs::eval`] or a fused attempt ([`Rhs::dopri5_stages`]): the derivatives.
    Derivatives,
    /// [`Rhs::jacobian`] or [`Rhs::jacobian_values`].
    Jacobian,
    /// [`Rhs::events`].
    Events,
    /// [`Rhs::stop_times`].
    StopTimes,
}

impl fmt::Display for RhsCall {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Derivatives => "derivatives",
            Self::Jacobian => "Jacobian",
            Self::Events => "event functions",
            Self::StopTimes => "stop times",
        })
    }
}

/// An error raised by a right-hand side while evaluating (for example a Newton iteration inside a
/// compiled RHS that did not converge).
///
/// It keeps the right-hand side's own error as its [`source`](std::error::Error::source), so a
/// caller that knows the implementation gets its details back with
/// [`downcast_ref`](Self::downcast_ref) (a compiled model's error names the implicit block,
/// its unknowns and the residual). The solver adds the time and the last good state when it
/// turns this into a [`SolveError::Rhs`](crate::SolveError::Rhs), and which call failed.
///
/// ```
/// use solve::RhsError;
/// #[derive(Debug, thiserror::Error)]
/// #[error("Newton did not converge on the loop of Rv")]
/// struct NewtonFailed;
/// let e = RhsError::from_source(NewtonFailed);
/// assert_eq!(e.to_string(), "Newton did not converge on the loop of Rv");
/// assert!(e.downcast_ref::<NewtonFailed>().is_some());
/// ```
#[derive(Clone, Debug)]
pub struct RhsError {
    message: String,
    call: Option<RhsCall>,
    source: Option<Arc<dyn std::error::Error + Send + Sync + 'static>>,
}

impl RhsError {
    /// An error with this message only (say what failed, e.g. "Newton did not converge on the
    /// loop of Rv").
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            call: None,
            source: None,
        }
    }

    /// An error that keeps `source`, the right-hand side's own typed error; its message is
    /// `source`'s.
    pub fn from_source(source: impl std::error::Error + Send + Sync + 'static) -> Self {
        Self {
            message: source.to_string(),
            call: None,
            source: Some(Arc::new(source)),
        }
    }

    /// The same error, marked as raised by `call` (the solver does this).
    #[must_use]
    pub fn in_call(mut self, call: RhsCall) -> Self {
        self.call = Some(call);
        self
    }

    /// The message given by the right-hand side (without the call).
    pub fn message(&self) -> &str {
        &self.message
    }

    /// Which call failed, when the solver has said so.
    pub fn call(&self) -> Option<RhsCall> {
        self.call
    }

    /// The right-hand side's own error, if it gave one of type `T`.
    pub fn downcast_ref<T: std::error::Error + 'static>(&self) -> Option<&T> {
        self.source.as_deref()?.downcast_ref::<T>()
    }
}

/// Two errors are equal when their message and call are; the sources are compared by message.
impl PartialEq for RhsError {
    fn eq(&self, other: &Self) -> bool {
        self.message == other.message && self.call == other.call
    }
}

impl fmt::Display for RhsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.call {
            // The derivatives are the usual case: no prefix, as before.
            None | Some(RhsCall::Derivatives) => f.write_str(&self.message),
            Some(call) => write!(f, "{call}: {}", self.message),
        }
    }
}

impl std::error::Error for RhsError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.source
            .as_deref()
            .map(|e| e as &(dyn std::error::Error + 'static))
    }
}

/// The right-hand side of `dx/dt = f(t, x)`: the only thing the integrators know about a model.
///
/// Only [`n_states`](Rhs::n_states) and [`eval`](Rhs::eval) are required.
/// The other methods have defaults: no analytic Jacobian (the stiff method then differentiates
/// numerically), not autonomous, no events, states named `x[0]`, `x[1]`, ….
///
/// The solver calls these methods through `&self`; a right-hand side that keeps scratch buffers or
/// warm-start data between calls keeps them in a `Cell` or `RefCell` of its own.
pub trait Rhs {
    /// The number of states `n`; every slice passed in or out has this length.
    fn n_states(&self) -> usize;

    /// Writes `dx/dt = f(t, x)` into `dxdt`.
    ///
    /// Non-finite values written here stop the solve with
    /// [`SolveError::NonFinite`](crate::SolveError::NonFinite) naming the state.
    fn eval(&self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), RhsError>;

    /// Writes the Jacobian `∂f/∂x` at `(t, x)` into `jac`, dense and row-major
    /// (`jac[i * n + j] = ∂f_i/∂x_j`), or returns `None` (the default) when there is none.
    ///
    /// Without an analytic Jacobian the stiff method uses forward differences, one extra
    /// evaluation per state, with the increment `√ε · max(|x_j|, largest |x_j| seen so far,
    /// |h·f_j|, atol_j/rtol_j)` (at least `√ε · 1e-5`), which follows the state's own scale.
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) -> Option<Result<(), RhsError>> {
        let _ = (t, x, jac);
        None
    }

    /// The structurally non-zero entries `(row, column)` of `∂f/∂x`, sorted row-major without
    /// repeats, or `None` (the default) when the right-hand side gives no sparse Jacobian.
    ///
    /// With the pattern of a large, sparse system (see
    /// [`LinearSolver::Auto`](crate::LinearSolver::Auto)) the stiff method factorises its
    /// iteration matrix with a sparse LU (faer) on this pattern plus the diagonal, analysed once
    /// per solve, and takes the Jacobian from [`jacobian_values`](Rhs::jacobian_values), or, when
    /// that gives none (or an infinite entry), by forward differences with the columns that
    /// share no row perturbed together (about three evaluations for a lumped line, whatever its
    /// length); it never allocates an `n × n` matrix then. Called once per solve.
    fn jacobian_pattern(&self) -> Option<&[(u32, u32)]> {
        None
    }

    /// Writes the Jacobian entries at `(t, x)` into `values`, one per entry of
    /// [`jacobian_pattern`](Rhs::jacobian_pattern) and in its order, or returns `None` (the
    /// default) when there are none (the sparse stiff path then takes grouped differences).
    fn jacobian_values(
        &self,
        t: f64,
        x: &[f64],
        values: &mut [f64],
    ) -> Option<Result<(), RhsError>> {
        let _ = (t, x, values);
        None
    }

    /// `true` when `f` does not depend on `t` explicitly. The stiff method then skips the
    /// numerical `∂f/∂t` (one evaluation per step). The default `false` is always safe.
    fn is_autonomous(&self) -> bool {
        false
    }

    /// The number of event (zero-crossing) functions; 0 by default.
    fn n_events(&self) -> usize {
        0
    }

    /// How event `index` triggers (direction) and what happens then (stop or restart).
    /// Called once per solve for each index below [`n_events`](Rhs::n_events).
    fn event_spec(&self, index: usize) -> EventSpec {
        let _ = index;
        EventSpec::default()
    }

    /// Writes the event functions `g(t, x)` into `g` (length [`n_events`](Rhs::n_events)).
    /// An event happens where `g[i]` changes sign in the direction of its [`EventSpec`].
    fn events(&self, t: f64, x: &[f64], g: &mut [f64]) -> Result<(), RhsError> {
        let _ = (t, x, g);
        Ok(())
    }

    /// The six new stages of one Dormand–Prince 5(4) attempt in one call, for a right-hand
    /// side that can fuse them (a compiled model keeps the states in registers from stage to
    /// stage, with no call and no memory round trip on the chain). `None` (the default) when it
    /// cannot or will not for this attempt; the method then calls [`eval`](Rhs::eval) six
    /// times. Asked before every attempt, so a right-hand side may start fusing mid-solve.
    ///
    /// `(t, h, t_right)`: the step's start, size, and the time of its end stages; `k1 = f(t, x)`;
    /// `(rtol, atol)` per state. Writes `k2 … k7` (`6n` values, stage after stage), the
    /// 5th-order solution `y1` (`n`) and `Σ (err_i/(atol_i + rtol_i·max(|x_i|, |y1_i|)))²`
    /// (1) to `out`, which has `7n + 1` entries. The result must be what `solve`'s Dopri5
    /// computes from six `eval` calls, in the same operation order.
    fn dopri5_stages(
        &self,
        times: (f64, f64, f64),
        x: &[f64],
        k1: &[f64],
        tolerances: (&[f64], &[f64]),
        out: &mut [f64],
    ) -> Option<Result<(), RhsError>> {
        let _ = (times, x, k1, tolerances, out);
        None
    }

    /// Times known before the solve at which `f` is not smooth in `t`: the corners of a ramp
    /// input, the jump of a step input, the breakpoints of a table of time (seconds; any order,
    /// repeats allowed). Empty by default.
    ///
    /// Every integrator lands a step exactly on each of these inside the solved span and then
    /// refreshes what its next step would reuse (Dormand–Prince's first stage, Rodas4's
    /// Jacobian), keeping its step size. A step across such a corner costs accuracy that no
    /// step-size control recovers cheaply (the error test sees the corner as a large local
    /// error and rejects steps around it); landing on it costs at most one evaluation.
    /// Called once per solve; an error stops the solve before its first step.
    fn stop_times(&self) -> Result<Vec<f64>, RhsError> {
        Ok(Vec::new())
    }

    /// The names of the states, used in error messages and carried into the
    /// [`Trajectory`](crate::Trajectory). Called once per solve, never in the integration loop.
    fn state_names(&self) -> Vec<String> {
        (0..self.n_states()).map(|i| format!("x[{i}]")).collect()
    }
}

impl<R: Rhs + ?Sized> Rhs for &R {
    fn n_states(&self) -> usize {
        (**self).n_states()
    }
    fn eval(&self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), RhsError> {
        (**self).eval(t, x, dxdt)
    }
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) -> Option<Result<(), RhsError>> {
        (**self).jacobian(t, x, jac)
    }
    fn jacobian_pattern(&self) -> Option<&[(u32, u32)]> {
        (**self).jacobian_pattern()
    }
    fn jacobian_values(
        &self,
        t: f64,
        x: &[f64],
        values: &mut [f64],
    ) -> Option<Result<(), RhsError>> {
        (**self).jacobian_values(t, x, values)
    }
    fn is_autonomous(&self) -> bool {
        (**self).is_autonomous()
    }
    fn n_events(&self) -> usize {
        (**self).n_events()
    }
    fn event_spec(&self, index: usize) -> EventSpec {
        (**self).event_spec(index)
    }
    fn events(&self, t: f64, x: &[f64], g: &mut [f64]) -> Result<(), RhsError> {
        (**self).events(t, x, g)
    }
    fn stop_times(&self) -> Result<Vec<f64>, RhsError> {
        (**self).stop_times()
    }
    fn dopri5_stages(
        &self,
        times: (f64, f64, f64),
        x: &[f64],
        k1: &[f64],
        tolerances: (&[f64], &[f64]),
        out: &mut [f64],
    ) -> Option<Result<(), RhsError>> {
        (**self).dopri5_stages(times, x, k1, tolerances, out)
    }
    fn state_names(&self) -> Vec<String> {
        (**self).state_names()
    }
}

/// A right-hand side from a closure `|t, x, dxdt| …`, for tests, examples and hand-written models.
///
/// ```
/// use solve::{FnRhs, Rhs};
/// let decay = FnRhs::new(1, |_t, x: &[f64], dx: &mut [f64]| dx[0] = -x[0]).with_names(&["q"]);
/// let mut dx = [0.0];
/// decay.eval(0.0, &[2.0], &mut dx).unwrap();
/// assert_eq!(dx[0], -2.0);
/// assert_eq!(decay.state_names(), ["q"]);
/// ```
#[derive(Clone, Debug)]
pub struct FnRhs<F> {
    n: usize,
    f: F,
    names: Option<Vec<String>>,
}

impl<F: Fn(f64, &[f64], &mut [f64])> FnRhs<F> {
    /// A right-hand side with `n` states computed by `f(t, x, dxdt)`.
    pub fn new(n: usize, f: F) -> Self {
        Self { n, f, names: None }
    }

    /// Names the states (for error messages and the trajectory); extra or missing names fall back
    /// to `x[i]`.
    #[must_use]
    pub fn with_names(mut self, names: &[&str]) -> Self {
        self.names = Some(names.iter().map(|s| (*s).to_owned()).collect());
        self
    }
}

impl<F: Fn(f64, &[f64], &mut [f64])> Rhs for FnRhs<F> {
    fn n_states(&self) -> usize {
        self.n
    }

    #[inline]
    fn eval(&self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), RhsError> {
        (self.f)(t, x, dxdt);
        Ok(())
    }

    fn state_names(&self) -> Vec<String> {
        (0..self.n)
            .map(|i| {
                self.names
                    .as_ref()
                    .and_then(|names| names.get(i).cloned())
                    .unwrap_or_else(|| format!("x[{i}]"))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_names_and_partial_names() {
        let rhs = FnRhs::new(3, |_, _: &[f64], _: &mut [f64]| {}).with_names(&["P"]);
        assert_eq!(rhs.state_names(), ["P", "x[1]", "x[2]"]);
        let by_ref: &dyn Rhs = &rhs;
        assert_eq!(by_ref.n_states(), 3);
        assert!(by_ref.jacobian(0.0, &[0.0; 3], &mut [0.0; 9]).is_none());
        assert!(by_ref.jacobian_pattern().is_none());
        assert!(by_ref.jacobian_values(0.0, &[0.0; 3], &mut []).is_none());
        assert!(!by_ref.is_autonomous());
    }

    #[test]
    fn rhs_error_keeps_its_message() {
        let e = RhsError::new("Newton did not converge on the loop of Rv");
        assert_eq!(e.to_string(), "Newton did not converge on the loop of Rv");
        assert_eq!(e.message(), e.to_string());
        assert!(std::error::Error::source(&e).is_none());
        let e = e.in_call(RhsCall::Events);
        assert_eq!(e.call(), Some(RhsCall::Events));
        assert_eq!(
            e.to_string(),
            "event functions: Newton did not converge on the loop of Rv"
        );
    }

    #[test]
    fn rhs_error_keeps_its_typed_source() {
        #[derive(Debug, PartialEq)]
        struct Residual(f64);
        impl fmt::Display for Residual {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                write!(f, "residual {}", self.0)
            }
        }
        impl std::error::Error for Residual {}
        let e = RhsError::from_source(Residual(0.5)).in_call(RhsCall::Jacobian);
        assert_eq!(e.downcast_ref::<Residual>(), Some(&Residual(0.5)));
        assert!(e.downcast_ref::<std::fmt::Error>().is_none());
        assert_eq!(e.to_string(), "Jacobian: residual 0.5");
        let source = std::error::Error::source(&e).map(|s| s.to_string());
        assert_eq!(source.as_deref(), Some("residual 0.5"));
    }
}
