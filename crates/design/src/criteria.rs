//! The integral error criteria of Dransfield Ch. 9 (§9.3, Table 9.1) and the desired responses
//! they compare a predicted response with.
//!
//! The book's requirement 5 (§9.2) compares the desired response `X1(t)` with the predicted
//! response `X2(t)` through the error `E(t) = X1(t) − X2(t)` (desired minus predicted), and
//! requirement 6 judges `E` by one number, an integral over `[0, ts]` where `ts`, the
//! simulation time, is "chosen greater than the settling time of the model response". The
//! seven integrals of Table 9.1 are the [`Criterion`] variants; [`criterion_value`] evaluates
//! one on a run's output grid against a [`DesiredResponse`].
//!
//! # Why post-quadrature on the output grid
//!
//! The criteria are integrated **after** the run, on the simulation's output grid, rather than
//! as extra quadrature states (`dJ/dt = t·|E|`) inside the solve:
//!
//! - the compiled model does not change, so one compiled [`Simulator`](crate::Simulator)
//!   serves every criterion and every desired response;
//! - any criterion, against any desired response, can be evaluated afterwards on the same run
//!   (a sweep can report several);
//! - the output grid is the solver's dense output (4th-order interpolation between its steps),
//!   so the samples are as accurate as the solve itself, however coarse its steps.
//!
//! The cost is a quadrature error of order `h²` in the output spacing `h` for a smooth `E`
//! (see [`criterion_value`]), which the tests quantify: the caller chooses a grid fine
//! enough (more output points cost no extra steps).
//!
//! A desired response given as an expression of `t` is not parsed here: the caller samples it
//! into a [`DesiredResponse::Table`].

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// The desired response `X1(t)` of Dransfield §9.2 (requirement 2: "specification of the
/// response desired"), in the predicted response's unit, with `t` in seconds. Plain serde data;
/// [`DesiredResponse::validate`] checks it (and [`criterion_value`] does so before using it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesiredResponse {
    /// A step, the book's usual case (Fig. 9.5c): `X1(t) = initial` for `t < at`,
    /// `X1(t) = final_value` for `t ≥ at`. A unit step at the input's application is
    /// `Step { initial: 0, final_value: 1, at: 0 }`.
    Step {
        /// The value before the step.
        initial: f64,
        /// The value from the step on.
        final_value: f64,
        /// The step's time, in seconds.
        at: f64,
    },
    /// Points `(t [s], X1)`, linear between them and constant beyond the ends; at least one
    /// point, times strictly increasing. An expression of `t` is sampled into this by the
    /// caller.
    Table(Vec<(f64, f64)>),
    /// A tolerance band (not in the book, which uses a single curve; §9.2 notes it as the
    /// natural extension): edges `lower` and `upper`, each a table as in
    /// [`Table`](Self::Table), with `lower ≤ upper` everywhere. The error is `0` inside the
    /// band and, outside it, the signed distance to the violated edge, still desired minus
    /// predicted: `E = lower(t) − X2(t) > 0` below the band, `E = upper(t) − X2(t) < 0` above
    /// it. So IAE scores the area outside the band.
    Envelope {
        /// The lower edge, `(t [s], value)` points.
        lower: Vec<(f64, f64)>,
        /// The upper edge, `(t [s], value)` points.
        upper: Vec<(f64, f64)>,
    },
    /// Samples read by the caller (e.g. a CSV column, [`DesiredResponse::from_csv_text`]):
    /// `X1(times[i]) = values[i]`, linear between them, constant beyond the ends. Times in
    /// seconds, strictly increasing, one value per time.
    Samples {
        /// The sample times, in seconds.
        times: Vec<f64>,
        /// The desired values, one per time.
        values: Vec<f64>,
    },
}

/// Why a desired response, a criterion or an evaluation is unusable. Each variant names the
/// index, the name or the values at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CriteriaError {
    /// A criterion name is not one of Table 9.1's seven.
    #[error(
        "unknown error criterion `{name}`: expected one of ISE, ItSE, IStSE, IAE, ItAE, \
         IXSE(K), IMXSE(K) (K in 1/s)"
    )]
    UnknownCriterion {
        /// The name given.
        name: String,
    },
    /// IXSE or IMXSE without a usable constant `K`.
    #[error("criterion `{name}`: {problem}")]
    BadConstant {
        /// The text given.
        name: String,
        /// What is wrong with its `K`.
        problem: String,
    },
    /// Times and values have different lengths.
    #[error("{what}: {times} times but {values} values")]
    LengthMismatch {
        /// `response` or `desired samples`.
        what: &'static str,
        /// The number of times.
        times: usize,
        /// The number of values.
        values: usize,
    },
    /// Too few samples or points.
    #[error("{what} needs at least {needed} samples, not {len}")]
    TooFewSamples {
        /// `response`, `desired table`…
        what: &'static str,
        /// The minimum.
        needed: usize,
        /// The number given.
        len: usize,
    },
    /// A time or value is NaN or infinite.
    #[error("{what} at index {index} is {value}, not a finite number")]
    NotFinite {
        /// What the number is (`response time`, `response value`, `desired table time`…).
        what: &'static str,
        /// Its index.
        index: usize,
        /// The number found.
        value: f64,
    },
    /// A time is not greater than the one before it.
    #[error(
        "{what}: time at index {index} ({time} s) is not after the previous one \
         ({previous} s): times must increase strictly"
    )]
    TimesNotIncreasing {
        /// `response`, `desired table`, `lower edge`…
        what: &'static str,
        /// The index of the later time.
        index: usize,
        /// The time at `index − 1`, in seconds.
        previous: f64,
        /// The time at `index`, in seconds.
        time: f64,
    },
    /// An envelope's lower edge is above its upper edge.
    #[error("envelope: lower edge {lower} is above upper edge {upper} at t = {time} s")]
    EnvelopeCrossed {
        /// The time, in seconds.
        time: f64,
        /// The lower edge's value there.
        lower: f64,
        /// The upper edge's value there.
        upper: f64,
    },
    /// `ts` is outside the response's time span.
    #[error(
        "the criterion's end time ts = {ts} s is outside the response's times \
         [{first} s, {last} s]"
    )]
    HorizonOutOfRange {
        /// The end time asked for, in seconds.
        ts: f64,
        /// The response's first time, in seconds.
        first: f64,
        /// The response's last time, in seconds.
        last: f64,
    },
    /// The integral overflowed (e.g. IXSE's `e^(2Kt)` over a long `ts`).
    #[error("{criterion} overflowed to {value} over [0, {ts} s]")]
    Overflow {
        /// The criterion, as displayed.
        criterion: String,
        /// The end time, in seconds.
        ts: f64,
        /// The value reached.
        value: f64,
    },
    /// CSV text for a desired response is unusable.
    #[error("desired-response CSV, line {line}: {problem}")]
    Csv {
        /// The 1-based line number.
        line: usize,
        /// What is wrong there.
        problem: String,
    },
}

