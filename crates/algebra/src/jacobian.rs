//! Symbolic Jacobians with their sparsity pattern.

use crate::state_model::SparseMatrix;
use crate::symbolic;
use expr::{ExprId, ExprPool, Node};
use std::collections::HashMap;

/// `∂rows[i]/∂columns[j]` for the structurally non-zero pairs: a row depends on a column
/// variable when the variable occurs in it; entries that simplify to 0 are dropped.
pub(crate) fn sparse_jacobian(
    pool: &mut ExprPool,
    rows: &[ExprId],
    columns: &[String],
) -> SparseMatrix {
    let column_of: HashMap<&str, u32> = columns
        .iter()
        .enumerate()
        .map(|(j, name)| (name.as_str(), j as u32))
        .collect();
    let zero = pool.num(0.0);
    let mut pattern = Vec::new();
    let mut values = Vec::new();
    for (i, &row) in rows.iter().enumerate() {
        let mut cols: Vec<u32> = pool
            .reachable(&[row])
            .into_iter()
            .filter_map(|n| match pool.node(n) {
                Node::Var(name) => column_of.get(name.as_str()).copied(),
                _ => None,
            })
            .collect();
        cols.sort_unstable();
        for j in cols {
            let d = symbolic::diff(pool, row, &columns[j as usize]);
            if d != zero {
                pattern.push((i as u32, j));
                values.push(d);
            }
        }
    }
    SparseMatrix {
        rows: rows.len(),
        cols: columns.len(),
        pattern,
        values,
        zero,
    }
}
