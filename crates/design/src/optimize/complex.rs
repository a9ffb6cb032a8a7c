//! Box's Complex method (Box 1965) as Dransfield gives it in §9.4.4 (Figs 9.3 and 9.4, LaBrooy's
//! COMPLEX, "modified from that of Box for increased efficiency"), minimising an error
//! criterion of `n` explicit, independent parameters behind an ask–tell interface.
//!
//! # The method as implemented
//!
//! The book's flow chart speaks of the "lowest" point because Box maximised; here the
//! criterion is minimised, so the *worst* point is the one with the **highest** value.
//!
//! 1. **Initial complex.** σ points ([`ComplexConfig::sigma`], default `2n`, at least `n + 1`):
//!    the caller's feasible start point, and `σ − 1` points drawn uniformly within the explicit
//!    bounds from [`ComplexConfig::seed`]. They are asked for together, so the caller may
//!    evaluate them in parallel. The start point must be told feasible with a value (else
//!    [`SearchError::InfeasibleStart`] / [`SearchError::StartFailed`]).
//! 2. **Implicit constraints** (functional constraints, told by the caller as
//!    [`Evaluation::Infeasible`]): an infeasible point is moved half-way towards the centroid
//!    of the remaining points (for the initial complex: the feasible points accepted so far)
//!    and asked for again, at most [`ComplexConfig::max_moves`] times.
//! 3. **Convergence**: when every point of the complex has a value and the spread
//!    `max f − min f` over the complex is at most β ([`ComplexConfig::beta`]), the search
//!    stops: [`Termination::Converged`]. The book accepts the centroid of the final complex as
//!    the optimum; the outcome gives it and the best point.
//! 4. **Reflection**: the worst point `x_w` is reflected through the centroid `x̄` of the
//!    remaining points with α ([`ComplexConfig::alpha`], default 1.3):
//!    `x_r = x̄ + α·(x̄ − x_w)`.
//! 5. **Explicit constraints** (the bounds): a coordinate of `x_r` beyond a bound is relocated
//!    δ inside the violated bound ([`ComplexConfig::delta`], a fraction of that parameter's
//!    range). Then step 2 applies to `x_r`, with the centroid `x̄`.
//! 6. **Repeater**: if `x_r` is again the worst point of the new complex (its value at least
//!    that of every other point; a failed evaluation counts as the worst value), it is a
//!    repeater: it is discarded, α is halved, and the worst point is reflected again with the
//!    new α through the same centroid. When α falls below θ ([`ComplexConfig::theta`]), the
//!    worst point is kept as it was, α is reset, and the **second-worst** point is reflected
//!    instead (through the centroid of all the others). If that too halves α below θ, the
//!    search ends with the book's **"program failed"**: [`Termination::ProgramFailed`], an
//!    outcome, not an error.
//! 7. An accepted point replaces the reflected one (one *reflection*, the book's "rejection of
//!    a worst point"); α is reset to its configured value and the search goes back to step 3.
//!
//! A failed evaluation ([`Evaluation::Failed`], or a criterion told that is NaN or infinite)
//! gives that point the worst value; the search goes on and the history records why. The
//! search also stops, with [`Termination::EvaluationLimit`], after
//! [`ComplexConfig::max_evaluations`] evaluations.
//!
//! Everything is reproducible from the seed: the random points are the only random numbers,
//! and coordinate `j` of initial point `i` (`1 ≤ i < σ`) is
//! `min_j + u·(max_j − min_j)` with `u = unit(draw(seed, (i − 1)·n + j))`, SplitMix64 as
//! pinned for sampled studies ([`crate::study`]).
//!
//! # Example
//!
//! ```
//! use design::optimize::{Ask, Complex, ComplexConfig, Evaluation, Termination};
//!
//! // Minimise (x − 3)² + (y + 1)² on [0, 2] × [0, 2]: the minimum (2, 0) sits on two bounds.
//! let bounds = [(0.0, 2.0), (0.0, 2.0)];
//! let config = ComplexConfig { beta: 1e-9, seed: 7, ..ComplexConfig::default() };
//! let mut complex = Complex::new(&bounds, &[1.0, 1.0], &config)?;
//! let outcome = loop {
//!     match complex.ask() {
//!         Ask::Evaluate(points) => {
//!             // The initial complex comes as one batch: these could run in parallel.
//!             let results = points
//!                 .iter()
//!                 .map(|p| Evaluation::Feasible((p[0] - 3.0).powi(2) + (p[1] + 1.0).powi(2)))
//!                 .collect();
//!             complex.tell(results)?;
//!         }
//!         Ask::Done(outcome) => break outcome,
//!     }
//! };
//! assert_eq!(outcome.termination, Termination::Converged);
//! assert!((outcome.best[0] - 2.0).abs() < 1e-3 && outcome.best[1].abs() < 1e-3);
//! assert_eq!(complex.history().len(), outcome.evaluations);
//! # Ok::<(), design::optimize::SearchError>(())
//! ```

