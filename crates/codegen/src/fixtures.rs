//! Test models: [`StateModel`]s written as equation text, with their Jacobians from `expr`'s
//! symbolic derivatives (the same shape `algebra::reduce` produces).

use algebra::{
    Definition, ImplicitBlock, Output, ParameterValue, SparseMatrix, State, StateKind, StateModel,
    VariableKind,
};
use expr::{ExprId, ExprPool};

/// A state model as text.
#[derive(Default)]
pub(crate) struct Spec<'a> {
    /// `(name, dx/dt, initial value)`.
    pub(crate) states: &'a [(&'a str, &'a str, f64)],
    /// `(name, default value)`.
    pub(crate) parameters: &'a [(&'a str, f64)],
    /// Derived parameters `(name, value)`, in dependency order.
    pub(crate) prelude: &'a [(&'a str, &'a str)],
    /// Inputs `(name, value)`.
    pub(crate) inputs: &'a [(&'a str, &'a str)],
    /// Outputs `(name, value)`.
    pub(crate) outputs: &'a [(&'a str, &'a str)],
    /// Implicit blocks `(unknowns, residuals, initial guess)`.
    pub(crate) blocks: &'a [(&'a [&'a str], &'a [&'a str], &'a [f64])],
}

fn parse(pool: &mut ExprPool, text: &str) -> ExprId {
    pool.parse(text)
        .unwrap_or_else(|e| panic!("fixture `{text}` parses: {e}"))
}

/// `∂rows/∂columns`, structurally non-zero entries only.
fn jacobian(pool: &mut ExprPool, rows: &[ExprId], columns: &[&str]) -> SparseMatrix {
    let zero = pool.num(0.0);
    let (mut pattern, mut values) = (Vec::new(), Vec::new());
    for (i, &row) in rows.iter().enumerate() {
        for (j, column) in columns.iter().enumerate() {
            if pool.depends_on(row, column) {
                let d = pool.diff(row, column);
                if d != zero {
                    pattern.push((i as u32, j as u32));
                    values.push(d);
                }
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

/// Build the model.
pub(crate) fn state_model(spec: &Spec<'_>) -> StateModel {
    let mut pool = ExprPool::new();
    let state_names: Vec<&str> = spec.states.iter().map(|s| s.0).collect();
    let rhs: Vec<ExprId> = spec.states.iter().map(|s| parse(&mut pool, s.1)).collect();
    let defs = |pool: &mut ExprPool, list: &[(&str, &str)]| -> Vec<Definition> {
        list.iter()
            .map(|(name, text)| Definition {
                name: name.to_string(),
                value: parse(pool, text),
            })
            .collect()
    };
    let prelude = defs(&mut pool, spec.prelude);
    let inputs = defs(&mut pool, spec.inputs);
    let outputs = defs(&mut pool, spec.outputs)
        .into_iter()
        .map(|d| Output {
            name: d.name,
            kind: VariableKind::Effort,
            value: d.value,
            dimension: None,
        })
        .collect();
    let jac = jacobian(&mut pool, &rhs, &state_names);
    let unknowns: Vec<&str> = spec
        .blocks
        .iter()
        .flat_map(|b| b.0.iter().copied())
        .collect();
    let unknown_jacobian = jacobian(&mut pool, &rhs, &unknowns);
    let implicit = spec
        .blocks
        .iter()
        .map(|(unknowns, residuals, guess)| {
            let residuals: Vec<ExprId> = residuals.iter().map(|r| parse(&mut pool, r)).collect();
            ImplicitBlock {
                unknowns: unknowns.iter().map(|u| u.to_string()).collect(),
                jacobian: jacobian(&mut pool, &residuals, unknowns),
                state_jacobian: jacobian(&mut pool, &residuals, &state_names),
                residuals,
                initial_guess: guess.to_vec(),
                elements: Vec::new(),
            }
        })
        .collect();
    let states = spec
        .states
        .iter()
        .map(|(name, _, initial)| State {
            name: name.to_string(),
            kind: StateKind::CapacitorEffort,
            element: name.to_string(),
            initial: pool.num(*initial),
            dimension: None,
        })
        .collect();
    StateModel {
        pool,
        states,
        inputs,
        parameters: spec
            .parameters
            .iter()
            .map(|(name, value)| ParameterValue {
                name: name.to_string(),
                value: *value,
                unit: String::new(),
                dimension: expr::units::Dimension::DIMENSIONLESS,
            })
            .collect(),
        prelude,
        outputs,
        rhs,
        jacobian: jac,
        unknown_jacobian,
        implicit,
        execution_order: Vec::new(),
        algebraic_loops: Vec::new(),
        eliminations: Vec::new(),
        events: Vec::new(),
    }
}

/// The book's valve–cylinder–load system (Fig. 5.12d) with the piston position as a third
/// state, a ramp of spool displacement and `Ca = V0/B` derived.
pub(crate) fn valve_cylinder() -> StateModel {
    state_model(&Spec {
        states: &[
            ("Pa", "(K*Xv*ssqrt(Ps - Pa) - A*v)/Ca", 0.0),
            ("v", "(A*Pa - Kf*v)/Im", 0.0),
            ("x", "v", 0.0),
        ],
        parameters: &[
            ("Ps", 14e6),
            ("K", 10.5e-6),
            ("V0", 2.5e-4),
            ("B", 1.38e9),
            ("A", 1.14e-3),
            ("Kf", 1570.0),
            ("Im", 141.0),
        ],
        prelude: &[("Ca", "V0/B")],
        inputs: &[("Xv", "ramp(t, 0.01, 0.05, 0, 0.002)")],
        outputs: &[
            ("Qs", "K*Xv*ssqrt(Ps - Pa)"),
            ("Fa", "A*Pa"),
            ("dPv", "Ps - Pa"),
        ],
        blocks: &[],
    })
}
