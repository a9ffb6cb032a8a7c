//! Golden-section search for one parameter after a coarse scan over its range (Dransfield
//! §9.4.2: Young's single-parameter optimiser in MIMIC; "initial error function evaluations at
//! fixed interval over the range of the chosen optimization parameter can reveal the region in
//! which the true minimum exists").
//!
//! # The method as implemented
//!
//! 1. **Scan**: the feasible start point and [`GoldenSectionConfig::scan_points`] points
//!    evenly spaced over `[min, max]`, both ends included, asked for as one batch (they may run
//!    in parallel). A failed or infeasible point takes the value `+∞`.
//! 2. **Bracket**: with the scanned points in order of `x`, the lowest value's neighbours
//!    `[x_{k−1}, x_{k+1}]` bracket the minimum (at an end of the range, `[x₀, x₁]` or
//!    `[x_{m−2}, x_{m−1}]`: the non-modal case of Fig. 9.2c, whose minimum is the bound itself).
//! 3. **Golden section**: the interior points `c = b − (b − a)/φ`, `d = a + (b − a)/φ`
//!    (φ the golden ratio) are asked for together; then, keeping the part of the bracket
//!    around the lower of the two, one new point per step reuses the other, the bracket
//!    shrinking by `1/φ ≈ 0.618` each time.
//! 4. **Convergence**: the bracket is at most [`GoldenSectionConfig::tolerance`] times the
//!    range. The best point is the lowest of every evaluation (the scan's ends included).
//!
//! [`Outcome::centroid`] is the final bracket's midpoint, [`Outcome::complex`] its two interior
//! points, [`Outcome::spread`] their values' difference and [`Outcome::reflections`] the number
//! of section steps. Deterministic: no seed.

use super::complex::{
    Ask, Evaluation, HistoryEntry, Outcome, SearchError, Stage, Termination, Told, Vertex,
    check_bounds,
};
use super::search::{self, Search};
use serde::{Deserialize, Serialize};

/// `1/φ`, the golden section.
const INV_PHI: f64 = 0.618_033_988_749_894_9;

/// The settings of the golden-section search. Plain serde data; missing fields take their
/// defaults and unknown fields are refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GoldenSectionConfig {
    /// Points of the coarse scan, both ends of the range included (default 11: every tenth
    /// of the range). At least 3.
    pub scan_points: usize,
    /// The bracket's final width as a fraction of the range (default 1E-6). Above 0, below 1.
    pub tolerance: f64,
    /// The most evaluations before [`Termination::EvaluationLimit`] (default 10 000; at least
    /// the scan's points plus one).
    pub max_evaluations: usize,
}

impl Default for GoldenSectionConfig {
    fn default() -> Self {
        GoldenSectionConfig {
            scan_points: 11,
            tolerance: 1e-6,
            max_evaluations: 10_000,
        }
    }
}

/// The bracket `[a, b]` with its interior points `c < d` and their values.
#[derive(Debug, Clone, Copy)]
struct Bracket {
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    fc: f64,
    fd: f64,
}

#[derive(Debug, Clone)]
enum State {
    Scan(Vec<f64>),
    /// Both interior points asked for.
    Both(Bracket),
    /// One new interior point asked for: `c` if `true`, else `d`.
    One(Bracket, bool),
    Done(Outcome),
}

/// A golden-section search, driven by ask–tell ([`Search`]). See the
/// [module documentation](self).
#[derive(Debug, Clone)]
pub struct GoldenSection {
    bounds: (f64, f64),
    config: GoldenSectionConfig,
    best: (f64, f64),
    state: State,
    history: Vec<HistoryEntry>,
    steps: usize,
}

impl GoldenSection {
    /// Starts a search over the one parameter bounded by `bounds` from the feasible point
    /// `start`. The first ask is the scan.
    ///
    /// # Errors
    ///
    /// [`SearchError::OneParameterOnly`] for other than one parameter; as
    /// [`Complex::new`](super::Complex::new) for the bounds and the start;
    /// [`SearchError::InvalidConfig`] for a setting out of its range.
    pub fn new(
        bounds: &[(f64, f64)],
        start: &[f64],
        config: &GoldenSectionConfig,
    ) -> Result<Self, SearchError> {
        if bounds.len() != 1 {
            return Err(SearchError::OneParameterOnly {
                method: "golden-section",
                n: bounds.len(),
            });
        }
        check_bounds(bounds, start)?;
        let invalid = |field, value, requirement| {
            Err(SearchError::InvalidConfig {
                field,
                value,
                requirement,
            })
        };
        #[allow(clippy::cast_precision_loss)]
        if config.scan_points < 3 {
            return invalid(
                "scan_points",
                config.scan_points as f64,
                "must be at least 3",
            );
        }
        if !(config.tolerance > 0.0 && config.tolerance < 1.0) {
            return invalid("tolerance", config.tolerance, "must be above 0 and below 1");
        }
        #[allow(clippy::cast_precision_loss)]
        if config.max_evaluations <= config.scan_points {
            return invalid(
                "max_evaluations",
                config.max_evaluations as f64,
                "must be above scan_points",
            );
        }
        let (min, max) = bounds[0];
        let m = config.scan_points - 1;
        let mut scan = vec![start[0]];
        #[allow(clippy::cast_precision_loss)]
        scan.extend((0..=m).map(|i| {
            if i == m {
                max
            } else {
                min + (max - min) * i as f64 / m as f64
            }
        }));
        Ok(GoldenSection {
            bounds: (min, max),
            config: config.clone(),
            best: (start[0], f64::INFINITY),
            state: State::Scan(scan),
            history: Vec::new(),
            steps: 0,
        })
    }

