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

#[path = "../tests/common/lumped_line.rs"]
mod lumped_line;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use lumped_line::{LineParameters, lumped_line};
use std::hint::black_box;
use std::time::Duration;

const SEGMENTS: [usize; 4] = [100, 1_000, 10_000, 100_000];

/// A lumped hydraulic line of `segments` segments (5 bonds each); the load resistance equals a
/// segment's, as it always did here.
fn line(segments: usize) -> graph::BondGraph {
    lumped_line(
        segments,
        LineParameters {
            c: 1e-13,
            r: 1e9,
            i: 1e6,
            r_load: 1e9,
            q_in: 1e-4,
        },
    )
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
