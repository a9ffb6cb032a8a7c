//! The documented JSON form of a [`StateModel`]: every expression as text that
//! [`expr::ExprPool::parse`] reads back (schema in `docs/state-model-json.md`).
//!
//! The `StateModel` itself serialises its hash-consed pool by node ids, which is exact but not
//! readable; this document is the readable, stable exchange form.

use crate::state_model::{SparseMatrix, StateKind, StateModel};
use crate::variables::VariableKind;
use expr::ExprPool;
use serde::{Deserialize, Serialize};

/// A state model as readable plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateModelDocument {
    /// The states `x` with their derivatives `dx/dt`.
    pub states: Vec<StateEntry>,
    /// The inputs `u` as expressions of `t`.
    pub inputs: Vec<NamedExpression>,
    /// The user's parameters with their SI defaults.
    pub parameters: Vec<ParameterEntry>,
    /// The derived-parameter prelude, in evaluation order.
    pub derived_parameters: Vec<NamedExpression>,
    /// Every power variable as an expression of `t`, `x`, `u`, `p` (and implicit unknowns).
    pub outputs: Vec<OutputEntry>,
    /// The structurally non-zero entries of `∂f/∂x`, row-major.
    pub jacobian: Vec<JacobianEntry>,
    /// Nonlinear algebraic loops kept implicit, in solution order.
    pub implicit_blocks: Vec<ImplicitBlockEntry>,
    /// What was done about algebraic loops, in model terms.
    pub algebraic_loops: Vec<String>,
    /// What was done about storage in derivative causality, in model terms.
    pub eliminations: Vec<String>,
    /// Where a law switches: `{ "name": origin law, "value": g, "at": time }`, `at` present
    /// for a switch at a time known from the parameters (a stop time), absent for a
    /// zero-crossing of the state.
    #[serde(default)]
    pub events: Vec<SwitchEntry>,
}

/// One switching function of the document.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SwitchEntry {
    /// The law it comes from, printed.
    pub name: String,
    /// The function `g`; the law switches where it crosses zero.
    pub value: String,
    /// When `g = t − at` with `at` an expression of parameters only: `at`, the stop time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<String>,
}

/// One state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateEntry {
    /// Its name.
    pub name: String,
    /// What it is.
    pub kind: StateKind,
    /// The element it belongs to.
    pub element: String,
    /// Its initial value as expression text over the parameters, the derived parameters and
    /// numbers (SI): `"0"`, `"7000000"`, `"Ps/2"`.
    pub initial: String,
    /// `dx/dt` as expression text.
    pub derivative: String,
    /// Its SI unit (`Pa`, `m·s^-1`), where the model's units tell it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub si_unit: Option<String>,
}

/// A name and an expression text.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct NamedExpression {
    /// The name.
    pub name: String,
    /// The expression, as text the expression parser reads back.
    pub value: String,
}

/// A user parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterEntry {
    /// Its name.
    pub name: String,
    /// Its default value in SI units.
    pub value: f64,
    /// The SI unit of `value` (`Pa`, `kg·s^-1`).
    pub si_unit: String,
    /// The unit the model wrote it in (`MPa`).
    pub written_unit: String,
}

/// One output variable.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutputEntry {
    /// Its name.
    pub name: String,
    /// Effort, flow, displacement or momentum.
    pub kind: VariableKind,
    /// Its value as expression text.
    pub value: String,
    /// Its SI unit (`Pa`, `m^3·s^-1`), where the model's units tell it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub si_unit: Option<String>,
}

/// One structurally non-zero Jacobian entry `∂(d state/dt)/∂(with_respect_to)`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct JacobianEntry {
    /// Row index (the state whose derivative is differentiated).
    pub row: usize,
    /// Column index (the state differentiated by).
    pub col: usize,
    /// The row's state name.
    pub state: String,
    /// The column's state name.
    pub with_respect_to: String,
    /// The entry as expression text.
    pub value: String,
}

/// A nonlinear algebraic loop `g(z, x, u, p) = 0`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImplicitBlockEntry {
    /// The unknowns `z`.
    pub unknowns: Vec<String>,
    /// The residuals `g`, one per unknown, as expression text.
    pub residuals: Vec<String>,
    /// `∂g/∂z` entries, row-major, as `(row, col, text)`.
    pub jacobian: Vec<(usize, usize, String)>,
    /// Newton's starting point, one per unknown.
    pub initial_guess: Vec<f64>,
    /// The elements whose equations form the loop.
    pub elements: Vec<String>,
}

fn text(pool: &ExprPool, id: expr::ExprId) -> String {
    pool.display(id).to_string()
}

fn entries(pool: &ExprPool, m: &SparseMatrix) -> Vec<(usize, usize, String)> {
    m.pattern
        .iter()
        .zip(&m.values)
        .map(|(&(r, c), &v)| (r as usize, c as usize, text(pool, v)))
        .collect()
}

