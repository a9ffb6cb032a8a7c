//! The node types of the expression DAG: operators, built-in functions and [`Node`] itself.

use serde::{Deserialize, Serialize};
use std::fmt;

/// The index of an expression node inside an [`ExprPool`](crate::ExprPool).
///
/// Ids are only meaningful for the pool that made them.
/// A node's children always have smaller ids than the node itself, so ascending id order is a
/// valid bottom-up (topological) order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ExprId(pub u32);

impl ExprId {
    /// The id as a `usize` index into the pool.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The index of a named 1-D table inside an [`ExprPool`](crate::ExprPool).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct TableId(pub u32);

impl TableId {
    /// The id as a `usize` index into the pool's table list.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A binary arithmetic operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum BinaryOp {
    /// `a + b`.
    Add,
    /// `a - b`.
    Sub,
    /// `a * b`.
    Mul,
    /// `a / b`.
    Div,
    /// `a ^ b` (evaluated with `f64::powf`).
    Pow,
}

impl BinaryOp {
    /// The operator as written in expression text.
    pub fn symbol(self) -> &'static str {
        match self {
            BinaryOp::Add => "+",
            BinaryOp::Sub => "-",
            BinaryOp::Mul => "*",
            BinaryOp::Div => "/",
            BinaryOp::Pow => "^",
        }
    }

    /// Apply the operator to two numbers.
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            BinaryOp::Add => a + b,
            BinaryOp::Sub => a - b,
            BinaryOp::Mul => a * b,
            BinaryOp::Div => a / b,
            BinaryOp::Pow => a.powf(b),
        }
    }
}

/// A comparison operator; comparisons evaluate to `1.0` (true) or `0.0` (false).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum CmpOp {
    /// `a < b`.
    Lt,
    /// `a <= b`.
    Le,
    /// `a > b`.
    Gt,
    /// `a >= b`.
    Ge,
    /// `a == b`.
    Eq,
    /// `a != b`.
    Ne,
}

impl CmpOp {
    /// All comparison operators.
    pub const ALL: [CmpOp; 6] = [
        CmpOp::Lt,
        CmpOp::Le,
        CmpOp::Gt,
        CmpOp::Ge,
        CmpOp::Eq,
        CmpOp::Ne,
    ];

    /// The operator as written in expression text.
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
        }
    }

    /// Compare two numbers (IEEE semantics: every comparison with NaN is false except `!=`).
    pub fn test(self, a: f64, b: f64) -> bool {
        match self {
            CmpOp::Lt => a < b,
            CmpOp::Le => a <= b,
            CmpOp::Gt => a > b,
            CmpOp::Ge => a >= b,
            CmpOp::Eq => a == b,
            CmpOp::Ne => a != b,
        }
    }

    /// Compare two numbers, giving `1.0` for true and `0.0` for false.
    pub fn apply(self, a: f64, b: f64) -> f64 {
        if self.test(a, b) { 1.0 } else { 0.0 }
    }
}

/// How many arguments a [`Func`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Arity {
    /// Exactly this many.
    Exact(usize),
    /// This many or more.
    AtLeast(usize),
}

impl Arity {
    /// Whether `n` arguments are acceptable.
    pub fn accepts(self, n: usize) -> bool {
        match self {
            Arity::Exact(k) => n == k,
            Arity::AtLeast(k) => n >= k,
        }
    }
}

/// A built-in function.
///
/// The numeric meaning of each is in [`func`](crate::func); the input functions of time
/// (`step`, `ramp`, `sine`) take the time as an explicit first argument so they are plain
/// expressions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Func {
    /// `sqrt(x)`.
    Sqrt,
    /// `abs(x)`.
    Abs,
    /// `sign(x)`: −1, 0 or 1 (`sign(0) = 0`).
    Sign,
    /// `min(a, b, …)`, two or more arguments.
    Min,
    /// `max(a, b, …)`, two or more arguments.
    Max,
    /// `exp(x)`.
    Exp,
    /// `ln(x)`, the natural logarithm.
    Ln,
    /// `sin(x)`, radians.
    Sin,
    /// `cos(x)`, radians.
    Cos,
    /// `tan(x)`, radians.
    Tan,
    /// `tanh(x)`.
    Tanh,
    /// `atan2(y, x)`.
    Atan2,
    /// `pow(x, y)`, the same as `x ^ y`.
    Pow,
    /// `ssqrt(x) = sign(x)·sqrt(|x|)`, the signed square root of the orifice law.
    Ssqrt,
    /// `step(t, t0, from, to)`: `from` for `t < t0`, `to` for `t >= t0`.
    Step,
    /// `ramp(t, t0, duration, from, to)`: `from` before `t0`, linear to `to` at `t0 + duration`, then `to`.
    Ramp,
    /// `sine(t, amplitude, frequency_hz, phase_rad, offset)` = `offset + amplitude·sin(2π·f·t + phase)`.
    Sine,
}

