//! The book's worked examples (seed-bondgraphs.md §7), the diagnostics, and the printed forms.

use crate::fixtures::*;
use crate::*;
use graph::{BondEnd, BondGraph, ElementKind, RPreference};

/// Assign causality and check it against the book: `strokes` lists every bond with the
/// element its stroke is at (the `stroke@X` column), then the power variable and state
/// counts; all storage integral, no loops, no conflicts.
fn check_book(g: &BondGraph, strokes: &[(&str, &str)], power_variables: usize, states: usize) {
    assert_eq!(g.validate(), Ok(()));
    let causal = assign(g);
    let report = causal.report();
    assert_eq!(
        report.bonds.len(),
        strokes.len(),
        "every bond is in the table"
    );
    for &(bond, at) in strokes {
        let row = report.bond(bond).unwrap();
        assert_eq!(row.stroke_at, at, "stroke of {bond}\n{report}");
        let id = g.bond_by_name(bond).unwrap();
        assert_eq!(
            causal.stroke_at(id).map(|e| g.element(e).name.clone()),
            Some(at.to_string())
        );
        assert_eq!(causal.flow_setter(id), causal.stroke_at(id));
        assert_ne!(causal.effort_setter(id), causal.stroke_at(id));
    }
    assert_eq!(report.power_variables, power_variables);
    assert_eq!(report.states, states);
    assert!(report.all_storage_integral(), "{report}");
    assert!(report.algebraic_loops.is_empty(), "{report}");
    assert!(report.conflicts.is_empty(), "{report}");
    assert!(report.overridden_preferences.is_empty(), "{report}");
    assert!(causal.is_valid());
}

fn basis_of(g: &BondGraph, causal: &CausalGraph, bond: &str) -> Basis {
    causal.basis(g.bond_by_name(bond).unwrap()).unwrap()
}

fn el(g: &BondGraph, name: &str) -> graph::ElementId {
    g.element_by_name(name).unwrap()
}

#[test]
fn inertia_load_fig_5_10() {
    check_book(
        &inertia_load(),
        &[("b1", "J1"), ("b2", "J1"), ("b3", "Im")],
        4,
        1,
    );
}

#[test]
fn detailed_cylinder_fig_5_7() {
    check_book(
        &cylinder_detailed(),
        &[
            ("b1", "IN"),
            ("b2", "J0"),
            ("b3", "TF"),
            ("b4", "J1a"),
            ("b5", "J1a"),
            ("b6", "J1b"),
            ("b7", "Ia"),
            ("b8", "J1b"),
        ],
        10,
        2,
    );
}

const MOTOR_STROKES: &[(&str, &str)] = &[
    ("b1", "GY"),
    ("b2", "GY"),
    ("b3", "J0a"),
    ("b4", "J1a"),
    ("b5", "J1a"),
    ("b6", "J1b"),
    ("b7", "Ix"),
    ("b8", "J1b"),
    ("b9", "J0b"),
    ("b10", "OUT"),
];

#[test]
fn induction_motor_fig_5_8() {
    let g = induction_motor();
    check_book(&g, MOTOR_STROKES, 12, 2);
    // Two strokes at the GY (allowed), and the slip law T = Rω(Δω) as the book wants.
    let causal = assign(&g);
    assert_eq!(
        causal.effort_setter(g.bond_by_name("b3").unwrap()),
        Some(el(&g, "Rω"))
    );
}

/// SCAP runs the sources first, so the GY and the junctions already decide Rω: the book's
/// "rational thought" of §5.4.5 step 5 is confirmed by propagation.
#[test]
fn induction_motor_slip_is_decided_without_a_preference() {
    let g = induction_motor_free_slip();
    check_book(&g, MOTOR_STROKES, 12, 2);
    let causal = assign(&g);
    assert!(matches!(
        basis_of(&g, &causal, "b3"),
        Basis::Propagated { through, .. } if through == el(&g, "J0a")
    ));
}

#[test]
fn cylinder_load_fig_5_5e() {
    check_book(
        &cylinder_load(),
        &[
            ("b1", "IN"),
            ("b2", "J0"),
            ("b3", "TF"),
            ("b4", "J1"),
            ("b5", "J1"),
            ("b6", "Im"),
        ],
        8,
        2,
    );
}

const VALVE_STROKES: &[(&str, &str)] = &[
    ("b1", "J1L"),
    ("b2", "Rv"),
    ("b3", "J1L"),
    ("b4", "J0"),
    ("b5", "TF"),
    ("b6", "J1R"),
    ("b7", "J1R"),
    ("b8", "Im"),
];

