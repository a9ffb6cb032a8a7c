//! One scope's declarations copied into the flat model with its prefix, and its instances
//! expanded in turn.

use super::{Flattener, PortConnection, prefixed};
use crate::document::{
    BondDecl, ComponentDecl, DerivedDecl, Domain, ElementDecl, InitDecl, InitValue, LawDecl, Model,
    ParamDecl, PortDecl, Quantity, SignalDecl, SignalOf, UseArg, UseDecl,
};
use crate::span::{Scope, Span};
use crate::suggest::did_you_mean;
use std::collections::BTreeMap;

/// Law objects that are words of the format, not variable names: never prefixed.
const OBJECT_WORDS: [&str; 7] = ["effort", "flow", "e", "f", "C", "I", "modulus"];

/// The declarations of one scope: the model itself or a component's body.
pub(super) struct Body<'a> {
    pub(super) params: &'a [ParamDecl],
    derived: &'a [DerivedDecl],
    elements: &'a [ElementDecl],
    bonds: &'a [BondDecl],
    signals: &'a [SignalDecl],
    inits: &'a [InitDecl],
    uses: &'a [UseDecl],
}

impl<'a> Body<'a> {
    pub(super) fn of_model(model: &'a Model) -> Body<'a> {
        Body {
            params: &model.params,
            derived: &model.derived,
            elements: &model.elements,
            bonds: &model.bonds,
            signals: &model.signals,
            inits: &model.inits,
            uses: &model.uses,
        }
    }

    fn of_component(component: &'a ComponentDecl) -> Body<'a> {
        Body {
            params: &component.params,
            derived: &component.derived,
            elements: &component.elements,
            bonds: &component.bonds,
            signals: &component.signals,
            inits: &component.inits,
            uses: &component.uses,
        }
    }
}

/// An instance used in the scope being expanded.
struct Instance<'m> {
    decl: &'m UseDecl,
    component: &'m ComponentDecl,
    scope: usize,
    prefix: String,
    /// How many bonds (or signals) reach each port, and the span of the first.
    connections: BTreeMap<&'m str, (usize, Span)>,
}

/// One end of a bond after resolution: the flat element, and the port it went through.
struct End<'m> {
    element: String,
    port: Option<(&'m PortDecl, usize)>,
}

impl<'m> Flattener<'m> {
    /// Copy `body` into the flat model under `prefix`, its spans in `scope`, then expand each
    /// of its instances. `stack` holds the components being expanded, outermost first.
    pub(super) fn expand(
        &mut self,
        params: &[ParamDecl],
        body: &Body<'m>,
        scope: usize,
        prefix: &str,
        stack: &mut Vec<&'m str>,
    ) {
        let s = |span: Span| span.in_scope(scope);
        for param in params {
            self.out.params.push(ParamDecl {
                name: prefixed(prefix, &param.name),
                value: quantity_in(&param.value, scope),
                name_span: s(param.name_span),
                ..param.clone()
            });
        }
        self.copy_derived(body.derived, scope, prefix);
        let mut instances = self.instances(body, scope, prefix, stack);
        for element in body.elements {
            self.out.elements.push(element_in(element, scope, prefix));
        }
        for (index, bond) in body.bonds.iter().enumerate() {
            self.bond(bond, index, scope, prefix, &mut instances);
        }
        for signal in body.signals {
            self.signal(signal, scope, prefix, &mut instances);
        }
        for init in body.inits {
            self.out.inits.push(InitDecl {
                name: prefixed(prefix, &init.name),
                value: init_value_in(&init.value, scope),
                name_span: s(init.name_span),
                value_span: s(init.value_span),
                ..init.clone()
            });
        }
        for instance in instances.values() {
            self.check_connections(instance);
        }
        for instance in instances.into_values() {
            self.expand_instance(&instance, scope, stack);
        }
    }

    fn copy_derived(&mut self, derived: &[DerivedDecl], scope: usize, prefix: &str) {
        for d in derived {
            self.out.derived.push(DerivedDecl {
                name: prefixed(prefix, &d.name),
                name_span: d.name_span.in_scope(scope),
                expr_span: d.expr_span.in_scope(scope),
                ..d.clone()
            });
        }
    }

