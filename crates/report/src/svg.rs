//! The standalone SVG drawing, on hydrobond's own layout (see [`crate::layout`]).

mod canvas;
mod face;

use crate::geometry::Point;
use crate::layout::{self, Metrics};
use crate::text::{num, width, xml};
use crate::topology::{Topology, signal_origin};
use canvas::Canvas;
use face::Face;
use graph::{Bond, BondEnd, BondGraph, BondId, Signal};
// Writing into a `String` cannot fail, so the `fmt::Result`s below are ignored.
use std::fmt::Write as _;

/// Font size of effort, flow and signal labels.
const LABEL_FONT: f64 = 11.0;
/// Space between an element's box and the end of a bond line.
const END_GAP: f64 = 3.0;
/// The half-arrow's barb: its length along the bond and its reach off the line.
const BARB_LENGTH: f64 = 10.0;
const BARB_SPREAD: f64 = 6.0;
/// Half the length of the causal stroke across the bond.
const STROKE_HALF: f64 = 7.0;
/// A signal's full arrowhead: length and half width.
const ARROW_LENGTH: f64 = 9.0;
const ARROW_HALF: f64 = 4.0;
/// How far a signal curve bows away from the straight line, at most.
const SIGNAL_MAX_BOW: f64 = 40.0;

/// Draw `graph` as a standalone SVG document; `stroke` gives each bond's causal-stroke end.
pub(crate) fn render(graph: &BondGraph, stroke: &dyn Fn(BondId) -> Option<BondEnd>) -> String {
    let arrangement = Arrangement::new(graph);
    let scene = Scene {
        graph,
        topology: &arrangement.topology,
        positions: &arrangement.positions,
        faces: &arrangement.faces,
    };
    let mut canvas = Canvas::default();
    scene.draw_bonds(&mut canvas, stroke);
    scene.draw_signals(&mut canvas);
    scene.draw_elements(&mut canvas);
    canvas.finish()
}

/// Where every element goes and how big it is drawn.
#[derive(Debug, Clone)]
struct Arrangement {
    topology: Topology,
    faces: Vec<Face>,
    positions: Vec<Point>,
}

impl Arrangement {
    fn new(graph: &BondGraph) -> Self {
        let topology = Topology::new(graph);
        let faces: Vec<Face> = topology
            .elements
            .iter()
            .map(|&id| {
                let element = graph.element(id);
                Face::new(element.symbol(), &element.name, element.kind.is_junction())
            })
            .collect();
        let metrics = Metrics {
            half_sizes: faces.iter().map(|face| face.half).collect(),
            label_widths: topology
                .bonds
                .iter()
                .map(|&id| label_width(graph.bond(id)))
                .collect(),
        };
        let placements = layout::place(&topology);
        let positions = layout::positions(&topology, &placements, &metrics);
        Arrangement {
            topology,
            faces,
            positions,
        }
    }
}

fn label_width(bond: &Bond) -> f64 {
    width(&bond.effort, LABEL_FONT).max(width(&bond.flow, LABEL_FONT))
}

/// A bond or signal line between two element boxes.
#[derive(Debug, Clone, Copy)]
struct Segment {
    start: Point,
    end: Point,
    /// Unit direction from start to end.
    direction: Point,
}

/// What the drawing functions draw from.
struct Scene<'a> {
    graph: &'a BondGraph,
    topology: &'a Topology,
    positions: &'a [Point],
    faces: &'a [Face],
}

