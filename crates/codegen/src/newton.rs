//! Nonlinear algebraic loops: damped Newton on each implicit block with its compiled Jacobian,
//! small dense LU factorisations, and the implicit-function derivative `dz/dx` for the total
//! Jacobian.

use crate::error::CodegenError;
use crate::program::{Args, FunctionId, Program, Scratch};
use serde::{Deserialize, Serialize};

/// Options of the Newton iteration on implicit blocks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NewtonConfig {
    /// Iterations per solve before giving up.
    pub max_iterations: usize,
    /// Converged when every Newton step `|Δz_i| <= rtol·|z_i| + atol`.
    pub rtol: f64,
    /// See `rtol`.
    pub atol: f64,
    /// The smallest damping factor the line search tries before taking the step anyway.
    pub min_damping: f64,
}

impl Default for NewtonConfig {
    fn default() -> Self {
        NewtonConfig {
            max_iterations: 50,
            rtol: 1e-12,
            atol: 1e-14,
            min_damping: 1.0 / 1024.0,
        }
    }
}

/// One implicit block as compiled: residual and Jacobian functions over the model's layout.
#[derive(Debug, Clone)]
pub(crate) struct Block {
    /// `g(t, x, p, z)`, one output per unknown of the block.
    pub(crate) residual: FunctionId,
    /// `∂g/∂z_block`, one output per entry of `pattern`.
    pub(crate) jacobian: FunctionId,
    /// `(row, column)` of each Jacobian entry, within the block.
    pub(crate) pattern: Vec<(u32, u32)>,
    /// Index of the block's first unknown in `z`.
    pub(crate) offset: usize,
    /// The block's starting point when the warm start fails.
    pub(crate) initial_guess: Vec<f64>,
    /// The unknowns' names, comma-separated (for errors).
    pub(crate) unknowns: String,
}

impl Block {
    pub(crate) fn len(&self) -> usize {
        self.initial_guess.len()
    }
}

/// Buffers of the Newton iteration, sized for the largest block.
#[derive(Debug, Clone, Default)]
pub(crate) struct NewtonBuffers {
    residual: Vec<f64>,
    trial: Vec<f64>,
    step: Vec<f64>,
    saved: Vec<f64>,
    values: Vec<f64>,
    matrix: Vec<f64>,
    pivots: Vec<usize>,
    /// Newton iterations done since the workspace was made.
    pub(crate) iterations: u64,
}

impl NewtonBuffers {
    pub(crate) fn new(blocks: &[Block]) -> Self {
        let n = blocks.iter().map(Block::len).max().unwrap_or(0);
        let nnz = blocks.iter().map(|b| b.pattern.len()).max().unwrap_or(0);
        NewtonBuffers {
            residual: vec![0.0; n],
            trial: vec![0.0; n],
            step: vec![0.0; n],
            saved: vec![0.0; n],
            values: vec![0.0; nnz],
            matrix: vec![0.0; n * n],
            pivots: vec![0; n],
            iterations: 0,
        }
    }
}

/// What one block solve needs besides the block.
pub(crate) struct Solve<'a> {
    pub(crate) program: &'a Program,
    pub(crate) config: &'a NewtonConfig,
    pub(crate) index: usize,
    pub(crate) t: f64,
    pub(crate) x: &'a [f64],
    pub(crate) p: &'a [f64],
}

/// Solve block `solve.index` for its unknowns in `z` (warm-started from their current values,
/// then from the block's initial guess if that fails).
pub(crate) fn solve_block(
    solve: &Solve<'_>,
    block: &Block,
    z: &mut [f64],
    buffers: &mut NewtonBuffers,
    scratch: &mut Scratch,
) -> Result<(), CodegenError> {
    let range = block.offset..block.offset + block.len();
    let first = newton(solve, block, z, buffers, scratch);
    match first {
        Ok(()) => Ok(()),
        Err(_) if z[range.clone()] != block.initial_guess[..] => {
            z[range].copy_from_slice(&block.initial_guess);
            newton(solve, block, z, buffers, scratch)
        }
        Err(e) => Err(e),
    }
}

fn max_abs(values: &[f64]) -> f64 {
    values.iter().fold(
        0.0,
        |m: f64, v| if v.is_nan() { f64::NAN } else { m.max(v.abs()) },
    )
}

