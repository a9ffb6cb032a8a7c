//! The Nelder–Mead simplex (Nelder & Mead 1965, the book's reference [9.7], §9.4.3), as
//! Lagarias, Reeds, Wright & Wright (1998) state it, with explicit bounds by projection, for
//! comparison with the Complex method.
//!
//! **Why not `argmin`:** its `NelderMead` solver is driven by argmin's `Executor`, which calls
//! the cost function itself (`CostFunction::cost`, one point at a time) and owns the loop.
//! Behind our ask–tell [`Search`] the caller owns the loop and evaluates batches (the initial
//! simplex, a shrink) in parallel; fitting argmin would mean running its executor on another
//! thread and handing points across channels, inverting control for about 200 lines of
//! algorithm. It has no bounds either. So it is written here.
//!
//! # The method as implemented
//!
//! 1. **Initial simplex**: the feasible start point `x₀` and `n` points `x₀ ± h_j·e_j`,
//!    `h_j` = [`NelderMeadConfig::step`] times parameter `j`'s range; the sign is drawn from
//!    [`NelderMeadConfig::seed`] and flipped if the point would leave the bounds. One batch.
//! 2. **Convergence**: the spread `max f − min f` over the simplex is at most β
//!    ([`NelderMeadConfig::beta`]), the book's rule for the Complex.
//! 3. **An iteration**, vertices ordered `f₁ ≤ … ≤ f_{n+1}` (equal values in slot order),
//!    `x̄` the centroid of the best `n`: reflect `x_r = x̄ + ρ(x̄ − x_{n+1})`; if `f₁ ≤ f_r < f_n`
//!    accept it; if `f_r < f₁` expand `x_e = x̄ + χ(x_r − x̄)` and keep the better of `x_e`,
//!    `x_r`; if `f_n ≤ f_r < f_{n+1}` contract outside `x_c = x̄ + γ(x_r − x̄)`, accepted if
//!    `f_c ≤ f_r`; if `f_r ≥ f_{n+1}` contract inside `x_cc = x̄ − γ(x̄ − x_{n+1})`, accepted if
//!    `f_cc < f_{n+1}`; a rejected contraction shrinks every vertex towards the best,
//!    `x_i = x₁ + σ(x_i − x₁)`, asked for as one batch.
//! 4. **Bounds**: every trial point is projected onto the bounds (each coordinate clamped).
//!    A failed or infeasible point takes the value `+∞`.
//!
//! [`Outcome::complex`] is the final simplex and [`Outcome::reflections`] counts iterations
//! (accepted trial points and shrinks). The history marks a point accepted when it joined the
//! simplex; a rejected trial is [`Rejection::Superseded`].
//! Deterministic given the seed.

use super::complex::{
    Ask, Evaluation, HistoryEntry, Outcome, Rejection, SearchError, Stage, Termination, Told,
    check_bounds,
};
use super::search::{self, Search, centroid, outcome_of, spread};
use crate::study::random::draw;
use serde::{Deserialize, Serialize};

/// The tuning parameters of Nelder–Mead, named as Lagarias et al. (ρ, χ, γ, σ), with the
/// standard values as defaults, and the book's β. Plain serde data; missing fields take their
/// defaults and unknown fields are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NelderMeadConfig {
    /// The initial simplex's edge along each parameter, as a fraction of its range (default
    /// 0.2). Above 0, at most 0.5 (so one side always fits in the bounds).
    pub step: f64,
    /// ρ, the reflection coefficient (default 1). Above 0.
    pub reflection: f64,
    /// χ, the expansion coefficient (default 2). Above 1 and above ρ.
    pub expansion: f64,
    /// γ, the contraction coefficient (default 0.5). Strictly between 0 and 1.
    pub contraction: f64,
    /// σ, the shrink coefficient (default 0.5). Strictly between 0 and 1.
    pub shrink: f64,
    /// β, the convergence tolerance on the spread of values over the simplex, in the
    /// criterion's unit (default 30E-6, the book's). Finite, ≥ 0.
    pub beta: f64,
    /// The most evaluations before [`Termination::EvaluationLimit`] (default 10 000; ≥ n + 1).
    pub max_evaluations: usize,
    /// Picks the sign of each initial step (default 0).
    pub seed: u64,
}

