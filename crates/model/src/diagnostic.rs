//! Diagnostics: what is wrong with a model, where, and what to try.

use crate::span::{Location, Source, Span};
use std::fmt;

/// One problem in a model file, with its position and, where there is one, the element at fault.
///
/// Displayed like a compiler message:
/// ```text
/// examples/bad.hbm:7:31: error: unknown name `Kx` in the law of R `Rv` (known: A, B, …)
///    |
///  7 | R  Rv  prefers conductance  Qs = Kx*Xv*ssqrt(dPv)
///    |                                  ^^
///    = help: did you mean `K`?
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// The file the model came from, as given to [`parse`](crate::parse) or [`load`](crate::load).
    pub path: String,
    /// Line, column and the source line, when the problem has a position in a text file.
    pub location: Option<Location>,
    /// The element at fault, when there is one.
    pub element: Option<String>,
    /// What is wrong (lowercase, no full stop).
    pub message: String,
    /// What to try.
    pub help: Option<String>,
    /// Secondary positions, like rustc's notes: for a problem inside a component, the `use`
    /// statement of each enclosing instance, innermost first.
    pub notes: Vec<Note>,
}

/// A secondary position of a [`Diagnostic`]: what it is, and where.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Note {
    /// What the position is (`in instance `RV2` of component `ReliefValve``).
    pub message: String,
    /// Line, column and source line, when known.
    pub location: Option<Location>,
}

impl Diagnostic {
    /// A diagnostic at `span` of `source`.
    ///
    /// A span written inside a component ([`Span::scope`] > 0) gets a [`Note`] at the `use`
    /// statement of its instance, and of every instance around that one.
    pub fn new(source: &Source, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            path: source.path.clone(),
            location: source.locate(span),
            element: None,
            message: message.into(),
            help: None,
            notes: use_site_notes(source, span),
        }
    }

    /// The same diagnostic naming the element at fault.
    pub fn with_element(mut self, element: impl Into<String>) -> Diagnostic {
        self.element = Some(element.into());
        self
    }

    /// The same diagnostic with a hint of what to try.
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }

    /// The 1-based line, if known.
    pub fn line(&self) -> Option<usize> {
        self.location.as_ref().map(|l| l.line)
    }

    /// The 1-based column, if known.
    pub fn column(&self) -> Option<usize> {
        self.location.as_ref().map(|l| l.column)
    }
}

/// The notes at the `use` statements of the instances around `span`, innermost first.
fn use_site_notes(source: &Source, span: Span) -> Vec<Note> {
    let mut notes = Vec::new();
    let mut scope = span.scope();
    // Each step goes to the parent's scope; the bound guards against a malformed table.
    while scope > 0 && notes.len() < source.scopes.len() {
        let Some(instance) = source.scopes.get(scope) else {
            break;
        };
        notes.push(Note {
            message: format!(
                "in `{}`, an instance of component `{}`, used here",
                instance.prefix, instance.component
            ),
            location: source.locate(instance.use_span),
        });
        scope = instance.use_span.scope();
    }
    notes
}

/// `path:line:col: LEVEL: message` and the source line with a caret under the span.
fn snippet(
    f: &mut fmt::Formatter<'_>,
    path: &str,
    level: &str,
    message: &str,
    loc: Option<&Location>,
) -> Result<String, fmt::Error> {
    let Some(loc) = loc else {
        write!(f, "{path}: {level}: {message}")?;
        return Ok("  ".to_string());
    };
    writeln!(f, "{path}:{}:{}: {level}: {message}", loc.line, loc.column)?;
    let number = loc.line.to_string();
    let gutter = " ".repeat(number.len());
    // Tabs become single spaces so the caret lines up with the char column; a long line is
    // clipped around the caret.
    let (text, column, width) = clip(&loc.line_text, loc.column, loc.width);
    writeln!(f, "{gutter} |")?;
    writeln!(f, "{number} | {text}")?;
    write!(
        f,
        "{gutter} | {}{}",
        " ".repeat(column - 1),
        "^".repeat(width)
    )?;
    Ok(format!("{gutter} "))
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let gutter = snippet(
            f,
            &self.path,
            "error",
            &self.message,
            self.location.as_ref(),
        )?;
        for note in &self.notes {
            f.write_str("\n")?;
            snippet(f, &self.path, "note", &note.message, note.location.as_ref())?;
        }
        if let Some(help) = &self.help {
            write!(f, "\n{gutter}= help: {help}")?;
        }
        Ok(())
    }
}

/// The most characters of a source line a diagnostic echoes; a longer line (a generated model
/// may put 900 KB on one line) is cut to a window around the caret, marked with `…`.
pub const MAX_ECHOED_LINE: usize = 160;

