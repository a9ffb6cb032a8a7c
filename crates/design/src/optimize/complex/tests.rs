#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]
use super::*;

fn rosenbrock(p: &[f64]) -> f64 {
    (1.0 - p[0]).powi(2) + 100.0 * (p[1] - p[0] * p[0]).powi(2)
}

/// Runs the search as the book advises ("usually one or two attempts at optimization are
/// required"): each attempt starts from the previous attempt's best point with a new seed, until
/// an attempt converges without improving on the previous best by more than `1e-9`, at most
/// `attempts` attempts. Gives the last outcome, the attempts made and the reflections over all
/// attempts. A restart re-spreads a complex that flattened onto a bound or ended in "program
/// failed" in a curved valley.
fn with_restarts(
    bounds: &[(f64, f64)],
    start: &[f64],
    config: &ComplexConfig,
    attempts: usize,
    f: impl Fn(&[f64]) -> Evaluation,
) -> (ComplexOutcome, usize, usize) {
    let mut start = start.to_vec();
    let mut reflections = 0;
    let mut previous = f64::INFINITY;
    for attempt in 0..attempts {
        let config = ComplexConfig {
            seed: config.seed.wrapping_add(1000 * attempt as u64),
            ..config.clone()
        };
        let (outcome, _) = minimize(bounds, &start, &config, &f).unwrap();
        reflections += outcome.reflections;
        let settled =
            outcome.termination == Termination::Converged && previous - outcome.best_value <= 1e-9;
        if settled || attempt + 1 == attempts {
            return (outcome, attempt + 1, reflections);
        }
        previous = outcome.best_value;
        start.clone_from(&outcome.best);
    }
    unreachable!()
}

/// Rosenbrock's valley on [−2, 2]², from the range midpoints (0, 0) as in the book's example
/// (§9.5), 20 seeds. β = 1e-8 on the spread; the tolerance is on the function value,
/// f ≤ 1e-6, and on position, |x − 1| < 5e-3, |y − 1| < 1e-2 (f ≤ 1e-6 allows ≈ 2e-3 along
/// the valley's floor): the Complex method converges on the spread of values, not on
/// position. In the curved valley the centroid of the other points can be worse than the
/// worst point, so a run can end in "program failed", and a complex can flatten onto a bound
/// (every relocated coordinate is put at the same δ inside it) and converge there; as the
/// book advises, the search is re-run from its best point ([`with_restarts`]), at most 8
/// attempts. (From (−1.2, 1) instead, seed 10 flattens onto y = 2 at (√2, 2), on the valley's
/// floor, and every restart from there collapses back.)
#[test]
fn rosenbrock_from_20_seeds() {
    let bounds = [(-2.0, 2.0), (-2.0, 2.0)];
    let mut report = Vec::new();
    let mut first = Vec::new();
    for seed in 0..20 {
        let config = ComplexConfig {
            beta: 1e-8,
            seed,
            ..ComplexConfig::default()
        };
        let f = |p: &[f64]| Evaluation::Feasible(rosenbrock(p));
        let (one, _) = minimize(&bounds, &[0.0, 0.0], &config, f).unwrap();
        first.push((one.termination, one.reflections, one.best_value));
        let (outcome, attempts, reflections) = with_restarts(&bounds, &[0.0, 0.0], &config, 8, f);
        assert_eq!(outcome.termination, Termination::Converged, "seed {seed}");
        assert!(outcome.best_value <= 1e-6, "seed {seed}: {outcome:?}");
        assert!(
            (outcome.best[0] - 1.0).abs() < 5e-3,
            "seed {seed}: {outcome:?}"
        );
        assert!(
            (outcome.best[1] - 1.0).abs() < 1e-2,
            "seed {seed}: {outcome:?}"
        );
        report.push((seed, attempts, reflections, outcome.best_value));
    }
    // A first attempt either ends in "program failed" or has found the minimum.
    for (seed, (termination, _, value)) in first.iter().enumerate() {
        assert!(
            *termination == Termination::ProgramFailed || *value <= 1e-6,
            "seed {seed}: {termination:?} at {value}"
        );
    }
    eprintln!("rosenbrock first attempts (termination, reflections, f): {first:?}");
    eprintln!("rosenbrock (seed, attempts, reflections over all, f): {report:?}");
}

