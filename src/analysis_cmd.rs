//! `hydrobond steady`, `linearize` and `bode`: the operating point, the linear model with its
//! modes, and the frequency response (the `analysis` crate), printed or as JSON, and the Bode
//! plot (`report::bode_svg`).

use crate::{Failure, Target, derive, overrides, print, seconds};
use hydrobond::analysis::{self, Analysis, AnalysisConfig, AnalysisError, OperatingPoint};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What every analysis verb takes: the model, parameters, held inputs and the back end.
#[derive(clap::Args)]
pub(crate) struct ModelArgs {
    /// The model file (.hbm text, or its JSON equivalent).
    model: PathBuf,
    /// Override a parameter: `name=value`, the value with a unit or in SI (`B=1035 MPa`).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// Hold an input at a value: `name=value`, with a unit or in SI (`Xv=1 mm`).
    #[arg(long = "hold", value_name = "NAME=VALUE")]
    holds: Vec<String>,
    /// Start the steady-state iteration (or a simulation) from this state value:
    /// `name=value` (`Pa=7 MPa`).
    #[arg(long = "init", value_name = "NAME=VALUE")]
    inits: Vec<String>,
    /// Use the reference interpreter instead of the JIT.
    #[arg(long)]
    interpreter: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The options of `hydrobond steady`.
#[derive(clap::Args)]
pub(crate) struct SteadyArgs {
    #[command(flatten)]
    common: ModelArgs,
    /// Read the inputs at this time, with a unit or in seconds (default: the model's last
    /// input corner, after which steps and ramps hold their final values; 0 if none).
    #[arg(long = "at-time")]
    at_time: Option<String>,
    /// Hold an input at a value: `name=value` (the same as --hold).
    #[arg(long = "input", value_name = "NAME=VALUE")]
    inputs: Vec<String>,
}

/// The options of `hydrobond linearize`.
#[derive(clap::Args)]
pub(crate) struct LinearizeArgs {
    #[command(flatten)]
    common: ModelArgs,
    /// Linearise at the steady state (`steady`, the default).
    #[arg(long, value_name = "steady", conflicts_with = "at_time")]
    at: Option<String>,
    /// Linearise at the state a simulation from the initial state reaches at this time,
    /// inputs read at that time.
    #[arg(long = "at-time")]
    at_time: Option<String>,
    /// The inputs u, comma-separated (default: every input).
    #[arg(long, value_delimiter = ',')]
    inputs: Vec<String>,
    /// The outputs y, comma-separated: variables, states or inputs (default: the states).
    #[arg(long, value_delimiter = ',')]
    outputs: Vec<String>,
}

/// The options of `hydrobond bode`.
#[derive(clap::Args)]
pub(crate) struct BodeArgs {
    #[command(flatten)]
    common: ModelArgs,
    /// The input the sine is applied to.
    #[arg(long)]
    input: String,
    /// The output whose response is plotted.
    #[arg(long)]
    output: String,
    /// The lowest frequency, in Hz (`0.1Hz`, `0.1`).
    #[arg(long, default_value = "0.1 Hz")]
    from: String,
    /// The highest frequency, in Hz (`1kHz`).
    #[arg(long, default_value = "1 kHz")]
    to: String,
    /// Number of frequencies, log-spaced.
    #[arg(long, default_value_t = 200)]
    points: usize,
    /// Write the Bode plot (SVG) here.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// Read the inputs of the operating point at this time (default: the last input corner).
    #[arg(long = "at-time")]
    at_time: Option<String>,
    /// Also run the small-signal check: the nonlinear model simulated with a sine of 0.5 % of
    /// the input's value at three frequencies, against the linear prediction.
    #[arg(long)]
    check: bool,
}

/// An analysis error as a failure: bad names and numbers are usage errors (2), a model
/// without a steady state or a failing simulation a modelling error (1).
fn failure(path: &Path, error: AnalysisError) -> Failure {
    match error {
        AnalysisError::UnknownName { .. } | AnalysisError::BadValue { .. } => {
            Failure::Io(error.to_string())
        }
        _ => Failure::Model(format!("{}: {error}", path.display())),
    }
}

/// `NAME=VALUE` holds of inputs, checked against the input's dimension when the value has a
/// unit.
fn holds(
    derived: &hydrobond::Derived,
    texts: &[String],
) -> Result<std::collections::BTreeMap<String, f64>, Failure> {
    let mut out = std::collections::BTreeMap::new();
    for text in texts {
        let usage = |why: String| Failure::Io(format!("--input {text}: {why}"));
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| usage("write NAME=VALUE, e.g. Xv=1 mm".to_string()))?;
        let name = name.trim();
        let q = hydrobond::expr::units::parse_quantity(value.trim())
            .map_err(|e| usage(e.to_string()))?;
        let (si, dim) = q.si();
        if let Some(&expected) = derived.equations.input_dimensions.get(name)
            && !q.unit_span.is_empty()
            && dim != expected
        {
            return Err(usage(format!(
                "`{name}` is {expected}, but the value is {dim}"
            )));
        }
        out.insert(name.to_string(), si);
    }
    Ok(out)
}

