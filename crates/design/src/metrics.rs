//! Response features of one sampled output: what a sweep summarises and what an optimiser can
//! minimise (Dransfield Ch. 9, §9.5: "shortest rise time, minimum overshoot, and minimum
//! settling time following step input"), beside the integral error criteria.
//!
//! [`response_metrics`] measures a response given as samples `(times, values)`, the
//! simulation's output grid, to the definitions on [`ResponseMetrics`], with a
//! [`MetricsConfig`]; no allocation, two passes over the samples (one to check them and find
//! the extremes, one for the rest).

use serde::{Deserialize, Serialize};

/// How [`response_metrics`] measures a response: the rise levels, the settling band and dwell,
/// and the reference, steady-state and target values. Plain serde data; missing fields take
/// their defaults and unknown fields are refused. [`response_metrics`] validates it
/// ([`MetricsConfig::validate`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsConfig {
    /// The low level of the rise time, as a fraction of the change `Δ` (default 0.1).
    pub rise_low: f64,
    /// The high level of the rise time, as a fraction of the change `Δ` (default 0.9).
    pub rise_high: f64,
    /// The settling band's half-width, as a fraction of `|Δ|` (default 0.02: the 2 % band).
    pub settling_band: f64,
    /// The fraction of the span `T − t₀` at the end of the record that the response must have
    /// spent inside its band to count as settled (default 0.1; 0 for the bare definition).
    pub settling_dwell: f64,
    /// The reference `y₀` the response starts from, in the output's unit; `None`: the first
    /// sample.
    pub reference: Option<f64>,
    /// The steady-state value `y_f` the rise levels, overshoot and settling band are measured
    /// against, in the output's unit; `None`: the last sample. Set it to the target to measure
    /// the features against the desired value rather than against where the response ended.
    pub steady_state: Option<f64>,
    /// The desired final value, in the output's unit, for the steady-state error; `None`: no
    /// steady-state error.
    pub target: Option<f64>,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            rise_low: 0.1,
            rise_high: 0.9,
            settling_band: 0.02,
            settling_dwell: 0.1,
            reference: None,
            steady_state: None,
            target: None,
        }
    }
}

impl MetricsConfig {
    /// Checks the configuration: `0 < rise_low < rise_high < 1`, `0 < settling_band < 1`,
    /// `0 ≤ settling_dwell < 1`, and `reference`, `steady_state` and `target` finite when given.
    ///
    /// # Errors
    ///
    /// [`MetricsError::InvalidConfig`] naming the first field at fault.
    pub fn validate(&self) -> Result<(), MetricsError> {
        let invalid = |field, value, requirement| {
            Err(MetricsError::InvalidConfig {
                field,
                value,
                requirement,
            })
        };
        let fraction = |x: f64| x > 0.0 && x < 1.0;
        if !fraction(self.rise_low) {
            return invalid(
                "rise_low",
                self.rise_low,
                "must lie strictly between 0 and 1",
            );
        }
        if !fraction(self.rise_high) {
            return invalid(
                "rise_high",
                self.rise_high,
                "must lie strictly between 0 and 1",
            );
        }
        if self.rise_high <= self.rise_low {
            return invalid("rise_high", self.rise_high, "must be greater than rise_low");
        }
        if !fraction(self.settling_band) {
            return invalid(
                "settling_band",
                self.settling_band,
                "must lie strictly between 0 and 1",
            );
        }
        if !(self.settling_dwell >= 0.0 && self.settling_dwell < 1.0) {
            return invalid(
                "settling_dwell",
                self.settling_dwell,
                "must be at least 0 and less than 1",
            );
        }
        let given = [
            ("reference", self.reference),
            ("steady_state", self.steady_state),
            ("target", self.target),
        ];
        for (field, value) in given {
            if let Some(v) = value.filter(|v| !v.is_finite()) {
                return invalid(field, v, "must be a finite number");
            }
        }
        Ok(())
    }
}

/// Why [`response_metrics`] could not measure a response. Each variant names the setting, the
/// sample or the sizes at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// A [`MetricsConfig`] field is out of its range.
    #[error("metrics setting `{field}` = {value} {requirement}")]
    InvalidConfig {
        /// The field's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        requirement: &'static str,
    },
    /// Times and values have different lengths.
    #[error("{times} times but {values} values: a response needs one value per time")]
    LengthMismatch {
        /// The number of times.
        times: usize,
        /// The number of values.
        values: usize,
    },
    /// Fewer than 2 samples.
    #[error("a response needs at least 2 samples, not {len}")]
    TooFewSamples {
        /// The number of samples given.
        len: usize,
    },
    /// A time or value is NaN or infinite.
    #[error("{what} at index {index} is {value}, not a finite number")]
    NotFinite {
        /// `time` or `value`.
        what: &'static str,
        /// The sample's index.
        index: usize,
        /// The time or value found.
        value: f64,
    },
    /// A time is not greater than the one before it.
    #[error(
        "time at index {index} ({time}) is not after the previous one ({previous}): \
         times must increase strictly"
    )]
    TimesNotIncreasing {
        /// The index of the later sample.
        index: usize,
        /// The time at `index − 1`.
        previous: f64,
        /// The time at `index`.
        time: f64,
    },
    /// Times, or values with the reference, steady-state and target values, span a range
    /// wider than `f64` holds, so their differences would overflow.
    #[error("the {what} range from {low} to {high} is wider than f64 holds")]
    Overflow {
        /// `times` or `values`.
        what: &'static str,
        /// The range's low end.
        low: f64,
        /// The range's high end.
        high: f64,
    },
}

