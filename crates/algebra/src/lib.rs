//! The symbolic compiler of hydrobond: from a causal bond graph to the book's equation set,
//! and from that to the reduced state model `dx/dt = f(t, x, u, p)` with its Jacobian.
//!
//! (Being written: see issue 3.)

#![deny(missing_docs)]

mod derivative;
mod derive;
mod elements;
mod equations;
mod error;
mod jacobian;
mod loops;
mod print;
mod reduce;
mod sort;
mod state_model;
mod strokes;
mod symbolic;
mod variables;

pub use derive::{DeriveConfig, PositionRequest, derive, derive_with};
pub use equations::{CountCheck, Definition, Equation, EquationKind, EquationSet, Form, ParameterValue};
pub use error::AlgebraError;
pub use reduce::{reduce, reduce_with};
pub use state_model::{ImplicitBlock, Output, ReduceConfig, SparseMatrix, State, StateKind, StateModel};
pub use variables::{Variable, VariableId, VariableKind};

#[cfg(test)]
mod fixtures;
