//! Adjacent like junctions merge (book §5.4): two 0-junctions joined by a bond share their
//! effort, and the bond's own flow is nobody's variable, so the two are one 0-junction; the
//! same holds for 1-junctions and their flow.

use super::{Flattener, JunctionMerge};
use crate::document::SignalOf;
use std::collections::{BTreeMap, BTreeSet};

impl Flattener<'_> {
    /// Merge every bond between like junctions that names no variable, is read by no signal
    /// and carries no port causality requirement; the junction declared first is kept.
    pub(super) fn merge_junctions(&mut self) -> Vec<JunctionMerge> {
        let order: BTreeMap<String, (usize, String)> = self
            .out
            .elements
            .iter()
            .enumerate()
            .filter(|(_, e)| e.kind == "0" || e.kind == "1")
            .map(|(i, e)| (e.name.clone(), (i, e.kind.clone())))
            .collect();
        let read: BTreeSet<&str> = self.out.signals.iter().map(|s| s.of.name()).collect();
        let required: BTreeSet<&str> = self
            .ports
            .iter()
            .filter(|p| p.requires.is_some())
            .map(|p| p.bond.as_str())
            .collect();
        let mut into: BTreeMap<String, String> = BTreeMap::new();
        let resolve = |into: &BTreeMap<String, String>, name: &str| {
            let mut current = name.to_string();
            while let Some(next) = into.get(&current) {
                current = next.clone();
            }
            current
        };
        let mut merges = Vec::new();
        let mut removed_bonds = BTreeSet::new();
        for (index, bond) in self.out.bonds.iter().enumerate() {
            let (Some((_, from_kind)), Some((_, to_kind))) =
                (order.get(&bond.from), order.get(&bond.to))
            else {
                continue;
            };
            let name = bond.name.clone().unwrap_or_default();
            let named = bond.effort.is_some() || bond.flow.is_some();
            if from_kind != to_kind
                || named
                || read.contains(&name.as_str())
                || required.contains(&name.as_str())
            {
                continue;
            }
            let (a, b) = (resolve(&into, &bond.from), resolve(&into, &bond.to));
            if a == b {
                continue; // A second bond between merged junctions: left for the builder.
            }
            let (kept, removed) = if order[&a].0 <= order[&b].0 {
                (a, b)
            } else {
                (b, a)
            };
            into.insert(removed.clone(), kept.clone());
            removed_bonds.insert(index);
            merges.push(JunctionMerge {
                kept,
                removed,
                bond: name,
            });
        }
        if merges.is_empty() {
            return merges;
        }
        let mut index = 0;
        self.out.bonds.retain(|_| {
            index += 1;
            !removed_bonds.contains(&(index - 1))
        });
        for bond in &mut self.out.bonds {
            bond.from = resolve(&into, &bond.from);
            bond.to = resolve(&into, &bond.to);
        }
        for signal in &mut self.out.signals {
            let name = resolve(&into, signal.of.name());
            signal.of = match &signal.of {
                SignalOf::Effort(_) => SignalOf::Effort(name),
                SignalOf::Flow(_) => SignalOf::Flow(name),
                SignalOf::Displacement(_) => SignalOf::Displacement(name),
                SignalOf::Momentum(_) => SignalOf::Momentum(name),
            };
        }
        for port in &mut self.ports {
            port.inner = resolve(&into, &port.inner);
            port.outer = resolve(&into, &port.outer);
        }
        self.out.elements.retain(|e| !into.contains_key(&e.name));
        merges
    }
}
