//! The expression parser: text such as `K*xv*ssqrt(Ps - P)` into the pool.
//!
//! Grammar, loosest first (all binary operators left-associative except `^`):
//!
//! ```text
//! expr    := sum (("<" | "<=" | ">" | ">=" | "==" | "!=") sum)*
//! sum     := product (("+" | "-") product)*
//! product := unary (("*" | "/") unary)*
//! unary   := ("-" | "+") unary | power
//! power   := primary ("^" unary)?            right-associative, tighter than unary minus
//! primary := number | name | name "(" args ")" | name "'" "(" expr ")" | "(" expr ")"
//! ```
//!
//! So `-x^2` is `-(x^2)`, `2^-1` is `2^(-1)` and `a^b^c` is `a^(b^c)`.

use crate::node::{CmpOp, ExprId, Func, TableId};
use crate::pool::ExprPool;
use crate::suggest::{did_you_mean, suggest};
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// How deeply parentheses, unary minus and exponents may nest before the parser gives up
/// (instead of overflowing the stack).
pub const MAX_NESTING: usize = 200;

/// A syntax error in expression text, with the byte range it refers to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Serialize, Deserialize)]
#[error("{message}")]
pub struct ParseError {
    /// Byte range into the parsed text (empty at the end of input).
    pub span: Range<usize>,
    /// What is wrong, e.g. `step takes 4 arguments (t, t0, from, to), found 2`.
    pub message: String,
}

impl ParseError {
    fn new(span: Range<usize>, message: impl Into<String>) -> Self {
        ParseError {
            span,
            message: message.into(),
        }
    }

    /// The same error with its span moved by `offset` bytes (for text embedded in a larger file).
    pub fn offset(mut self, offset: usize) -> Self {
        self.span = self.span.start + offset..self.span.end + offset;
        self
    }
}

/// The 1-based line and column (in chars) of byte `offset` in `text`.
///
/// Offsets inside a multi-byte char or past the end are clamped to the nearest char start.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[line_start..offset].chars().count() + 1)
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Prime,
    LParen,
    RParen,
    Comma,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    Cmp(CmpOp),
    Eof,
}

impl Tok {
    fn describe(&self, text: &str) -> String {
        match self {
            Tok::Eof => "the end of the input".to_string(),
            _ => format!("`{text}`"),
        }
    }
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    span: Range<usize>,
}

fn lex(text: &str) -> Result<Vec<Token>, ParseError> {
    let bytes = text.as_bytes();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let single = |tok| Some((tok, 1));
        let op = match c {
            b'(' => single(Tok::LParen),
            b')' => single(Tok::RParen),
            b',' => single(Tok::Comma),
            b'+' => single(Tok::Plus),
            b'-' => single(Tok::Minus),
            b'*' => single(Tok::Star),
            b'/' => single(Tok::Slash),
            b'^' => single(Tok::Caret),
            b'\'' => single(Tok::Prime),
            b'<' | b'>' | b'=' | b'!' => {
                let eq = bytes.get(i + 1) == Some(&b'=');
                match (c, eq) {
                    (b'<', false) => Some((Tok::Cmp(CmpOp::Lt), 1)),
                    (b'<', true) => Some((Tok::Cmp(CmpOp::Le), 2)),
                    (b'>', false) => Some((Tok::Cmp(CmpOp::Gt), 1)),
                    (b'>', true) => Some((Tok::Cmp(CmpOp::Ge), 2)),
                    (b'=', true) => Some((Tok::Cmp(CmpOp::Eq), 2)),
                    (b'!', true) => Some((Tok::Cmp(CmpOp::Ne), 2)),
                    (b'=', false) => {
                        return Err(ParseError::new(
                            i..i + 1,
                            "`=` is not an operator in an expression; write `==` to compare",
                        ));
                    }
                    _ => return Err(ParseError::new(i..i + 1, "expected `!=`, found `!`")),
                }
            }
            _ => None,
        };
        if let Some((tok, len)) = op {
            i += len;
            tokens.push(Token {
                tok,
                span: start..i,
            });
        } else if c.is_ascii_digit()
            || (c == b'.' && bytes.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            i = scan_number(bytes, i);
            let slice = &text[start..i];
            let value: f64 = slice
                .parse()
                .map_err(|_| ParseError::new(start..i, format!("invalid number `{slice}`")))?;
            if value.is_infinite() {
                return Err(ParseError::new(
                    start..i,
                    format!("number `{slice}` is too large for a 64-bit float"),
                ));
            }
            tokens.push(Token {
                tok: Tok::Num(value),
                span: start..i,
            });
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let ident = |i: &mut usize| {
                while *i < bytes.len() && (bytes[*i].is_ascii_alphanumeric() || bytes[*i] == b'_') {
                    *i += 1;
                }
            };
            ident(&mut i);
            // A dotted name (`RV1.Pset`), the name of a variable inside a component instance.
            while bytes.get(i) == Some(&b'.')
                && bytes
                    .get(i + 1)
                    .is_some_and(|b| b.is_ascii_alphabetic() || *b == b'_')
            {
                i += 1;
                ident(&mut i);
            }
            tokens.push(Token {
                tok: Tok::Ident(text[start..i].to_string()),
                span: start..i,
            });
        } else {
            let ch = text[start..].chars().next().unwrap_or('?');
            let end = start + ch.len_utf8();
            let message = if c == b'.' {
                "expected a digit after `.`".to_string()
            } else {
                format!("unexpected character `{ch}`")
            };
            return Err(ParseError::new(start..end, message));
        }
    }
    tokens.push(Token {
        tok: Tok::Eof,
        span: text.len()..text.len(),
    });
    Ok(tokens)
}

