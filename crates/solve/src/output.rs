//! What a solve returns: the [`Trajectory`] on the requested time grid.

use serde::{Deserialize, Serialize};

use crate::events::EventRecord;
use crate::stats::Stats;
use crate::stepper::Stepper;

/// Why the solve ended (failures are errors, not stop reasons).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StopReason {
    /// The last grid time was reached.
    ReachedEnd,
    /// An event whose action is [`EventAction::Stop`](crate::EventAction::Stop) happened.
    Event {
        /// Which event function.
        index: usize,
        /// When, in seconds.
        time: f64,
    },
}

/// The solution on the requested grid, with the events met and the work it cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// State names, in state order (from [`Rhs::state_names`](crate::Rhs::state_names)).
    pub names: Vec<String>,
    /// The output times: the requested grid, up to the stop time if an event stopped the solve.
    pub times: Vec<f64>,
    /// One row per time, one column per state. Rows are interpolated with the method's dense
    /// output, not produced by landing steps on the grid.
    pub states: Vec<Vec<f64>>,
    /// Events in the order they happened.
    pub events: Vec<EventRecord>,
    /// Why the solve ended.
    pub stop: StopReason,
    /// Work counters.
    pub stats: Stats,
}

impl Trajectory {
    /// The state at the last output time.
    pub fn final_state(&self) -> Option<&[f64]> {
        self.states.last().map(Vec::as_slice)
    }

    /// The history of state `index` over the output times (`None` if there is no such state).
    pub fn column(&self, index: usize) -> Option<Vec<f64>> {
        (index < self.names.len()).then(|| self.states.iter().map(|row| row[index]).collect())
    }
}

/// Fills the preallocated output rows as the integration passes the grid times.
pub(crate) struct OutputWriter<'g> {
    grid: &'g [f64],
    states: Vec<Vec<f64>>,
    next: usize,
}

impl<'g> OutputWriter<'g> {
    /// Rows for every grid time, allocated now so the integration loop never allocates; row 0 is
    /// the initial state.
    pub(crate) fn new(grid: &'g [f64], x0: &[f64]) -> Self {
        let mut states = vec![vec![0.0; x0.len()]; grid.len()];
        states[0].copy_from_slice(x0);
        Self {
            grid,
            states,
            next: 1,
        }
    }

    /// Writes every grid time up to `t_limit` (inclusive) that the stepper's last step covers.
    pub(crate) fn emit_through<S: Stepper>(&mut self, stepper: &mut S, t_limit: f64) {
        while self.next < self.grid.len() && self.grid[self.next] <= t_limit {
            let t = self.grid[self.next];
            let row = &mut self.states[self.next];
            if t == stepper.t() {
                row.copy_from_slice(stepper.x());
            } else {
                stepper.interpolate(t, row);
            }
            self.next += 1;
        }
    }

    /// The grid times and rows written so far.
    pub(crate) fn finish(mut self) -> (Vec<f64>, Vec<Vec<f64>>) {
        self.states.truncate(self.next);
        (self.grid[..self.next].to_vec(), self.states)
    }
}