impl Scene<'_> {
    /// The straight line from element `a`'s box to element `b`'s box.
    fn segment(&self, a: usize, b: usize) -> Segment {
        let (pa, pb) = (self.positions[a], self.positions[b]);
        // The layout never puts two elements at one point; the fallback keeps the output sane.
        let direction = (pb - pa).unit().unwrap_or(Point::new(1.0, 0.0));
        let exit_a = self.faces[a].exit_distance(direction);
        let exit_b = self.faces[b].exit_distance(direction * -1.0);
        Segment {
            start: pa + direction * exit_a,
            end: pb - direction * exit_b,
            direction,
        }
    }

    fn draw_bonds(&self, canvas: &mut Canvas, stroke: &dyn Fn(BondId) -> Option<BondEnd>) {
        let segments: Vec<Segment> = self
            .topology
            .bond_ends
            .iter()
            .map(|&(a, b)| self.segment(a, b))
            .collect();
        canvas.raw(
            "<g class=\"bonds\" stroke=\"#000\" stroke-width=\"1.3\" stroke-linecap=\"round\" fill=\"none\">\n",
        );
        for (bond, segment) in segments.iter().enumerate() {
            self.draw_bond_line(canvas, bond, *segment, stroke(self.topology.bonds[bond]));
        }
        canvas.raw("</g>\n");
        canvas.open_labels("bond-labels");
        for (bond, segment) in segments.iter().enumerate() {
            let data = self.graph.bond(self.topology.bonds[bond]);
            let middle = segment.start.lerp(segment.end, 0.5);
            let left = segment.direction.left();
            let tag = format!("data-bond=\"{}\"", xml(&data.name));
            canvas.label("effort", &tag, &data.effort, middle, left);
            canvas.label("flow", &tag, &data.flow, middle, left * -1.0);
        }
        canvas.raw("</g>\n");
    }

    /// One bond: the line, the half-arrow's barb at the `to` end on the effort side, and the
    /// causal stroke across the line at its end.
    fn draw_bond_line(
        &self,
        canvas: &mut Canvas,
        bond: usize,
        segment: Segment,
        stroke: Option<BondEnd>,
    ) {
        let (a, b) = self.topology.bond_ends[bond];
        let data = self.graph.bond(self.topology.bonds[bond]);
        let _ = writeln!(
            canvas.body,
            "<g class=\"bond\" data-bond=\"{}\" data-from=\"{}\" data-to=\"{}\">",
            xml(&data.name),
            xml(&self.faces[a].name),
            xml(&self.faces[b].name)
        );
        canvas.path("bond-line", &[segment.start, segment.end], "");
        let left = segment.direction.left();
        let barb = segment.end - segment.direction * BARB_LENGTH + left * BARB_SPREAD;
        canvas.path("half-arrow", &[barb, segment.end], "");
        if let Some(end) = stroke {
            let at = match end {
                BondEnd::From => segment.start,
                BondEnd::To => segment.end,
            };
            let across = [at + left * STROKE_HALF, at - left * STROKE_HALF];
            canvas.path("causal-stroke", &across, " stroke-width=\"2\"");
        }
        canvas.raw("</g>\n");
    }

    fn draw_signals(&self, canvas: &mut Canvas) {
        let signals = self.graph.signals();
        if signals.is_empty() {
            return;
        }
        canvas.raw("<g class=\"signals\" stroke=\"#000\" stroke-width=\"1\" fill=\"none\">\n");
        let mut names = Vec::new();
        for signal in signals {
            if let Some(name) = self.draw_signal(canvas, signal) {
                names.push(name);
            }
        }
        canvas.raw("</g>\n");
        canvas.open_labels("signal-labels");
        for (text, at, normal) in names {
            canvas.label("signal-name", "", &text, at, normal);
        }
        canvas.raw("</g>\n");
    }

    /// A signal: a dashed curve, bowed to its left so it never hides a straight bond, with a
    /// full arrowhead at the modulated element. Returns its label and where to put it.
    fn draw_signal(&self, canvas: &mut Canvas, signal: &Signal) -> Option<(String, Point, Point)> {
        let origin = self.topology.index_of(signal_origin(self.graph, signal)?)?;
        let target = self.topology.index_of(signal.target)?;
        let (from, to) = (self.positions[origin], self.positions[target]);
        let chord = to - from;
        let normal = chord.unit()?.left();
        let control = from.lerp(to, 0.5) + normal * (chord.length() * 0.2).min(SIGNAL_MAX_BOW);
        let out = (control - from).unit()?;
        let into = (to - control).unit()?;
        let start = from + out * self.faces[origin].exit_distance(out);
        let tip = to - into * self.faces[target].exit_distance(into * -1.0);
        let base = tip - into * ARROW_LENGTH;
        let _ = writeln!(
            canvas.body,
            "<g class=\"signal\" data-signal=\"{}\" data-from=\"{}\" data-to=\"{}\">",
            xml(&signal.name),
            xml(&self.faces[origin].name),
            xml(&self.faces[target].name)
        );
        let curve = format!(
            "M{} {}Q{} {} {} {}",
            num(start.x),
            num(start.y),
            num(control.x),
            num(control.y),
            num(base.x),
            num(base.y)
        );
        let _ = writeln!(
            canvas.body,
            "<path class=\"signal-line\" d=\"{curve}\" stroke-dasharray=\"5 3\"/>"
        );
        let wing = into.left() * ARROW_HALF;
        canvas.polygon("signal-arrow", &[tip, base + wing, base - wing]);
        canvas.raw("</g>\n");
        canvas.bounds.include(control);
        let middle = start.lerp(control, 0.5).lerp(control.lerp(base, 0.5), 0.5);
        Some((signal.name.clone(), middle, normal))
    }

    fn draw_elements(&self, canvas: &mut Canvas) {
        let _ = writeln!(
            canvas.body,
            "<g class=\"elements\" font-size=\"{}\" text-anchor=\"middle\" fill=\"#000\">",
            num(face::SYMBOL_FONT)
        );
        for (element, face) in self.faces.iter().enumerate() {
            let at = self.positions[element];
            canvas.bounds.include_box(at, face.half);
            let data = self.graph.element(self.topology.elements[element]);
            face.write(&mut canvas.body, at, data.description.as_deref());
        }
        canvas.raw("</g>\n");
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fixtures;
    use crate::geometry::HalfSize;
    use std::collections::{BTreeMap, BTreeSet};

    fn render_with(graph: &BondGraph, table: &[(&str, BondEnd)]) -> String {
        let stroke = fixtures::strokes(graph, table);
        crate::svg_with_strokes(graph, &stroke)
    }

    /// What a test reads back from an SVG: element centres and each bond's pieces.
    #[derive(Debug, Default)]
    struct Drawing {
        elements: BTreeMap<String, Point>,
        bonds: Vec<DrawnBond>,
        signals: Vec<DrawnSignal>,
    }

    #[derive(Debug, Default)]
    struct DrawnBond {
        name: String,
        from: String,
        to: String,
        lines: Vec<Vec<Point>>,
        half_arrows: Vec<Vec<Point>>,
        strokes: Vec<Vec<Point>>,
        efforts: Vec<Point>,
        flows: Vec<Point>,
    }

    #[derive(Debug, Default)]
    struct DrawnSignal {
        from: String,
        to: String,
        dashed_lines: usize,
        arrows: Vec<Vec<Point>>,
    }

    fn numbers(text: &str) -> Vec<f64> {
        text.split([' ', ',', 'M', 'L', '(', ')'])
            .filter_map(|piece| piece.parse().ok())
            .collect()
    }

    fn pairs(text: &str) -> Vec<Point> {
        numbers(text)
            .chunks(2)
            .map(|xy| Point::new(xy[0], xy[1]))
            .collect()
    }

    fn class_is(node: &roxmltree::Node<'_, '_>, class: &str) -> bool {
        node.attribute("class") == Some(class)
    }

    /// Parse an SVG, failing the test unless it is well-formed XML.
    fn read(svg: &str) -> Drawing {
        let document = roxmltree::Document::parse(svg).expect("the SVG is well-formed XML");
        let mut drawing = Drawing::default();
        let attribute = |node: &roxmltree::Node<'_, '_>, name| {
            node.attribute(name).unwrap_or_default().to_string()
        };
        for node in document.descendants() {
            if class_is(&node, "element") {
                let at = pairs(
                    &node
                        .attribute("transform")
                        .unwrap_or_default()
                        .replace("translate", ""),
                );
                drawing
                    .elements
                    .insert(attribute(&node, "data-element"), at[0]);
            } else if class_is(&node, "bond") {
                let mut bond = DrawnBond {
                    name: attribute(&node, "data-bond"),
                    from: attribute(&node, "data-from"),
                    to: attribute(&node, "data-to"),
                    ..DrawnBond::default()
                };
                for child in node.children().filter(roxmltree::Node::is_element) {
                    let points = pairs(child.attribute("d").unwrap_or_default());
                    match child.attribute("class") {
                        Some("bond-line") => bond.lines.push(points),
                        Some("half-arrow") => bond.half_arrows.push(points),
                        Some("causal-stroke") => bond.strokes.push(points),
                        other => panic!("unexpected {other:?} in a bond"),
                    }
                }
                drawing.bonds.push(bond);
            } else if class_is(&node, "signal") {
                let mut signal = DrawnSignal {
                    from: attribute(&node, "data-from"),
                    to: attribute(&node, "data-to"),
                    ..DrawnSignal::default()
                };
                for child in node.children().filter(roxmltree::Node::is_element) {
                    if class_is(&child, "signal-line")
                        && child.attribute("stroke-dasharray").is_some()
                    {
                        signal.dashed_lines += 1;
                    } else if class_is(&child, "signal-arrow") {
                        signal
                            .arrows
                            .push(pairs(child.attribute("points").unwrap_or_default()));
                    }
                }
                drawing.signals.push(signal);
            }
        }
        for node in document
            .descendants()
            .filter(|n| class_is(n, "effort") || class_is(n, "flow"))
        {
            let at = Point::new(
                numbers(&attribute(&node, "x"))[0],
                numbers(&attribute(&node, "y"))[0],
            );
            let name = attribute(&node, "data-bond");
            if let Some(bond) = drawing.bonds.iter_mut().find(|bond| bond.name == name) {
                if class_is(&node, "effort") {
                    bond.efforts.push(at)
                } else {
                    bond.flows.push(at)
                }
            }
        }
        drawing
    }

    fn cross(a: Point, b: Point) -> f64 {
        a.x * b.y - a.y * b.x
    }

    #[test]
    fn every_drawing_is_well_formed_with_a_view_box_and_a_white_background() {
        for (name, graph, strokes) in fixtures::all() {
            for svg in [crate::svg(&graph, None), render_with(&graph, strokes)] {
                let document =
                    roxmltree::Document::parse(&svg).expect("the SVG is well-formed XML");
                let root = document.root_element();
                assert_eq!(root.tag_name().name(), "svg", "{name}");
                let view_box = numbers(root.attribute("viewBox").unwrap_or_default());
                assert!(
                    view_box.len() == 4 && view_box[2] > 0.0 && view_box[3] > 0.0,
                    "{name}"
                );
                let first = root.children().filter(roxmltree::Node::is_element).nth(1);
                let background = first.expect("a background after the title");
                assert_eq!(background.attribute("class"), Some("background"), "{name}");
                assert_eq!(background.attribute("fill"), Some("#fff"), "{name}");
            }
        }
    }

    #[test]
    fn every_bond_is_one_line_one_half_arrow_and_its_stroke() {
        for (name, graph, strokes) in fixtures::all() {
            let bare = read(&crate::svg(&graph, None));
            let stroked = read(&render_with(&graph, strokes));
            assert_eq!(bare.bonds.len(), graph.bond_count(), "{name}");
            assert_eq!(stroked.bonds.len(), graph.bond_count(), "{name}");
            for (without, with) in bare.bonds.iter().zip(&stroked.bonds) {
                assert_eq!(
                    (
                        without.lines.len(),
                        without.half_arrows.len(),
                        without.strokes.len()
                    ),
                    (1, 1, 0),
                    "{name}"
                );
                let expected = usize::from(strokes.iter().any(|(bond, _)| *bond == with.name));
                assert_eq!(
                    (with.lines.len(), with.half_arrows.len(), with.strokes.len()),
                    (1, 1, expected),
                    "{name} {}",
                    with.name
                );
            }
        }
    }

    #[test]
    fn the_stroke_and_the_half_arrow_sit_at_their_ends() {
        for (name, graph, strokes) in fixtures::all() {
            let drawing = read(&render_with(&graph, strokes));
            for bond in &drawing.bonds {
                let (from, to) = (drawing.elements[&bond.from], drawing.elements[&bond.to]);
                let tip = bond.half_arrows[0][1];
                assert!(
                    tip.distance(to) < tip.distance(from),
                    "{name} {}: half-arrow not at `to`",
                    bond.name
                );
                let Some(&(_, end)) = strokes.iter().find(|(b, _)| *b == bond.name) else {
                    continue;
                };
                let centre = bond.strokes[0][0].lerp(bond.strokes[0][1], 0.5);
                let (near, far) = if end == BondEnd::To {
                    (to, from)
                } else {
                    (from, to)
                };
                assert!(
                    centre.distance(near) < centre.distance(far),
                    "{name} {}: stroke at the wrong end",
                    bond.name
                );
            }
        }
    }

    #[test]
    fn effort_is_on_the_barb_side_and_flow_on_the_other() {
        for (name, graph, _) in fixtures::all() {
            for bond in read(&crate::svg(&graph, None)).bonds {
                let (start, end) = (bond.lines[0][0], bond.lines[0][1]);
                let side = |p: Point| cross(end - start, p - start).signum();
                let barb = side(bond.half_arrows[0][0]);
                assert_eq!(
                    bond.efforts.iter().map(|&p| side(p)).collect::<Vec<_>>(),
                    [barb],
                    "{name} {}",
                    bond.name
                );
                assert_eq!(
                    bond.flows.iter().map(|&p| side(p)).collect::<Vec<_>>(),
                    [-barb],
                    "{name} {}",
                    bond.name
                );
            }
        }
    }

    #[test]
    fn elements_never_overlap() {
        for (name, graph, _) in fixtures::all() {
            let arrangement = Arrangement::new(&graph);
            let boxes: Vec<(Point, HalfSize)> = arrangement
                .positions
                .iter()
                .zip(&arrangement.faces)
                .map(|(&p, f)| (p, f.half))
                .collect();
            for (i, &(a, half_a)) in boxes.iter().enumerate() {
                for &(b, half_b) in &boxes[i + 1..] {
                    assert!(
                        !half_a.overlaps(a, half_b, b),
                        "{name}: boxes at {a:?} and {b:?} overlap"
                    );
                }
            }
        }
    }

    #[test]
    fn the_main_power_path_is_one_row_with_side_elements_above_and_below() {
        let drawing = read(&crate::svg(&fixtures::cylinder_load(), None));
        let at = |name: &str| drawing.elements[name];
        let path = ["IN", "J0", "TF", "J1", "Im"].map(at);
        assert!(path.iter().all(|p| p.y == path[0].y));
        assert!(path.windows(2).all(|w| w[0].x < w[1].x));
        assert!(at("Ca").x == at("J0").x && at("Ca").y < at("J0").y);
        assert!(at("Rf").x == at("J1").x && at("Rf").y < at("J1").y);
    }

    #[test]
    fn a_signal_is_a_dashed_curve_with_a_full_arrowhead_at_its_target() {
        let drawing = read(&crate::svg(&fixtures::relief_valve_cylinder(), None));
        let [signal] = drawing.signals.as_slice() else {
            panic!("one signal expected, found {:?}", drawing.signals);
        };
        assert_eq!(
            (
                signal.from.as_str(),
                signal.to.as_str(),
                signal.dashed_lines
            ),
            ("J0", "Rr", 1)
        );
        let [arrow] = signal.arrows.as_slice() else {
            panic!("one arrowhead expected")
        };
        assert_eq!(arrow.len(), 3);
        let (source, target) = (drawing.elements["J0"], drawing.elements["Rr"]);
        assert!(arrow[0].distance(target) < arrow[0].distance(source));
    }

    #[test]
    fn the_same_graph_gives_the_same_bytes() {
        for (name, graph, strokes) in fixtures::all() {
            assert_eq!(
                render_with(&graph, strokes),
                render_with(&graph.clone(), strokes),
                "{name}"
            );
        }
    }

    #[test]
    fn ten_thousand_bonds_lay_out() {
        let graph = fixtures::chain(2500);
        assert_eq!(graph.bond_count(), 10_001);
        let svg = crate::svg(&graph, None);
        let drawing = read(&svg);
        assert_eq!(drawing.bonds.len(), 10_001);
        let distinct: BTreeSet<(i64, i64)> = drawing
            .elements
            .values()
            .map(|p| ((p.x * 10.0) as i64, (p.y * 10.0) as i64))
            .collect();
        assert_eq!(distinct.len(), graph.element_count());
    }

    #[test]
    fn ten_thousand_bonds_in_wide_columns_lay_out() {
        let graph = fixtures::star(2500);
        assert_eq!(graph.bond_count(), 10_001);
        let arrangement = Arrangement::new(&graph);
        let distinct: BTreeSet<(i64, i64)> = arrangement
            .positions
            .iter()
            .map(|p| (p.x as i64, p.y as i64))
            .collect();
        assert_eq!(distinct.len(), graph.element_count());
        let svg = crate::svg(&graph, None);
        assert_eq!(svg.matches("<g class=\"bond\"").count(), 10_001);
    }

    #[test]
    fn cylinder_load_drawing() {
        let graph = fixtures::cylinder_load();
        insta::assert_snapshot!(render_with(&graph, fixtures::CYLINDER_LOAD_STROKES));
    }
}
