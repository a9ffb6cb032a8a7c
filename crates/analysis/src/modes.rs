//! The modes of a linear model: the eigenvalues of `A` with, per mode, the book's natural
//! frequency and damping ratio (or a time constant) and the states that take part.

use crate::AnalysisError;
use crate::linear::LinearModel;
use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::fmt;

/// One mode: a real eigenvalue, or a complex pair (given once, with `imag > 0`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// The real part of the eigenvalue, 1/s.
    pub real: f64,
    /// The imaginary part, rad/s (≥ 0; a pair stands for `real ± imag·i`).
    pub imag: f64,
    /// For a pair: the undamped natural frequency `ωn = |λ|`, rad/s.
    pub natural_frequency: Option<f64>,
    /// For a pair: `ωn/2π`, Hz.
    pub natural_frequency_hz: Option<f64>,
    /// For a pair: the damping ratio `ζ = −Re λ / |λ|` (negative: growing).
    pub damping_ratio: Option<f64>,
    /// For a real mode `λ ≠ 0`: the time constant `−1/λ`, s (negative: growing as `e^{t/|τ|}`).
    pub time_constant: Option<f64>,
    /// Whether the mode decays (`Re λ < 0`).
    pub stable: bool,
    /// The share each state takes in the mode, largest first (participation factors
    /// `|w_i·v_i|` of the right and left eigenvectors, normalised to sum 1: unlike the
    /// eigenvector alone they do not depend on the states' units).
    pub participation: Vec<(String, f64)>,
}

impl Mode {
    /// The states with a share of at least `threshold`, largest first.
    pub fn main_states(&self, threshold: f64) -> Vec<&str> {
        self.participation
            .iter()
            .filter(|(_, p)| *p >= threshold)
            .map(|(n, _)| n.as_str())
            .collect()
    }
}

/// The modes of a linear model, slowest (smallest `|λ|`) first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Modes {
    /// The modes.
    pub modes: Vec<Mode>,
}

impl fmt::Display for Modes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "modes (eigenvalues of A), slowest first:")?;
        writeln!(
            f,
            "  {:>26}  {:>12}  {:>10}  {:>8}  {:>11}  states taking part (share ≥ 10 %)",
            "λ [1/s]", "ωn [rad/s]", "fn [Hz]", "ζ", "τ [s]"
        )?;
        for m in &self.modes {
            let lambda = if m.imag > 0.0 {
                format!("{:.4e} ± {:.4e}i", m.real, m.imag)
            } else {
                format!("{:.4e}", m.real)
            };
            let opt =
                |v: Option<f64>, p: usize| v.map_or("–".to_string(), |v| format!("{v:.p$}"));
            let tau = m
                .time_constant
                .map_or("–".to_string(), |v| format!("{v:.4e}"));
            let states: Vec<String> = (m.participation.iter())
                .filter(|(_, p)| *p >= 0.1)
                .map(|(n, p)| format!("{n} {:.0} %", p * 100.0))
                .collect();
            writeln!(
                f,
                "  {lambda:>26}  {:>12}  {:>10}  {:>8}  {tau:>11}  {}{}",
                opt(m.natural_frequency, 2),
                opt(m.natural_frequency_hz, 3),
                opt(m.damping_ratio, 4),
                states.join(", "),
                if m.real > 0.0 {
                    " (growing)"
                } else if m.real == 0.0 {
                    " (not decaying)"
                } else {
                    ""
                }
            )?;
        }
        Ok(())
    }
}

/// An imaginary part this small against `|λ|` counts as a real eigenvalue.
const REAL_RATIO: f64 = 1e-10;

