//! Checking a [`StudySpec`] against its model: [`StudySpec::resolve`] gives a [`Study`].

use super::error::{Location, StudyError, StudyErrorKind};
use super::random;
use super::spec::{Axis, AxisValues, Design, StudySpec, Target, Value};
use super::{Spread, Study, StudyAxis};
use crate::RunInput;
use algebra::{StateModel, VariableKind};
use expr::suggest::{did_you_mean, suggest};
use expr::units::Dimension;
use std::collections::{BTreeMap, BTreeSet};

impl StudySpec {
    /// Check the study against `model` (the state model of [`StudySpec::model`], which the
    /// caller loads) and expand it into a [`Study`] whose points can be taken.
    ///
    /// Checks: every axis names a user parameter of the model or, for an initial-value axis,
    /// a state; a value with a unit has the dimension of its parameter or state (a bare
    /// number is SI); values are finite; a list is not empty; ranges have `from ≤ to` and
    /// `n ≥ 1`; logarithmic ones positive bounds; grids and zips have no bounds, sampled
    /// studies only bounds; zip axes have equal lengths; no parameter or state is varied
    /// twice; the number of points is within [`StudySpec::max_points`]; the outputs of
    /// interest are variables or inputs of the model; the run settings are usable (a
    /// positive end time, at least 2 output points, positive tolerances, `dt` only for RK4).
    ///
    /// # Errors
    /// The first problem found, as a [`StudyError`] with where it was written.
    pub fn resolve(&self, model: &StateModel) -> Result<Study, StudyError> {
        let run = self.run_input()?;
        let outputs = self.outputs(model)?;
        if self.axes.is_empty() {
            return Err(StudyError::invalid(
                &self.whole(),
                "",
                "the study varies nothing: add an [[axis]] (on the command line, --vary or \
                 --vary-init)",
            ));
        }
        let sampled = matches!(self.design.value, Design::Sample(_));
        let mut seen: BTreeMap<&Target, usize> = BTreeMap::new();
        let mut axes = Vec::with_capacity(self.axes.len());
        for (i, axis) in self.axes.iter().enumerate() {
            let label = label(i, axis);
            if let Some(first) = seen.insert(&axis.target.value, i) {
                return Err(StudyError::invalid(
                    &axis.target.location,
                    label,
                    format!(
                        "axis {} already varies the {}; give each parameter or state one axis",
                        first + 1,
                        axis.target.value
                    ),
                ));
            }
            let dimension = target_dimension(model, &axis.target.value)
                .map_err(|kind| StudyError::new(&axis.target.location, &label, kind))?;
            let spread = spread(axis, &label, dimension, sampled)?;
            axes.push((dimension, spread));
        }
        let len = self.count(&axes)?;
        let axes: Vec<StudyAxis> = self
            .axes
            .iter()
            .zip(axes)
            .map(|(axis, (dimension, spread))| {
                StudyAxis::new(axis.target.value.clone(), dimension, spread)
            })
            .collect();
        let design = self.design.value;
        let strata = match design {
            Design::Sample(s) if s.method == super::SampleMethod::LatinHypercube => (0..axes.len())
                .map(|j| random::permutation(s.seed, j, len))
                .collect(),
            _ => Vec::new(),
        };
        Ok(Study {
            source: self.source.clone(),
            model: self.model.clone(),
            run,
            outputs,
            axes,
            design,
            len,
            strata,
        })
    }

    /// Where to report a problem of the whole study: the study file, or the design's
    /// location, or the first axis.
    fn whole(&self) -> Location {
        match (&self.source, &self.design.location) {
            (_, at @ (Location::File { .. } | Location::Cli { .. })) => at.clone(),
            (Some(path), _) => Location::File {
                path: path.clone(),
                position: None,
            },
            (None, _) => self
                .axes
                .first()
                .map_or(Location::Code, |a| a.target.location.clone()),
        }
    }

