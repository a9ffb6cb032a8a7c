//! The steady-state iteration: Newton's method on the compiled right-hand side with its
//! symbolic Jacobian, damped by the natural monotonicity test, and pseudo-transient
//! continuation when Newton fails.
//!
//! States of a hydraulic model differ by orders of magnitude (pressures of 10⁷ Pa, velocities
//! of 10⁻¹ m/s), so every norm here is scaled: a state by its own size `s_i = max(|x_i|, floor)`,
//! a residual `dx_i/dt` by the same `s_i` (giving rates in 1/s). The Jacobian is judged
//! (its fastest rate, whether it is singular) after balancing, `D⁻¹·J·D` with `D` chosen so
//! that each state's row and column weigh the same (Osborne's iteration): every entry is then
//! in 1/s and comparable, which scaling by the states' sizes alone does not give for a state
//! at 0.

use crate::AnalysisError;
use crate::point::{Analysis, Method, unit_text};
use codegen::Workspace;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Tolerances and iteration limits of [`Analysis::steady`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SteadyConfig {
    /// Converged when every Newton correction is below `atol + rtol·|x_i|` (default 1e-10).
    pub rtol: f64,
    /// Absolute part of the test, in the states' SI units (default 1e-12).
    pub atol: f64,
    /// Newton iterations before the continuation takes over (default 50).
    pub max_newton: usize,
    /// Pseudo-transient steps before giving up (default 2 000).
    pub max_continuation: usize,
}

impl Default for SteadyConfig {
    fn default() -> Self {
        SteadyConfig {
            rtol: 1e-10,
            atol: 1e-12,
            max_newton: 50,
            max_continuation: 2000,
        }
    }
}

/// A converged iterate.
pub(crate) struct Found {
    pub(crate) x: Vec<f64>,
    pub(crate) method: Method,
    pub(crate) iterations: usize,
}

/// Below this scaled singular value ratio the Jacobian counts as singular.
const SINGULAR_RATIO: f64 = 1e-12;
/// The smallest state scale, SI: keeps the scaled norms finite for states at 0.
const SCALE_FLOOR: f64 = 1e-9;

/// The right-hand side and its Jacobian at the analysis's time and parameters.
struct System<'a> {
    analysis: &'a Analysis,
    ws: &'a mut Workspace,
    evaluations: usize,
}

impl System<'_> {
    fn n(&self) -> usize {
        self.analysis.compiled.n_states()
    }

    /// `f(x)`, or `None` when it is not finite (or the implicit loops fail there).
    fn f(&mut self, x: &[f64]) -> Option<DVector<f64>> {
        self.evaluations += 1;
        let a = self.analysis;
        let mut out = vec![0.0; self.n()];
        a.compiled
            .rhs(a.time, x, &a.p_all, &mut out, self.ws)
            .ok()?;
        out.iter()
            .all(|v| v.is_finite())
            .then(|| DVector::from_vec(out))
    }

    fn jacobian(&mut self, x: &[f64]) -> Option<DMatrix<f64>> {
        let a = self.analysis;
        let n = self.n();
        let mut out = vec![0.0; n * n];
        a.compiled
            .jacobian(a.time, x, &a.p_all, &mut out, self.ws)
            .ok()?;
        out.iter()
            .all(|v| v.is_finite())
            .then(|| DMatrix::from_row_slice(n, n, &out))
    }
}

/// The scaled RMS norm `‖v_i / s_i‖`.
fn norm(v: &DVector<f64>, s: &[f64]) -> f64 {
    let sum: f64 = v.iter().zip(s).map(|(v, s)| (v / s).powi(2)).sum();
    (sum / v.len().max(1) as f64).sqrt()
}

fn scales(x: &[f64], x0: &[f64]) -> Vec<f64> {
    x.iter()
        .zip(x0)
        .map(|(x, x0)| x.abs().max(x0.abs()).max(SCALE_FLOOR))
        .collect()
}

