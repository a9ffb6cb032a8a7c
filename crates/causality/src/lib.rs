//! Causality assignment for power bond graphs: SCAP (Karnopp–Rosenberg) in linear time.
//!
//! It takes a [`graph::BondGraph`] and returns a [`CausalGraph`] beside it: a causal stroke and
//! its [`Basis`] for every bond, the [`Causality`] of every C and I, and a [`CausalityReport`]
//! in model terms (per-bond table, storage, algebraic loops, conflicts with the causal path that
//! caused them), printable as a fixed-width table (`Display`) and as JSON (serde; the schema is
//! in `docs/causality-json.md`).
//! It never edits the bond graph, never derives equations, never prints, and never fails:
//! a modelling error is a [`Conflict`] in the report, not an error or a panic.
//!
//! # Example
//! The inertia load with friction of the book's Fig. 5.10: a force input Se drives a mass
//! through a 1-junction that also carries viscous friction.
//! ```
//! use graph::{BondEnd, BondGraph, Element, ElementKind};
//! let mut g = BondGraph::new();
//! let fa = g.add_element(Element::new("IN", ElementKind::EffortSource))?;
//! let j1 = g.add_element(Element::new("J1", ElementKind::OneJunction))?;
//! let rf = g.add_element(Element::new("Rf", ElementKind::Resistor))?;
//! let im = g.add_element(Element::new("Im", ElementKind::Inertia))?;
//! let b1 = g.connect("IN", "J1")?;
//! let b2 = g.connect("J1", "Rf")?;
//! let b3 = g.connect("J1", "Im")?;
//!
//! let causal = causality::assign(&g);
//! // The book's strokes: b1 and b2 at the 1-junction, b3 at the mass.
//! assert_eq!(causal.stroke(b1), Some(BondEnd::To));
//! assert_eq!(causal.stroke(b2), Some(BondEnd::From));
//! assert_eq!(causal.stroke(b3), Some(BondEnd::To));
//! // Im integrates the net force (integral causality); friction is Ff = Rf(v).
//! assert_eq!(causal.storage_causality(im), Some(causality::Causality::Integral));
//! assert_eq!(causal.effort_setter(b2), Some(rf));
//! assert_eq!(causal.effort_setter(b1), Some(fa));
//! let report = causal.report();
//! assert!(report.is_valid());
//! assert_eq!((report.power_variables, report.states), (4, 1));
//! # let _ = j1;
//! # Ok::<(), graph::GraphError>(())
//! ```
//!
//! # The causal stroke
//! Effort is directed at the stroke: the element at the stroke end receives the effort and
//! returns the flow (book §5.4.3). [`BondEnd`](graph::BondEnd) names the end in the bond's
//! power direction. The rules SCAP enforces:
//! - Se: stroke at the far end. Sf: stroke at the Sf end.
//! - C integral: stroke away from the C. I integral: stroke at the I.
//! - R: either; stroke at the R is the conductance form `flow = φ(effort)`, away from it the
//!   resistance form `effort = φ(flow)`.
//! - 0-junction: exactly one stroke at it. 1-junction: exactly one stroke away from it.
//! - TF: exactly one stroke at it. GY: zero or two.
//!
//! # The procedure and its tie-breaks
//! 1. Sources, each followed by propagation. A source whose stroke contradicts an earlier
//!    decision, or whose propagation breaks a junction, TF or GY rule, is a source conflict.
//! 2. Each C and I in preferred integral causality, each followed by propagation. One that an
//!    earlier propagation already forced the other way is in derivative causality, reported
//!    with the element it is rigidly tied to (the origin of that propagation) and the path.
//! 3. R elements with a declared preference ([`graph::Element::preference`]), each followed by
//!    propagation; one already forced the other way is an [`OverriddenPreference`].
//! 4. Every R still free, each followed by propagation: each such choice is an
//!    [`AlgebraicLoop`]. Both forms are tried and the one whose propagation strokes more
//!    bonds is kept (so fewer arbitrary choices remain); on a tie the **conductance form**
//!    `flow = φ(effort)`, the form the book writes lines and orifices in (eqs. 5.2–5.3).
//! 5. Every bond still free (junction structure with no element to decide), in bond name
//!    order, chosen the same way with the stroke at its `To` end (the half-arrow end) on a
//!    tie: also reported as an algebraic loop.
//!
//! A form whose propagation would break a junction, TF or GY rule is never kept when the other
//! form breaks none; only if both do is the default kept and its conflicts reported.
//!
//! Within each step elements are taken in **element name order**, and each junction's bonds in
//! the name order of the element at their other end (parallel bonds by bond name);
//! propagation is a FIFO worklist. The result (strokes, bases, report)
//! therefore depends only on the structure and the names, never on insertion order.
//! Conflicts never stop the procedure: the conflicting stroke stays as the earlier decision
//! left it and SCAP goes on, so every bond gets exactly one stroke.
//!
//! # Cost
//! Linear in bonds + elements: each bond is stroked once (at most three times while an
//! arbitrary choice tries both forms), each stroke updates O(1) counters at its two ends, and a
//! junction scans its bonds at most once. The one sort, of element names, is O(n log n) and is
//! skipped when insertion order already is name order. Causal paths in the report are cut
//! after [`MAX_PATH_BONDS`] bonds. `cargo bench --bench scap` measures it up to 10⁶ bonds.
//!
//! # Crate features
//! None.

#![deny(missing_docs)]

mod build;
mod causal_graph;
mod conflicts;
mod display;
mod lumping;
mod report;
mod scap;
mod topology;

pub use causal_graph::{Basis, CausalGraph, Causality, Choice};
pub use conflicts::MAX_PATH_BONDS;
pub use lumping::{Lumping, lumping_suggestions};
pub use report::{
    AlgebraicLoop, BondCausality, CausalityReport, Conflict, ConflictKind, LoopChoice,
    OverriddenPreference, Rule, StorageCausality, StorageKind,
};

use graph::BondGraph;

/// Assign causality to `graph` with SCAP and report how.
///
/// Never fails and never panics: conflicts, derivative causality and algebraic loops are data
/// in [`CausalGraph::report`]. The graph need not be validated first; an element with the
/// wrong number of bonds is reported as a [`ConflictKind::Structure`] conflict.
pub fn assign(graph: &BondGraph) -> CausalGraph {
    scap::run(graph)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod fixtures;
#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod props;
#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;
