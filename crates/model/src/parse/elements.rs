//! Element declarations, `bond` chains and `signal` statements.

use super::values::end_of_statement;
use super::{PResult, Parser, Syntax, expected};
use crate::document::{BondDecl, ElementDecl, LawDecl, Preference, SignalDecl, SignalOf};
use crate::lexer::Cursor;
use crate::span::Span;
use crate::suggest::did_you_mean;

/// One end of a link in a bond chain.
#[derive(Clone)]
struct Node {
    name: String,
    span: Span,
}

/// The `[name: effort / flow]` annotation of one link.
#[derive(Default)]
struct Annotation {
    name: Option<(String, Span)>,
    effort: Option<(String, Span)>,
    flow: Option<(String, Span)>,
}

impl Parser<'_> {
    pub(super) fn element(
        &mut self,
        cursor: &mut Cursor<'_>,
        kind: String,
        kind_span: Span,
        description: Option<String>,
    ) -> PResult<()> {
        let Some((name, name_span)) = cursor.ident() else {
            return Err(
                expected(cursor, &format!("the name of the {kind} element")).help(format!(
                    "declare an element as `{kind} NAME`, e.g. `R Rf  Ff = Kf*v`"
                )),
            );
        };
        let junction = kind == "0" || kind == "1";
        let mut prefers = None;
        let mut prefers_span = Span::NONE;
        let save = cursor.pos();
        if let Some((word, word_span)) = cursor.ident() {
            if word == "prefers" {
                let Some((form, form_span)) = cursor.ident() else {
                    return Err(expected(
                        cursor,
                        "`conductance` or `resistance` after `prefers`",
                    ));
                };
                prefers = Some(match form.as_str() {
                    "conductance" => Preference::Conductance,
                    "resistance" => Preference::Resistance,
                    _ => {
                        let hint = did_you_mean(&form, ["conductance", "resistance"]);
                        return Err(Syntax::new(form_span, format!("unknown preferred form `{form}`{hint}"))
                            .help("write `prefers conductance` (flow = φ(effort)) or `prefers resistance` (effort = φ(flow))"));
                    }
                });
                prefers_span = word_span.to(form_span);
            } else {
                cursor.reset(save);
            }
        }
        let law = self.law(cursor)?;
        if junction && (law.is_some() || prefers.is_some()) {
            return Err(Syntax::new(
                law.as_ref().map_or(prefers_span, |l| l.object_span),
                format!("a {kind}-junction has no law and no preferred form"),
            )
            .help("the junction's equation follows from its bonds; put laws on the elements bonded to it"));
        }
        self.model.elements.push(ElementDecl {
            kind,
            name,
            prefers,
            law,
            description,
            kind_span,
            name_span,
            prefers_span,
        });
        Ok(())
    }

    /// `OBJECT = EXPR`, or nothing at the end of the line.
    fn law(&mut self, cursor: &mut Cursor<'_>) -> PResult<Option<LawDecl>> {
        cursor.skip_ws();
        if cursor.at_end() {
            return Ok(None);
        }
        let Some((object, object_span)) = cursor.ident() else {
            return Err(expected(
                cursor,
                "a law such as `Qs = K*Xv*ssqrt(dPv)`, or the end of the line",
            ));
        };
        if !cursor.eat("=") {
            return Err(expected(cursor, &format!("`=` after `{object}`"))
                .help("a law is written `OBJECT = EXPRESSION`, e.g. `modulus = A` or `C = V0/B`"));
        }
        let (expr, expr_span) = cursor.rest();
        if expr.is_empty() {
            return Err(Syntax::new(
                expr_span,
                format!("expected an expression after `{object} =`"),
            ));
        }
        Ok(Some(LawDecl {
            object,
            expr: expr.to_string(),
            object_span,
            expr_span,
        }))
    }

    pub(super) fn bond(&mut self, cursor: &mut Cursor<'_>) -> PResult<()> {
        let save = cursor.pos();
        let mut prefix: Option<(String, Span)> = None;
        if let Some(name) = cursor.ident() {
            if cursor.eat(":") {
                prefix = Some(name);
            } else {
                cursor.reset(save);
            }
        }
        let mut from = self.node(cursor)?;
        let mut links: Vec<(Node, Node, Annotation)> = Vec::new();
        while cursor.eat("->") {
            let to = self.node(cursor)?;
            let annotation = annotation(cursor)?;
            links.push((from, to.clone(), annotation));
            from = to;
        }
        if links.is_empty() {
            return Err(expected(cursor, "`->` and the element power flows to")
                .help("write bonds in the power direction: `bond SP -> J1L -> J0`"));
        }
        end_of_statement(cursor)?;
        if let Some((name, span)) = prefix {
            if links.len() > 1 {
                return Err(Syntax::new(span, format!("`{name}:` names one bond, but this chain has {} bonds", links.len()))
                    .help("name each bond of a chain in brackets after its target: `A -> B [b1] -> C [b2]`"));
            }
            if let Some((_, other)) = &links[0].2.name {
                return Err(Syntax::new(
                    *other,
                    "this bond is already named before the `:`",
                ));
            }
            links[0].2.name = Some((name, span));
        }
        for (from, to, annotation) in links {
            let link_span = from.span.to(to.span);
            let (name, name_span) = split(annotation.name);
            let (effort, effort_span) = split(annotation.effort);
            let (flow, flow_span) = split(annotation.flow);
            self.model.bonds.push(BondDecl {
                name,
                from: from.name,
                to: to.name,
                effort,
                flow,
                from_span: from.span,
                to_span: to.span,
                name_span: if name_span.is_known() {
                    name_span
                } else {
                    link_span
                },
                effort_span,
                flow_span,
            });
        }
        Ok(())
    }

    /// An element name, or an inline junction `0:NAME` / `1:NAME`.
    fn node(&mut self, cursor: &mut Cursor<'_>) -> PResult<Node> {
        let Some((word, span)) = cursor.word() else {
            return Err(expected(cursor, "an element name"));
        };
        if !word.starts_with(|c: char| c.is_ascii_digit()) {
            // `RV1.inlet`: a port of an instance.
            let (name, span) = cursor.extend_path((word, span));
            return Ok(Node { name, span });
        }
        if word != "0" && word != "1" {
            return Err(Syntax::new(
                span,
                format!("expected an element name, found `{word}`"),
            ));
        }
        if !cursor.eat(":") {
            return Err(
                Syntax::new(span, format!("a {word}-junction needs a name here")).help(format!(
                    "write `{word}:NAME` to declare a junction inline, e.g. `{word}:J{word}`"
                )),
            );
        }
        let Some((name, name_span)) = cursor.ident() else {
            return Err(expected(
                cursor,
                &format!("the name of the {word}-junction after `{word}:`"),
            ));
        };
        self.inline_junction(&word, span, &name, name_span);
        Ok(Node {
            name,
            span: name_span,
        })
    }

    pub(super) fn signal(&mut self, cursor: &mut Cursor<'_>) -> PResult<()> {
        let Some((name, name_span)) = cursor.ident() else {
            return Err(expected(cursor, "the signal's name after `signal`"));
        };
        if !cursor.eat("=") {
            return Err(expected(cursor, &format!("`=` after `signal {name}`")));
        }
        let Some((variable, variable_span)) = cursor.ident() else {
            return Err(expected(cursor, "effort, flow, displacement or momentum"));
        };
        let make: fn(String) -> SignalOf = match variable.as_str() {
            "effort" => SignalOf::Effort,
            "flow" => SignalOf::Flow,
            "displacement" => SignalOf::Displacement,
            "momentum" => SignalOf::Momentum,
            _ => {
                let hint = did_you_mean(&variable, ["effort", "flow", "displacement", "momentum"]);
                return Err(Syntax::new(variable_span, format!("a signal carries an effort, flow, displacement or momentum, not `{variable}`{hint}"))
                    .help("write e.g. `signal Pa1 = effort of b4 -> Rr` or `signal Xm = displacement of b8 -> Ca`"));
            }
        };
        let of_keyword = cursor.ident();
        if of_keyword.as_ref().is_none_or(|(w, _)| w != "of") {
            return Err(expected(cursor, &format!("`of` after `{variable}`")));
        }
        let Some((of, of_span)) = cursor.path() else {
            return Err(expected(
                cursor,
                &format!("the bond or junction whose {variable} the signal carries"),
            ));
        };
        if !cursor.eat("->") {
            return Err(expected(cursor, "`->` and the modulated element"));
        }
        let mut targets = Vec::new();
        loop {
            let Some(target) = cursor.path() else {
                return Err(expected(cursor, "the name of the modulated element"));
            };
            targets.push(target);
            if !cursor.eat(",") {
                break;
            }
        }
        end_of_statement(cursor)?;
        for (to, to_span) in targets {
            self.model.signals.push(SignalDecl {
                name: name.clone(),
                of: make(of.clone()),
                to,
                name_span,
                of_span,
                to_span,
            });
        }
        Ok(())
    }
}

