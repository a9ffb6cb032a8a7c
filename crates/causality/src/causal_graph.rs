//! The result of causality assignment: a stroke and a basis per bond, beside the bond graph.

use crate::report::CausalityReport;
use graph::{BondEnd, BondId, ElementId};
use serde::{Deserialize, Serialize};

/// A bond graph's causal strokes, plus the report of how they were found.
///
/// It sits *beside* the [`graph::BondGraph`] it was computed from and is indexed by the same
/// [`BondId`]s and [`ElementId`]s; the bond graph itself is never edited.
/// Build one with [`crate::assign`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CausalGraph {
    /// Per bond index: the end (in power direction) that carries the stroke.
    strokes: Vec<Option<BondEnd>>,
    /// Per bond index: why the stroke is where it is.
    basis: Vec<Option<Basis>>,
    /// Per bond index: the two ends `(from, to)` in power direction.
    ends: Vec<Option<(ElementId, ElementId)>>,
    /// Per element index: the causality of a C or I.
    storage: Vec<Option<Causality>>,
    /// The printable report.
    report: CausalityReport,
}

/// Why a bond's stroke is where it is: the SCAP step that fixed it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Basis {
    /// Fixed by a source's own causality (Se: stroke at the far end; Sf: at the Sf end).
    Source(ElementId),
    /// Fixed by a C or I taking its preferred integral causality.
    Storage(ElementId),
    /// Fixed by an R element's declared preference ([`graph::Element::preference`]).
    Preferred(ElementId),
    /// Forced by the rule of a junction, TF or GY (`through`) once `from_bond` was fixed.
    Propagated {
        /// The junction, TF or GY whose rule forced the stroke.
        through: ElementId,
        /// The bond at `through` whose stroke forced this one.
        from_bond: BondId,
    },
    /// Chosen arbitrarily because nothing else decided it: the start of an algebraic loop.
    Arbitrary(Choice),
}

/// What an arbitrary SCAP choice was made on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Choice {
    /// An R element that sources, storage and preferences left free (see
    /// [`crate::LoopChoice::Resistor`] for which form it gets).
    Resistor(ElementId),
    /// A bond between junctions, TF or GY that nothing decided (see
    /// [`crate::LoopChoice::Bond`]).
    Bond(BondId),
}

/// The causality a storage element (C or I) ended up with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Causality {
    /// Preferred: a C sets the effort (stroke away from it), an I sets the flow (stroke at it).
    /// The element contributes one state.
    Integral,
    /// Forced the other way by propagation: the element's variable is fixed by the rest of the
    /// graph, so its law must be differentiated and it contributes no independent state.
    Derivative,
}

impl CausalGraph {
    pub(crate) fn new(
        strokes: Vec<Option<BondEnd>>,
        basis: Vec<Option<Basis>>,
        ends: Vec<Option<(ElementId, ElementId)>>,
        storage: Vec<Option<Causality>>,
        report: CausalityReport,
    ) -> Self {
        CausalGraph {
            strokes,
            basis,
            ends,
            storage,
            report,
        }
    }

    /// The end of `bond` (in its power direction) that carries the causal stroke.
    ///
    /// `None` only for an id that is not a bond of the graph this was computed from.
    pub fn stroke(&self, bond: BondId) -> Option<BondEnd> {
        self.strokes.get(bond.index()).copied().flatten()
    }

    /// Why `bond`'s stroke is where it is.
    pub fn basis(&self, bond: BondId) -> Option<Basis> {
        self.basis.get(bond.index()).copied().flatten()
    }

    /// The element at the stroke end of `bond`: it receives the effort and sets the flow.
    pub fn stroke_at(&self, bond: BondId) -> Option<ElementId> {
        let end = self.stroke(bond)?;
        self.element_at(bond, end)
    }

    /// The element that sets the effort on `bond`: the one at the end *without* the stroke
    /// (effort is directed at the stroke).
    pub fn effort_setter(&self, bond: BondId) -> Option<ElementId> {
        let end = self.stroke(bond)?;
        self.element_at(bond, end.opposite())
    }

    /// The element that sets the flow on `bond`: the one at the stroke end.
    pub fn flow_setter(&self, bond: BondId) -> Option<ElementId> {
        self.stroke_at(bond)
    }

    /// The causality of a C or I element; `None` for other elements.
    pub fn storage_causality(&self, element: ElementId) -> Option<Causality> {
        self.storage.get(element.index()).copied().flatten()
    }

    /// The report: per-bond table, storage, algebraic loops, conflicts.
    pub fn report(&self) -> &CausalityReport {
        &self.report
    }

    /// Whether no conflict was found (see [`CausalityReport::is_valid`]).
    pub fn is_valid(&self) -> bool {
        self.report.is_valid()
    }

    fn element_at(&self, bond: BondId, end: BondEnd) -> Option<ElementId> {
        let (from, to) = self.ends.get(bond.index()).copied().flatten()?;
        Some(match end {
            BondEnd::From => from,
            BondEnd::To => to,
        })
    }
}
