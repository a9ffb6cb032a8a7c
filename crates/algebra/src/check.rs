//! [`CheckedStateModel`]: a [`StateModel`] whose sizes, sparse patterns and names hold
//! together, checked once so that code generation can rely on them.

use crate::error::AlgebraError;
use crate::sort;
use crate::state_model::{SparseMatrix, StateModel};
use crate::visit::{ExprRole, MatrixRole};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// A [`StateModel`] that passed [`StateModel::check`]; it reads as the model it wraps
/// (`Deref`), and cannot be edited except by this crate's passes, which keep it checked
/// ([`hoist_reciprocals`](crate::hoist_reciprocals),
/// [`implicit_sensitivities`](crate::implicit_sensitivities)).
///
/// It serialises as the plain model and deserialises through the check, so a checked model
/// read from JSON is checked.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "StateModel", into = "StateModel")]
pub struct CheckedStateModel {
    model: StateModel,
}

impl StateModel {
    /// Check that the model holds together, and give it the type that says so.
    ///
    /// A checked model has:
    /// - every expression (every [`ExprRole`]) a node of the pool, and each sparse matrix's
    ///   `zero` the constant 0;
    /// - one right-hand side per state, and one residual per unknown in each implicit block;
    /// - `jacobian` `n_x × n_x`, `unknown_jacobian` `n_x × n_z` (or `0 × 0`: absent, as in
    ///   models written before it existed), each block's `jacobian` `n × n` and
    ///   `state_jacobian` `n × n_x`; in each matrix one value per pattern entry, every entry
    ///   inside the matrix, and the pattern strictly increasing row-major (sorted, no repeats);
    /// - distinct names for the time `t`, the states, parameters, derived parameters, inputs
    ///   and implicit unknowns;
    /// - each derived parameter reading only parameters and earlier derived parameters, each
    ///   stop time only parameters and derived parameters, no input depending on itself
    ///   through other inputs, and every other expression reading only the names above.
    ///
    /// Fails with [`AlgebraError::InvalidStateModel`] naming the first thing that does not
    /// fit (and the expression, when it is one). A model made by [`crate::reduce`] passes.
    pub fn check(self) -> Result<CheckedStateModel, AlgebraError> {
        check(&self)?;
        Ok(CheckedStateModel { model: self })
    }
}

impl CheckedStateModel {
    /// The plain model back (for editing; check it again afterwards).
    pub fn into_model(self) -> StateModel {
        self.model
    }

    /// The model, for this crate's passes: each must leave it checked.
    pub(crate) fn model_mut(&mut self) -> &mut StateModel {
        &mut self.model
    }
}

impl std::ops::Deref for CheckedStateModel {
    type Target = StateModel;

    fn deref(&self) -> &StateModel {
        &self.model
    }
}

impl AsRef<StateModel> for CheckedStateModel {
    fn as_ref(&self) -> &StateModel {
        &self.model
    }
}

impl TryFrom<StateModel> for CheckedStateModel {
    type Error = AlgebraError;

    fn try_from(model: StateModel) -> Result<Self, AlgebraError> {
        model.check()
    }
}

impl From<CheckedStateModel> for StateModel {
    fn from(checked: CheckedStateModel) -> StateModel {
        checked.model
    }
}

fn invalid(role: Option<ExprRole>, detail: String) -> AlgebraError {
    AlgebraError::InvalidStateModel { role, detail }
}

fn check(model: &StateModel) -> Result<(), AlgebraError> {
    check_nodes(model)?;
    check_sizes(model)?;
    let names = names(model)?;
    check_scopes(model, &names)
}

