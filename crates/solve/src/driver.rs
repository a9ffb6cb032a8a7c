//! The integration loop shared by all methods: steps, output grid, events, failures.

use crate::config::{Config, Settings, Solver};
use crate::dopri5::Dopri5;
use crate::error::{Failure, LastGood, SolveError};
use crate::events::{EventAction, EventRecord, EventTracker};
use crate::output::{OutputWriter, StopReason, Trajectory};
use crate::rhs::Rhs;
use crate::rk4::Rk4;
use crate::rosenbrock::Rodas4;
use crate::stepper::{Ctx, Stepper};

/// Solves `dx/dt = f(t, x)` from `x0` at `grid[0]` to the last grid time and returns the state
/// at every grid time.
///
/// `grid` must be finite and strictly increasing with at least two times; the solver steps on
/// its own and fills the grid by dense output. All work vectors are allocated here, before the
/// loop: the integration loop itself allocates nothing except for each located event (its
/// record) and, in the stiff method, nalgebra's pivot record of each dense LU factorisation
/// (faer's sparse numeric LU may grow its factor buffers; see `sparse.rs`).
///
/// # Errors
///
/// [`SolveError::InvalidInput`] for a bad grid, `x0` or [`Config`]; otherwise the failure that
/// stopped the integration, with the time and the last good state.
pub fn solve<R: Rhs + ?Sized>(
    rhs: &R,
    x0: &[f64],
    grid: &[f64],
    solver: Solver,
    config: &Config,
) -> Result<Trajectory, SolveError> {
    let n = rhs.n_states();
    check_inputs(n, x0, grid)?;
    let (t0, t_end) = (grid[0], grid[grid.len() - 1]);
    let settings = Settings::new(config, n, t0, t_end)?;
    let mut names = rhs.state_names();
    names.truncate(n);
    names.extend((names.len()..n).map(|i| format!("x[{i}]")));
    match solver {
        Solver::Rk4 { dt } => {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(SolveError::InvalidInput(format!(
                    "RK4 step dt is {dt}; it must be positive"
                )));
            }
            run(rhs, Rk4::new(n, dt, t0), x0, grid, settings, names)
        }
        Solver::Dopri5 => run(rhs, Dopri5::new(n), x0, grid, settings, names),
        Solver::Stiff => {
            let stepper =
                Rodas4::new(rhs, config.linear_solver).map_err(SolveError::InvalidInput)?;
            run(rhs, stepper, x0, grid, settings, names)
        }
    }
}

/// A uniform grid of `points` times from `t0` to `t_end` inclusive (at least two points).
///
/// From `t0 = 0` the times are the doubles nearest to the exact `t_end·k/(points − 1)`, with
/// `t_end` read as the decimal it prints as: `uniform_grid(0.0, 0.5, 6)[3]` is `0.3`, which
/// prints as `0.3`, not `0.30000000000000004`. (The quotient of two integers exact in a double
/// is rounded once.) Otherwise, and when those integers exceed 2⁵³, `t0 + (t_end − t0)·k/(points − 1)`.
pub fn uniform_grid(t0: f64, t_end: f64, points: usize) -> Vec<f64> {
    let points = points.max(2);
    let last = (points - 1) as f64;
    let exact = if t0 == 0.0 {
        decimal_grid(t_end, points)
    } else {
        None
    };
    let time = |k: usize| match exact {
        Some((scale, denominator)) => (k as f64 * scale) / denominator,
        None => t0 + (t_end - t0) * k as f64 / last,
    };
    (0..points)
        .map(|k| if k + 1 == points { t_end } else { time(k) })
        .collect()
}

/// `t_end` as `m/10^e` with the fewest decimals `e` that give it back, as the numerator scale
/// `m` and denominator `(points − 1)·10^e` of `t_k = k·m/((points − 1)·10^e)`, both integers
/// exact in a double for every `k`; `None` when they are not (then the grid is a product).
/// Found without formatting, so a run allocates nothing for it.
fn decimal_grid(t_end: f64, points: usize) -> Option<(f64, f64)> {
    const EXACT: f64 = 9_007_199_254_740_992.0; // 2⁵³
    if !(t_end.is_finite() && t_end > 0.0) {
        return None;
    }
    let steps = (points - 1) as f64;
    let mut power = 1.0f64;
    for _ in 0..=17 {
        let m = (t_end * power).round();
        if m > EXACT {
            return None;
        }
        // Both exact and the quotient rounded once: t_end is the double nearest m/10^e.
        if m / power == t_end {
            let denominator = steps * power;
            return (m * steps <= EXACT && denominator <= EXACT).then_some((m, denominator));
        }
        power *= 10.0;
    }
    None
}

