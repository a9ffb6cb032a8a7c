//! The causality report: plain data in model terms (element and bond names), for people and JSON.
//!
//! Every list is in a deterministic order: bonds and storage in the bond graph's index order,
//! loops in the order SCAP made the choices, conflicts in the order SCAP met them.
//! The JSON form is documented in `docs/causality-json.md`; treat it as a format promise.

use crate::causal_graph::Causality;
use graph::{BondEnd, RPreference};
use serde::{Deserialize, Serialize};

/// What [`crate::assign`] found, in model terms.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CausalityReport {
    /// One row per bond, in bond index order.
    pub bonds: Vec<BondCausality>,
    /// One row per C and I element, in element index order.
    pub storage: Vec<StorageCausality>,
    /// Every arbitrary choice SCAP had to make, in the order made.
    pub algebraic_loops: Vec<AlgebraicLoop>,
    /// Every broken causality rule, in the order met. Empty for a valid model.
    pub conflicts: Vec<Conflict>,
    /// R elements whose declared preference propagation overrode: their law must be inverted.
    pub overridden_preferences: Vec<OverriddenPreference>,
    /// Distinct power variables once junctions share theirs
    /// ([`graph::BondGraph::distinct_power_variables`]).
    pub power_variables: usize,
    /// States: C and I elements in integral causality.
    pub states: usize,
}

/// The causality of one bond.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct BondCausality {
    /// The bond's name.
    pub bond: String,
    /// The element power leaves (the tail of the half-arrow).
    pub from: String,
    /// The element power enters (the half-arrow end).
    pub to: String,
    /// The end, in power direction, that carries the stroke.
    pub stroke_end: BondEnd,
    /// The element at the stroke: it receives the effort.
    pub stroke_at: String,
    /// The element that sets the effort (the end without the stroke).
    pub effort_set_by: String,
    /// The element that sets the flow (the end with the stroke).
    pub flow_set_by: String,
    /// Why the stroke is there, as text (`source SP`, `via J0 from b4`).
    pub basis: String,
}

/// Capacitive or inertive storage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StorageKind {
    /// A C element: integral causality sets the effort.
    C,
    /// An I element: integral causality sets the flow.
    I,
}

/// The causality of one storage element.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct StorageCausality {
    /// The element's name.
    pub element: String,
    /// C or I.
    pub kind: StorageKind,
    /// Its bond (the first, for a malformed element with several).
    pub bond: String,
    /// Integral (a state) or derivative (no independent state).
    pub causality: Causality,
    /// For derivative causality: the element (or, after an arbitrary bond choice, the bond)
    /// whose earlier decision forced it, the one it is rigidly tied to.
    pub tied_to: Option<String>,
    /// For derivative causality: the causal path from `tied_to` to this element, alternating
    /// element, bond, element, …; empty for integral causality.
    pub path: Vec<String>,
}

/// What an arbitrary SCAP choice was made on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum LoopChoice {
    /// A free R element: of its two forms, the one whose propagation breaks no rule and
    /// strokes more bonds; conductance `flow = φ(effort)` on a tie.
    Resistor,
    /// A junction-structure bond nothing decided: of its two strokes, chosen the same way;
    /// at its `To` end on a tie.
    Bond,
}

/// One arbitrary choice and what it decided: an algebraic loop whose equations must be solved
/// together.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct AlgebraicLoop {
    /// Whether an R element or a bond was chosen.
    pub choice: LoopChoice,
    /// The name of the chosen R element or bond.
    pub chosen: String,
    /// For an R choice, the form it got (see [`LoopChoice::Resistor`]); `None` for a bond.
    pub form: Option<RPreference>,
    /// The element at the stroke of the chosen bond.
    pub stroke_at: String,
    /// The chosen bond, then every bond the choice's propagation fixed, in the order fixed.
    pub bonds: Vec<String>,
    /// The chosen R (for an R choice), then every other R whose bond the propagation fixed.
    pub resistors: Vec<String>,
}

