//! Why an analysis failed.

use thiserror::Error;

/// Why an operating point, a linearisation or a frequency response could not be computed.
#[derive(Debug, Error)]
pub enum AnalysisError {
    /// A parameter, input, output or state name the model does not have.
    #[error("no {what} `{name}`; the {what}s are: {known}")]
    UnknownName {
        /// `parameter`, `input`, `output` or `state`.
        what: &'static str,
        /// The name given.
        name: String,
        /// The names the model has, comma-separated.
        known: String,
    },
    /// A number given is not usable (not finite, out of range).
    #[error("{what}: {why}")]
    BadValue {
        /// What the number is (`--input Xv`, `frequency range`).
        what: String,
        /// Why it cannot be used.
        why: String,
    },
    /// The Jacobian `∂f/∂x` is singular at the point: the states named have no unique steady
    /// value (a free integrator: a position with no spring).
    #[error(
        "the Jacobian ∂f/∂x is singular at t = {time} s (smallest singular value of the balanced Jacobian {sigma:.3e} 1/s): \
         the steady state is not unique in {states}{hint}"
    )]
    SingularJacobian {
        /// The time the inputs are held at, s.
        time: f64,
        /// The states taking part in the singular direction (the null vector's largest
        /// entries), comma-separated.
        states: String,
        /// The smallest singular value of the balanced Jacobian, 1/s.
        sigma: f64,
        /// A hint in model terms.
        hint: String,
    },
    /// Newton's method, damped and with pseudo-transient continuation, did not find a steady
    /// state; the residual `dx/dt` of each state at the last iterate is listed.
    #[error(
        "no steady state found at t = {time} s after {iterations} iterations ({why}); the last residual dx/dt per state:\n{residuals}"
    )]
    NotConverged {
        /// The time the inputs are held at, s.
        time: f64,
        /// Iterations made over all methods.
        iterations: usize,
        /// Why the last method stopped.
        why: String,
        /// `  name: value unit` lines, one per state.
        residuals: String,
    },
    /// The matrix of the implicit loops `∂G/∂z` is singular at the point.
    #[error("the implicit algebraic loops in {unknowns} are singular at the point (∂G/∂z)")]
    SingularLoop {
        /// The loop unknowns.
        unknowns: String,
    },
    /// The eigenvalue computation did not converge.
    #[error("the eigenvalues of A did not converge (Schur decomposition)")]
    Eigenvalues,
    /// The symbolic linearisation failed.
    #[error(transparent)]
    Algebra(#[from] algebra::AlgebraError),
    /// Compiling or evaluating the model failed.
    #[error(transparent)]
    Codegen(#[from] codegen::CodegenError),
    /// The simulation (to a time, or of the sine check) failed.
    #[error(transparent)]
    Simulate(#[from] design::SimulateError),
}
