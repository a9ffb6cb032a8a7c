//! The small-signal check: a simulation of the nonlinear model with a small sine on one input
//! about the operating point, its output's amplitude and phase fitted from the trajectory, set
//! against the linear model's prediction.

use crate::AnalysisError;
use crate::linear::LinearModel;
use crate::point::{Analysis, OperatingPoint, unknown};
use expr::Func;
use nalgebra::{Matrix4, Vector4};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Periods fitted after the transient.
const FIT_PERIODS: usize = 4;
/// Output samples per period.
const SAMPLES_PER_PERIOD: usize = 64;

/// One frequency of the small-signal check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SineCheck {
    /// The frequency, Hz.
    pub frequency_hz: f64,
    /// The sine's amplitude on the input, SI.
    pub amplitude: f64,
    /// The gain fitted from the simulation: output amplitude / input amplitude.
    pub simulated_gain: f64,
    /// The phase fitted from the simulation, degrees in (−180°, 180°].
    pub simulated_phase_deg: f64,
    /// `|G(jω)|` of the linear model.
    pub linear_gain: f64,
    /// `arg G(jω)` of the linear model, degrees in (−180°, 180°].
    pub linear_phase_deg: f64,
    /// The time simulated before the fitted periods, s.
    pub settle_time: f64,
}

impl Analysis {
    /// Simulate the model from `point` with `input` = its value at the point
    /// `+ amplitude·sin(2π·f·t)` and fit `output` over the last four periods (offset, drift,
    /// sine and cosine by least squares), against `linear`'s `G(jω)` (linearised at `point`).
    ///
    /// The transient is given five time constants of the slowest decaying mode (at least two
    /// periods, at most `max_settle` seconds) to die out first.
    ///
    /// # Errors
    /// An unknown input or output, a non-positive frequency or amplitude, or the simulation's
    /// failure.
    pub fn sine_check(
        &self,
        point: &OperatingPoint,
        linear: &LinearModel,
        (input, output): (&str, &str),
        (frequency_hz, amplitude): (f64, f64),
        max_settle: f64,
    ) -> Result<SineCheck, AnalysisError> {
        if !(frequency_hz > 0.0 && frequency_hz.is_finite() && amplitude.is_finite()) {
            return Err(AnalysisError::BadValue {
                what: "the sine check".to_string(),
                why: format!("a frequency of {frequency_hz} Hz and an amplitude of {amplitude}"),
            });
        }
        let g = linear
            .frequency_response(input, output, &[frequency_hz])?
            .points[0];
        let mut model = self.model.clone().into_model();
        let index = (model.inputs.iter().position(|d| d.name == input))
            .ok_or_else(|| unknown("input", input, &[input]))?;
        let u0 = point.value(input).unwrap_or(0.0);
        let pool = &mut model.pool;
        let args = [
            pool.var("t"),
            pool.num(amplitude),
            pool.num(frequency_hz),
            pool.num(0.0),
            pool.num(u0),
        ];
        model.inputs[index].value = pool.call(Func::Sine, &args);

        let modes = linear.modes()?;
        let slowest = (modes.modes.iter())
            .filter(|m| m.real < 0.0)
            .map(|m| -m.real)
            .fold(f64::INFINITY, f64::min);
        let period = 1.0 / frequency_hz;
        let settle = (5.0 / slowest).min(max_settle).max(2.0 * period);
        let settle_periods = (settle / period).ceil() as usize;
        let periods = settle_periods + FIT_PERIODS;
        let t_end = periods as f64 * period;

        let simulator = design::Simulator::new(
            &model,
            &design::SimulatorConfig::with_backend(self.config.backend),
        )?;
        let mut run = design::RunInput::new(t_end).with_points(periods * SAMPLES_PER_PERIOD + 1);
        run.solve.rtol = solve::Tolerance::Scalar(1e-10);
        run.solve.atol = solve::Tolerance::Scalar(1e-14);
        run.solve.h_max = Some(period / 16.0);
        run.parameters = self.config.parameters.clone();
        for q in &point.states {
            run.initial.insert(q.name.clone(), q.value);
        }
        let sim = simulator.run(&run)?;
        let y = sim.column(output).ok_or_else(|| {
            let names: Vec<&str> = sim.columns.iter().map(|c| c.name.as_str()).collect();
            unknown("output", output, &names)
        })?;
        let first = settle_periods * SAMPLES_PER_PERIOD;
        let window = first..first + FIT_PERIODS * SAMPLES_PER_PERIOD;
        let (sin, cos) = fit(
            &sim.times[window.clone()],
            &y[window],
            2.0 * PI * frequency_hz,
        );
        Ok(SineCheck {
            frequency_hz,
            amplitude,
            simulated_gain: sin.hypot(cos) / amplitude.abs(),
            simulated_phase_deg: cos.atan2(sin).to_degrees()
                + if amplitude < 0.0 { 180.0 } else { 0.0 },
            linear_gain: g.magnitude,
            linear_phase_deg: g.imag.atan2(g.real).to_degrees(),
            settle_time: settle_periods as f64 * period,
        })
    }
}

/// Least squares of `y ≈ c0 + c1·(t − t̄) + a·sin(ωt) + b·cos(ωt)`: gives `(a, b)`, so that
/// the sine part is `√(a² + b²)·sin(ωt + atan2(b, a))`. The drift term absorbs what is left of
/// a slow transient.
fn fit(t: &[f64], y: &[f64], omega: f64) -> (f64, f64) {
    let mean = t.iter().sum::<f64>() / t.len() as f64;
    let mut normal = Matrix4::<f64>::zeros();
    let mut rhs = Vector4::<f64>::zeros();
    for (&t, &y) in t.iter().zip(y) {
        let row = Vector4::new(1.0, t - mean, (omega * t).sin(), (omega * t).cos());
        normal += row * row.transpose();
        rhs += row * y;
    }
    match normal.lu().solve(&rhs) {
        Some(c) => (c[2], c[3]),
        None => (f64::NAN, f64::NAN),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_sine_on_an_offset_and_a_drift() {
        let omega = 2.0 * PI * 5.0;
        let t: Vec<f64> = (0..256).map(|k| 1.0 + f64::from(k) * 0.2 / 256.0).collect();
        let y: Vec<f64> = (t.iter())
            .map(|&t| 7.0 + 0.3 * (t - 1.1) + 0.02 * (omega * t - 0.7).sin())
            .collect();
        let (a, b) = fit(&t, &y, omega);
        assert!((a.hypot(b) - 0.02).abs() < 1e-12, "{a} {b}");
        assert!((b.atan2(a) + 0.7).abs() < 1e-9, "{a} {b}");
    }
}
