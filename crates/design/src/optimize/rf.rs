//! Complex-RF and Complex-RFP (Krus & Ölvander): Box's Complex with a **randomisation
//! factor** and a **forgetting factor**, the default optimiser of the open hydraulic simulator
//! Hopsan, and its parallel variant, which reflects several of the worst points at once so a
//! batch can be evaluated on all cores. Written from Krus & Ölvander's description and from
//! reading Hopsan's `Ops` workers (`OpsWorkerComplexRF.cpp`, `OpsWorkerComplexRFP.cpp`); no
//! code was copied.
//!
//! # The method as implemented
//!
//! The criterion is minimised; the *worst* point has the highest (aged) value.
//!
//! 1. **Initial complex.** As the book's Complex ([`Complex`](super::Complex)): σ points
//!    ([`ComplexRfConfig::sigma`], default `2n`), the feasible start point and `σ − 1` seeded
//!    random points, asked for as one batch. A failed or infeasible point takes the value `+∞`.
//! 2. **Convergence**: the spread `max f − min f` of the (true, un-aged) values is at most β
//!    ([`ComplexRfConfig::beta`], the book's rule), or, if
//!    [`ComplexRfConfig::parameter_tolerance`] is set, the largest spread of one parameter
//!    over the complex, as a fraction of its range, is at most it (Hopsan's rule).
//! 3. **Reflection with randomisation**: the worst point `x_w` is reflected through the
//!    centroid `x̄` of the others, `x_r = x̄ + α·(x̄ − x_w) + rf·(max − min)·d·(u − ½)`
//!    coordinate by coordinate, where `rf` is the randomisation factor
//!    ([`ComplexRfConfig::random_factor`]), `d` the complex's largest normalised parameter
//!    spread (so the noise shrinks as the complex does) and `u` a seeded uniform number; a
//!    coordinate beyond a bound is put on it. `x_r` **replaces** `x_w`.
//! 4. **Forgetting**: before each reflected point is placed, every value of the complex is
//!    raised by `(max f − min f)·K_f`, `K_f = 1 − (α/2)^(γ/σ)` with γ the forgetting factor
//!    ([`ComplexRfConfig::forgetting_factor`]); the new point joins with its true value. Old
//!    points thus age, and a complex stuck around an old lucky value moves on. Ranking uses the
//!    aged values; convergence and the outcome use the true ones.
//! 5. **Retraction**: while the new point is still the worst, it is moved to
//!    `((1 − a)·x̄ + a·x_b + x)/2 + rf·(max − min)·d·10/(9 + k)·(u − ½)`, with `x_b` the best
//!    point, `k` the retraction's number from 0 and `a = 1 − e^(−k/5)`: first half-way to the
//!    centroid, then more and more towards the best point, the noise shrinking.
//!
//! **Complex-RFP** ([`ComplexRf::parallel`]) asks for [`candidates`] reflections at once by
//! *task prediction* (Hopsan's default parallel scheme): candidate 0 reflects the worst point;
//! candidate `i` reflects the `i`-th worst through the centroid of the complex as it will be if
//! candidates `0..i` are accepted. They are told in order, each placed after a forgetting
//! step, as Complex-RF would; the first that is left the worst stops the chain (the later ones,
//! predicted on its acceptance, are recorded as
//! [`Rejection::Superseded`]) and is retracted by a chain of
//! `candidates` successive retractions asked for as one batch, of which the first that is no
//! longer the worst is kept. With one candidate this is Complex-RF exactly; when predictions
//! hold, a batch of `p` does `p` of Complex-RF's steps in one round of parallel evaluations.
//!
//! The history marks a told point accepted when it had a value and did not leave the complex
//! worst; [`Outcome::reflections`] counts those. The search stops with
//! [`Termination::EvaluationLimit`] after [`ComplexRfConfig::max_evaluations`] evaluations.
//! Every random number is `unit(draw(seed, k))` (SplitMix64, [`crate::study`]) with `k`
//! counting on from the initial complex's draws, so a seed gives one history, whatever
//! evaluates the batches.
//!
//! [`candidates`]: ComplexRfConfig::candidates

use super::complex::{
    Ask, Evaluation, HistoryEntry, Outcome, Rejection, SearchError, Stage, Termination, Told,
    check_bounds, initial_points,
};
use super::search::{
    self, Search, centroid, highest, lowest, outcome_of, parameter_spread, spread,
};
use crate::study::random::{draw, unit};
use serde::{Deserialize, Serialize};

