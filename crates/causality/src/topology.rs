//! A dense, read-only copy of a bond graph's structure for SCAP: kinds, bond ends, a CSR
//! adjacency of bonds per element, and the name order that makes the result independent of
//! insertion order.
//!
//! The bonds of each element are kept in the name order of the element at their other end
//! (parallel bonds, which share both ends, in bond name order). That order is built with two
//! counting-sort passes from the one element sort, so no bond names are sorted.

use graph::{BondEnd, BondGraph, ElementKind};

/// Marks an empty slot (a hole in the stable index space, or "no bond").
pub(crate) const NONE: u32 = u32::MAX;

/// The structure SCAP walks. Indices are the bond graph's own element and bond indices.
pub(crate) struct Topology {
    /// Per element index: its kind, `None` for a hole.
    pub(crate) kinds: Vec<Option<ElementKind>>,
    /// Per bond index: `[from, to]` element indices, `[NONE, NONE]` for a hole.
    pub(crate) ends: Vec<[u32; 2]>,
    /// CSR offsets: the bonds of element `e` are `adjacency[offsets[e]..offsets[e + 1]]`.
    offsets: Vec<u32>,
    /// Bond indices, per element in the name order of the other end.
    adjacency: Vec<u32>,
    /// Every element index, in element name order.
    pub(crate) element_order: Vec<u32>,
}

impl Topology {
    /// Copy the structure of `graph`: O(bonds + elements) plus the two name sorts (skipped
    /// when insertion order already is name order).
    pub(crate) fn new(graph: &BondGraph) -> Self {
        // Index bounds without petgraph's traits: one past the largest index in use.
        let node_bound = graph.elements().map(|(id, _)| id.index() + 1).max();
        let edge_bound = graph.bonds().map(|(id, _)| id.index() + 1).max();
        let mut kinds = vec![None; node_bound.unwrap_or(0)];
        for (id, element) in graph.elements() {
            kinds[id.index()] = Some(element.kind);
        }
        let mut ends = vec![[NONE, NONE]; edge_bound.unwrap_or(0)];
        for (id, _) in graph.bonds() {
            let (from, to) = graph.ends(id);
            ends[id.index()] = [index(from.index()), index(to.index())];
        }
        let element_order = name_order(
            graph
                .elements()
                .map(|(id, e)| (e.name.as_str(), id.index())),
        );
        let by_index: Vec<u32> = (0..index(ends.len()))
            .filter(|&b| ends[b as usize][0] != NONE)
            .collect();
        let (offsets, by_index_adjacency) = csr(kinds.len(), &ends, &by_index);
        let mut adjacency = vec![NONE; by_index_adjacency.len()];
        let mut next: Vec<u32> = offsets[..kinds.len()].to_vec();
        for &x in &element_order {
            let x_bonds =
                &by_index_adjacency[offsets[x as usize] as usize..offsets[x as usize + 1] as usize];
            for &b in x_bonds {
                let [from, to] = ends[b as usize];
                let y = if from == x { to } else { from };
                let slot = &mut next[y as usize];
                adjacency[*slot as usize] = b;
                *slot += 1;
            }
        }
        let mut topology = Topology {
            kinds,
            ends,
            offsets,
            adjacency,
            element_order,
        };
        topology.order_parallel_bonds(graph);
        topology
    }

    /// Parallel bonds (same two ends) sit next to each other in an element's list, in index
    /// order; put each such run in bond name order.
    fn order_parallel_bonds(&mut self, graph: &BondGraph) {
        for e in 0..index(self.kinds.len()) {
            let (start, end) = self.range(e);
            let mut run_start = start;
            for k in start..=end {
                let same = k < end
                    && self.other_end(self.adjacency[k], e)
                        == self.other_end(self.adjacency[run_start], e);
                if !same {
                    if k - run_start > 1 {
                        self.adjacency[run_start..k].sort_by_key(|&b| {
                            graph
                                .try_bond(graph::BondId::new(b as usize))
                                .map(|bond| bond.name.clone())
                        });
                    }
                    run_start = k;
                }
            }
        }
    }

    /// The bonds of `element`, in the name order of their other ends.
    pub(crate) fn bonds_of(&self, element: u32) -> &[u32] {
        let e = element as usize;
        &self.adjacency[self.offsets[e] as usize..self.offsets[e + 1] as usize]
    }

