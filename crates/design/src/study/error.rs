//! Why a study could not be read, built or checked, and where it was written.

use expr::units::{Dimension, UnitError};
use std::fmt;
use std::path::PathBuf;

/// A 1-based line and column in a study file; the column counts characters, not bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Position {
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1, in characters.
    pub column: usize,
}

impl Position {
    /// The position of byte `offset` in `text` (an offset past the end or inside a character
    /// counts as the end of the text or the start of that character).
    pub fn of_offset(text: &str, offset: usize) -> Position {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        Position {
            line: before.matches('\n').count() + 1,
            column: before[line_start..].chars().count() + 1,
        }
    }
}

/// Where an item of a study was written: in a study file, in a command-line argument, or in
/// code (a [`StudySpec`](crate::StudySpec) built by a program).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Location {
    /// In a study file, at a position when one is known (TOML errors without a span, IO
    /// errors and the defaults of missing keys have none).
    File {
        /// The study file, as given to [`StudySpec::parse`](crate::StudySpec::parse).
        path: PathBuf,
        /// The line and column, when known.
        position: Option<Position>,
    },
    /// In the argument of a command-line option, e.g. `--vary "B=518 MPa,1035 MPa"`.
    Cli {
        /// The option, with its dashes (`--vary`).
        option: String,
        /// Its argument as given.
        argument: String,
    },
    /// Built in code, or a default.
    Code,
}

impl Location {
    /// A position in study file `path`.
    pub fn file(path: impl Into<PathBuf>, position: Position) -> Location {
        Location::File {
            path: path.into(),
            position: Some(position),
        }
    }

    /// The argument `argument` of command-line option `option`.
    pub fn cli(option: &str, argument: &str) -> Location {
        Location::Cli {
            option: option.to_string(),
            argument: argument.to_string(),
        }
    }
}

impl fmt::Display for Location {
    /// `study.toml:12:5`, `study.toml`, `--vary "B=1..3 MPa:11"` or `study`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File {
                path,
                position: Some(p),
            } => write!(f, "{}:{}:{}", path.display(), p.line, p.column),
            Location::File {
                path,
                position: None,
            } => write!(f, "{}", path.display()),
            Location::Cli { option, argument } => write!(f, "{option} \"{argument}\""),
            Location::Code => f.write_str("study"),
        }
    }
}

/// Why a study could not be read, built from command-line pieces, or checked against its
/// model: where ([`Location`]), which item (`axis 2 (B)`, `t_end`…), and why
/// ([`StudyErrorKind`]).
///
/// It prints as `FILE:LINE:COL: ITEM: WHY`, e.g.
/// `sweep.toml:7:8: axis 1 (Bx): no parameter `Bx` in the model; did you mean `B`? (…)`.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyError {
    /// Where the faulty item was written.
    pub location: Location,
    /// Which item: `axis 2 (B)`, `axis 2 (B), value 3`, `t_end`, `sample`…; empty when the
    /// error is about the study as a whole (its TOML, the file).
    pub item: String,
    /// What is wrong (boxed: the error stays small on the `Ok` path of every `Result`).
    pub kind: Box<StudyErrorKind>,
}

impl StudyError {
    pub(crate) fn new(location: &Location, item: impl Into<String>, kind: StudyErrorKind) -> Self {
        StudyError {
            location: location.clone(),
            item: item.into(),
            kind: Box::new(kind),
        }
    }

    pub(crate) fn invalid(
        location: &Location,
        item: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        StudyError::new(
            location,
            item,
            StudyErrorKind::Invalid {
                message: message.into(),
            },
        )
    }
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.location)?;
        if !self.item.is_empty() {
            write!(f, "{}: ", self.item)?;
        }
        write!(f, "{}", self.kind)
    }
}

