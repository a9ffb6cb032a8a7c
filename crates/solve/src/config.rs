//! Solver choice and settings.

use serde::{Deserialize, Serialize};

use crate::error::SolveError;

/// Which integrator to run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Solver {
    /// Classical 4th-order Runge–Kutta at a fixed step `dt` (seconds): the book's CSSL default,
    /// for reproducing its runs. Tolerances set no step; they only weight the norm in which
    /// each step estimates `h·|λ|` of the fastest dynamics from its stages: beyond RK4's
    /// stability limit for three steps in a row the solve stops with
    /// [`SolveError::Unstable`](crate::SolveError::Unstable), and unresolved steps
    /// (`h·|λ| > 1`) give a [`SolveWarning`](crate::SolveWarning) on the trajectory. Steps land
    /// on `t0 + k·dt`, on `t_end`, on events and on the right-hand side's stop times (input
    /// corners, where a fixed step across the corner would lose an order of accuracy), then
    /// continue on the lattice.
    Rk4 {
        /// The step, in seconds.
        dt: f64,
    },
    /// Adaptive explicit Dormand–Prince 5(4) with FSAL, Hairer's PI step control and 4th-order
    /// dense output: the default for non-stiff models.
    #[default]
    Dopri5,
    /// Adaptive linearly implicit Rodas4 (Hairer–Wanner), L-stable and stiffly accurate, with the
    /// model's Jacobian and 3rd-order dense output: for stiff models.
    Stiff,
}

/// The stiff method's linear solver for its iteration matrix `I/(hγ) − J`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LinearSolver {
    /// Sparse (faer) when the right-hand side declares a Jacobian pattern with at least 32 states
    /// and at most 4 entries per row, or more than 256 states; dense (nalgebra) otherwise. The
    /// rule comes from measurements (the threshold table of `cargo bench --bench solvers`).
    #[default]
    Auto,
    /// Always the dense LU (`n²` storage, `O(n³)` per factorisation).
    Dense,
    /// Always the sparse LU on the declared pattern; an error if the right-hand side has none.
    Sparse,
}

/// A tolerance that is the same for every state or given per state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Tolerance {
    /// One value for all states.
    Scalar(f64),
    /// One value per state, in state order.
    PerState(Vec<f64>),
}

impl From<f64> for Tolerance {
    fn from(value: f64) -> Self {
        Self::Scalar(value)
    }
}

impl From<Vec<f64>> for Tolerance {
    fn from(values: Vec<f64>) -> Self {
        Self::PerState(values)
    }
}

impl Tolerance {
    /// One value per state, checked: finite, at least `min`, and `n` of them.
    pub(crate) fn expand(&self, n: usize, what: &str, min: f64) -> Result<Vec<f64>, SolveError> {
        let values = match self {
            Self::Scalar(v) => vec![*v; n],
            Self::PerState(v) if v.len() == n => v.clone(),
            Self::PerState(v) => {
                return Err(SolveError::InvalidInput(format!(
                    "{what} has {} values but the model has {n} states",
                    v.len()
                )));
            }
        };
        if let Some((i, v)) = values
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= min))
        {
            return Err(SolveError::InvalidInput(format!(
                "{what} for state {i} is {v}; it must be finite and at least {min:e}"
            )));
        }
        Ok(values)
    }
}

