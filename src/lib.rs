//! hydrobond: design the dynamics of hydraulic control systems with power bond graphs.
//!
//! This is the facade: it re-exports the stage crates and offers the pipeline functions the
//! `hydrobond` CLI uses, so a library user can run the same steps the CLI runs.
//! It holds no modelling logic of its own.
//!
//! # Example
//! ```
//! let source = std::fs::read_to_string(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/examples/valve_cylinder_load.hbm"
//! ))?;
//! let checked = hydrobond::check_source("valve_cylinder_load.hbm", &source)?;
//! assert!(checked.causal.report().is_valid());
//! assert_eq!(checked.graph.distinct_power_variables(), 10);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Crate features
//! None.

#![deny(missing_docs)]

pub use algebra;
pub use analysis;
pub use causality;
pub use codegen;
pub use design;
pub use expr;
pub use graph;
pub use model;
pub use report;
pub use solve;

mod simulate;
pub mod sweep;
pub use simulate::{
    Column, FUSE_AFTER_CALLS, SimulateError, Simulation, SimulationConfig, simulate,
};

use std::path::Path;

/// A model that has been parsed, built into a bond graph and had causality assigned.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The bond graph built from the model.
    pub graph: graph::BondGraph,
    /// The causal strokes and their report.
    pub causal: causality::CausalGraph,
}

/// Why a model could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Io {
        /// The path given.
        path: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// The model text or JSON is wrong; every diagnostic is listed.
    #[error("{0}")]
    Model(model::Diagnostics),
}

/// Parse model text (`.hbm`, or JSON when `path` ends in `.json`), build the bond graph and
/// assign causality.
pub fn check_source(path: &str, text: &str) -> Result<Checked, LoadError> {
    let graph = model::build_source(path, text).map_err(LoadError::Model)?;
    let causal = causality::assign(&graph);
    Ok(Checked { graph, causal })
}

/// A model carried through to its equations: the book's set and the reduced state model.
#[derive(Debug, Clone)]
pub struct Derived {
    /// The bond graph and its causality.
    pub checked: Checked,
    /// The book's equation set: one equation per distinct power variable.
    pub equations: algebra::EquationSet,
    /// The reduced state model `dx/dt = f(t, x, u, p)` with its Jacobian.
    pub state: algebra::StateModel,
}

/// Why a model could not be carried through to its equations.
#[derive(Debug, thiserror::Error)]
pub enum DeriveError {
    /// The model could not be loaded.
    #[error(transparent)]
    Load(#[from] LoadError),
    /// The causality has conflicts, so the model has no valid equation set.
    #[error(
        "{path}: the causality has conflicts, so there is no equation set; run `hydrobond check` for the report"
    )]
    Conflicts {
        /// The model's path.
        path: String,
    },
    /// Deriving or reducing the equations failed.
    #[error("{path}: {source}")]
    Algebra {
        /// The model's path.
        path: String,
        /// What went wrong, naming the element or bond.
        source: algebra::AlgebraError,
    },
}

/// [`check_source`], then derive the book's equation set and reduce it to the state model.
///
/// A problem with an `init` line that only the equations can tell (a name that is not a state,
/// a value of the wrong dimension) is reported as a model diagnostic at that line
/// ([`LoadError::Model`]), like the problems the model builder finds.
pub fn derive_source(path: &str, text: &str) -> Result<Derived, DeriveError> {
    let model = model::parse_source(path, text).map_err(LoadError::Model)?;
    let graph = model.to_bond_graph().map_err(LoadError::Model)?;
    let causal = causality::assign(&graph);
    let checked = Checked { graph, causal };
    if !checked.causal.is_valid() {
        return Err(DeriveError::Conflicts {
            path: path.to_string(),
        });
    }
    let algebra_error = |source| DeriveError::Algebra {
        path: path.to_string(),
        source,
    };
    let equations = algebra::derive(&checked.graph, &checked.causal).map_err(algebra_error)?;
    let state = algebra::reduce(&equations).map_err(|error| {
        let Some(decl) = error.initial_value_name().and_then(|name| model.init(name)) else {
            return algebra_error(error);
        };
        use algebra::AlgebraError as E;
        let (span, help) = match &error {
            E::InitialValueDimension { expected, .. } => (
                decl.value_span,
                format!("write the value in a unit of {expected}, or as an expression of parameters in {expected}"),
            ),
            E::InitialValueInconsistent { .. } | E::InitialValueReads { .. } => (
                decl.value_span,
                "an initial value is an expression of parameters with one dimension, the state's".to_string(),
            ),
            _ => (
                decl.name_span,
                "give initial values to states only; the other variables follow from them".to_string(),
            ),
        };
        let diagnostic = model::Diagnostic::new(&model.source, span, error.to_string()).with_help(help);
        DeriveError::Load(LoadError::Model(model::Diagnostics(vec![diagnostic])))
    })?;
    Ok(Derived {
        checked,
        equations,
        state,
    })
}

/// Read a model file and [`derive_source`] it.
pub fn derive_file(path: &Path) -> Result<Derived, DeriveError> {
    let (display, text) = read(path)?;
    derive_source(&display, &text)
}

fn read(path: &Path) -> Result<(String, String), LoadError> {
    let display = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Io {
        path: display.clone(),
        source,
    })?;
    Ok((display, text))
}

/// Read a model file and [`check_source`] it.
pub fn check_file(path: &Path) -> Result<Checked, LoadError> {
    let (display, text) = read(path)?;
    check_source(&display, &text)
}