/// f = (x − 3)² + (y + 1)² on [0, 2]²: the minimum (2, 0), f = 2, on two bounds. A reflected
/// point beyond a bound is put δ·range = 2e-6 inside it, so the best point lies within 1e-4
/// of the corner and f within 1e-3 of 2. β = 1e-9. One attempt each.
#[test]
fn minimum_on_a_bound_from_20_seeds() {
    let bounds = [(0.0, 2.0), (0.0, 2.0)];
    let mut report = Vec::new();
    for seed in 0..20 {
        let config = ComplexConfig {
            beta: 1e-9,
            seed,
            ..ComplexConfig::default()
        };
        let (outcome, history) = minimize(&bounds, &[1.0, 1.0], &config, |p| {
            Evaluation::Feasible((p[0] - 3.0).powi(2) + (p[1] + 1.0).powi(2))
        })
        .unwrap();
        // A relocated coordinate sits exactly δ·range = 2e-6 inside its bound.
        let inset = config.delta * 2.0;
        let relocated: Vec<_> = history.iter().filter(|e| e.relocated).collect();
        assert!(!relocated.is_empty());
        for e in relocated {
            assert!(
                e.point.iter().any(|&x| x == inset || x == 2.0 - inset),
                "{e:?}"
            );
        }
        assert_eq!(outcome.termination, Termination::Converged, "seed {seed}");
        assert!(
            (outcome.best[0] - 2.0).abs() < 1e-4,
            "seed {seed}: {outcome:?}"
        );
        assert!(outcome.best[1].abs() < 1e-4, "seed {seed}: {outcome:?}");
        assert!(
            (outcome.best_value - 2.0).abs() < 1e-3,
            "seed {seed}: {outcome:?}"
        );
        for v in &outcome.complex {
            for (x, (min, max)) in v.point.iter().zip(bounds) {
                assert!(*x >= min && *x <= max);
            }
        }
        report.push((seed, outcome.reflections));
    }
    eprintln!("bound (seed, reflections): {report:?}");
}

/// f = x² + y² on [−2, 2]² with the implicit constraint x + y ≥ 1, which cuts off the
/// unconstrained minimum (0, 0): the constrained minimum is (½, ½), f = ½. β = 1e-9.
#[test]
fn implicit_constraint_from_20_seeds() {
    let bounds = [(-2.0, 2.0), (-2.0, 2.0)];
    let mut report = Vec::new();
    for seed in 0..20 {
        let config = ComplexConfig {
            beta: 1e-9,
            seed,
            ..ComplexConfig::default()
        };
        let (outcome, history) = minimize(&bounds, &[1.5, 1.5], &config, |p| {
            if p[0] + p[1] >= 1.0 {
                Evaluation::Feasible(p[0] * p[0] + p[1] * p[1])
            } else {
                Evaluation::infeasible("x + y >= 1")
            }
        })
        .unwrap();
        assert_eq!(outcome.termination, Termination::Converged, "seed {seed}");
        for v in &outcome.complex {
            assert!(v.point[0] + v.point[1] >= 1.0, "seed {seed}: {v:?}");
        }
        assert!(
            (outcome.best_value - 0.5).abs() < 1e-3,
            "seed {seed}: {outcome:?}"
        );
        assert!(
            (outcome.best[0] - 0.5).abs() < 0.05,
            "seed {seed}: {outcome:?}"
        );
        assert!(
            (outcome.best[1] - 0.5).abs() < 0.05,
            "seed {seed}: {outcome:?}"
        );
        let rejected = history
            .iter()
            .filter(|e| matches!(&e.rejection, Some(Rejection::Infeasible { constraint: Some(c) }) if c == "x + y >= 1"))
            .count();
        assert!(rejected > 0, "seed {seed}: the constraint was never met");
        assert!(
            history
                .iter()
                .any(|e| e.stage == Stage::Initial && e.moves > 0 && e.accepted),
            "seed {seed}: no infeasible initial point was moved into the feasible region"
        );
        report.push((seed, outcome.reflections, rejected));
    }
    eprintln!("implicit (seed, reflections, infeasible points): {report:?}");
}

