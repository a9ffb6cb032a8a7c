//! `algebra::derive` + `algebra::reduce` on synthetic hydraulic lines of 10² to 10⁵ segments:
//! is the symbolic compiler linear?
//!
//! The line is the lumped model of the book's hydraulic lines, repeated segments
//! Sf → 0(C) → 1(R, I) → 0(C) → … → R: every C and I integral, no loops, two states per
//! segment. Graph construction and causality (`causality::assign`) are outside the timed part;
//! the timed part is the equation set (`derive`) and the state model with its sparse Jacobian
//! (`reduce`).
//!
//! Run with `cargo bench --bench derive`; throughput is in segments, so criterion's "elem/s"
//! is segments per second.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use expr::units::Dimension;
use graph::{Bond, BondGraph, Element, ElementId, ElementKind, Input, Law, Parameter};
use std::hint::black_box;
use std::time::Duration;

const SEGMENTS: [usize; 4] = [100, 1_000, 10_000, 100_000];

/// A law: its form and its text.
type LawText = (fn(expr::ExprId) -> Law, String);

/// Builds the line: elements with laws over the line's parameters `Cl`, `Rl`, `Il`.
struct Line {
    g: BondGraph,
    bonds: usize,
}

impl Line {
    fn element(&mut self, name: String, kind: ElementKind, law: Option<LawText>) -> ElementId {
        let mut element = Element::new(name, kind);
        if let Some((form, text)) = law {
            let e = self.g.exprs.parse(&text).expect("bench laws parse");
            element = element.with_law(form(e));
        }
        self.g
            .add_element(element)
            .expect("bench element names are unique")
    }

    /// A bond named `b<n>`; returns `n`.
    fn bond(&mut self, from: ElementId, to: ElementId) -> usize {
        self.bonds += 1;
        let n = self.bonds;
        self.g
            .add_bond(from, to, Bond::named(format!("b{n}")))
            .expect("bench bond names are unique");
        n
    }

    fn parameter(&mut self, name: &str, value: f64) {
        self.g
            .add_parameter(Parameter {
                name: name.into(),
                value,
                dimension: Dimension::DIMENSIONLESS,
                unit: String::new(),
                description: None,
            })
            .expect("bench parameter names are unique");
    }
}

/// A lumped hydraulic line of `segments` segments (5 bonds each).
fn line(segments: usize) -> BondGraph {
    use ElementKind::*;
    let mut l = Line {
        g: BondGraph::new(),
        bonds: 0,
    };
    for (name, value) in [("Cl", 1e-13), ("Rl", 1e9), ("Il", 1e6)] {
        l.parameter(name, value);
    }
    let qin =
        l.g.exprs
            .parse("step(t, 0, 0, 1e-4)")
            .expect("bench input parses");
    l.g.add_input(Input {
        name: "Qin".into(),
        value: qin,
        dimension: Dimension::VOLUME_FLOW,
        description: None,
    })
    .expect("bench input name is new");
    let source = l.element(
        "Qin_src".into(),
        FlowSource,
        Some((Law::Source, "Qin".into())),
    );
    let mut node = l.element("P0".into(), ZeroJunction, None);
    l.bond(source, node);
    let c = l.element(
        "C0".into(),
        Capacitor,
        Some((Law::Capacitance, "Cl".into())),
    );
    l.bond(node, c);
    for k in 0..segments {
        let flow = l.element(format!("Q{k}"), OneJunction, None);
        l.bond(node, flow);
        let r = l.element(format!("R{k}"), Resistor, None);
        let n = l.bond(flow, r);
        let law =
            l.g.exprs
                .parse(&format!("Rl*f_b{n}"))
                .expect("bench laws parse");
        if let Some(e) = l.g.element_mut(r) {
            e.law = Some(Law::EffortOfFlow(law));
        }
        let i = l.element(
            format!("I{k}"),
            Inertia,
            Some((Law::Inertance, "Il".into())),
        );
        l.bond(flow, i);
        node = l.element(format!("P{}", k + 1), ZeroJunction, None);
        l.bond(flow, node);
        let c = l.element(
            format!("C{}", k + 1),
            Capacitor,
            Some((Law::Capacitance, "Cl".into())),
        );
        l.bond(node, c);
    }
    let load = l.element("Rload".into(), Resistor, None);
    let n = l.bond(node, load);
    let law =
        l.g.exprs
            .parse(&format!("e_b{n}/Rl"))
            .expect("bench laws parse");
    if let Some(e) = l.g.element_mut(load) {
        e.law = Some(Law::FlowOfEffort(law));
    }
    l.g
}

fn derive_and_reduce(c: &mut Criterion) {
    let mut group = c.benchmark_group("derive_reduce_line");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(10));
    for segments in SEGMENTS {
        let g = line(segments);
        let causal = causality::assign(&g);
        assert!(causal.is_valid(), "the bench line has no causal conflicts");
        let set = algebra::derive(&g, &causal).expect("the bench line derives");
        let model = algebra::reduce(&set).expect("the bench line reduces");
        assert_eq!(model.states.len(), 2 * segments + 1);
        group.throughput(Throughput::Elements(segments as u64));
        group.bench_with_input(BenchmarkId::new("derive", segments), &g, |b, g| {
            b.iter(|| algebra::derive(black_box(g), &causal).expect("the bench line derives"))
        });
        group.bench_with_input(BenchmarkId::new("reduce", segments), &set, |b, set| {
            b.iter(|| algebra::reduce(black_box(set)).expect("the bench line reduces"))
        });
    }
    group.finish();
}

criterion_group!(benches, derive_and_reduce);
criterion_main!(benches);
