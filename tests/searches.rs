//! The comparison issue 10 asks for: the book's Complex vs Complex-RF vs Complex-RFP vs
//! Nelder–Mead on the same problems, 20 seeds each, counting evaluations to converge (median
//! and worst) and evaluations per converged optimum (all evaluations of the 20 searches over
//! the searches that converged to the optimum). `cargo test --test searches -- --nocapture`
//! prints the tables that `crates/design/README.md` ("Searches") quotes.
//!
//! A search "finds the optimum" when it ends [`Termination::Converged`] with a value within a
//! stated tolerance of the known (standard functions) or best-found (simulations) optimum.
//! Every search is run once per seed (no restarts). The starts: Rosenbrock from a point of [−2, 2]² (a low-discrepancy sequence over the seeds, the same for every method); the corner problem from (1, 1); the
//! simulations from their fixed starts (the book's midpoints for the servo). The seed drives
//! the Complex's initial points, Complex-RF's noise, and Nelder–Mead's step signs only (so
//! Nelder–Mead has at most 2ⁿ = 4 distinct runs from a fixed start).

#[path = "common/searches.rs"]
mod problems;

use hydrobond::design::optimize::{Evaluation, Method, Outcome, Termination, run};
use problems::{Problem, methods, servo, solve, valve_cylinder};

const SEEDS: u64 = 20;

/// One method's 20 searches on one problem.
struct Tally {
    method: &'static str,
    outcomes: Vec<Outcome>,
}

impl Tally {
    /// Evaluations to converge, sorted, of the searches that found the optimum.
    fn converged_evaluations(&self, found: impl Fn(&Outcome) -> bool) -> Vec<usize> {
        let mut e: Vec<usize> = self
            .outcomes
            .iter()
            .filter(|o| found(o))
            .map(|o| o.evaluations)
            .collect();
        e.sort_unstable();
        e
    }

    /// Prints one row: found / 20, median and worst evaluations of those, evaluations per
    /// converged optimum. Gives the last.
    fn print(&self, problem: &str, found: impl Fn(&Outcome) -> bool) -> f64 {
        let e = self.converged_evaluations(&found);
        let total: usize = self.outcomes.iter().map(|o| o.evaluations).sum();
        let per = if e.is_empty() {
            f64::INFINITY
        } else {
            total as f64 / e.len() as f64
        };
        let median = e.get(e.len() / 2).copied().unwrap_or(0);
        let worst = e.last().copied().unwrap_or(0);
        let best = self
            .outcomes
            .iter()
            .map(|o| o.best_value)
            .fold(f64::INFINITY, f64::min);
        println!(
            "| {problem} | {} | {}/{} | {median} | {worst} | {per:.1} | {best:.6e} |",
            self.method,
            e.len(),
            self.outcomes.len()
        );
        per
    }
}

fn header() {
    println!(
        "| problem | method | found | median evals | worst evals | evals per found optimum | best value |"
    );
    println!("|---|---|---|---|---|---|---|");
}

/// Runs every method from every seed with `search`.
fn tallies(beta: f64, search: impl Fn(&Method) -> Outcome) -> Vec<Tally> {
    let mut tallies: Vec<Tally> = methods(beta, 0)
        .iter()
        .map(|m| Tally {
            method: m.name(),
            outcomes: Vec::new(),
        })
        .collect();
    for seed in 0..SEEDS {
        for (tally, method) in tallies.iter_mut().zip(methods(beta, seed)) {
            tally.outcomes.push(search(&method));
        }
    }
    tallies
}

fn rosenbrock(p: &[f64]) -> f64 {
    (1.0 - p[0]).powi(2) + 100.0 * (p[1] - p[0] * p[0]).powi(2)
}

