//! The search procedures of Dransfield Ch. 9 (§9.4): optimisers of a function of `n`
//! parameters given as values. They know nothing of simulations, so they can be tested on
//! standard functions and driven by the [`Simulator`](crate::Simulator) alike.
//!
//! Every search is an ask–tell state machine behind one trait, [`Search`] (the book's reverse
//! communication between COMPLEX and MIMIC), so a user drives any of them from their own code:
//!
//! - [`complex`]: Box's Complex method as the book gives it (§9.4.4, Figs 9.3 and 9.4, with
//!   LaBrooy's modification), [`Complex`];
//! - [`rf`]: Complex-RF and its parallel variant Complex-RFP (Krus & Ölvander; Hopsan's
//!   default optimiser), [`ComplexRf`];
//! - [`nelder_mead`]: the Nelder–Mead simplex with bounds, for comparison, [`NelderMead`];
//! - [`golden`]: golden-section search for one parameter after a coarse scan (§9.4.2),
//!   [`GoldenSection`];
//! - [`Method`]: which of them, with its settings, as serde data, building a boxed
//!   [`Search`];
//! - [`optimize_response`]: any of them driven by runs of one compiled
//!   [`Simulator`](crate::Simulator), scored by a Table 9.1 criterion
//!   ([`Criterion`](crate::Criterion)) of one output against a desired response, with implicit
//!   constraints on the trial's simulation; every batch a search asks for runs in parallel.
//!
//! They share [`Evaluation`] (what the caller tells), [`Ask`], [`Outcome`], [`HistoryEntry`]
//! and [`SearchError`]. How they compare on evaluations to converge is in the crate README
//! ("Searches").

pub mod complex;
pub mod golden;
mod method;
pub mod nelder_mead;
pub mod rf;
mod search;
mod simulated;

pub use complex::{
    Ask, Complex, ComplexConfig, ComplexError, ComplexOutcome, Evaluation, HistoryEntry, Outcome,
    Rejection, SearchError, Stage, Termination, Vertex, minimize,
};
pub use golden::{GoldenSection, GoldenSectionConfig};
pub use method::Method;
pub use nelder_mead::{NelderMead, NelderMeadConfig};
pub use rf::{ComplexRf, ComplexRfConfig};
pub use search::{Search, run};
pub use simulated::{Constraint, OptimizeError, Parameter, ResponseObjective, optimize_response};

#[cfg(test)]
mod tests;
