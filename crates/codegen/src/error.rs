//! The one error type of the crate.

use serde::{Deserialize, Serialize};

/// Why a function could not be compiled or evaluated.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum CodegenError {
    /// An expression reads a variable the layout does not name.
    #[error("unknown variable `{name}` in function `{function}`")]
    UnknownVariable {
        /// The variable name.
        name: String,
        /// The function being compiled (`rhs`, `outputs`, …).
        function: String,
    },
    /// A name is given two slots in one layout.
    #[error("`{name}` is named twice in the layout")]
    DuplicateName {
        /// The name.
        name: String,
    },
    /// A bound variable (an input or a derived parameter) is read before its definition is
    /// computed: the definitions are not in dependency order, or one refers to itself.
    #[error("`{name}` is used before it is defined in function `{function}`")]
    UsedBeforeDefinition {
        /// The bound variable.
        name: String,
        /// The function being compiled.
        function: String,
    },
    /// Two roots write the same output slot.
    #[error("output {index} of function `{function}` is written twice")]
    DuplicateOutput {
        /// The output index.
        index: usize,
        /// The function being compiled.
        function: String,
    },
    /// A root or a child is not a node of the pool, or a table is missing.
    #[error("function `{function}`: {detail}")]
    InvalidExpression {
        /// The function being compiled.
        function: String,
        /// What is wrong.
        detail: String,
    },
    /// A node the code generator cannot lower (a call with the wrong number of arguments).
    #[error("unsupported node in function `{function}`: {detail}")]
    UnsupportedNode {
        /// The function being compiled.
        function: String,
        /// The node.
        detail: String,
    },
    /// The host has no JIT (Cranelift does not support it); use
    /// [`Backend::Interpreter`](crate::Backend::Interpreter).
    #[error("no JIT on this host: {reason}; use the interpreter backend")]
    JitUnavailable {
        /// What Cranelift said.
        reason: String,
    },
    /// Cranelift refused the generated code (a bug in this crate, or in Cranelift).
    #[error("cranelift failed on function `{function}`: {message}")]
    Cranelift {
        /// The function being compiled (empty when finalising the module).
        function: String,
        /// Cranelift's message.
        message: String,
    },
    /// Generated code imports a symbol this crate does not provide.
    #[error("generated code imports `{name}`, which is not registered")]
    UnregisteredSymbol {
        /// The symbol name.
        name: String,
    },
    /// A slice given to a compiled function has the wrong length.
    #[error("`{argument}` of `{function}` has length {found}, expected {expected}")]
    LengthMismatch {
        /// The function called.
        function: String,
        /// The argument (`x`, `p`, `z`, `out`, …).
        argument: String,
        /// The length the function needs.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A function id from another program.
    #[error("function {index} does not exist (the program has {count})")]
    UnknownFunction {
        /// The id given.
        index: usize,
        /// Number of functions in the program.
        count: usize,
    },
    /// A [`Workspace`](crate::Workspace) made by another model.
    #[error(
        "the workspace belongs to another compiled model; make one with `CompiledModel::workspace`"
    )]
    ForeignWorkspace,
    /// The state model is inconsistent (sizes that do not match, a Jacobian entry outside
    /// its matrix, an expression reading an undefined name: see
    /// [`StateModel::check`](algebra::StateModel::check), whose message this is): it was not
    /// made by `algebra::reduce`, or was edited or deserialised badly.
    #[error("invalid state model: {detail}")]
    InvalidModel {
        /// What does not fit.
        detail: String,
    },
    /// A requested output is not a variable of the model.
    #[error("`{name}` is not an output of the model")]
    UnknownOutput {
        /// The name asked for.
        name: String,
    },
    /// Newton's method did not converge on a nonlinear algebraic loop.
    #[error(
        "Newton failed on implicit block {block} ({unknowns}) at t = {time}: residual {residual:e} after {iterations} iterations ({reason})"
    )]
    NewtonFailed {
        /// The block's index in the model (0-based).
        block: usize,
        /// The block's unknowns, comma-separated.
        unknowns: String,
        /// The time.
        time: f64,
        /// The largest residual magnitude at the last iterate.
        residual: f64,
        /// Iterations done.
        iterations: usize,
        /// Why it stopped (`singular Jacobian`, `no convergence`, `non-finite residual`).
        reason: String,
    },
}

/// A state model that fails [`StateModel::check`](algebra::StateModel::check) is an
/// [`InvalidModel`](CodegenError::InvalidModel), with the check's message.
impl From<algebra::AlgebraError> for CodegenError {
    fn from(error: algebra::AlgebraError) -> Self {
        match error {
            algebra::AlgebraError::InvalidStateModel { detail, .. } => {
                CodegenError::InvalidModel { detail }
            }
            other => CodegenError::InvalidModel {
                detail: other.to_string(),
            },
        }
    }
}