use crate::study::random::{draw, unit};
use serde::{Deserialize, Serialize};

/// The tuning parameters of the Complex method, with the book's names (Fig. 9.4: ALPHA, BETA,
/// delta, theta; σ for the complex's size, §9.4.4). The book gives no numeric values; the
/// defaults are Box's (σ = 2n, α = 1.3) and the book's worked example (β = 30E-6, §9.5).
/// Plain serde data; missing fields take their defaults and unknown fields are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ComplexConfig {
    /// σ, the number of points of the complex; at least `n + 1` (book, §9.4.4). `None`
    /// (default): `2n` (Box: fewer points risk flattening along the first bound met).
    pub sigma: Option<usize>,
    /// α (ALPHA), the reflection factor: `x_r = x̄ + α·(x̄ − x_w)` (default 1.3, Box). Must be
    /// finite and greater than θ.
    pub alpha: f64,
    /// β (BETA), the convergence tolerance: the search has converged when the spread of
    /// criterion values over the complex, `max f − min f`, is at most β, in the criterion's
    /// unit (default 30E-6, the book's ItAE example). Finite, at least 0.
    pub beta: f64,
    /// δ (delta), how far inside a violated explicit bound a trial point is relocated, as a
    /// fraction of that parameter's range `max − min` (default 1E-6). At least 0, below 0.5.
    pub delta: f64,
    /// θ (theta), the smallest α: a repeater halves α, and when α falls below θ the
    /// second-worst point is reflected instead (default 1E-3: ten halvings from 1.3).
    /// Finite, greater than 0 and less than α.
    pub theta: f64,
    /// How many times one point is moved half-way towards the centroid while it violates an
    /// implicit constraint (default 20; not a book parameter: the book repeats without a
    /// bound). An initial point still infeasible after that joins the complex with the worst
    /// value; a trial point still infeasible counts as a repeater.
    pub max_moves: usize,
    /// The most evaluations before the search stops with [`Termination::EvaluationLimit`]
    /// (default 10 000; at least σ).
    pub max_evaluations: usize,
    /// The seed of the initial complex's random points (default 0).
    pub seed: u64,
}

impl Default for ComplexConfig {
    fn default() -> Self {
        ComplexConfig {
            sigma: None,
            alpha: 1.3,
            beta: 30e-6,
            delta: 1e-6,
            theta: 1e-3,
            max_moves: 20,
            max_evaluations: 10_000,
            seed: 0,
        }
    }
}

/// What the caller tells [`Complex::tell`] about one asked-for point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Evaluation {
    /// The point satisfies the implicit constraints; its criterion (error-function) value. A
    /// NaN or infinite value is taken as a failed evaluation.
    Feasible(f64),
    /// The point violates an implicit (functional) constraint, optionally named.
    Infeasible {
        /// The violated constraint's name, if the caller gives one.
        constraint: Option<String>,
    },
    /// The evaluation failed (e.g. the simulation diverged); the point takes the worst value.
    Failed(String),
}

impl Evaluation {
    /// [`Evaluation::Infeasible`] naming the violated constraint.
    pub fn infeasible(constraint: impl Into<String>) -> Self {
        Evaluation::Infeasible {
            constraint: Some(constraint.into()),
        }
    }

    /// [`Evaluation::Failed`] with its reason.
    pub fn failed(reason: impl Into<String>) -> Self {
        Evaluation::Failed(reason.into())
    }
}

/// What [`Complex::ask`] asks for.
#[derive(Debug, Clone, PartialEq)]
pub enum Ask {
    /// Evaluate these points (each `n` parameter values, in the bounds' order) and
    /// [`tell`](Complex::tell) one [`Evaluation`] per point, in the same order. The initial
    /// complex comes as one batch (the caller may evaluate it in parallel); afterwards one
    /// trial point at a time.
    Evaluate(Vec<Vec<f64>>),
    /// The search has ended.
    Done(Outcome),
}

/// Why the search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Termination {
    /// The spread of criterion values over the complex is at most β.
    Converged,
    /// The book's "program failed": the worst point and then the second-worst point were both
    /// reflected with α halved below θ, each time giving a repeater.
    ProgramFailed,
    /// [`ComplexConfig::max_evaluations`] evaluations were made.
    EvaluationLimit,
}

/// One point of the complex.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vertex {
    /// The parameter values.
    pub point: Vec<f64>,
    /// Its criterion value; `None` if its evaluation failed or it is infeasible (the worst).
    pub value: Option<f64>,
}