/// A frequency in Hz: a number, or a quantity in a unit of frequency (`Hz`, `kHz`).
fn hertz(option: &str, text: &str) -> Result<f64, Failure> {
    let usage = |why: String| Failure::Io(format!("--{option} {text}: {why}"));
    if text.contains("rad") || text.contains("rpm") {
        return Err(usage(
            "give the frequency in Hz (`10 Hz`), not as an angular speed".into(),
        ));
    }
    let q =
        hydrobond::expr::units::parse_quantity(text.trim()).map_err(|e| usage(e.to_string()))?;
    let (value, dim) = q.si();
    let per_second =
        hydrobond::expr::units::Dimension::DIMENSIONLESS / hydrobond::expr::units::Dimension::TIME;
    if !dim.is_dimensionless() && dim != per_second {
        return Err(usage(format!("a frequency is needed, not {dim}")));
    }
    Ok(value)
}

struct Prepared {
    derived: hydrobond::Derived,
    analysis: Analysis,
}

fn prepare(
    common: &ModelArgs,
    at_time: Option<&str>,
    extra_holds: &[String],
) -> Result<Prepared, Failure> {
    let derived = derive(&common.model)?;
    let mut all_holds = common.holds.clone();
    all_holds.extend_from_slice(extra_holds);
    let config = AnalysisConfig {
        parameters: overrides(&derived, Target::Parameter, &common.params)?,
        inputs: holds(&derived, &all_holds)?,
        initial: overrides(&derived, Target::InitialValue, &common.inits)?,
        at_time: at_time.map(|t| seconds("at-time", t)).transpose()?,
        input_dimensions: derived.equations.input_dimensions.clone(),
        backend: if common.interpreter {
            hydrobond::codegen::Backend::Interpreter
        } else {
            hydrobond::codegen::Backend::Jit
        },
        steady: analysis::SteadyConfig::default(),
    };
    let analysis = Analysis::new(&derived.state, &config).map_err(|e| failure(&common.model, e))?;
    Ok(Prepared { derived, analysis })
}

fn json<T: serde::Serialize>(value: &T) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| Failure::Io(format!("cannot serialise the result: {e}")))?;
    print(&format!("{text}\n"))
}

/// `hydrobond steady`.
pub(crate) fn steady(args: &SteadyArgs) -> Result<(), Failure> {
    let prepared = prepare(&args.common, args.at_time.as_deref(), &args.inputs)?;
    let point = (prepared.analysis.steady()).map_err(|e| failure(&args.common.model, e))?;
    if args.common.json {
        return json(&point);
    }
    print(&point_text(&args.common.model, &prepared.derived, &point))
}

