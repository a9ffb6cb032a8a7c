//! The search procedures of Dransfield Ch. 9 (§9.4): optimisers of a function of `n`
//! parameters given as values. They know nothing of simulations, so they can be tested on
//! standard functions and driven by the [`Simulator`](crate::Simulator) alike.
//!
//! - [`complex`]: Box's Complex method as the book gives it (§9.4.4, Figs 9.3 and 9.4, with
//!   LaBrooy's modification), behind an ask–tell interface ([`Complex`]), the book's reverse
//!   communication between COMPLEX and MIMIC.

pub mod complex;

pub use complex::{
    Ask, Complex, ComplexConfig, ComplexError, ComplexOutcome, Evaluation, HistoryEntry, Rejection,
    Stage, Termination, Vertex, minimize,
};