/// The end of a search: of the Complex, and of every other search behind
/// [`Search`](super::Search) (their docs say what "complex" and "reflection" mean for them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    /// Why it ended.
    pub termination: Termination,
    /// The best point of the final complex (lowest value; the first of equals).
    pub best: Vec<f64>,
    /// Its value (always finite: the start point has one).
    pub best_value: f64,
    /// The centroid of the final complex, the book's reported optimum (§9.5); not evaluated.
    pub centroid: Vec<f64>,
    /// The spread `max f − min f` over the final complex; `None` if a point has no value.
    pub spread: Option<f64>,
    /// Accepted reflections: worst (or second-worst) points replaced.
    pub reflections: usize,
    /// Evaluations told, including rejected and failed ones.
    pub evaluations: usize,
    /// The final complex (an unfinished initial complex lists only its evaluated points).
    pub complex: Vec<Vertex>,
}

/// What produced an evaluated point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stage {
    /// The caller's start point.
    Start,
    /// A random point of the initial complex.
    Initial,
    /// A reflection of the worst point.
    ReflectWorst,
    /// A reflection of the second-worst point, after the worst gave repeaters down to θ.
    ReflectSecondWorst,
    /// Complex-RFP: a reflection of the next-worst point, predicted in the same batch on the
    /// acceptance of the ones before it (the slot says which point).
    Reflect,
    /// Complex-RF: a retraction of a reflected point that is still the worst, towards the
    /// centroid and the best point.
    Retract,
    /// Nelder–Mead: an expansion beyond the reflected point.
    Expand,
    /// Nelder–Mead: a contraction between the centroid and the reflected point.
    ContractOutside,
    /// Nelder–Mead: a contraction between the centroid and the worst point.
    ContractInside,
    /// Nelder–Mead: a vertex moved half-way towards the best vertex.
    Shrink,
    /// Golden section: a point of the coarse scan over the range.
    Scan,
    /// Golden section: an interior point of the shrinking bracket.
    Section,
}

/// Why an evaluated point did not join the complex.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Rejection {
    /// It violates an implicit constraint (it is then moved half-way towards the centroid).
    Infeasible {
        /// The violated constraint's name, if told.
        constraint: Option<String>,
    },
    /// The trial point was again the worst of the complex (or its evaluation failed).
    Repeater,
    /// A point evaluated and not used (Complex-RFP: a reflection predicted on the acceptance of
    /// an earlier one that failed, or a retraction after one of its chain succeeded;
    /// Nelder–Mead: a rejected trial point).
    Superseded,
}

/// One evaluation, in the order told: what the CLI writes as CSV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    /// The evaluation's number, from 0.
    pub index: usize,
    /// What produced the point.
    pub stage: Stage,
    /// The slot of the complex (0..σ) the point was for (slot 0 is the start point).
    pub slot: usize,
    /// The reflection factor α the point was made with; `None` for the initial complex.
    pub alpha: Option<f64>,
    /// How many half-way moves towards the centroid the point has had (implicit constraints).
    pub moves: usize,
    /// Whether a coordinate was relocated δ inside a violated explicit bound.
    pub relocated: bool,
    /// The parameter values.
    pub point: Vec<f64>,
    /// The criterion value told; `None` if infeasible or failed.
    pub value: Option<f64>,
    /// Whether it was told feasible with a finite value.
    pub feasible: bool,
    /// Why the evaluation failed, if it did.
    pub failure: Option<String>,
    /// Whether the point joined the complex.
    pub accepted: bool,
    /// Why it did not, if it did not.
    pub rejection: Option<Rejection>,
}

/// The Complex's name for [`Outcome`], kept for callers written before the other searches.
pub type ComplexOutcome = Outcome;

/// The Complex's name for [`SearchError`], kept for callers written before the other searches.
pub type ComplexError = SearchError;

