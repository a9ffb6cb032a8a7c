//! Power bonds (with their half-arrow) and signal ("activated") bonds.

use petgraph::stable_graph::{EdgeIndex, NodeIndex};
use serde::{Deserialize, Serialize};

/// The index of an element in a [`crate::BondGraph`]; stable across removals.
pub type ElementId = NodeIndex<u32>;
/// The index of a power bond in a [`crate::BondGraph`]; stable across removals.
pub type BondId = EdgeIndex<u32>;

/// A power bond: effort above the line, flow below it (book §5.2.3).
///
/// The bond's direction in the graph (from → to) is the power direction: the half-arrow
/// sits at the `to` end.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Bond {
    /// Unique bond name (`b1`, or the user's).
    pub name: String,
    /// The name of the effort variable on this bond (`Pa`, `Fa`, `dPv`).
    pub effort: String,
    /// The name of the flow variable on this bond (`Qs`, `v`).
    pub flow: String,
}

impl Bond {
    /// A bond named `name` with effort and flow variables `e_<name>` and `f_<name>`.
    pub fn named(name: impl Into<String>) -> Self {
        let name = name.into();
        Bond {
            effort: format!("e_{name}"),
            flow: format!("f_{name}"),
            name,
        }
    }

    /// A bond with explicit effort and flow names.
    pub fn with_variables(
        name: impl Into<String>,
        effort: impl Into<String>,
        flow: impl Into<String>,
    ) -> Self {
        Bond {
            name: name.into(),
            effort: effort.into(),
            flow: flow.into(),
        }
    }
}

/// Which end of a bond, in its power direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum BondEnd {
    /// The tail: where power leaves.
    From,
    /// The head: where the half-arrow is.
    To,
}

impl BondEnd {
    /// The other end.
    pub fn opposite(self) -> BondEnd {
        match self {
            BondEnd::From => BondEnd::To,
            BondEnd::To => BondEnd::From,
        }
    }
}

/// Which variable a signal carries (book §5.6.1: an activated bond carries one power variable,
/// and no power).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SignalSource {
    /// The effort of a bond (a pilot pressure).
    Effort(BondId),
    /// The flow of a bond.
    Flow(BondId),
    /// The displacement `∫flow dt` of a bond (a piston position `Xm`).
    Displacement(BondId),
    /// The momentum `∫effort dt` of a bond.
    Momentum(BondId),
    /// The common variable of a junction: the effort of a 0-junction, the flow of a 1-junction.
    Junction(ElementId),
}

/// A signal (activated) bond: one variable, carried without power to a modulated element.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Signal {
    /// The name the target's law uses for the signal (`Pa1`, `Xm`).
    pub name: String,
    /// Where the variable comes from.
    pub source: SignalSource,
    /// The modulated element.
    pub target: ElementId,
}
