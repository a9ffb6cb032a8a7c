//! [`StudySpec`]: a study as written, before it is checked against its model.

use super::error::{Location, StudyError, StudyErrorKind};
use expr::suggest::{did_you_mean, suggest};
use expr::units::{Dimension, Quantity, parse_quantity};
use std::fmt;
use std::path::PathBuf;

/// The most points a study may have unless [`StudySpec::max_points`] allows more.
pub const DEFAULT_MAX_POINTS: u64 = 100_000;

/// A setting with where it was written, for error messages.
#[derive(Debug, Clone, PartialEq)]
pub struct Located<T> {
    /// The setting.
    pub value: T,
    /// Where it was written ([`Location::Code`] for a default).
    pub location: Location,
}

impl<T> Located<T> {
    /// `value`, written at `location`.
    pub fn new(value: T, location: Location) -> Self {
        Located { value, location }
    }

    /// `value`, set in code or by default.
    pub fn code(value: T) -> Self {
        Located::new(value, Location::Code)
    }
}

/// A number as written in a study: a quantity with a unit (`"1380 MPa"`) or a bare number,
/// which is in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Value {
    /// The text as written (`1380 MPa`), or the bare number printed.
    pub text: String,
    /// The value in SI units.
    pub si: f64,
    /// The dimension of the unit written; `None` for a bare number (SI, of whatever
    /// dimension the parameter or state has).
    pub dimension: Option<Dimension>,
    /// Where it was written.
    pub location: Location,
}

impl Value {
    /// Parse a quantity text (`1380 MPa`, `2.2e-5 m^2/s/Pa^0.5`, `0.5`) written at `location`.
    ///
    /// # Errors
    /// [`StudyErrorKind::Quantity`] when the text is not a number with an optional unit.
    pub fn parse(text: &str, location: Location) -> Result<Value, StudyError> {
        let quantity = parse_quantity(text).map_err(|source| {
            StudyError::new(
                &location,
                "",
                StudyErrorKind::Quantity {
                    text: text.trim().to_string(),
                    source,
                },
            )
        })?;
        Ok(Value::from_quantity(text, &quantity, location))
    }

    /// [`Value::parse`] of the argument of command-line option `option` (`--t-end`).
    ///
    /// # Errors
    /// As [`Value::parse`].
    pub fn parse_cli(option: &str, text: &str) -> Result<Value, StudyError> {
        Value::parse(text, Location::cli(option, text))
    }

    /// A bare number in SI units, set in code.
    pub fn si(value: f64) -> Value {
        Value::bare(value, Location::Code)
    }

    pub(crate) fn bare(value: f64, location: Location) -> Value {
        Value {
            text: format!("{value}"),
            si: value,
            dimension: None,
            location,
        }
    }

    pub(crate) fn from_quantity(text: &str, q: &Quantity, location: Location) -> Value {
        let (si, dimension) = q.si();
        Value {
            text: text.trim().to_string(),
            si,
            dimension: (!q.unit_span.is_empty()).then_some(dimension),
            location,
        }
    }

    /// Whether a unit was written.
    pub fn has_unit(&self) -> bool {
        self.dimension.is_some()
    }
}

/// What an axis varies.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Target {
    /// A user parameter of the model (`param B = 1380 MPa`).
    Parameter(String),
    /// The initial value of a state of the model (`Pa`).
    Initial(String),
}

impl Target {
    /// The parameter's or state's name.
    pub fn name(&self) -> &str {
        match self {
            Target::Parameter(name) | Target::Initial(name) => name,
        }
    }
}

impl fmt::Display for Target {
    /// `parameter B` or `initial value of Pa`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Target::Parameter(name) => write!(f, "parameter {name}"),
            Target::Initial(name) => write!(f, "initial value of {name}"),
        }
    }
}

/// `n` points from `from` to `to`, both included (one point: `from`).
#[derive(Debug, Clone, PartialEq)]
pub struct Steps {
    /// The first value.
    pub from: Value,
    /// The last value.
    pub to: Value,
    /// The number of values (checked to be at least 1 when the study is resolved).
    pub n: Located<i64>,
}

/// The bounds of a sampled axis: values are drawn in `[from, to]`, uniformly in the value or,
/// with `log`, in its logarithm.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// The lower bound.
    pub from: Value,
    /// The upper bound.
    pub to: Value,
    /// Draw uniformly in `ln(value)` (both bounds must be positive).
    pub log: bool,
}

/// The values of an axis, as written.
#[derive(Debug, Clone, PartialEq)]
pub enum AxisValues {
    /// These values, in this order.
    List(Vec<Value>),
    /// Evenly spaced values.
    Linspace(Steps),
    /// Values evenly spaced in their logarithm (a geometric sequence).
    Logspace(Steps),
    /// Bounds for a sampled study (`[sample]`).
    Bounds(Bounds),
}

