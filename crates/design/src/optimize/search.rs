//! The one ask–tell interface every search implements ([`Search`]), and what the searches
//! share: recording a told point in the history, centroids, spreads.

use super::complex::{
    Ask, Evaluation, HistoryEntry, Outcome, SearchError, Stage, Termination, Told, Vertex,
};

/// A search driven by ask–tell (the book's reverse communication between COMPLEX and MIMIC,
/// §9.4.4): [`ask`](Search::ask) for the points to evaluate, [`tell`](Search::tell) one
/// [`Evaluation`] per point in the same order, until `ask` answers [`Ask::Done`]. The searches
/// never call the criterion themselves, so the caller decides how a batch is evaluated (one
/// after the other, on rayon, on another machine).
///
/// Implemented by [`Complex`](super::Complex), [`ComplexRf`](super::ComplexRf) (Complex-RF and
/// Complex-RFP), [`NelderMead`](super::NelderMead) and [`GoldenSection`](super::GoldenSection);
/// [`Method::build`](super::Method::build) makes any of them from plain data. Every search
/// minimises, needs a feasible start point, gives a failed or infeasible point the worst value
/// (`+∞`) and records every evaluation in its [`history`](Search::history).
///
/// # Example
///
/// ```
/// use design::optimize::{Ask, Evaluation, Method, Search, Termination};
///
/// // Minimise (x − 3)² + (y + 1)² on [0, 2] × [0, 2] with Nelder–Mead, then Complex-RF,
/// // from the caller's own loop: the minimum (2, 0) sits on two bounds.
/// for text in [r#"{"method": "nelder-mead", "beta": 1e-12}"#,
///              r#"{"method": "complex-rf", "beta": 1e-12, "seed": 3}"#] {
///     let method: Method = serde_json::from_str(text).expect("a method");
///     let mut search = method.build(&[(0.0, 2.0), (0.0, 2.0)], &[1.0, 1.0])?;
///     let outcome = loop {
///         match search.ask() {
///             Ask::Evaluate(points) => {
///                 let results = points
///                     .iter()
///                     .map(|p| Evaluation::Feasible((p[0] - 3.0).powi(2) + (p[1] + 1.0).powi(2)))
///                     .collect();
///                 search.tell(results)?;
///             }
///             Ask::Done(outcome) => break outcome,
///         }
///     };
///     assert_eq!(outcome.termination, Termination::Converged, "{}", search.method());
///     assert!((outcome.best[0] - 2.0).abs() < 1e-3 && outcome.best[1].abs() < 1e-3);
///     assert_eq!(search.history().len(), outcome.evaluations);
/// }
/// # Ok::<(), design::optimize::SearchError>(())
/// ```
pub trait Search: Send + Sync + std::fmt::Debug {
    /// The method's name as [`Method`](super::Method) spells it (`complex`, `complex-rf`, …).
    fn method(&self) -> &'static str;

    /// What to do next: the points to evaluate (the same until told), or the outcome. A batch
    /// of several points may be evaluated in parallel.
    fn ask(&self) -> Ask;

    /// Tells the results of the points last asked for, one per point, in their order.
    ///
    /// # Errors
    ///
    /// [`SearchError::WrongResultCount`] for another number of results,
    /// [`SearchError::NotAsked`] after the end, [`SearchError::InfeasibleStart`] or
    /// [`SearchError::StartFailed`] for a start point told infeasible or failed. On an error
    /// nothing is recorded and the same points are asked for again.
    fn tell(&mut self, results: Vec<Evaluation>) -> Result<(), SearchError>;

    /// Every evaluation told so far, in order.
    fn history(&self) -> &[HistoryEntry];

    /// The outcome, once the search has ended.
    fn outcome(&self) -> Option<&Outcome>;
}

/// Runs `search` to its end, evaluating each asked-for point with `evaluate` in turn (a batch
/// one point after the other); gives the outcome.
///
/// # Errors
///
/// As [`Search::tell`].
pub fn run(
    search: &mut dyn Search,
    mut evaluate: impl FnMut(&[f64]) -> Evaluation,
) -> Result<Outcome, SearchError> {
    loop {
        match search.ask() {
            Ask::Evaluate(points) => {
                let results = points.iter().map(|p| evaluate(p)).collect();
                search.tell(results)?;
            }
            Ask::Done(outcome) => return Ok(outcome),
        }
    }
}

