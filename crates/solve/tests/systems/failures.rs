//! Failures stop with an error naming the state or equation, the time and the last good values.

use solve::{Config, FnRhs, Rhs, RhsError, SolveError, Solver, solve, uniform_grid};

const SOLVERS: [Solver; 3] = [Solver::Rk4 { dt: 1e-3 }, Solver::Dopri5, Solver::Stiff];

#[test]
fn nan_derivative_names_the_state_and_time() {
    // dv/dt turns NaN from t = 0.5 s (a sqrt of a negative pressure, say).
    let rhs = FnRhs::new(2, |t, x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = if t < 0.5 { -x[0] } else { f64::NAN };
    })
    .with_names(&["x", "v"]);
    for solver in SOLVERS {
        let err = solve(
            &rhs,
            &[1.0, 0.0],
            &uniform_grid(0.0, 1.0, 11),
            solver,
            &Config::default(),
        );
        let Err(SolveError::NonFinite {
            t,
            quantity,
            value,
            last,
        }) = &err
        else {
            panic!("{solver:?}: {err:?}")
        };
        eprintln!(
            "{solver:?}: {}",
            err.as_ref()
                .err()
                .map(ToString::to_string)
                .unwrap_or_default()
        );
        assert_eq!(quantity, "dv/dt");
        assert!(value.is_nan());
        // The failing evaluation is past 0.5 s, the last accepted point before it: the adaptive
        // methods retry smaller steps first, which pins the onset down.
        assert!(*t >= 0.5 && *t < 0.501, "{t}");
        assert!(last.t <= 0.5 && last.t > 0.49, "{}", last.t);
        assert_eq!(last.names, ["x", "v"]);
        assert!((last.values[0] - last.t.cos()).abs() < 1e-4);
    }
}

#[test]
fn step_size_collapse_at_a_finite_time_blow_up() {
    // dx/dt = x² from x = 1 blows up at t = 1.
    let rhs = FnRhs::new(1, |_, x: &[f64], dx: &mut [f64]| dx[0] = x[0] * x[0]).with_names(&["x"]);
    let cfg = Config {
        h_min: 1e-8,
        ..Config::default()
    };
    for solver in [Solver::Dopri5, Solver::Stiff] {
        let err = solve(&rhs, &[1.0], &[0.0, 2.0], solver, &cfg);
        let Err(SolveError::StepSizeTooSmall { t, h, h_min, last }) = &err else {
            panic!("{solver:?}: {err:?}")
        };
        eprintln!(
            "{solver:?}: {}",
            err.as_ref()
                .err()
                .map(ToString::to_string)
                .unwrap_or_default()
        );
        assert!((t - 1.0).abs() < 1e-3, "{t}");
        assert!(*h <= *h_min && *h_min == 1e-8);
        assert!(last.values[0] > 1e3);
    }
}

#[test]
fn too_many_steps() {
    let rhs = FnRhs::new(1, |t, _x: &[f64], dx: &mut [f64]| dx[0] = (1e3 * t).cos());
    let cfg = Config {
        max_steps: 50,
        ..Config::default()
    };
    for solver in SOLVERS {
        let err = solve(&rhs, &[0.0], &[0.0, 10.0], solver, &cfg);
        let Err(SolveError::TooManySteps { t, max_steps, .. }) = &err else {
            panic!("{solver:?}: {err:?}")
        };
        assert_eq!(*max_steps, 50);
        assert!(*t > 0.0 && *t < 10.0);
        let msg = err
            .as_ref()
            .err()
            .map(ToString::to_string)
            .unwrap_or_default();
        assert!(
            msg.starts_with("more than 50 steps needed: stopped at t = "),
            "{msg}"
        );
    }
}

/// An RHS that fails like a compiled model whose inner Newton iteration diverges.
struct NewtonFails;

impl Rhs for NewtonFails {
    fn n_states(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        if x[0] > 2.0 {
            return Err(RhsError::new(
                "Newton did not converge on the algebraic loop of Rv (3 iterations)",
            ));
        }
        dx[0] = 1.0;
        Ok(())
    }
    fn state_names(&self) -> Vec<String> {
        vec!["Pa".into()]
    }
}

#[test]
fn rhs_errors_carry_their_message_time_and_last_state() {
    for solver in SOLVERS {
        let err = solve(
            &NewtonFails,
            &[0.0],
            &[0.0, 5.0],
            solver,
            &Config::default(),
        );
        let Err(SolveError::Rhs { t, source, last }) = &err else {
            panic!("{solver:?}: {err:?}")
        };
        assert!(
            source.message().contains("algebraic loop of Rv"),
            "{source}"
        );
        assert_eq!(source.call(), Some(solve::RhsCall::Derivatives));
        assert!(*t > 1.9 && *t < 5.0, "{t}");
        assert!(last.values[0] <= 2.0 && last.names == ["Pa"]);
        let msg = err
            .as_ref()
            .err()
            .map(ToString::to_string)
            .unwrap_or_default();
        assert!(
            msg.contains("last good state at t = ") && msg.contains("Pa = "),
            "{msg}"
        );
    }
}

/// An analytic Jacobian with a NaN entry (a 0/0 the way `x/ssqrt(P)` gives one at rest), of a
/// right-hand side whose values are finite.
struct NanJacobian;

