//! The linear solves of the stiff method, and the choice between them ([`IterationMatrix`]).
//!
//! Dense: nalgebra's LU with partial pivoting. The matrix storage is recycled between
//! factorisations (`LU::l_unpack` hands the buffer back), so the only allocation per
//! factorisation is nalgebra's pivot record (`n` index pairs).
//!
//! Sparse: faer's sparse LU on the Jacobian's pattern (`sparse.rs`), chosen once per solve when
//! the right-hand side declares a pattern ([`Rhs::jacobian_pattern`](crate::Rhs::jacobian_pattern))
//! and has more than [`DENSE_MAX_STATES`] states.

use nalgebra::{DMatrix, DVectorViewMut, Dyn, LU};

use crate::sparse::SparseLu;

/// The largest system solved densely even when the right-hand side declares a sparse pattern.
///
/// Up to 64 states a dense LU costs at most `2/3·64³ ≈ 1.7·10⁵` flops on contiguous memory
/// (about 30 µs in release, level with one step's RHS work of such a model), and the book's
/// circuits (3 to a few tens of states, coupled through junctions) have Jacobians that are
/// fairly dense anyway; a sparse LU only pays off beyond that, where the dense `O(n³)` cost and
/// `n²` storage grow out of reach while a lumped line's banded LU stays `O(n)`. Keeping every
/// model of this size on the dense path also keeps their results unchanged.
pub(crate) const DENSE_MAX_STATES: usize = 64;

/// The factorised iteration matrix `diag·I − J` of one solve, dense or sparse.
pub(crate) enum IterationMatrix {
    /// `J` is row-major `n × n`.
    Dense(DenseLu),
    /// `J` is given by its values in the pattern's order.
    Sparse(Box<SparseLu>),
}

impl IterationMatrix {
    /// The dense solver, or the sparse one when `pattern` is given and `n` exceeds
    /// [`DENSE_MAX_STATES`]; an invalid pattern is an error.
    pub(crate) fn choose(n: usize, pattern: Option<&[(u32, u32)]>) -> Result<Self, String> {
        match pattern {
            Some(pattern) if n > DENSE_MAX_STATES => {
                Ok(Self::Sparse(Box::new(SparseLu::new(n, pattern)?)))
            }
            Some(pattern) => {
                crate::sparse::check_pattern(n, pattern)?;
                Ok(Self::Dense(DenseLu::new(n)))
            }
            None => Ok(Self::Dense(DenseLu::new(n))),
        }
    }

    /// Whether this is the sparse solver.
    pub(crate) fn is_sparse(&self) -> bool {
        matches!(self, Self::Sparse(_))
    }

    /// Factorises `diag·I − J`; `false` when singular.
    pub(crate) fn factor_shifted(&mut self, diag: f64, jac: &[f64]) -> bool {
        match self {
            Self::Dense(lu) => lu.factor_shifted(diag, jac),
            Self::Sparse(lu) => lu.factor_shifted(diag, jac),
        }
    }

    /// Solves the last factorised system in place; `false` when not usable or not finite.
    pub(crate) fn solve(&mut self, b: &mut [f64]) -> bool {
        match self {
            Self::Dense(lu) => lu.solve(b),
            Self::Sparse(lu) => lu.solve(b),
        }
    }
}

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