fn converged(dx: &DVector<f64>, x: &[f64], config: &SteadyConfig) -> bool {
    dx.iter()
        .zip(x)
        .all(|(d, x)| d.abs() <= config.atol + config.rtol * x.abs())
}

fn add(x: &[f64], dx: &DVector<f64>, lambda: f64) -> Vec<f64> {
    x.iter()
        .zip(dx.iter())
        .map(|(x, d)| x + lambda * d)
        .collect()
}

enum NewtonEnd {
    Converged { x: Vec<f64>, damped: bool },
    Failed { why: String },
}

/// Newton from `x`, each step shortened until the simplified correction at the trial point
/// (with the same factorisation) is smaller than the step: the natural monotonicity test,
/// which does not depend on how the states are scaled.
fn newton(
    system: &mut System<'_>,
    mut x: Vec<f64>,
    config: &SteadyConfig,
    iterations: &mut usize,
    max: usize,
) -> NewtonEnd {
    let x0 = system.analysis.x0.clone();
    let mut damped = false;
    for _ in 0..max {
        *iterations += 1;
        let (Some(f), Some(j)) = (system.f(&x), system.jacobian(&x)) else {
            return NewtonEnd::Failed {
                why: "the right-hand side is not finite at an iterate".into(),
            };
        };
        let lu = j.lu();
        let Some(dx) = lu.solve(&(-&f)) else {
            return NewtonEnd::Failed {
                why: "the Jacobian is singular at an iterate".into(),
            };
        };
        if converged(&dx, &x, config) {
            return NewtonEnd::Converged {
                x: add(&x, &dx, 1.0),
                damped,
            };
        }
        let mut lambda = 1.0;
        loop {
            let trial = add(&x, &dx, lambda);
            let s = scales(&trial, &x0);
            let simplified = system.f(&trial).and_then(|f| lu.solve(&(-f)));
            if let Some(simplified) = simplified
                && norm(&simplified, &s) <= (1.0 - lambda / 4.0) * norm(&dx, &s)
            {
                x = trial;
                break;
            }
            lambda /= 2.0;
            damped = true;
            if lambda < 1.0 / 1024.0 {
                return NewtonEnd::Failed {
                    why: "no Newton step of length ≥ 1/1024 reduces the correction".into(),
                };
            }
        }
    }
    NewtonEnd::Failed {
        why: format!("{max} Newton iterations"),
    }
}

/// Pseudo-transient continuation: implicit Euler steps `(I/Δt − J)·δ = f` from `x0`, `Δt`
/// growing as the residual falls (switched evolution relaxation), so the iterate follows
/// the transient toward a stable equilibrium and becomes Newton near it.
fn continuation(
    system: &mut System<'_>,
    config: &SteadyConfig,
    iterations: &mut usize,
) -> Result<Vec<f64>, (Vec<f64>, String)> {
    let x0 = system.analysis.x0.clone();
    let n = system.n();
    let mut x = x0.clone();
    let Some(mut f) = system.f(&x) else {
        return Err((
            x,
            "the right-hand side is not finite at the initial state".into(),
        ));
    };
    let Some(j) = system.jacobian(&x) else {
        return Err((x, "the Jacobian is not finite at the initial state".into()));
    };
    // The residual is measured in the balanced coordinates of the start, `D⁻¹·f`: fixed
    // weights, so that a state running away does not make its own residual look smaller.
    let (balanced, d) = balance(&j);
    let fastest = balanced.abs().row_sum().max();
    let mut dt = if fastest > 0.0 { 1.0 / fastest } else { 1e-3 };
    let mut residual = norm(&f, &d);
    for _ in 0..config.max_continuation {
        *iterations += 1;
        let Some(j) = system.jacobian(&x) else {
            return Err((x, "the Jacobian is not finite at an iterate".into()));
        };
        let m = DMatrix::identity(n, n) / dt - &j;
        let step = m.lu().solve(&f);
        let trial = step.as_ref().map(|d| add(&x, d, 1.0));
        let f_trial = trial.as_ref().and_then(|t| system.f(t));
        let (Some(trial), Some(f_trial)) = (trial, f_trial) else {
            dt /= 4.0;
            continue;
        };
        let new_residual = norm(&f_trial, &d);
        let ratio = if new_residual > 0.0 {
            residual / new_residual
        } else {
            10.0
        };
        dt *= ratio.clamp(0.5, 10.0);
        let long = dt * fastest > 1e4;
        let still = (f_trial.iter().zip(&trial))
            .all(|(f, x)| f.abs() <= fastest * (config.atol + config.rtol * x.abs()));
        if long && still && step.as_ref().is_some_and(|d| converged(d, &x, config)) {
            // A long step that changes nothing at a point that does not move is a steady
            // state, even where the Jacobian is singular (Newton cannot step there).
            return Ok(trial);
        }
        x = trial;
        f = f_trial;
        residual = new_residual;
        // Near the equilibrium the steps are long: finish with Newton.
        if long {
            let mut polish = 0;
            if let NewtonEnd::Converged { x: found, .. } =
                newton(system, x.clone(), config, &mut polish, 20)
            {
                *iterations += polish;
                return Ok(found);
            }
            *iterations += polish;
        }
    }
    Err((
        x,
        format!(
            "{} pseudo-transient steps, the last of {:.3e} s",
            config.max_continuation, dt
        ),
    ))
}