impl Func {
    /// Every built-in function, in alphabetical order of name.
    pub const ALL: [Func; 17] = [
        Func::Abs,
        Func::Atan2,
        Func::Cos,
        Func::Exp,
        Func::Ln,
        Func::Max,
        Func::Min,
        Func::Pow,
        Func::Ramp,
        Func::Sign,
        Func::Sin,
        Func::Sine,
        Func::Sqrt,
        Func::Ssqrt,
        Func::Step,
        Func::Tan,
        Func::Tanh,
    ];

    /// The function's name in expression text.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Sign => "sign",
            Func::Min => "min",
            Func::Max => "max",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Tanh => "tanh",
            Func::Atan2 => "atan2",
            Func::Pow => "pow",
            Func::Ssqrt => "ssqrt",
            Func::Step => "step",
            Func::Ramp => "ramp",
            Func::Sine => "sine",
        }
    }

    /// The function with this name, if any.
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.iter().copied().find(|f| f.name() == name)
    }

    /// How many arguments the function takes.
    pub fn arity(self) -> Arity {
        match self {
            Func::Min | Func::Max => Arity::AtLeast(2),
            Func::Atan2 | Func::Pow => Arity::Exact(2),
            Func::Step => Arity::Exact(4),
            Func::Ramp | Func::Sine => Arity::Exact(5),
            _ => Arity::Exact(1),
        }
    }

    /// The argument names, as used in error messages (`"t, t0, from, to"`).
    pub fn params(self) -> &'static str {
        match self {
            Func::Min | Func::Max => "a, b, ...",
            Func::Atan2 => "y, x",
            Func::Pow => "x, y",
            Func::Step => "t, t0, from, to",
            Func::Ramp => "t, t0, duration, from, to",
            Func::Sine => "t, amplitude, frequency_hz, phase_rad, offset",
            _ => "x",
        }
    }

    /// The message for a call with the wrong number of arguments, e.g.
    /// `step takes 4 arguments (t, t0, from, to), found 2`.
    pub fn arity_message(self, found: usize) -> String {
        let (qualifier, n) = match self.arity() {
            Arity::Exact(n) => ("", n),
            Arity::AtLeast(n) => ("at least ", n),
        };
        let plural = if n == 1 { "" } else { "s" };
        format!(
            "{} takes {qualifier}{n} argument{plural} ({}), found {found}",
            self.name(),
            self.params()
        )
    }

    /// Whether `f(a, b, …)` does not depend on the order of its arguments.
    pub fn is_commutative(self) -> bool {
        matches!(self, Func::Min | Func::Max)
    }
}

impl fmt::Display for Func {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One node of the expression DAG.
///
/// Children are [`ExprId`]s of the same pool and always smaller than the node's own id.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Node {
    /// A number, stored by its bits so that nodes hash; every NaN is stored as `f64::NAN`.
    Const(u64),
    /// A named variable or parameter (`t`, the time, is an ordinary variable here).
    Var(String),
    /// Unary minus.
    Neg(ExprId),
    /// A binary arithmetic operation.
    Binary(BinaryOp, ExprId, ExprId),
    /// A call of a built-in function.
    Call(Func, Vec<ExprId>),
    /// A comparison, `1.0` when true and `0.0` when false.
    Compare(CmpOp, ExprId, ExprId),
    /// `if(condition, then, else)`: `then` when the condition is not `0.0`.
    If(ExprId, ExprId, ExprId),
    /// Linear interpolation in a table, clamped at the ends.
    Table(TableId, ExprId),
    /// The slope of the table segment containing the argument (0 outside the table);
    /// written `name'(x)`. This is what the derivative of a table lookup uses.
    TableSlope(TableId, ExprId),
}

impl Node {
    /// A constant node for `value`, with NaN made canonical.
    pub fn constant(value: f64) -> Node {
        Node::Const(canonical_bits(value))
    }

