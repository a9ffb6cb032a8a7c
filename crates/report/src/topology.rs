//! A dense, index-ordered view of a bond graph, shared by the layout and both writers.

use graph::{BondGraph, BondId, ElementId, ElementKind, Signal, SignalSource};

/// One power bond as seen from one of its two elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Incidence {
    /// Dense index of the bond.
    pub(crate) bond: usize,
    /// Dense index of the element at the other end.
    pub(crate) other: usize,
    /// Whether power leaves this element along the bond (the half-arrow points away from it).
    pub(crate) outgoing: bool,
}

/// Elements and bonds numbered densely in the graph's index (insertion) order.
#[derive(Debug, Clone)]
pub(crate) struct Topology {
    /// The element behind each dense element index.
    pub(crate) elements: Vec<ElementId>,
    /// The kind of each element.
    pub(crate) kinds: Vec<ElementKind>,
    /// The bond behind each dense bond index.
    pub(crate) bonds: Vec<BondId>,
    /// `(from, to)` of each bond as dense element indices, in the power direction.
    pub(crate) bond_ends: Vec<(usize, usize)>,
    /// The bonds of each element, in bond order.
    pub(crate) adjacency: Vec<Vec<Incidence>>,
    /// Dense index by petgraph node index; `usize::MAX` for a hole.
    dense: Vec<usize>,
}

impl Topology {
    pub(crate) fn new(graph: &BondGraph) -> Self {
        let elements: Vec<ElementId> = graph.elements().map(|(id, _)| id).collect();
        let kinds = graph.elements().map(|(_, element)| element.kind).collect();
        let bound = elements.iter().map(|id| id.index() + 1).max().unwrap_or(0);
        let mut dense = vec![usize::MAX; bound];
        for (index, id) in elements.iter().enumerate() {
            dense[id.index()] = index;
        }
        let mut topology = Topology {
            adjacency: vec![Vec::new(); elements.len()],
            elements,
            kinds,
            bonds: Vec::with_capacity(graph.bond_count()),
            bond_ends: Vec::with_capacity(graph.bond_count()),
            dense,
        };
        for (id, _) in graph.bonds() {
            let (from, to) = graph.ends(id);
            let (Some(a), Some(b)) = (topology.index_of(from), topology.index_of(to)) else {
                continue;
            };
            let bond = topology.bonds.len();
            topology.bonds.push(id);
            topology.bond_ends.push((a, b));
            topology.adjacency[a].push(Incidence {
                bond,
                other: b,
                outgoing: true,
            });
            topology.adjacency[b].push(Incidence {
                bond,
                other: a,
                outgoing: false,
            });
        }
        topology
    }

    /// The dense index of an element of the graph.
    pub(crate) fn index_of(&self, id: ElementId) -> Option<usize> {
        self.dense
            .get(id.index())
            .copied()
            .filter(|&index| index != usize::MAX)
    }
}

/// The element a signal is drawn from, or `None` if the signal names a bond or element the
/// graph does not have (possible only in a hand-edited serialised graph).
///
/// A junction source is the junction itself. A bond's variable is drawn from the end that
/// shares it: the 0-junction end for an effort or momentum, the 1-junction end for a flow or
/// displacement; failing that the half-arrow (`to`) end. The end that is the signal's own
/// target is avoided, so the signal never collapses to a point.
pub(crate) fn signal_origin(graph: &BondGraph, signal: &Signal) -> Option<ElementId> {
    let (bond, sharing) = match signal.source {
        SignalSource::Junction(element) => {
            return graph.try_element(element).map(|_| element);
        }
        SignalSource::Effort(bond) | SignalSource::Momentum(bond) => {
            (bond, ElementKind::ZeroJunction)
        }
        SignalSource::Flow(bond) | SignalSource::Displacement(bond) => {
            (bond, ElementKind::OneJunction)
        }
    };
    let (from, to) = graph.petgraph().edge_endpoints(bond)?;
    let kind_of = |id: ElementId| graph.try_element(id).map(|element| element.kind);
    [to, from]
        .into_iter()
        .find(|&end| end != signal.target && kind_of(end) == Some(sharing))
        .or_else(|| [to, from].into_iter().find(|&end| end != signal.target))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures;

    fn origin_name(graph: &BondGraph, source: SignalSource, target: &str) -> Option<String> {
        let target = graph.element_by_name(target)?;
        let signal = Signal {
            name: "s".into(),
            source,
            target,
        };
        signal_origin(graph, &signal).map(|id| graph.element(id).name.clone())
    }

    #[test]
    fn a_signal_starts_where_its_variable_is_shared() {
        let graph = fixtures::cylinder_load();
        let bond = |name: &str| graph.bond_by_name(name).expect("the fixture has this bond");
        let element = |name: &str| {
            graph
                .element_by_name(name)
                .expect("the fixture has this element")
        };
        let cases = [
            (SignalSource::Effort(bond("b2")), "J0"),
            (SignalSource::Momentum(bond("b3")), "J0"),
            (SignalSource::Flow(bond("b4")), "J1"),
            (SignalSource::Displacement(bond("b6")), "J1"),
            (SignalSource::Effort(bond("b4")), "J1"),
            (SignalSource::Flow(bond("b3")), "TF"),
            (SignalSource::Junction(element("J1")), "J1"),
        ];
        for (source, expected) in cases {
            assert_eq!(
                origin_name(&graph, source, "Rf").as_deref(),
                Some(expected),
                "{source:?}"
            );
        }
        // The end that is the signal's own target is avoided.
        assert_eq!(
            origin_name(&graph, SignalSource::Flow(bond("b3")), "TF").as_deref(),
            Some("J0")
        );
    }

    #[test]
    fn dense_indices_follow_the_graph_order() {
        let graph = fixtures::cylinder_load();
        let topology = Topology::new(&graph);
        assert_eq!(topology.elements.len(), 7);
        assert_eq!(
            topology.bond_ends,
            [(0, 1), (1, 2), (1, 3), (3, 4), (4, 5), (4, 6)]
        );
        let at_junction: Vec<(usize, bool)> = topology.adjacency[1]
            .iter()
            .map(|i| (i.other, i.outgoing))
            .collect();
        assert_eq!(at_junction, [(0, false), (2, true), (3, true)]);
    }
}
