//! Running many points of one compiled model in parallel: [`run_points`], with results
//! delivered in point order whatever the number of threads, chunk by chunk so memory stays
//! flat, with progress and cancellation through a [`SweepObserver`].

use crate::error::SimulateError;
use crate::simulation::Simulation;
use crate::simulator::{RunInput, Simulator};
use crate::study::{Point, Study};
use rayon::prelude::*;

/// Watches a sweep: told how many points there are and when each finishes, asked between
/// chunks whether to stop. Called from the worker threads (hence `Sync`).
pub trait SweepObserver: Sync {
    /// The sweep starts with `total` points.
    fn started(&self, total: usize) {
        let _ = total;
    }

    /// Point `index` finished, successfully or not.
    fn point_done(&self, index: usize, succeeded: bool) {
        let _ = (index, succeeded);
    }

    /// `true` stops the sweep after the chunk being run: the points finished so far are
    /// delivered, the rest are not run (Ctrl-C).
    fn cancelled(&self) -> bool {
        false
    }
}

/// An observer that watches nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Unobserved;

impl SweepObserver for Unobserved {}

/// How a sweep runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepOptions {
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
    /// Points run between two deliveries to the sink and two cancellation checks. The results
    /// of a chunk are held in memory until delivered, so this bounds the sweep's memory.
    pub chunk: usize,
}

impl Default for SweepOptions {
    fn default() -> Self {
        SweepOptions {
            threads: None,
            chunk: 256,
        }
    }
}

/// How a sweep ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct SweepOutcome {
    /// Points run and delivered.
    pub completed: usize,
    /// Of those, the points whose simulation failed.
    pub failed: usize,
    /// The observer stopped the sweep before every point ran.
    pub cancelled: bool,
}

/// Why a sweep could not go on (a failing point is not one: it is delivered as a result).
#[derive(Debug, thiserror::Error)]
pub enum SweepError<E> {
    /// The thread pool could not be built.
    #[error("cannot start {threads} sweep threads: {message}")]
    Threads {
        /// The number asked for.
        threads: usize,
        /// rayon's reason.
        message: String,
    },
    /// The sink refused a result (an output file could not be written, say).
    #[error(transparent)]
    Sink(E),
    /// The points asked for reach beyond the study.
    #[error("points up to {end} asked for, but the study has {points}")]
    Range {
        /// The end of the range asked for.
        end: usize,
        /// The study's number of points.
        points: usize,
    },
}

