//! Lumping suggestions: storage elements that share one power variable and so cannot all be
//! states (book §7.10.2, Fig. 7.20c: adjacent C's on one 0-junction "must be lumped").
//!
//! C's on one 0-junction share its effort (one pressure), and I's on one 1-junction share its
//! flow (one velocity): whichever SCAP takes first integrates, and the others are forced into
//! derivative causality. The remedy is one C whose capacitance is the sum (one I whose
//! inertance is the sum). This reads the report and the graph; it changes neither.

use crate::report::{CausalityReport, StorageKind};
use graph::{BondGraph, ElementKind};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Storage elements of one kind on one junction, at least one of them in derivative causality,
/// that should be lumped into one element.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Lumping {
    /// C (on a 0-junction) or I (on a 1-junction).
    pub kind: StorageKind,
    /// The junction they share.
    pub junction: String,
    /// Every element of that kind on the junction, in element index order.
    pub elements: Vec<String>,
    /// Those of them in derivative causality.
    pub derivative: Vec<String>,
}

/// Every [`Lumping`] the causality calls for, in the order of the junctions' indices.
pub fn lumping_suggestions(graph: &BondGraph, report: &CausalityReport) -> Vec<Lumping> {
    let mut found: Vec<Lumping> = Vec::new();
    for (junction_id, junction) in graph.elements() {
        let (kind, storage) = match junction.kind {
            ElementKind::ZeroJunction => (StorageKind::C, ElementKind::Capacitor),
            ElementKind::OneJunction => (StorageKind::I, ElementKind::Inertia),
            _ => continue,
        };
        let mut elements = Vec::new();
        for (bond, _) in graph.bonds_at(junction_id) {
            let (from, to) = graph.ends(bond);
            let other = if from == junction_id { to } else { from };
            let element = graph.element(other);
            if element.kind == storage && !elements.contains(&element.name) {
                elements.push(element.name.clone());
            }
        }
        if elements.len() < 2 {
            continue;
        }
        let derivative: Vec<String> = elements
            .iter()
            .filter(|name| {
                report
                    .storage_element(name)
                    .is_some_and(|s| !s.is_integral())
            })
            .cloned()
            .collect();
        if derivative.is_empty() {
            continue;
        }
        found.push(Lumping {
            kind,
            junction: junction.name.clone(),
            elements,
            derivative,
        });
    }
    found
}

impl fmt::Display for Lumping {
    /// `lump `Ca` and `Cb` on 0-junction J0 into one C whose capacitance is the sum of theirs: …`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (junction, shared, law, coefficient) = match self.kind {
            StorageKind::C => ("0-junction", "effort", "C", "capacitance"),
            StorageKind::I => ("1-junction", "flow", "I", "inertance"),
        };
        write!(
            f,
            "lump {} on {junction} `{}` into one {law} whose {coefficient} is the sum of theirs: they share its {shared}, so {} {} in derivative causality",
            and_list(&self.elements),
            self.junction,
            and_list(&self.derivative),
            if self.derivative.len() == 1 {
                "is"
            } else {
                "are"
            },
        )
    }
}

/// "a", "a and b", "a, b and c", each in backticks.
fn and_list(names: &[String]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("`{n}`")).collect();
    match quoted.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, init)) => format!("{} and {last}", init.join(", ")),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use graph::Element;

    #[test]
    fn two_cs_on_one_zero_junction_are_lumped_and_one_is_not() {
        let mut g = BondGraph::new();
        for (name, kind) in [
            ("S", ElementKind::FlowSource),
            ("J0", ElementKind::ZeroJunction),
            ("Ca", ElementKind::Capacitor),
            ("Cb", ElementKind::Capacitor),
        ] {
            g.add_element(Element::new(name, kind)).unwrap();
        }
        g.connect("S", "J0").unwrap();
        g.connect("J0", "Ca").unwrap();
        g.connect("J0", "Cb").unwrap();
        let causal = crate::assign(&g);
        let found = lumping_suggestions(&g, causal.report());
        assert_eq!(found.len(), 1);
        assert_eq!(found[0].elements, ["Ca", "Cb"]);
        assert_eq!(found[0].derivative, ["Cb"]);
        assert_eq!(
            found[0].to_string(),
            "lump `Ca` and `Cb` on 0-junction `J0` into one C whose capacitance is the sum of theirs: they share its effort, so `Cb` is in derivative causality"
        );

        // With an R between them each C has its own pressure: nothing to lump.
        let mut g = BondGraph::new();
        for (name, kind) in [
            ("S", ElementKind::FlowSource),
            ("J0", ElementKind::ZeroJunction),
            ("Ca", ElementKind::Capacitor),
            ("J1", ElementKind::OneJunction),
            ("R", ElementKind::Resistor),
            ("J2", ElementKind::ZeroJunction),
            ("Cb", ElementKind::Capacitor),
        ] {
            g.add_element(Element::new(name, kind)).unwrap();
        }
        for (a, b) in [
            ("S", "J0"),
            ("J0", "Ca"),
            ("J0", "J1"),
            ("J1", "R"),
            ("J1", "J2"),
            ("J2", "Cb"),
        ] {
            g.connect(a, b).unwrap();
        }
        let causal = crate::assign(&g);
        assert!(lumping_suggestions(&g, causal.report()).is_empty());
    }
}
