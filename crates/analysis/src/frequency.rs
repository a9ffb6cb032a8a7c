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
        if n == 0 {
            // No states: the response is the feedthrough alone.
            return Ok(Hessenberg {
                n,
                h: Vec::new(),
                b: Vec::new(),
                c: Vec::new(),
                d: model.d.values[i][j],
            });
        }
        // Balance first (B = D⁻¹·A·D, b' = D⁻¹·b, c' = c·D: the same transfer function). A
        // hydraulic model mixes entries of 1e-6 and 1e13 (compliances against bulk moduli),
        // and without balancing the Hessenberg reduction's rounding, relative to ‖A‖, swamps
        // the small entries: a 51-state line's response was 4 % off at 0.1 Hz.
        let (a, scales) = crate::steady::balance(&a);
        let (q, h) = a.hessenberg().unpack();
        let b = nalgebra::DVector::from_fn(n, |r, _| model.b.values[r][j] / scales[r]);
        let c = nalgebra::RowDVector::from_fn(n, |_, k| model.c.values[i][k] * scales[k]);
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
                let above = rhs[k];
                rhs[k + 1] -= factor * above;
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

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::{Matrix, Signal};
    use nalgebra::{DMatrix, DVector};

    fn matrix(rows: usize, columns: usize, values: &[f64]) -> Matrix {
        Matrix {
            title: String::new(),
            rows: (0..rows).map(|i| format!("r{i}")).collect(),
            row_units: vec![String::new(); rows],
            columns: (0..columns).map(|j| format!("c{j}")).collect(),
            column_units: vec![String::new(); columns],
            values: (0..rows)
                .map(|r| values[r * columns..(r + 1) * columns].to_vec())
                .collect(),
            units: vec![vec![String::new(); columns]; rows],
        }
    }

    fn signals(prefix: &str, n: usize) -> Vec<Signal> {
        (0..n)
            .map(|i| Signal {
                name: format!("{prefix}{i}"),
                unit: String::new(),
                value: 0.0,
            })
            .collect()
    }

    /// `c·(jωI − A)⁻¹·b` at `f` Hz by a dense complex LU (`a` row-major, `n × n`).
    fn dense_response(a: &[f64], b: &[f64], c: &[f64], f: f64) -> Complex<f64> {
        let n = b.len();
        let dense_a = DMatrix::from_row_slice(n, n, a);
        let w = 2.0 * PI * f;
        let m = DMatrix::from_fn(n, n, |r, k| {
            Complex::new(-dense_a[(r, k)], if r == k { w } else { 0.0 })
        });
        let z = m
            .lu()
            .solve(&DVector::from_fn(n, |r, _| Complex::new(b[r], 0.0)))
            .unwrap();
        z.iter().zip(c).map(|(z, c)| z * *c).sum()
    }

    /// A 7-state system with entries from a fixed linear congruential sequence, its response
    /// against a dense complex solve of `(jωI − A)·z = b`.
    #[test]
    fn hessenberg_solve_equals_a_dense_solve() {
        let n = 7;
        let mut seed: u64 = 12345;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let a: Vec<f64> = (0..n * n).map(|_| next()).collect();
        let b: Vec<f64> = (0..n).map(|_| next()).collect();
        let c: Vec<f64> = (0..n).map(|_| next()).collect();
        let model = LinearModel {
            time: 0.0,
            states: signals("x", n),
            inputs: signals("u", 1),
            outputs: signals("y", 1),
            a: matrix(n, n, &a),
            b: matrix(n, 1, &b),
            c: matrix(1, n, &c),
            d: matrix(1, 1, &[0.25]),
        };
        let frequencies = [0.0, 0.01, 0.3, 1.0, 7.0];
        let response = model.frequency_response("u0", "y0", &frequencies).unwrap();
        for (p, &f) in response.points.iter().zip(&frequencies) {
            let g = dense_response(&a, &b, &c, f) + 0.25;
            assert!(
                (Complex::new(p.real, p.imag) - g).norm() < 1e-12 * g.norm().max(1.0),
                "{f} Hz"
            );
            assert!((p.magnitude - g.norm()).abs() < 1e-12 * g.norm().max(1.0));
        }
        let err = model
            .frequency_response("u1", "y0", &frequencies)
            .unwrap_err();
        assert_eq!(err.to_string(), "no input `u1`; the inputs are: u0");
    }

    /// A badly scaled system (the states' scales from 1e-6 to 1e6, as pressures next to
    /// volumes) has the transfer function of the well-scaled one it came from: the response
    /// of `S⁻¹·A·S`, `S⁻¹·b`, `c·S` equals a dense solve on `A`, `b`, `c`.
    #[test]
    fn a_badly_scaled_system_answers_as_its_well_scaled_twin() {
        let n = 12;
        let mut seed: u64 = 777;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        // Stable: a random matrix shifted left of the imaginary axis.
        let a: Vec<f64> = (0..n * n)
            .map(|k| next() - if k / n == k % n { 3.0 } else { 0.0 })
            .collect();
        let b: Vec<f64> = (0..n).map(|_| next()).collect();
        let c: Vec<f64> = (0..n).map(|_| next()).collect();
        let scale: Vec<f64> = (0..n)
            .map(|k| 10f64.powf(-6.0 + 12.0 * k as f64 / (n - 1) as f64))
            .collect();
        let scaled_a: Vec<f64> = (0..n * n)
            .map(|k| a[k] * scale[k % n] / scale[k / n])
            .collect();
        let scaled_b: Vec<f64> = (0..n).map(|r| b[r] / scale[r]).collect();
        let scaled_c: Vec<f64> = (0..n).map(|k| c[k] * scale[k]).collect();
        let model = LinearModel {
            time: 0.0,
            states: signals("x", n),
            inputs: signals("u", 1),
            outputs: signals("y", 1),
            a: matrix(n, n, &scaled_a),
            b: matrix(n, 1, &scaled_b),
            c: matrix(1, n, &scaled_c),
            d: matrix(1, 1, &[0.0]),
        };
        let frequencies = [0.0, 0.01, 0.1, 1.0, 10.0, 100.0];
        let response = model.frequency_response("u0", "y0", &frequencies).unwrap();
        for (p, &f) in response.points.iter().zip(&frequencies) {
            let g = dense_response(&a, &b, &c, f);
            assert!(
                (Complex::new(p.real, p.imag) - g).norm() < 1e-9 * g.norm(),
                "{f} Hz: {} {} against {g}",
                p.real,
                p.imag
            );
        }
    }

    #[test]
    fn phase_is_unwrapped_along_the_frequencies() {
        // Three identical lags 1/(1 + s) in series: the phase runs from 0 to −270°, past −180°.
        let a = [-1.0, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 1.0, -1.0];
        let model = LinearModel {
            time: 0.0,
            states: signals("x", 3),
            inputs: signals("u", 1),
            outputs: signals("y", 1),
            a: matrix(3, 3, &a),
            b: matrix(3, 1, &[1.0, 0.0, 0.0]),
            c: matrix(1, 3, &[0.0, 0.0, 1.0]),
            d: matrix(1, 1, &[0.0]),
        };
        let frequencies = log_frequencies(0.001, 100.0, 200).unwrap();
        let response = model.frequency_response("u0", "y0", &frequencies).unwrap();
        for (p, &f) in response.points.iter().zip(&frequencies) {
            let w = 2.0 * PI * f;
            let expected = -3.0 * w.atan().to_degrees();
            assert!((p.phase_deg - expected).abs() < 1e-9, "{f} Hz: {p:?}");
            let db = -30.0 * (1.0 + w * w).log10();
            assert!((p.magnitude_db - db).abs() < 1e-9);
        }
        assert!(response.points.last().unwrap().phase_deg < -260.0);
    }

    #[test]
    fn without_states_the_response_is_the_feedthrough() {
        let model = LinearModel {
            time: 0.0,
            states: Vec::new(),
            inputs: signals("u", 1),
            outputs: signals("y", 1),
            a: matrix(0, 0, &[]),
            b: matrix(0, 1, &[]),
            c: matrix(1, 0, &[]),
            d: matrix(1, 1, &[-2.0]),
        };
        let response = model.frequency_response("u0", "y0", &[0.0, 50.0]).unwrap();
        for p in &response.points {
            assert_eq!((p.magnitude, p.phase_deg), (2.0, 180.0));
        }
    }

    #[test]
    fn log_frequencies_span_the_range_and_refuse_bad_ones() {
        let f = log_frequencies(0.1, 1000.0, 5).unwrap();
        assert_eq!(f.len(), 5);
        assert_eq!((f[0], f[4]), (0.1, 1000.0));
        assert!((f[2] - 10.0).abs() < 1e-12);
        for (from, to, n) in [(10.0, 1.0, 5), (1.0, 1.0, 5), (0.0, 1.0, 5), (1.0, 10.0, 1)] {
            assert!(log_frequencies(from, to, n).is_err(), "{from} {to} {n}");
        }
        let err = log_frequencies(f64::NAN, 1.0, 5).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("the frequency range: from NaN Hz"),
            "{err}"
        );
    }
}