/// A function that fails everywhere except the start: every reflection is a repeater, down to
/// θ for the worst and then the second-worst point: "program failed", an outcome.
#[test]
fn failing_everywhere_but_the_start_is_program_failed() {
    let start = [0.3, -0.2];
    let config = ComplexConfig::default();
    let (outcome, history) = minimize(&[(-1.0, 1.0), (-1.0, 1.0)], &start, &config, |p| {
        if p == start {
            Evaluation::Feasible(1.0)
        } else if p[0] > 0.0 {
            Evaluation::Feasible(f64::NAN)
        } else {
            Evaluation::failed("diverged")
        }
    })
    .unwrap();
    assert_eq!(outcome.termination, Termination::ProgramFailed);
    assert_eq!(outcome.reflections, 0);
    assert_eq!(outcome.best, start);
    assert_eq!(outcome.best_value, 1.0);
    assert_eq!(outcome.spread, None);
    // σ = 4 initial points, then 11 trials (α = 1.3 halved to below θ = 1e-3) for the worst
    // and 11 for the second-worst.
    assert_eq!(history.len(), 4 + 11 + 11);
    let trials = &history[4..];
    assert!(trials[..11].iter().all(|e| e.stage == Stage::ReflectWorst));
    assert!(
        trials[11..]
            .iter()
            .all(|e| e.stage == Stage::ReflectSecondWorst)
    );
    assert!(
        trials.iter().all(|e| !e.accepted
            && e.rejection == Some(Rejection::Repeater)
            && e.failure.is_some())
    );
    let alphas: Vec<f64> = trials[..11].iter().map(|e| e.alpha.unwrap()).collect();
    assert_eq!(alphas[0], 1.3);
    assert!(alphas.windows(2).all(|w| w[1] == w[0] / 2.0));
    assert!(
        history
            .iter()
            .any(|e| e.failure.as_deref() == Some("diverged"))
    );
    assert!(
        history
            .iter()
            .any(|e| e.failure.as_deref() == Some("the criterion is NaN"))
    );
}

/// The history records every evaluation, in the order told, with the points asked for.
#[test]
fn history_records_every_evaluation_in_order() {
    let bounds = [(-2.0, 2.0), (-2.0, 2.0)];
    let config = ComplexConfig {
        beta: 1e-6,
        seed: 3,
        ..ComplexConfig::default()
    };
    let mut complex = Complex::new(&bounds, &[1.5, 1.5], &config).unwrap();
    let mut asked = Vec::new();
    let mut told = Vec::new();
    let outcome = loop {
        match complex.ask() {
            Ask::Evaluate(points) => {
                if told.is_empty() {
                    assert_eq!(points.len(), 4, "the initial complex comes as one batch");
                    assert_eq!(points[0], vec![1.5, 1.5]);
                } else {
                    // Moved infeasible initial points come as a batch, trial points one by one.
                    assert!(!points.is_empty() && points.len() < 4);
                }
                let results: Vec<Evaluation> = points
                    .iter()
                    .map(|p| {
                        if p[0] + p[1] >= 1.0 {
                            Evaluation::Feasible(p[0] * p[0] + p[1] * p[1])
                        } else {
                            Evaluation::Infeasible { constraint: None }
                        }
                    })
                    .collect();
                asked.extend(points);
                told.extend(results.clone());
                complex.tell(results).unwrap();
            }
            Ask::Done(outcome) => break outcome,
        }
    };
    let history = complex.history().to_vec();
    assert_eq!(history.len(), asked.len());
    assert_eq!(outcome.evaluations, asked.len());
    assert_eq!(
        outcome.reflections,
        history
            .iter()
            .filter(|e| e.accepted
                && matches!(e.stage, Stage::ReflectWorst | Stage::ReflectSecondWorst))
            .count()
    );
    for (i, ((entry, point), result)) in history.iter().zip(&asked).zip(&told).enumerate() {
        assert_eq!(entry.index, i);
        assert_eq!(&entry.point, point);
        match result {
            Evaluation::Feasible(v) => {
                assert_eq!(entry.value, Some(*v));
                assert!(entry.feasible);
                assert_eq!(entry.accepted, entry.rejection.is_none());
            }
            _ => {
                assert_eq!(entry.value, None);
                assert!(!entry.feasible && !entry.accepted);
                assert_eq!(
                    entry.rejection,
                    Some(Rejection::Infeasible { constraint: None })
                );
            }
        }
        for (x, (min, max)) in point.iter().zip(bounds) {
            assert!(*x >= min && *x <= max);
        }
    }
    assert_eq!(history[0].stage, Stage::Start);
    // After the search ends, telling is an error.
    assert_eq!(complex.tell(vec![]), Err(ComplexError::NotAsked));
    // Plain serde data.
    let json = serde_json::to_string(&history).unwrap();
    let back: Vec<HistoryEntry> = serde_json::from_str(&json).unwrap();
    assert_eq!(back.len(), history.len());
}

