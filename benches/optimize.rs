//! One optimisation of the valve–cylinder study (`examples/optimize_valve_cylinder.toml`: K and
//! Kf, ItAE of `Xm_dot` against the trapezoid over 0.5 s, 1001 output points, the implicit
//! constraint `peak(Pa) <= 0.5 MPa`, σ = 4, seed 1; 165 evaluations), against the same number
//! of plain `Simulator::run` calls on the same points: the search's own overhead (issue 10,
//! target ≤ 5 %).
//!
//! - `optimize/search`: `design::optimize::optimize_response` with the study's constraint
//!   (the initial complex on rayon's threads, then one trial at a time, each scored by
//!   `criterion_value` and checked by the constraint's response features), as
//!   `hydrobond optimize` runs it; "elem/s" is evaluations per second.
//! - `optimize/runs`: the history's points run by `Simulator::run` alone, scheduled as the
//!   search schedules them (the first σ in parallel on rayon, the rest one after another),
//!   nothing scored.
//!
//! After criterion, the plain part (best of [`ROUNDS`] interleaved rounds of each) prints the
//! ratio `t(search) / t(runs)` and the overhead against the 5 % target.

use criterion::{Criterion, Throughput, criterion_group};
use design::optimize::optimize_response;
use design::{OptimizationSpec, OptimizationStudy, Simulation, Simulator, SimulatorConfig};
use rayon::prelude::*;
use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

/// Interleaved rounds of the plain ratio (best of).
const ROUNDS: usize = 15;

fn setup() -> (Simulator, OptimizationStudy) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/optimize_valve_cylinder.toml");
    let spec = OptimizationSpec::read(&path).expect("the study parses");
    let derived = hydrobond::derive_file(spec.model()).expect("the model derives");
    let study = spec.resolve(&derived.state).expect("the study resolves");
    let simulator =
        Simulator::new(&derived.state, &SimulatorConfig::default()).expect("the model compiles");
    (simulator, study)
}

/// One optimisation; its evaluated points.
fn search(simulator: &Simulator, study: &OptimizationStudy) -> Vec<Vec<f64>> {
    let constraint = |point: &[f64], sim: &Simulation| study.violated(point, sim);
    let (_, history) = optimize_response(
        simulator,
        &study.run,
        &study.parameters,
        &study.start,
        &study.objective,
        Some(&constraint),
        &study.method,
    )
    .expect("the search runs");
    history.into_iter().map(|h| h.point).collect()
}

/// The same points, runs only: the first `sigma` in parallel, the rest in turn.
fn runs(simulator: &Simulator, study: &OptimizationStudy, points: &[Vec<f64>], sigma: usize) {
    let (batch, rest) = points.split_at(sigma.min(points.len()));
    batch.par_iter().for_each(|p| {
        black_box(simulator.run(&study.run_at(p)).ok());
    });
    for p in rest {
        black_box(simulator.run(&study.run_at(p)).ok());
    }
}

fn optimize(c: &mut Criterion) {
    let (simulator, study) = setup();
    let points = search(&simulator, &study);
    let sigma = complex_sigma(&study);
    let mut group = c.benchmark_group("optimize");
    group.throughput(Throughput::Elements(points.len() as u64));
    group.sample_size(20);
    group.measurement_time(Duration::from_secs(6));
    group.bench_function("search", |b| b.iter(|| search(&simulator, &study)));
    group.bench_function("runs", |b| {
        b.iter(|| runs(&simulator, &study, &points, sigma));
    });
    group.finish();
}

/// Best of `ROUNDS` interleaved rounds of the search and of its runs alone.
fn ratio() {
    let (simulator, study) = setup();
    let points = search(&simulator, &study);
    let sigma = complex_sigma(&study);
    let (mut best_search, mut best_runs) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..ROUNDS {
        let start = Instant::now();
        black_box(search(&simulator, &study));
        best_search = best_search.min(start.elapsed().as_secs_f64());
        let start = Instant::now();
        runs(&simulator, &study, &points, sigma);
        best_runs = best_runs.min(start.elapsed().as_secs_f64());
    }
    let n = points.len() as f64;
    let ratio = best_search / best_runs;
    println!(
        "optimize ratio: {} evaluations; search {:.2} ms ({:.0} evaluations/s), runs alone \
         {:.2} ms ({:.0} runs/s); t(search)/t(runs) = {ratio:.3}: overhead {:+.1} % (target \
         ≤ 5 %: {}), best of {ROUNDS}",
        points.len(),
        best_search * 1e3,
        n / best_search,
        best_runs * 1e3,
        n / best_runs,
        (ratio - 1.0) * 100.0,
        if ratio <= 1.05 { "met" } else { "missed" }
    );
}

criterion_group!(benches, optimize);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    ratio();
}

/// σ of the study's Complex: the size of the batch the search asks for first.
fn complex_sigma(study: &OptimizationStudy) -> usize {
    match &study.method {
        design::Method::Complex(c) => c.sigma.unwrap_or(2 * study.parameters.len()),
        other => panic!("the bench's study uses the Complex, not {}", other.name()),
    }
}
