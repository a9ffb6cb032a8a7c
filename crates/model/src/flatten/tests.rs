//! Flattening: dotted names, port bonds, merged junctions, aliases, and every error in model
//! terms with its use site.

use crate::{Domain, Requirement, parse};
use graph::{BondGraph, ElementKind};

/// A relief valve component, used by most tests below.
const VALVE: &str = "\
component ReliefValve            # a relief valve
  port inlet: hydraulic at J
  param Pset = 20 MPa
  param R    = 1e11 Pa*s/m^3
  R Rr  prefers conductance      Qr = if(Pr > Pset, (Pr - Pset)/R, 0)
  bond 0:J -> Rr [Pr / Qr]
end
";

/// The valve, a pump and a line volume, and `rest` (the uses and their bonds).
fn circuit(rest: &str) -> String {
    format!(
        "{VALVE}
param Qp = 1e-4 m^3/s
param Cp = 2.5e-12 m^3/Pa
param P2 = 22 MPa
Sf PUMP   flow = Qp
C  Cp     C = Cp
bond PUMP -> 0:J0 [b1: P / Qp_out]
bond J0 -> Cp [b2: P / Qc]
{rest}"
    )
}

fn build(text: &str) -> BondGraph {
    match parse("m.hbm", text).and_then(|m| m.to_bond_graph()) {
        Ok(graph) => graph,
        Err(e) => panic!("expected a valid model, got:\n{e}"),
    }
}

/// The rendered diagnostics of `text`, or `ok`.
fn check(text: &str) -> String {
    match parse("m.hbm", text).and_then(|m| m.to_bond_graph()) {
        Ok(_) => "ok".to_string(),
        Err(e) => e.to_string(),
    }
}

fn names(graph: &BondGraph) -> Vec<String> {
    graph.elements().map(|(_, e)| e.name.clone()).collect()
}

#[test]
fn two_instances_get_dotted_names_and_their_own_parameters() {
    let text = circuit(
        "use ReliefValve AS RV1
use ReliefValve AS RV2 (Pset = P2, R = 5e10 Pa*s/m^3)
bond J0 -> RV1.inlet
bond J0 -> RV2.inlet
",
    );
    let graph = build(&text);
    // The instances' junctions merged into J0, so the two Rr sit on the pump's 0-junction.
    assert_eq!(names(&graph), ["PUMP", "Cp", "J0", "RV1.Rr", "RV2.Rr"]);
    assert_eq!(graph.bond_count(), 4);
    let rr1 = graph.bond_by_name("RV1.b1").unwrap();
    // The valve's `Pr` is the line's `P` (named outside, so the outer name wins); its flow is
    // its own.
    assert_eq!(graph.bond(rr1).effort, "P");
    assert_eq!(graph.bond(rr1).flow, "RV1.Qr");
    let params = graph.parameters();
    assert_eq!(params["RV1.Pset"].value, 20e6);
    assert_eq!(params["RV2.R"].value, 5e10);
    assert!(!params.contains_key("RV2.Pset"));
    // `Pset = P2` is an expression of the model's parameters: a derived parameter of RV2.
    let derived = graph
        .derived_parameters()
        .iter()
        .find(|d| d.name == "RV2.Pset")
        .unwrap();
    assert_eq!(graph.exprs.display(derived.value).to_string(), "P2");
    // The law reads the instance's own parameters and the line pressure.
    let rr2 = graph.element_by_name("RV2.Rr").unwrap();
    let law = graph.element(rr2).law.unwrap().expr();
    let vars: Vec<String> = graph.exprs.free_vars(law).into_iter().collect();
    assert_eq!(vars, ["P", "RV2.Pset", "RV2.R"]);
    assert_eq!(graph.distinct_power_variables(), 5); // P, Qp_out, Qc, RV1.Qr, RV2.Qr
}

