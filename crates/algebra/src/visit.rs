//! The one walk over every expression of a [`StateModel`]: [`StateModel::expressions`] reads
//! them, [`StateModel::map_expressions`] rewrites them, and [`ExprRole`] says which field each
//! one is (for errors, and for passes that treat fields differently).
//!
//! Passes over a whole model (checking, reciprocal hoisting, a future pool compaction) are
//! written on this walk, so a new expression field is added here once and every pass sees it.

use crate::state_model::StateModel;
use expr::ExprId;
use serde::{Deserialize, Serialize};

/// Which sparse matrix of a [`StateModel`] an entry belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum MatrixRole {
    /// [`StateModel::jacobian`], `∂f/∂x`.
    Jacobian,
    /// [`StateModel::unknown_jacobian`], `∂f/∂z`.
    UnknownJacobian,
    /// The `jacobian` (`∂g/∂z`) of implicit block `i`.
    BlockJacobian(usize),
    /// The `state_jacobian` (`∂g/∂x`) of implicit block `i`.
    BlockStateJacobian(usize),
}

/// Where an expression sits in a [`StateModel`]: the field and the index within it.
///
/// It prints as the path of the field in the model's JSON form (`rhs[0]`,
/// `implicit[1].residuals[0]`, `events[2].at`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum ExprRole {
    /// The initial value of state `i`, an expression of the parameters.
    StateInitial(usize),
    /// The value of input `i`, an expression of `t`.
    Input(usize),
    /// The value of derived parameter `i` of the prelude.
    Prelude(usize),
    /// The value of output `i`.
    Output(usize),
    /// `dx/dt` of state `i`.
    Rhs(usize),
    /// Entry `index` (a position in `values`) of a sparse matrix.
    MatrixEntry {
        /// The matrix.
        matrix: MatrixRole,
        /// The position in its `pattern` and `values`.
        index: usize,
    },
    /// The constant 0 of a sparse matrix (its dense form's structural zeros).
    MatrixZero(MatrixRole),
    /// Residual `index` of implicit block `block`.
    Residual {
        /// The block.
        block: usize,
        /// The residual within the block.
        index: usize,
    },
    /// The value of switching function `i`.
    EventValue(usize),
    /// The stop time `at` of switching function `i` (an expression of the parameters).
    EventAt(usize),
}

impl std::fmt::Display for MatrixRole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MatrixRole::Jacobian => write!(f, "jacobian"),
            MatrixRole::UnknownJacobian => write!(f, "unknown_jacobian"),
            MatrixRole::BlockJacobian(i) => write!(f, "implicit[{i}].jacobian"),
            MatrixRole::BlockStateJacobian(i) => write!(f, "implicit[{i}].state_jacobian"),
        }
    }
}

impl std::fmt::Display for ExprRole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ExprRole::StateInitial(i) => write!(f, "states[{i}].initial"),
            ExprRole::Input(i) => write!(f, "inputs[{i}]"),
            ExprRole::Prelude(i) => write!(f, "prelude[{i}]"),
            ExprRole::Output(i) => write!(f, "outputs[{i}]"),
            ExprRole::Rhs(i) => write!(f, "rhs[{i}]"),
            ExprRole::MatrixEntry { matrix, index } => write!(f, "{matrix}.values[{index}]"),
            ExprRole::MatrixZero(matrix) => write!(f, "{matrix}.zero"),
            ExprRole::Residual { block, index } => {
                write!(f, "implicit[{block}].residuals[{index}]")
            }
            ExprRole::EventValue(i) => write!(f, "events[{i}].value"),
            ExprRole::EventAt(i) => write!(f, "events[{i}].at"),
        }
    }
}

/// Call `$visit(role, &id)` (or `&mut id` with a trailing `mut`) on every expression of
/// `$model`, in field order. The one list of the model's expression fields: `expressions` and
/// `map_expressions` both expand it.
macro_rules! walk {
    // A sparse matrix: its entries, then its zero.
    (@matrix $visit:ident, $iter:ident, $role:expr, $matrix:expr $(, $mutability:tt)?) => {{
        let role = $role;
        for (index, v) in $matrix.values.$iter().enumerate() {
            $visit(ExprRole::MatrixEntry { matrix: role, index }, v);
        }
        $visit(ExprRole::MatrixZero(role), &$($mutability)? $matrix.zero);
    }};
    ($model:expr, $visit:ident, $iter:ident $(, $mutability:tt)?) => {{
        let model = $model;
        for (i, s) in model.states.$iter().enumerate() {
            $visit(ExprRole::StateInitial(i), &$($mutability)? s.initial);
        }
        for (i, d) in model.inputs.$iter().enumerate() {
            $visit(ExprRole::Input(i), &$($mutability)? d.value);
        }
        for (i, d) in model.prelude.$iter().enumerate() {
            $visit(ExprRole::Prelude(i), &$($mutability)? d.value);
        }
        for (i, o) in model.outputs.$iter().enumerate() {
            $visit(ExprRole::Output(i), &$($mutability)? o.value);
        }
        for (i, r) in model.rhs.$iter().enumerate() {
            $visit(ExprRole::Rhs(i), r);
        }
        let m = MatrixRole::Jacobian;
        walk!(@matrix $visit, $iter, m, model.jacobian $(, $mutability)?);
        let m = MatrixRole::UnknownJacobian;
        walk!(@matrix $visit, $iter, m, model.unknown_jacobian $(, $mutability)?);
        for (block, b) in model.implicit.$iter().enumerate() {
            for (index, r) in b.residuals.$iter().enumerate() {
                $visit(ExprRole::Residual { block, index }, r);
            }
            let m = MatrixRole::BlockJacobian(block);
            walk!(@matrix $visit, $iter, m, b.jacobian $(, $mutability)?);
            let m = MatrixRole::BlockStateJacobian(block);
            walk!(@matrix $visit, $iter, m, b.state_jacobian $(, $mutability)?);
        }
        for (i, e) in model.events.$iter().enumerate() {
            $visit(ExprRole::EventValue(i), &$($mutability)? e.value);
            if let Some(at) = &$($mutability)? e.at {
                $visit(ExprRole::EventAt(i), at);
            }
        }
    }};
}

