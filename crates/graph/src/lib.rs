//! A power bond graph for hydraulic control systems, on petgraph.
//!
//! This crate holds the *structure*: elements (Se, Sf, R, C, I, TF, GY, their modulated forms,
//! 0- and 1-junctions), power bonds with their power direction (the half-arrow), signal
//! (activated) bonds, named parameters in SI units, inputs as functions of time and the initial
//! values of states.
//! It holds no causality and no equations: `causality` assigns strokes and returns its own
//! result, `algebra` derives equations; this graph is never edited by them.
//!
//! # Example
//! The inertia load with friction of the book's Fig. 5.10: a force input drives a mass through
//! a 1-junction that also carries viscous friction.
//! ```
//! use graph::{Bond, BondGraph, Element, ElementKind};
//! let mut g = BondGraph::new();
//! let input = g.add_element(Element::new("Fa", ElementKind::EffortSource))?;
//! let j = g.add_element(Element::new("J1", ElementKind::OneJunction))?;
//! let rf = g.add_element(Element::new("Rf", ElementKind::Resistor))?;
//! let im = g.add_element(Element::new("Im", ElementKind::Inertia))?;
//! g.add_bond(input, j, Bond::with_variables("b1", "Fa", "v"))?;
//! g.add_bond(j, rf, Bond::with_variables("b2", "Ff", "v"))?;
//! g.add_bond(j, im, Bond::with_variables("b3", "Fm", "v"))?;
//! g.validate()?;
//! // Fa, v, Ff, Fm: the book counts four power variables (§5.5.2).
//! assert_eq!(g.distinct_power_variables(), 4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Conventions
//! - A bond's graph direction is its power direction; the half-arrow is at the target.
//! - TF modulus, book convention (§5.2.4): `E2 = K·E1`, `Q1 = K·Q2`, port 1 being the bond whose
//!   half-arrow points *into* the TF. A cylinder of area A is a TF of modulus A: `F = A·P`,
//!   `Q = A·v`. GY: `Q2 = K·E1`, `Q1 = K·E2`. Power must pass *through* a TF or GY (one bond
//!   in, one out); [`BondGraph::validate`] says so otherwise.
//! - Junction signs come from the half-arrows: at a 0-junction Σ inflows = Σ outflows, at a
//!   1-junction Σ efforts in = Σ efforts out.
//!
//! # Crate features
//! None.

#![deny(missing_docs)]

mod bond;
mod bond_graph;
mod element;
mod error;

pub use bond::{Bond, BondEnd, BondId, ElementId, Signal, SignalSource};
pub use bond_graph::{BondGraph, DerivedParameter, InitialValue, Input, Parameter};
pub use element::{Element, ElementKind, Law, PortCount, RPreference};
pub use error::{GraphError, ValidationErrors};

#[cfg(test)]
mod tests;
