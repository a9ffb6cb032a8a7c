//! Test fixtures: the book's Chapter 5 systems and the textbook checks, built with the graph
//! API, with the causal strokes the book draws (seed-bondgraphs.md §7).

use crate::derive::{DeriveConfig, derive_from_strokes};
use crate::equations::{Definition, EquationSet, ParameterValue};
use crate::state_model::{
    ImplicitBlock, Output, SparseMatrix, State, StateKind, StateModel, SwitchingFunction,
};
use crate::strokes::Strokes;
use expr::units::Dimension;
use graph::{
    Bond, BondEnd, BondGraph, DerivedParameter, Element, ElementKind, Input, Law, Parameter,
};
use std::collections::BTreeMap;

use ElementKind::*;

/// A bond graph under construction plus the book's strokes.
pub(crate) struct Fixture {
    pub(crate) graph: BondGraph,
    strokes: BTreeMap<usize, BondEnd>,
}

impl Fixture {
    pub(crate) fn new() -> Fixture {
        Fixture {
            graph: BondGraph::new(),
            strokes: BTreeMap::new(),
        }
    }

    /// An element without a law.
    pub(crate) fn el(&mut self, name: &str, kind: ElementKind) -> &mut Self {
        self.graph.add_element(Element::new(name, kind)).unwrap();
        self
    }

    /// An element with a law parsed from `text`.
    pub(crate) fn law(
        &mut self,
        name: &str,
        kind: ElementKind,
        form: fn(expr::ExprId) -> Law,
        text: &str,
    ) -> &mut Self {
        let e = self.graph.exprs.parse(text).unwrap();
        self.graph
            .add_element(Element::new(name, kind).with_law(form(e)))
            .unwrap();
        self
    }

    /// A bond `from → to` carrying `effort`/`flow`, with its causal stroke at `stroke_at`.
    pub(crate) fn bond(
        &mut self,
        name: &str,
        from: &str,
        to: &str,
        effort: &str,
        flow: &str,
        stroke_at: &str,
    ) -> &mut Self {
        let f = self.graph.element_by_name(from).unwrap();
        let t = self.graph.element_by_name(to).unwrap();
        let id = self
            .graph
            .add_bond(f, t, Bond::with_variables(name, effort, flow))
            .unwrap();
        let end = if stroke_at == to {
            BondEnd::To
        } else {
            assert_eq!(stroke_at, from, "bond {name}: stroke at an end");
            BondEnd::From
        };
        self.strokes.insert(id.index(), end);
        self
    }

    pub(crate) fn param(&mut self, name: &str, value: f64) -> &mut Self {
        self.param_in(name, value, Dimension::DIMENSIONLESS)
    }

    /// A parameter of a dimension.
    pub(crate) fn param_in(&mut self, name: &str, value: f64, dimension: Dimension) -> &mut Self {
        self.graph
            .add_parameter(Parameter {
                name: name.to_string(),
                value,
                dimension,
                unit: String::new(),
                description: None,
            })
            .unwrap();
        self
    }

    pub(crate) fn derived(&mut self, name: &str, text: &str) -> &mut Self {
        let value = self.graph.exprs.parse(text).unwrap();
        self.graph
            .add_derived_parameter(DerivedParameter {
                name: name.to_string(),
                value,
                description: None,
            })
            .unwrap();
        self
    }

    pub(crate) fn input(&mut self, name: &str, text: &str) -> &mut Self {
        self.input_in(name, text, Dimension::DIMENSIONLESS)
    }

    /// An input of a dimension.
    pub(crate) fn input_in(&mut self, name: &str, text: &str, dimension: Dimension) -> &mut Self {
        let value = self.graph.exprs.parse(text).unwrap();
        self.graph
            .add_input(Input {
                name: name.to_string(),
                value,
                dimension,
                description: None,
            })
            .unwrap();
        self
    }

    /// The initial value `text` of `name`, written with `dimension` when given (a quantity).
    pub(crate) fn init(
        &mut self,
        name: &str,
        text: &str,
        dimension: Option<Dimension>,
    ) -> &mut Self {
        let value = self.graph.exprs.parse(text).unwrap();
        self.graph
            .add_initial_value(graph::InitialValue {
                name: name.to_string(),
                value,
                dimension,
                description: None,
            })
            .unwrap();
        self
    }

    pub(crate) fn strokes(&self) -> Strokes {
        Strokes::from_fn(&self.graph, |b| self.strokes.get(&b.index()).copied()).unwrap()
    }