impl AxisValues {
    /// `values`, `linspace`, `logspace` or `bounds`: the key of the study file.
    pub fn kind(&self) -> &'static str {
        match self {
            AxisValues::List(_) => "values",
            AxisValues::Linspace(_) => "linspace",
            AxisValues::Logspace(_) => "logspace",
            AxisValues::Bounds(_) => "bounds",
        }
    }
}

/// One axis of a study as written: a parameter or an initial value, and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// What it varies, and where that was written.
    pub target: Located<Target>,
    /// Its values.
    pub values: AxisValues,
}

/// How the study combines its axes into points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Design {
    /// Every combination (the Cartesian product), the first axis varying slowest and the last
    /// fastest (row-major, like nested loops written in axis order).
    #[default]
    Grid,
    /// The i-th value of every axis together; the axes must have equal lengths.
    Zip,
    /// `n` points drawn within the axes' bounds.
    Sample(Sample),
}

impl Design {
    /// The value of `combine` (`grid` or `zip`) written at `location`.
    ///
    /// # Errors
    /// [`StudyErrorKind::UnknownName`] for another name.
    pub fn parse_combine(text: &str, location: &Location) -> Result<Design, StudyError> {
        match text {
            "grid" => Ok(Design::Grid),
            "zip" => Ok(Design::Zip),
            _ => Err(unknown_name(
                location,
                "combine",
                "combine",
                text,
                &["grid", "zip"],
            )),
        }
    }
}

/// A sampled study: `n` points drawn reproducibly from `seed` (see the
/// [module documentation](crate::study) for the exact generator).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Sample {
    /// How the points are drawn.
    pub method: SampleMethod,
    /// How many (checked to be at least 1 when the study is resolved).
    pub n: i64,
    /// The seed of the generator.
    pub seed: u64,
}

impl Sample {
    /// The command-line form `METHOD:N[:SEED]` (`latin-hypercube:100:7`, `random:50`; the
    /// seed defaults to 0) of option `option`.
    ///
    /// # Errors
    /// An unknown method, or a count or seed that is not a whole number.
    pub fn parse_cli(option: &str, text: &str) -> Result<Sample, StudyError> {
        let at = Location::cli(option, text);
        let mut parts = text.split(':').map(str::trim);
        let method = SampleMethod::parse(parts.next().unwrap_or_default(), &at)?;
        let usage = || {
            StudyError::invalid(
                &at,
                "",
                "write METHOD:N or METHOD:N:SEED, e.g. latin-hypercube:100:7",
            )
        };
        let n = parts
            .next()
            .and_then(|n| n.parse::<i64>().ok())
            .ok_or_else(usage)?;
        let seed = match parts.next() {
            Some(seed) => seed.parse::<u64>().map_err(|_| usage())?,
            None => 0,
        };
        if parts.next().is_some() {
            return Err(usage());
        }
        Ok(Sample { method, n, seed })
    }
}

/// How a sampled study draws its points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SampleMethod {
    /// Independent uniform draws on every axis.
    Random,
    /// A Latin hypercube: on every axis, each of the `n` equal strata between the bounds holds
    /// exactly one point, at a uniform position within it.
    LatinHypercube,
}

impl SampleMethod {
    /// The names of the study file, in variant order.
    pub const NAMES: [&'static str; 2] = ["random", "latin-hypercube"];

    /// The study file's name of the method.
    pub fn name(self) -> &'static str {
        match self {
            SampleMethod::Random => Self::NAMES[0],
            SampleMethod::LatinHypercube => Self::NAMES[1],
        }
    }

    /// The method named `text` (written at `location`).
    ///
    /// # Errors
    /// [`StudyErrorKind::UnknownName`] for another name.
    pub fn parse(text: &str, location: &Location) -> Result<SampleMethod, StudyError> {
        match text {
            "random" => Ok(SampleMethod::Random),
            "latin-hypercube" => Ok(SampleMethod::LatinHypercube),
            _ => Err(unknown_name(
                location,
                "sample.method",
                "sample method",
                text,
                &Self::NAMES,
            )),
        }
    }
}

/// The integration method of a study's runs, by its study-file name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SolverKind {
    /// Dormand–Prince 5(4), adaptive ([`solve::Solver::Dopri5`]).
    #[default]
    Dopri5,
    /// Classical Runge–Kutta at the fixed step `dt` ([`solve::Solver::Rk4`]).
    Rk4,
    /// Rodas4, for stiff models ([`solve::Solver::Stiff`]).
    Stiff,
}

