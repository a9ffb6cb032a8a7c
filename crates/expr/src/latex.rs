//! The LaTeX printer.

use crate::node::{BinaryOp, CmpOp, ExprId, Func, Node};
use crate::pool::ExprPool;
use crate::print::{Layout, Piece, child, format_number, is_negative_const, list, render};
use std::fmt;

const COMPARE: u8 = 1;
const SUM: u8 = 2;
const PRODUCT: u8 = 3;
const UNARY: u8 = 4;
const FRAC: u8 = 5;
const ATOM: u8 = 7;

const GREEK: [&str; 30] = [
    "alpha",
    "beta",
    "gamma",
    "delta",
    "epsilon",
    "varepsilon",
    "zeta",
    "eta",
    "theta",
    "vartheta",
    "iota",
    "kappa",
    "lambda",
    "mu",
    "nu",
    "xi",
    "pi",
    "rho",
    "sigma",
    "tau",
    "upsilon",
    "phi",
    "varphi",
    "chi",
    "psi",
    "omega",
    "Gamma",
    "Delta",
    "Theta",
    "Omega",
];

fn latex_word(word: &str, roman: bool) -> String {
    if GREEK.contains(&word) {
        format!("\\{word}")
    } else if word.chars().count() <= 1 || word.chars().all(|c| c.is_ascii_digit()) {
        word.to_string()
    } else if roman {
        format!("\\mathrm{{{}}}", word.replace('_', "\\_"))
    } else {
        format!("\\mathit{{{}}}", word.replace('_', "\\_"))
    }
}

/// A variable name in LaTeX: `Q_s` → `Q_{s}`, `P_supply` → `P_{\mathrm{supply}}`, `omega` →
/// `\omega`, `x1` → `x_{1}`, `Kf` → `\mathit{Kf}`.
pub fn latex_name(name: &str) -> String {
    let (base, sub) = match name.split_once('_') {
        Some((b, s)) if !b.is_empty() && !s.is_empty() => (b, Some(s)),
        _ => {
            let digits = name.len() - name.trim_end_matches(|c: char| c.is_ascii_digit()).len();
            if digits > 0 && digits < name.len() {
                (
                    &name[..name.len() - digits],
                    Some(&name[name.len() - digits..]),
                )
            } else {
                (name, None)
            }
        }
    };
    let base = latex_word(base, false);
    match sub {
        None => base,
        Some(sub) => format!("{base}_{{{}}}", latex_word(sub, true)),
    }
}

fn sci(v: f64) -> Option<String> {
    let s = format_number(v);
    let (mantissa, exp) = s.split_once('e')?;
    Some(if mantissa == "1" || mantissa == "-1" {
        format!("{}10^{{{exp}}}", if mantissa == "-1" { "-" } else { "" })
    } else {
        format!("{mantissa} \\times 10^{{{exp}}}")
    })
}

fn prec(pool: &ExprPool, id: ExprId) -> u8 {
    match pool.node(id) {
        Node::Const(bits) => {
            let v = f64::from_bits(*bits);
            if is_negative_const(v) {
                UNARY
            } else if v.is_finite() && sci(v).is_some_and(|s| s.contains("\\times")) {
                PRODUCT
            } else {
                ATOM
            }
        }
        Node::Neg(_) => UNARY,
        Node::Binary(BinaryOp::Add | BinaryOp::Sub, ..) => SUM,
        Node::Binary(BinaryOp::Mul, ..) => PRODUCT,
        Node::Binary(BinaryOp::Div, ..) => FRAC,
        Node::Binary(BinaryOp::Pow, ..) | Node::Call(Func::Pow, _) => 6,
        Node::Call(Func::Ssqrt, _) => FRAC,
        Node::Compare(..) => COMPARE,
        _ => ATOM,
    }
}

/// Whether `id` prints starting with a digit (so a product before it needs `\cdot`).
fn starts_with_digit(pool: &ExprPool, mut id: ExprId) -> bool {
    loop {
        match pool.node(id) {
            Node::Const(bits) => {
                return !is_negative_const(f64::from_bits(*bits))
                    && f64::from_bits(*bits).is_finite();
            }
            Node::Binary(BinaryOp::Mul, a, _) => id = *a,
            Node::Binary(BinaryOp::Pow, a, _) if prec(pool, *a) == ATOM => id = *a,
            _ => return false,
        }
    }
}

