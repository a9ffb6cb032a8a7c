//! Tests of the whole crate: the example files, JSON, building, diagnostics, robustness.

use crate::{InputFunction, Model, SignalOf, load, parse};
use graph::{BondGraph, ElementKind, Law, RPreference, SignalSource};
use std::collections::BTreeSet;

/// Parse and build `text`, returning the rendered diagnostics, or `ok`.
fn check(text: &str) -> String {
    match parse("m.hbm", text).and_then(|m| m.to_bond_graph()) {
        Ok(_) => "ok".to_string(),
        Err(e) => e.to_string(),
    }
}

/// Parse and build `text`, which must be valid.
fn build(text: &str) -> BondGraph {
    match parse("m.hbm", text).and_then(|m| m.to_bond_graph()) {
        Ok(graph) => graph,
        Err(e) => panic!("expected a valid model, got:\n{e}"),
    }
}

fn example_path(name: &str) -> String {
    format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// One of the book's worked examples (seed-bondgraphs.md §7) and what its table says.
struct Example {
    file: &'static str,
    elements: usize,
    bonds: usize,
    /// Distinct power variables (the book's count of power state equations).
    variables: usize,
    /// Each bond's effort / flow names, in the table's row order (b1, b2, …).
    names: &'static [(&'static str, &'static str)],
}

const fn example(
    file: &'static str,
    elements: usize,
    bonds: usize,
    variables: usize,
    names: &'static [(&'static str, &'static str)],
) -> Example {
    Example {
        file,
        elements,
        bonds,
        variables,
        names,
    }
}

const EXAMPLES: [Example; 5] = [
    example(
        "inertia_load.hbm",
        4,
        3,
        4,
        &[("Fa", "Xm_dot"), ("Ff", "Xm_dot"), ("Fm", "Xm_dot")],
    ),
    example(
        "cylinder_detailed.hbm",
        9,
        8,
        10,
        &[
            ("P", "Q"),
            ("P", "Qc"),
            ("P", "Qa"),
            ("F", "Xa_dot"),
            ("Ffa", "Xa_dot"),
            ("F1", "Xa_dot"),
            ("F2", "Xa_dot"),
            ("Fa", "Xa_dot"),
        ],
    ),
    example(
        "induction_motor.hbm",
        11,
        10,
        12,
        &[
            ("E", "i"),
            ("Ti", "Sw"),
            ("Ti", "dw"),
            ("Ti", "wx"),
            ("Tf", "wx"),
            ("T6", "wx"),
            ("Tx", "wx"),
            ("To", "wx"),
            ("To", "wk"),
            ("To", "wo"),
        ],
    ),
    example(
        "cylinder_load.hbm",
        7,
        6,
        8,
        &[
            ("Pa", "Qs"),
            ("Pa", "Qc"),
            ("Pa", "Qa"),
            ("Fa", "Xm_dot"),
            ("Ff", "Xm_dot"),
            ("Fm", "Xm_dot"),
        ],
    ),
    example(
        "valve_cylinder_load.hbm",
        9,
        8,
        10,
        &[
            ("SP", "Qs"),
            ("dPv", "Qs"),
            ("Pa", "Qs"),
            ("Pa", "Qc"),
            ("Pa", "Qa"),
            ("Fa", "Xm_dot"),
            ("Ff", "Xm_dot"),
            ("Fm", "Xm_dot"),
        ],
    ),
];

#[test]
fn every_example_builds_with_the_books_counts_and_names() {
    for Example {
        file,
        elements,
        bonds,
        variables,
        names,
    } in EXAMPLES
    {
        let graph = load(example_path(file))
            .and_then(|m| m.to_bond_graph())
            .unwrap_or_else(|e| panic!("{file}:\n{e}"));
        assert_eq!(graph.element_count(), elements, "{file}");
        assert_eq!(graph.bond_count(), bonds, "{file}");
        assert_eq!(graph.distinct_power_variables(), variables, "{file}");
        let mut distinct = BTreeSet::new();
        for (i, (effort, flow)) in names.iter().enumerate() {
            let name = format!("b{}", i + 1);
            let bond = graph
                .bond_by_name(&name)
                .unwrap_or_else(|| panic!("{file}: no {name}"));
            let bond = graph.bond(bond);
            assert_eq!(
                (bond.effort.as_str(), bond.flow.as_str()),
                (*effort, *flow),
                "{file} {name}"
            );
            distinct.insert(*effort);
            distinct.insert(*flow);
        }
        // One name per distinct power variable: junction sharing is in the names too.
        assert_eq!(distinct.len(), variables, "{file}");
        for (_, element) in graph.elements() {
            assert!(
                element.kind.is_junction() || element.law.is_some(),
                "{file}: {} has no law",
                element.name
            );
        }
    }
}

#[test]
fn diagnostic_examples_build_so_that_causality_can_report_on_them() {
    for (file, elements, bonds) in [
        ("diagnostics/derivative_causality.hbm", 7, 6),
        ("diagnostics/algebraic_loop.hbm", 9, 8),
        ("diagnostics/source_conflict.hbm", 4, 3),
    ] {
        let graph = load(example_path(file))
            .and_then(|m| m.to_bond_graph())
            .unwrap_or_else(|e| panic!("{file}:\n{e}"));
        assert_eq!(
            (graph.element_count(), graph.bond_count()),
            (elements, bonds),
            "{file}"
        );
    }
}

#[test]
fn text_and_json_give_equal_models_and_identical_graphs() {
    let files = EXAMPLES.iter().map(|e| e.file).chain([
        "diagnostics/derivative_causality.hbm",
        "diagnostics/algebraic_loop.hbm",
        "diagnostics/source_conflict.hbm",
    ]);
    for file in files {
        let text_model = load(example_path(file)).unwrap_or_else(|e| panic!("{e}"));
        let json = text_model.to_json();
        let json_model = Model::from_json("m.json", &json).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(json_model, text_model, "{file}");
        assert_eq!(json_model.to_json(), json, "{file}");
        let from_text = text_model.to_bond_graph().unwrap_or_else(|e| panic!("{e}"));
        let from_json = json_model.to_bond_graph().unwrap_or_else(|e| panic!("{e}"));
        let a = serde_json::to_string(&from_text).unwrap();
        let b = serde_json::to_string(&from_json).unwrap();
        assert_eq!(a, b, "{file}");
    }
}

#[test]
fn load_reads_json_by_extension() {
    let dir = std::env::temp_dir().join(format!("hydrobond-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text_model = load(example_path("cylinder_load.hbm")).unwrap();
    let path = dir.join("cylinder_load.json");
    std::fs::write(&path, text_model.to_json()).unwrap();
    assert_eq!(load(&path).unwrap(), text_model);
    let missing = load(dir.join("missing.hbm")).unwrap_err().to_string();
    assert!(
        missing.contains("missing.hbm: error: cannot read the model file"),
        "{missing}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn json_errors_have_positions() {
    let err = Model::from_json("m.json", "{\n  \"elements\": [{\"kind\": \"R\"}]\n}").unwrap_err();
    insta::assert_snapshot!(err.to_string());
    let err =
        Model::from_json("m.json", r#"{"params": [{"name": "A", "value": "x mm"}]}"#).unwrap_err();
    assert!(
        err.to_string()
            .contains("expected a number with an optional unit"),
        "{err}"
    );
}

#[test]
fn the_valve_cylinder_model_reads_like_the_book() {
    let model = load(example_path("valve_cylinder_load.hbm")).unwrap();
    let graph = model.to_bond_graph().unwrap();
    let rv = graph.element(graph.element_by_name("Rv").unwrap());
    assert_eq!(rv.preference, Some(RPreference::Conductance));
    let Some(Law::FlowOfEffort(q)) = rv.law else {
        panic!("{:?}", rv.law)
    };
    assert_eq!(graph.exprs.display(q).to_string(), "K*Xv*ssqrt(dPv)");
    let ps = &graph.parameters()["Ps"];
    assert_eq!((ps.value, ps.unit.as_str()), (14e6, "MPa"));
    assert_eq!(ps.dimension, expr::units::Dimension::PRESSURE);
    assert_eq!(
        ps.description.as_deref(),
        Some("supply pressure (the source SP)")
    );
    // The ramp input in SI: 0 before 10 ms, 1 mm at 35 ms, 2 mm from 60 ms.
    let xv = graph.inputs()["Xv"].value;
    for (t, expected) in [(0.0, 0.0), (0.035, 1e-3), (0.5, 2e-3)] {
        let v = graph.exprs.eval(xv, &|n| (n == "t").then_some(t)).unwrap();
        assert!((v - expected).abs() < 1e-12, "Xv({t}) = {v}");
    }
    assert_eq!(
        model.title.as_deref(),
        Some("Valve-controlled cylinder with inertia load (Fig. 5.12d)")
    );
    let ca = graph.element(graph.element_by_name("Ca").unwrap());
    assert!(matches!(ca.law, Some(Law::Capacitance(_))));
}

#[test]
fn law_objects_choose_the_form() {
    let graph = build(
        "\
param K = 1
param A = 1 m^2
input x = sine(amplitude: 1 mm, frequency: 2 Hz)
Se S   e = K
R  R1  f = K*e
R  R2  e = K*f
C  C1  C = K
C  C2  e = K*q
I  I1  I = K
I  I2  f = p/K
TF T   modulus = A
bond S -> 1:J [b1] -> R1 [b2]
bond J -> 0:Z [b3] -> R2 [b4]
bond Z -> C1
bond Z -> C2
bond J -> I1
bond J -> T -> 1:K -> I2
",
    );
    let law = |name: &str| {
        graph
            .element(graph.element_by_name(name).unwrap())
            .law
            .unwrap()
    };
    assert!(matches!(law("S"), Law::Source(_)));
    assert!(matches!(law("R1"), Law::FlowOfEffort(_)));
    assert!(matches!(law("R2"), Law::EffortOfFlow(_)));
    assert!(matches!(law("C1"), Law::Capacitance(_)));
    assert!(matches!(law("C2"), Law::EffortOfDisplacement(_)));
    assert!(matches!(law("I1"), Law::Inertance(_)));
    assert!(matches!(law("I2"), Law::FlowOfMomentum(_)));
    assert!(matches!(law("T"), Law::Modulus(_)));
    // `e` and `f` are replaced by the element's own bond variables.
    let shown = |name: &str| graph.exprs.display(law(name).expr()).to_string();
    assert_eq!(shown("R1"), "K*e_b2");
    assert_eq!(shown("R2"), "K*f_b4");
    assert_eq!(shown("C2"), "K*q");
    let sine = graph.inputs()["x"].value;
    assert_eq!(
        graph.exprs.display(sine).to_string(),
        "sine(t, 0.001, 2, 0, 0)"
    );
}

#[test]
fn unnamed_variables_follow_junction_sharing_and_default_to_the_first_bond() {
    let graph = build(
        "\
Sf Q    flow = 1
C  Ca   C = 1
R  Rf   e = 2*f
bond Q -> 0:J0 -> 1:J1 [Fx / _] -> Rf
bond J0 -> Ca
",
    );
    let names: Vec<(String, String, String)> = graph
        .bonds()
        .map(|(_, b)| (b.name.clone(), b.effort.clone(), b.flow.clone()))
        .collect();
    // b2 names J0's common effort for b1, b2 and b4; b2 and b3 share J1's flow.
    let expected = [
        ("b1", "Fx", "f_b1"),
        ("b2", "Fx", "f_b2"),
        ("b3", "e_b3", "f_b2"),
        ("b4", "Fx", "f_b4"),
    ];
    let expected: Vec<(String, String, String)> = expected
        .iter()
        .map(|(a, b, c)| (a.to_string(), b.to_string(), c.to_string()))
        .collect();
    assert_eq!(names, expected);
}

#[test]
fn signals_tables_and_derived_parameters() {
    let model = parse(
        "m.hbm",
        "\
param V0 = 0.25 L
param B  = 1.4 GPa
param A  = 10 cm^2
param C0 = V0/B
table Cd = [0 mm: 0.6, 2 mm: 0.7]
input Xv = table [0 s: 0 mm, 10 ms: 2 mm]
Sf Qin   flow = 1e-4
C  Ca    C = (V0 + A*Xm)/B + 0*C0
R  Rr    Qr = Cd(Xv)*ssqrt(Pa1)
TF TF    modulus = A
I  M     I = 1
bond Qin -> 0:J0 [Pa / _] -> TF -> 1:J1 -> M
bond J0 -> Ca
bond J0 -> Rr [_ / Qr]
signal Xm = displacement of b3 -> Ca
signal Pa1 = effort of J0 -> Rr
",
    )
    .unwrap();
    assert_eq!(model.signals[0].of, SignalOf::Displacement("b3".into()));
    assert!(matches!(model.inputs[0].function, InputFunction::Table(ref p) if p.len() == 2));
    let graph = model.to_bond_graph().unwrap();
    let signals = graph.signals();
    assert_eq!(signals.len(), 2);
    assert!(matches!(signals[0].source, SignalSource::Displacement(_)));
    let j0 = graph.element_by_name("J0").unwrap();
    assert_eq!(signals[1].source, SignalSource::Junction(j0));
    assert_eq!(graph.derived_parameters()[0].name, "C0");
    assert!((graph.parameters()["A"].value - 1e-3).abs() < 1e-15);
    let xv = graph.inputs()["Xv"].value;
    let v = graph
        .exprs
        .eval(xv, &|n| (n == "t").then_some(0.005))
        .unwrap();
    assert!((v - 1e-3).abs() < 1e-12, "{v}");
    assert_eq!(graph.exprs.tables().len(), 2);
}

#[test]
fn junction_kinds_and_inline_declarations() {
    let model = parse(
        "m.hbm",
        "\
Se S effort = 1
R R1 e = f
0 Jz
bond S -> 1:J1 -> Jz -> R1
bond J1 -> 1:J1 [b9]
",
    );
    // A junction bonded to itself is caught by the builder.
    let err = model.unwrap().to_bond_graph().unwrap_err().to_string();
    assert!(err.contains("bond `b9` joins `J1` to itself"), "{err}");
    let model = parse("m.hbm", "0 Jz\nbond A -> 1:Jz\n");
    let err = model.unwrap_err().to_string();
    assert!(
        err.contains("`Jz` is declared as 0, but written here as a 1-junction"),
        "{err}"
    );
}

/// Malformed files, each a snapshot of every diagnostic it gives.
const MALFORMED: &[(&str, &str)] = &[
    (
        "syntax_errors",
        "\
title Broken
param = 3 MPa
param A 3
input x = ramp(at 10 ms)
bond A ->
Rx Rv
signal s = pressure of b1 -> Rv
R Rv prefers nothing
bond A -> B [b1 Pa / Qs]
",
    ),
    ("unknown_kind", "Rs Rv Q = K*dP\nTFF T modulus = 2\nMSE S\n"),
    (
        "unknown_names",
        "\
param K = 2.2e-5 m^2/s/Pa^0.5
input Xv = step(to: 2 mm)
Se SP effort = Ps
R  Rv prefers conductance  Qs = Kx*Xv*ssqrt(dPv)
C  Ca  C = V0/B
bond SP -> 1:J1 [SP / Qs] -> 0:J0 [Pa / _] -> Ca
bond J1 -> Rv [dPv / Qs]
",
    ),
    (
        "bad_units",
        "\
param A = 3 Mpa
param B = 2 m^^2
param C = 1.5 furlong
input x = ramp(at: 1 m, over: 10 ms, from: 0 mm, to: 2 N)
input y = sine(amplitude: 1 mm, frequency: 10 rad/s)
table T = [0 mm: 1, 1 s: 2]
",
    ),
    (
        "duplicates",
        "\
param A = 1 m^2
param A = 2 m^2
input A = step(to: 1 mm)
R Rf Ff = 1*f
R Rf Ff = 2*f
R Rg Fg = 3*f
bond Rf -> 1:J [b1: Ff / v] -> Rg [b1: Fg / v]
",
    ),
    (
        "duplicate_title_and_junction_law",
        "title One\ntitle Two\n1 J1 Q = 2\n0 J0 prefers resistance\n",
    ),
    (
        "undefined_elements",
        "\
Se SP effort = 1
R Rv Q = 1
bond SP -> 1:J1L -> Rw
bond J1L -> Rvv
signal p = effort of b9 -> Rv
signal q = flow of J1L -> Nowhere
",
    ),
    (
        "wrong_ports",
        "\
Se S effort = 1
R R1 Q = 1
R R2 F = 1*f
TF T modulus = 2
0 J0
bond S -> 1:J1 -> R1
bond J1 -> R1
bond T -> J1
signal s = effort of b1 -> T
",
    ),
    (
        "law_forms",
        "\
param K = 1
Se S flow = K
R Rv prefers conductance  dP = K*Q
R Rf prefers resistance   Q = K*Ff
C Ca  P = K
C Cb  C = K*Qb
TF T  A = K
I Im  I = Fm
bond S -> 1:J [_ / Q] -> Rv [dP / _]
bond J -> Rf [Ff / _]
bond J -> 0:Z [P / _] -> Ca
bond Z -> Cb [_ / Qb]
bond Z -> T -> 1:K -> Im [Fm / _]
",
    ),
    (
        "variable_names",
        "\
param SP = 14 MPa
Se S effort = SP
C Ca C = 1
R Rf Ff = 2*f
R Rg e = 2*f
bond S -> 0:J0 [SP / Qs] -> Ca [Pb / Qc]
bond J0 -> 1:J1 [Pa / Qc] -> Rf [Ff / _]
bond J1 -> Rg [t / _]
",
    ),
    (
        "signals",
        "\
param Xm = 1 m
Se S effort = 1
R R1 Q = Xm*e
R R2 e = f*Pa
bond S -> 1:J -> R1 [P / Q]
bond J -> 0:Z [Pa / _] -> R2
signal Xm = displacement of b2 -> R1
signal Pa = flow of Z -> R2
signal s = momentum of J -> R2
signal Q = effort of b1 -> R2
signal s2 = effort of R1 -> R2
signal w = effort of b1 -> J
",
    ),
    (
        "inits",
        "\
param Ps = 14 MPa
param A  = 1 m^2
param Ca = A/Ps
input Xv = step(to: 2 mm)
Se SP effort = Ps
R  Rv  Qs = Xv*ssqrt(dPv)
C  Cv  C = Ca
bond SP -> 1:J1 [SP / Qs] -> 0:J0 [Pa / _] -> Cv
bond J1 -> Rv [dPv / Qs]
init Pb = 1 MPa
init Ps = 1 MPa
init Pa = Ps/2
init Pa = Ps
init Qs = t*A
init dPv = Xv*Ps + Qs
init SP = Pz
init f_b3 = 3 furlong
",
    ),
];

#[test]
fn malformed_files_give_located_errors() {
    for (name, text) in MALFORMED {
        insta::assert_snapshot!(*name, check(text));
    }
}

#[test]
fn statement_forms_parse_as_documented() {
    let model = parse(
        "m.hbm",
        "\
param K = 2.2e-5 m^3/s/Pa^0.5   # orifice coefficient
table Cd = [0 mm: 0.61,    # a long table continues
            2 mm: 0.66,]   # on indented lines
R Rv prefers conductance  Qs = K*ssqrt(e)
bond b3: J1L -> Rv [_ / Qs]
signal Xm = displacement of b3 -> Ca, Cz
",
    )
    .unwrap();
    let param = &model.params[0];
    assert_eq!(
        (param.value.value, param.value.unit.as_str()),
        (2.2e-5, "m^3/s/Pa^0.5")
    );
    assert_eq!(param.description.as_deref(), Some("orifice coefficient"));
    assert_eq!(model.tables[0].points.len(), 2);
    assert_eq!(
        model.tables[0].description.as_deref(),
        Some("a long table continues")
    );
    let rv = &model.elements[0];
    assert_eq!(rv.prefers, Some(crate::Preference::Conductance));
    let law = rv.law.as_ref().unwrap();
    assert_eq!(
        (law.object.as_str(), law.expr.as_str()),
        ("Qs", "K*ssqrt(e)")
    );
    let bond = &model.bonds[0];
    assert_eq!(bond.name.as_deref(), Some("b3"));
    assert_eq!((bond.from.as_str(), bond.to.as_str()), ("J1L", "Rv"));
    assert_eq!(
        (bond.effort.as_deref(), bond.flow.as_deref()),
        (None, Some("Qs"))
    );
    let targets: Vec<&str> = model.signals.iter().map(|s| s.to.as_str()).collect();
    assert_eq!(targets, ["Ca", "Cz"]);
    // `J1L` is used but never declared: the builder says so, at its position.
    let err = model.to_bond_graph().unwrap_err();
    let first = &err.as_slice()[0];
    assert_eq!((first.line(), first.column()), (Some(5), Some(10)));
    assert!(
        first.message.starts_with("no element `J1L`"),
        "{}",
        first.message
    );
}

#[test]
fn parse_collects_every_syntax_error() {
    let err = parse("m.hbm", "param = 1\nbond ->\nR\n").unwrap_err();
    assert_eq!(err.len(), 3);
    let lines: Vec<_> = err.iter().map(|d| d.line()).collect();
    assert_eq!(lines, [Some(1), Some(2), Some(3)]);
}

#[test]
fn element_kinds_are_all_accepted() {
    for kind in ElementKind::ALL {
        for modulated in [false, true] {
            let symbol = kind.symbol(modulated);
            let text = format!("{symbol} X\n");
            let model = parse("m.hbm", &text).unwrap();
            assert_eq!(model.elements[0].kind, symbol);
        }
    }
}

mod robustness {
    use super::*;
    use proptest::prelude::*;

    fn never_panics(text: &str) {
        match parse("m.hbm", text) {
            Ok(model) => {
                let _ = model.to_bond_graph();
                let json = model.to_json();
                let back = Model::from_json("m.json", &json);
                assert_eq!(back.as_ref().ok(), Some(&model), "{json}");
            }
            Err(errors) => {
                let n_lines = text.split('\n').count();
                for d in &errors {
                    let loc = d
                        .location
                        .as_ref()
                        .expect("text diagnostics have positions");
                    assert!(
                        loc.line >= 1 && loc.line <= n_lines && loc.column >= 1,
                        "{d}"
                    );
                }
                let _ = errors.to_string();
            }
        }
    }

    fn examples() -> Vec<String> {
        EXAMPLES
            .iter()
            .map(|e| e.file)
            .chain(["two_relief_valves.hbm"])
            .map(|f| std::fs::read_to_string(example_path(f)).unwrap())
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn arbitrary_text(text in "\\PC{0,200}") {
            never_panics(&text);
        }

        #[test]
        fn model_like_text(text in "((param|input|table|bond|signal|init|title|component|port|use|end|R|C|I|Se|Sf|TF|0|1) [A-Za-z0-9_ :=>\\-\\[\\]/(),.*^#]{0,40}\n){0,8}") {
            never_panics(&text);
        }

        #[test]
        fn mutated_examples(which in 0usize..6, edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..4, "[ -~]{0,3}"), 1..6)) {
            let mut text = examples()[which].clone();
            for (at, op, insert) in edits {
                let mut i = at.index(text.len() + 1);
                while !text.is_char_boundary(i) {
                    i -= 1;
                }
                let end = text[i..].char_indices().nth(3).map_or(text.len(), |(j, _)| i + j);
                match op {
                    0 => text.insert_str(i, &insert),
                    1 => text.replace_range(i..end, ""),
                    2 => text.replace_range(i..end, &insert),
                    _ => {
                        // Swap the line with the next one.
                        let lines: Vec<&str> = text.lines().collect();
                        let k = text[..i].matches('\n').count();
                        if k + 1 < lines.len() {
                            let mut lines: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
                            lines.swap(k, k + 1);
                            text = lines.join("\n");
                        }
                    }
                }
            }
            never_panics(&text);
        }
    }
}

/// The docs include the example files verbatim, show the JSON `to_json` writes, and every
/// `hbm` snippet in them parses.
#[test]
fn the_format_docs_agree_with_the_examples() {
    let docs_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/model-format.md");
    let docs = std::fs::read_to_string(docs_path).unwrap();
    // Fenced blocks are the odd parts between ``` fences; the part before holds the marker.
    let parts: Vec<&str> = docs.split("```").collect();
    let mut n_checked = 0;
    for i in (1..parts.len()).step_by(2) {
        let (before, chunk) = (parts[i - 1], parts[i]);
        let (lang, body) = chunk.split_once('\n').unwrap_or((chunk, ""));
        if lang == "hbm"
            && let Err(e) = parse("docs.hbm", body)
        {
            panic!("a snippet in docs/model-format.md does not parse:\n{e}\n{body}");
        }
        let marker = before.trim_end().lines().last().unwrap_or_default();
        if let Some(file) = marker
            .strip_prefix("<!-- file: examples/")
            .and_then(|m| m.strip_suffix(" -->"))
        {
            assert_eq!(
                body,
                std::fs::read_to_string(example_path(file)).unwrap(),
                "{file}"
            );
            n_checked += 1;
        }
        if let Some(file) = marker
            .strip_prefix("<!-- json-of: examples/")
            .and_then(|m| m.strip_suffix(" -->"))
        {
            assert_eq!(body, load(example_path(file)).unwrap().to_json(), "{file}");
            n_checked += 1;
        }
    }
    assert_eq!(n_checked, 3);
}

/// The valve-cylinder example with a variable-volume chamber (so that `Xm` is a displacement
/// signal) and an initial value of every kind.
fn valve_cylinder_with_inits() -> String {
    let text = std::fs::read_to_string(example_path("valve_cylinder_load.hbm")).unwrap();
    let text = text.replace(
        "C  Ca                             C = Ca",
        "MC Ca                            C = (V0 + A*Xm)/B",
    );
    assert!(text.contains("MC Ca"), "the example's chamber line changed");
    text + "\
signal Xm = displacement of b6 -> Ca
init Pa     = Ps/2        # half the supply pressure
init Xm_dot = 0.1 m/s
init Xm     = 10 mm
init Qs     = 0           # not a state, which only reduce can tell
"
}

#[test]
fn inits_parse_build_and_have_an_exact_json_twin() {
    use crate::InitValue;
    let model = parse("m.hbm", &valve_cylinder_with_inits()).unwrap();
    let values: Vec<(&str, String)> = model
        .inits
        .iter()
        .map(|i| (i.name.as_str(), format!("{:?}", i.value)))
        .collect();
    assert_eq!(values.len(), 4);
    assert_eq!(model.inits[0].value, InitValue::Expression("Ps/2".into()));
    assert_eq!(
        model.inits[1].value,
        InitValue::Quantity(crate::Quantity::new(0.1, "m/s"))
    );
    assert_eq!(
        model.inits[0].description.as_deref(),
        Some("half the supply pressure")
    );
    assert_eq!(
        model.init("Xm").map(|i| i.value.to_string()),
        Some("10 mm".into())
    );
    // The spans point at the name and the value, for the diagnostics of later stages.
    let at = |span| {
        model
            .source
            .locate(span)
            .map(|l| (l.line, l.column, l.width))
    };
    let pa = model.init("Pa").unwrap();
    let line = model.source.locate(pa.name_span).unwrap().line;
    assert_eq!(at(pa.name_span), Some((line, 6, 2)));
    assert_eq!(at(pa.value_span), Some((line, 15, 4)));

    let graph = model.to_bond_graph().unwrap_or_else(|e| panic!("{e}"));
    let inits = graph.initial_values();
    let names: Vec<&str> = inits.keys().map(String::as_str).collect();
    assert_eq!(names, ["Pa", "Qs", "Xm", "Xm_dot"]);
    assert_eq!(graph.exprs.display(inits["Pa"].value).to_string(), "Ps/2");
    assert_eq!(inits["Pa"].dimension, None);
    assert_eq!(graph.exprs.const_value(inits["Xm"].value), Some(0.01));
    assert_eq!(inits["Xm"].dimension, Some(expr::units::Dimension::LENGTH));
    assert_eq!(
        inits["Xm_dot"].dimension,
        Some(expr::units::Dimension::VELOCITY)
    );
    // A plain number is in SI units of the state: no dimension to check against.
    assert_eq!(inits["Qs"].dimension, None);

    let json = model.to_json();
    assert!(
        json.contains(
            "\"inits\": [\n    {\n      \"name\": \"Pa\",\n      \"value\": \"Ps/2\",\n      \"description\": \"half the supply pressure\"\n    },\n    {\n      \"name\": \"Xm_dot\",\n      \"value\": \"0.1 m/s\"\n    },"
        ),
        "{json}"
    );
    let back = Model::from_json("m.json", &json).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(back, model);
    assert_eq!(back.to_json(), json);
    let from_json = back.to_bond_graph().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        serde_json::to_string(&from_json).unwrap(),
        serde_json::to_string(&graph).unwrap()
    );
    // A JSON init takes exactly the text statement's keys.
    let err = Model::from_json(
        "m.json",
        r#"{"inits": [{"name": "Pa", "value": "1 MPa", "unit": "Pa"}]}"#,
    )
    .unwrap_err();
    assert!(err.to_string().contains("unknown field `unit`"), "{err}");
}

/// The states of nonlinear C and I laws are `q_<C>` and `p_<I>`, and take an `init` too.
#[test]
fn inits_of_nonlinear_storage_states() {
    let graph = build(
        "\
param k = 1 kN/m
param J = 2 kg*m^2
Se S effort = 1
C Ck Fk = k*q
I Iw v = p/J
bond S -> 1:J1 [_ / v] -> Ck [Fk / _]
bond J1 -> Iw [Fw / _]
init q_Ck = 5 mm
init p_Iw = 0.5*J
",
    );
    let inits = graph.initial_values();
    assert_eq!(graph.exprs.const_value(inits["q_Ck"].value), Some(0.005));
    assert_eq!(
        graph.exprs.display(inits["p_Iw"].value).to_string(),
        "0.5*J"
    );
    let err = check(
        "\
param k = 1 kN/m
Se S effort = 1
C Ck Fk = k*q
bond S -> Ck [Fk / v]
init q_Cx = 5 mm
",
    );
    assert!(
        err.starts_with("m.hbm:5:6: error: unknown variable `q_Cx` in `init`"),
        "{err}"
    );
    assert!(err.contains("did you mean `q_Ck`?"), "{err}");
    let err = parse("m.hbm", "init Pa =\ninit = 3\n")
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with(
            "m.hbm:1:10: error: expected an initial value for `Pa`, such as `7 MPa` or `Ps/2`"
        ),
        "{err}"
    );
    assert!(
        err.contains("m.hbm:2:6: error: expected a name after `init`, found `=`"),
        "{err}"
    );
}