    pub(crate) fn derive(&self) -> EquationSet {
        self.derive_with(&DeriveConfig::default())
    }

    pub(crate) fn derive_with(&self, config: &DeriveConfig) -> EquationSet {
        derive_from_strokes(&self.graph, &self.strokes(), config).unwrap()
    }
}

/// §7.1, Figs. 5.2/5.10: inertia load with friction, driven by a force input Fa.
pub(crate) fn inertia_load() -> Fixture {
    let mut f = Fixture::new();
    f.param("Kf", 1570.0)
        .param("Im", 141.0)
        .input("Fa", "step(t, 0, 0, 1000)");
    f.law("IN", EffortSource, Law::Source, "Fa")
        .el("J1", OneJunction)
        .law("Rf", Resistor, Law::EffortOfFlow, "Kf*Xm_dot")
        .law("Im", Inertia, Law::Inertance, "Im");
    f.bond("b1", "IN", "J1", "Fa", "Xm_dot", "J1")
        .bond("b2", "J1", "Rf", "Ff", "Xm_dot", "J1")
        .bond("b3", "J1", "Im", "Fm", "Xm_dot", "Im");
    f
}

/// §7.2, Figs. 5.3/5.6/5.7: the detailed hydraulic cylinder, flow in, load force out.
pub(crate) fn detailed_cylinder() -> Fixture {
    let mut f = Fixture::new();
    f.param("Ca", 1e-13)
        .param("A", 1.13e-3)
        .param("Kfa", 200.0)
        .param("Ia", 2.0);
    f.input("Q", "1e-4").input("Fa", "0");
    f.law("IN", FlowSource, Law::Source, "Q")
        .el("J0", ZeroJunction)
        .law("Ca", Capacitor, Law::Capacitance, "Ca")
        .law("TF", Transformer, Law::Modulus, "A")
        .el("J1a", OneJunction)
        .law("Rfa", Resistor, Law::EffortOfFlow, "Kfa*Xa_dot")
        .el("J1b", OneJunction)
        .law("Ia", Inertia, Law::Inertance, "Ia")
        .law("OUT", EffortSource, Law::Source, "Fa");
    f.bond("b1", "IN", "J0", "P", "Q", "IN")
        .bond("b2", "J0", "Ca", "P", "Qc", "J0")
        .bond("b3", "J0", "TF", "P", "Qa", "TF")
        .bond("b4", "TF", "J1a", "F", "Xa_dot", "J1a")
        .bond("b5", "J1a", "Rfa", "Ffa", "Xa_dot", "J1a")
        .bond("b6", "J1a", "J1b", "F1", "Xa_dot", "J1b")
        .bond("b7", "J1b", "Ia", "F2", "Xa_dot", "Ia")
        .bond("b8", "J1b", "OUT", "Fa", "Xa_dot", "J1b");
    f
}

/// §7.3, Figs. 5.4/5.8: the induction motor, constant voltage in, driven-load speed out.
pub(crate) fn induction_motor() -> Fixture {
    let mut f = Fixture::new();
    f.param("E", 415.0)
        .param("K", 0.5)
        .param("Kw", 3.0)
        .param("Kf", 0.01);
    f.param("Ix", 0.2).param("Ck", 1e-4).input("wo", "150");
    f.law("SE", EffortSource, Law::Source, "E")
        .law("GY", Gyrator, Law::Modulus, "K")
        .el("J0a", ZeroJunction)
        .law("Rw", Resistor, Law::EffortOfFlow, "Kw*dw")
        .el("J1a", OneJunction)
        .law("Rf", Resistor, Law::EffortOfFlow, "Kf*wx")
        .el("J1b", OneJunction)
        .law("Ix", Inertia, Law::Inertance, "Ix")
        .el("J0b", ZeroJunction)
        .law("Ck", Capacitor, Law::Capacitance, "Ck")
        .law("OUT", FlowSource, Law::Source, "wo");
    f.bond("b1", "SE", "GY", "E", "i", "GY")
        .bond("b2", "GY", "J0a", "Ti", "Sw", "GY")
        .bond("b3", "J0a", "Rw", "Ti", "dw", "J0a")
        .bond("b4", "J0a", "J1a", "Ti", "wx", "J1a")
        .bond("b5", "J1a", "Rf", "Tf", "wx", "J1a")
        .bond("b6", "J1a", "J1b", "T6", "wx", "J1b")
        .bond("b7", "J1b", "Ix", "Tx", "wx", "Ix")
        .bond("b8", "J1b", "J0b", "To", "wx", "J1b")
        .bond("b9", "J0b", "Ck", "To", "wk", "J0b")
        .bond("b10", "J0b", "OUT", "To", "wo", "OUT");
    f
}

