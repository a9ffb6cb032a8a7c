//! The integrators of hydrobond: they take a right-hand side `dx/dt = f(t, x)` behind the
//! [`Rhs`] trait and give a [`Trajectory`] on a requested time grid.
//!
//! This crate never sees a bond graph, a state model or a JIT: whatever implements [`Rhs`]
//! (the compiled model, the reference interpreter, a hand-written closure) can be solved.
//!
//! # Example
//!
//! A mass–spring–damper, `m·ẍ + c·ẋ + k·x = 0`, solved with the default adaptive method:
//!
//! ```
//! use solve::{Config, FnRhs, Solver, solve, uniform_grid};
//!
//! let (m, c, k) = (1.0, 0.4, 16.0);
//! let rhs = FnRhs::new(2, move |_t, x: &[f64], dx: &mut [f64]| {
//!     dx[0] = x[1];
//!     dx[1] = -(c * x[1] + k * x[0]) / m;
//! })
//! .with_names(&["x", "v"]);
//! let grid = uniform_grid(0.0, 5.0, 501);
//! let traj = solve(&rhs, &[0.01, 0.0], &grid, Solver::Dopri5, &Config::default())?;
//! assert_eq!(traj.times.len(), 501);
//! // The oscillation has decayed by e^(−c·t/2m) = e^(−1).
//! let amplitude = traj.rows().skip(400).map(|row| row[0].abs()).fold(0.0, f64::max);
//! assert!(amplitude < 0.01 * (-0.8f64).exp() && amplitude > 0.01 * (-1.2f64).exp());
//! # Ok::<(), solve::SolveError>(())
//! ```
//!
//! # Methods ([`Solver`])
//!
//! - [`Solver::Rk4`]: classical Runge–Kutta at a fixed step, the book's CSSL default ("a simple
//!   self-starting Runge–Kutta 4th order procedure should be preferred … unless it is known to
//!   be inadequate", Dransfield Ch. 6), for reproducing its runs.
//! - [`Solver::Dopri5`]: Dormand–Prince 5(4), adaptive, FSAL, PI step control, dense output.
//!   The default for non-stiff models.
//! - [`Solver::Stiff`]: Rodas4, a stiffly accurate, L-stable Rosenbrock method of order 4(3)
//!   with the model's Jacobian (or finite differences), for models where a tiny oil volume or a
//!   pump-shaft mode sits beside a slow load. Its iteration matrix `I/(hγ) − J` is factorised by
//!   nalgebra's dense LU, or, when the right-hand side declares a sparse Jacobian
//!   ([`Rhs::jacobian_pattern`], [`Rhs::jacobian_values`]) and is large and sparse enough (32 states or more with at most 4 entries per row, or more than 256 states: measured, see `linear.rs`), by
//!   faer's sparse LU on that pattern (symbolic analysis once per solve, numeric factorisation
//!   per step): a lumped hydraulic line of 10³–10⁵ states never forms an `n × n` matrix.
//!
//! # Events
//!
//! An [`Rhs`] may declare zero-crossing functions ([`Rhs::events`]) with a [`Direction`] and an
//! [`EventAction`]. Crossings are located with the dense output to `event_rtol` (relative to the
//! span, default `1e-12`); a step that crossed is retaken to end at the crossing, so stages on the
//! far side of the switch do not spoil the location. Then the solve stops
//! ([`StopReason::Event`]) or restarts cleanly on the new side of the switch (fresh first stage,
//! fresh step size). Every event is recorded in [`Trajectory::events`].
//!
//! # Failures
//!
//! NaN or infinite derivatives, states, event functions or Jacobian entries, step-size collapse,
//! an exhausted step budget, a singular iteration matrix and errors raised by the right-hand side
//! end the solve with a [`SolveError`] that names the state, the time and the last good values.
//! The adaptive methods first retry a step whose trial stage gave a non-finite derivative with a
//! quarter of the step (at most 10 times per solve): a stage that overshot into a region where
//! the model is undefined is not a failure of the model, and the retries pin down the time at
//! which a derivative that really turns NaN does so.
//!
//! # Work and allocation
//!
//! [`Stats`] counts RHS calls, Jacobians, LU factorisations (and how many were sparse),
//! accepted and rejected steps and events. Work vectors and the output rows are allocated once
//! per solve, before the loop; so are the sparse LU's structure, symbolic analysis and scratch
//! memory (faer may still grow its `L`/`U` buffers in a numeric factorisation, see `sparse.rs`).
//!
//! # Crate features
//!
//! None. The dense linear algebra is nalgebra's; large sparse systems use faer's sparse LU
//! (faer with `default-features = false, features = ["std", "sparse-linalg"]`, always built:
//! about 60 s of a cold dev build, most of it faer and its gemm kernels).

#![deny(missing_docs)]

mod config;
mod dopri5;
mod driver;
mod error;
mod events;
mod linear;
mod output;
mod rhs;
mod rk4;
mod rosenbrock;
mod sparse;
mod stats;
mod stepper;
mod tableau;

pub use config::{Config, LinearSolver, Solver, Tolerance};
pub use driver::{solve, uniform_grid};
pub use error::{LastGood, SolveError};
pub use events::{Direction, EventAction, EventRecord, EventSpec};
pub use output::{SolveWarning, StopReason, Trajectory};
pub use rhs::{FnRhs, Rhs, RhsCall, RhsError};
pub use stats::Stats;
pub use tableau::{DOPRI5_TABLEAU, Dopri5Tableau, StageRow};
