//! The symbolic linearisation of a state model: `A = ∂f/∂x`, `B = ∂f/∂u`, `C = ∂y/∂x`,
//! `D = ∂y/∂u` as sparse matrices of expressions, for chosen inputs `u` and outputs `y`.
//!
//! Inputs are named variables of the right-hand sides (their definitions as functions of `t`
//! are evaluated apart), so `∂f/∂u` is an ordinary symbolic derivative: no finite differences.
//! With implicit blocks the derivatives hold the unknowns `z` fixed; the total derivatives add
//! the paths through `z` (`dz/dx = −(∂G/∂z)⁻¹ ∂G/∂x`, `dz/du = −(∂G/∂z)⁻¹ ∂G/∂u`), which the
//! caller forms numerically from [`ImplicitLinearization`] at the operating point.

use crate::check::CheckedStateModel;
use crate::error::AlgebraError;
use crate::jacobian::sparse_jacobian;
use crate::sensitivity::{ImplicitSensitivities, implicit_sensitivities};
use crate::state_model::SparseMatrix;
use expr::ExprId;
use serde::{Deserialize, Serialize};

/// `A, B, C, D` of a state model for chosen inputs and outputs, every entry an expression of
/// the model's pool (of `t`, the states, inputs, parameters and implicit unknowns).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Linearization {
    /// The inputs `u`, the columns of `B` and `D`.
    pub inputs: Vec<String>,
    /// The outputs `y`, the rows of `C` and `D`.
    pub outputs: Vec<String>,
    /// Each output's value (a variable of the model, a state or an input).
    pub output_values: Vec<ExprId>,
    /// `A = ∂f/∂x` (`n_x × n_x`), the unknowns held fixed.
    pub a: SparseMatrix,
    /// `B = ∂f/∂u` (`n_x × n_u`), the unknowns held fixed.
    pub b: SparseMatrix,
    /// `C = ∂y/∂x` (`n_y × n_x`), the unknowns held fixed.
    pub c: SparseMatrix,
    /// `D = ∂y/∂u` (`n_y × n_u`), the unknowns held fixed.
    pub d: SparseMatrix,
    /// The derivatives through the implicit blocks; `None` without blocks.
    pub implicit: Option<ImplicitLinearization>,
}

/// The derivatives a linearisation needs through the implicit blocks: rows and columns run
/// over every block's residuals `G` and unknowns `z` in block order.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ImplicitLinearization {
    /// `∂G/∂z`, `∂G/∂x` and `∂f/∂z`.
    pub sensitivities: ImplicitSensitivities,
    /// `∂G/∂u` (`n_z × n_u`).
    pub dg_du: SparseMatrix,
    /// `∂y/∂z` (`n_y × n_z`).
    pub dy_dz: SparseMatrix,
}

/// Derive `A, B, C, D` of `model` for the inputs and outputs named.
///
/// An output is a variable of the model ([`crate::StateModel::outputs`], which includes the
/// states) or an input. The derivatives are added to the model's pool, which leaves it
/// checked (no expression of the model changes).
///
/// # Errors
/// [`AlgebraError::UnknownSignal`] for an input or output name the model does not have,
/// with the names it has.
pub fn linearize(
    model: &mut CheckedStateModel,
    inputs: &[String],
    outputs: &[String],
) -> Result<Linearization, AlgebraError> {
    let known_inputs: Vec<String> = model.inputs.iter().map(|d| d.name.clone()).collect();
    for name in inputs {
        if !known_inputs.contains(name) {
            return Err(AlgebraError::UnknownSignal {
                what: "input".to_string(),
                name: name.clone(),
                known: known_inputs.join(", "),
            });
        }
    }
    let mut output_values = Vec::with_capacity(outputs.len());
    for name in outputs {
        let value = match model.output(name) {
            Some(output) => output.value,
            None if known_inputs.contains(name) => model.model_mut().pool.var(name),
            None => {
                let known: Vec<&str> = (model.outputs.iter().map(|o| o.name.as_str()))
                    .chain(known_inputs.iter().map(String::as_str))
                    .collect();
                return Err(AlgebraError::UnknownSignal {
                    what: "output".to_string(),
                    name: name.clone(),
                    known: known.join(", "),
                });
            }
        };
        output_values.push(value);
    }
    let sensitivities = implicit_sensitivities(model);
    let state_model = model.model_mut();
    let states: Vec<String> = state_model.states.iter().map(|s| s.name.clone()).collect();
    let unknowns: Vec<String> = (state_model.implicit.iter())
        .flat_map(|b| b.unknowns.iter().cloned())
        .collect();
    let residuals: Vec<ExprId> = (state_model.implicit.iter())
        .flat_map(|b| b.residuals.iter().copied())
        .collect();
    let rhs = state_model.rhs.clone();
    let pool = &mut state_model.pool;
    let a = state_model.jacobian.clone();
    let b = sparse_jacobian(pool, &rhs, inputs);
    let c = sparse_jacobian(pool, &output_values, &states);
    let d = sparse_jacobian(pool, &output_values, inputs);
    let implicit = sensitivities.map(|sensitivities| ImplicitLinearization {
        sensitivities,
        dg_du: sparse_jacobian(pool, &residuals, inputs),
        dy_dz: sparse_jacobian(pool, &output_values, &unknowns),
    });
    Ok(Linearization {
        inputs: inputs.to_vec(),
        outputs: outputs.to_vec(),
        output_values,
        a,
        b,
        c,
        d,
        implicit,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fixtures;

    fn entries(model: &CheckedStateModel, m: &SparseMatrix) -> Vec<((u32, u32), String)> {
        m.pattern
            .iter()
            .zip(&m.values)
            .map(|(&p, &v)| (p, model.pool.display(v).to_string()))
            .collect()
    }

    #[test]
    fn the_inertia_load_driven_by_a_force_is_linear_in_its_input() {
        let model = crate::reduce(&fixtures::inertia_load().derive()).unwrap();
        let mut checked = model.check().unwrap();
        let lin = linearize(
            &mut checked,
            &["Fa".to_string()],
            &["Ff".to_string(), "Fa".to_string()],
        )
        .unwrap();
        assert_eq!(entries(&checked, &lin.a), [((0, 0), "-Kf/Im".to_string())]);
        assert_eq!(entries(&checked, &lin.b), [((0, 0), "1/Im".to_string())]);
        assert_eq!(entries(&checked, &lin.c), [((0, 0), "Kf".to_string())]);
        // The input as an output passes straight through: D = 1 on its row.
        assert_eq!(entries(&checked, &lin.d), [((1, 0), "1".to_string())]);
        assert!(lin.implicit.is_none());
    }

    #[test]
    fn unknown_names_are_errors_with_the_lists() {
        let model = crate::reduce(&fixtures::inertia_load().derive()).unwrap();
        let mut checked = model.check().unwrap();
        let err = linearize(&mut checked, &["Xv".to_string()], &[]).unwrap_err();
        assert_eq!(err.to_string(), "no input `Xv`; the inputs are: Fa");
        let err = linearize(&mut checked, &[], &["Pa".to_string()]).unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("no output `Pa`; the outputs are: "),
            "{text}"
        );
        assert!(text.contains("Ff") && text.ends_with("Fa"), "{text}");
    }
}
