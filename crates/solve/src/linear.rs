//! The linear solves of the stiff method, and the choice between them ([`IterationMatrix`]).
//!
//! Dense: nalgebra's LU with partial pivoting. The matrix storage is recycled between
//! factorisations (`LU::l_unpack` hands the buffer back), so the only allocation per
//! factorisation is nalgebra's pivot record (`n` index pairs).
//!
//! Sparse: faer's sparse LU on the Jacobian's pattern (`sparse.rs`), chosen once per solve when
//! the right-hand side declares a pattern ([`Rhs::jacobian_pattern`](crate::Rhs::jacobian_pattern))
//! and the system is large and sparse enough ([`auto_is_sparse`], measured).

use nalgebra::{DMatrix, DVectorViewMut, Dyn, LU};

use crate::config::LinearSolver;
use crate::sparse::SparseLu;

/// The rule of [`LinearSolver::Auto`]: a declared pattern goes to the sparse LU when the system
/// has at least [`SPARSE_MIN_STATES`] states and at most [`SPARSE_MAX_ENTRIES_PER_ROW`] entries
/// per row on average, or more than [`DENSE_MAX_STATES`] states whatever its density.
///
/// Measured (`cargo bench --bench solvers`, the threshold table, Rodas4 with each solver
/// forced, dense time / sparse time): on the tridiagonal diffusion line 0.82 at 8 states, 1.02
/// at 16, 1.84 at 32, 4.1 at 64, 12.8 at 128, 44 at 256; on seeded random coupled systems,
/// where the sparse LU fills in, 2.34 at 32 states with 2.2 entries per row, 1.23 at 32 with
/// 3.75, 1.95 at 64 with 3.9, but 0.59 at 16 with 5.5, 0.38 at 32 with 10.5, 0.47 at 64 with
/// 6.9 and 0.25 at 64 with 20. Lumped lines (three entries per row) and chains of components
/// are sparse; a tightly coupled circuit of a few tens of states is better dense.
pub(crate) const SPARSE_MIN_STATES: usize = 32;

/// See [`SPARSE_MIN_STATES`].
pub(crate) const SPARSE_MAX_ENTRIES_PER_ROW: usize = 4;

/// Beyond this a dense LU (`2/3·n³` flops, `n²` storage: 11 Mflop and 0.5 MB at 256) is not
/// used even for a dense-looking pattern. Not measured between 64 and 256 states for dense
/// patterns; chosen so that the measured losses of the sparse LU at 64 states (2–4×) are not
/// repeated where the dense cost is still a few milliseconds per factorisation.
pub(crate) const DENSE_MAX_STATES: usize = 256;

/// Whether [`LinearSolver::Auto`] takes the sparse LU for `n` states and `entries` pattern
/// entries.
pub(crate) fn auto_is_sparse(n: usize, entries: usize) -> bool {
    n > DENSE_MAX_STATES || (n >= SPARSE_MIN_STATES && entries <= SPARSE_MAX_ENTRIES_PER_ROW * n)
}

/// The factorised iteration matrix `diag·I − J` of one solve, dense or sparse.
pub(crate) enum IterationMatrix {
    /// `J` is row-major `n × n`.
    Dense(DenseLu),
    /// `J` is given by its values in the pattern's order.
    Sparse(Box<SparseLu>),
}

