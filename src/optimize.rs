//! One optimisation (Dransfield Ch. 9): a checked [`OptimizationStudy`] on one compiled
//! [`Simulator`] through [`design::optimize::optimize_response`], and what the CLI writes of
//! it: the history CSV (every evaluated point, its criterion and constraint values, accepted
//! or rejected and why), the best point as a parameter file (`docs/parameter-file.md`, read
//! back by [`read_parameter_file`] for `simulate --params`), and the Fig. 9.5d/e plot (desired
//! response, optimum, and the responses at the corners of the explicit bounds).
//!
//! The facade holds this, not `design`, because it writes outputs and knows the model's path.

use design::optimize::{
    ComplexOutcome, HistoryEntry, OptimizeError, Rejection, Stage, Termination, optimize_response,
};
use design::{OptimizationStudy, SimulateError, Simulation, Simulator, SimulatorConfig};
use std::collections::{BTreeMap, HashMap};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Told of every trial simulation that ran (for a progress line); libraries never print.
pub trait OptimizeObserver: Sync {
    /// `count` trial simulations have run so far.
    fn evaluated(&self, count: usize);
}

/// An observer that ignores everything.
pub struct Unobserved;

impl OptimizeObserver for Unobserved {
    fn evaluated(&self, _count: usize) {}
}

/// What an optimisation gives.
#[derive(Debug, Clone)]
pub struct OptimizeReport {
    /// How the search ended, the best point and the final complex.
    pub outcome: ComplexOutcome,
    /// Every evaluation, in order.
    pub history: Vec<HistoryEntry>,
    /// The history as CSV, one row per evaluation, units in the header.
    pub history_csv: String,
    /// The best point as a parameter file.
    pub parameter_file: String,
    /// The desired response, the optimum and the bounds' corners, as SVG.
    pub plot: String,
}

/// Why an optimisation could not run or report.
#[derive(Debug, thiserror::Error)]
pub enum OptimizeFailure {
    /// The model does not compile.
    #[error("{0}")]
    Compile(SimulateError),
    /// The search refused its input (an infeasible start names its constraint) or the
    /// objective does not fit the model.
    #[error("{0}")]
    Search(OptimizeError),
    /// The plot could not be drawn.
    #[error("cannot draw the plot: {0}")]
    Plot(report::PlotError),
}

/// Optimise `study` on the state model of `derived`, compiled once with `simulator`.
///
/// # Errors
/// [`OptimizeFailure`]: the model does not compile, the search refuses its input (an
/// infeasible or failing start point, an unknown output), or the plot cannot be drawn.
pub fn optimize(
    derived: &crate::Derived,
    study: &OptimizationStudy,
    simulator: &SimulatorConfig,
    observer: &dyn OptimizeObserver,
) -> Result<OptimizeReport, OptimizeFailure> {
    let sim = Simulator::new(&derived.state, simulator).map_err(OptimizeFailure::Compile)?;
    let (outcome, history, values) = search(&sim, study, observer)?;
    let history_csv = history_csv(study, &history, &values);
    let parameter_file = parameter_file(study, &outcome);
    let plot = plot(&sim, study, &outcome)?;
    Ok(OptimizeReport {
        outcome,
        history,
        history_csv,
        parameter_file,
        plot,
    })
}

/// The constraint values of each evaluated point, by the point's bits.
type ConstraintValues = HashMap<Vec<u64>, Vec<Result<f64, String>>>;

fn bits(point: &[f64]) -> Vec<u64> {
    point.iter().map(|v| v.to_bits()).collect()
}