/// The tuning parameters of Complex-RF and Complex-RFP, with Krus & Ölvander's names (α, rf,
/// γ) and the book's β. Defaults: Hopsan's (α = 1.3, rf = 0.3, γ = 0.3), σ = 2n, and the
/// book's β = 30E-6. Plain serde data; missing fields take their defaults and unknown fields
/// are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ComplexRfConfig {
    /// σ (Krus & Ölvander's k), the number of points; at least `n + 1`. `None` (default): `2n`.
    pub sigma: Option<usize>,
    /// α, the reflection factor (default 1.3). Finite, above 0.
    pub alpha: f64,
    /// rf, the randomisation factor: the reflection's random part as a fraction of the
    /// parameter's range times the complex's normalised spread (default 0.3). Finite, ≥ 0.
    pub random_factor: f64,
    /// γ, the forgetting factor: how fast old values age, `K_f = 1 − (α/2)^(γ/σ)` (default
    /// 0.3; 0 turns forgetting off). Finite, ≥ 0.
    pub forgetting_factor: f64,
    /// β, the convergence tolerance on the spread `max f − min f` of the complex's values, in
    /// the criterion's unit (default 30E-6, the book's). Finite, ≥ 0.
    pub beta: f64,
    /// Hopsan's convergence rule as well: stop when the largest spread of one parameter over
    /// the complex, as a fraction of its range, is at most this (default `None`: β only).
    /// Finite, above 0.
    pub parameter_tolerance: Option<f64>,
    /// Complex-RFP only: how many of the worst points are reflected at once, and how many
    /// retractions are asked for at once (default 2, the cores of the reference machine; set
    /// it to the cores you have). At least 1, below σ. Complex-RF reflects one point and
    /// refuses another value.
    pub candidates: Option<usize>,
    /// The most evaluations before [`Termination::EvaluationLimit`] (default 10 000; ≥ σ).
    pub max_evaluations: usize,
    /// The seed of the initial complex and of the randomisation (default 0).
    pub seed: u64,
}

impl Default for ComplexRfConfig {
    fn default() -> Self {
        ComplexRfConfig {
            sigma: None,
            alpha: 1.3,
            random_factor: 0.3,
            forgetting_factor: 0.3,
            beta: 30e-6,
            parameter_tolerance: None,
            candidates: None,
            max_evaluations: 10_000,
            seed: 0,
        }
    }
}

/// The default number of candidates of Complex-RFP.
const RFP_CANDIDATES: usize = 2;

/// A reflected point waiting for its evaluation.
#[derive(Debug, Clone)]
struct Candidate {
    target: usize,
    point: Vec<f64>,
    relocated: bool,
}

#[derive(Debug, Clone)]
enum State {
    Initial(Vec<Vec<f64>>),
    Reflect(Vec<Candidate>),
    /// A chain of retractions of the point in `target`, the first numbered `counter`.
    Retract {
        target: usize,
        chain: Vec<Vec<f64>>,
        counter: usize,
    },
    Done(Outcome),
}

/// A search by Complex-RF, or by Complex-RFP ([`ComplexRf::parallel`]), driven by ask–tell
/// ([`Search`]). See the [module documentation](self) for the method.
#[derive(Debug, Clone)]
pub struct ComplexRf {
    bounds: Vec<(f64, f64)>,
    config: ComplexRfConfig,
    sigma: usize,
    /// Points reflected (and retractions asked for) at once: 1 for Complex-RF.
    candidates: usize,
    parallel: bool,
    kf: f64,
    points: Vec<Vec<f64>>,
    /// True values, `+∞` for failed or infeasible points.
    values: Vec<f64>,
    /// Aged values, by which points are ranked.
    aged: Vec<f64>,
    /// The next random draw's index.
    draws: u64,
    state: State,
    history: Vec<HistoryEntry>,
    reflections: usize,
}