impl std::error::Error for StudyError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &*self.kind {
            StudyErrorKind::Quantity { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// The ways a study can be wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyErrorKind {
    /// The study file could not be read.
    #[error("cannot read the study file: {message}")]
    Io {
        /// The system's message.
        message: String,
    },
    /// The file is not TOML, or not a study: a syntax error, a value of the wrong type, an
    /// unknown or missing key (toml's message).
    #[error("not a valid study file: {message}")]
    Toml {
        /// toml's message.
        message: String,
    },
    /// A value text is not a number with an optional unit.
    #[error("`{text}` is not a quantity: {source}")]
    Quantity {
        /// The text.
        text: String,
        /// Why (an unknown unit, a missing number…).
        source: UnitError,
    },
    /// A parameter axis names no user parameter of the model.
    #[error("no parameter `{name}` in the model{hint} (parameters: {known})")]
    UnknownParameter {
        /// The name given.
        name: String,
        /// `; did you mean …?` or an explanation (a state, a derived parameter), or empty.
        hint: String,
        /// The model's user parameters.
        known: String,
    },
    /// An initial-value axis names no state of the model.
    #[error("`{name}` is not a state of the model{hint} (states: {known})")]
    NotAState {
        /// The name given.
        name: String,
        /// `; did you mean …?` or an explanation (a parameter, a variable set by the
        /// equations), or empty.
        hint: String,
        /// The model's states.
        known: String,
    },
    /// An output of interest is no variable or input of the model.
    #[error("no variable `{name}` in the model{hint} (variables: {known})")]
    UnknownOutput {
        /// The name given.
        name: String,
        /// `; did you mean …?` or empty.
        hint: String,
        /// The model's variables and inputs.
        known: String,
    },
    /// A value's unit has another dimension than the parameter or state it sets.
    #[error(
        "`{text}` {}, but `{name}` needs {}",
        match dimension_name(*.found).as_str() {
            "a pure number" => "is a pure number".to_string(),
            unit => format!("is in {unit}"),
        },
        dimension_name(*.expected)
    )]
    WrongDimension {
        /// The value as written.
        text: String,
        /// The parameter or state (or `t_end`, `dt`).
        name: String,
        /// Its dimension.
        expected: Dimension,
        /// The value's.
        found: Dimension,
    },
    /// A range or bounds with `from > to`.
    #[error("from = {from} is greater than to = {to}; give the lower bound first")]
    Reversed {
        /// `from` as written.
        from: String,
        /// `to` as written.
        to: String,
    },
    /// A count of points (`n`) below 1.
    #[error("n = {n}: at least 1 point is needed")]
    Count {
        /// The count given.
        n: i64,
    },
    /// A list of values without values.
    #[error("the list of values is empty")]
    Empty,
    /// `combine = "zip"` with axes of different lengths.
    #[error(
        "zip takes the i-th value of every axis, so the axes need equal lengths, not {lengths}"
    )]
    ZipLengths {
        /// Each axis's name and length: `B: 3, Kf: 11`.
        lengths: String,
    },
    /// A logarithmic range or log-scaled bounds reaching 0 or below.
    #[error("a logarithmic scale needs positive bounds, not from = {from} to {to}")]
    LogNonPositive {
        /// `from` as written.
        from: String,
        /// `to` as written.
        to: String,
    },
    /// More points than the study's limit ([`StudySpec::max_points`](crate::StudySpec)).
    #[error(
        "the study has {points} points, more than the limit of {limit}; to run it anyway, set \
         `max_points = {points}` (or more) in the study file, or on the command line pass --yes"
    )]
    TooManyPoints {
        /// The number of points the study would have (saturated at `u128::MAX`).
        points: u128,
        /// The limit.
        limit: u64,
    },
    /// A name that is not one of a fixed set (solver, combine, sample method).
    #[error("unknown {what} `{name}`{hint} (one of: {known})")]
    UnknownName {
        /// What is named: `solver`, `combine`, `sample method`.
        what: &'static str,
        /// The name given.
        name: String,
        /// `; did you mean …?` or empty.
        hint: String,
        /// The names allowed.
        known: String,
    },
    /// A value that is NaN or infinite.
    #[error("{value} is not a finite number")]
    NotFinite {
        /// The value.
        value: f64,
    },
    /// Anything else, explained: an axis with two kinds of values, bounds in a grid, a
    /// duplicated axis, a non-positive end time…
    #[error("{message}")]
    Invalid {
        /// What is wrong and what to write instead.
        message: String,
    },
}

/// A dimension for messages: its unit, or `a pure number`.
fn dimension_name(d: Dimension) -> String {
    if d.is_dimensionless() {
        "a pure number".to_string()
    } else {
        d.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_count_lines_and_characters() {
        let text = "a = 1\nµb = \"x\"\n";
        assert_eq!(
            Position::of_offset(text, 0),
            Position { line: 1, column: 1 }
        );
        assert_eq!(
            Position::of_offset(text, 4),
            Position { line: 1, column: 5 }
        );
        assert_eq!(
            Position::of_offset(text, 6),
            Position { line: 2, column: 1 }
        );
        // `µ` is two bytes, one column; an offset inside it is its start.
        assert_eq!(
            Position::of_offset(text, 8),
            Position { line: 2, column: 2 }
        );
        assert_eq!(
            Position::of_offset(text, 7),
            Position { line: 2, column: 1 }
        );
        assert_eq!(
            Position::of_offset(text, 999),
            Position { line: 3, column: 1 }
        );
    }

    #[test]
    fn locations_print_like_compilers() {
        let at = Location::file("s.toml", Position { line: 3, column: 9 });
        assert_eq!(at.to_string(), "s.toml:3:9");
        let at = Location::cli("--vary", "B=1..3 MPa:11");
        assert_eq!(at.to_string(), "--vary \"B=1..3 MPa:11\"");
        let e = StudyError::new(&at, "axis 1 (B)", StudyErrorKind::Empty);
        assert_eq!(
            e.to_string(),
            "--vary \"B=1..3 MPa:11\": axis 1 (B): the list of values is empty"
        );
        let e = StudyError::new(&Location::Code, "", StudyErrorKind::Empty);
        assert_eq!(e.to_string(), "study: the list of values is empty");
    }
}