/// §7.4, Fig. 5.5/5.11: the simple cylinder–load system fed by a flow Qs.
pub(crate) fn cylinder_load() -> Fixture {
    let mut f = Fixture::new();
    f.param("Ca", 2e-13)
        .param("A", 1.13e-3)
        .param("Kf", 1570.0)
        .param("Im", 141.0);
    f.input("Qs", "1e-4");
    f.law("IN", FlowSource, Law::Source, "Qs")
        .el("J0", ZeroJunction)
        .law("Ca", Capacitor, Law::Capacitance, "Ca")
        .law("TF", Transformer, Law::Modulus, "A")
        .el("J1", OneJunction)
        .law("Rf", Resistor, Law::EffortOfFlow, "Kf*Xm_dot")
        .law("Im", Inertia, Law::Inertance, "Im");
    f.bond("b1", "IN", "J0", "Pa", "Qs", "IN")
        .bond("b2", "J0", "Ca", "Pa", "Qc", "J0")
        .bond("b3", "J0", "TF", "Pa", "Qa", "TF")
        .bond("b4", "TF", "J1", "Fa", "Xm_dot", "J1")
        .bond("b5", "J1", "Rf", "Ff", "Xm_dot", "J1")
        .bond("b6", "J1", "Im", "Fm", "Xm_dot", "Im");
    f
}

/// §7.5, Fig. 5.12d: the valve-controlled cylinder with inertia load (the book's "more
/// complete system"); the element order follows the book's printed equation order.
pub(crate) fn valve_cylinder_load() -> Fixture {
    valve_cylinder_load_in(|_| Dimension::DIMENSIONLESS)
}

/// [`valve_cylinder_load`] with the SI dimensions of the book's quantities.
pub(crate) fn valve_cylinder_load_si() -> Fixture {
    valve_cylinder_load_in(|name| {
        let pressure = Dimension::PRESSURE;
        match name {
            "SP" | "B" => pressure,
            // Qs = K·xv·√ΔP: m³/s per m per √Pa.
            "K" => Dimension::AREA / Dimension::TIME / pressure.checked_pow(0.5).unwrap(),
            "V0" => Dimension::VOLUME,
            "A" => Dimension::AREA,
            "Im" => Dimension::MASS,
            "Kf" => Dimension::FORCE / Dimension::VELOCITY,
            _ => Dimension::LENGTH, // the spool opening xv
        }
    })
}

fn valve_cylinder_load_in(dimension: fn(&str) -> Dimension) -> Fixture {
    let mut f = Fixture::new();
    for (name, value) in [
        ("SP", 14e6),
        ("K", 2.2e-5),
        ("V0", 2.5e-4),
        ("B", 1.4e9),
        ("A", 1.13e-3),
        ("Im", 141.0),
        ("Kf", 1570.0),
    ] {
        f.param_in(name, value, dimension(name));
    }
    f.derived("Ca", "V0/B")
        .input_in("xv", "ramp(t, 0, 0.05, 0, 0.002)", dimension("xv"));
    f.law("SP", EffortSource, Law::Source, "SP")
        .law("Im", Inertia, Law::Inertance, "Im")
        .law("Ca", Capacitor, Law::Capacitance, "Ca")
        .law("Rf", Resistor, Law::EffortOfFlow, "Kf*Xm_dot")
        .law("Rv", Resistor, Law::FlowOfEffort, "K*xv*ssqrt(dPv)")
        .law("TF", Transformer, Law::Modulus, "A")
        .el("J1L", OneJunction)
        .el("J0", ZeroJunction)
        .el("J1R", OneJunction);

    f.bond("b1", "SP", "J1L", "SP", "Qs", "J1L")
        .bond("b2", "J1L", "Rv", "dPv", "Qs", "Rv")
        .bond("b3", "J1L", "J0", "Pa", "Qs", "J1L")
        .bond("b4", "J0", "Ca", "Pa", "Qc", "J0")
        .bond("b5", "J0", "TF", "Pa", "Qa", "TF")
        .bond("b6", "TF", "J1R", "Fa", "Xm_dot", "J1R")
        .bond("b7", "J1R", "Rf", "Ff", "Xm_dot", "J1R")
        .bond("b8", "J1R", "Im", "Fm", "Xm_dot", "Im");
    f
}

