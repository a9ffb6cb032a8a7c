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

pub use causality;
pub use expr;
pub use graph;
pub use model;
pub use report;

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

/// Read a model file and [`check_source`] it.
pub fn check_file(path: &Path) -> Result<Checked, LoadError> {
    let display = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| LoadError::Io {
        path: display.clone(),
        source,
    })?;
    check_source(&display, &text)
}