impl ComplexRf {
    /// Starts a Complex-RF search over `bounds` (each `(min, max)`) from the feasible point
    /// `start`. The first ask is the initial complex.
    ///
    /// # Errors
    ///
    /// As [`Complex::new`](super::Complex::new) for the bounds, the start and σ;
    /// [`SearchError::InvalidConfig`] for a tuning parameter out of its range;
    /// [`SearchError::NotForMethod`] if [`ComplexRfConfig::candidates`] is set to more than 1.
    pub fn new(
        bounds: &[(f64, f64)],
        start: &[f64],
        config: &ComplexRfConfig,
    ) -> Result<Self, SearchError> {
        if config.candidates.is_some_and(|c| c != 1) {
            return Err(SearchError::NotForMethod {
                method: "complex-rf",
                field: "candidates",
                hint: "it reflects one point at a time; use complex-rfp",
            });
        }
        Self::build(bounds, start, config, 1, false)
    }

    /// Starts a Complex-RFP search: as [`ComplexRf::new`], reflecting
    /// [`ComplexRfConfig::candidates`] (default 2) of the worst points at once.
    ///
    /// # Errors
    ///
    /// As [`ComplexRf::new`]; candidates must be at least 1 and below σ.
    pub fn parallel(
        bounds: &[(f64, f64)],
        start: &[f64],
        config: &ComplexRfConfig,
    ) -> Result<Self, SearchError> {
        let candidates = config.candidates.unwrap_or(RFP_CANDIDATES);
        Self::build(bounds, start, config, candidates, true)
    }

    fn build(
        bounds: &[(f64, f64)],
        start: &[f64],
        config: &ComplexRfConfig,
        candidates: usize,
        parallel: bool,
    ) -> Result<Self, SearchError> {
        check_bounds(bounds, start)?;
        let n = bounds.len();
        let sigma = config.sigma.unwrap_or(2 * n);
        if sigma < n + 1 {
            return Err(SearchError::SigmaTooSmall { sigma, n });
        }
        validate(config, sigma, candidates)?;
        let points = initial_points(bounds, start, sigma, config.seed);
        #[allow(clippy::cast_precision_loss)]
        let kf = 1.0 - (config.alpha / 2.0).powf(config.forgetting_factor / sigma as f64);
        Ok(ComplexRf {
            bounds: bounds.to_vec(),
            config: config.clone(),
            sigma,
            candidates,
            parallel,
            kf,
            points: points.clone(),
            values: vec![f64::INFINITY; sigma],
            aged: vec![f64::INFINITY; sigma],
            draws: ((sigma - 1) * n) as u64,
            state: State::Initial(points),
            history: Vec::new(),
            reflections: 0,
        })
    }

    /// The complex's size σ in use.
    pub fn sigma(&self) -> usize {
        self.sigma
    }

    /// The points reflected at once (1 for Complex-RF).
    pub fn candidates(&self) -> usize {
        self.candidates
    }

    /// The forgetting constant `K_f = 1 − (α/2)^(γ/σ)` in use.
    pub fn forgetting_constant(&self) -> f64 {
        self.kf
    }

    fn random(&mut self) -> f64 {
        let u = unit(draw(self.config.seed, self.draws));
        self.draws = self.draws.wrapping_add(1);
        u
    }

    fn tell_initial(&mut self, points: Vec<Vec<f64>>, results: Vec<Told>) {
        for (slot, (point, told)) in points.into_iter().zip(results).enumerate() {
            let stage = if slot == 0 {
                Stage::Start
            } else {
                Stage::Initial
            };
            let mut entry = search::entry(self.history.len(), stage, slot, None, &point, &told);
            entry.accepted = matches!(told, Told::Value(_));
            self.values[slot] = told.value();
            self.aged[slot] = told.value();
            self.points[slot] = point;
            self.history.push(entry);
        }
        self.after_change();
    }

    fn tell_reflect(&mut self, candidates: Vec<Candidate>, results: Vec<Told>) {
        let mut failed = None;
        for (i, (c, told)) in candidates.into_iter().zip(results).enumerate() {
            let stage = if i == 0 {
                Stage::ReflectWorst
            } else {
                Stage::Reflect
            };
            let mut entry = search::entry(
                self.history.len(),
                stage,
                c.target,
                Some(self.config.alpha),
                &c.point,
                &told,
            );
            entry.relocated = c.relocated;
            if failed.is_some() {
                // Predicted on an acceptance that did not happen.
                entry.accepted = false;
                entry.rejection = Some(Rejection::Superseded);
            } else {
                self.forget();
                self.points[c.target] = c.point;
                self.values[c.target] = told.value();
                self.aged[c.target] = told.value();
                if highest(&self.aged, None) == c.target || !matches!(told, Told::Value(_)) {
                    entry.accepted = false;
                    entry.rejection.get_or_insert(Rejection::Repeater);
                    failed = Some(c.target);
                } else {
                    self.reflections += 1;
                }
            }
            self.history.push(entry);
        }
        match failed {
            Some(target) => self.retract(target, 0),
            None => self.after_change(),
        }
    }

