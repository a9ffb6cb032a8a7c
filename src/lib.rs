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

pub mod optimize;
pub mod output;
mod physical;
mod simulate;
pub mod sweep;
pub use physical::{PhysicalError, check_physical, physical_parameters};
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
///
/// The model's default values are checked for physical sense ([`check_physical`]): a
/// non-positive capacitance, inertance, volume or area is a diagnostic at its declaration.
/// A model with components is flattened first (dotted names, `model::Model::flatten`); after
/// SCAP, a port whose declared causality (`requires flow`) its connection violates is a model
/// diagnostic at the bond ([`LoadError::Model`]).
pub fn check_source(path: &str, text: &str) -> Result<Checked, LoadError> {
    let model = model::parse_source(path, text).map_err(LoadError::Model)?;
    let flat = model.flatten().map_err(LoadError::Model)?;
    check_flat(&flat)
}

fn check_flat(flat: &model::Flattened) -> Result<Checked, LoadError> {
    let graph = build(flat)?;
    let causal = causality::assign(&graph);
    let report = causal.report();
    flat.check_port_causality(|bond| {
        report.bond(bond).map(|row| model::BondCausality {
            effort_set_by: &row.effort_set_by,
            flow_set_by: &row.flow_set_by,
        })
    })
    .map_err(LoadError::Model)?;
    Ok(Checked { graph, causal })
}

/// Build the bond graph of `model` and check its default values.
fn build(flat: &model::Flattened) -> Result<graph::BondGraph, LoadError> {
    let graph = flat.to_bond_graph().map_err(LoadError::Model)?;
    let model = &flat.model;
    let Err(faults) = check_physical(&graph, &std::collections::BTreeMap::new()) else {
        return Ok(graph);
    };
    let diagnostics = faults
        .iter()
        .map(|fault| {
            let subject = fault.subject();
            let span = match fault {
                PhysicalError::Storage { .. } => model
                    .elements
                    .iter()
                    .find(|e| e.name == subject)
                    .map(|e| e.name_span),
                PhysicalError::Parameter { .. } => model
                    .params
                    .iter()
                    .find(|p| p.name == subject)
                    .map(|p| p.name_span),
            };
            let diagnostic = model::Diagnostic::new(
                &model.source,
                span.unwrap_or(model::Span::NONE),
                fault.to_string(),
            );
            match fault {
                PhysicalError::Storage { element, .. } => diagnostic.with_element(element),
                PhysicalError::Parameter { .. } => diagnostic,
            }
        })
        .collect();
    Err(LoadError::Model(model::Diagnostics(diagnostics)))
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
    let parsed = model::parse_source(path, text).map_err(LoadError::Model)?;
    let flat = parsed.flatten().map_err(LoadError::Model)?;
    let checked = check_flat(&flat)?;
    // `init` lines are looked up by their flat (dotted) names.
    let model = &flat.model;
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
