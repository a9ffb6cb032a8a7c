//! Optimisation studies (Dransfield Ch. 9): a TOML file naming the model and its run settings,
//! the optimised parameters with their explicit bounds and start point, the objective (a
//! Table 9.1 criterion of one output against a desired response over `[0, ts]`), implicit
//! constraints on parameters and response features, and the search method with its tuning
//! parameters. [`OptimizationSpec::parse`] reads it, every item with its line and column;
//! [`OptimizationSpec::resolve`] checks it against the model and gives an
//! [`OptimizationStudy`], the arguments of
//! [`optimize_response`](crate::optimize::optimize_response). The format is documented in
//! `docs/study-format.md` ("Optimisation studies").

use super::constraint::{ImplicitConstraint, Scope};
use super::error::{Location, StudyError, StudyErrorKind};
use super::file::{RawStudy, RawValue, Source};
use super::resolve::{check_value, seconds, target_dimension};
use super::spec::{Located, StudySpec, Target, Value};
use crate::criteria::{Criterion, DesiredResponse};
use crate::optimize::{Method, Parameter, ResponseObjective, SearchError};
use crate::simulation::Simulation;
use crate::simulator::RunInput;
use algebra::StateModel;
use expr::suggest::{did_you_mean, suggest};
use expr::units::{Dimension, parse_quantity};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The search methods an optimisation study may name.
pub const METHOD_NAMES: [&str; 5] = Method::NAMES;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOptimization {
    model: Spanned<String>,
    t_end: Spanned<RawValue>,
    points: Option<Spanned<i64>>,
    solver: Option<Spanned<String>>,
    rtol: Option<Spanned<f64>>,
    atol: Option<Spanned<f64>>,
    dt: Option<Spanned<RawValue>>,
    #[serde(default)]
    constraints: Vec<Spanned<String>>,
    #[serde(default)]
    parameter: Vec<Spanned<RawParameter>>,
    objective: Spanned<RawObjective>,
    optimize: Option<Spanned<RawOptimize>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParameter {
    name: Spanned<String>,
    min: Spanned<RawValue>,
    max: Spanned<RawValue>,
    start: Option<Spanned<RawValue>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObjective {
    output: Spanned<String>,
    criterion: Spanned<String>,
    k: Option<Spanned<f64>>,
    ts: Option<Spanned<RawValue>>,
    desired: Spanned<RawDesired>,
}

/// A table as TOML gives it: rows of `[time, value]`, each with its span.
type RawRows = Spanned<Vec<Spanned<Vec<Spanned<RawValue>>>>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDesired {
    expression: Option<Spanned<String>>,
    unit: Option<Spanned<String>>,
    step: Option<Spanned<RawStep>>,
    table: Option<RawRows>,
    lower: Option<RawRows>,
    upper: Option<RawRows>,
    csv: Option<Spanned<String>>,
    column: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStep {
    from: Spanned<RawValue>,
    to: Spanned<RawValue>,
    at: Option<Spanned<RawValue>>,
}

/// The `[optimize]` table: the method and its tuning parameters (the book's names).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOptimize {
    method: Option<Spanned<String>>,
    sigma: Option<Spanned<i64>>,
    alpha: Option<Spanned<f64>>,
    beta: Option<Spanned<f64>>,
    delta: Option<Spanned<f64>>,
    theta: Option<Spanned<f64>>,
    max_moves: Option<Spanned<i64>>,
    max_evaluations: Option<Spanned<i64>>,
    seed: Option<Spanned<i64>>,
    random_factor: Option<Spanned<f64>>,
    forgetting_factor: Option<Spanned<f64>>,
    parameter_tolerance: Option<Spanned<f64>>,
    candidates: Option<Spanned<i64>>,
    step: Option<Spanned<f64>>,
    reflection: Option<Spanned<f64>>,
    expansion: Option<Spanned<f64>>,
    contraction: Option<Spanned<f64>>,
    shrink: Option<Spanned<f64>>,
    scan_points: Option<Spanned<i64>>,
    tolerance: Option<Spanned<f64>>,
}

/// One optimised parameter as written.
#[derive(Debug, Clone)]
struct ParameterSpec {
    name: Located<String>,
    min: Value,
    max: Value,
    start: Option<Value>,
}

/// A table of `(time, value)` rows as written, each row with its location.
type Rows = Vec<(Value, Value, Location)>;

/// The desired response as written.
#[derive(Debug, Clone)]
enum DesiredSpec {
    Expression {
        text: Located<String>,
        unit: Option<Located<String>>,
    },
    Step {
        from: Value,
        to: Value,
        at: Option<Value>,
    },
    Table(Rows),
    Envelope {
        lower: Rows,
        upper: Rows,
    },
    Csv {
        path: Located<PathBuf>,
        column: Located<String>,
    },
}

/// The method and its tuning parameters, each with where it was written: the one place a
/// study's `[optimize]` table becomes the search's configuration.
#[derive(Debug, Clone)]
struct MethodSpec {
    method: Method,
    /// Where each tuning parameter was written, by its field name (`sigma`, `alpha`…).
    locations: Vec<(&'static str, Location)>,
    table: Location,
}

/// An optimisation study as written, before it is checked against its model. Nothing but
/// the study file has been read.
#[derive(Debug, Clone)]
pub struct OptimizationSpec {
    /// The model and the run settings (t_end, points, solver, tolerances), as a sweep study
    /// writes them, without axes.
    pub run: StudySpec,
    parameters: Vec<ParameterSpec>,
    output: Located<String>,
    criterion: Located<String>,
    k: Option<Located<f64>>,
    ts: Option<Value>,
    desired: DesiredSpec,
    /// Where `desired` was written.
    desired_at: Location,
    constraints: Vec<Located<String>>,
    method: MethodSpec,
}

/// A checked optimisation study: everything
/// [`optimize_response`](crate::optimize::optimize_response) takes, in SI units, with the
/// implicit constraints ready to evaluate on a trial's simulation.
#[derive(Debug, Clone)]
pub struct OptimizationStudy {
    /// The study file.
    pub source: PathBuf,
    /// The model file (relative paths joined to the study file's directory).
    pub model: PathBuf,
    /// The run settings every trial shares (t_end, points, solver, tolerances).
    pub run: RunInput,
    /// The optimised parameters and their explicit bounds (SI), in the file's order.
    pub parameters: Vec<Parameter>,
    /// Each parameter's SI unit (`m^3`, `1` for a pure number), in the same order.
    pub units: Vec<String>,
    /// The start point (SI): as written, or the midpoints of the bounds.
    pub start: Vec<f64>,
    /// The criterion, output, desired response and `ts`.
    pub objective: ResponseObjective,
    /// The SI unit of the objective's output (`m/s`; empty when the model does not tell).
    pub output_unit: String,
    /// The implicit constraints, in the file's order.
    pub constraints: Vec<ImplicitConstraint>,
    /// The search method and its tuning parameters (`[optimize]`; Box's Complex by default).
    pub method: Method,
}

impl OptimizationStudy {
    /// The first constraint that trial `point` with its simulation `sim` violates (its text),
    /// or `None`. A constraint whose value cannot be measured (an undefined feature) counts as
    /// violated.
    pub fn violated(&self, point: &[f64], sim: &Simulation) -> Option<String> {
        self.constraints
            .iter()
            .find(|c| !c.value(point, sim).is_ok_and(|v| c.holds(v)))
            .map(|c| c.text.clone())
    }

    /// Each constraint's left-side value at trial `point` with its simulation `sim`, or why it
    /// has none.
    pub fn constraint_values(&self, point: &[f64], sim: &Simulation) -> Vec<Result<f64, String>> {
        self.constraints
            .iter()
            .map(|c| c.value(point, sim))
            .collect()
    }

    /// The run of trial `point`: [`OptimizationStudy::run`] with the optimised parameters set.
    pub fn run_at(&self, point: &[f64]) -> RunInput {
        let mut run = self.run.clone();
        for (p, &v) in self.parameters.iter().zip(point) {
            run.parameters.insert(p.name.clone(), v);
        }
        run
    }
}

impl OptimizationSpec {
    /// Parse optimisation study file `path` whose text is `text`. The model path and a
    /// desired response's CSV path are joined to the directory of `path`; nothing is read.
    ///
    /// # Errors
    /// A [`StudyError`] at the file, line and column of the first problem: bad TOML, a key
    /// that is not part of the format, a value that is not a quantity, an unknown solver or
    /// method, a desired response given in none or two of its forms, a table row that is not
    /// `[time, value]`.
    pub fn parse(path: &Path, text: &str) -> Result<OptimizationSpec, StudyError> {
        let source = Source { path, text };
        source.optimization(super::file::from_toml(path, text)?)
    }

    /// Read and [parse](Self::parse) optimisation study file `path`.
    ///
    /// # Errors
    /// [`StudyErrorKind::Io`] when the file cannot be read, else as [`OptimizationSpec::parse`].
    pub fn read(path: &Path) -> Result<OptimizationSpec, StudyError> {
        OptimizationSpec::parse(path, &super::file::read_text(path)?)
    }

    /// The model file, for the caller to load.
    pub fn model(&self) -> &Path {
        &self.run.model
    }

    /// Check the study against `model` (the state model of [`OptimizationSpec::model`]) and
    /// give an [`OptimizationStudy`]. A desired response from a CSV file reads that file here.
    ///
    /// Checks: the run settings (as a sweep study's); each parameter a user parameter of the
    /// model, named once, its bounds and start in its dimension with `min < max` and the start
    /// inside them; the output a variable of the model; the criterion one of Table 9.1's seven
    /// (with `K` for IXSE and IMXSE); `0 < ts ≤ t_end`; the desired response's values in the
    /// output's dimension and its tables in increasing time; a CSV file's column present; the
    /// constraints' features, outputs and parameters known and their limits in their
    /// dimension; the method known and its tuning parameters in range (σ ≥ n + 1).
    ///
    /// # Errors
    /// The first problem found, as a [`StudyError`] naming the file, line and item.
    pub fn resolve(&self, model: &StateModel) -> Result<OptimizationStudy, StudyError> {
        let run = self.run.run_input()?;
        let whole = || Location::File {
            path: self.run.source.clone().unwrap_or_default(),
            position: None,
        };
        if self.parameters.is_empty() {
            return Err(StudyError::invalid(
                &whole(),
                "",
                "the study optimises nothing: add a [[parameter]] with name, min and max",
            ));
        }
        let (parameters, units, start, dims) = self.parameters(model)?;
        let outputs = outputs(model);
        let output_dim = self.output_dimension(&outputs)?;
        let criterion = self.criterion()?;
        let ts = match &self.ts {
            None => run.t_end,
            Some(ts) => {
                let value = seconds(ts, "objective.ts")?;
                if value > run.t_end {
                    return Err(StudyError::invalid(
                        &ts.location,
                        "objective.ts",
                        format!(
                            "ts = {} is beyond t_end = {} s: the criterion integrates over \
                             [0, ts] of the run; lower ts or raise t_end",
                            ts.text, run.t_end
                        ),
                    ));
                }
                value
            }
        };
        let desired = self.desired(output_dim, &run)?;
        let named: Vec<(String, Option<Dimension>)> = parameters
            .iter()
            .zip(&dims)
            .map(|(p, d)| (p.name.clone(), *d))
            .collect();
        let scope = Scope {
            parameters: &named,
            outputs: &outputs,
        };
        let constraints = self
            .constraints
            .iter()
            .enumerate()
            .map(|(i, c)| {
                ImplicitConstraint::parse(&c.value, &scope).map_err(|why| {
                    StudyError::invalid(&c.location, format!("constraint {}", i + 1), why)
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let method = self.method.check(&parameters, &start)?;
        Ok(OptimizationStudy {
            source: self.run.source.clone().unwrap_or_default(),
            model: self.run.model.clone(),
            run,
            parameters,
            units,
            start,
            objective: ResponseObjective {
                output: self.output.value.clone(),
                desired,
                criterion,
                ts,
            },
            output_unit: output_dim.map(unit_name).unwrap_or_default(),
            constraints,
            method,
        })
    }

    /// The parameters, their units, the start point and the dimensions, checked.
    #[allow(clippy::type_complexity)]
    fn parameters(
        &self,
        model: &StateModel,
    ) -> Result<
        (
            Vec<Parameter>,
            Vec<String>,
            Vec<f64>,
            Vec<Option<Dimension>>,
        ),
        StudyError,
    > {
        let (mut parameters, mut units, mut start, mut dims) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (i, p) in self.parameters.iter().enumerate() {
            let name = &p.name.value;
            let label = format!("parameter {} ({name})", i + 1);
            if let Some(first) = self.parameters[..i]
                .iter()
                .position(|q| &q.name.value == name)
            {
                return Err(StudyError::invalid(
                    &p.name.location,
                    label,
                    format!("parameter {} already optimises `{name}`", first + 1),
                ));
            }
            let dimension = target_dimension(model, &Target::Parameter(name.clone()))
                .map_err(|kind| StudyError::new(&p.name.location, &label, kind))?;
            let min = check_value(&p.min, &format!("{label}, min"), name, dimension)?;
            let max = check_value(&p.max, &format!("{label}, max"), name, dimension)?;
            if min >= max {
                return Err(StudyError::invalid(
                    &p.min.location,
                    label,
                    format!(
                        "min = {} is not below max = {}: the explicit bounds need min < max",
                        p.min.text, p.max.text
                    ),
                ));
            }
            let s = match &p.start {
                None => 0.5 * (min + max),
                Some(v) => {
                    let s = check_value(v, &format!("{label}, start"), name, dimension)?;
                    if !(min..=max).contains(&s) {
                        return Err(StudyError::invalid(
                            &v.location,
                            label,
                            format!(
                                "start = {} lies outside the bounds [{}, {}]",
                                v.text, p.min.text, p.max.text
                            ),
                        ));
                    }
                    s
                }
            };
            parameters.push(Parameter {
                name: name.clone(),
                bounds: (min, max),
            });
            units.push(dimension.map_or_else(|| "1".to_string(), unit_name));
            start.push(s);
            dims.push(dimension);
        }
        Ok((parameters, units, start, dims))
    }

    /// The objective's output's dimension, or an error naming the outputs there are.
    fn output_dimension(
        &self,
        outputs: &[(String, Option<Dimension>)],
    ) -> Result<Option<Dimension>, StudyError> {
        let name = self.output.value.as_str();
        match outputs.iter().find(|(o, _)| o == name) {
            Some((_, d)) => Ok(*d),
            None => {
                let known: Vec<&str> = outputs.iter().map(|o| o.0.as_str()).collect();
                Err(StudyError::new(
                    &self.output.location,
                    "objective.output",
                    StudyErrorKind::UnknownOutput {
                        name: name.to_string(),
                        hint: did_you_mean(&suggest(name, known.iter().copied())),
                        known: known.join(", "),
                    },
                ))
            }
        }
    }

    /// The criterion, with `k` for IXSE and IMXSE.
    fn criterion(&self) -> Result<Criterion, StudyError> {
        let name = self.criterion.value.trim();
        let text = match &self.k {
            Some(k) if !name.contains('(') => format!("{name}({})", k.value),
            _ => name.to_string(),
        };
        text.parse::<Criterion>().map_err(|e| match e {
            crate::CriteriaError::UnknownCriterion { .. } => StudyError::new(
                &self.criterion.location,
                "objective.criterion",
                StudyErrorKind::UnknownName {
                    what: "criterion",
                    name: name.to_string(),
                    hint: did_you_mean(&criterion_suggestions(name)),
                    known: Criterion::NAMES.join(", "),
                },
            ),
            other => StudyError::invalid(
                &self.criterion.location,
                "objective.criterion",
                format!("{other} (write `k = …` in 1/s beside `criterion`)"),
            ),
        })
    }

    /// The desired response in SI, checked.
    fn desired(
        &self,
        output: Option<Dimension>,
        run: &RunInput,
    ) -> Result<DesiredResponse, StudyError> {
        let item = "objective.desired";
        let value = |v: &Value, part: &str| {
            check_value(v, &format!("{item}, {part}"), &self.output.value, output)
        };
        let time = |v: &Value, part: &str| {
            check_value(v, &format!("{item}, {part}"), "t", Some(Dimension::TIME))
        };
        let rows = |rows: &Rows, what: &str| -> Result<Vec<(f64, f64)>, StudyError> {
            let mut out: Vec<(f64, f64)> = Vec::with_capacity(rows.len());
            if rows.is_empty() {
                return Err(StudyError::invalid(
                    &self.desired_at,
                    item,
                    format!("the {what} has no rows"),
                ));
            }
            for (i, (t, v, at)) in rows.iter().enumerate() {
                let part = format!("{what} row {}", i + 1);
                let t_si = time(t, &part)?;
                let v_si = value(v, &part)?;
                if let Some(&(previous, _)) = out.last()
                    && t_si <= previous
                {
                    return Err(StudyError::invalid(
                        at,
                        format!("{item}, {part}"),
                        format!(
                            "the time {} is not after row {}'s {} s: a table's times must \
                             increase",
                            t.text, i, previous
                        ),
                    ));
                }
                out.push((t_si, v_si));
            }
            Ok(out)
        };
        let desired = match &self.desired {
            DesiredSpec::Step { from, to, at } => DesiredResponse::Step {
                initial: value(from, "step.from")?,
                final_value: value(to, "step.to")?,
                at: at
                    .as_ref()
                    .map(|a| time(a, "step.at"))
                    .transpose()?
                    .unwrap_or(0.0),
            },
            DesiredSpec::Table(table) => DesiredResponse::Table(rows(table, "table")?),
            DesiredSpec::Envelope { lower, upper } => DesiredResponse::Envelope {
                lower: rows(lower, "lower")?,
                upper: rows(upper, "upper")?,
            },
            DesiredSpec::Csv { path, column } => {
                let text = std::fs::read_to_string(&path.value).map_err(|e| {
                    StudyError::invalid(
                        &path.location,
                        format!("{item}.csv"),
                        format!("cannot read `{}`: {e}", path.value.display()),
                    )
                })?;
                DesiredResponse::from_csv_text(&text, &column.value).map_err(|e| {
                    StudyError::invalid(
                        &column.location,
                        format!("{item}.csv ({})", path.value.display()),
                        e.to_string(),
                    )
                })?
            }
            DesiredSpec::Expression { text, unit } => expression(text, unit.as_ref(), output, run)?,
        };
        desired
            .validate()
            .map_err(|e| StudyError::invalid(&self.desired_at, item, e.to_string()))?;
        Ok(desired)
    }
}

/// A desired response written as an expression of `t` (seconds), sampled on the run's output
/// grid into a table: linear between the samples, as the predicted response is, so the
/// criteria treat both alike (criteria.rs integrates piecewise-linear data exactly).
fn expression(
    text: &Located<String>,
    unit: Option<&Located<String>>,
    output: Option<Dimension>,
    run: &RunInput,
) -> Result<DesiredResponse, StudyError> {
    let item = "objective.desired.expression";
    let mut pool = expr::ExprPool::new();
    let root = pool
        .parse(&text.value)
        .map_err(|e| StudyError::invalid(&text.location, item, format!("`{}`: {e}", text.value)))?;
    let scale = match unit {
        None => 1.0,
        Some(unit) => {
            let q = parse_quantity(&format!("1 {}", unit.value)).map_err(|e| {
                StudyError::invalid(
                    &unit.location,
                    "objective.desired.unit",
                    format!("`{}` is not a unit: {e}", unit.value),
                )
            })?;
            let (scale, dim) = q.si();
            if let Some(expected) = output
                && dim != expected
            {
                return Err(StudyError::invalid(
                    &unit.location,
                    "objective.desired.unit",
                    format!(
                        "`{}` is in {dim}, but the output is in {}",
                        unit.value,
                        unit_name(expected)
                    ),
                ));
            }
            scale
        }
    };
    let n = run.points.max(2) - 1;
    let mut table = Vec::with_capacity(n + 1);
    for i in 0..=n {
        #[allow(clippy::cast_precision_loss)]
        let t = run.t_end * i as f64 / n as f64;
        let value = pool
            .eval(root, &|name| (name == "t").then_some(t))
            .map_err(|e| {
                StudyError::invalid(
                    &text.location,
                    item,
                    format!(
                        "`{}` at t = {t} s: {e} (the expression may read only `t`, in s)",
                        text.value
                    ),
                )
            })?;
        if !value.is_finite() {
            return Err(StudyError::invalid(
                &text.location,
                item,
                format!("`{}` is {value} at t = {t} s", text.value),
            ));
        }
        table.push((t, value * scale));
    }
    Ok(DesiredResponse::Table(table))
}

impl MethodSpec {
    /// The method's configuration, checked for `parameters` and `start` (σ ≥ n + 1, one
    /// parameter for golden section, every tuning parameter in its range), errors at the
    /// tuning parameter's line.
    fn check(&self, parameters: &[Parameter], start: &[f64]) -> Result<Method, StudyError> {
        let bounds: Vec<(f64, f64)> = parameters.iter().map(|p| p.bounds).collect();
        let at = |field: &str| {
            self.locations
                .iter()
                .find(|(f, _)| *f == field)
                .map_or_else(|| self.table.clone(), |(_, l)| l.clone())
        };
        match self.method.build(&bounds, start) {
            Ok(_) => Ok(self.method.clone()),
            Err(e @ SearchError::SigmaTooSmall { .. }) => Err(StudyError::invalid(
                &at("sigma"),
                "optimize.sigma",
                e.to_string(),
            )),
            Err(e @ SearchError::InvalidConfig { field, .. }) => Err(StudyError::invalid(
                &at(field),
                format!("optimize.{field}"),
                e.to_string(),
            )),
            Err(e) => Err(StudyError::invalid(&self.table, "optimize", e.to_string())),
        }
    }
}

/// The criteria whose names are near `name`, ignoring case (`ITEA` → `ItAE`).
fn criterion_suggestions(name: &str) -> Vec<String> {
    let upper: Vec<String> = Criterion::NAMES
        .iter()
        .map(|n| n.to_ascii_uppercase())
        .collect();
    suggest(&name.to_ascii_uppercase(), upper.iter().map(String::as_str))
        .iter()
        .filter_map(|s| upper.iter().position(|u| u == s))
        .map(|i| Criterion::NAMES[i].to_string())
        .collect()
}

/// The variables a run gives (states, outputs, inputs) with their dimensions, each once.
fn outputs(model: &StateModel) -> Vec<(String, Option<Dimension>)> {
    let mut out: Vec<(String, Option<Dimension>)> = Vec::new();
    let candidates = model
        .states
        .iter()
        .map(|s| (s.name.clone(), s.dimension))
        .chain(model.outputs.iter().map(|o| (o.name.clone(), o.dimension)))
        .chain(model.inputs.iter().map(|i| (i.name.clone(), None)));
    for (name, dim) in candidates {
        if !out.iter().any(|(o, _)| *o == name) {
            out.push((name, dim));
        }
    }
    out
}

/// A dimension as a unit: its symbol, or `1`.
fn unit_name(d: Dimension) -> String {
    if d.is_dimensionless() {
        "1".to_string()
    } else {
        d.to_string()
    }
}

impl Source<'_> {
    fn optimization(&self, raw: RawOptimization) -> Result<OptimizationSpec, StudyError> {
        let directory = self.path.parent().unwrap_or_else(|| Path::new(""));
        let run = self.study(RawStudy {
            model: raw.model,
            t_end: raw.t_end,
            points: raw.points,
            solver: raw.solver,
            rtol: raw.rtol,
            atol: raw.atol,
            dt: raw.dt,
            outputs: Vec::new(),
            combine: None,
            max_points: None,
            axis: Vec::new(),
            sample: None,
        })?;
        let parameters = raw
            .parameter
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let r = p.get_ref();
                let label = format!("parameter {} ({})", i + 1, r.name.get_ref());
                Ok(ParameterSpec {
                    name: self.located(&r.name),
                    min: self.value(&r.min, &format!("{label}, min"))?,
                    max: self.value(&r.max, &format!("{label}, max"))?,
                    start: r
                        .start
                        .as_ref()
                        .map(|s| self.value(s, &format!("{label}, start")))
                        .transpose()?,
                })
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        let objective = raw.objective.get_ref();
        let desired = self.desired(&objective.desired, directory)?;
        Ok(OptimizationSpec {
            run,
            parameters,
            output: self.located(&objective.output),
            criterion: self.located(&objective.criterion),
            k: objective.k.as_ref().map(|k| self.located(k)),
            ts: objective
                .ts
                .as_ref()
                .map(|ts| self.value(ts, "objective.ts"))
                .transpose()?,
            desired,
            desired_at: self.span(&objective.desired),
            constraints: raw.constraints.iter().map(|c| self.located(c)).collect(),
            method: self.method(raw.optimize.as_ref())?,
        })
    }

    fn rows(&self, raw: &RawRows, what: &str) -> Result<Rows, StudyError> {
        raw.get_ref()
            .iter()
            .enumerate()
            .map(|(i, row)| {
                let item = format!("objective.desired, {what} row {}", i + 1);
                match row.get_ref().as_slice() {
                    [t, v] => Ok((self.value(t, &item)?, self.value(v, &item)?, self.span(row))),
                    _ => Err(StudyError::invalid(
                        &self.span(row),
                        item,
                        "a row is [time, value], e.g. [\"0.1 s\", \"8 mm\"]",
                    )),
                }
            })
            .collect()
    }

    fn desired(
        &self,
        raw: &Spanned<RawDesired>,
        directory: &Path,
    ) -> Result<DesiredSpec, StudyError> {
        let d = raw.get_ref();
        let item = "objective.desired";
        let forms: Vec<&str> = [
            ("expression", d.expression.is_some()),
            ("step", d.step.is_some()),
            ("table", d.table.is_some()),
            ("lower/upper", d.lower.is_some() || d.upper.is_some()),
            ("csv", d.csv.is_some()),
        ]
        .into_iter()
        .filter_map(|(k, given)| given.then_some(k))
        .collect();
        if forms.len() != 1 {
            return Err(StudyError::invalid(
                &self.span(raw),
                item,
                format!(
                    "give the desired response in one form: `expression = \"…\"` (of t, in s), \
                     `step = {{ from, to, at }}`, `table = [[t, value], …]`, `lower` and \
                     `upper` tables (an envelope) or `csv = \"FILE\"` with `column`; {}",
                    if forms.is_empty() {
                        "none is given".to_string()
                    } else {
                        format!("given: {}", forms.join(", "))
                    }
                ),
            ));
        }
        if d.unit.is_some() && d.expression.is_none() {
            return Err(StudyError::invalid(
                &self.span(raw),
                item,
                "`unit` is the unit of an `expression`; write units in the other forms' values",
            ));
        }
        if let Some(text) = &d.expression {
            return Ok(DesiredSpec::Expression {
                text: self.located(text),
                unit: d.unit.as_ref().map(|u| self.located(u)),
            });
        }
        if let Some(step) = &d.step {
            let s = step.get_ref();
            return Ok(DesiredSpec::Step {
                from: self.value(&s.from, "objective.desired, step.from")?,
                to: self.value(&s.to, "objective.desired, step.to")?,
                at: s
                    .at
                    .as_ref()
                    .map(|a| self.value(a, "objective.desired, step.at"))
                    .transpose()?,
            });
        }
        if let Some(table) = &d.table {
            return Ok(DesiredSpec::Table(self.rows(table, "table")?));
        }
        if let Some(csv) = &d.csv {
            let column = d.column.as_ref().ok_or_else(|| {
                StudyError::invalid(
                    &self.span(csv),
                    item,
                    "a desired response from a CSV file needs `column = \"NAME\"`",
                )
            })?;
            return Ok(DesiredSpec::Csv {
                path: Located::new(directory.join(csv.get_ref()), self.span(csv)),
                column: self.located(column),
            });
        }
        match (&d.lower, &d.upper) {
            (Some(lower), Some(upper)) => Ok(DesiredSpec::Envelope {
                lower: self.rows(lower, "lower")?,
                upper: self.rows(upper, "upper")?,
            }),
            _ => Err(StudyError::invalid(
                &self.span(raw),
                item,
                "an envelope needs both `lower` and `upper` tables",
            )),
        }
    }

    fn method(&self, raw: Option<&Spanned<RawOptimize>>) -> Result<MethodSpec, StudyError> {
        let Some(raw) = raw else {
            return Ok(MethodSpec {
                method: Method::default(),
                locations: Vec::new(),
                table: Location::Code,
            });
        };
        let table = self.span(raw);
        let o = raw.get_ref();
        let mut method = match &o.method {
            None => Method::default(),
            Some(name) => Method::from_name(name.get_ref()).map_err(|_| {
                StudyError::new(
                    &self.span(name),
                    "optimize.method",
                    StudyErrorKind::UnknownName {
                        what: "method",
                        name: name.get_ref().clone(),
                        hint: did_you_mean(&suggest(name.get_ref(), METHOD_NAMES.iter().copied())),
                        known: METHOD_NAMES.join(", "),
                    },
                )
            })?,
        };
        let method_name = method.name();
        let mut locations = Vec::new();
        // Every setting written, with its location: the ones the method takes are applied
        // below, and any left over is refused, so a misplaced setting is never ignored.
        let mut counts: Vec<(&'static str, usize, Location)> = Vec::new();
        let mut reals: Vec<(&'static str, f64, Location)> = Vec::new();
        for (field, value) in [
            ("sigma", &o.sigma),
            ("max_moves", &o.max_moves),
            ("max_evaluations", &o.max_evaluations),
            ("candidates", &o.candidates),
            ("scan_points", &o.scan_points),
        ] {
            if let Some(v) = value {
                let n = usize::try_from(*v.get_ref()).map_err(|_| {
                    StudyError::invalid(
                        &self.span(v),
                        format!("optimize.{field}"),
                        format!("a whole number from 0 is needed, not {}", v.get_ref()),
                    )
                })?;
                counts.push((field, n, self.span(v)));
            }
        }
        for (field, value) in [
            ("alpha", &o.alpha),
            ("beta", &o.beta),
            ("delta", &o.delta),
            ("theta", &o.theta),
            ("random_factor", &o.random_factor),
            ("forgetting_factor", &o.forgetting_factor),
            ("parameter_tolerance", &o.parameter_tolerance),
            ("step", &o.step),
            ("reflection", &o.reflection),
            ("expansion", &o.expansion),
            ("contraction", &o.contraction),
            ("shrink", &o.shrink),
            ("tolerance", &o.tolerance),
        ] {
            if let Some(v) = value {
                reals.push((field, *v.get_ref(), self.span(v)));
            }
        }
        if let Some(v) = &o.seed {
            let seed = u64::try_from(*v.get_ref()).map_err(|_| {
                StudyError::invalid(
                    &self.span(v),
                    "optimize.seed",
                    format!(
                        "the seed must be a whole number from 0, not {}",
                        v.get_ref()
                    ),
                )
            })?;
            if method.seed().is_none() {
                return Err(StudyError::invalid(
                    &self.span(v),
                    "optimize.seed",
                    format!("{method_name} is deterministic and takes no seed"),
                ));
            }
            method = method.with_seed(seed);
            locations.push(("seed", self.span(v)));
        }
        let mut refused: Option<(&'static str, Location)> = None;
        for (field, n, at) in counts {
            let applied = match (&mut method, field) {
                (Method::Complex(c), "sigma") => {
                    c.sigma = Some(n);
                    true
                }
                (Method::ComplexRf(c) | Method::ComplexRfp(c), "sigma") => {
                    c.sigma = Some(n);
                    true
                }
                (Method::ComplexRfp(c), "candidates") => {
                    c.candidates = Some(n);
                    true
                }
                (Method::Complex(c), "max_moves") => {
                    c.max_moves = n;
                    true
                }
                (Method::Complex(c), "max_evaluations") => {
                    c.max_evaluations = n;
                    true
                }
                (Method::ComplexRf(c) | Method::ComplexRfp(c), "max_evaluations") => {
                    c.max_evaluations = n;
                    true
                }
                (Method::NelderMead(c), "max_evaluations") => {
                    c.max_evaluations = n;
                    true
                }
                (Method::GoldenSection(c), "max_evaluations") => {
                    c.max_evaluations = n;
                    true
                }
                (Method::GoldenSection(c), "scan_points") => {
                    c.scan_points = n;
                    true
                }
                _ => false,
            };
            if !applied {
                refused.get_or_insert((field, at.clone()));
            }
            locations.push((field, at));
        }
        for (field, x, at) in reals {
            let slot: Option<&mut f64> = match (&mut method, field) {
                (Method::Complex(c), "alpha") => Some(&mut c.alpha),
                (Method::Complex(c), "beta") => Some(&mut c.beta),
                (Method::Complex(c), "delta") => Some(&mut c.delta),
                (Method::Complex(c), "theta") => Some(&mut c.theta),
                (Method::ComplexRf(c) | Method::ComplexRfp(c), "alpha") => Some(&mut c.alpha),
                (Method::ComplexRf(c) | Method::ComplexRfp(c), "beta") => Some(&mut c.beta),
                (Method::ComplexRf(c) | Method::ComplexRfp(c), "random_factor") => {
                    Some(&mut c.random_factor)
                }
                (Method::ComplexRf(c) | Method::ComplexRfp(c), "forgetting_factor") => {
                    Some(&mut c.forgetting_factor)
                }
                (Method::ComplexRf(c) | Method::ComplexRfp(c), "parameter_tolerance") => {
                    Some(c.parameter_tolerance.insert(x))
                }
                (Method::NelderMead(c), "beta") => Some(&mut c.beta),
                (Method::NelderMead(c), "step") => Some(&mut c.step),
                (Method::NelderMead(c), "reflection") => Some(&mut c.reflection),
                (Method::NelderMead(c), "expansion") => Some(&mut c.expansion),
                (Method::NelderMead(c), "contraction") => Some(&mut c.contraction),
                (Method::NelderMead(c), "shrink") => Some(&mut c.shrink),
                (Method::GoldenSection(c), "tolerance") => Some(&mut c.tolerance),
                _ => None,
            };
            match slot {
                Some(slot) => *slot = x,
                None => {
                    refused.get_or_insert((field, at.clone()));
                }
            }
            locations.push((field, at));
        }
        if let Some((field, at)) = refused {
            return Err(StudyError::invalid(
                &at,
                format!("optimize.{field}"),
                format!(
                    "`{field}` is not a setting of {method_name} (docs/study-format.md lists each \
                     method's settings)"
                ),
            ));
        }
        Ok(MethodSpec {
            method,
            locations,
            table,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An RC lag: dPc/dt = (P0 − Pc)/(R·Cv), τ = R·Cv.
    fn lag() -> StateModel {
        let text = "param R = 2 Pa*s/m^3\nparam Cv = 0.5 m^3/Pa\nparam P0 = 1 Pa\n\
                    Se Ps effort = P0\nR Rl Pr = R*Q\nC Cl C = Cv\n\
                    bond Ps -> 1:J [b1: P / Q] -> Rl [b2: Pr / Q]\nbond J -> Cl [b3: Pc / Q]\n";
        let graph = model::build_source("lag.hbm", text).expect("the lag builds");
        let causal = causality::assign(&graph);
        algebra::reduce(&algebra::derive(&graph, &causal).expect("derives")).expect("reduces")
    }

    const GOOD: &str = r#"model = "lag.hbm"
t_end = "4 s"
points = 401
constraints = ["final(Pc) >= 0.5 Pa", "R*Cv <= 4 s"]

[[parameter]]
name = "R"
min = "0.5 Pa*s/m^3"
max = "4 Pa*s/m^3"
start = "2 Pa*s/m^3"

[[parameter]]
name = "Cv"
min = 0.1
max = 1

[objective]
output = "Pc"
criterion = "ItAE"
ts = "3 s"
desired = { expression = "1 - exp(-t)", unit = "Pa" }

[optimize]
method = "complex"
sigma = 4
beta = 1e-9
seed = 3
"#;

    fn resolve(text: &str) -> Result<OptimizationStudy, StudyError> {
        OptimizationSpec::parse(Path::new("dir/opt.toml"), text)?.resolve(&lag())
    }

    #[test]
    fn a_study_resolves_into_the_optimisers_arguments() {
        let study = resolve(GOOD).expect("resolves");
        assert_eq!(study.model, Path::new("dir/lag.hbm"));
        assert_eq!(study.run.t_end, 4.0);
        assert_eq!(study.parameters[0].bounds, (0.5, 4.0));
        assert_eq!(
            study.units,
            ["Pa·s·m^-3", "m^3·Pa^-1"].map(|u| {
                // The units as expr prints them: read back to compare dimensions.
                let (_, d) = parse_quantity(&format!("1 {u}")).expect("a unit").si();
                unit_name(d)
            })
        );
        // Cv has no start: the midpoint of its bounds.
        assert_eq!(study.start, [2.0, 0.55]);
        assert_eq!(study.objective.ts, 3.0);
        assert_eq!(study.objective.criterion, Criterion::Itae);
        let Method::Complex(complex) = &study.method else {
            panic!(
                "the default method is the Complex, not {}",
                study.method.name()
            );
        };
        assert_eq!(complex.sigma, Some(4));
        assert_eq!(complex.seed, 3);
        assert_eq!(study.constraints.len(), 2);
        // The expression is sampled on the output grid (401 points over 4 s).
        let DesiredResponse::Table(table) = &study.objective.desired else {
            panic!("an expression becomes a table")
        };
        assert_eq!(table.len(), 401);
        assert_eq!(table[100].0, 1.0);
        assert!((table[100].1 - (1.0 - (-1.0f64).exp())).abs() < 1e-15);
    }

    #[test]
    fn the_other_desired_forms_resolve() {
        let cases = [
            (
                r#"desired = { step = { from = 0, to = "1 Pa", at = "0.5 s" } }"#,
                "step",
            ),
            (
                r#"desired = { table = [["0 s", 0], ["1 s", "1 Pa"]] }"#,
                "table",
            ),
            (
                r#"desired = { lower = [[0, 0], [1, 0.8]], upper = [[0, 0.2], [1, 1.2]] }"#,
                "envelope",
            ),
        ];
        for (line, what) in cases {
            let text = GOOD.replace(
                r#"desired = { expression = "1 - exp(-t)", unit = "Pa" }"#,
                line,
            );
            let study = resolve(&text).unwrap_or_else(|e| panic!("{what}: {e}"));
            let ok = match (&study.objective.desired, what) {
                (DesiredResponse::Step { at, .. }, "step") => *at == 0.5,
                (DesiredResponse::Table(t), "table") => t == &[(0.0, 0.0), (1.0, 1.0)],
                (DesiredResponse::Envelope { lower, .. }, "envelope") => lower.len() == 2,
                _ => false,
            };
            assert!(ok, "{what}: {:?}", study.objective.desired);
        }
    }

    #[test]
    fn a_csv_column_is_read_relative_to_the_study() {
        let dir = std::env::temp_dir().join(format!("hb-opt-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("a temporary directory");
        std::fs::write(dir.join("m.csv"), "t [s],v [Pa]\n0,0\n1,0.6\n2,0.9\n").expect("writes");
        let text = GOOD.replace(
            r#"desired = { expression = "1 - exp(-t)", unit = "Pa" }"#,
            r#"desired = { csv = "m.csv", column = "v" }"#,
        );
        let spec = OptimizationSpec::parse(&dir.join("opt.toml"), &text).expect("parses");
        let study = spec.resolve(&lag()).expect("resolves");
        assert_eq!(
            study.objective.desired,
            DesiredResponse::Samples {
                times: vec![0.0, 1.0, 2.0],
                values: vec![0.0, 0.6, 0.9]
            }
        );
        let missing = text.replace(r#"column = "v""#, r#"column = "w""#);
        let spec = OptimizationSpec::parse(&dir.join("opt.toml"), &missing).expect("parses");
        let e = spec.resolve(&lag()).expect_err("no column w").to_string();
        assert!(
            e.contains("opt.toml:21:") && e.contains("`w`") && e.contains("v [Pa]"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// Each bad input: the replaced text, and what the message must hold (file:line, item,
    /// reason).
    #[test]
    fn the_optimize_table_chooses_any_method_with_its_settings() {
        let rf = GOOD.replace(
            "method = \"complex\"\nsigma = 4",
            "method = \"complex-rfp\"\nsigma = 5\ncandidates = 3\nrandom_factor = 0.2",
        );
        let study = resolve(&rf).expect("resolves");
        let Method::ComplexRfp(config) = &study.method else {
            panic!("complex-rfp was asked for, not {}", study.method.name());
        };
        assert_eq!(
            (
                config.sigma,
                config.candidates,
                config.random_factor,
                config.seed
            ),
            (Some(5), Some(3), 0.2, 3)
        );
        // A setting of another method is refused at its line, not ignored.
        let wrong = GOOD.replace("method = \"complex\"", "method = \"nelder-mead\"");
        let err = resolve(&wrong).expect_err("sigma is not a Nelder–Mead setting");
        assert!(
            err.to_string().starts_with(
                "dir/opt.toml:25:9: optimize.sigma: `sigma` is not a setting of nelder-mead"
            ),
            "{err}"
        );
        // Golden section searches one parameter: the study's two are refused.
        let golden = GOOD.replace(
            "method = \"complex\"\nsigma = 4\nbeta = 1e-9\nseed = 3",
            "method = \"golden-section\"",
        );
        let err = resolve(&golden).expect_err("two parameters");
        assert!(err.to_string().contains("one parameter"), "{err}");
    }

    #[test]
    fn bad_inputs_name_the_line_the_item_and_why() {
        let cases = [
            (
                r#"min = "0.5 Pa*s/m^3""#,
                r#"min = "5 Pa*s/m^3""#,
                "dir/opt.toml:8:7: parameter 1 (R): min = 5 Pa*s/m^3 is not below max",
            ),
            (
                r#"start = "2 Pa*s/m^3""#,
                r#"start = "9 Pa*s/m^3""#,
                "dir/opt.toml:10:9: parameter 1 (R): start = 9 Pa*s/m^3 lies outside the bounds",
            ),
            (
                "sigma = 4",
                "sigma = 2",
                "dir/opt.toml:25:9: optimize.sigma: a complex of 2 points is too small for 2 parameters: σ must be at least 3",
            ),
            (
                r#"desired = { expression = "1 - exp(-t)", unit = "Pa" }"#,
                r#"desired = { table = [[0, 0], [2, 1], [1, 1]] }"#,
                "dir/opt.toml:21:38: objective.desired, table row 3: the time 1 is not after row 2's 2 s",
            ),
            (
                r#"ts = "3 s""#,
                r#"ts = "5 s""#,
                "dir/opt.toml:20:6: objective.ts: ts = 5 s is beyond t_end = 4 s",
            ),
            (
                r#"criterion = "ItAE""#,
                r#"criterion = "ITEA""#,
                "dir/opt.toml:19:13: objective.criterion: unknown criterion `ITEA`",
            ),
            (
                r#"output = "Pc""#,
                r#"output = "Pd""#,
                "dir/opt.toml:18:10: objective.output: no variable `Pd`",
            ),
            (
                r#"name = "Cv""#,
                r#"name = "Cx""#,
                "dir/opt.toml:13:8: parameter 2 (Cx): no parameter `Cx`",
            ),
            (
                r#"method = "complex""#,
                r#"method = "simplex""#,
                "dir/opt.toml:24:10: optimize.method: unknown method `simplex`",
            ),
            (
                r#""R*Cv <= 4 s""#,
                r#""R*B <= 4 s""#,
                "dir/opt.toml:4:39: constraint 2: `B` is not an optimised parameter",
            ),
            (
                r#""final(Pc) >= 0.5 Pa""#,
                r#""final(Pc) >= 0.5 s""#,
                "constraint 1: the limit `0.5 s` is in s, but `final(Pc)` is in Pa",
            ),
            (
                r#"min = 0.1"#,
                r#"min = "0.1 s""#,
                "parameter 2 (Cv), min: `0.1 s` is in s, but `Cv` needs",
            ),
        ];
        for (from, to, expected) in cases {
            assert!(GOOD.contains(from), "{from}");
            let e = resolve(&GOOD.replace(from, to)).expect_err(to).to_string();
            assert!(e.contains(expected), "{to}:\n  {e}\nwanted: {expected}");
        }
        let e = resolve(&GOOD.replace(r#"criterion = "ItAE""#, r#"criterion = "ITEA""#))
            .expect_err("unknown")
            .to_string();
        assert!(
            e.contains("ISE, ItSE, IStSE, IAE, ItAE, IXSE, IMXSE"),
            "{e}"
        );
    }

    #[test]
    fn a_crossed_envelope_names_the_desired_line() {
        let text = GOOD.replace(
            r#"desired = { expression = "1 - exp(-t)", unit = "Pa" }"#,
            r#"desired = { lower = [[0, 0], [1, 0.8]], upper = [[0, 0.2], [1, 0.5]] }"#,
        );
        let e = resolve(&text).expect_err("crossed").to_string();
        assert!(
            e.starts_with("dir/opt.toml:21:11: objective.desired: "),
            "{e}"
        );
    }

    #[test]
    fn constraints_read_features_of_the_run() {
        let study = resolve(GOOD).expect("resolves");
        let simulator =
            crate::Simulator::new(&lag(), &crate::SimulatorConfig::default()).expect("compiles");
        // τ = R·Cv = 2 s: Pc(4 s) = 1 − e⁻² ≈ 0.865 Pa, so both constraints hold.
        let sim = simulator.run(&study.run_at(&[2.0, 1.0])).expect("runs");
        let values = study.constraint_values(&[2.0, 1.0], &sim);
        assert!((values[0].clone().expect("a final value") - (1.0 - (-2.0f64).exp())).abs() < 1e-6);
        assert_eq!(values[1], Ok(2.0));
        assert_eq!(study.violated(&[2.0, 1.0], &sim), None);
        // τ = 4 s · 1 = 4 s: Pc(4 s) = 1 − e⁻¹ ≈ 0.63 still ≥ 0.5, but R·Cv = 4 s: holds (<=).
        // τ = 8 s would read 1 − e^-0.5 ≈ 0.39 < 0.5 and violate the first constraint.
        let sim = simulator.run(&study.run_at(&[4.0, 1.0])).expect("runs");
        assert_eq!(study.violated(&[4.0, 1.0], &sim), None);
        let sim = simulator.run(&study.run_at(&[4.0, 2.0])).expect("runs");
        assert_eq!(
            study.violated(&[4.0, 2.0], &sim).as_deref(),
            Some("final(Pc) >= 0.5 Pa")
        );
    }
}
