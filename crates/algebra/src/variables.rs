//! Distinct power variables: the bond slots that junctions share, found by union–find.
//!
//! Every bond has two slots, its effort and its flow. A 0-junction merges the efforts of all its
//! bonds (common effort), a 1-junction merges their flows (common flow). What is left are the
//! book's "power state variables" (§5.5): `2·bonds − Σ junctions (degree − 1)` of them for a
//! junction structure without cycles.

use crate::error::AlgebraError;
use crate::strokes::{Strokes, bond_bound};
use graph::{BondGraph, BondId, ElementId, ElementKind};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// The index of a variable in [`crate::EquationSet::variables`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct VariableId(pub u32);

impl VariableId {
    /// The id as an index into [`crate::EquationSet::variables`].
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What a variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum VariableKind {
    /// An effort (pressure, force, torque, voltage): a power variable.
    Effort,
    /// A flow (flowrate, velocity, angular velocity, current): a power variable.
    Flow,
    /// A displacement `∫flow dt` (a piston position): an auxiliary variable.
    Displacement,
    /// A momentum `∫effort dt`: an auxiliary variable.
    Momentum,
}

impl VariableKind {
    /// Effort or flow: one of the book's power state variables, each the object of exactly
    /// one equation.
    pub fn is_power(self) -> bool {
        matches!(self, VariableKind::Effort | VariableKind::Flow)
    }

    /// `effort`, `flow`, `displacement` or `momentum`.
    pub fn word(self) -> &'static str {
        match self {
            VariableKind::Effort => "effort",
            VariableKind::Flow => "flow",
            VariableKind::Displacement => "displacement",
            VariableKind::Momentum => "momentum",
        }
    }
}

/// One distinct variable of the equation set.
///
/// A power variable is a class of bond slots joined by junctions. Its name is the user's name
/// (a bond `effort`/`flow` name not of the default `e_<bond>`/`f_<bond>` form), preferring the
/// name on the bond that *sets* the variable (the bond whose setting element is not a junction
/// sharing it); every other name in the class is an alias, and laws that use an alias read the
/// variable.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Variable {
    /// The name equations print.
    pub name: String,
    /// Other names of the same variable on other bonds (default names included), sorted.
    pub aliases: Vec<String>,
    /// Effort, flow, displacement or momentum.
    pub kind: VariableKind,
    /// The bonds that carry it (for an auxiliary variable: the bonds of the power variable it
    /// integrates), in bond order.
    pub bonds: Vec<String>,
}

/// Which slot of a bond.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum Slot {
    Effort,
    Flow,
}

/// The union–find result: the class of each bond slot, and each class's bonds.
#[derive(Debug, Clone)]
pub(crate) struct Classes {
    /// Per `2·bond + slot`: the class index.
    slot_class: Vec<u32>,
    /// Per class: its kind and its bonds in bond order.
    pub(crate) members: Vec<(Slot, Vec<BondId>)>,
}

impl Classes {
    /// Merge the slots of `graph`: efforts at 0-junctions, flows at 1-junctions.
    pub(crate) fn of(graph: &BondGraph) -> Classes {
        let bound = bond_bound(graph);
        let mut parent: Vec<u32> = (0..2 * bound as u32).collect();
        for (id, element) in graph.elements() {
            let slot = match element.kind {
                ElementKind::ZeroJunction => Slot::Effort,
                ElementKind::OneJunction => Slot::Flow,
                _ => continue,
            };
            let bonds = graph.bonds_at(id);
            if let Some(((first, _), rest)) = bonds.split_first() {
                for (other, _) in rest {
                    union(
                        &mut parent,
                        slot_index(*first, slot),
                        slot_index(*other, slot),
                    );
                }
            }
        }
        let mut root_class: HashMap<u32, u32> = HashMap::new();
        let mut slot_class = vec![u32::MAX; 2 * bound];
        let mut members: Vec<(Slot, Vec<BondId>)> = Vec::new();
        for (bond, _) in graph.bonds() {
            for slot in [Slot::Effort, Slot::Flow] {
                let index = slot_index(bond, slot);
                let root = find(&mut parent, index);
                let class = *root_class.entry(root).or_insert_with(|| {
                    members.push((slot, Vec::new()));
                    (members.len() - 1) as u32
                });
                slot_class[index as usize] = class;
                members[class as usize].1.push(bond);
            }
        }
        Classes {
            slot_class,
            members,
        }
    }

    /// The class of one slot.
    pub(crate) fn class(&self, bond: BondId, slot: Slot) -> VariableId {
        VariableId(self.slot_class[slot_index(bond, slot) as usize])
    }

    /// Number of classes.
    pub(crate) fn len(&self) -> usize {
        self.members.len()
    }
}

