//! `param`, `input` and `table` statements.

use super::{PResult, Parser, Syntax, expected};
use crate::diagnostic::Decorate;
use crate::document::{
    DerivedDecl, InitDecl, InitValue, InputDecl, InputFunction, ParamDecl, Point, Quantity,
    TableDecl,
};
use crate::lexer::Cursor;
use crate::span::Span;
use crate::suggest::did_you_mean;

/// The input functions and their keyword arguments (required ones first).
const INPUT_FUNCTIONS: [(&str, &[&str], &[&str]); 3] = [
    ("step", &["to"], &["at", "from"]),
    ("ramp", &["over", "to"], &["at", "from"]),
    ("sine", &["amplitude", "frequency"], &["phase", "offset"]),
];

/// `NAME =` at the start of a `param`, `input`, `table` or `init` statement.
fn name_and_equals(cursor: &mut Cursor<'_>, statement: &str) -> PResult<(String, Span)> {
    let Some(name) = cursor.ident() else {
        return Err(expected(cursor, &format!("a name after `{statement}`")));
    };
    if !cursor.eat("=") {
        return Err(expected(
            cursor,
            &format!("`=` after `{statement} {}`", name.0),
        ));
    }
    Ok(name)
}

/// One keyword argument `key: quantity` as parsed, before it is checked against the function.
struct Argument {
    key: String,
    key_span: Span,
    value: Quantity,
}

impl Parser<'_> {
    pub(super) fn param(
        &mut self,
        cursor: &mut Cursor<'_>,
        description: Option<String>,
    ) -> PResult<()> {
        let (name, name_span) = name_and_equals(cursor, "param")?;
        let start = cursor.pos();
        if let Some(value) = cursor.quantity() {
            cursor.skip_ws();
            if cursor.at_end() {
                self.model.params.push(ParamDecl {
                    name,
                    value,
                    description,
                    name_span,
                });
                return Ok(());
            }
        }
        // Not a plain quantity: a derived parameter, an expression of other parameters.
        cursor.reset(start);
        let (expr, expr_span) = cursor.rest();
        if expr.is_empty() {
            return Err(Syntax::new(
                expr_span,
                format!("expected a value for `{name}`, such as `14 MPa`"),
            ));
        }
        self.model.derived.push(DerivedDecl {
            name,
            expr: expr.to_string(),
            description,
            name_span,
            expr_span,
        });
        Ok(())
    }

    /// `init NAME = VALUE`: a quantity, as for `param`, or else expression text.
    pub(super) fn init(
        &mut self,
        cursor: &mut Cursor<'_>,
        description: Option<String>,
    ) -> PResult<()> {
        // An `init` may name a state inside an instance: `init RV1.x = 2 mm`.
        let Some((name, name_span)) = cursor.path() else {
            return Err(expected(cursor, "a name after `init`"));
        };
        if !cursor.eat("=") {
            return Err(expected(cursor, &format!("`=` after `init {name}`")));
        }
        let start = cursor.pos();
        if let Some(quantity) = cursor.quantity() {
            cursor.skip_ws();
            if cursor.at_end() {
                self.model.inits.push(InitDecl {
                    name,
                    value_span: quantity.span,
                    value: InitValue::Quantity(quantity),
                    description,
                    name_span,
                });
                return Ok(());
            }
        }
        cursor.reset(start);
        let (expr, value_span) = cursor.rest();
        if expr.is_empty() {
            return Err(Syntax::new(
                value_span,
                format!("expected an initial value for `{name}`, such as `7 MPa` or `Ps/2`"),
            ));
        }
        self.model.inits.push(InitDecl {
            name,
            value: InitValue::Expression(expr.to_string()),
            description,
            name_span,
            value_span,
        });
        Ok(())
    }

    pub(super) fn input(
        &mut self,
        cursor: &mut Cursor<'_>,
        description: Option<String>,
    ) -> PResult<()> {
        let (name, name_span) = name_and_equals(cursor, "input")?;
        let Some((function, function_span)) = cursor.ident() else {
            return Err(
                expected(cursor, "an input function (step, ramp, sine or table)").help(
                    "for example `input Xv = ramp(at: 10 ms, over: 50 ms, from: 0 mm, to: 2 mm)`",
                ),
            );
        };
        let function_value = if function == "table" {
            InputFunction::Table(points(cursor)?)
        } else {
            let Some((_, required, optional)) = INPUT_FUNCTIONS.iter().find(|f| f.0 == function)
            else {
                let hint = did_you_mean(&function, ["step", "ramp", "sine", "table"]);
                return Err(Syntax::new(
                    function_span,
                    format!("unknown input function `{function}`{hint}"),
                )
                .help("inputs are step(…), ramp(…), sine(…) or table […]"));
            };
            let arguments = keyword_arguments(cursor, &function)?;
            let Some(args) =
                self.check_arguments(&function, function_span, arguments, required, optional)
            else {
                return Ok(());
            };
            build_function(&function, args)
        };
        end_of_statement(cursor)?;
        self.model.inputs.push(InputDecl {
            name,
            function: function_value,
            description,
            name_span,
            function_span,
        });
        Ok(())
    }

    pub(super) fn table(
        &mut self,
        cursor: &mut Cursor<'_>,
        description: Option<String>,
    ) -> PResult<()> {
        let (name, name_span) = name_and_equals(cursor, "table")?;
        let points = points(cursor)?;
        end_of_statement(cursor)?;
        self.model.tables.push(TableDecl {
            name,
            points,
            description,
            name_span,
        });
        Ok(())
    }

    /// Check keyword arguments against a function's required and optional names; report
    /// every unknown, repeated and missing one. Returns the values by name when all is well.
    fn check_arguments(
        &mut self,
        function: &str,
        function_span: Span,
        arguments: Vec<Argument>,
        required: &[&str],
        optional: &[&str],
    ) -> Option<Vec<(String, Quantity)>> {
        let mut ok = true;
        let mut seen: Vec<(String, Quantity)> = Vec::new();
        let all = || required.iter().chain(optional.iter()).copied();
        for arg in arguments {
            if !all().any(|k| k == arg.key) {
                let hint = did_you_mean(&arg.key, all());
                let names = all().collect::<Vec<_>>().join(", ");
                self.sink
                    .error(
                        arg.key_span,
                        format!("unknown argument `{}` of {function}{hint}", arg.key),
                    )
                    .help(format!("{function} takes {names}"));
                ok = false;
            } else if seen.iter().any(|(k, _)| *k == arg.key) {
                self.sink.error(
                    arg.key_span,
                    format!("argument `{}` of {function} is given twice", arg.key),
                );
                ok = false;
            } else {
                seen.push((arg.key, arg.value));
            }
        }
        for key in required {
            if !seen.iter().any(|(k, _)| k == key) {
                self.sink
                    .error(
                        function_span,
                        format!("{function} needs the argument `{key}`"),
                    )
                    .help(signature(function, required, optional));
                ok = false;
            }
        }
        ok.then_some(seen)
    }
}