#[test]
fn valve_cylinder_load_fig_5_12d() {
    let g = valve_cylinder_load();
    check_book(&g, VALVE_STROKES, 10, 2);
}

/// Resolution B of §5.5.4: the SP bond's stroke at the 1-junction, with the Pa–Qs bond's
/// stroke there too, leaves the Rv bond to set the flow: `Qs = R(ΔPv)` without a preference.
#[test]
fn valve_cylinder_load_resolves_without_a_preference() {
    let g = valve_cylinder_load_free_valve();
    check_book(&g, VALVE_STROKES, 10, 2);
    let causal = assign(&g);
    assert_eq!(basis_of(&g, &causal, "b1"), Basis::Source(el(&g, "SP")));
    assert!(matches!(
        basis_of(&g, &causal, "b2"),
        Basis::Propagated { through, .. } if through == el(&g, "J1L")
    ));
}

#[test]
fn simplified_motor_fig_5_4i_gives_the_slip_law() {
    // Sω → 0 → Rω, 0 → OUT with the load as an inertia: To = Rω(Δω), Δω = Sω − ωo.
    let g = build(
        &[
            ("Sω", ElementKind::FlowSource),
            ("J0", ElementKind::ZeroJunction),
            ("Rω", ElementKind::Resistor),
            ("OUT", ElementKind::Inertia),
        ],
        &[("b1", "Sω", "J0"), ("b2", "J0", "Rω"), ("b3", "J0", "OUT")],
    );
    check_book(&g, &[("b1", "Sω"), ("b2", "J0"), ("b3", "OUT")], 4, 1);
}

#[test]
fn a_preference_overridden_by_propagation_is_reported() {
    let g = prefer(valve_cylinder_load(), "Rv", RPreference::Resistance);
    let causal = assign(&g);
    let report = causal.report();
    assert!(report.is_valid());
    assert_eq!(report.bond("b2").unwrap().stroke_at, "Rv");
    let [o] = report.overridden_preferences.as_slice() else {
        panic!("one override expected\n{report}");
    };
    assert_eq!((o.element.as_str(), o.bond.as_str()), ("Rv", "b2"));
    assert_eq!(
        (o.preferred, o.actual),
        (RPreference::Resistance, RPreference::Conductance)
    );
    assert_eq!(o.forced_by, "Ca");
    assert_eq!(o.path, ["Ca", "b4", "J0", "b3", "J1L", "b2", "Rv"]);
}

#[test]
fn rigidly_coupled_inertias_give_derivative_causality() {
    let g = coupled_inertias();
    assert_eq!(g.validate(), Ok(()));
    let causal = assign(&g);
    let report = causal.report();
    assert!(
        report.is_valid(),
        "derivative causality is reported, not a conflict"
    );
    assert_eq!(
        causal.storage_causality(el(&g, "I1")),
        Some(Causality::Integral)
    );
    assert_eq!(
        causal.storage_causality(el(&g, "I2")),
        Some(Causality::Derivative)
    );
    let i2 = report.storage_element("I2").unwrap();
    assert_eq!(i2.tied_to.as_deref(), Some("I1"));
    assert_eq!(
        i2.path,
        ["I1", "b2", "J1", "b3", "TF", "b4", "J1b", "b5", "I2"]
    );
    assert_eq!(report.states, 1);
    assert_eq!(report.derivative_storage().count(), 1);
}

#[test]
fn a_capacitor_on_an_effort_source_is_tied_to_the_source() {
    use ElementKind::*;
    let g = build(
        &[
            ("SP", EffortSource),
            ("J0", ZeroJunction),
            ("Ca", Capacitor),
        ],
        &[("b1", "SP", "J0"), ("b2", "J0", "Ca")],
    );
    let report = assign(&g).report().clone();
    assert!(report.is_valid());
    let ca = report.storage_element("Ca").unwrap();
    assert_eq!(ca.causality, Causality::Derivative);
    assert_eq!(ca.tied_to.as_deref(), Some("SP"));
    assert_eq!(ca.path, ["SP", "b1", "J0", "b2", "Ca"]);
    assert_eq!(report.states, 0);
}

