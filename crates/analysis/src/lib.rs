//! The dynamics of a hydrobond model seen at an operating point: where it settles, how fast
//! and how damped its modes are (the book's ωn and ζ), and how it answers a sinusoid.
//!
//! # What goes in, what comes out
//! - In: a [`algebra::StateModel`] (`dx/dt = f(t, x, u, p)`), parameter values, inputs held at
//!   values or read at a time ([`AnalysisConfig`]). [`Analysis::new`] compiles it once
//!   (`codegen`, JIT or interpreter).
//! - Out, all plain serde data with SI units:
//!   - [`OperatingPoint`] ([`Analysis::steady`]): the state with `f(x, u, p) = 0`, the inputs
//!     and every variable of the model. Newton's method on the compiled right-hand side and
//!     its compiled symbolic Jacobian, damped by the natural monotonicity test, then
//!     pseudo-transient continuation for hard cases; a singular Jacobian names the states
//!     without a unique steady value, a failure lists the last residual per state.
//!     [`Analysis::simulate_to`] gives the point a simulation reaches at a time instead.
//!   - [`LinearModel`] ([`Analysis::linearize`]): `A, B, C, D` with named rows and columns
//!     and their units, from the symbolic derivatives of [`algebra::linearize()`] (never finite
//!     differences), evaluated at the point.
//!   - [`Modes`] ([`LinearModel::modes`]): the eigenvalues of `A` (nalgebra), per mode ωn
//!     [rad/s and Hz] and ζ, or the time constant of a real mode, and the states taking part
//!     (participation factors).
//!   - [`FrequencyResponse`] ([`LinearModel::frequency_response`]): `|G(jω)|` (also in dB)
//!     and the phase in degrees of one output to one input, one Hessenberg solve per
//!     frequency ([`Hessenberg`]).
//!   - [`SineCheck`] ([`Analysis::sine_check`]): the nonlinear model simulated with a small
//!     sine on the input, amplitude and phase fitted, against the linear prediction.
//!
//! This crate never reads files or prints; the CLI (`hydrobond steady`, `linearize`, `bode`)
//! does, and `report` draws the Bode plot.
//!
//! # Crate features
//! None.

#![deny(missing_docs)]

mod error;
mod frequency;
mod linear;
mod modes;
mod point;
mod sine;
mod steady;

pub use error::AnalysisError;
pub use frequency::{FrequencyPoint, FrequencyResponse, Hessenberg, log_frequencies};
pub use linear::{LinearModel, Matrix, Signal};
pub use modes::{Mode, Modes};
pub use point::{Analysis, AnalysisConfig, Method, OperatingPoint, Quantity, VariableValue};
pub use sine::SineCheck;
pub use steady::SteadyConfig;
