//! The bond graph itself: elements, power bonds, signals, parameters and inputs.

use crate::bond::{Bond, BondEnd, BondId, ElementId, Signal, SignalSource};
use crate::element::{Element, ElementKind};
use crate::error::{GraphError, ValidationErrors};
use expr::ExprPool;
use expr::units::Dimension;
use petgraph::Direction;
use petgraph::stable_graph::StableGraph;
use petgraph::visit::EdgeRef;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};

/// A named parameter with its value in SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// The name laws use (`SP`, `Ca`, `Kf`).
    pub name: String,
    /// The value in SI units (the default; sweeps override it at run time).
    pub value: f64,
    /// The SI dimension of the value.
    pub dimension: Dimension,
    /// The unit the user wrote the value in (`MPa`), kept for reports.
    pub unit: String,
    /// A free description.
    pub description: Option<String>,
}

/// A derived parameter: an expression of other parameters (`Ca = V0/B`, `K = Cd*w*sqrt(2/rho)`),
/// computed once per parameter set in the compiled parameter prelude, never per RHS call.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DerivedParameter {
    /// The name laws use.
    pub name: String,
    /// The defining expression, over parameters and earlier derived parameters.
    pub value: expr::ExprId,
    /// A free description.
    pub description: Option<String>,
}

/// A named input: a function of time `t` (step, ramp, sine, table), in SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Input {
    /// The name laws use (`Xv`).
    pub name: String,
    /// The value as an expression of `t` in the graph's pool, in SI units.
    pub value: expr::ExprId,
    /// The SI dimension of the value.
    pub dimension: Dimension,
    /// A free description.
    pub description: Option<String>,
}

/// The initial value of a state (`init Pa = Ps/2` in a model file): an expression of parameters,
/// derived parameters and numbers, in SI units.
///
/// The graph does not know which variables become states (causality decides); `algebra::reduce`
/// checks that `name` is one and that the value has its dimension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InitialValue {
    /// The state it starts: the effort of a C (`Pa`), the flow of an I (`Xm_dot`), the
    /// `q_<C>` or `p_<I>` of a nonlinear C or I, or an auxiliary displacement or momentum
    /// (`Xm`, from `signal Xm = displacement of b6 -> Ca`).
    pub name: String,
    /// The value, an expression in the graph's pool over parameters, derived parameters and
    /// numbers only (SI).
    pub value: expr::ExprId,
    /// The dimension the value was written in when it is a quantity with a unit (`7 MPa`);
    /// `None` for an expression, whose dimension follows from its parameters, and for a plain
    /// number, which is taken in SI units of the state.
    #[serde(default)]
    pub dimension: Option<Dimension>,
    /// A free description.
    #[serde(default)]
    pub description: Option<String>,
}

/// A power bond graph on a petgraph [`StableGraph`]: elements are nodes, power bonds are
/// directed edges in the power direction (the half-arrow at the target).
///
/// **Indices are stable**: [`ElementId`] and [`BondId`] stay valid as other elements and
/// bonds are added; nothing in this crate removes elements. Iteration over elements and bonds
/// is in index order, which is insertion order, so every printed form is deterministic.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(from = "BondGraphData", into = "BondGraphData")]
pub struct BondGraph {
    graph: StableGraph<Element, Bond>,
    signals: Vec<Signal>,
    parameters: BTreeMap<String, Parameter>,
    derived: Vec<DerivedParameter>,
    inputs: BTreeMap<String, Input>,
    initial_values: BTreeMap<String, InitialValue>,
    /// The expressions of every law, parameter, input and initial value.
    pub exprs: ExprPool,
    element_names: HashMap<String, ElementId>,
    bond_names: HashMap<String, BondId>,
}

/// The serialised form of a [`BondGraph`]: the name indexes are rebuilt on load.
#[derive(Serialize, Deserialize)]
struct BondGraphData {
    graph: StableGraph<Element, Bond>,
    signals: Vec<Signal>,
    parameters: BTreeMap<String, Parameter>,
    #[serde(default)]
    derived: Vec<DerivedParameter>,
    inputs: BTreeMap<String, Input>,
    #[serde(default)]
    initial_values: BTreeMap<String, InitialValue>,
    exprs: ExprPool,
}

