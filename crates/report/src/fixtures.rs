//! The book's bond graphs (Dransfield 1981, Ch. 5; seed-bondgraphs §7) as test fixtures.

use graph::{Bond, BondEnd, BondGraph, BondId, Element, ElementKind, Signal, SignalSource};

use BondEnd::{From, To};
use ElementKind::*;

/// `(name, kind, modulated)`.
type ElementRow<'a> = (&'a str, ElementKind, bool);
/// `(from, to, effort, flow)`; bonds are named `b1`, `b2`… in order.
type BondRow<'a> = (&'a str, &'a str, &'a str, &'a str);

/// A bond graph from tables of elements and bonds.
pub(crate) fn build(elements: &[ElementRow<'_>], bonds: &[BondRow<'_>]) -> BondGraph {
    let mut graph = BondGraph::new();
    for &(name, kind, modulated) in elements {
        let element = Element::new(name, kind);
        let element = if modulated {
            element.modulated()
        } else {
            element
        };
        graph
            .add_element(element)
            .expect("fixture element names are unique");
    }
    for (index, &(from, to, effort, flow)) in bonds.iter().enumerate() {
        let from = graph
            .element_by_name(from)
            .expect("fixture bonds name fixture elements");
        let to = graph
            .element_by_name(to)
            .expect("fixture bonds name fixture elements");
        let bond = Bond::with_variables(format!("b{}", index + 1), effort, flow);
        graph
            .add_bond(from, to, bond)
            .expect("fixture bonds are well formed");
    }
    graph
}

/// Causal strokes by bond name, as a stroke function for `graph`.
pub(crate) fn strokes(
    graph: &BondGraph,
    table: &[(&str, BondEnd)],
) -> impl Fn(BondId) -> Option<BondEnd> + use<> {
    let by_id: Vec<(BondId, BondEnd)> = table
        .iter()
        .filter_map(|&(name, end)| graph.bond_by_name(name).map(|id| (id, end)))
        .collect();
    move |bond| {
        by_id
            .iter()
            .find(|(id, _)| *id == bond)
            .map(|&(_, end)| end)
    }
}

/// §7.4, Fig. 5.11: the simple cylinder–load system.
pub(crate) fn cylinder_load() -> BondGraph {
    build(
        &[
            ("IN", FlowSource, false),
            ("J0", ZeroJunction, false),
            ("Ca", Capacitor, false),
            ("TF", Transformer, false),
            ("J1", OneJunction, false),
            ("Rf", Resistor, false),
            ("Im", Inertia, false),
        ],
        &[
            ("IN", "J0", "Pa", "Qs"),
            ("J0", "Ca", "Pa", "Qc"),
            ("J0", "TF", "Pa", "Qa"),
            ("TF", "J1", "Fa", "Ẋm"),
            ("J1", "Rf", "Ff", "Ẋm"),
            ("J1", "Im", "Fm", "Ẋm"),
        ],
    )
}

/// The strokes of §7.4, confirmed by the book's equations.
pub(crate) const CYLINDER_LOAD_STROKES: &[(&str, BondEnd)] = &[
    ("b1", From),
    ("b2", From),
    ("b3", To),
    ("b4", To),
    ("b5", From),
    ("b6", To),
];

/// §7.5, Fig. 5.12: valve-controlled cylinder with inertia load; `Rv(Xv)` is modulated.
pub(crate) fn valve_cylinder() -> BondGraph {
    build(
        &[
            ("SP", EffortSource, false),
            ("J1L", OneJunction, false),
            ("Rv", Resistor, true),
            ("J0", ZeroJunction, false),
            ("Ca", Capacitor, false),
            ("TF", Transformer, false),
            ("J1R", OneJunction, false),
            ("Rf", Resistor, false),
            ("Im", Inertia, false),
        ],
        &[
            ("SP", "J1L", "SP", "Qs"),
            ("J1L", "Rv", "ΔPv", "Qs"),
            ("J1L", "J0", "Pa", "Qs"),
            ("J0", "Ca", "Pa", "Qc"),
            ("J0", "TF", "Pa", "Qa"),
            ("TF", "J1R", "Fa", "Ẋm"),
            ("J1R", "Rf", "Ff", "Ẋm"),
            ("J1R", "Im", "Fm", "Ẋm"),
        ],
    )
}

/// The strokes of §7.5.
pub(crate) const VALVE_CYLINDER_STROKES: &[(&str, BondEnd)] = &[
    ("b1", To),
    ("b2", To),
    ("b3", From),
    ("b4", From),
    ("b5", To),
    ("b6", To),
    ("b7", From),
    ("b8", To),
];

