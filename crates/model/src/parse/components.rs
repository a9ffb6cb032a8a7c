//! `component NAME … end`, `port` and `use` statements.
//!
//! A component's body is read with the ordinary statement parsers into a fresh [`Model`],
//! swapped in for the file's at `component` and back at `end`, so every statement means inside
//! a component what it means outside.

use super::values::end_of_statement;
use super::{InlineJunction, PResult, Parser, Syntax, expected};
use crate::diagnostic::Decorate;
use crate::document::{
    ComponentDecl, Domain, InitValue, Model, PortDecl, Requirement, UseArg, UseDecl,
};
use crate::lexer::Cursor;
use crate::span::Span;
use crate::suggest::did_you_mean;

/// A component being read: its header, its ports, and the file's model and inline junctions
/// put aside until `end`.
pub(crate) struct Open {
    name: String,
    name_span: Span,
    description: Option<String>,
    ports: Vec<PortDecl>,
    outer: Model,
    outer_inline: Vec<InlineJunction>,
}

/// A statement that belongs to the model, not to a component body.
pub(super) fn not_in_component(word: &str, span: Span) -> Syntax {
    let help = match word {
        "component" => {
            "close the component with `end` first; components are defined at the top level and may `use` each other"
        }
        "title" => "a title belongs to the model; put it outside the component",
        _ => {
            "declare inputs and tables at the top level of the model; a component's laws read its own parameters, variables and signals"
        }
    };
    Syntax::new(span, format!("`{word}` is not allowed inside a component")).help(help)
}

impl Parser<'_> {
    pub(super) fn component(
        &mut self,
        cursor: &mut Cursor<'_>,
        _span: Span,
        description: Option<String>,
    ) -> PResult<()> {
        let Some((name, name_span)) = cursor.ident() else {
            return Err(expected(cursor, "the component's name after `component`")
                .help("define a component as `component ReliefValve` … `end`"));
        };
        end_of_statement(cursor)?;
        self.open = Some(Open {
            name,
            name_span,
            description,
            ports: Vec::new(),
            outer: std::mem::take(&mut self.model),
            outer_inline: std::mem::take(&mut self.inline),
        });
        Ok(())
    }

    pub(super) fn end(&mut self, cursor: &mut Cursor<'_>, span: Span) -> PResult<()> {
        end_of_statement(cursor)?;
        if self.open.is_none() {
            return Err(Syntax::new(span, "`end` without a `component`")
                .help("`end` closes a `component NAME` definition"));
        }
        self.close();
        Ok(())
    }

    /// Close a component still open at the end of the file, reporting it.
    pub(super) fn close_unended(&mut self) {
        if let Some(open) = &self.open {
            let message = format!("component `{}` has no `end`", open.name);
            let help = "close the definition with a line `end`".to_string();
            let span = open.name_span;
            self.sink.error(span, message).help(help);
            self.close();
        }
    }

    /// End the body being read: declare its inline junctions and store it as a component.
    fn close(&mut self) {
        let Some(open) = self.open.take() else {
            return;
        };
        self.declare_inline_junctions();
        let body = std::mem::replace(&mut self.model, open.outer);
        self.inline = open.outer_inline;
        self.model.components.push(ComponentDecl {
            name: open.name,
            description: open.description,
            ports: open.ports,
            params: body.params,
            derived: body.derived,
            elements: body.elements,
            bonds: body.bonds,
            signals: body.signals,
            inits: body.inits,
            uses: body.uses,
            name_span: open.name_span,
        });
    }

    /// `port NAME: DOMAIN at ELEMENT [effort / flow] [requires effort|flow]`.
    pub(super) fn port(
        &mut self,
        cursor: &mut Cursor<'_>,
        span: Span,
        description: Option<String>,
    ) -> PResult<()> {
        if self.open.is_none() {
            return Err(Syntax::new(span, "`port` outside a component")
                .help("ports belong to a `component NAME` … `end` definition"));
        }
        let Some((name, name_span)) = cursor.ident() else {
            return Err(expected(cursor, "the port's name after `port`"));
        };
        if !cursor.eat(":") {
            return Err(
                expected(cursor, &format!("`:` and the domain after `port {name}`"))
                    .help("write e.g. `port inlet: hydraulic at J0`"),
            );
        }
        let domain = domain(cursor)?;
        let at_keyword = cursor.ident();
        if at_keyword.as_ref().is_none_or(|(w, _)| w != "at") {
            return Err(
                expected(cursor, "`at` and the element the port is bonded to")
                    .help("write e.g. `port inlet: hydraulic at J0`"),
            );
        }
        let Some((at, at_span)) = cursor.ident() else {
            return Err(expected(
                cursor,
                "the element the port is bonded to, after `at`",
            ));
        };
        let (mut effort, mut flow) = (None, None);
        if cursor.eat("[") {
            effort = variable(cursor, "effort")?;
            if !cursor.eat("/") {
                return Err(expected(cursor, "`/` between the effort and flow names")
                    .help("name the port bond's variables as `[Pr / Qr]`"));
            }
            flow = variable(cursor, "flow")?;
            if !cursor.eat("]") {
                return Err(expected(cursor, "`]` to close the port's variable names"));
            }
        }
        let requires = requirement(cursor)?;
        end_of_statement(cursor)?;
        let port = PortDecl {
            name,
            domain,
            at,
            effort: effort.as_ref().map(|(n, _)| n.clone()),
            flow: flow.as_ref().map(|(n, _)| n.clone()),
            requires,
            description,
            name_span,
            at_span,
            effort_span: effort.map_or(Span::NONE, |(_, s)| s),
            flow_span: flow.map_or(Span::NONE, |(_, s)| s),
        };
        if let Some(open) = &mut self.open {
            open.ports.push(port);
        }
        Ok(())
    }

    /// `use COMPONENT AS INST [(param = value, …)]`.
    pub(super) fn use_statement(
        &mut self,
        cursor: &mut Cursor<'_>,
        description: Option<String>,
    ) -> PResult<()> {
        let Some((component, component_span)) = cursor.ident() else {
            return Err(expected(cursor, "the component's name after `use`")
                .help("write e.g. `use ReliefValve AS RV1 (Pset = 20 MPa)`"));
        };
        let as_keyword = cursor.ident();
        if as_keyword
            .as_ref()
            .is_none_or(|(w, _)| !w.eq_ignore_ascii_case("as"))
        {
            return Err(expected(
                cursor,
                &format!("`AS` and the instance's name after `use {component}`"),
            )
            .help("write e.g. `use ReliefValve AS RV1 (Pset = 20 MPa)`"));
        }
        let Some((name, name_span)) = cursor.ident() else {
            return Err(expected(cursor, "the instance's name after `AS`"));
        };
        let mut args = Vec::new();
        if cursor.eat("(") {
            cursor.skip_ws();
            if !cursor.eat(")") {
                loop {
                    args.push(argument(cursor)?);
                    if cursor.eat(")") {
                        break;
                    }
                    if !cursor.eat(",") {
                        return Err(expected(cursor, "`,` or `)` after an argument"));
                    }
                }
            }
        }
        end_of_statement(cursor)?;
        self.model.uses.push(UseDecl {
            component,
            name,
            args,
            description,
            component_span,
            name_span,
        });
        Ok(())
    }
}

