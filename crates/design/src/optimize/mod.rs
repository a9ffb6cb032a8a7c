//! The search procedures of Dransfield Ch. 9 (§9.4): optimisers of a function of `n`
//! parameters given as values. They know nothing of simulations, so they can be tested on
//! standard functions and driven by the [`Simulator`](crate::Simulator) alike.
//!
//! - [`complex`]: Box's Complex method as the book gives it (§9.4.4, Figs 9.3 and 9.4, with
//!   LaBrooy's modification), behind an ask–tell interface ([`Complex`]), the book's reverse
//!   communication between COMPLEX and MIMIC.
//! - [`optimize_response`]: the Complex driven by runs of one compiled
//!   [`Simulator`](crate::Simulator), scored by a Table 9.1 criterion
//!   ([`Criterion`](crate::Criterion)) of one output against a desired response, with implicit
//!   constraints on the trial's simulation; the initial complex's points run in parallel.

pub mod complex;
mod simulated;

pub use complex::{
    Ask, Complex, ComplexConfig, ComplexError, ComplexOutcome, Evaluation, HistoryEntry, Rejection,
    Stage, Termination, Vertex, minimize,
};
pub use simulated::{Constraint, OptimizeError, Parameter, ResponseObjective, optimize_response};
