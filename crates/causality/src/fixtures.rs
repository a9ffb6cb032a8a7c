//! The book's Chapter 5 systems (seed-bondgraphs.md §7) and small diagnostic graphs, built with
//! the graph API; shared by the tests.

use graph::{Bond, BondGraph, Element, ElementKind, RPreference};

use ElementKind::{
    Capacitor as C, EffortSource as Se, FlowSource as Sf, Gyrator as Gy, Inertia as I,
    OneJunction as J1, Resistor as R, Transformer as Tf, ZeroJunction as J0,
};

/// A graph from element `(name, kind)` pairs and bond `(name, from, to)` triples, in the
/// order given.
pub(crate) fn build(elements: &[(&str, ElementKind)], bonds: &[(&str, &str, &str)]) -> BondGraph {
    let mut g = BondGraph::new();
    for &(name, kind) in elements {
        g.add_element(Element::new(name, kind)).unwrap();
    }
    for &(name, from, to) in bonds {
        let from = g.element_by_name(from).unwrap();
        let to = g.element_by_name(to).unwrap();
        g.add_bond(from, to, Bond::named(name)).unwrap();
    }
    g
}

/// The same graph with an R preference set.
pub(crate) fn prefer(mut g: BondGraph, element: &str, preference: RPreference) -> BondGraph {
    let id = g.element_by_name(element).unwrap();
    g.element_mut(id).unwrap().preference = Some(preference);
    g
}

/// §7.1, Fig. 5.10: inertia load with friction, the input force as an effort source.
pub(crate) fn inertia_load() -> BondGraph {
    build(
        &[("IN", Se), ("J1", J1), ("Rf", R), ("Im", I)],
        &[("b1", "IN", "J1"), ("b2", "J1", "Rf"), ("b3", "J1", "Im")],
    )
}

/// §7.2, Fig. 5.7: the detailed cylinder, IN a flow source, OUT the load force (Se).
pub(crate) fn cylinder_detailed() -> BondGraph {
    build(
        &[
            ("IN", Sf),
            ("J0", J0),
            ("Ca", C),
            ("TF", Tf),
            ("J1a", J1),
            ("Rfa", R),
            ("J1b", J1),
            ("Ia", I),
            ("OUT", Se),
        ],
        &[
            ("b1", "IN", "J0"),
            ("b2", "J0", "Ca"),
            ("b3", "J0", "TF"),
            ("b4", "TF", "J1a"),
            ("b5", "J1a", "Rfa"),
            ("b6", "J1a", "J1b"),
            ("b7", "J1b", "Ia"),
            ("b8", "J1b", "OUT"),
        ],
    )
}

/// §7.3, Fig. 5.8: the induction motor, Rω without a preference, OUT the driven load speed
/// (Sf).
pub(crate) fn induction_motor_free_slip() -> BondGraph {
    build(
        &[
            ("SE", Se),
            ("GY", Gy),
            ("J0a", J0),
            ("Rω", R),
            ("J1a", J1),
            ("Rf", R),
            ("J1b", J1),
            ("Ix", I),
            ("J0b", J0),
            ("Ck", C),
            ("OUT", Sf),
        ],
        &[
            ("b1", "SE", "GY"),
            ("b2", "GY", "J0a"),
            ("b3", "J0a", "Rω"),
            ("b4", "J0a", "J1a"),
            ("b5", "J1a", "Rf"),
            ("b6", "J1a", "J1b"),
            ("b7", "J1b", "Ix"),
            ("b8", "J1b", "J0b"),
            ("b9", "J0b", "Ck"),
            ("b10", "J0b", "OUT"),
        ],
    )
}

/// §7.3 with the book's slip law `T = R(Δω)`: Rω prefers the resistance form.
pub(crate) fn induction_motor() -> BondGraph {
    prefer(induction_motor_free_slip(), "Rω", RPreference::Resistance)
}

/// §7.4, Fig. 5.5e: cylinder and load, IN a flow source.
pub(crate) fn cylinder_load() -> BondGraph {
    build(
        &[
            ("IN", Sf),
            ("J0", J0),
            ("Ca", C),
            ("TF", Tf),
            ("J1", J1),
            ("Rf", R),
            ("Im", I),
        ],
        &[
            ("b1", "IN", "J0"),
            ("b2", "J0", "Ca"),
            ("b3", "J0", "TF"),
            ("b4", "TF", "J1"),
            ("b5", "J1", "Rf"),
            ("b6", "J1", "Im"),
        ],
    )
}

/// The elements of §7.5, Fig. 5.12d, in the book's left-to-right order.
pub(crate) const VALVE_CYLINDER_ELEMENTS: &[(&str, ElementKind)] = &[
    ("SP", Se),
    ("J1L", J1),
    ("Rv", R),
    ("J0", J0),
    ("Ca", C),
    ("TF", Tf),
    ("J1R", J1),
    ("Rf", R),
    ("Im", I),
];

/// The bonds of §7.5, Fig. 5.12d.
pub(crate) const VALVE_CYLINDER_BONDS: &[(&str, &str, &str)] = &[
    ("b1", "SP", "J1L"),
    ("b2", "J1L", "Rv"),
    ("b3", "J1L", "J0"),
    ("b4", "J0", "Ca"),
    ("b5", "J0", "TF"),
    ("b6", "TF", "J1R"),
    ("b7", "J1R", "Rf"),
    ("b8", "J1R", "Im"),
];

/// §7.5, Fig. 5.12d with no preference on Rv (the book's Resolution B).
pub(crate) fn valve_cylinder_load_free_valve() -> BondGraph {
    build(VALVE_CYLINDER_ELEMENTS, VALVE_CYLINDER_BONDS)
}

/// §7.5, Fig. 5.12d: the valve orifice prefers `Qs = R(ΔPv)` (Resolution A).
pub(crate) fn valve_cylinder_load() -> BondGraph {
    prefer(
        valve_cylinder_load_free_valve(),
        "Rv",
        RPreference::Conductance,
    )
}

/// Two inertias rigidly coupled through a TF: Se → 1 → I1, 1 → TF → 1 → I2.
pub(crate) fn coupled_inertias() -> BondGraph {
    build(
        &[
            ("Se", Se),
            ("J1", J1),
            ("I1", I),
            ("TF", Tf),
            ("J1b", J1),
            ("I2", I),
        ],
        &[
            ("b1", "Se", "J1"),
            ("b2", "J1", "I1"),
            ("b3", "J1", "TF"),
            ("b4", "TF", "J1b"),
            ("b5", "J1b", "I2"),
        ],
    )
}

/// A flow source into R1 in parallel with R2 and R3 in series: one arbitrary choice.
pub(crate) fn resistor_network() -> BondGraph {
    build(
        &[
            ("Sf", Sf),
            ("J0", J0),
            ("R1", R),
            ("J1", J1),
            ("R2", R),
            ("R3", R),
        ],
        &[
            ("b1", "Sf", "J0"),
            ("b2", "J0", "R1"),
            ("b3", "J0", "J1"),
            ("b4", "J1", "R2"),
            ("b5", "J1", "R3"),
        ],
    )
}

/// Two effort sources on one 0-junction, which also feeds an R.
pub(crate) fn two_effort_sources() -> BondGraph {
    build(
        &[("Se1", Se), ("Se2", Se), ("J0", J0), ("R", R)],
        &[("b1", "Se1", "J0"), ("b2", "Se2", "J0"), ("b3", "J0", "R")],
    )
}
