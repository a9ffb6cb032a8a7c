//! The command-line short forms of axes (`--vary`, `--vary-init`) and a [`StudySpec`] built
//! from command-line pieces ([`CliStudy`]).

use super::error::{Location, StudyError, StudyErrorKind};
use super::spec::{
    Axis, AxisValues, Bounds, Design, Located, Sample, SolverKind, Steps, StudySpec, Target, Value,
};
use expr::units::parse_quantity;
use std::path::PathBuf;

/// The option whose argument [`Axis::parse_cli`] reads.
pub const VARY_OPTION: &str = "--vary";
/// The option whose argument [`Axis::parse_cli_init`] reads.
pub const VARY_INIT_OPTION: &str = "--vary-init";

impl Axis {
    /// A parameter axis in the command-line short form (the argument of `--vary`):
    ///
    /// - `B=518 MPa,1035 MPa,1380 MPa`: a list of values (each with its unit, or all bare
    ///   numbers in SI);
    /// - `Kf=1..3 kN*s/m:11`: 11 evenly spaced values from 1 to 3 kN·s/m (a unit written only
    ///   after the upper bound applies to both; `1 kN*s/m..3 kN*s/m:11` is the same);
    /// - `K=log:1e-6..1e-4 m^2/s/Pa^0.5:5`: 5 values evenly spaced in their logarithm;
    /// - `B=518..1380 MPa` (no `:N`): bounds, for a sampled study; `log:` draws in the
    ///   logarithm.
    ///
    /// # Errors
    /// No `=`, an empty name or value, a value that is not a quantity, a count that is not a
    /// whole number, `log:` before a list, a unit on the lower bound only, or a list mixing
    /// values with and without units.
    pub fn parse_cli(text: &str) -> Result<Axis, StudyError> {
        parse(VARY_OPTION, text, Target::Parameter)
    }

    /// An initial-value axis in the short form of [`Axis::parse_cli`] (the argument of
    /// `--vary-init`): `Pa=0 MPa,7 MPa` varies the initial value of state `Pa`.
    ///
    /// # Errors
    /// As [`Axis::parse_cli`].
    pub fn parse_cli_init(text: &str) -> Result<Axis, StudyError> {
        parse(VARY_INIT_OPTION, text, Target::Initial)
    }
}

fn parse(option: &str, text: &str, target: fn(String) -> Target) -> Result<Axis, StudyError> {
    let at = Location::cli(option, text);
    let usage = |why: &str| {
        StudyError::invalid(
            &at,
            "",
            format!(
                "{why}; write NAME=V1,V2,… or NAME=FROM..TO:N (e.g. {})",
                if option == VARY_INIT_OPTION {
                    "Pa=0 MPa,7 MPa"
                } else {
                    "Kf=1..3 kN*s/m:11"
                }
            ),
        )
    };
    let (name, rest) = text.split_once('=').ok_or_else(|| usage("no `=`"))?;
    let name = name.trim();
    if name.is_empty() {
        return Err(usage("no name before `=`"));
    }
    let item = format!("axis {name}");
    let (log, rest) = match rest.trim_start().strip_prefix("log:") {
        Some(rest) => (true, rest),
        None => (false, rest),
    };
    let values = match rest.split_once("..") {
        Some((from, to)) => {
            let (to, n) = match to.rsplit_once(':') {
                Some((to, n)) => {
                    let n = n.trim().parse::<i64>().map_err(|_| {
                        StudyError::invalid(
                            &at,
                            &item,
                            format!("`{}` is not a whole number of points", n.trim()),
                        )
                    })?;
                    (to, Some(n))
                }
                None => (to, None),
            };
            let (from, to) = bounds(from, to, &at, &item)?;
            match n {
                Some(n) => {
                    let steps = Steps {
                        from,
                        to,
                        n: Located::new(n, at.clone()),
                    };
                    if log {
                        AxisValues::Logspace(steps)
                    } else {
                        AxisValues::Linspace(steps)
                    }
                }
                None => AxisValues::Bounds(Bounds { from, to, log }),
            }
        }
        None if log => {
            return Err(StudyError::invalid(
                &at,
                &item,
                "`log:` goes before a range, FROM..TO:N, not before a list",
            ));
        }
        None if rest.trim().is_empty() => AxisValues::List(Vec::new()),
        None => {
            let mut list = Vec::new();
            for (i, value) in rest.split(',').enumerate() {
                if value.trim().is_empty() {
                    return Err(StudyError::invalid(
                        &at,
                        &item,
                        format!("value {} is empty", i + 1),
                    ));
                }
                list.push(quantity(value, &at, &format!("{item}, value {}", i + 1))?);
            }
            if list.iter().any(Value::has_unit) && !list.iter().all(Value::has_unit) {
                return Err(StudyError::invalid(
                    &at,
                    &item,
                    "some values have a unit and some do not: write the unit on each value \
                     (518 MPa,1035 MPa), or on none for SI",
                ));
            }
            AxisValues::List(list)
        }
    };
    Ok(Axis {
        target: Located::new(target(name.to_string()), at.clone()),
        values,
    })
}

fn quantity(text: &str, at: &Location, item: &str) -> Result<Value, StudyError> {
    Value::parse(text, at.clone()).map_err(|mut e| {
        e.item = item.to_string();
        e
    })
}

