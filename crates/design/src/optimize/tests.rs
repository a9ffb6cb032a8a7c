//! The searches behind [`Search`] on standard bounded problems, from 20 seeds each; their
//! reproducibility, their bad input, and failing evaluations. (The book's Complex has its own
//! tests in `complex/tests.rs`.)
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::float_cmp)]

use super::*;
use crate::study::random::{draw, unit};

fn rosenbrock(p: &[f64]) -> f64 {
    (1.0 - p[0]).powi(2) + 100.0 * (p[1] - p[0] * p[0]).powi(2)
}

/// (x − 3)² + (y + 1)²: on [0, 2]² its minimum (2, 0), f = 2, sits on two bounds.
fn corner(p: &[f64]) -> f64 {
    (p[0] - 3.0).powi(2) + (p[1] + 1.0).powi(2)
}

/// Runs `method` to its end on `f` (always feasible), one point after the other.
fn solve(
    method: &Method,
    bounds: &[(f64, f64)],
    start: &[f64],
    f: impl Fn(&[f64]) -> Evaluation,
) -> (Outcome, Vec<HistoryEntry>) {
    let mut search = method.build(bounds, start).unwrap();
    let outcome = run(&mut *search, f).unwrap();
    (outcome, search.history().to_vec())
}

/// The multi-parameter searches new beside the book's Complex, with β = `beta`, seeded.
fn searches(beta: f64, seed: u64) -> Vec<Method> {
    let rf = ComplexRfConfig {
        beta,
        seed,
        ..ComplexRfConfig::default()
    };
    vec![
        Method::ComplexRf(rf.clone()),
        Method::ComplexRfp(rf),
        Method::NelderMead(NelderMeadConfig {
            beta,
            seed,
            ..NelderMeadConfig::default()
        }),
    ]
}

/// Rosenbrock's valley on [−2, 2]² from a random start (seeded), 20 seeds, one attempt each
/// (no restarts, unlike the book's Complex, which needs them: `complex/tests.rs`). β = 1e-12 on
/// the spread of values; the tolerance is f ≤ 1e-6 and |x − 1|, |y − 1| < 1e-2 (f ≤ 1e-6
/// allows ≈ 2e-3 along the valley's floor).
#[test]
fn rosenbrock_from_20_seeds() {
    let bounds = [(-2.0, 2.0), (-2.0, 2.0)];
    for seed in 0..20 {
        let start = [
            -2.0 + 4.0 * unit(draw(seed + 100, 0)),
            -2.0 + 4.0 * unit(draw(seed + 100, 1)),
        ];
        for method in searches(1e-12, seed) {
            let (outcome, history) = solve(&method, &bounds, &start, |p| {
                Evaluation::Feasible(rosenbrock(p))
            });
            let name = method.name();
            assert_eq!(
                outcome.termination,
                Termination::Converged,
                "{name} seed {seed}: {outcome:?}"
            );
            assert!(
                outcome.best_value <= 1e-6,
                "{name} seed {seed}: {outcome:?}"
            );
            assert!((outcome.best[0] - 1.0).abs() < 1e-2, "{name} seed {seed}");
            assert!((outcome.best[1] - 1.0).abs() < 1e-2, "{name} seed {seed}");
            assert_eq!(history.len(), outcome.evaluations);
            for e in &history {
                for (x, (min, max)) in e.point.iter().zip(bounds) {
                    assert!(*x >= min && *x <= max, "{name}: {e:?}");
                }
            }
        }
    }
}

/// The minimum on two bounds, from (1, 1), 20 seeds: Complex-RF and Nelder–Mead put a
/// coordinate beyond a bound on it, so the best point is the corner (2, 0) within 1e-6 and
/// f within 1e-5 of 2. β = 1e-12.
#[test]
fn minimum_on_a_bound_from_20_seeds() {
    let bounds = [(0.0, 2.0), (0.0, 2.0)];
    for seed in 0..20 {
        for method in searches(1e-12, seed) {
            let (outcome, _) = solve(&method, &bounds, &[1.0, 1.0], |p| {
                Evaluation::Feasible(corner(p))
            });
            let name = method.name();
            assert_eq!(outcome.termination, Termination::Converged, "{name} {seed}");
            assert!(
                (outcome.best[0] - 2.0).abs() < 1e-6,
                "{name} {seed}: {outcome:?}"
            );
            assert!(outcome.best[1].abs() < 1e-6, "{name} {seed}: {outcome:?}");
            assert!((outcome.best_value - 2.0).abs() < 1e-5, "{name} {seed}");
        }
    }
}