impl From<BondGraphData> for BondGraph {
    fn from(data: BondGraphData) -> Self {
        let element_names = data
            .graph
            .node_indices()
            .map(|id| (data.graph[id].name.clone(), id))
            .collect();
        let bond_names = data
            .graph
            .edge_indices()
            .map(|id| (data.graph[id].name.clone(), id))
            .collect();
        BondGraph {
            graph: data.graph,
            signals: data.signals,
            parameters: data.parameters,
            derived: data.derived,
            inputs: data.inputs,
            initial_values: data.initial_values,
            exprs: data.exprs,
            element_names,
            bond_names,
        }
    }
}

impl From<BondGraph> for BondGraphData {
    fn from(g: BondGraph) -> Self {
        BondGraphData {
            graph: g.graph,
            signals: g.signals,
            parameters: g.parameters,
            derived: g.derived,
            inputs: g.inputs,
            initial_values: g.initial_values,
            exprs: g.exprs,
        }
    }
}

impl BondGraph {
    /// An empty bond graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add an element; its name must be new.
    pub fn add_element(&mut self, element: Element) -> Result<ElementId, GraphError> {
        if self.element_names.contains_key(&element.name) {
            return Err(GraphError::DuplicateElement { name: element.name });
        }
        let name = element.name.clone();
        let id = self.graph.add_node(element);
        self.element_names.insert(name, id);
        Ok(id)
    }

    /// Add a power bond from `from` to `to` (the power direction); its name must be new.
    pub fn add_bond(
        &mut self,
        from: ElementId,
        to: ElementId,
        bond: Bond,
    ) -> Result<BondId, GraphError> {
        for end in [from, to] {
            if !self.graph.contains_node(end) {
                return Err(GraphError::UnknownElement {
                    name: format!("#{}", end.index()),
                });
            }
        }
        if from == to {
            return Err(GraphError::SelfBond {
                bond: bond.name,
                element: self.graph[from].name.clone(),
            });
        }
        if self.bond_names.contains_key(&bond.name) {
            return Err(GraphError::DuplicateBond { name: bond.name });
        }
        let name = bond.name.clone();
        let id = self.graph.add_edge(from, to, bond);
        self.bond_names.insert(name, id);
        Ok(id)
    }

    /// Add a bond between two elements named `from` and `to`, named `b<n>` (n = bond count + 1)
    /// with default variable names.
    pub fn connect(&mut self, from: &str, to: &str) -> Result<BondId, GraphError> {
        let from = self.require_element(from)?;
        let to = self.require_element(to)?;
        let name = format!("b{}", self.graph.edge_count() + 1);
        self.add_bond(from, to, Bond::named(name))
    }

    /// Add a signal (activated bond). Validation checks that its target can be modulated.
    pub fn add_signal(&mut self, signal: Signal) -> Result<(), GraphError> {
        if !self.graph.contains_node(signal.target) {
            return Err(GraphError::UnknownElement {
                name: format!("#{}", signal.target.index()),
            });
        }
        match signal.source {
            SignalSource::Effort(b)
            | SignalSource::Flow(b)
            | SignalSource::Displacement(b)
            | SignalSource::Momentum(b) => {
                if self.graph.edge_weight(b).is_none() {
                    return Err(GraphError::UnknownBond {
                        name: format!("#{}", b.index()),
                    });
                }
            }
            SignalSource::Junction(e) => {
                if !self.graph.contains_node(e) {
                    return Err(GraphError::UnknownElement {
                        name: format!("#{}", e.index()),
                    });
                }
            }
        }
        if self
            .signals
            .iter()
            .any(|s| s.target == signal.target && s.name == signal.name)
        {
            return Err(GraphError::DuplicateSignal {
                element: self.graph[signal.target].name.clone(),
                name: signal.name,
            });
        }
        self.signals.push(signal);
        Ok(())
    }

    /// Add a parameter; parameter and input names share one namespace.
    pub fn add_parameter(&mut self, parameter: Parameter) -> Result<(), GraphError> {
        if self.is_name_taken(&parameter.name) {
            return Err(GraphError::DuplicateParameter {
                name: parameter.name,
            });
        }
        self.parameters.insert(parameter.name.clone(), parameter);
        Ok(())
    }

    /// Add a derived parameter (after the parameters it reads); names share one namespace
    /// with parameters and inputs.
    pub fn add_derived_parameter(&mut self, derived: DerivedParameter) -> Result<(), GraphError> {
        if self.is_name_taken(&derived.name) {
            return Err(GraphError::DuplicateParameter { name: derived.name });
        }
        self.derived.push(derived);
        Ok(())
    }

