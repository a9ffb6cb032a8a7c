//! The sparse path of the stiff method: a stiff 1-D diffusion line of 500 states (the lumped
//! model of a long line: tridiagonal Jacobian), solved by Rodas4 with faer's sparse LU and with
//! nalgebra's dense LU; both give the same trajectory.

use crate::diffusion::DiffusionLine;
use solve::{Config, LinearSolver, Rhs, RhsError, Solver, solve, uniform_grid};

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

#[test]
fn the_linear_solver_follows_size_and_density_or_the_setting() {
    let grid = uniform_grid(0.0, 0.05, 3);
    let run = |n: usize, linear_solver| {
        let cfg = Config {
            linear_solver,
            ..Config::default()
        };
        solve(
            &DiffusionLine::new(n, true),
            &vec![0.0; n],
            &grid,
            Solver::Stiff,
            &cfg,
        )
    };
    let sparse_share = |r: Result<solve::Trajectory, solve::SolveError>| {
        let traj = r.unwrap_or_else(|e| panic!("{e}"));
        (
            traj.stats.sparse_factorisations,
            traj.stats.lu_factorisations,
        )
    };
    // A line of 40 states (three entries per row) goes sparse by itself; forced either way.
    let (sparse, all) = sparse_share(run(40, LinearSolver::Auto));
    assert!(sparse == all && all > 0);
    assert_eq!(sparse_share(run(40, LinearSolver::Dense)).0, 0);
    let (sparse, all) = sparse_share(run(8, LinearSolver::Sparse));
    assert!(sparse == all && all > 0);
    // Forcing the sparse solver without a pattern is refused before the solve.
    let no_pattern = DiffusionLine::new(40, false);
    let cfg = Config {
        linear_solver: LinearSolver::Sparse,
        ..Config::default()
    };
    let err = solve(&no_pattern, &[0.0; 40], &grid, Solver::Stiff, &cfg);
    let message = err.err().map(|e| e.to_string()).unwrap_or_default();
    assert!(message.contains("needs a Jacobian pattern"), "{message}");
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

/// The diffusion line with its pattern but without Jacobian values: the sparse path takes
/// grouped differences (three evaluations per Jacobian for a tridiagonal pattern).
struct PatternOnly(DiffusionLine);

impl Rhs for PatternOnly {
    fn n_states(&self) -> usize {
        self.0.n_states()
    }
    fn eval(&self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        self.0.eval(t, x, dx)
    }
    fn jacobian_pattern(&self) -> Option<&[(u32, u32)]> {
        self.0.jacobian_pattern()
    }
    fn is_autonomous(&self) -> bool {
        true
    }
}

#[test]
fn sparse_differences_match_the_analytic_jacobian() {
    let n = 300;
    let grid = uniform_grid(0.0, 0.05, 6);
    let cfg = Config::with_tolerances(1e-7, 1e-10);
    let analytic = solve(
        &DiffusionLine::new(n, true),
        &vec![0.0; n],
        &grid,
        Solver::Stiff,
        &cfg,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let differences = solve(
        &PatternOnly(DiffusionLine::new(n, true)),
        &vec![0.0; n],
        &grid,
        Solver::Stiff,
        &cfg,
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(differences.stats.sparse_factorisations > 0);
    for (a, b) in analytic.rows().zip(differences.rows()) {
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() < 1e-6, "{x} vs {y}");
        }
    }
    // Three evaluations per Jacobian, not 300: the per-step cost stays that of a line.
    let extra = differences.stats.rhs_calls as f64 - analytic.stats.rhs_calls as f64;
    let per_jacobian = extra / differences.stats.jacobian_calls as f64;
    assert!(
        per_jacobian < 4.5,
        "{per_jacobian} evaluations per Jacobian"
    );
}