impl LinearModel {
    /// The eigenvalues of `A` (nalgebra's real Schur form) grouped into modes.
    ///
    /// # Errors
    /// [`AnalysisError::Eigenvalues`] when the Schur iteration does not converge.
    pub fn modes(&self) -> Result<Modes, AnalysisError> {
        // Balanced first (a diagonal similarity: the same eigenvalues and participation
        // factors): hydraulic models mix entries of 10⁻⁶ and 10¹⁰, which costs the Schur
        // iteration and the eigenvectors their accuracy otherwise.
        let a = crate::steady::balance(&self.a.to_dmatrix()).0;
        let n = a.nrows();
        if n == 0 {
            return Ok(Modes { modes: Vec::new() });
        }
        let schur = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 10_000)
            .ok_or(AnalysisError::Eigenvalues)?;
        let mut eigenvalues: Vec<Complex<f64>> =
            schur.complex_eigenvalues().iter().copied().collect();
        eigenvalues.sort_by(|x, y| {
            (x.norm(), x.im)
                .partial_cmp(&(y.norm(), y.im))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        let names: Vec<&str> = self.states.iter().map(|s| s.name.as_str()).collect();
        let mut modes = Vec::new();
        for lambda in eigenvalues {
            let magnitude = lambda.norm();
            let real = lambda.im.abs() <= REAL_RATIO * magnitude;
            if !real && lambda.im < 0.0 {
                continue;
            }
            let participation = participation(&a, lambda, &names);
            let (natural_frequency, damping_ratio, time_constant) = if real {
                (None, None, (lambda.re != 0.0).then(|| -1.0 / lambda.re))
            } else {
                (Some(magnitude), Some(-lambda.re / magnitude), None)
            };
            modes.push(Mode {
                real: lambda.re,
                imag: if real { 0.0 } else { lambda.im },
                natural_frequency,
                natural_frequency_hz: natural_frequency.map(|w| w / (2.0 * std::f64::consts::PI)),
                damping_ratio,
                time_constant,
                stable: lambda.re < 0.0,
                participation,
            });
        }
        Ok(Modes { modes })
    }
}

/// The participation factors of the mode `λ`: right and left eigenvectors by inverse
/// iteration on `A − μI` (μ a hair off λ so that the shifted matrix factorises), then
/// `|w_i·v_i|` normalised to sum 1, largest first (ties in state order).
fn participation(a: &DMatrix<f64>, lambda: Complex<f64>, names: &[&str]) -> Vec<(String, f64)> {
    let n = a.nrows();
    // The shift is relative to |λ| (to the matrix's size for λ = 0), far closer to λ than to
    // any other eigenvalue not within 10⁻⁸ of it.
    let scale = if lambda.norm() > 0.0 {
        lambda.norm()
    } else {
        a.abs().max().max(f64::MIN_POSITIVE) * 1e-4
    };
    let mu = lambda + Complex::new(scale * 1e-8, scale * 1e-8);
    let complex = a.map(|v| Complex::new(v, 0.0));
    let shifted = |m: &DMatrix<Complex<f64>>| m - DMatrix::from_diagonal_element(n, n, mu);
    let right = inverse_iteration(shifted(&complex));
    let left = inverse_iteration(shifted(&complex.transpose()));
    let (Some(v), Some(w)) = (right, left) else {
        return names.iter().map(|n| ((*n).to_string(), f64::NAN)).collect();
    };
    let shares: Vec<f64> = v
        .iter()
        .zip(w.iter())
        .map(|(v, w)| (v * w).norm())
        .collect();
    let total: f64 = shares.iter().sum();
    let mut out: Vec<(String, f64)> = (names.iter().zip(&shares))
        .map(|(n, s)| {
            (
                (*n).to_string(),
                if total > 0.0 { s / total } else { f64::NAN },
            )
        })
        .collect();
    out.sort_by(|x, y| y.1.partial_cmp(&x.1).unwrap_or(std::cmp::Ordering::Equal));
    out
}

/// Three steps of inverse iteration on `m` from a vector of ones, normalised each time.
fn inverse_iteration(m: DMatrix<Complex<f64>>) -> Option<DVector<Complex<f64>>> {
    let n = m.nrows();
    let lu = m.lu();
    let mut v = DVector::from_element(n, Complex::new(1.0, 0.0));
    for _ in 0..3 {
        v = lu.solve(&v)?;
        let norm = v.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        v /= Complex::new(norm, 0.0);
    }
    Some(v)
}
