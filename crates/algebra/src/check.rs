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