impl Rhs for NanJacobian {
    fn n_states(&self) -> usize {
        2
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx.copy_from_slice(&[-x[0], -x[1]]);
        Ok(())
    }
    fn jacobian(&self, _t: f64, _x: &[f64], j: &mut [f64]) -> Option<Result<(), RhsError>> {
        j.copy_from_slice(&[-1.0, 0.0, f64::NAN, -1.0]);
        Some(Ok(()))
    }
    fn state_names(&self) -> Vec<String> {
        vec!["P".into(), "v".into()]
    }
}

#[test]
fn a_nan_jacobian_entry_falls_back_to_differences() {
    // issue 13: NaN entries used to stop the run although f was finite.
    let grid = solve::uniform_grid(0.0, 1.0, 11);
    let run = solve(
        &NanJacobian,
        &[1.0, 1.0],
        &grid,
        Solver::Stiff,
        &Config::default(),
    );
    let Ok(run) = run else { panic!("{run:?}") };
    assert_eq!(run.stats.difference_fallbacks, run.stats.jacobian_calls);
    let last = run.final_state().unwrap_or_default();
    let exact = (-1.0f64).exp();
    assert!(
        (last[0] - exact).abs() < 1e-5 && (last[1] - exact).abs() < 1e-5,
        "{last:?}"
    );
}

/// A NaN analytic entry whose differences are not finite either: `dv/dt` jumps from −1.7e308
/// to +1.7e308 across `P = 1`, so `∂(dv/dt)/∂P` overflows.
struct UndefinedSlope;

impl Rhs for UndefinedSlope {
    fn n_states(&self) -> usize {
        2
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        let jump = if x[0] > 1.0 { 1.7e308 } else { -1.7e308 };
        dx.copy_from_slice(&[0.0, jump]);
        Ok(())
    }
    fn jacobian(&self, _t: f64, _x: &[f64], j: &mut [f64]) -> Option<Result<(), RhsError>> {
        j.copy_from_slice(&[0.0, f64::NAN, f64::NAN, 0.0]);
        Some(Ok(()))
    }
    fn state_names(&self) -> Vec<String> {
        vec!["P".into(), "v".into()]
    }
}

#[test]
fn non_finite_jacobian_names_the_undefined_entry() {
    let err = solve(
        &UndefinedSlope,
        &[1.0, 1.0],
        &[0.0, 1.0],
        Solver::Stiff,
        &Config::default(),
    );
    let Err(SolveError::NonFinite { quantity, t, .. }) = &err else {
        panic!("{err:?}")
    };
    // Not ∂(dP/dt)/∂v, the first NaN of the analytic Jacobian: that slope is 0.
    assert_eq!(quantity, "Jacobian entry ∂(dv/dt)/∂P");
    assert_eq!(*t, 0.0);
}

/// dx/dt = 40·(x − 1) with J = 40: with h0 = 0.1 the first iteration matrix
/// I/(h·γ) − J = 40 − 40 is exactly singular (γ = 1/4).
struct SingularFirst;

impl Rhs for SingularFirst {
    fn n_states(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = 40.0 * (x[0] - 1.0);
        Ok(())
    }
    fn jacobian(&self, _t: f64, _x: &[f64], j: &mut [f64]) -> Option<Result<(), RhsError>> {
        j[0] = 40.0;
        Some(Ok(()))
    }
    fn is_autonomous(&self) -> bool {
        true
    }
}

#[test]
fn singular_iteration_matrix_halves_the_step() {
    let cfg = Config {
        h0: Some(0.1),
        ..Config::default()
    };
    let traj = solve(&SingularFirst, &[1.0], &[0.0, 1.0], Solver::Stiff, &cfg)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(traj.stats.steps_rejected >= 1);
    assert_eq!(traj.stats.lu_factorisations, traj.stats.steps_attempted());
    assert!(
        (traj.states[1] - 1.0).abs() < 1e-12,
        "x stays at the equilibrium"
    );
}

/// `dP/dt = 1 − ssqrt(P)` from `P = 0`, with the analytic slope `−1/(2√|P|)`, which is −∞ at
/// the start (the strict orifice law at rest).
struct InfiniteSlopeAtRest;

impl Rhs for InfiniteSlopeAtRest {
    fn n_states(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = 1.0 - x[0].signum() * x[0].abs().sqrt();
        Ok(())
    }
    fn jacobian(&self, _t: f64, x: &[f64], j: &mut [f64]) -> Option<Result<(), RhsError>> {
        j[0] = -0.5 / x[0].abs().sqrt();
        Some(Ok(()))
    }
}

#[test]
fn an_infinite_jacobian_entry_falls_back_to_differences() {
    let grid = solve::uniform_grid(0.0, 3.0, 31);
    let cfg = Config::with_tolerances(1e-8, 1e-10);
    let stiff = solve(&InfiniteSlopeAtRest, &[0.0], &grid, Solver::Stiff, &cfg);
    let explicit = solve(&InfiniteSlopeAtRest, &[0.0], &grid, Solver::Dopri5, &cfg);
    let (Ok(stiff), Ok(explicit)) = (stiff, explicit) else {
        panic!("both methods solve it");
    };
    assert!(stiff.stats.difference_fallbacks >= 1);
    assert!(stiff.stats.difference_fallbacks < stiff.stats.jacobian_calls);
    for (a, b) in stiff.rows().zip(explicit.rows()) {
        assert!((a[0] - b[0]).abs() < 1e-6, "{} vs {}", a[0], b[0]);
    }
    // P rises towards the balance 1 = √P.
    let last = stiff.final_state().unwrap()[0];
    assert!(last > 0.5 && last < 1.0, "{last}");
}
