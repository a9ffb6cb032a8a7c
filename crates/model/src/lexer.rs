//! The lexer: logical lines (comments removed, bracketed continuations joined) and a cursor
//! that scans the tokens of one statement.
//!
//! Comments are blanked out in a copy of the text, byte for byte, so every offset the cursor
//! reports is an offset into the original file.

use crate::document::Quantity;
use crate::span::Span;

/// One statement's extent in the text, and the first comment on its first line.
#[derive(Debug, Clone)]
pub(crate) struct LogicalLine {
    pub(crate) start: usize,
    pub(crate) end: usize,
    pub(crate) comment: Option<String>,
}

/// The text with comments blanked, and its logical lines.
pub(crate) struct Lexed {
    pub(crate) masked: String,
    pub(crate) lines: Vec<LogicalLine>,
}

/// Split `text` into logical lines.
///
/// A line continues onto the next physical line while a `(` or `[` is open and the next line is
/// indented; a line that starts in column 1 always starts a new statement, so one missing `)`
/// cannot swallow the rest of the file. Blank and comment-only lines are dropped.
pub(crate) fn lex(text: &str) -> Lexed {
    let mut masked = text.as_bytes().to_vec();
    let mut lines = Vec::new();
    let mut current: Option<LogicalLine> = None;
    let mut depth: usize = 0;
    let mut line_start = 0;
    while line_start < text.len() {
        let line_end = text[line_start..]
            .find('\n')
            .map_or(text.len(), |i| line_start + i);
        let physical = &text[line_start..line_end];
        let (code_len, comment) = split_comment(physical);
        for b in &mut masked[line_start + code_len..line_end] {
            *b = b' ';
        }
        let code = &physical[..code_len];
        line_start = line_end + 1;
        if code.trim().is_empty() {
            // Blank and comment-only lines neither end nor extend a statement.
            continue;
        }
        let indented = code.starts_with([' ', '\t']);
        let continues = depth > 0 && indented && current.is_some();
        if !continues {
            if let Some(line) = current.take() {
                lines.push(line);
            }
            depth = 0;
        }
        depth = bracket_depth(depth, code);
        let code_end = line_end - physical.len() + code_len;
        match &mut current {
            Some(line) => line.end = code_end,
            None => {
                current = Some(LogicalLine {
                    start: code_end - code_len,
                    end: code_end,
                    comment,
                })
            }
        }
    }
    if let Some(line) = current {
        lines.push(line);
    }
    // Blanking whole chars byte by byte leaves valid UTF-8 (ASCII spaces).
    let masked = String::from_utf8(masked).unwrap_or_default();
    Lexed { masked, lines }
}

/// The length of the code part of a physical line, and its comment text (trimmed) if any.
fn split_comment(line: &str) -> (usize, Option<String>) {
    match line.find('#') {
        Some(i) => {
            let comment = line[i + 1..].trim();
            let comment = (!comment.is_empty()).then(|| comment.to_string());
            (i, comment)
        }
        None => (line.len(), None),
    }
}

fn bracket_depth(mut depth: usize, code: &str) -> usize {
    for c in code.chars() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    depth
}

/// Whether `c` may start an identifier (ASCII, as in expressions).
pub(crate) fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