impl DesiredResponse {
    /// A unit step at `t = 0`: `X1 = 1` for `t ≥ 0`.
    pub fn unit_step() -> Self {
        DesiredResponse::Step {
            initial: 0.0,
            final_value: 1.0,
            at: 0.0,
        }
    }

    /// Checks the response: finite numbers, tables non-empty with strictly increasing times,
    /// samples with one value per time, envelope edges with `lower ≤ upper` at every point of
    /// either edge.
    ///
    /// # Errors
    ///
    /// The first fault found, naming the index or the time.
    pub fn validate(&self) -> Result<(), CriteriaError> {
        match self {
            DesiredResponse::Step {
                initial,
                final_value,
                at,
            } => {
                for (what, v) in [
                    ("desired step initial value", *initial),
                    ("desired step final value", *final_value),
                    ("desired step time", *at),
                ] {
                    if !v.is_finite() {
                        return Err(CriteriaError::NotFinite {
                            what,
                            index: 0,
                            value: v,
                        });
                    }
                }
                Ok(())
            }
            DesiredResponse::Table(points) => check_points("desired table", points),
            DesiredResponse::Samples { times, values } => {
                if times.len() != values.len() {
                    return Err(CriteriaError::LengthMismatch {
                        what: "desired samples",
                        times: times.len(),
                        values: values.len(),
                    });
                }
                check_series("desired samples", times, values)
            }
            DesiredResponse::Envelope { lower, upper } => {
                check_points("envelope lower edge", lower)?;
                check_points("envelope upper edge", upper)?;
                for &(time, _) in lower.iter().chain(upper.iter()) {
                    let (lo, hi) = (table_at(lower, time), table_at(upper, time));
                    if lo > hi {
                        return Err(CriteriaError::EnvelopeCrossed {
                            time,
                            lower: lo,
                            upper: hi,
                        });
                    }
                }
                Ok(())
            }
        }
    }

    /// The band `[lower, upper]` the response should lie in at time `t` (seconds): both ends
    /// equal to `X1(t)` for a single curve, the edges for an envelope. A step takes its final
    /// value at `t = at`.
    pub fn bounds(&self, t: f64) -> (f64, f64) {
        match self {
            DesiredResponse::Step {
                initial,
                final_value,
                at,
            } => {
                let v = if t < *at { *initial } else { *final_value };
                (v, v)
            }
            DesiredResponse::Table(points) => {
                let v = table_at(points, t);
                (v, v)
            }
            DesiredResponse::Samples { times, values } => {
                let v = series_at(times, values, t);
                (v, v)
            }
            DesiredResponse::Envelope { lower, upper } => (table_at(lower, t), table_at(upper, t)),
        }
    }

    /// The error `E = X1 − X2` at time `t` (seconds) for a predicted value `x2`: desired
    /// minus predicted; for an envelope `0` inside the band, `lower − x2 > 0` below it and
    /// `upper − x2 < 0` above it.
    pub fn error(&self, t: f64, x2: f64) -> f64 {
        let (lo, hi) = self.bounds(t);
        if x2 < lo {
            lo - x2
        } else if x2 > hi {
            hi - x2
        } else {
            0.0
        }
    }

    /// Parses CSV text into [`Samples`](Self::Samples): a header whose first cell is the time
    /// (`t [s]`, as [`Simulation::to_csv`](crate::Simulation::to_csv) writes it), then rows of
    /// numbers; `column` names the desired column, either as its whole header cell (`Pc [Pa]`)
    /// or as the name before its ` [unit]` (`Pc`). Blank lines are skipped. This parses text
    /// only: the caller reads the file.
    ///
    /// # Errors
    ///
    /// [`CriteriaError::Csv`] for an empty text, a first header cell that is not a time
    /// (`t` or `t [s]`), a missing column (listing the columns there are), a short row or a
    /// bad number (naming the line and the cell); then the checks of
    /// [`validate`](Self::validate) on the samples.
    pub fn from_csv_text(text: &str, column: &str) -> Result<Self, CriteriaError> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((header_index, header)) = lines.next() else {
            return Err(CriteriaError::Csv {
                line: 1,
                problem: "no header: the text is empty".into(),
            });
        };
        let cells: Vec<&str> = header.split(',').map(str::trim).collect();
        let bare = |cell: &str| match cell.find(" [") {
            Some(i) if cell.ends_with(']') => cell[..i].trim().to_string(),
            _ => cell.to_string(),
        };
        let first = cells.first().copied().unwrap_or_default();
        if bare(first) != "t" {
            return Err(CriteriaError::Csv {
                line: header_index + 1,
                problem: format!("the first column must be the time `t [s]`, not `{first}`"),
            });
        }
        let Some(col) = cells
            .iter()
            .skip(1)
            .position(|c| *c == column || bare(c) == column)
            .map(|i| i + 1)
        else {
            return Err(CriteriaError::Csv {
                line: header_index + 1,
                problem: format!(
                    "no column `{column}` (columns: {})",
                    cells.get(1..).unwrap_or_default().join(", ")
                ),
            });
        };
        let mut times = Vec::new();
        let mut values = Vec::new();
        for (i, line) in lines {
            let row: Vec<&str> = line.split(',').map(str::trim).collect();
            let number = |j: usize, name: &str| -> Result<f64, CriteriaError> {
                let Some(cell) = row.get(j) else {
                    return Err(CriteriaError::Csv {
                        line: i + 1,
                        problem: format!(
                            "{} cells, no `{name}` cell (column {})",
                            row.len(),
                            j + 1
                        ),
                    });
                };
                cell.parse::<f64>().map_err(|_| CriteriaError::Csv {
                    line: i + 1,
                    problem: format!("`{cell}` in column `{name}` is not a number"),
                })
            };
            times.push(number(0, first)?);
            values.push(number(col, cells[col])?);
        }
        let samples = DesiredResponse::Samples { times, values };
        samples.validate()?;
        Ok(samples)
    }

    /// The times at which the band may change slope or jump (step time, table points), in
    /// increasing order, duplicates kept.
    fn breakpoints(&self) -> Vec<f64> {
        let mut out: Vec<f64> = match self {
            DesiredResponse::Step { at, .. } => vec![*at],
            DesiredResponse::Table(points) => points.iter().map(|p| p.0).collect(),
            DesiredResponse::Samples { times, .. } => times.clone(),
            DesiredResponse::Envelope { lower, upper } => {
                lower.iter().chain(upper.iter()).map(|p| p.0).collect()
            }
        };
        out.sort_by(f64::total_cmp);
        out
    }

    /// The band's edges at the ends of `[p, q]`, an interval with no breakpoint inside, on
    /// which both edges are linear: `(lower(p), lower(q), upper(p), upper(q))`, a step's value
    /// being the one inside the interval.
    fn linear_on(&self, p: f64, q: f64) -> [f64; 4] {
        match self {
            DesiredResponse::Step { .. } => {
                let (lo, hi) = self.bounds(0.5 * (p + q));
                [lo, lo, hi, hi]
            }
            _ => {
                let (lp, up) = self.bounds(p);
                let (lq, uq) = self.bounds(q);
                [lp, lq, up, uq]
            }
        }
    }
}

