//! Printing expressions: a stack-based driver shared by the text, LaTeX and Rust printers, and
//! the plain-text (book style) printer.
//!
//! The driver never recurses, so very deep expressions print without overflowing the stack.
//! Shared subexpressions are printed in full at each use.

use crate::node::{BinaryOp, ExprId, Node};
use crate::pool::ExprPool;
use std::borrow::Cow;
use std::fmt;

/// One piece of printed output: literal text, or a child expression to lay out in turn.
pub(crate) enum Piece {
    Text(Cow<'static, str>),
    Child(ExprId),
}

impl Piece {
    pub(crate) fn text(s: impl Into<Cow<'static, str>>) -> Piece {
        Piece::Text(s.into())
    }
}

/// How one printer lays out a single node in terms of text and children.
pub(crate) trait Layout {
    fn layout(&self, pool: &ExprPool, id: ExprId, out: &mut Vec<Piece>);
}

/// Write `id` with `layout`, iteratively.
pub(crate) fn render(
    pool: &ExprPool,
    layout: &impl Layout,
    id: ExprId,
    w: &mut dyn fmt::Write,
) -> fmt::Result {
    let mut stack = vec![Piece::Child(id)];
    let mut buf = Vec::new();
    while let Some(piece) = stack.pop() {
        match piece {
            Piece::Text(s) => w.write_str(&s)?,
            Piece::Child(id) => {
                layout.layout(pool, id, &mut buf);
                stack.extend(buf.drain(..).rev());
            }
        }
    }
    Ok(())
}

/// Push `child`, wrapped in `open`/`close` when `wrap`.
pub(crate) fn child(
    out: &mut Vec<Piece>,
    id: ExprId,
    wrap: bool,
    open: &'static str,
    close: &'static str,
) {
    if wrap {
        out.push(Piece::text(open));
        out.push(Piece::Child(id));
        out.push(Piece::text(close));
    } else {
        out.push(Piece::Child(id));
    }
}

/// Push `args` separated by `sep`.
pub(crate) fn list(out: &mut Vec<Piece>, args: &[ExprId], sep: &'static str) {
    for (i, &a) in args.iter().enumerate() {
        if i > 0 {
            out.push(Piece::text(sep));
        }
        out.push(Piece::Child(a));
    }
}

/// Format a finite number so that parsing it back gives the same `f64`: plain decimal for
/// magnitudes in `[1e-4, 1e16)` (and zero), exponent form (`2.2e-5`, `1e16`) otherwise.
pub fn format_number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e16).contains(&a) || !a.is_finite() {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Precedence levels of the text syntax (higher binds tighter).
pub(crate) mod prec {
    pub(crate) const COMPARE: u8 = 1;
    pub(crate) const SUM: u8 = 2;
    pub(crate) const PRODUCT: u8 = 3;
    pub(crate) const UNARY: u8 = 4;
    pub(crate) const POWER: u8 = 5;
    pub(crate) const ATOM: u8 = 6;
}

/// Whether a constant prints with a leading minus sign.
pub(crate) fn is_negative_const(v: f64) -> bool {
    !v.is_nan() && v.is_sign_negative()
}

/// The precedence of `id` as printed in text.
pub(crate) fn text_prec(pool: &ExprPool, id: ExprId) -> u8 {
    match pool.node(id) {
        Node::Const(bits) => {
            let v = f64::from_bits(*bits);
            if is_negative_const(v) && v.is_finite() {
                prec::UNARY
            } else {
                prec::ATOM
            }
        }
        Node::Neg(_) => prec::UNARY,
        Node::Binary(op, ..) => binary_prec(*op),
        Node::Compare(..) => prec::COMPARE,
        _ => prec::ATOM,
    }
}

pub(crate) fn binary_prec(op: BinaryOp) -> u8 {
    match op {
        BinaryOp::Add | BinaryOp::Sub => prec::SUM,
        BinaryOp::Mul | BinaryOp::Div => prec::PRODUCT,
        BinaryOp::Pow => prec::POWER,
    }
}

/// The plain-text printer.
struct Text;

impl Layout for Text {
    fn layout(&self, pool: &ExprPool, id: ExprId, out: &mut Vec<Piece>) {
        match pool.node(id) {
            Node::Const(bits) => {
                let v = f64::from_bits(*bits);
                let s = if v.is_nan() {
                    "(0/0)".to_string()
                } else if v.is_infinite() {
                    if v > 0.0 { "(1/0)" } else { "(-1/0)" }.to_string()
                } else {
                    format_number(v)
                };
                out.push(Piece::text(s));
            }
            Node::Var(name) => out.push(Piece::text(name.clone())),
            Node::Neg(a) => {
                out.push(Piece::text("-"));
                child(out, *a, text_prec(pool, *a) <= prec::UNARY, "(", ")");
            }
            Node::Binary(op, a, b) => {
                let p = binary_prec(*op);
                let (pa, pb) = (text_prec(pool, *a), text_prec(pool, *b));
                let (wrap_a, wrap_b) = if *op == BinaryOp::Pow {
                    (pa <= p, pb < p)
                } else {
                    (pa < p, pb <= p || pb == prec::UNARY)
                };
                child(out, *a, wrap_a, "(", ")");
                out.push(Piece::text(match op {
                    BinaryOp::Add => " + ",
                    BinaryOp::Sub => " - ",
                    other => other.symbol(),
                }));
                child(out, *b, wrap_b, "(", ")");
            }
            Node::Compare(op, a, b) => {
                child(out, *a, text_prec(pool, *a) < prec::COMPARE, "(", ")");
                out.push(Piece::text(format!(" {} ", op.symbol())));
                child(out, *b, text_prec(pool, *b) <= prec::COMPARE, "(", ")");
            }
            Node::Call(func, args) => {
                out.push(Piece::text(format!("{}(", func.name())));
                list(out, args, ", ");
                out.push(Piece::text(")"));
            }
            Node::If(c, a, b) => {
                out.push(Piece::text("if("));
                list(out, &[*c, *a, *b], ", ");
                out.push(Piece::text(")"));
            }
            Node::Table(t, x) => {
                out.push(Piece::text(format!("{}(", pool.table(*t).name())));
                out.push(Piece::Child(*x));
                out.push(Piece::text(")"));
            }
            Node::TableSlope(t, x) => {
                out.push(Piece::text(format!("{}'(", pool.table(*t).name())));
                out.push(Piece::Child(*x));
                out.push(Piece::text(")"));
            }
        }
    }
}

/// An expression printed as plain text (see [`ExprPool::display`]).
#[derive(Debug, Clone, Copy)]
pub struct DisplayExpr<'a> {
    pool: &'a ExprPool,
    id: ExprId,
}