/// e^x − 2x on [0, 2] is unimodal with its minimum at x = ln 2, f = 2 − 2 ln 2. From 20 start
/// points the golden section finds x within 1e-5 (the bracket ends below 1e-6·range = 2e-6;
/// f is flat to 1e-12 within 1.4e-6 of the minimum, so the comparisons of f stop resolving x
/// there) and f within 1e-10, in at most 12 + 40 evaluations (scan and start, then about
/// log(2e-6/0.4)/log(0.618) ≈ 26 sections).
#[test]
fn golden_section_finds_a_unimodal_minimum_from_20_starts() {
    let method = Method::GoldenSection(GoldenSectionConfig::default());
    let f = |p: &[f64]| Evaluation::Feasible(p[0].exp() - 2.0 * p[0]);
    let x_min = 2.0_f64.ln();
    for seed in 0..20 {
        let start = [2.0 * unit(draw(seed, 0))];
        let (outcome, history) = solve(&method, &[(0.0, 2.0)], &start, f);
        assert_eq!(outcome.termination, Termination::Converged, "{seed}");
        assert!(
            (outcome.best[0] - x_min).abs() < 1e-5,
            "{seed}: {outcome:?}"
        );
        assert!((outcome.best_value - (2.0 - 2.0 * x_min)).abs() < 1e-10);
        assert!(outcome.evaluations <= 52, "{}", outcome.evaluations);
        // The scan: the start, then 11 points 0.2 apart, both ends included.
        assert_eq!(history[0].stage, Stage::Start);
        let scan: Vec<f64> = history[1..12].iter().map(|e| e.point[0]).collect();
        assert_eq!(scan[0], 0.0);
        assert_eq!(scan[10], 2.0);
        assert!(history[1..12].iter().all(|e| e.stage == Stage::Scan));
        assert!(history[12..].iter().all(|e| e.stage == Stage::Section));
    }
}

/// (x + 1)² on [0, 1] is non-modal (Fig. 9.2c): the minimum is the bound x = 0, which the scan
/// evaluates; the section narrows onto it.
#[test]
fn golden_section_finds_a_minimum_on_the_bound() {
    let method = Method::GoldenSection(GoldenSectionConfig::default());
    let (outcome, _) = solve(&method, &[(0.0, 1.0)], &[0.5], |p| {
        Evaluation::Feasible((p[0] + 1.0).powi(2))
    });
    assert_eq!(outcome.termination, Termination::Converged);
    assert_eq!(outcome.best, vec![0.0]);
    assert_eq!(outcome.best_value, 1.0);
    assert!(outcome.centroid[0] < 1e-6, "{outcome:?}");
}

/// The same method and seed give the same history, point for point; another seed another
/// (the randomised and seeded searches).
#[test]
fn the_same_seed_gives_the_same_history() {
    let bounds = [(-2.0, 2.0), (-2.0, 2.0)];
    let f = |p: &[f64]| Evaluation::Feasible(rosenbrock(p));
    for (a, b, c) in searches(1e-10, 5)
        .into_iter()
        .zip(searches(1e-10, 5))
        .zip(searches(1e-10, 6))
        .map(|((a, b), c)| (a, b, c))
    {
        let (_, ha) = solve(&a, &bounds, &[0.5, 0.5], f);
        let (_, hb) = solve(&b, &bounds, &[0.5, 0.5], f);
        let (_, hc) = solve(&c, &bounds, &[0.5, 0.5], f);
        assert_eq!(ha, hb, "{}", a.name());
        assert_ne!(ha, hc, "{}", a.name());
    }
}