fn check_inputs(n: usize, x0: &[f64], grid: &[f64]) -> Result<(), SolveError> {
    let invalid = |m: String| Err(SolveError::InvalidInput(m));
    if n == 0 {
        return invalid("the model has no states".to_owned());
    }
    if x0.len() != n {
        return invalid(format!(
            "x0 has {} values but the model has {n} states",
            x0.len()
        ));
    }
    if let Some((i, v)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return invalid(format!("x0[{i}] is {v}"));
    }
    if grid.len() < 2 {
        return invalid(format!(
            "the time grid needs at least two times, got {}",
            grid.len()
        ));
    }
    if let Some(t) = grid.iter().find(|t| !t.is_finite()) {
        return invalid(format!("the time grid contains {t}"));
    }
    if let Some(w) = grid.windows(2).find(|w| w[1] <= w[0]) {
        return invalid(format!(
            "the time grid must increase strictly, but {} is followed by {}",
            w[0], w[1]
        ));
    }
    Ok(())
}

/// Times a step that crossed an event may be discarded and retaken to land on the crossing.
const MAX_EVENT_REFINEMENTS: u32 = 8;

/// The loop: step, check events, write grid rows, restart or stop at events.
///
/// A step that crosses an event function is not trusted as it stands: its stages beyond the
/// crossing saw the model's other branch, which spoils the dense output the crossing was located
/// with. Unless the crossing lies within the event tolerance of the step's end (or start), the
/// step is rolled back and retaken to end at the estimated crossing; this repeats until the
/// estimate settles (at most [`MAX_EVENT_REFINEMENTS`] times), so the located time is as accurate
/// as the pre-event solution.
fn run<R: Rhs + ?Sized, S: Stepper>(
    rhs: &R,
    mut stepper: S,
    x0: &[f64],
    grid: &[f64],
    settings: Settings,
    names: Vec<String>,
) -> Result<Trajectory, SolveError> {
    let t_end = grid[grid.len() - 1];
    let (h_min, max_steps) = (settings.h_min, settings.max_steps);
    let mut ctx = Ctx::new(rhs, settings);
    let mut events = EventTracker::new(rhs, x0.len(), ctx.settings.event_tol);
    let mut out = OutputWriter::new(grid, x0);
    let mut records: Vec<EventRecord> = Vec::new();
    let fail = |f: Failure, stepper: &S| {
        let last = LastGood {
            t: stepper.t(),
            names: names.clone(),
            values: stepper.x().to_vec(),
        };
        f.into_error(last, h_min, max_steps)
    };
    let started = stepper
        .start(&mut ctx, grid[0], x0)
        .and_then(|()| events.reset(&mut ctx, grid[0], x0));
    started.map_err(|f| fail(f, &stepper))?;
    let times = rhs.stop_times().map_err(|e| {
        let failure = Failure::Rhs {
            t: grid[0],
            error: e.in_call(crate::rhs::RhsCall::StopTimes),
        };
        fail(failure, &stepper)
    })?;
    let mut stop_times = StopTimes::new(times, grid[0], t_end);
    let (mut limit, mut refinements) = (stop_times.next(), 0);
    let mut stop = StopReason::ReachedEnd;
    while stepper.t() < t_end {
        stepper
            .step(&mut ctx, limit)
            .map_err(|f| fail(f, &stepper))?;
        let crossing = events
            .find(&mut ctx, &mut stepper)
            .map_err(|f| fail(f, &stepper))?;
        let Some(time) = crossing else {
            let t = stepper.t();
            out.emit_through(&mut stepper, t);
            if stop_times.passed(t) && t < t_end {
                stepper.resume(&mut ctx).map_err(|f| fail(f, &stepper))?;
            }
            if t >= limit {
                limit = stop_times.next();
            }
            continue;
        };
        let tol = events.tol();
        let inside = stepper.t() - time > tol && time - stepper.t_prev() > tol;
        if inside && refinements < MAX_EVENT_REFINEMENTS {
            refinements += 1;
            stepper.rollback();
            ctx.stats.steps_accepted -= 1;
            ctx.stats.steps_rejected += 1;
            limit = time;
            continue;
        }
        let stops = events
            .record(&mut ctx, &mut stepper, time, &mut records)
            .map_err(|f| fail(f, &stepper))?;
        out.emit_through(&mut stepper, time);
        if stops {
            let index = records
                .iter()
                .rev()
                .find(|r| r.time == time && events.action(r.index) == EventAction::Stop);
            stop = StopReason::Event {
                index: index.map_or(0, |r| r.index),
                time,
            };
            break;
        }
        let restarted = stepper
            .start(&mut ctx, time, events.event_state())
            .and_then(|()| events.reset(&mut ctx, time, stepper.x()));
        restarted.map_err(|f| fail(f, &stepper))?;
        stop_times.passed(time);
        (limit, refinements) = (stop_times.next(), 0);
    }
    let (times, states) = out.finish();
    Ok(Trajectory {
        names,
        times,
        states,
        events: records,
        stops: stop_times.reached(),
        stop,
        stats: ctx.stats,
        warnings: stepper.warnings(),
    })
}

