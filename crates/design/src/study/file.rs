//! Reading a study file (TOML) into a [`StudySpec`], every item with its line and column.

use super::error::{Location, Position, StudyError, StudyErrorKind};
use super::spec::{
    Axis, AxisValues, Bounds, Design, Located, Sample, SampleMethod, SolverKind, Steps, StudySpec,
    Target, Value,
};
use expr::units::parse_quantity;
use serde::Deserialize;
use serde::de::{self, Deserializer, Visitor};
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The study file as TOML gives it: every item with its byte span.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStudy {
    pub(super) model: Spanned<String>,
    pub(super) t_end: Spanned<RawValue>,
    pub(super) points: Option<Spanned<i64>>,
    pub(super) solver: Option<Spanned<String>>,
    pub(super) rtol: Option<Spanned<f64>>,
    pub(super) atol: Option<Spanned<f64>>,
    pub(super) dt: Option<Spanned<RawValue>>,
    #[serde(default)]
    pub(super) outputs: Vec<Spanned<String>>,
    pub(super) combine: Option<Spanned<String>>,
    pub(super) max_points: Option<Spanned<i64>>,
    #[serde(default)]
    pub(super) axis: Vec<Spanned<RawAxis>>,
    pub(super) sample: Option<Spanned<RawSample>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAxis {
    name: Option<Spanned<String>>,
    init: Option<Spanned<String>>,
    values: Option<Spanned<Vec<Spanned<RawValue>>>>,
    linspace: Option<Spanned<RawSteps>>,
    logspace: Option<Spanned<RawSteps>>,
    bounds: Option<Spanned<RawBounds>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSteps {
    from: Spanned<RawValue>,
    to: Spanned<RawValue>,
    n: Spanned<i64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBounds {
    from: Spanned<RawValue>,
    to: Spanned<RawValue>,
    #[serde(default)]
    log: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSample {
    method: Spanned<String>,
    n: Spanned<i64>,
    seed: Option<Spanned<i64>>,
}

/// A value: a quantity string or a bare TOML number (SI).
pub(super) enum RawValue {
    Text(String),
    Number(f64),
}

impl<'de> Deserialize<'de> for RawValue {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct RawValueVisitor;
        impl Visitor<'_> for RawValueVisitor {
            type Value = RawValue;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a quantity such as \"1380 MPa\" or a number in SI units")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<RawValue, E> {
                Ok(RawValue::Text(v.to_string()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<RawValue, E> {
                Ok(RawValue::Number(v))
            }
            #[allow(clippy::cast_precision_loss)]
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<RawValue, E> {
                Ok(RawValue::Number(v as f64))
            }
            #[allow(clippy::cast_precision_loss)]
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<RawValue, E> {
                Ok(RawValue::Number(v as f64))
            }
        }
        deserializer.deserialize_any(RawValueVisitor)
    }
}

/// Turns byte spans of the file into [`Location`]s.
pub(super) struct Source<'a> {
    pub(super) path: &'a Path,
    pub(super) text: &'a str,
}

impl Source<'_> {
    pub(super) fn at(&self, offset: usize) -> Location {
        Location::file(self.path, Position::of_offset(self.text, offset))
    }

    pub(super) fn span<T>(&self, item: &Spanned<T>) -> Location {
        self.at(item.span().start)
    }

    pub(super) fn located<T: Clone>(&self, item: &Spanned<T>) -> Located<T> {
        Located::new(item.get_ref().clone(), self.span(item))
    }

    /// A value with its location; a quantity error points at the faulty character when the
    /// string is written without escapes.
    pub(super) fn value(&self, raw: &Spanned<RawValue>, item: &str) -> Result<Value, StudyError> {
        let span = raw.span();
        match raw.get_ref() {
            RawValue::Number(v) => Ok(Value::bare(*v, self.at(span.start))),
            RawValue::Text(text) => match parse_quantity(text) {
                Ok(q) => Ok(Value::from_quantity(text, &q, self.at(span.start))),
                Err(source) => {
                    let offset = self.content_offset(span.clone(), text);
                    let at = self.at(offset.map_or(span.start, |o| o + source.span.start));
                    Err(StudyError::new(
                        &at,
                        item,
                        StudyErrorKind::Quantity {
                            text: text.trim().to_string(),
                            source,
                        },
                    ))
                }
            },
        }
    }

    /// The byte offset of the content of the string token at `span` when the token is
    /// `"content"` or `'content'` exactly (no escapes).
    fn content_offset(&self, span: Range<usize>, content: &str) -> Option<usize> {
        let token = self.text.get(span.clone())?;
        let quote = token.chars().next().filter(|c| *c == '"' || *c == '\'')?;
        let inner = token.strip_prefix(quote)?.strip_suffix(quote)?;
        (inner == content).then_some(span.start + 1)
    }
}

impl StudySpec {
    /// Parse study file `path` whose text is `text`. The model path is joined to the
    /// directory of `path`; nothing is read.
    ///
    /// # Errors
    /// A [`StudyError`] at the file, line and column of the first problem: bad TOML, a key
    /// that is not part of the format, a value of the wrong type, a value text that is not a
    /// quantity, an unknown solver, combine or sample method, an axis without a name or with
    /// two kinds of values.
    pub fn parse(path: &Path, text: &str) -> Result<StudySpec, StudyError> {
        let source = Source { path, text };
        source.study(from_toml(path, text)?)
    }

    /// Read and [parse](Self::parse) study file `path`.
    ///
    /// # Errors
    /// [`StudyErrorKind::Io`] when the file cannot be read, else as [`StudySpec::parse`].
    pub fn read(path: &Path) -> Result<StudySpec, StudyError> {
        StudySpec::parse(path, &read_text(path)?)
    }
}

/// Study file `path`'s text `text` as TOML into `T`; a syntax or type error at its position.
pub(super) fn from_toml<T: serde::de::DeserializeOwned>(
    path: &Path,
    text: &str,
) -> Result<T, StudyError> {
    toml::from_str(text).map_err(|e| {
        let at = Location::File {
            path: path.to_path_buf(),
            position: e.span().map(|s| Position::of_offset(text, s.start)),
        };
        StudyError::new(
            &at,
            "",
            StudyErrorKind::Toml {
                message: e.message().trim().to_string(),
            },
        )
    })
}

/// The text of study file `path`; [`StudyErrorKind::Io`] when it cannot be read.
pub(super) fn read_text(path: &Path) -> Result<String, StudyError> {
    std::fs::read_to_string(path).map_err(|e| {
        let at = Location::File {
            path: path.to_path_buf(),
            position: None,
        };
        StudyError::new(
            &at,
            "",
            StudyErrorKind::Io {
                message: e.to_string(),
            },
        )
    })
}

impl Source<'_> {
    pub(super) fn study(&self, raw: RawStudy) -> Result<StudySpec, StudyError> {
        let model = self
            .path
            .parent()
            .unwrap_or_else(|| Path::new(""))
            .join(PathBuf::from(raw.model.get_ref()));
        let mut spec = StudySpec::new(model, self.value(&raw.t_end, "t_end")?);
        spec.source = Some(self.path.to_path_buf());
        if let Some(points) = &raw.points {
            spec.points = self.located(points);
        }
        if let Some(solver) = &raw.solver {
            let at = self.span(solver);
            spec.solver = Located::new(SolverKind::parse(solver.get_ref(), &at)?, at);
        }
        if let Some(rtol) = &raw.rtol {
            spec.rtol = self.located(rtol);
        }
        if let Some(atol) = &raw.atol {
            spec.atol = self.located(atol);
        }
        spec.dt = raw.dt.as_ref().map(|dt| self.value(dt, "dt")).transpose()?;
        spec.outputs = raw.outputs.iter().map(|o| self.located(o)).collect();
        if let Some(max) = &raw.max_points {
            spec.max_points = u64::try_from(*max.get_ref())
                .ok()
                .filter(|&m| m >= 1)
                .ok_or_else(|| {
                    StudyError::invalid(
                        &self.span(max),
                        "max_points",
                        "the limit must be a whole number of points, at least 1",
                    )
                })?;
        }
        spec.axes = raw
            .axis
            .iter()
            .enumerate()
            .map(|(i, axis)| self.axis(i, axis))
            .collect::<Result<_, _>>()?;
        spec.design = self.design(raw.combine.as_ref(), raw.sample.as_ref())?;
        Ok(spec)
    }

    fn design(
        &self,
        combine: Option<&Spanned<String>>,
        sample: Option<&Spanned<RawSample>>,
    ) -> Result<Located<Design>, StudyError> {
        match (combine, sample) {
            (Some(combine), Some(_)) => Err(StudyError::invalid(
                &self.span(combine),
                "combine",
                "a study with [sample] draws its points; remove `combine`, or remove [sample] \
                 to combine lists of values",
            )),
            (Some(combine), None) => {
                let at = self.span(combine);
                Ok(Located::new(
                    Design::parse_combine(combine.get_ref(), &at)?,
                    at,
                ))
            }
            (None, Some(sample)) => {
                let raw = sample.get_ref();
                let method_at = self.span(&raw.method);
                let method = SampleMethod::parse(raw.method.get_ref(), &method_at)?;
                let seed = match &raw.seed {
                    None => 0,
                    Some(seed) => u64::try_from(*seed.get_ref()).map_err(|_| {
                        StudyError::invalid(
                            &self.span(seed),
                            "sample.seed",
                            format!(
                                "the seed must be a whole number from 0 to {}, not {}",
                                i64::MAX,
                                seed.get_ref()
                            ),
                        )
                    })?,
                };
                Ok(Located::new(
                    Design::Sample(Sample {
                        method,
                        n: *raw.n.get_ref(),
                        seed,
                    }),
                    self.span(&raw.n),
                ))
            }
            (None, None) => Ok(Located::code(Design::Grid)),
        }
    }

    fn axis(&self, index: usize, raw: &Spanned<RawAxis>) -> Result<Axis, StudyError> {
        let axis = raw.get_ref();
        let whole = self.span(raw);
        let name = axis.name.as_ref().or(axis.init.as_ref());
        let label = match name {
            Some(name) => format!("axis {} ({})", index + 1, name.get_ref()),
            None => format!("axis {}", index + 1),
        };
        let target = match (&axis.name, &axis.init) {
            (Some(name), None) => {
                Located::new(Target::Parameter(name.get_ref().clone()), self.span(name))
            }
            (None, Some(init)) => {
                Located::new(Target::Initial(init.get_ref().clone()), self.span(init))
            }
            (Some(_), Some(init)) => {
                return Err(StudyError::invalid(
                    &self.span(init),
                    label,
                    "an axis varies a parameter (`name = …`) or an initial value \
                     (`init = …`), not both; write two axes",
                ));
            }
            (None, None) => {
                return Err(StudyError::invalid(
                    &whole,
                    label,
                    "an axis needs `name = \"…\"` (a parameter) or `init = \"…\"` (the initial \
                     value of a state)",
                ));
            }
        };
        let given: Vec<(&str, usize)> = [
            ("values", axis.values.as_ref().map(|v| v.span().start)),
            ("linspace", axis.linspace.as_ref().map(|v| v.span().start)),
            ("logspace", axis.logspace.as_ref().map(|v| v.span().start)),
            ("bounds", axis.bounds.as_ref().map(|v| v.span().start)),
        ]
        .into_iter()
        .filter_map(|(key, start)| start.map(|s| (key, s)))
        .collect();
        let values = match given.as_slice() {
            [] => {
                return Err(StudyError::invalid(
                    &target.location,
                    label,
                    "the axis has no values: give `values = [...]`, `linspace = { from, to, n }`, \
                     `logspace = { from, to, n }` or, with [sample], `bounds = { from, to }`",
                ));
            }
            [_] => self.axis_values(axis, &label)?,
            [(first, _), (second, at), ..] => {
                return Err(StudyError::invalid(
                    &self.at(*at),
                    label,
                    format!("the axis has both `{first}` and `{second}`; give one of them"),
                ));
            }
        };
        Ok(Axis { target, values })
    }

    fn axis_values(&self, axis: &RawAxis, label: &str) -> Result<AxisValues, StudyError> {
        if let Some(values) = &axis.values {
            let list = values
                .get_ref()
                .iter()
                .enumerate()
                .map(|(i, v)| self.value(v, &format!("{label}, value {}", i + 1)))
                .collect::<Result<Vec<_>, _>>()?;
            if list.is_empty() {
                return Err(StudyError::new(
                    &self.span(values),
                    label,
                    StudyErrorKind::Empty,
                ));
            }
            return Ok(AxisValues::List(list));
        }
        let steps = |raw: &Spanned<RawSteps>, key: &str| -> Result<Steps, StudyError> {
            let r = raw.get_ref();
            Ok(Steps {
                from: self.value(&r.from, &format!("{label}, {key}.from"))?,
                to: self.value(&r.to, &format!("{label}, {key}.to"))?,
                n: self.located(&r.n),
            })
        };
        if let Some(raw) = &axis.linspace {
            return Ok(AxisValues::Linspace(steps(raw, "linspace")?));
        }
        if let Some(raw) = &axis.logspace {
            return Ok(AxisValues::Logspace(steps(raw, "logspace")?));
        }
        match &axis.bounds {
            Some(raw) => {
                let r = raw.get_ref();
                Ok(AxisValues::Bounds(Bounds {
                    from: self.value(&r.from, &format!("{label}, bounds.from"))?,
                    to: self.value(&r.to, &format!("{label}, bounds.to"))?,
                    log: r.log,
                }))
            }
            None => Err(StudyError::invalid(&Location::Code, label, "no values")),
        }
    }
}