/// `(D⁻¹·J·D, D)` with each row's off-diagonal weight equal to its column's (Osborne's
/// balancing, ten sweeps; a state whose row or column is empty keeps its scale).
pub(crate) fn balance(j: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let n = j.nrows();
    let mut b = j.clone();
    let mut d = vec![1.0; n];
    for _ in 0..10 {
        for i in 0..n {
            let row: f64 = (0..n).filter(|&k| k != i).map(|k| b[(i, k)].abs()).sum();
            let column: f64 = (0..n).filter(|&k| k != i).map(|k| b[(k, i)].abs()).sum();
            if row > 0.0 && column > 0.0 && row.is_finite() && column.is_finite() {
                let f = (row / column).sqrt();
                d[i] *= f;
                for k in 0..n {
                    b[(i, k)] /= f;
                    b[(k, i)] *= f;
                }
            }
        }
    }
    (b, d)
}

/// Find the steady state (see [`Analysis::steady`]).
pub(crate) fn solve(analysis: &Analysis, ws: &mut Workspace) -> Result<Found, AnalysisError> {
    let config = &analysis.config.steady;
    let mut system = System {
        analysis,
        ws,
        evaluations: 0,
    };
    let mut iterations = 0;
    let x0 = analysis.x0.clone();
    let found = match newton(
        &mut system,
        x0.clone(),
        config,
        &mut iterations,
        config.max_newton,
    ) {
        NewtonEnd::Converged { x, damped } => Found {
            x,
            method: if damped {
                Method::DampedNewton
            } else {
                Method::Newton
            },
            iterations,
        },
        NewtonEnd::Failed { why: newton_why } => {
            match continuation(&mut system, config, &mut iterations) {
                Ok(x) => Found {
                    x,
                    method: Method::PseudoTransient,
                    iterations,
                },
                Err((x, why)) => {
                    let why = format!("Newton: {newton_why}; continuation: {why}");
                    return Err(not_converged(&mut system, &x, iterations, why));
                }
            }
        }
    };
    check_regular(&mut system, &found.x)?;
    Ok(found)
}

