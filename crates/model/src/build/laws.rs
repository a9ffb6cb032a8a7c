//! Laws: each element's `OBJECT = EXPR` into a [`graph::Law`], its names checked.

use super::{Builder, ValueKind};
use crate::build::values::list;
use crate::diagnostic::Decorate;
use crate::document::{ElementDecl, LawDecl, Preference};
use crate::lexer::{is_ident_char, is_ident_start};
use crate::span::Span;
use crate::suggest::did_you_mean;
use expr::ExprId;
use graph::{ElementId, ElementKind, Law};

/// The element's own bond variables, when it has exactly one bond.
struct Own {
    effort: String,
    flow: String,
}

/// A law's constructor and what of its own it may read.
type LawForm = (fn(ExprId) -> Law, Reads);

/// Which of its own variables a law may read, besides parameters, inputs, signals and `t`.
struct Reads {
    effort: bool,
    flow: bool,
    /// `q` (the displacement) or `p` (the momentum).
    integral: Option<&'static str>,
}

impl Builder<'_> {
    pub(super) fn laws(&mut self) {
        for (index, decl) in self.model.elements.iter().enumerate() {
            let Some(law) = &decl.law else { continue };
            let Some(&(id, first)) = self.elements.get(&decl.name) else {
                continue;
            };
            if first != index {
                continue; // A rejected duplicate: its law belongs to no element.
            }
            let kind = self.graph.element(id).kind;
            let own = self.own_variables(id, kind);
            if kind.ports() == graph::PortCount::Exactly(1) && own.is_none() {
                continue; // Wrong port count: validation reports it at the element.
            }
            let symbol = self.graph.element(id).symbol();
            let Some((form, reads)) = self.law_form(decl, law, (kind, symbol), own.as_ref()) else {
                continue;
            };
            let Some(expr) = self.parse_expr(&law.expr, law.expr_span, Some(&decl.name)) else {
                continue;
            };
            let mut keep = vec!["t", "e", "f"];
            keep.extend(reads.integral);
            let expr = self.scoped(expr, law.expr_span, &keep);
            if !self.check_law_names(decl, law, expr, id, own.as_ref(), &reads) {
                continue;
            }
            let expr = match &own {
                Some(own) => self.graph.exprs.rename_vars(expr, |name| match name {
                    "e" => Some(own.effort.clone()),
                    "f" => Some(own.flow.clone()),
                    _ => None,
                }),
                None => expr,
            };
            if let Some(element) = self.graph.element_mut(id) {
                element.law = Some(form(expr));
            }
        }
    }

    fn own_variables(&self, id: ElementId, kind: ElementKind) -> Option<Own> {
        if kind.ports() != graph::PortCount::Exactly(1) {
            return None;
        }
        match self.graph.bonds_at(id)[..] {
            [(bond, _)] => {
                let bond = self.graph.bond(bond);
                Some(Own {
                    effort: bond.effort.clone(),
                    flow: bond.flow.clone(),
                })
            }
            _ => None,
        }
    }

    /// The law's form from its object, and what of its own it may read.
    fn law_form(
        &mut self,
        decl: &ElementDecl,
        law: &LawDecl,
        (kind, symbol): (ElementKind, &str),
        own: Option<&Own>,
    ) -> Option<LawForm> {
        let object = self.alias(&law.object);
        let object = object.as_str();
        let is_effort =
            own.is_some_and(|o| object == o.effort) || object == "e" || object == "effort";
        let is_flow = own.is_some_and(|o| object == o.flow) || object == "f" || object == "flow";
        let none = Reads {
            effort: false,
            flow: false,
            integral: None,
        };
        let found: Option<LawForm> = match kind {
            ElementKind::EffortSource if is_effort => Some((Law::Source, none)),
            ElementKind::FlowSource if is_flow => Some((Law::Source, none)),
            ElementKind::Resistor if is_flow => Some((
                Law::FlowOfEffort,
                Reads {
                    effort: true,
                    ..none
                },
            )),
            ElementKind::Resistor if is_effort => {
                Some((Law::EffortOfFlow, Reads { flow: true, ..none }))
            }
            ElementKind::Capacitor if object == "C" => Some((
                Law::Capacitance,
                Reads {
                    effort: true,
                    ..none
                },
            )),
            ElementKind::Capacitor if is_effort => Some((
                Law::EffortOfDisplacement,
                Reads {
                    integral: Some("q"),
                    ..none
                },
            )),
            ElementKind::Inertia if object == "I" => {
                Some((Law::Inertance, Reads { flow: true, ..none }))
            }
            ElementKind::Inertia if is_flow => Some((
                Law::FlowOfMomentum,
                Reads {
                    integral: Some("p"),
                    ..none
                },
            )),
            ElementKind::Transformer | ElementKind::Gyrator if object == "modulus" => {
                Some((Law::Modulus, none))
            }
            _ => None,
        };
        let Some((form, reads)) = found else {
            let (expected, example) = expected_objects(kind, own);
            let hint = did_you_mean(object, expected.iter().map(String::as_str));
            self.sink
                .error(
                    law.object_span,
                    format!(
                        "the law of {symbol} `{}` cannot give `{object}`{hint}",
                        decl.name
                    ),
                )
                .element(&decl.name)
                .help(format!(
                    "its law gives {}, e.g. `{example}`",
                    one_of(&expected)
                ));
            return None;
        };
        if !self.preference_agrees(decl, law, form) {
            return None;
        }
        Some((form, reads))
    }

    /// `prefers conductance` needs a flow = φ(effort) law, `prefers resistance` effort = φ(flow).
    fn preference_agrees(
        &mut self,
        decl: &ElementDecl,
        law: &LawDecl,
        form: fn(ExprId) -> Law,
    ) -> bool {
        let probe = form(ExprId(0));
        let clash = match (decl.prefers, probe) {
            (Some(Preference::Conductance), Law::EffortOfFlow(_)) => Some("flow = φ(effort)"),
            (Some(Preference::Resistance), Law::FlowOfEffort(_)) => Some("effort = φ(flow)"),
            _ => None,
        };
        let Some(wanted) = clash else { return true };
        let preference = decl.prefers.map_or("", Preference::word);
        self.sink
            .error(
                law.object_span,
                format!(
                    "R `{}` prefers {preference} ({wanted}), but its law gives `{}` as {}",
                    decl.name,
                    law.object,
                    probe.form()
                ),
            )
            .element(&decl.name)
            .help(format!(
                "write the law in the {preference} form, or drop `prefers {preference}`"
            ));
        false
    }

    /// Check every free variable of a law; report each problem. True when all are known.
    fn check_law_names(
        &mut self,
        decl: &ElementDecl,
        law: &LawDecl,
        expr: ExprId,
        id: ElementId,
        own: Option<&Own>,
        reads: &Reads,
    ) -> bool {
        let signals = self.signals_into.get(&id).cloned().unwrap_or_default();
        let symbol = self.graph.element(id).symbol();
        let mut ok = true;
        for name in self.graph.exprs.free_vars(expr) {
            let value = self.values.get(&name).map(|v| v.kind);
            if matches!(
                value,
                Some(ValueKind::Param | ValueKind::Derived | ValueKind::Input)
            ) || name == "t"
                || signals.contains(&name)
                || reads.integral == Some(name.as_str())
            {
                continue;
            }
            let span = name_span(&law.expr, law.expr_span, &name);
            let own_side = own.and_then(|o| own_side(o, &name));
            let (message, help) = match own_side {
                Some("effort") if reads.effort => continue,
                Some("flow") if reads.flow => continue,
                Some(side) => (
                    format!(
                        "the law of {symbol} `{}` cannot read its own {side} `{name}`",
                        decl.name
                    ),
                    own_side_help(law, side),
                ),
                _ => self.unknown_in_law(decl, symbol, &name, value, &signals, own, reads),
            };
            self.sink
                .error(span, message)
                .element(&decl.name)
                .help(help);
            ok = false;
        }
        ok
    }

    #[allow(clippy::too_many_arguments)]
    fn unknown_in_law(
        &self,
        decl: &ElementDecl,
        symbol: &str,
        name: &str,
        value: Option<ValueKind>,
        signals: &[String],
        own: Option<&Own>,
        reads: &Reads,
    ) -> (String, String) {
        let element = &decl.name;
        if value == Some(ValueKind::Table) {
            return (
                format!(
                    "`{name}` is a table, used in the law of {symbol} `{element}` without an argument"
                ),
                format!("call it: `{name}(x)`"),
            );
        }
        if let Some(variable) = self.variables.get(name) {
            return (
                format!(
                    "the law of {symbol} `{element}` reads `{name}`, {}, which is not its own bond",
                    variable.describe()
                ),
                format!(
                    "carry it in with a signal: `signal {name} = {} of {} -> {element}`",
                    if variable.effort { "effort" } else { "flow" },
                    variable.bond
                ),
            );
        }
        let mut known: Vec<&str> = self
            .values
            .iter()
            .filter(|(_, v)| v.kind != ValueKind::Table)
            .map(|(n, _)| n.as_str())
            .collect();
        known.extend(signals.iter().map(String::as_str));
        if let Some(own) = own {
            if reads.effort {
                known.extend(["e", own.effort.as_str()]);
            }
            if reads.flow {
                known.extend(["f", own.flow.as_str()]);
            }
        }
        known.extend(reads.integral);
        known.push("t");
        known.sort_unstable();
        known.dedup();
        let hint = did_you_mean(name, known.iter().copied());
        let help = if hint.is_empty() {
            format!("declare it with `param {name} = …` or `input {name} = …`")
        } else {
            hint.trim_start_matches("; ").to_string()
        };
        (
            format!(
                "unknown name `{name}` in the law of {symbol} `{element}` (known: {})",
                list(&known)
            ),
            help,
        )
    }

    /// Parse expression text embedded at `span`, reporting a syntax error at its position.
    pub(crate) fn parse_expr(
        &mut self,
        text: &str,
        span: Span,
        element: Option<&str>,
    ) -> Option<ExprId> {
        match self.graph.exprs.parse(text) {
            Ok(id) => Some(id),
            Err(e) => {
                let error_span = span.sub(e.span.start, e.span.len().max(1));
                let d = self.sink.error(error_span, e.message);
                if let Some(element) = element {
                    d.element(element);
                }
                None
            }
        }
    }
}

