//! End-to-end: the book's Chapter 5 worked examples, loaded from `examples/*.hbm`, get the
//! causal strokes of the book's figures (seed-bondgraphs.md §7) and the book's count of power
//! variables (§9.1).

use std::path::PathBuf;

fn example(name: &str) -> hydrobond::Checked {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples")
        .join(name);
    match hydrobond::check_file(&path) {
        Ok(checked) => checked,
        Err(error) => panic!("{name}: {error}"),
    }
}

/// Assert, for every bond `(name, from, to, stroke at)`, the power direction and the element
/// at the stroke end; then the power-variable count and a clean report.
fn assert_book_strokes(name: &str, table: &[(&str, &str, &str, &str)], power_variables: usize) {
    let checked = example(name);
    let graph = &checked.graph;
    assert_eq!(graph.bond_count(), table.len(), "{name}: bond count");
    for (bond_name, from, to, stroke_at) in table {
        let bond = graph
            .bond_by_name(bond_name)
            .unwrap_or_else(|| panic!("{name}: no bond {bond_name}"));
        let (f, t) = graph.ends(bond);
        assert_eq!(
            (
                graph.element(f).name.as_str(),
                graph.element(t).name.as_str()
            ),
            (*from, *to),
            "{name}: power direction of {bond_name}"
        );
        let end = checked
            .causal
            .stroke(bond)
            .unwrap_or_else(|| panic!("{name}: {bond_name} has no stroke"));
        let at = &graph.element(graph.element_at(bond, end)).name;
        assert_eq!(at, stroke_at, "{name}: stroke of {bond_name}");
    }
    assert_eq!(
        graph.distinct_power_variables(),
        power_variables,
        "{name}: distinct power variables"
    );
    let report = checked.causal.report();
    assert!(report.is_valid(), "{name}: conflicts\n{report}");
    assert!(report.algebraic_loops.is_empty(), "{name}: loops\n{report}");
    assert!(
        report.storage.iter().all(|s| s.is_integral()),
        "{name}: derivative causality\n{report}"
    );
}

#[test]
fn inertia_load_with_friction_fig_5_10() {
    assert_book_strokes(
        "inertia_load.hbm",
        &[
            ("b1", "IN", "J1", "J1"),
            ("b2", "J1", "Rf", "J1"),
            ("b3", "J1", "Im", "Im"),
        ],
        4,
    );
}

#[test]
fn detailed_cylinder_fig_5_7() {
    assert_book_strokes(
        "cylinder_detailed.hbm",
        &[
            ("b1", "IN", "J0", "IN"),
            ("b2", "J0", "Ca", "J0"),
            ("b3", "J0", "TF", "TF"),
            ("b4", "TF", "J1a", "J1a"),
            ("b5", "J1a", "Rfa", "J1a"),
            ("b6", "J1a", "J1b", "J1b"),
            ("b7", "J1b", "Ia", "Ia"),
            ("b8", "J1b", "OUT", "J1b"),
        ],
        10,
    );
}

#[test]
fn induction_motor_fig_5_8() {
    assert_book_strokes(
        "induction_motor.hbm",
        &[
            ("b1", "SE", "GY", "GY"),
            ("b2", "GY", "J0a", "GY"),
            ("b3", "J0a", "Rw", "J0a"),
            ("b4", "J0a", "J1a", "J1a"),
            ("b5", "J1a", "Rf", "J1a"),
            ("b6", "J1a", "J1b", "J1b"),
            ("b7", "J1b", "Ix", "Ix"),
            ("b8", "J1b", "J0b", "J1b"),
            ("b9", "J0b", "Ck", "J0b"),
            ("b10", "J0b", "OUT", "OUT"),
        ],
        12,
    );
}

#[test]
fn simple_cylinder_load_fig_5_5e() {
    assert_book_strokes(
        "cylinder_load.hbm",
        &[
            ("b1", "IN", "J0", "IN"),
            ("b2", "J0", "Ca", "J0"),
            ("b3", "J0", "TF", "TF"),
            ("b4", "TF", "J1", "J1"),
            ("b5", "J1", "Rf", "J1"),
            ("b6", "J1", "Im", "Im"),
        ],
        8,
    );
}

#[test]
fn valve_cylinder_load_fig_5_12d() {
    assert_book_strokes(
        "valve_cylinder_load.hbm",
        &[
            ("b1", "SP", "J1L", "J1L"),
            ("b2", "J1L", "Rv", "Rv"),
            ("b3", "J1L", "J0", "J1L"),
            ("b4", "J0", "Ca", "J0"),
            ("b5", "J0", "TF", "TF"),
            ("b6", "TF", "J1R", "J1R"),
            ("b7", "J1R", "Rf", "J1R"),
            ("b8", "J1R", "Im", "Im"),
        ],
        10,
    );
}