#[test]
fn flattening_records_ports_and_merges() {
    let text = circuit("use ReliefValve AS RV1\nbond J0 -> RV1.inlet\n");
    let flat = parse("m.hbm", &text).unwrap().flatten().unwrap();
    assert_eq!(flat.ports.len(), 1);
    let port = &flat.ports[0];
    assert_eq!(
        (port.port_path().as_str(), port.domain, port.bond.as_str()),
        ("RV1.inlet", Domain::Hydraulic, "b3")
    );
    assert_eq!(flat.merged.len(), 1);
    assert_eq!(
        (
            flat.merged[0].kept.as_str(),
            flat.merged[0].removed.as_str()
        ),
        ("J0", "RV1.J")
    );
    assert!(flat.model.components.is_empty() && flat.model.uses.is_empty());
    assert_eq!(flat.model.source.scopes[1].prefix, "RV1");
}

#[test]
fn components_nest_and_parameters_pass_through() {
    let text = circuit(
        "component TwoValves
  port line: hydraulic at J
  param Pa = 20 MPa
  use ReliefValve AS A (Pset = Pa)
  use ReliefValve AS B (Pset = 1.1*Pa)
  bond 0:J -> A.inlet
  bond J -> B.inlet
end
use TwoValves AS Pair (Pa = 18 MPa)
bond J0 -> Pair.line
",
    );
    let graph = build(&text);
    assert!(graph.element_by_name("Pair.A.Rr").is_some());
    assert!(graph.element_by_name("Pair.B.Rr").is_some());
    assert_eq!(graph.parameters()["Pair.Pa"].value, 18e6);
    let b = graph
        .derived_parameters()
        .iter()
        .find(|d| d.name == "Pair.B.Pset")
        .unwrap();
    assert_eq!(graph.exprs.display(b.value).to_string(), "1.1*Pair.Pa");
    // Three like 0-junctions in a row (J0, Pair.J and each valve's J) are one.
    let junctions = graph
        .elements()
        .filter(|(_, e)| e.kind == ElementKind::ZeroJunction)
        .count();
    assert_eq!(junctions, 1);
}

#[test]
fn a_model_without_components_merges_like_junctions() {
    let text = "\
Sf PUMP  flow = 1
C Ca  C = 1
C Cb  C = 2
bond PUMP -> 0:J0 -> Ca
bond J0 -> 0:J1 -> Cb
";
    let flat = parse("m.hbm", text).unwrap().flatten().unwrap();
    assert_eq!(flat.merged.len(), 1);
    assert_eq!(flat.merged[0].bond, "b3");
    let graph = flat.to_bond_graph().unwrap();
    assert_eq!(graph.bond_count(), 3);
    // Bonds keep the names of their position in the file.
    assert!(graph.bond_by_name("b4").is_some());
    // A bond that names its variables is kept: the names could be read.
    let named = text.replace("bond J0 -> 0:J1", "bond J0 -> 0:J1 [P / Q]");
    let flat = parse("m.hbm", &named).unwrap().flatten().unwrap();
    assert!(flat.merged.is_empty());
}

#[test]
fn port_requirements_are_kept_on_their_bond() {
    let text = "\
component Motor
  port shaft: rotational at Rm requires flow
  Se T  effort = 1
  R Rm  T_m = w
  bond T -> 1:J -> Rm
end
use Motor AS M
I Load  I = 1
bond M.shaft -> 1:JL -> Load
";
    let text = text.replace("bond T -> 1:J -> Rm", "bond T -> Rm");
    let flat = parse("m.hbm", &text).unwrap().flatten();
    let flat = match flat {
        Ok(flat) => flat,
        Err(e) => panic!("{e}"),
    };
    let port = &flat.ports[0];
    assert_eq!(port.requires, Some(Requirement::Flow));
    assert_eq!((port.inner.as_str(), port.outer.as_str()), ("M.Rm", "JL"));
}

