//! Symbolic helpers over the `expr` pool: simplification, differentiation, linear splitting.
//!
//! Every function works bottom-up over the hash-consed DAG in ascending id order (children
//! before parents), with one memo entry per node, so shared subexpressions are handled once and
//! nothing recurses.
//!
//! Simplification and differentiation are `expr`'s ([`ExprPool::simplify_all`],
//! [`ExprPool::diff_all`]); the constructors here (`add`, `sub`, `mul`, `div`, `neg`, `pow`)
//! only fold constants and drop `0`, `1` and double negations locally, so that symbolic
//! elimination sees structural zeros without re-simplifying whole expressions at every step.

use expr::{BinaryOp, ExprId, ExprPool, Node};
use std::collections::HashSet;

/// `id` simplified by `expr`'s simplifier.
pub(crate) fn simplify(pool: &mut ExprPool, id: ExprId) -> ExprId {
    pool.simplify(id)
}

/// [`simplify`] on several roots, sharing the work.
pub(crate) fn simplify_all(pool: &mut ExprPool, roots: &[ExprId]) -> Vec<ExprId> {
    pool.simplify_all(roots)
}

fn is_const(pool: &ExprPool, id: ExprId, value: f64) -> bool {
    pool.const_value(id) == Some(value)
}

/// `-a`, simplified.
pub(crate) fn neg(pool: &mut ExprPool, a: ExprId) -> ExprId {
    if let Some(v) = pool.const_value(a) {
        return pool.num(-v);
    }
    match *pool.node(a) {
        Node::Neg(inner) => inner,
        Node::Binary(BinaryOp::Sub, x, y) => pool.sub(y, x),
        _ => pool.neg(a),
    }
}

/// `a + b`, simplified.
pub(crate) fn add(pool: &mut ExprPool, a: ExprId, b: ExprId) -> ExprId {
    if is_const(pool, a, 0.0) {
        return b;
    }
    if is_const(pool, b, 0.0) {
        return a;
    }
    if let Node::Neg(inner) = *pool.node(b) {
        return sub(pool, a, inner);
    }
    if let Node::Neg(inner) = *pool.node(a) {
        return sub(pool, b, inner);
    }
    pool.add(a, b)
}

/// `a - b`, simplified.
pub(crate) fn sub(pool: &mut ExprPool, a: ExprId, b: ExprId) -> ExprId {
    if a == b {
        return pool.num(0.0);
    }
    if is_const(pool, b, 0.0) {
        return a;
    }
    if is_const(pool, a, 0.0) {
        return neg(pool, b);
    }
    if let Node::Neg(inner) = *pool.node(b) {
        return add(pool, a, inner);
    }
    pool.sub(a, b)
}

/// `a * b`, simplified.
pub(crate) fn mul(pool: &mut ExprPool, a: ExprId, b: ExprId) -> ExprId {
    if is_const(pool, a, 0.0) || is_const(pool, b, 0.0) {
        return pool.num(0.0);
    }
    if is_const(pool, a, 1.0) {
        return b;
    }
    if is_const(pool, b, 1.0) {
        return a;
    }
    if is_const(pool, a, -1.0) {
        return neg(pool, b);
    }
    if is_const(pool, b, -1.0) {
        return neg(pool, a);
    }
    match (pool.node(a).clone(), pool.node(b).clone()) {
        (Node::Neg(x), Node::Neg(y)) => mul(pool, x, y),
        (Node::Neg(x), _) => {
            let m = mul(pool, x, b);
            neg(pool, m)
        }
        (_, Node::Neg(y)) => {
            let m = mul(pool, a, y);
            neg(pool, m)
        }
        // a * (1/b) = a/b
        (_, Node::Binary(BinaryOp::Div, one, y)) if is_const(pool, one, 1.0) => div(pool, a, y),
        (Node::Binary(BinaryOp::Div, one, x), _) if is_const(pool, one, 1.0) => div(pool, b, x),
        _ => pool.mul(a, b),
    }
}

/// `a / b`, simplified.
pub(crate) fn div(pool: &mut ExprPool, a: ExprId, b: ExprId) -> ExprId {
    if is_const(pool, a, 0.0) && !is_const(pool, b, 0.0) {
        return pool.num(0.0);
    }
    if is_const(pool, b, 1.0) {
        return a;
    }
    if is_const(pool, b, -1.0) {
        return neg(pool, a);
    }
    if a == b && pool.const_value(a).is_none() {
        return pool.num(1.0);
    }
    match (pool.node(a).clone(), pool.node(b).clone()) {
        (Node::Neg(x), Node::Neg(y)) => div(pool, x, y),
        (Node::Neg(x), _) => {
            let d = div(pool, x, b);
            neg(pool, d)
        }
        (_, Node::Neg(y)) => {
            let d = div(pool, a, y);
            neg(pool, d)
        }
        // (x/y)/b = x/(y*b)
        (Node::Binary(BinaryOp::Div, x, y), _) => {
            let m = mul(pool, y, b);
            div(pool, x, m)
        }
        _ => pool.div(a, b),
    }
}

/// `∂id/∂var`, simplified (`expr`'s piecewise rules for `abs`, `sign`, `if`, tables and the
/// input functions of time).
pub(crate) fn diff(pool: &mut ExprPool, id: ExprId, var: &str) -> ExprId {
    pool.diff(id, var)
}

/// Whether any variable in `names` occurs in `id`.
pub(crate) fn mentions_any(pool: &ExprPool, id: ExprId, names: &HashSet<String>) -> bool {
    if names.is_empty() {
        return false;
    }
    pool.reachable(&[id])
        .into_iter()
        .any(|n| matches!(pool.node(n), Node::Var(v) if names.contains(v)))
}

/// Split `id` as `a·var + b` when it is linear in `var` (`∂id/∂var` free of `var`); `None`
/// otherwise. Both parts are simplified; `a` may be zero.
pub(crate) fn linear_split(pool: &mut ExprPool, id: ExprId, var: &str) -> Option<(ExprId, ExprId)> {
    let a = diff(pool, id, var);
    if pool.depends_on(a, var) {
        return None;
    }
    let zero = pool.num(0.0);
    let at_zero = pool.substitute(id, &[(var.to_string(), zero)].into());
    let b = simplify(pool, at_zero);
    Some((a, b))
}
