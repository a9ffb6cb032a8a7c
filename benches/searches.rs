//! Wall time of one whole optimisation by each search on the two simulation problems of
//! `tests/common/searches.rs` (the valve–cylinder trapezoid fit and the §9.5 servo surrogate),
//! each batch a search asks for evaluated in parallel on rayon's pool (all cores: 2 on the
//! reference machine), seed 0: the book's Complex (the baseline), Complex-RF, Complex-RFP (2
//! candidates), Nelder–Mead. `cargo bench --bench searches`; the ratios against the Complex
//! are in `crates/design/README.md` ("Searches").
//!
//! Before criterion runs, each search's evaluations and rounds (asks) at seed 0 are printed,
//! so a time can be read as evaluations × run time ÷ the parallelism of its batches.

#[path = "../tests/common/searches.rs"]
mod problems;

use criterion::{Criterion, criterion_group, criterion_main};
use problems::{Problem, methods, servo, solve, valve_cylinder};
use std::hint::black_box;
use std::time::Duration;

fn bench_problem(c: &mut Criterion, problem: &Problem) {
    let mut group = c.benchmark_group(format!("searches/{}", problem.name));
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(8));
    for method in methods(problem.beta, 0) {
        let (outcome, history) = solve(problem, &method);
        println!(
            "{} {}: {:?}, {} evaluations ({} in history), best {:.6e}",
            problem.name,
            method.name(),
            outcome.termination,
            outcome.evaluations,
            history.len(),
            outcome.best_value
        );
        group.bench_function(method.name(), |b| {
            b.iter(|| black_box(solve(problem, &method).0.evaluations));
        });
    }
    group.finish();
}

fn searches(c: &mut Criterion) {
    bench_problem(c, &valve_cylinder());
    bench_problem(c, &servo());
}

criterion_group!(benches, searches);
criterion_main!(benches);
