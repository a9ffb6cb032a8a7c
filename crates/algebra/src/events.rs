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
/// - `step(t, t0, …)` jumps at `t - t0`; `ramp(t, t0, d, …)` kinks at `t - t0` and `t - t0 - d`;
/// - a table of time (an input profile) kinks at each breakpoint (kept only as time events).
///
/// `abs` and `ssqrt` are continuous in value and are not events.
///
/// A function of `t` and the `parameters` only, with `∂g/∂t = 1`, is a time event: its time
/// `at = −g(t = 0)` is known before the solve (see [`SwitchingFunction::at`]).
pub(crate) fn switching_functions(
    pool: &mut ExprPool,
    roots: &[ExprId],
    parameters: &BTreeSet<&str>,
) -> Vec<SwitchingFunction> {
    let order = pool.reachable(roots);
    let mut seen = BTreeSet::new();
    let mut out = Vec::new();
    for id in order {
        for (value, origin, time_only) in switches_of(pool, id) {
            let value = pool.simplify(value);
            if pool.const_value(value).is_none() && !seen.contains(&value) {
                let at = time_of_switch(pool, value, parameters);
                if time_only && at.is_none() {
                    continue;
                }
                seen.insert(value);
                out.push(SwitchingFunction { value, origin, at });
            }
        }
    }
    out
}

/// `at` when `g = t − at` with `at` free of `t` and of everything but `parameters`.
fn time_of_switch(pool: &mut ExprPool, g: ExprId, parameters: &BTreeSet<&str>) -> Option<ExprId> {
    let reads = pool.free_vars(g);
    if !reads.contains("t")
        || reads
            .iter()
            .any(|v| v != "t" && !parameters.contains(v.as_str()))
    {
        return None;
    }
    let slope = pool.diff(g, "t");
    let slope = pool.simplify(slope);
    if pool.const_value(slope) != Some(1.0) {
        return None;
    }
    let zero = pool.num(0.0);
    let at_zero = pool.substitute(g, &[("t".to_owned(), zero)].into_iter().collect());
    let at = pool.neg(at_zero);
    Some(pool.simplify(at))
}

/// The switches of one node: `(g, origin, time_only)`, where `time_only` keeps the switch only
/// if it turns out to be a time event.
fn switches_of(pool: &mut ExprPool, id: ExprId) -> Vec<(ExprId, String, bool)> {
    let node = pool.node(id).clone();
    if !matches!(node, Node::Compare(..) | Node::Call(..) | Node::Table(..)) {
        return Vec::new();
    }
    let origin = pool.display(id).to_string();
    let state = |g: ExprId| (g, origin.clone(), false);
    match node {
        Node::Compare(_, a, b) => vec![state(pool.sub(a, b))],
        Node::Call(Func::Sign, args) => vec![state(args[0])],
        Node::Call(Func::Min | Func::Max, args) if args.len() == 2 => {
            vec![state(pool.sub(args[0], args[1]))]
        }
        Node::Call(Func::Step, args) => vec![state(pool.sub(args[0], args[1]))],
        Node::Call(Func::Ramp, args) => {
            let start = pool.sub(args[0], args[1]);
            let end = pool.sub(start, args[2]);
            vec![state(start), state(end)]
        }
        // A table of time (an input profile) has a corner at every breakpoint: stop times. A
        // table of a state (a valve's area against spool travel) is left smooth-enough for the
        // error control, since a switch per breakpoint would restart the method at each.
        Node::Table(table, arg) => {
            let xs = pool.table(table).xs().to_vec();
            xs.into_iter()
                .map(|x| {
                    let x = pool.num(x);
                    (pool.sub(arg, x), origin.clone(), true)
                })
                .collect()
        }
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn events_of(text: &str, parameters: &[&str]) -> Vec<(String, Option<f64>)> {
        let mut pool = ExprPool::new();
        let root = pool.parse(text).unwrap();
        let parameters: BTreeSet<&str> = parameters.iter().copied().collect();
        let values = |name: &str| match name {
            "t0" => Some(0.25),
            "d" => Some(0.5),
            _ => None,
        };
        switching_functions(&mut pool, &[root], &parameters)
            .into_iter()
            .map(|e| {
                let at = e.at.map(|at| pool.eval(at, &values).unwrap());
                (pool.display(e.value).to_string(), at)
            })
            .collect()
    }

    #[test]
    fn input_corners_are_time_events_and_state_switches_are_not() {
        let ramp = events_of("ramp(t, t0, d, 0, 1)", &["t0", "d"]);
        let times: Vec<Option<f64>> = ramp.iter().map(|(_, at)| *at).collect();
        assert_eq!(times, [Some(0.25), Some(0.75)], "{ramp:?}");
        assert_eq!(events_of("step(t, 2*t0, 0, 1)", &["t0"])[0].1, Some(0.5));
        assert_eq!(events_of("if(t >= 1, 1, 0)", &[])[0].1, Some(1.0));
        // Relief cracking depends on a state; a parabola in t is not `t − at`; an unknown name
        // (not declared a parameter) could vary in time.
        assert_eq!(events_of("if(P > Pset, P - Pset, 0)", &["Pset"])[0].1, None);
        assert_eq!(events_of("sign(t*t - 1)", &[])[0].1, None);
        assert_eq!(events_of("step(t, u, 0, 1)", &[])[0].1, None);
    }

    #[test]
    fn a_table_of_time_stops_at_its_breakpoints_and_a_table_of_a_state_does_not() {
        let mut pool = ExprPool::new();
        pool.define_table("profile", vec![0.0, 0.1, 0.3], vec![0.0, 1.0, 1.0])
            .unwrap();
        let of_time = pool.parse("profile(t - t0)").unwrap();
        let of_state = pool.parse("profile(x)").unwrap();
        let parameters: BTreeSet<&str> = ["t0"].into_iter().collect();
        let values = |name: &str| (name == "t0").then_some(0.25);
        let timed = switching_functions(&mut pool, &[of_time], &parameters);
        let times: Vec<f64> = timed
            .iter()
            .map(|e| pool.eval(e.at.unwrap(), &values).unwrap())
            .collect();
        assert_eq!(times, [0.25, 0.35, 0.55]);
        assert!(switching_functions(&mut pool, &[of_state], &parameters).is_empty());
    }
}