struct Latex;

fn paren(out: &mut Vec<Piece>, id: ExprId, wrap: bool) {
    child(out, id, wrap, "\\left(", "\\right)");
}

fn func_call(out: &mut Vec<Piece>, name: &'static str, args: &[ExprId]) {
    out.push(Piece::text(name));
    out.push(Piece::text("\\left("));
    list(out, args, ", ");
    out.push(Piece::text("\\right)"));
}

fn power(pool: &ExprPool, out: &mut Vec<Piece>, base: ExprId, exponent: ExprId) {
    out.push(Piece::text("{"));
    paren(out, base, prec(pool, base) < ATOM);
    out.push(Piece::text("}^{"));
    out.push(Piece::Child(exponent));
    out.push(Piece::text("}"));
}

impl Layout for Latex {
    fn layout(&self, pool: &ExprPool, id: ExprId, out: &mut Vec<Piece>) {
        match pool.node(id) {
            Node::Const(bits) => {
                let v = f64::from_bits(*bits);
                let s = if v.is_nan() {
                    "\\mathrm{NaN}".to_string()
                } else if v.is_infinite() {
                    if v > 0.0 { "\\infty" } else { "-\\infty" }.to_string()
                } else {
                    sci(v).unwrap_or_else(|| format_number(v))
                };
                out.push(Piece::text(s));
            }
            Node::Var(name) => out.push(Piece::text(latex_name(name))),
            Node::Neg(a) => {
                out.push(Piece::text("-"));
                paren(out, *a, prec(pool, *a) <= UNARY);
            }
            Node::Binary(BinaryOp::Div, a, b) => {
                out.push(Piece::text("\\frac{"));
                out.push(Piece::Child(*a));
                out.push(Piece::text("}{"));
                out.push(Piece::Child(*b));
                out.push(Piece::text("}"));
            }
            Node::Binary(BinaryOp::Pow, a, b) => power(pool, out, *a, *b),
            Node::Binary(op, a, b) => {
                let p = if *op == BinaryOp::Mul { PRODUCT } else { SUM };
                let pb = prec(pool, *b);
                paren(out, *a, prec(pool, *a) < p);
                let sep = match op {
                    BinaryOp::Add => " + ",
                    BinaryOp::Sub => " - ",
                    _ if starts_with_digit(pool, *b) => " \\cdot ",
                    _ => " \\, ",
                };
                out.push(Piece::text(sep));
                paren(out, *b, pb <= p || pb == UNARY);
            }
            Node::Compare(op, a, b) => {
                paren(out, *a, prec(pool, *a) < COMPARE);
                out.push(Piece::text(match op {
                    CmpOp::Lt => " < ",
                    CmpOp::Le => " \\le ",
                    CmpOp::Gt => " > ",
                    CmpOp::Ge => " \\ge ",
                    CmpOp::Eq => " = ",
                    CmpOp::Ne => " \\ne ",
                }));
                paren(out, *b, prec(pool, *b) <= COMPARE);
            }
            Node::Call(func, args) => call(pool, out, *func, args),
            Node::If(c, a, b) => {
                out.push(Piece::text("\\begin{cases} "));
                out.push(Piece::Child(*a));
                out.push(Piece::text(" & \\text{if } "));
                out.push(Piece::Child(*c));
                out.push(Piece::text(" \\\\ "));
                out.push(Piece::Child(*b));
                out.push(Piece::text(" & \\text{otherwise} \\end{cases}"));
            }
            Node::Table(t, x) | Node::TableSlope(t, x) => {
                let prime = if matches!(pool.node(id), Node::TableSlope(..)) {
                    "'"
                } else {
                    ""
                };
                let name = pool.table(*t).name().replace('_', "\\_");
                out.push(Piece::text(format!(
                    "\\operatorname{{{name}}}{prime}\\left("
                )));
                out.push(Piece::Child(*x));
                out.push(Piece::text("\\right)"));
            }
        }
    }
}

