//! Events: zero-crossing functions declared by laws such as relief cracking, check-valve closing,
//! end stops and Coulomb friction sign changes.
//!
//! After every accepted step the driver evaluates `g(t, x)` at the step's end and at three
//! interior times on the dense output, and compares signs along them from the step's start. For
//! each function that changed sign in its declared [`Direction`] the first such crossing is
//! bracketed with the step's dense output and narrowed by the Illinois variant of regula falsi
//! until the bracket is shorter than the event time tolerance. The earliest crossing wins; other
//! functions that have already crossed at that time are reported at the same time. Unless the
//! crossing is at the step's end already, the driver then retakes the step to end there and looks
//! again (see `driver.rs`), because the stages past the switch saw the other branch of the model.
//!
//! The reported time is the bracket's far end, so the state recorded and restarted from lies on
//! the new side of the switching surface: a right-hand side that picks its branch from the state
//! (`q_relief = 0` below the cracking pressure) evaluates its new branch after a restart.
//!
//! A function that starts at exactly 0 triggers only when it later crosses; a crossing and its
//! return within one quarter of a step cancel and are missed (bound `h_max` to rule that out).

use serde::{Deserialize, Serialize};

use crate::error::{Failure, Quantity, first_non_finite};
use crate::rhs::Rhs;
use crate::stepper::{Ctx, Stepper};

/// Which sign changes of an event function count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Direction {
    /// From negative to zero or positive (e.g. pressure rising through the cracking pressure).
    Rising,
    /// From positive to zero or negative (e.g. a check valve's pressure drop falling through 0).
    Falling,
    /// Either way (e.g. a velocity changing sign under Coulomb friction).
    #[default]
    Both,
}

/// What the solver does when an event is located.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum EventAction {
    /// End the solve at the event: [`StopReason::Event`](crate::StopReason::Event).
    Stop,
    /// Record the event and restart the integrator from it (fresh first stage, fresh step size),
    /// so the right-hand side is evaluated on its new branch.
    #[default]
    Restart,
}

/// How one event function triggers and what follows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EventSpec {
    /// The sign changes that count.
    pub direction: Direction,
    /// Stop or restart.
    pub action: EventAction,
}

impl EventSpec {
    /// An event that counts sign changes in `direction` and then does `action`.
    pub fn new(direction: Direction, action: EventAction) -> Self {
        Self { direction, action }
    }
}

/// One located event.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventRecord {
    /// Which event function crossed (its index in [`Rhs::events`]).
    pub index: usize,
    /// When, in seconds (within the event tolerance after the crossing).
    pub time: f64,
    /// The state at `time`.
    pub state: Vec<f64>,
}

/// The event functions' work vectors and last values (allocated once per solve).
pub(crate) struct EventTracker {
    specs: Vec<EventSpec>,
    g_prev: Vec<f64>,
    g_new: Vec<f64>,
    g_try: Vec<f64>,
    x_try: Vec<f64>,
    tol: f64,
    /// `g` at the interior sample times of the last step, `INTERIOR_SAMPLES` rows of `m`.
    g_inside: Vec<f64>,
    /// The functions located in the last step that crossed by the earliest time; `record`
    /// reports them even when `g` is back on its old side there (a double crossing).
    located: Vec<usize>,
}

/// Interior times of each step at which the event functions are also evaluated (on the dense
/// output), so that a function that crosses and crosses back within one step (a friction force
/// chattering, a valve fluttering) is caught: the step is split at `k/(INTERIOR_SAMPLES + 1)`.
/// A crossing pair between two samples is still missed; bound `h_max` for those.
const INTERIOR_SAMPLES: usize = 3;

/// Whether `a → b` is a crossing in direction `d`.
#[inline]
fn crossed(d: Direction, a: f64, b: f64) -> bool {
    let rising = a < 0.0 && b >= 0.0;
    let falling = a > 0.0 && b <= 0.0;
    match d {
        Direction::Rising => rising,
        Direction::Falling => falling,
        Direction::Both => rising || falling,
    }
}