    /// The instances `body` uses, each with a new scope; unknown components, duplicate
    /// instance names and recursive uses are reported and left out.
    fn instances(
        &mut self,
        body: &Body<'m>,
        scope: usize,
        prefix: &str,
        stack: &[&'m str],
    ) -> BTreeMap<&'m str, Instance<'m>> {
        let mut instances: BTreeMap<&'m str, Instance<'m>> = BTreeMap::new();
        let elements: BTreeMap<&str, Span> = body
            .elements
            .iter()
            .map(|e| (e.name.as_str(), e.name_span))
            .collect();
        for decl in body.uses {
            let Some(&component) = self.components.get(decl.component.as_str()) else {
                self.skipped.push(prefixed(prefix, &decl.name));
                let hint = did_you_mean(&decl.component, self.components.keys().copied());
                let known: Vec<&str> = self.components.keys().copied().collect();
                let help = if known.is_empty() {
                    format!("define it first: `component {}` … `end`", decl.component)
                } else {
                    format!("the components are: {}", known.join(", "))
                };
                self.problem(
                    decl.component_span.in_scope(scope),
                    format!("unknown component `{}`{hint}", decl.component),
                )
                .help = Some(help);
                continue;
            };
            if let Some(first) = instances.get(decl.name.as_str()) {
                let help = format!(
                    "`{}` is already an instance{}; instance names are unique in their scope",
                    decl.name,
                    self.on_line(first.decl.name_span.in_scope(scope))
                );
                self.problem(
                    decl.name_span.in_scope(scope),
                    format!("duplicate instance `{}`", decl.name),
                )
                .help = Some(help);
                continue;
            }
            if let Some(&element_span) = elements.get(decl.name.as_str()) {
                let help = format!(
                    "`{}` is also the element declared{}; rename one, so `{}.…` means one thing",
                    decl.name,
                    self.on_line(element_span.in_scope(scope)),
                    decl.name
                );
                self.problem(
                    decl.name_span.in_scope(scope),
                    format!("the instance name `{}` collides with an element", decl.name),
                )
                .help = Some(help);
                self.skipped.push(prefixed(prefix, &decl.name));
                continue;
            }
            if Self::recursive(stack, &component.name) {
                self.skipped.push(prefixed(prefix, &decl.name));
                continue; // Reported once by `check_cycles`.
            }
            self.source.scopes.push(Scope {
                prefix: prefixed(prefix, &decl.name),
                component: component.name.clone(),
                use_span: decl.name_span.in_scope(scope),
            });
            instances.insert(
                &decl.name,
                Instance {
                    decl,
                    component,
                    scope: self.source.scopes.len() - 1,
                    prefix: prefixed(prefix, &decl.name),
                    connections: BTreeMap::new(),
                },
            );
        }
        instances
    }

    fn bond(
        &mut self,
        bond: &'m BondDecl,
        index: usize,
        scope: usize,
        prefix: &str,
        instances: &mut BTreeMap<&'m str, Instance<'m>>,
    ) {
        let s = |span: Span| span.in_scope(scope);
        let name = prefixed(
            prefix,
            &bond
                .name
                .clone()
                .unwrap_or_else(|| format!("b{}", index + 1)),
        );
        let link = s(bond.from_span.to(bond.to_span));
        let from = self.end(&bond.from, s(bond.from_span), link, prefix, instances);
        let to = self.end(&bond.to, s(bond.to_span), link, prefix, instances);
        let (Some(from), Some(to)) = (from, to) else {
            return;
        };
        let mut flat = BondDecl {
            name: Some(name.clone()),
            from: from.element.clone(),
            to: to.element.clone(),
            effort: bond.effort.as_ref().map(|n| prefixed(prefix, n)),
            flow: bond.flow.as_ref().map(|n| prefixed(prefix, n)),
            from_span: s(bond.from_span),
            to_span: s(bond.to_span),
            name_span: s(bond.name_span),
            effort_span: s(bond.effort_span),
            flow_span: s(bond.flow_span),
        };
        for (end, other) in [(&from, &to), (&to, &from)] {
            let Some((port, port_scope)) = end.port else {
                continue;
            };
            self.port_names(&mut flat, port, port_scope, &end.element);
            let instance = instance_of(&end.element, &port.at);
            let component = self.scope_component(port_scope);
            self.ports.push(PortConnection {
                instance,
                component,
                port: port.name.clone(),
                domain: port.domain,
                requires: port.requires,
                bond: name.clone(),
                inner: end.element.clone(),
                outer: other.element.clone(),
                span: link,
                port_span: port.name_span.in_scope(port_scope),
            });
        }
        self.out.bonds.push(flat);
    }

    fn scope_component(&self, scope: usize) -> String {
        self.source
            .scopes
            .get(scope)
            .map_or(String::new(), |s| s.component.clone())
    }

    /// The port bond's variable names written on the port: used where the outside names
    /// none, else read as the outside's names (aliases).
    fn port_names(&mut self, flat: &mut BondDecl, port: &PortDecl, port_scope: usize, inner: &str) {
        let prefix = inner
            .strip_suffix(&port.at)
            .map_or("", |p| p.trim_end_matches('.'));
        let sides = [
            (
                &port.effort,
                port.effort_span,
                &mut flat.effort,
                &mut flat.effort_span,
            ),
            (
                &port.flow,
                port.flow_span,
                &mut flat.flow,
                &mut flat.flow_span,
            ),
        ];
        for (inner_name, inner_span, outer_name, outer_span) in sides {
            let Some(inner_name) = inner_name else {
                continue;
            };
            let inner_name = prefixed(prefix, inner_name);
            match outer_name {
                Some(outer) => {
                    self.aliases.insert(inner_name, outer.clone());
                }
                None => {
                    *outer_name = Some(inner_name);
                    *outer_span = inner_span.in_scope(port_scope);
                }
            }
        }
    }

    /// Resolve one end of a bond: a plain name in this scope, or `INST.port`.
    fn end(
        &mut self,
        name: &str,
        span: Span,
        link: Span,
        prefix: &str,
        instances: &mut BTreeMap<&'m str, Instance<'m>>,
    ) -> Option<End<'m>> {
        let Some((instance_name, port_name)) = name.split_once('.') else {
            return Some(End {
                element: prefixed(prefix, name),
                port: None,
            });
        };
        if !self.skipped.is_empty() && self.skipped.contains(&prefixed(prefix, instance_name)) {
            return None;
        }
        let port = self.port_of(instance_name, port_name, span, instances)?;
        if port.domain == Domain::Signal {
            self.problem(
                span,
                format!("`{name}` is a signal port; a power bond cannot reach it"),
            )
            .help = Some(format!(
                "carry a variable into it with a signal: `signal X = effort of b1 -> {name}`"
            ));
            return None;
        }
        let instance = instances.get_mut(instance_name)?;
        let count = instance.connections.entry(&port.name).or_insert((0, link));
        count.0 += 1;
        if count.0 == 2 {
            let first = count.1;
            let help = format!(
                "a port takes one bond; it is bonded{} already. Bond to a junction and bond the junction to the port",
                self.on_line(first)
            );
            self.problem(link, format!("port `{name}` is connected twice"))
                .help = Some(help);
        }
        let scope = instance.scope;
        Some(End {
            element: prefixed(&instance.prefix, &port.at),
            port: Some((port, scope)),
        })
    }

