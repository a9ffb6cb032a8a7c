//! Property tests on random well-formed bond graphs: trees of junctions with cycles added,
//! Se/Sf/R/C/I leaves, and TF/GY on junction links.

use crate::{CausalGraph, CausalityReport, assign};
use graph::{Bond, BondEnd, BondGraph, Element, ElementKind, RPreference};
use proptest::prelude::*;

/// A graph description: elements `(kind, preference)` and bonds `(from, to)` by position.
#[derive(Debug, Clone)]
struct Spec {
    elements: Vec<(ElementKind, Option<RPreference>)>,
    bonds: Vec<(usize, usize)>,
}

/// The raw draws a spec is made from.
type Draws = (
    Vec<bool>,
    Vec<(u32, bool, u8)>,
    Vec<(u32, u8, bool, u8)>,
    Vec<(u32, u32, u8)>,
);

impl Spec {
    fn add(&mut self, kind: ElementKind, preference: Option<RPreference>) -> usize {
        self.elements.push((kind, preference));
        self.elements.len() - 1
    }

    /// Join junctions `a` and `b` directly or through a TF or GY (power a → b).
    fn link(&mut self, a: usize, b: usize, via: u8) {
        match via {
            2 | 3 => {
                let kind = if via == 2 {
                    ElementKind::Transformer
                } else {
                    ElementKind::Gyrator
                };
                let two_port = self.add(kind, None);
                self.bonds.push((a, two_port));
                self.bonds.push((two_port, b));
            }
            _ if a != b => self.bonds.push((a, b)),
            _ => {}
        }
    }

    fn from_draws((junctions, links, leaves, extra): Draws) -> Spec {
        let mut spec = Spec {
            elements: Vec::new(),
            bonds: Vec::new(),
        };
        let n = junctions.len();
        for &zero in &junctions {
            let kind = if zero {
                ElementKind::ZeroJunction
            } else {
                ElementKind::OneJunction
            };
            spec.add(kind, None);
        }
        for (i, &(parent, forward, via)) in links.iter().enumerate().skip(1) {
            let parent = parent as usize % i;
            let (a, b) = if forward { (parent, i) } else { (i, parent) };
            spec.link(a, b, via);
        }
        for &(a, b, via) in &extra {
            spec.link(a as usize % n, b as usize % n, via + 1);
        }
        for &(junction, leaf, outward, preference) in &leaves {
            spec.leaf(junction as usize % n, leaf, outward, preference);
        }
        for j in 0..n {
            while spec.degree(j) < 2 {
                spec.leaf(j, 2, true, 0);
            }
        }
        spec
    }

    fn leaf(&mut self, junction: usize, leaf: u8, outward: bool, preference: u8) {
        use ElementKind::*;
        let kind = [
            EffortSource,
            FlowSource,
            Resistor,
            Capacitor,
            Inertia,
            Resistor,
            Capacitor,
        ][leaf as usize % 7];
        let preference = match (kind, preference) {
            (Resistor, 1) => Some(RPreference::Conductance),
            (Resistor, 2) => Some(RPreference::Resistance),
            _ => None,
        };
        let element = self.add(kind, preference);
        let bond = if outward {
            (junction, element)
        } else {
            (element, junction)
        };
        self.bonds.push(bond);
    }

    fn degree(&self, element: usize) -> usize {
        self.bonds
            .iter()
            .filter(|&&(a, b)| a == element || b == element)
            .count()
    }

    /// Build the graph, naming elements and bonds through `names` permutations and inserting
    /// them in the order `insertion` permutations give.
    fn build(&self, name_seed: u64, insertion_seed: u64) -> BondGraph {
        let element_names = permutation(self.elements.len(), name_seed);
        let bond_names = permutation(self.bonds.len(), name_seed ^ 0x9e37_79b9);
        let mut g = BondGraph::new();
        let mut ids = vec![None; self.elements.len()];
        for k in permutation(self.elements.len(), insertion_seed) {
            let (kind, preference) = self.elements[k];
            let name = format!("{}{}", kind.symbol(false), element_names[k]);
            let mut element = Element::new(name, kind);
            element.preference = preference;
            ids[k] = Some(g.add_element(element).unwrap());
        }
        for k in permutation(self.bonds.len(), insertion_seed ^ 0x51ed) {
            let (a, b) = self.bonds[k];
            let bond = Bond::named(format!("b{}", bond_names[k]));
            g.add_bond(ids[a].unwrap(), ids[b].unwrap(), bond).unwrap();
        }
        g
    }
}

