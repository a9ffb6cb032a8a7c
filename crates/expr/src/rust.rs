//! The Rust source printer: an `f64` expression using `f64` methods.

use crate::node::{BinaryOp, ExprId, Func, Node};
use crate::pool::ExprPool;
use crate::print::{Layout, Piece, list, render};
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;

const SUM: u8 = 4;
const PRODUCT: u8 = 5;
const UNARY: u8 = 6;
const ATOM: u8 = 7;

const KEYWORDS: [&str; 50] = [
    "as",
    "break",
    "const",
    "continue",
    "else",
    "enum",
    "extern",
    "false",
    "fn",
    "for",
    "if",
    "impl",
    "in",
    "let",
    "loop",
    "match",
    "mod",
    "move",
    "mut",
    "pub",
    "ref",
    "return",
    "static",
    "struct",
    "trait",
    "true",
    "type",
    "unsafe",
    "use",
    "where",
    "while",
    "async",
    "await",
    "dyn",
    "abstract",
    "become",
    "box",
    "do",
    "final",
    "macro",
    "override",
    "priv",
    "typeof",
    "unsized",
    "virtual",
    "yield",
    "try",
    "gen",
    "union",
    "macro_rules",
];

/// A variable name as a Rust identifier: keywords become raw identifiers (`r#type`), and the
/// names that cannot be raw (`self`, `Self`, `super`, `crate`, `_`) get a trailing `_`; the dots
/// of a component instance's dotted name become `__` (`RV1.Pset` is `RV1__Pset`).
pub fn rust_ident(name: &str) -> String {
    if name.contains('.') {
        return name.replace('.', "__");
    }
    match name {
        "self" | "Self" | "super" | "crate" | "_" => format!("{name}_"),
        _ if KEYWORDS.contains(&name) => format!("r#{name}"),
        _ => name.to_string(),
    }
}

fn literal(v: f64) -> String {
    if v.is_nan() {
        "f64::NAN".to_string()
    } else if v == f64::INFINITY {
        "f64::INFINITY".to_string()
    } else if v == f64::NEG_INFINITY {
        "f64::NEG_INFINITY".to_string()
    } else {
        format!("{v:?}")
    }
}

struct Rust<'f> {
    vars: &'f dyn Fn(&str) -> String,
    constant: RefCell<HashMap<ExprId, bool>>,
}

impl Rust<'_> {
    /// Whether `id` has no variables (so a method call on it would have an ambiguous float type).
    fn is_constant(&self, pool: &ExprPool, id: ExprId) -> bool {
        if let Some(&c) = self.constant.borrow().get(&id) {
            return c;
        }
        let c = !pool
            .reachable(&[id])
            .into_iter()
            .any(|n| matches!(pool.node(n), Node::Var(_)));
        self.constant.borrow_mut().insert(id, c);
        c
    }

    /// `receiver.method(args)`, or `f64::method(receiver, args)` when the receiver has no
    /// variables.
    fn method(
        &self,
        pool: &ExprPool,
        out: &mut Vec<Piece>,
        receiver: ExprId,
        method: &'static str,
        args: &[ExprId],
    ) {
        if self.is_constant(pool, receiver) {
            out.push(Piece::text(format!("f64::{method}(")));
            out.push(Piece::Child(receiver));
            for &a in args {
                out.push(Piece::text(", "));
                out.push(Piece::Child(a));
            }
            out.push(Piece::text(")"));
            return;
        }
        wrap(out, receiver, prec(pool, receiver) < ATOM);
        out.push(Piece::text(format!(".{method}(")));
        list(out, args, ", ");
        out.push(Piece::text(")"));
    }
}

fn wrap(out: &mut Vec<Piece>, id: ExprId, wrap: bool) {
    crate::print::child(out, id, wrap, "(", ")");
}

fn prec(pool: &ExprPool, id: ExprId) -> u8 {
    match pool.node(id) {
        Node::Const(bits) => {
            let v = f64::from_bits(*bits);
            if v < 0.0 || (v == 0.0 && v.is_sign_negative()) {
                UNARY
            } else {
                ATOM
            }
        }
        Node::Neg(_) => UNARY,
        Node::Binary(BinaryOp::Add | BinaryOp::Sub, ..) => SUM,
        Node::Binary(BinaryOp::Mul | BinaryOp::Div, ..) => PRODUCT,
        _ => ATOM,
    }
}

