//! Events with an analytic answer: a relief valve cracking under a constant-flow pump cracks at
//! `C·p_crack/Q`; located to 1e-9 s, then the solve restarts with the valve open.

use proptest::prelude::*;
use solve::{
    Config, Direction, EventAction, EventSpec, FnRhs, Rhs, RhsError, Solver, StopReason, solve,
    uniform_grid,
};

use crate::models::{Exact, ReliefValve, relative_errors};

const SOLVERS: [Solver; 3] = [Solver::Rk4 { dt: 1e-4 }, Solver::Dopri5, Solver::Stiff];

#[test]
fn relief_valve_crack_time_is_located_to_1e_9_s() {
    let m = ReliefValve::book();
    let tc = m.crack_time();
    let grid = uniform_grid(0.0, 0.02, 201);
    let cfg = Config::with_tolerances(1e-10, 1e-3);
    for solver in SOLVERS {
        let traj =
            solve(&m, &m.x0(), &grid, solver, &cfg).unwrap_or_else(|e| panic!("{solver:?}: {e}"));
        assert_eq!(traj.events.len(), 1, "{solver:?}");
        let ev = &traj.events[0];
        let dt = ev.time - tc;
        let err = relative_errors(&m, &traj);
        eprintln!(
            "relief valve {solver:?}: crack at {:.12} s, analytic {tc:.12} s, error {dt:.2e} s; \
             post-event relative error {:.2e}; {} steps",
            ev.time, err[0], traj.stats.steps_accepted
        );
        assert!(dt.abs() <= 1e-9, "{solver:?}: located {} vs {tc}", ev.time);
        assert!(dt >= 0.0, "the reported time lies on the open side");
        assert!(
            (ev.state[0] - m.p_crack).abs() <= 1e-3 * m.p_crack,
            "{:?}",
            ev.state
        );
        assert_eq!(traj.stop, StopReason::ReachedEnd);
        // After the restart the valve is open and P follows the closed form.
        assert!(err[0] < 1e-6, "{solver:?}: {err:?}");
        assert_eq!(traj.stats.events, 1);
    }
}

#[test]
fn stop_action_ends_the_solve_at_the_event() {
    let m = ReliefValve {
        action: EventAction::Stop,
        ..ReliefValve::book()
    };
    let grid = uniform_grid(0.0, 0.02, 201);
    let traj = solve(&m, &m.x0(), &grid, Solver::Dopri5, &Config::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let StopReason::Event { index: 0, time } = traj.stop else {
        panic!("{:?}", traj.stop)
    };
    assert!((time - m.crack_time()).abs() <= 1e-9);
    assert!(traj.times.last().is_some_and(|t| *t <= time));
    assert_eq!(traj.times.len(), (time / 1e-4) as usize + 1);
}

/// Solves the relief valve with default settings and returns the located crack time.
fn located_crack_time(m: &ReliefValve, solver: Solver) -> Result<f64, String> {
    let grid = [0.0, 3.0 * m.crack_time()];
    let traj = solve(m, &m.x0(), &grid, solver, &Config::default()).map_err(|e| e.to_string())?;
    match traj.events.as_slice() {
        [only] => Ok(only.time),
        other => Err(format!("{} events", other.len())),
    }
}

#[test]
fn first_step_jumping_far_past_the_crack() {
    // Found by the property test below before steps that cross an event were retaken: before
    // the crack P is linear, the error estimate is zero, Dopri5's step grows tenfold per step and
    // the step across the crack spans most of the run; its dense output, spoilt by the open-valve
    // stages, put the crack 7.8e-6 s early.
    let m = ReliefValve {
        c: 1.6524311236813256e-3 / 1.4e9,
        q: 1e-5,
        p_crack: 1e6,
        k: 5e-12,
        action: EventAction::Stop,
    };
    for solver in SOLVERS {
        let t = located_crack_time(&m, solver).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            (t - m.crack_time()).abs() <= 1e-9,
            "{solver:?}: {t} vs {}",
            m.crack_time()
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 32,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x7265_6c69_6566),
        ..ProptestConfig::default()
    })]

    #[test]
    fn crack_time_for_any_circuit(
        volume in 1e-4f64..1e-2,
        q in 1e-5f64..1e-2,
        p_crack in 1e6f64..3e7,
        stiff in proptest::bool::ANY,
    ) {
        let m = ReliefValve { c: volume / 1.4e9, q, p_crack, k: q / 2e6, action: EventAction::Stop };
        let solver = if stiff { Solver::Stiff } else { Solver::Dopri5 };
        let t = located_crack_time(&m, solver).map_err(TestCaseError::fail)?;
        prop_assert!((t - m.crack_time()).abs() <= 1e-9, "{} vs {}", t, m.crack_time());
    }
}

/// A bouncing check valve stand-in: `x` falls linearly; a falling event on `x` and a rising one
/// on `x + 1` (never met) and a "both" event on `x − 0.5`.
struct Falling;