    fn is_name_taken(&self, name: &str) -> bool {
        self.parameters.contains_key(name)
            || self.inputs.contains_key(name)
            || self.derived.iter().any(|d| d.name == name)
    }

    /// Add an input; parameter and input names share one namespace.
    pub fn add_input(&mut self, input: Input) -> Result<(), GraphError> {
        if self.is_name_taken(&input.name) {
            return Err(GraphError::DuplicateParameter { name: input.name });
        }
        self.inputs.insert(input.name.clone(), input);
        Ok(())
    }

    /// Add the initial value of a state; a state has at most one. Whether `name` is a state is
    /// not known here (causality decides): `algebra::reduce` checks it.
    pub fn add_initial_value(&mut self, initial: InitialValue) -> Result<(), GraphError> {
        if self.initial_values.contains_key(&initial.name) {
            return Err(GraphError::DuplicateInitialValue { name: initial.name });
        }
        self.initial_values.insert(initial.name.clone(), initial);
        Ok(())
    }

    /// The element with this id.
    ///
    /// # Panics
    /// If `id` is not an element of this graph; ids come from this graph. See
    /// [`BondGraph::try_element`].
    pub fn element(&self, id: ElementId) -> &Element {
        &self.graph[id]
    }

    /// The element with this id, if it exists.
    pub fn try_element(&self, id: ElementId) -> Option<&Element> {
        self.graph.node_weight(id)
    }

    /// The element with this id, mutably (to set a law or description after building).
    pub fn element_mut(&mut self, id: ElementId) -> Option<&mut Element> {
        self.graph.node_weight_mut(id)
    }

    /// The bond with this id.
    ///
    /// # Panics
    /// If `id` is not a bond of this graph. See [`BondGraph::try_bond`].
    pub fn bond(&self, id: BondId) -> &Bond {
        &self.graph[id]
    }

    /// The bond with this id, if it exists.
    pub fn try_bond(&self, id: BondId) -> Option<&Bond> {
        self.graph.edge_weight(id)
    }

    /// The two ends of a bond: `(from, to)` in the power direction.
    ///
    /// # Panics
    /// If `id` is not a bond of this graph.
    pub fn ends(&self, id: BondId) -> (ElementId, ElementId) {
        self.graph
            .edge_endpoints(id)
            .expect("bond ids come from this graph")
    }

    /// The element at one end of a bond.
    pub fn element_at(&self, id: BondId, end: BondEnd) -> ElementId {
        let (from, to) = self.ends(id);
        match end {
            BondEnd::From => from,
            BondEnd::To => to,
        }
    }

    /// The bonds of an element in ascending id order, with the end of each bond the element
    /// sits at (`To` means the half-arrow points at the element).
    pub fn bonds_at(&self, element: ElementId) -> Vec<(BondId, BondEnd)> {
        let mut bonds: Vec<(BondId, BondEnd)> = self
            .graph
            .edges_directed(element, Direction::Outgoing)
            .map(|e| (e.id(), BondEnd::From))
            .chain(
                self.graph
                    .edges_directed(element, Direction::Incoming)
                    .map(|e| (e.id(), BondEnd::To)),
            )
            .collect();
        bonds.sort_unstable();
        bonds
    }

    /// How many power bonds meet at an element.
    pub fn degree(&self, element: ElementId) -> usize {
        self.graph
            .edges_directed(element, Direction::Outgoing)
            .count()
            + self
                .graph
                .edges_directed(element, Direction::Incoming)
                .count()
    }

