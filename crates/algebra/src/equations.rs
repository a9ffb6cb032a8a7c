//! The book's equation set: one equation per distinct power variable, as plain data.

use crate::error::AlgebraError;
use crate::variables::{Variable, VariableId, VariableKind};
use causality::Causality;
use expr::{ExprId, ExprPool};
use serde::{Deserialize, Serialize};

/// Where an equation comes from, in the book's order of writing (§5.5.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum EquationKind {
    /// An Se or Sf: the imposed effort or flow.
    Source,
    /// A C or I, in integral or derivative causality.
    Storage(Causality),
    /// An R: `Q = φ(E)` with the stroke at the R, `E = φ(Q)` otherwise.
    Resistive,
    /// A TF (book convention `E2 = K·E1`, `Q1 = K·Q2`).
    Transformer,
    /// A GY (book convention `Q2 = K·E1`, `Q1 = K·E2`).
    Gyrator,
    /// A 0- or 1-junction summing equation, signs from the half-arrows.
    Junction,
    /// An auxiliary integral (a displacement or momentum wanted as an output or read by a law).
    Auxiliary,
}

/// How an equation's right-hand side gives its object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Form {
    /// `object = rhs`.
    Explicit,
    /// `object = 1/coefficient ∫ rhs dt + object(0)` (no coefficient: `∫ rhs dt + object(0)`),
    /// i.e. `d(object)/dt = rhs / coefficient`: the object is a state.
    Integral {
        /// The capacitance or inertance (`None` for a plain integral).
        coefficient: Option<ExprId>,
    },
    /// `object = coefficient · d(rhs)/dt`: a C or I in derivative causality.
    Derivative {
        /// The capacitance or inertance.
        coefficient: ExprId,
    },
    /// The law could not be solved for the object symbolically (it is not linear in it), so it
    /// is kept implicit: `rhs = 0` determines the object. `rhs` is `lhs - law` for the law
    /// `lhs = law` as written.
    Implicit,
}

/// One equation of the set.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Equation {
    /// The variable this equation gives (its left-hand side, the book's "object").
    pub object: VariableId,
    /// What kind of element it comes from.
    pub kind: EquationKind,
    /// The element's name (for an auxiliary integral: the element that sets the integrated
    /// variable).
    pub element: String,
    /// The label it is printed under (`Im`, `1-junction J1L`, `auxiliary`).
    pub label: String,
    /// How `rhs` gives the object.
    pub form: Form,
    /// The right-hand side, in [`EquationSet::pool`].
    pub rhs: ExprId,
}

/// A parameter and its default value (SI units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterValue {
    /// The name laws use.
    pub name: String,
    /// The default value in SI units; sweeps override it at run time.
    pub value: f64,
    /// The unit the user wrote it in, for reports.
    pub unit: String,
    /// The SI dimension of `value`.
    #[serde(default)]
    pub dimension: expr::units::Dimension,
}

/// A named expression: an input as a function of `t`, or a derived parameter.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Definition {
    /// The name laws use.
    pub name: String,
    /// Its value, in the owning pool.
    pub value: ExprId,
}

/// The book's equation set (§5.5): the uncombined, readable model a designer checks.
///
/// There is one equation per distinct power variable, its object chosen by causality, written
/// in the book's order (sources, I, C, R, TF/GY effort then flow, junctions), followed by
/// auxiliary integrals. Parameters, inputs, the derived-parameter prelude and the initial
/// values travel with it so [`crate::reduce`] needs nothing else.
///
/// **Convention.** Effort is directed at the causal stroke: the element at the stroke end
/// receives the effort and returns the flow.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct EquationSet {
    /// The expressions of every equation (a copy of the bond graph's pool plus new nodes).
    pub pool: ExprPool,
    /// Every variable: the power variables (in bond order, effort before flow) then the
    /// auxiliary ones.
    pub variables: Vec<Variable>,
    /// Every equation, in the book's order.
    pub equations: Vec<Equation>,
    /// The user's parameters with their SI defaults, by name.
    pub parameters: Vec<ParameterValue>,
    /// The inputs, each an expression of `t`, by name.
    pub inputs: Vec<Definition>,
    /// Derived parameters (`Ca = V0/B`), in the bond graph's definition order.
    pub prelude: Vec<Definition>,
    /// [`graph::BondGraph::distinct_power_variables`] of the source graph, for the count check.
    pub graph_power_variables: usize,
    /// The SI dimension of each input, by name.
    #[serde(default)]
    pub input_dimensions: std::collections::BTreeMap<String, expr::units::Dimension>,
    /// The bond graph's initial values of states ([`graph::BondGraph::initial_values`]), by
    /// name, their expressions in [`EquationSet::pool`]. Which names are states, and whether
    /// each value has its state's dimension, [`crate::reduce`] checks.
    #[serde(default)]
    pub initial_values: Vec<graph::InitialValue>,
}