/// The damped Newton iteration from the current `z`.
fn newton(
    solve: &Solve<'_>,
    block: &Block,
    z: &mut [f64],
    buf: &mut NewtonBuffers,
    scratch: &mut Scratch,
) -> Result<(), CodegenError> {
    let n = block.len();
    let range = block.offset..block.offset + n;
    let fail = |residual: f64, iterations: usize, reason: &str| CodegenError::NewtonFailed {
        block: solve.index,
        unknowns: block.unknowns.clone(),
        time: solve.t,
        residual,
        iterations,
        reason: reason.to_string(),
    };
    let mut norm = residual(solve, block, z, &mut buf.residual, scratch)?;
    let mut nudges = 0;
    for iteration in 0..solve.config.max_iterations {
        if !norm.is_finite() {
            return Err(fail(norm, iteration, "non-finite residual"));
        }
        if norm == 0.0 {
            return Ok(());
        }
        buf.iterations += 1;
        let args = Args {
            t: solve.t,
            x: solve.x,
            p: solve.p,
            z,
        };
        let values = &mut buf.values[..block.pattern.len()];
        solve.program.eval(block.jacobian, args, values, scratch)?;
        let matrix = &mut buf.matrix[..n * n];
        scatter(matrix, n, &block.pattern, values);
        if !lu_factor(matrix, n, &mut buf.pivots[..n]) {
            // A kink (ssqrt has an infinite slope at 0) or a singular point: nudge the
            // unknowns and try again, a few times.
            if nudges == 3 {
                return Err(fail(norm, iteration, "singular Jacobian"));
            }
            nudges += 1;
            for v in &mut z[range.clone()] {
                *v += 1e-8 * v.abs().max(1.0);
            }
            norm = residual(solve, block, z, &mut buf.residual, scratch)?;
            continue;
        }
        buf.step[..n].copy_from_slice(&buf.residual[..n]);
        lu_solve(matrix, n, &buf.pivots[..n], &mut buf.step[..n]);
        let config = solve.config;
        let converged = (0..n)
            .all(|i| buf.step[i].abs() <= config.rtol * z[block.offset + i].abs() + config.atol);
        if converged {
            for (v, dv) in z[range.clone()].iter_mut().zip(&buf.step[..n]) {
                *v -= dv;
            }
            return Ok(());
        }
        norm = match line_search(solve, block, z, buf, scratch, norm)? {
            Some(norm) => norm,
            None => {
                return Err(fail(
                    norm,
                    iteration + 1,
                    "no finite residual along the Newton step",
                ));
            }
        };
    }
    Err(fail(norm, solve.config.max_iterations, "no convergence"))
}

/// `max |g(z)|` of the block, with `g` written to `out`.
fn residual(
    solve: &Solve<'_>,
    block: &Block,
    z: &[f64],
    out: &mut [f64],
    scratch: &mut Scratch,
) -> Result<f64, CodegenError> {
    let out = &mut out[..block.len()];
    let args = Args {
        t: solve.t,
        x: solve.x,
        p: solve.p,
        z,
    };
    solve.program.eval(block.residual, args, out, scratch)?;
    Ok(max_abs(out))
}

/// Take `z - λ·step`, halving `λ` from 1 until the residual decreases; below the minimum
/// damping the step is taken if its residual is finite. Returns the new residual norm (the
/// residual itself in `buf.residual`), or `None` (and `z` unchanged) if no finite residual
/// was found.
fn line_search(
    solve: &Solve<'_>,
    block: &Block,
    z: &mut [f64],
    buf: &mut NewtonBuffers,
    scratch: &mut Scratch,
    norm: f64,
) -> Result<Option<f64>, CodegenError> {
    let n = block.len();
    let range = block.offset..block.offset + n;
    buf.saved[..n].copy_from_slice(&z[range.clone()]);
    let mut damping = 1.0;
    loop {
        for i in 0..n {
            z[block.offset + i] = buf.saved[i] - damping * buf.step[i];
        }
        let trial = residual(solve, block, z, &mut buf.trial, scratch)?;
        let last = damping <= solve.config.min_damping;
        if trial < norm || (last && trial.is_finite()) {
            buf.residual[..n].copy_from_slice(&buf.trial[..n]);
            return Ok(Some(trial));
        }
        if last {
            z[range].copy_from_slice(&buf.saved[..n]);
            return Ok(None);
        }
        damping *= 0.5;
    }
}

/// Dense row-major `n×n` from sparse `(row, column)` entries.
pub(crate) fn scatter(dense: &mut [f64], cols: usize, pattern: &[(u32, u32)], values: &[f64]) {
    dense.fill(0.0);
    for (&(r, c), &v) in pattern.iter().zip(values) {
        dense[r as usize * cols + c as usize] = v;
    }
}

/// LU factorisation with partial pivoting, in place (row-major `n×n`); `false` if a pivot is
/// zero or not finite.
pub(crate) fn lu_factor(a: &mut [f64], n: usize, pivots: &mut [usize]) -> bool {
    for k in 0..n {
        let (mut p, mut best) = (k, a[k * n + k].abs());
        for r in k + 1..n {
            let v = a[r * n + k].abs();
            if v > best || v.is_nan() {
                (p, best) = (r, v);
            }
        }
        if best == 0.0 || !best.is_finite() {
            return false;
        }
        pivots[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let pivot = a[k * n + k];
        for r in k + 1..n {
            let factor = a[r * n + k] / pivot;
            a[r * n + k] = factor;
            for j in k + 1..n {
                a[r * n + j] -= factor * a[k * n + j];
            }
        }
    }
    true
}

/// Solve `A·v = b` in place with the factors of [`lu_factor`].
pub(crate) fn lu_solve(a: &[f64], n: usize, pivots: &[usize], b: &mut [f64]) {
    for (k, &p) in pivots.iter().enumerate().take(n) {
        b.swap(k, p);
    }
    for r in 1..n {
        let s: f64 = (0..r).map(|j| a[r * n + j] * b[j]).sum();
        b[r] -= s;
    }
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|j| a[r * n + j] * b[j]).sum();
        b[r] = (b[r] - s) / a[r * n + r];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_with_pivoting() {
        // [[0, 2, 1], [1, 1, 0], [3, 0, 1]] · [1, 2, 3] = [7, 3, 6]
        let mut a = vec![0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 1.0];
        let mut pivots = vec![0; 3];
        assert!(lu_factor(&mut a, 3, &mut pivots));
        let mut b = vec![7.0, 3.0, 6.0];
        lu_solve(&a, 3, &pivots, &mut b);
        for (got, want) in b.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
        let mut singular = vec![1.0, 2.0, 2.0, 4.0];
        assert!(!lu_factor(&mut singular, 2, &mut pivots));
        let mut infinite = vec![f64::INFINITY];
        assert!(!lu_factor(&mut infinite, 1, &mut pivots));
    }
}
