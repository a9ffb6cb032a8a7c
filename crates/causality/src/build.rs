//! The last step of a SCAP run: the [`CausalGraph`] and its report, in model terms.

use crate::causal_graph::{Basis, CausalGraph, Causality, Choice};
use crate::report::{BondCausality, CausalityReport, StorageCausality, StorageKind};
use crate::scap::Scap;
use crate::topology::index;
use graph::{BondEnd, ElementKind};

impl Scap<'_> {
    /// Package the result. SCAP's step 5 strokes every bond, so every stroke is known here.
    pub(crate) fn finish(mut self) -> CausalGraph {
        let bonds = self.bond_rows();
        let storage = self.storage_rows();
        let states = storage
            .iter()
            .filter(|s| s.causality == Causality::Integral)
            .count();
        let report = CausalityReport {
            bonds,
            storage,
            algebraic_loops: std::mem::take(&mut self.loops),
            conflicts: std::mem::take(&mut self.conflicts),
            overridden_preferences: std::mem::take(&mut self.overridden),
            power_variables: self.graph.distinct_power_variables(),
            states,
        };
        let ends = self
            .topo
            .ends
            .iter()
            .map(|&[from, to]| {
                (from != crate::topology::NONE)
                    .then(|| (crate::scap::id(from), crate::scap::id(to)))
            })
            .collect();
        CausalGraph::new(
            std::mem::take(&mut self.strokes),
            std::mem::take(&mut self.basis),
            ends,
            std::mem::take(&mut self.storage),
            report,
        )
    }

    /// One row per bond, in bond index order.
    fn bond_rows(&self) -> Vec<BondCausality> {
        let mut rows = Vec::with_capacity(self.graph.bond_count());
        for (id, bond) in self.graph.bonds() {
            let b = index(id.index());
            // SCAP's step 5 strokes every bond; a bond without one (a bug) gets no row rather
            // than a panic, and `CausalGraph::stroke` reports it as unknown to whoever asks.
            let Some(end) = self.strokes[b as usize] else {
                debug_assert!(
                    false,
                    "SCAP left bond {} without a causal stroke",
                    bond.name
                );
                continue;
            };
            let [from, to] = self.topo.ends[b as usize];
            let (stroke_at, other) = match end {
                BondEnd::From => (from, to),
                BondEnd::To => (to, from),
            };
            rows.push(BondCausality {
                bond: bond.name.clone(),
                from: self.element_name(from).to_string(),
                to: self.element_name(to).to_string(),
                stroke_end: end,
                stroke_at: self.element_name(stroke_at).to_string(),
                effort_set_by: self.element_name(other).to_string(),
                flow_set_by: self.element_name(stroke_at).to_string(),
                basis: self.basis_text(b),
            });
        }
        rows
    }

    /// One row per C and I, in element index order.
    fn storage_rows(&mut self) -> Vec<StorageCausality> {
        let mut rows = Vec::new();
        for (id, element) in self.graph.elements() {
            let kind = match element.kind {
                ElementKind::Capacitor => StorageKind::C,
                ElementKind::Inertia => StorageKind::I,
                _ => continue,
            };
            let e = index(id.index());
            let causality = self.storage[e as usize].unwrap_or(Causality::Integral);
            let bond = self
                .topo
                .bonds_of(e)
                .first()
                .map_or(String::new(), |&b| self.bond_name(b).to_string());
            let (tied_to, path) = match self.derivative.remove(&e) {
                Some(d) => (Some(d.tied_to), d.path),
                None => (None, Vec::new()),
            };
            rows.push(StorageCausality {
                element: element.name.clone(),
                kind,
                bond,
                causality,
                tied_to,
                path,
            });
        }
        rows
    }

    /// The basis of `bond` as text: `source SP`, `integral Ca`, `via J0 from b4`.
    fn basis_text(&self, bond: u32) -> String {
        let name = |e: graph::ElementId| self.element_name(index(e.index()));
        let (head, first, tail) = match self.basis[bond as usize] {
            Some(Basis::Source(e)) => ("source ", name(e), None),
            Some(Basis::Storage(e)) => ("integral ", name(e), None),
            Some(Basis::Preferred(e)) => ("preferred ", name(e), None),
            Some(Basis::Propagated { through, from_bond }) => (
                "via ",
                name(through),
                Some(self.bond_name(index(from_bond.index()))),
            ),
            Some(Basis::Arbitrary(Choice::Resistor(e))) => ("arbitrary ", name(e), None),
            Some(Basis::Arbitrary(Choice::Bond(_))) => ("arbitrary bond", "", None),
            None => ("", "", None),
        };
        let mut text = String::with_capacity(head.len() + first.len() + 16);
        text.push_str(head);
        text.push_str(first);
        if let Some(from_bond) = tail {
            text.push_str(" from ");
            text.push_str(from_bond);
        }
        text
    }
}
