//! Drawings of a power bond graph: Graphviz DOT text, and a standalone SVG on hydrobond's own
//! layered layout.
//!
//! `report` takes a [`graph::BondGraph`] and, when there is one, the causal strokes of a
//! [`causality::CausalGraph`], and returns a `String`.
//! It never does IO and never prints, never runs Graphviz or any other program, and never
//! edits the graph; the caller decides where the text goes.
//! Every function is total: any bond graph, valid or not, gives a drawing.
//!
//! # Example
//! The book's simple cylinder–load system (Dransfield 1981, Fig. 5.11): a flow source feeds
//! a 0-junction with the oil-volume capacitance, the piston (a TF) drives a 1-junction with
//! friction and the load mass.
//! ```
//! use graph::{Bond, BondGraph, Element, ElementKind};
//! let mut g = BondGraph::new();
//! let qs = g.add_element(Element::new("IN", ElementKind::FlowSource))?;
//! let j0 = g.add_element(Element::new("J0", ElementKind::ZeroJunction))?;
//! let ca = g.add_element(Element::new("Ca", ElementKind::Capacitor))?;
//! let tf = g.add_element(Element::new("TF", ElementKind::Transformer))?;
//! let j1 = g.add_element(Element::new("J1", ElementKind::OneJunction))?;
//! let rf = g.add_element(Element::new("Rf", ElementKind::Resistor))?;
//! let im = g.add_element(Element::new("Im", ElementKind::Inertia))?;
//! g.add_bond(qs, j0, Bond::with_variables("b1", "Pa", "Qs"))?;
//! g.add_bond(j0, ca, Bond::with_variables("b2", "Pa", "Qc"))?;
//! g.add_bond(j0, tf, Bond::with_variables("b3", "Pa", "Qa"))?;
//! g.add_bond(tf, j1, Bond::with_variables("b4", "Fa", "Ẋm"))?;
//! g.add_bond(j1, rf, Bond::with_variables("b5", "Ff", "Ẋm"))?;
//! g.add_bond(j1, im, Bond::with_variables("b6", "Fm", "Ẋm"))?;
//!
//! let dot = report::dot(&g, None);
//! assert!(dot.contains("n0 -> n1 [label=\"Pa / Qs\", tooltip=\"b1\"];"));
//!
//! let causal = causality::assign(&g);
//! let svg = report::svg(&g, Some(&causal));
//! assert!(svg.starts_with("<?xml"));
//! assert_eq!(svg.matches("class=\"half-arrow\"").count(), 6);
//! # Ok::<(), graph::GraphError>(())
//! ```
//!
//! # Drawing conventions (Dransfield 1981, §5.2.3, §5.4, §5.6.1, Figs. 5.1 and 5.9)
//! - An element is written as its symbol with its name: `C:Ca` in DOT, `C` with a subscript
//!   `Ca` in the SVG (the subscript is left out when the name is the symbol, as for a TF
//!   named `TF`). Junctions are `0` and `1`, their name set small beside them.
//! - A power bond is a line. Its power direction is a *half-arrow*: a single barb at the `to`
//!   end, on the left of the direction of power (above a bond drawn left to right).
//! - The effort is written on the barb's side of the line and the flow on the other side
//!   (effort above, flow below a left-to-right bond). DOT writes `effort / flow`.
//! - The *causal stroke* is a short bar across the bond at the end the causality puts it:
//!   effort is directed at the stroke, flow away from it (§5.4.3). No stroke is drawn for a
//!   bond whose causality is not known.
//! - A signal (activated bond) is a dashed line with a full arrowhead at the modulated
//!   element. It starts at the element that carries its variable: the junction for a
//!   junction variable, the 0-junction end of a bond for an effort, the 1-junction end for a
//!   flow, otherwise the bond's `to` end. In the SVG it bows slightly so that it never hides a
//!   bond.
//!
//! # The SVG layout
//! The main power path (the longest path in the power direction from a source) runs left to
//! right in one row; R, C and I elements hang above and below their junctions, alternately;
//! other branches stack above and below, ordered by barycentre sweeps to keep crossings down
//! and pulled level with their neighbours. Components are stacked top to bottom. Layout and
//! drawing take time close to linear in the size of the graph (a 10⁴-bond graph takes about a
//! tenth of a second in a debug build).
//!
//! # Crate features
//! None.

#![deny(missing_docs)]

mod bode;
mod dot;
mod geometry;
mod layout;
mod plot;
mod svg;
mod text;
mod topology;

pub use bode::{BodeSeries, bode_svg};
pub use plot::{Curve, PlotError, Series, overlay_svg, response_svg};

#[cfg(test)]
mod fixtures;

use causality::CausalGraph;
use graph::{BondEnd, BondGraph, BondId};

/// The bond graph as Graphviz DOT, with the causal strokes of `causal` when given.
///
/// Nodes are `n<index>` by element index, so names never need to be valid DOT identifiers;
/// labels are escaped to show names literally. Elements come in index order, then power
/// bonds, then signals, so the same graph always gives the same text.
///
/// In DOT terms: plaintext nodes, `rankdir=LR`, the half-arrow is `arrowhead=lvee`, a stroke
/// at the `to` end is `arrowhead=teelvee`, a stroke at the `from` end is `dir=both,
/// arrowtail=tee`, and a signal is `style=dashed, arrowhead=normal, constraint=false`.
pub fn dot(graph: &BondGraph, causal: Option<&CausalGraph>) -> String {
    match causal {
        Some(causal) => dot_with_strokes(graph, &|bond| causal.stroke(bond)),
        None => dot_with_strokes(graph, &|_| None),
    }
}

/// [`dot`] with the causal strokes given by a function: `stroke(bond)` is the end of `bond`
/// that carries the stroke, or `None` for no stroke.
///
/// Use it to draw strokes from any source: a hand-assigned causality, or a partial one.
pub fn dot_with_strokes(graph: &BondGraph, stroke: &dyn Fn(BondId) -> Option<BondEnd>) -> String {
    dot::render(graph, stroke)
}

/// The bond graph as a standalone SVG document, laid out without Graphviz, with the causal
/// strokes of `causal` when given.
///
/// The layout is described in the crate documentation. The same graph always gives the same
/// bytes. The document is UTF-8 XML with a `viewBox`, a white background and a one-line
/// legend; every bond is a `<g class="bond">` holding one `bond-line`, one `half-arrow` and,
/// with causality, one `causal-stroke`, so the drawing can be styled or inspected.
pub fn svg(graph: &BondGraph, causal: Option<&CausalGraph>) -> String {
    match causal {
        Some(causal) => svg_with_strokes(graph, &|bond| causal.stroke(bond)),
        None => svg_with_strokes(graph, &|_| None),
    }
}

/// [`svg`] with the causal strokes given by a function: `stroke(bond)` is the end of `bond`
/// that carries the stroke, or `None` for no stroke.
pub fn svg_with_strokes(graph: &BondGraph, stroke: &dyn Fn(BondId) -> Option<BondEnd>) -> String {
    svg::render(graph, stroke)
}