/// Complex-RF asks for one point at a time after the initial complex; Complex-RFP for
/// `candidates` at once (reflections, or a chain of retractions), so a batch fills the cores.
#[test]
fn complex_rfp_asks_for_batches_of_its_candidates() {
    let bounds = [(-2.0, 2.0); 4];
    let start = [0.5; 4];
    let f = |p: &[f64]| p.iter().map(|x| (x - 1.0).powi(2)).sum::<f64>();
    for (method, batch) in [
        (Method::ComplexRf(ComplexRfConfig::default()), 1),
        (
            Method::ComplexRfp(ComplexRfConfig {
                candidates: Some(3),
                ..ComplexRfConfig::default()
            }),
            3,
        ),
    ] {
        let mut search = method.build(&bounds, &start).unwrap();
        let mut sizes = Vec::new();
        while let Ask::Evaluate(points) = search.ask() {
            sizes.push(points.len());
            let results = points.iter().map(|p| Evaluation::Feasible(f(p))).collect();
            search.tell(results).unwrap();
        }
        assert_eq!(sizes[0], 8, "the initial complex, σ = 2n");
        assert!(sizes[1..].iter().all(|&s| s == batch), "{sizes:?}");
        let outcome = search.outcome().unwrap();
        assert_eq!(outcome.termination, Termination::Converged);
        assert!(outcome.best_value < 1e-4, "{outcome:?}");
        let stages: Vec<Stage> = search.history().iter().map(|e| e.stage).collect();
        assert!(stages.contains(&Stage::ReflectWorst));
        assert_eq!(stages.contains(&Stage::Reflect), batch > 1);
    }
}

