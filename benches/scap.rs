//! SCAP on synthetic bond graphs of 10³ to 10⁶ bonds: is causality assignment linear?
//!
//! Two shapes, graph construction outside the timed part:
//! - `line`: a long hydraulic line as repeated segments, Sf → 0(C) → 1(R, I) → 0(C) → … → R,
//!   the lumped-line model of the book's hydraulic lines (every C and I integral, no loops);
//! - `star`: one 0-junction carrying a flow source, a C and every other bond to an R
//!   (a 10⁶-bond junction must not make SCAP quadratic).
//!
//! Run with `cargo bench --bench scap`; throughput is in bonds, so criterion's
//! "elem/s" is bonds per second.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use graph::{Bond, BondGraph, Element, ElementId, ElementKind};
use std::hint::black_box;
use std::time::Duration;

const SIZES: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];

fn add(g: &mut BondGraph, name: String, kind: ElementKind) -> ElementId {
    g.add_element(Element::new(name, kind))
        .expect("bench element names are unique")
}

fn bond(g: &mut BondGraph, from: ElementId, to: ElementId, n: &mut usize) {
    *n += 1;
    g.add_bond(from, to, Bond::named(format!("b{n}")))
        .expect("bench bond names are unique");
}

/// A lumped hydraulic line of about `bonds` bonds: 5 bonds per segment.
fn line(bonds: usize) -> BondGraph {
    use ElementKind::*;
    let mut g = BondGraph::new();
    let mut n = 0;
    let source = add(&mut g, "Qin".into(), FlowSource);
    let mut node = add(&mut g, "P0".into(), ZeroJunction);
    bond(&mut g, source, node, &mut n);
    let c = add(&mut g, "C0".into(), Capacitor);
    bond(&mut g, node, c, &mut n);
    let segments = (bonds.saturating_sub(3) / 5).max(1);
    for k in 0..segments {
        let flow = add(&mut g, format!("Q{k}"), OneJunction);
        bond(&mut g, node, flow, &mut n);
        let r = add(&mut g, format!("R{k}"), Resistor);
        bond(&mut g, flow, r, &mut n);
        let i = add(&mut g, format!("I{k}"), Inertia);
        bond(&mut g, flow, i, &mut n);
        node = add(&mut g, format!("P{}", k + 1), ZeroJunction);
        bond(&mut g, flow, node, &mut n);
        let c = add(&mut g, format!("C{}", k + 1), Capacitor);
        bond(&mut g, node, c, &mut n);
    }
    let load = add(&mut g, "Rload".into(), Resistor);
    bond(&mut g, node, load, &mut n);
    g
}

/// A 0-junction with a flow source, a C and `bonds - 2` R elements.
fn star(bonds: usize) -> BondGraph {
    use ElementKind::*;
    let mut g = BondGraph::new();
    let mut n = 0;
    let source = add(&mut g, "Qin".into(), FlowSource);
    let hub = add(&mut g, "P".into(), ZeroJunction);
    bond(&mut g, source, hub, &mut n);
    let c = add(&mut g, "C".into(), Capacitor);
    bond(&mut g, hub, c, &mut n);
    for k in 0..bonds.saturating_sub(2) {
        let r = add(&mut g, format!("R{k}"), Resistor);
        bond(&mut g, hub, r, &mut n);
    }
    g
}

fn bench_shape(c: &mut Criterion, name: &str, build: fn(usize) -> BondGraph) {
    let mut group = c.benchmark_group(format!("scap/{name}"));
    group.sample_size(10);
    for size in SIZES {
        let g = build(size);
        let causal = causality::assign(&g);
        assert!(causal.is_valid(), "the {name} graph is a valid model");
        assert!(causal.report().algebraic_loops.is_empty());
        group.throughput(Throughput::Elements(g.bond_count() as u64));
        let budget = if size >= 100_000 { 10 } else { 3 };
        group.measurement_time(Duration::from_secs(budget));
        group.warm_up_time(Duration::from_secs(1));
        group.bench_with_input(BenchmarkId::from_parameter(g.bond_count()), &g, |b, g| {
            b.iter(|| causality::assign(black_box(g)))
        });
    }
    group.finish();
}

fn scap(c: &mut Criterion) {
    bench_shape(c, "line", line);
    bench_shape(c, "star", star);
}

criterion_group!(benches, scap);
criterion_main!(benches);