/// The end of the number starting at `i`: `digits [. digits] [(e|E) [+|-] digits]`.
/// The exponent is only taken when a digit follows, so `2e` lexes as `2` then `e`.
fn scan_number(bytes: &[u8], mut i: usize) -> usize {
    let digits = |mut i: usize| {
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    i = digits(i);
    if bytes.get(i) == Some(&b'.') {
        i = digits(i + 1);
    }
    if matches!(bytes.get(i), Some(b'e' | b'E')) {
        let mut j = i + 1;
        if matches!(bytes.get(j), Some(b'+' | b'-')) {
            j += 1;
        }
        if bytes.get(j).is_some_and(u8::is_ascii_digit) {
            i = digits(j);
        }
    }
    i
}

struct Parser<'a> {
    text: &'a str,
    tokens: Vec<Token>,
    pos: usize,
    depth: usize,
    pool: &'a mut ExprPool,
}

type PResult = Result<ExprId, ParseError>;

impl Parser<'_> {
    fn peek(&self) -> &Token {
        // The token list always ends with Eof and `pos` never moves past it.
        &self.tokens[self.pos.min(self.tokens.len() - 1)]
    }

    fn bump(&mut self) -> Token {
        let t = self.peek().clone();
        if t.tok != Tok::Eof {
            self.pos += 1;
        }
        t
    }

    fn describe(&self, t: &Token) -> String {
        t.tok.describe(&self.text[t.span.clone()])
    }

    fn expect_close(&mut self, open: &Range<usize>, what: &str) -> Result<(), ParseError> {
        let t = self.bump();
        if t.tok == Tok::RParen {
            return Ok(());
        }
        Err(ParseError::new(
            t.span.clone(),
            format!(
                "expected `)` to close the `(` {what}at byte {}, found {}",
                open.start,
                self.describe(&t)
            ),
        ))
    }

    fn comparison(&mut self) -> PResult {
        let mut lhs = self.sum()?;
        while let Tok::Cmp(op) = self.peek().tok {
            self.bump();
            let rhs = self.sum()?;
            lhs = self.pool.compare(op, lhs, rhs);
        }
        Ok(lhs)
    }

    fn sum(&mut self) -> PResult {
        let mut lhs = self.product()?;
        loop {
            let op = match self.peek().tok {
                Tok::Plus => ExprPool::add,
                Tok::Minus => ExprPool::sub,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.product()?;
            lhs = op(self.pool, lhs, rhs);
        }
    }

    fn product(&mut self) -> PResult {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek().tok {
                Tok::Star => ExprPool::mul,
                Tok::Slash => ExprPool::div,
                _ => return Ok(lhs),
            };
            self.bump();
            let rhs = self.unary()?;
            lhs = op(self.pool, lhs, rhs);
        }
    }

    fn unary(&mut self) -> PResult {
        if self.depth >= MAX_NESTING {
            return Err(ParseError::new(
                self.peek().span.clone(),
                format!("expression nests more than {MAX_NESTING} levels deep"),
            ));
        }
        self.depth += 1;
        let result = match self.peek().tok {
            Tok::Minus => {
                self.bump();
                self.unary().map(|a| self.pool.neg(a))
            }
            Tok::Plus => {
                self.bump();
                self.unary()
            }
            _ => self.power(),
        };
        self.depth -= 1;
        result
    }

    fn power(&mut self) -> PResult {
        let base = self.primary()?;
        if self.peek().tok == Tok::Caret {
            self.bump();
            let exponent = self.unary()?;
            return Ok(self.pool.pow(base, exponent));
        }
        Ok(base)
    }

    fn primary(&mut self) -> PResult {
        let t = self.bump();
        match t.tok {
            Tok::Num(v) => Ok(self.pool.num(v)),
            Tok::Ident(ref name) => match self.peek().tok {
                Tok::LParen => self.call(name, t.span.clone()),
                Tok::Prime => self.slope(name, t.span.clone()),
                _ => Ok(self.pool.var(name)),
            },
            Tok::LParen => {
                let inner = self.comparison()?;
                self.expect_close(&t.span, "")?;
                Ok(inner)
            }
            _ => Err(ParseError::new(
                t.span.clone(),
                format!("expected an expression, found {}", self.describe(&t)),
            )),
        }
    }

    fn args(&mut self, name: &str) -> Result<Vec<ExprId>, ParseError> {
        let open = self.bump().span;
        let mut args = Vec::new();
        if self.peek().tok == Tok::RParen {
            self.bump();
            return Ok(args);
        }
        loop {
            args.push(self.comparison()?);
            if self.peek().tok == Tok::Comma {
                self.bump();
                continue;
            }
            self.expect_close(&open, &format!("of `{name}(` "))?;
            return Ok(args);
        }
    }

    fn call(&mut self, name: &str, name_span: Range<usize>) -> PResult {
        enum Callee {
            If,
            Func(Func),
            Table(TableId),
        }
        let callee = if name == "if" {
            Callee::If
        } else if let Some(func) = Func::from_name(name) {
            Callee::Func(func)
        } else if let Some(table) = self.pool.table_id(name) {
            Callee::Table(table)
        } else {
            return Err(self.unknown_function(name, name_span));
        };
        let args = self.args(name)?;
        let whole = name_span.start..self.tokens[self.pos.saturating_sub(1)].span.end;
        let message = match (callee, &args[..]) {
            (Callee::If, &[c, a, b]) => return Ok(self.pool.if_(c, a, b)),
            (Callee::If, _) => {
                format!(
                    "if takes 3 arguments (condition, then, else), found {}",
                    args.len()
                )
            }
            (Callee::Func(func), _) => match self.pool.try_call(func, &args) {
                Ok(id) => return Ok(id),
                Err(_) => func.arity_message(args.len()),
            },
            (Callee::Table(table), &[x]) => return Ok(self.pool.table_lookup(table, x)),
            (Callee::Table(_), _) => table_arity_message(name, args.len()),
        };
        Err(ParseError::new(whole, message))
    }

    fn slope(&mut self, name: &str, name_span: Range<usize>) -> PResult {
        self.bump(); // the prime
        let table: Option<TableId> = self.pool.table_id(name);
        let Some(table) = table else {
            return Err(ParseError::new(
                name_span,
                format!("`{name}'` is the slope of a table, but `{name}` is not a table"),
            ));
        };
        if self.peek().tok != Tok::LParen {
            let t = self.peek().clone();
            return Err(ParseError::new(
                t.span.clone(),
                format!("expected `(` after `{name}'`, found {}", self.describe(&t)),
            ));
        }
        let args = self.args(name)?;
        let whole = name_span.start..self.tokens[self.pos.saturating_sub(1)].span.end;
        match args[..] {
            [x] => Ok(self.pool.table_slope(table, x)),
            _ => Err(ParseError::new(
                whole,
                table_arity_message(&format!("{name}'"), args.len()),
            )),
        }
    }

    fn unknown_function(&self, name: &str, span: Range<usize>) -> ParseError {
        let mut known: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
        known.push("if");
        let tables: Vec<&str> = self.pool.tables().iter().map(|t| t.name()).collect();
        let hint = did_you_mean(&suggest(name, known.iter().chain(tables.iter()).copied()));
        let mut message = format!(
            "unknown function `{name}`{hint}; known functions: {}",
            known.join(", ")
        );
        if !tables.is_empty() {
            message.push_str(&format!("; tables: {}", tables.join(", ")));
        }
        ParseError::new(span, message)
    }
}