/// The stop times inside `(t0, t_end)`, sorted, with the first not yet reached.
struct StopTimes {
    times: Vec<f64>,
    next: usize,
    t_end: f64,
}

impl StopTimes {
    fn new(mut times: Vec<f64>, t0: f64, t_end: f64) -> Self {
        times.retain(|&t| t > t0 && t < t_end);
        times.sort_by(f64::total_cmp);
        times.dedup();
        Self {
            times,
            next: 0,
            t_end,
        }
    }

    /// The stop times reached so far.
    fn reached(mut self) -> Vec<f64> {
        self.times.truncate(self.next);
        self.times
    }

    /// The first stop time not yet reached, or `t_end`.
    fn next(&self) -> f64 {
        self.times.get(self.next).copied().unwrap_or(self.t_end)
    }

    /// Marks every stop time up to `t` as reached; `true` when `t` is one of them (the
    /// integrator has landed on it).
    fn passed(&mut self, t: f64) -> bool {
        let mut landed = false;
        while let Some(&s) = self.times.get(self.next)
            && s <= t
        {
            landed |= s == t;
            self.next += 1;
        }
        landed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rhs::FnRhs;

    #[test]
    fn bad_inputs_are_reported() {
        let rhs = FnRhs::new(1, |_, x: &[f64], dx: &mut [f64]| dx[0] = -x[0]);
        let cfg = Config::default();
        let msg =
            |r: Result<Trajectory, SolveError>| r.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(
            msg(solve(&rhs, &[1.0, 2.0], &[0.0, 1.0], Solver::Dopri5, &cfg))
                .contains("x0 has 2 values")
        );
        assert!(msg(solve(&rhs, &[1.0], &[0.0], Solver::Dopri5, &cfg)).contains("at least two"));
        assert!(
            msg(solve(&rhs, &[1.0], &[0.0, 1.0, 1.0], Solver::Dopri5, &cfg))
                .contains("increase strictly")
        );
        assert!(
            msg(solve(
                &rhs,
                &[1.0],
                &[0.0, 1.0],
                Solver::Rk4 { dt: 0.0 },
                &cfg
            ))
            .contains("dt is 0")
        );
        assert!(
            msg(solve(&rhs, &[f64::NAN], &[0.0, 1.0], Solver::Stiff, &cfg))
                .contains("x0[0] is NaN")
        );
    }

    #[test]
    fn uniform_grid_ends_exactly() {
        let g = uniform_grid(0.0, 0.3, 4);
        assert_eq!(g.len(), 4);
        assert_eq!(g[3], 0.3);
        assert!((g[1] - 0.1).abs() < 1e-16);
        assert_eq!(uniform_grid(1.0, 2.0, 0), [1.0, 2.0]);
    }

    #[test]
    fn uniform_grid_times_print_as_their_decimals() {
        // issue 13: `0.3`, not `0.30000000000000004`.
        // Each of these printed with a tail of 9s or 0…01 before.
        assert_eq!(uniform_grid(0.0, 0.3, 4)[1].to_string(), "0.1");
        assert_eq!(uniform_grid(0.0, 0.9, 11)[1].to_string(), "0.09");
        assert_eq!(uniform_grid(0.0, 0.1, 501)[3].to_string(), "0.0006");
        assert_eq!(uniform_grid(0.0, 0.3, 101)[17].to_string(), "0.051");
        let grid = uniform_grid(0.0, 1.0, 501);
        assert!(grid.windows(2).all(|w| w[1] > w[0]));
        assert!(grid.iter().all(|t| t.to_string().len() <= 5), "{grid:?}");
        // t_end with more digits than a double's integers hold falls back to the product.
        let odd = uniform_grid(0.0, 1.0 / 3.0, 4);
        assert_eq!(odd[3], 1.0 / 3.0);
        assert!((odd[1] - 1.0 / 9.0).abs() < 1e-16);
    }

    #[test]
    fn every_method_solves_exponential_decay() {
        let rhs = FnRhs::new(1, |_, x: &[f64], dx: &mut [f64]| dx[0] = -x[0]);
        let grid = uniform_grid(0.0, 2.0, 21);
        let cfg = Config::with_tolerances(1e-9, 1e-12);
        for solver in [Solver::Rk4 { dt: 1e-3 }, Solver::Dopri5, Solver::Stiff] {
            let traj = solve(&rhs, &[1.0], &grid, solver, &cfg);
            let Ok(traj) = traj else {
                panic!("{solver:?}: {traj:?}")
            };
            assert_eq!(traj.times, grid);
            for (t, row) in traj.times.iter().zip(traj.rows()) {
                let exact = (-t).exp();
                assert!(
                    (row[0] - exact).abs() < 1e-8,
                    "{solver:?} at t = {t}: {} vs {exact}",
                    row[0]
                );
            }
            assert_eq!(traj.stop, StopReason::ReachedEnd);
        }
    }

    /// `dx/dt` jumps from 1 to −2 at `t = 0.3` (an input step): with the jump declared as a stop
    /// time every method is exact there (the pieces are polynomials of degree 1), and the
    /// adaptive ones need fewer evaluations than when they have to find the jump themselves.
    struct Jump {
        declare: bool,
    }

    impl Rhs for Jump {
        fn n_states(&self) -> usize {
            1
        }
        fn eval(&self, t: f64, _x: &[f64], dxdt: &mut [f64]) -> Result<(), crate::RhsError> {
            dxdt[0] = if t < 0.3 { 1.0 } else { -2.0 };
            Ok(())
        }
        fn stop_times(&self) -> Result<Vec<f64>, crate::RhsError> {
            Ok(if self.declare {
                // Out of the span, repeated and unsorted: all tolerated.
                vec![2.5, 0.3, -1.0, 0.3]
            } else {
                Vec::new()
            })
        }
    }

    #[test]
    fn steps_land_on_stop_times() {
        let grid = uniform_grid(0.0, 1.0, 11);
        let exact = |t: f64| if t < 0.3 { t } else { 0.3 - 2.0 * (t - 0.3) };
        let cfg = Config::with_tolerances(1e-6, 1e-9);
        for solver in [Solver::Rk4 { dt: 0.07 }, Solver::Dopri5, Solver::Stiff] {
            let declared = solve(&Jump { declare: true }, &[0.0], &grid, solver, &cfg);
            let undeclared = solve(&Jump { declare: false }, &[0.0], &grid, solver, &cfg);
            let (Ok(declared), Ok(undeclared)) = (declared, undeclared) else {
                panic!("{solver:?} failed");
            };
            assert_eq!(declared.stops, [0.3], "{solver:?}");
            assert!(undeclared.stops.is_empty());
            for (t, row) in declared.times.iter().zip(declared.rows()) {
                assert!(
                    (row[0] - exact(*t)).abs() < 1e-12,
                    "{solver:?} at t = {t}: {} vs {}",
                    row[0],
                    exact(*t)
                );
            }
            let worst = |traj: &Trajectory| {
                traj.times
                    .iter()
                    .zip(traj.rows())
                    .map(|(t, row)| (row[0] - exact(*t)).abs())
                    .fold(0.0, f64::max)
            };
            assert!(worst(&undeclared) > 1e-9, "{solver:?}: the jump matters");
            if solver != (Solver::Rk4 { dt: 0.07 }) {
                assert!(
                    declared.stats.rhs_calls < undeclared.stats.rhs_calls,
                    "{solver:?}: {} vs {} evaluations",
                    declared.stats.rhs_calls,
                    undeclared.stats.rhs_calls
                );
            }
        }
    }
}