#[test]
fn a_resistor_network_needs_one_arbitrary_choice() {
    let g = resistor_network();
    let report = assign(&g).report().clone();
    assert!(report.is_valid());
    let [algebraic_loop] = report.algebraic_loops.as_slice() else {
        panic!("one loop expected\n{report}");
    };
    assert_eq!(algebraic_loop.choice, LoopChoice::Resistor);
    assert_eq!(algebraic_loop.chosen, "R1");
    assert_eq!(algebraic_loop.form, Some(RPreference::Conductance));
    assert_eq!(algebraic_loop.bonds, ["b2", "b3", "b4", "b5"]);
    assert_eq!(algebraic_loop.resistors, ["R1", "R2", "R3"]);
    // R1 in conductance form, R2 and R3 in resistance form.
    assert_eq!(report.bond("b2").unwrap().stroke_at, "R1");
    assert_eq!(report.bond("b4").unwrap().stroke_at, "J1");
    assert_eq!(report.bond("b5").unwrap().stroke_at, "J1");
}

/// The pump outlet node of §8.4 (no capacitance at the node): leakage Rp and relief valve Rr
/// on the node, line resistance Rb on to the line volume Cb. One implicit equation in Pp, and
/// SCAP finds it as one loop by keeping Rb in the form that decides Rp and Rr too.
#[test]
fn the_pump_node_is_one_algebraic_loop() {
    use ElementKind::*;
    let g = build(
        &[
            ("PUMP", FlowSource),
            ("Jp", ZeroJunction),
            ("Jb", OneJunction),
            ("Jv", ZeroJunction),
            ("Rv", Resistor),
            ("Rp", Resistor),
            ("Rr", Resistor),
            ("Rb", Resistor),
            ("Cb", Capacitor),
        ],
        &[
            ("b1", "PUMP", "Jp"),
            ("b4", "Jp", "Jb"),
            ("b6", "Jb", "Jv"),
            ("b8", "Jv", "Rv"),
            ("b2", "Jp", "Rp"),
            ("b3", "Jp", "Rr"),
            ("b5", "Jb", "Rb"),
            ("b7", "Jv", "Cb"),
        ],
    );
    let g = prefer(g, "Rv", RPreference::Conductance);
    let report = assign(&g).report().clone();
    assert!(
        report.is_valid() && report.all_storage_integral(),
        "{report}"
    );
    let [algebraic_loop] = report.algebraic_loops.as_slice() else {
        panic!("one loop expected\n{report}");
    };
    assert_eq!(algebraic_loop.chosen, "Rb");
    assert_eq!(algebraic_loop.form, Some(RPreference::Resistance));
    assert_eq!(algebraic_loop.bonds, ["b5", "b4", "b2", "b3"]);
    assert_eq!(algebraic_loop.resistors, ["Rb", "Rp", "Rr"]);
}

/// Se → 1a (R1) → 0 (R2) → 1b (R3, R4): R1 in series with R2 parallel to R3 + R4. SCAP keeps
/// the form of R1 that decides more (resistance: it fixes R2 too), and the series pair R3, R4
/// needs a second choice (a tie, so R3 in the conductance default).
#[test]
fn a_ladder_of_resistors_needs_two_arbitrary_choices() {
    use ElementKind::*;
    let g = build(
        &[
            ("Se", EffortSource),
            ("J1a", OneJunction),
            ("R1", Resistor),
            ("J0", ZeroJunction),
            ("R2", Resistor),
            ("J1b", OneJunction),
            ("R3", Resistor),
            ("R4", Resistor),
        ],
        &[
            ("b1", "Se", "J1a"),
            ("b2", "J1a", "R1"),
            ("b3", "J1a", "J0"),
            ("b4", "J0", "R2"),
            ("b5", "J0", "J1b"),
            ("b6", "J1b", "R3"),
            ("b7", "J1b", "R4"),
        ],
    );
    let report = assign(&g).report().clone();
    assert!(report.is_valid());
    type Row<'a> = (&'a str, Option<RPreference>, Vec<&'a str>, Vec<&'a str>);
    let loops: Vec<Row> = report
        .algebraic_loops
        .iter()
        .map(|l| {
            (
                l.chosen.as_str(),
                l.form,
                l.bonds.iter().map(String::as_str).collect(),
                l.resistors.iter().map(String::as_str).collect(),
            )
        })
        .collect();
    use RPreference::{Conductance, Resistance};
    assert_eq!(
        loops,
        [
            (
                "R1",
                Some(Resistance),
                vec!["b2", "b3", "b5", "b4"],
                vec!["R1", "R2"]
            ),
            ("R3", Some(Conductance), vec!["b6", "b7"], vec!["R3", "R4"]),
        ]
    );
}