    /// The port `port_name` of instance `instance_name`, reporting an unknown one.
    fn port_of(
        &mut self,
        instance_name: &str,
        port_name: &str,
        span: Span,
        instances: &BTreeMap<&'m str, Instance<'m>>,
    ) -> Option<&'m PortDecl> {
        let Some(instance) = instances.get(instance_name) else {
            let hint = did_you_mean(instance_name, instances.keys().copied());
            self.problem(span, format!("no instance `{instance_name}`{hint}"))
                .help = Some(format!(
                "a dotted name reaches a port of an instance of this scope: declare it with `use COMPONENT AS {instance_name}`"
            ));
            return None;
        };
        let component = instance.component;
        let found = component.ports.iter().find(|p| p.name == port_name);
        if found.is_none() {
            let names: Vec<&str> = component.ports.iter().map(|p| p.name.as_str()).collect();
            let hint = did_you_mean(port_name, names.iter().copied());
            let help = if names.is_empty() {
                format!("component `{}` has no ports", component.name)
            } else {
                format!(
                    "the ports of `{instance_name}` ({}) are: {}; an instance's elements are reached only through its ports",
                    component.name,
                    names.join(", ")
                )
            };
            self.problem(
                span,
                format!("`{instance_name}` has no port `{port_name}`{hint}"),
            )
            .help = Some(help);
        }
        found
    }