/// The search, with the constraint values of every simulated point recorded on the side: the
/// implicit constraint is the one hook `optimize_response` calls per trial with its
/// simulation, so it also counts the trials for the observer.
fn search(
    sim: &Simulator,
    study: &OptimizationStudy,
    observer: &dyn OptimizeObserver,
) -> Result<(ComplexOutcome, Vec<HistoryEntry>, ConstraintValues), OptimizeFailure> {
    let recorded = Mutex::new(ConstraintValues::new());
    let count = AtomicUsize::new(0);
    let constraint = |point: &[f64], run: &Simulation| -> Option<String> {
        let values = study.constraint_values(point, run);
        let violated = study
            .constraints
            .iter()
            .zip(&values)
            .find(|(c, v)| !v.as_ref().is_ok_and(|v| c.holds(*v)))
            .map(|(c, _)| c.text.clone());
        if let Ok(mut map) = recorded.lock() {
            map.insert(bits(point), values);
        }
        observer.evaluated(count.fetch_add(1, Ordering::Relaxed) + 1);
        violated
    };
    let (outcome, history) = optimize_response(
        sim,
        &study.run,
        &study.parameters,
        &study.start,
        &study.objective,
        Some(&constraint),
        &study.method,
    )
    .map_err(OptimizeFailure::Search)?;
    let values = recorded.into_inner().unwrap_or_default();
    Ok((outcome, history, values))
}

/// The criterion's unit for an output in `unit` (`m/s` → ItAE in `m/s·s^2`).
pub fn criterion_unit(criterion: design::Criterion, unit: &str) -> String {
    let u = if unit.is_empty() { "1" } else { unit };
    match criterion {
        design::Criterion::Iae => format!("{u}·s"),
        design::Criterion::Itae => format!("{u}·s^2"),
        design::Criterion::Itse => format!("({u})^2·s^2"),
        design::Criterion::Istse => format!("({u})^2·s^3"),
        _ => format!("({u})^2·s"),
    }
}

/// A CSV cell: quoted when it holds a comma, a quote or a line break.
fn cell(text: &str) -> String {
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The history: one row per evaluation in the order told.
fn history_csv(
    study: &OptimizationStudy,
    history: &[HistoryEntry],
    values: &ConstraintValues,
) -> String {
    let criterion = study.objective.criterion;
    let mut header = vec![
        "evaluation".to_string(),
        "stage".into(),
        "slot".into(),
        "alpha".into(),
    ];
    header.push("moves".into());
    header.push("relocated".into());
    for (p, unit) in study.parameters.iter().zip(&study.units) {
        header.push(format!("{} [{unit}]", p.name));
    }
    header.push(format!(
        "{criterion}({}) [{}]",
        study.objective.output,
        criterion_unit(criterion, &study.output_unit)
    ));
    for c in &study.constraints {
        header.push(match &c.unit {
            Some(unit) => format!("{} [{unit}]", c.text),
            None => format!("{} [SI]", c.text),
        });
    }
    for h in ["feasible", "accepted", "why"] {
        header.push(h.into());
    }
    let mut out = header.iter().map(|h| cell(h)).collect::<Vec<_>>().join(",");
    out.push('\n');
    for e in history {
        let mut row = vec![
            e.index.to_string(),
            match e.stage {
                Stage::Start => "start",
                Stage::Initial => "initial",
                Stage::ReflectWorst => "reflect worst",
                Stage::ReflectSecondWorst => "reflect second worst",
                Stage::Reflect => "reflect",
                Stage::Retract => "retract",
                Stage::Expand => "expand",
                Stage::ContractOutside => "contract outside",
                Stage::ContractInside => "contract inside",
                Stage::Shrink => "shrink",
                Stage::Scan => "scan",
                Stage::Section => "section",
            }
            .to_string(),
            e.slot.to_string(),
            e.alpha.map(|a| a.to_string()).unwrap_or_default(),
            e.moves.to_string(),
            e.relocated.to_string(),
        ];
        row.extend(e.point.iter().map(|v| format!("{v:e}")));
        row.push(e.value.map(|v| format!("{v:e}")).unwrap_or_default());
        let constraint_values = values.get(&bits(&e.point));
        for i in 0..study.constraints.len() {
            row.push(match constraint_values.and_then(|v| v.get(i)) {
                Some(Ok(v)) => format!("{v:e}"),
                _ => String::new(),
            });
        }
        row.push(e.feasible.to_string());
        row.push(e.accepted.to_string());
        let why = match (&e.failure, &e.rejection) {
            (Some(failure), _) => format!("simulation failed: {failure}"),
            (None, Some(Rejection::Infeasible { constraint })) => format!(
                "infeasible: {}",
                constraint.as_deref().unwrap_or("an implicit constraint")
            ),
            (None, Some(Rejection::Repeater)) => "repeater: again the worst point".into(),
            (None, Some(Rejection::Superseded)) => "superseded: evaluated and not used".into(),
            (None, None) => String::new(),
        };
        row.push(why);
        out.push_str(&row.iter().map(|c| cell(c)).collect::<Vec<_>>().join(","));
        out.push('\n');
    }
    out
}

/// A quantity text for a parameter file: the value in SI (shortest round-trip digits) and its
/// SI unit (none for a pure number).
fn quantity(value: f64, unit: &str) -> String {
    if unit == "1" || unit.is_empty() {
        format!("{value:e}")
    } else {
        format!("{value:e} {unit}")
    }
}

fn termination(t: Termination) -> &'static str {
    match t {
        Termination::Converged => "converged",
        Termination::ProgramFailed => "program failed",
        Termination::EvaluationLimit => "evaluation limit",
    }
}