/// Two parallel bonds between 1-junctions: the conductance default for R would set the flow
/// of J1b twice, so SCAP takes it back and uses the resistance form; the parallel pair is
/// then decided by an arbitrary bond.
#[test]
fn an_arbitrary_choice_that_conflicts_is_taken_back() {
    use ElementKind::*;
    let g = build(
        &[
            ("Se", EffortSource),
            ("J1a", OneJunction),
            ("J1b", OneJunction),
            ("R", Resistor),
        ],
        &[
            ("b1", "Se", "J1b"),
            ("p1", "J1a", "J1b"),
            ("p2", "J1a", "J1b"),
            ("b2", "J1a", "R"),
        ],
    );
    let report = assign(&g).report().clone();
    assert!(report.is_valid(), "{report}");
    assert_eq!(report.bond("b2").unwrap().stroke_at, "J1a");
    let choices: Vec<(&str, Option<RPreference>, &str)> = report
        .algebraic_loops
        .iter()
        .map(|l| (l.chosen.as_str(), l.form, l.stroke_at.as_str()))
        .collect();
    assert_eq!(
        choices,
        [
            ("R", Some(RPreference::Resistance), "J1a"),
            ("p1", None, "J1b")
        ]
    );
}

#[test]
fn two_effort_sources_on_a_0_junction_conflict() {
    let g = two_effort_sources();
    assert_eq!(g.validate(), Ok(()));
    let causal = assign(&g);
    let report = causal.report();
    assert!(!report.is_valid());
    let [conflict] = report.conflicts.as_slice() else {
        panic!("one conflict expected\n{report}");
    };
    assert_eq!(conflict.kind, ConflictKind::Source);
    assert_eq!(conflict.rule, Rule::SourceCausality);
    assert_eq!(conflict.element, "Se2");
    assert_eq!(conflict.bond.as_deref(), Some("b2"));
    assert_eq!(conflict.origin.as_deref(), Some("Se1"));
    assert_eq!(conflict.path, ["Se1", "b1", "J0", "b2", "Se2"]);
    // The earlier decision stands: Se1 sets the junction's effort, Se2's bond gets a stroke.
    assert_eq!(report.bond("b1").unwrap().stroke_at, "J0");
    assert_eq!(report.bond("b2").unwrap().stroke_at, "Se2");
    assert_eq!(report.bond("b3").unwrap().stroke_at, "R");
}

#[test]
fn a_junction_over_constrained_by_storage_is_a_conflict() {
    use ElementKind::*;
    // Two parallel bonds between 0-junctions: the C sets the effort of J0b twice over.
    let g = build(
        &[
            ("Ca", Capacitor),
            ("J0a", ZeroJunction),
            ("J0b", ZeroJunction),
            ("R", Resistor),
        ],
        &[
            ("b1", "J0a", "Ca"),
            ("p1", "J0a", "J0b"),
            ("p2", "J0a", "J0b"),
            ("b2", "J0b", "R"),
        ],
    );
    let report = assign(&g).report().clone();
    let [conflict] = report.conflicts.as_slice() else {
        panic!("one conflict expected\n{report}");
    };
    assert_eq!(conflict.kind, ConflictKind::Storage);
    assert_eq!(conflict.rule, Rule::ZeroJunction);
    assert_eq!(conflict.element, "J0b");
    assert_eq!(conflict.bond.as_deref(), Some("p2"));
    assert_eq!(
        conflict.path,
        ["Ca", "b1", "J0a", "p1", "J0b", "p2", "J0a", "b1", "Ca"]
    );
}

#[test]
fn a_tf_looped_back_on_its_junction_is_a_conflict() {
    use ElementKind::*;
    let g = build(
        &[
            ("Se", EffortSource),
            ("J0", ZeroJunction),
            ("TF", Transformer),
        ],
        &[("b1", "Se", "J0"), ("b2", "J0", "TF"), ("b3", "TF", "J0")],
    );
    let report = assign(&g).report().clone();
    let [conflict] = report.conflicts.as_slice() else {
        panic!("one conflict expected\n{report}");
    };
    assert_eq!(conflict.kind, ConflictKind::Source);
    assert_eq!(conflict.rule, Rule::Transformer);
    assert_eq!(conflict.element, "TF");
    assert_eq!(
        conflict.path,
        ["Se", "b1", "J0", "b2", "TF", "b3", "J0", "b1", "Se"]
    );
}

