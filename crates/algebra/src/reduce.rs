//! The `reduce` pass: from the book's equation set to the state model.
//!
//! 1. States are the objects of integral equations; every other equation is algebraic.
//! 2. The algebraic equations are sorted into execution order (strongly connected components of
//!    their dependency graph); each component of several equations, or of one equation that
//!    reads its own object, is an algebraic loop, solved symbolically when linear and kept
//!    implicit otherwise ([`crate::loops`]).
//! 3. Each variable's value is its right-hand side with the values of its dependencies
//!    substituted. The pool is hash-consed and substitution stops at already-built values, so
//!    the result is a DAG that shares every common subexpression: nothing is expanded.
//! 4. Storage in derivative causality brings `d(state)/dt` into the right-hand sides; that
//!    system, linear in the derivatives, is solved symbolically ([`crate::derivative`]).
//! 5. Everything is simplified, and `∂f/∂x` formed with its sparsity pattern.

use crate::equations::{Definition, EquationKind, EquationSet, Form};
use crate::error::AlgebraError;
use crate::jacobian::sparse_jacobian;
use crate::loops::{self, Block};
use crate::sort;
use crate::state_model::{ImplicitBlock, Output, ReduceConfig, State, StateKind, StateModel};
use crate::symbolic;
use crate::variables::VariableKind;
use expr::{ExprId, ExprPool};
use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};

/// Reduce an equation set to a state model with default options: the initial values are the
/// model's own ([`EquationSet::initial_values`]), 0 for the other states.
pub fn reduce(set: &EquationSet) -> Result<StateModel, AlgebraError> {
    reduce_with(set, &ReduceConfig::default())
}

/// [`reduce`] with initial values that override the model's, and Newton starting points.
pub fn reduce_with(set: &EquationSet, config: &ReduceConfig) -> Result<StateModel, AlgebraError> {
    let mut reducer = Reducer::new(set, config)?;
    reducer.resolve_algebraic()?;
    reducer.state_rhs();
    reducer.eliminate_derivatives()?;
    reducer.finish()
}

/// A derivative-causality equation met during resolution, kept for the elimination report.
pub(crate) struct DerivativeUse {
    /// Index of the equation in the set.
    pub(crate) equation: usize,
    /// The resolved variable that is differentiated.
    pub(crate) value: ExprId,
}

/// The state of the pass.
pub(crate) struct Reducer<'s> {
    pub(crate) set: &'s EquationSet,
    config: &'s ReduceConfig,
    pub(crate) pool: ExprPool,
    /// Per state: the index of its integral equation.
    pub(crate) state_equations: Vec<usize>,
    pub(crate) state_names: Vec<String>,
    /// Per algebraic node: the index of its equation.
    pub(crate) algebraic: Vec<usize>,
    /// The variable node (`Var(name)`) of each algebraic variable → its node.
    pub(crate) node_of: HashMap<ExprId, u32>,
    /// Per algebraic node: the nodes it depends on.
    pub(crate) adjacency: Vec<Vec<u32>>,
    /// The variable node of every resolved algebraic variable → its value.
    pub(crate) resolved: HashMap<ExprId, ExprId>,
    /// Unknowns of the implicit blocks made so far.
    block_unknowns: HashSet<String>,
    /// `der(x)` for each state (empty when no storage is in derivative causality).
    pub(crate) derivative_names: Vec<String>,
    pub(crate) derivative_uses: Vec<DerivativeUse>,
    pub(crate) implicit: Vec<ImplicitBlock>,
    execution_order: Vec<Vec<String>>,
    algebraic_loops: Vec<String>,
    pub(crate) eliminations: Vec<String>,
    /// Per state: the integrand with values substituted, and the coefficient.
    pub(crate) integrands: Vec<(ExprId, Option<ExprId>)>,
    pub(crate) rhs: Vec<ExprId>,
    /// Values of `der(x)` once derivative causality is eliminated.
    pub(crate) derivative_values: BTreeMap<String, ExprId>,
}