/// The best point as a parameter file (`docs/parameter-file.md`).
fn parameter_file(study: &OptimizationStudy, outcome: &ComplexOutcome) -> String {
    let criterion = study.objective.criterion;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# hydrobond parameter file: the best point of {}",
        study.source.display()
    );
    let _ = writeln!(
        out,
        "# {criterion}({}) = {:e} {} over [0, {} s]; {} after {} evaluations, {} reflections",
        study.objective.output,
        outcome.best_value,
        criterion_unit(criterion, &study.output_unit),
        study.objective.ts,
        termination(outcome.termination),
        outcome.evaluations,
        outcome.reflections
    );
    let _ = writeln!(
        out,
        "# model: {} (hydrobond simulate MODEL --params THIS_FILE)",
        study.model.display()
    );
    for ((p, unit), v) in study.parameters.iter().zip(&study.units).zip(&outcome.best) {
        let _ = writeln!(out, "{} = \"{}\"", p.name, quantity(*v, unit));
    }
    out
}

/// Why a parameter file is unusable: file, line and parameter.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {message}")]
pub struct ParameterFileError {
    /// The file.
    pub file: String,
    /// The 1-based line (1 when not known).
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// Read a parameter file's `text` (from `path`, for messages): `NAME = "VALUE UNIT"` lines,
/// each a user parameter of `derived`'s model with a value in its dimension (a bare number or
/// a number without a unit is SI). Gives the values in SI by name.
///
/// # Errors
/// [`ParameterFileError`] naming the line: not TOML, a value that is not a quantity, a name
/// that is no parameter of the model, a unit of another dimension.
pub fn read_parameter_file(
    path: &Path,
    text: &str,
    derived: &crate::Derived,
) -> Result<BTreeMap<String, f64>, ParameterFileError> {
    let file = path.display().to_string();
    let line_of = |offset: usize| text[..offset.min(text.len())].matches('\n').count() + 1;
    let table: BTreeMap<toml::Spanned<String>, toml::Spanned<toml::Value>> =
        toml::from_str(text).map_err(|e| ParameterFileError {
            file: file.clone(),
            line: e.span().map_or(1, |s| line_of(s.start)),
            message: format!("not a parameter file: {}", e.message().trim()),
        })?;
    let parameters = &derived.equations.parameters;
    let mut out = BTreeMap::new();
    for (name, value) in &table {
        let error = |message: String| ParameterFileError {
            file: file.clone(),
            line: line_of(name.span().start),
            message: format!("`{}`: {message}", name.get_ref()),
        };
        let Some(parameter) = parameters.iter().find(|p| &p.name == name.get_ref()) else {
            let known: Vec<&str> = parameters.iter().map(|p| p.name.as_str()).collect();
            return Err(error(format!(
                "no parameter of that name in the model{} (parameters: {})",
                expr::suggest::did_you_mean(&expr::suggest::suggest(
                    name.get_ref(),
                    known.iter().copied()
                )),
                known.join(", ")
            )));
        };
        let si = match value.get_ref() {
            toml::Value::Float(v) => *v,
            #[allow(clippy::cast_precision_loss)]
            toml::Value::Integer(v) => *v as f64,
            toml::Value::String(s) => {
                let q = expr::units::parse_quantity(s)
                    .map_err(|e| error(format!("`{s}` is not a quantity: {e}")))?;
                let (si, dim) = q.si();
                if !q.unit_span.is_empty() && dim != parameter.dimension {
                    return Err(error(format!(
                        "`{s}` is in {dim}, but the parameter is in {}",
                        if parameter.dimension.is_dimensionless() {
                            "1 (a pure number)".to_string()
                        } else {
                            parameter.dimension.to_string()
                        }
                    )));
                }
                si
            }
            _ => {
                return Err(error(
                    "a value is a quantity string (\"1.5e-5 m^3\") or a number in SI".into(),
                ));
            }
        };
        if !si.is_finite() {
            return Err(error(format!("{si} is not a finite number")));
        }
        out.insert(name.get_ref().clone(), si);
    }
    Ok(out)
}

/// The Fig. 9.5d/e view: the desired response, the optimum (best point) and the responses at
/// the corners of the explicit bounds (up to 3 parameters: 8 corners).
fn plot(
    sim: &Simulator,
    study: &OptimizationStudy,
    outcome: &ComplexOutcome,
) -> Result<String, OptimizeFailure> {
    let output = &study.objective.output;
    let best = sim.run(&study.run_at(&outcome.best)).map_err(|e| {
        OptimizeFailure::Search(OptimizeError::Objective(format!("the best point: {e}")))
    })?;
    let times = best.times.clone();
    let mut curves: Vec<(String, Vec<f64>)> = Vec::new();
    let desired = &study.objective.desired;
    if let design::DesiredResponse::Envelope { .. } = desired {
        curves.push((
            "desired, lower edge".into(),
            times.iter().map(|&t| desired.bounds(t).0).collect(),
        ));
        curves.push((
            "desired, upper edge".into(),
            times.iter().map(|&t| desired.bounds(t).1).collect(),
        ));
    } else {
        curves.push((
            "desired".into(),
            times.iter().map(|&t| desired.bounds(t).0).collect(),
        ));
    }
    let label = |point: &[f64]| {
        study
            .parameters
            .iter()
            .zip(point)
            .map(|(p, v)| format!("{} = {v:.4e}", p.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    curves.push((
        format!("optimum: {}", label(&outcome.best)),
        best.column(output).unwrap_or_default(),
    ));
    let n = study.parameters.len();
    if n <= 3 {
        for corner in 0..(1usize << n) {
            let point: Vec<f64> = study
                .parameters
                .iter()
                .enumerate()
                .map(|(j, p)| {
                    if corner >> j & 1 == 0 {
                        p.bounds.0
                    } else {
                        p.bounds.1
                    }
                })
                .collect();
            // A corner that fails to simulate is left out of the plot: the search never needs it.
            if let Ok(run) = sim.run(&study.run_at(&point))
                && let Some(values) = run.column(output)
            {
                curves.push((format!("corner: {}", label(&point)), values));
            }
        }
    }
    let curves: Vec<report::Curve<'_>> = curves
        .iter()
        .map(|(label, values)| report::Curve { label, values })
        .collect();
    let title = format!(
        "{}: {} of {output}, desired vs optimum and the bounds' corners",
        study
            .source
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        study.objective.criterion
    );
    let variable = report::Series {
        name: output,
        unit: &study.output_unit,
        values: &[],
    };
    report::overlay_svg(&title, variable, &times, &curves).map_err(OptimizeFailure::Plot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantities_written_to_a_parameter_file_read_back_exactly() {
        for (value, unit) in [
            (1.234_567_890_123_4e-5, "m^3"),
            (0.024_31, "1"),
            (1.57e3, "N·s·m^-1"),
            (14e6, "Pa"),
        ] {
            let text = quantity(value, unit);
            let (si, _) = expr::units::parse_quantity(&text).expect("parses").si();
            assert_eq!(si.to_bits(), value.to_bits(), "{text}");
        }
    }

    #[test]
    fn cells_with_commas_are_quoted() {
        assert_eq!(cell("a,b"), "\"a,b\"");
        assert_eq!(cell("say \"x\""), "\"say \"\"x\"\"\"");
        assert_eq!(cell("plain"), "plain");
    }
}
