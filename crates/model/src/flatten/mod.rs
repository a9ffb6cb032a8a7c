//! Flattening: a model with components and instances into one flat [`Model`] with dotted names,
//! before anything is built.
//!
//! Every name an instance declares gets the instance's prefix (`RV1.Rr`, `RV1.Qr`,
//! `Pump.RV.Pset`); every span keeps its bytes and records its scope, so a diagnostic the
//! builder makes inside a component also points at the `use` of its instance
//! ([`Source::scopes`]). A bond to `INST.port` becomes a bond to the element the port is `at`.
//! Then adjacent like junctions merge, as the book does (§5.4): a bond between two 0-junctions
//! (or two 1-junctions) that names nothing is removed and the two junctions become one.

mod expand;
mod merge;
mod ports;
#[cfg(test)]
mod tests;

use crate::diagnostic::{Decorate, Diagnostics, Sink};
use crate::document::{ComponentDecl, Domain, Model, Requirement};
use crate::span::{Scope, Source, Span};
use std::collections::BTreeMap;

/// A model flattened: one flat [`Model`] (no components, no instances, dotted names), the
/// port connections it was made with, and the junctions that merged.
#[derive(Debug, Clone, PartialEq)]
pub struct Flattened {
    /// The flat model; its [`Source::scopes`] name every instance.
    pub model: Model,
    /// Every bond to an instance's port, in the order written.
    pub ports: Vec<PortConnection>,
    /// The like junctions that merged, in the order merged.
    pub merged: Vec<JunctionMerge>,
    /// Variable names written inside an instance for a variable the outside names too: the
    /// inner name (`RV1.Pr`) reads as the outer one (`P`).
    pub(crate) aliases: BTreeMap<String, String>,
}

/// One bond from outside to a port of an instance.
#[derive(Debug, Clone, PartialEq)]
pub struct PortConnection {
    /// The instance (`RV1`, `Pump.RV`).
    pub instance: String,
    /// Its component (`ReliefValve`).
    pub component: String,
    /// The port (`inlet`).
    pub port: String,
    /// The port's domain.
    pub domain: Domain,
    /// The causality the port requires, if it declares one.
    pub requires: Option<Requirement>,
    /// The flat name of the bond (`b3`); for a signal port, the flat name of the signal.
    pub bond: String,
    /// The flat name of the element inside the instance the bond reaches (`RV1.J`).
    pub inner: String,
    /// The flat name of the element at the other end of the bond.
    pub outer: String,
    /// The bond's link (or the signal's target) in the source.
    pub span: Span,
    /// The port's declaration, in the instance's scope.
    pub port_span: Span,
}

impl PortConnection {
    /// `RV1.inlet`.
    pub fn port_path(&self) -> String {
        format!("{}.{}", self.instance, self.port)
    }
}

/// Two like junctions joined by a bond that became one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JunctionMerge {
    /// The junction kept (the one declared first).
    pub kept: String,
    /// The junction merged into it.
    pub removed: String,
    /// The bond that joined them, now gone.
    pub bond: String,
}

/// A problem found while flattening, before it becomes a [`crate::Diagnostic`].
struct Problem {
    span: Span,
    message: String,
    help: Option<String>,
    element: Option<String>,
}

/// The flattener's state: the components by name, the flat model being written and what it
/// found.
pub(crate) struct Flattener<'m> {
    components: BTreeMap<&'m str, &'m ComponentDecl>,
    source: Source,
    problems: Vec<Problem>,
    out: Model,
    ports: Vec<PortConnection>,
    aliases: BTreeMap<String, String>,
    /// Instances left out (unknown or recursive component), by full prefix: bonds to their
    /// ports are not reported again.
    skipped: Vec<String>,
    /// The cycles reported, each as its sorted component names.
    cycles: Vec<Vec<String>>,
}

pub(crate) fn flatten(model: &Model) -> Result<Flattened, Diagnostics> {
    let mut source = model.source.clone();
    source.scopes = vec![Scope::default()];
    let mut f = Flattener {
        components: BTreeMap::new(),
        source,
        problems: Vec::new(),
        out: Model {
            title: model.title.clone(),
            inputs: model.inputs.clone(),
            tables: model.tables.clone(),
            ..Model::default()
        },
        ports: Vec::new(),
        aliases: BTreeMap::new(),
        skipped: Vec::new(),
        cycles: Vec::new(),
    };
    f.declare_components(model);
    f.check_cycles(model);
    let mut stack = Vec::new();
    let body = expand::Body::of_model(model);
    f.expand(body.params, &body, 0, "", &mut stack);
    f.check_domains();
    let merged = if f.problems.is_empty() {
        f.merge_junctions()
    } else {
        Vec::new()
    };
    let Flattener {
        source,
        problems,
        mut out,
        ports,
        aliases,
        ..
    } = f;
    let mut sink = Sink::new(&source);
    for p in problems {
        let d = sink.error(p.span, p.message);
        if let Some(help) = p.help {
            d.help(help);
        }
        if let Some(element) = p.element {
            d.element(&element);
        }
    }
    sink.finish()?;
    out.source = source;
    Ok(Flattened {
        model: out,
        ports,
        merged,
        aliases,
    })
}