impl Default for NelderMeadConfig {
    fn default() -> Self {
        NelderMeadConfig {
            step: 0.2,
            reflection: 1.0,
            expansion: 2.0,
            contraction: 0.5,
            shrink: 0.5,
            beta: 30e-6,
            max_evaluations: 10_000,
            seed: 0,
        }
    }
}

/// A trial point told, kept while a second trial decides.
#[derive(Debug, Clone)]
struct Reflected {
    point: Vec<f64>,
    value: f64,
    /// Its history entry.
    index: usize,
}

#[derive(Debug, Clone)]
enum State {
    Initial(Vec<Vec<f64>>),
    Reflect(Vec<f64>),
    Expand(Reflected, Vec<f64>),
    Contract {
        reflected: Reflected,
        point: Vec<f64>,
        inside: bool,
    },
    Shrink(Vec<Vec<f64>>),
    Done(Outcome),
}

/// A search by Nelder–Mead, driven by ask–tell ([`Search`]). See the
/// [module documentation](self).
#[derive(Debug, Clone)]
pub struct NelderMead {
    bounds: Vec<(f64, f64)>,
    config: NelderMeadConfig,
    simplex: Vec<Vec<f64>>,
    values: Vec<f64>,
    /// Slot order, best first, of the iteration under way.
    order: Vec<usize>,
    centroid: Vec<f64>,
    state: State,
    history: Vec<HistoryEntry>,
    iterations: usize,
}

impl NelderMead {
    /// Starts a search over `bounds` (each `(min, max)`) from the feasible point `start`. The
    /// first ask is the initial simplex.
    ///
    /// # Errors
    ///
    /// As [`Complex::new`](super::Complex::new) for the bounds and the start;
    /// [`SearchError::InvalidConfig`] for a coefficient out of its range.
    pub fn new(
        bounds: &[(f64, f64)],
        start: &[f64],
        config: &NelderMeadConfig,
    ) -> Result<Self, SearchError> {
        check_bounds(bounds, start)?;
        validate(config, bounds.len())?;
        let mut simplex = vec![start.to_vec()];
        for (j, &(min, max)) in bounds.iter().enumerate() {
            let h = config.step * (max - min);
            let up = draw(config.seed, j as u64) & 1 == 0;
            let mut point = start.to_vec();
            let (first, second) = if up { (h, -h) } else { (-h, h) };
            point[j] = if (min..=max).contains(&(start[j] + first)) {
                start[j] + first
            } else {
                start[j] + second
            };
            simplex.push(point);
        }
        let n1 = simplex.len();
        Ok(NelderMead {
            bounds: bounds.to_vec(),
            config: config.clone(),
            simplex: simplex.clone(),
            values: vec![f64::INFINITY; n1],
            order: (0..n1).collect(),
            centroid: start.to_vec(),
            state: State::Initial(simplex),
            history: Vec::new(),
            iterations: 0,
        })
    }

    fn clamp(&self, x: Vec<f64>) -> Vec<f64> {
        x.into_iter()
            .zip(&self.bounds)
            .map(|(v, &(min, max))| v.clamp(min, max))
            .collect()
    }

    /// `x̄ + c·(x − x̄)`, projected onto the bounds.
    fn along(&self, x: &[f64], c: f64) -> Vec<f64> {
        let p = self
            .centroid
            .iter()
            .zip(x)
            .map(|(m, x)| m + c * (x - m))
            .collect();
        self.clamp(p)
    }

    fn worst(&self) -> usize {
        self.order[self.order.len() - 1]
    }

    fn record(
        &mut self,
        stage: Stage,
        slot: usize,
        coefficient: f64,
        point: &[f64],
        told: &Told,
    ) -> usize {
        let entry = search::entry(
            self.history.len(),
            stage,
            slot,
            Some(coefficient),
            point,
            told,
        );
        self.history.push(entry);
        self.history.len() - 1
    }

