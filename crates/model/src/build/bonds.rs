//! Elements, bonds (with the naming of their power variables) and signals.

use super::{Builder, Variable};
use crate::diagnostic::Decorate;
use crate::document::{BondDecl, Preference, SignalDecl, SignalOf};
use crate::span::Span;
use crate::suggest::did_you_mean;
use graph::{Bond, Element, ElementId, ElementKind, RPreference, Signal, SignalSource};
use std::collections::BTreeMap;

/// A bond whose ends resolved, before its variables are named.
struct Resolved<'m> {
    decl: &'m BondDecl,
    index: usize,
    name: String,
    from: ElementId,
    to: ElementId,
}

/// Union–find over variable slots (`2·i` the effort of bond `i`, `2·i + 1` its flow).
struct Slots {
    parent: Vec<usize>,
}

impl Slots {
    fn new(n: usize) -> Slots {
        Slots {
            parent: (0..n).collect(),
        }
    }

    fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] != i {
            self.parent[i] = self.parent[self.parent[i]];
            i = self.parent[i];
        }
        i
    }

    fn union(&mut self, a: usize, b: usize) {
        let (a, b) = (self.find(a), self.find(b));
        // The smaller slot (the earlier bond) stays the root, so defaults follow bond order.
        if a != b {
            self.parent[a.max(b)] = a.min(b);
        }
    }
}

impl<'m> Builder<'m> {
    pub(super) fn elements(&mut self) {
        for (index, decl) in self.model.elements.iter().enumerate() {
            let Some((kind, modulated)) = ElementKind::from_symbol(&decl.kind) else {
                let hint = did_you_mean(
                    &decl.kind,
                    [
                        "Se", "Sf", "R", "C", "I", "TF", "GY", "MTF", "MGY", "0", "1",
                    ],
                );
                self.sink
                    .error(
                        decl.kind_span,
                        format!("unknown element kind `{}`{hint}", decl.kind),
                    )
                    .element(&decl.name)
                    .help(format!("element kinds: {}", ElementKind::SYMBOLS));
                continue;
            };
            if !self.check_identifier(&decl.name, decl.name_span, "element") {
                continue;
            }
            if let Some(&(_, first)) = self.elements.get(&decl.name) {
                let first_span = self.model.elements[first].name_span;
                let help = format!(
                    "`{}` is already declared{}; element names are unique",
                    decl.name,
                    self.on_line(first_span)
                );
                self.sink
                    .error(decl.name_span, format!("duplicate element `{}`", decl.name))
                    .element(&decl.name)
                    .help(help);
                continue;
            }
            let mut element = Element::new(decl.name.clone(), kind);
            element.modulated = modulated;
            element.description = decl.description.clone();
            if let Some(preference) = decl.prefers {
                if kind == ElementKind::Resistor {
                    element.preference = Some(match preference {
                        Preference::Conductance => RPreference::Conductance,
                        Preference::Resistance => RPreference::Resistance,
                    });
                } else {
                    let span = if decl.prefers_span.is_known() {
                        decl.prefers_span
                    } else {
                        decl.name_span
                    };
                    self.sink
                        .error(span, format!("{} `{}` is not an R: only R elements take a preferred causal form", element.symbol(), decl.name))
                        .element(&decl.name)
                        .help("C and I prefer integral causality and sources are fixed; remove `prefers`");
                }
            }
            match self.graph.add_element(element) {
                Ok(id) => {
                    self.elements.insert(decl.name.clone(), (id, index));
                }
                Err(e) => {
                    self.sink
                        .error(decl.name_span, e.to_string())
                        .element(&decl.name);
                }
            }
        }
    }

    /// Resolve an element name at `span`, reporting an unknown one.
    fn element_id(&mut self, name: &str, span: Span) -> Option<ElementId> {
        if let Some(&(id, _)) = self.elements.get(name) {
            return Some(id);
        }
        if self.model.elements.iter().any(|e| e.name == name) {
            return None; // Declared but rejected: already reported.
        }
        let hint = did_you_mean(name, self.model.elements.iter().map(|e| e.name.as_str()));
        self.sink
            .error(span, format!("no element `{name}`{hint}"))
            .help(format!(
                "declare it (e.g. `R {name}  …`), or write `0:{name}` or `1:{name}` for a junction"
            ));
        None
    }