    fn record(&mut self, stage: Stage, slot: usize, x: f64, told: &Told) -> f64 {
        let mut entry = search::entry(self.history.len(), stage, slot, None, &[x], told);
        entry.accepted = matches!(told, Told::Value(_));
        self.history.push(entry);
        let v = told.value();
        if v < self.best.1 {
            self.best = (x, v);
        }
        v
    }

    fn tell_scan(&mut self, scan: Vec<f64>, results: Vec<Told>) {
        let mut points: Vec<(f64, f64)> = Vec::with_capacity(scan.len());
        for (slot, (x, told)) in scan.into_iter().zip(results).enumerate() {
            let stage = if slot == 0 { Stage::Start } else { Stage::Scan };
            let v = self.record(stage, slot, x, &told);
            points.push((x, v));
        }
        // In order of x; the start may repeat a grid point.
        points.sort_by(|p, q| p.0.total_cmp(&q.0));
        points.dedup_by(|p, q| p.0 == q.0);
        let k = points
            .iter()
            .enumerate()
            .fold(0, |k, (i, p)| if p.1 < points[k].1 { i } else { k });
        let last = points.len() - 1;
        let (a, b) = match k {
            0 => (points[0].0, points[1].0),
            k if k == last => (points[last - 1].0, points[last].0),
            k => (points[k - 1].0, points[k + 1].0),
        };
        let c = b - INV_PHI * (b - a);
        let d = a + INV_PHI * (b - a);
        self.next(State::Both(Bracket {
            a,
            b,
            c,
            d,
            fc: f64::NAN,
            fd: f64::NAN,
        }));
    }

    /// Narrows the bracket around the lower interior point and asks for the new one.
    fn section(&mut self, mut br: Bracket) {
        let (min, max) = self.bounds;
        if br.b - br.a <= self.config.tolerance * (max - min) {
            return self.finish(Termination::Converged, br);
        }
        self.steps += 1;
        if br.fc < br.fd {
            br.b = br.d;
            br.d = br.c;
            br.fd = br.fc;
            br.c = br.b - INV_PHI * (br.b - br.a);
            self.next(State::One(br, true));
        } else {
            br.a = br.c;
            br.c = br.d;
            br.fc = br.fd;
            br.d = br.a + INV_PHI * (br.b - br.a);
            self.next(State::One(br, false));
        }
    }

    fn next(&mut self, state: State) {
        let needed = if matches!(state, State::Both(_)) {
            2
        } else {
            1
        };
        if self.history.len() + needed > self.config.max_evaluations {
            let br = match state {
                State::Both(br) | State::One(br, _) => br,
                _ => return,
            };
            self.finish(Termination::EvaluationLimit, br);
        } else {
            self.state = state;
        }
    }

    fn finish(&mut self, termination: Termination, br: Bracket) {
        let vertex = |x: f64, v: f64| Vertex {
            point: vec![x],
            value: v.is_finite().then_some(v),
        };
        let spread = (br.fc - br.fd).abs();
        self.state = State::Done(Outcome {
            termination,
            best: vec![self.best.0],
            best_value: self.best.1,
            centroid: vec![0.5 * (br.a + br.b)],
            spread: spread.is_finite().then_some(spread),
            reflections: self.steps,
            evaluations: self.history.len(),
            complex: vec![vertex(br.c, br.fc), vertex(br.d, br.fd)],
        });
    }
}

impl Search for GoldenSection {
    fn method(&self) -> &'static str {
        "golden-section"
    }

    fn ask(&self) -> Ask {
        match &self.state {
            State::Scan(scan) => Ask::Evaluate(scan.iter().map(|&x| vec![x]).collect()),
            State::Both(br) => Ask::Evaluate(vec![vec![br.c], vec![br.d]]),
            State::One(br, true) => Ask::Evaluate(vec![vec![br.c]]),
            State::One(br, false) => Ask::Evaluate(vec![vec![br.d]]),
            State::Done(outcome) => Ask::Done(outcome.clone()),
        }
    }

    fn tell(&mut self, results: Vec<Evaluation>) -> Result<(), SearchError> {
        let asked = match &self.state {
            State::Scan(scan) => scan.len(),
            State::Both(_) => 2,
            State::One(..) => 1,
            State::Done(_) => return Err(SearchError::NotAsked),
        };
        search::check_count(asked, results.len())?;
        let results: Vec<Told> = results.into_iter().map(Told::from).collect();
        if let (State::Scan(_), Some(error)) =
            (&self.state, results.first().and_then(Told::start_error))
        {
            return Err(error);
        }
        match std::mem::replace(&mut self.state, State::Scan(Vec::new())) {
            State::Scan(scan) => self.tell_scan(scan, results),
            State::Both(mut br) => {
                let mut told = results.into_iter();
                if let (Some(tc), Some(td)) = (told.next(), told.next()) {
                    br.fc = self.record(Stage::Section, 0, br.c, &tc);
                    br.fd = self.record(Stage::Section, 1, br.d, &td);
                }
                self.section(br);
            }
            State::One(mut br, new_c) => {
                if let Some(t) = results.into_iter().next() {
                    if new_c {
                        br.fc = self.record(Stage::Section, 0, br.c, &t);
                    } else {
                        br.fd = self.record(Stage::Section, 1, br.d, &t);
                    }
                }
                self.section(br);
            }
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
