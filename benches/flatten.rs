//! Flattening component instances (issue 11): is it linear in the instance count?
//!
//! A lumped hydraulic line of N segments, each a `use Segment AS S<k>` (an R and an I on a
//! 1-junction, a C on a 0-junction, two ports), for N = 10², 10³ and 10⁴. Timed from model text:
//! - `flatten`: parse and flatten (`Model::flatten`);
//! - `build`: parse, flatten and build the bond graph (`Model::to_bond_graph`);
//! - `flat_baseline`: the same line written without components, parsed and built: the baseline
//!   the component form is compared with, in the same run.
//!
//! Run with `cargo bench --bench flatten`; throughput is in instances (segments).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::fmt::Write;
use std::hint::black_box;
use std::time::Duration;

const SIZES: [usize; 3] = [100, 1_000, 10_000];

const SEGMENT: &str = "\
component Segment
  port a: hydraulic at Jq
  port b: hydraulic at Jp
  param R0 = 1e9 Pa*s/m^3
  param I0 = 1e6 kg/m^4
  param C0 = 1e-13 m^3/Pa
  R Rl  Pr = R0*Q
  I Il  I = I0
  C Cs  C = C0
  bond 1:Jq -> Rl [Pr / Q]
  bond Jq -> Il
  bond Jq -> 0:Jp
  bond Jp -> Cs
end
";

/// The line of `n` segments as component instances.
fn with_components(n: usize) -> String {
    let mut text =
        format!("{SEGMENT}param Qp = 1e-4 m^3/s\nSf PUMP  flow = Qp\nR Rload  Pl = 1e9*Ql\n");
    for k in 0..n {
        let _ = writeln!(text, "use Segment AS S{k}");
    }
    let _ = writeln!(text, "bond PUMP -> S0.a");
    for k in 1..n {
        let _ = writeln!(text, "bond S{}.b -> S{k}.a", k - 1);
    }
    let _ = writeln!(text, "bond S{}.b -> Rload [Pl / Ql]", n - 1);
    text
}

/// The same line written element by element.
fn flat(n: usize) -> String {
    let mut text = String::from(
        "param Qp = 1e-4 m^3/s\nparam R0 = 1e9 Pa*s/m^3\nparam I0 = 1e6 kg/m^4\nparam C0 = 1e-13 m^3/Pa\nSf PUMP  flow = Qp\nR Rload  Pl = 1e9*Ql\n",
    );
    for k in 0..n {
        let _ = writeln!(
            text,
            "R Rl{k}  Pr{k} = R0*Q{k}\nI Il{k}  I = I0\nC Cs{k}  C = C0"
        );
    }
    let _ = writeln!(text, "bond PUMP -> 1:Jq0");
    for k in 0..n {
        let _ = writeln!(
            text,
            "bond Jq{k} -> Rl{k} [Pr{k} / Q{k}]\nbond Jq{k} -> Il{k}\nbond Jq{k} -> 0:Jp{k}\nbond Jp{k} -> Cs{k}"
        );
        if k + 1 < n {
            let _ = writeln!(text, "bond Jp{k} -> 1:Jq{}", k + 1);
        }
    }
    let _ = writeln!(text, "bond Jp{} -> Rload [Pl / Ql]", n - 1);
    text
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("flatten");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for n in SIZES {
        let components = with_components(n);
        let plain = flat(n);
        // The two forms must be the same circuit: same element and bond counts.
        let a = model::parse("c.hbm", &components)
            .and_then(|m| m.to_bond_graph())
            .expect("the component line builds");
        let b = model::parse("f.hbm", &plain)
            .and_then(|m| m.to_bond_graph())
            .expect("the flat line builds");
        assert_eq!(
            (a.element_count(), a.bond_count()),
            (b.element_count(), b.bond_count())
        );
        group.throughput(Throughput::Elements(n as u64));
        group.bench_with_input(
            BenchmarkId::new("flatten", n),
            &components,
            |bench, text| {
                bench.iter(|| {
                    let model = model::parse("c.hbm", text).expect("parses");
                    black_box(model.flatten().expect("flattens"))
                });
            },
        );
        group.bench_with_input(BenchmarkId::new("build", n), &components, |bench, text| {
            bench.iter(|| {
                let model = model::parse("c.hbm", text).expect("parses");
                black_box(model.to_bond_graph().expect("builds"))
            });
        });
        group.bench_with_input(
            BenchmarkId::new("flat_baseline", n),
            &plain,
            |bench, text| {
                bench.iter(|| {
                    let model = model::parse("f.hbm", text).expect("parses");
                    black_box(model.to_bond_graph().expect("builds"))
                });
            },
        );
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