impl Layout for Rust<'_> {
    fn layout(&self, pool: &ExprPool, id: ExprId, out: &mut Vec<Piece>) {
        match pool.node(id) {
            Node::Const(bits) => out.push(Piece::text(literal(f64::from_bits(*bits)))),
            Node::Var(name) => out.push(Piece::text((self.vars)(name))),
            Node::Neg(a) => {
                out.push(Piece::text("-"));
                wrap(
                    out,
                    *a,
                    prec(pool, *a) < UNARY || matches!(pool.node(*a), Node::Neg(_)),
                );
            }
            Node::Binary(BinaryOp::Pow, a, b) => self.method(pool, out, *a, "powf", &[*b]),
            Node::Binary(op, a, b) => {
                let p = if matches!(op, BinaryOp::Add | BinaryOp::Sub) {
                    SUM
                } else {
                    PRODUCT
                };
                wrap(out, *a, prec(pool, *a) < p);
                out.push(Piece::text(format!(" {} ", op.symbol())));
                wrap(out, *b, prec(pool, *b) <= p);
            }
            Node::Compare(op, a, b) => {
                out.push(Piece::text("(if "));
                out.push(Piece::Child(*a));
                out.push(Piece::text(format!(" {} ", op.symbol())));
                out.push(Piece::Child(*b));
                out.push(Piece::text(" { 1.0 } else { 0.0 })"));
            }
            Node::If(c, a, b) => {
                out.push(Piece::text("(if "));
                match pool.node(*c) {
                    Node::Compare(op, x, y) => {
                        out.push(Piece::Child(*x));
                        out.push(Piece::text(format!(" {} ", op.symbol())));
                        out.push(Piece::Child(*y));
                    }
                    _ => {
                        out.push(Piece::Child(*c));
                        out.push(Piece::text(" != 0.0"));
                    }
                }
                out.push(Piece::text(" { "));
                out.push(Piece::Child(*a));
                out.push(Piece::text(" } else { "));
                out.push(Piece::Child(*b));
                out.push(Piece::text(" })"));
            }
            Node::Call(func, args) => self.call(pool, out, *func, args),
            Node::Table(t, x) | Node::TableSlope(t, x) => {
                let suffix = if matches!(pool.node(id), Node::TableSlope(..)) {
                    "_slope"
                } else {
                    ""
                };
                out.push(Piece::text(format!("{}{suffix}(", pool.table(*t).name())));
                out.push(Piece::Child(*x));
                out.push(Piece::text(")"));
            }
        }
    }
}

impl Rust<'_> {
    fn call(&self, pool: &ExprPool, out: &mut Vec<Piece>, func: Func, args: &[ExprId]) {
        let method = match func {
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Tanh => "tanh",
            Func::Atan2 => "atan2",
            Func::Pow => "powf",
            Func::Min | Func::Max => {
                // min(min(a, b), c): the NaN-propagating helpers, nested.
                let Some((&first, rest)) = args.split_first() else {
                    return;
                };
                out.push(Piece::text(format!("{}(", func.name()).repeat(rest.len())));
                out.push(Piece::Child(first));
                for &a in rest {
                    out.push(Piece::text(", "));
                    out.push(Piece::Child(a));
                    out.push(Piece::text(")"));
                }
                return;
            }
            Func::Sign | Func::Ssqrt | Func::Step | Func::Ramp | Func::Sine => {
                out.push(Piece::text(format!("{}(", func.name())));
                list(out, args, ", ");
                out.push(Piece::text(")"));
                return;
            }
        };
        if let Some((&receiver, rest)) = args.split_first() {
            self.method(pool, out, receiver, method, rest);
        }
    }
}

/// An expression printed as Rust source (see [`ExprPool::rust`]).
pub struct RustExpr<'a> {
    pool: &'a ExprPool,
    id: ExprId,
    vars: &'a dyn Fn(&str) -> String,
}

impl fmt::Debug for RustExpr<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("RustExpr")
            .field("id", &self.id)
            .finish_non_exhaustive()
    }
}

impl fmt::Display for RustExpr<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let layout = Rust {
            vars: self.vars,
            constant: RefCell::new(HashMap::new()),
        };
        render(self.pool, &layout, self.id, f)
    }
}