impl EventTracker {
    /// The tracker for the events of `rhs` (possibly none) with bracket tolerance `tol` seconds.
    pub(crate) fn new<R: Rhs + ?Sized>(rhs: &R, n: usize, tol: f64) -> Self {
        let m = rhs.n_events();
        Self {
            specs: (0..m).map(|i| rhs.event_spec(i)).collect(),
            g_prev: vec![0.0; m],
            g_new: vec![0.0; m],
            g_try: vec![0.0; m],
            x_try: vec![0.0; n],
            tol,
            g_inside: vec![0.0; m * INTERIOR_SAMPLES],
            located: Vec::with_capacity(m),
        }
    }

    /// Whether there are any event functions.
    pub(crate) fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// The action of event `index`.
    pub(crate) fn action(&self, index: usize) -> EventAction {
        self.specs[index].action
    }

    /// Evaluates `g` into `out`, counted and checked.
    fn eval_g<R: Rhs + ?Sized>(
        ctx: &mut Ctx<'_, R>,
        t: f64,
        x: &[f64],
        out: &mut [f64],
    ) -> Result<(), Failure> {
        ctx.stats.event_calls += 1;
        if let Err(e) = ctx.rhs.events(t, x, out) {
            return Err(Failure::Rhs {
                t,
                error: e.in_call(crate::rhs::RhsCall::Events),
            });
        }
        match first_non_finite(out) {
            None => Ok(()),
            Some((i, value)) => Err(Failure::NonFinite {
                t,
                quantity: Quantity::Event(i),
                value,
            }),
        }
    }