/// The same seed gives the same history bit for bit; another seed another one.
#[test]
fn the_same_seed_gives_the_same_history() {
    let run = |seed| {
        let config = ComplexConfig {
            beta: 1e-8,
            seed,
            ..ComplexConfig::default()
        };
        minimize(&[(-2.0, 2.0), (-2.0, 2.0)], &[-1.2, 1.0], &config, |p| {
            Evaluation::Feasible(rosenbrock(p))
        })
        .unwrap()
    };
    let bits = |h: &[HistoryEntry]| -> Vec<(Vec<u64>, Option<u64>, bool)> {
        h.iter()
            .map(|e| {
                (
                    e.point.iter().map(|x| x.to_bits()).collect(),
                    e.value.map(f64::to_bits),
                    e.accepted,
                )
            })
            .collect()
    };
    let (a, ha) = run(11);
    let (b, hb) = run(11);
    assert_eq!(a, b);
    assert_eq!(ha, hb);
    assert_eq!(bits(&ha), bits(&hb));
    let (_, hc) = run(12);
    assert_ne!(bits(&ha), bits(&hc));
}

/// A failed initial point takes the worst value and is reflected first; the search goes on.
#[test]
fn a_failed_evaluation_takes_the_worst_value() {
    let (outcome, history) = minimize(
        &[(-2.0, 2.0)],
        &[1.0],
        &ComplexConfig {
            beta: 1e-10,
            sigma: Some(4),
            ..ComplexConfig::default()
        },
        |p| {
            if p[0] < -1.0 {
                Evaluation::failed("out of range")
            } else {
                Evaluation::Feasible((p[0] - 0.5).powi(2))
            }
        },
    )
    .unwrap();
    assert_eq!(
        outcome.termination,
        Termination::Converged,
        "{outcome:?} {history:?}"
    );
    assert!((outcome.best[0] - 0.5).abs() < 1e-4);
    assert!(
        history
            .iter()
            .all(|e| e.failure.is_none() || e.value.is_none())
    );
}

fn new(bounds: &[(f64, f64)], start: &[f64], config: &ComplexConfig) -> ComplexError {
    Complex::new(bounds, start, config).unwrap_err()
}