/// §7.3, Fig. 5.8: the induction electric motor.
pub(crate) fn motor() -> BondGraph {
    build(
        &[
            ("SE", EffortSource, false),
            ("GY", Gyrator, false),
            ("J0a", ZeroJunction, false),
            ("Rω", Resistor, false),
            ("J1a", OneJunction, false),
            ("Rf", Resistor, false),
            ("J1b", OneJunction, false),
            ("Ix", Inertia, false),
            ("J0b", ZeroJunction, false),
            ("Ck", Capacitor, false),
            ("OUT", FlowSource, false),
        ],
        &[
            ("SE", "GY", "E", "i"),
            ("GY", "J0a", "Ti", "Sω"),
            ("J0a", "Rω", "Ti", "Δω"),
            ("J0a", "J1a", "Ti", "ωx"),
            ("J1a", "Rf", "Tf", "ωx"),
            ("J1a", "J1b", "T6", "ωx"),
            ("J1b", "Ix", "Tx", "ωx"),
            ("J1b", "J0b", "To", "ωx"),
            ("J0b", "Ck", "To", "ωk"),
            ("J0b", "OUT", "To", "ωo"),
        ],
    )
}

/// The strokes of §7.3.
pub(crate) const MOTOR_STROKES: &[(&str, BondEnd)] = &[
    ("b1", To),
    ("b2", From),
    ("b3", From),
    ("b4", To),
    ("b5", From),
    ("b6", To),
    ("b7", To),
    ("b8", From),
    ("b9", From),
    ("b10", To),
];

/// After Fig. 5.13: a pump with a pilot-operated relief valve `Rr`, sensed at the cylinder
/// by a signal from the cylinder's 0-junction, feeding §7.5's valve and cylinder.
pub(crate) fn relief_valve_cylinder() -> BondGraph {
    let mut graph = build(
        &[
            ("Qp", FlowSource, false),
            ("J0p", ZeroJunction, false),
            ("Cp", Capacitor, false),
            ("Rr", Resistor, true),
            ("J1L", OneJunction, false),
            ("Rv", Resistor, true),
            ("J0", ZeroJunction, false),
            ("Ca", Capacitor, false),
            ("TF", Transformer, false),
            ("J1R", OneJunction, false),
            ("Rf", Resistor, false),
            ("Im", Inertia, false),
        ],
        &[
            ("Qp", "J0p", "Pp", "Qp"),
            ("J0p", "Cp", "Pp", "Qcp"),
            ("J0p", "Rr", "Pp", "Qr"),
            ("J0p", "J1L", "Pp", "Qs"),
            ("J1L", "Rv", "ΔPv", "Qs"),
            ("J1L", "J0", "Pa", "Qs"),
            ("J0", "Ca", "Pa", "Qc"),
            ("J0", "TF", "Pa", "Qa"),
            ("TF", "J1R", "Fa", "Ẋm"),
            ("J1R", "Rf", "Ff", "Ẋm"),
            ("J1R", "Im", "Fm", "Ẋm"),
        ],
    );
    let source = graph.element_by_name("J0").expect("fixture has J0");
    let target = graph.element_by_name("Rr").expect("fixture has Rr");
    let signal = Signal {
        name: "Pa".into(),
        source: SignalSource::Junction(source),
        target,
    };
    graph
        .add_signal(signal)
        .expect("fixture signal is well formed");
    graph
}

/// Strokes for [`relief_valve_cylinder`], by the book's rules.
pub(crate) const RELIEF_VALVE_CYLINDER_STROKES: &[(&str, BondEnd)] = &[
    ("b1", From),
    ("b2", From),
    ("b3", To),
    ("b4", To),
    ("b5", To),
    ("b6", From),
    ("b7", From),
    ("b8", To),
    ("b9", To),
    ("b10", From),
    ("b11", To),
];