impl ExprPool {
    /// `id` as a Rust `f64` expression: `x.sqrt()`, `a.powf(b)`, `(if c != 0.0 { a } else { b })`,
    /// comparisons as `(if a < b { 1.0 } else { 0.0 })`.
    ///
    /// The code expects `sign`, `ssqrt`, `min`, `max`, `step`, `ramp` and `sine` from
    /// [`expr::func`](crate::func)
    /// in scope, and a `fn name(x: f64) -> f64` (and `name_slope`) for each table used.
    /// Variables print as Rust identifiers ([`rust_ident`]); see [`rust_with`](Self::rust_with)
    /// to map them to, say, slice elements. Evaluating the printed code gives exactly the
    /// values [`eval`](Self::eval) gives.
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("K*xv*ssqrt(Ps - P) + x^2").unwrap();
    /// assert_eq!(pool.rust(e).to_string(), "K * xv * ssqrt(Ps - P) + x.powf(2.0)");
    /// ```
    pub fn rust(&self, id: ExprId) -> RustExpr<'_> {
        RustExpr {
            pool: self,
            id,
            vars: &|name: &str| rust_ident(name),
        }
    }

    /// Like [`rust`](Self::rust), with each variable printed as `vars(name)` (e.g. `p[3]`).
    pub fn rust_with<'a>(&'a self, id: ExprId, vars: &'a dyn Fn(&str) -> String) -> RustExpr<'a> {
        RustExpr {
            pool: self,
            id,
            vars,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::func::{max, min, ramp, sign, sine, ssqrt, step};

    fn rust(text: &str) -> String {
        let mut p = ExprPool::new();
        p.define_table("cd", vec![0.0, 1.0], vec![0.6, 0.7])
            .unwrap();
        let id = p.parse(text).unwrap();
        p.rust(id).to_string()
    }

    #[test]
    fn idents() {
        assert_eq!(rust_ident("x"), "x");
        assert_eq!(rust_ident("type"), "r#type");
        assert_eq!(rust_ident("self"), "self_");
        assert_eq!(rust_ident("_"), "__");
    }

    #[test]
    fn snapshots() {
        let cases = [
            "K*xv*ssqrt(Ps - P)",
            "(Qs - Qa)/Ca",
            "A*Pa - Kf*v",
            "-x^2 + (-x)^2 + 2^x + 2^-1",
            "sqrt(a + b) + abs(-x) + exp(-t/tau) + ln(x)",
            "sqrt(2) + (2 + 3)^0.5 + min(1, 2, x) + max(x, y, 2)",
            "atan2(y, x) + pow(a, b) + tanh(x) + sin(x) + cos(x) + tan(x)",
            "if(x > 0, x, -x) + if(c, 1, 2) + (a <= b) + (a == b)",
            "step(t, 0.1, 0, 2) + ramp(t, 0, 1, 0, 5) + sine(t, 1, 50, 0, 0) + sign(x)",
            "cd(x) + cd'(x)",
            "a - (b - c) + a/(b*c) - -d + 1e-7 + 1e16 + type",
        ];
        let out: Vec<String> = cases
            .iter()
            .map(|c| format!("{c}\n  {}", rust(c)))
            .collect();
        insta::assert_snapshot!(out.join("\n"));
    }

    #[test]
    fn variable_mapping() {
        let mut p = ExprPool::new();
        let id = p.parse("x*y + x").unwrap();
        let map = |n: &str| format!("s[{}]", if n == "x" { 0 } else { 1 });
        assert_eq!(p.rust_with(id, &map).to_string(), "s[0] * s[1] + s[0]");
    }

    /// The printed code, pasted here, compiles and agrees with the evaluator.
    #[test]
    fn printed_code_compiles_and_agrees() {
        let text = "K*xv*ssqrt(Ps - P) + if(x > 0, sqrt(x), -x^2) + (-x)^2 + sign(x) + min(x, 1, P)/max(2, x) \
                    + step(t, 0.1, 0, 2) + ramp(t, 0, 1, 0, 5) + sine(t, 1, 50, 0, 0) + (x <= P) + sqrt(2) + 2^-1";
        let (k, xv, ps, big_p, x, t) = (2.0, 0.3, 10.0, 4.0, -1.5, 0.37);
        let compiled = K_XV(k, xv, ps, big_p, x, t);
        #[allow(non_snake_case)]
        #[rustfmt::skip]
        fn K_XV(K: f64, xv: f64, Ps: f64, P: f64, x: f64, t: f64) -> f64 {
            K * xv * ssqrt(Ps - P) + (if x > 0.0 { x.sqrt() } else { -x.powf(2.0) }) + (-x).powf(2.0) + sign(x) + min(min(x, 1.0), P) / max(2.0, x) + step(t, 0.1, 0.0, 2.0) + ramp(t, 0.0, 1.0, 0.0, 5.0) + sine(t, 1.0, 50.0, 0.0, 0.0) + (if x <= P { 1.0 } else { 0.0 }) + f64::sqrt(2.0) + f64::powf(2.0, -1.0)
        }
        let mut p = ExprPool::new();
        let id = p.parse(text).unwrap();
        let printed = p.rust(id).to_string();
        let body = "K * xv * ssqrt(Ps - P) + (if x > 0.0 { x.sqrt() } else { -x.powf(2.0) }) + (-x).powf(2.0) + sign(x) + min(min(x, 1.0), P) / max(2.0, x) + step(t, 0.1, 0.0, 2.0) + ramp(t, 0.0, 1.0, 0.0, 5.0) + sine(t, 1.0, 50.0, 0.0, 0.0) + (if x <= P { 1.0 } else { 0.0 }) + f64::sqrt(2.0) + f64::powf(2.0, -1.0)";
        assert_eq!(printed, body);
        let vars = |n: &str| match n {
            "K" => Some(k),
            "xv" => Some(xv),
            "Ps" => Some(ps),
            "P" => Some(big_p),
            "x" => Some(x),
            "t" => Some(t),
            _ => None,
        };
        assert_eq!(p.eval(id, &vars).unwrap().to_bits(), compiled.to_bits());
    }
}