/// The result of the count check of §5.5.5 step 6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CountCheck {
    /// Distinct power variables found by union–find.
    pub power_variables: usize,
    /// Equations whose object is a power variable.
    pub power_equations: usize,
    /// The bond graph's own count, `2·bonds − Σ junctions (degree − 1)`.
    pub graph_power_variables: usize,
    /// Auxiliary variables (each the object of one auxiliary or storage integral).
    pub auxiliary: usize,
}

impl EquationSet {
    /// The variable behind `id`.
    ///
    /// # Panics
    /// If `id` is not from this set.
    pub fn variable(&self, id: VariableId) -> &Variable {
        &self.variables[id.index()]
    }

    /// The variable with this name (not an alias).
    pub fn variable_by_name(&self, name: &str) -> Option<VariableId> {
        self.variables
            .iter()
            .position(|v| v.name == name)
            .map(|i| VariableId(i as u32))
    }

    /// The equation whose object is `id`.
    pub fn equation_for(&self, id: VariableId) -> Option<&Equation> {
        self.equations.iter().find(|e| e.object == id)
    }

    /// The equations of one element, in order.
    pub fn equations_of<'a>(&'a self, element: &'a str) -> impl Iterator<Item = &'a Equation> + 'a {
        self.equations.iter().filter(move |e| e.element == element)
    }

    /// The count check: every variable is the object of exactly one equation.
    ///
    /// The union–find count of power variables may differ from the graph's formula only when
    /// same-type junctions form a cycle; that is reported in [`CountCheck`], not refused.
    pub fn check(&self) -> Result<CountCheck, AlgebraError> {
        let mut times = vec![0usize; self.variables.len()];
        for e in &self.equations {
            match times.get_mut(e.object.index()) {
                Some(n) => *n += 1,
                None => {
                    return Err(AlgebraError::CountMismatch {
                        detail: format!("an equation of `{}` has no variable", e.element),
                    });
                }
            }
        }
        let wrong: Vec<String> = self
            .variables
            .iter()
            .zip(&times)
            .filter(|(_, n)| **n != 1)
            .map(|(v, n)| format!("`{}` is the object of {n} equations", v.name))
            .collect();
        if !wrong.is_empty() {
            return Err(AlgebraError::CountMismatch {
                detail: wrong.join("; "),
            });
        }
        let power = self.variables.iter().filter(|v| v.kind.is_power()).count();
        let power_equations = self
            .equations
            .iter()
            .filter(|e| self.variables[e.object.index()].kind.is_power())
            .count();
        Ok(CountCheck {
            power_variables: power,
            power_equations,
            graph_power_variables: self.graph_power_variables,
            auxiliary: self.variables.len() - power,
        })
    }

    /// Whether `name` is a parameter (not derived) of this set.
    pub fn is_parameter(&self, name: &str) -> bool {
        self.parameters.iter().any(|p| p.name == name)
    }

    /// Whether `name` is an input of this set.
    pub fn is_input(&self, name: &str) -> bool {
        self.inputs.iter().any(|p| p.name == name)
    }

    /// Whether `name` is a parameter, a derived parameter or an input (a name that is not a
    /// variable of the set).
    pub fn is_external(&self, name: &str) -> bool {
        self.is_parameter(name)
            || self.is_input(name)
            || self.prelude.iter().any(|d| d.name == name)
    }

    /// The kind of each variable, by id (a convenience for consumers).
    pub fn kinds(&self) -> impl Iterator<Item = (VariableId, VariableKind)> + '_ {
        self.variables
            .iter()
            .enumerate()
            .map(|(i, v)| (VariableId(i as u32), v.kind))
    }
}