    fn tell_retract(
        &mut self,
        target: usize,
        chain: Vec<Vec<f64>>,
        counter: usize,
        results: Vec<Told>,
    ) {
        let mut done = false;
        let asked = chain.len();
        for (point, told) in chain.into_iter().zip(results) {
            let mut entry = search::entry(
                self.history.len(),
                Stage::Retract,
                target,
                None,
                &point,
                &told,
            );
            if done {
                entry.accepted = false;
                entry.rejection = Some(Rejection::Superseded);
            } else {
                self.points[target] = point;
                self.values[target] = told.value();
                self.aged[target] = told.value();
                if highest(&self.aged, None) != target && matches!(told, Told::Value(_)) {
                    done = true;
                    self.reflections += 1;
                } else {
                    entry.accepted = false;
                    entry.rejection.get_or_insert(Rejection::Repeater);
                }
            }
            self.history.push(entry);
        }
        if done {
            self.after_change();
        } else {
            self.retract(target, counter + asked);
        }
    }

    /// Forgetting: raise every value by the spread of the finite ones times `K_f`.
    fn forget(&mut self) {
        let finite: Vec<f64> = self
            .aged
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let rise = if finite.is_empty() {
            0.0
        } else {
            spread(&finite) * self.kf
        };
        for v in &mut self.aged {
            *v += rise;
        }
    }

    fn remaining(&self) -> usize {
        self.config
            .max_evaluations
            .saturating_sub(self.history.len())
    }

    /// Converged, out of evaluations, or the next reflections.
    fn after_change(&mut self) {
        let all_finite = self.values.iter().all(|v| v.is_finite());
        let by_value = all_finite && spread(&self.values) <= self.config.beta;
        let by_parameters = self
            .config
            .parameter_tolerance
            .is_some_and(|tol| parameter_spread(&self.points, &self.bounds) <= tol);
        if by_value || by_parameters {
            return self.finish(Termination::Converged);
        }
        let count = self.candidates.min(self.remaining());
        if count == 0 {
            return self.finish(Termination::EvaluationLimit);
        }
        // Worst first; equal values in slot order.
        let mut order: Vec<usize> = (0..self.sigma).collect();
        order.sort_by(|&a, &b| self.aged[b].total_cmp(&self.aged[a]));
        // Task prediction: candidate i reflects the i-th worst point through the centroid of
        // the complex as it will be if candidates 0..i are accepted.
        let mut predicted = self.points.clone();
        let mut candidates = Vec::with_capacity(count);
        for &target in order.iter().cycle().take(count) {
            let d = parameter_spread(&predicted, &self.bounds);
            let c = centroid(&predicted, |i| i != target);
            let mut relocated = false;
            let mut point = Vec::with_capacity(c.len());
            for (j, &(min, max)) in self.bounds.clone().iter().enumerate() {
                let noise = self.config.random_factor * (max - min) * d * (self.random() - 0.5);
                let r = c[j] + self.config.alpha * (c[j] - predicted[target][j]) + noise;
                relocated |= !(min..=max).contains(&r);
                point.push(r.clamp(min, max));
            }
            predicted[target].clone_from(&point);
            candidates.push(Candidate {
                target,
                point,
                relocated,
            });
        }
        self.state = State::Reflect(candidates);
    }

    /// Asks for a chain of retractions of the point in `target`, numbered from `counter`.
    fn retract(&mut self, target: usize, counter: usize) {
        let count = self.candidates.min(self.remaining());
        if count == 0 {
            return self.finish(Termination::EvaluationLimit);
        }
        let c = centroid(&self.points, |i| i != target);
        let best = self.points[lowest(&self.aged)].clone();
        let d = parameter_spread(&self.points, &self.bounds);
        let mut previous = self.points[target].clone();
        let mut chain = Vec::with_capacity(count);
        for t in 0..count {
            #[allow(clippy::cast_precision_loss)]
            let k = (counter + t) as f64;
            let a = 1.0 - (-k / 5.0).exp();
            let mut point = Vec::with_capacity(c.len());
            for (j, &(min, max)) in self.bounds.clone().iter().enumerate() {
                let noise = self.config.random_factor * (max - min) * d * 10.0 / (9.0 + k)
                    * (self.random() - 0.5);
                let x = ((1.0 - a) * c[j] + a * best[j] + previous[j]) / 2.0 + noise;
                point.push(x.clamp(min, max));
            }
            previous.clone_from(&point);
            chain.push(point);
        }
        self.state = State::Retract {
            target,
            chain,
            counter,
        };
    }