fn check_points(what: &'static str, points: &[(f64, f64)]) -> Result<(), CriteriaError> {
    if points.is_empty() {
        return Err(CriteriaError::TooFewSamples {
            what,
            needed: 1,
            len: 0,
        });
    }
    let mut previous = f64::NEG_INFINITY;
    for (index, &(t, v)) in points.iter().enumerate() {
        for value in [t, v] {
            if !value.is_finite() {
                return Err(CriteriaError::NotFinite { what, index, value });
            }
        }
        if t <= previous {
            return Err(CriteriaError::TimesNotIncreasing {
                what,
                index,
                previous,
                time: t,
            });
        }
        previous = t;
    }
    Ok(())
}

fn check_series(what: &'static str, times: &[f64], values: &[f64]) -> Result<(), CriteriaError> {
    if times.is_empty() {
        return Err(CriteriaError::TooFewSamples {
            what,
            needed: 1,
            len: 0,
        });
    }
    let mut previous = f64::NEG_INFINITY;
    for (index, (&t, &v)) in times.iter().zip(values).enumerate() {
        for value in [t, v] {
            if !value.is_finite() {
                return Err(CriteriaError::NotFinite { what, index, value });
            }
        }
        if t <= previous {
            return Err(CriteriaError::TimesNotIncreasing {
                what,
                index,
                previous,
                time: t,
            });
        }
        previous = t;
    }
    Ok(())
}

/// Linear interpolation in `(t, v)` points, constant beyond the ends (points validated).
fn table_at(points: &[(f64, f64)], t: f64) -> f64 {
    let i = points.partition_point(|p| p.0 <= t);
    match (i.checked_sub(1).and_then(|j| points.get(j)), points.get(i)) {
        (Some(&(t0, v0)), Some(&(t1, v1))) => lerp(t0, v0, t1, v1, t),
        (Some(&(_, v)), None) | (None, Some(&(_, v))) => v,
        (None, None) => f64::NAN,
    }
}

/// [`table_at`] for separate time and value slices.
fn series_at(times: &[f64], values: &[f64], t: f64) -> f64 {
    let i = times.partition_point(|&x| x <= t);
    let at = |j: usize| times.get(j).copied().zip(values.get(j).copied());
    match (i.checked_sub(1).and_then(at), at(i)) {
        (Some((t0, v0)), Some((t1, v1))) => lerp(t0, v0, t1, v1, t),
        (Some((_, v)), None) | (None, Some((_, v))) => v,
        (None, None) => f64::NAN,
    }
}

fn lerp(t0: f64, v0: f64, t1: f64, v1: f64, t: f64) -> f64 {
    if t1 == t0 {
        return v1;
    }
    let s = (t - t0) / (t1 - t0);
    v0 + s * (v1 - v0)
}

/// One of the seven integral error criteria of Dransfield Table 9.1 (§9.3), over `[0, ts]`
/// with `E = X1 − X2` (desired minus predicted) and `t` in seconds from the input's
/// application. Its [`Display`](fmt::Display) is the book's designation (`ItAE`, `IXSE(0.5)`),
/// which [`FromStr`] reads back (case-insensitively); serde uses the same text.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Criterion {
    /// ISE, "Integral of Square of Error": `∫₀^ts E·E dt`, in (unit)²·s.
    Ise,
    /// ItSE, time-weighted ISE: `∫₀^ts t·E·E dt`, in (unit)²·s².
    Itse,
    /// IStSE, time-squared-weighted ISE: `∫₀^ts t·t·E·E dt`, in (unit)²·s³.
    Istse,
    /// IAE, "Integral of Absolute value of Error": `∫₀^ts |E| dt`, in unit·s: the area between
    /// the curves (Fig. 9.1).
    Iae,
    /// ItAE (ITAE), time-weighted IAE: `∫₀^ts t·|E| dt`, in unit·s². **Adopted by the book**
    /// for its example (§9.5): hydraulic control systems "are stiff and are usually heavily
    /// loaded".
    Itae,
    /// IXSE, exponentially weighted ISE: `∫₀^ts e^(2Kt)·E·E dt`, in (unit)²·s; `K` is the
    /// book's "arbitrary constant used with IXSE and IMXSE", in 1/s, any finite value.
    Ixse {
        /// The constant `K`, in 1/s.
        k: f64,
    },
    /// IMXSE, modified exponentially weighted ISE: `∫₀^ts [1 − e^(−2Kt)]·E·E dt`, in
    /// (unit)²·s; `K` in 1/s, positive (the weight would otherwise be ≤ 0). The book's
    /// printed exponent reads "−2K" with the `t` lost (seed errata A22); `−2Kt` is the
    /// plausible reading implemented here.
    Imxse {
        /// The constant `K`, in 1/s.
        k: f64,
    },
}

impl Criterion {
    /// The seven designations, in Table 9.1's order.
    pub const NAMES: [&'static str; 7] = ["ISE", "ItSE", "IStSE", "IAE", "ItAE", "IXSE", "IMXSE"];

    /// The book's designation without `K` (`ItAE`, `IXSE`).
    pub fn name(&self) -> &'static str {
        match self {
            Criterion::Ise => "ISE",
            Criterion::Itse => "ItSE",
            Criterion::Istse => "IStSE",
            Criterion::Iae => "IAE",
            Criterion::Itae => "ItAE",
            Criterion::Ixse { .. } => "IXSE",
            Criterion::Imxse { .. } => "IMXSE",
        }
    }

    /// Checks `K`: finite for IXSE, finite and positive for IMXSE.
    ///
    /// # Errors
    ///
    /// [`CriteriaError::BadConstant`].
    pub fn validate(&self) -> Result<(), CriteriaError> {
        let bad = |problem: &str| {
            Err(CriteriaError::BadConstant {
                name: self.to_string(),
                problem: problem.to_string(),
            })
        };
        match *self {
            Criterion::Ixse { k } if !k.is_finite() => bad("K must be a finite number (1/s)"),
            Criterion::Imxse { k } if !(k.is_finite() && k > 0.0) => {
                bad("K must be a positive finite number (1/s)")
            }
            _ => Ok(()),
        }
    }

