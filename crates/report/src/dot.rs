//! The Graphviz DOT writer.

use crate::text::dot as quoted;
use crate::topology::signal_origin;
use graph::{BondEnd, BondGraph, BondId, Element};
// Writing into a `String` cannot fail, so the `fmt::Result`s below are ignored.
use std::fmt::Write as _;

/// The graph header: left to right like the book, plaintext nodes, half-arrows by default.
const HEADER: &str = "digraph bond_graph {
  rankdir=LR;
  node [shape=plaintext, fontname=\"Helvetica\"];
  edge [fontname=\"Helvetica\", fontsize=10, arrowhead=lvee];
";

/// Write `graph` as DOT; `stroke` gives each bond's causal-stroke end.
pub(crate) fn render(graph: &BondGraph, stroke: &dyn Fn(BondId) -> Option<BondEnd>) -> String {
    let mut out = String::from(HEADER);
    for (id, element) in graph.elements() {
        let _ = writeln!(out, "  n{} [{}];", id.index(), node_attributes(element));
    }
    for (id, bond) in graph.bonds() {
        let (from, to) = graph.ends(id);
        let causal = match stroke(id) {
            None => "",
            Some(BondEnd::To) => ", arrowhead=teelvee",
            Some(BondEnd::From) => ", dir=both, arrowtail=tee",
        };
        let _ = writeln!(
            out,
            "  n{} -> n{} [label=\"{} / {}\", tooltip=\"{}\"{causal}];",
            from.index(),
            to.index(),
            quoted(&bond.effort),
            quoted(&bond.flow),
            quoted(&bond.name)
        );
    }
    for signal in graph.signals() {
        let Some(origin) = signal_origin(graph, signal) else {
            continue;
        };
        let _ = writeln!(
            out,
            "  n{} -> n{} [label=\"{}\", style=dashed, arrowhead=normal, constraint=false];",
            origin.index(),
            signal.target.index(),
            quoted(&signal.name)
        );
    }
    out.push_str("}\n");
    out
}

/// `symbol:name` for an element; a junction shows only `0` or `1`, its name beside it.
fn node_attributes(element: &Element) -> String {
    let name = quoted(&element.name);
    let tooltip = element.description.as_deref().map(quoted);
    if element.kind.is_junction() {
        let tooltip = tooltip.unwrap_or_else(|| name.clone());
        format!(
            "label=\"{}\", xlabel=\"{name}\", tooltip=\"{tooltip}\"",
            element.symbol()
        )
    } else {
        let tooltip = tooltip.map_or(String::new(), |text| format!(", tooltip=\"{text}\""));
        format!("label=\"{}:{name}\"{tooltip}", element.symbol())
    }
}

#[cfg(test)]
mod tests {
    use crate::fixtures;
    use graph::BondEnd;

    /// The DOT of `graph` with hand-given strokes, as a snapshot.
    fn check(name: &str, graph: &graph::BondGraph, strokes: &[(&str, BondEnd)]) {
        let stroke = fixtures::strokes(graph, strokes);
        insta::assert_snapshot!(name, crate::dot_with_strokes(graph, &stroke));
    }

    #[test]
    fn cylinder_load_without_causality() {
        insta::assert_snapshot!(crate::dot(&fixtures::cylinder_load(), None));
    }

    #[test]
    fn cylinder_load_with_the_books_strokes() {
        let graph = fixtures::cylinder_load();
        check(
            "cylinder_load_strokes",
            &graph,
            fixtures::CYLINDER_LOAD_STROKES,
        );
    }

    #[test]
    fn motor_with_the_books_strokes() {
        check("motor_strokes", &fixtures::motor(), fixtures::MOTOR_STROKES);
    }

    #[test]
    fn a_signal_is_dashed_with_a_full_arrowhead_and_does_not_rank() {
        let graph = fixtures::relief_valve_cylinder();
        check("relief_valve_cylinder", &graph, &[]);
    }

    #[test]
    fn names_and_variables_are_escaped() {
        let graph = fixtures::awkward_names();
        check(
            "awkward_names",
            &graph,
            &[("b1", BondEnd::To), ("b2", BondEnd::From)],
        );
    }

    #[test]
    fn a_causal_graph_draws_the_strokes_it_reports() {
        // Holds whatever `causality::assign` returns today (the skeleton gives no strokes).
        for (_, graph, _) in fixtures::all() {
            let causal = causality::assign(&graph);
            let by_hand = crate::dot_with_strokes(&graph, &|bond| causal.stroke(bond));
            assert_eq!(crate::dot(&graph, Some(&causal)), by_hand);
        }
    }

    #[test]
    fn every_bond_and_signal_gives_one_edge() {
        for (name, graph, strokes) in fixtures::all() {
            let stroke = fixtures::strokes(&graph, strokes);
            let text = crate::dot_with_strokes(&graph, &stroke);
            let edges = text.lines().filter(|line| line.contains(" -> ")).count();
            assert_eq!(edges, graph.bond_count() + graph.signals().len(), "{name}");
            let tees =
                text.matches("arrowtail=tee").count() + text.matches("arrowhead=teelvee").count();
            assert_eq!(tees, strokes.len(), "{name}");
        }
    }
}