    fn signal(
        &mut self,
        signal: &'m SignalDecl,
        scope: usize,
        prefix: &str,
        instances: &mut BTreeMap<&'m str, Instance<'m>>,
    ) {
        let s = |span: Span| span.in_scope(scope);
        let of = map_signal_of(&signal.of, |n| prefixed(prefix, n));
        let mut flat = SignalDecl {
            name: prefixed(prefix, &signal.name),
            of,
            to: prefixed(prefix, &signal.to),
            name_span: s(signal.name_span),
            of_span: s(signal.of_span),
            to_span: s(signal.to_span),
        };
        if let Some((instance_name, port_name)) = signal.to.split_once('.') {
            if !self.skipped.is_empty() && self.skipped.contains(&prefixed(prefix, instance_name)) {
                return;
            }
            let Some(port) = self.port_of(instance_name, port_name, s(signal.to_span), instances)
            else {
                return;
            };
            if port.domain != Domain::Signal {
                self.problem(
                    s(signal.to_span),
                    format!(
                        "`{}` is a {} port; a signal goes only into a signal port",
                        signal.to,
                        port.domain.word()
                    ),
                )
                .help = Some(format!("bond it instead: `bond J0 -> {}`", signal.to));
                return;
            }
            let Some(instance) = instances.get_mut(instance_name) else {
                return;
            };
            let entry = instance
                .connections
                .entry(&port.name)
                .or_insert((0, s(signal.to_span)));
            entry.0 += 1;
            // Inside, the modulated element's law reads the port's name.
            flat.name = prefixed(&instance.prefix, &port.name);
            flat.to = prefixed(&instance.prefix, &port.at);
            self.ports.push(PortConnection {
                instance: instance.prefix.clone(),
                component: instance.component.name.clone(),
                port: port.name.clone(),
                domain: Domain::Signal,
                requires: None,
                bond: flat.name.clone(),
                inner: flat.to.clone(),
                outer: signal.of.name().to_string(),
                span: s(signal.to_span),
                port_span: port.name_span.in_scope(instance.scope),
            });
        }
        self.out.signals.push(flat);
    }

    /// Every port of `instance` must be connected exactly once (twice is reported where the
    /// second bond is).
    fn check_connections(&mut self, instance: &Instance<'m>) {
        for port in &instance.component.ports {
            if instance.connections.contains_key(port.name.as_str()) {
                continue;
            }
            let path = format!("{}.{}", instance.decl.name, port.name);
            let how = if port.domain == Domain::Signal {
                format!("carry a variable into it: `signal X = effort of b1 -> {path}`")
            } else {
                format!("bond it from outside, e.g. `bond J0 -> {path}`")
            };
            let use_span = self.source.scopes[instance.scope].use_span;
            self.problem(
                use_span,
                format!(
                    "port `{}` ({}) of `{}` is not connected",
                    port.name,
                    port.domain.word(),
                    instance.decl.name
                ),
            )
            .help = Some(format!(
                "{how}; component `{}` declares it{}",
                instance.component.name,
                self.on_line(port.name_span.in_scope(instance.scope))
            ));
        }
    }

    /// Check an instance's arguments against its component's parameters, then expand its
    /// body in its own scope.
    fn expand_instance(
        &mut self,
        instance: &Instance<'m>,
        parent: usize,
        stack: &mut Vec<&'m str>,
    ) {
        let component = instance.component;
        let mut given: BTreeMap<&str, &UseArg> = BTreeMap::new();
        for arg in &instance.decl.args {
            if self.check_argument(instance, arg, parent) && given.insert(&arg.name, arg).is_some()
            {
                self.problem(
                    arg.name_span.in_scope(parent),
                    format!("`{}` is given twice", arg.name),
                )
                .help = Some("give each parameter once".to_string());
            }
        }
        // The instance's parameters: the arguments where given, else the defaults.
        let mut params: Vec<ParamDecl> = Vec::new();
        for param in &component.params {
            let Some(arg) = given.get(param.name.as_str()) else {
                params.push(param.clone());
                continue;
            };
            match &arg.value {
                InitValue::Quantity(q) => {
                    // Spans of the argument are in the parent's scope; mark them so.
                    let mut value = quantity_in(q, parent);
                    value.span = value.span.in_scope(parent);
                    self.out.params.push(ParamDecl {
                        name: prefixed(&instance.prefix, &param.name),
                        value,
                        description: param.description.clone(),
                        name_span: arg.name_span.in_scope(parent),
                    });
                }
                InitValue::Expression(text) => self.out.derived.push(DerivedDecl {
                    // Read in the parent's scope: its names are the enclosing model's.
                    name: prefixed(&instance.prefix, &param.name),
                    expr: text.clone(),
                    description: param.description.clone(),
                    name_span: arg.name_span.in_scope(parent),
                    expr_span: arg.value_span.in_scope(parent),
                }),
            }
        }
        let body = Body::of_component(component);
        stack.push(&component.name);
        self.expand(&params, &body, instance.scope, &instance.prefix, stack);
        stack.pop();
    }