/// Every expression is a node of the pool, and every matrix zero is 0.
fn check_nodes(model: &StateModel) -> Result<(), AlgebraError> {
    let mut first = Ok(());
    model.for_each_expression(|role, id| {
        if first.is_err() {
            return;
        }
        if model.pool.get(id).is_none() {
            first = Err(invalid(
                Some(role),
                format!(
                    "{role} is expression {}, which is not a node of the pool ({} nodes)",
                    id.0,
                    model.pool.len()
                ),
            ));
        } else if matches!(role, ExprRole::MatrixZero(_)) && model.pool.const_value(id) != Some(0.0)
        {
            first = Err(invalid(
                Some(role),
                format!("{role} is `{}`, not the constant 0", model.pool.display(id)),
            ));
        }
    });
    first
}

/// The sizes the compiled functions' buffers rely on, and the sparse patterns' order.
fn check_sizes(model: &StateModel) -> Result<(), AlgebraError> {
    let n_x = model.states.len();
    let n_z: usize = model.implicit.iter().map(|b| b.unknowns.len()).sum();
    if model.rhs.len() != n_x {
        return Err(invalid(
            None,
            format!("{n_x} states but {} right-hand sides", model.rhs.len()),
        ));
    }
    let mut matrices = vec![(MatrixRole::Jacobian, &model.jacobian, n_x, n_x)];
    if model.unknown_jacobian.rows != 0 || model.unknown_jacobian.cols != 0 {
        let matrix = &model.unknown_jacobian;
        matrices.push((MatrixRole::UnknownJacobian, matrix, n_x, n_z));
    }
    for (i, block) in model.implicit.iter().enumerate() {
        let n = block.unknowns.len();
        if block.residuals.len() != n {
            return Err(invalid(
                None,
                format!(
                    "implicit block {i} has {n} unknowns but {} residuals",
                    block.residuals.len()
                ),
            ));
        }
        matrices.push((MatrixRole::BlockJacobian(i), &block.jacobian, n, n));
        let state_jacobian = &block.state_jacobian;
        matrices.push((MatrixRole::BlockStateJacobian(i), state_jacobian, n, n_x));
    }
    for (role, matrix, rows, cols) in matrices {
        check_matrix(role, matrix, rows, cols)?;
    }
    Ok(())
}

fn check_matrix(
    role: MatrixRole,
    matrix: &SparseMatrix,
    rows: usize,
    cols: usize,
) -> Result<(), AlgebraError> {
    let outside = matrix
        .pattern
        .iter()
        .find(|&&(r, c)| r as usize >= rows || c as usize >= cols);
    if matrix.rows != rows
        || matrix.cols != cols
        || matrix.values.len() != matrix.pattern.len()
        || outside.is_some()
    {
        return Err(invalid(
            None,
            format!(
                "{role} is {}×{} with {} entries for {} positions, expected {rows}×{cols}{}",
                matrix.rows,
                matrix.cols,
                matrix.values.len(),
                matrix.pattern.len(),
                outside
                    .map(|(r, c)| format!(", and has an entry at ({r}, {c})"))
                    .unwrap_or_default()
            ),
        ));
    }
    if let Some(k) = (1..matrix.pattern.len()).find(|&k| matrix.pattern[k - 1] >= matrix.pattern[k])
    {
        let ((r0, c0), (r, c)) = (matrix.pattern[k - 1], matrix.pattern[k]);
        return Err(invalid(
            Some(ExprRole::MatrixEntry {
                matrix: role,
                index: k,
            }),
            format!(
                "{role} pattern is not row-major without repeats: entry {k} at ({r}, {c}) \
                 comes after ({r0}, {c0})"
            ),
        ));
    }
    Ok(())
}

/// What a name of the model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Time,
    State,
    Parameter,
    /// A derived parameter, with its position in the prelude.
    Derived(usize),
    /// An input, with its position.
    Input(usize),
    Unknown,
}

impl Kind {
    fn described(self) -> &'static str {
        match self {
            Kind::Time => "the time",
            Kind::State => "a state",
            Kind::Parameter => "a parameter",
            Kind::Derived(_) => "a derived parameter",
            Kind::Input(_) => "an input",
            Kind::Unknown => "an implicit unknown",
        }
    }
}

