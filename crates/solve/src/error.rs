//! Why a solve stopped early: [`SolveError`], and the solver-internal [`Failure`] it is built from.

use std::fmt;

use thiserror::Error;

/// The last accepted point before a failure: time and named state values.
#[derive(Clone, Debug, PartialEq)]
pub struct LastGood {
    /// Time of the last accepted step, in seconds.
    pub t: f64,
    /// State names (from [`Rhs::state_names`](crate::Rhs::state_names)), in state order.
    pub names: Vec<String>,
    /// State values at `t`.
    pub values: Vec<f64>,
}

impl fmt::Display for LastGood {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if !self.values.iter().all(|v| v.is_finite()) {
            // Never print numbers as "good" that are not.
            return write!(f, "no finite state to report at t = {:e} s", self.t);
        }
        write!(f, "last good state at t = {:e} s:", self.t)?;
        for (i, (name, value)) in self.names.iter().zip(&self.values).enumerate() {
            let sep = if i == 0 { " " } else { ", " };
            write!(f, "{sep}{name} = {value:e}")?;
        }
        Ok(())
    }
}

/// Why a solve could not finish. Every runtime variant names the time and carries the last good
/// state, so the message says where the model went wrong.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum SolveError {
    /// The inputs do not make sense (empty or non-increasing grid, wrong lengths, bad settings).
    #[error("invalid solver input: {0}")]
    InvalidInput(String),
    /// The right-hand side returned an error (for example a Newton failure inside it).
    #[error("the right-hand side failed at t = {t:e} s: {source}; {last}")]
    Rhs {
        /// Time of the failing evaluation.
        t: f64,
        /// The right-hand side's own error (it names the equation; its
        /// [`downcast_ref`](crate::RhsError::downcast_ref) gives the implementation's typed
        /// error) and which call failed.
        source: crate::RhsError,
        /// The last accepted point.
        last: LastGood,
    },
    /// A derivative, state, event function or Jacobian entry became NaN or infinite.
    #[error("{quantity} is {value} at t = {t:e} s; {last}")]
    NonFinite {
        /// Time of the evaluation that produced it.
        t: f64,
        /// What became non-finite, by name: `dP/dt`, `state P`, `event function 0`,
        /// `Jacobian entry ∂(dP/dt)/∂v`.
        quantity: String,
        /// The offending value (NaN or ±inf).
        value: f64,
        /// The last accepted point.
        last: LastGood,
    },
    /// The step size collapsed: the error test failed at `h_min` (or at the floating-point limit).
    #[error("step size collapsed to {h:e} s at t = {t:e} s (h_min = {h_min:e} s); {last}")]
    StepSizeTooSmall {
        /// Time the failing step started from.
        t: f64,
        /// The step size that was too small.
        h: f64,
        /// The configured smallest step.
        h_min: f64,
        /// The last accepted point.
        last: LastGood,
    },
    /// The step budget `max_steps` ran out before `t_end`.
    #[error("more than {max_steps} steps needed: stopped at t = {t:e} s; {last}")]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// The configured budget.
        max_steps: u64,
        /// The last accepted point.
        last: LastGood,
    },
    /// RK4's fixed step is beyond its stability limit for the model's fastest dynamics: the
    /// estimate of `h·|λ|` from the stages stayed above 3 for three steps in a row. The run is
    /// stopped before the blow-up, so the last good state is still the solution's.
    #[error(
        "RK4 is unstable at dt = {h:e} s from t = {t:e} s: the model's fastest dynamics have h·|λ| ≈ {ratio:.1}, beyond RK4's stability limit of about 2.8; take dt ≤ {:.1e} s (h·|λ| ≤ 1) or an adaptive solver (the stiff one for a model this stiff); {last}",
        h / ratio
    )]
    Unstable {
        /// Time the failing step started from.
        t: f64,
        /// The step.
        h: f64,
        /// The estimated `h·|λ|` of that step.
        ratio: f64,
        /// The last accepted point.
        last: LastGood,
    },
    /// The stiff method's iteration matrix `I/(hγ) − J` stayed singular after halving the step.
    #[error(
        "the iteration matrix I/(h·γ) − J is singular at t = {t:e} s even with h = {h:e} s; {last}"
    )]
    SingularMatrix {
        /// Time the failing step started from.
        t: f64,
        /// The last step size tried.
        h: f64,
        /// The last accepted point.
        last: LastGood,
    },
}

