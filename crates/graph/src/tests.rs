use super::*;

fn chain(kinds: &[(&str, ElementKind)], bonds: &[(&str, &str)]) -> BondGraph {
    let mut g = BondGraph::new();
    for (name, kind) in kinds {
        g.add_element(Element::new(*name, *kind)).unwrap();
    }
    for (from, to) in bonds {
        g.connect(from, to).unwrap();
    }
    g
}

fn cylinder_load() -> BondGraph {
    use ElementKind::*;
    chain(
        &[
            ("Qs", FlowSource),
            ("J0", ZeroJunction),
            ("Ca", Capacitor),
            ("cyl", Transformer),
            ("J1", OneJunction),
            ("Rf", Resistor),
            ("Im", Inertia),
        ],
        &[
            ("Qs", "J0"),
            ("J0", "Ca"),
            ("J0", "cyl"),
            ("cyl", "J1"),
            ("J1", "Rf"),
            ("J1", "Im"),
        ],
    )
}

#[test]
fn cylinder_load_counts_eight_power_variables() {
    let g = cylinder_load();
    assert_eq!(g.validate(), Ok(()));
    assert_eq!(g.bond_count(), 6);
    assert_eq!(g.distinct_power_variables(), 8);
}

#[test]
fn duplicate_names_are_refused() {
    let mut g = cylinder_load();
    let err = g
        .add_element(Element::new("Ca", ElementKind::Capacitor))
        .unwrap_err();
    assert_eq!(err.to_string(), "duplicate element name `Ca`");
    let a = g.element_by_name("J0").unwrap();
    let b = g.element_by_name("Ca").unwrap();
    let err = g.add_bond(a, b, Bond::named("b1")).unwrap_err();
    assert_eq!(err.to_string(), "duplicate bond name `b1`");
}

#[test]
fn unknown_element_and_self_bond_are_refused() {
    let mut g = cylinder_load();
    assert_eq!(
        g.connect("J0", "nowhere").unwrap_err().to_string(),
        "no element `nowhere`"
    );
    assert_eq!(
        g.connect("J0", "J0").unwrap_err().to_string(),
        "bond `b7` joins `J0` to itself"
    );
}

#[test]
fn validation_collects_every_problem() {
    use ElementKind::*;
    let mut g = chain(
        &[
            ("C1", Capacitor),
            ("J0", ZeroJunction),
            ("tf", Transformer),
            ("J1", OneJunction),
            ("lonely", Resistor),
        ],
        &[("C1", "J0"), ("J0", "tf"), ("J1", "tf")],
    );
    let c1 = g.element_by_name("C1").unwrap();
    let j0 = g.element_by_name("J0").unwrap();
    let j1 = g.element_by_name("J1").unwrap();
    let tf = g.element_by_name("tf").unwrap();
    let b1 = g.bond_by_name("b1").unwrap();
    g.add_signal(Signal {
        name: "p".into(),
        source: SignalSource::Effort(b1),
        target: j0,
    })
    .unwrap();
    g.add_signal(Signal {
        name: "p".into(),
        source: SignalSource::Effort(b1),
        target: tf,
    })
    .unwrap();
    g.add_signal(Signal {
        name: "q".into(),
        source: SignalSource::Junction(c1),
        target: tf,
    })
    .unwrap();
    let message = g.validate().unwrap_err().to_string();
    let expected = [
        "TF `tf`: power must pass through it, one bond in (port 1) and one out (port 2); found 2 in, 0 out",
        "1 `J1` takes at least 2 bonds, found 1",
        "R `lonely` takes exactly 1 bond, found 0",
        "signal `p` goes into 0 `J0`, which cannot be modulated; a junction's law is fixed",
        "signal `p` goes into TF `tf`, which cannot be modulated; declare it MTF",
        "signal `q` reads the common variable of `C1`, which is not a junction",
    ];
    for part in expected {
        assert!(message.contains(part), "missing `{part}` in `{message}`");
    }
    assert!(message.starts_with("7 problem(s)"), "{message}");
    let _ = j1;
}

#[test]
fn laws_must_fit_their_element() {
    let mut g = cylinder_load();
    let e = g.exprs.intern(expr::Node::Var("V0".into()));
    let rf = g.element_by_name("Rf").unwrap();
    g.element_mut(rf).unwrap().law = Some(Law::Capacitance(e));
    let ca = g.element_by_name("Ca").unwrap();
    g.element_mut(ca).unwrap().preference = Some(RPreference::Conductance);
    let message = g.validate().unwrap_err().to_string();
    assert!(
        message.contains("R `Rf` cannot have a capacitance law"),
        "{message}"
    );
    assert!(message.contains("C `Ca` is not an R"), "{message}");
}

#[test]
fn bonds_at_reports_ends_in_id_order() {
    let g = cylinder_load();
    let j0 = g.element_by_name("J0").unwrap();
    let ends: Vec<_> = g
        .bonds_at(j0)
        .into_iter()
        .map(|(b, end)| (g.bond(b).name.clone(), end))
        .collect();
    assert_eq!(
        ends,
        vec![
            ("b1".to_string(), BondEnd::To),
            ("b2".to_string(), BondEnd::From),
            ("b3".to_string(), BondEnd::From)
        ]
    );
}

#[test]
fn serde_round_trip_keeps_names_and_structure() {
    let g = cylinder_load();
    let json = serde_json::to_string(&g).unwrap();
    let back: BondGraph = serde_json::from_str(&json).unwrap();
    assert_eq!(back.bond_count(), 6);
    assert_eq!(back.element_by_name("Im"), g.element_by_name("Im"));
    assert_eq!(back.bond_by_name("b6"), g.bond_by_name("b6"));
    assert_eq!(serde_json::to_string(&back).unwrap(), json);
}

#[test]
fn symbols_round_trip() {
    for kind in ElementKind::ALL {
        for modulated in [false, true] {
            let symbol = kind.symbol(modulated);
            let (parsed, m) = ElementKind::from_symbol(symbol).unwrap();
            assert_eq!(parsed, kind);
            assert_eq!(m, modulated && kind.can_be_modulated());
        }
    }
    assert_eq!(
        ElementKind::from_symbol("SP"),
        Some((ElementKind::EffortSource, false))
    );
    assert_eq!(ElementKind::from_symbol("Q"), None);
}

#[test]
fn initial_values_are_kept_by_name_once_each_and_serialised() {
    let mut g = cylinder_load();
    let half = g.exprs.parse("Ps/2").unwrap();
    let seven = g.exprs.num(7e6);
    let initial = |name: &str, value, dimension| InitialValue {
        name: name.to_string(),
        value,
        dimension,
        description: None,
    };
    g.add_initial_value(initial("Xm_dot", half, None)).unwrap();
    g.add_initial_value(initial("Pa", seven, Some(expr::units::Dimension::PRESSURE)))
        .unwrap();
    let err = g.add_initial_value(initial("Pa", half, None)).unwrap_err();
    assert_eq!(err.to_string(), "`Pa` is given two initial values");
    // Deterministic order: by name, whatever the order of addition.
    let names: Vec<&str> = g.initial_values().keys().map(String::as_str).collect();
    assert_eq!(names, ["Pa", "Xm_dot"]);
    assert_eq!(g.initial_values()["Pa"].value, seven);

    let json = serde_json::to_string(&g).unwrap();
    let back: BondGraph = serde_json::from_str(&json).unwrap();
    assert_eq!(back.initial_values(), g.initial_values());
    let xm = &back.initial_values()["Xm_dot"];
    assert_eq!(back.exprs.display(xm.value).to_string(), "Ps/2");
}