/// Every name the model defines, each once.
fn names(model: &StateModel) -> Result<HashMap<&str, Kind>, AlgebraError> {
    let all = std::iter::once(("t", Kind::Time))
        .chain(model.states.iter().map(|s| (s.name.as_str(), Kind::State)))
        .chain(
            model
                .parameters
                .iter()
                .map(|p| (p.name.as_str(), Kind::Parameter)),
        )
        .chain((model.prelude.iter().enumerate()).map(|(i, d)| (d.name.as_str(), Kind::Derived(i))))
        .chain((model.inputs.iter().enumerate()).map(|(i, d)| (d.name.as_str(), Kind::Input(i))))
        .chain(
            (model.implicit.iter())
                .flat_map(|b| b.unknowns.iter().map(|u| (u.as_str(), Kind::Unknown))),
        );
    let mut names = HashMap::new();
    for (name, kind) in all {
        if let Some(first) = names.insert(name, kind) {
            return Err(invalid(
                None,
                format!(
                    "`{name}` names two things: {} and {}",
                    first.described(),
                    kind.described()
                ),
            ));
        }
    }
    Ok(names)
}

/// Each expression reads only what is defined where it is evaluated.
fn check_scopes(model: &StateModel, names: &HashMap<&str, Kind>) -> Result<(), AlgebraError> {
    let pool = &model.pool;
    // The prelude and the stop times read the parameters only (the prelude: earlier entries).
    let mut general = Vec::new();
    let mut first = Ok(());
    model.for_each_expression(|role, id| {
        let earlier = match role {
            ExprRole::Prelude(i) => i,
            ExprRole::EventAt(_) | ExprRole::StateInitial(_) => usize::MAX,
            _ => {
                general.push(id);
                return;
            }
        };
        if first.is_err() {
            return;
        }
        let outside = pool.free_vars(id).into_iter().find(|v| {
            !matches!(names.get(v.as_str()), Some(Kind::Parameter))
                && !matches!(names.get(v.as_str()), Some(&Kind::Derived(j)) if j < earlier)
        });
        if let Some(name) = outside {
            let which = if earlier == usize::MAX {
                "a parameter or derived parameter"
            } else {
                "a parameter or an earlier derived parameter"
            };
            first = Err(invalid(
                Some(role),
                format!(
                    "{} reads `{name}`, which is not {which}",
                    described(model, role)
                ),
            ));
        }
    });
    first?;
    check_input_cycles(model)?;
    // Everything else reads any name of the model: one walk over all of it, and a search for
    // the culprit only when something is wrong.
    let unknown = pool
        .free_vars_all(&general)
        .into_iter()
        .find(|v| !names.contains_key(v.as_str()));
    let Some(name) = unknown else {
        return Ok(());
    };
    let role = model
        .expressions()
        .find(|&(_, id)| pool.depends_on(id, &name))
        .map(|(role, _)| role);
    let at = role.map_or_else(|| "an expression".to_string(), |r| described(model, r));
    Err(invalid(
        role,
        format!(
            "{at} reads `{name}`, which is not a state, parameter, derived parameter, input, \
             implicit unknown or `t`"
        ),
    ))
}

/// No input reads itself, directly or through other inputs.
fn check_input_cycles(model: &StateModel) -> Result<(), AlgebraError> {
    let index: HashMap<&str, u32> = (model.inputs.iter().enumerate())
        .map(|(i, d)| (d.name.as_str(), i as u32))
        .collect();
    let adjacency: Vec<Vec<u32>> = (model.inputs.iter())
        .map(|d| {
            (model.pool.free_vars(d.value).iter())
                .filter_map(|n| index.get(n.as_str()).copied())
                .collect()
        })
        .collect();
    for component in sort::components(&adjacency) {
        let first = component[0] as usize;
        if component.len() > 1 || adjacency[first].contains(&(first as u32)) {
            let names: Vec<&str> = (component.iter())
                .map(|&i| model.inputs[i as usize].name.as_str())
                .collect();
            return Err(invalid(
                Some(ExprRole::Input(first)),
                format!("inputs read each other in a cycle: {}", names.join(", ")),
            ));
        }
    }
    Ok(())
}

