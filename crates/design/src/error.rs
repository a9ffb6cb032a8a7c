//! Why a simulator could not be built or a run could not be made.

/// Why building a [`Simulator`](crate::Simulator) or one of its runs failed. Each variant names
/// the parameter, state or setting at fault.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// A parameter override names no parameter of the model.
    #[error("no parameter `{name}` in the model{hint} (parameters: {known})")]
    UnknownParameter {
        /// The name given.
        name: String,
        /// A closest name or an explanation (e.g. that it is a derived parameter), or empty.
        hint: String,
        /// The model's parameters.
        known: String,
    },
    /// An initial value names something that is not a state of the model.
    #[error("`{name}` is not a state of the model{hint} (states: {states})")]
    NotAState {
        /// The name given.
        name: String,
        /// What the name is instead (a flow set by an element…) or a closest state name, or
        /// empty.
        hint: String,
        /// The model's states.
        states: String,
    },
    /// A parameter or initial value is NaN or infinite.
    #[error("{what} `{name}` = {value} is not a finite number")]
    NotFinite {
        /// `parameter` or `initial value`.
        what: &'static str,
        /// Its name.
        name: String,
        /// The value given or computed.
        value: f64,
    },
    /// An output variable became NaN or infinite although the states stayed finite (a law such
    /// as `Ql = sqrt(P - 2*Ps)` on a variable that is not a state): the run is not trusted.
    #[error(
        "output `{name}` is {value} at t = {t:e} s (the states are finite there); the law that gives it is undefined at that point"
    )]
    NonFiniteOutput {
        /// The variable.
        name: String,
        /// The first output time at which it is not finite, in seconds.
        t: f64,
        /// The value (NaN or ±inf).
        value: f64,
    },
    /// The run's settings are unusable (end time, number of points).
    #[error("{0}")]
    Config(String),
    /// Compiling the model failed.
    #[error("compiling the model: {0}")]
    Compile(#[from] codegen::CodegenError),
    /// Evaluating the compiled model's parameter prelude, initial values or outputs failed.
    #[error("evaluating the model: {0}")]
    Evaluate(codegen::CodegenError),
    /// The integration failed (it names the state and the time).
    #[error("{0}")]
    Solve(#[from] solve::SolveError),
}