fn slot_index(bond: BondId, slot: Slot) -> u32 {
    2 * bond.index() as u32 + u32::from(slot == Slot::Flow)
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let grand = parent[parent[i as usize] as usize];
        parent[i as usize] = grand;
        i = grand;
    }
    i
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        let (low, high) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[high as usize] = low;
    }
}

/// The element that sets a slot: effort is directed at the stroke, so the effort is set by the
/// element at the end *without* the stroke and the flow by the element at the stroke end.
pub(crate) fn setter(graph: &BondGraph, strokes: &Strokes, bond: BondId, slot: Slot) -> ElementId {
    let end = strokes.end(bond);
    match slot {
        Slot::Effort => graph.element_at(bond, end.opposite()),
        Slot::Flow => graph.element_at(bond, end),
    }
}

/// Whether `kind` shares (merges) the variable in `slot` across its bonds.
fn shares(kind: ElementKind, slot: Slot) -> bool {
    matches!(
        (kind, slot),
        (ElementKind::ZeroJunction, Slot::Effort) | (ElementKind::OneJunction, Slot::Flow)
    )
}

/// A bond's name for one of its slots, and whether it is the user's (not `e_<bond>`/`f_<bond>`).
fn slot_name(graph: &BondGraph, bond: BondId, slot: Slot) -> (&str, bool) {
    let b = graph.bond(bond);
    let (name, prefix) = match slot {
        Slot::Effort => (b.effort.as_str(), "e_"),
        Slot::Flow => (b.flow.as_str(), "f_"),
    };
    let default = name.strip_prefix(prefix) == Some(b.name.as_str());
    (name, !default)
}

/// The setting bond of each class: the one slot whose setter does not share the variable.
///
/// A class with no such slot, or with two, breaks the junction rules; the error names its bonds.
pub(crate) fn setting_bonds(
    graph: &BondGraph,
    strokes: &Strokes,
    classes: &Classes,
) -> Result<Vec<BondId>, AlgebraError> {
    let mut out = Vec::with_capacity(classes.len());
    for (slot, bonds) in &classes.members {
        let mut setters = bonds.iter().filter(|b| {
            !shares(
                graph.element(setter(graph, strokes, **b, *slot)).kind,
                *slot,
            )
        });
        let first = setters.next();
        let second = setters.next();
        match (first, second) {
            (Some(b), None) => out.push(*b),
            _ => {
                let (name, _) = slot_name(graph, bonds[0], *slot);
                let how = if first.is_none() {
                    "nothing sets it"
                } else {
                    "two elements set it"
                };
                return Err(AlgebraError::CausalConflict {
                    element: name.to_string(),
                    symbol: "variable".to_string(),
                    reason: format!("{how} (bonds {})", bond_list(graph, bonds)),
                });
            }
        }
    }
    Ok(out)
}

/// Name the classes and collect their aliases.
pub(crate) fn name_classes(
    graph: &BondGraph,
    classes: &Classes,
    setting: &[BondId],
) -> Result<Vec<Variable>, AlgebraError> {
    let mut variables = Vec::with_capacity(classes.len());
    let mut owner: HashMap<String, usize> = HashMap::new();
    for (index, ((slot, bonds), setting_bond)) in classes.members.iter().zip(setting).enumerate() {
        let (set_name, set_is_user) = slot_name(graph, *setting_bond, *slot);
        let name = if set_is_user {
            set_name.to_string()
        } else {
            bonds
                .iter()
                .map(|b| slot_name(graph, *b, *slot))
                .find(|(_, user)| *user)
                .map_or(set_name, |(n, _)| n)
                .to_string()
        };
        let mut aliases: Vec<String> = bonds
            .iter()
            .map(|b| slot_name(graph, *b, *slot).0.to_string())
            .filter(|n| *n != name)
            .collect();
        aliases.sort();
        aliases.dedup();
        for n in std::iter::once(&name).chain(&aliases) {
            if let Some(&other) = owner.get(n)
                && other != index
            {
                return Err(AlgebraError::VariableNameClash {
                    name: n.clone(),
                    first: bond_list(graph, &classes.members[other].1),
                    second: bond_list(graph, bonds),
                });
            }
            owner.insert(n.clone(), index);
        }
        variables.push(Variable {
            name,
            aliases,
            kind: match slot {
                Slot::Effort => VariableKind::Effort,
                Slot::Flow => VariableKind::Flow,
            },
            bonds: bonds.iter().map(|b| graph.bond(*b).name.clone()).collect(),
        });
    }
    Ok(variables)
}

/// `b1, b2, b3`.
pub(crate) fn bond_list(graph: &BondGraph, bonds: &[BondId]) -> String {
    bonds
        .iter()
        .map(|b| graph.bond(*b).name.as_str())
        .collect::<Vec<_>>()
        .join(", ")
}