fn call(pool: &ExprPool, out: &mut Vec<Piece>, func: Func, args: &[ExprId]) {
    let first = args.first().copied().unwrap_or(ExprId(0));
    match func {
        Func::Sqrt => {
            out.push(Piece::text("\\sqrt{"));
            out.push(Piece::Child(first));
            out.push(Piece::text("}"));
        }
        Func::Abs => {
            out.push(Piece::text("\\left|"));
            out.push(Piece::Child(first));
            out.push(Piece::text("\\right|"));
        }
        Func::Ssqrt => {
            func_call(out, "\\operatorname{sgn}", args);
            out.push(Piece::text("\\sqrt{\\left|"));
            out.push(Piece::Child(first));
            out.push(Piece::text("\\right|}"));
        }
        Func::Pow if args.len() == 2 => power(pool, out, args[0], args[1]),
        _ => {
            let name = match func {
                Func::Sign => "\\operatorname{sgn}",
                Func::Min => "\\min",
                Func::Max => "\\max",
                Func::Exp => "\\exp",
                Func::Ln => "\\ln",
                Func::Sin => "\\sin",
                Func::Cos => "\\cos",
                Func::Tan => "\\tan",
                Func::Tanh => "\\tanh",
                Func::Atan2 => "\\operatorname{atan2}",
                Func::Step => "\\operatorname{step}",
                Func::Ramp => "\\operatorname{ramp}",
                Func::Sine => "\\operatorname{sine}",
                Func::Pow => "\\operatorname{pow}",
                Func::Sqrt | Func::Abs | Func::Ssqrt => "",
            };
            func_call(out, name, args);
        }
    }
}

/// An expression printed as LaTeX math (see [`ExprPool::latex`]).
#[derive(Debug, Clone, Copy)]
pub struct LatexExpr<'a> {
    pool: &'a ExprPool,
    id: ExprId,
}

impl fmt::Display for LatexExpr<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        render(self.pool, &Latex, self.id, f)
    }
}

impl ExprPool {
    /// `id` as LaTeX math (no surrounding `$`): `\frac{…}{…}`, `\sqrt{…}`,
    /// `\operatorname{sgn}`, subscripts from underscores (`Q_s` → `Q_{s}`), juxtaposed products.
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("(Q_s - Q_a)/C_a").unwrap();
    /// assert_eq!(pool.latex(e).to_string(), r"\frac{Q_{s} - Q_{a}}{C_{a}}");
    /// ```
    pub fn latex(&self, id: ExprId) -> LatexExpr<'_> {
        LatexExpr { pool: self, id }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn names() {
        assert_eq!(latex_name("x"), "x");
        assert_eq!(latex_name("Q_s"), "Q_{s}");
        assert_eq!(latex_name("P_supply"), "P_{\\mathrm{supply}}");
        assert_eq!(latex_name("omega_m"), "\\omega_{m}");
        assert_eq!(latex_name("x1"), "x_{1}");
        assert_eq!(latex_name("Kf"), "\\mathit{Kf}");
        assert_eq!(latex_name("theta"), "\\theta");
        assert_eq!(latex_name("a_b_c"), "a_{\\mathrm{b\\_c}}");
        assert_eq!(latex_name("_x"), "\\mathit{\\_x}");
        assert_eq!(latex_name("x_"), "\\mathit{x\\_}");
        assert_eq!(latex_name("12"), "12");
    }

    fn latex(text: &str) -> String {
        let mut p = ExprPool::new();
        p.define_table("Cd", vec![0.0, 1.0], vec![0.6, 0.7])
            .unwrap();
        let id = p.parse(text).unwrap();
        p.latex(id).to_string()
    }

    #[test]
    fn snapshots() {
        let cases = [
            "(Q_s - Q_a)/C_a",
            "A*P_a - K_f*v",
            "K*x_v*ssqrt(P_s - P)",
            "sqrt(2/rho)*C_d*w",
            "-x^2 + (-x)^2 + x^(1/2)",
            "x*2 + 2*x + 2.2e-5*x + 1e20",
            "-(a + b)*c - -d",
            "abs(x) + sign(x) + exp(-t/tau) + ln(x)",
            "sin(omega*t) + atan2(y, x) + min(a, b) + max(a, b, c)",
            "if(x > 0, x, 0) + (a <= b) + (a != b)",
            "step(t, 0.1, 0, 2) + ramp(t, 0, 1, 0, 5) + sine(t, 1, 50, 0, 0)",
            "Cd(x) + Cd'(x)",
            "(a/b)^2 + pow(a, b)",
        ];
        let out: Vec<String> = cases
            .iter()
            .map(|c| format!("{c}\n  {}", latex(c)))
            .collect();
        insta::assert_snapshot!(out.join("\n"));
    }
}