    pub(super) fn bonds(&mut self) {
        let mut resolved: Vec<Resolved<'m>> = Vec::new();
        let mut names: BTreeMap<String, Span> = BTreeMap::new();
        let model = self.model;
        for (index, decl) in model.bonds.iter().enumerate() {
            let name = decl
                .name
                .clone()
                .unwrap_or_else(|| format!("b{}", index + 1));
            let named_ok = self.check_identifier(&name, decl.name_span, "bond");
            if let Some(first) = names.get(&name) {
                let help = format!(
                    "`{name}` already names the bond{}; bond names are unique (unnamed bonds are b1, b2, … by position)",
                    self.on_line(*first)
                );
                self.sink
                    .error(decl.name_span, format!("duplicate bond `{name}`"))
                    .help(help);
                continue;
            }
            names.insert(name.clone(), decl.name_span);
            let from = self.element_id(&decl.from, decl.from_span);
            let to = self.element_id(&decl.to, decl.to_span);
            let (Some(from), Some(to)) = (from, to) else {
                continue;
            };
            if from == to {
                self.sink
                    .error(
                        decl.from_span.to(decl.to_span),
                        format!("bond `{name}` joins `{}` to itself", decl.from),
                    )
                    .element(&decl.from);
                continue;
            }
            if named_ok {
                resolved.push(Resolved {
                    decl,
                    index,
                    name,
                    from,
                    to,
                });
            }
        }
        let variables = self.name_variables(&resolved);
        for (bond, (effort, flow)) in resolved.iter().zip(variables) {
            match self.graph.add_bond(
                bond.from,
                bond.to,
                Bond::with_variables(bond.name.clone(), effort, flow),
            ) {
                Ok(id) => {
                    self.bonds.insert(bond.name.clone(), (id, bond.index));
                }
                Err(e) => {
                    self.sink.error(bond.decl.name_span, e.to_string());
                }
            }
        }
    }