/// The standard functions: every new search finds the known optimum from all 20 seeds; the
/// book's Complex from most (without its restarts, a first attempt may end in "program
/// failed" in Rosenbrock's curved valley: `complex/tests.rs`).
#[test]
fn searches_compared_on_standard_functions() {
    header();
    // Rosenbrock on [−2, 2]², f* = 0 at (1, 1); found: f ≤ 1e-6. β = 1e-12.
    let bounds = [(-2.0, 2.0), (-2.0, 2.0)];
    let ts = tallies(1e-12, |method| {
        // The same start for every method of a seed.
        let seed = method.seed().unwrap_or(0);
        // Spread over the square by the golden and silver ratios' fractional parts.
        let frac = |x: f64| x - x.floor();
        let k = seed as f64 + 1.0;
        let start = [
            -2.0 + 4.0 * frac(0.618_033_988_7 * k),
            -2.0 + 4.0 * frac(0.414_213_562_4 * k),
        ];
        let mut search = method.build(&bounds, &start).expect("a search");
        run(&mut *search, |p| Evaluation::Feasible(rosenbrock(p))).expect("runs")
    });
    let found = |o: &Outcome| o.termination == Termination::Converged && o.best_value <= 1e-6;
    let per: Vec<f64> = ts.iter().map(|t| t.print("Rosenbrock", found)).collect();
    for t in &ts[1..] {
        assert_eq!(
            t.converged_evaluations(found).len(),
            20,
            "{} on Rosenbrock",
            t.method
        );
    }
    assert!(
        ts[0].converged_evaluations(found).len() >= 10,
        "the Complex"
    );
    assert!(per.iter().all(|p| p.is_finite()));

    // The corner of [0, 2]² for (x − 3)² + (y + 1)², f* = 2 at (2, 0); found: f within 1e-5
    // of 2 (the Complex relocates δ·range = 2e-6 inside a bound). β = 1e-12.
    let ts = tallies(1e-12, |method| {
        let mut search = method
            .build(&[(0.0, 2.0); 2], &[1.0, 1.0])
            .expect("a search");
        run(&mut *search, |p| {
            Evaluation::Feasible((p[0] - 3.0).powi(2) + (p[1] + 1.0).powi(2))
        })
        .expect("runs")
    });
    let found =
        |o: &Outcome| o.termination == Termination::Converged && (o.best_value - 2.0).abs() < 1e-5;
    for t in &ts {
        t.print("corner", found);
        assert_eq!(
            t.converged_evaluations(found).len(),
            20,
            "{} on the corner",
            t.method
        );
    }
}

/// The simulation problems: every search converges, and to the same optimum: its value within
/// `tolerance` of the best any search found. Gives the tallies.
fn compare(problem: &Problem, tolerance: f64) -> Vec<Tally> {
    let ts = tallies(problem.beta, |method| solve(problem, method).0);
    let best = ts
        .iter()
        .flat_map(|t| t.outcomes.iter().map(|o| o.best_value))
        .fold(f64::INFINITY, f64::min);
    let found = |o: &Outcome| {
        o.termination == Termination::Converged && o.best_value <= best * (1.0 + tolerance)
    };
    for t in &ts {
        t.print(problem.name, found);
    }
    for t in &ts {
        let converged = t
            .outcomes
            .iter()
            .filter(|o| o.termination == Termination::Converged)
            .count();
        let gap = t
            .outcomes
            .iter()
            .map(|o| o.best_value / best - 1.0)
            .fold(0.0, f64::max);
        println!(
            "{} {}: {converged}/20 converged, worst best value {:.2} % above the best found",
            problem.name,
            t.method,
            100.0 * gap
        );
    }
    ts
}

/// The valve–cylinder trapezoid fit: every method converges from every seed, and to within
/// 1 % of the best ItAE found from all 20 seeds, except Complex-RFP from one seed (observed:
/// seed 0..20 gives one search that converges 8 % above, its complex collapsed against the
/// pressure constraint, where infeasible trials take the worst value and the retractions
/// pull the complex together). The optimum sits on that constraint.
#[test]
fn searches_compared_on_the_valve_cylinder_fit() {
    let problem = valve_cylinder();
    header();
    let ts = compare(&problem, 0.01);
    let best = best_of(&ts);
    for t in &ts {
        assert!(
            t.outcomes
                .iter()
                .all(|o| o.termination == Termination::Converged),
            "{}",
            t.method
        );
        let found = t.converged_evaluations(|o| o.best_value <= best * 1.01);
        let least = if t.method == "complex-rfp" { 19 } else { 20 };
        assert!(found.len() >= least, "{}: {}", t.method, found.len());
    }
}

/// The §9.5 servo surrogate: every method converges from every seed to within 3 % of the best
/// ItAE found (the book's β = 30E-6 mm·s² is 0.9 % of the optimum, so a complex converged on
/// its spread may sit a few β above it), with K1 in [0.020, 0.028] (`tests/optimize_servo.rs`
/// observes 0.024). K2 is not checked: ItAE changes by only about 1 % over K2's whole range,
/// less than the spread β allows, so a search converged on β may end anywhere along K2 (one
/// Complex search ends on its upper bound).
#[test]
fn searches_compared_on_the_servo() {
    let problem = servo();
    header();
    let ts = compare(&problem, 0.03);
    let best = best_of(&ts);
    for t in &ts {
        for o in &t.outcomes {
            assert_eq!(o.termination, Termination::Converged, "{}", t.method);
            assert!(
                o.best_value <= best * 1.03,
                "{}: {}",
                t.method,
                o.best_value
            );
            assert!(
                (0.02..0.028).contains(&o.best[0]),
                "{}: K1 = {}",
                t.method,
                o.best[0]
            );
        }
    }
}

/// The lowest value any search found.
fn best_of(ts: &[Tally]) -> f64 {
    ts.iter()
        .flat_map(|t| t.outcomes.iter().map(|o| o.best_value))
        .fold(f64::INFINITY, f64::min)
}