/// Which SCAP step's decision led to a conflict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ConflictKind {
    /// A source cannot impose its variable: it contradicts an earlier decision, or a source's
    /// propagation breaks a junction, TF or GY rule. A modelling error (book §5.4.7 step 6).
    Source,
    /// Propagation from a C or I in preferred causality breaks a junction, TF or GY rule.
    Storage,
    /// Propagation from an R decision (preferred or arbitrary) breaks a junction, TF or GY rule.
    Resistor,
    /// Propagation from an arbitrary bond choice breaks a junction, TF or GY rule.
    Bond,
    /// An element has the wrong number of bonds; causality around it is not meaningful.
    Structure,
}

/// Which rule a conflict breaks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Rule {
    /// Se: stroke at the far end; Sf: stroke at the Sf end.
    SourceCausality,
    /// Exactly one stroke at a 0-junction (one bond sets the common effort).
    ZeroJunction,
    /// Exactly one bond with its stroke away from a 1-junction (one bond sets the common flow).
    OneJunction,
    /// Exactly one stroke at a TF.
    Transformer,
    /// Zero or two strokes at a GY.
    Gyrator,
    /// The element's kind takes a different number of bonds.
    PortCount,
}

/// A broken causality rule: a modelling error the designer must fix.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Conflict {
    /// Which step's decision led to it.
    pub kind: ConflictKind,
    /// Which rule is broken.
    pub rule: Rule,
    /// The element whose rule is broken.
    pub element: String,
    /// The bond whose stroke broke it (none for a port-count problem).
    pub bond: Option<String>,
    /// The element (or arbitrary bond) whose decision fixed that bond's stroke.
    pub origin: Option<String>,
    /// The causal path, alternating element, bond, element, …: from the earlier decision,
    /// through the recorded bases, to `element`; for two bonds competing at a junction, TF
    /// or GY it then runs back along the later bond to its own decision.
    pub path: Vec<String>,
    /// A one-line explanation in model terms.
    pub message: String,
}

/// An R element whose declared preference was overridden by propagation.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct OverriddenPreference {
    /// The R element.
    pub element: String,
    /// Its bond.
    pub bond: String,
    /// The form it asked for.
    pub preferred: RPreference,
    /// The form causality gives it: its law must be inverted to this form.
    pub actual: RPreference,
    /// The element (or arbitrary bond) whose decision forced the stroke.
    pub forced_by: String,
    /// The causal path from `forced_by` to the R, alternating element, bond, element, ….
    pub path: Vec<String>,
}

impl StorageCausality {
    /// Whether the element is in integral causality (it contributes a state).
    pub fn is_integral(&self) -> bool {
        self.causality == Causality::Integral
    }
}

impl CausalityReport {
    /// Whether the model has no causal conflict. Derivative storage, algebraic loops and
    /// overridden preferences are reported but do not make a model invalid.
    pub fn is_valid(&self) -> bool {
        self.conflicts.is_empty()
    }

    /// Whether SCAP had to make an arbitrary choice.
    pub fn has_algebraic_loops(&self) -> bool {
        !self.algebraic_loops.is_empty()
    }

    /// Whether every C and I is in integral causality.
    pub fn all_storage_integral(&self) -> bool {
        self.storage.iter().all(StorageCausality::is_integral)
    }

    /// The storage elements in derivative causality.
    pub fn derivative_storage(&self) -> impl Iterator<Item = &StorageCausality> + '_ {
        self.storage.iter().filter(|s| !s.is_integral())
    }

    /// The row of the bond named `name`.
    pub fn bond(&self, name: &str) -> Option<&BondCausality> {
        self.bonds.iter().find(|b| b.bond == name)
    }

    /// The row of the storage element named `name`.
    pub fn storage_element(&self, name: &str) -> Option<&StorageCausality> {
        self.storage.iter().find(|s| s.element == name)
    }
}
