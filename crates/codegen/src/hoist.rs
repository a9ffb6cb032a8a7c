//! Reciprocal hoisting: a division by an expression of parameters only becomes a
//! multiplication by its reciprocal, computed once per parameter set in the prelude.
//!
//! Hydraulic state equations divide by capacitances and inertances on every evaluation
//! (`dPa/dt = (Qin − A·v)/Ca`, `dv/dt = (A·Pa − Kf·v)/Im`). A division waits for its numerator
//! and costs 13–20 cycles of latency against 4 for a multiplication, and in an explicit
//! Runge–Kutta method each stage waits for the previous stage's derivatives, so the division
//! sits on the critical path of the whole integration. Measured on the valve–cylinder model
//! (`bench-peers/diffsol`, hand-written RHS with and without reciprocals): 79.1 against 72.5 µs
//! per simulation. The product `a·(1/b)` can differ from `a/b` by one unit in the last place,
//! which [`ModelConfig::keep_divisions`](crate::ModelConfig::keep_divisions) turns off.

use algebra::{Definition, StateModel};
use expr::{BinaryOp, ExprId, ExprPool, Node};
use std::collections::{BTreeSet, HashMap};

/// `model` with every division by a non-constant expression of parameters only rewritten as a
/// multiplication by a derived parameter named `1/<denominator>` (appended to the prelude).
/// Divisions whose numerator is also free of time and state (`A/Im` in a Jacobian) are left
/// alone: they do not wait on anything. `None` when there is nothing to hoist.
pub(crate) fn reciprocals(model: &StateModel) -> Option<StateModel> {
    let invariant_names: BTreeSet<&str> = model
        .parameters
        .iter()
        .map(|p| p.name.as_str())
        .chain(model.prelude.iter().map(|d| d.name.as_str()))
        .collect();
    let mut roots: Vec<ExprId> = Vec::new();
    roots.extend(model.inputs.iter().map(|d| d.value));
    roots.extend(model.outputs.iter().map(|o| o.value));
    roots.extend(&model.rhs);
    roots.extend(&model.jacobian.values);
    roots.extend(&model.unknown_jacobian.values);
    for block in &model.implicit {
        roots.extend(&block.residuals);
        roots.extend(&block.jacobian.values);
        roots.extend(&block.state_jacobian.values);
    }
    roots.extend(model.events.iter().map(|e| e.value));
    // Initial values read parameters only, so nothing in them is hoisted; they are roots so
    // that their ids are carried over like every other expression's.
    roots.extend(model.states.iter().map(|s| s.initial));

    // First, read-only: which nodes are free of time, states, inputs and unknowns, and whether
    // any division waits on a varying numerator for an invariant denominator. Only then is the
    // pool cloned (compile time: most of this pass is the clone).
    let order = model.pool.reachable(&roots);
    let mut invariant = vec![false; model.pool.len()];
    let mut candidates = 0;
    for &id in &order {
        let node = model.pool.node(id);
        invariant[id.index()] = match node {
            Node::Const(_) => true,
            Node::Var(name) => invariant_names.contains(name.as_str()),
            other => {
                let mut all = true;
                other.map_children(|c| {
                    all &= invariant[c.index()];
                    c
                });
                all
            }
        };
        if is_candidate(&model.pool, node, &invariant, id) {
            candidates += 1;
        }
    }
    if candidates == 0 {
        return None;
    }

    let mut pool = model.pool.clone();
    let mut new_id: Vec<ExprId> = (0..model.pool.len() as u32).map(ExprId).collect();
    let mut hoisted: Vec<Definition> = Vec::new();
    let mut hoisted_names: HashMap<String, ExprId> = HashMap::new();
    for &id in &order {
        let node = pool.node(id).clone();
        if matches!(node, Node::Const(_) | Node::Var(_)) {
            continue;
        }
        let rebuilt = match node {
            Node::Binary(BinaryOp::Div, a, b)
                if is_candidate(&pool, pool.node(id), &invariant, id) =>
            {
                let denominator = pool.display(b).to_string();
                let name = if pool.var_name(b).is_some() {
                    format!("1/{denominator}")
                } else {
                    format!("1/({denominator})")
                };
                let reciprocal = hoist(&mut pool, &mut hoisted, &mut hoisted_names, name, |p| {
                    let one = p.num(1.0);
                    p.div(one, b)
                });
                let a = new_id[a.index()];
                pool.mul(a, reciprocal)
            }
            other => {
                let mut changed = false;
                let rebuilt = other.map_children(|c| {
                    let new = new_id[c.index()];
                    changed |= new != c;
                    new
                });
                // An untouched subtree keeps its id (no re-interning, no hashing).
                if changed { pool.intern(rebuilt) } else { id }
            }
        };
        new_id[id.index()] = rebuilt;
    }
    let map = |id: &ExprId| new_id[id.index()];
    // Field by field, so that the pool (most of a model) is not cloned a second time.
    let mut out = StateModel {
        pool,
        states: model.states.clone(),
        inputs: model.inputs.clone(),
        parameters: model.parameters.clone(),
        prelude: model.prelude.clone(),
        outputs: model.outputs.clone(),
        rhs: model.rhs.clone(),
        jacobian: model.jacobian.clone(),
        unknown_jacobian: model.unknown_jacobian.clone(),
        implicit: model.implicit.clone(),
        execution_order: model.execution_order.clone(),
        algebraic_loops: model.algebraic_loops.clone(),
        eliminations: model.eliminations.clone(),
        events: model.events.clone(),
    };
    out.prelude.extend(hoisted);
    for d in &mut out.inputs {
        d.value = map(&d.value);
    }
    for o in &mut out.outputs {
        o.value = map(&o.value);
    }
    out.rhs.iter_mut().for_each(|r| *r = map(r));
    out.jacobian.values.iter_mut().for_each(|r| *r = map(r));
    out.unknown_jacobian
        .values
        .iter_mut()
        .for_each(|r| *r = map(r));
    for block in &mut out.implicit {
        block.residuals.iter_mut().for_each(|r| *r = map(r));
        block.jacobian.values.iter_mut().for_each(|r| *r = map(r));
        block
            .state_jacobian
            .values
            .iter_mut()
            .for_each(|r| *r = map(r));
    }
    for e in &mut out.events {
        e.value = map(&e.value);
    }
    for s in &mut out.states {
        s.initial = map(&s.initial);
    }
    Some(out)
}

/// A division `a/b` whose numerator varies and whose denominator is a non-constant expression
/// of parameters only.
fn is_candidate(pool: &ExprPool, node: &Node, invariant: &[bool], id: ExprId) -> bool {
    match node {
        Node::Binary(BinaryOp::Div, _, b) => {
            !invariant[id.index()] && invariant[b.index()] && pool.const_value(*b).is_none()
        }
        _ => false,
    }
}

/// The variable of the derived parameter `name`, defined by `value` the first time it is asked for.
fn hoist(
    pool: &mut ExprPool,
    hoisted: &mut Vec<Definition>,
    names: &mut HashMap<String, ExprId>,
    name: String,
    value: impl FnOnce(&mut ExprPool) -> ExprId,
) -> ExprId {
    if let Some(&var) = names.get(&name) {
        return var;
    }
    let value = value(pool);
    let var = pool.var(&name);
    hoisted.push(Definition {
        name: name.clone(),
        value,
    });
    names.insert(name, var);
    var
}
