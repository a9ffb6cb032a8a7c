//! The lumped hydraulic line shared by the end-to-end tests and the benches (included with
//! `#[path]`, since `tests/` and `benches/` are separate crates):
//! `Sf → 0(C0) → 1(R0, I0) → 0(C1) → … → 0(Cn) → R(load)`, five bonds per segment, a constant
//! inflow `Qin` from t = 0, every C and I in integral causality (2·n + 1 states).

use expr::units::Dimension;
use graph::{Bond, BondGraph, Element, ElementId, ElementKind, Input, Law, Parameter};

/// The line's coefficients, per segment, in SI units.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LineParameters {
    /// Compliance `Cl` of each volume (m³/Pa).
    pub(crate) c: f64,
    /// Resistance `Rl` of each segment (Pa·s/m³).
    pub(crate) r: f64,
    /// Inertance `Il` of each segment (Pa·s²/m³).
    pub(crate) i: f64,
    /// The load resistance `Rload` at the far end (Pa·s/m³).
    pub(crate) r_load: f64,
    /// The inflow `Qin` (m³/s).
    pub(crate) q_in: f64,
}

/// A law's form (`Law::Capacitance`, …), applied to its parsed text.
type LawForm = fn(expr::ExprId) -> Law;

struct Line {
    g: BondGraph,
    bonds: usize,
}

impl Line {
    fn law(&mut self, form: LawForm, text: &str) -> Law {
        form(self.g.exprs.parse(text).expect("the line's laws parse"))
    }

    fn element(
        &mut self,
        name: String,
        kind: ElementKind,
        law: Option<(LawForm, &str)>,
    ) -> ElementId {
        let mut element = Element::new(name, kind);
        if let Some((form, text)) = law {
            element = element.with_law(self.law(form, text));
        }
        self.g
            .add_element(element)
            .expect("the line's element names are unique")
    }

    /// A bond named `b<n>`; returns `n`.
    fn bond(&mut self, from: ElementId, to: ElementId) -> usize {
        self.bonds += 1;
        let n = self.bonds;
        self.g
            .add_bond(from, to, Bond::named(format!("b{n}")))
            .expect("the line's bond names are unique");
        n
    }

    /// A resistor whose law reads its own bond's default variables (`f_b<n>`, `e_b<n>`).
    fn resistor(&mut self, name: String, from: ElementId, law: fn(usize) -> (LawForm, String)) {
        let r = self.element(name, ElementKind::Resistor, None);
        let n = self.bond(from, r);
        let (form, text) = law(n);
        let law = self.law(form, &text);
        if let Some(element) = self.g.element_mut(r) {
            element.law = Some(law);
        }
    }
}

/// The line of `segments` segments with coefficients `p`.
pub(crate) fn lumped_line(segments: usize, p: LineParameters) -> BondGraph {
    use ElementKind::*;
    let mut l = Line {
        g: BondGraph::new(),
        bonds: 0,
    };
    for (name, value) in [("Cl", p.c), ("Rl", p.r), ("Il", p.i), ("Rload", p.r_load)] {
        l.g.add_parameter(Parameter {
            name: name.into(),
            value,
            dimension: Dimension::DIMENSIONLESS,
            unit: String::new(),
            description: None,
        })
        .expect("the line's parameter names are unique");
    }
    let qin =
        l.g.exprs
            .parse(&format!("step(t, 0, 0, {:e})", p.q_in))
            .expect("the inflow parses");
    l.g.add_input(Input {
        name: "Qin".into(),
        value: qin,
        dimension: Dimension::VOLUME_FLOW,
        description: None,
    })
    .expect("the inflow's name is new");
    let source = l.element("Qin_src".into(), FlowSource, Some((Law::Source, "Qin")));
    let mut node = l.element("P0".into(), ZeroJunction, None);
    l.bond(source, node);
    let c = l.element("C0".into(), Capacitor, Some((Law::Capacitance, "Cl")));
    l.bond(node, c);
    for k in 0..segments {
        let flow = l.element(format!("Q{k}"), OneJunction, None);
        l.bond(node, flow);
        l.resistor(format!("R{k}"), flow, |n| {
            (Law::EffortOfFlow, format!("Rl*f_b{n}"))
        });
        let i = l.element(format!("I{k}"), Inertia, Some((Law::Inertance, "Il")));
        l.bond(flow, i);
        node = l.element(format!("P{}", k + 1), ZeroJunction, None);
        l.bond(flow, node);
        let c = l.element(
            format!("C{}", k + 1),
            Capacitor,
            Some((Law::Capacitance, "Cl")),
        );
        l.bond(node, c);
    }
    l.resistor("Rload".into(), node, |n| {
        (Law::FlowOfEffort, format!("e_b{n}/Rload"))
    });
    l.g
}