    /// The value of a constant node.
    pub fn as_const(&self) -> Option<f64> {
        match self {
            Node::Const(bits) => Some(f64::from_bits(*bits)),
            _ => None,
        }
    }

    /// The children of this node, in argument order.
    pub fn children(&self) -> Children<'_> {
        let none = ExprId(0);
        match self {
            Node::Const(_) | Node::Var(_) => Children::Fixed([none; 3], 0, 0),
            Node::Neg(a) | Node::Table(_, a) | Node::TableSlope(_, a) => {
                Children::Fixed([*a, none, none], 0, 1)
            }
            Node::Binary(_, a, b) | Node::Compare(_, a, b) => Children::Fixed([*a, *b, none], 0, 2),
            Node::If(c, a, b) => Children::Fixed([*c, *a, *b], 0, 3),
            Node::Call(_, args) => Children::Slice(args.iter()),
        }
    }

    /// The same node with every child replaced by `f(child)`.
    pub fn map_children(&self, mut f: impl FnMut(ExprId) -> ExprId) -> Node {
        match self {
            Node::Const(_) | Node::Var(_) => self.clone(),
            Node::Neg(a) => Node::Neg(f(*a)),
            Node::Binary(op, a, b) => {
                let a = f(*a);
                Node::Binary(*op, a, f(*b))
            }
            Node::Call(func, args) => Node::Call(*func, args.iter().map(|a| f(*a)).collect()),
            Node::Compare(op, a, b) => {
                let a = f(*a);
                Node::Compare(*op, a, f(*b))
            }
            Node::If(c, a, b) => {
                let c = f(*c);
                let a = f(*a);
                Node::If(c, a, f(*b))
            }
            Node::Table(t, a) => Node::Table(*t, f(*a)),
            Node::TableSlope(t, a) => Node::TableSlope(*t, f(*a)),
        }
    }
}

/// The bits a constant is stored with: the value's own bits, except that every NaN becomes
/// `f64::NAN`. `-0.0` keeps its sign.
pub fn canonical_bits(value: f64) -> u64 {
    if value.is_nan() {
        f64::NAN.to_bits()
    } else {
        value.to_bits()
    }
}

/// An iterator over a node's children (see [`Node::children`]).
#[derive(Debug, Clone)]
pub enum Children<'a> {
    /// Up to three children held inline: the buffer, the next position and the end.
    Fixed([ExprId; 3], usize, usize),
    /// The arguments of a call.
    Slice(std::slice::Iter<'a, ExprId>),
}

impl Iterator for Children<'_> {
    type Item = ExprId;

    fn next(&mut self) -> Option<ExprId> {
        match self {
            Children::Fixed(buf, pos, end) => {
                if *pos < *end {
                    let id = buf[*pos];
                    *pos += 1;
                    Some(id)
                } else {
                    None
                }
            }
            Children::Slice(it) => it.next().copied(),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn func_names_round_trip_and_are_sorted() {
        for f in Func::ALL {
            assert_eq!(Func::from_name(f.name()), Some(f));
        }
        let names: Vec<_> = Func::ALL.iter().map(|f| f.name()).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        assert_eq!(names, sorted);
        assert_eq!(Func::from_name("nope"), None);
    }

    #[test]
    fn arity_messages() {
        assert_eq!(
            Func::Step.arity_message(2),
            "step takes 4 arguments (t, t0, from, to), found 2"
        );
        assert_eq!(
            Func::Sqrt.arity_message(0),
            "sqrt takes 1 argument (x), found 0"
        );
        assert_eq!(
            Func::Min.arity_message(1),
            "min takes at least 2 arguments (a, b, ...), found 1"
        );
    }

    #[test]
    fn nan_is_canonical_but_negative_zero_is_kept() {
        let odd_nan = f64::from_bits(0x7ff8_0000_0000_0001);
        assert_eq!(Node::constant(odd_nan), Node::constant(f64::NAN));
        assert_ne!(Node::constant(-0.0), Node::constant(0.0));
    }

    #[test]
    fn children_in_order() {
        let n = Node::If(ExprId(1), ExprId(2), ExprId(3));
        assert_eq!(
            n.children().collect::<Vec<_>>(),
            vec![ExprId(1), ExprId(2), ExprId(3)]
        );
        let n = Node::Call(Func::Min, vec![ExprId(4), ExprId(5)]);
        assert_eq!(n.children().collect::<Vec<_>>(), vec![ExprId(4), ExprId(5)]);
        assert_eq!(Node::Var("x".into()).children().count(), 0);
    }
}