#[test]
fn json_twin_keeps_components_and_uses() {
    let text = circuit(
        "use ReliefValve AS RV1
use ReliefValve AS RV2 (Pset = P2)
bond J0 -> RV1.inlet
bond J0 -> RV2.inlet
",
    );
    let model = parse("m.hbm", &text).unwrap();
    let json = model.to_json();
    assert!(json.contains("\"components\""), "{json}");
    let back = crate::Model::from_json("m.json", &json).unwrap();
    assert_eq!(back, model);
    let (a, b) = (
        model.to_bond_graph().unwrap(),
        back.to_bond_graph().unwrap(),
    );
    assert_eq!(names(&a), names(&b));
    assert_eq!(a.parameters(), b.parameters());
}

#[test]
fn component_errors_are_reported_at_the_use_and_inside() {
    let cases = [
        (
            "unknown component",
            circuit("use ReliefValv AS RV1\nbond J0 -> RV1.inlet\n"),
        ),
        (
            "unconnected port",
            circuit("use ReliefValve AS RV1\n"),
        ),
        (
            "port connected twice",
            circuit("use ReliefValve AS RV1\nbond J0 -> RV1.inlet\nbond Cp -> RV1.inlet\n"),
        ),
        (
            "unknown port",
            circuit("use ReliefValve AS RV1\nbond J0 -> RV1.outlet\n"),
        ),
        (
            "unknown parameter",
            circuit("use ReliefValve AS RV1 (Pst = 3 MPa)\nbond J0 -> RV1.inlet\n"),
        ),
        (
            "parameter of the wrong dimension",
            circuit("use ReliefValve AS RV1 (Pset = 3 mm)\nbond J0 -> RV1.inlet\n"),
        ),
        (
            "parameter given twice",
            circuit("use ReliefValve AS RV1 (Pset = 3 MPa, Pset = 4 MPa)\nbond J0 -> RV1.inlet\n"),
        ),
        (
            "an instance named like an element",
            circuit("use ReliefValve AS Cp\nbond J0 -> Cp.inlet\n"),
        ),
        (
            "duplicate component",
            format!("{VALVE}{}", circuit("use ReliefValve AS RV1\nbond J0 -> RV1.inlet\n")),
        ),
        (
            "duplicate instance",
            circuit("use ReliefValve AS RV1\nuse ReliefValve AS RV1\nbond J0 -> RV1.inlet\n"),
        ),
        (
            "an unknown name inside a component used twice",
            circuit(
                "use ReliefValve AS RV1\nuse ReliefValve AS RV2\nbond J0 -> RV1.inlet\nbond J0 -> RV2.inlet\n",
            )
            .replace("(Pr - Pset)/R,", "(Pr - Pset)/Rx,"),
        ),
        (
            "wrong domain",
            format!(
                "{}{}",
                circuit("use ReliefValve AS RV1\nuse Shaft AS S\nbond J0 -> RV1.inlet\nbond J0 -> S.drive\n"),
                "component Shaft\n  port drive: rotational at J\n  I Jm  I = 1\n  bond 1:J -> Jm\nend\n"
            ),
        ),
        (
            "a component that uses itself",
            "component A\n  port p: hydraulic at J\n  use B AS b\n  bond 0:J -> b.p\nend\ncomponent B\n  port p: hydraulic at J\n  use A AS a\n  bond 0:J -> a.p\nend\nSf S  flow = 1\nuse A AS x\nbond S -> x.p\n".to_string(),
        ),
        (
            "a port at no element",
            "component A\n  port p: hydraulic at Jx\n  C Ca  C = 1\n  bond 0:J -> Ca\nend\nSf S  flow = 1\nuse A AS x\nbond S -> x.p\n".to_string(),
        ),
        (
            "component syntax",
            "component A\n  port p: hydrolic at J\n  port q hydraulic at J\n  use B as\n  input x = step(to: 1)\nend\nport r: hydraulic at S\nend\ncomponent B\n  C Cb  C = 1\n".to_string(),
        ),
    ];
    let mut report = String::new();
    for (what, text) in &cases {
        report.push_str(&format!("=== {what}\n{}\n\n", check(text)));
    }
    insta::assert_snapshot!(report);
}