    /// The time weighting `w(t)` of the criterion (`1`, `t`, `t²`, `e^(2Kt)`,
    /// `1 − e^(−2Kt)`).
    fn weight(&self, t: f64) -> f64 {
        match *self {
            Criterion::Ise | Criterion::Iae => 1.0,
            Criterion::Itse | Criterion::Itae => t,
            Criterion::Istse => t * t,
            Criterion::Ixse { k } => (2.0 * k * t).exp(),
            Criterion::Imxse { k } => -(-2.0 * k * t).exp_m1(),
        }
    }

    /// Whether the integrand is `|E|` (else `E²`).
    fn absolute(&self) -> bool {
        matches!(self, Criterion::Iae | Criterion::Itae)
    }
}

impl fmt::Display for Criterion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Criterion::Ixse { k } | Criterion::Imxse { k } => write!(f, "{}({k})", self.name()),
            _ => f.write_str(self.name()),
        }
    }
}

impl FromStr for Criterion {
    type Err = CriteriaError;

    /// Reads `ISE`, `ItSE`, `IStSE`, `IAE`, `ItAE` (or `ITAE`), `IXSE(K)` or `IMXSE(K)`,
    /// case-insensitively, `K` in 1/s (`IXSE(0.5)`; `IXSE(K=0.5)` too).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let text = s.trim();
        let (head, arg) = match text.find('(') {
            Some(i) if text.ends_with(')') => (&text[..i], Some(&text[i + 1..text.len() - 1])),
            _ => (text, None),
        };
        let head = head.trim().to_ascii_uppercase();
        let simple = match head.as_str() {
            "ISE" => Some(Criterion::Ise),
            "ITSE" => Some(Criterion::Itse),
            "ISTSE" => Some(Criterion::Istse),
            "IAE" => Some(Criterion::Iae),
            "ITAE" => Some(Criterion::Itae),
            _ => None,
        };
        let unknown = || CriteriaError::UnknownCriterion {
            name: text.to_string(),
        };
        if let Some(c) = simple {
            return match arg {
                None => Ok(c),
                Some(_) => Err(CriteriaError::BadConstant {
                    name: text.to_string(),
                    problem: format!("{} takes no constant K", c.name()),
                }),
            };
        }
        if head != "IXSE" && head != "IMXSE" {
            return Err(unknown());
        }
        let Some(arg) = arg else {
            return Err(CriteriaError::BadConstant {
                name: text.to_string(),
                problem: format!("{head} needs its constant K in 1/s, e.g. {head}(0.5)"),
            });
        };
        let arg = arg.trim();
        let arg = arg
            .strip_prefix("K=")
            .or_else(|| arg.strip_prefix("k="))
            .unwrap_or(arg)
            .trim();
        let k: f64 = arg.parse().map_err(|_| CriteriaError::BadConstant {
            name: text.to_string(),
            problem: format!("K = `{arg}` is not a number"),
        })?;
        let c = if head == "IXSE" {
            Criterion::Ixse { k }
        } else {
            Criterion::Imxse { k }
        };
        c.validate()?;
        Ok(c)
    }
}