fn signature(function: &str, required: &[&str], optional: &[&str]) -> String {
    let args: Vec<String> = required
        .iter()
        .map(|k| format!("{k}: …"))
        .chain(optional.iter().map(|k| format!("[{k}: …]")))
        .collect();
    format!("write {function}({})", args.join(", "))
}

/// `( key: quantity, … )`.
fn keyword_arguments(cursor: &mut Cursor<'_>, function: &str) -> PResult<Vec<Argument>> {
    if !cursor.eat("(") {
        return Err(expected(cursor, &format!("`(` after `{function}`")));
    }
    let mut arguments = Vec::new();
    if cursor.eat(")") {
        return Ok(arguments);
    }
    loop {
        let Some((key, key_span)) = cursor.ident() else {
            return Err(expected(cursor, "an argument name such as `at`")
                .help("arguments are written `name: value`, e.g. `at: 10 ms`"));
        };
        if !cursor.eat(":") {
            return Err(expected(cursor, &format!("`:` after `{key}`")));
        }
        let Some(value) = cursor.quantity() else {
            return Err(expected(
                cursor,
                &format!("a value for `{key}`, such as `10 ms`"),
            ));
        };
        arguments.push(Argument {
            key,
            key_span,
            value,
        });
        if cursor.eat(")") {
            return Ok(arguments);
        }
        if !cursor.eat(",") {
            return Err(expected(cursor, "`,` or `)`"));
        }
    }
}

/// `[ x: y, … ]` with an optional trailing comma.
fn points(cursor: &mut Cursor<'_>) -> PResult<Vec<Point>> {
    if !cursor.eat("[") {
        return Err(expected(cursor, "`[` to start the table's points")
            .help("write points as `[0 mm: 0, 1 mm: 0.6]`"));
    }
    let mut points = Vec::new();
    loop {
        if cursor.eat("]") {
            return Ok(points);
        }
        let Some(x) = cursor.quantity() else {
            return Err(expected(cursor, "a point `x: y` or `]`"));
        };
        if !cursor.eat(":") {
            return Err(expected(cursor, "`:` between a point's x and y"));
        }
        let Some(y) = cursor.quantity() else {
            return Err(expected(cursor, "the point's y value"));
        };
        points.push(Point(x, y));
        if !cursor.eat(",") {
            if cursor.eat("]") {
                return Ok(points);
            }
            return Err(expected(cursor, "`,` or `]`"));
        }
    }
}

pub(super) fn end_of_statement(cursor: &mut Cursor<'_>) -> PResult<()> {
    cursor.skip_ws();
    if cursor.at_end() {
        Ok(())
    } else {
        Err(expected(cursor, "the end of the line"))
    }
}

fn build_function(function: &str, mut args: Vec<(String, Quantity)>) -> InputFunction {
    let mut take = |key: &str| {
        args.iter()
            .position(|(k, _)| k == key)
            .map(|i| args.swap_remove(i).1)
    };
    // `check_arguments` guarantees the required ones; a placeholder keeps this total.
    let mut required = |key: &str| take(key).unwrap_or_else(|| Quantity::new(0.0, ""));
    match function {
        "step" => InputFunction::Step {
            to: required("to"),
            at: None,
            from: None,
        },
        "ramp" => InputFunction::Ramp {
            over: required("over"),
            to: required("to"),
            at: None,
            from: None,
        },
        _ => InputFunction::Sine {
            amplitude: required("amplitude"),
            frequency: required("frequency"),
            phase: None,
            offset: None,
        },
    }
    .with_optional(args)
}

impl InputFunction {
    fn with_optional(mut self, args: Vec<(String, Quantity)>) -> InputFunction {
        for (key, value) in args {
            let slot = match (&mut self, key.as_str()) {
                (InputFunction::Step { at, .. } | InputFunction::Ramp { at, .. }, "at") => at,
                (InputFunction::Step { from, .. } | InputFunction::Ramp { from, .. }, "from") => {
                    from
                }
                (InputFunction::Sine { phase, .. }, "phase") => phase,
                (InputFunction::Sine { offset, .. }, "offset") => offset,
                _ => continue,
            };
            *slot = Some(value);
        }
        self
    }
}