/// The unit of one of the [`ResponseMetrics`] features.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum MetricUnit {
    /// Seconds: peak, rise and settling times.
    Seconds,
    /// Percent of `|y_f − y₀|`: the overshoot.
    Percent,
    /// The response's own unit: final value, min, max, steady-state error.
    Output,
}

impl MetricUnit {
    /// The unit's symbol: `s`, `%`, or `output_unit` (the response's unit, e.g. `Pa`).
    pub fn symbol(self, output_unit: &str) -> &str {
        match self {
            MetricUnit::Seconds => "s",
            MetricUnit::Percent => "%",
            MetricUnit::Output => output_unit,
        }
    }
}

/// The features of one response, as [`response_metrics`] measures them: plain serde data, one
/// row of a sweep's summary. Times in seconds from the first sample, the overshoot in percent,
/// the values in the response's unit.
///
/// # The response between samples
///
/// The response is taken to be the **piecewise-linear interpolant** `y(t)` of the samples on
/// `[t₀, T]` (`t₀ = times[0]`, `T` the last time): what a plot of the samples shows. Every
/// feature below is an exact feature of that interpolant, so its extremes are sample values
/// (attained at sample times) and its level crossings are interpolated linearly inside one
/// sample interval. Nothing is extrapolated past `T`.
///
/// # Definitions
///
/// Times are measured from the first sample, taken as the instant the input is applied (the
/// book's `t = 0`): on a [`Simulation`](crate::Simulation)'s grid, which starts at 0, they are
/// the grid's times.
///
/// - **Reference** `y₀`: the value the response starts from, the first sample by default
///   ([`MetricsConfig::reference`]).
/// - **Steady-state value** `y_f`: the value the response settles to, the last sample by
///   default ([`MetricsConfig::steady_state`], MATLAB's `yfinal` in `stepinfo`). The change is
///   `Δ = y_f − y₀` and the *direction* of the response is the sign of `Δ`.
/// - **Final value**: the last sample, whatever `y_f` is.
/// - **Min, max**: the least and greatest sample.
/// - **Peak time** `t_p`: the first time the response is at its extreme in its direction: the
///   first greatest sample when `Δ > 0`, the first least sample when `Δ < 0`; when `Δ = 0`, the
///   first sample farthest from `y₀` (the first sample when the response never moves).
/// - **Rise time** (10–90 % by default, [`MetricsConfig::rise_low`], [`rise_high`]): `t_hi −
///   t_lo`, where `t_lo` and `t_hi` are the first times the response reaches the levels
///   `y₀ + 0.1·Δ` and `y₀ + 0.9·Δ` (reaches: is at or beyond the level in the direction of
///   `Δ`; `t₀` when the first sample already is). `None` when the response never reaches the
///   high level. With `y_f` the last sample every level between `y₀` and `y_f` is reached, so
///   the rise time is then `None` only when `Δ = 0`.
/// - **Overshoot** (%): how far the response passes `y_f` in its direction, as a percentage of
///   `|Δ|`: `100·max(0, sign(Δ)·(y_peak − y_f))/|Δ|` with `y_peak` the sample at `t_p`; `0` when
///   it never passes `y_f`. (`None`, besides `Δ = 0`, in the one case where this percentage
///   overflows `f64`, `|Δ|` below about `1e−306` of the excursion.)
/// - **Settling time** (2 % band by default, [`MetricsConfig::settling_band`]): the earliest
///   time `t_s` after which the response stays within the closed band `y_f ± 0.02·|Δ|` up to
///   `T`. It is `t₀` when every sample is in the band, and otherwise the interpolated crossing
///   of the band edge after the last sample outside it. `None` when the response **does not
///   settle within the span**: the last sample is outside the band (possible only with an
///   explicit `y_f`), or the response has been inside the band for less than the last
///   [`settling_dwell`] fraction (default 10 %) of the span `T − t₀`. The dwell rule is what
///   tells a response that has settled from one still moving at the end of the record: with
///   `y_f` the last sample, a ramp ends inside any band around its own last value (a 2 % band
///   for the last 2 % of its span), so the bare definition would report it as settled; the
///   book asks for a simulation time "greater than the settling time of the model response".
/// - **Steady-state error**: `target − final value` when a target (desired final value,
///   [`MetricsConfig::target`]) is given; `None` otherwise. It follows the book's error sign,
///   `E = X1 − X2`, desired minus predicted.
///
/// Rise time, overshoot and settling time are `None` (never NaN) when the response does not
/// move, `Δ = 0`: there is no change to take percentages of.
///
/// [`rise_high`]: MetricsConfig::rise_high
/// [`settling_dwell`]: MetricsConfig::settling_dwell
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResponseMetrics {
    /// The last sample.
    pub final_value: f64,
    /// The least sample.
    pub min: f64,
    /// The greatest sample.
    pub max: f64,
    /// The first time the response is at its extreme in the direction of its change (s).
    pub peak_time: f64,
    /// From the first crossing of the low level to the first crossing of the high level (s).
    pub rise_time: Option<f64>,
    /// How far the response passes `y_f`, in percent of `|y_f − y₀|`.
    pub overshoot_percent: Option<f64>,
    /// The time after which the response stays within its band around `y_f` (s).
    pub settling_time: Option<f64>,
    /// Target minus final value, when a target is given.
    pub steady_state_error: Option<f64>,
}

