//! Reciprocal hoisting: a division by an expression of parameters only becomes a
//! multiplication by its reciprocal, a derived parameter computed once per parameter set in the
//! prelude.
//!
//! Hydraulic state equations divide by capacitances and inertances on every evaluation
//! (`dPa/dt = (Qin − A·v)/Ca`, `dv/dt = (A·Pa − Kf·v)/Im`). A division waits for its numerator
//! and costs 13–20 cycles of latency against 4 for a multiplication, and in an explicit
//! Runge–Kutta method each stage waits for the previous stage's derivatives, so the division
//! sits on the critical path of the whole integration. Measured on the valve–cylinder model
//! (`bench-peers/diffsol`, hand-written RHS with and without reciprocals): 79.1 against 72.5 µs
//! per simulation. The product `a·(1/b)` can differ from `a/b` by one unit in the last place,
//! which is why code generation makes this pass optional (`codegen::ModelConfig::keep_divisions`).

use crate::check::CheckedStateModel;
use crate::equations::Definition;
use expr::{BinaryOp, ExprId, ExprPool, Node};
use std::collections::{BTreeSet, HashMap, HashSet};

/// Rewrite every division by a non-constant expression of parameters only, in every
/// expression of `model` ([`StateModel::expressions`](crate::StateModel::expressions)), as a
/// multiplication by a derived parameter named `1/<denominator>` (`1/Ca`, `1/(A*L)`), appended
/// to the prelude in the order of the divisions' nodes; returns how many were appended.
///
/// Divisions whose numerator is also free of time, states, inputs and implicit unknowns
/// (`A/Im` in a Jacobian) are left alone: they do not wait on anything. So is a division whose
/// reciprocal's name the model already uses. The model stays checked: the new derived
/// parameters read parameters only, after every derived parameter they read.
pub fn hoist_reciprocals(model: &mut CheckedStateModel) -> usize {
    let model = model.model_mut();
    let invariant_names: BTreeSet<&str> = (model.parameters.iter().map(|p| p.name.as_str()))
        .chain(model.prelude.iter().map(|d| d.name.as_str()))
        .collect();
    let roots: Vec<ExprId> = model.expressions().map(|(_, id)| id).collect();

    // First, read-only: which nodes are free of time, states, inputs and unknowns, and whether
    // any division waits on a varying numerator for an invariant denominator.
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
        return 0;
    }
    let taken: HashSet<String> = model_names(model);

    let pool = &mut model.pool;
    let mut new_id: Vec<ExprId> = (0..pool.len() as u32).map(ExprId).collect();
    let mut hoisted = Hoisted::default();
    for &id in &order {
        let node = pool.node(id).clone();
        if matches!(node, Node::Const(_) | Node::Var(_)) {
            continue;
        }
        let division = match node {
            Node::Binary(BinaryOp::Div, a, b)
                if is_candidate(pool, pool.node(id), &invariant, id) =>
            {
                let name = reciprocal_name(pool, b);
                (!taken.contains(&name)).then_some((a, b, name))
            }
            _ => None,
        };
        let rebuilt = match division {
            Some((a, b, name)) => {
                let reciprocal = hoisted.variable(pool, name, |p| {
                    let one = p.num(1.0);
                    p.div(one, b)
                });
                let a = new_id[a.index()];
                pool.mul(a, reciprocal)
            }
            None => {
                let mut changed = false;
                let rebuilt = node.map_children(|c| {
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
    // Every visited id is an old node (the model is checked); the new prelude entries are
    // appended after the rewrite, so it does not see them.
    model.map_expressions(|_, id| new_id[id.index()]);
    let count = hoisted.definitions.len();
    model.prelude.extend(hoisted.definitions);
    count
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

/// `1/Ca` for a variable, `1/(A*L)` for anything else.
fn reciprocal_name(pool: &ExprPool, denominator: ExprId) -> String {
    let printed = pool.display(denominator).to_string();
    if pool.var_name(denominator).is_some() {
        format!("1/{printed}")
    } else {
        format!("1/({printed})")
    }
}

/// Every name the model defines (a reciprocal must not take one).
fn model_names(model: &crate::StateModel) -> HashSet<String> {
    let unknowns = model.implicit.iter().flat_map(|b| b.unknowns.iter());
    (model.states.iter().map(|s| &s.name))
        .chain(model.parameters.iter().map(|p| &p.name))
        .chain(model.prelude.iter().map(|d| &d.name))
        .chain(model.inputs.iter().map(|d| &d.name))
        .chain(unknowns)
        .cloned()
        .chain(std::iter::once("t".to_string()))
        .collect()
}

/// The derived parameters made so far, in order, and their variables by name.
#[derive(Default)]
struct Hoisted {
    definitions: Vec<Definition>,
    variables: HashMap<String, ExprId>,
}

impl Hoisted {
    /// The variable of the derived parameter `name`, defined by `value` the first time it is
    /// asked for.
    fn variable(
        &mut self,
        pool: &mut ExprPool,
        name: String,
        value: impl FnOnce(&mut ExprPool) -> ExprId,
    ) -> ExprId {
        if let Some(&var) = self.variables.get(&name) {
            return var;
        }
        let value = value(pool);
        let var = pool.var(&name);
        self.definitions.push(Definition {
            name: name.clone(),
            value,
        });
        self.variables.insert(name, var);
        var
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fixtures::{self, Rng, every_field_model, point};
    use crate::{ExprRole, StateModel, reduce};
    use std::collections::BTreeMap;

    /// Every expression of `before` and `after` (the same model before and after hoisting) at
    /// seeded random points: equal to a few units in the last place.
    fn same_values(before: &StateModel, after: &StateModel, names: &[&str]) {
        let mut rng = Rng::new(7);
        for _ in 0..20 {
            let values: Vec<(&str, f64)> =
                names.iter().map(|&n| (n, rng.uniform(-3.0, 3.0))).collect();
            let (at_before, at_after) = (point(before, &values), point(after, &values));
            let old: BTreeMap<ExprRole, f64> = (before.expressions())
                .map(|(role, id)| (role, fixtures::eval(before, id, &at_before)))
                .collect();
            for (role, id) in after.expressions() {
                // The new derived parameters have no counterpart.
                let Some(&old) = old.get(&role) else {
                    assert!(matches!(role, ExprRole::Prelude(_)), "{role}");
                    continue;
                };
                let new = fixtures::eval(after, id, &at_after);
                assert!(
                    (new - old).abs() <= 4.0 * f64::EPSILON * old.abs(),
                    "{role}: {new} vs {old}"
                );
            }
        }
    }

    /// Whether any node reachable from `roots` divides by something that is not a constant.
    fn divides(model: &StateModel, roots: &[ExprId]) -> bool {
        (model.pool.reachable(roots).into_iter()).any(|id| {
            matches!(model.pool.node(id), Node::Binary(BinaryOp::Div, _, b)
                if model.pool.const_value(*b).is_none())
        })
    }

    #[test]
    fn divisions_by_parameters_become_products_by_prelude_reciprocals() {
        let before = reduce(&fixtures::valve_cylinder_load().derive()).unwrap();
        let mut model = before.clone().check().unwrap();
        assert!(divides(&model, &model.rhs));
        assert_eq!(hoist_reciprocals(&mut model), 2);
        let names: Vec<&str> = model.prelude.iter().map(|d| d.name.as_str()).collect();
        // In the order of the divisions' nodes.
        assert_eq!(names, ["Ca", "1/Im", "1/Ca"]);
        assert_eq!(
            model.pool.display(model.prelude[2].value).to_string(),
            "1/Ca"
        );
        assert!(!divides(&model, &model.rhs), "{}", *model);
        // `A/Im` in the Jacobian waits on nothing and stays a division.
        assert!(divides(&model, &model.jacobian.values));
        same_values(&before, &model, &["t", "Pa", "Xm_dot", "xv"]);
        // Nothing is left to hoist, and the model is still checked.
        assert_eq!(hoist_reciprocals(&mut model), 0);
        model.into_model().check().unwrap();
    }

    #[test]
    fn every_field_is_rewritten_and_a_taken_name_is_left_alone() {
        let before = every_field_model();
        let mut model = before.clone().check().unwrap();
        assert_eq!(hoist_reciprocals(&mut model), 3);
        let names: Vec<&str> = model.prelude.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["c", "1/c", "1/m", "1/k"]);
        // The RHS, the output and the first block's residual no longer divide; its state
        // Jacobian `-1/k` waits on nothing and still does.
        let block = &model.implicit[0];
        for roots in [&model.rhs, &block.residuals] {
            assert!(!divides(&model, roots), "{}", *model);
        }
        assert!(!divides(&model, &[model.outputs[0].value]));
        assert!(divides(&model, &block.state_jacobian.values));
        same_values(&before, &model, &["t", "x", "y", "u", "w", "v"]);

        // A derived parameter already called `1/m` keeps `y/m` a division.
        let mut before = every_field_model();
        let value = before.pool.parse("1/m").unwrap();
        before.prelude.push(crate::Definition {
            name: "1/m".into(),
            value,
        });
        let mut model = before.clone().check().unwrap();
        assert_eq!(hoist_reciprocals(&mut model), 2);
        assert!(divides(&model, &[model.rhs[1]]));
        let model = model.into_model().check().unwrap();
        same_values(&before, &model, &["t", "x", "y", "u", "w", "v"]);
    }
}