impl<'m> Flattener<'m> {
    fn problem(&mut self, span: Span, message: impl Into<String>) -> &mut Problem {
        self.problems.push(Problem {
            span,
            message: message.into(),
            help: None,
            element: None,
        });
        let last = self.problems.len() - 1;
        &mut self.problems[last]
    }

    /// The line of `span` in its text, for "declared on line N" hints.
    fn on_line(&self, span: Span) -> String {
        self.source
            .locate(span)
            .map_or(String::new(), |l| format!(" on line {}", l.line))
    }

    /// Register every component by name, reporting duplicates and ports bonded nowhere.
    fn declare_components(&mut self, model: &'m Model) {
        for component in &model.components {
            if let Some(first) = self.components.get(component.name.as_str()) {
                let help = format!(
                    "`{}` is already defined{}; give the second another name",
                    component.name,
                    self.on_line(first.name_span)
                );
                self.problem(
                    component.name_span,
                    format!("duplicate component `{}`", component.name),
                )
                .help = Some(help);
                continue;
            }
            self.components.insert(&component.name, component);
            self.check_port_declarations(component);
        }
    }

    /// Report a component that uses itself, directly or through others, at the `use` that
    /// closes the cycle; such a `use` is then not expanded.
    fn check_cycles(&mut self, model: &'m Model) {
        for component in &model.components {
            let mut path = vec![component.name.as_str()];
            self.find_cycle(component, &mut path);
        }
    }

    fn find_cycle(&mut self, component: &'m ComponentDecl, path: &mut Vec<&'m str>) {
        for use_decl in &component.uses {
            let Some(&used) = self.components.get(use_decl.component.as_str()) else {
                continue;
            };
            if used.name == path[0] {
                let mut members: Vec<String> = path.iter().map(|s| s.to_string()).collect();
                members.sort();
                if self.cycles.contains(&members) {
                    continue; // The same cycle, met from another of its components.
                }
                self.cycles.push(members);
                let mut chain: Vec<&str> = path.clone();
                chain.push(&used.name);
                let message = format!("component `{}` uses itself: {}", path[0], chain.join(" → "));
                self.problem(use_decl.component_span, message).help = Some(
                    "a component cannot contain itself; break the cycle by removing this `use`"
                        .to_string(),
                );
                continue;
            }
            if path.contains(&used.name.as_str()) {
                continue; // A cycle not through path[0]: reported from its own start.
            }
            path.push(&used.name);
            self.find_cycle(used, path);
            path.pop();
        }
    }

    /// Whether expanding `component` inside the components on `stack` would recurse.
    fn recursive(stack: &[&str], component: &str) -> bool {
        stack.contains(&component)
    }
}

/// `name` with `prefix.` in front, or `name` alone at the top level.
pub(crate) fn prefixed(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// Who sets a bond's effort and flow after causality: the names of the two elements (the
/// `effort_set_by` and `flow_set_by` of a causality report row).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BondCausality<'a> {
    /// The element that sets the bond's effort.
    pub effort_set_by: &'a str,
    /// The element that sets the bond's flow.
    pub flow_set_by: &'a str,
}

impl Flattened {
    /// Build the flat model's bond graph (see [`Model::to_bond_graph`]).
    pub fn to_bond_graph(&self) -> Result<graph::BondGraph, Diagnostics> {
        crate::build::build_flat(self)
    }

    /// Check the causality each port requires (`port shaft: rotational at Rm requires flow`)
    /// against what SCAP gave its bond; `causality` answers for a flat bond name. A port whose
    /// bond has no answer is not checked.
    ///
    /// Each violation is a diagnostic at the bond, with notes at the instance's `use` and at
    /// the port's declaration.
    pub fn check_port_causality<'a>(
        &self,
        causality: impl Fn(&str) -> Option<BondCausality<'a>>,
    ) -> Result<(), Diagnostics> {
        let mut found = Vec::new();
        for port in &self.ports {
            let (Some(requires), Some(row)) = (port.requires, causality(&port.bond)) else {
                continue;
            };
            let (side, set_by) = match requires {
                Requirement::Effort => ("effort", row.effort_set_by),
                Requirement::Flow => ("flow", row.flow_set_by),
            };
            if set_by != port.inner {
                continue;
            }
            let returned = if side == "flow" { "effort" } else { "flow" };
            let message = format!(
                "port `{}` of component `{}` requires its {side} from `{}`, but causality has `{}` set the {side} of bond `{}` and `{}` return the {returned}",
                port.port_path(),
                port.component,
                port.outer,
                port.inner,
                port.bond,
                port.outer
            );
            let help = match side {
                "flow" => format!(
                    "connect it to what sets a flow: an I in integral causality (a load inertia) or a flow source; `{}` must set the {returned}",
                    port.outer
                ),
                _ => format!(
                    "connect it to what sets an effort: a C in integral causality (an oil volume) or an effort source; `{}` must set the {returned}",
                    port.outer
                ),
            };
            let mut d = crate::Diagnostic::new(&self.model.source, port.span, message)
                .with_element(port.inner.clone())
                .with_help(help);
            d.notes.push(crate::Note {
                message: format!("`{}` is declared `requires {side}` here", port.port),
                location: self.model.source.locate(port.port_span),
            });
            found.push(d);
        }
        if found.is_empty() {
            Ok(())
        } else {
            Err(Diagnostics(found))
        }
    }
}
