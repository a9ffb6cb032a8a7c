//! SCAP causality assignment for power bond graphs (skeleton: being filled in).

use graph::{BondEnd, BondGraph, BondId};
use serde::{Deserialize, Serialize};

/// A bond graph's causal strokes, plus the report of how they were found.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CausalGraph {
    strokes: Vec<Option<BondEnd>>,
}

impl CausalGraph {
    /// The end of `bond` (in its power direction) that carries the causal stroke.
    pub fn stroke(&self, bond: BondId) -> Option<BondEnd> {
        self.strokes.get(bond.index()).copied().flatten()
    }
}

/// Assign causality (skeleton).
pub fn assign(graph: &BondGraph) -> CausalGraph {
    CausalGraph {
        strokes: vec![None; graph.bond_count()],
    }
}