/// Bad input to a search: [`Complex::new`], [`Complex::tell`], the other searches'
/// constructors and `tell`s, and [`Method::build`](super::Method::build).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    /// No parameters.
    #[error("a search needs at least one parameter")]
    NoParameters,
    /// The start point and the bounds have different lengths.
    #[error("{bounds} bounds but a start point of {start} values")]
    DimensionMismatch {
        /// The number of bounds.
        bounds: usize,
        /// The number of start values.
        start: usize,
    },
    /// A bound is NaN or infinite.
    #[error("the bounds of parameter {index} ({min}, {max}) are not finite numbers")]
    NonFiniteBound {
        /// The parameter's index.
        index: usize,
        /// Its lower bound.
        min: f64,
        /// Its upper bound.
        max: f64,
    },
    /// A lower bound is not below its upper bound.
    #[error("parameter {index}: the lower bound {min} is not below the upper bound {max}")]
    EmptyBound {
        /// The parameter's index.
        index: usize,
        /// Its lower bound.
        min: f64,
        /// Its upper bound.
        max: f64,
    },
    /// A start value is NaN or infinite.
    #[error("start value {index} is {value}, not a finite number")]
    NonFiniteStart {
        /// The parameter's index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A start value lies outside its bounds.
    #[error("start value {index} = {value} lies outside its bounds [{min}, {max}]")]
    StartOutOfBounds {
        /// The parameter's index.
        index: usize,
        /// The value.
        value: f64,
        /// The lower bound.
        min: f64,
        /// The upper bound.
        max: f64,
    },
    /// σ is below `n + 1`.
    #[error("a complex of {sigma} points is too small for {n} parameters: σ must be at least {}", n + 1)]
    SigmaTooSmall {
        /// The σ given.
        sigma: usize,
        /// The number of parameters.
        n: usize,
    },
    /// A tuning parameter is out of its range.
    #[error("Complex setting `{field}` = {value} {requirement}")]
    InvalidConfig {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// The start point was told infeasible.
    #[error("the start point violates {}: a search needs a feasible start point",
        constraint.as_deref().map_or_else(|| "an implicit constraint".to_owned(), |c| format!("the constraint `{c}`")))]
    InfeasibleStart {
        /// The violated constraint's name, if told.
        constraint: Option<String>,
    },
    /// The start point's evaluation failed (or its value is not finite).
    #[error("the start point's evaluation failed: {reason}")]
    StartFailed {
        /// Why.
        reason: String,
    },
    /// A different number of results than points asked for.
    #[error("{asked} points were asked for but {told} results told")]
    WrongResultCount {
        /// The number of points asked for.
        asked: usize,
        /// The number of results told.
        told: usize,
    },
    /// Results told after the search ended.
    #[error("the search has ended: nothing was asked for")]
    NotAsked,
    /// A one-parameter search was given another number of parameters.
    #[error("{method} searches one parameter, but {n} were given")]
    OneParameterOnly {
        /// The search's name.
        method: &'static str,
        /// The number of parameters given.
        n: usize,
    },
    /// A method name that does not exist.
    #[error("no search method `{name}` (methods: {known})")]
    UnknownMethod {
        /// The name given.
        name: String,
        /// The known names.
        known: String,
    },
    /// A setting that the chosen method does not take.
    #[error("{method} does not take `{field}`: {hint}")]
    NotForMethod {
        /// The method's name.
        method: &'static str,
        /// The setting's name.
        field: &'static str,
        /// What to do instead.
        hint: &'static str,
    },
}

/// A told result, normalised: NaN or infinite values become failures.
pub(crate) enum Told {
    Value(f64),
    Infeasible(Option<String>),
    Failed(String),
}

impl From<Evaluation> for Told {
    fn from(evaluation: Evaluation) -> Self {
        match evaluation {
            Evaluation::Feasible(v) if v.is_finite() => Told::Value(v),
            Evaluation::Feasible(v) => Told::Failed(format!("the criterion is {v}")),
            Evaluation::Infeasible { constraint } => Told::Infeasible(constraint),
            Evaluation::Failed(reason) => Told::Failed(reason),
        }
    }
}

impl Told {
    /// The error if this is the start point's result and not a value: every search needs a
    /// feasible start point.
    pub(crate) fn start_error(&self) -> Option<SearchError> {
        match self {
            Told::Value(_) => None,
            Told::Infeasible(constraint) => Some(SearchError::InfeasibleStart {
                constraint: constraint.clone(),
            }),
            Told::Failed(reason) => Some(SearchError::StartFailed {
                reason: reason.clone(),
            }),
        }
    }

    /// The value a search ranks the point by: `+∞` (the worst) unless it has a value.
    pub(crate) fn value(&self) -> f64 {
        match self {
            Told::Value(v) => *v,
            _ => f64::INFINITY,
        }
    }
}

/// A point of the initial complex waiting for its evaluation.
#[derive(Debug, Clone)]
struct Pending {
    slot: usize,
    point: Vec<f64>,
    moves: usize,
}

/// A trial (reflected) point waiting for its evaluation.
#[derive(Debug, Clone)]
struct Trial {
    /// The slot being reflected.
    target: usize,
    /// Whether it is the second-worst point.
    second: bool,
    alpha: f64,
    /// The centroid of the other points.
    centroid: Vec<f64>,
    point: Vec<f64>,
    moves: usize,
    relocated: bool,
}

#[derive(Debug, Clone)]
enum State {
    Initial(Vec<Pending>),
    Trial(Trial),
    Done(Outcome),
}

