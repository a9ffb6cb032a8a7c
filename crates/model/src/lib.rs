//! hydrobond's model format: `.hbm` text (and its exact JSON twin) in, a validated
//! [`graph::BondGraph`] out, with every problem reported as a [`Diagnostic`] at its file, line
//! and column.
//!
//! It is not a simulator or a causality checker: it reads what the designer wrote, resolves
//! names, converts units to SI and lowers inputs to expressions of time; SCAP and equations
//! come later in the pipeline. The format is documented in `docs/model-format.md`.
//!
//! # Example
//! The book's inertia load with friction (Fig. 5.10): a force step drives a mass through a
//! 1-junction that also carries viscous friction.
//! ```
//! let text = "\
//! title Inertia load with friction
//! param Kf = 1.57 kN*s/m      # viscous friction coefficient
//! param M  = 141 kg
//! input Fin = step(at: 10 ms, to: 2 kN)
//!
//! Se IN   effort = Fin
//! R  Rf   Ff = Kf*v
//! I  Im   I = M
//!
//! bond IN -> 1:J1 [b1: Fa / v]
//! bond J1 -> Rf   [b2: Ff / _]
//! bond J1 -> Im   [b3: Fm / _]
//! ";
//! let model = model::parse("inertia.hbm", text)?;
//! let graph = model.to_bond_graph()?;
//! assert_eq!(graph.bond_count(), 3);
//! assert_eq!(graph.distinct_power_variables(), 4); // Fa, v, Ff, Fm
//! // The 1-junction's common flow `v` is shared by every bond on it.
//! let b3 = graph.bond_by_name("b3").unwrap();
//! assert_eq!(graph.bond(b3).flow, "v");
//! assert_eq!(graph.parameters()["Kf"].value, 1570.0);
//!
//! // The same model as JSON reads back equal, and builds the same graph.
//! let json = model.to_json();
//! assert_eq!(model::Model::from_json("inertia.json", &json)?, model);
//!
//! // Errors name the file, line and column, and what to try.
//! let bad = text.replace("Kf*v", "Kx*v");
//! let errors = model::parse("inertia.hbm", &bad)?.to_bond_graph().unwrap_err();
//! assert!(errors.to_string().starts_with(
//!     "inertia.hbm:7:14: error: unknown name `Kx` in the law of R `Rf`"));
//! # Ok::<(), model::Diagnostics>(())
//! ```
//!
//! # Entry points
//! - [`parse`]: model text into a [`Model`] (plain data, exactly what the file says).
//! - [`load`]: a `.hbm` or `.json` file into a [`Model`]; [`parse_source`] does the same for
//!   text already in memory, and [`build_source`] goes on to the bond graph.
//! - [`Model::flatten`]: expand components and instances into one flat model with dotted names
//!   (`RV1.Rr`), bond ports, merge adjacent like junctions ([`Flattened`]).
//! - [`Model::to_bond_graph`]: flatten, then resolve, convert and validate into a
//!   [`graph::BondGraph`].
//! - [`Model::to_json`] and [`Model::from_json`]: the JSON twin.
//!
//! Every step collects all the problems it finds before returning them as [`Diagnostics`];
//! none panics on any input.
//!
//! # Crate features
//! None.

#![deny(missing_docs)]
// Tests may unwrap; the library itself never does (clippy checks the non-test build too).
#![cfg_attr(test, allow(clippy::unwrap_used))]

mod build;
mod diagnostic;
mod document;
mod flatten;
mod lexer;
mod parse;
mod span;
mod suggest;

pub use diagnostic::{Diagnostic, Diagnostics, MAX_ECHOED_LINE, Note};
pub use document::{
    BondDecl, ComponentDecl, DerivedDecl, Domain, ElementDecl, InitDecl, InitValue, InputDecl,
    InputFunction, LawDecl, Model, ParamDecl, Point, PortDecl, Preference, Quantity, Requirement,
    SignalDecl, SignalOf, TableDecl, UseArg, UseDecl,
};
pub use flatten::{BondCausality, Flattened, JunctionMerge, PortConnection};
pub use span::{Location, Scope, Source, Span};

use std::path::Path;

/// Parse model text; `path` names the file in diagnostics (it is not read).
///
/// Every syntax error in the file is reported, each at its line and column.
pub fn parse(path: &str, text: &str) -> Result<Model, Diagnostics> {
    parse::parse(path, text)
}

/// Read model text or its JSON form, by the extension of `path` (`.json` is JSON, anything
/// else model text); `path` names the file in diagnostics (it is not read).
pub fn parse_source(path: &str, text: &str) -> Result<Model, Diagnostics> {
    if Path::new(path).extension().is_some_and(|e| e == "json") {
        Model::from_json(path, text)
    } else {
        parse(path, text)
    }
}

/// [`parse_source`] and [`Model::to_bond_graph`] in one step.
pub fn build_source(path: &str, text: &str) -> Result<graph::BondGraph, Diagnostics> {
    parse_source(path, text)?.to_bond_graph()
}

/// Read a model file: JSON when the name ends in `.json`, model text otherwise.
pub fn load(path: impl AsRef<Path>) -> Result<Model, Diagnostics> {
    let path = path.as_ref();
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| {
        let source = Source {
            path: name.clone(),
            text: None,
            scopes: Vec::new(),
        };
        Diagnostics(vec![
            Diagnostic::new(
                &source,
                Span::NONE,
                format!("cannot read the model file: {e}"),
            )
            .with_help("check the path; models are `.hbm` text or `.json`"),
        ])
    })?;
    parse_source(&name, &text)
}

impl Model {
    /// Build the bond graph: resolve every name, convert parameters to SI, lower inputs to
    /// expressions of `t`, parse laws into the graph's expression pool, add signals, then run
    /// [`graph::BondGraph::validate`] and map its errors back to the declarations at fault.
    ///
    /// Every problem is reported; the graph is returned only when there are none.
    ///
    /// A model with components is flattened first ([`Model::flatten`]).
    pub fn to_bond_graph(&self) -> Result<graph::BondGraph, Diagnostics> {
        self.flatten()?.to_bond_graph()
    }

    /// Flatten the model: expand every `use` into its component's elements, bonds and signals
    /// with dotted names (`RV1.Rr`), bond `INST.port` to the element the port is at, check
    /// ports (connected once, like domains) and component parameters, and merge adjacent like
    /// junctions. A model without components flattens to itself, less its merged junctions.
    pub fn flatten(&self) -> Result<Flattened, Diagnostics> {
        flatten::flatten(self)
    }
}

#[cfg(test)]
mod tests;