/// `line` as echoed under a diagnostic, with the caret's 1-based char `column` and `width` in
/// it: tabs as single spaces (so the caret lines up), and at most [`MAX_ECHOED_LINE`]
/// characters around the caret.
fn clip(line: &str, column: usize, width: usize) -> (String, usize, usize) {
    let chars: Vec<char> = line
        .chars()
        .map(|c| if c == '\t' { ' ' } else { c })
        .collect();
    let column = column.max(1);
    if chars.len() <= MAX_ECHOED_LINE {
        return (chars.into_iter().collect(), column, width);
    }
    let context = MAX_ECHOED_LINE / 2;
    let start = (column - 1).saturating_sub(context).min(chars.len());
    let width = width.min(MAX_ECHOED_LINE - context);
    let end = (column - 1 + width + context).min(chars.len()).max(start);
    let mut text = String::new();
    let mut column = column - start;
    if start > 0 {
        text.push('…');
        column += 1;
    }
    text.extend(&chars[start..end]);
    if end < chars.len() {
        text.push('…');
    }
    (text, column, width)
}

/// Every diagnostic found in one pass over a model, in source order; the crate's error type.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// The diagnostics as a slice.
    pub fn as_slice(&self) -> &[Diagnostic] {
        &self.0
    }

    /// How many there are.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Iterate over the diagnostics.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.0.iter()
    }

    /// Sort by position (diagnostics without one last), keeping the order of equal positions.
    pub(crate) fn sorted(mut self) -> Diagnostics {
        self.0.sort_by_key(|d| {
            d.location
                .as_ref()
                .map_or((usize::MAX, usize::MAX), |l| (l.line, l.column))
        });
        self
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str("\n\n")?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl IntoIterator for Diagnostics {
    type Item = Diagnostic;
    type IntoIter = std::vec::IntoIter<Diagnostic>;

    fn into_iter(self) -> Self::IntoIter {
        self.0.into_iter()
    }
}

impl<'a> IntoIterator for &'a Diagnostics {
    type Item = &'a Diagnostic;
    type IntoIter = std::slice::Iter<'a, Diagnostic>;

    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// Collects diagnostics against one source.
pub(crate) struct Sink<'a> {
    pub(crate) source: &'a Source,
    pub(crate) diagnostics: Vec<Diagnostic>,
}

impl<'a> Sink<'a> {
    pub(crate) fn new(source: &'a Source) -> Sink<'a> {
        Sink {
            source,
            diagnostics: Vec::new(),
        }
    }

    /// Record a diagnostic and return it for decoration.
    pub(crate) fn error(&mut self, span: Span, message: impl Into<String>) -> &mut Diagnostic {
        self.diagnostics
            .push(Diagnostic::new(self.source, span, message));
        let last = self.diagnostics.len() - 1;
        &mut self.diagnostics[last]
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.diagnostics.is_empty()
    }

    pub(crate) fn finish(self) -> Result<(), Diagnostics> {
        if self.diagnostics.is_empty() {
            Ok(())
        } else {
            Err(Diagnostics(self.diagnostics).sorted())
        }
    }
}

/// Decorators for a diagnostic just recorded in a [`Sink`].
pub(crate) trait Decorate {
    fn element(&mut self, element: &str) -> &mut Self;
    fn help(&mut self, help: impl Into<String>) -> &mut Self;
}

impl Decorate for Diagnostic {
    fn element(&mut self, element: &str) -> &mut Self {
        self.element = Some(element.to_string());
        self
    }

    fn help(&mut self, help: impl Into<String>) -> &mut Self {
        self.help = Some(help.into());
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_line_is_clipped_around_the_caret() {
        // issue 13: one diagnostic on a 900 KB line echoed all of it.
        let mut text = String::from("param A = 1 m + ");
        text.push_str(&"A + ".repeat(225_000));
        let at = text.len();
        text.push_str("Kx + 1\n");
        let source = Source::new("m.hbm", &text);
        let d = Diagnostic::new(&source, Span::new(at, at + 2), "unknown name `Kx`");
        let shown = d.to_string();
        assert!(shown.len() < 1_000, "{} bytes", shown.len());
        let lines: Vec<&str> = shown.lines().collect();
        assert!(lines[2].starts_with("1 | …A + A"), "{}", lines[2]);
        assert!(lines[2].ends_with("Kx + 1"), "{}", lines[2]);
        let caret = lines[3].chars().position(|c| c == '^').expect("a caret");
        let under: String = lines[2].chars().skip(caret).take(2).collect();
        assert_eq!(under, "Kx", "{shown}");
    }

    #[test]
    fn display_shows_position_line_and_caret() {
        let source = Source::new("m.hbm", "param A = 1 m\nR\tRv Q = Kx*dP\n");
        let d = Diagnostic::new(&source, Span::new(23, 25), "unknown name `Kx`")
            .with_element("Rv")
            .with_help("did you mean `K`?");
        assert_eq!(
            d.to_string(),
            "m.hbm:2:10: error: unknown name `Kx`\n  |\n2 | R Rv Q = Kx*dP\n  |          ^^\n  = help: did you mean `K`?"
        );
        let d = Diagnostic::new(&Source::default(), Span::NONE, "no location");
        assert_eq!(d.to_string(), ": error: no location");
    }
}