/// Settings shared by the integrators. `Config::default()` suits hydraulic models in SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// Relative tolerance (default `1e-6`). Not used by [`Solver::Rk4`].
    pub rtol: Tolerance,
    /// Absolute tolerance in the states' own units (default `1e-9`: SI states such as metres and
    /// m/s are small, and for pressures of MPa the relative part dominates). Not used by RK4.
    pub atol: Tolerance,
    /// First step (default `None`: chosen from `f` and its change, Hairer's rule).
    pub h0: Option<f64>,
    /// Largest step (default `None`: the whole span). Event functions are sampled at three
    /// interior times of each step; bound the step to be sure not to miss one that changes sign
    /// twice within a quarter of a step.
    pub h_max: Option<f64>,
    /// Smallest step the adaptive methods may take (default 0: only the floating-point limit
    /// `|h| ≤ 10·ε·|t|`). A step at this size that still fails the error test stops the solve.
    pub h_min: f64,
    /// Most steps attempted (accepted plus rejected, default 1 000 000) before the solve stops.
    pub max_steps: u64,
    /// Event time tolerance, relative to `max(|t|, t_end − t0)` (default `1e-12`).
    pub event_rtol: f64,
    /// The stiff method's linear solver (default [`LinearSolver::Auto`]).
    #[serde(default)]
    pub linear_solver: LinearSolver,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            rtol: Tolerance::Scalar(1e-6),
            atol: Tolerance::Scalar(1e-9),
            h0: None,
            h_max: None,
            h_min: 0.0,
            max_steps: 1_000_000,
            event_rtol: 1e-12,
            linear_solver: LinearSolver::Auto,
        }
    }
}

impl Config {
    /// The default settings with these scalar tolerances.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol: rtol.into(),
            atol: atol.into(),
            ..Self::default()
        }
    }
}

/// The checked, expanded settings one solve runs with.
#[derive(Clone, Debug)]
pub(crate) struct Settings {
    pub(crate) rtol: Vec<f64>,
    pub(crate) atol: Vec<f64>,
    pub(crate) h0: Option<f64>,
    pub(crate) h_max: f64,
    pub(crate) h_min: f64,
    pub(crate) max_steps: u64,
    pub(crate) event_tol: f64,
}

impl Settings {
    /// Checks `config` for a model with `n` states over `[t0, t_end]`.
    pub(crate) fn new(config: &Config, n: usize, t0: f64, t_end: f64) -> Result<Self, SolveError> {
        let span = t_end - t0;
        let bad = |what: &str, v: f64| SolveError::InvalidInput(format!("{what} is {v}"));
        let rtol = config.rtol.expand(n, "rtol", 4.0 * f64::EPSILON)?;
        let atol = config.atol.expand(n, "atol", 0.0)?;
        let h_max = config.h_max.unwrap_or(span);
        if !(h_max.is_finite() && h_max > 0.0) {
            return Err(bad("h_max", h_max));
        }
        if !(config.h_min.is_finite() && config.h_min >= 0.0 && config.h_min <= h_max) {
            return Err(bad("h_min (it must be in [0, h_max])", config.h_min));
        }
        if let Some(h0) = config.h0
            && !(h0.is_finite() && h0 > 0.0)
        {
            return Err(bad("h0", h0));
        }
        if !(config.event_rtol.is_finite() && config.event_rtol > 0.0) {
            return Err(bad("event_rtol", config.event_rtol));
        }
        Ok(Self {
            rtol,
            atol,
            h0: config.h0.map(|h| h.min(h_max)),
            h_max: h_max.min(span),
            h_min: config.h_min,
            max_steps: config.max_steps,
            event_tol: config.event_rtol * t_end.abs().max(t0.abs()).max(span),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_state_tolerances_are_checked() {
        let t = Tolerance::PerState(vec![1e-6, 1e-9]);
        assert_eq!(t.expand(2, "atol", 0.0).ok(), Some(vec![1e-6, 1e-9]));
        let err = t.expand(3, "atol", 0.0).err().map(|e| e.to_string());
        assert_eq!(
            err.as_deref(),
            Some("invalid solver input: atol has 2 values but the model has 3 states")
        );
        let negative = Tolerance::Scalar(-1.0).expand(1, "atol", 0.0);
        assert!(negative.is_err());
    }

    #[test]
    fn settings_reject_nonsense() {
        let bad_hmin = Config {
            h_min: 2.0,
            h_max: Some(1.0),
            ..Config::default()
        };
        assert!(Settings::new(&bad_hmin, 1, 0.0, 1.0).is_err());
        let bad_rtol = Config::with_tolerances(0.0, 1e-9);
        assert!(Settings::new(&bad_rtol, 1, 0.0, 1.0).is_err());
        let ok = Settings::new(&Config::default(), 2, 0.0, 5.0);
        assert!(ok.is_ok_and(|s| s.h_max == 5.0 && s.event_tol == 5e-12));
    }
}
