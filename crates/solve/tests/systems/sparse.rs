//! The sparse path of the stiff method: a stiff 1-D diffusion line of 500 states (the lumped
//! model of a long line: tridiagonal Jacobian), solved by Rodas4 with faer's sparse LU and with
//! nalgebra's dense LU; both give the same trajectory.

use crate::diffusion::DiffusionLine;
use solve::{Config, Rhs, RhsError, Solver, solve, uniform_grid};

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