#[test]
fn a_state_inside_an_instance_takes_an_init_by_its_dotted_name() {
    let text = "\
component Line
  port a: hydraulic at J
  param C0 = 1e-12 m^3/Pa
  C Cl  C = C0
  bond 0:J -> Cl [Pl / Ql]
end
Sf S  flow = 1e-4
use Line AS L
bond S -> L.a [Qs_e / _]
init L.Pl = 2 MPa
";
    let text = text.replace("[Qs_e / _]", "");
    let graph = build(&text);
    assert!(graph.initial_values().contains_key("L.Pl"));
}

/// A valve whose opening is a signal from outside, and a probe reading a bond inside it.
const SIGNALLED: &str = "\
component Valve
  port a: hydraulic at J
  port x: signal at Rv
  param K = 1e-9 m^3/s/Pa
  MR Rv  Qv = K*x*Pv
  bond 0:J -> Rv [Pv / Qv]
end
Sf Q   flow = 1e-4
C  Ca  C = 1e-12
MR Rp  f = 1e-12*Qprobe*e
use Valve AS V
bond Q -> 0:J0 [P / Qin]
bond J0 -> Ca
bond J0 -> V.a
bond J0 -> Rp
signal P = effort of J0 -> V.x
signal Qprobe = flow of V.b1 -> Rp
";

#[test]
fn a_signal_port_carries_a_variable_into_the_instance() {
    let graph = build(SIGNALLED);
    let rv = graph.element_by_name("V.Rv").unwrap();
    let into: Vec<&str> = graph.signals_into(rv).map(|s| s.name.as_str()).collect();
    assert_eq!(into, ["V.x"]);
    let law = graph.element(rv).law.unwrap().expr();
    let vars: Vec<String> = graph.exprs.free_vars(law).into_iter().collect();
    assert_eq!(vars, ["P", "V.K", "V.x"]);
    // `flow of V.b1` reads the valve's own bond from outside.
    let rp = graph.element_by_name("Rp").unwrap();
    let probe = graph.signals_into(rp).next().unwrap();
    assert_eq!(probe.name, "Qprobe");
    match probe.source {
        graph::SignalSource::Flow(bond) => assert_eq!(graph.bond(bond).name, "V.b1"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn signals_and_bonds_go_only_into_ports_of_their_kind() {
    let bonded = SIGNALLED.replace("bond J0 -> Rp\n", "bond J0 -> Rp\nbond Ca -> V.x\n");
    let message = check(&bonded);
    assert!(
        message.contains("`V.x` is a signal port; a power bond cannot reach it"),
        "{message}"
    );
    let signalled = SIGNALLED.replace("-> V.x", "-> V.a");
    let message = check(&signalled);
    assert!(
        message.contains("`V.a` is a hydraulic port; a signal goes only into a signal port"),
        "{message}"
    );
    assert!(
        message.contains("port `x` (signal) of `V` is not connected"),
        "{message}"
    );
}

#[test]
fn unnamed_variables_inside_an_instance_take_its_prefix_first() {
    let text = "\
component Volume
  port p: hydraulic at J
  C Cv  C = 1e-12
  bond 0:J -> Cv
end
Sf S  flow = 1e-4
use Volume AS A
bond S -> A.p
";
    let graph = build(text);
    let bond = graph.bond(graph.bond_by_name("A.b1").unwrap());
    // The effort is the junction's, first carried by the outside bond b1; the flow is A's own.
    assert_eq!(
        (bond.effort.as_str(), bond.flow.as_str()),
        ("e_b1", "A.f_b1")
    );
}