    /// Every element in index (insertion) order.
    pub fn elements(&self) -> impl Iterator<Item = (ElementId, &Element)> + '_ {
        self.graph.node_indices().map(|id| (id, &self.graph[id]))
    }

    /// Every bond in index (insertion) order.
    pub fn bonds(&self) -> impl Iterator<Item = (BondId, &Bond)> + '_ {
        self.graph.edge_indices().map(|id| (id, &self.graph[id]))
    }

    /// Number of elements.
    pub fn element_count(&self) -> usize {
        self.graph.node_count()
    }

    /// Number of power bonds.
    pub fn bond_count(&self) -> usize {
        self.graph.edge_count()
    }

    /// The element with this name.
    pub fn element_by_name(&self, name: &str) -> Option<ElementId> {
        self.element_names.get(name).copied()
    }

    /// The bond with this name.
    pub fn bond_by_name(&self, name: &str) -> Option<BondId> {
        self.bond_names.get(name).copied()
    }

    fn require_element(&self, name: &str) -> Result<ElementId, GraphError> {
        self.element_by_name(name)
            .ok_or_else(|| GraphError::UnknownElement {
                name: name.to_string(),
            })
    }

    /// Every signal, in the order added.
    pub fn signals(&self) -> &[Signal] {
        &self.signals
    }

    /// The signals modulating one element.
    pub fn signals_into(&self, element: ElementId) -> impl Iterator<Item = &Signal> + '_ {
        self.signals.iter().filter(move |s| s.target == element)
    }

    /// Parameters by name.
    pub fn parameters(&self) -> &BTreeMap<String, Parameter> {
        &self.parameters
    }

    /// Derived parameters, in definition order (each reads only earlier ones).
    pub fn derived_parameters(&self) -> &[DerivedParameter] {
        &self.derived
    }

    /// Inputs by name.
    pub fn inputs(&self) -> &BTreeMap<String, Input> {
        &self.inputs
    }

    /// Initial values by state name (the states without one start at 0).
    pub fn initial_values(&self) -> &BTreeMap<String, InitialValue> {
        &self.initial_values
    }

    /// The underlying petgraph graph, read-only, for graph algorithms.
    pub fn petgraph(&self) -> &StableGraph<Element, Bond> {
        &self.graph
    }

    /// The number of distinct power variables once junctions share their common variable:
    /// `2·bonds − Σ over junctions of (degree − 1)` (book §5.5, seed §9.1).
    pub fn distinct_power_variables(&self) -> usize {
        let shared: usize = self
            .elements()
            .filter(|(_, e)| e.kind.is_junction())
            .map(|(id, _)| self.degree(id).saturating_sub(1))
            .sum();
        (2 * self.bond_count()).saturating_sub(shared)
    }

    /// Check the structure: port counts, TF/GY direction, signals into modulable elements,
    /// laws that fit their elements. Every problem is collected, in element order.
    pub fn validate(&self) -> Result<(), ValidationErrors> {
        let mut errors = Vec::new();
        for (id, element) in self.elements() {
            self.validate_element(id, element, &mut errors);
        }
        for signal in &self.signals {
            self.validate_signal(signal, &mut errors);
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(ValidationErrors(errors))
        }
    }

    fn validate_element(&self, id: ElementId, element: &Element, errors: &mut Vec<GraphError>) {
        let symbol = element.symbol().to_string();
        let degree = self.degree(id);
        let ports = element.kind.ports();
        if !ports.admits(degree) {
            errors.push(GraphError::WrongPortCount {
                element: element.name.clone(),
                symbol: symbol.clone(),
                expected: ports,
                found: degree,
            });
        } else if element.kind.is_two_port() {
            let inward = self.graph.edges_directed(id, Direction::Incoming).count();
            let outward = degree - inward;
            if inward != 1 {
                errors.push(GraphError::TwoPortDirection {
                    element: element.name.clone(),
                    symbol: symbol.clone(),
                    inward,
                    outward,
                });
            }
        }
        if let Some(law) = element.law
            && !law.fits(element.kind)
        {
            errors.push(GraphError::LawDoesNotFit {
                element: element.name.clone(),
                symbol: symbol.clone(),
                form: law.form().to_string(),
            });
        }
        if element.preference.is_some() && element.kind != ElementKind::Resistor {
            errors.push(GraphError::PreferenceOnNonResistor {
                element: element.name.clone(),
                symbol,
            });
        }
    }

    fn validate_signal(&self, signal: &Signal, errors: &mut Vec<GraphError>) {
        let target = &self.graph[signal.target];
        let hint = if !target.kind.can_be_modulated() {
            Some(String::from(
                "; a junction's law is fixed (feed the signal to an element on it)",
            ))
        } else if target.kind.is_two_port() && !target.modulated {
            Some(format!(
                "; declare it M{} to modulate its modulus",
                target.kind.symbol(false)
            ))
        } else {
            None
        };
        if let Some(hint) = hint {
            errors.push(GraphError::CannotBeModulated {
                signal: signal.name.clone(),
                element: target.name.clone(),
                symbol: target.symbol().to_string(),
                hint,
            });
        }
        if let SignalSource::Junction(source) = signal.source
            && !self.graph[source].kind.is_junction()
        {
            errors.push(GraphError::SignalFromNonJunction {
                signal: signal.name.clone(),
                element: self.graph[source].name.clone(),
            });
        }
    }
}
