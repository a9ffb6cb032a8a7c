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
use crate::flatten::Flattened;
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
    /// Variable names that read as another: a name written inside an instance for a variable
    /// the outside (or an earlier instance) names too.
    pub(crate) aliases: BTreeMap<String, String>,
}

/// Build a flattened model's bond graph.
pub(crate) fn build_flat(flat: &Flattened) -> Result<BondGraph, Diagnostics> {
    let model = &flat.model;
    let mut b = Builder {
        model,
        aliases: flat.aliases.clone(),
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

    /// What `name` reads as: itself, or the name it is an alias of.
    pub(crate) fn alias(&self, name: &str) -> String {
        let mut current = name;
        // Aliases point outwards, so a chain ends; the bound guards a malformed table.
        for _ in 0..=self.aliases.len() {
            match self.aliases.get(current) {
                Some(next) if next != current => current = next,
                _ => break,
            }
        }
        current.to_string()
    }

    /// Rename the free variables of an expression written in the scope of `span`: a
    /// component's names get its instance's prefix (`Pset` → `RV1.Pset`), except `keep` (the
    /// time and a law's own shorthands), and aliases read as what they alias.
    pub(crate) fn scoped(&mut self, expr: expr::ExprId, span: Span, keep: &[&str]) -> expr::ExprId {
        let prefix = self
            .model
            .source
            .scopes
            .get(span.scope())
            .map_or(String::new(), |s| s.prefix.clone());
        if prefix.is_empty() && self.aliases.is_empty() {
            return expr;
        }
        let renamed: Vec<(String, String)> = self
            .graph
            .exprs
            .free_vars(expr)
            .into_iter()
            .filter(|name| !keep.contains(&name.as_str()))
            .map(|name| {
                let full = crate::flatten::prefixed(&prefix, &name);
                let full = self.alias(&full);
                (name, full)
            })
            .filter(|(name, full)| name != full)
            .collect();
        if renamed.is_empty() {
            return expr;
        }
        self.graph.exprs.rename_vars(expr, |name| {
            renamed
                .iter()
                .find(|(from, _)| from == name)
                .map(|(_, to)| to.clone())
        })
    }

    /// Check that `name` is an identifier, or a dotted name of identifiers made by flattening
    /// (`RV1.Rr`); report and return false otherwise.
    pub(crate) fn check_identifier(&mut self, name: &str, span: Span, what: &str) -> bool {
        if name.split('.').all(expr::is_identifier) {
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
        // Inside a component the name as written is the last part (`RV1.t` was written `t`).
        let local = name.rsplit('.').next().unwrap_or(name);
        if let Some((_, meaning)) = RESERVED.iter().find(|(r, _)| *r == local) {
            self.sink
                .error(
                    span,
                    format!("`{local}` cannot name a {what}: it is {meaning}"),
                )
                .help("pick another name");
            return false;
        }
        true
    }
}
