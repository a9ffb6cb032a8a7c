//! The frequency response `G(jω) = C·(jωI − A)⁻¹·B + D` of one input to one output.
//!
//! `A` is reduced once to upper Hessenberg form `A = Q·H·Qᵀ` (orthogonal `Q`), so each
//! frequency costs one Hessenberg solve, `O(n²)`, instead of a dense factorisation, `O(n³)`:
//! `G(jω) = (C·Q)·(jωI − H)⁻¹·(Qᵀ·B) + D`.

use crate::AnalysisError;
use crate::linear::LinearModel;
use crate::point::unknown;
use nalgebra::Complex;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;

/// The response at one frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FrequencyPoint {
    /// The frequency, Hz.
    pub frequency_hz: f64,
    /// `|G(jω)|`, in the output's SI unit per the input's.
    pub magnitude: f64,
    /// `20·log10 |G(jω)|`, dB (re 1 SI unit of output per SI unit of input).
    pub magnitude_db: f64,
    /// `arg G(jω)`, degrees, unwrapped along the frequencies (the first in (−180°, 180°]).
    pub phase_deg: f64,
    /// `Re G(jω)`.
    pub real: f64,
    /// `Im G(jω)`.
    pub imag: f64,
}

/// The frequency response of one output to one input of a linear model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrequencyResponse {
    /// The input.
    pub input: String,
    /// The output.
    pub output: String,
    /// The unit of `|G|`: the output's SI unit over the input's (empty when unknown).
    pub unit: String,
    /// The response at each frequency, in the order given.
    pub points: Vec<FrequencyPoint>,
}

impl fmt::Display for FrequencyResponse {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" [{}]", self.unit)
        };
        writeln!(f, "frequency response {} → {}", self.input, self.output)?;
        writeln!(
            f,
            "  {:>12}  {:>14}  {:>10}  {:>10}",
            "f [Hz]",
            format!("|G|{unit}"),
            "|G| [dB]",
            "phase [°]"
        )?;
        for p in &self.points {
            writeln!(
                f,
                "  {:>12.5e}  {:>14.5e}  {:>10.3}  {:>10.3}",
                p.frequency_hz, p.magnitude, p.magnitude_db, p.phase_deg
            )?;
        }
        Ok(())
    }
}

/// `n` frequencies from `from` to `to` Hz, evenly spaced on a log scale (both ends included).
///
/// # Errors
/// [`AnalysisError::BadValue`] when `from` is not positive and finite, `from ≥ to`, or
/// `n < 2`.
pub fn log_frequencies(from: f64, to: f64, n: usize) -> Result<Vec<f64>, AnalysisError> {
    let bad = |why: String| AnalysisError::BadValue {
        what: "the frequency range".to_string(),
        why,
    };
    if !(from.is_finite() && to.is_finite() && from > 0.0) {
        return Err(bad(format!(
            "from {from} Hz to {to} Hz: both must be positive and finite"
        )));
    }
    if from >= to {
        return Err(bad(format!(
            "from {from} Hz is not below to {to} Hz; give --from < --to"
        )));
    }
    if n < 2 {
        return Err(bad(format!("{n} points: at least 2 are needed")));
    }
    let (l0, l1) = (from.log10(), to.log10());
    Ok((0..n)
        .map(|k| {
            if k == n - 1 {
                to
            } else {
                10f64.powf(l0 + (l1 - l0) * k as f64 / (n - 1) as f64)
            }
        })
        .collect())
}

/// `A` in Hessenberg form with the input column and output row carried along, ready for many
/// frequencies.
#[derive(Debug, Clone)]
pub struct Hessenberg {
    n: usize,
    /// `H`, row-major.
    h: Vec<f64>,
    /// `Qᵀ·b`.
    b: Vec<f64>,
    /// `c·Q`.
    c: Vec<f64>,
    d: f64,
}

impl Hessenberg {
    /// Reduce `A` of `model` and carry input `input`'s column of `B` and output `output`'s
    /// row of `C` along.
    ///
    /// # Errors
    /// An input or output the linear model does not have (with its names).
    pub fn new(
        model: &LinearModel,
        input: &str,
        output: &str,
    ) -> Result<Hessenberg, AnalysisError> {
        let names = |signals: &[crate::Signal]| -> Vec<String> {
            signals.iter().map(|s| s.name.clone()).collect()
        };
        let j = (model.inputs.iter().position(|s| s.name == input))
            .ok_or_else(|| unknown("input", input, &names(&model.inputs)))?;
        let i = (model.outputs.iter().position(|s| s.name == output))
            .ok_or_else(|| unknown("output", output, &names(&model.outputs)))?;
        let a = model.a.to_dmatrix();
        let n = a.nrows();
        let (q, h) = a.hessenberg().unpack();
        let b = nalgebra::DVector::from_fn(n, |r, _| model.b.values[r][j]);
        let c = nalgebra::RowDVector::from_fn(n, |_, k| model.c.values[i][k]);
        let qb = q.transpose() * b;
        let cq = c * q;
        Ok(Hessenberg {
            n,
            h: (0..n * n).map(|k| h[(k / n, k % n)]).collect(),
            b: qb.iter().copied().collect(),
            c: cq.iter().copied().collect(),
            d: model.d.values[i][j],
        })
    }