/// A search by Box's Complex method, driven by ask–tell: [`ask`](Complex::ask) for the points
/// to evaluate, [`tell`](Complex::tell) their results, until it answers [`Ask::Done`]. See the
/// [module documentation](crate::optimize::complex) for the method's steps and an example.
#[derive(Debug, Clone)]
pub struct Complex {
    bounds: Vec<(f64, f64)>,
    config: ComplexConfig,
    sigma: usize,
    /// The complex: σ slots, each a point, its value (`+∞` when failed or infeasible), whether
    /// it was told feasible, and whether it has been evaluated.
    points: Vec<Vec<f64>>,
    values: Vec<f64>,
    feasible: Vec<bool>,
    filled: Vec<bool>,
    state: State,
    history: Vec<HistoryEntry>,
    reflections: usize,
}

impl Complex {
    /// Starts a search over the parameters bounded by `bounds` (each `(min, max)`, inclusive)
    /// from the feasible point `start`, with the tuning `config`. The first
    /// [`ask`](Complex::ask) asks for the initial complex: `start`, then `σ − 1` random points.
    ///
    /// # Errors
    ///
    /// [`SearchError`] for no parameters, bounds and start of different lengths, non-finite
    /// or empty bounds (`min ≥ max`), a non-finite start value or one outside its bounds,
    /// σ < n + 1, or a tuning parameter out of its range (naming the parameter's index or the
    /// field).
    pub fn new(
        bounds: &[(f64, f64)],
        start: &[f64],
        config: &ComplexConfig,
    ) -> Result<Self, SearchError> {
        check_bounds(bounds, start)?;
        let n = bounds.len();
        let sigma = config.sigma.unwrap_or(2 * n);
        if sigma < n + 1 {
            return Err(SearchError::SigmaTooSmall { sigma, n });
        }
        validate(config, sigma)?;

        let points = initial_points(bounds, start, sigma, config.seed);
        let pending = points
            .iter()
            .enumerate()
            .map(|(slot, point)| Pending {
                slot,
                point: point.clone(),
                moves: 0,
            })
            .collect();
        Ok(Complex {
            bounds: bounds.to_vec(),
            config: config.clone(),
            sigma,
            points,
            values: vec![f64::INFINITY; sigma],
            feasible: vec![false; sigma],
            filled: vec![false; sigma],
            state: State::Initial(pending),
            history: Vec::new(),
            reflections: 0,
        })
    }

    /// The complex's size σ in use.
    pub fn sigma(&self) -> usize {
        self.sigma
    }

    /// The tuning parameters in use.
    pub fn config(&self) -> &ComplexConfig {
        &self.config
    }

    /// What to do next: the points to evaluate (the same until told), or the outcome.
    pub fn ask(&self) -> Ask {
        match &self.state {
            State::Initial(pending) => {
                Ask::Evaluate(pending.iter().map(|p| p.point.clone()).collect())
            }
            State::Trial(trial) => Ask::Evaluate(vec![trial.point.clone()]),
            State::Done(outcome) => Ask::Done(outcome.clone()),
        }
    }

    /// The outcome, once the search has ended.
    pub fn outcome(&self) -> Option<&Outcome> {
        match &self.state {
            State::Done(outcome) => Some(outcome),
            _ => None,
        }
    }

    /// Every evaluation told so far, in order.
    pub fn history(&self) -> &[HistoryEntry] {
        &self.history
    }

    /// The history, consuming the search.
    pub fn into_history(self) -> Vec<HistoryEntry> {
        self.history
    }

    /// Tells the results of the points last asked for, one per point, in their order.
    ///
    /// # Errors
    ///
    /// [`SearchError::WrongResultCount`] if the number of results differs from the number of
    /// points asked for, [`SearchError::NotAsked`] after the search has ended, and
    /// [`SearchError::InfeasibleStart`] or [`SearchError::StartFailed`] if the start point is
    /// told infeasible or failed (the search cannot go on: start a new one). On an error
    /// nothing is recorded and the same points are asked for again.
    pub fn tell(&mut self, results: Vec<Evaluation>) -> Result<(), SearchError> {
        let asked = match &self.state {
            State::Initial(pending) => pending.len(),
            State::Trial(_) => 1,
            State::Done(_) => return Err(SearchError::NotAsked),
        };
        if results.len() != asked {
            return Err(SearchError::WrongResultCount {
                asked,
                told: results.len(),
            });
        }
        let results: Vec<Told> = results.into_iter().map(Told::from).collect();
        let state = std::mem::replace(&mut self.state, State::Initial(Vec::new()));
        match state {
            State::Initial(pending) => {
                if let (Some(first), Some(told)) = (pending.first(), results.first())
                    && first.slot == 0
                    && let Some(error) = told.start_error()
                {
                    self.state = State::Initial(pending);
                    return Err(error);
                }
                self.tell_initial(pending, results);
            }
            State::Trial(trial) => {
                if let Some(told) = results.into_iter().next() {
                    self.tell_trial(trial, told);
                }
            }
            State::Done(outcome) => self.state = State::Done(outcome),
        }
        Ok(())
    }

