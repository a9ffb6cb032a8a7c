//! The dense linear solves of the stiff method: nalgebra's LU with partial pivoting.
//!
//! The matrix storage is recycled between factorisations (`LU::l_unpack` hands the buffer back),
//! so the only allocation per factorisation is nalgebra's pivot record (`n` index pairs).
//! faer is not used: the models this crate serves have a few to a few tens of states, where
//! nalgebra's LU is as fast as faer's (rust-notes §2: 50×50 in 28 µs against 29 µs, release)
//! and faer would add about 45 s to a cold build.

use nalgebra::{DMatrix, DVectorViewMut, Dyn, LU};

/// An LU factorisation whose storage is reused from one factorisation to the next.
pub(crate) struct DenseLu {
    n: usize,
    lu: Option<LU<f64, Dyn, Dyn>>,
    spare: Option<DMatrix<f64>>,
}

impl DenseLu {
    /// Storage for `n × n` systems.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n,
            lu: None,
            spare: Some(DMatrix::zeros(n, n)),
        }
    }

    /// Factorises `diag·I − J` for the row-major `n × n` matrix `jac`; `false` when singular.
    pub(crate) fn factor_shifted(&mut self, diag: f64, jac: &[f64]) -> bool {
        let n = self.n;
        let mut m = match (self.lu.take(), self.spare.take()) {
            (Some(lu), _) => lu.l_unpack(),
            (None, Some(m)) => m,
            (None, None) => DMatrix::zeros(n, n),
        };
        for j in 0..n {
            for i in 0..n {
                m[(i, j)] = -jac[i * n + j];
            }
            m[(j, j)] += diag;
        }
        let lu = LU::new(m);
        let ok = lu.is_invertible();
        self.lu = Some(lu);
        ok
    }

    /// Solves the last factorised system in place; `false` when there is no usable factorisation
    /// or the solution is not finite (a numerically singular matrix).
    pub(crate) fn solve(&self, b: &mut [f64]) -> bool {
        let Some(lu) = &self.lu else { return false };
        let n = b.len();
        let solved = lu.solve_mut(&mut DVectorViewMut::from_slice(b, n));
        solved && b.iter().all(|v| v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_shifted_system_and_reuses_storage() {
        // (2I − J) x = b with J = [[1, 2], [3, 4]] → [[1, −2], [−3, −2]].
        let jac = [1.0, 2.0, 3.0, 4.0];
        let mut lu = DenseLu::new(2);
        assert!(lu.factor_shifted(2.0, &jac));
        let mut b = [1.0 - 2.0 * 3.0, -3.0 - 2.0 * 3.0]; // x = (1, 3)
        assert!(lu.solve(&mut b));
        approx::assert_relative_eq!(b[0], 1.0, epsilon = 1e-14);
        approx::assert_relative_eq!(b[1], 3.0, epsilon = 1e-14);
        // Singular: 1·I − [[1, 0], [0, 0]] = diag(0, 1).
        assert!(!lu.factor_shifted(1.0, &[1.0, 0.0, 0.0, 0.0]));
        assert!(lu.factor_shifted(3.0, &jac));
    }
}
