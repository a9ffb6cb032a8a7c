//! Algebraic loops: a block of equations `g(z) = 0` in unknowns `z`, solved symbolically when
//! it is linear in `z` (every `∂g/∂z` free of `z`), kept implicit for Newton otherwise.

use crate::error::AlgebraError;
use crate::jacobian::sparse_jacobian;
use crate::state_model::{ImplicitBlock, SparseMatrix};
use crate::symbolic;
use expr::{ExprId, ExprPool};
use std::collections::{BTreeMap, HashSet};

/// How a block came out.
pub(crate) enum Block {
    /// Linear: each unknown's value, in the order of the unknowns.
    Solved(Vec<ExprId>),
    /// Nonlinear: the residuals and their Jacobian, to be solved numerically.
    Implicit(SparseMatrix),
}

/// Solve `residuals = 0` for `unknowns`.
pub(crate) fn solve_block(
    pool: &mut ExprPool,
    unknowns: &[String],
    residuals: &[ExprId],
) -> Result<Block, AlgebraError> {
    let jacobian = sparse_jacobian(pool, residuals, unknowns);
    let names: HashSet<String> = unknowns.iter().cloned().collect();
    let linear = jacobian
        .values
        .iter()
        .all(|d| !symbolic::mentions_any(pool, *d, &names));
    if !linear {
        return Ok(Block::Implicit(jacobian));
    }
    // g(z) = A·z + g(0) = 0, so A·z = −g(0).
    let zero = pool.num(0.0);
    let at_zero: BTreeMap<String, ExprId> = unknowns.iter().map(|u| (u.clone(), zero)).collect();
    let mut b: Vec<ExprId> = Vec::with_capacity(residuals.len());
    for &g in residuals {
        let g0 = pool.substitute(g, &at_zero);
        let g0 = symbolic::simplify(pool, g0);
        b.push(symbolic::neg(pool, g0));
    }
    let a = jacobian.dense();
    gauss(pool, a, b, unknowns).map(Block::Solved)
}

/// Solve `A·z = b` (A dense row-major n×n) by Gaussian elimination over expressions.
///
/// The pivot of each column is a non-zero constant where there is one, else the first
/// structurally non-zero entry; a column with none makes the loop singular.
fn gauss(
    pool: &mut ExprPool,
    mut a: Vec<ExprId>,
    mut b: Vec<ExprId>,
    unknowns: &[String],
) -> Result<Vec<ExprId>, AlgebraError> {
    let n = b.len();
    let zero = pool.num(0.0);
    for k in 0..n {
        let candidates = (k..n).filter(|&r| a[r * n + k] != zero);
        let constant = candidates
            .clone()
            .find(|&r| pool.const_value(a[r * n + k]).is_some());
        let Some(p) = constant.or_else(|| candidates.clone().next()) else {
            return Err(AlgebraError::SingularLoop {
                variables: unknowns.join(", "),
            });
        };
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
        }
        let pivot = a[k * n + k];
        for r in k + 1..n {
            if a[r * n + k] == zero {
                continue;
            }
            let factor = symbolic::div(pool, a[r * n + k], pivot);
            for j in k..n {
                let t = symbolic::mul(pool, factor, a[k * n + j]);
                a[r * n + j] = symbolic::sub(pool, a[r * n + j], t);
            }
            let t = symbolic::mul(pool, factor, b[k]);
            b[r] = symbolic::sub(pool, b[r], t);
        }
    }
    let mut z = vec![zero; n];
    for k in (0..n).rev() {
        let mut acc = b[k];
        for j in k + 1..n {
            let t = symbolic::mul(pool, a[k * n + j], z[j]);
            acc = symbolic::sub(pool, acc, t);
        }
        z[k] = symbolic::div(pool, acc, a[k * n + k]);
    }
    Ok(z)
}

