//! The equations of each element family, their objects chosen by causality (book §5.5.5).

use crate::derive::Writer;
use crate::equations::{EquationKind, Form};
use crate::error::AlgebraError;
use crate::symbolic;
use crate::variables::{Slot, VariableId};
use causality::Causality;
use expr::ExprId;
use graph::{BondEnd, BondId, ElementId, ElementKind, Law};

impl Writer<'_> {
    /// Elements of one kind, in element order.
    fn of_kind(&self, pick: impl Fn(ElementKind) -> bool) -> Vec<ElementId> {
        self.graph
            .elements()
            .filter(|(_, e)| pick(e.kind))
            .map(|(id, _)| id)
            .collect()
    }

    /// The single bond of a one-port.
    fn port(&self, element: ElementId) -> BondId {
        self.graph.bonds_at(element)[0].0
    }

    fn conflict(&self, element: ElementId, reason: String) -> AlgebraError {
        let e = self.graph.element(element);
        AlgebraError::CausalConflict {
            element: e.name.clone(),
            symbol: e.symbol().to_string(),
            reason,
        }
    }

    /// The element's causal rule, checked (again: `derive` checks every element first).
    fn check_rule(&self, element: ElementId) -> Result<(), AlgebraError> {
        match crate::strokes::rule_violation(self.graph, self.strokes, element) {
            Some(reason) => Err(self.conflict(element, reason)),
            None => Ok(()),
        }
    }

    fn missing_law(&self, element: ElementId, needs: &str) -> AlgebraError {
        let e = self.graph.element(element);
        AlgebraError::MissingLaw {
            element: e.name.clone(),
            symbol: e.symbol().to_string(),
            needs: needs.to_string(),
        }
    }

    fn wrong_law(&self, element: ElementId, law: Law) -> AlgebraError {
        let e = self.graph.element(element);
        AlgebraError::LawDoesNotFit {
            element: e.name.clone(),
            symbol: e.symbol().to_string(),
            form: law.form().to_string(),
        }
    }

    /// Sources: `E = law` for an Se (stroke at the far end), `Q = law` for an Sf (stroke at it).
    pub(crate) fn sources(&mut self) -> Result<(), AlgebraError> {
        for id in self.of_kind(ElementKind::is_source) {
            let bond = self.port(id);
            let effort = self.graph.element(id).kind == ElementKind::EffortSource;
            self.check_rule(id)?;
            let law = match self.graph.element(id).law {
                Some(Law::Source(e)) => e,
                Some(other) => return Err(self.wrong_law(id, other)),
                None => return Err(self.missing_law(id, "a source value")),
            };
            let rhs = self.law_expr(id, law)?;
            let object = self.var(bond, if effort { Slot::Effort } else { Slot::Flow });
            self.push(id, object, EquationKind::Source, Form::Explicit, rhs);
        }
        Ok(())
    }

    /// C or I elements: integral causality integrates (`E = 1/C ∫Q dt + E(0)`,
    /// `Q = 1/I ∫E dt + Q(0)`), derivative causality differentiates (`Q = C·dE/dt`, `E = I·dQ/dt`).
    pub(crate) fn storage(&mut self, kind: ElementKind) -> Result<(), AlgebraError> {
        for id in self.of_kind(|k| k == kind) {
            let bond = self.port(id);
            let stroke_here = self.strokes.at(self.graph, bond, id);
            let capacitor = kind == ElementKind::Capacitor;
            // A C integrates when it sets the effort (stroke away), an I when it sets the flow.
            let integral = capacitor != stroke_here;
            let (state_slot, other_slot) = if capacitor {
                (Slot::Effort, Slot::Flow)
            } else {
                (Slot::Flow, Slot::Effort)
            };
            let state = self.var(bond, state_slot);
            let other = self.var(bond, other_slot);
            let law = self.graph.element(id).law;
            match (law, integral) {
                (Some(Law::Capacitance(k)), _) if capacitor => {
                    self.linear_storage(id, k, integral, state, other)?
                }
                (Some(Law::Inertance(k)), _) if !capacitor => {
                    self.linear_storage(id, k, integral, state, other)?
                }
                (Some(Law::EffortOfDisplacement(phi)), true) if capacitor => {
                    self.nonlinear_storage(id, phi, state, other)?
                }
                (Some(Law::FlowOfMomentum(phi)), true) if !capacitor => {
                    self.nonlinear_storage(id, phi, state, other)?
                }
                (Some(l @ (Law::EffortOfDisplacement(_) | Law::FlowOfMomentum(_))), false) => {
                    let e = self.graph.element(id);
                    return Err(AlgebraError::NonlinearDerivativeStorage {
                        element: e.name.clone(),
                        symbol: e.symbol().to_string(),
                        form: l.form().to_string(),
                    });
                }
                (Some(other), _) => return Err(self.wrong_law(id, other)),
                (None, _) => {
                    let needs = if capacitor {
                        "a capacitance or an effort = φ(displacement) law"
                    } else {
                        "an inertance or a flow = φ(momentum) law"
                    };
                    return Err(self.missing_law(id, needs));
                }
            }
        }
        Ok(())
    }

    /// `state = 1/k ∫ other dt + state(0)` or `other = k · d(state)/dt`.
    fn linear_storage(
        &mut self,
        id: ElementId,
        k: ExprId,
        integral: bool,
        state: VariableId,
        other: VariableId,
    ) -> Result<(), AlgebraError> {
        let k = self.law_expr(id, k)?;
        if integral {
            let rhs = self.var_expr(other);
            let form = Form::Integral {
                coefficient: Some(k),
            };
            self.push(
                id,
                state,
                EquationKind::Storage(Causality::Integral),
                form,
                rhs,
            );
        } else {
            let rhs = self.var_expr(state);
            let form = Form::Derivative { coefficient: k };
            self.push(
                id,
                other,
                EquationKind::Storage(Causality::Derivative),
                form,
                rhs,
            );
        }
        Ok(())
    }

    /// `state = φ(q)` with `q = ∫ other dt + q(0)` (or `p` for an I).
    fn nonlinear_storage(
        &mut self,
        id: ElementId,
        phi: ExprId,
        state: VariableId,
        other: VariableId,
    ) -> Result<(), AlgebraError> {
        let rhs = self.law_expr(id, phi)?;
        let kind = EquationKind::Storage(Causality::Integral);
        self.push(id, state, kind, Form::Explicit, rhs);
        let q = self.storage_state[&id];
        let integrand = self.var_expr(other);
        self.push(id, q, kind, Form::Integral { coefficient: None }, integrand);
        Ok(())
    }

    /// R elements: `Q = φ(E)` with the stroke at the R, `E = φ(Q)` otherwise; a law written the
    /// other way round is inverted when it is linear in the object, else kept implicit.
    pub(crate) fn resistors(&mut self) -> Result<(), AlgebraError> {
        for id in self.of_kind(|k| k == ElementKind::Resistor) {
            let bond = self.port(id);
            let effort = self.var(bond, Slot::Effort);
            let flow = self.var(bond, Slot::Flow);
            let (object, given) = if self.strokes.at(self.graph, bond, id) {
                (flow, effort)
            } else {
                (effort, flow)
            };
            let (law, law_gives) = match self.graph.element(id).law {
                Some(Law::FlowOfEffort(e)) => (e, flow),
                Some(Law::EffortOfFlow(e)) => (e, effort),
                Some(other) => return Err(self.wrong_law(id, other)),
                None => {
                    return Err(self.missing_law(id, "a flow = φ(effort) or effort = φ(flow) law"));
                }
            };
            let law = self.law_expr(id, law)?;
            if law_gives == object {
                self.push(id, object, EquationKind::Resistive, Form::Explicit, law);
            } else {
                self.inverted(id, law, given, object)?;
            }
        }
        Ok(())
    }

    /// The law `given = law(object, …)` solved for `object`.
    fn inverted(
        &mut self,
        id: ElementId,
        law: ExprId,
        given: VariableId,
        object: VariableId,
    ) -> Result<(), AlgebraError> {
        let name = self.name(object).to_string();
        let given_expr = self.var_expr(given);
        match symbolic::linear_split(&mut self.pool, law, &name) {
            Some((a, _)) if self.pool.const_value(a) == Some(0.0) => {
                let e = self.graph.element(id);
                Err(AlgebraError::NonInvertibleLaw {
                    element: e.name.clone(),
                    symbol: e.symbol().to_string(),
                    variable: name,
                })
            }
            Some((a, b)) => {
                let shifted = symbolic::sub(&mut self.pool, given_expr, b);
                let rhs = symbolic::div(&mut self.pool, shifted, a);
                self.push(id, object, EquationKind::Resistive, Form::Explicit, rhs);
                Ok(())
            }
            None => {
                let residual = self.pool.sub(given_expr, law);
                self.push(
                    id,
                    object,
                    EquationKind::Resistive,
                    Form::Implicit,
                    residual,
                );
                Ok(())
            }
        }
    }

    /// TF and GY: the effort equation, then the flow equation, in the book's convention with
    /// port 1 the bond whose half-arrow points in.
    pub(crate) fn two_ports(&mut self) -> Result<(), AlgebraError> {
        for id in self.of_kind(ElementKind::is_two_port) {
            let bonds = self.graph.bonds_at(id);
            let port = |end: BondEnd| bonds.iter().find(|(_, e)| *e == end).map(|(b, _)| *b);
            let (Some(b1), Some(b2)) = (port(BondEnd::To), port(BondEnd::From)) else {
                continue; // check_ports has refused this already
            };
            let k = match self.graph.element(id).law {
                Some(Law::Modulus(k)) => self.law_expr(id, k)?,
                Some(other) => return Err(self.wrong_law(id, other)),
                None => return Err(self.missing_law(id, "a modulus")),
            };
            let s1 = self.strokes.at(self.graph, b1, id);
            let s2 = self.strokes.at(self.graph, b2, id);
            let transformer = self.graph.element(id).kind == ElementKind::Transformer;
            let (e1, q1) = (self.var(b1, Slot::Effort), self.var(b1, Slot::Flow));
            let (e2, q2) = (self.var(b2, Slot::Effort), self.var(b2, Slot::Flow));
            // (object, subject, multiply by K?) for the two equations.
            let pair = match (transformer, s1, s2) {
                (true, true, false) => [(e2, e1, true), (q1, q2, true)],
                (true, false, true) => [(e1, e2, false), (q2, q1, false)],
                (false, true, true) => [(q2, e1, true), (q1, e2, true)],
                (false, false, false) => [(e1, q2, false), (e2, q1, false)],
                _ => {
                    self.check_rule(id)?;
                    continue;
                }
            };
            let kind = if transformer {
                EquationKind::Transformer
            } else {
                EquationKind::Gyrator
            };
            for (object, subject, times) in pair {
                let s = self.var_expr(subject);
                let rhs = if times {
                    self.pool.mul(s, k)
                } else {
                    self.pool.div(s, k)
                };
                self.push(id, object, kind, Form::Explicit, rhs);
            }
        }
        Ok(())
    }

    /// Junctions: Σ in = Σ out (in = half-arrow at the junction), solved for the flow of the
    /// bond stroked at a 0-junction, or the effort of the bond not stroked at a 1-junction.
    pub(crate) fn junctions(&mut self) -> Result<(), AlgebraError> {
        for id in self.of_kind(ElementKind::is_junction) {
            let zero = self.graph.element(id).kind == ElementKind::ZeroJunction;
            let bonds = self.graph.bonds_at(id);
            let chosen: Vec<(BondId, BondEnd)> = bonds
                .iter()
                .copied()
                .filter(|(b, _)| self.strokes.at(self.graph, *b, id) == zero)
                .collect();
            self.check_rule(id)?;
            let [(object_bond, object_end)] = chosen[..] else {
                continue;
            };
            let slot = if zero { Slot::Flow } else { Slot::Effort };
            let (mut plus, mut minus) = (Vec::new(), Vec::new());
            for (b, end) in bonds.iter().filter(|(b, _)| *b != object_bond) {
                let v = self.var(*b, slot);
                let term = self.var_expr(v);
                // The object sits on one side; the others move across with their signs.
                if (*end == BondEnd::To) == (object_end == BondEnd::From) {
                    plus.push(term);
                } else {
                    minus.push(term);
                }
            }
            let rhs = self.signed_sum(&plus, &minus);
            let object = self.var(object_bond, slot);
            self.push(id, object, EquationKind::Junction, Form::Explicit, rhs);
        }
        Ok(())
    }

    /// `p1 + p2 + … - m1 - m2 - …` (or `-m1 - …` with no positive terms).
    fn signed_sum(&mut self, plus: &[ExprId], minus: &[ExprId]) -> ExprId {
        let mut terms = minus.iter();
        let mut acc = match plus.split_first() {
            Some((first, rest)) => rest.iter().fold(*first, |acc, t| self.pool.add(acc, *t)),
            None => match terms.next() {
                Some(first) => self.pool.neg(*first),
                None => self.pool.num(0.0),
            },
        };
        for t in terms {
            acc = self.pool.sub(acc, *t);
        }
        acc
    }
}