impl fmt::Display for DisplayExpr<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        render(self.pool, &Text, self.id, f)
    }
}

impl ExprPool {
    /// `id` as plain text in the book's style, with the fewest parentheses that parse back to
    /// the same expression: `K*xv*ssqrt(Ps - P)`, `-x^2`, `a - (b - c)`.
    ///
    /// For expressions made by [`parse`](Self::parse), parsing the printed text gives the same
    /// [`ExprId`]. Other forms print as equivalent text: a negative constant prints as `-3`
    /// (which parses as `-(3)`), infinities as `(1/0)` and `(-1/0)`, NaN as `(0/0)`.
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("(a - b)/(c*d) - (-x)^2").unwrap();
    /// assert_eq!(pool.display(e).to_string(), "(a - b)/(c*d) - (-x)^2");
    /// ```
    pub fn display(&self, id: ExprId) -> DisplayExpr<'_> {
        DisplayExpr { pool: self, id }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
pub(crate) mod tests {
    use super::*;
    use crate::node::{CmpOp, Func};
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngSeed};

    fn round_trip(text: &str) -> String {
        let mut p = ExprPool::new();
        p.define_table("cd", vec![0.0, 1.0], vec![0.0, 1.0])
            .unwrap();
        let id = p.parse(text).unwrap();
        let printed = p.display(id).to_string();
        assert_eq!(
            p.parse(&printed).unwrap(),
            id,
            "{text} printed as {printed}"
        );
        printed
    }

    #[test]
    fn minimal_parentheses() {
        let cases = [
            ("a+b+c", "a + b + c"),
            ("a+(b+c)", "a + (b + c)"),
            ("a-(b-c)", "a - (b - c)"),
            ("(a*b)*c", "a*b*c"),
            ("a/(b*c)", "a/(b*c)"),
            ("(a/b)/c", "a/b/c"),
            ("a^b^c", "a^b^c"),
            ("(a^b)^c", "(a^b)^c"),
            ("(-a)^2", "(-a)^2"),
            ("-a^2", "-a^2"),
            ("-(a*b)", "-(a*b)"),
            ("-a*b", "-a*b"),
            ("--a", "-(-a)"),
            ("a*-b", "a*(-b)"),
            ("a - -b", "a - (-b)"),
            ("2^-1", "2^(-1)"),
            ("(a+b)*(c-d)", "(a + b)*(c - d)"),
            ("a < b == (c < d)", "a < b == (c < d)"),
            ("(a < b) + 1", "(a < b) + 1"),
            ("x >= -1", "x >= -1"),
            (
                "if(x > 0, -x, cd(x)) + cd'(x)",
                "if(x > 0, -x, cd(x)) + cd'(x)",
            ),
            ("ssqrt(Ps - P)*K*xv", "ssqrt(Ps - P)*K*xv"),
            ("min(a, b, c)", "min(a, b, c)"),
            (
                "2.2e-5*x + 14e6 + 1e16 + 0.0001 + 1e-300",
                "2.2e-5*x + 14000000 + 1e16 + 0.0001 + 1e-300",
            ),
        ];
        for (text, expected) in cases {
            assert_eq!(round_trip(text), expected, "{text}");
        }
    }