    fn tell_initial(&mut self, pending: Vec<Pending>, results: Vec<Told>) {
        let mut infeasible = Vec::new();
        for (p, told) in pending.into_iter().zip(results) {
            let stage = if p.slot == 0 {
                Stage::Start
            } else {
                Stage::Initial
            };
            let mut entry = self.entry(stage, p.slot, None, p.moves, false, &p.point);
            match told {
                Told::Value(v) => {
                    self.fill(p.slot, &p.point, v, true);
                    entry.value = Some(v);
                    entry.feasible = true;
                    entry.accepted = true;
                }
                Told::Failed(reason) => {
                    self.fill(p.slot, &p.point, f64::INFINITY, false);
                    entry.failure = Some(reason);
                    entry.accepted = true;
                }
                Told::Infeasible(constraint) => {
                    if p.moves >= self.config.max_moves {
                        // Still infeasible after the bounded moves: it joins as the worst.
                        self.fill(p.slot, &p.point, f64::INFINITY, false);
                        entry.accepted = true;
                    } else {
                        entry.rejection = Some(Rejection::Infeasible { constraint });
                        infeasible.push(p);
                    }
                }
            }
            self.history.push(entry);
        }
        if infeasible.is_empty() {
            self.after_change();
            return;
        }
        // Half-way towards the centroid of the feasible points accepted so far (the start
        // point is one).
        let centroid = self.centroid(|i| self.filled[i] && self.feasible[i]);
        for p in &mut infeasible {
            p.point = halfway(&p.point, &centroid);
            p.moves += 1;
        }
        if self.history.len() + infeasible.len() > self.config.max_evaluations {
            self.finish(Termination::EvaluationLimit);
        } else {
            self.state = State::Initial(infeasible);
        }
    }

    fn tell_trial(&mut self, mut trial: Trial, told: Told) {
        let stage = if trial.second {
            Stage::ReflectSecondWorst
        } else {
            Stage::ReflectWorst
        };
        let mut entry = self.entry(
            stage,
            trial.target,
            Some(trial.alpha),
            trial.moves,
            trial.relocated,
            &trial.point,
        );
        match told {
            Told::Value(v) => {
                entry.value = Some(v);
                entry.feasible = true;
                if v < self.worst_other(trial.target) {
                    entry.accepted = true;
                    self.history.push(entry);
                    let point = std::mem::take(&mut trial.point);
                    self.fill(trial.target, &point, v, true);
                    self.reflections += 1;
                    self.after_change();
                } else {
                    entry.rejection = Some(Rejection::Repeater);
                    self.history.push(entry);
                    self.repeater(trial);
                }
            }
            Told::Failed(reason) => {
                entry.failure = Some(reason);
                entry.rejection = Some(Rejection::Repeater);
                self.history.push(entry);
                self.repeater(trial);
            }
            Told::Infeasible(constraint) => {
                entry.rejection = Some(Rejection::Infeasible { constraint });
                self.history.push(entry);
                if trial.moves < self.config.max_moves {
                    trial.point = halfway(&trial.point, &trial.centroid);
                    trial.moves += 1;
                    trial.relocated = false;
                    self.set_trial(trial);
                } else {
                    self.repeater(trial);
                }
            }
        }
    }

    /// A repeater: halve α and reflect again, or switch to the second-worst point, or fail.
    fn repeater(&mut self, trial: Trial) {
        let alpha = trial.alpha / 2.0;
        if alpha < self.config.theta {
            if trial.second {
                self.finish(Termination::ProgramFailed);
            } else {
                // The worst point stays as it was; reflect the second-worst with α reset.
                self.reflect(true);
            }
        } else {
            let (point, relocated) =
                self.reflected(&self.points[trial.target], &trial.centroid, alpha);
            self.set_trial(Trial {
                alpha,
                point,
                relocated,
                moves: 0,
                ..trial
            });
        }
    }

    /// After the complex changed: converged, or reflect the worst point.
    fn after_change(&mut self) {
        if self.values.iter().all(|v| v.is_finite()) && self.spread() <= self.config.beta {
            self.finish(Termination::Converged);
        } else {
            self.reflect(false);
        }
    }

