//! The SVG document being written: primitives, their bounds, the header and the legend.

use super::LABEL_FONT;
use crate::geometry::{Bounds, HalfSize, Point};
use crate::layout::LABEL_OFFSET;
use crate::text::{num, width, xml};
// Writing into a `String` cannot fail, so the `fmt::Result`s below are ignored.
use std::fmt::Write as _;

/// Margin around the drawing.
const MARGIN: f64 = 20.0;
/// The one-line legend under the drawing.
const LEGEND: &str = "half-arrow: power direction · bar: causal stroke (effort is directed at it, flow away) · dashed: signal";

/// The SVG body being written, and the bounds of everything in it.
#[derive(Debug, Default)]
pub(super) struct Canvas {
    pub(super) body: String,
    pub(super) bounds: Bounds,
}

impl Canvas {
    pub(super) fn raw(&mut self, text: &str) {
        self.body.push_str(text);
    }

    /// An open path through `points`, with extra attributes `extra` (starting with a space).
    pub(super) fn path(&mut self, class: &str, points: &[Point], extra: &str) {
        let _ = write!(self.body, "<path class=\"{class}\" d=\"");
        for (index, point) in points.iter().enumerate() {
            let command = if index == 0 { 'M' } else { 'L' };
            let _ = write!(self.body, "{command}{} {}", num(point.x), num(point.y));
            self.bounds.include(*point);
        }
        let _ = writeln!(self.body, "\"{extra}/>");
    }

    pub(super) fn polygon(&mut self, class: &str, points: &[Point]) {
        let _ = write!(
            self.body,
            "<polygon class=\"{class}\" fill=\"#000\" stroke=\"none\" points=\""
        );
        for (index, point) in points.iter().enumerate() {
            let separator = if index == 0 { "" } else { " " };
            let _ = write!(self.body, "{separator}{},{}", num(point.x), num(point.y));
            self.bounds.include(*point);
        }
        self.body.push_str("\"/>\n");
    }

    /// Open a group of italic, centred labels.
    pub(super) fn open_labels(&mut self, class: &str) {
        let _ = writeln!(
            self.body,
            "<g class=\"{class}\" font-size=\"{}\" font-style=\"italic\" text-anchor=\"middle\">",
            num(LABEL_FONT)
        );
    }

    /// A label beside a line: its box is pushed off the line along `normal` (a unit vector)
    /// until its nearest corner is [`LABEL_OFFSET`] away, whatever the line's slope.
    pub(super) fn label(&mut self, class: &str, tag: &str, text: &str, at: Point, normal: Point) {
        if text.is_empty() {
            return;
        }
        let half = HalfSize {
            w: width(text, LABEL_FONT) / 2.0,
            h: LABEL_FONT / 2.0,
        };
        let push = LABEL_OFFSET + normal.x.abs() * half.w + normal.y.abs() * half.h;
        let centre = at + normal * push;
        self.bounds.include_box(centre, half);
        let baseline = centre.y + LABEL_FONT * 0.35;
        let tag = if tag.is_empty() {
            String::new()
        } else {
            format!(" {tag}")
        };
        let _ = writeln!(
            self.body,
            "<text class=\"{class}\"{tag} x=\"{}\" y=\"{}\">{}</text>",
            num(centre.x),
            num(baseline),
            xml(text)
        );
    }

    /// The finished document: header, white background, body, legend.
    pub(super) fn finish(mut self) -> String {
        if self.bounds.is_empty() {
            self.bounds.include(Point::default());
        }
        let legend_at = Point::new(self.bounds.min.x, self.bounds.max.y + 24.0);
        let legend_half = HalfSize {
            w: width(LEGEND, 10.0) / 2.0,
            h: 5.0,
        };
        self.bounds
            .include_box(legend_at + Point::new(legend_half.w, -3.5), legend_half);
        let min = self.bounds.min - Point::new(MARGIN, MARGIN);
        let size = self.bounds.max - self.bounds.min + Point::new(2.0 * MARGIN, 2.0 * MARGIN);
        let (x, y, w, h) = (
            num(min.x),
            num(min.y),
            num(size.x.ceil()),
            num(size.y.ceil()),
        );
        let mut out = String::with_capacity(self.body.len() + 600);
        out.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        let _ = writeln!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{w}\" height=\"{h}\" viewBox=\"{x} {y} {w} {h}\" font-family=\"Helvetica, Arial, sans-serif\">"
        );
        out.push_str("<title>bond graph</title>\n");
        let _ = writeln!(
            out,
            "<rect class=\"background\" x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" fill=\"#fff\"/>"
        );
        out.push_str(&self.body);
        let _ = writeln!(
            out,
            "<text class=\"legend\" x=\"{}\" y=\"{}\" font-size=\"10\" fill=\"#555\">{}</text>",
            num(legend_at.x),
            num(legend_at.y),
            xml(LEGEND)
        );
        out.push_str("</svg>\n");
        out
    }
}
