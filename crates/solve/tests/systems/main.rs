//! System tests of the integrators on models with closed-form solutions: accuracy, RK4's order,
//! a stiff pump chamber, event location and failure reports.
//!
//! Measured figures are printed with `--nocapture` (`cargo test -p hydrobond-solve --test systems
//! -- --nocapture`).

mod closed_form;
mod convergence;
mod diffusion;
mod events;
mod failures;
mod models;
mod sparse;
mod stiff;