    /// Records `g` at a (re)start point.
    pub(crate) fn reset<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        t: f64,
        x: &[f64],
    ) -> Result<(), Failure> {
        if self.is_empty() {
            return Ok(());
        }
        Self::eval_g(ctx, t, x, &mut self.g_prev)
    }

    /// Checks the step just taken by `stepper`: the earliest crossing time in it (on the new
    /// side, within the tolerance), or `None`, in which case the tracker moves on to the step's
    /// end. After a crossing the tracker stays at the step's start, so the step may be rolled back.
    pub(crate) fn find<R: Rhs + ?Sized, S: Stepper>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        stepper: &mut S,
    ) -> Result<Option<f64>, Failure> {
        if self.is_empty() {
            return Ok(None);
        }
        let (t0, t1) = (stepper.t_prev(), stepper.t());
        Self::eval_g(ctx, t1, stepper.x(), &mut self.g_new)?;
        let m = self.specs.len();
        // A function whose sign at the end differs from the start crossed (at least once); one
        // with the same sign may have crossed twice, which the interior samples reveal.
        let sample_time =
            |k: usize| t0 + (t1 - t0) * (k + 1) as f64 / (INTERIOR_SAMPLES + 1) as f64;
        if t1 > t0 {
            for k in 0..INTERIOR_SAMPLES {
                let t = sample_time(k);
                stepper.interpolate(t, &mut self.x_try);
                Self::eval_g(ctx, t, &self.x_try, &mut self.g_try)?;
                self.g_inside[k * m..(k + 1) * m].copy_from_slice(&self.g_try);
            }
        }
        let mut found: Vec<(usize, f64)> = Vec::new();
        for i in 0..m {
            let d = self.specs[i].direction;
            // The first pair of consecutive samples (start, interior…, end) that crosses.
            let (mut ta, mut ga) = (t0, self.g_prev[i]);
            let mut bracket = None;
            let interior = if t1 > t0 { INTERIOR_SAMPLES } else { 0 };
            for k in 0..=interior {
                let (tb, gb) = if k < interior {
                    (sample_time(k), self.g_inside[k * m + i])
                } else {
                    (t1, self.g_new[i])
                };
                if crossed(d, ga, gb) {
                    bracket = Some(((ta, ga), (tb, gb)));
                    break;
                }
                (ta, ga) = (tb, gb);
            }
            if let Some((a, b)) = bracket {
                let t = self.locate(ctx, stepper, i, a, b)?;
                found.push((i, t));
            }
        }
        let earliest = found.iter().map(|&(_, t)| t).reduce(f64::min);
        self.located.clear();
        if let Some(e) = earliest {
            self.located.extend(
                found
                    .iter()
                    .filter(|&&(_, t)| t <= e + self.tol)
                    .map(|&(i, _)| i),
            );
        } else {
            std::mem::swap(&mut self.g_prev, &mut self.g_new);
        }
        Ok(earliest)
    }

    /// Records every function that has crossed by `time` (found by [`find`](Self::find) in the
    /// stepper's last step) into `records`; returns whether any of them asks to stop. The state at
    /// `time` is then [`event_state`](Self::event_state).
    pub(crate) fn record<R: Rhs + ?Sized, S: Stepper>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        stepper: &mut S,
        time: f64,
        records: &mut Vec<EventRecord>,
    ) -> Result<bool, Failure> {
        if time == stepper.t() {
            self.x_try.copy_from_slice(stepper.x());
        } else {
            stepper.interpolate(time, &mut self.x_try);
        }
        Self::eval_g(ctx, time, &self.x_try, &mut self.g_try)?;
        let mut stop = false;
        for i in 0..self.specs.len() {
            // The located functions' own root searches ended on the new side at `time` with this
            // same interpolation; a function that crossed twice may be back on its old side
            // relative to the step's start, so those are taken from `located`.
            if crossed(self.specs[i].direction, self.g_prev[i], self.g_try[i])
                || self.located.contains(&i)
            {
                stop |= self.specs[i].action == EventAction::Stop;
                records.push(EventRecord {
                    index: i,
                    time,
                    state: self.x_try.clone(),
                });
                ctx.stats.events += 1;
            }
        }
        Ok(stop)
    }

    /// The state of the last recorded event.
    pub(crate) fn event_state(&self) -> &[f64] {
        &self.x_try
    }

    /// The event time tolerance, in seconds.
    pub(crate) fn tol(&self) -> f64 {
        self.tol
    }

    /// Narrows the crossing of function `i` in `(a, b)` (with `g_i` at both ends) by Illinois
    /// regula falsi; returns the bracket end on the new side once the bracket is shorter than
    /// the tolerance.
    fn locate<R: Rhs + ?Sized, S: Stepper>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        stepper: &mut S,
        i: usize,
        (mut a, mut ga): (f64, f64),
        (mut b, mut gb): (f64, f64),
    ) -> Result<f64, Failure> {
        let old_side = ga.signum();
        let mut last_moved = 0i8;
        for _ in 0..200 {
            if gb == 0.0 || b - a <= self.tol {
                break;
            }
            let secant = (a * gb - b * ga) / (gb - ga);
            let mut c = if secant > a && secant < b {
                secant
            } else {
                0.5 * (a + b)
            };
            // Keep each probe at least a quarter-tolerance inside, so the bracket always shrinks.
            c = c.clamp(a + 0.25 * self.tol, b - 0.25 * self.tol);
            stepper.interpolate(c, &mut self.x_try);
            Self::eval_g(ctx, c, &self.x_try, &mut self.g_try)?;
            let gc = self.g_try[i];
            if gc == 0.0 || gc.signum() != old_side {
                (b, gb) = (c, gc);
                if last_moved == 1 {
                    ga *= 0.5;
                }
                last_moved = 1;
            } else {
                (a, ga) = (c, gc);
                if last_moved == -1 {
                    gb *= 0.5;
                }
                last_moved = -1;
            }
        }
        Ok(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings_respect_direction() {
        assert!(crossed(Direction::Rising, -1.0, 0.0));
        assert!(crossed(Direction::Rising, -1.0, 2.0));
        assert!(!crossed(Direction::Rising, 1.0, -2.0));
        assert!(
            !crossed(Direction::Rising, 0.0, 2.0),
            "leaving zero is not a crossing"
        );
        assert!(crossed(Direction::Falling, 1.0, -2.0));
        assert!(!crossed(Direction::Falling, -1.0, 2.0));
        assert!(crossed(Direction::Both, 1.0, -2.0) && crossed(Direction::Both, -1.0, 2.0));
    }

    #[test]
    fn spec_defaults_are_both_and_restart() {
        let s = EventSpec::default();
        assert_eq!(s, EventSpec::new(Direction::Both, EventAction::Restart));
    }
}