/// A time for reading: nine decimals at most, trailing zeros dropped (`0.06`, not
/// `0.060000000000000005`).
fn time_text(t: f64) -> String {
    let text = format!("{t:.9}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text.is_empty() || text == "-" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

fn method_text(point: &OperatingPoint) -> String {
    match point.method {
        analysis::Method::Newton => format!("Newton, {} iterations", point.iterations),
        analysis::Method::DampedNewton => format!("damped Newton, {} iterations", point.iterations),
        analysis::Method::PseudoTransient => format!(
            "pseudo-transient continuation then Newton, {} iterations",
            point.iterations
        ),
        analysis::Method::Simulation => "simulated from the initial state".to_string(),
    }
}

fn point_text(path: &Path, derived: &hydrobond::Derived, point: &OperatingPoint) -> String {
    let mut out = String::new();
    let what = if point.method == analysis::Method::Simulation {
        "state"
    } else {
        "steady state"
    };
    let _ = writeln!(
        out,
        "{what} of {} at t = {} s, inputs at their values then ({})",
        path.display(),
        time_text(point.time),
        method_text(point)
    );
    let width = (point.states.iter().map(|q| q.name.chars().count()))
        .chain(point.variables.iter().map(|v| v.name.chars().count()))
        .chain(point.inputs.iter().map(|q| q.name.chars().count()))
        .max()
        .unwrap_or(0);
    if !point.inputs.is_empty() {
        let _ = writeln!(out, "inputs:");
        for q in &point.inputs {
            let _ = writeln!(out, "  {:<width$} = {:>14.6e} {}", q.name, q.value, q.unit);
        }
    }
    let _ = writeln!(out, "states (dx/dt at the point):");
    for (q, r) in point.states.iter().zip(&point.residuals) {
        let _ = writeln!(
            out,
            "  {:<width$} = {:>14.6e} {:<10} (d/dt = {:.3e} {})",
            q.name, q.value, q.unit, r.value, r.unit
        );
    }
    let _ = writeln!(out, "variables:");
    for v in &point.variables {
        let kind = match v.kind {
            hydrobond::algebra::VariableKind::Effort => "effort",
            hydrobond::algebra::VariableKind::Flow => "flow",
            hydrobond::algebra::VariableKind::Displacement => "displacement",
            hydrobond::algebra::VariableKind::Momentum => "momentum",
        };
        let element = derived
            .state
            .states
            .iter()
            .find(|s| s.name == v.name)
            .map(|s| format!(" (state of {})", s.element))
            .unwrap_or_default();
        let _ = writeln!(
            out,
            "  {:<width$} = {:>14.6e} {:<10} {kind}{element}",
            v.name, v.value, v.unit
        );
    }
    out
}

/// `hydrobond linearize`.
pub(crate) fn linearize(args: &LinearizeArgs) -> Result<(), Failure> {
    if let Some(at) = &args.at
        && at != "steady"
    {
        return Err(Failure::Io(format!(
            "--at {at}: write `--at steady` or `--at-time T`"
        )));
    }
    let path = &args.common.model;
    let prepared = prepare(&args.common, args.at_time.as_deref(), &[])?;
    let analysis = &prepared.analysis;
    let point = match args.at_time {
        Some(_) => analysis.simulate_to(),
        None => analysis.steady(),
    }
    .map_err(|e| failure(path, e))?;
    let linear =
        (analysis.linearize(&point, &args.inputs, &args.outputs)).map_err(|e| failure(path, e))?;
    let modes = linear.modes().map_err(|e| failure(path, e))?;
    if args.common.json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            point: &'a OperatingPoint,
            linear: &'a analysis::LinearModel,
            modes: &'a analysis::Modes,
        }
        return json(&Out {
            point: &point,
            linear: &linear,
            modes: &modes,
        });
    }
    let mut out = point_text(path, &prepared.derived, &point);
    let _ = writeln!(out, "\n{linear}\n{modes}");
    print(&out)
}