impl StateModel {
    /// Call `f` on every expression of the model with its role, in field order: inputs,
    /// prelude, outputs, `rhs`, `jacobian`, `unknown_jacobian` (each matrix's entries, then its
    /// zero), each implicit block's residuals, `jacobian` and `state_jacobian`, then each
    /// switching function's value and stop time.
    pub fn for_each_expression(&self, mut f: impl FnMut(ExprRole, ExprId)) {
        let mut visit = |role: ExprRole, id: &ExprId| f(role, *id);
        walk!(self, visit, iter);
    }

    /// Every expression of the model with its role, in the order of
    /// [`for_each_expression`](Self::for_each_expression).
    pub fn expressions(&self) -> impl Iterator<Item = (ExprRole, ExprId)> + use<> {
        let mut all = Vec::new();
        self.for_each_expression(|role, id| all.push((role, id)));
        all.into_iter()
    }

    /// Replace every expression `id` of the model by `f(role, id)`, in the order of
    /// [`for_each_expression`](Self::for_each_expression). The new ids must be nodes of the
    /// model's pool (a pass that rewrites the pool maps its old ids to the new ones here).
    pub fn map_expressions(&mut self, mut f: impl FnMut(ExprRole, ExprId) -> ExprId) {
        let mut visit = |role: ExprRole, id: &mut ExprId| *id = f(role, *id);
        walk!(self, visit, iter_mut, mut);
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fixtures::every_field_model;
    use std::collections::HashMap;

    #[test]
    fn every_expression_field_is_visited_once_in_field_order() {
        let model = every_field_model();
        let roles: Vec<String> = model.expressions().map(|(r, _)| r.to_string()).collect();
        assert_eq!(
            roles,
            [
                "states[0].initial",
                "states[1].initial",
                "inputs[0]",
                "prelude[0]",
                "outputs[0]",
                "rhs[0]",
                "rhs[1]",
                "jacobian.values[0]",
                "jacobian.values[1]",
                "jacobian.values[2]",
                "jacobian.zero",
                "unknown_jacobian.values[0]",
                "unknown_jacobian.values[1]",
                "unknown_jacobian.zero",
                "implicit[0].residuals[0]",
                "implicit[0].jacobian.values[0]",
                "implicit[0].jacobian.zero",
                "implicit[0].state_jacobian.values[0]",
                "implicit[0].state_jacobian.zero",
                "implicit[1].residuals[0]",
                "implicit[1].jacobian.values[0]",
                "implicit[1].jacobian.zero",
                "implicit[1].state_jacobian.values[0]",
                "implicit[1].state_jacobian.zero",
                "events[0].value",
                "events[0].at",
                "events[1].value",
            ]
        );
        // The ids are the fields' own.
        let ids: HashMap<ExprRole, ExprId> = model.expressions().collect();
        assert_eq!(ids[&ExprRole::Rhs(1)], model.rhs[1]);
        assert_eq!(ids[&ExprRole::EventAt(0)], model.events[0].at.unwrap());
        let entry = ExprRole::MatrixEntry {
            matrix: MatrixRole::BlockStateJacobian(1),
            index: 0,
        };
        assert_eq!(ids[&entry], model.implicit[1].state_jacobian.values[0]);
        assert_eq!(ids[&ExprRole::StateInitial(1)], model.states[1].initial);
        assert_eq!(ids.len(), 27, "every role is distinct");
    }

    #[test]
    fn map_expressions_rewrites_every_field() {
        let mut model = every_field_model();
        // A distinct constant for each expression, by role.
        let roles: Vec<ExprRole> = model.expressions().map(|(r, _)| r).collect();
        let replacement: HashMap<ExprRole, ExprId> = (roles.iter().enumerate())
            .map(|(i, &r)| (r, model.pool.num(1000.0 + i as f64)))
            .collect();
        let mut seen = Vec::new();
        model.map_expressions(|role, old| {
            seen.push((role, old));
            replacement[&role]
        });
        assert_eq!(seen.iter().map(|s| s.0).collect::<Vec<_>>(), roles);
        for (role, id) in model.expressions() {
            assert_eq!(id, replacement[&role], "{role}");
        }
        let value = |id: ExprId| model.pool.const_value(id).unwrap();
        assert_eq!(value(model.states[0].initial), 1000.0);
        assert_eq!(value(model.inputs[0].value), 1002.0);
        assert_eq!(value(model.implicit[1].state_jacobian.zero), 1023.0);
        assert_eq!(value(model.events[0].at.unwrap()), 1025.0);
        assert_eq!(value(model.events[1].value), 1026.0);
        // A switching function without a stop time keeps none.
        assert_eq!(model.events[1].at, None);
    }
}
