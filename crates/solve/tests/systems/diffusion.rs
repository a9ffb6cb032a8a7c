//! A stiff 1-D diffusion line (the lumped model of a long line, tridiagonal Jacobian), shared by
//! the sparse-path system tests and `benches/solvers.rs` (which includes this file by `#[path]`).

use solve::{Rhs, RhsError};

/// `dx_i/dt = k·(x_{i−1} − 2x_i + x_{i+1}) − x_i³` with `x_{−1} = 1` (the driven end) and
/// `x_n = 0`, `k = (n + 1)²`: eigenvalues from about −10 to −4·10⁶ at n = 500.
pub(crate) struct DiffusionLine {
    n: usize,
    k: f64,
    /// The tridiagonal pattern, when the sparse Jacobian is offered.
    pattern: Option<Vec<(u32, u32)>>,
}

impl DiffusionLine {
    pub(crate) fn new(n: usize, sparse: bool) -> Self {
        let pattern = sparse.then(|| {
            let mut p = Vec::with_capacity(3 * n);
            for i in 0..n as u32 {
                if i > 0 {
                    p.push((i, i - 1));
                }
                p.push((i, i));
                if (i as usize) + 1 < n {
                    p.push((i, i + 1));
                }
            }
            p
        });
        let k = ((n + 1) * (n + 1)) as f64;
        Self { n, k, pattern }
    }
}

impl Rhs for DiffusionLine {
    fn n_states(&self) -> usize {
        self.n
    }

    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        let n = self.n;
        for i in 0..n {
            let left = if i == 0 { 1.0 } else { x[i - 1] };
            let right = if i + 1 == n { 0.0 } else { x[i + 1] };
            dx[i] = self.k * (left - 2.0 * x[i] + right) - x[i] * x[i] * x[i];
        }
        Ok(())
    }

    fn jacobian(&self, _t: f64, x: &[f64], j: &mut [f64]) -> Option<Result<(), RhsError>> {
        let n = self.n;
        j.fill(0.0);
        for i in 0..n {
            j[i * n + i] = -2.0 * self.k - 3.0 * x[i] * x[i];
            if i > 0 {
                j[i * n + i - 1] = self.k;
            }
            if i + 1 < n {
                j[i * n + i + 1] = self.k;
            }
        }
        Some(Ok(()))
    }

    fn jacobian_pattern(&self) -> Option<&[(u32, u32)]> {
        self.pattern.as_deref()
    }

    fn jacobian_values(
        &self,
        _t: f64,
        x: &[f64],
        values: &mut [f64],
    ) -> Option<Result<(), RhsError>> {
        let pattern = self.pattern.as_deref()?;
        for (v, &(r, c)) in values.iter_mut().zip(pattern) {
            let r = r as usize;
            *v = if r == c as usize {
                -2.0 * self.k - 3.0 * x[r] * x[r]
            } else {
                self.k
            };
        }
        Some(Ok(()))
    }

    fn is_autonomous(&self) -> bool {
        true
    }
}