/// "`a`, `b` or `c`".
fn one_of(words: &[String]) -> String {
    let quoted: Vec<String> = words.iter().map(|w| format!("`{w}`")).collect();
    match quoted.split_last() {
        None => "nothing".to_string(),
        Some((last, [])) => last.clone(),
        Some((last, init)) => format!("{} or {last}", init.join(", ")),
    }
}

fn own_side(own: &Own, name: &str) -> Option<&'static str> {
    if name == own.effort || name == "e" {
        Some("effort")
    } else if name == own.flow || name == "f" {
        Some("flow")
    } else {
        None
    }
}

fn own_side_help(law: &LawDecl, side: &str) -> String {
    match law.object.as_str() {
        "C" | "I" | "modulus" => format!(
            "`{} = …` is a coefficient; it cannot depend on the element's {side}",
            law.object
        ),
        _ => format!(
            "`{}` is given in terms of the other power variable; write the law the other way round, or use a parameter",
            law.object
        ),
    }
}

/// The objects a law of `kind` may give, and an example law.
fn expected_objects(kind: ElementKind, own: Option<&Own>) -> (Vec<String>, String) {
    let effort = own.map_or("effort".to_string(), |o| o.effort.clone());
    let flow = own.map_or("flow".to_string(), |o| o.flow.clone());
    let words: Vec<String> = match kind {
        ElementKind::EffortSource => vec!["effort".into(), effort.clone()],
        ElementKind::FlowSource => vec!["flow".into(), flow.clone()],
        ElementKind::Resistor => vec![effort.clone(), flow.clone()],
        ElementKind::Capacitor => vec!["C".into(), effort.clone()],
        ElementKind::Inertia => vec!["I".into(), flow.clone()],
        ElementKind::Transformer | ElementKind::Gyrator => vec!["modulus".into()],
        ElementKind::ZeroJunction | ElementKind::OneJunction => vec![],
    };
    let example = match kind {
        ElementKind::EffortSource => "effort = Ps".to_string(),
        ElementKind::FlowSource => "flow = Qin".to_string(),
        ElementKind::Resistor => format!("{flow} = K*ssqrt({effort})"),
        ElementKind::Capacitor => "C = V0/B".to_string(),
        ElementKind::Inertia => "I = M".to_string(),
        _ => "modulus = A".to_string(),
    };
    let mut words = words;
    words.dedup();
    (words, example)
}

