//! The derivatives of the total Jacobian through the implicit blocks: `∂G/∂z`, `∂G/∂x` and
//! `∂f/∂z` over all blocks at once.
//!
//! With nonlinear algebraic loops the Jacobian of the right-hand side is the total derivative
//! `∂f/∂x + ∂f/∂z · dz/dx`, `dz/dx = −(∂G/∂z)⁻¹ ∂G/∂x`, where `G` stacks every block's
//! residuals and `z` every block's unknowns. Most entries are already in the model (each
//! block's `jacobian` and `state_jacobian`, and `unknown_jacobian`); this pass adds what it
//! does not carry: a residual reading another block's unknowns, and `∂f/∂z` for a model
//! without `unknown_jacobian`.

use crate::check::CheckedStateModel;
use crate::state_model::{SparseMatrix, StateModel};
use expr::{ExprId, ExprPool};
use serde::{Deserialize, Serialize};

/// `∂G/∂z`, `∂G/∂x` and `∂f/∂z` of a model with implicit blocks: rows and columns run over
/// every block's residuals and unknowns in block order, and every entry is an expression in
/// the model's pool.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImplicitSensitivities {
    /// `∂G/∂z` (`n_z × n_z`): each block's own `jacobian` on the diagonal blocks, and the
    /// derivatives of residuals that read another block's unknowns.
    pub dg_dz: SparseMatrix,
    /// `∂G/∂x` (`n_z × n_x`): each block's `state_jacobian`, stacked.
    pub dg_dx: SparseMatrix,
    /// `∂f/∂z` (`n_x × n_z`): the model's `unknown_jacobian`, or derived here when the model
    /// has none.
    pub df_dz: SparseMatrix,
}

/// The sensitivities of `model`'s implicit blocks, `None` without blocks.
///
/// Derivatives the model does not carry are added to its pool (which leaves it checked: no
/// expression of the model changes).
pub fn implicit_sensitivities(model: &mut CheckedStateModel) -> Option<ImplicitSensitivities> {
    let StateModel {
        pool,
        states,
        rhs,
        unknown_jacobian,
        implicit,
        ..
    } = model.model_mut();
    if implicit.is_empty() {
        return None;
    }
    let unknowns: Vec<&str> = (implicit.iter())
        .flat_map(|b| b.unknowns.iter().map(String::as_str))
        .collect();
    let (n_x, n_z) = (states.len(), unknowns.len());
    let mut dg_dz = Entries::default();
    let mut dg_dx = Entries::default();
    let mut offset = 0;
    for block in implicit.iter() {
        let own = offset..offset + block.unknowns.len();
        for (i, &g) in block.residuals.iter().enumerate() {
            let vars = pool.free_vars(g);
            for (j, &unknown) in unknowns.iter().enumerate() {
                let entry = if own.contains(&j) {
                    block.jacobian.get(i, j - offset)
                } else if vars.contains(unknown) {
                    nonzero(pool, g, unknown)
                } else {
                    None
                };
                if let Some(d) = entry {
                    dg_dz.push(offset + i, j, d);
                }
            }
        }
        let state_jacobian = &block.state_jacobian;
        for (&(r, c), &v) in state_jacobian.pattern.iter().zip(&state_jacobian.values) {
            dg_dx.push(r as usize + offset, c as usize, v);
        }
        offset += block.unknowns.len();
    }
    let mut df_dz = Entries::default();
    if unknown_jacobian.cols == n_z && unknown_jacobian.rows == rhs.len() {
        df_dz.pattern.extend_from_slice(&unknown_jacobian.pattern);
        df_dz.values.extend_from_slice(&unknown_jacobian.values);
    } else {
        for (i, &f) in rhs.iter().enumerate() {
            let vars = pool.free_vars(f);
            for (j, &unknown) in unknowns.iter().enumerate() {
                let d = vars
                    .contains(unknown)
                    .then(|| nonzero(pool, f, unknown))
                    .flatten();
                if let Some(d) = d {
                    df_dz.push(i, j, d);
                }
            }
        }
    }
    // Interned last, so that the derivatives' nodes come out as they always did.
    let zero = pool.num(0.0);
    Some(ImplicitSensitivities {
        dg_dz: dg_dz.matrix(n_z, n_z, zero),
        dg_dx: dg_dx.matrix(n_z, n_x, zero),
        df_dz: df_dz.matrix(n_x, n_z, zero),
    })
}