/// A seeded xorshift generator: tests draw random points without a dependency.
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }

    /// Uniform in `[lo, hi)`.
    pub(crate) fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// Values of every name a state model reads: `values` for states, inputs and parameters
/// (parameters default to their SI value), then the derived-parameter prelude.
pub(crate) fn point(model: &crate::StateModel, values: &[(&str, f64)]) -> BTreeMap<String, f64> {
    let mut map: BTreeMap<String, f64> = model
        .parameters
        .iter()
        .map(|p| (p.name.clone(), p.value))
        .collect();
    for (k, v) in values {
        map.insert(k.to_string(), *v);
    }
    for d in &model.prelude {
        let v = model.pool.eval_map(d.value, &map).unwrap();
        map.insert(d.name.clone(), v);
    }
    map
}

/// Evaluate `id` of `model` at `at`.
pub(crate) fn eval(model: &crate::StateModel, id: expr::ExprId, at: &BTreeMap<String, f64>) -> f64 {
    model.pool.eval_map(id, at).unwrap()
}

/// Whether `a` and `b` agree to a relative tolerance.
pub(crate) fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// `∂rows/∂columns` of expressions in `pool`, structurally non-zero entries only.
fn sparse(pool: &mut expr::ExprPool, rows: &[expr::ExprId], columns: &[&str]) -> SparseMatrix {
    let zero = pool.num(0.0);
    let (mut pattern, mut values) = (Vec::new(), Vec::new());
    for (i, &row) in rows.iter().enumerate() {
        for (j, column) in columns.iter().enumerate() {
            let d = pool.diff(row, column);
            if pool.depends_on(row, column) && d != zero {
                pattern.push((i as u32, j as u32));
                values.push(d);
            }
        }
    }
    SparseMatrix {
        rows: rows.len(),
        cols: columns.len(),
        pattern,
        values,
        zero,
    }
}

/// A hand-written state model with something in every expression field: two states, a
/// derived parameter, an input, an output, two implicit blocks (the second reading the first's
/// unknown) and two switching functions (one at a stop time).
pub(crate) fn every_field_model() -> StateModel {
    let mut pool = expr::ExprPool::new();
    let mut parse = |text: &str| pool.parse(text).unwrap();
    let rhs = vec![parse("(u - x)/c + w"), parse("x*k - y/m + v")];
    let prelude = vec![Definition {
        name: "c".into(),
        value: parse("k*m"),
    }];
    let inputs = vec![Definition {
        name: "u".into(),
        value: parse("step(t, 1, 0, 1)"),
    }];
    let outputs = vec![Output {
        name: "q".into(),
        kind: crate::VariableKind::Flow,
        value: parse("x*u/c"),
        dimension: None,
    }];
    let residuals = [vec![parse("w - x/k")], vec![parse("v*v*v + v - w - y")]];
    let events = vec![
        SwitchingFunction {
            value: parse("t - 1"),
            origin: "step(t, 1, 0, 1)".into(),
            at: Some(parse("1")),
        },
        SwitchingFunction {
            value: parse("x - m"),
            origin: "relief".into(),
            at: None,
        },
    ];
    let states = ["x", "y"];
    let zero = pool.num(0.0);
    let jacobian = sparse(&mut pool, &rhs, &states);
    let unknown_jacobian = sparse(&mut pool, &rhs, &["w", "v"]);
    let implicit = (["w", "v"].iter().zip(residuals))
        .map(|(&unknown, residuals)| ImplicitBlock {
            unknowns: vec![unknown.to_string()],
            jacobian: sparse(&mut pool, &residuals, &[unknown]),
            state_jacobian: sparse(&mut pool, &residuals, &states),
            residuals,
            initial_guess: vec![0.0],
            elements: Vec::new(),
        })
        .collect();
    let parameter = |name: &str, value| ParameterValue {
        name: name.into(),
        value,
        unit: String::new(),
        dimension: Dimension::DIMENSIONLESS,
    };
    StateModel {
        pool,
        states: states
            .iter()
            .map(|name| State {
                name: name.to_string(),
                kind: StateKind::CapacitorEffort,
                element: name.to_string(),
                initial: zero,
                dimension: None,
            })
            .collect(),
        inputs,
        parameters: vec![parameter("k", 2.0), parameter("m", 3.0)],
        prelude,
        outputs,
        rhs,
        jacobian,
        unknown_jacobian,
        implicit,
        execution_order: Vec::new(),
        algebraic_loops: Vec::new(),
        eliminations: Vec::new(),
        events,
    }
}
