//! The symbolic core of hydrobond: a hash-consed expression DAG with a parser, printers (text,
//! LaTeX, Rust), an evaluator, a simplifier, symbolic derivatives, tables, input functions of
//! time and SI units.
//!
//! It is not a computer algebra system or a solver: it knows nothing of bond graphs,
//! causality or integration, and its simplifier aims at readable, canonical equations rather
//! than at proving identities.
//!
//! ```
//! use expr::ExprPool;
//!
//! let mut pool = ExprPool::new();
//! // The turbulent orifice law of a valve, Q = K·xv·sign(ΔP)·√|ΔP|.
//! let q = pool.parse("K*xv*ssqrt(Ps - P)").unwrap();
//! // Structurally equal expressions share one id.
//! assert_eq!(pool.parse("K*xv*ssqrt(Ps - P)").unwrap(), q);
//! assert_eq!(pool.display(q).to_string(), "K*xv*ssqrt(Ps - P)");
//!
//! let vars = |name: &str| match name {
//!     "K" => Some(2.0),
//!     "xv" => Some(0.5),
//!     "Ps" => Some(10.0),
//!     "P" => Some(19.0),
//!     _ => None,
//! };
//! assert_eq!(pool.eval(q, &vars).unwrap(), -3.0);
//!
//! // The conductance of the orifice, ∂Q/∂P, for a Jacobian.
//! let dq = pool.diff(q, "P");
//! assert_eq!(pool.display(dq).to_string(), "-K*xv/(2*sqrt(abs(Ps - P)))");
//! assert_eq!(pool.latex(dq).to_string(), r"\frac{-K \, \mathit{xv}}{2 \, \sqrt{\left|\mathit{Ps} - P\right|}}");
//!
//! let (value, dim) = expr::units::parse_quantity("14 MPa").unwrap().si();
//! assert_eq!((value, dim.to_string()), (14e6, "Pa".to_string()));
//! ```
//!
//! # The pool
//! [`ExprPool`] interns [`Node`]s: a node's children are ids of earlier nodes, so ids in
//! ascending order are a bottom-up order, and every pass here ([`ExprPool::eval`],
//! [`ExprPool::simplify`], [`ExprPool::diff`], the printers, [`ExprPool::substitute`]) walks
//! the DAG without recursion, handling each shared node once.
//! The builders ([`ExprPool::add`], [`ExprPool::call`], …) and the parser intern exactly the
//! shape asked for; only [`ExprPool::simplify`] rewrites.
//!
//! # Simplifier
//! [`ExprPool::simplify`] folds constants and applies identities (`x + 0`, `x*1`, `x*0`,
//! `x^0`, `x^1`, `--x`, `exp(ln x)`, `sqrt(x^2) = abs(x)`, constant `if` conditions), flattens
//! sums and products, combines like terms and equal bases (`2*x + 3*x → 5*x`, `x*x → x^2`),
//! and sorts operands into a canonical structural order ([`ExprPool::canonical_cmp`]), so
//! `b + a` and `a + b` get the same id.
//! The result reads like a textbook: positive terms first, then the subtracted ones
//! (`A*Pa - Kf*v`), denominators as one division (`(Qs - Qa)/Ca`), a coefficient `1/n` as a
//! division by `n` (`x/2`), negative coefficients as a leading minus (`-2*x`).
//! Simplified expressions hold no negative constants (`-3` is `-(3)`), so their text parses
//! back to the same id.
//!
//! About NaN: the simplifier treats expressions as real functions of finite variables.
//! A simplified expression has the value of the original wherever the original is finite (up
//! to rounding), but may be defined where the original was not: `x*0 → 0`, `x - x → 0`,
//! `x/x → 1`, `(x^0.5)^2 → x`, `exp(ln(x)) → x`, `x < x → 0`.
//! It never folds constants into NaN or infinity (`1/0` stays), and never applies a rule that
//! changes a finite value: `(x^2)^0.5` stays (it is `|x|`), and `(x*y)^0.5` is not split.
//! Sums are never multiplied out; only a sign is distributed (`-(a - b) → b - a`), so
//! `2*(a + b)` stays as written.
//! Long sums are re-collected at every level, so a chain of n terms costs O(n²).
//!
//! # Symbolic derivatives
//! [`ExprPool::diff`] differentiates every node and simplifies the result.
//! Piecewise functions get their piecewise derivatives: `d|x| = sign(x)·dx`, `d sign(x) = 0`,
//! `d min(a, b) = if(a <= b, da, db)`, `d max(a, b) = if(a >= b, da, db)`,
//! `d if(c, a, b) = if(c, da, db)`, comparisons 0, and a table lookup `T(x)` gives `T'(x)·dx`
//! with `T'` the slope of the segment containing `x` (0 outside the table).
//! `d ssqrt(x) = dx/(2·sqrt(|x|))` and `d sqrt(x) = dx/(2·sqrt(x))` are infinite at `x = 0`:
//! an unregularised orifice has infinite conductance at zero pressure drop.
//! The input functions are differentiated as the piecewise expressions they are: the jump of
//! `step` contributes nothing (no impulse), `ramp` has slope `(to - from)/duration` on its
//! ramp, `sine` differentiates through `sin`.
//!
//! # Crate features
//! None: the crate has no optional parts.

mod diff;
mod dims;
mod eval;
mod latex;
mod node;
mod parse;
mod pool;
mod print;
mod rust;
mod simplify;
pub mod suggest;
mod table;
mod vars;

pub mod func;
pub mod units;

pub use dims::{Dim, DimensionError};
pub use eval::{EvalError, Evaluator};
pub use latex::{LatexExpr, latex_name};
pub use node::{Arity, BinaryOp, Children, CmpOp, ExprId, Func, Node, TableId, canonical_bits};
pub use parse::{MAX_NESTING, ParseError, line_col};
pub use pool::{ExprPool, PoolError, is_identifier};
pub use print::{DisplayExpr, format_number};
pub use rust::{RustExpr, rust_ident};
pub use table::{Table, TableError};

/// Any error of this crate, for callers that want one type.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Expression text does not parse.
    #[error(transparent)]
    Parse(#[from] ParseError),
    /// An expression cannot be evaluated.
    #[error(transparent)]
    Eval(#[from] EvalError),
    /// A table definition is invalid.
    #[error(transparent)]
    Table(#[from] TableError),
    /// A node or serialised pool is invalid.
    #[error(transparent)]
    Pool(#[from] PoolError),
    /// Unit text does not parse.
    #[error(transparent)]
    Unit(#[from] units::UnitError),
}