impl<'s> Reducer<'s> {
    fn new(set: &'s EquationSet, config: &'s ReduceConfig) -> Result<Reducer<'s>, AlgebraError> {
        set.check()?;
        let mut state_equations = Vec::new();
        let mut algebraic = Vec::new();
        for (i, e) in set.equations.iter().enumerate() {
            if matches!(e.form, Form::Integral { .. }) {
                state_equations.push(i);
            } else {
                algebraic.push(i);
            }
        }
        let name = |i: usize| set.variable(set.equations[i].object).name.as_str();
        let state_names: Vec<String> = state_equations
            .iter()
            .map(|&i| name(i).to_string())
            .collect();
        let mut pool = set.pool.clone();
        let node_of: HashMap<ExprId, u32> = algebraic
            .iter()
            .enumerate()
            .map(|(node, &i)| (pool.var(name(i)), node as u32))
            .collect();
        let any_derivative = set
            .equations
            .iter()
            .any(|e| matches!(e.form, Form::Derivative { .. }));
        let derivative_names = if any_derivative {
            state_names.iter().map(|s| format!("der({s})")).collect()
        } else {
            Vec::new()
        };
        Ok(Reducer {
            set,
            config,
            pool,
            state_equations,
            state_names,
            algebraic,
            node_of,
            adjacency: Vec::new(),
            resolved: HashMap::new(),
            block_unknowns: HashSet::new(),
            derivative_names,
            derivative_uses: Vec::new(),
            implicit: Vec::new(),
            execution_order: Vec::new(),
            algebraic_loops: Vec::new(),
            eliminations: Vec::new(),
            integrands: Vec::new(),
            rhs: Vec::new(),
            derivative_values: BTreeMap::new(),
        })
    }

    /// The name of the object of equation `i`.
    pub(crate) fn object_name(&self, i: usize) -> &str {
        &self.set.variable(self.set.equations[i].object).name
    }

    /// The algebraic nodes equation `i` reads.
    fn dependencies(&self, i: usize) -> Vec<u32> {
        let e = &self.set.equations[i];
        let mut roots = vec![e.rhs];
        if let Form::Derivative { coefficient } = e.form {
            roots.push(coefficient);
        }
        let own = self
            .pool
            .find(&expr::Node::Var(self.object_name(i).to_string()));
        self.pool
            .reachable(&roots)
            .into_iter()
            // A source's law naming its own object names the parameter of that name (`SP = SP`).
            .filter(|id| !(e.kind == EquationKind::Source && Some(*id) == own))
            .filter_map(|id| self.node_of.get(&id).copied())
            .collect()
    }

    /// Sort the algebraic equations and give every algebraic variable its value.
    fn resolve_algebraic(&mut self) -> Result<(), AlgebraError> {
        self.adjacency = (0..self.algebraic.len())
            .map(|node| self.dependencies(self.algebraic[node]))
            .collect();
        for component in sort::components(&self.adjacency) {
            let names = self.loop_names(&component);
            let looped = component.len() > 1
                || self.adjacency[component[0] as usize].contains(&component[0]);
            if looped {
                self.algebraic_loop(&component)?;
            } else {
                let value = self.single(self.algebraic[component[0] as usize])?;
                let key = self.pool.var(&names[0]);
                self.resolved.insert(key, value);
            }
            self.execution_order.push(names);
        }
        Ok(())
    }

    /// `e` with the values of every resolved variable substituted.
    pub(crate) fn substituted(&mut self, e: ExprId) -> ExprId {
        self.pool.replace(e, &self.resolved)
    }

    /// The value of the object of one equation that is not in a loop.
    fn single(&mut self, i: usize) -> Result<ExprId, AlgebraError> {
        let e = self.set.equations[i].clone();
        match e.form {
            Form::Derivative { coefficient } => {
                let value = self.substituted(e.rhs);
                let k = self.substituted(coefficient);
                let rate = self.time_derivative(i, value)?;
                self.derivative_uses
                    .push(DerivativeUse { equation: i, value });
                Ok(symbolic::mul(&mut self.pool, k, rate))
            }
            _ => Ok(self.substituted(e.rhs)),
        }
    }

    /// `d(value)/dt` through the states (`∂value/∂x · der(x)`), the inputs (`∂value/∂u ·
    /// du/dt`) and `t` itself.
    fn time_derivative(&mut self, i: usize, value: ExprId) -> Result<ExprId, AlgebraError> {
        let vars = self.pool.free_vars(value);
        let element = self.set.equations[i].element.clone();
        if let Some(u) = vars.iter().find(|v| self.block_unknowns.contains(*v)) {
            return Err(AlgebraError::DerivativeThroughImplicitLoop {
                element,
                variable: self.object_name(i).to_string(),
                unknowns: u.clone(),
            });
        }
        if self.derivative_names.iter().any(|d| vars.contains(d)) {
            return Err(AlgebraError::SecondDerivative {
                element,
                variable: self.object_name(i).to_string(),
            });
        }
        let mut terms = Vec::new();
        for (name, der) in self.state_names.iter().zip(&self.derivative_names) {
            if vars.contains(name) {
                let d = symbolic::diff(&mut self.pool, value, name);
                let rate = self.pool.var(der);
                terms.push(symbolic::mul(&mut self.pool, d, rate));
            }
        }
        for input in &self.set.inputs {
            if vars.contains(&input.name) {
                let d = symbolic::diff(&mut self.pool, value, &input.name);
                let rate = symbolic::diff(&mut self.pool, input.value, "t");
                terms.push(symbolic::mul(&mut self.pool, d, rate));
            }
        }
        if vars.contains("t") {
            terms.push(symbolic::diff(&mut self.pool, value, "t"));
        }
        let zero = self.pool.num(0.0);
        Ok(terms
            .into_iter()
            .fold(zero, |acc, t| symbolic::add(&mut self.pool, acc, t)))
    }

    /// One algebraic loop. It is torn ([`loops::tear`]): the equations of the tear variables
    /// become residuals `g(z) = 0` in the tear variables `z` alone, every other variable of the
    /// loop is computed from `z`; the residuals are solved symbolically when linear in `z`, kept
    /// implicit otherwise.
    fn algebraic_loop(&mut self, component: &[u32]) -> Result<(), AlgebraError> {
        let algebraic = self.algebraic.clone();
        let equation = |node: u32| algebraic[node as usize];
        let set = self.set;
        let forced = |node: u32| !matches!(set.equations[equation(node)].form, Form::Explicit);
        let tearing = loops::tear(component, &self.adjacency, forced);
        for &node in &tearing.computed {
            let i = equation(node);
            let value = self.substituted(set.equations[i].rhs);
            let key = self.pool.var(&set.variable(set.equations[i].object).name);
            self.resolved.insert(key, value);
        }
        let mut unknowns = Vec::with_capacity(tearing.tears.len());
        let mut residuals = Vec::with_capacity(tearing.tears.len());
        for &node in &tearing.tears {
            let i = equation(node);
            let e = self.set.equations[i].clone();
            let name = self.object_name(i).to_string();
            let value = self.substituted(e.rhs);
            let g = match e.form {
                Form::Implicit => value,
                Form::Explicit => {
                    let z = self.pool.var(&name);
                    symbolic::sub(&mut self.pool, z, value)
                }
                _ => {
                    return Err(AlgebraError::DerivativeThroughImplicitLoop {
                        element: e.element.clone(),
                        variable: name,
                        unknowns: self.loop_names(component).join(", "),
                    });
                }
            };
            residuals.push(symbolic::simplify(&mut self.pool, g));
            unknowns.push(name);
        }
        let names = self.loop_names(component);
        let derivatives: HashSet<String> = self.derivative_names.iter().cloned().collect();
        if residuals
            .iter()
            .any(|g| symbolic::mentions_any(&self.pool, *g, &derivatives))
        {
            return Err(AlgebraError::DerivativeThroughImplicitLoop {
                element: self.set.equations[equation(component[0])].element.clone(),
                variable: "a state derivative".to_string(),
                unknowns: names.join(", "),
            });
        }
        let mut elements: Vec<String> = component
            .iter()
            .map(|&n| self.set.equations[equation(n)].element.clone())
            .collect();
        elements.dedup();
        match loops::solve_block(&mut self.pool, &unknowns, &residuals)? {
            Block::Solved(values) => {
                let values = symbolic::simplify_all(&mut self.pool, &values);
                let tears: HashMap<ExprId, ExprId> = unknowns
                    .iter()
                    .zip(values)
                    .map(|(u, v)| (self.pool.var(u), v))
                    .collect();
                for name in &names {
                    let key = self.pool.var(name);
                    let value = match tears.get(&key) {
                        Some(v) => *v,
                        None => self.pool.replace(self.resolved[&key], &tears),
                    };
                    self.resolved.insert(key, value);
                }
                self.algebraic_loops.push(format!(
                    "linear algebraic loop in {} (elements {}) solved symbolically for {}",
                    names.join(", "),
                    elements.join(", "),
                    unknowns.join(", ")
                ));
            }
            Block::Implicit(jacobian) => {
                for name in &unknowns {
                    let z = self.pool.var(name);
                    self.resolved.insert(z, z);
                    self.block_unknowns.insert(name.clone());
                }
                self.algebraic_loops.push(format!(
                    "nonlinear algebraic loop in {} (elements {}) kept implicit in {}: g(z, x, u, p) = 0, solved by Newton in the compiled RHS",
                    names.join(", "),
                    elements.join(", "),
                    unknowns.join(", ")
                ));
                let block = loops::implicit_block(
                    &mut self.pool,
                    unknowns,
                    residuals,
                    jacobian,
                    &self.state_names,
                    elements,
                    &self.config.guesses,
                );
                self.implicit.push(block);
            }
        }
        Ok(())
    }

    /// The names of a loop's variables, in node order.
    fn loop_names(&self, component: &[u32]) -> Vec<String> {
        component
            .iter()
            .map(|&n| self.object_name(self.algebraic[n as usize]).to_string())
            .collect()
    }

    /// `dx/dt = integrand / coefficient` for every state.
    fn state_rhs(&mut self) {
        for k in 0..self.state_equations.len() {
            let e = self.set.equations[self.state_equations[k]].clone();
            let integrand = self.substituted(e.rhs);
            let coefficient = match e.form {
                Form::Integral { coefficient } => coefficient.map(|c| self.substituted(c)),
                _ => None,
            };
            let rate = match coefficient {
                Some(c) => symbolic::div(&mut self.pool, integrand, c),
                None => integrand,
            };
            self.integrands.push((integrand, coefficient));
            self.rhs.push(rate);
        }
    }

    /// The kind of state equation `i` gives.
    fn state_kind(&self, i: usize) -> StateKind {
        let e = &self.set.equations[i];
        let kind = self.set.variable(e.object).kind;
        match (e.kind, kind) {
            (EquationKind::Auxiliary, VariableKind::Momentum) => StateKind::Momentum,
            (EquationKind::Auxiliary, _) => StateKind::Displacement,
            (_, VariableKind::Effort) => StateKind::CapacitorEffort,
            (_, VariableKind::Flow) => StateKind::InertiaFlow,
            (_, VariableKind::Displacement) => StateKind::GeneralisedDisplacement,
            (_, VariableKind::Momentum) => StateKind::GeneralisedMomentum,
        }
    }

    /// Outputs, simplification, the Jacobian, the prelude and the initial values.
    fn finish(mut self) -> Result<StateModel, AlgebraError> {
        let state_set: HashSet<&str> = self.state_names.iter().map(String::as_str).collect();
        let mut values = Vec::with_capacity(self.set.variables.len());
        for v in &self.set.variables {
            let value = if state_set.contains(v.name.as_str()) {
                self.pool.var(&v.name)
            } else {
                let key = self.pool.var(&v.name);
                self.resolved.get(&key).copied().unwrap_or(key)
            };
            values.push(value);
        }
        if !self.derivative_values.is_empty() {
            values = self.pool.substitute_all(&values, &self.derivative_values);
        }
        let dimensions = self.set.dimensions();
        let dimension = |name: &str| dimensions.get(name).copied();
        let n = self.rhs.len();
        let mut roots = std::mem::take(&mut self.rhs);
        roots.extend(values);
        let simplified = symbolic::simplify_all(&mut self.pool, &roots);
        let (rhs, values) = simplified.split_at(n);
        let jacobian = sparse_jacobian(&mut self.pool, rhs, &self.state_names);
        let unknowns: Vec<String> = self
            .implicit
            .iter()
            .flat_map(|b| b.unknowns.iter().cloned())
            .collect();
        let unknown_jacobian = sparse_jacobian(&mut self.pool, rhs, &unknowns);
        let outputs = self
            .set
            .variables
            .iter()
            .zip(values)
            .map(|(v, value)| Output {
                name: v.name.clone(),
                kind: v.kind,
                value: *value,
                dimension: dimension(&v.name),
            })
            .collect();
        let states = self.states(&dimensions)?;
        let mut event_roots: Vec<ExprId> = rhs.to_vec();
        event_roots.extend(
            self.implicit
                .iter()
                .flat_map(|b| b.residuals.iter().copied()),
        );
        event_roots.extend(self.set.inputs.iter().map(|d| d.value));
        let constant_in_time: BTreeSet<&str> = self
            .set
            .parameters
            .iter()
            .map(|p| p.name.as_str())
            .chain(self.set.prelude.iter().map(|d| d.name.as_str()))
            .collect();
        let events =
            crate::events::switching_functions(&mut self.pool, &event_roots, &constant_in_time);
        Ok(StateModel {
            prelude: sorted_prelude(&self.pool, &self.set.prelude)?,
            pool: self.pool,
            states,
            inputs: self.set.inputs.clone(),
            parameters: self.set.parameters.clone(),
            outputs,
            rhs: rhs.to_vec(),
            jacobian,
            unknown_jacobian,
            implicit: self.implicit,
            execution_order: self.execution_order,
            algebraic_loops: self.algebraic_loops,
            eliminations: self.eliminations,
            events,
        })
    }

    /// The states with their initial values and dimensions.
    fn states(
        &mut self,
        dimensions: &BTreeMap<String, expr::units::Dimension>,
    ) -> Result<Vec<State>, AlgebraError> {
        let initial = crate::initial::initial_values(
            self.set,
            &mut self.pool,
            &self.state_names,
            self.config,
            dimensions,
        )?;
        Ok(self
            .state_equations
            .iter()
            .zip(&self.state_names)
            .zip(initial)
            .map(|((&i, name), initial)| State {
                name: name.clone(),
                kind: self.state_kind(i),
                element: self.set.equations[i].element.clone(),
                initial,
                dimension: dimensions.get(name).copied(),
            })
            .collect())
    }
}

/// The derived parameters in dependency order (stable: definition order where free).
fn sorted_prelude(
    pool: &ExprPool,
    prelude: &[Definition],
) -> Result<Vec<Definition>, AlgebraError> {
    let index: HashMap<&str, usize> = prelude
        .iter()
        .enumerate()
        .map(|(i, d)| (d.name.as_str(), i))
        .collect();
    let adjacency: Vec<Vec<u32>> = prelude
        .iter()
        .map(|d| {
            pool.free_vars(d.value)
                .iter()
                .filter_map(|n| index.get(n.as_str()).map(|&i| i as u32))
                .collect()
        })
        .collect();
    let mut out = Vec::with_capacity(prelude.len());
    for component in sort::components(&adjacency) {
        let first = component[0] as usize;
        if component.len() > 1 || adjacency[first].contains(&(first as u32)) {
            let names: Vec<&str> = component
                .iter()
                .map(|&i| prelude[i as usize].name.as_str())
                .collect();
            return Err(AlgebraError::DerivedParameterCycle {
                names: names.join(", "),
            });
        }
        out.push(prelude[first].clone());
    }
    Ok(out)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
