//! The one error type of the crate: everything `derive` and `reduce` can refuse, in model terms.

use crate::visit::ExprRole;
use thiserror::Error;

/// Why an equation set or a state model could not be built.
///
/// Every variant names the element, bond or variable concerned, so the caller can point at the
/// model line that is wrong.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum AlgebraError {
    /// A bond has no causal stroke: causality is incomplete.
    #[error("bond `{bond}` has no causal stroke; assign causality first")]
    MissingStroke {
        /// The bond.
        bond: String,
    },
    /// The causality assignment reports conflicts; equations cannot be written.
    #[error("the causal graph has conflicts: {conflicts}")]
    ConflictedCausality {
        /// The conflicts as the causality report states them.
        conflicts: String,
    },
    /// An element's strokes break its causal rule (a source against its own causality, a
    /// 0-junction with two strokes, a TF with none…).
    #[error("{symbol} `{element}`: {reason}")]
    CausalConflict {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// What is wrong, in the book's terms.
        reason: String,
    },
    /// An element has the wrong number or direction of power bonds for its kind.
    #[error("{symbol} `{element}`: {reason}")]
    BadPorts {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// What is wrong.
        reason: String,
    },
    /// An element needs a constitutive law to give its equation and has none.
    #[error("{symbol} `{element}` has no law; it needs {needs}")]
    MissingLaw {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// The forms of law that would do.
        needs: String,
    },
    /// A law of a form that does not belong on the element.
    #[error("{symbol} `{element}` cannot have a {form} law")]
    LawDoesNotFit {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// The law's form.
        form: String,
    },
    /// A law cannot be solved for the variable causality makes its object (it does not
    /// depend on it).
    #[error(
        "the law of {symbol} `{element}` does not depend on `{variable}`, which causality makes its object"
    )]
    NonInvertibleLaw {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// The variable the law should give.
        variable: String,
    },
    /// A nonlinear storage law (`E = φ(q)`, `Q = φ(p)`) in derivative causality.
    #[error(
        "{symbol} `{element}` has a nonlinear {form} law but derivative causality; give it a linear law or restructure the graph"
    )]
    NonlinearDerivativeStorage {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// The law's form.
        form: String,
    },
    /// Two distinct power variables were given the same name.
    #[error(
        "`{name}` names two different power variables (on bonds {first} and on bonds {second})"
    )]
    VariableNameClash {
        /// The name.
        name: String,
        /// The bonds of the first variable.
        first: String,
        /// The bonds of the second.
        second: String,
    },
    /// A power variable has the name of a parameter, derived parameter or input.
    #[error("power variable `{name}` (bonds {bonds}) has the name of a parameter or input")]
    VariableShadowsParameter {
        /// The name.
        name: String,
        /// The bonds of the variable.
        bonds: String,
    },
    /// A law names something that is neither a power variable, a parameter, an input, a
    /// signal nor `t`.
    #[error(
        "the law of `{element}` uses `{name}`, which is not a variable, parameter, input or signal"
    )]
    UnknownName {
        /// The element whose law it is.
        element: String,
        /// The unknown name.
        name: String,
    },
    /// A configuration names an element that is not in the graph, or not of the right kind.
    #[error("no {what} `{name}`")]
    UnknownElement {
        /// What was looked for (`I element`).
        what: String,
        /// The name given.
        name: String,
    },
    /// The count check of §5.5.5 step 6 failed.
    #[error("count check failed: {detail}")]
    CountMismatch {
        /// Which variables have no equation or more than one.
        detail: String,
    },
    /// Derived parameters define each other in a cycle.
    #[error("derived parameters form a cycle: {names}")]
    DerivedParameterCycle {
        /// The names in the cycle.
        names: String,
    },
    /// An initial value was given for a name that is not a state.
    #[error("no state `{name}` to give an initial value")]
    UnknownState {
        /// The name given.
        name: String,
    },
    /// An initial value (an `init` of the model, or [`crate::ReduceConfig::initial`]) names
    /// something that is not a state.
    #[error("{}", not_a_state(name, what.as_deref(), states))]
    InitialValueNotAState {
        /// The name given.
        name: String,
        /// What the name is instead, when it is a variable or parameter of the model (`a flow
        /// set by Rv`, `a parameter`).
        what: Option<String>,
        /// The states of the model, in order.
        states: Vec<String>,
    },
    /// Two initial values name one state (under two of its names).
    #[error("`{first}` and `{second}` both give the initial value of the state `{state}`")]
    InitialValueTwice {
        /// The state.
        state: String,
        /// The name of the first initial value.
        first: String,
        /// The name of the second.
        second: String,
    },
    /// An initial value whose dimension is not its state's.
    #[error("the initial value of `{name}` is in {found}, but `{state}` is in {expected}")]
    InitialValueDimension {
        /// The name the initial value was given under.
        name: String,
        /// The state.
        state: String,
        /// The state's dimension.
        expected: expr::units::Dimension,
        /// The initial value's dimension.
        found: expr::units::Dimension,
    },
    /// An initial value that adds or compares quantities of different dimensions.
    #[error("the initial value of `{name}` mixes dimensions: {reason}")]
    InitialValueInconsistent {
        /// The name the initial value was given under.
        name: String,
        /// The first disagreement found.
        reason: String,
    },
    /// An initial value that reads something other than parameters, derived parameters and
    /// numbers: it is computed before the simulation, from the parameters only.
    #[error(
        "the initial value of `{name}` reads `{reads}`, which is not a parameter (initial values are computed from parameters and numbers only)"
    )]
    InitialValueReads {
        /// The name the initial value was given under.
        name: String,
        /// The name it reads.
        reads: String,
    },
    /// A linear algebraic loop whose equations are structurally singular.
    #[error("the algebraic loop in {variables} is singular (its equations do not determine them)")]
    SingularLoop {
        /// The loop's variables.
        variables: String,
    },
    /// A variable in derivative causality depends on the unknowns of a nonlinear implicit
    /// block, so its time derivative cannot be formed symbolically.
    #[error(
        "{element} is in derivative causality but `{variable}` depends on the implicit algebraic loop in {unknowns}"
    )]
    DerivativeThroughImplicitLoop {
        /// The storage element.
        element: String,
        /// The variable to be differentiated.
        variable: String,
        /// The loop unknowns.
        unknowns: String,
    },
    /// A variable in derivative causality depends on another storage element in derivative
    /// causality, which would need second derivatives of the states.
    #[error(
        "{element} is in derivative causality but `{variable}` depends on another storage element in derivative causality (second derivatives are not supported); lump the rigidly tied elements"
    )]
    SecondDerivative {
        /// The storage element.
        element: String,
        /// The variable to be differentiated.
        variable: String,
    },
    /// A linearisation names an input or output the model does not have.
    #[error("no {what} `{name}`; the {what}s are: {known}")]
    UnknownSignal {
        /// `input` or `output`.
        what: String,
        /// The name given.
        name: String,
        /// The names the model has, comma-separated.
        known: String,
    },
    /// A state model that does not hold together (see [`crate::StateModel::check`]): sizes
    /// that do not match, a sparse pattern out of its matrix or out of order, an expression
    /// that is not a node of the pool, a name given twice, or a name an expression reads that
    /// the model does not define where it is read. A model made by [`crate::reduce`] never is;
    /// one edited or deserialised badly can be.
    #[error("invalid state model: {detail}")]
    InvalidStateModel {
        /// The expression at fault, when it is one.
        role: Option<ExprRole>,
        /// What does not fit.
        detail: String,
    },
}

impl AlgebraError {
    /// The name of the initial value an error is about (the `init` of the model file it
    /// concerns), for callers that can point at its line; `None` for every other error.
    pub fn initial_value_name(&self) -> Option<&str> {
        match self {
            AlgebraError::InitialValueNotAState { name, .. }
            | AlgebraError::InitialValueDimension { name, .. }
            | AlgebraError::InitialValueInconsistent { name, .. }
            | AlgebraError::InitialValueReads { name, .. } => Some(name),
            AlgebraError::InitialValueTwice { second, .. } => Some(second),
            _ => None,
        }
    }
}

/// "`Qs` is a flow set by Rv, not a state; the states are Pa, Xm_dot".
fn not_a_state(name: &str, what: Option<&str>, states: &[String]) -> String {
    let states = match states {
        [] => "the model has no states".to_string(),
        _ if states.len() > 12 => format!(
            "the states are {}, … ({} more)",
            states[..12].join(", "),
            states.len() - 12
        ),
        _ => format!("the states are {}", states.join(", ")),
    };
    match what {
        Some(what) => format!("`{name}` is {what}, not a state; {states}"),
        None => format!("`{name}` is not a variable of the model, so it is not a state; {states}"),
    }
}