    fn finish(&mut self, termination: Termination) {
        self.state = State::Done(outcome_of(
            termination,
            &self.points,
            &self.values,
            self.reflections,
            self.history.len(),
        ));
    }
}

impl Search for ComplexRf {
    fn method(&self) -> &'static str {
        if self.parallel {
            "complex-rfp"
        } else {
            "complex-rf"
        }
    }

    fn ask(&self) -> Ask {
        match &self.state {
            State::Initial(points) | State::Retract { chain: points, .. } => {
                Ask::Evaluate(points.clone())
            }
            State::Reflect(candidates) => {
                Ask::Evaluate(candidates.iter().map(|c| c.point.clone()).collect())
            }
            State::Done(outcome) => Ask::Done(outcome.clone()),
        }
    }

    fn tell(&mut self, results: Vec<Evaluation>) -> Result<(), SearchError> {
        let asked = match &self.state {
            State::Initial(points) | State::Retract { chain: points, .. } => points.len(),
            State::Reflect(candidates) => candidates.len(),
            State::Done(_) => return Err(SearchError::NotAsked),
        };
        search::check_count(asked, results.len())?;
        let results: Vec<Told> = results.into_iter().map(Told::from).collect();
        if let (State::Initial(_), Some(error)) =
            (&self.state, results.first().and_then(Told::start_error))
        {
            return Err(error);
        }
        let state = std::mem::replace(&mut self.state, State::Initial(Vec::new()));
        match state {
            State::Initial(points) => self.tell_initial(points, results),
            State::Reflect(candidates) => self.tell_reflect(candidates, results),
            State::Retract {
                target,
                chain,
                counter,
            } => self.tell_retract(target, chain, counter, results),
            State::Done(outcome) => self.state = State::Done(outcome),
        }
        Ok(())
    }

    fn history(&self) -> &[HistoryEntry] {
        &self.history
    }

    fn outcome(&self) -> Option<&Outcome> {
        match &self.state {
            State::Done(outcome) => Some(outcome),
            _ => None,
        }
    }
}

/// Checks the tuning parameters (σ already checked against `n + 1`).
fn validate(config: &ComplexRfConfig, sigma: usize, candidates: usize) -> Result<(), SearchError> {
    let invalid = |field, value, requirement| {
        Err(SearchError::InvalidConfig {
            field,
            value,
            requirement,
        })
    };
    let finite_at_least_0 = "must be a finite number, at least 0";
    if !config.alpha.is_finite() || config.alpha <= 0.0 {
        return invalid("alpha", config.alpha, "must be a finite number above 0");
    }
    if !config.random_factor.is_finite() || config.random_factor < 0.0 {
        return invalid("random_factor", config.random_factor, finite_at_least_0);
    }
    if !config.forgetting_factor.is_finite() || config.forgetting_factor < 0.0 {
        return invalid(
            "forgetting_factor",
            config.forgetting_factor,
            finite_at_least_0,
        );
    }
    if !config.beta.is_finite() || config.beta < 0.0 {
        return invalid("beta", config.beta, finite_at_least_0);
    }
    if let Some(tol) = config.parameter_tolerance
        && !(tol.is_finite() && tol > 0.0)
    {
        return invalid(
            "parameter_tolerance",
            tol,
            "must be a finite number above 0",
        );
    }
    #[allow(clippy::cast_precision_loss)]
    if candidates == 0 || candidates >= sigma {
        return invalid(
            "candidates",
            candidates as f64,
            "must be at least 1 and below sigma",
        );
    }
    #[allow(clippy::cast_precision_loss)]
    if config.max_evaluations < sigma {
        return invalid(
            "max_evaluations",
            config.max_evaluations as f64,
            "must be at least sigma",
        );
    }
    Ok(())
}