fn table_arity_message(name: &str, found: usize) -> String {
    format!("table `{name}` takes 1 argument (x), found {found}")
}

impl ExprPool {
    /// Parse expression text into this pool.
    ///
    /// Identifiers are variables, except `name(…)` which calls a built-in function, `if`, or a
    /// table defined (before parsing) with [`define_table`](Self::define_table), and
    /// `name'(x)`, the slope of table `name`.
    /// Never panics; errors carry a byte span into `text`.
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("-x^2 + 1e-3*y").unwrap();
    /// assert_eq!(pool.display(e).to_string(), "-x^2 + 0.001*y");
    /// let err = pool.parse("step(t, 1)").unwrap_err();
    /// assert_eq!(err.message, "step takes 4 arguments (t, t0, from, to), found 2");
    /// assert_eq!(err.span, 0..10);
    /// ```
    pub fn parse(&mut self, text: &str) -> Result<ExprId, ParseError> {
        let tokens = lex(text)?;
        let mut parser = Parser {
            text,
            tokens,
            pos: 0,
            depth: 0,
            pool: self,
        };
        let id = parser.comparison()?;
        let t = parser.peek().clone();
        if t.tok != Tok::Eof {
            let what = parser.describe(&t);
            let message = match t.tok {
                Tok::RParen => "unmatched `)`".to_string(),
                Tok::Ident(_) | Tok::Num(_) | Tok::LParen => {
                    format!("expected an operator, found {what} (write `*` to multiply)")
                }
                _ => format!("unexpected {what} after the end of the expression"),
            };
            return Err(ParseError::new(t.span, message));
        }
        Ok(id)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::node::{BinaryOp, Node};
    use proptest::prelude::*;

    fn parse_err(text: &str) -> ParseError {
        ExprPool::new().parse(text).unwrap_err()
    }

    #[test]
    fn precedence_and_associativity() {
        let mut p = ExprPool::new();
        let x = p.var("x");
        let two = p.num(2.0);
        let x2 = p.pow(x, two);
        let neg = p.neg(x2);
        assert_eq!(p.parse("-x^2").unwrap(), neg);
        let a = p.var("a");
        let b = p.var("b");
        let c = p.var("c");
        let bc = p.pow(b, c);
        let abc = p.pow(a, bc);
        assert_eq!(p.parse("a^b^c").unwrap(), abc);
        let ab = p.sub(a, b);
        let abc = p.sub(ab, c);
        assert_eq!(p.parse("a - b - c").unwrap(), abc);
        let ab = p.div(a, b);
        let abc = p.div(ab, c);
        assert_eq!(p.parse("a/b/c").unwrap(), abc);
        let m = p.mul(b, c);
        let s = p.add(a, m);
        let lt = p.compare(CmpOp::Lt, s, x);
        assert_eq!(p.parse("a + b*c < x").unwrap(), lt);
        let one = p.num(1.0);
        let m1 = p.neg(one);
        let pw = p.pow(two, m1);
        assert_eq!(p.parse("2^-1").unwrap(), pw);
        assert_eq!(p.parse("+x").unwrap(), x);
        assert_eq!(p.parse("((x))").unwrap(), x);
    }

    #[test]
    fn numbers() {
        let mut p = ExprPool::new();
        for (text, v) in [
            ("1e-5", 1e-5),
            (".5", 0.5),
            ("5.", 5.0),
            ("2.5E+3", 2500.0),
            ("007", 7.0),
        ] {
            let id = p.parse(text).unwrap();
            assert_eq!(p.const_value(id), Some(v), "{text}");
        }
        assert_eq!(
            parse_err("2e").message,
            "expected an operator, found `e` (write `*` to multiply)"
        );
        assert_eq!(
            parse_err("1e999").message,
            "number `1e999` is too large for a 64-bit float"
        );
        assert_eq!(parse_err("1 . 2").message, "expected a digit after `.`");
    }

    #[test]
    fn calls_and_tables() {
        let mut p = ExprPool::new();
        let t = p
            .define_table("cd", vec![0.0, 1.0], vec![0.6, 0.7])
            .unwrap();
        let id = p.parse("cd(x) + cd'(x)").unwrap();
        let x = p.var("x");
        let l = p.table_lookup(t, x);
        let s = p.table_slope(t, x);
        assert_eq!(id, p.add(l, s));
        let id = p
            .parse("if(x > 0, step(t, 1, 0, 2), min(x, 1, 2))")
            .unwrap();
        assert!(matches!(p.node(id), Node::If(..)));
        let id = p.parse("pow(x, 2)").unwrap();
        assert!(matches!(p.node(id), Node::Call(Func::Pow, _)));
        let id = p.parse("x ^ 2").unwrap();
        assert!(matches!(p.node(id), Node::Binary(BinaryOp::Pow, _, _)));
        let e = p.parse("cd(x, 2)").unwrap_err();
        assert_eq!(e.message, "table `cd` takes 1 argument (x), found 2");
        let e = p.parse("y'(x)").unwrap_err();
        assert_eq!(
            e.message,
            "`y'` is the slope of a table, but `y` is not a table"
        );
        let e = p.parse("sqr(x)").unwrap_err();
        assert!(
            e.message.starts_with(
                "unknown function `sqr`; did you mean `sqrt`?; known functions: abs, atan2,"
            ),
            "{}",
            e.message
        );
        assert!(e.message.ends_with("tanh, if; tables: cd"), "{}", e.message);
        assert_eq!(e.span, 0..3);
    }

    #[test]
    fn dotted_names_are_one_variable() {
        let mut p = ExprPool::new();
        let e = p.parse("RV1.Pset*2 + Pump.RV.x_1 - 1.5").unwrap();
        let vars: Vec<String> = p.free_vars(e).into_iter().collect();
        assert_eq!(vars, ["Pump.RV.x_1", "RV1.Pset"]);
        // A dot not followed by a letter is not part of a name.
        assert!(p.parse("a.5").is_err());
        assert!(p.parse("a. b").is_err());
    }

    #[test]
    fn error_messages_and_spans() {
        let cases = [
            (
                "step(t, 1)",
                0..10,
                "step takes 4 arguments (t, t0, from, to), found 2",
            ),
            (
                "ramp(t)",
                0..7,
                "ramp takes 5 arguments (t, t0, duration, from, to), found 1",
            ),
            (
                "if(a, b)",
                0..8,
                "if takes 3 arguments (condition, then, else), found 2",
            ),
            (
                "min(a)",
                0..6,
                "min takes at least 2 arguments (a, b, ...), found 1",
            ),
            ("sqrt()", 0..6, "sqrt takes 1 argument (x), found 0"),
            (
                "a +",
                3..3,
                "expected an expression, found the end of the input",
            ),
            (
                "(a + b",
                6..6,
                "expected `)` to close the `(` at byte 0, found the end of the input",
            ),
            ("f(a", 0..1, "unknown function `f`"),
            (
                "sin(a b)",
                6..7,
                "expected `)` to close the `(` of `sin(` at byte 3, found `b`",
            ),
            ("a)", 1..2, "unmatched `)`"),
            (
                "2 x",
                2..3,
                "expected an operator, found `x` (write `*` to multiply)",
            ),
            (
                "a = b",
                2..3,
                "`=` is not an operator in an expression; write `==` to compare",
            ),
            ("a ! b", 2..3, "expected `!=`, found `!`"),
            ("a # b", 2..3, "unexpected character `#`"),
            ("Δp", 0..2, "unexpected character `Δ`"),
            (
                "a , b",
                2..3,
                "unexpected `,` after the end of the expression",
            ),
            (
                "",
                0..0,
                "expected an expression, found the end of the input",
            ),
            (
                "x'",
                0..1,
                "`x'` is the slope of a table, but `x` is not a table",
            ),
        ];
        for (text, span, message) in cases {
            let e = parse_err(text);
            assert!(e.message.starts_with(message), "{text}: {}", e.message);
            assert_eq!(e.span, span, "{text}");
        }
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let deep = format!("{}x{}", "(".repeat(10_000), ")".repeat(10_000));
        assert!(parse_err(&deep).message.contains("nests more than"));
        assert!(
            parse_err(&"-".repeat(100_000))
                .message
                .contains("nests more than")
        );
        let ok = format!("{}x{}", "(".repeat(150), ")".repeat(150));
        assert!(ExprPool::new().parse(&ok).is_ok());
        // A long flat chain is fine: it is parsed by a loop.
        let chain = vec!["x"; 50_000].join(" - ");
        assert!(ExprPool::new().parse(&chain).is_ok());
    }

    #[test]
    fn line_and_column() {
        let text = "a\nbc\n  dé f";
        assert_eq!(line_col(text, 0), (1, 1));
        assert_eq!(line_col(text, 3), (2, 2));
        assert_eq!(line_col(text, 10), (3, 5));
        assert_eq!(line_col(text, 9), (3, 4));
        assert_eq!(line_col(text, 999), (3, 7));
        let e = parse_err("a +").offset(10);
        assert_eq!(e.span, 13..13);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn never_panics_on_arbitrary_text(text in "\\PC{0,40}") {
            let mut p = ExprPool::new();
            let _ = p.parse(&text);
        }

        #[test]
        fn never_panics_on_expression_like_text(text in "[-+*/^()<>=!,.'a-c0-9e ]{0,40}|(sqrt|if|step|min|cd)\\([a-c0-9, ()]{0,12}") {
            let mut p = ExprPool::new();
            p.define_table("cd", vec![0.0, 1.0], vec![0.0, 1.0]).unwrap();
            if let Err(e) = p.parse(&text) {
                prop_assert!(e.span.start <= e.span.end && e.span.end <= text.len());
                prop_assert!(text.is_char_boundary(e.span.start) && text.is_char_boundary(e.span.end));
            }
        }
    }
}