/// An implicit block from a nonlinear loop.
pub(crate) fn implicit_block(
    pool: &mut ExprPool,
    unknowns: Vec<String>,
    residuals: Vec<ExprId>,
    jacobian: SparseMatrix,
    states: &[String],
    elements: Vec<String>,
    guesses: &BTreeMap<String, f64>,
) -> ImplicitBlock {
    let state_jacobian = sparse_jacobian(pool, &residuals, states);
    let initial_guess = unknowns
        .iter()
        .map(|u| guesses.get(u).copied().unwrap_or(0.0))
        .collect();
    ImplicitBlock {
        unknowns,
        residuals,
        jacobian,
        state_jacobian,
        initial_guess,
        elements,
    }
}

/// A tearing of one algebraic loop: the variables to keep as unknowns (`tears`), and the
/// order in which every other variable of the loop is computed from them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Tearing {
    /// Nodes computed explicitly, in execution order.
    pub(crate) computed: Vec<u32>,
    /// Nodes kept as unknowns: their equations become the loop's residuals.
    pub(crate) tears: Vec<u32>,
}

/// Tear the strongly connected component `component` of `adjacency` (node → the nodes it
/// reads): `forced` nodes (equations that cannot be solved for their object) are torn first;
/// then every node whose dependencies are known is computed, and when none is, the node that
/// most remaining nodes read is torn. Linear in the component's size plus edges, plus one scan
/// per tear.
pub(crate) fn tear(
    component: &[u32],
    adjacency: &[Vec<u32>],
    forced: impl Fn(u32) -> bool,
) -> Tearing {
    let local: std::collections::HashMap<u32, usize> =
        component.iter().enumerate().map(|(i, &n)| (n, i)).collect();
    let n = component.len();
    let mut dependents: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut missing = vec![0usize; n];
    for (i, &node) in component.iter().enumerate() {
        let mut deps: Vec<usize> = adjacency[node as usize]
            .iter()
            .filter_map(|d| local.get(d).copied())
            .collect();
        deps.sort_unstable();
        deps.dedup();
        missing[i] = deps.len();
        for d in deps {
            dependents[d].push(i);
        }
    }
    let mut known = vec![false; n];
    let mut out = Tearing {
        computed: Vec::new(),
        tears: Vec::new(),
    };
    let mut ready: Vec<usize> = Vec::new();
    let learn = |i: usize, known: &mut [bool], ready: &mut Vec<usize>, missing: &mut [usize]| {
        known[i] = true;
        for &j in &dependents[i] {
            missing[j] -= 1;
            if missing[j] == 0 && !known[j] {
                ready.push(j);
            }
        }
    };
    for (i, &node) in component.iter().enumerate() {
        if forced(node) {
            out.tears.push(node);
            learn(i, &mut known, &mut ready, &mut missing);
        }
    }
    for i in 0..n {
        if missing[i] == 0 && !known[i] && !ready.contains(&i) {
            ready.push(i);
        }
    }
    loop {
        while let Some(i) = ready.pop() {
            if !known[i] {
                out.computed.push(component[i]);
                learn(i, &mut known, &mut ready, &mut missing);
            }
        }
        let pick = (0..n).filter(|&i| !known[i]).max_by_key(|&i| {
            (
                dependents[i].iter().filter(|&&j| !known[j]).count(),
                std::cmp::Reverse(i),
            )
        });
        match pick {
            Some(i) => {
                out.tears.push(component[i]);
                learn(i, &mut known, &mut ready, &mut missing);
            }
            None => break,
        }
    }
    out
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn one_tear_breaks_a_single_loop() {
        // 0 → 1 → 2 → 0: tearing any one node orders the other two.
        let adjacency = vec![vec![1], vec![2], vec![0]];
        let t = tear(&[0, 1, 2], &adjacency, |_| false);
        assert_eq!(t.tears.len(), 1);
        assert_eq!(t.computed.len(), 2);
    }

    #[test]
    fn forced_nodes_are_torn_and_may_suffice() {
        let adjacency = vec![vec![1], vec![2], vec![0]];
        let t = tear(&[0, 1, 2], &adjacency, |n| n == 1);
        assert_eq!(t.tears, [1]);
        assert_eq!(t.computed, [0, 2]);
    }
}