impl SolverKind {
    /// The names of the study file, in variant order.
    pub const NAMES: [&'static str; 3] = ["dopri5", "rk4", "stiff"];

    /// The study file's name of the method.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Dopri5 => Self::NAMES[0],
            SolverKind::Rk4 => Self::NAMES[1],
            SolverKind::Stiff => Self::NAMES[2],
        }
    }

    /// The method named `text` (written at `location`).
    ///
    /// # Errors
    /// [`StudyErrorKind::UnknownName`] for another name.
    pub fn parse(text: &str, location: &Location) -> Result<SolverKind, StudyError> {
        match text {
            "dopri5" => Ok(SolverKind::Dopri5),
            "rk4" => Ok(SolverKind::Rk4),
            "stiff" => Ok(SolverKind::Stiff),
            _ => Err(unknown_name(
                location,
                "solver",
                "solver",
                text,
                &Self::NAMES,
            )),
        }
    }
}

pub(crate) fn unknown_name(
    location: &Location,
    item: &str,
    what: &'static str,
    name: &str,
    known: &[&str],
) -> StudyError {
    StudyError::new(
        location,
        item,
        StudyErrorKind::UnknownName {
            what,
            name: name.to_string(),
            hint: did_you_mean(&suggest(name, known.iter().copied())),
            known: known.join(", "),
        },
    )
}

/// A parameter study as written, in a study file ([`StudySpec::parse`]), on the command line
/// ([`CliStudy`](crate::CliStudy)) or in code ([`StudySpec::new`]), before it is checked
/// against its model with [`StudySpec::resolve`].
///
/// Every item keeps where it was written, so that the check names the file, line and column.
/// The fields are public so that a caller can build or adjust a study (e.g. raise
/// [`max_points`](Self::max_points) for the CLI's `--yes`).
#[derive(Debug, Clone, PartialEq)]
pub struct StudySpec {
    /// The study file, or `None` for a study built on the command line or in code.
    pub source: Option<PathBuf>,
    /// The model file: in a study file, its `model` joined to the study file's directory
    /// (not read here, and not checked to exist).
    pub model: PathBuf,
    /// The end time of every run (a time, or a bare number of seconds).
    pub t_end: Value,
    /// The number of output points of every run, from 0 to `t_end` (default 501; at least 2).
    pub points: Located<i64>,
    /// The integration method (default Dormand–Prince).
    pub solver: Located<SolverKind>,
    /// The relative tolerance (default `1e-6`).
    pub rtol: Located<f64>,
    /// The absolute tolerance, in the states' SI units (default `1e-9`).
    pub atol: Located<f64>,
    /// RK4's fixed step (a time, or seconds); only with `solver = rk4`, whose default is
    /// `t_end / 1000`.
    pub dt: Option<Value>,
    /// The outputs of interest for metrics and plots, by name (variables or inputs of the
    /// model); empty: the runner's choice.
    pub outputs: Vec<Located<String>>,
    /// The axes, in order: the order of [`Point::values`](crate::Point::values) and of the
    /// grid (first axis slowest).
    pub axes: Vec<Axis>,
    /// How the axes combine into points (default [`Design::Grid`]).
    pub design: Located<Design>,
    /// The most points the study may have (default [`DEFAULT_MAX_POINTS`]); `u64::MAX`
    /// removes the limit.
    pub max_points: u64,
}

impl StudySpec {
    /// A study of `model` to `t_end` with the default settings, no axes, combined as a grid.
    pub fn new(model: impl Into<PathBuf>, t_end: Value) -> StudySpec {
        let defaults = solve::Config::default();
        let scalar = |t: &solve::Tolerance, fallback: f64| match t {
            solve::Tolerance::Scalar(v) => *v,
            solve::Tolerance::PerState(_) => fallback,
        };
        StudySpec {
            source: None,
            model: model.into(),
            t_end,
            points: Located::code(501),
            solver: Located::code(SolverKind::Dopri5),
            rtol: Located::code(scalar(&defaults.rtol, 1e-6)),
            atol: Located::code(scalar(&defaults.atol, 1e-9)),
            dt: None,
            outputs: Vec::new(),
            axes: Vec::new(),
            design: Located::code(Design::Grid),
            max_points: DEFAULT_MAX_POINTS,
        }
    }

    /// The same study with one more axis.
    #[must_use]
    pub fn with_axis(mut self, axis: Axis) -> Self {
        self.axes.push(axis);
        self
    }

    /// The same study combined another way.
    #[must_use]
    pub fn with_design(mut self, design: Design) -> Self {
        self.design = Located::code(design);
        self
    }
}