    fn reject(&mut self, index: usize) {
        if let Some(entry) = self.history.get_mut(index) {
            entry.accepted = false;
            entry.rejection.get_or_insert(Rejection::Superseded);
        }
    }

    /// Puts `point` in place of the worst vertex; one iteration done.
    fn accept(&mut self, point: Vec<f64>, value: f64) {
        let w = self.worst();
        self.simplex[w] = point;
        self.values[w] = value;
        self.iterations += 1;
        self.after_change();
    }

    fn tell_one(&mut self, told: Told) {
        let state = std::mem::replace(&mut self.state, State::Initial(Vec::new()));
        let w = self.worst();
        let value = told.value();
        let (rho, chi, gamma) = (
            self.config.reflection,
            self.config.expansion,
            self.config.contraction,
        );
        match state {
            State::Reflect(point) => {
                let index = self.record(Stage::ReflectWorst, w, rho, &point, &told);
                let n = self.order.len() - 1;
                let (f1, fn_, fw) = (
                    self.values[self.order[0]],
                    self.values[self.order[n - 1]],
                    self.values[w],
                );
                let reflected = Reflected {
                    point,
                    value,
                    index,
                };
                if f1 <= value && value < fn_ {
                    self.accept(reflected.point, value);
                } else if value < f1 {
                    let xe = self.along(&reflected.point, chi);
                    self.state = State::Expand(reflected, xe);
                } else {
                    self.reject(index);
                    let inside = value >= fw;
                    let point = if inside {
                        self.along(&self.simplex[w].clone(), gamma)
                    } else {
                        self.along(&reflected.point, gamma)
                    };
                    self.state = State::Contract {
                        reflected,
                        point,
                        inside,
                    };
                }
            }
            State::Expand(reflected, point) => {
                let index = self.record(Stage::Expand, w, chi, &point, &told);
                if value < reflected.value {
                    self.reject(reflected.index);
                    self.accept(point, value);
                } else {
                    self.reject(index);
                    self.accept(reflected.point, reflected.value);
                }
            }
            State::Contract {
                reflected,
                point,
                inside,
            } => {
                let stage = if inside {
                    Stage::ContractInside
                } else {
                    Stage::ContractOutside
                };
                let index = self.record(stage, w, gamma, &point, &told);
                let good = if inside {
                    value < self.values[w]
                } else {
                    value <= reflected.value
                };
                if good {
                    self.accept(point, value);
                } else {
                    self.reject(index);
                    let best = self.order[0];
                    let x1 = self.simplex[best].clone();
                    let shrunk = self
                        .order
                        .iter()
                        .skip(1)
                        .map(|&i| {
                            let p = x1
                                .iter()
                                .zip(&self.simplex[i])
                                .map(|(b, x)| b + self.config.shrink * (x - b))
                                .collect();
                            self.clamp(p)
                        })
                        .collect();
                    self.state = State::Shrink(shrunk);
                }
            }
            other => self.state = other,
        }
    }

    /// Converged, out of evaluations, or the next reflection.
    fn after_change(&mut self) {
        let mut order: Vec<usize> = (0..self.simplex.len()).collect();
        order.sort_by(|&a, &b| self.values[a].total_cmp(&self.values[b]));
        self.order = order;
        if self.values.iter().all(|v| v.is_finite()) && spread(&self.values) <= self.config.beta {
            return self.finish(Termination::Converged);
        }
        // A trial may need a second point (expansion, contraction) and a shrink n: stop when
        // the next step cannot be told within the limit.
        if self.history.len() >= self.config.max_evaluations {
            return self.finish(Termination::EvaluationLimit);
        }
        let w = self.worst();
        self.centroid = centroid(&self.simplex, |i| i != w);
        let point = self.along(&self.simplex[w].clone(), -self.config.reflection);
        self.state = State::Reflect(point);
    }

