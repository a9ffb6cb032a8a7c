//! Where a piece of a model came from: byte spans into its text, and the text itself.
//!
//! Spans and sources are location metadata, not model content: they are never serialised, and
//! two of them always compare equal, so a [`Model`](crate::Model) read back from its JSON equals
//! the model parsed from its text.

use std::ops::Range;

/// A byte range into a model's source text, or no location (a model read from JSON or built
/// in code).
///
/// Equality ignores spans: any two spans compare equal (see the module doc).
///
/// A span also names the scope it was written in: 0 for the model itself, or a component
/// instance of [`Source::scopes`] (its text, its dotted prefix and its use site), so a
/// diagnostic inside a component used twice can say which instance it is about.
#[derive(Debug, Clone, Copy, Default)]
pub struct Span {
    range: Option<(usize, usize)>,
    scope: u32,
}

impl Span {
    /// No location.
    pub const NONE: Span = Span {
        range: None,
        scope: 0,
    };

    /// The bytes `start..end` of the source text.
    pub fn new(start: usize, end: usize) -> Span {
        Span {
            range: Some((start, end.max(start))),
            scope: 0,
        }
    }

    /// The index into [`Source::scopes`] of the instance this span was written in, 0 for the
    /// model itself.
    pub fn scope(self) -> usize {
        self.scope as usize
    }

    /// The same bytes, in scope `scope` (an index into [`Source::scopes`]).
    pub fn in_scope(self, scope: usize) -> Span {
        Span {
            range: self.range,
            scope: u32::try_from(scope).unwrap_or(u32::MAX),
        }
    }

    /// The byte range, if the span has a location.
    pub fn range(self) -> Option<Range<usize>> {
        self.range.map(|(start, end)| start..end)
    }

    /// Whether the span has a location.
    pub fn is_known(self) -> bool {
        self.range.is_some()
    }

    /// The bytes `offset..offset + len` within this span's text (for a span into an embedded
    /// expression); no location if this span has none.
    pub fn sub(self, offset: usize, len: usize) -> Span {
        match self.range {
            Some((start, _)) => {
                Span::new(start + offset, start + offset + len).in_scope(self.scope())
            }
            None => Span::NONE.in_scope(self.scope()),
        }
    }

    /// The smallest span covering both (or whichever is known).
    pub fn to(self, other: Span) -> Span {
        match (self.range, other.range) {
            (Some((a, b)), Some((c, d))) => Span::new(a.min(c), b.max(d)).in_scope(self.scope()),
            (Some(_), None) => self,
            _ => other,
        }
    }
}

impl PartialEq for Span {
    /// Always true: spans are location metadata, not content.
    fn eq(&self, _other: &Span) -> bool {
        true
    }
}

/// The file a model was read from: the name shown in diagnostics and, for text models, the text
/// that spans point into.
///
/// Equality ignores sources, like [`Span`].
#[derive(Debug, Clone, Default)]
pub struct Source {
    /// The path or name shown in diagnostics (`examples/valve_cylinder_load.hbm`, `<model>`).
    pub path: String,
    /// The text spans point into; `None` when spans are not byte offsets into a text (a model
    /// read from JSON or built in code).
    pub text: Option<String>,
    /// The component instances of a flattened model ([`Model::flatten`](crate::Model::flatten)),
    /// indexed by [`Span::scope`]; entry 0 is the model itself. Empty before flattening.
    pub scopes: Vec<Scope>,
}

/// One component instance in a flattened model: where its names come from and where it is used.
#[derive(Debug, Clone, Default)]
pub struct Scope {
    /// The dotted prefix of every name it declares (`RV1`, `Pump.RV`); empty for the model.
    pub prefix: String,
    /// The component it instantiates (`ReliefValve`).
    pub component: String,
    /// The `use` statement that made it, in its parent's scope ([`Span::scope`]).
    pub use_span: Span,
}

impl PartialEq for Source {
    /// Always true: the source is location metadata, not content.
    fn eq(&self, _other: &Source) -> bool {
        true
    }
}

/// A resolved position in a source text: 1-based line and column (in chars).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// 1-based line.
    pub line: usize,
    /// 1-based column, counted in chars.
    pub column: usize,
    /// How many chars to underline (at least 1), clipped to the end of the line.
    pub width: usize,
    /// The text of the line, without its line break.
    pub line_text: String,
}

impl Source {
    /// A source named `path` with `text`.
    pub fn new(path: impl Into<String>, text: impl Into<String>) -> Source {
        Source {
            path: path.into(),
            text: Some(text.into()),
            scopes: Vec::new(),
        }
    }

    /// The line, column and underline width of `span`, if both the span and the text are known.
    pub fn locate(&self, span: Span) -> Option<Location> {
        let text = self.text.as_deref()?;
        let range = span.range()?;
        let start = floor_char_boundary(text, range.start);
        let end = floor_char_boundary(text, range.end.max(start));
        let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
        let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
        let line_text = text[line_start..line_end].trim_end_matches('\r');
        let line = text[..start].matches('\n').count() + 1;
        let column = text[line_start..start].chars().count() + 1;
        let width = text[start..end.min(line_end)].chars().count().max(1);
        Some(Location {
            line,
            column,
            width,
            line_text: line_text.to_string(),
        })
    }
}

fn floor_char_boundary(text: &str, offset: usize) -> usize {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_gives_one_based_line_and_char_column() {
        let source = Source::new("m.hbm", "a\n  bé cd\nlast");
        let loc = source.locate(Span::new(7, 9)).unwrap();
        assert_eq!((loc.line, loc.column, loc.width), (2, 5, 2));
        assert_eq!(loc.line_text, "  bé cd");
        let end = source.locate(Span::new(99, 99)).unwrap();
        assert_eq!((end.line, end.column, end.width), (3, 5, 1));
        assert_eq!(source.locate(Span::NONE), None);
    }

    #[test]
    fn spans_and_sources_never_affect_equality() {
        assert_eq!(Span::new(1, 2), Span::NONE);
        assert_eq!(Source::new("a", "x"), Source::default());
        assert_eq!(Span::new(4, 10).sub(2, 3).range(), Some(6..9));
        assert_eq!(Span::new(4, 6).to(Span::new(1, 2)).range(), Some(1..6));
    }
}