impl IterationMatrix {
    /// The dense solver, or the sparse one when `pattern` is given and [`auto_is_sparse`] says
    /// so (or as `linear` forces); an invalid pattern is an error.
    pub(crate) fn choose(
        n: usize,
        pattern: Option<&[(u32, u32)]>,
        linear: LinearSolver,
    ) -> Result<Self, String> {
        let sparse = match (linear, pattern) {
            (LinearSolver::Sparse, None) => {
                return Err(
                    "the sparse linear solver needs a Jacobian pattern, and the \
                            right-hand side declares none"
                        .to_owned(),
                );
            }
            (LinearSolver::Sparse, Some(_)) => true,
            (LinearSolver::Dense, _) | (LinearSolver::Auto, None) => false,
            (LinearSolver::Auto, Some(pattern)) => auto_is_sparse(n, pattern.len()),
        };
        match pattern {
            Some(pattern) if sparse => Ok(Self::Sparse(Box::new(SparseLu::new(n, pattern)?))),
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

/// The largest system factorised by the hand-written LU below instead of nalgebra's.
///
/// nalgebra's generic LU was 37 % of a Rodas4 simulation of the 2-state valve–cylinder model
/// (`perf`, `bench-peers/diffsol --profile hydrobond_stiff`): for a handful of states its
/// generic, column-major, bounds-checked loops cost more than the arithmetic. Session 1
/// measured the factorisation plus six solves at n = 3: 200 ns with nalgebra, 140 ns by hand.
pub(crate) const SMALL_MAX_STATES: usize = 16;

/// An LU factorisation whose storage is reused from one factorisation to the next.
pub(crate) struct DenseLu {
    n: usize,
    method: DenseMethod,
}

/// How [`DenseLu`] factorises.
enum DenseMethod {
    /// Up to [`SMALL_MAX_STATES`]: the hand-written LU.
    Small(SmallLu),
    /// nalgebra's LU: the last factorisation, or the storage for the next one.
    Nalgebra {
        lu: Option<LU<f64, Dyn, Dyn>>,
        spare: Option<DMatrix<f64>>,
    },
}

/// Doolittle LU with partial pivoting, row-major, for a few states (no allocation per
/// factorisation).
struct SmallLu {
    a: Vec<f64>,
    /// Row `k` was swapped with row `swaps[k]` at step `k` (LAPACK's `ipiv`), so a solve
    /// permutes the right-hand side in place.
    swaps: Vec<usize>,
    /// `1/U_kk`: a solve multiplies (a division's latency would sit on every stage's chain).
    inv_diag: Vec<f64>,
    ok: bool,
}

impl SmallLu {
    fn factor(&mut self, n: usize) -> bool {
        let a = &mut self.a;
        for k in 0..n {
            // Partial pivoting: the largest |a_ik| at or below the diagonal.
            let mut pivot = k;
            let mut largest = a[k * n + k].abs();
            for i in k + 1..n {
                let v = a[i * n + k].abs();
                if v > largest {
                    largest = v;
                    pivot = i;
                }
            }
            if !(largest > 0.0 && largest.is_finite()) {
                self.ok = false;
                return false;
            }
            self.swaps[k] = pivot;
            if pivot != k {
                for j in 0..n {
                    a.swap(k * n + j, pivot * n + j);
                }
            }
            let inv = 1.0 / a[k * n + k];
            self.inv_diag[k] = inv;
            for i in k + 1..n {
                let l = a[i * n + k] * inv;
                a[i * n + k] = l;
                if l != 0.0 {
                    for j in k + 1..n {
                        a[i * n + j] -= l * a[k * n + j];
                    }
                }
            }
        }
        self.ok = true;
        true
    }

    /// `b ← A⁻¹·b` in place with the factorisation.
    fn solve(&self, n: usize, b: &mut [f64]) {
        let b = &mut b[..n];
        for (k, &p) in self.swaps[..n].iter().enumerate() {
            b.swap(k, p);
        }
        for i in 1..n {
            let lower = &self.a[i * n..i * n + i];
            b[i] = lower.iter().zip(&b[..i]).fold(b[i], |v, (l, x)| v - l * x);
        }
        for i in (0..n).rev() {
            let upper = &self.a[i * n + i + 1..(i + 1) * n];
            let v = upper
                .iter()
                .zip(&b[i + 1..])
                .fold(b[i], |v, (u, x)| v - u * x);
            b[i] = v * self.inv_diag[i];
        }
    }
}

impl DenseLu {
    /// Storage for `n × n` systems.
    pub(crate) fn new(n: usize) -> Self {
        let method = if n <= SMALL_MAX_STATES {
            DenseMethod::Small(SmallLu {
                a: vec![0.0; n * n],
                swaps: vec![0; n],
                inv_diag: vec![0.0; n],
                ok: false,
            })
        } else {
            DenseMethod::Nalgebra {
                lu: None,
                spare: Some(DMatrix::zeros(n, n)),
            }
        };
        Self { n, method }
    }

    /// Factorises `diag·I − J` for the row-major `n × n` matrix `jac`; `false` when singular.
    pub(crate) fn factor_shifted(&mut self, diag: f64, jac: &[f64]) -> bool {
        let n = self.n;
        match &mut self.method {
            DenseMethod::Small(small) => {
                for (m, j) in small.a.iter_mut().zip(jac) {
                    *m = -j;
                }
                for i in 0..n {
                    small.a[i * n + i] += diag;
                }
                small.factor(n)
            }
            DenseMethod::Nalgebra { lu, spare } => {
                let mut m = match (lu.take(), spare.take()) {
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
                let factorised = LU::new(m);
                let ok = factorised.is_invertible();
                *lu = Some(factorised);
                ok
            }
        }
    }

    /// Solves the last factorised system in place; `false` when there is no usable factorisation
    /// or the solution is not finite (a numerically singular matrix).
    pub(crate) fn solve(&self, b: &mut [f64]) -> bool {
        let n = b.len();
        let solved = match &self.method {
            DenseMethod::Small(small) => {
                if small.ok {
                    small.solve(n, b);
                }
                small.ok
            }
            DenseMethod::Nalgebra { lu: Some(lu), .. } => {
                lu.solve_mut(&mut DVectorViewMut::from_slice(b, n))
            }
            DenseMethod::Nalgebra { lu: None, .. } => false,
        };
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

    #[test]
    fn auto_rule_follows_the_measurements() {
        // A line (3 per row) from 32 states on; a coupled circuit stays dense up to 256.
        assert!(!auto_is_sparse(16, 46));
        assert!(auto_is_sparse(32, 94));
        assert!(!auto_is_sparse(64, 443));
        assert!(auto_is_sparse(64, 252));
        assert!(!auto_is_sparse(256, 256 * 20));
        assert!(auto_is_sparse(257, 257 * 20));
    }
}

#[cfg(test)]
mod small_tests {
    use super::*;

    /// The hand-written LU against nalgebra's on seeded random shifted systems of every small
    /// size, including ones that need pivoting.
    #[test]
    fn small_lu_agrees_with_nalgebra() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % 2001) as f64 / 1000.0 - 1.0
        };
        for n in 1..=SMALL_MAX_STATES {
            for _ in 0..20 {
                let jac: Vec<f64> = (0..n * n).map(|_| 10.0 * next()).collect();
                let b: Vec<f64> = (0..n).map(|_| next()).collect();
                let diag = next();
                let mut small = DenseLu::new(n);
                let ok = small.factor_shifted(diag, &jac);
                let mut m = DMatrix::from_fn(n, n, |i, j| -jac[i * n + j]);
                for i in 0..n {
                    m[(i, i)] += diag;
                }
                let reference = LU::new(m.clone());
                assert_eq!(ok, reference.is_invertible());
                let mut x = b.clone();
                assert!(small.solve(&mut x));
                // The residual of the solution, relative to the matrix and b.
                let r = &m * nalgebra::DVector::from_column_slice(&x)
                    - nalgebra::DVector::from_column_slice(&b);
                let scale = m.norm() * x.iter().map(|v| v.abs()).fold(0.0, f64::max) + 1.0;
                assert!(r.norm() <= 1e-12 * scale, "n = {n}: residual {}", r.norm());
            }
        }
        // Singular: 1·I − diag(1, 0) has a zero pivot.
        let mut lu = DenseLu::new(2);
        assert!(!lu.factor_shifted(1.0, &[1.0, 0.0, 0.0, 0.0]));
        assert!(!lu.solve(&mut [1.0, 1.0]));
    }
}