#[test]
fn bad_input_is_a_clear_error() {
    let c = ComplexConfig::default();
    let b = [(0.0, 1.0), (0.0, 1.0)];
    assert_eq!(new(&[], &[], &c), ComplexError::NoParameters);
    assert_eq!(
        new(&b, &[0.5], &c),
        ComplexError::DimensionMismatch {
            bounds: 2,
            start: 1
        }
    );
    let e = new(&[(0.0, 1.0), (2.0, 2.0)], &[0.5, 2.0], &c);
    assert_eq!(
        e,
        ComplexError::EmptyBound {
            index: 1,
            min: 2.0,
            max: 2.0
        }
    );
    assert!(e.to_string().contains("parameter 1"), "{e}");
    assert!(matches!(
        new(&[(0.0, 1.0), (3.0, 2.0)], &[0.5, 2.5], &c),
        ComplexError::EmptyBound { index: 1, .. }
    ));
    assert!(matches!(
        new(&[(f64::NAN, 1.0)], &[0.5], &c),
        ComplexError::NonFiniteBound { index: 0, .. }
    ));
    assert!(matches!(
        new(&[(0.0, f64::INFINITY)], &[0.5], &c),
        ComplexError::NonFiniteBound { index: 0, .. }
    ));
    assert!(matches!(
        new(&b, &[0.5, f64::NAN], &c),
        ComplexError::NonFiniteStart { index: 1, .. }
    ));
    let e = new(&b, &[0.5, 1.5], &c);
    assert_eq!(
        e,
        ComplexError::StartOutOfBounds {
            index: 1,
            value: 1.5,
            min: 0.0,
            max: 1.0
        }
    );
    assert!(e.to_string().contains("start value 1"), "{e}");
    let small = ComplexConfig {
        sigma: Some(2),
        ..c.clone()
    };
    let e = new(&b, &[0.5, 0.5], &small);
    assert_eq!(e, ComplexError::SigmaTooSmall { sigma: 2, n: 2 });
    assert!(e.to_string().contains("at least 3"), "{e}");
    assert!(
        Complex::new(
            &b,
            &[0.5, 0.5],
            &ComplexConfig {
                sigma: Some(3),
                ..c.clone()
            }
        )
        .is_ok()
    );
    for (config, field) in [
        (
            ComplexConfig {
                alpha: f64::NAN,
                ..c.clone()
            },
            "alpha",
        ),
        (
            ComplexConfig {
                alpha: 1e-4,
                ..c.clone()
            },
            "alpha",
        ),
        (
            ComplexConfig {
                beta: -1.0,
                ..c.clone()
            },
            "beta",
        ),
        (
            ComplexConfig {
                beta: f64::INFINITY,
                ..c.clone()
            },
            "beta",
        ),
        (
            ComplexConfig {
                delta: 0.5,
                ..c.clone()
            },
            "delta",
        ),
        (
            ComplexConfig {
                delta: f64::NAN,
                ..c.clone()
            },
            "delta",
        ),
        (
            ComplexConfig {
                theta: 0.0,
                ..c.clone()
            },
            "theta",
        ),
        (
            ComplexConfig {
                max_evaluations: 3,
                ..c.clone()
            },
            "max_evaluations",
        ),
    ] {
        match new(&b, &[0.5, 0.5], &config) {
            ComplexError::InvalidConfig { field: f, .. } => assert_eq!(f, field),
            other => panic!("{field}: {other:?}"),
        }
    }
}

#[test]
fn bad_results_are_a_clear_error() {
    let b = [(0.0, 1.0), (0.0, 1.0)];
    let mut complex = Complex::new(&b, &[0.5, 0.5], &ComplexConfig::default()).unwrap();
    let e = complex.tell(vec![Evaluation::Feasible(1.0)]).unwrap_err();
    assert_eq!(e, ComplexError::WrongResultCount { asked: 4, told: 1 });
    let rest = || vec![Evaluation::Feasible(1.0); 3];
    let mut results = vec![Evaluation::infeasible("p < 10 MPa")];
    results.extend(rest());
    let e = complex.tell(results).unwrap_err();
    assert_eq!(
        e,
        ComplexError::InfeasibleStart {
            constraint: Some("p < 10 MPa".into())
        }
    );
    assert!(e.to_string().contains("`p < 10 MPa`"), "{e}");
    let mut results = vec![Evaluation::Infeasible { constraint: None }];
    results.extend(rest());
    assert_eq!(
        complex.tell(results).unwrap_err(),
        ComplexError::InfeasibleStart { constraint: None }
    );
    let mut results = vec![Evaluation::Feasible(f64::INFINITY)];
    results.extend(rest());
    assert!(matches!(
        complex.tell(results).unwrap_err(),
        ComplexError::StartFailed { .. }
    ));
    // Nothing was recorded; the same points are asked for again.
    assert!(complex.history().is_empty());
    let Ask::Evaluate(points) = complex.ask() else {
        panic!()
    };
    assert_eq!(points.len(), 4);
    let mut results = vec![Evaluation::Feasible(0.0)];
    results.extend(rest());
    complex.tell(results).unwrap();
    let e = complex.tell(vec![]).unwrap_err();
    assert_eq!(e, ComplexError::WrongResultCount { asked: 1, told: 0 });
}

#[test]
fn the_evaluation_limit_ends_the_search() {
    let config = ComplexConfig {
        beta: 0.0,
        max_evaluations: 30,
        ..ComplexConfig::default()
    };
    let (outcome, history) = minimize(&[(-2.0, 2.0), (-2.0, 2.0)], &[-1.2, 1.0], &config, |p| {
        Evaluation::Feasible(rosenbrock(p))
    })
    .unwrap();
    assert_eq!(outcome.termination, Termination::EvaluationLimit);
    assert_eq!(history.len(), 30);
}