    /// Reflects the worst (or second-worst) point through the centroid of the others, with
    /// the configured α.
    fn reflect(&mut self, second: bool) {
        let worst = self.worst(None);
        let target = if second {
            self.worst(Some(worst))
        } else {
            worst
        };
        let centroid = self.centroid(|i| i != target);
        let alpha = self.config.alpha;
        let (point, relocated) = self.reflected(&self.points[target], &centroid, alpha);
        self.set_trial(Trial {
            target,
            second,
            alpha,
            centroid,
            point,
            moves: 0,
            relocated,
        });
    }

    fn set_trial(&mut self, trial: Trial) {
        if self.history.len() >= self.config.max_evaluations {
            self.finish(Termination::EvaluationLimit);
        } else {
            self.state = State::Trial(trial);
        }
    }

    /// `x̄ + α·(x̄ − x)`, each coordinate beyond a bound relocated δ inside it.
    fn reflected(&self, x: &[f64], centroid: &[f64], alpha: f64) -> (Vec<f64>, bool) {
        let mut relocated = false;
        let point = x
            .iter()
            .zip(centroid)
            .zip(&self.bounds)
            .map(|((&x, &c), &(min, max))| {
                let r = c + alpha * (c - x);
                let inset = self.config.delta * (max - min);
                if r < min {
                    relocated = true;
                    min + inset
                } else if r > max {
                    relocated = true;
                    max - inset
                } else {
                    r
                }
            })
            .collect();
        (point, relocated)
    }

    fn fill(&mut self, slot: usize, point: &[f64], value: f64, feasible: bool) {
        if let (Some(p), Some(v), Some(f), Some(done)) = (
            self.points.get_mut(slot),
            self.values.get_mut(slot),
            self.feasible.get_mut(slot),
            self.filled.get_mut(slot),
        ) {
            p.clear();
            p.extend_from_slice(point);
            *v = value;
            *f = feasible;
            *done = true;
        }
    }

    /// The slot with the highest value (the first of equals), skipping `except` and unfilled
    /// slots.
    fn worst(&self, except: Option<usize>) -> usize {
        let mut worst: Option<usize> = None;
        for i in 0..self.sigma {
            if Some(i) == except || !self.filled[i] {
                continue;
            }
            if worst.is_none_or(|w| self.values[i] > self.values[w]) {
                worst = Some(i);
            }
        }
        worst.unwrap_or(0)
    }

