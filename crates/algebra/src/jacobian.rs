//! Symbolic Jacobians with their sparsity pattern.

use crate::state_model::SparseMatrix;
use expr::{ExprId, ExprPool, Node};
use std::collections::HashMap;

/// `∂rows[i]/∂columns[j]` for the structurally non-zero pairs: a row depends on a column
/// variable when the variable occurs in it; entries that simplify to 0 are dropped.
///
/// The rows reading one column are differentiated together (one `diff_all` per column, so
/// their shared subexpressions are handled once).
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
    let mut readers: Vec<Vec<u32>> = vec![Vec::new(); columns.len()];
    for (i, &row) in rows.iter().enumerate().filter(|_| !columns.is_empty()) {
        for n in pool.reachable(&[row]) {
            if let Node::Var(name) = pool.node(n)
                && let Some(&j) = column_of.get(name.as_str())
            {
                readers[j as usize].push(i as u32);
            }
        }
    }
    let zero = pool.num(0.0);
    let mut entries: Vec<((u32, u32), ExprId)> = Vec::new();
    for (j, reading) in readers.iter().enumerate() {
        if reading.is_empty() {
            continue;
        }
        let roots: Vec<ExprId> = reading.iter().map(|&i| rows[i as usize]).collect();
        let derivatives = pool.diff_all(&roots, &columns[j]);
        for (&i, d) in reading.iter().zip(derivatives) {
            if d != zero {
                entries.push(((i, j as u32), d));
            }
        }
    }
    entries.sort_unstable_by_key(|(position, _)| *position);
    let (pattern, values) = entries.into_iter().unzip();
    SparseMatrix {
        rows: rows.len(),
        cols: columns.len(),
        pattern,
        values,
        zero,
    }
}