/// A long transmission line: a flow source, then `segments` pairs of a 0-junction with a C
/// and a 1-junction with an I, ended by an R; `1 + 4·segments` bonds.
pub(crate) fn chain(segments: usize) -> BondGraph {
    let mut graph = BondGraph::new();
    let add = |graph: &mut BondGraph, name: String, kind| {
        graph
            .add_element(Element::new(name, kind))
            .expect("chain names are unique")
    };
    let mut previous = add(&mut graph, "Q".into(), FlowSource);
    for k in 0..segments {
        let zero = add(&mut graph, format!("J0_{k}"), ZeroJunction);
        let capacitor = add(&mut graph, format!("C{k}"), Capacitor);
        let one = add(&mut graph, format!("J1_{k}"), OneJunction);
        let inertia = add(&mut graph, format!("I{k}"), Inertia);
        for (from, to) in [
            (previous, zero),
            (zero, capacitor),
            (zero, one),
            (one, inertia),
        ] {
            let name = format!("b{}", graph.bond_count() + 1);
            graph
                .add_bond(from, to, Bond::named(name))
                .expect("chain bonds are well formed");
        }
        previous = one;
    }
    let end = add(&mut graph, "R".into(), Resistor);
    let name = format!("b{}", graph.bond_count() + 1);
    graph
        .add_bond(previous, end, Bond::named(name))
        .expect("chain bonds are well formed");
    graph
}

/// A wide graph: an effort source on a 0-junction feeding `branches` cylinders, each a TF to
/// a 1-junction with an I and an R; `1 + 4·branches` bonds, most columns `branches` tall.
pub(crate) fn star(branches: usize) -> BondGraph {
    let mut graph = BondGraph::new();
    let add = |graph: &mut BondGraph, name: String, kind| {
        graph
            .add_element(Element::new(name, kind))
            .expect("star names are unique")
    };
    let source = add(&mut graph, "SP".into(), EffortSource);
    let hub = add(&mut graph, "J0".into(), ZeroJunction);
    let bond = |graph: &mut BondGraph, from, to| {
        let name = format!("b{}", graph.bond_count() + 1);
        graph
            .add_bond(from, to, Bond::named(name))
            .expect("star bonds are well formed");
    };
    bond(&mut graph, source, hub);
    for k in 0..branches {
        let piston = add(&mut graph, format!("TF{k}"), Transformer);
        let one = add(&mut graph, format!("J1_{k}"), OneJunction);
        let mass = add(&mut graph, format!("I{k}"), Inertia);
        let friction = add(&mut graph, format!("R{k}"), Resistor);
        bond(&mut graph, hub, piston);
        bond(&mut graph, piston, one);
        bond(&mut graph, one, mass);
        bond(&mut graph, one, friction);
    }
    graph
}

/// Names and variables that need escaping in both DOT and XML.
pub(crate) fn awkward_names() -> BondGraph {
    let mut graph = build(
        &[
            ("src \"main\"", EffortSource, false),
            ("a\\b <&> 'c'", OneJunction, false),
            ("R&D", Resistor, false),
        ],
        &[
            ("src \"main\"", "a\\b <&> 'c'", "P<1>", "Q&\"2\""),
            ("a\\b <&> 'c'", "R&D", "e\\N", "f\nx"),
        ],
    );
    if let Some(id) = graph.element_by_name("R&D")
        && let Some(element) = graph.element_mut(id)
    {
        element.description = Some("leak <\"&\"> path".into());
    }
    graph
}

/// Two disconnected systems and an isolated element.
pub(crate) fn components() -> BondGraph {
    build(
        &[
            ("Fa", EffortSource, false),
            ("J1", OneJunction, false),
            ("Rf", Resistor, false),
            ("Im", Inertia, false),
            ("lonely", Capacitor, false),
            ("Sw", FlowSource, false),
            ("J0", ZeroJunction, false),
            ("Rw", Resistor, false),
            ("OUT", EffortSource, false),
        ],
        &[
            ("Fa", "J1", "Fa", "v"),
            ("J1", "Rf", "Ff", "v"),
            ("J1", "Im", "Fm", "v"),
            ("Sw", "J0", "To", "Sω"),
            ("J0", "Rw", "To", "Δω"),
            ("J0", "OUT", "To", "ωo"),
        ],
    )
}

/// Causal strokes by bond name.
pub(crate) type StrokeTable = &'static [(&'static str, BondEnd)];

/// Every fixture with its name and strokes, for tests that run on all of them.
pub(crate) fn all() -> Vec<(&'static str, BondGraph, StrokeTable)> {
    vec![
        ("cylinder_load", cylinder_load(), CYLINDER_LOAD_STROKES),
        ("valve_cylinder", valve_cylinder(), VALVE_CYLINDER_STROKES),
        ("motor", motor(), MOTOR_STROKES),
        (
            "relief_valve_cylinder",
            relief_valve_cylinder(),
            RELIEF_VALVE_CYLINDER_STROKES,
        ),
        (
            "awkward_names",
            awkward_names(),
            &[("b1", To), ("b2", From)],
        ),
        ("components", components(), &[("b1", To), ("b6", From)]),
        ("empty", BondGraph::new(), &[]),
    ]
}