    /// The number of points, checked against the design and the limit.
    fn count(&self, axes: &[(Option<Dimension>, Spread)]) -> Result<usize, StudyError> {
        let at = self.whole();
        let lengths = || {
            axes.iter()
                .zip(&self.axes)
                .map(|((_, s), a)| format!("{}: {}", a.target.value.name(), s.len()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let count: u128 = match self.design.value {
            Design::Grid => axes
                .iter()
                .try_fold(1u128, |n, (_, s)| n.checked_mul(s.len() as u128))
                .unwrap_or(u128::MAX),
            Design::Zip => {
                let first = axes.first().map_or(0, |(_, s)| s.len());
                if let Some(i) = axes.iter().position(|(_, s)| s.len() != first) {
                    let at = self.axes.get(i).map_or(at, |a| a.target.location.clone());
                    return Err(StudyError::new(
                        &at,
                        "combine = zip",
                        StudyErrorKind::ZipLengths { lengths: lengths() },
                    ));
                }
                first as u128
            }
            Design::Sample(s) => {
                if s.n < 1 {
                    return Err(StudyError::new(
                        &self.design.location,
                        "sample",
                        StudyErrorKind::Count { n: s.n },
                    ));
                }
                u128::from(s.n.unsigned_abs())
            }
        };
        let too_many = || {
            StudyError::new(
                &at,
                "",
                StudyErrorKind::TooManyPoints {
                    points: count,
                    limit: self.max_points,
                },
            )
        };
        if count > u128::from(self.max_points) {
            return Err(too_many());
        }
        usize::try_from(count).map_err(|_| too_many())
    }

    /// The run settings every point shares.
    pub(super) fn run_input(&self) -> Result<RunInput, StudyError> {
        let t_end = seconds(&self.t_end, "t_end")?;
        let points = usize::try_from(self.points.value)
            .ok()
            .filter(|&p| p >= 2)
            .ok_or_else(|| {
                StudyError::invalid(
                    &self.points.location,
                    "points",
                    format!(
                        "at least 2 output points are needed, not {}",
                        self.points.value
                    ),
                )
            })?;
        let (low, high) = crate::RTOL_RANGE;
        if !(self.rtol.value >= low && self.rtol.value <= high) {
            return Err(StudyError::invalid(
                &self.rtol.location,
                "rtol",
                format!(
                    "the relative tolerance must be in [{low:e}, {high}], not {}",
                    self.rtol.value
                ),
            ));
        }
        for (key, tolerance) in [("rtol", &self.rtol), ("atol", &self.atol)] {
            if !(tolerance.value.is_finite() && tolerance.value > 0.0) {
                return Err(StudyError::invalid(
                    &tolerance.location,
                    key,
                    format!(
                        "the tolerance must be positive and finite, not {}",
                        tolerance.value
                    ),
                ));
            }
        }
        let solver = match (self.solver.value, &self.dt) {
            (super::SolverKind::Rk4, dt) => solve::Solver::Rk4 {
                dt: match dt {
                    Some(dt) => seconds(dt, "dt")?,
                    None => t_end / 1000.0,
                },
            },
            (kind, Some(dt)) => {
                return Err(StudyError::invalid(
                    &dt.location,
                    "dt",
                    format!(
                        "`dt` is the fixed step of solver = \"rk4\", and the solver is \"{}\"; \
                         remove `dt` or choose rk4",
                        kind.name()
                    ),
                ));
            }
            (super::SolverKind::Dopri5, None) => solve::Solver::Dopri5,
            (super::SolverKind::Stiff, None) => solve::Solver::Stiff,
        };
        let mut run = RunInput::new(t_end).with_points(points).with_solver(solver);
        run.solve.rtol = solve::Tolerance::Scalar(self.rtol.value);
        run.solve.atol = solve::Tolerance::Scalar(self.atol.value);
        Ok(run)
    }

    /// The outputs of interest, checked to be variables or inputs of the model.
    fn outputs(&self, model: &StateModel) -> Result<Vec<String>, StudyError> {
        let known: Vec<&str> = model
            .outputs
            .iter()
            .map(|o| o.name.as_str())
            .chain(model.inputs.iter().map(|i| i.name.as_str()))
            .collect();
        let mut seen = BTreeSet::new();
        let mut out = Vec::with_capacity(self.outputs.len());
        for (i, output) in self.outputs.iter().enumerate() {
            let name = output.value.as_str();
            let item = format!("output {}", i + 1);
            if !known.contains(&name) {
                return Err(StudyError::new(
                    &output.location,
                    item,
                    StudyErrorKind::UnknownOutput {
                        name: name.to_string(),
                        hint: did_you_mean(&suggest(name, known.iter().copied())),
                        known: known.join(", "),
                    },
                ));
            }
            if !seen.insert(name) {
                return Err(StudyError::invalid(
                    &output.location,
                    item,
                    format!("`{name}` is listed twice"),
                ));
            }
            out.push(name.to_string());
        }
        Ok(out)
    }
}

fn label(i: usize, axis: &Axis) -> String {
    format!("axis {} ({})", i + 1, axis.target.value.name())
}

/// A time in seconds, positive and finite (`t_end`, `dt`).
pub(super) fn seconds(value: &Value, key: &str) -> Result<f64, StudyError> {
    check_value(value, key, key, Some(Dimension::TIME))?;
    if value.si <= 0.0 {
        return Err(StudyError::invalid(
            &value.location,
            key,
            format!("the time must be positive, not {}", value.text),
        ));
    }
    Ok(value.si)
}

/// A finite value of dimension `expected` (when it has a unit and `expected` is known).
pub(super) fn check_value(
    value: &Value,
    item: &str,
    name: &str,
    expected: Option<Dimension>,
) -> Result<f64, StudyError> {
    if !value.si.is_finite() {
        return Err(StudyError::new(
            &value.location,
            item,
            StudyErrorKind::NotFinite { value: value.si },
        ));
    }
    if let (Some(found), Some(expected)) = (value.dimension, expected)
        && found != expected
    {
        return Err(StudyError::new(
            &value.location,
            item,
            StudyErrorKind::WrongDimension {
                text: value.text.clone(),
                name: name.to_string(),
                expected,
                found,
            },
        ));
    }
    Ok(value.si)
}

/// The SI dimension of what `target` sets (`None`: a state whose dimension the model's units
/// do not tell), or why it sets nothing.
pub(super) fn target_dimension(
    model: &StateModel,
    target: &Target,
) -> Result<Option<Dimension>, StudyErrorKind> {
    let parameters = || model.parameters.iter().map(|p| p.name.as_str());
    let states = || model.states.iter().map(|s| s.name.as_str());
    let list = |names: Vec<&str>| names.join(", ");
    match target {
        Target::Parameter(name) => {
            if let Some(p) = model.parameters.iter().find(|p| &p.name == name) {
                return Ok(Some(p.dimension));
            }
            let hint = if model.prelude.iter().any(|d| &d.name == name) {
                " (it is derived from other parameters; vary those instead)".to_string()
            } else if model.inputs.iter().any(|i| &i.name == name) {
                " (it is an input of the model, a function of time)".to_string()
            } else if states().any(|s| s == name) {
                format!(
                    " (it is a state: vary its initial value with `init = \"{name}\"`, on the \
                     command line --vary-init)"
                )
            } else {
                did_you_mean(&suggest(name, parameters()))
            };
            Err(StudyErrorKind::UnknownParameter {
                name: name.clone(),
                hint,
                known: list(parameters().collect()),
            })
        }
        Target::Initial(name) => {
            if let Some(s) = model.states.iter().find(|s| &s.name == name) {
                return Ok(s.dimension);
            }
            let hint = if parameters().any(|p| p == name) {
                format!(
                    " (it is a parameter: vary it with `name = \"{name}\"`, on the command \
                     line --vary)"
                )
            } else if let Some(o) = model.outputs.iter().find(|o| &o.name == name) {
                format!(
                    " (it is {} of the model, set by the states through the equations)",
                    match o.kind {
                        VariableKind::Effort => "an effort",
                        VariableKind::Flow => "a flow",
                        VariableKind::Displacement => "a displacement",
                        VariableKind::Momentum => "a momentum",
                    }
                )
            } else {
                did_you_mean(&suggest(name, states()))
            };
            Err(StudyErrorKind::NotAState {
                name: name.clone(),
                hint,
                known: list(states().collect()),
            })
        }
    }
}

/// The axis's values in SI, checked.
fn spread(
    axis: &Axis,
    label: &str,
    dimension: Option<Dimension>,
    sampled: bool,
) -> Result<Spread, StudyError> {
    let name = axis.target.value.name();
    let at = &axis.target.location;
    let value =
        |v: &Value, part: &str| check_value(v, &format!("{label}, {part}"), name, dimension);
    match (&axis.values, sampled) {
        (AxisValues::Bounds(_), false) => Err(StudyError::invalid(
            at,
            label,
            "bounds = { from, to } are for a sampled study: add a [sample] table (on the \
             command line --sample), or give values, linspace or logspace",
        )),
        (AxisValues::List(_) | AxisValues::Linspace(_) | AxisValues::Logspace(_), true) => {
            Err(StudyError::invalid(
                at,
                label,
                format!(
                    "a sampled study draws each axis between bounds: write `bounds = {{ from, \
                     to }}` instead of `{}` (on the command line NAME=FROM..TO, without :N)",
                    axis.values.kind()
                ),
            ))
        }
        (AxisValues::List(list), false) => {
            if list.is_empty() {
                return Err(StudyError::new(at, label, StudyErrorKind::Empty));
            }
            let values = list
                .iter()
                .enumerate()
                .map(|(i, v)| value(v, &format!("value {}", i + 1)))
                .collect::<Result<Vec<_>, _>>()?;
            Ok(Spread::List(values))
        }
        (AxisValues::Linspace(steps) | AxisValues::Logspace(steps), false) => {
            let log = matches!(axis.values, AxisValues::Logspace(_));
            let key = axis.values.kind();
            let from = value(&steps.from, &format!("{key}.from"))?;
            let to = value(&steps.to, &format!("{key}.to"))?;
            range(label, &steps.from, &steps.to, log)?;
            let n = usize::try_from(steps.n.value)
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| {
                    StudyError::new(
                        &steps.n.location,
                        label,
                        StudyErrorKind::Count { n: steps.n.value },
                    )
                })?;
            Ok(if log {
                Spread::Logspace { from, to, n }
            } else {
                Spread::Linspace { from, to, n }
            })
        }
        (AxisValues::Bounds(bounds), true) => {
            let from = value(&bounds.from, "bounds.from")?;
            let to = value(&bounds.to, "bounds.to")?;
            range(label, &bounds.from, &bounds.to, bounds.log)?;
            Ok(Spread::Bounds {
                from,
                to,
                log: bounds.log,
            })
        }
    }
}

/// `from ≤ to`, and positive for a logarithmic scale.
fn range(label: &str, from: &Value, to: &Value, log: bool) -> Result<(), StudyError> {
    if from.si > to.si {
        return Err(StudyError::new(
            &from.location,
            label,
            StudyErrorKind::Reversed {
                from: from.text.clone(),
                to: to.text.clone(),
            },
        ));
    }
    if log && from.si <= 0.0 {
        return Err(StudyError::new(
            &from.location,
            label,
            StudyErrorKind::LogNonPositive {
                from: from.text.clone(),
                to: to.text.clone(),
            },
        ));
    }
    Ok(())
}