impl ResponseMetrics {
    /// The features' names, in the fixed order of [`values`](Self::values) and of the struct's
    /// fields (so of its serde form): the columns of a summary CSV.
    pub const NAMES: [&'static str; 8] = [
        "final_value",
        "min",
        "max",
        "peak_time",
        "rise_time",
        "overshoot_percent",
        "settling_time",
        "steady_state_error",
    ];

    /// The features' units, in the order of [`NAMES`](Self::NAMES): times in seconds, the
    /// overshoot in percent, the rest in the response's unit.
    pub const UNITS: [MetricUnit; 8] = [
        MetricUnit::Output,
        MetricUnit::Output,
        MetricUnit::Output,
        MetricUnit::Seconds,
        MetricUnit::Seconds,
        MetricUnit::Percent,
        MetricUnit::Seconds,
        MetricUnit::Output,
    ];

    /// The features in the order of [`NAMES`](Self::NAMES); `None` where a feature is
    /// undefined (an empty cell of a summary CSV).
    pub fn values(&self) -> [Option<f64>; 8] {
        [
            Some(self.final_value),
            Some(self.min),
            Some(self.max),
            Some(self.peak_time),
            self.rise_time,
            self.overshoot_percent,
            self.settling_time,
            self.steady_state_error,
        ]
    }
}

/// Measures the response sampled as `values` at `times` (strictly increasing, one value per
/// time, at least 2 samples) to the definitions on [`ResponseMetrics`], the response between
/// samples being their piecewise-linear interpolant. Allocation-free, two passes.
///
/// # Errors
///
/// A [`MetricsError`] naming what is wrong and where: an invalid `config`
/// ([`MetricsConfig::validate`]), times and values of different lengths, fewer than 2
/// samples, a non-finite time or value, times that do not increase strictly, or values (with
/// the reference, steady-state and target values) or times so far apart that their
/// differences overflow `f64`.
///
/// # Example
///
/// ```
/// use design::{MetricsConfig, ResponseMetrics, response_metrics};
/// // A first-order lag with τ = 1 s, sampled every 1 ms for 20 s.
/// let times: Vec<f64> = (0..=20_000).map(|i| i as f64 * 1e-3).collect();
/// let values: Vec<f64> = times.iter().map(|t| 1.0 - (-t).exp()).collect();
/// let config = MetricsConfig { target: Some(1.0), ..MetricsConfig::default() };
/// let m = response_metrics(&times, &values, &config)?;
/// assert!((m.rise_time.unwrap() - 9f64.ln()).abs() < 1e-6); // τ·ln 9
/// assert!((m.settling_time.unwrap() - 50f64.ln()).abs() < 1e-6); // τ·ln 50
/// assert_eq!(m.overshoot_percent, Some(0.0));
/// assert_eq!(ResponseMetrics::NAMES[4], "rise_time");
/// # Ok::<(), design::MetricsError>(())
/// ```
pub fn response_metrics(
    times: &[f64],
    values: &[f64],
    config: &MetricsConfig,
) -> Result<ResponseMetrics, MetricsError> {
    config.validate()?;
    if times.len() != values.len() {
        return Err(MetricsError::LengthMismatch {
            times: times.len(),
            values: values.len(),
        });
    }
    let ([t0, .., t_end], [y_first, .., y_last]) = (times, values) else {
        return Err(MetricsError::TooFewSamples { len: values.len() });
    };
    let (t0, t_end, y_last) = (*t0, *t_end, *y_last);

    // Pass 1: check the samples, find the extremes.
    let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut previous = f64::NEG_INFINITY;
    for (index, (&t, &y)) in times.iter().zip(values).enumerate() {
        if !t.is_finite() {
            return Err(MetricsError::NotFinite {
                what: "time",
                index,
                value: t,
            });
        }
        if !y.is_finite() {
            return Err(MetricsError::NotFinite {
                what: "value",
                index,
                value: y,
            });
        }
        if index > 0 && t <= previous {
            return Err(MetricsError::TimesNotIncreasing {
                index,
                previous,
                time: t,
            });
        }
        previous = t;
        min = min.min(y);
        max = max.max(y);
    }

    let y0 = config.reference.unwrap_or(*y_first);
    let yf = config.steady_state.unwrap_or(y_last);
    let (mut low, mut high) = (min.min(y0).min(yf), max.max(y0).max(yf));
    if let Some(target) = config.target {
        (low, high) = (low.min(target), high.max(target));
    }
    if !(high - low).is_finite() {
        return Err(MetricsError::Overflow {
            what: "values",
            low,
            high,
        });
    }
    if !(t_end - t0).is_finite() {
        return Err(MetricsError::Overflow {
            what: "times",
            low: t0,
            high: t_end,
        });
    }
    let steady_state_error = config.target.map(|target| target - y_last);

    let delta = yf - y0;
    let direction = if delta > 0.0 {
        1.0
    } else if delta < 0.0 {
        -1.0
    } else {
        // The response does not move: only the value features and the peak are defined.
        let mut peak = (t0, 0.0);
        for (&t, &y) in times.iter().zip(values) {
            let away = (y - y0).abs();
            if away > peak.1 {
                peak = (t, away);
            }
        }
        return Ok(ResponseMetrics {
            final_value: y_last,
            min,
            max,
            peak_time: peak.0 - t0,
            rise_time: None,
            overshoot_percent: None,
            settling_time: None,
            steady_state_error,
        });
    };

    // Pass 2: the peak, the first crossings of the rise levels, the entry into the band.
    let (lo, hi) = (y0.min(yf), y0.max(yf));
    // `y₀ + p·Δ` is monotone in `p` under rounding, so the levels keep their order.
    let level = |p: f64| (y0 + p * delta).clamp(lo, hi);
    let (level_low, level_high) = (level(config.rise_low), level(config.rise_high));
    let band = config.settling_band * delta.abs();
    let reached = |y: f64, level: f64| direction * (y - level) >= 0.0;

    let mut peak = (t0, *y_first);
    let mut t_low = reached(*y_first, level_low).then_some(t0);
    let mut t_high = reached(*y_first, level_high).then_some(t0);
    // The time the response last entered the band, `None` while it is outside.
    let mut entered = ((y_first - yf).abs() <= band).then_some(t0);
    let mut before = (t0, *y_first);
    for (&t, &y) in times.iter().zip(values).skip(1) {
        if direction * y > direction * peak.1 {
            peak = (t, y);
        }
        if t_low.is_none() && reached(y, level_low) {
            t_low = Some(crossing(before, (t, y), level_low));
        }
        if t_high.is_none() && reached(y, level_high) {
            t_high = Some(crossing(before, (t, y), level_high));
        }
        if (y - yf).abs() > band {
            entered = None;
        } else if entered.is_none() {
            // The sample before was outside the band: cross the edge on its side.
            let edge = yf + (before.1 - yf).signum() * band;
            entered = Some(crossing(before, (t, y), edge));
        }
        before = (t, y);
    }

    let rise_time = t_low.zip(t_high).map(|(t_lo, t_hi)| t_hi - t_lo);
    let overshoot = 100.0 * (direction * (peak.1 - yf)).max(0.0) / delta.abs();
    let settling_time = entered
        .filter(|&t_s| t_end - t_s >= config.settling_dwell * (t_end - t0))
        .map(|t_s| t_s - t0);
    Ok(ResponseMetrics {
        final_value: y_last,
        min,
        max,
        peak_time: peak.0 - t0,
        rise_time,
        overshoot_percent: overshoot.is_finite().then_some(overshoot),
        settling_time,
        steady_state_error,
    })
}