/// Whether `c` may continue an identifier.
pub(crate) fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// A scanner over `text[pos..end]`, reporting spans into the whole text.
pub(crate) struct Cursor<'a> {
    text: &'a str,
    pos: usize,
    end: usize,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(text: &'a str, start: usize, end: usize) -> Cursor<'a> {
        Cursor {
            text,
            pos: start,
            end,
        }
    }

    pub(crate) fn pos(&self) -> usize {
        self.pos
    }

    /// Go back to `pos`, a position this cursor returned earlier.
    pub(crate) fn reset(&mut self, pos: usize) {
        self.pos = pos;
    }

    fn remaining(&self) -> &'a str {
        &self.text[self.pos..self.end]
    }

    pub(crate) fn peek(&self) -> Option<char> {
        self.remaining().chars().next()
    }

    pub(crate) fn at_end(&self) -> bool {
        self.pos >= self.end
    }

    pub(crate) fn skip_ws(&mut self) {
        let rest = self.remaining();
        let trimmed = rest.trim_start();
        self.pos += rest.len() - trimmed.len();
    }

    /// Skip whitespace, then consume `token` if it comes next.
    pub(crate) fn eat(&mut self, token: &str) -> bool {
        self.skip_ws();
        if self.remaining().starts_with(token) {
            self.pos += token.len();
            true
        } else {
            false
        }
    }

    /// The span of the next char (or an empty span at the end), after whitespace.
    pub(crate) fn next_span(&mut self) -> Span {
        self.skip_ws();
        let len = self.peek().map_or(0, char::len_utf8);
        Span::new(self.pos, self.pos + len)
    }

    /// A short description of what comes next, for "expected …, found …" messages.
    pub(crate) fn found(&mut self) -> String {
        self.skip_ws();
        let rest = self.remaining();
        if rest.is_empty() {
            return "the end of the line".to_string();
        }
        let word: String = if rest.starts_with(is_ident_char) {
            rest.chars().take_while(|c| is_ident_char(*c)).collect()
        } else {
            rest.chars().take(1).collect()
        };
        format!("`{word}`")
    }

    /// An identifier, after whitespace.
    pub(crate) fn ident(&mut self) -> Option<(String, Span)> {
        self.skip_ws();
        let rest = self.remaining();
        if !rest.starts_with(is_ident_start) {
            return None;
        }
        let len = rest.find(|c| !is_ident_char(c)).unwrap_or(rest.len());
        let start = self.pos;
        self.pos += len;
        Some((rest[..len].to_string(), Span::new(start, self.pos)))
    }

    /// A dotted name `RV.inlet` (`INST.port`, `RV.b1`, `Pump.RV.Qr`), or a plain identifier,
    /// after whitespace; no space may sit around a dot.
    pub(crate) fn path(&mut self) -> Option<(String, Span)> {
        let first = self.ident()?;
        Some(self.extend_path(first))
    }

    /// Extend a name just read by any `.ident` parts that follow it directly.
    pub(crate) fn extend_path(&mut self, (mut name, span): (String, Span)) -> (String, Span) {
        let start = span.range().map_or(self.pos, |r| r.start);
        loop {
            let rest = self.remaining();
            let Some(after) = rest.strip_prefix('.') else {
                break;
            };
            if !after.starts_with(is_ident_start) {
                break;
            }
            let len = after.find(|c| !is_ident_char(c)).unwrap_or(after.len());
            name.push('.');
            name.push_str(&after[..len]);
            self.pos += 1 + len;
        }
        (name, Span::new(start, self.pos))
    }

    /// A word: an identifier or a run of digits (element kinds `0` and `1`).
    pub(crate) fn word(&mut self) -> Option<(String, Span)> {
        self.skip_ws();
        let rest = self.remaining();
        if rest.starts_with(|c: char| c.is_ascii_digit()) {
            let len = rest.find(|c| !is_ident_char(c)).unwrap_or(rest.len());
            let start = self.pos;
            self.pos += len;
            return Some((rest[..len].to_string(), Span::new(start, self.pos)));
        }
        self.ident()
    }

    /// A number `[-|+] digits [. digits] [e [-|+] digits]` (or `.5`), after whitespace.
    pub(crate) fn number(&mut self) -> Option<(f64, Span)> {
        self.skip_ws();
        let bytes = self.remaining().as_bytes();
        let mut i = usize::from(matches!(bytes.first(), Some(b'-' | b'+')));
        let digits = |mut i: usize| {
            while bytes.get(i).is_some_and(u8::is_ascii_digit) {
                i += 1;
            }
            i
        };
        let int_end = digits(i);
        let mut end = int_end;
        if bytes.get(end) == Some(&b'.') {
            end = digits(end + 1);
        }
        if end == i || (end == i + 1 && bytes.get(i) == Some(&b'.')) {
            return None;
        }
        if matches!(bytes.get(end), Some(b'e' | b'E')) {
            let mut j = end + 1;
            if matches!(bytes.get(j), Some(b'+' | b'-')) {
                j += 1;
            }
            if bytes.get(j).is_some_and(u8::is_ascii_digit) {
                end = digits(j);
            }
        }
        i = end;
        let text = &self.remaining()[..i];
        let value: f64 = text.parse().ok()?;
        if !value.is_finite() {
            return None;
        }
        let start = self.pos;
        self.pos += i;
        Some((value, Span::new(start, self.pos)))
    }

    /// Unit text after a number: up to `,`, `:`, `]`, `=` or an unbalanced `)`, trimmed (a
    /// space may separate factors, as in `N m`). Returns an empty unit (and span) when none
    /// follows.
    pub(crate) fn unit(&mut self) -> (String, Span) {
        let save = self.pos;
        self.skip_ws();
        let rest = self.remaining();
        let starts_unit = rest
            .chars()
            .next()
            .is_some_and(|c| c.is_alphabetic() || matches!(c, '(' | '%' | '°' | 'µ' | 'Ω'));
        if !starts_unit {
            self.pos = save;
            return (String::new(), Span::new(save, save));
        }
        let mut depth = 0usize;
        let mut len = 0;
        for (i, c) in rest.char_indices() {
            match c {
                '(' => depth += 1,
                ')' if depth == 0 => break,
                ')' => depth -= 1,
                ',' | ':' | ']' | '=' | '[' => break,
                _ => {}
            }
            if !c.is_whitespace() {
                len = i + c.len_utf8();
            }
        }
        let start = self.pos;
        self.pos += len;
        (rest[..len].to_string(), Span::new(start, self.pos))
    }

    /// A quantity: a number and an optional unit.
    pub(crate) fn quantity(&mut self) -> Option<Quantity> {
        let (value, span) = self.number()?;
        let (unit, unit_span) = self.unit();
        let span = if unit.is_empty() {
            span
        } else {
            span.to(unit_span)
        };
        Some(Quantity {
            value,
            unit,
            span,
            unit_span,
        })
    }

    /// The text up to the next `,` or `)` outside brackets (or the end), trimmed, and its span.
    pub(crate) fn until_separator(&mut self) -> (&'a str, Span) {
        self.skip_ws();
        let rest = self.remaining();
        let mut depth = 0usize;
        let mut len = rest.len();
        for (i, c) in rest.char_indices() {
            match c {
                '(' | '[' => depth += 1,
                ')' | ']' if depth > 0 => depth -= 1,
                ',' | ')' if depth == 0 => {
                    len = i;
                    break;
                }
                _ => {}
            }
        }
        let text = rest[..len].trim_end();
        let start = self.pos;
        self.pos += len;
        (text, Span::new(start, start + text.len()))
    }

    /// A cursor over the bytes of `span` of the same text (empty if the span has no range).
    pub(crate) fn over(&self, span: Span) -> Cursor<'a> {
        let range = span.range().unwrap_or(self.pos..self.pos);
        Cursor::new(self.text, range.start, range.end.min(self.text.len()))
    }

    /// Everything left, trimmed, and its span.
    pub(crate) fn rest(&mut self) -> (&'a str, Span) {
        self.skip_ws();
        let rest = self.remaining().trim_end();
        let start = self.pos;
        self.pos = self.end;
        (rest, Span::new(start, start + rest.len()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(text: &str) -> Vec<String> {
        let lexed = lex(text);
        lexed
            .lines
            .iter()
            .map(|l| lexed.masked[l.start..l.end].trim().to_string())
            .collect()
    }

    #[test]
    fn comments_are_blanked_and_blank_lines_dropped() {
        let text = "param A = 1 m   # area\n\n# only a comment\nR Rv\n";
        let lexed = lex(text);
        assert_eq!(lines(text), vec!["param A = 1 m", "R Rv"]);
        assert_eq!(lexed.lines[0].comment.as_deref(), Some("area"));
        assert_eq!(lexed.masked.len(), text.len());
    }

    #[test]
    fn open_brackets_continue_onto_indented_lines_only() {
        let text = "table T = [0 mm: 1,   # first\n\n# aside\n   1 mm: 2]\nR Rv\ninput x = ramp(at: 1 s\nR Rw\n";
        assert_eq!(
            lines(text),
            vec![
                "table T = [0 mm: 1,          \n\n       \n   1 mm: 2]",
                "R Rv",
                "input x = ramp(at: 1 s",
                "R Rw"
            ]
        );
    }

    #[test]
    fn cursor_scans_quantities_with_units() {
        let text = "2.2e-5 m^3/s/Pa^0.5, -3 mm) 7 (N*m)/rad, 5, 6 N m ";
        let mut c = Cursor::new(text, 0, text.len());
        let q = c.quantity().unwrap();
        assert_eq!((q.value, q.unit.as_str()), (2.2e-5, "m^3/s/Pa^0.5"));
        assert_eq!(q.span.range(), Some(0..19));
        assert!(c.eat(","));
        let q = c.quantity().unwrap();
        assert_eq!((q.value, q.unit.as_str()), (-3.0, "mm"));
        assert!(c.eat(")"));
        let q = c.quantity().unwrap();
        assert_eq!(q.unit, "(N*m)/rad");
        assert!(c.eat(","));
        let q = c.quantity().unwrap();
        assert_eq!((q.value, q.unit.as_str()), (5.0, ""));
        assert!(c.eat(","));
        let q = c.quantity().unwrap();
        assert_eq!((q.value, q.unit.as_str()), (6.0, "N m"));
        assert_eq!(q.unit_span.range(), Some(46..49));
        c.skip_ws();
        assert!(c.at_end());
        let mut c = Cursor::new(".", 0, 1);
        assert!(c.number().is_none());
        let mut c = Cursor::new("1e999", 0, 5);
        assert!(c.number().is_none());
    }
}