impl StateModel {
    /// The readable JSON-ready form of this model.
    pub fn document(&self) -> StateModelDocument {
        let pool = &self.pool;
        let named = |name: &str, value| NamedExpression {
            name: name.to_string(),
            value: text(pool, value),
        };
        StateModelDocument {
            states: self
                .states
                .iter()
                .zip(&self.rhs)
                .map(|(s, &rhs)| StateEntry {
                    name: s.name.clone(),
                    kind: s.kind,
                    element: s.element.clone(),
                    initial: text(pool, s.initial),
                    derivative: text(pool, rhs),
                    si_unit: s.dimension.map(|d| d.to_string()),
                })
                .collect(),
            inputs: self
                .inputs
                .iter()
                .map(|d| named(&d.name, d.value))
                .collect(),
            parameters: self
                .parameters
                .iter()
                .map(|p| ParameterEntry {
                    name: p.name.clone(),
                    value: p.value,
                    si_unit: p.dimension.to_string(),
                    written_unit: p.unit.clone(),
                })
                .collect(),
            derived_parameters: self
                .prelude
                .iter()
                .map(|d| named(&d.name, d.value))
                .collect(),
            outputs: self
                .outputs
                .iter()
                .map(|o| OutputEntry {
                    name: o.name.clone(),
                    kind: o.kind,
                    value: text(pool, o.value),
                    si_unit: o.dimension.map(|d| d.to_string()),
                })
                .collect(),
            jacobian: entries(pool, &self.jacobian)
                .into_iter()
                .map(|(row, col, value)| JacobianEntry {
                    row,
                    col,
                    state: self.states[row].name.clone(),
                    with_respect_to: self.states[col].name.clone(),
                    value,
                })
                .collect(),
            implicit_blocks: self
                .implicit
                .iter()
                .map(|b| ImplicitBlockEntry {
                    unknowns: b.unknowns.clone(),
                    residuals: b.residuals.iter().map(|&g| text(pool, g)).collect(),
                    jacobian: entries(pool, &b.jacobian),
                    initial_guess: b.initial_guess.clone(),
                    elements: b.elements.clone(),
                })
                .collect(),
            algebraic_loops: self.algebraic_loops.clone(),
            eliminations: self.eliminations.clone(),
            events: self
                .events
                .iter()
                .map(|e| SwitchEntry {
                    name: e.origin.clone(),
                    value: text(pool, e.value),
                    at: e.at.map(|at| text(pool, at)),
                })
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::fixtures;
    use std::collections::HashMap;

    /// The spool ramp's corners are switches at known times: the document gives them `at`.
    #[test]
    fn ramp_corners_are_stop_times_in_the_document() {
        let set = fixtures::valve_cylinder_load().derive();
        let model = crate::reduce(&set).unwrap();
        let doc = model.document();
        let at: Vec<Option<&str>> = doc.events.iter().map(|e| e.at.as_deref()).collect();
        assert_eq!(at, [Some("0"), Some("0.05")], "{:?}", doc.events);
        let json = serde_json::to_string(&doc.events).unwrap();
        assert!(json.contains(r#""at":"0.05""#), "{json}");
    }

    /// Every expression text in the document parses back to an expression that evaluates
    /// equal to the model's own, at a seeded random point.
    #[test]
    fn document_expressions_parse_back_and_evaluate_equal() {
        let set = fixtures::valve_cylinder_load().derive();
        let model = crate::reduce(&set).unwrap();
        let doc = model.document();
        let mut pool = model.pool.clone();
        let mut values: HashMap<String, f64> = HashMap::new();
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            0.5 + (seed % 1000) as f64 / 1000.0
        };
        for id in model
            .rhs
            .iter()
            .chain(model.outputs.iter().map(|o| &o.value))
        {
            for name in model.pool.free_vars(*id) {
                values.entry(name).or_insert_with(&mut next);
            }
        }
        let lookup = |name: &str| values.get(name).copied();
        let pairs = doc
            .states
            .iter()
            .map(|s| &s.derivative)
            .zip(&model.rhs)
            .chain(
                doc.outputs
                    .iter()
                    .map(|o| &o.value)
                    .zip(model.outputs.iter().map(|o| &o.value)),
            );
        let mut n = 0;
        for (text, &original) in pairs {
            let parsed = pool.parse(text).unwrap();
            let a = model.pool.eval(original, &lookup).unwrap();
            let b = pool.eval(parsed, &lookup).unwrap();
            assert!(
                (a - b).abs() <= 1e-12 * a.abs().max(1.0),
                "{text}: {a} vs {b}"
            );
            n += 1;
        }
        assert_eq!(n, model.rhs.len() + model.outputs.len());
        assert_eq!(doc.states.len(), 2);
        assert_eq!(doc.jacobian.len(), model.jacobian.nnz());
        let json = serde_json::to_string(&doc).unwrap();
        let back: super::StateModelDocument = serde_json::from_str(&json).unwrap();
        assert_eq!(back, doc);
    }
}
