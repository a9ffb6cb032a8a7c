//! Initial values of states: `init NAME = VALUE` into a [`graph::InitialValue`].
//!
//! The builder checks what it can know without causality: that the name is a variable that can
//! be a state (a power variable, a displacement or momentum signal, the `q_<C>`/`p_<I>` of a
//! nonlinear C or I), that it has one `init`, and that the value reads parameters, derived
//! parameters and numbers only. Whether the variable *is* a state, and whether the value has
//! its dimension, is `algebra::reduce`'s to say.

use super::{Builder, ValueKind};
use crate::build::laws::name_span;
use crate::build::values::list;
use crate::diagnostic::Decorate;
use crate::document::{InitDecl, InitValue};
use crate::span::Span;
use crate::suggest::did_you_mean;
use expr::ExprId;
use graph::{ElementKind, InitialValue, Law, SignalSource};
use std::collections::{BTreeMap, BTreeSet};

/// What `init` may read, for help lines.
const READS: &str = "an initial value may read parameters, derived parameters and numbers";

impl Builder<'_> {
    pub(super) fn initial_values(&mut self) {
        let targets = self.init_targets();
        let mut first: BTreeMap<String, Span> = BTreeMap::new();
        for decl in &self.model.inits {
            if !self.check_identifier(&decl.name, decl.name_span, "state") {
                continue;
            }
            // A state named inside an instance may be known outside by another name.
            let name = self.alias(&decl.name);
            if !targets.contains(&name) {
                self.unknown_init_target(decl, &targets);
                continue;
            }
            if let Some(&span) = first.get(&name) {
                let help = format!(
                    "`{}` is given its initial value{} already; keep one `init {}` line",
                    decl.name,
                    self.on_line(span),
                    decl.name
                );
                self.sink
                    .error(
                        decl.name_span,
                        format!("duplicate initial value of `{}`", decl.name),
                    )
                    .help(help);
                continue;
            }
            first.insert(name.clone(), decl.name_span);
            let Some((value, dimension)) = self.init_value(decl) else {
                continue;
            };
            let initial = InitialValue {
                name,
                value,
                dimension,
                description: decl.description.clone(),
            };
            if let Err(e) = self.graph.add_initial_value(initial) {
                self.sink.error(decl.name_span, e.to_string());
            }
        }
    }

    /// Every name an `init` may give a value to: the power variables, the displacement and
    /// momentum signals, and the `q_<C>`/`p_<I>` states of nonlinear C and I laws.
    fn init_targets(&self) -> BTreeSet<String> {
        let mut targets: BTreeSet<String> = self.variables.keys().cloned().collect();
        for signal in self.graph.signals() {
            if matches!(
                signal.source,
                SignalSource::Displacement(_) | SignalSource::Momentum(_)
            ) {
                targets.insert(signal.name.clone());
            }
        }
        for (_, element) in self.graph.elements() {
            match (element.kind, element.law) {
                (ElementKind::Capacitor, Some(Law::EffortOfDisplacement(_))) => {
                    targets.insert(format!("q_{}", element.name));
                }
                (ElementKind::Inertia, Some(Law::FlowOfMomentum(_))) => {
                    targets.insert(format!("p_{}", element.name));
                }
                _ => {}
            }
        }
        targets
    }

    fn unknown_init_target(&mut self, decl: &InitDecl, targets: &BTreeSet<String>) {
        let name = &decl.name;
        let help = match self.values.get(name).map(|v| v.kind) {
            Some(kind) => format!(
                "`{name}` is a {}; `init` gives a state (a C's effort, an I's flow, a displacement or momentum signal) its initial value",
                kind.word()
            ),
            None => {
                let hint = did_you_mean(name, targets.iter().map(String::as_str));
                if hint.is_empty() {
                    "`init` gives a state its initial value: a C's effort, an I's flow, a displacement or momentum signal, or the `q_<C>`/`p_<I>` of a nonlinear C or I".to_string()
                } else {
                    hint.trim_start_matches("; ").to_string()
                }
            }
        };
        let known: Vec<&str> = targets.iter().map(String::as_str).collect();
        self.sink
            .error(
                decl.name_span,
                format!(
                    "unknown variable `{name}` in `init` (known: {})",
                    list(&known)
                ),
            )
            .help(help);
    }

    /// The value in SI in the graph's pool, and its dimension when written with a unit.
    fn init_value(&mut self, decl: &InitDecl) -> Option<(ExprId, Option<expr::units::Dimension>)> {
        match &decl.value {
            InitValue::Quantity(q) => {
                let si = self.si(q)?;
                let dimension = (!q.unit.trim().is_empty()).then_some(si.dimension);
                Some((self.graph.exprs.num(si.value), dimension))
            }
            InitValue::Expression(text) => {
                let id = self.parse_expr(text, decl.value_span, None)?;
                let id = self.scoped(id, decl.value_span, &["t"]);
                let mut ok = true;
                for name in self.graph.exprs.free_vars(id) {
                    let kind = self.values.get(&name).map(|v| v.kind);
                    if matches!(kind, Some(ValueKind::Param | ValueKind::Derived)) {
                        continue;
                    }
                    ok = false;
                    let span = name_span(text, decl.value_span, &name);
                    let (message, help) = self.init_reads(&decl.name, &name, kind);
                    self.sink.error(span, message).help(help);
                }
                ok.then_some((id, None))
            }
        }
    }

    /// The message and help for an initial value of `state` reading `name`, which is not a
    /// parameter.
    fn init_reads(&self, state: &str, name: &str, kind: Option<ValueKind>) -> (String, String) {
        let cannot = |what: String| format!("the initial value of `{state}` cannot read {what}");
        let before = format!("it is computed once, before the simulation starts; {READS}");
        if name == "t" {
            return (cannot("the time `t`".to_string()), before);
        }
        match kind {
            Some(ValueKind::Input) => (
                cannot(format!("the input `{name}`, a function of time")),
                before,
            ),
            Some(ValueKind::Table) => (
                format!(
                    "`{name}` is a table, used in the initial value of `{state}` without an argument"
                ),
                format!("call it: `{name}(x)`"),
            ),
            _ => {
                if let Some(variable) = self.variables.get(name) {
                    return (
                        cannot(format!("`{name}`, {}", variable.describe())),
                        format!("the states have no value yet when it is computed; {READS}"),
                    );
                }
                if self.graph.signals().iter().any(|s| s.name == name) {
                    return (
                        cannot(format!("the signal `{name}`")),
                        format!("the states have no value yet when it is computed; {READS}"),
                    );
                }
                let known: Vec<&str> = self
                    .values
                    .iter()
                    .filter(|(_, v)| matches!(v.kind, ValueKind::Param | ValueKind::Derived))
                    .map(|(n, _)| n.as_str())
                    .collect();
                let hint = did_you_mean(name, known.iter().copied());
                let help = if hint.is_empty() {
                    format!("declare it with `param {name} = …`")
                } else {
                    hint.trim_start_matches("; ").to_string()
                };
                (
                    format!(
                        "unknown name `{name}` in the initial value of `{state}` (known: {})",
                        list(&known)
                    ),
                    help,
                )
            }
        }
    }
}