    /// The highest value of the complex without `slot`.
    fn worst_other(&self, slot: usize) -> f64 {
        (0..self.sigma)
            .filter(|&i| i != slot)
            .map(|i| self.values[i])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    fn spread(&self) -> f64 {
        super::search::spread(&self.values)
    }

    /// The centroid of the slots `include` selects.
    fn centroid(&self, include: impl Fn(usize) -> bool) -> Vec<f64> {
        super::search::centroid(&self.points, include)
    }

    fn entry(
        &self,
        stage: Stage,
        slot: usize,
        alpha: Option<f64>,
        moves: usize,
        relocated: bool,
        point: &[f64],
    ) -> HistoryEntry {
        HistoryEntry {
            index: self.history.len(),
            stage,
            slot,
            alpha,
            moves,
            relocated,
            point: point.to_vec(),
            value: None,
            feasible: false,
            failure: None,
            accepted: false,
            rejection: None,
        }
    }

    fn finish(&mut self, termination: Termination) {
        let filled: Vec<usize> = (0..self.sigma).filter(|&i| self.filled[i]).collect();
        let mut best = filled.first().copied().unwrap_or(0);
        for &i in &filled {
            if self.values[i] < self.values[best] {
                best = i;
            }
        }
        let complete = filled.len() == self.sigma;
        let spread = self.spread();
        let outcome = Outcome {
            termination,
            best: self.points[best].clone(),
            best_value: self.values[best],
            centroid: self.centroid(|i| self.filled[i]),
            spread: (complete && spread.is_finite()).then_some(spread),
            reflections: self.reflections,
            evaluations: self.history.len(),
            complex: filled
                .iter()
                .map(|&i| Vertex {
                    point: self.points[i].clone(),
                    value: self.values[i].is_finite().then_some(self.values[i]),
                })
                .collect(),
        };
        self.state = State::Done(outcome);
    }
}

/// Checks the explicit bounds and the start point every search shares: at least one
/// parameter, as many start values as bounds, finite bounds with `min < max`, finite start
/// values inside their bounds.
///
/// # Errors
///
/// The [`SearchError`] naming the parameter's index.
pub(crate) fn check_bounds(bounds: &[(f64, f64)], start: &[f64]) -> Result<(), SearchError> {
    let n = bounds.len();
    if n == 0 {
        return Err(SearchError::NoParameters);
    }
    if start.len() != n {
        return Err(SearchError::DimensionMismatch {
            bounds: n,
            start: start.len(),
        });
    }
    for (index, &(min, max)) in bounds.iter().enumerate() {
        if !min.is_finite() || !max.is_finite() {
            return Err(SearchError::NonFiniteBound { index, min, max });
        }
        if min >= max {
            return Err(SearchError::EmptyBound { index, min, max });
        }
    }
    for (index, (&value, &(min, max))) in start.iter().zip(bounds).enumerate() {
        if !value.is_finite() {
            return Err(SearchError::NonFiniteStart { index, value });
        }
        if value < min || value > max {
            return Err(SearchError::StartOutOfBounds {
                index,
                value,
                min,
                max,
            });
        }
    }
    Ok(())
}

/// The initial complex of σ points: `start`, then `σ − 1` points drawn uniformly within the
/// bounds from `seed` (draws `0..(σ − 1)·n`, coordinate by coordinate).
pub(crate) fn initial_points(
    bounds: &[(f64, f64)],
    start: &[f64],
    sigma: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let mut points = Vec::with_capacity(sigma);
    points.push(start.to_vec());
    let mut k: u64 = 0;
    for _ in 1..sigma {
        let point = bounds
            .iter()
            .map(|&(min, max)| {
                let u = unit(draw(seed, k));
                k = k.wrapping_add(1);
                // u < 1, but rounding could reach max: keep inside.
                (min + u * (max - min)).clamp(min, max)
            })
            .collect();
        points.push(point);
    }
    points
}

/// Checks the tuning parameters (σ already checked against `n + 1`).
fn validate(config: &ComplexConfig, sigma: usize) -> Result<(), SearchError> {
    let invalid = |field, value, requirement| {
        Err(SearchError::InvalidConfig {
            field,
            value,
            requirement,
        })
    };
    if !config.theta.is_finite() || config.theta <= 0.0 {
        return invalid("theta", config.theta, "must be a finite number above 0");
    }
    if !config.alpha.is_finite() || config.alpha <= config.theta {
        return invalid("alpha", config.alpha, "must be a finite number above theta");
    }
    if !config.beta.is_finite() || config.beta < 0.0 {
        return invalid("beta", config.beta, "must be a finite number, at least 0");
    }
    if !(config.delta >= 0.0 && config.delta < 0.5) {
        return invalid("delta", config.delta, "must be at least 0 and below 0.5");
    }
    if config.max_evaluations < sigma {
        #[allow(clippy::cast_precision_loss)]
        let value = config.max_evaluations as f64;
        return invalid("max_evaluations", value, "must be at least sigma");
    }
    Ok(())
}

/// The point half-way from `x` to `c`.
fn halfway(x: &[f64], c: &[f64]) -> Vec<f64> {
    x.iter().zip(c).map(|(x, c)| 0.5 * (x + c)).collect()
}

impl super::Search for Complex {
    fn method(&self) -> &'static str {
        "complex"
    }

    fn ask(&self) -> Ask {
        Complex::ask(self)
    }

    fn tell(&mut self, results: Vec<Evaluation>) -> Result<(), SearchError> {
        Complex::tell(self, results)
    }

    fn history(&self) -> &[HistoryEntry] {
        Complex::history(self)
    }

    fn outcome(&self) -> Option<&Outcome> {
        Complex::outcome(self)
    }
}

/// Runs a search to its end, evaluating each asked-for point with `evaluate` in turn (the
/// initial complex too, one point after the other); gives the outcome and the history.
///
/// # Errors
///
/// As [`Complex::new`] and [`Complex::tell`].
///
/// # Example
///
/// ```
/// use design::optimize::{ComplexConfig, Evaluation, Termination, minimize};
/// let config = ComplexConfig { beta: 1e-10, sigma: Some(4), ..ComplexConfig::default() };
/// let (outcome, history) = minimize(&[(-1.0, 1.0)], &[0.5], &config, |p| {
///     Evaluation::Feasible((p[0] - 0.25).powi(2))
/// })?;
/// assert_eq!(outcome.termination, Termination::Converged);
/// assert!((outcome.best[0] - 0.25).abs() < 1e-4);
/// assert_eq!(history.len(), outcome.evaluations);
/// # Ok::<(), design::optimize::SearchError>(())
/// ```
pub fn minimize(
    bounds: &[(f64, f64)],
    start: &[f64],
    config: &ComplexConfig,
    mut evaluate: impl FnMut(&[f64]) -> Evaluation,
) -> Result<(Outcome, Vec<HistoryEntry>), SearchError> {
    let mut complex = Complex::new(bounds, start, config)?;
    loop {
        match complex.ask() {
            Ask::Evaluate(points) => {
                let results = points.iter().map(|p| evaluate(p)).collect();
                complex.tell(results)?;
            }
            Ask::Done(outcome) => return Ok((outcome, complex.into_history())),
        }
    }
}

#[cfg(test)]
mod tests;
