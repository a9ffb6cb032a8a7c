//! The `derive` pass: from a causal bond graph to the book's equation set.

use crate::equations::{Definition, Equation, EquationKind, EquationSet, Form, ParameterValue};
use crate::error::AlgebraError;
use crate::strokes::Strokes;
use crate::variables::{self, Classes, Slot, Variable, VariableId, VariableKind};
use expr::{ExprId, ExprPool, Node};
use graph::{BondEnd, BondGraph, BondId, ElementId, ElementKind, SignalSource};
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};

/// Options of [`derive_with`].
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DeriveConfig {
    /// Positions wanted as auxiliary integrals `X = ∫Q dt` of an I element's flow (the book's
    /// "desired primary response" `Xm = ∫Ẋm dt`).
    pub positions: Vec<PositionRequest>,
}

/// A request for the position (integrated flow) of an I element.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PositionRequest {
    /// The I element whose flow is integrated.
    pub element: String,
    /// The name of the position variable (`Xm`).
    pub name: String,
}

/// Derive the book's equation set from a bond graph and its causality.
///
/// The bond graph is only read. Fails when causality is incomplete or conflicted, when an
/// element that needs a law has none, or when names clash; every error names the element or
/// bond.
pub fn derive(
    graph: &BondGraph,
    causal: &causality::CausalGraph,
) -> Result<EquationSet, AlgebraError> {
    derive_with(graph, causal, &DeriveConfig::default())
}

/// [`derive()`] with options (auxiliary positions).
pub fn derive_with(
    graph: &BondGraph,
    causal: &causality::CausalGraph,
    config: &DeriveConfig,
) -> Result<EquationSet, AlgebraError> {
    if !causal.is_valid() {
        let conflicts = causal
            .report()
            .conflicts
            .iter()
            .map(|c| c.message.clone())
            .collect::<Vec<_>>()
            .join("; ");
        return Err(AlgebraError::ConflictedCausality { conflicts });
    }
    let strokes = Strokes::from_causal(graph, causal)?;
    derive_from_strokes(graph, &strokes, config)
}

/// The pass proper, on checked strokes (tests feed the book's strokes here directly).
pub(crate) fn derive_from_strokes(
    graph: &BondGraph,
    strokes: &Strokes,
    config: &DeriveConfig,
) -> Result<EquationSet, AlgebraError> {
    check_ports(graph)?;
    crate::strokes::check_rules(graph, strokes)?;
    let classes = Classes::of(graph);
    let setting = variables::setting_bonds(graph, strokes, &classes)?;
    let variables = variables::name_classes(graph, &classes, &setting)?;
    let mut writer = Writer::new(graph, strokes, classes, setting, variables);
    writer.add_auxiliaries(config)?;
    writer.sources()?;
    writer.storage(ElementKind::Inertia)?;
    writer.storage(ElementKind::Capacitor)?;
    writer.resistors()?;
    writer.two_ports()?;
    writer.junctions()?;
    writer.auxiliary_equations();
    let set = writer.finish()?;
    set.check()?;
    Ok(set)
}

/// Every one-port has one bond, every TF/GY one bond in and one out, every junction two or more.
fn check_ports(graph: &BondGraph) -> Result<(), AlgebraError> {
    for (id, element) in graph.elements() {
        let bonds = graph.bonds_at(id);
        let inward = bonds.iter().filter(|(_, end)| *end == BondEnd::To).count();
        let reason = if !element.kind.ports().admits(bonds.len()) {
            Some(format!(
                "takes {}, found {}",
                element.kind.ports(),
                bonds.len()
            ))
        } else if element.kind.is_two_port() && inward != 1 {
            Some(format!(
                "power must pass through it, one bond in (port 1) and one out (port 2); found {inward} in"
            ))
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(AlgebraError::BadPorts {
                element: element.name.clone(),
                symbol: element.symbol().to_string(),
                reason,
            });
        }
    }
    Ok(())
}