/// A permutation of `0..n` from a seed (Fisher–Yates on xorshift64).
fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut state = seed | 1;
    let mut items: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        items.swap(i, (state % (i as u64 + 1)) as usize);
    }
    items
}

fn spec_strategy() -> impl Strategy<Value = Spec> {
    (1usize..9)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(any::<bool>(), n),
                prop::collection::vec((any::<u32>(), any::<bool>(), 0u8..4), n),
                prop::collection::vec((any::<u32>(), 0u8..7, any::<bool>(), 0u8..3), 0..14),
                prop::collection::vec((any::<u32>(), any::<u32>(), 0u8..3), 0..3),
            )
        })
        .prop_map(Spec::from_draws)
}

/// The elements whose causality rule the strokes break.
fn broken_rules(g: &BondGraph, causal: &CausalGraph) -> Vec<String> {
    let mut broken = Vec::new();
    for (id, element) in g.elements() {
        let ends: Vec<(bool, BondEnd)> = g
            .bonds_at(id)
            .into_iter()
            .map(|(b, end)| (causal.stroke(b) == Some(end), end))
            .collect();
        let at = ends.iter().filter(|(at, _)| *at).count();
        let ok = match element.kind {
            ElementKind::ZeroJunction => at == 1,
            ElementKind::OneJunction => ends.len() - at == 1,
            ElementKind::Transformer => at == 1,
            ElementKind::Gyrator => at != 1,
            ElementKind::EffortSource => at == 0,
            ElementKind::FlowSource => at == ends.len(),
            _ => true,
        };
        if !ok {
            broken.push(element.name.clone());
        }
    }
    broken
}

/// The report with its index-ordered tables sorted by name.
fn by_name(mut report: CausalityReport) -> CausalityReport {
    report.bonds.sort_by(|a, b| a.bond.cmp(&b.bond));
    report.storage.sort_by(|a, b| a.element.cmp(&b.element));
    report
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn scap_strokes_every_bond_and_never_breaks_a_rule_silently(
        spec in spec_strategy(),
        name_seed in any::<u64>(),
    ) {
        let g = spec.build(name_seed, 0);
        prop_assert_eq!(g.validate(), Ok(()));
        let causal = assign(&g);
        let report = causal.report();
        for (id, _) in g.bonds() {
            prop_assert!(causal.stroke(id).is_some());
            prop_assert!(causal.basis(id).is_some());
        }
        prop_assert_eq!(report.bonds.len(), g.bond_count());
        let broken = broken_rules(&g, &causal);
        for name in &broken {
            prop_assert!(
                report.conflicts.iter().any(|c| &c.element == name),
                "rule of {} broken silently\n{}", name, report
            );
        }
        if report.is_valid() {
            prop_assert!(broken.is_empty());
        }
        let n_storage = g.elements().filter(|(_, e)| e.kind.is_storage()).count();
        prop_assert_eq!(report.states + report.derivative_storage().count(), n_storage);
        prop_assert_eq!(report.power_variables, g.distinct_power_variables());
    }

    #[test]
    fn scap_is_deterministic_and_ignores_insertion_order(
        spec in spec_strategy(),
        name_seed in any::<u64>(),
        insertion_seed in any::<u64>(),
    ) {
        let g = spec.build(name_seed, 0);
        let first = assign(&g);
        prop_assert_eq!(&assign(&g), &first);
        prop_assert_eq!(first.report().to_string(), assign(&g).report().to_string());
        let shuffled = spec.build(name_seed, insertion_seed);
        let second = assign(&shuffled);
        prop_assert_eq!(by_name(first.report().clone()), by_name(second.report().clone()));
    }
}