    /// The positions of `element`'s bonds in the adjacency, for [`Topology::adjacency_at`].
    pub(crate) fn range(&self, element: u32) -> (usize, usize) {
        let e = element as usize;
        (self.offsets[e] as usize, self.offsets[e + 1] as usize)
    }

    /// The bond at position `k` of the adjacency.
    pub(crate) fn adjacency_at(&self, k: usize) -> u32 {
        self.adjacency[k]
    }

    /// How many bonds meet at `element`.
    pub(crate) fn degree(&self, element: u32) -> u32 {
        let e = element as usize;
        self.offsets[e + 1] - self.offsets[e]
    }

    /// The end of `bond` that `element` sits at.
    pub(crate) fn side(&self, bond: u32, element: u32) -> BondEnd {
        if self.ends[bond as usize][1] == element {
            BondEnd::To
        } else {
            BondEnd::From
        }
    }

    /// The element at `end` of `bond`.
    pub(crate) fn element_at(&self, bond: u32, end: BondEnd) -> u32 {
        let [from, to] = self.ends[bond as usize];
        match end {
            BondEnd::From => from,
            BondEnd::To => to,
        }
    }

    /// The element at the other end of `bond` from `element`.
    pub(crate) fn other_end(&self, bond: u32, element: u32) -> u32 {
        self.element_at(bond, self.side(bond, element).opposite())
    }

    /// The kind of `element` (`None` for a hole).
    pub(crate) fn kind(&self, element: u32) -> Option<ElementKind> {
        self.kinds.get(element as usize).copied().flatten()
    }
}

/// A dense index; petgraph's default index type is `u32`, so every index fits.
pub(crate) fn index(i: usize) -> u32 {
    u32::try_from(i).unwrap_or(NONE)
}

/// The indices sorted by name (byte order), ties (duplicate names in a hand-edited file) by
/// index. Sorting runs on the first 8 bytes as a big-endian integer; only runs of equal
/// prefixes are then sorted by the full names.
pub(crate) fn name_order<'a>(items: impl Iterator<Item = (&'a str, usize)>) -> Vec<u32> {
    let named: Vec<(&str, u32)> = items.map(|(name, i)| (name, index(i))).collect();
    if named.is_sorted() {
        return named.into_iter().map(|(_, i)| i).collect();
    }
    let mut keyed: Vec<(u64, u32)> = named
        .iter()
        .enumerate()
        .map(|(k, &(name, _))| (prefix_key(name), index(k)))
        .collect();
    keyed.sort_unstable();
    let mut run_start = 0;
    for k in 1..=keyed.len() {
        if k == keyed.len() || keyed[k].0 != keyed[run_start].0 {
            if k - run_start > 1 {
                keyed[run_start..k].sort_unstable_by_key(|&(_, j)| named[j as usize]);
            }
            run_start = k;
        }
    }
    keyed
        .into_iter()
        .map(|(_, j)| named[j as usize].1)
        .collect()
}

/// The first 8 bytes of `name`, zero-padded, as a big-endian integer: comparing keys agrees
/// with comparing names whenever the keys differ.
fn prefix_key(name: &str) -> u64 {
    let mut bytes = [0u8; 8];
    let n = name.len().min(8);
    bytes[..n].copy_from_slice(&name.as_bytes()[..n]);
    u64::from_be_bytes(bytes)
}

/// The bonds of each element in `bond_order`, as CSR (a counting sort: linear).
fn csr(n_elements: usize, ends: &[[u32; 2]], bond_order: &[u32]) -> (Vec<u32>, Vec<u32>) {
    let mut offsets = vec![0u32; n_elements + 1];
    for &[from, to] in ends.iter().filter(|e| e[0] != NONE) {
        offsets[from as usize + 1] += 1;
        offsets[to as usize + 1] += 1;
    }
    for e in 0..n_elements {
        offsets[e + 1] += offsets[e];
    }
    let mut next: Vec<u32> = offsets[..n_elements].to_vec();
    let mut adjacency = vec![NONE; offsets[n_elements] as usize];
    for &bond in bond_order {
        for element in ends[bond as usize] {
            let slot = &mut next[element as usize];
            adjacency[*slot as usize] = bond;
            *slot += 1;
        }
    }
    (offsets, adjacency)
}
