//! Events: zero-crossing functions declared by laws such as relief cracking, check-valve closing,
//! end stops and Coulomb friction sign changes.
//!
//! After every accepted step the driver evaluates `g(t, x)` and compares signs with the step's
//! start. For each function that changed sign in its declared [`Direction`] the crossing is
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
//! A function that starts at exactly 0 triggers only when it later crosses; two crossings
//! within one step cancel and are missed (bound `h_max` to rule that out).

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
}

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
                message: format!("event functions: {}", e.message()),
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
        let mut earliest: Option<f64> = None;
        for i in 0..self.specs.len() {
            if crossed(self.specs[i].direction, self.g_prev[i], self.g_new[i]) {
                let t = self.locate(ctx, stepper, i, (t0, t1))?;
                earliest = Some(earliest.map_or(t, |e: f64| e.min(t)));
            }
        }
        if earliest.is_none() {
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
            // The located function's own root search ended on the new side at `time` with this
            // same interpolation, so it is always among them.
            if crossed(self.specs[i].direction, self.g_prev[i], self.g_try[i]) {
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

    /// Narrows the crossing of function `i` in `(a, b)` by Illinois regula falsi; returns the
    /// bracket end on the new side once the bracket is shorter than the tolerance.
    fn locate<R: Rhs + ?Sized, S: Stepper>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        stepper: &mut S,
        i: usize,
        (mut a, mut b): (f64, f64),
    ) -> Result<f64, Failure> {
        let (mut ga, mut gb) = (self.g_prev[i], self.g_new[i]);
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