/// The role, with the name it defines where it defines one (`outputs[2] (`Qs`)`,
/// `rhs[0] (dPa/dt)`).
fn described(model: &StateModel, role: ExprRole) -> String {
    if let ExprRole::Rhs(i) = role
        && let Some(state) = model.states.get(i)
    {
        return format!("{role} (d{}/dt)", state.name);
    }
    let name = match role {
        ExprRole::StateInitial(i) => model.states.get(i).map(|s| s.name.as_str()),
        ExprRole::Input(i) => model.inputs.get(i).map(|d| d.name.as_str()),
        ExprRole::Prelude(i) => model.prelude.get(i).map(|d| d.name.as_str()),
        ExprRole::Output(i) => model.outputs.get(i).map(|o| o.name.as_str()),
        _ => None,
    };
    match name {
        Some(name) => format!("{role} (`{name}`)"),
        None => role.to_string(),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fixtures::{self, every_field_model};
    use crate::{Definition, reduce};
    use expr::ExprId;

    /// The check's error on `every_field_model` edited by `edit`: its message and role.
    fn refused(edit: impl FnOnce(&mut StateModel)) -> (String, Option<ExprRole>) {
        let mut model = every_field_model();
        edit(&mut model);
        match model.check().unwrap_err() {
            AlgebraError::InvalidStateModel { role, detail } => (detail, role),
            other => panic!("expected an invalid state model, got {other}"),
        }
    }

    #[test]
    fn reduced_and_hand_written_models_pass() {
        every_field_model().check().unwrap();
        for fixture in [
            fixtures::inertia_load(),
            fixtures::detailed_cylinder(),
            fixtures::induction_motor(),
            fixtures::cylinder_load(),
            fixtures::valve_cylinder_load(),
        ] {
            let model = reduce(&fixture.derive()).unwrap();
            let states = model.state_names().len();
            let checked = model.check().unwrap();
            assert_eq!(checked.states.len(), states);
        }
        // A model without `unknown_jacobian` (written before it existed) passes.
        let mut model = every_field_model();
        model.unknown_jacobian.rows = 0;
        model.unknown_jacobian.cols = 0;
        model.unknown_jacobian.pattern.clear();
        model.unknown_jacobian.values.clear();
        model.check().unwrap();
    }

    #[test]
    fn sizes_and_patterns() {
        let (detail, role) = refused(|m| {
            m.rhs.pop();
        });
        assert_eq!(
            (detail.as_str(), role),
            ("2 states but 1 right-hand sides", None)
        );
        let (detail, _) = refused(|m| m.jacobian.pattern[0] = (7, 0));
        assert_eq!(
            detail,
            "jacobian is 2×2 with 3 entries for 3 positions, expected 2×2, and has an entry at (7, 0)"
        );
        let (detail, _) = refused(|m| m.unknown_jacobian.cols = 3);
        assert_eq!(
            detail,
            "unknown_jacobian is 2×3 with 2 entries for 2 positions, expected 2×2"
        );
        let (detail, _) = refused(|m| {
            let extra = m.rhs[0];
            m.implicit[1].residuals.push(extra);
        });
        assert_eq!(detail, "implicit block 1 has 1 unknowns but 2 residuals");
        let (detail, _) = refused(|m| m.implicit[0].state_jacobian.values.clear());
        assert_eq!(
            detail,
            "implicit[0].state_jacobian is 1×2 with 0 entries for 1 positions, expected 1×2"
        );
        let (detail, role) = refused(|m| m.jacobian.pattern.swap(0, 1));
        assert_eq!(
            detail,
            "jacobian pattern is not row-major without repeats: entry 1 at (0, 0) comes after (1, 0)"
        );
        let entry = ExprRole::MatrixEntry {
            matrix: MatrixRole::Jacobian,
            index: 1,
        };
        assert_eq!(role, Some(entry));
        let (detail, _) = refused(|m| m.jacobian.pattern[1] = (0, 0));
        assert!(
            detail.contains("entry 1 at (0, 0) comes after (0, 0)"),
            "{detail}"
        );
    }

    #[test]
    fn expressions_must_be_nodes_and_zeros_zero() {
        let (detail, role) = refused(|m| m.rhs[0] = ExprId(9999));
        assert!(
            detail.starts_with("rhs[0] is expression 9999, which is not a node of the pool ("),
            "{detail}"
        );
        assert_eq!(role, Some(ExprRole::Rhs(0)));
        let (detail, role) = refused(|m| m.jacobian.zero = m.pool.var("k"));
        assert_eq!(detail, "jacobian.zero is `k`, not the constant 0");
        assert_eq!(role, Some(ExprRole::MatrixZero(MatrixRole::Jacobian)));
    }

    #[test]
    fn names_are_distinct() {
        let (detail, _) = refused(|m| m.parameters[1].name = "x".into());
        assert_eq!(detail, "`x` names two things: a state and a parameter");
        let (detail, _) = refused(|m| m.inputs[0].name = "t".into());
        assert_eq!(detail, "`t` names two things: the time and an input");
        let (detail, _) = refused(|m| m.implicit[1].unknowns[0] = "w".into());
        assert_eq!(
            detail,
            "`w` names two things: an implicit unknown and an implicit unknown"
        );
    }

    #[test]
    fn expressions_read_only_what_is_defined_where_they_are_evaluated() {
        let (detail, role) = refused(|m| {
            let value = m.pool.parse("2*c").unwrap();
            let d = Definition {
                name: "d".into(),
                value,
            };
            m.prelude.insert(0, d);
        });
        assert_eq!(
            detail,
            "prelude[0] (`d`) reads `c`, which is not a parameter or an earlier derived parameter"
        );
        assert_eq!(role, Some(ExprRole::Prelude(0)));
        let (detail, role) = refused(|m| m.events[0].at = Some(m.pool.var("x")));
        assert_eq!(
            detail,
            "events[0].at reads `x`, which is not a parameter or derived parameter"
        );
        assert_eq!(role, Some(ExprRole::EventAt(0)));
        let (detail, role) = refused(|m| m.outputs[0].value = m.pool.parse("x*typo").unwrap());
        assert_eq!(
            detail,
            "outputs[0] (`q`) reads `typo`, which is not a state, parameter, derived parameter, \
             input, implicit unknown or `t`"
        );
        assert_eq!(role, Some(ExprRole::Output(0)));
        let (detail, role) = refused(|m| {
            m.inputs[0].value = m.pool.parse("2*u2").unwrap();
            let value = m.pool.parse("u + t").unwrap();
            m.inputs.push(Definition {
                name: "u2".into(),
                value,
            });
        });
        assert_eq!(detail, "inputs read each other in a cycle: u, u2");
        assert_eq!(role, Some(ExprRole::Input(0)));
    }

    #[test]
    fn a_checked_model_reads_as_json_through_the_check() {
        let checked = every_field_model().check().unwrap();
        let json = serde_json::to_string(&checked).unwrap();
        // The same JSON as the plain model's.
        assert_eq!(json, serde_json::to_string(&every_field_model()).unwrap());
        let back: CheckedStateModel = serde_json::from_str(&json).unwrap();
        assert_eq!(back.rhs, checked.rhs);
        let mut broken = every_field_model();
        broken.rhs.pop();
        let json = serde_json::to_string(&broken).unwrap();
        let err = serde_json::from_str::<CheckedStateModel>(&json).unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid state model: 2 states but 1 right-hand sides"
        );
        // A plain model still reads without the check.
        assert!(serde_json::from_str::<StateModel>(&json).is_ok());
    }
}