/// `hydrobond bode`.
pub(crate) fn bode(args: &BodeArgs) -> Result<(), Failure> {
    let path = &args.common.model;
    // The plot may not replace the model (symlinks followed); checked before any work, and
    // written whole through a temporary file, as every verb writes (`hydrobond::output`).
    let mut files = hydrobond::output::Outputs::new();
    files.input(path);
    let plot_target = (args.plot.as_deref())
        .map(|p| files.output(p, None))
        .transpose()
        .map_err(|e| Failure::Io(e.to_string()))?;
    let (from, to) = (hertz("from", &args.from)?, hertz("to", &args.to)?);
    let frequencies =
        analysis::log_frequencies(from, to, args.points).map_err(|e| failure(path, e))?;
    let prepared = prepare(&args.common, args.at_time.as_deref(), &[])?;
    let analysis = &prepared.analysis;
    let point = analysis.steady().map_err(|e| failure(path, e))?;
    let inputs = [args.input.clone()];
    let outputs = [args.output.clone()];
    let linear = (analysis.linearize(&point, &inputs, &outputs)).map_err(|e| failure(path, e))?;
    let response = (linear.frequency_response(&args.input, &args.output, &frequencies))
        .map_err(|e| failure(path, e))?;
    let mut checks = Vec::new();
    if args.check {
        let u0 = point.value(&args.input).unwrap_or(0.0);
        let amplitude = if u0 == 0.0 { 1e-6 } else { 0.005 * u0.abs() };
        let (l0, l1) = (from.log10(), to.log10());
        for k in 1..=3 {
            let f = 10f64.powf(l0 + (l1 - l0) * f64::from(k) / 4.0);
            let check = (analysis.sine_check(
                &point,
                &linear,
                (&args.input, &args.output),
                (f, amplitude),
                10.0,
            ))
            .map_err(|e| failure(path, e))?;
            checks.push(check);
        }
    }
    let mut written = String::new();
    if let Some(plot) = &args.plot {
        let db: Vec<f64> = response.points.iter().map(|p| p.magnitude_db).collect();
        let phase: Vec<f64> = response.points.iter().map(|p| p.phase_deg).collect();
        let series = hydrobond::report::BodeSeries {
            input: &args.input,
            output: &args.output,
            unit: &response.unit,
            frequencies_hz: &frequencies,
            magnitude_db: &db,
            phase_deg: &phase,
        };
        let title = format!(
            "{}: {} → {} at the steady state (t = {} s)",
            path.file_stem()
                .map(|s| s.to_string_lossy())
                .unwrap_or_default(),
            args.input,
            args.output,
            time_text(point.time)
        );
        let svg = hydrobond::report::bode_svg(&title, &series)
            .map_err(|e| Failure::Io(format!("cannot draw the Bode plot: {e}")))?;
        if let Some(target) = &plot_target {
            hydrobond::output::write_whole(target, svg.as_bytes())
                .map_err(|e| Failure::Io(e.to_string()))?;
        }
        let _ = writeln!(written, "wrote {}", plot.display());
    }
    if args.common.json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            point: &'a OperatingPoint,
            response: &'a analysis::FrequencyResponse,
            check: &'a [analysis::SineCheck],
        }
        return json(&Out {
            point: &point,
            response: &response,
            check: &checks,
        });
    }
    let mut out = response.to_string();
    if !checks.is_empty() {
        let _ = writeln!(
            out,
            "small-signal check (nonlinear simulation, sine of {:.3e} on {}):",
            checks[0].amplitude, args.input
        );
        let _ = writeln!(
            out,
            "  {:>12}  {:>14}  {:>14}  {:>12}  {:>12}",
            "f [Hz]", "gain (sim)", "gain (linear)", "phase (sim)", "phase (lin)"
        );
        for c in &checks {
            let _ = writeln!(
                out,
                "  {:>12.4e}  {:>14.6e}  {:>14.6e}  {:>11.3}°  {:>11.3}°",
                c.frequency_hz,
                c.simulated_gain,
                c.linear_gain,
                c.simulated_phase_deg,
                c.linear_phase_deg
            );
        }
    }
    out.push_str(&written);
    print(&out)
}