    /// Whether `arg` names a parameter of the instance's component with a value of its
    /// dimension; reports otherwise.
    fn check_argument(&mut self, instance: &Instance<'m>, arg: &UseArg, parent: usize) -> bool {
        let component = instance.component;
        let span = arg.name_span.in_scope(parent);
        let Some(param) = component.params.iter().find(|p| p.name == arg.name) else {
            if component.derived.iter().any(|d| d.name == arg.name) {
                self.problem(
                    span,
                    format!(
                        "`{}` is a derived parameter of component `{}`, computed from its parameters",
                        arg.name, component.name
                    ),
                )
                .help = Some("give the parameters it is computed from instead".to_string());
                return false;
            }
            let names: Vec<&str> = component.params.iter().map(|p| p.name.as_str()).collect();
            let hint = did_you_mean(&arg.name, names.iter().copied());
            self.problem(
                span,
                format!(
                    "component `{}` has no parameter `{}`{hint}",
                    component.name, arg.name
                ),
            )
            .help = Some(format!(
                "its parameters are: {}",
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ));
            return false;
        };
        let InitValue::Quantity(q) = &arg.value else {
            return true;
        };
        let (Some(want), Some(got)) = (dimension(&param.value), dimension(q)) else {
            return true; // A bad unit is reported by the builder, at the unit.
        };
        if want == got {
            return true;
        }
        self.problem(
            arg.value_span.in_scope(parent),
            format!(
                "parameter `{}` of component `{}` is in {want}, but `{q}` is in {got}",
                arg.name, component.name
            ),
        )
        .help = Some(format!(
            "give it in a unit of {want}, like its default `{}`",
            param.value
        ));
        false
    }
}

/// The dimension of a quantity's unit, if the unit parses.
fn dimension(q: &Quantity) -> Option<expr::units::Dimension> {
    if q.unit.trim().is_empty() {
        return Some(expr::units::Dimension::DIMENSIONLESS);
    }
    expr::units::parse_unit(&q.unit).ok().map(|u| u.dimension)
}

/// The instance prefix of the flat element `element`, which ends in `.at`.
fn instance_of(element: &str, at: &str) -> String {
    element
        .strip_suffix(at)
        .map_or(element, |p| p.trim_end_matches('.'))
        .to_string()
}

fn quantity_in(q: &Quantity, scope: usize) -> Quantity {
    Quantity {
        span: q.span.in_scope(scope),
        unit_span: q.unit_span.in_scope(scope),
        ..q.clone()
    }
}

fn init_value_in(value: &InitValue, scope: usize) -> InitValue {
    match value {
        InitValue::Quantity(q) => InitValue::Quantity(quantity_in(q, scope)),
        InitValue::Expression(text) => InitValue::Expression(text.clone()),
    }
}

fn element_in(element: &ElementDecl, scope: usize, prefix: &str) -> ElementDecl {
    let law = element.law.as_ref().map(|law| LawDecl {
        object: if OBJECT_WORDS.contains(&law.object.as_str()) {
            law.object.clone()
        } else {
            prefixed(prefix, &law.object)
        },
        expr: law.expr.clone(),
        object_span: law.object_span.in_scope(scope),
        expr_span: law.expr_span.in_scope(scope),
    });
    ElementDecl {
        name: prefixed(prefix, &element.name),
        law,
        kind_span: element.kind_span.in_scope(scope),
        name_span: element.name_span.in_scope(scope),
        prefers_span: element.prefers_span.in_scope(scope),
        ..element.clone()
    }
}

fn map_signal_of(of: &SignalOf, f: impl Fn(&str) -> String) -> SignalOf {
    match of {
        SignalOf::Effort(n) => SignalOf::Effort(f(n)),
        SignalOf::Flow(n) => SignalOf::Flow(f(n)),
        SignalOf::Displacement(n) => SignalOf::Displacement(f(n)),
        SignalOf::Momentum(n) => SignalOf::Momentum(f(n)),
    }
}
