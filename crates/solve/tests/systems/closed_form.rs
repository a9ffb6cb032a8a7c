//! Mass–spring–damper, series RLC and parallel RLC against their closed forms: 1e-8 relative
//! (error over the run relative to the state's peak) with Dopri5 at tight tolerance and with the
//! stiff method at its best.

use solve::{Config, Solver, Tolerance, solve, uniform_grid};

use crate::models::{Exact, MassSpringDamper, ParallelRlc, SeriesRlc, relative_errors};

/// Solves `model` on `points` grid times over `[0, t_end]` and returns the relative errors.
fn errors<M: Exact>(
    model: &M,
    solver: Solver,
    cfg: &Config,
    t_end: f64,
    points: usize,
) -> Vec<f64> {
    let grid = uniform_grid(0.0, t_end, points);
    let traj = solve(model, &model.x0(), &grid, solver, cfg);
    let traj = traj.unwrap_or_else(|e| panic!("{solver:?}: {e}"));
    assert_eq!(traj.times.len(), points);
    let err = relative_errors(model, &traj);
    eprintln!(
        "{:<18} {solver:?}: relative errors {:.2e}, {} steps ({} rejected), {} RHS calls",
        std::any::type_name::<M>()
            .rsplit("::")
            .next()
            .unwrap_or_default(),
        Sci(&err),
        traj.stats.steps_accepted,
        traj.stats.steps_rejected,
        traj.stats.rhs_calls
    );
    err
}

/// Prints a list of errors as `[1.23e-9, 4.56e-10]`.
pub(crate) struct Sci<'a>(pub(crate) &'a [f64]);

impl std::fmt::LowerExp for Sci<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let parts: Vec<String> = self.0.iter().map(|e| format!("{e:.2e}")).collect();
        write!(f, "[{}]", parts.join(", "))
    }
}

fn assert_within(err: &[f64], bound: f64) {
    for e in err {
        assert!(*e < bound, "relative error {e:e} ≥ {bound:e}");
    }
}

/// Per-state absolute tolerances: `scale_i · 1e-13`.
fn tight(rtol: f64, scales: &[f64]) -> Config {
    Config {
        rtol: rtol.into(),
        atol: Tolerance::PerState(scales.iter().map(|s| s * 1e-13).collect()),
        ..Config::default()
    }
}

#[test]
fn mass_spring_damper_dopri5() {
    let m = MassSpringDamper::book();
    let err = errors(&m, Solver::Dopri5, &tight(1e-11, &[0.01, 0.13]), 3.0, 601);
    assert_within(&err, 1e-8);
}

#[test]
fn mass_spring_damper_stiff() {
    let m = MassSpringDamper::book();
    let err = errors(&m, Solver::Stiff, &tight(1e-12, &[0.01, 0.13]), 3.0, 601);
    assert_within(&err, 1e-8);
}

#[test]
fn series_rlc_dopri5() {
    let m = SeriesRlc::book();
    let err = errors(&m, Solver::Dopri5, &tight(1e-11, &[1.2e-3, 0.4]), 0.1, 501);
    assert_within(&err, 1e-8);
}

#[test]
fn series_rlc_stiff() {
    let m = SeriesRlc::book();
    let err = errors(&m, Solver::Stiff, &tight(1e-12, &[1.2e-3, 0.4]), 0.1, 501);
    assert_within(&err, 1e-8);
}

#[test]
fn parallel_rlc_dopri5() {
    let m = ParallelRlc::book();
    let err = errors(&m, Solver::Dopri5, &tight(1e-11, &[4.0, 2.0]), 0.05, 501);
    assert_within(&err, 1e-8);
}

#[test]
fn parallel_rlc_stiff() {
    let m = ParallelRlc::book();
    let err = errors(&m, Solver::Stiff, &tight(1e-12, &[4.0, 2.0]), 0.05, 501);
    assert_within(&err, 1e-8);
}

#[test]
fn default_tolerances_give_engineering_accuracy() {
    // At rtol 1e-6 both adaptive methods stay well inside 1e-4 of the peak.
    let m = MassSpringDamper::book();
    for solver in [Solver::Dopri5, Solver::Stiff] {
        let err = errors(&m, solver, &Config::default(), 3.0, 301);
        assert_within(&err, 1e-4);
    }
}

#[test]
fn trajectory_round_trips_through_json() {
    let m = SeriesRlc::book();
    let grid = uniform_grid(0.0, 0.01, 11);
    let traj = solve(&m, &m.x0(), &grid, Solver::Dopri5, &Config::default());
    let traj = traj.unwrap_or_else(|e| panic!("{e}"));
    let json = serde_json::to_string(&traj).unwrap_or_default();
    let back: solve::Trajectory = serde_json::from_str(&json).unwrap_or_else(|e| panic!("{e}"));
    // serde_json's default float parser may differ from the printed value in the last bit.
    assert_eq!(
        (&back.names, &back.times.len(), &back.stop, &back.stats),
        (&traj.names, &11, &traj.stop, &traj.stats)
    );
    for (a, b) in back.states.iter().zip(&traj.states) {
        assert!((a - b).abs() <= 4.0 * f64::EPSILON * b.abs(), "{a} vs {b}");
    }
    assert_eq!(traj.names, ["q", "i"]);
    assert_eq!(traj.column(1).map(|c| c.len()), Some(11));
    assert!(traj.column(2).is_none());
}

#[test]
fn dopri5_work_accounting_and_h_max() {
    // Six evaluations per attempt (FSAL) plus f(t0) and the initial-step probe.
    let m = MassSpringDamper::book();
    let grid = uniform_grid(0.0, 3.0, 31);
    let cfg = Config {
        h_max: Some(1e-2),
        ..Config::default()
    };
    let traj = solve(&m, &m.x0(), &grid, Solver::Dopri5, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let s = traj.stats;
    assert_eq!(s.rhs_calls, 6 * s.steps_attempted() + 2);
    assert!(
        s.steps_accepted >= 300,
        "h_max = 10 ms over 3 s: {}",
        s.steps_accepted
    );
    assert_eq!((s.jacobian_calls, s.lu_factorisations, s.events), (0, 0, 0));
    assert_eq!(traj.final_state(), traj.row(30));
    assert_eq!(traj.rows().len(), 31);
    assert_eq!(traj.n_states(), 2);
}
