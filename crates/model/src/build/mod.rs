//! The builder: a [`Model`] into a validated [`BondGraph`], collecting every diagnostic.
//!
//! The order matters only where later steps read earlier ones: tables (laws call them), values
//! (parameters, derived parameters, inputs), elements, bonds and their variable names, signals,
//! laws, initial values (their targets include the states of nonlinear laws), then the graph's
//! own validation, whose errors are mapped back to declarations.

mod bonds;
mod inits;
mod laws;
mod validate;
mod values;

use crate::diagnostic::{Decorate, Diagnostics, Sink};
use crate::document::Model;
use crate::span::Span;
use graph::{BondGraph, BondId, ElementId};
use std::collections::BTreeMap;

/// Names laws may not use for parameters, inputs, tables or bond variables.
pub(crate) const RESERVED: [(&str, &str); 3] = [
    ("t", "the time"),
    ("e", "a law's shorthand for its element's effort"),
    ("f", "a law's shorthand for its element's flow"),
];

/// What a name in the value namespace is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ValueKind {
    Param,
    Derived,
    Input,
    Table,
}

impl ValueKind {
    pub(crate) fn word(self) -> &'static str {
        match self {
            ValueKind::Param => "parameter",
            ValueKind::Derived => "derived parameter",
            ValueKind::Input => "input",
            ValueKind::Table => "table",
        }
    }
}

/// A name in the value namespace and where it was declared.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Value {
    pub(crate) kind: ValueKind,
    /// The index of the declaration in its list (`Model::params`, …).
    pub(crate) index: usize,
    pub(crate) span: Span,
}

/// A power variable: the bond (and side) that first carries it.
#[derive(Debug, Clone)]
pub(crate) struct Variable {
    pub(crate) bond: String,
    pub(crate) effort: bool,
}

impl Variable {
    pub(crate) fn describe(&self) -> String {
        let side = if self.effort { "effort" } else { "flow" };
        format!("the {side} of {}", self.bond)
    }
}

pub(crate) struct Builder<'m> {
    pub(crate) model: &'m Model,
    pub(crate) sink: Sink<'m>,
    pub(crate) graph: BondGraph,
    pub(crate) values: BTreeMap<String, Value>,
    /// Element name → id and index of its declaration.
    pub(crate) elements: BTreeMap<String, (ElementId, usize)>,
    /// Bond name → id and index of its declaration.
    pub(crate) bonds: BTreeMap<String, (BondId, usize)>,
    /// Power variable name → where it lives.
    pub(crate) variables: BTreeMap<String, Variable>,
    /// Signal names into each element.
    pub(crate) signals_into: BTreeMap<ElementId, Vec<String>>,
}

pub(crate) fn build(model: &Model) -> Result<BondGraph, Diagnostics> {
    let mut b = Builder {
        model,
        sink: Sink::new(&model.source),
        graph: BondGraph::new(),
        values: BTreeMap::new(),
        elements: BTreeMap::new(),
        bonds: BTreeMap::new(),
        variables: BTreeMap::new(),
        signals_into: BTreeMap::new(),
    };
    b.declare_values();
    b.tables();
    b.params();
    b.derived();
    b.inputs();
    b.elements();
    b.bonds();
    b.signals();
    b.laws();
    b.initial_values();
    if b.sink.is_empty() {
        b.validate();
    }
    let Builder { sink, graph, .. } = b;
    sink.finish()?;
    Ok(graph)
}

impl Builder<'_> {
    /// The line of `span`, for "first declared on line N" hints.
    pub(crate) fn line_of(&self, span: Span) -> Option<usize> {
        self.sink.source.locate(span).map(|l| l.line)
    }

    /// `" on line N"` or nothing.
    pub(crate) fn on_line(&self, span: Span) -> String {
        self.line_of(span)
            .map_or(String::new(), |line| format!(" on line {line}"))
    }

    /// Register every parameter, derived parameter, input and table name, reporting duplicates
    /// and reserved or invalid names.
    fn declare_values(&mut self) {
        let model = self.model;
        let names = (model
            .params
            .iter()
            .map(|p| (&p.name, p.name_span, ValueKind::Param)))
        .chain(
            model
                .derived
                .iter()
                .map(|d| (&d.name, d.name_span, ValueKind::Derived)),
        )
        .chain(
            model
                .inputs
                .iter()
                .map(|i| (&i.name, i.name_span, ValueKind::Input)),
        )
        .chain(
            model
                .tables
                .iter()
                .map(|t| (&t.name, t.name_span, ValueKind::Table)),
        );
        let mut names: Vec<_> = names.collect();
        // Each kind's own order gives the index; file order decides which duplicate is first.
        let mut indices = [0usize; 4];
        let mut names: Vec<_> = names
            .drain(..)
            .map(|(name, span, kind)| {
                let slot = &mut indices[kind as usize];
                *slot += 1;
                (name, span, kind, *slot - 1)
            })
            .collect();
        names.sort_by_key(|(_, span, _, _)| span.range().map_or(usize::MAX, |r| r.start));
        for (name, span, kind, index) in names {
            if !self.check_name(name, span, kind.word()) {
                continue;
            }
            if let Some(first) = self.values.get(name) {
                let help = format!(
                    "`{name}` is already the {} declared{}; pick another name",
                    first.kind.word(),
                    self.on_line(first.span)
                );
                self.sink
                    .error(span, format!("duplicate name `{name}`"))
                    .help(help);
                continue;
            }
            self.values
                .insert(name.clone(), Value { kind, index, span });
        }
    }

    /// Check that `name` is an identifier; report and return false otherwise.
    pub(crate) fn check_identifier(&mut self, name: &str, span: Span, what: &str) -> bool {
        if expr::is_identifier(name) {
            return true;
        }
        self.sink
            .error(span, format!("`{name}` is not a valid {what} name"))
            .help("names are ASCII identifiers: a letter or `_`, then letters, digits or `_`");
        false
    }

    /// Check that a name laws can read is an identifier and not reserved; report and return
    /// false otherwise.
    pub(crate) fn check_name(&mut self, name: &str, span: Span, what: &str) -> bool {
        if !self.check_identifier(name, span, what) {
            return false;
        }
        if let Some((_, meaning)) = RESERVED.iter().find(|(r, _)| *r == name) {
            self.sink
                .error(
                    span,
                    format!("`{name}` cannot name a {what}: it is {meaning}"),
                )
                .help("pick another name");
            return false;
        }
        true
    }
}