fn domain(cursor: &mut Cursor<'_>) -> PResult<Domain> {
    let words: Vec<&str> = Domain::ALL.iter().map(|d| d.word()).collect();
    let Some((word, span)) = cursor.ident() else {
        return Err(expected(
            cursor,
            &format!("a domain ({})", words.join(", ")),
        ));
    };
    if word == "translational" {
        return Ok(Domain::Mechanical);
    }
    Domain::ALL
        .into_iter()
        .find(|d| d.word() == word)
        .ok_or_else(|| {
            let hint = did_you_mean(&word, words.iter().copied());
            Syntax::new(span, format!("unknown port domain `{word}`{hint}"))
                .help(format!("a port is one of: {}", words.join(", ")))
        })
}

fn variable(cursor: &mut Cursor<'_>, side: &str) -> PResult<Option<(String, Span)>> {
    let Some(name) = cursor.ident() else {
        return Err(expected(
            cursor,
            &format!("the port bond's {side} name (or `_`)"),
        ));
    };
    Ok((name.0 != "_").then_some(name))
}

fn requirement(cursor: &mut Cursor<'_>) -> PResult<Option<Requirement>> {
    let save = cursor.pos();
    let Some((word, _)) = cursor.ident() else {
        return Ok(None);
    };
    if word != "requires" {
        cursor.reset(save);
        return Ok(None);
    }
    let Some((side, span)) = cursor.ident() else {
        return Err(expected(cursor, "`effort` or `flow` after `requires`"));
    };
    match side.as_str() {
        "effort" => Ok(Some(Requirement::Effort)),
        "flow" => Ok(Some(Requirement::Flow)),
        _ => Err(Syntax::new(span, format!("a port requires `effort` or `flow`, not `{side}`"))
            .help("`requires flow`: what is connected sets the flow and the component returns the effort (a motor shaft that needs its speed returned)")),
    }
}

/// `param = value`, the value a quantity or expression text up to `,` or `)` at depth 0.
fn argument(cursor: &mut Cursor<'_>) -> PResult<UseArg> {
    let Some((name, name_span)) = cursor.ident() else {
        return Err(expected(
            cursor,
            "a parameter name in the instance's arguments",
        ));
    };
    if !cursor.eat("=") {
        return Err(expected(cursor, &format!("`=` after `{name}`"))
            .help("give a parameter as `Pset = 20 MPa` or `Pset = 0.9*Ps`"));
    }
    let (text, value_span) = cursor.until_separator();
    if text.is_empty() {
        return Err(Syntax::new(
            value_span,
            format!("expected a value for `{name}`"),
        ));
    }
    // A quantity when the whole value is one (as for `param`), else expression text.
    let mut value_cursor = cursor.over(value_span);
    let quantity = value_cursor.quantity().filter(|_| {
        value_cursor.skip_ws();
        value_cursor.at_end()
    });
    let value = match quantity {
        Some(q) => InitValue::Quantity(q),
        None => InitValue::Expression(text.to_string()),
    };
    Ok(UseArg {
        name,
        value,
        name_span,
        value_span,
    })
}
