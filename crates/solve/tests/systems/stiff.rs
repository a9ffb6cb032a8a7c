//! The stiff case: a pump chamber with 1e-12 m³/Pa compliance behind a slow, damped load.
//! The stiff method needs far fewer steps than Dopri5, and both agree with the exact solution.

use solve::{Config, Solver, Tolerance, solve, uniform_grid};

use crate::models::{Exact, PumpChamber, relative_errors};

#[test]
fn pump_chamber_stiff_method_takes_far_fewer_steps() {
    let m = PumpChamber::book();
    let (slow, fast) = m.eigenvalues();
    eprintln!(
        "pump chamber eigenvalues {slow:.2} and {fast:.1} /s (stiffness ratio {:.0})",
        fast / slow
    );
    let grid = uniform_grid(0.0, 2.0, 201);
    let cfg = Config {
        rtol: 1e-6.into(),
        atol: Tolerance::PerState(vec![1.0, 1e-8]),
        ..Config::default()
    };
    let mut steps = Vec::new();
    let mut finals = Vec::new();
    for solver in [Solver::Dopri5, Solver::Stiff] {
        let traj = solve(&m, &m.x0(), &grid, solver, &cfg).unwrap_or_else(|e| panic!("{e}"));
        let err = relative_errors(&m, &traj);
        let s = traj.stats;
        eprintln!(
            "pump chamber {solver:?}: {} steps ({} rejected), {} RHS calls, {} LU, relative errors {:.2e}",
            s.steps_accepted,
            s.steps_rejected,
            s.rhs_calls,
            s.lu_factorisations,
            crate::closed_form::Sci(&err)
        );
        assert!(err.iter().all(|e| *e < 1e-4), "{solver:?}: {err:?}");
        steps.push(s.steps_attempted());
        finals.push(traj.final_state().map(<[f64]>::to_vec).unwrap_or_default());
    }
    let ratio = steps[0] as f64 / steps[1] as f64;
    eprintln!("pump chamber: Dopri5/Stiff step ratio {ratio:.1}");
    assert!(ratio >= 10.0, "ratio {ratio}");
    for (a, b) in finals[0].iter().zip(&finals[1]) {
        assert!((a - b).abs() <= 1e-5 * a.abs().max(b.abs()), "{a} vs {b}");
    }
}

#[test]
fn finite_difference_jacobian_matches_analytic_one() {
    // The same pump chamber without its analytic Jacobian (through a closure) gives the same answer.
    let m = PumpChamber::book();
    let fd = solve::FnRhs::new(2, |t, x: &[f64], dx: &mut [f64]| {
        let _ = solve::Rhs::eval(&PumpChamber::book(), t, x, dx);
    });
    let grid = uniform_grid(0.0, 2.0, 21);
    let cfg = Config {
        rtol: 1e-8.into(),
        atol: Tolerance::PerState(vec![1e-2, 1e-10]),
        ..Config::default()
    };
    let a = solve(&m, &m.x0(), &grid, Solver::Stiff, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let b = solve(&fd, &m.x0(), &grid, Solver::Stiff, &cfg).unwrap_or_else(|e| panic!("{e}"));
    // Per step: f(t, x), two differences for ∂f/∂x and one for ∂f/∂t (a closure is not declared
    // autonomous), then five stage evaluations per attempt; plus one for the initial step.
    let s = b.stats;
    assert_eq!(
        s.rhs_calls,
        1 + 4 * s.jacobian_calls + 5 * s.steps_attempted()
    );
    for (ra, rb) in a.rows().zip(b.rows()) {
        for (x, y) in ra.iter().zip(rb) {
            assert!((x - y).abs() <= 1e-6 * x.abs().max(1e-3), "{x} vs {y}");
        }
    }
}