/// Checks that as many results were told as points asked for.
pub(crate) fn check_count(asked: usize, told: usize) -> Result<(), SearchError> {
    if asked == told {
        Ok(())
    } else {
        Err(SearchError::WrongResultCount { asked, told })
    }
}

/// A history entry for a told point: its value, feasibility and failure filled in from
/// `told`; accepted, with no rejection (the search changes those).
pub(crate) fn entry(
    index: usize,
    stage: Stage,
    slot: usize,
    alpha: Option<f64>,
    point: &[f64],
    told: &Told,
) -> HistoryEntry {
    let (value, failure, rejection) = match told {
        Told::Value(v) => (Some(*v), None, None),
        Told::Failed(reason) => (None, Some(reason.clone()), None),
        Told::Infeasible(constraint) => (
            None,
            None,
            Some(super::complex::Rejection::Infeasible {
                constraint: constraint.clone(),
            }),
        ),
    };
    HistoryEntry {
        index,
        stage,
        slot,
        alpha,
        moves: 0,
        relocated: false,
        point: point.to_vec(),
        value,
        feasible: value.is_some(),
        failure,
        accepted: true,
        rejection,
    }
}

/// The outcome of a search whose working set is `points` with `values` (the Nelder–Mead
/// simplex, the Complex-RF complex): the lowest point, the centroid of all, the spread of the
/// values (`None` when not finite) and each point as a vertex.
pub(crate) fn outcome_of(
    termination: Termination,
    points: &[Vec<f64>],
    values: &[f64],
    reflections: usize,
    evaluations: usize,
) -> Outcome {
    let best = lowest(values);
    let s = spread(values);
    Outcome {
        termination,
        best: points[best].clone(),
        best_value: values[best],
        centroid: centroid(points, |_| true),
        spread: s.is_finite().then_some(s),
        reflections,
        evaluations,
        complex: points
            .iter()
            .zip(values)
            .map(|(p, v)| Vertex {
                point: p.clone(),
                value: v.is_finite().then_some(*v),
            })
            .collect(),
    }
}

/// The centroid of `points[i]` for the `i` that `include` selects (the origin if none).
pub(crate) fn centroid(points: &[Vec<f64>], include: impl Fn(usize) -> bool) -> Vec<f64> {
    let n = points.first().map_or(0, Vec::len);
    let mut sum = vec![0.0; n];
    let mut count = 0usize;
    for (i, point) in points.iter().enumerate() {
        if include(i) {
            for (s, x) in sum.iter_mut().zip(point) {
                *s += x;
            }
            count += 1;
        }
    }
    #[allow(clippy::cast_precision_loss)]
    let count = count.max(1) as f64;
    sum.iter().map(|s| s / count).collect()
}

/// `max − min` of `values` (`+∞` if one is infinite, `−∞` if there are none).
pub(crate) fn spread(values: &[f64]) -> f64 {
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    hi - lo
}

/// The largest spread of one parameter over `points`, as a fraction of its range (Hopsan's
/// "max percental parameter difference"): 0 for a point, 1 for a complex spanning a range.
pub(crate) fn parameter_spread(points: &[Vec<f64>], bounds: &[(f64, f64)]) -> f64 {
    bounds
        .iter()
        .enumerate()
        .map(|(j, &(min, max))| {
            let (lo, hi) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p[j]), hi.max(p[j]))
                });
            (hi - lo) / (max - min)
        })
        .fold(0.0, f64::max)
}

/// The index of the lowest of `values` (the first of equals).
pub(crate) fn lowest(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v < values[best] {
            best = i;
        }
    }
    best
}

/// The index of the highest of `values` (the first of equals), skipping `except`.
pub(crate) fn highest(values: &[f64], except: Option<usize>) -> usize {
    let mut worst: Option<usize> = None;
    for (i, &v) in values.iter().enumerate() {
        if Some(i) == except {
            continue;
        }
        if worst.is_none_or(|w| v > values[w]) {
            worst = Some(i);
        }
    }
    worst.unwrap_or(0)
}