impl TryFrom<String> for Criterion {
    type Error = CriteriaError;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<Criterion> for String {
    fn from(c: Criterion) -> String {
        c.to_string()
    }
}

/// 3-point Gauss–Legendre nodes on `[−1, 1]` and their weights: exact for polynomials of
/// degree ≤ 5.
const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// The value of `criterion` for the predicted response `x2` sampled at `times` (seconds), the
/// simulation's output grid, against `desired`, over `[t₀, ts]` with `t₀ = times[0]` (0 for a
/// [`Simulator`](crate::Simulator) run, the input's application: Table 9.1's lower limit) and
/// `t` in the weights the absolute time.
///
/// # Method and accuracy
///
/// `X2` is taken linear between the samples and `X1` (or the band's edges) exactly, so on
/// each output interval, split at the desired response's breakpoints (a step's time, table
/// points), `E` is linear. Each such piece is split again where `E` crosses zero (the zero
/// located by linear interpolation; for an envelope, also where `X2` crosses an edge), so
/// `|E|` is linear on every sub-piece, and each sub-piece is integrated by 3-point
/// Gauss–Legendre, exact to degree 5. Hence:
///
/// - for a piecewise-linear `E` (linear `X2` between samples against a step or table), ISE,
///   ItSE, IStSE, IAE and ItAE are **exact** (to rounding), kinks of `|E|` included; IXSE and
///   IMXSE are exact to `O(h⁶)` in their exponential weight;
/// - for a smooth `E` the error is that of the linear interpolation of `X2`: `O(h²)` in the
///   output spacing `h`, bounded by `(h²/8)·max|E''|·∫ w·(|E|+|E_lin|) dt` (for an
///   exponentially decaying `E = e^(−t/τ)`, a relative error below `(h/τ)²/4·e^(2h/τ)` for
///   the squared criteria and `(h/τ)²/8·e^(h/τ)` for IAE and ItAE).
///
/// So the caller chooses an output grid fine enough for the accuracy wanted: the samples come
/// from the solver's dense output, so more points cost interpolation, not steps.
///
/// # Example
///
/// ```
/// use design::{Criterion, DesiredResponse, criterion_value};
/// // A response overshooting a unit step: E = 1, −1, 1 at t = 0, 1, 2 s, crossing zero at
/// // 0.5 s and 1.5 s; the kinks are located, so IAE is the four triangles' area exactly.
/// let times = [0.0, 1.0, 2.0];
/// let x2 = [0.0, 2.0, 0.0];
/// let step = DesiredResponse::unit_step();
/// let iae = criterion_value(Criterion::Iae, &step, &times, &x2, 2.0)?;
/// assert!((iae - 1.0).abs() < 1e-14);
/// let itae = criterion_value("ItAE".parse()?, &step, &times, &x2, 2.0)?;
/// assert!((itae - 1.0).abs() < 1e-14); // ∫ t·|E| dt, in unit·s²
/// # Ok::<(), design::CriteriaError>(())
/// ```
///
/// # Errors
///
/// [`CriteriaError`]: the criterion's `K` or the desired response invalid; `times` and `x2`
/// of different lengths; fewer than 2 samples; a time or value not finite (with its index);
/// times not strictly increasing; `ts` outside `[times[0], times[last]]` (naming both ends);
/// the integral overflowing.
pub fn criterion_value(
    criterion: Criterion,
    desired: &DesiredResponse,
    times: &[f64],
    x2: &[f64],
    ts: f64,
) -> Result<f64, CriteriaError> {
    criterion.validate()?;
    desired.validate()?;
    if times.len() != x2.len() {
        return Err(CriteriaError::LengthMismatch {
            what: "response",
            times: times.len(),
            values: x2.len(),
        });
    }
    if times.len() < 2 {
        return Err(CriteriaError::TooFewSamples {
            what: "response",
            needed: 2,
            len: times.len(),
        });
    }
    let mut previous = f64::NEG_INFINITY;
    for (index, (&t, &v)) in times.iter().zip(x2).enumerate() {
        if !t.is_finite() {
            return Err(CriteriaError::NotFinite {
                what: "response time",
                index,
                value: t,
            });
        }
        if !v.is_finite() {
            return Err(CriteriaError::NotFinite {
                what: "response value",
                index,
                value: v,
            });
        }
        if t <= previous {
            return Err(CriteriaError::TimesNotIncreasing {
                what: "response",
                index,
                previous,
                time: t,
            });
        }
        previous = t;
    }
    let first = times[0];
    let last = times[times.len() - 1];
    if !(ts >= first && ts <= last) {
        return Err(CriteriaError::HorizonOutOfRange { ts, first, last });
    }
    let breaks = desired.breakpoints();
    let mut next_break = 0;
    let mut total = 0.0;
    for (t, x) in times.windows(2).zip(x2.windows(2)) {
        let (a, b) = (t[0], t[1].min(ts));
        if a >= ts {
            break;
        }
        let (xa, xb) = (x[0], lerp(t[0], x[0], t[1], x[1], b));
        let mut p = a;
        while next_break < breaks.len() && breaks[next_break] <= a {
            next_break += 1;
        }
        loop {
            let q = match breaks.get(next_break) {
                Some(&br) if br < b => {
                    next_break += 1;
                    br
                }
                _ => b,
            };
            if q > p {
                let xp = lerp(a, xa, b, xb, p);
                let xq = lerp(a, xa, b, xb, q);
                total += piece(criterion, desired, p, q, xp, xq);
            }
            p = q;
            if q >= b {
                break;
            }
        }
    }
    if !total.is_finite() {
        return Err(CriteriaError::Overflow {
            criterion: criterion.to_string(),
            ts,
            value: total,
        });
    }
    Ok(total)
}

/// The integral over `[p, q]`, on which the band's edges and `X2` are linear (`X2(p) = xp`,
/// `X2(q) = xq`).
fn piece(criterion: Criterion, desired: &DesiredResponse, p: f64, q: f64, xp: f64, xq: f64) -> f64 {
    let [lp, lq, up, uq] = desired.linear_on(p, q);
    // Distances to the edges, desired minus predicted: E = dl where dl > 0 (below the band),
    // E = du where du < 0 (above it), 0 between; both linear on [p, q].
    let (dlp, dlq) = (lp - xp, lq - xq);
    let (dup, duq) = (up - xp, uq - xq);
    let h = q - p;
    let mut cuts = [0.0, 1.0, 1.0, 1.0];
    let mut n = 1;
    for (f0, f1) in [(dlp, dlq), (dup, duq)] {
        if (f0 < 0.0 && f1 > 0.0) || (f0 > 0.0 && f1 < 0.0) {
            let s = f0 / (f0 - f1);
            if s > 0.0 && s < 1.0 {
                cuts[n] = s;
                n += 1;
            }
        }
    }
    cuts[n] = 1.0;
    cuts[..=n].sort_by(f64::total_cmp);
    let mut sum = 0.0;
    for w in cuts[..=n].windows(2) {
        let (s0, s1) = (w[0], w[1]);
        if s1 <= s0 {
            continue;
        }
        // Which regime this sub-piece is in, decided at its midpoint; E is linear on it.
        let sm = 0.5 * (s0 + s1);
        let dl_m = dlp + sm * (dlq - dlp);
        let du_m = dup + sm * (duq - dup);
        let linear = |s: f64| {
            if dl_m > 0.0 {
                dlp + s * (dlq - dlp)
            } else if du_m < 0.0 {
                dup + s * (duq - dup)
            } else {
                0.0
            }
        };
        let (e0, e1) = (linear(s0), linear(s1));
        if e0 == 0.0 && e1 == 0.0 {
            continue;
        }
        let half = 0.5 * (s1 - s0);
        let mid = 0.5 * (s0 + s1);
        for (node, weight) in GAUSS3 {
            let s = mid + half * node;
            let e = e0 + (s - s0) / (s1 - s0) * (e1 - e0);
            let g = if criterion.absolute() { e.abs() } else { e * e };
            sum += weight * half * criterion.weight(p + s * h) * g;
        }
    }
    sum * h
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [Criterion; 7] = [
        Criterion::Ise,
        Criterion::Itse,
        Criterion::Istse,
        Criterion::Iae,
        Criterion::Itae,
        Criterion::Ixse { k: 0.4 },
        Criterion::Imxse { k: 2.0 },
    ];

    /// The closed forms over [0, ∞) of the criteria of E = e^(−t/τ) (the tail beyond
    /// ts = 30τ is below e^(−48)).
    fn lag_closed_form(c: Criterion, tau: f64) -> f64 {
        match c {
            Criterion::Ise => tau / 2.0,
            Criterion::Itse => tau * tau / 4.0,
            Criterion::Istse => tau.powi(3) / 4.0,
            Criterion::Iae => tau,
            Criterion::Itae => tau * tau,
            // ∫ e^(2Kt)·e^(−2t/τ) dt = 1/(2/τ − 2K).
            Criterion::Ixse { k } => 1.0 / (2.0 / tau - 2.0 * k),
            // ∫ [1 − e^(−2Kt)]·e^(−2t/τ) dt = τ/2 − 1/(2/τ + 2K).
            Criterion::Imxse { k } => tau / 2.0 - 1.0 / (2.0 / tau + 2.0 * k),
        }
    }

    fn grid(ts: f64, n: usize) -> Vec<f64> {
        (0..=n).map(|i| ts * i as f64 / n as f64).collect()
    }

    fn lag(times: &[f64], tau: f64) -> Vec<f64> {
        times.iter().map(|t| 1.0 - (-t / tau).exp()).collect()
    }

    #[test]
    fn first_order_lag_matches_closed_forms_to_the_grid_bound() {
        let tau = 0.5;
        let ts = 30.0 * tau;
        for n in [750, 1500, 3000] {
            let times = grid(ts, n);
            let h = ts / n as f64;
            let x2 = lag(&times, tau);
            let r = h / tau;
            for c in ALL {
                let exact = lag_closed_form(c, tau);
                let got =
                    criterion_value(c, &DesiredResponse::unit_step(), &times, &x2, ts).unwrap();
                // The linear-interpolation bound of `criterion_value`'s docs.
                let rel = if c.absolute() {
                    r * r / 8.0 * r.exp()
                } else {
                    r * r / 4.0 * (2.0 * r).exp()
                };
                let tol = rel * exact + 1e-13;
                assert!(
                    (got - exact).abs() <= tol,
                    "{c} with h = {h}: {got} vs {exact} (tolerance {tol})"
                );
            }
        }
    }

    #[test]
    fn ise_error_is_second_order_with_the_predicted_constant() {
        // Leading error of ISE for E = e^(−t/τ) with X2 linear between samples:
        // ∫ 2E·(E_lin − E) dt ≈ (h²/6)∫ E·E'' dt = h²/(12τ).
        let tau = 0.5;
        let ts = 30.0 * tau;
        let err = |n: usize| {
            let times = grid(ts, n);
            let x2 = lag(&times, tau);
            criterion_value(
                Criterion::Ise,
                &DesiredResponse::unit_step(),
                &times,
                &x2,
                ts,
            )
            .unwrap()
                - tau / 2.0
        };
        let (coarse, fine) = (err(750), err(1500));
        let h = ts / 750.0;
        let predicted = h * h / (12.0 * tau);
        assert!(
            (coarse / predicted - 1.0).abs() < 0.02,
            "{coarse} vs {predicted}"
        );
        let order = (coarse / fine).log2();
        assert!((order - 2.0).abs() < 0.02, "order {order}");
    }

    #[test]
    fn piecewise_linear_error_with_kinks_is_exact() {
        // E = 1, −1, 1 at t = 0, 1, 2: zero crossings at t = 0.5 and 1.5.
        let times = [0.0, 1.0, 2.0];
        let x2 = [0.0, 2.0, 0.0];
        let d = DesiredResponse::unit_step();
        let v = |c| criterion_value(c, &d, &times, &x2, 2.0).unwrap();
        // Four triangles of base 0.5 and height 1.
        assert!((v(Criterion::Iae) - 1.0).abs() < 1e-14);
        // ∫ t|E|: 1/24 + 5/24 on [0, 1], 7/24 + 11/24 on [1, 2].
        assert!((v(Criterion::Itae) - 1.0).abs() < 1e-14);
        // ∫ E² of a linear E over [a, b]: (b − a)(e0² + e0·e1 + e1²)/3 = 1/3 per interval.
        assert!((v(Criterion::Ise) - 2.0 / 3.0).abs() < 1e-14);
        // ∫ t·E² = ∫₀¹ t(1−2t)² + ∫₁² t(2t−3)² = 1/6 + 1/2.
        assert!((v(Criterion::Itse) - 2.0 / 3.0).abs() < 1e-14);
        // ∫ t²·E² = ∫₀¹ t²(1−2t)² + ∫₁² t²(2t−3)² = 2/15 + 4/5.
        assert!((v(Criterion::Istse) - 14.0 / 15.0).abs() < 1e-14);
    }

    #[test]
    fn crossing_response_matches_a_fine_brute_force_reference() {
        // E = e^(−t)·cos(3t) changes sign every π/3 s.
        let e = |t: f64| (-t).exp() * (3.0 * t).cos();
        let ts = 10.0;
        let n = 1000;
        let times = grid(ts, n);
        let x2: Vec<f64> = times.iter().map(|&t| 1.0 - e(t)).collect();
        let h = ts / n as f64;
        for c in [Criterion::Iae, Criterion::Itae, Criterion::Ise] {
            let fine = 2_000_000;
            let hf = ts / fine as f64;
            let reference: f64 = (0..fine)
                .map(|i| {
                    let t = (i as f64 + 0.5) * hf;
                    let g = if c.absolute() {
                        e(t).abs()
                    } else {
                        e(t) * e(t)
                    };
                    c.weight(t) * g * hf
                })
                .sum();
            let got = criterion_value(c, &DesiredResponse::unit_step(), &times, &x2, ts).unwrap();
            // |E''| ≤ 10·e^(−t), ∫ w·e^(−t) ≤ 1 (w = 1 or t), so the bound is (h²/8)·10·e^h,
            // doubled for E².
            let tol = h * h / 8.0 * 10.0 * h.exp() * 2.0;
            assert!(
                (got - reference).abs() < tol,
                "{c}: {got} vs {reference} ({tol})"
            );
        }
    }

    #[test]
    fn envelope_scores_zero_inside_and_the_area_outside() {
        let band = DesiredResponse::Envelope {
            lower: vec![(0.0, 0.9)],
            upper: vec![(0.0, 1.1)],
        };
        let times = [0.0, 1.0, 2.0, 3.0];
        let inside = [1.0, 0.95, 1.08, 1.0];
        for c in ALL {
            assert_eq!(
                criterion_value(c, &band, &times, &inside, 3.0).unwrap(),
                0.0
            );
        }
        // Above the band between t = 4/3 and 8/3: a triangle of base 4/3 and height 0.2.
        let above = [1.0, 1.0, 1.3, 1.0];
        let iae = criterion_value(Criterion::Iae, &band, &times, &above, 3.0).unwrap();
        assert!((iae - 0.5 * 4.0 / 3.0 * 0.2).abs() < 1e-14, "{iae}");
        let ise = criterion_value(Criterion::Ise, &band, &times, &above, 3.0).unwrap();
        assert!((ise - 4.0 / 3.0 * 0.04 / 3.0).abs() < 1e-14, "{ise}");
        // Below it by the same triangle, against a sloping band: lower = 0.9 + 0.1·t.
        let sloping = DesiredResponse::Envelope {
            lower: vec![(0.0, 0.9), (3.0, 1.2)],
            upper: vec![(0.0, 1.1), (3.0, 1.4)],
        };
        let below = [1.0, 1.0, 0.8, 1.2];
        // E = lower − X2 = 0.9 + 0.1t − X2: at t = 1: 0, t = 2: 0.3, t = 3: 0. A triangle
        // of base 2 and height 0.3.
        let iae = criterion_value(Criterion::Iae, &sloping, &times, &below, 3.0).unwrap();
        assert!((iae - 0.3).abs() < 1e-14, "{iae}");
        assert_eq!(sloping.bounds(1.5), (1.05, 1.25));
    }

    #[test]
    fn error_is_desired_minus_predicted() {
        let step = DesiredResponse::unit_step();
        assert_eq!(step.error(1.0, 0.25), 0.75);
        assert_eq!(step.error(1.0, 1.5), -0.5);
        let band = DesiredResponse::Envelope {
            lower: vec![(0.0, 0.9)],
            upper: vec![(0.0, 1.1)],
        };
        assert!((band.error(0.0, 0.8) - 0.1).abs() < 1e-15);
        assert_eq!(band.error(0.0, 1.0), 0.0);
        assert!((band.error(0.0, 1.3) + 0.2).abs() < 1e-15);
    }

    #[test]
    fn samples_and_tables_with_points_inside_output_intervals_agree() {
        // A desired curve sampled finer than the response: its points fall inside the
        // response's intervals, where X1 keeps its kinks.
        let knots: Vec<(f64, f64)> = (0..=40)
            .map(|i| {
                let t = 0.05 * i as f64;
                (t, (3.0 * t).sin())
            })
            .collect();
        let table = DesiredResponse::Table(knots.clone());
        let samples = DesiredResponse::Samples {
            times: knots.iter().map(|p| p.0).collect(),
            values: knots.iter().map(|p| p.1).collect(),
        };
        let times = [0.0, 0.7, 1.3, 2.0];
        let x2 = [0.0, 0.5, 0.2, -0.3];
        for c in ALL {
            let a = criterion_value(c, &table, &times, &x2, 2.0).unwrap();
            let b = criterion_value(c, &samples, &times, &x2, 2.0).unwrap();
            assert_eq!(a, b, "{c}");
            // The same on a grid holding every knot: the piecewise-linear E is then the same
            // function, integrated exactly either way (IXSE/IMXSE to O(h⁶)).
            let fine: Vec<f64> = (0..=40).map(|i| 0.05 * i as f64).collect();
            let mut all: Vec<f64> = fine;
            all.extend_from_slice(&times);
            all.sort_by(f64::total_cmp);
            all.dedup_by(|x, y| (*x - *y).abs() < 1e-12);
            let x2_all: Vec<f64> = all
                .iter()
                .map(|&t| {
                    let i = times.partition_point(|&x| x <= t).clamp(1, 3);
                    lerp(times[i - 1], x2[i - 1], times[i], x2[i], t)
                })
                .collect();
            let on_knots = criterion_value(c, &table, &all, &x2_all, 2.0).unwrap();
            assert!(
                (a - on_knots).abs() < 1e-9 * a.max(1.0),
                "{c}: {a} vs {on_knots}"
            );
        }
    }

    #[test]
    fn envelope_with_crossed_edges_is_refused() {
        let band = DesiredResponse::Envelope {
            lower: vec![(0.0, 0.0), (1.0, 2.0)],
            upper: vec![(0.0, 1.0)],
        };
        assert_eq!(
            band.validate(),
            Err(CriteriaError::EnvelopeCrossed {
                time: 1.0,
                lower: 2.0,
                upper: 1.0
            })
        );
    }

    #[test]
    fn step_and_table_desired_responses() {
        let times = [0.0, 1.0];
        let zero = [0.0, 0.0];
        let step = DesiredResponse::Step {
            initial: 0.0,
            final_value: 1.0,
            at: 0.25,
        };
        assert_eq!(step.bounds(0.2), (0.0, 0.0));
        assert_eq!(step.bounds(0.25), (1.0, 1.0));
        let iae = criterion_value(Criterion::Iae, &step, &times, &zero, 1.0).unwrap();
        assert!((iae - 0.75).abs() < 1e-15);
        let itae = criterion_value(Criterion::Itae, &step, &times, &zero, 1.0).unwrap();
        assert!((itae - 0.46875).abs() < 1e-15);
        // A ramp to 1 at t = 1 s, constant after: the breakpoint lies inside [0.5, 2].
        let ramp = DesiredResponse::Table(vec![(0.0, 0.0), (1.0, 1.0)]);
        let t3 = [0.0, 0.5, 2.0];
        let iae = criterion_value(Criterion::Iae, &ramp, &t3, &[0.0; 3], 2.0).unwrap();
        assert!((iae - 1.5).abs() < 1e-15, "{iae}");
        let ise = criterion_value(Criterion::Ise, &ramp, &t3, &[0.0; 3], 2.0).unwrap();
        assert!((ise - (1.0 / 3.0 + 1.0)).abs() < 1e-15, "{ise}");
        let table = DesiredResponse::Table(vec![(1.0, 1.0), (2.0, 3.0)]);
        assert_eq!(table.bounds(0.0), (1.0, 1.0));
        assert_eq!(table.bounds(1.5), (2.0, 2.0));
        assert_eq!(table.bounds(5.0), (3.0, 3.0));
        let samples = DesiredResponse::Samples {
            times: vec![1.0, 2.0],
            values: vec![1.0, 3.0],
        };
        assert_eq!(samples.bounds(0.0), (1.0, 1.0));
        assert_eq!(samples.bounds(1.25), (1.5, 1.5));
        assert_eq!(samples.bounds(9.0), (3.0, 3.0));
        // ts inside an interval; ts at the first time.
        let t2 = [0.0, 2.0];
        let unit = DesiredResponse::unit_step();
        let iae = criterion_value(Criterion::Iae, &unit, &t2, &zero, 1.5).unwrap();
        assert!((iae - 1.5).abs() < 1e-15);
        assert_eq!(
            criterion_value(Criterion::Iae, &unit, &t2, &zero, 0.0),
            Ok(0.0)
        );
    }

    #[test]
    fn bad_desired_responses_are_refused_with_their_index() {
        let out_of_order = DesiredResponse::Table(vec![(0.0, 0.0), (2.0, 1.0), (1.0, 1.0)]);
        assert_eq!(
            out_of_order.validate(),
            Err(CriteriaError::TimesNotIncreasing {
                what: "desired table",
                index: 2,
                previous: 2.0,
                time: 1.0
            })
        );
        let msg = out_of_order.validate().unwrap_err().to_string();
        assert!(msg.contains("index 2"), "{msg}");
        assert!(matches!(
            DesiredResponse::Table(vec![]).validate(),
            Err(CriteriaError::TooFewSamples { len: 0, .. })
        ));
        assert!(matches!(
            DesiredResponse::Table(vec![(0.0, f64::NAN)]).validate(),
            Err(CriteriaError::NotFinite { index: 0, .. })
        ));
        assert!(matches!(
            DesiredResponse::Samples {
                times: vec![0.0, 1.0],
                values: vec![0.0]
            }
            .validate(),
            Err(CriteriaError::LengthMismatch { .. })
        ));
        assert!(matches!(
            DesiredResponse::Step {
                initial: 0.0,
                final_value: f64::INFINITY,
                at: 0.0
            }
            .validate(),
            Err(CriteriaError::NotFinite { .. })
        ));
        // criterion_value validates the desired response too.
        assert!(matches!(
            criterion_value(Criterion::Ise, &out_of_order, &[0.0, 1.0], &[0.0, 0.0], 1.0),
            Err(CriteriaError::TimesNotIncreasing { index: 2, .. })
        ));
    }

    #[test]
    fn bad_responses_are_refused() {
        let d = DesiredResponse::unit_step();
        let c = Criterion::Itae;
        assert_eq!(
            criterion_value(c, &d, &[0.0, 1.0], &[0.0], 1.0),
            Err(CriteriaError::LengthMismatch {
                what: "response",
                times: 2,
                values: 1
            })
        );
        assert_eq!(
            criterion_value(c, &d, &[0.0], &[0.0], 0.0),
            Err(CriteriaError::TooFewSamples {
                what: "response",
                needed: 2,
                len: 1
            })
        );
        assert!(matches!(
            criterion_value(c, &d, &[0.0, f64::NAN], &[0.0, 0.0], 1.0),
            Err(CriteriaError::NotFinite {
                what: "response time",
                index: 1,
                ..
            })
        ));
        assert!(matches!(
            criterion_value(c, &d, &[0.0, 1.0, 2.0], &[0.0, 0.0, f64::INFINITY], 1.0),
            Err(CriteriaError::NotFinite {
                what: "response value",
                index: 2,
                ..
            })
        ));
        assert!(matches!(
            criterion_value(c, &d, &[0.0, 1.0, 1.0], &[0.0; 3], 1.0),
            Err(CriteriaError::TimesNotIncreasing { index: 2, .. })
        ));
        let beyond = criterion_value(c, &d, &[0.0, 1.0], &[0.0; 2], 1.5);
        assert_eq!(
            beyond,
            Err(CriteriaError::HorizonOutOfRange {
                ts: 1.5,
                first: 0.0,
                last: 1.0
            })
        );
        let msg = beyond.unwrap_err().to_string();
        assert!(msg.contains("1.5 s") && msg.contains("1 s"), "{msg}");
        assert!(matches!(
            criterion_value(c, &d, &[0.0, 1.0], &[0.0; 2], f64::NAN),
            Err(CriteriaError::HorizonOutOfRange { .. })
        ));
        assert!(matches!(
            criterion_value(c, &d, &[1.0, 2.0], &[0.0; 2], 0.5),
            Err(CriteriaError::HorizonOutOfRange { .. })
        ));
        let overflow = criterion_value(
            Criterion::Ixse { k: 1000.0 },
            &d,
            &[0.0, 10.0],
            &[0.0; 2],
            10.0,
        );
        assert!(
            matches!(overflow, Err(CriteriaError::Overflow { .. })),
            "{overflow:?}"
        );
        assert!(matches!(
            criterion_value(
                Criterion::Imxse { k: -1.0 },
                &d,
                &[0.0, 1.0],
                &[0.0; 2],
                1.0
            ),
            Err(CriteriaError::BadConstant { .. })
        ));
    }

    #[test]
    fn criterion_names_round_trip_and_unknown_names_list_the_seven() {
        for c in ALL {
            let text = c.to_string();
            assert_eq!(text.parse::<Criterion>(), Ok(c), "{text}");
            let json = serde_json::to_string(&c).unwrap();
            assert_eq!(json, format!("\"{text}\""));
            assert_eq!(serde_json::from_str::<Criterion>(&json).unwrap(), c);
        }
        assert_eq!(Criterion::Ixse { k: 0.5 }.to_string(), "IXSE(0.5)");
        assert_eq!("itae".parse(), Ok(Criterion::Itae));
        assert_eq!("ITAE".parse(), Ok(Criterion::Itae));
        assert_eq!("IXSE(K=2)".parse(), Ok(Criterion::Ixse { k: 2.0 }));
        assert_eq!("imxse( 0.25 )".parse(), Ok(Criterion::Imxse { k: 0.25 }));
        let err = "ITSAE".parse::<Criterion>().unwrap_err();
        let msg = err.to_string();
        for name in Criterion::NAMES {
            assert!(msg.contains(name), "{msg} lacks {name}");
        }
        assert!(matches!(err, CriteriaError::UnknownCriterion { .. }));
        for bad in ["IXSE", "IMXSE(0)", "IXSE(abc)", "IXSE(inf)", "ISE(1)"] {
            assert!(
                matches!(
                    bad.parse::<Criterion>(),
                    Err(CriteriaError::BadConstant { .. })
                ),
                "{bad}"
            );
        }
        assert!(serde_json::from_str::<Criterion>("\"IXE\"").is_err());
    }

    #[test]
    fn desired_response_is_plain_serde_data() {
        for d in [
            DesiredResponse::unit_step(),
            DesiredResponse::Table(vec![(0.0, 1.0), (1.0, 2.0)]),
            DesiredResponse::Envelope {
                lower: vec![(0.0, 0.9)],
                upper: vec![(0.0, 1.1)],
            },
            DesiredResponse::Samples {
                times: vec![0.0],
                values: vec![1.0],
            },
        ] {
            let json = serde_json::to_string(&d).unwrap();
            assert_eq!(serde_json::from_str::<DesiredResponse>(&json).unwrap(), d);
        }
    }

    #[test]
    fn csv_columns_are_picked_by_name_or_header_cell() {
        let text = "t [s],Pc [Pa],Q [m^3/s]\n0,0,1\n0.5,1e5,2\n\n1,2e5,3\n";
        let by_name = DesiredResponse::from_csv_text(text, "Pc").unwrap();
        assert_eq!(
            by_name,
            DesiredResponse::Samples {
                times: vec![0.0, 0.5, 1.0],
                values: vec![0.0, 1e5, 2e5]
            }
        );
        let by_cell = DesiredResponse::from_csv_text(text, "Q [m^3/s]").unwrap();
        assert_eq!(by_cell.bounds(0.25), (1.5, 1.5));
        let missing = DesiredResponse::from_csv_text(text, "x").unwrap_err();
        let msg = missing.to_string();
        assert!(
            msg.contains("no column `x`") && msg.contains("Pc [Pa], Q [m^3/s]"),
            "{msg}"
        );
        let bad = DesiredResponse::from_csv_text("t [s],y\n0,1\n1,abc\n", "y").unwrap_err();
        assert_eq!(
            bad,
            CriteriaError::Csv {
                line: 3,
                problem: "`abc` in column `y` is not a number".into()
            }
        );
        let short = DesiredResponse::from_csv_text("t,y\n0\n", "y").unwrap_err();
        assert!(
            matches!(short, CriteriaError::Csv { line: 2, .. }),
            "{short}"
        );
        let no_time = DesiredResponse::from_csv_text("x,y\n0,1\n", "y").unwrap_err();
        assert!(no_time.to_string().contains("time"), "{no_time}");
        assert!(matches!(
            DesiredResponse::from_csv_text("", "y"),
            Err(CriteriaError::Csv { line: 1, .. })
        ));
        assert!(matches!(
            DesiredResponse::from_csv_text("t,y\n", "y"),
            Err(CriteriaError::TooFewSamples { .. })
        ));
        assert!(matches!(
            DesiredResponse::from_csv_text("t,y\n1,0\n0,1\n", "y"),
            Err(CriteriaError::TimesNotIncreasing { index: 1, .. })
        ));
        assert!(matches!(
            DesiredResponse::from_csv_text("t,y\n0,NaN\n", "y"),
            Err(CriteriaError::NotFinite { index: 0, .. })
        ));
    }
}