    /// The effort and flow names of every resolved bond: junctions share their common variable
    /// (a 0-junction's effort, a 1-junction's flow), one name per shared variable, either the
    /// one written on some bond or `e_<bond>` / `f_<bond>` of its first bond.
    fn name_variables(&mut self, bonds: &[Resolved<'_>]) -> Vec<(String, String)> {
        let (mut slots, junction_of) = self.share_junction_variables(bonds);
        let mut chosen: BTreeMap<usize, (String, usize)> = BTreeMap::new();
        for slot in 0..2 * bonds.len() {
            let Some((name, span)) = written(&bonds[slot / 2], slot.is_multiple_of(2)) else {
                continue;
            };
            if !self.check_name(&name, span, "variable") {
                continue;
            }
            let root = slots.find(slot);
            match chosen.get(&root) {
                None => {
                    chosen.insert(root, (name, slot));
                }
                Some((first, first_slot)) if *first != name => {
                    let first_span = written(&bonds[first_slot / 2], first_slot.is_multiple_of(2))
                        .map_or(Span::NONE, |(_, s)| s);
                    if first_span.scope() == span.scope() {
                        self.shared_name_conflict(
                            bonds,
                            &junction_of,
                            (first, *first_slot),
                            (&name, slot, span),
                        );
                    } else if self.depth(span) < self.depth(first_span) {
                        // Names written in different scopes for one variable: the outermost
                        // (then the first) is its name, and the others read as it.
                        self.aliases.insert(first.clone(), name.clone());
                        chosen.insert(root, (name, slot));
                    } else {
                        self.aliases.insert(name, first.clone());
                    }
                }
                Some(_) => {}
            }
        }
        let mut class_names: BTreeMap<usize, String> = BTreeMap::new();
        for slot in 0..2 * bonds.len() {
            let root = slots.find(slot);
            if class_names.contains_key(&root) {
                continue;
            }
            let (name, span) = match chosen.get(&root) {
                Some((name, slot)) => {
                    let span = written(&bonds[slot / 2], slot.is_multiple_of(2))
                        .map_or(Span::NONE, |(_, s)| s);
                    (name.clone(), span)
                }
                None => {
                    let side = if root.is_multiple_of(2) { "e" } else { "f" };
                    // Inside an instance the prefix comes first: `RV1.f_b1`, not `f_RV1.b1`.
                    let bond = &bonds[root / 2].name;
                    let name = match bond.rsplit_once('.') {
                        Some((prefix, local)) => format!("{prefix}.{side}_{local}"),
                        None => format!("{side}_{bond}"),
                    };
                    (name, bonds[root / 2].decl.name_span)
                }
            };
            self.register_variable(&name, root, span, bonds);
            class_names.insert(root, name);
        }
        (0..bonds.len())
            .map(|i| {
                let mut name = |slot: usize| {
                    class_names
                        .get(&slots.find(slot))
                        .cloned()
                        .unwrap_or_default()
                };
                (name(2 * i), name(2 * i + 1))
            })
            .collect()
    }

    /// How deep in instances `span` was written: 0 in the model, 1 in `RV1`, 2 in `Pump.RV`.
    fn depth(&self, span: Span) -> usize {
        self.model.source.scopes.get(span.scope()).map_or(0, |s| {
            if s.prefix.is_empty() {
                0
            } else {
                s.prefix.split('.').count()
            }
        })
    }

    /// Union the variable slots junctions share, and note a junction of each shared slot.
    fn share_junction_variables(&self, bonds: &[Resolved<'_>]) -> (Slots, BTreeMap<usize, String>) {
        let mut slots = Slots::new(2 * bonds.len());
        let mut junction_of: BTreeMap<usize, String> = BTreeMap::new();
        let mut by_element: BTreeMap<ElementId, Vec<usize>> = BTreeMap::new();
        for (i, b) in bonds.iter().enumerate() {
            by_element.entry(b.from).or_default().push(i);
            by_element.entry(b.to).or_default().push(i);
        }
        for (element, members) in &by_element {
            let e = self.graph.element(*element);
            let side = match e.kind {
                ElementKind::ZeroJunction => 0,
                ElementKind::OneJunction => 1,
                _ => continue,
            };
            for pair in members.windows(2) {
                slots.union(2 * pair[0] + side, 2 * pair[1] + side);
            }
            for &m in members {
                junction_of
                    .entry(2 * m + side)
                    .or_insert_with(|| e.name.clone());
            }
        }
        (slots, junction_of)
    }

    fn shared_name_conflict(
        &mut self,
        bonds: &[Resolved<'_>],
        junction_of: &BTreeMap<usize, String>,
        first: (&str, usize),
        second: (&str, usize, Span),
    ) {
        let (name, slot, span) = second;
        let side = if slot.is_multiple_of(2) {
            "effort"
        } else {
            "flow"
        };
        let junction = junction_of.get(&slot).map_or("a junction", String::as_str);
        let kind = if slot.is_multiple_of(2) {
            "0-junction"
        } else {
            "1-junction"
        };
        let message = format!(
            "the {side} of {} is the common {side} of {kind} `{junction}`, already named `{}` on {}",
            bonds[slot / 2].name,
            first.0,
            bonds[first.1 / 2].name
        );
        self.sink
            .error(span, message)
            .element(junction)
            .help(format!("the bonds of a {kind} share one {side}: name it `{}` here too, or name it on one bond only (`{name}` cannot be a second name)", first.0));
    }

    /// Remember the variable (slot `root`, its first bond) named `name`, reporting a name given
    /// to two different variables or shared with a parameter, input or table.
    fn register_variable(&mut self, name: &str, root: usize, span: Span, bonds: &[Resolved<'_>]) {
        let variable = Variable {
            bond: bonds[root / 2].name.clone(),
            effort: root.is_multiple_of(2),
        };
        if let Some(value) = self.values.get(name) {
            let help = format!(
                "rename one: laws could not tell them apart (the {} is declared{})",
                value.kind.word(),
                self.on_line(value.span)
            );
            self.sink
                .error(
                    span,
                    format!(
                        "`{name}`, {}, has the name of {} `{name}`",
                        variable.describe(),
                        value.kind.word()
                    ),
                )
                .help(help);
            return;
        }
        if let Some(existing) = self.variables.get(name) {
            let message = format!(
                "`{name}` names two different power variables: {} and {}",
                existing.describe(),
                variable.describe()
            );
            self.sink
                .error(span, message)
                .help("bonds share a variable only through a junction (a 0-junction's effort, a 1-junction's flow); rename one");
            return;
        }
        self.variables.insert(name.to_string(), variable);
    }

    pub(super) fn signals(&mut self) {
        for decl in &self.model.signals {
            let Some(target) = self.element_id(&decl.to, decl.to_span) else {
                continue;
            };
            if !self.check_name(&decl.name, decl.name_span, "signal") {
                continue;
            }
            let Some(source) = self.signal_source(decl) else {
                continue;
            };
            if !self.signal_name_free(decl, source) {
                continue;
            }
            let signal = Signal {
                name: decl.name.clone(),
                source,
                target,
            };
            match self.graph.add_signal(signal) {
                Ok(()) => self
                    .signals_into
                    .entry(target)
                    .or_default()
                    .push(decl.name.clone()),
                Err(e) => {
                    self.sink
                        .error(decl.name_span, e.to_string())
                        .element(&decl.to);
                }
            }
        }
    }

    /// Where a signal's variable comes from: a bond first, else a junction's common variable.
    fn signal_source(&mut self, decl: &SignalDecl) -> Option<SignalSource> {
        let name = decl.of.name();
        if let Some(&(bond, _)) = self.bonds.get(name) {
            return Some(match decl.of {
                SignalOf::Effort(_) => SignalSource::Effort(bond),
                SignalOf::Flow(_) => SignalSource::Flow(bond),
                SignalOf::Displacement(_) => SignalSource::Displacement(bond),
                SignalOf::Momentum(_) => SignalSource::Momentum(bond),
            });
        }
        let Some(&(element, _)) = self.elements.get(name) else {
            let candidates = self
                .bonds
                .keys()
                .chain(self.elements.keys())
                .map(String::as_str);
            let hint = did_you_mean(name, candidates);
            self.sink
                .error(decl.of_span, format!("no bond or junction `{name}`{hint}"))
                .help("a signal reads a bond's variable (`effort of b4`) or a junction's common variable (`effort of J0`)");
            return None;
        };
        let kind = self.graph.element(element).kind;
        let common = match kind {
            ElementKind::ZeroJunction => "effort",
            ElementKind::OneJunction => "flow",
            _ => {
                self.sink
                    .error(
                        decl.of_span,
                        format!("`{name}` is an element, not a bond or a junction"),
                    )
                    .element(name)
                    .help(format!(
                        "read the variable of one of its bonds instead, e.g. `{} of b1`",
                        decl.of.word()
                    ));
                return None;
            }
        };
        if decl.of.word() != common {
            self.sink
                .error(
                    decl.of_span,
                    format!(
                        "the common variable of {}-junction `{name}` is its {common}, not its {}",
                        if common == "effort" { 0 } else { 1 },
                        decl.of.word()
                    ),
                )
                .element(name)
                .help(format!(
                    "write `{common} of {name}`, or read a bond's {} (`{} of b1`)",
                    decl.of.word(),
                    decl.of.word()
                ));
            return None;
        }
        Some(SignalSource::Junction(element))
    }

    /// A signal's name must not be a parameter's, input's or table's, nor another power
    /// variable's than the one it carries.
    fn signal_name_free(&mut self, decl: &SignalDecl, source: SignalSource) -> bool {
        let name = &decl.name;
        if let Some(value) = self.values.get(name) {
            let help = format!(
                "rename the signal (the {} is declared{})",
                value.kind.word(),
                self.on_line(value.span)
            );
            self.sink
                .error(
                    decl.name_span,
                    format!(
                        "signal `{name}` has the name of {} `{name}`",
                        value.kind.word()
                    ),
                )
                .help(help);
            return false;
        }
        let Some(variable) = self.variables.get(name) else {
            return true;
        };
        let carried = match source {
            SignalSource::Effort(b) => Some(self.graph.bond(b).effort.clone()),
            SignalSource::Flow(b) => Some(self.graph.bond(b).flow.clone()),
            SignalSource::Junction(j) => self.graph.bonds_at(j).first().map(|(b, _)| {
                let bond = self.graph.bond(*b);
                if self.graph.element(j).kind == ElementKind::ZeroJunction {
                    bond.effort.clone()
                } else {
                    bond.flow.clone()
                }
            }),
            SignalSource::Displacement(_) | SignalSource::Momentum(_) => None,
        };
        if carried.as_deref() == Some(name.as_str()) {
            return true;
        }
        let message = format!(
            "signal `{name}` has the name of {}, a different power variable",
            variable.describe()
        );
        self.sink
            .error(decl.name_span, message)
            .help("a signal may share its name only with the variable it carries; rename it");
        false
    }
}

/// The name written on a bond for its effort (or flow), with its span.
fn written(bond: &Resolved<'_>, effort: bool) -> Option<(String, Span)> {
    let (name, span) = if effort {
        (&bond.decl.effort, bond.decl.effort_span)
    } else {
        (&bond.decl.flow, bond.decl.flow_span)
    };
    let span = if span.is_known() {
        span
    } else {
        bond.decl.name_span
    };
    name.clone().map(|n| (n, span))
}