    /// `G(jω)` at `omega` rad/s, with `work` (`n²` complex values, resized as needed) for the
    /// elimination; `None` when `jωI − A` is singular (an eigenvalue at `jω`).
    pub fn response(&self, omega: f64, work: &mut Vec<Complex<f64>>) -> Option<Complex<f64>> {
        let n = self.n;
        work.clear();
        work.extend(self.h.iter().map(|&v| Complex::new(-v, 0.0)));
        work.extend(self.b.iter().map(|&v| Complex::new(v, 0.0)));
        let (m, rhs) = work.split_at_mut(n * n);
        for k in 0..n {
            m[k * n + k] += Complex::new(0.0, omega);
        }
        // Gaussian elimination: only the subdiagonal is below the diagonal, so each column
        // has one entry to eliminate, with a pivot choice between two rows.
        for k in 0..n.saturating_sub(1) {
            if m[(k + 1) * n + k].norm_sqr() > m[k * n + k].norm_sqr() {
                for col in k..n {
                    m.swap(k * n + col, (k + 1) * n + col);
                }
                rhs.swap(k, k + 1);
            }
            let pivot = m[k * n + k];
            if pivot == Complex::new(0.0, 0.0) {
                return None;
            }
            let factor = m[(k + 1) * n + k] / pivot;
            if factor != Complex::new(0.0, 0.0) {
                let (upper, lower) = m.split_at_mut((k + 1) * n);
                let row_k = &upper[k * n..k * n + n];
                let row_next = &mut lower[..n];
                for col in k + 1..n {
                    row_next[col] -= factor * row_k[col];
                }
                rhs[k + 1] = rhs[k + 1] - factor * rhs[k];
            }
            m[(k + 1) * n + k] = Complex::new(0.0, 0.0);
        }
        for k in (0..n).rev() {
            let mut sum = rhs[k];
            for col in k + 1..n {
                sum -= m[k * n + col] * rhs[col];
            }
            let pivot = m[k * n + k];
            if pivot == Complex::new(0.0, 0.0) {
                return None;
            }
            rhs[k] = sum / pivot;
        }
        let mut g = Complex::new(self.d, 0.0);
        for (c, z) in self.c.iter().zip(rhs.iter()) {
            g += z * *c;
        }
        g.is_finite().then_some(g)
    }
}

impl LinearModel {
    /// `G(jω)` of `output` to `input` at each frequency (Hz), magnitude and phase unwrapped
    /// along the list.
    ///
    /// # Errors
    /// An unknown input or output (with the names), a frequency that is negative or not
    /// finite, or an eigenvalue of `A` on the imaginary axis at a frequency asked for.
    pub fn frequency_response(
        &self,
        input: &str,
        output: &str,
        frequencies_hz: &[f64],
    ) -> Result<FrequencyResponse, AnalysisError> {
        let hessenberg = Hessenberg::new(self, input, output)?;
        let mut work = Vec::new();
        let mut points = Vec::with_capacity(frequencies_hz.len());
        let mut previous: Option<f64> = None;
        for &f in frequencies_hz {
            if !(f.is_finite() && f >= 0.0) {
                return Err(AnalysisError::BadValue {
                    what: "a frequency".to_string(),
                    why: format!("{f} Hz is not a finite frequency ≥ 0"),
                });
            }
            let g = hessenberg
                .response(2.0 * PI * f, &mut work)
                .ok_or_else(|| AnalysisError::BadValue {
                    what: format!("the response at {f} Hz"),
                    why: "jω is an eigenvalue of A (an undamped mode or a free integrator at this frequency)"
                        .to_string(),
                })?;
            let mut phase = g.arg().to_degrees();
            if let Some(p) = previous {
                phase -= 360.0 * ((phase - p) / 360.0).round();
            }
            previous = Some(phase);
            let magnitude = g.norm();
            points.push(FrequencyPoint {
                frequency_hz: f,
                magnitude,
                magnitude_db: 20.0 * magnitude.log10(),
                phase_deg: phase,
                real: g.re,
                imag: g.im,
            });
        }
        let unit_of = |signals: &[crate::Signal], name: &str| {
            signals
                .iter()
                .find(|s| s.name == name)
                .map(|s| s.unit.clone())
                .unwrap_or_default()
        };
        let (uy, uu) = (unit_of(&self.outputs, output), unit_of(&self.inputs, input));
        let unit = match (uy.is_empty(), uu.is_empty()) {
            (false, false) => format!("{uy}/{uu}"),
            _ => String::new(),
        };
        Ok(FrequencyResponse {
            input: input.to_string(),
            output: output.to_string(),
            unit,
            points,
        })
    }
}