/// The span of the first occurrence of identifier `name` in expression `text` at `span`; for
/// a name a component's prefix was put on (`RV1.Kx`), of its last part as written (`Kx`).
pub(crate) fn name_span(text: &str, span: Span, name: &str) -> Span {
    let found = first_occurrence(text, span, name);
    if found.range() != span.range() || !name.contains('.') {
        return found;
    }
    first_occurrence(text, span, name.rsplit('.').next().unwrap_or(name))
}

fn first_occurrence(text: &str, span: Span, name: &str) -> Span {
    let mut i = 0;
    while i < text.len() {
        let rest = &text[i..];
        let Some(c) = rest.chars().next() else { break };
        if c.is_ascii_digit() {
            // Skip a number, exponent included, so `2e5` never matches `e`.
            let len = rest
                .char_indices()
                .find(|&(j, c)| {
                    !(c.is_ascii_alphanumeric()
                        || c == '.'
                        || ((c == '-' || c == '+')
                            && j > 0
                            && matches!(rest.as_bytes()[j - 1], b'e' | b'E')))
                })
                .map_or(rest.len(), |(j, _)| j);
            i += len;
        } else if is_ident_start(c) {
            let len = rest.find(|c: char| !is_ident_char(c)).unwrap_or(rest.len());
            if &rest[..len] == name {
                return span.sub(i, len);
            }
            i += len;
        } else {
            i += c.len_utf8();
        }
    }
    span
}
