//! The causal strokes `derive` reads, one per bond, checked complete.

use crate::error::AlgebraError;
use graph::{BondEnd, BondGraph, BondId, ElementId, ElementKind};

/// The stroke end of every bond (in power direction), indexed by bond index.
#[derive(Debug, Clone)]
pub(crate) struct Strokes {
    ends: Vec<BondEnd>,
}

impl Strokes {
    /// The strokes of `causal`; every bond of `graph` must have one.
    pub(crate) fn from_causal(
        graph: &BondGraph,
        causal: &causality::CausalGraph,
    ) -> Result<Strokes, AlgebraError> {
        Strokes::from_fn(graph, |b| causal.stroke(b))
    }

    /// The strokes given by `stroke`; every bond of `graph` must have one.
    pub(crate) fn from_fn(
        graph: &BondGraph,
        stroke: impl Fn(BondId) -> Option<BondEnd>,
    ) -> Result<Strokes, AlgebraError> {
        let mut ends = vec![BondEnd::To; bond_bound(graph)];
        for (bond, b) in graph.bonds() {
            ends[bond.index()] = stroke(bond).ok_or_else(|| AlgebraError::MissingStroke {
                bond: b.name.clone(),
            })?;
        }
        Ok(Strokes { ends })
    }

    /// The stroke end of `bond`.
    pub(crate) fn end(&self, bond: BondId) -> BondEnd {
        self.ends[bond.index()]
    }

    /// Whether the stroke of `bond` is at `element`'s end.
    pub(crate) fn at(&self, graph: &BondGraph, bond: BondId, element: ElementId) -> bool {
        graph.element_at(bond, self.end(bond)) == element
    }
}

/// One more than the largest bond index (bond indices are dense unless bonds were removed).
pub(crate) fn bond_bound(graph: &BondGraph) -> usize {
    graph.bonds().map(|(b, _)| b.index() + 1).max().unwrap_or(0)
}

/// The causal rule `element`'s strokes break, if any (book §5.4.7): Se stroke at the far end,
/// Sf at the source, TF exactly one stroke at it, GY two or none, a 0-junction exactly one
/// stroke at it, a 1-junction exactly one bond without a stroke at it.
pub(crate) fn rule_violation(
    graph: &BondGraph,
    strokes: &Strokes,
    element: ElementId,
) -> Option<String> {
    let kind = graph.element(element).kind;
    let bonds = graph.bonds_at(element);
    let at = bonds
        .iter()
        .filter(|(b, _)| strokes.at(graph, *b, element))
        .count();
    match kind {
        ElementKind::EffortSource if at != 0 => Some(format!(
            "an effort source imposes its effort, so the stroke of bond `{}` must be at the far end",
            graph.bond(bonds[0].0).name
        )),
        ElementKind::FlowSource if at == 0 => Some(format!(
            "a flow source imposes its flow, so the stroke of bond `{}` must be at the source",
            graph.bond(bonds[0].0).name
        )),
        ElementKind::Transformer if at != 1 => {
            Some(format!("a TF takes exactly one causal stroke, found {at}"))
        }
        ElementKind::Gyrator if at == 1 => {
            Some("a GY takes two causal strokes or none, found 1".to_string())
        }
        ElementKind::ZeroJunction if at != 1 => Some(format!(
            "a 0-junction takes exactly one causal stroke, found {at}"
        )),
        ElementKind::OneJunction if bonds.len() - at != 1 => Some(format!(
            "a 1-junction takes exactly one bond without a stroke at it, found {}",
            bonds.len() - at
        )),
        _ => None,
    }
}

/// The first element whose strokes break its causal rule, as an error.
pub(crate) fn check_rules(graph: &BondGraph, strokes: &Strokes) -> Result<(), AlgebraError> {
    for (id, element) in graph.elements() {
        if let Some(reason) = rule_violation(graph, strokes, id) {
            return Err(AlgebraError::CausalConflict {
                element: element.name.clone(),
                symbol: element.symbol().to_string(),
                reason,
            });
        }
    }
    Ok(())
}
