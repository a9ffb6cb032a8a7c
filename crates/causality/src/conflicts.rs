//! Conflicts and causal paths: turning SCAP's recorded bases into model-term explanations.

use crate::causal_graph::{Basis, Choice};
use crate::report::{Conflict, ConflictKind, Rule};
use crate::scap::{Origin, Scap, Step, bond_id, id};
use crate::topology::NONE;
use graph::ElementKind;

/// Causal paths in a report are cut after this many bonds, the cut origin printed as `…`,
/// so a report on a huge graph stays small.
pub const MAX_PATH_BONDS: usize = 64;

/// The printed form of a cut path's origin.
const CUT: &str = "…";

impl Scap<'_> {
    /// An element's name (`#i` for an id that is not in the graph, which cannot happen for
    /// ids SCAP took from the graph).
    pub(crate) fn element_name(&self, element: u32) -> &str {
        self.graph
            .try_element(id(element))
            .map_or("#?", |e| e.name.as_str())
    }

    /// A bond's name.
    pub(crate) fn bond_name(&self, bond: u32) -> &str {
        self.graph
            .try_bond(bond_id(bond))
            .map_or("#?", |b| b.name.as_str())
    }

    /// The name of the element (or arbitrary bond) whose decision fixed `bond`.
    pub(crate) fn origin_name(&self, bond: u32) -> String {
        let decision = self.decision_of[bond as usize];
        match self.decisions.get(decision as usize).map(|d| d.origin) {
            Some(Origin::Element(e)) => self.element_name(e).to_string(),
            Some(Origin::Bond(b)) => self.bond_name(b).to_string(),
            None => String::new(),
        }
    }

    /// The causal path that fixed `bond`, ending at `target` (one of its ends): alternating
    /// element, bond, element, …, from the decision's element to `target`.
    pub(crate) fn path_to(&self, bond: u32, target: u32) -> Vec<String> {
        let mut reversed = vec![self.element_name(target).to_string()];
        let mut current = bond;
        let mut next_element = target;
        for _ in 0..MAX_PATH_BONDS {
            reversed.push(self.bond_name(current).to_string());
            let origin = match self.basis[current as usize] {
                Some(Basis::Propagated { through, from_bond }) => {
                    let through = crate::topology::index(through.index());
                    reversed.push(self.element_name(through).to_string());
                    next_element = through;
                    current = crate::topology::index(from_bond.index());
                    continue;
                }
                Some(
                    Basis::Source(x)
                    | Basis::Storage(x)
                    | Basis::Preferred(x)
                    | Basis::Arbitrary(Choice::Resistor(x)),
                ) => crate::topology::index(x.index()),
                Some(Basis::Arbitrary(Choice::Bond(_))) | None => {
                    self.topo.other_end(current, next_element)
                }
            };
            reversed.push(self.element_name(origin).to_string());
            reversed.reverse();
            return reversed;
        }
        reversed.push(CUT.to_string());
        reversed.reverse();
        reversed
    }

    /// Two causal paths meeting at `element`: the earlier one forward to it, then the later
    /// one back from it to its own decision.
    fn meeting_path(&self, earlier: u32, later: u32, element: u32) -> Vec<String> {
        let mut path = self.path_to(earlier, element);
        let mut back = self.path_to(later, element);
        back.reverse();
        path.extend(back.into_iter().skip(1));
        path
    }

    /// The conflict kind for a broken junction, TF or GY rule: the step being propagated.
    fn kind_for_step(&self) -> ConflictKind {
        match self.current_step() {
            Step::Sources => ConflictKind::Source,
            Step::Storage => ConflictKind::Storage,
            Step::PreferredResistors | Step::FreeResistors => ConflictKind::Resistor,
            Step::FreeBonds => ConflictKind::Bond,
        }
    }

    /// A source's bond was stroked against the source's causality.
    pub(crate) fn source_conflict(&mut self, source: u32, bond: u32) {
        let name = self.element_name(source);
        let origin = self.origin_name(bond);
        let what = match self.topo.kind(source) {
            Some(ElementKind::FlowSource) => "flow source",
            _ => "effort source",
        };
        let variable = match self.topo.kind(source) {
            Some(ElementKind::FlowSource) => "flow",
            _ => "effort",
        };
        let message = format!(
            "{what} `{name}` cannot impose its {variable} on bond `{}`: the decision of `{origin}` already fixes it",
            self.bond_name(bond)
        );
        let conflict = Conflict {
            kind: ConflictKind::Source,
            rule: Rule::SourceCausality,
            element: name.to_string(),
            bond: Some(self.bond_name(bond).to_string()),
            origin: Some(origin),
            path: self.path_to(bond, source),
            message,
        };
        self.conflicts.push(conflict);
    }

    /// A junction's rule broke when `bond` was stroked: a second setter (`over`), or none
    /// left at all.
    pub(crate) fn junction_conflict(&mut self, junction: u32, bond: u32, over: bool) {
        let zero = self.topo.kind(junction) == Some(ElementKind::ZeroJunction);
        let (rule, symbol, variable) = if zero {
            (Rule::ZeroJunction, "0", "effort")
        } else {
            (Rule::OneJunction, "1", "flow")
        };
        let name = self.element_name(junction);
        let bond_name = self.bond_name(bond);
        let origin = self.origin_name(bond);
        let earlier = self.first_setter[junction as usize];
        let (message, path) = if over && earlier != NONE {
            let message = format!(
                "{symbol}-junction `{name}` has two bonds setting its {variable}: `{}` (from `{}`) and `{bond_name}` (from `{origin}`)",
                self.bond_name(earlier),
                self.origin_name(earlier),
            );
            (message, self.meeting_path(earlier, bond, junction))
        } else {
            let message = format!(
                "no bond sets the {variable} of {symbol}-junction `{name}` once `{bond_name}` is stroked (from `{origin}`)"
            );
            (message, self.path_to(bond, junction))
        };
        let conflict = Conflict {
            kind: self.kind_for_step(),
            rule,
            element: name.to_string(),
            bond: Some(bond_name.to_string()),
            origin: Some(origin),
            path,
            message,
        };
        self.conflicts.push(conflict);
    }

    /// A TF or GY rule broke when `bond` was stroked; `other` is its other bond.
    pub(crate) fn two_port_conflict(&mut self, element: u32, bond: u32, other: u32, n_at: usize) {
        let transformer = self.topo.kind(element) == Some(ElementKind::Transformer);
        let (rule, symbol, needs) = if transformer {
            (Rule::Transformer, "TF", "exactly one")
        } else {
            (Rule::Gyrator, "GY", "zero or two")
        };
        let name = self.element_name(element);
        let origin = self.origin_name(bond);
        let message = format!(
            "{symbol} `{name}` has {n_at} strokes at it and needs {needs}: `{}` (from `{}`) and `{}` (from `{origin}`)",
            self.bond_name(other),
            self.origin_name(other),
            self.bond_name(bond),
        );
        let conflict = Conflict {
            kind: self.kind_for_step(),
            rule,
            element: name.to_string(),
            bond: Some(self.bond_name(bond).to_string()),
            origin: Some(origin),
            path: self.meeting_path(other, bond, element),
            message,
        };
        self.conflicts.push(conflict);
    }

    /// Elements with the wrong number of bonds: reported first, in name order.
    pub(crate) fn check_port_counts(&mut self) {
        for k in 0..self.topo.element_order.len() {
            let e = self.topo.element_order[k];
            let Some(element) = self.graph.try_element(id(e)) else {
                continue;
            };
            let ports = element.kind.ports();
            let found = self.topo.degree(e) as usize;
            if ports.admits(found) {
                continue;
            }
            let message = format!(
                "{} `{}` takes {ports}, found {found}; causality around it is not meaningful",
                element.symbol(),
                element.name
            );
            self.conflicts.push(Conflict {
                kind: ConflictKind::Structure,
                rule: Rule::PortCount,
                element: element.name.clone(),
                bond: None,
                origin: None,
                path: Vec::new(),
                message,
            });
        }
    }
}
