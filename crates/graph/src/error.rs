//! Errors of building and validating a bond graph.

use crate::element::PortCount;
use thiserror::Error;

/// One thing wrong with a bond graph. Every variant names the element or bond.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum GraphError {
    /// Two elements share a name.
    #[error("duplicate element name `{name}`")]
    DuplicateElement {
        /// The name used twice.
        name: String,
    },
    /// Two bonds share a name.
    #[error("duplicate bond name `{name}`")]
    DuplicateBond {
        /// The name used twice.
        name: String,
    },
    /// Two signals into one element share a name.
    #[error("element `{element}` receives two signals named `{name}`")]
    DuplicateSignal {
        /// The target element.
        element: String,
        /// The signal name used twice.
        name: String,
    },
    /// A parameter or input name is used twice.
    #[error("duplicate parameter or input name `{name}`")]
    DuplicateParameter {
        /// The name used twice.
        name: String,
    },
    /// A state is given two initial values.
    #[error("`{name}` is given two initial values")]
    DuplicateInitialValue {
        /// The state's name.
        name: String,
    },
    /// An id or name refers to no element.
    #[error("no element `{name}`")]
    UnknownElement {
        /// The id or name that was not found.
        name: String,
    },
    /// An id refers to no bond.
    #[error("no bond `{name}`")]
    UnknownBond {
        /// The id or name that was not found.
        name: String,
    },
    /// A bond joins an element to itself.
    #[error("bond `{bond}` joins `{element}` to itself")]
    SelfBond {
        /// The bond.
        bond: String,
        /// The element.
        element: String,
    },
    /// An element has the wrong number of power bonds.
    #[error("{symbol} `{element}` takes {expected}, found {found}")]
    WrongPortCount {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// What the kind takes.
        expected: PortCount,
        /// How many it has.
        found: usize,
    },
    /// A TF or GY does not have one bond in (port 1) and one bond out (port 2).
    #[error(
        "{symbol} `{element}`: power must pass through it, one bond in (port 1) and one out (port 2); found {inward} in, {outward} out"
    )]
    TwoPortDirection {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// Bonds whose half-arrow points at it.
        inward: usize,
        /// Bonds whose half-arrow points away from it.
        outward: usize,
    },
    /// A signal goes into an element that cannot be modulated.
    #[error("signal `{signal}` goes into {symbol} `{element}`, which cannot be modulated{hint}")]
    CannotBeModulated {
        /// The signal.
        signal: String,
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// What to do instead.
        hint: String,
    },
    /// A signal reads a junction variable from an element that is not a junction.
    #[error("signal `{signal}` reads the common variable of `{element}`, which is not a junction")]
    SignalFromNonJunction {
        /// The signal.
        signal: String,
        /// The element.
        element: String,
    },
    /// A law of the wrong form for its element.
    #[error("{symbol} `{element}` cannot have a {form} law")]
    LawDoesNotFit {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
        /// The law's form.
        form: String,
    },
    /// A preferred R form on an element that is not an R.
    #[error("{symbol} `{element}` is not an R: only R elements take a preferred causal form")]
    PreferenceOnNonResistor {
        /// The element.
        element: String,
        /// Its symbol.
        symbol: String,
    },
}

/// Every problem [`crate::BondGraph::validate`] found, in a deterministic order.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{} problem(s) in the bond graph: {}", .0.len(), join(.0))]
pub struct ValidationErrors(pub Vec<GraphError>);

fn join(errors: &[GraphError]) -> String {
    errors
        .iter()
        .map(|e| e.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}