/// The bounds of `FROM..TO`: a unit written only after `TO` applies to `FROM` too.
fn bounds(from: &str, to: &str, at: &Location, item: &str) -> Result<(Value, Value), StudyError> {
    let quantity_error = |text: &str, source| {
        StudyError::new(
            at,
            item,
            StudyErrorKind::Quantity {
                text: text.trim().to_string(),
                source,
            },
        )
    };
    let q_from = parse_quantity(from).map_err(|e| quantity_error(from, e))?;
    let q_to = parse_quantity(to).map_err(|e| quantity_error(to, e))?;
    let to_value = Value::from_quantity(to, &q_to, at.clone());
    let from_value = match (q_from.unit_span.is_empty(), q_to.unit_span.is_empty()) {
        (true, false) => {
            let unit_text = to.get(q_to.unit_span.clone()).unwrap_or_default();
            Value {
                text: format!("{} {unit_text}", from.trim()),
                si: q_to.unit.to_si(q_from.value),
                dimension: Some(q_to.unit.dimension),
                location: at.clone(),
            }
        }
        (false, true) => {
            return Err(StudyError::invalid(
                at,
                item,
                "the lower bound has a unit but the upper bound has none: write the unit after \
                 the upper bound for both (1..3 MPa), or on each",
            ));
        }
        _ => Value::from_quantity(from, &q_from, at.clone()),
    };
    Ok((from_value, to_value))
}

/// A study from command-line pieces, as text, for the CLI's sweep verb: the model, the run
/// settings, `--vary` and `--vary-init` axes, and how to combine them.
/// [`CliStudy::to_spec`] parses them into a [`StudySpec`] whose errors name the option.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CliStudy {
    /// The model file (as given; not read here).
    pub model: PathBuf,
    /// `--t-end`: a time (`0.5 s`) or seconds.
    pub t_end: String,
    /// `--points`, default 501.
    pub points: Option<i64>,
    /// `--solver`: `dopri5` (default), `rk4` or `stiff`.
    pub solver: Option<String>,
    /// `--rtol`, default `1e-6`.
    pub rtol: Option<f64>,
    /// `--atol`, default `1e-9`.
    pub atol: Option<f64>,
    /// `--dt`, RK4's step (a time or seconds); default `t_end / 1000`.
    pub dt: Option<String>,
    /// `--output`s of interest.
    pub outputs: Vec<String>,
    /// `--vary` arguments ([`Axis::parse_cli`]), the first axes in this order.
    pub vary: Vec<String>,
    /// `--vary-init` arguments ([`Axis::parse_cli_init`]), the axes after the `--vary` ones.
    pub vary_init: Vec<String>,
    /// `--combine`: `grid` (default) or `zip`.
    pub combine: Option<String>,
    /// `--sample METHOD:N[:SEED]` ([`Sample::parse_cli`]); the axes are then bounds.
    pub sample: Option<String>,
    /// `--yes`: no limit on the number of points.
    pub yes: bool,
}

impl CliStudy {
    /// Parse the pieces into a study (not yet checked against its model).
    ///
    /// # Errors
    /// The first piece that does not parse, naming its option and argument; `--combine`
    /// together with `--sample`.
    pub fn to_spec(&self) -> Result<StudySpec, StudyError> {
        let mut spec = StudySpec::new(&self.model, Value::parse_cli("--t-end", &self.t_end)?);
        if let Some(points) = self.points {
            spec.points = Located::new(points, Location::cli("--points", &points.to_string()));
        }
        if let Some(solver) = &self.solver {
            let at = Location::cli("--solver", solver);
            spec.solver = Located::new(SolverKind::parse(solver, &at)?, at);
        }
        if let Some(rtol) = self.rtol {
            spec.rtol = Located::new(rtol, Location::cli("--rtol", &rtol.to_string()));
        }
        if let Some(atol) = self.atol {
            spec.atol = Located::new(atol, Location::cli("--atol", &atol.to_string()));
        }
        spec.dt = self
            .dt
            .as_deref()
            .map(|dt| Value::parse_cli("--dt", dt))
            .transpose()?;
        spec.outputs = self
            .outputs
            .iter()
            .map(|o| Located::new(o.clone(), Location::cli("--output", o)))
            .collect();
        for text in &self.vary {
            spec.axes.push(Axis::parse_cli(text)?);
        }
        for text in &self.vary_init {
            spec.axes.push(Axis::parse_cli_init(text)?);
        }
        spec.design = match (&self.combine, &self.sample) {
            (Some(combine), Some(_)) => {
                return Err(StudyError::invalid(
                    &Location::cli("--combine", combine),
                    "",
                    "a sampled study (--sample) draws its points; drop --combine",
                ));
            }
            (Some(combine), None) => {
                let at = Location::cli("--combine", combine);
                Located::new(Design::parse_combine(combine, &at)?, at)
            }
            (None, Some(sample)) => Located::new(
                Design::Sample(Sample::parse_cli("--sample", sample)?),
                Location::cli("--sample", sample),
            ),
            (None, None) => Located::code(Design::Grid),
        };
        if self.yes {
            spec.max_points = u64::MAX;
        }
        Ok(spec)
    }
}