fn split(part: Option<(String, Span)>) -> (Option<String>, Span) {
    match part {
        Some((name, span)) => (Some(name), span),
        None => (None, Span::NONE),
    }
}

/// An optional `[name]`, `[effort / flow]` or `[name: effort / flow]`; `_` leaves a part unnamed.
fn annotation(cursor: &mut Cursor<'_>) -> PResult<Annotation> {
    let mut annotation = Annotation::default();
    if !cursor.eat("[") {
        return Ok(annotation);
    }
    let Some(first) = cursor.ident() else {
        return Err(expected(cursor, "a bond name or `effort / flow` names"));
    };
    let first = (first.0 != "_").then_some(first);
    let effort = if cursor.eat(":") {
        annotation.name = first;
        let Some(effort) = cursor.ident() else {
            return Err(expected(cursor, "the effort variable's name after `:`"));
        };
        Some(effort).filter(|e| e.0 != "_")
    } else if cursor.eat("]") {
        annotation.name = first;
        return Ok(annotation);
    } else {
        first
    };
    if !cursor.eat("/") {
        return Err(expected(cursor, "`/` between the effort and flow names")
            .help("annotate a bond as `[b3: Pa / Qs]`, `[Pa / Qs]` or `[b3]`"));
    }
    let Some(flow) = cursor.ident() else {
        return Err(expected(cursor, "the flow variable's name after `/`"));
    };
    annotation.effort = effort;
    annotation.flow = Some(flow).filter(|f| f.0 != "_");
    if !cursor.eat("]") {
        return Err(expected(cursor, "`]` to close the bond's annotation"));
    }
    Ok(annotation)
}