/// The time at which the line from sample `a` to sample `b` is at `level`, inside `[t_a, t_b]`
/// (the caller knows `level` lies between `y_a`, excluded, and `y_b`).
fn crossing((t_a, y_a): (f64, f64), (t_b, y_b): (f64, f64), level: f64) -> f64 {
    let fraction = (level - y_a) / (y_b - y_a);
    let fraction = if fraction.is_finite() {
        fraction.clamp(0.0, 1.0)
    } else {
        1.0
    };
    (t_a + fraction * (t_b - t_a)).min(t_b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `n` uniform times from 0 to `t_end`.
    fn grid(t_end: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| t_end * i as f64 / (n - 1) as f64).collect()
    }

    fn metrics(times: &[f64], values: &[f64]) -> ResponseMetrics {
        response_metrics(times, values, &MetricsConfig::default()).unwrap()
    }

    /// The first time after `from` at which `g` changes sign, scanning by `step` up to `to`
    /// (backwards when `step < 0`), refined by bisection to the last bit.
    fn sign_change(g: impl Fn(f64) -> f64, from: f64, to: f64, step: f64) -> f64 {
        let start = g(from) > 0.0;
        let mut a = from;
        loop {
            let b = a + step;
            assert!(
                (b - to) * step.signum() <= 0.0,
                "no sign change before {to}"
            );
            if (g(b) > 0.0) != start {
                let (mut a, mut b) = (a, b);
                for _ in 0..200 {
                    let m = 0.5 * (a + b);
                    if (g(m) > 0.0) == start { a = m } else { b = m }
                }
                return 0.5 * (a + b);
            }
            a = b;
        }
    }

    /// First-order lag, τ = 0.8 s, 20 τ sampled at h = τ/1000.
    ///
    /// Tolerances from the sampling: y is concave, so each chord lies below it by at most
    /// h²·max|y''|/8 = h²·e^(−tᵢ/τ)/(8τ²) on its interval, and its crossing of a level is late
    /// by at most that over the least slope on the interval, e^(−tᵢ₊₁/τ)/τ: δ ≤ h²·e^(h/τ)/(8τ)
    /// (1e-7 s here, a thousandth of h, so a crossing taken at a sample time would fail). The
    /// rise time is a difference of two such delays, so it is off by at most δ too. The record
    /// ends at 20 τ, so y_f = 1 − ε, ε = e^(−20): that moves the 90 % crossing by −9ετ and the
    /// 2 % band edge (0.98·y_f: e^(−t/τ) = 0.02 + 0.98ε) by −49ετ, bounded here by 10ετ and 50ετ.
    #[test]
    fn first_order_lag_matches_its_closed_forms() {
        let tau = 0.8;
        let (t_end, n) = (20.0 * tau, 20_001);
        let times = grid(t_end, n);
        let values: Vec<f64> = times.iter().map(|t| 1.0 - (-t / tau).exp()).collect();
        let m = metrics(&times, &values);

        let h = t_end / (n - 1) as f64;
        let delay = h * h * (h / tau).exp() / (8.0 * tau);
        let eps = (-t_end / tau).exp();
        assert!(
            delay < h / 1000.0,
            "the tolerance must be finer than the grid"
        );

        let rise = m.rise_time.unwrap();
        assert!(
            (rise - tau * 9f64.ln()).abs() <= delay + 10.0 * eps * tau + 1e-12,
            "rise {rise} vs τ·ln 9 = {}",
            tau * 9f64.ln()
        );
        let settling = m.settling_time.unwrap();
        assert!(
            (settling - tau * 50f64.ln()).abs() <= delay + 50.0 * eps * tau + 1e-12,
            "settling {settling} vs τ·ln 50 = {}",
            tau * 50f64.ln()
        );
        assert_eq!(m.overshoot_percent, Some(0.0));
        assert!((m.final_value - (1.0 - eps)).abs() < 1e-15);
        assert_eq!((m.min, m.max), (0.0, m.final_value));
        assert_eq!(m.peak_time, t_end); // monotone: the peak is the last sample
        assert_eq!(m.steady_state_error, None);
    }

    /// Underdamped second order, ζ = 0.3, ωn = 2 rad/s, 50 s sampled at h = 1 ms.
    ///
    /// |y''(t)| ≤ ωn²·e^(−ζωn t)/√(1−ζ²) =: M(t). Peak: the samples either side of π/ωd
    /// bracket the first (and highest) peak and y is unimodal there, so the greatest sample is
    /// one of them: peak time within h. The nearer is within h/2, so the greatest sample is
    /// below the peak by at most M(0)·h²/8. The record's y_f differs from 1 by |y_f − 1| (an
    /// e^(−30) here); the overshoot's tolerance adds 3 of it. Crossings (rise levels, the last
    /// exit from the band found by a fine scan of the exact y, then bisection): a chord is off
    /// by at most M(t − h)·h²/8, so its crossing by that over (|y'| − M(t − h)·h), |y'| the
    /// exact slope at the crossing (asserted not small: the crossings are not tangential).
    #[test]
    fn underdamped_second_order_matches_its_closed_forms() {
        let (zeta, wn) = (0.3f64, 2.0f64);
        let root = (1.0 - zeta * zeta).sqrt();
        let wd = wn * root;
        let y =
            |t: f64| 1.0 - (-zeta * wn * t).exp() * ((wd * t).cos() + zeta / root * (wd * t).sin());
        let dy = |t: f64| wn / root * (-zeta * wn * t).exp() * (wd * t).sin();
        let curvature = |t: f64| wn * wn * (-zeta * wn * t).exp() / root;

        let (t_end, n) = (50.0, 50_001);
        let times = grid(t_end, n);
        let values: Vec<f64> = times.iter().map(|&t| y(t)).collect();
        let m = metrics(&times, &values);
        let h = t_end / (n - 1) as f64;
        let yf = m.final_value;

        let overshoot = 100.0 * (-std::f64::consts::PI * zeta / root).exp();
        assert!(
            (m.overshoot_percent.unwrap() - overshoot).abs()
                <= 100.0 * (curvature(0.0) * h * h / 8.0 + 3.0 * (yf - 1.0).abs()) + 1e-9,
            "overshoot {:?} % vs {overshoot} %",
            m.overshoot_percent
        );
        assert!((m.peak_time - std::f64::consts::PI / wd).abs() <= h);

        // The crossing tolerance at a crossing time `tc`.
        let tolerance = |tc: f64| {
            let chord = curvature(tc - h) * h * h / 8.0;
            let slope = dy(tc).abs() - curvature(tc - h) * h;
            assert!(
                slope > 100.0 * chord / h,
                "crossing at {tc} is nearly tangential"
            );
            chord / slope + 1e-12
        };
        let first = |level: f64| sign_change(|t| y(t) - level, 0.0, t_end, h / 50.0);
        let (t10, t90) = (first(0.1 * yf), first(0.9 * yf));
        let rise = m.rise_time.unwrap();
        assert!(
            (rise - (t90 - t10)).abs() <= tolerance(t10) + tolerance(t90),
            "rise {rise} vs {}",
            t90 - t10
        );

        let band = 0.02 * yf;
        let last_exit = sign_change(|t| (y(t) - yf).abs() - band, t_end, 0.0, -h / 50.0);
        let settling = m.settling_time.unwrap();
        assert!(
            (settling - last_exit).abs() <= tolerance(last_exit),
            "settling {settling} vs the exact last exit {last_exit} (4/(ζωn) = {})",
            4.0 / (zeta * wn)
        );
    }

    /// A damped step from 0 to 1 (ζ = 0.4, ωn = 3 rad/s) on 10 s, 2001 samples.
    fn damped_step() -> (Vec<f64>, Vec<f64>) {
        let times = grid(10.0, 2001);
        let values = times
            .iter()
            .map(|&t| 1.0 - (-1.2 * t).exp() * ((2.75 * t).cos() + 0.436 * (2.75 * t).sin()))
            .collect();
        (times, values)
    }

    #[test]
    fn a_falling_response_has_the_features_of_its_mirror_image() {
        let (times, rising) = damped_step();
        let config = MetricsConfig {
            target: Some(1.0),
            ..MetricsConfig::default()
        };
        let up = response_metrics(&times, &rising, &config).unwrap();
        assert!(up.overshoot_percent.unwrap() > 10.0);

        // The negation: exactly the same times and overshoot, mirrored values.
        let falling: Vec<f64> = rising.iter().map(|y| -y).collect();
        let mirrored = MetricsConfig {
            target: Some(-1.0),
            ..config
        };
        let down = response_metrics(&times, &falling, &mirrored).unwrap();
        assert_eq!(
            (
                down.peak_time,
                down.rise_time,
                down.overshoot_percent,
                down.settling_time
            ),
            (
                up.peak_time,
                up.rise_time,
                up.overshoot_percent,
                up.settling_time
            )
        );
        assert_eq!(
            (down.final_value, down.min, down.max),
            (-up.final_value, -up.max, -up.min)
        );
        assert_eq!(down.steady_state_error, up.steady_state_error.map(|e| -e));

        // A step down from 5 to 2 and its mirror about 3.5, a step up from 2 to 5.
        let step_down: Vec<f64> = rising.iter().map(|y| 5.0 - 3.0 * y).collect();
        let step_up: Vec<f64> = step_down.iter().map(|y| 7.0 - y).collect();
        let down = metrics(&times, &step_down);
        let up = metrics(&times, &step_up);
        assert_eq!(down.peak_time, up.peak_time);
        let close = |a: Option<f64>, b: Option<f64>| (a.unwrap() - b.unwrap()).abs() < 1e-9;
        assert!(close(down.rise_time, up.rise_time));
        assert!(close(down.overshoot_percent, up.overshoot_percent));
        assert!(close(down.settling_time, up.settling_time));
        assert!((down.min - (7.0 - up.max)).abs() < 1e-12);
        assert!((down.max - (7.0 - up.min)).abs() < 1e-12);
        assert!(down.min < 2.0, "the step down undershoots 2");
    }

    #[test]
    fn a_ramp_rises_but_never_settles_within_the_span() {
        let times = grid(10.0, 101);
        let values: Vec<f64> = times.iter().map(|t| 1.0 + 2.0 * t).collect();
        let m = metrics(&times, &values);
        assert!((m.rise_time.unwrap() - 8.0).abs() < 1e-12); // linear: interpolation is exact
        assert_eq!(m.overshoot_percent, Some(0.0));
        assert_eq!(m.peak_time, 10.0);
        assert_eq!(
            m.settling_time, None,
            "inside its 2 % band only for the last 2 %"
        );
        // Without the dwell rule it is "settled" when it enters the band, at 9.8 s.
        let bare = MetricsConfig {
            settling_dwell: 0.0,
            ..MetricsConfig::default()
        };
        let m = response_metrics(&times, &values, &bare).unwrap();
        assert!((m.settling_time.unwrap() - 9.8).abs() < 1e-12);
        // A response inside its band from the first sample settles at once.
        let wide = MetricsConfig {
            settling_band: 0.99,
            reference: Some(-2000.0),
            ..MetricsConfig::default()
        };
        let m = response_metrics(&times, &values, &wide).unwrap();
        assert_eq!(m.settling_time, Some(0.0));
    }

    #[test]
    fn a_response_that_does_not_move_has_no_relative_features() {
        let times = grid(1.0, 5);
        let config = MetricsConfig {
            target: Some(4.0),
            ..MetricsConfig::default()
        };
        let m = response_metrics(&times, &[3.0; 5], &config).unwrap();
        assert_eq!(
            m,
            ResponseMetrics {
                final_value: 3.0,
                min: 3.0,
                max: 3.0,
                peak_time: 0.0,
                rise_time: None,
                overshoot_percent: None,
                settling_time: None,
                steady_state_error: Some(1.0),
            }
        );
        // Out and back: the peak is the first sample farthest from the start.
        let m = metrics(&times, &[0.0, 1.0, -2.0, 2.0, 0.0]);
        assert_eq!((m.peak_time, m.min, m.max), (0.5, -2.0, 2.0));
        assert_eq!(
            (m.rise_time, m.overshoot_percent, m.settling_time),
            (None, None, None)
        );
    }

    #[test]
    fn an_explicit_steady_state_the_response_never_reaches() {
        // A lag, τ = 1 s, cut at 1 s (at 63 %), measured against its steady state 1.
        let times = grid(1.0, 1001);
        let values: Vec<f64> = times.iter().map(|t| 1.0 - (-t).exp()).collect();
        let config = MetricsConfig {
            steady_state: Some(1.0),
            target: Some(1.0),
            ..MetricsConfig::default()
        };
        let m = response_metrics(&times, &values, &config).unwrap();
        assert_eq!(m.rise_time, None, "never reaches 90 %");
        assert_eq!(m.settling_time, None, "ends outside the band");
        assert_eq!(m.overshoot_percent, Some(0.0));
        assert!((m.steady_state_error.unwrap() - (-1f64).exp()).abs() < 1e-15);
        // From the last sample instead, it rises and (bare definition) settles.
        let m = metrics(&times, &values);
        assert!(m.rise_time.is_some());
    }

    #[test]
    fn a_reference_below_the_first_sample() {
        // y = 1 − 0.5·e^(−t) from 0.5, measured from y₀ = 0: the 10 % level is passed at the
        // first sample, the 90 % level at ln 5 (y_f = 1 to 1e-9 at 30 s).
        let times = grid(30.0, 30_001);
        let values: Vec<f64> = times.iter().map(|t| 1.0 - 0.5 * (-t).exp()).collect();
        let config = MetricsConfig {
            reference: Some(0.0),
            ..MetricsConfig::default()
        };
        let m = response_metrics(&times, &values, &config).unwrap();
        assert!((m.rise_time.unwrap() - 5f64.ln()).abs() < 1e-6);
    }

    #[test]
    fn times_are_measured_from_the_first_sample() {
        let (times, values) = damped_step();
        let later: Vec<f64> = times.iter().map(|t| t + 100.0).collect();
        let (a, b) = (metrics(&times, &values), metrics(&later, &values));
        assert!((a.peak_time - b.peak_time).abs() < 1e-12);
        assert!((a.settling_time.unwrap() - b.settling_time.unwrap()).abs() < 1e-12);
        assert!((a.rise_time.unwrap() - b.rise_time.unwrap()).abs() < 1e-12);
    }

    #[test]
    fn bad_samples_are_errors_that_say_where() {
        let config = MetricsConfig::default();
        let err = response_metrics(&[0.0, 1.0, 2.0], &[0.0, 1.0], &config).unwrap_err();
        assert_eq!(
            err,
            MetricsError::LengthMismatch {
                times: 3,
                values: 2
            }
        );
        assert_eq!(
            err.to_string(),
            "3 times but 2 values: a response needs one value per time"
        );
        for n in [0, 1] {
            let err = response_metrics(&[0.0; 1][..n], &[1.0; 1][..n], &config).unwrap_err();
            assert_eq!(err, MetricsError::TooFewSamples { len: n });
        }
        let err = response_metrics(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, f64::NAN, 3.0], &config)
            .unwrap_err();
        assert!(matches!(
            err,
            MetricsError::NotFinite { what: "value", index: 2, value } if value.is_nan()
        ));
        assert_eq!(
            err.to_string(),
            "value at index 2 is NaN, not a finite number"
        );
        let last_nan = response_metrics(&[0.0, 1.0], &[0.0, f64::NAN], &config);
        assert!(matches!(
            last_nan,
            Err(MetricsError::NotFinite { index: 1, .. })
        ));
        let err = response_metrics(&[0.0, f64::INFINITY], &[0.0, 1.0], &config).unwrap_err();
        assert_eq!(
            err,
            MetricsError::NotFinite {
                what: "time",
                index: 1,
                value: f64::INFINITY
            }
        );
        let err = response_metrics(&[0.0, 1.0, 1.0], &[0.0, 1.0, 2.0], &config).unwrap_err();
        assert_eq!(
            err,
            MetricsError::TimesNotIncreasing {
                index: 2,
                previous: 1.0,
                time: 1.0
            }
        );
        let err = response_metrics(&[0.0, 1.0], &[-1e308, 1e308], &config).unwrap_err();
        assert!(matches!(err, MetricsError::Overflow { what: "values", .. }));
        let err = response_metrics(&[-1e308, 1e308], &[0.0, 1.0], &config).unwrap_err();
        assert!(matches!(err, MetricsError::Overflow { what: "times", .. }));
        let far = MetricsConfig {
            target: Some(1e308),
            ..config
        };
        let err = response_metrics(&[0.0, 1.0], &[-1e308, 0.0], &far).unwrap_err();
        assert!(matches!(err, MetricsError::Overflow { what: "values", .. }));
    }

    #[test]
    fn an_overshoot_too_large_for_f64_is_none_not_infinite() {
        let m = metrics(&[0.0, 1.0, 2.0], &[0.0, 1.0, 1e-320]);
        assert_eq!(m.overshoot_percent, None);
        assert!(m.values().iter().flatten().all(|v| v.is_finite()));
    }

    #[test]
    fn config_validation_names_the_field() {
        assert_eq!(MetricsConfig::default().validate(), Ok(()));
        let base = MetricsConfig::default();
        let cases = [
            (
                "rise_low",
                MetricsConfig {
                    rise_low: 0.0,
                    ..base
                },
            ),
            (
                "rise_low",
                MetricsConfig {
                    rise_low: f64::NAN,
                    ..base
                },
            ),
            (
                "rise_high",
                MetricsConfig {
                    rise_high: 1.0,
                    ..base
                },
            ),
            (
                "rise_high",
                MetricsConfig {
                    rise_low: 0.5,
                    rise_high: 0.5,
                    ..base
                },
            ),
            (
                "settling_band",
                MetricsConfig {
                    settling_band: 0.0,
                    ..base
                },
            ),
            (
                "settling_band",
                MetricsConfig {
                    settling_band: 1.5,
                    ..base
                },
            ),
            (
                "settling_dwell",
                MetricsConfig {
                    settling_dwell: -0.1,
                    ..base
                },
            ),
            (
                "settling_dwell",
                MetricsConfig {
                    settling_dwell: 1.0,
                    ..base
                },
            ),
            (
                "reference",
                MetricsConfig {
                    reference: Some(f64::NAN),
                    ..base
                },
            ),
            (
                "steady_state",
                MetricsConfig {
                    steady_state: Some(f64::INFINITY),
                    ..base
                },
            ),
            (
                "target",
                MetricsConfig {
                    target: Some(f64::NEG_INFINITY),
                    ..base
                },
            ),
        ];
        for (name, config) in cases {
            let err = config.validate().unwrap_err();
            assert!(
                matches!(err, MetricsError::InvalidConfig { field, .. } if field == name),
                "{name}: {err}"
            );
            let run = response_metrics(&[0.0, 1.0], &[0.0, 1.0], &config);
            assert_eq!(run.unwrap_err().to_string(), err.to_string());
        }
        let err = MetricsConfig {
            rise_high: 0.05,
            ..base
        }
        .validate()
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "metrics setting `rise_high` = 0.05 must be greater than rise_low"
        );
    }

    #[test]
    fn config_is_plain_serde_data_with_defaults() {
        let config: MetricsConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(config, MetricsConfig::default());
        let config: MetricsConfig =
            serde_json::from_str(r#"{"settling_band": 0.05, "target": 2.0}"#).unwrap();
        assert_eq!(
            (config.settling_band, config.target, config.rise_low),
            (0.05, Some(2.0), 0.1)
        );
        assert!(serde_json::from_str::<MetricsConfig>(r#"{"band": 0.05}"#).is_err());
        let json = serde_json::to_string(&config).unwrap();
        assert_eq!(
            serde_json::from_str::<MetricsConfig>(&json).unwrap(),
            config
        );
    }

    #[test]
    fn names_units_and_values_follow_the_fields() {
        // Distinct values, short in decimal (serde_json's default float parsing is not
        // round-trip for every last bit).
        let m = ResponseMetrics {
            final_value: 1.5,
            min: -0.25,
            max: 2.0,
            peak_time: 0.75,
            rise_time: Some(0.5),
            overshoot_percent: Some(33.0),
            settling_time: None,
            steady_state_error: Some(-0.125),
        };
        let json = serde_json::to_string(&m).unwrap();
        let object: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(&json).unwrap();
        assert_eq!(object.len(), ResponseMetrics::NAMES.len());
        let mut at = 0;
        for (name, value) in ResponseMetrics::NAMES.iter().zip(m.values()) {
            assert_eq!(object[*name].as_f64(), value, "{name}");
            // Serialised in the order of NAMES.
            let key = format!("\"{name}\":");
            let position = json.find(&key).unwrap();
            assert!(position >= at, "{name} out of order in {json}");
            at = position;
        }
        let units = ResponseMetrics::UNITS.map(|u| u.symbol("Pa"));
        assert_eq!(units, ["Pa", "Pa", "Pa", "s", "s", "%", "s", "Pa"]);
        let back: ResponseMetrics = serde_json::from_str(&json).unwrap();
        assert_eq!(back, m);
    }

    /// A strictly increasing response: times from `t_start` by the steps, values from
    /// `y_start` by the increments.
    fn monotone(t_start: f64, y_start: f64, steps: &[(f64, f64)]) -> (Vec<f64>, Vec<f64>) {
        let (mut t, mut y) = (t_start, y_start);
        let mut times = vec![t];
        let mut values = vec![y];
        for (dt, dy) in steps {
            t += dt;
            y += dy;
            times.push(t);
            values.push(y);
        }
        (times, values)
    }

    proptest! {
        /// Rounding: values reach |y| ≲ 200 + |offset/scale| ≤ 1.02e4 against increments
        /// ≥ 1e-3, so a crossing fraction moves by ≲ 1e-16·1e7 = 1e-9 of a step (≤ 1 s):
        /// times agree to 1e-7 s, values to 1e-9 of their magnitude.
        #[test]
        fn monotone_responses(
            steps in prop::collection::vec((1e-3f64..1.0, 1e-3f64..1.0), 1..200),
            t_start in -5.0f64..5.0,
            y_start in -10.0f64..10.0,
            scale in 0.01f64..100.0,
            negative in any::<bool>(),
            offset in -100.0f64..100.0,
            target in -10.0f64..10.0,
        ) {
            let (times, values) = monotone(t_start, y_start, &steps);
            let span = times[times.len() - 1] - times[0];
            let config = MetricsConfig { target: Some(target), ..MetricsConfig::default() };
            let m = response_metrics(&times, &values, &config).unwrap();
            let rise = m.rise_time.unwrap();
            prop_assert!((0.0..=span).contains(&rise), "rise {rise} outside [0, {span}]");
            prop_assert_eq!(m.overshoot_percent, Some(0.0));
            prop_assert_eq!(m.peak_time, span);
            if let Some(settling) = m.settling_time {
                prop_assert!((0.0..=span).contains(&settling));
            }
            let bare = MetricsConfig { settling_dwell: 0.0, ..config };
            let settling = response_metrics(&times, &values, &bare).unwrap().settling_time;
            prop_assert!(settling.is_some_and(|s| (0.0..=span).contains(&s)));

            // a·y + b: the same times, the values mapped, the error scaled by a.
            let a = if negative { -scale } else { scale };
            let mapped: Vec<f64> = values.iter().map(|y| a * y + offset).collect();
            let config_mapped = MetricsConfig { target: Some(a * target + offset), ..config };
            let n = response_metrics(&times, &mapped, &config_mapped).unwrap();
            let near = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol;
            prop_assert!(near(n.rise_time.unwrap(), rise, 1e-7));
            prop_assert_eq!(n.peak_time, m.peak_time);
            prop_assert_eq!(n.overshoot_percent, Some(0.0));
            match (n.settling_time, m.settling_time) {
                (Some(x), Some(y)) => prop_assert!(near(x, y, 1e-7)),
                (None, None) => {}
                // The dwell rule may only flip at its threshold.
                (x, y) => {
                    let t_s = x.or(y).unwrap_or(0.0);
                    prop_assert!(near(span - t_s, 0.1 * span, 1e-6), "{x:?} vs {y:?}");
                }
            }
            let size = 1e-9 * (a.abs() * m.min.abs().max(m.max.abs()) + offset.abs());
            prop_assert!(near(n.final_value, a * m.final_value + offset, size));
            let (low, high) = if negative { (m.max, m.min) } else { (m.min, m.max) };
            prop_assert!(near(n.min, a * low + offset, size));
            prop_assert!(near(n.max, a * high + offset, size));
            let error = m.steady_state_error.unwrap();
            prop_assert!(near(n.steady_state_error.unwrap(), a * error, size + 1e-9 * a.abs() * target.abs()));
        }
    }
}