/// A point whose evaluation fails takes the worst value and the search goes on: the corner
/// problem with every point above y = 1.5 failing (and NaN beyond x < 0.2) still finds the
/// corner, and the history keeps the reasons.
#[test]
fn a_failing_evaluation_gets_the_worst_value_and_the_search_goes_on() {
    let bounds = [(0.0, 2.0), (0.0, 2.0)];
    let f = |p: &[f64]| {
        if p[1] > 1.5 {
            Evaluation::failed("diverged")
        } else if p[0] < 0.2 {
            Evaluation::Feasible(f64::NAN)
        } else {
            Evaluation::Feasible(corner(p))
        }
    };
    for seed in 0..20 {
        let mut methods = searches(1e-12, seed);
        methods.push(Method::Complex(ComplexConfig {
            beta: 1e-9,
            seed,
            ..ComplexConfig::default()
        }));
        for method in methods {
            let (outcome, history) = solve(&method, &bounds, &[1.0, 1.0], f);
            let name = method.name();
            assert_eq!(outcome.termination, Termination::Converged, "{name} {seed}");
            assert!(
                (outcome.best[0] - 2.0).abs() < 1e-4,
                "{name} {seed}: {outcome:?}"
            );
            assert!(outcome.best[1].abs() < 1e-4, "{name} {seed}: {outcome:?}");
            for e in history.iter().filter(|e| e.point[1] > 1.5) {
                assert_eq!(e.failure.as_deref(), Some("diverged"), "{name}: {e:?}");
                assert!(e.value.is_none() && !e.feasible);
            }
        }
    }
    // Golden section on one parameter: failing above 1.5 and NaN below 0.2.
    let method = Method::GoldenSection(GoldenSectionConfig::default());
    let (outcome, history) = solve(&method, &[(0.0, 2.0)], &[1.0], |p| {
        if p[0] > 1.5 {
            Evaluation::failed("diverged")
        } else if p[0] < 0.2 {
            Evaluation::Feasible(f64::NAN)
        } else {
            Evaluation::Feasible((p[0] - 0.7).powi(2))
        }
    });
    assert_eq!(outcome.termination, Termination::Converged);
    assert!((outcome.best[0] - 0.7).abs() < 1e-5, "{outcome:?}");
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

/// Every way to build a search badly is a clear error naming what is wrong.
#[test]
fn bad_input_is_a_clear_error() {
    let two = [(0.0, 1.0), (0.0, 1.0)];
    let all: Vec<Method> = Method::NAMES
        .iter()
        .map(|n| Method::from_name(n).unwrap())
        .collect();
    for method in &all {
        let name = method.name();
        let one = [(0.0, 1.0)];
        let bounds: &[(f64, f64)] = if name == "golden-section" { &one } else { &two };
        let start = vec![0.5; bounds.len()];
        let err = |b: &[(f64, f64)], s: &[f64]| method.build(b, s).unwrap_err();
        // Bounds min ≥ max, naming the parameter.
        let mut empty = bounds.to_vec();
        empty[0] = (1.0, 1.0);
        let e = err(&empty, &start);
        assert!(
            matches!(e, SearchError::EmptyBound { index: 0, .. }),
            "{name}: {e}"
        );
        assert!(e.to_string().contains("parameter 0"), "{e}");
        // A start outside the bounds.
        let mut outside = start.clone();
        outside[0] = 1.5;
        let e = err(bounds, &outside);
        assert!(
            matches!(e, SearchError::StartOutOfBounds { index: 0, .. }),
            "{name}: {e}"
        );
        assert!(e.to_string().contains("outside its bounds [0, 1]"), "{e}");
        // Start and bounds of different lengths; no parameters.
        assert!(matches!(
            err(bounds, &[0.5; 3]),
            SearchError::DimensionMismatch { start: 3, .. }
        ));
        let e = err(&[], &[]);
        assert!(
            matches!(
                e,
                SearchError::NoParameters | SearchError::OneParameterOnly { n: 0, .. }
            ),
            "{name}: {e}"
        );
    }
    // σ < n + 1.
    let rf = ComplexRfConfig {
        sigma: Some(2),
        ..ComplexRfConfig::default()
    };
    for m in [Method::ComplexRf(rf.clone()), Method::ComplexRfp(rf)] {
        let e = m.build(&two, &[0.5, 0.5]).unwrap_err();
        assert_eq!(e, SearchError::SigmaTooSmall { sigma: 2, n: 2 });
        assert!(e.to_string().contains("at least 3"), "{e}");
    }
    // Golden section with n ≠ 1.
    let e = Method::from_name("golden-section")
        .unwrap()
        .build(&two, &[0.5, 0.5])
        .unwrap_err();
    assert_eq!(
        e,
        SearchError::OneParameterOnly {
            method: "golden-section",
            n: 2
        }
    );
    assert!(e.to_string().contains("one parameter, but 2"), "{e}");
    // Complex-RF does not take candidates; Complex-RFP needs fewer than σ.
    let e = Method::ComplexRf(ComplexRfConfig {
        candidates: Some(2),
        ..ComplexRfConfig::default()
    })
    .build(&two, &[0.5, 0.5])
    .unwrap_err();
    assert!(e.to_string().contains("use complex-rfp"), "{e}");
    let e = Method::ComplexRfp(ComplexRfConfig {
        candidates: Some(4),
        ..ComplexRfConfig::default()
    })
    .build(&two, &[0.5, 0.5])
    .unwrap_err();
    assert!(
        matches!(
            e,
            SearchError::InvalidConfig {
                field: "candidates",
                ..
            }
        ),
        "{e}"
    );
    // Settings out of range name the setting.
    let cases = [
        (
            Method::ComplexRf(ComplexRfConfig {
                alpha: -1.0,
                ..ComplexRfConfig::default()
            }),
            "alpha",
        ),
        (
            Method::ComplexRf(ComplexRfConfig {
                random_factor: f64::NAN,
                ..ComplexRfConfig::default()
            }),
            "random_factor",
        ),
        (
            Method::ComplexRf(ComplexRfConfig {
                forgetting_factor: -0.1,
                ..ComplexRfConfig::default()
            }),
            "forgetting_factor",
        ),
        (
            Method::NelderMead(NelderMeadConfig {
                contraction: 1.0,
                ..NelderMeadConfig::default()
            }),
            "contraction",
        ),
        (
            Method::NelderMead(NelderMeadConfig {
                step: 0.6,
                ..NelderMeadConfig::default()
            }),
            "step",
        ),
        (
            Method::NelderMead(NelderMeadConfig {
                expansion: 0.9,
                ..NelderMeadConfig::default()
            }),
            "expansion",
        ),
    ];
    for (method, field) in cases {
        match method.build(&two, &[0.5, 0.5]).unwrap_err() {
            SearchError::InvalidConfig { field: f, .. } => assert_eq!(f, field),
            e => panic!("{field}: {e}"),
        }
    }
    let e = Method::GoldenSection(GoldenSectionConfig {
        scan_points: 2,
        ..GoldenSectionConfig::default()
    })
    .build(&[(0.0, 1.0)], &[0.5])
    .unwrap_err();
    assert!(e.to_string().contains("`scan_points` = 2"), "{e}");
    // An unknown method, by name and in data, lists the known ones.
    let e = Method::from_name("simplex").unwrap_err();
    assert!(e.to_string().contains("no search method `simplex`"), "{e}");
    assert!(e.to_string().contains("complex-rfp, nelder-mead"), "{e}");
    let e = serde_json::from_str::<Method>(r#"{"method": "simplex"}"#).unwrap_err();
    assert!(e.to_string().contains("complex-rf"), "{e}");
}

/// Every search needs a feasible start point: told infeasible or failed, it is an error
/// naming the constraint, and nothing is recorded.
#[test]
fn an_infeasible_start_is_an_error() {
    for name in Method::NAMES {
        let method = Method::from_name(name).unwrap();
        let bounds: Vec<(f64, f64)> = if name == "golden-section" {
            vec![(0.0, 1.0)]
        } else {
            vec![(0.0, 1.0); 2]
        };
        let mut search = method.build(&bounds, &vec![0.5; bounds.len()]).unwrap();
        let Ask::Evaluate(points) = search.ask() else {
            panic!("{name} asks first")
        };
        let mut results = vec![Evaluation::Feasible(1.0); points.len()];
        results[0] = Evaluation::infeasible("p < 10 MPa");
        let e = search.tell(results).unwrap_err();
        assert!(e.to_string().contains("`p < 10 MPa`"), "{name}: {e}");
        assert!(search.history().is_empty());
        let e = search.tell(vec![Evaluation::Feasible(1.0)]).unwrap_err();
        assert!(
            matches!(e, SearchError::WrongResultCount { told: 1, .. }),
            "{name}"
        );
    }
}

/// `Method` as data: the tag `method`, settings beside it, defaults for missing ones, unknown
/// settings refused, and the same search whether built from data or from the config.
#[test]
fn method_is_serde_data() {
    let m: Method = serde_json::from_str(r#"{"method": "complex-rfp", "candidates": 3}"#).unwrap();
    assert_eq!(
        m,
        Method::ComplexRfp(ComplexRfConfig {
            candidates: Some(3),
            ..ComplexRfConfig::default()
        })
    );
    let m: Method = toml::from_str("method = \"golden-section\"\nscan_points = 21\n").unwrap();
    assert_eq!(
        m,
        Method::GoldenSection(GoldenSectionConfig {
            scan_points: 21,
            ..GoldenSectionConfig::default()
        })
    );
    for name in Method::NAMES {
        let m = Method::from_name(name).unwrap();
        let text = serde_json::to_string(&m).unwrap();
        assert!(text.contains(&format!("\"method\":\"{name}\"")), "{text}");
        assert_eq!(serde_json::from_str::<Method>(&text).unwrap(), m);
    }
    let e = serde_json::from_str::<Method>(r#"{"method": "nelder-mead", "alpha": 1}"#).unwrap_err();
    assert!(e.to_string().contains("alpha"), "{e}");
    assert_eq!(Method::default().name(), "complex");
    // The Complex through the trait is the Complex: the same history as `minimize`.
    let config = ComplexConfig {
        seed: 4,
        beta: 1e-9,
        ..ComplexConfig::default()
    };
    let (direct, history) = minimize(&[(0.0, 2.0); 2], &[1.0, 1.0], &config, |p| {
        Evaluation::Feasible(corner(p))
    })
    .unwrap();
    let (outcome, via) = solve(
        &Method::Complex(config),
        &[(0.0, 2.0); 2],
        &[1.0, 1.0],
        |p| Evaluation::Feasible(corner(p)),
    );
    assert_eq!(direct, outcome);
    assert_eq!(history, via);
}