/// The state of the pass: the variables found so far and the equations written so far.
pub(crate) struct Writer<'g> {
    pub(crate) graph: &'g BondGraph,
    pub(crate) strokes: &'g Strokes,
    classes: Classes,
    setting: Vec<BondId>,
    pub(crate) pool: ExprPool,
    pub(crate) variables: Vec<Variable>,
    /// Every name of a variable (names and aliases) to its id.
    owner: HashMap<String, VariableId>,
    /// Names a law may use once renamed: variables, parameters, inputs, `t`.
    known: HashSet<String>,
    pub(crate) equations: Vec<Equation>,
    /// Flow variable → its displacement variable.
    displacement: HashMap<VariableId, VariableId>,
    /// Effort variable → its momentum variable.
    momentum: HashMap<VariableId, VariableId>,
    /// Nonlinear C or I → its generalised displacement or momentum state.
    pub(crate) storage_state: HashMap<ElementId, VariableId>,
    /// Auxiliary integrals to write at the end: (object, integrand).
    pending: Vec<(VariableId, VariableId)>,
}

impl<'g> Writer<'g> {
    fn new(
        graph: &'g BondGraph,
        strokes: &'g Strokes,
        classes: Classes,
        setting: Vec<BondId>,
        variables: Vec<Variable>,
    ) -> Writer<'g> {
        let mut owner = HashMap::new();
        for (i, v) in variables.iter().enumerate() {
            for n in std::iter::once(&v.name).chain(&v.aliases) {
                owner.insert(n.clone(), VariableId(i as u32));
            }
        }
        let mut known: HashSet<String> = variables.iter().map(|v| v.name.clone()).collect();
        known.extend(graph.parameters().keys().cloned());
        known.extend(graph.inputs().keys().cloned());
        known.extend(graph.derived_parameters().iter().map(|d| d.name.clone()));
        known.insert("t".to_string());
        Writer {
            graph,
            strokes,
            classes,
            setting,
            pool: graph.exprs.clone(),
            variables,
            owner,
            known,
            equations: Vec::new(),
            displacement: HashMap::new(),
            momentum: HashMap::new(),
            storage_state: HashMap::new(),
            pending: Vec::new(),
        }
    }

    /// The variable of one slot.
    pub(crate) fn var(&self, bond: BondId, slot: Slot) -> VariableId {
        self.classes.class(bond, slot)
    }

    /// The variable `id` as an expression.
    pub(crate) fn var_expr(&mut self, id: VariableId) -> ExprId {
        let name = self.variables[id.index()].name.clone();
        self.pool.var(&name)
    }

    /// The name of variable `id`.
    pub(crate) fn name(&self, id: VariableId) -> &str {
        &self.variables[id.index()].name
    }

    /// The label an element's equations print under, as the book labels them (`Im`,
    /// `source SP`, `0-junction J0`). Descriptions are free text (the model file's comments)
    /// and are not labels.
    pub(crate) fn label(&self, element: ElementId) -> String {
        let e = self.graph.element(element);
        match e.kind {
            ElementKind::ZeroJunction => format!("0-junction {}", e.name),
            ElementKind::OneJunction => format!("1-junction {}", e.name),
            kind if kind.is_source() => format!("source {}", e.name),
            _ => e.name.clone(),
        }
    }

    /// Push an equation of `element`.
    pub(crate) fn push(
        &mut self,
        element: ElementId,
        object: VariableId,
        kind: EquationKind,
        form: Form,
        rhs: ExprId,
    ) {
        let label = self.label(element);
        self.equations.push(Equation {
            object,
            kind,
            element: self.graph.element(element).name.clone(),
            label,
            form,
            rhs,
        });
    }

    /// Add a new auxiliary variable; its name must be new.
    fn new_variable(
        &mut self,
        name: &str,
        kind: VariableKind,
        of: VariableId,
    ) -> Result<VariableId, AlgebraError> {
        let bonds = self.variables[of.index()].bonds.clone();
        if let Some(other) = self.owner.get(name) {
            return Err(AlgebraError::VariableNameClash {
                name: name.to_string(),
                first: self.variables[other.index()].bonds.join(", "),
                second: bonds.join(", "),
            });
        }
        let id = VariableId(self.variables.len() as u32);
        self.variables.push(Variable {
            name: name.to_string(),
            aliases: Vec::new(),
            kind,
            bonds,
        });
        self.owner.insert(name.to_string(), id);
        self.known.insert(name.to_string());
        Ok(id)
    }

    /// The displacement (`Displacement`) or momentum variable of `of`, made on first use with
    /// `name`; later uses under other names become aliases.
    pub(crate) fn integral_of(
        &mut self,
        of: VariableId,
        kind: VariableKind,
        name: &str,
    ) -> Result<VariableId, AlgebraError> {
        let map = if kind == VariableKind::Displacement {
            &self.displacement
        } else {
            &self.momentum
        };
        if let Some(&id) = map.get(&of) {
            let v = &mut self.variables[id.index()];
            if v.name != name && !v.aliases.iter().any(|a| a == name) {
                v.aliases.push(name.to_string());
                v.aliases.sort();
            }
            return Ok(id);
        }
        let id = self.new_variable(name, kind, of)?;
        if kind == VariableKind::Displacement {
            self.displacement.insert(of, id);
        } else {
            self.momentum.insert(of, id);
        }
        self.pending.push((id, of));
        Ok(id)
    }

    /// Auxiliary variables: requested positions, then the displacements and momenta signals
    /// read, then the states of nonlinear C and I laws.
    fn add_auxiliaries(&mut self, config: &DeriveConfig) -> Result<(), AlgebraError> {
        for request in &config.positions {
            let element = self
                .graph
                .element_by_name(&request.element)
                .filter(|id| self.graph.element(*id).kind == ElementKind::Inertia)
                .ok_or_else(|| AlgebraError::UnknownElement {
                    what: "I element".to_string(),
                    name: request.element.clone(),
                })?;
            let (bond, _) = self.graph.bonds_at(element)[0];
            let flow = self.var(bond, Slot::Flow);
            self.integral_of(flow, VariableKind::Displacement, &request.name)?;
        }
        for signal in self.graph.signals() {
            match signal.source {
                SignalSource::Displacement(b) => {
                    let flow = self.var(b, Slot::Flow);
                    self.integral_of(flow, VariableKind::Displacement, &signal.name)?;
                }
                SignalSource::Momentum(b) => {
                    let effort = self.var(b, Slot::Effort);
                    self.integral_of(effort, VariableKind::Momentum, &signal.name)?;
                }
                _ => {}
            }
        }
        self.nonlinear_storage_states()
    }

    /// A C with `E = φ(q)` gets the state `q_<C>`, an I with `Q = φ(p)` the state `p_<I>`.
    fn nonlinear_storage_states(&mut self) -> Result<(), AlgebraError> {
        for (id, element) in self.graph.elements() {
            let (prefix, kind, slot) = match element.law {
                Some(graph::Law::EffortOfDisplacement(_)) => {
                    ("q", VariableKind::Displacement, Slot::Flow)
                }
                Some(graph::Law::FlowOfMomentum(_)) => ("p", VariableKind::Momentum, Slot::Effort),
                _ => continue,
            };
            let Some(&(bond, _)) = self.graph.bonds_at(id).first() else {
                continue;
            };
            let of = self.var(bond, slot);
            let name = format!("{prefix}_{}", element.name);
            let state = self.new_variable(&name, kind, of)?;
            self.storage_state.insert(id, state);
        }
        Ok(())
    }

    /// The variable a signal into `element` reads.
    fn signal_variable(&self, source: SignalSource) -> Result<VariableId, AlgebraError> {
        Ok(match source {
            SignalSource::Effort(b) => self.var(b, Slot::Effort),
            SignalSource::Flow(b) => self.var(b, Slot::Flow),
            SignalSource::Displacement(b) => self.displacement[&self.var(b, Slot::Flow)],
            SignalSource::Momentum(b) => self.momentum[&self.var(b, Slot::Effort)],
            SignalSource::Junction(j) => {
                let element = self.graph.element(j);
                let slot = match element.kind {
                    ElementKind::ZeroJunction => Slot::Effort,
                    ElementKind::OneJunction => Slot::Flow,
                    _ => {
                        return Err(AlgebraError::UnknownElement {
                            what: "junction".to_string(),
                            name: element.name.clone(),
                        });
                    }
                };
                let (bond, _) = self.graph.bonds_at(j)[0];
                self.var(bond, slot)
            }
        })
    }

    /// `law` of `element` with every alias, signal name and `q`/`p` renamed to the variable it
    /// means; every remaining name must be known.
    pub(crate) fn law_expr(
        &mut self,
        element: ElementId,
        law: ExprId,
    ) -> Result<ExprId, AlgebraError> {
        let mut local: HashMap<String, String> = HashMap::new();
        for signal in self.graph.signals_into(element) {
            let var = self.signal_variable(signal.source)?;
            local.insert(signal.name.clone(), self.name(var).to_string());
        }
        if let Some(state) = self.storage_state.get(&element) {
            let prefix = if self.variables[state.index()].kind == VariableKind::Displacement {
                "q"
            } else {
                "p"
            };
            local.insert(prefix.to_string(), self.name(*state).to_string());
        }
        let (owner, variables) = (&self.owner, &self.variables);
        let renamed = self.pool.rename_vars(law, |n| {
            local.get(n).cloned().or_else(|| {
                owner
                    .get(n)
                    .map(|id| &variables[id.index()].name)
                    .filter(|name| name.as_str() != n)
                    .cloned()
            })
        });
        let unknown =
            self.pool
                .reachable(&[renamed])
                .into_iter()
                .find_map(|id| match self.pool.node(id) {
                    Node::Var(name) if !self.known.contains(name.as_str()) => Some(name.clone()),
                    _ => None,
                });
        if let Some(unknown) = unknown {
            return Err(AlgebraError::UnknownName {
                element: self.graph.element(element).name.clone(),
                name: unknown,
            });
        }
        Ok(renamed)
    }

    /// The integrals requested or read by signals, at the end of the set.
    fn auxiliary_equations(&mut self) {
        for (object, of) in std::mem::take(&mut self.pending) {
            let integrand = self.var_expr(of);
            let setter = self.setter_of(of);
            let element = self.graph.element(setter).name.clone();
            self.equations.push(Equation {
                object,
                kind: EquationKind::Auxiliary,
                element,
                label: "auxiliary".to_string(),
                form: Form::Integral { coefficient: None },
                rhs: integrand,
            });
        }
    }

    /// The element that sets power variable `of` (through its setting bond).
    fn setter_of(&self, of: VariableId) -> ElementId {
        let (slot, _) = self.classes.members[of.index()];
        variables::setter(self.graph, self.strokes, self.setting[of.index()], slot)
    }

    /// Check that no variable takes a parameter's or input's name (a source whose law is just
    /// that name, `SP = SP`, is the one exception), and assemble the set.
    fn finish(self) -> Result<EquationSet, AlgebraError> {
        let graph = self.graph;
        let external = |n: &str| {
            graph.parameters().contains_key(n)
                || graph.inputs().contains_key(n)
                || graph.derived_parameters().iter().any(|d| d.name == n)
        };
        let identity_sources: HashSet<VariableId> = self
            .equations
            .iter()
            .filter(|e| {
                e.kind == EquationKind::Source
                    && self.pool.var_name(e.rhs)
                        == Some(self.variables[e.object.index()].name.as_str())
            })
            .map(|e| e.object)
            .collect();
        for (i, v) in self.variables.iter().enumerate() {
            let identity_source = identity_sources.contains(&VariableId(i as u32));
            let clash =
                (external(&v.name) && !identity_source) || v.aliases.iter().any(|a| external(a));
            if clash {
                return Err(AlgebraError::VariableShadowsParameter {
                    name: v.name.clone(),
                    bonds: v.bonds.join(", "),
                });
            }
        }
        Ok(EquationSet {
            pool: self.pool,
            variables: self.variables,
            equations: self.equations,
            parameters: graph
                .parameters()
                .values()
                .map(|p| ParameterValue {
                    name: p.name.clone(),
                    value: p.value,
                    unit: p.unit.clone(),
                    dimension: p.dimension,
                })
                .collect(),
            input_dimensions: graph
                .inputs()
                .values()
                .map(|i| (i.name.clone(), i.dimension))
                .collect(),
            inputs: graph
                .inputs()
                .values()
                .map(|i| Definition {
                    name: i.name.clone(),
                    value: i.value,
                })
                .collect(),
            prelude: graph
                .derived_parameters()
                .iter()
                .map(|d| Definition {
                    name: d.name.clone(),
                    value: d.value,
                })
                .collect(),
            graph_power_variables: graph.distinct_power_variables(),
            // The graph's pool is the prefix of this one, so the values' ids stay valid.
            initial_values: graph.initial_values().values().cloned().collect(),
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::fixtures::{self, Fixture};
    use graph::{Law, RPreference};

    /// SCAP (the causality crate) reproduces the book's strokes on every Chapter 5 example,
    /// so the public `derive` gives the same set as the book's strokes do.
    #[test]
    fn scap_gives_the_books_strokes_and_the_same_equations() {
        let cases = [
            ("7.1", fixtures::inertia_load(), 4),
            ("7.2", fixtures::detailed_cylinder(), 10),
            ("7.3", fixtures::induction_motor(), 12),
            ("7.4", fixtures::cylinder_load(), 8),
            ("7.5", fixtures::valve_cylinder_load(), 10),
        ];
        for (section, mut f, count) in cases {
            if section == "7.3" {
                // The book's slip decision, T = R(Δω) (§5.4.5 step 5).
                let rw = f.graph.element_by_name("Rw").unwrap();
                f.graph.element_mut(rw).unwrap().preference = Some(RPreference::Resistance);
            }
            let causal = causality::assign(&f.graph);
            assert!(causal.is_valid(), "{section}: {}", causal.report());
            let book = f.strokes();
            for (b, bond) in f.graph.bonds() {
                assert_eq!(
                    causal.stroke(b),
                    Some(book.end(b)),
                    "{section}: bond {}",
                    bond.name
                );
            }
            let set = derive(&f.graph, &causal).unwrap();
            assert_eq!(set.to_string(), f.derive().to_string(), "{section}");
            let check = set.check().unwrap();
            assert_eq!(check.power_variables, count, "{section}");
            assert_eq!(check.power_equations, count, "{section}");
            assert_eq!(
                check.graph_power_variables,
                f.graph.distinct_power_variables()
            );
        }
    }

    #[test]
    fn variables_keep_user_names_and_list_aliases() {
        let set = fixtures::valve_cylinder_load().derive();
        let names: Vec<&str> = set.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "SP", "Qs", "dPv", "Pa", "Qc", "Qa", "Fa", "Xm_dot", "Ff", "Fm"
            ]
        );
        let qs = &set.variables[1];
        assert_eq!(qs.kind, VariableKind::Flow);
        assert_eq!(qs.bonds, ["b1", "b2", "b3"]);
        assert!(qs.aliases.is_empty());
    }

    /// A class named on one bond only takes that name; the default names are aliases, and a
    /// law may use either.
    #[test]
    fn default_names_are_aliases_of_the_users_name() {
        let mut f = Fixture::new();
        f.param("R", 2.0).param("C", 1e-3).input("Q", "1");
        f.law("S", ElementKind::FlowSource, Law::Source, "Q")
            .el("J", ElementKind::ZeroJunction)
            .law("R1", ElementKind::Resistor, Law::FlowOfEffort, "e_b2/R")
            .law("C1", ElementKind::Capacitor, Law::Capacitance, "C");
        f.bond("b1", "S", "J", "e_b1", "Q", "S")
            .bond("b2", "J", "R1", "e_b2", "f_b2", "R1")
            .bond("b3", "J", "C1", "P", "f_b3", "J");
        let set = f.derive();
        let p = &set.variables[set.variable_by_name("P").unwrap().index()];
        assert_eq!(p.aliases, ["e_b1", "e_b2"]);
        let text = set.to_string();
        assert!(text.contains("R1:           f_b2 = P/R\n"), "{text}");
        assert!(text.contains("P = 1/C ∫ f_b3 dt + P(0)"), "{text}");
    }

    /// `Ff = Kf*v` written for the other causality is inverted (`v = Ff/Kf`).
    #[test]
    fn linear_laws_are_inverted_for_the_causality() {
        let mut f = Fixture::new();
        f.param("Kf", 2.0).input("F", "1");
        f.law("S", ElementKind::EffortSource, Law::Source, "F").law(
            "Rf",
            ElementKind::Resistor,
            Law::EffortOfFlow,
            "Kf*v + F0",
        );
        f.param("F0", 0.5);
        f.bond("b1", "S", "Rf", "F", "v", "Rf");
        let text = f.derive().to_string();
        assert!(text.contains("Rf:       v = (F - F0)/Kf\n"), "{text}");
    }

    fn error_of(f: &Fixture) -> String {
        derive_from_strokes(&f.graph, &f.strokes(), &DeriveConfig::default())
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn errors_name_the_element_or_bond() {
        let mut f = fixtures::cylinder_load();
        let im = f.graph.element_by_name("Im").unwrap();
        f.graph.element_mut(im).unwrap().law = None;
        assert_eq!(
            error_of(&f),
            "I `Im` has no law; it needs an inertance or a flow = φ(momentum) law"
        );

        let mut f = fixtures::cylinder_load();
        let rf = f.graph.element_by_name("Rf").unwrap();
        let e = f.graph.exprs.parse("Kf*Xm_dot*mu").unwrap();
        f.graph.element_mut(rf).unwrap().law = Some(Law::EffortOfFlow(e));
        assert_eq!(
            error_of(&f),
            "the law of `Rf` uses `mu`, which is not a variable, parameter, input or signal"
        );

        let mut f = fixtures::cylinder_load();
        let tf = f.graph.element_by_name("TF").unwrap();
        f.graph.element_mut(tf).unwrap().law = None;
        assert_eq!(error_of(&f), "TF `TF` has no law; it needs a modulus");

        let mut f = fixtures::inertia_load();
        f.param("Fm", 1.0);
        assert_eq!(
            error_of(&f),
            "power variable `Fm` (bonds b3) has the name of a parameter or input"
        );

        let mut f = Fixture::new();
        f.param("k", 1.0).input("u", "1");
        f.law("S", ElementKind::EffortSource, Law::Source, "u")
            .el("J", ElementKind::OneJunction)
            .law("R1", ElementKind::Resistor, Law::EffortOfFlow, "k*x")
            .law("R2", ElementKind::Resistor, Law::EffortOfFlow, "k*y");
        f.bond("b1", "S", "J", "u", "x", "J")
            .bond("b2", "J", "R1", "e2", "x", "J")
            .bond("b3", "J", "R2", "e3", "y", "J");
        assert_eq!(
            error_of(&f),
            "1 `J`: a 1-junction takes exactly one bond without a stroke at it, found 0"
        );
    }

    #[test]
    fn a_source_against_its_causality_is_a_conflict() {
        let mut f = Fixture::new();
        f.input("u", "1").param("R", 1.0);
        f.law("S", ElementKind::EffortSource, Law::Source, "u").law(
            "R1",
            ElementKind::Resistor,
            Law::EffortOfFlow,
            "R*q",
        );
        f.bond("b1", "S", "R1", "u", "q", "S");
        assert_eq!(
            error_of(&f),
            "Se `S`: an effort source imposes its effort, so the stroke of bond `b1` must be at the far end"
        );
    }

    #[test]
    fn conflicted_or_incomplete_causality_is_refused() {
        let mut g = BondGraph::new();
        g.add_element(graph::Element::new("S1", ElementKind::EffortSource))
            .unwrap();
        g.add_element(graph::Element::new("J", ElementKind::ZeroJunction))
            .unwrap();
        g.add_element(graph::Element::new("S2", ElementKind::EffortSource))
            .unwrap();
        g.connect("S1", "J").unwrap();
        g.connect("J", "S2").unwrap();
        let causal = causality::assign(&g);
        let err = derive(&g, &causal).unwrap_err();
        assert!(
            matches!(err, AlgebraError::ConflictedCausality { .. }),
            "{err}"
        );
        let f = fixtures::inertia_load();
        let err = Strokes::from_fn(&f.graph, |_| None).unwrap_err();
        assert_eq!(
            err.to_string(),
            "bond `b1` has no causal stroke; assign causality first"
        );
    }

    #[test]
    fn position_requests_name_an_i_element() {
        let f = fixtures::cylinder_load();
        let config = DeriveConfig {
            positions: vec![PositionRequest {
                element: "Ca".into(),
                name: "x".into(),
            }],
        };
        let err = derive_from_strokes(&f.graph, &f.strokes(), &config).unwrap_err();
        assert_eq!(err.to_string(), "no I element `Ca`");
    }

    #[test]
    fn equation_set_serde_round_trip() {
        let set = fixtures::valve_cylinder_load().derive();
        let json = serde_json::to_string(&set).unwrap();
        let back: EquationSet = serde_json::from_str(&json).unwrap();
        assert_eq!(back.to_string(), set.to_string());
        assert_eq!(serde_json::to_string(&back).unwrap(), json);
    }
}