impl Rhs for Falling {
    fn n_states(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = -1.0;
        Ok(())
    }
    fn n_events(&self) -> usize {
        3
    }
    fn event_spec(&self, index: usize) -> EventSpec {
        match index {
            0 => EventSpec::new(Direction::Falling, EventAction::Restart),
            1 => EventSpec::new(Direction::Rising, EventAction::Restart),
            _ => EventSpec::new(Direction::Both, EventAction::Restart),
        }
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) -> Result<(), RhsError> {
        g[0] = x[0];
        g[1] = x[0] + 1.0;
        g[2] = x[0] - 0.5;
        Ok(())
    }
}

#[test]
fn directions_select_the_crossings_and_events_come_in_order() {
    // x = 1 − t crosses 0.5 (event 2) at t = 0.5, 0 (event 0) at t = 1, and −1 falling at t = 2
    // (event 1 is rising-only, so it never fires).
    let grid = uniform_grid(0.0, 3.0, 4);
    for solver in SOLVERS {
        let traj = solve(&Falling, &[1.0], &grid, solver, &Config::default())
            .unwrap_or_else(|e| panic!("{e}"));
        let seen: Vec<(usize, f64)> = traj.events.iter().map(|e| (e.index, e.time)).collect();
        assert_eq!(seen.len(), 2, "{solver:?}: {seen:?}");
        assert_eq!(seen[0].0, 2);
        assert!((seen[0].1 - 0.5).abs() < 1e-9);
        assert_eq!(seen[1].0, 0);
        assert!((seen[1].1 - 1.0).abs() < 1e-9);
        assert!((traj.states[3] + 2.0).abs() < 1e-9);
    }
}

#[test]
fn rhs_without_events_records_none() {
    let rhs = FnRhs::new(1, |_, _x: &[f64], dx: &mut [f64]| dx[0] = 1.0);
    let traj = solve(
        &rhs,
        &[0.0],
        &[0.0, 1.0],
        Solver::Dopri5,
        &Config::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(traj.events.is_empty());
    assert_eq!(traj.stats.event_calls, 0);
}

/// Two event functions with the same root, `x − 0.5` and `2x − 1`, on `dx/dt = 1`.
struct Twins;

impl Rhs for Twins {
    fn n_states(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = 1.0;
        Ok(())
    }
    fn n_events(&self) -> usize {
        2
    }
    fn event_spec(&self, index: usize) -> EventSpec {
        let action = if index == 1 {
            EventAction::Stop
        } else {
            EventAction::Restart
        };
        EventSpec::new(Direction::Rising, action)
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) -> Result<(), RhsError> {
        g[0] = x[0] - 0.5;
        g[1] = 2.0 * x[0] - 1.0;
        Ok(())
    }
}

#[test]
fn simultaneous_events_are_all_recorded_and_stop_wins() {
    for solver in SOLVERS {
        let traj = solve(&Twins, &[0.0], &[0.0, 1.0], solver, &Config::default());
        let traj = traj.unwrap_or_else(|e| panic!("{e}"));
        let indices: Vec<usize> = traj.events.iter().map(|e| e.index).collect();
        assert_eq!(indices, [0, 1], "{solver:?}");
        assert_eq!(traj.events[0].time, traj.events[1].time);
        let StopReason::Event { index: 1, time } = traj.stop else {
            panic!("{:?}", traj.stop)
        };
        assert!((time - 0.5).abs() <= 1e-9);
        assert_eq!(traj.times, [0.0], "no grid time after the stop");
    }
}

/// `x` rises as `t` on `dx/dt = 1`; the event function `(x − 0.5)² − 0.01` dips below zero on
/// (0.4, 0.6) only: a step long enough to cover both crossings sees the same sign at its ends.
struct Dip(Direction);

impl Rhs for Dip {
    fn n_states(&self) -> usize {
        1
    }
    fn eval(&self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx[0] = 1.0;
        Ok(())
    }
    fn n_events(&self) -> usize {
        1
    }
    fn event_spec(&self, _index: usize) -> EventSpec {
        EventSpec::new(self.0, EventAction::Restart)
    }
    fn events(&self, _t: f64, x: &[f64], g: &mut [f64]) -> Result<(), RhsError> {
        g[0] = (x[0] - 0.5).powi(2) - 0.01;
        Ok(())
    }
}

#[test]
fn a_crossing_and_its_return_within_one_step_are_both_found() {
    // dx/dt = 1 is integrated exactly, so the adaptive methods take steps far longer than 0.2:
    // the dip lies inside one step unless the interior samples catch it.
    let grid = uniform_grid(0.0, 1.0, 3);
    for solver in [Solver::Dopri5, Solver::Stiff, Solver::Rk4 { dt: 0.5 }] {
        for (direction, expected) in [
            (Direction::Both, &[0.4, 0.6][..]),
            (Direction::Falling, &[0.4][..]),
            (Direction::Rising, &[0.6][..]),
        ] {
            let traj = solve(&Dip(direction), &[0.0], &grid, solver, &Config::default())
                .unwrap_or_else(|e| panic!("{e}"));
            let times: Vec<f64> = traj.events.iter().map(|e| e.time).collect();
            assert_eq!(
                times.len(),
                expected.len(),
                "{solver:?} {direction:?}: {times:?}"
            );
            for (t, e) in times.iter().zip(expected) {
                assert!((t - e).abs() < 1e-9, "{solver:?} {direction:?}: {times:?}");
            }
        }
    }
}
