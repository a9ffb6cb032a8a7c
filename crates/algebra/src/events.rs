//! Switching functions: where the model's laws are discontinuous or kinked, as zero-crossing
//! functions for the solver's event location (relief cracking `if(P > Pset, …)`, Coulomb
//! friction `sign(v)`, end stops, input steps and ramp corners).

use crate::state_model::SwitchingFunction;
use expr::{ExprId, ExprPool, Func, Node};
use std::collections::BTreeSet;

/// The switching functions of everything reachable from `roots`, deduplicated, in a
/// deterministic order (by first appearance in the DAG).
///
/// - a comparison `a < b` (and every other) switches where `a - b` crosses zero;
/// - `sign(x)` switches where `x` does (Coulomb friction);
/// - `min(a, b)`, `max(a, b)` kink where `a - b` does (saturation, check valves);
/// - `step(t, t0, …)` jumps at `t - t0`; `ramp(t, t0, d, …)` kinks at `t - t0` and `t - t0 - d`.
///
/// `abs` and `ssqrt` are continuous in value and are not events.
pub(crate) fn switching_functions(pool: &mut ExprPool, roots: &[ExprId]) -> Vec<SwitchingFunction> {
    let order = pool.reachable(roots);
    let mut seen = BTreeSet::new();
    let mut out = Vec::new();
    for id in order {
        for (value, origin) in switches_of(pool, id) {
            let value = pool.simplify(value);
            if pool.const_value(value).is_none() && seen.insert(value) {
                out.push(SwitchingFunction { value, origin });
            }
        }
    }
    out
}

fn switches_of(pool: &mut ExprPool, id: ExprId) -> Vec<(ExprId, String)> {
    let origin = pool.display(id).to_string();
    match pool.node(id).clone() {
        Node::Compare(_, a, b) => vec![(pool.sub(a, b), origin)],
        Node::Call(Func::Sign, args) => vec![(args[0], origin)],
        Node::Call(Func::Min | Func::Max, args) if args.len() == 2 => {
            vec![(pool.sub(args[0], args[1]), origin)]
        }
        Node::Call(Func::Step, args) => vec![(pool.sub(args[0], args[1]), origin)],
        Node::Call(Func::Ramp, args) => {
            let start = pool.sub(args[0], args[1]);
            let end = pool.sub(start, args[2]);
            vec![(start, origin.clone()), (end, origin)]
        }
        _ => Vec::new(),
    }
}