/// Where a non-finite number appeared, before names are attached.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Quantity {
    /// `dx_i/dt`.
    Derivative(usize),
    /// `x_i` after a step.
    State(usize),
    /// Event function `i`.
    Event(usize),
    /// `∂f_row/∂x_col`.
    Jacobian(usize, usize),
}

/// A failure inside an integrator; the driver adds names and the last good state.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Failure {
    Rhs {
        t: f64,
        error: crate::RhsError,
    },
    NonFinite {
        t: f64,
        quantity: Quantity,
        value: f64,
    },
    StepTooSmall {
        t: f64,
        h: f64,
    },
    TooManySteps {
        t: f64,
    },
    Singular {
        t: f64,
        h: f64,
    },
    Unstable {
        t: f64,
        h: f64,
        ratio: f64,
    },
}

impl Failure {
    /// The public error, with state names and the last good point.
    pub(crate) fn into_error(self, last: LastGood, h_min: f64, max_steps: u64) -> SolveError {
        let name = |i: usize| {
            last.names
                .get(i)
                .cloned()
                .unwrap_or_else(|| format!("x[{i}]"))
        };
        match self {
            Self::Rhs { t, error } => SolveError::Rhs {
                t,
                source: error,
                last,
            },
            Self::NonFinite { t, quantity, value } => {
                let quantity = match quantity {
                    Quantity::Derivative(i) => format!("d{}/dt", name(i)),
                    Quantity::State(i) => format!("state {}", name(i)),
                    Quantity::Event(i) => format!("event function {i}"),
                    Quantity::Jacobian(r, c) => {
                        format!("Jacobian entry ∂(d{}/dt)/∂{}", name(r), name(c))
                    }
                };
                SolveError::NonFinite {
                    t,
                    quantity,
                    value,
                    last,
                }
            }
            Self::StepTooSmall { t, h } => SolveError::StepSizeTooSmall { t, h, h_min, last },
            Self::TooManySteps { t } => SolveError::TooManySteps { t, max_steps, last },
            Self::Singular { t, h } => SolveError::SingularMatrix { t, h, last },
            Self::Unstable { t, h, ratio } => SolveError::Unstable { t, h, ratio, last },
        }
    }
}

/// The first non-finite entry of `values`, if any.
#[inline]
pub(crate) fn first_non_finite(values: &[f64]) -> Option<(usize, f64)> {
    if values.iter().all(|v| v.is_finite()) {
        None
    } else {
        values
            .iter()
            .copied()
            .enumerate()
            .find(|(_, v)| !v.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn last() -> LastGood {
        LastGood {
            t: 0.25,
            names: vec!["P".into(), "v".into()],
            values: vec![1.5e7, 0.125],
        }
    }

    #[test]
    fn messages_name_the_state_time_and_last_values() {
        let e = Failure::NonFinite {
            t: 0.5,
            quantity: Quantity::Derivative(1),
            value: f64::NAN,
        };
        assert_eq!(
            e.into_error(last(), 0.0, 10).to_string(),
            "dv/dt is NaN at t = 5e-1 s; last good state at t = 2.5e-1 s: P = 1.5e7, v = 1.25e-1"
        );
        let j = Failure::NonFinite {
            t: 0.5,
            quantity: Quantity::Jacobian(0, 1),
            value: f64::INFINITY,
        };
        assert!(
            j.into_error(last(), 0.0, 10)
                .to_string()
                .starts_with("Jacobian entry ∂(dP/dt)/∂v is inf")
        );
        let s = Failure::StepTooSmall { t: 1.0, h: 1e-9 }.into_error(last(), 1e-8, 10);
        assert!(matches!(s, SolveError::StepSizeTooSmall { h_min, .. } if h_min == 1e-8));
    }

    #[test]
    fn first_non_finite_finds_the_index() {
        assert_eq!(first_non_finite(&[1.0, 2.0]), None);
        assert_eq!(
            first_non_finite(&[1.0, f64::NEG_INFINITY, f64::NAN]),
            Some((1, f64::NEG_INFINITY))
        );
    }
}