    #[test]
    fn builder_only_forms() {
        let mut p = ExprPool::new();
        let x = p.var("x");
        let m3 = p.num(-3.0);
        let e = p.mul(x, m3);
        assert_eq!(p.display(e).to_string(), "x*(-3)");
        let e = p.mul(m3, x);
        assert_eq!(p.display(e).to_string(), "-3*x");
        let e = p.pow(m3, x);
        assert_eq!(p.display(e).to_string(), "(-3)^x");
        for (v, s) in [
            (f64::NAN, "(0/0)"),
            (f64::INFINITY, "(1/0)"),
            (f64::NEG_INFINITY, "(-1/0)"),
            (-0.0, "-0"),
        ] {
            let c = p.num(v);
            assert_eq!(p.display(c).to_string(), s);
            let back = p.parse(s).unwrap();
            let got = p.eval(back, &|_| None).unwrap();
            assert_eq!(crate::canonical_bits(got), crate::canonical_bits(v), "{s}");
        }
    }

    #[test]
    fn very_deep_expressions_print() {
        let mut p = ExprPool::new();
        let mut e = p.var("x");
        for _ in 0..100_000 {
            e = p.call(Func::Sin, &[e]);
        }
        assert_eq!(p.display(e).to_string().len(), 100_000 * 5 + 1);
    }

    #[test]
    fn numbers_round_trip() {
        for v in [
            0.1,
            1.0 / 3.0,
            1e-5,
            123456.789,
            1e16 - 2.0,
            1e16,
            5e-324,
            f64::MAX,
            1e-4,
            9.99e-5,
        ] {
            let s = format_number(v);
            assert_eq!(s.parse::<f64>().unwrap(), v, "{s}");
        }
        assert_eq!(format_number(1e16), "1e16");
        assert_eq!(format_number(2.5e-7), "2.5e-7");
        assert_eq!(format_number(100.0), "100");
    }

    /// A random expression tree, mirroring what the parser can produce (no negative constants).
    #[derive(Debug, Clone)]
    pub(crate) enum Tree {
        Num(f64),
        Var(usize),
        Neg(Box<Tree>),
        Bin(BinaryOp, Box<Tree>, Box<Tree>),
        Cmp(CmpOp, Box<Tree>, Box<Tree>),
        Call(Func, Vec<Tree>),
        If(Box<Tree>, Box<Tree>, Box<Tree>),
        Table(Box<Tree>),
    }

    pub(crate) const VARS: [&str; 4] = ["x", "y", "z", "t"];

    pub(crate) fn tree() -> impl Strategy<Value = Tree> {
        let leaf = prop_oneof![
            2 => prop_oneof![
                Just(0.0),
                Just(1.0),
                Just(2.0),
                Just(0.5),
                0.0..100.0f64,
                (0.0..1.0f64).prop_map(|v| v * 1e-6)
            ]
            .prop_map(Tree::Num),
            // `x` (the variable the derivative tests use) three times as often as each other.
            3 => prop_oneof![3 => Just(0), 1 => 1..VARS.len()].prop_map(Tree::Var),
        ];
        let bins = [
            BinaryOp::Add,
            BinaryOp::Sub,
            BinaryOp::Mul,
            BinaryOp::Div,
            BinaryOp::Pow,
        ];
        leaf.prop_recursive(6, 48, 3, move |inner| {
            prop_oneof![
                1 => inner.clone().prop_map(|a| Tree::Neg(Box::new(a))),
                6 => (
                    proptest::sample::select(bins.to_vec()),
                    inner.clone(),
                    inner.clone()
                )
                    .prop_map(|(op, a, b)| Tree::Bin(op, Box::new(a), Box::new(b))),
                1 => (
                    proptest::sample::select(CmpOp::ALL.to_vec()),
                    inner.clone(),
                    inner.clone()
                )
                    .prop_map(|(op, a, b)| Tree::Cmp(op, Box::new(a), Box::new(b))),
                4 => (
                    proptest::sample::select(Func::ALL.to_vec()),
                    proptest::collection::vec(inner.clone(), 5)
                )
                    .prop_map(|(f, mut args)| {
                        let n = match f.arity() {
                            crate::Arity::Exact(n) => n,
                            crate::Arity::AtLeast(n) => n + args.len() % 2,
                        };
                        args.truncate(n);
                        Tree::Call(f, args)
                    }),
                1 => (inner.clone(), inner.clone(), inner.clone()).prop_map(|(c, a, b)| Tree::If(
                    Box::new(c),
                    Box::new(a),
                    Box::new(b)
                )),
                1 => inner.prop_map(|a| Tree::Table(Box::new(a))),
            ]
        })
    }