#[test]
fn a_free_junction_ring_is_decided_by_an_arbitrary_bond() {
    use ElementKind::*;
    let g = build(
        &[
            ("Sf", FlowSource),
            ("J0a", ZeroJunction),
            ("J1a", OneJunction),
            ("J0b", ZeroJunction),
            ("J1b", OneJunction),
        ],
        &[
            ("b0", "Sf", "J0a"),
            ("r1", "J0a", "J1a"),
            ("r2", "J1a", "J0b"),
            ("r3", "J0b", "J1b"),
            ("r4", "J1b", "J0a"),
        ],
    );
    let causal = assign(&g);
    let report = causal.report();
    assert!(report.is_valid(), "{report}");
    let [algebraic_loop] = report.algebraic_loops.as_slice() else {
        panic!("one loop expected\n{report}");
    };
    assert_eq!(algebraic_loop.choice, LoopChoice::Bond);
    assert_eq!(algebraic_loop.chosen, "r1");
    assert_eq!(algebraic_loop.bonds, ["r1", "r4", "r2", "r3"]);
    assert!(algebraic_loop.resistors.is_empty());
    assert_eq!(report.bond("r1").unwrap().stroke_end, BondEnd::To);
}

#[test]
fn malformed_graphs_are_reported_not_panicked_on() {
    use ElementKind::*;
    let g = build(
        &[
            ("Se", EffortSource),
            ("J0", ZeroJunction),
            ("TF", Transformer),
            ("C1", Capacitor),
            ("C2", Capacitor),
            ("lonely", OneJunction),
        ],
        &[
            ("b1", "Se", "J0"),
            ("b2", "Se", "TF"),
            ("b3", "TF", "C1"),
            ("b4", "TF", "C2"),
            ("b5", "J0", "TF"),
        ],
    );
    let causal = assign(&g);
    let report = causal.report();
    let structural: Vec<&str> = report
        .conflicts
        .iter()
        .filter(|c| c.kind == ConflictKind::Structure)
        .map(|c| c.element.as_str())
        .collect();
    assert_eq!(structural, ["Se", "TF", "lonely"]);
    for (id, _) in g.bonds() {
        assert!(causal.stroke(id).is_some());
    }
    let empty = assign(&BondGraph::new());
    assert!(empty.is_valid());
    assert_eq!(empty.report().power_variables, 0);
    assert_eq!(empty.stroke(graph::BondId::new(0)), None);
    assert_eq!(empty.effort_setter(graph::BondId::new(0)), None);
}

#[test]
fn insertion_order_does_not_matter() {
    let forward = valve_cylinder_load_free_valve();
    let mut elements = VALVE_CYLINDER_ELEMENTS.to_vec();
    let mut bonds = VALVE_CYLINDER_BONDS.to_vec();
    elements.reverse();
    bonds.reverse();
    let backward = build(&elements, &bonds);
    let mut a = assign(&forward).report().clone();
    let mut b = assign(&backward).report().clone();
    assert_ne!(
        a.bonds, b.bonds,
        "the tables follow each graph's own index order"
    );
    a.bonds.sort_by(|x, y| x.bond.cmp(&y.bond));
    b.bonds.sort_by(|x, y| x.bond.cmp(&y.bond));
    a.storage.sort_by(|x, y| x.element.cmp(&y.element));
    b.storage.sort_by(|x, y| x.element.cmp(&y.element));
    assert_eq!(a, b);
}

#[test]
fn the_causal_graph_round_trips_through_json() {
    let causal = assign(&two_effort_sources());
    let json = serde_json::to_string(&causal).unwrap();
    let back: CausalGraph = serde_json::from_str(&json).unwrap();
    assert_eq!(back, causal);
}

#[test]
fn report_table_valve_cylinder_load() {
    insta::assert_snapshot!(assign(&valve_cylinder_load()).report().to_string());
}

#[test]
fn report_table_two_effort_sources() {
    insta::assert_snapshot!(assign(&two_effort_sources()).report().to_string());
}

#[test]
fn report_table_coupled_inertias_and_loop() {
    let mut text = assign(&coupled_inertias()).report().to_string();
    text.push('\n');
    text.push_str(&assign(&resistor_network()).report().to_string());
    insta::assert_snapshot!(text);
}

#[test]
fn report_json_inertia_load() {
    insta::assert_json_snapshot!(assign(&inertia_load()).report());
}
