//! The sparse path of the stiff method: a stiff 1-D diffusion line of 500 states (the lumped
//! model of a long line: tridiagonal Jacobian), solved by Rodas4 with faer's sparse LU and with
//! nalgebra's dense LU; both give the same trajectory.

use solve::{Config, Rhs, RhsError, Solver, solve, uniform_grid};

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

#[test]
fn sparse_and_dense_lu_agree_on_a_500_state_line() {
    let n = 500;
    let grid = uniform_grid(0.0, 0.05, 11);
    let cfg = Config::with_tolerances(1e-6, 1e-9);
    let x0 = vec![0.0; n];
    let run = |sparse: bool| {
        let line = DiffusionLine::new(n, sparse);
        let start = std::time::Instant::now();
        let traj = solve(&line, &x0, &grid, Solver::Stiff, &cfg).unwrap_or_else(|e| panic!("{e}"));
        let s = traj.stats;
        eprintln!(
            "diffusion n = {n}, sparse = {sparse}: {} steps ({} rejected), {} LU ({} sparse), {:?}",
            s.steps_accepted,
            s.steps_rejected,
            s.lu_factorisations,
            s.sparse_factorisations,
            start.elapsed()
        );
        traj
    };
    let (sparse, dense) = (run(true), run(false));
    assert!(sparse.stats.sparse_factorisations > 0);
    assert_eq!(
        sparse.stats.sparse_factorisations,
        sparse.stats.lu_factorisations
    );
    assert_eq!(dense.stats.sparse_factorisations, 0);
    assert_eq!(sparse.times, dense.times);
    let mut worst: f64 = 0.0;
    for (a, b) in sparse.states.iter().zip(&dense.states) {
        let rel = (a - b).abs() / b.abs().max(1e-6);
        worst = worst.max(rel);
    }
    eprintln!("largest relative difference sparse vs dense: {worst:.2e}");
    assert!(worst < 1e-9, "sparse and dense differ by {worst:e}");
    // Diffusion from the driven end: the profile falls monotonically along the line.
    let last = sparse.final_state().unwrap_or_default();
    assert!(last[0] > 0.9 && last[0] < 1.0, "x[0] = {}", last[0]);
    assert!(last.windows(2).all(|w| w[1] <= w[0] + 1e-12));
}

#[test]
fn a_small_system_with_a_pattern_stays_dense() {
    let line = DiffusionLine::new(20, true);
    let traj = solve(
        &line,
        &[0.0; 20],
        &uniform_grid(0.0, 0.1, 3),
        Solver::Stiff,
        &Config::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(traj.stats.lu_factorisations > 0);
    assert_eq!(traj.stats.sparse_factorisations, 0);
}

/// A pattern that is not sorted row-major is rejected before the solve starts.
struct BadPattern;

impl Rhs for BadPattern {
    fn n_states(&self) -> usize {
        100
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        for (d, x) in dx.iter_mut().zip(x) {
            *d = -x;
        }
        Ok(())
    }
    fn jacobian_pattern(&self) -> Option<&[(u32, u32)]> {
        Some(&[(1, 1), (0, 0)])
    }
}

#[test]
fn an_unsorted_pattern_is_invalid_input() {
    let err = solve(
        &BadPattern,
        &[1.0; 100],
        &[0.0, 1.0],
        Solver::Stiff,
        &Config::default(),
    )
    .err()
    .map(|e| e.to_string())
    .unwrap_or_default();
    assert!(err.contains("sorted row-major"), "{err}");
}