    /// A pool with table `cd` defined (the trees' `Table` nodes use it).
    pub(crate) fn pool_with_table() -> ExprPool {
        let mut p = ExprPool::new();
        p.define_table("cd", vec![0.0, 1.0, 2.0], vec![0.5, 2.0, 1.0])
            .unwrap();
        p
    }

    pub(crate) fn build(p: &mut ExprPool, t: &Tree) -> ExprId {
        match t {
            Tree::Num(v) => p.num(*v),
            Tree::Var(i) => p.var(VARS[*i]),
            Tree::Neg(a) => {
                let a = build(p, a);
                p.neg(a)
            }
            Tree::Bin(op, a, b) => {
                let (a, b) = (build(p, a), build(p, b));
                p.binary(*op, a, b)
            }
            Tree::Cmp(op, a, b) => {
                let (a, b) = (build(p, a), build(p, b));
                p.compare(*op, a, b)
            }
            Tree::Call(f, args) => {
                let args: Vec<_> = args.iter().map(|a| build(p, a)).collect();
                p.call(*f, &args)
            }
            Tree::If(c, a, b) => {
                let (c, a, b) = (build(p, c), build(p, a), build(p, b));
                p.if_(c, a, b)
            }
            Tree::Table(a) => {
                let a = build(p, a);
                let t = p.table_id("cd").unwrap();
                p.table_lookup(t, a)
            }
        }
    }

    pub(crate) fn seeded(cases: u32) -> Config {
        Config {
            cases,
            rng_seed: RngSeed::Fixed(0x4879_6472_6f62_6f6e),
            failure_persistence: None,
            ..Config::default()
        }
    }

    /// Negate the constants of `t` whose turn comes up in `bits`, and make some NaN or infinite.
    fn with_negative_constants(t: &Tree, bits: &mut u64) -> Tree {
        let mut next = || {
            *bits = bits.rotate_left(7) ^ 0x9e37_79b9_7f4a_7c15;
            *bits % 8
        };
        let b = |t: &Tree, bits: &mut u64| Box::new(with_negative_constants(t, bits));
        match t {
            Tree::Num(v) => Tree::Num(match next() {
                0..=2 => -v,
                3 => f64::NAN,
                4 => f64::NEG_INFINITY,
                _ => *v,
            }),
            Tree::Var(i) => Tree::Var(*i),
            Tree::Neg(a) => Tree::Neg(b(a, bits)),
            Tree::Bin(op, x, y) => Tree::Bin(*op, b(x, bits), b(y, bits)),
            Tree::Cmp(op, x, y) => Tree::Cmp(*op, b(x, bits), b(y, bits)),
            Tree::Call(f, args) => Tree::Call(
                *f,
                args.iter()
                    .map(|a| with_negative_constants(a, bits))
                    .collect(),
            ),
            Tree::If(c, x, y) => Tree::If(b(c, bits), b(x, bits), b(y, bits)),
            Tree::Table(a) => Tree::Table(b(a, bits)),
        }
    }

    proptest! {
        #![proptest_config(seeded(1000))]

        #[test]
        fn parse_of_print_evaluates_the_same(
            t in tree(),
            mut bits in any::<u64>(),
            point in proptest::array::uniform4(-3.0..3.0f64),
        ) {
            let t = with_negative_constants(&t, &mut bits);
            let mut p = pool_with_table();
            let id = build(&mut p, &t);
            let text = p.display(id).to_string();
            let back = p.parse(&text).unwrap();
            let vars = |n: &str| VARS.iter().position(|v| *v == n).map(|i| point[i]);
            let (a, b) = (p.eval(id, &vars).unwrap(), p.eval(back, &vars).unwrap());
            prop_assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()), "{}: {} vs {}", text, a, b);
        }

        #[test]
        fn parse_of_print_is_the_same_id(t in tree()) {
            let mut p = pool_with_table();
            let id = build(&mut p, &t);
            let text = p.display(id).to_string();
            let back = p.parse(&text);
            prop_assert_eq!(back, Ok(id), "{}", text);
        }
    }
}