    fn finish(&mut self, termination: Termination) {
        self.state = State::Done(outcome_of(
            termination,
            &self.simplex,
            &self.values,
            self.iterations,
            self.history.len(),
        ));
    }
}

impl Search for NelderMead {
    fn method(&self) -> &'static str {
        "nelder-mead"
    }

    fn ask(&self) -> Ask {
        match &self.state {
            State::Initial(points) | State::Shrink(points) => Ask::Evaluate(points.clone()),
            State::Reflect(point) | State::Expand(_, point) | State::Contract { point, .. } => {
                Ask::Evaluate(vec![point.clone()])
            }
            State::Done(outcome) => Ask::Done(outcome.clone()),
        }
    }

    fn tell(&mut self, results: Vec<Evaluation>) -> Result<(), SearchError> {
        let asked = match &self.state {
            State::Initial(points) | State::Shrink(points) => points.len(),
            State::Done(_) => return Err(SearchError::NotAsked),
            _ => 1,
        };
        search::check_count(asked, results.len())?;
        let results: Vec<Told> = results.into_iter().map(Told::from).collect();
        if let (State::Initial(_), Some(error)) =
            (&self.state, results.first().and_then(Told::start_error))
        {
            return Err(error);
        }
        match std::mem::replace(&mut self.state, State::Initial(Vec::new())) {
            State::Initial(points) => {
                for (slot, (point, told)) in points.into_iter().zip(results).enumerate() {
                    let stage = if slot == 0 {
                        Stage::Start
                    } else {
                        Stage::Initial
                    };
                    let mut entry =
                        search::entry(self.history.len(), stage, slot, None, &point, &told);
                    entry.accepted = true;
                    self.values[slot] = told.value();
                    self.simplex[slot] = point;
                    self.history.push(entry);
                }
                self.after_change();
            }
            State::Shrink(points) => {
                let slots: Vec<usize> = self.order.iter().skip(1).copied().collect();
                let shrink = self.config.shrink;
                for ((slot, point), told) in slots.into_iter().zip(points).zip(results) {
                    let index = self.record(Stage::Shrink, slot, shrink, &point, &told);
                    self.history[index].accepted = true;
                    self.values[slot] = told.value();
                    self.simplex[slot] = point;
                }
                self.iterations += 1;
                self.after_change();
            }
            State::Done(outcome) => self.state = State::Done(outcome),
            state => {
                self.state = state;
                if let Some(told) = results.into_iter().next() {
                    self.tell_one(told);
                }
            }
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

/// Checks the coefficients.
fn validate(config: &NelderMeadConfig, n: usize) -> Result<(), SearchError> {
    let invalid = |field, value, requirement| {
        Err(SearchError::InvalidConfig {
            field,
            value,
            requirement,
        })
    };
    if !(config.step > 0.0 && config.step <= 0.5) {
        return invalid("step", config.step, "must be above 0 and at most 0.5");
    }
    if !(config.reflection.is_finite() && config.reflection > 0.0) {
        return invalid(
            "reflection",
            config.reflection,
            "must be a finite number above 0",
        );
    }
    if !(config.expansion.is_finite()
        && config.expansion > 1.0
        && config.expansion > config.reflection)
    {
        return invalid(
            "expansion",
            config.expansion,
            "must be a finite number above 1 and above the reflection coefficient",
        );
    }
    if !(config.contraction > 0.0 && config.contraction < 1.0) {
        return invalid("contraction", config.contraction, "must be between 0 and 1");
    }
    if !(config.shrink > 0.0 && config.shrink < 1.0) {
        return invalid("shrink", config.shrink, "must be between 0 and 1");
    }
    if !config.beta.is_finite() || config.beta < 0.0 {
        return invalid("beta", config.beta, "must be a finite number, at least 0");
    }
    #[allow(clippy::cast_precision_loss)]
    if config.max_evaluations < n + 1 {
        return invalid(
            "max_evaluations",
            config.max_evaluations as f64,
            "must be at least n + 1",
        );
    }
    Ok(())
}