/// The entries of a sparse matrix, pushed in row-major order.
#[derive(Default)]
struct Entries {
    pattern: Vec<(u32, u32)>,
    values: Vec<ExprId>,
}

impl Entries {
    fn push(&mut self, row: usize, col: usize, value: ExprId) {
        self.pattern.push((row as u32, col as u32));
        self.values.push(value);
    }

    fn matrix(self, rows: usize, cols: usize, zero: ExprId) -> SparseMatrix {
        SparseMatrix {
            rows,
            cols,
            pattern: self.pattern,
            values: self.values,
            zero,
        }
    }
}

/// `∂e/∂name`, unless it simplifies to the constant 0.
fn nonzero(pool: &mut ExprPool, e: ExprId, name: &str) -> Option<ExprId> {
    let d = pool.diff(e, name);
    (pool.const_value(d) != Some(0.0)).then_some(d)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fixtures::{self, every_field_model, point};
    use crate::reduce;

    #[test]
    fn blocks_chain_through_an_earlier_blocks_unknown() {
        let mut model = every_field_model().check().unwrap();
        let s = implicit_sensitivities(&mut model).unwrap();
        // Block 1's residual `v³ + v − w − y` reads block 0's unknown `w`: ∂g1/∂w = −1 is the
        // one entry the model does not carry.
        assert_eq!(s.dg_dz.pattern, [(0, 0), (1, 0), (1, 1)]);
        assert_eq!((s.dg_dz.rows, s.dg_dz.cols), (2, 2));
        assert_eq!(s.dg_dz.values[0], model.implicit[0].jacobian.values[0]);
        assert_eq!(s.dg_dz.values[2], model.implicit[1].jacobian.values[0]);
        let at = point(
            &model,
            &[("x", 1.0), ("y", 2.0), ("w", 0.5), ("v", 0.25), ("u", 1.0)],
        );
        assert_eq!(fixtures::eval(&model, s.dg_dz.values[1], &at), -1.0);
        // ∂G/∂x stacks the blocks' state Jacobians; ∂f/∂z is the model's own.
        assert_eq!(s.dg_dx.pattern, [(0, 0), (1, 1)]);
        assert_eq!((s.dg_dx.rows, s.dg_dx.cols), (2, 2));
        assert_eq!(
            s.dg_dx.values[1],
            model.implicit[1].state_jacobian.values[0]
        );
        assert_eq!(s.df_dz.pattern, model.unknown_jacobian.pattern);
        assert_eq!(s.df_dz.values, model.unknown_jacobian.values);
        assert_eq!(model.pool.const_value(s.df_dz.zero), Some(0.0));
        // The model is still checked.
        model.into_model().check().unwrap();
    }

    #[test]
    fn a_model_without_unknown_jacobian_gets_it_derived() {
        let full = every_field_model();
        let mut model = every_field_model();
        model.unknown_jacobian.rows = 0;
        model.unknown_jacobian.cols = 0;
        model.unknown_jacobian.pattern.clear();
        model.unknown_jacobian.values.clear();
        let mut model = model.check().unwrap();
        let s = implicit_sensitivities(&mut model).unwrap();
        assert_eq!((s.df_dz.rows, s.df_dz.cols), (2, 2));
        assert_eq!(s.df_dz.pattern, full.unknown_jacobian.pattern);
        // The same derivatives (hash-consed: the same nodes).
        assert_eq!(s.df_dz.values, full.unknown_jacobian.values);
    }

    #[test]
    fn no_blocks_no_sensitivities() {
        let model = reduce(&fixtures::valve_cylinder_load().derive()).unwrap();
        let mut model = model.check().unwrap();
        let nodes = model.pool.len();
        assert_eq!(implicit_sensitivities(&mut model), None);
        assert_eq!(model.pool.len(), nodes);
    }
}
