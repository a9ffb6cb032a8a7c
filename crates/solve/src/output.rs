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

/// Something a solve finished despite, which its caller should tell the user.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum SolveWarning {
    /// RK4's fixed step did not resolve the model's fastest dynamics: on `steps` steps the
    /// estimate of `h·|λ|` from the stages (see the `rk4` module) exceeded 1, at most `ratio`
    /// at time `t`. The run stayed stable, but its numbers may be far from the solution.
    Rk4Unresolved {
        /// The step, in seconds.
        dt: f64,
        /// How many steps were unresolved.
        steps: u64,
        /// Where the ratio was largest, in seconds.
        t: f64,
        /// The largest ratio `h·|λ|`.
        ratio: f64,
    },
}

impl std::fmt::Display for SolveWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Rk4Unresolved {
                dt,
                steps,
                t,
                ratio,
            } => write!(
                f,
                "RK4 at dt = {dt:e} s does not resolve the model's fastest dynamics on {steps} \
                 steps (h·|λ| up to {ratio:.2} at t = {t:e} s; accurate needs about 1 or less): \
                 the numbers may be far from the solution; take dt ≤ {:.1e} s or an adaptive \
                 solver",
                dt / ratio
            ),
        }
    }
}

/// The solution on the requested grid, with the events met and the work it cost.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// State names, in state order (from [`Rhs::state_names`](crate::Rhs::state_names)).
    pub names: Vec<String>,
    /// The output times: the requested grid, up to the stop time if an event stopped the solve.
    pub times: Vec<f64>,
    /// The states, one row per time, row-major: the state at `times[i]` is
    /// `states[i·n .. (i+1)·n]` with `n = names.len()` (use [`row`](Self::row) or
    /// [`rows`](Self::rows)). One flat buffer, so writing the output allocates nothing per row.
    /// Rows are interpolated with the method's dense output, not produced by landing steps on the
    /// grid.
    pub states: Vec<f64>,
    /// Events in the order they happened.
    pub events: Vec<EventRecord>,
    /// The [stop times](crate::Rhs::stop_times) inside the span that steps landed on, in
    /// order (seconds).
    #[serde(default)]
    pub stops: Vec<f64>,
    /// Why the solve ended.
    pub stop: StopReason,
    /// Work counters.
    pub stats: Stats,
    /// What the solve finished despite (RK4's unresolved steps), in the order found.
    #[serde(default)]
    pub warnings: Vec<SolveWarning>,
}

impl Trajectory {
    /// The number of states (columns).
    pub fn n_states(&self) -> usize {
        self.names.len()
    }

    /// The state at `times[i]`.
    pub fn row(&self, i: usize) -> Option<&[f64]> {
        let n = self.n_states();
        self.states.get(i * n..(i + 1) * n)
    }

    /// The states, one slice per output time.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.states.chunks_exact(self.n_states().max(1))
    }

    /// The state at the last output time.
    pub fn final_state(&self) -> Option<&[f64]> {
        self.times.len().checked_sub(1).and_then(|i| self.row(i))
    }

    /// The history of state `index` over the output times (`None` if there is no such state).
    pub fn column(&self, index: usize) -> Option<Vec<f64>> {
        (index < self.n_states()).then(|| self.rows().map(|row| row[index]).collect())
    }
}

/// Fills the preallocated output rows as the integration passes the grid times.
pub(crate) struct OutputWriter<'g> {
    grid: &'g [f64],
    n: usize,
    states: Vec<f64>,
    next: usize,
}

impl<'g> OutputWriter<'g> {
    /// Rows for every grid time, allocated now so the integration loop never allocates; row 0 is
    /// the initial state.
    pub(crate) fn new(grid: &'g [f64], x0: &[f64]) -> Self {
        let n = x0.len();
        let mut states = vec![0.0; n * grid.len()];
        states[..n].copy_from_slice(x0);
        Self {
            grid,
            n,
            states,
            next: 1,
        }
    }

    /// Writes every grid time up to `t_limit` (inclusive) that the stepper's last step covers.
    pub(crate) fn emit_through<S: Stepper>(&mut self, stepper: &mut S, t_limit: f64) {
        while self.next < self.grid.len() && self.grid[self.next] <= t_limit {
            let t = self.grid[self.next];
            let row = &mut self.states[self.next * self.n..(self.next + 1) * self.n];
            if t == stepper.t() {
                row.copy_from_slice(stepper.x());
            } else {
                stepper.interpolate(t, row);
            }
            self.next += 1;
        }
    }

    /// The grid times and rows written so far.
    pub(crate) fn finish(mut self) -> (Vec<f64>, Vec<f64>) {
        self.states.truncate(self.next * self.n);
        (self.grid[..self.next].to_vec(), self.states)
    }
}
