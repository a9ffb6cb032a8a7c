//! RK4 at fixed step converges at 4th order: halving dt divides the error by about 16.

use solve::{Config, Solver, solve, uniform_grid};

use crate::models::{Exact, MassSpringDamper, SeriesRlc, relative_errors};

/// The largest relative error over the lattice `k·0.02` s (a multiple of every step tried).
fn rk4_error<M: Exact>(model: &M, dt: f64, t_end: f64) -> f64 {
    let grid = uniform_grid(0.0, t_end, (t_end / 0.02).round() as usize + 1);
    let traj = solve(
        model,
        &model.x0(),
        &grid,
        Solver::Rk4 { dt },
        &Config::default(),
    );
    let traj = traj.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(traj.stats.steps_accepted, (t_end / dt).round() as u64);
    assert_eq!(traj.stats.rhs_calls, 4 * traj.stats.steps_accepted);
    relative_errors(model, &traj)
        .into_iter()
        .fold(0.0, f64::max)
}

#[test]
fn rk4_is_fourth_order_on_the_mass_spring_damper() {
    let m = MassSpringDamper::book();
    let errs: Vec<f64> = [0.01, 0.005, 0.0025]
        .iter()
        .map(|dt| rk4_error(&m, *dt, 2.0))
        .collect();
    for pair in errs.windows(2) {
        let ratio = pair[0] / pair[1];
        eprintln!(
            "RK4 MSD: error {:.3e} → {:.3e}, ratio {ratio:.2}",
            pair[0], pair[1]
        );
        assert!((14.0..=18.0).contains(&ratio), "ratio {ratio}");
    }
}

#[test]
fn rk4_is_fourth_order_on_the_series_rlc() {
    // 0.1 s at 2e-4…1e-4 s; the lattice 0.02 s holds every step.
    let m = SeriesRlc::book();
    let (e1, e2) = (rk4_error(&m, 2e-4, 0.1), rk4_error(&m, 1e-4, 0.1));
    let ratio = e1 / e2;
    eprintln!("RK4 series RLC: error {e1:.3e} → {e2:.3e}, ratio {ratio:.2}");
    assert!((14.0..=18.0).contains(&ratio), "ratio {ratio}");
}

#[test]
fn rk4_dense_output_off_the_lattice() {
    // Grid times between steps come from the 3rd-order continuous extension: still close.
    let m = MassSpringDamper::book();
    let grid = uniform_grid(0.0, 2.0, 7); // 1/3 s apart, never on the 1 ms lattice
    let traj = solve(
        &m,
        &m.x0(),
        &grid,
        Solver::Rk4 { dt: 1e-3 },
        &Config::default(),
    );
    let traj = traj.unwrap_or_else(|e| panic!("{e}"));
    let err = relative_errors(&m, &traj).into_iter().fold(0.0, f64::max);
    assert!(err < 1e-8, "{err:e}");
}
