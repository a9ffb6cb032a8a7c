//! Derivative causality, eliminated symbolically.
//!
//! A C or I in derivative causality has its state-determining variable (the effort of a C, the
//! flow of an I) fixed algebraically by the rest of the graph, say `w = f(x, u, t)`. Its
//! equation `E = I·dw/dt` (or `Q = C·dw/dt`) then reads `df/dt = Σ ∂f/∂x·dx/dt + …`, so the
//! time derivatives of states appear in the right-hand sides: `dx/dt = F(x, dx/dt)`. That system
//! is linear in `dx/dt` whenever the storage laws are linear, and is solved symbolically.
//!
//! For two masses rigidly coupled through a TF of modulus K (book convention `E2 = K·E1`,
//! `Q1 = K·Q2`, so `v2 = v1/K`), the result is one inertial state `v1` with the effective
//! inertia `I1 + I2/K²`: the textbook `m1 + n²·m2` with `n = 1/K`.

use crate::equations::EquationKind;
use crate::error::AlgebraError;
use crate::loops::{self, Block};
use crate::reduce::Reducer;
use crate::state_model::StateKind;
use crate::symbolic;
use crate::variables::VariableKind;
use std::collections::{HashMap, HashSet, VecDeque};

impl Reducer<'_> {
    /// Solve the right-hand sides for the state derivatives they read, and state what was done.
    pub(crate) fn eliminate_derivatives(&mut self) -> Result<(), AlgebraError> {
        if self.derivative_uses.is_empty() {
            return Ok(());
        }
        let index: HashMap<String, usize> = self
            .derivative_names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.clone(), i))
            .collect();
        let coupled = self.coupled_states(&index);
        for k in 0..self.derivative_uses.len() {
            self.report_use(k);
        }
        if coupled.is_empty() {
            return Ok(());
        }
        let unknowns: Vec<String> = coupled
            .iter()
            .map(|&i| self.derivative_names[i].clone())
            .collect();
        let mut residuals = Vec::with_capacity(coupled.len());
        for &i in &coupled {
            // k·der(x) − integrand (rather than der(x) − integrand/k), so that the solved
            // right-hand side reads `net/(effective coefficient)`.
            let d = self.pool.var(&self.derivative_names[i]);
            let g = match self.integrands[i] {
                (integrand, Some(k)) => {
                    let kd = symbolic::mul(&mut self.pool, k, d);
                    symbolic::sub(&mut self.pool, kd, integrand)
                }
                (_, None) => symbolic::sub(&mut self.pool, d, self.rhs[i]),
            };
            residuals.push(symbolic::simplify(&mut self.pool, g));
        }
        match loops::solve_block(&mut self.pool, &unknowns, &residuals)? {
            Block::Solved(values) => {
                for (&i, value) in coupled.iter().zip(values) {
                    let value = symbolic::simplify(&mut self.pool, value);
                    self.rhs[i] = value;
                    self.derivative_values
                        .insert(self.derivative_names[i].clone(), value);
                }
            }
            Block::Implicit(jacobian) => {
                for &i in &coupled {
                    self.rhs[i] = self.pool.var(&self.derivative_names[i]);
                }
                self.eliminations.push(format!(
                    "the state derivatives {} enter their own right-hand sides nonlinearly: kept implicit",
                    unknowns.join(", ")
                ));
                let elements = coupled
                    .iter()
                    .map(|&i| self.set.equations[self.state_equations[i]].element.clone())
                    .collect();
                let block = loops::implicit_block(
                    &mut self.pool,
                    unknowns,
                    residuals,
                    jacobian,
                    &self.state_names,
                    elements,
                    &Default::default(),
                );
                self.implicit.push(block);
            }
        }
        Ok(())
    }

    /// The states whose right-hand side reads a state derivative, closed under "reads".
    fn coupled_states(&self, index: &HashMap<String, usize>) -> Vec<usize> {
        let mut coupled = vec![false; self.rhs.len()];
        let mut work: Vec<usize> = Vec::new();
        for i in 0..self.rhs.len() {
            let reads: Vec<usize> = self
                .pool
                .free_vars(self.rhs[i])
                .iter()
                .filter_map(|v| index.get(v).copied())
                .collect();
            if !reads.is_empty() {
                work.push(i);
                work.extend(reads);
            }
        }
        while let Some(i) = work.pop() {
            if coupled[i] {
                continue;
            }
            coupled[i] = true;
            for v in self.pool.free_vars(self.rhs[i]) {
                if let Some(&j) = index.get(&v) {
                    work.push(j);
                }
            }
        }
        (0..coupled.len()).filter(|&i| coupled[i]).collect()
    }

    /// One line of the report for one derivative-causality element.
    fn report_use(&mut self, k: usize) {
        let (equation, value) = (
            self.derivative_uses[k].equation,
            self.derivative_uses[k].value,
        );
        let e = self.set.equations[equation].clone();
        let inertia = self.set.variable(e.object).kind == VariableKind::Effort;
        let vars = self.pool.free_vars(value);
        let tied: Vec<usize> = (0..self.state_names.len())
            .filter(|&j| vars.contains(&self.state_names[j]))
            .collect();
        let symbol = if inertia { "I" } else { "C" };
        if tied.is_empty() {
            self.eliminations.push(format!(
                "{symbol} {} is in derivative causality with its {} set by the inputs alone: it adds no state",
                e.element,
                if inertia { "flow" } else { "effort" },
            ));
        }
        for j in tied {
            let line = self.tie_line(equation, j);
            self.eliminations.push(line);
        }
    }

    /// `I2 is rigidly tied to I1 through TF tf: effective inertia I1 + I2/K^2 on state v1`.
    fn tie_line(&mut self, equation: usize, state: usize) -> String {
        let e = self.set.equations[equation].clone();
        let storage = self.set.equations[self.state_equations[state]]
            .element
            .clone();
        let path = self.path_to_state(equation, state);
        let through = if path.is_empty() {
            String::new()
        } else {
            format!(" through {}", path.join(" and "))
        };
        let word = match self.state_kind_of(state) {
            StateKind::InertiaFlow => "inertia",
            StateKind::CapacitorEffort => "capacitance",
            _ => "coefficient",
        };
        let (integrand, coefficient) = self.integrands[state];
        let effective = match coefficient {
            Some(k) => {
                let d = symbolic::diff(&mut self.pool, integrand, &self.derivative_names[state]);
                let total = symbolic::sub(&mut self.pool, k, d);
                let total = symbolic::simplify(&mut self.pool, total);
                format!(": effective {word} {}", self.pool.display(total))
            }
            None => String::new(),
        };
        format!(
            "{} is rigidly tied to {storage}{through}{effective} on state {}",
            e.element, self.state_names[state]
        )
    }

    fn state_kind_of(&self, state: usize) -> StateKind {
        let e = &self.set.equations[self.state_equations[state]];
        match (e.kind, self.set.variable(e.object).kind) {
            (EquationKind::Storage(_), VariableKind::Effort) => StateKind::CapacitorEffort,
            (EquationKind::Storage(_), VariableKind::Flow) => StateKind::InertiaFlow,
            _ => StateKind::Displacement,
        }
    }

    /// The TF and GY elements on the dependency path from a derivative-causality equation's
    /// variable to a state, from the state's side (breadth first, so the shortest path).
    fn path_to_state(&self, equation: usize, state: usize) -> Vec<String> {
        let target = &self.state_names[state];
        let e = &self.set.equations[equation];
        let reads = |node: u32| {
            let eq = &self.set.equations[self.algebraic[node as usize]];
            self.pool.free_vars(eq.rhs).contains(target)
        };
        let start: Vec<u32> = self
            .pool
            .reachable(&[e.rhs])
            .iter()
            .filter_map(|id| self.node_of.get(id).copied())
            .collect();
        let mut parent: HashMap<u32, Option<u32>> = start.iter().map(|&s| (s, None)).collect();
        let mut queue: VecDeque<u32> = start.into_iter().collect();
        let mut found = None;
        while let Some(v) = queue.pop_front() {
            if reads(v) {
                found = Some(v);
                break;
            }
            for &u in &self.adjacency[v as usize] {
                if let std::collections::hash_map::Entry::Vacant(slot) = parent.entry(u) {
                    slot.insert(Some(v));
                    queue.push_back(u);
                }
            }
        }
        let mut out = Vec::new();
        let mut seen = HashSet::new();
        let mut at = found;
        while let Some(v) = at {
            let eq = &self.set.equations[self.algebraic[v as usize]];
            let symbol = match eq.kind {
                EquationKind::Transformer => Some("TF"),
                EquationKind::Gyrator => Some("GY"),
                _ => None,
            };
            if let Some(symbol) = symbol
                && seen.insert(eq.element.clone())
            {
                out.push(format!("{symbol} {}", eq.element));
            }
            at = parent.get(&v).copied().flatten();
        }
        out
    }
}