/// Runs `indices` (points of a study, in order) on `simulator` in parallel: `input(k)` gives
/// point `k`'s run, `reduce(k, &input, result)` turns its simulation (or failure) into what
/// the caller keeps (a summary row, say; it runs on the worker thread, so the full trajectory
/// need not be kept), and `sink(k, kept)` receives the results **in the order of `indices`**,
/// chunk by chunk, on the calling thread. The results are the same bit for bit for any number
/// of threads: every run is independent and deterministic.
///
/// # Example
///
/// A study over the lag's resistance, its points run on two threads with a progress counter,
/// the final value of each kept:
///
/// ```
/// use design::{Axis, RunInput, Simulator, SimulatorConfig, StudySpec, SweepObserver, Value};
/// use std::sync::atomic::{AtomicUsize, Ordering};
/// # fn state_model() -> algebra::StateModel {
/// #     let text = "param R = 2 Pa*s/m^3\nparam Cv = 0.5 m^3/Pa\nparam P0 = 1 Pa\n\
/// #         Se Ps effort = P0\nR Rl Pr = R*Q\nC Cl C = Cv\n\
/// #         bond Ps -> 1:J [b1: P / Q] -> Rl [b2: Pr / Q]\nbond J -> Cl [b3: Pc / Q]\n";
/// #     let graph = model::build_source("lag.hbm", text).unwrap();
/// #     let causal = causality::assign(&graph);
/// #     algebra::reduce(&algebra::derive(&graph, &causal).unwrap()).unwrap()
/// # }
/// struct Counter(AtomicUsize);
/// impl SweepObserver for Counter {
///     fn point_done(&self, _index: usize, _succeeded: bool) {
///         self.0.fetch_add(1, Ordering::Relaxed);
///     }
/// }
///
/// let state = state_model();
/// let study = StudySpec::new("lag.hbm", Value::parse_cli("--t-end", "1 s")?)
///     .with_axis(Axis::parse_cli("R=1..4 Pa*s/m^3:4")?)
///     .resolve(&state)?;
/// let simulator = Simulator::new(&state, &SimulatorConfig::default())?;
/// let indices: Vec<usize> = (0..study.len()).collect();
/// let counter = Counter(AtomicUsize::new(0));
/// let mut finals = Vec::new();
/// let outcome = design::run_points(
///     &simulator,
///     &indices,
///     |k| study.point(k).map(|p| p.run).unwrap_or_else(|| RunInput::new(1.0)),
///     |_, _, result| match result {
///         Ok(sim) => (sim.column("Pc").and_then(|c| c.last().copied()), true),
///         Err(_) => (None, false),
///     },
///     |_, last| {
///         finals.push(last);
///         Ok::<(), std::convert::Infallible>(())
///     },
///     &design::SweepOptions { threads: Some(2), ..Default::default() },
///     &counter,
/// )?;
/// assert_eq!((outcome.completed, outcome.failed), (4, 0));
/// assert_eq!(counter.0.load(Ordering::Relaxed), 4);
/// // τ = R·Cv: the larger the resistance, the less charged the capacitor after 1 s.
/// assert!(finals.windows(2).all(|w| w[0] > w[1]));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`SweepError::Sink`] when the sink fails (the sweep stops there), [`SweepError::Threads`]
/// when the pool cannot be built.
pub fn run_points<R, E>(
    simulator: &Simulator,
    indices: &[usize],
    input: impl Fn(usize) -> RunInput + Sync,
    reduce: impl Fn(usize, &RunInput, Result<Simulation, SimulateError>) -> (R, bool) + Sync,
    mut sink: impl FnMut(usize, R) -> Result<(), E>,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<SweepOutcome, SweepError<E>>
where
    R: Send,
{
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(threads) = options.threads {
        builder = builder.num_threads(threads);
    }
    let pool = builder.build().map_err(|e| SweepError::Threads {
        threads: options.threads.unwrap_or(0),
        message: e.to_string(),
    })?;
    observer.started(indices.len());
    let mut outcome = SweepOutcome {
        completed: 0,
        failed: 0,
        cancelled: false,
    };
    for chunk in indices.chunks(options.chunk.max(1)) {
        if observer.cancelled() {
            outcome.cancelled = true;
            break;
        }
        let results: Vec<(usize, R, bool)> = pool.install(|| {
            chunk
                .par_iter()
                .map(|&k| {
                    let run = input(k);
                    let (kept, succeeded) = reduce(k, &run, simulator.run(&run));
                    observer.point_done(k, succeeded);
                    (k, kept, succeeded)
                })
                .collect()
        });
        for (k, kept, succeeded) in results {
            sink(k, kept).map_err(SweepError::Sink)?;
            outcome.completed += 1;
            outcome.failed += usize::from(!succeeded);
        }
    }
    Ok(outcome)
}

/// [`run_points`] over the points `range` of a resolved [`Study`]: `reduce(point, result)`
/// sees the whole [`Point`] (its index, its axis values and its run), and `sink(point index,
/// kept)` receives the results in point order.
///
/// # Errors
/// As [`run_points`]; a `range` reaching beyond the study is a [`SweepError::Range`].
pub fn run_study<R, E>(
    simulator: &Simulator,
    study: &Study,
    range: std::ops::Range<usize>,
    reduce: impl Fn(&Point, Result<Simulation, SimulateError>) -> (R, bool) + Sync,
    sink: impl FnMut(usize, R) -> Result<(), E>,
    options: &SweepOptions,
    observer: &dyn SweepObserver,
) -> Result<SweepOutcome, SweepError<E>>
where
    R: Send,
{
    if range.end > study.len() {
        return Err(SweepError::Range {
            end: range.end,
            points: study.len(),
        });
    }
    let indices: Vec<usize> = range.collect();
    // Every index is below `study.len()`, so `point` always gives one; the default input is
    // never run (it would only be reached through a bug here).
    run_points(
        simulator,
        &indices,
        |k| {
            study
                .point(k)
                .map(|p| p.run)
                .unwrap_or_else(|| study.run_input().clone())
        },
        |k, _, result| match study.point(k) {
            Some(point) => reduce(&point, result),
            None => reduce(
                &Point {
                    index: k,
                    values: Vec::new(),
                    run: study.run_input().clone(),
                },
                result,
            ),
        },
        sink,
        options,
        observer,
    )
}
