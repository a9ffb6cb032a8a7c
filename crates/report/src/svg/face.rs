//! How an element is written: its symbol, its name as a subscript, and the box around both.

use super::{END_GAP, STROKE_HALF};
use crate::geometry::{HalfSize, Point, Rect};
use crate::text::{num, width, xml};
use std::fmt::Write as _;

/// Font size of element symbols (`C`, `TF`, `0`).
pub(super) const SYMBOL_FONT: f64 = 16.0;
/// Font size of element names, set as a subscript after the symbol.
const NAME_FONT: f64 = 10.0;
/// Padding around an element's text inside its box.
const BOX_PADDING: f64 = 3.0;
/// Half the height of a capital or digit of the symbol font, and the symbol's baseline.
const SYMBOL_HALF_HEIGHT: f64 = 6.0;
/// The name's baseline below the element's position, and its gap after the symbol.
const NAME_BASELINE: f64 = 10.0;
const NAME_GAP: f64 = 1.0;

/// How an element is written: its symbol centred on its position, its name as a subscript
/// after it (left out when the name is the symbol, as for a TF named `TF`).
#[derive(Debug, Clone)]
pub(super) struct Face {
    symbol: &'static str,
    pub(super) name: String,
    junction: bool,
    /// The symbol's box, around the element's position.
    symbol_box: Rect,
    /// The subscript's box, if the name is shown.
    name_box: Option<Rect>,
    /// A box centred on the position that holds both.
    pub(super) half: HalfSize,
}

impl Face {
    pub(super) fn new(symbol: &'static str, name: &str, junction: bool) -> Self {
        let half_symbol = width(symbol, SYMBOL_FONT) / 2.0;
        let symbol_box = Rect {
            min: Point::new(
                -half_symbol - BOX_PADDING,
                -SYMBOL_HALF_HEIGHT - BOX_PADDING,
            ),
            max: Point::new(half_symbol + BOX_PADDING, SYMBOL_HALF_HEIGHT + BOX_PADDING),
        };
        let shown_name = !name.is_empty() && !name.eq_ignore_ascii_case(symbol);
        let name_box = shown_name.then(|| Rect {
            min: Point::new(half_symbol, NAME_BASELINE - NAME_FONT * 0.75),
            max: Point::new(
                half_symbol + NAME_GAP + width(name, NAME_FONT) + BOX_PADDING,
                NAME_BASELINE + NAME_FONT * 0.25,
            ),
        });
        let half = name_box.map_or(symbol_box.centred_half(), |name_box| {
            symbol_box.centred_half().max(name_box.centred_half())
        });
        Face {
            symbol,
            name: name.to_string(),
            junction,
            symbol_box,
            name_box,
            half,
        }
    }

    /// How far from the element's position a line in unit direction `dir` must stop so that
    /// neither the line nor a causal stroke or barb at its end touches the element's text.
    pub(super) fn exit_distance(&self, dir: Point) -> f64 {
        let clearance = Point::new(STROKE_HALF * dir.y.abs(), STROKE_HALF * dir.x.abs());
        let exit = |rect: Rect| {
            rect.grown(clearance)
                .ray_interval(dir)
                .map_or(0.0, |(_, out)| out)
        };
        let name_exit = self.name_box.map_or(0.0, exit);
        exit(self.symbol_box).max(name_exit) + END_GAP
    }

    /// The element's SVG group at `at`, with `description` as its tooltip.
    pub(super) fn write(&self, out: &mut String, at: Point, description: Option<&str>) {
        let _ = write!(
            out,
            "<g class=\"element\" data-element=\"{}\" transform=\"translate({} {})\">",
            xml(&self.name),
            num(at.x),
            num(at.y)
        );
        if let Some(description) = description {
            let _ = write!(out, "<title>{}</title>", xml(description));
        }
        let _ = write!(
            out,
            "<text y=\"{}\">{}</text>",
            num(SYMBOL_HALF_HEIGHT),
            xml(self.symbol)
        );
        if let Some(name_box) = self.name_box {
            let colour = if self.junction { " fill=\"#555\"" } else { "" };
            let _ = write!(
                out,
                "<text class=\"name\" x=\"{}\" y=\"{}\" font-size=\"{}\" text-anchor=\"start\"{colour}>{}</text>",
                num(name_box.min.x + NAME_GAP),
                num(NAME_BASELINE),
                num(NAME_FONT),
                xml(&self.name)
            );
        }
        out.push_str("</g>\n");
    }
}