/// A steady state with a singular Jacobian is not isolated: report the states along the null
/// direction.
fn check_regular(system: &mut System<'_>, x: &[f64]) -> Result<(), AnalysisError> {
    let analysis = system.analysis;
    if x.is_empty() {
        return Ok(());
    }
    let Some(j) = system.jacobian(x) else {
        return Ok(());
    };
    let svd = balance(&j).0.svd(false, true);
    let sigma = &svd.singular_values;
    let (Some(v_t), Some(largest)) = (svd.v_t.as_ref(), sigma.iter().copied().reduce(f64::max))
    else {
        return Ok(());
    };
    let (k, smallest) =
        sigma
            .iter()
            .copied()
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |best, (k, v)| if v < best.1 { (k, v) } else { best },
            );
    if largest > 0.0 && smallest > SINGULAR_RATIO * largest {
        return Ok(());
    }
    let null = v_t.row(k);
    let peak = null.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let names = analysis.compiled.state_names();
    let involved: Vec<&str> = (names.iter().zip(null.iter()))
        .filter(|(_, v)| v.abs() >= 0.3 * peak)
        .map(|(n, _)| n.as_str())
        .collect();
    let free_position = involved.iter().any(|name| {
        analysis.model.states.iter().any(|state| {
            state.name == *name && matches!(state.kind, algebra::StateKind::Displacement)
        })
    });
    let hint = if free_position {
        " (a free integrator: a position with nothing, such as a spring, to fix it)"
    } else {
        " (a free integrator: nothing restores these states to one value)"
    };
    Err(AnalysisError::SingularJacobian {
        time: analysis.time,
        states: involved.join(", "),
        sigma: smallest,
        hint: hint.to_string(),
    })
}

fn not_converged(
    system: &mut System<'_>,
    x: &[f64],
    iterations: usize,
    why: String,
) -> AnalysisError {
    let analysis = system.analysis;
    let f = system.f(x);
    let residuals: Vec<String> = (analysis.compiled.state_names().iter().enumerate())
        .map(|(i, name)| {
            let value = f.as_ref().map_or(f64::NAN, |f| f[i]);
            let dimension = analysis.unit_of(name);
            let (rate, unit) = (unit_text(dimension, true), unit_text(dimension, false));
            format!(
                "  d{name}/dt = {value:.6e} {rate} at {name} = {:.6e} {unit}",
                x[i]
            )
        })
        .collect();
    AnalysisError::NotConverged {
        time: analysis.time,
        iterations,
        why,
        residuals: residuals.join("\n"),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn balancing_evens_out_rows_and_columns_and_keeps_the_eigenvalues() {
        // The valve–cylinder's Jacobian: entries of 10⁻⁵ against 10¹⁰.
        let j = DMatrix::from_row_slice(2, 2, &[-11.135, 8.0851e-6, -6.2928e9, -15.543]);
        let (b, d) = balance(&j);
        let off = (b[(0, 1)].abs(), b[(1, 0)].abs());
        assert!((off.0 - off.1).abs() < 1e-9 * off.0, "{b}");
        assert!((off.0 - (8.0851e-6_f64 * 6.2928e9).sqrt()).abs() < 1e-6 * off.0);
        assert_eq!((b[(0, 0)], b[(1, 1)]), (j[(0, 0)], j[(1, 1)]));
        // D⁻¹·J·D with the D it returns.
        for (r, c) in [(0, 1), (1, 0)] {
            assert!((b[(r, c)] - j[(r, c)] * d[c] / d[r]).abs() < 1e-9 * b[(r, c)].abs());
        }
        // An empty column (a free integrator) keeps its scale.
        let free = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0, 0.0]);
        assert_eq!(balance(&free).1, [1.0, 1.0]);
    }

    #[test]
    fn the_convergence_test_is_relative_and_absolute() {
        let config = SteadyConfig::default();
        let x = [1e7, 0.0];
        assert!(converged(
            &DVector::from_vec(vec![1e-4, 1e-13]),
            &x,
            &config
        ));
        assert!(!converged(&DVector::from_vec(vec![1e-2, 0.0]), &x, &config));
        assert!(!converged(
            &DVector::from_vec(vec![0.0, 1e-11]),
            &x,
            &config
        ));
    }
}
