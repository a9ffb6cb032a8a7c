//! The `hydrobond` command line: verbs named after the steps of the book's design procedure.
//!
//! Exit codes: 0 the model is valid, 1 the model has modelling errors (syntax, names, units,
//! causal conflicts), 2 usage or IO errors. Every diagnostic line starts with `hydrobond: `.

mod analysis_cmd;
mod optimize_cmd;
mod usage;

use clap::{Parser, Subcommand};
use hydrobond::output::{OutputError, Outputs, PendingFile, write_whole};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hydrobond",
    version,
    about = "Design the dynamics of hydraulic control systems with power bond graphs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Assign causality (SCAP) and print the causality report.
    Check {
        /// The model file (.hbm text, or its JSON equivalent).
        model: PathBuf,
        /// Print the report as JSON (schema in docs/causality-json.md).
        #[arg(long)]
        json: bool,
    },
    /// Derive the equations: the book's set (one per power variable), or the reduced state model.
    Equations {
        /// The model file (.hbm text, or its JSON equivalent).
        model: PathBuf,
        /// Which form to print.
        #[arg(long, value_enum, default_value_t = Form::Book)]
        form: Form,
        /// Print the reduced state model as JSON (schema in docs/state-model-json.md).
        #[arg(long)]
        json: bool,
    },
    /// Simulate: compile the state model (Cranelift JIT) and integrate it; write CSV and a plot.
    Simulate(SimulateArgs),
    /// Sweep parameters or initial values: run a study's points on one compiled model in
    /// parallel and write a summary CSV (response metrics per point), trajectories and an
    /// overlay plot; `sweep merge` joins shard outputs.
    Sweep(SweepArgs),
    /// Optimise parameters (Ch. 9, Box's Complex method): a study's criterion of one output
    /// against a desired response; writes the history CSV, the best point as a parameter file
    /// and the desired-vs-optimum plot.
    Optimize(optimize_cmd::OptimizeArgs),
    /// Find the operating point f(x, u, p) = 0 (Newton, damped, pseudo-transient) and print
    /// the state and every variable with units.
    Steady(analysis_cmd::SteadyArgs),
    /// Linearise at the operating point: A, B, C, D (symbolic derivatives), eigenvalues with
    /// ωn, ζ, time constants and the states taking part.
    Linearize(analysis_cmd::LinearizeArgs),
    /// Frequency response of one output to one input from the linear model, as a table and a
    /// Bode plot (SVG); `--check` compares it with sine-input simulations.
    Bode(analysis_cmd::BodeArgs),
    /// Draw the bond graph as Graphviz DOT and as SVG, with half-arrows and causal strokes.
    Draw {
        /// The model file (.hbm text, or its JSON equivalent).
        model: PathBuf,
        /// The directory to write `<model>.dot` and `<model>.svg` into.
        #[arg(short = 'o', long = "out-dir", default_value = ".")]
        out_dir: PathBuf,
        /// Draw without causal strokes.
        #[arg(long)]
        no_causality: bool,
    },
}

/// The options of `hydrobond simulate`.
#[derive(clap::Args)]
struct SimulateArgs {
    /// The model file (.hbm text, or its JSON equivalent).
    model: PathBuf,
    /// The end time, with a unit or in seconds (`0.5`, `500 ms`).
    #[arg(long = "t-end", allow_hyphen_values = true)]
    t_end: String,
    /// The integration method.
    #[arg(long, value_enum, default_value_t = SolverChoice::Dopri5)]
    solver: SolverChoice,
    /// The fixed step of RK4, with a unit or in seconds (default: t_end/1000); only with
    /// `--solver rk4`.
    #[arg(long, allow_hyphen_values = true)]
    dt: Option<String>,
    /// Relative tolerance of the adaptive methods, in [1e-13, 0.1].
    #[arg(long, default_value_t = 1e-6, allow_hyphen_values = true)]
    rtol: f64,
    /// Absolute tolerance of the adaptive methods, in the states' SI units (at least 0).
    #[arg(long, default_value_t = 1e-9, allow_hyphen_values = true)]
    atol: f64,
    /// Override a parameter: `name=value`, the value with a unit or in SI (`B=1035 MPa`).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// Read parameters from a parameter file (docs/parameter-file.md, e.g. the best point of
    /// `hydrobond optimize`); `--param` overrides it.
    #[arg(long = "params", value_name = "FILE")]
    params_file: Option<PathBuf>,
    /// Set a state's initial value: `name=value`, the value with a unit or in SI
    /// (`Pa=7 MPa`); overrides the model's `init` for that state.
    #[arg(long = "init", value_name = "NAME=VALUE")]
    inits: Vec<String>,
    /// Number of output points from 0 to t_end.
    #[arg(long, default_value_t = 501)]
    points: usize,
    /// The most output points a run may have.
    #[arg(long, default_value_t = usage::DEFAULT_MAX_POINTS)]
    max_points: usize,
    /// The most memory a run's output (trajectory, CSV, plot) may take, in MiB, estimated
    /// before the run.
    #[arg(long, default_value_t = usage::DEFAULT_MAX_MEMORY_MIB)]
    max_memory: u64,
    /// Write the CSV here (without --out or --plot the CSV goes to stdout).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write an SVG plot of the chosen variables here.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// The variables to plot, comma-separated (default: the states).
    #[arg(long, value_delimiter = ',')]
    plot_vars: Vec<String>,
    /// Run the reference interpreter instead of the JIT.
    #[arg(long)]
    interpreter: bool,
}

/// The options of `hydrobond sweep`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    /// A study file (`.toml`, format in docs/study-format.md), or a model file with
    /// `--t-end` and `--vary`.
    #[arg(required = true)]
    study: Option<PathBuf>,
    /// With a model file: the end time, with a unit or in seconds.
    #[arg(long = "t-end")]
    t_end: Option<String>,
    /// With a model file: vary a parameter, `NAME=V1,V2,…` or `NAME=FROM..TO UNIT:N`
    /// (`log:` before FROM for logspace), e.g. `Kf=1..3 kN*s/m:11`.
    #[arg(long = "vary", value_name = "AXIS")]
    vary: Vec<String>,
    /// With a model file: vary a state's initial value, as `--vary`.
    #[arg(long = "vary-init", value_name = "AXIS")]
    vary_init: Vec<String>,
    /// With a model file: `grid` (Cartesian, first axis slowest) or `zip`.
    #[arg(long)]
    combine: Option<String>,
    /// With a model file: `random:N[:SEED]` or `latin-hypercube:N[:SEED]` within the axes'
    /// bounds (`NAME=FROM..TO UNIT`).
    #[arg(long)]
    sample: Option<String>,
    /// With a model file: an output of interest (repeatable); default: the states.
    #[arg(long = "output", value_name = "NAME")]
    outputs: Vec<String>,
    /// With a model file: the integration method.
    #[arg(long, value_enum)]
    solver: Option<SolverChoice>,
    /// With a model file: number of output points from 0 to t_end.
    #[arg(long)]
    points: Option<i64>,
    /// Write the summary CSV here (default: stdout).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write every point's trajectory to this CSV (long format: point, t, variables).
    #[arg(long)]
    trajectories: Option<PathBuf>,
    /// Also write every point's trajectory as its own CSV (`point-00042.csv`) into this
    /// directory (created if missing).
    #[arg(long = "trajectory-dir")]
    trajectory_dir: Option<PathBuf>,
    /// Write an overlay plot (SVG) of `--plot-var` for every point.
    #[arg(long)]
    plot: Option<PathBuf>,
    /// The variable of the overlay plot (default: the first output of interest).
    #[arg(long = "plot-var")]
    plot_var: Option<String>,
    /// Run only shard K of N (0 ≤ K < N): a contiguous slice of the points (docs/cluster.md).
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Overwrite existing output files.
    #[arg(long)]
    force: bool,
    /// Allow a study of more points than the limit (100 000 by default).
    #[arg(long)]
    yes: bool,
    /// Use the reference interpreter instead of the JIT.
    #[arg(long)]
    interpreter: bool,
}

#[derive(Subcommand)]
enum SweepAction {
    /// Join the summaries of shards 0/N … (N−1)/N into the file one run would have written.
    Merge {
        /// The merged summary to write.
        out: PathBuf,
        /// The shard summaries, in any order.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Overwrite an existing output file.
        #[arg(long)]
        force: bool,
    },
}

/// The integration methods.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum SolverChoice {
    /// Classical Runge–Kutta at a fixed step (the book's CSSL runs).
    Rk4,
    /// Adaptive Dormand–Prince 5(4), the default for non-stiff models.
    Dopri5,
    /// Adaptive Rosenbrock (Rodas4) with the compiled Jacobian, for stiff models.
    Stiff,
}

/// The forms `hydrobond equations` prints.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum Form {
    /// The book's equation set, one equation per power variable (like its Table 8.1).
    Book,
    /// The reduced state equations dx/dt = f(t, x, u, p).
    State,
    /// Both, in LaTeX.
    Latex,
}

/// How a command ended, mapped to the documented exit codes.
enum Failure {
    /// The model has modelling errors: exit 1.
    Model(String),
    /// Usage or IO: exit 2.
    Io(String),
}

fn main() -> ExitCode {
    let cli = match usage::parse::<Cli>() {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Check { model, json } => check(&model, json),
        Command::Equations { model, form, json } => equations(&model, form, json),
        Command::Simulate(args) => simulate(&args),
        Command::Sweep(args) => sweep(&args),
        Command::Optimize(args) => optimize_cmd::optimize(&args),
        Command::Steady(args) => analysis_cmd::steady(&args),
        Command::Linearize(args) => analysis_cmd::linearize(&args),
        Command::Bode(args) => analysis_cmd::bode(&args),
        Command::Draw {
            model,
            out_dir,
            no_causality,
        } => draw(&model, &out_dir, no_causality),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Model(message)) => {
            report_error(&message);
            ExitCode::from(1)
        }
        Err(Failure::Io(message)) => {
            report_error(&message);
            ExitCode::from(2)
        }
    }
}

fn report_error(message: &str) {
    let mut stderr = std::io::stderr().lock();
    for line in message.lines() {
        let _ = writeln!(stderr, "hydrobond: {line}");
    }
}

fn load(path: &Path) -> Result<hydrobond::Checked, Failure> {
    hydrobond::check_file(path).map_err(|error| match error {
        hydrobond::LoadError::Io { .. } => Failure::Io(error.to_string()),
        hydrobond::LoadError::Model(_) => Failure::Model(error.to_string()),
    })
}

/// Write to stdout; a closed pipe (`| head`) ends the program quietly.
fn print(text: &str) -> Result<(), Failure> {
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(Failure::Io(format!("cannot write to stdout: {e}"))),
    }
}

fn check(path: &Path, json: bool) -> Result<(), Failure> {
    let checked = load(path)?;
    let report = checked.causal.report();
    if json {
        let text = serde_json::to_string_pretty(report)
            .map_err(|e| Failure::Io(format!("cannot serialise the report: {e}")))?;
        print(&format!("{text}\n"))?;
    } else {
        print(&report.to_string())?;
        // Storage that shares one variable on a junction: say which elements to lump.
        for lumping in hydrobond::causality::lumping_suggestions(&checked.graph, report) {
            print(&format!("{lumping}\n"))?;
        }
    }
    if report.is_valid() {
        Ok(())
    } else {
        Err(Failure::Model(format!(
            "{}: the causality has conflicts; the model is not valid (see the report above)",
            path.display()
        )))
    }
}

fn equations(path: &Path, form: Form, json: bool) -> Result<(), Failure> {
    let derived = derive(path)?;
    if json {
        let text = serde_json::to_string_pretty(&derived.state.document())
            .map_err(|e| Failure::Io(format!("cannot serialise the state model: {e}")))?;
        return print(&format!("{text}\n"));
    }
    let text = match form {
        Form::Book => derived.equations.to_string(),
        Form::State => derived.state.to_string(),
        Form::Latex => format!(
            "{}\n{}",
            derived.equations.to_latex(),
            derived.state.to_latex()
        ),
    };
    print(&text)
}

fn derive(path: &Path) -> Result<hydrobond::Derived, Failure> {
    hydrobond::derive_file(path).map_err(|error| match &error {
        hydrobond::DeriveError::Load(hydrobond::LoadError::Io { .. }) => {
            Failure::Io(error.to_string())
        }
        _ => Failure::Model(error.to_string()),
    })
}

/// A time given on the command line, with a unit or in seconds.
fn seconds(option: &str, text: &str) -> Result<f64, Failure> {
    let usage = |why: String| Failure::Io(format!("--{option} {text}: {why}"));
    let q = hydrobond::expr::units::parse_quantity(text).map_err(|e| usage(e.to_string()))?;
    let (value, dim) = q.si();
    if !dim.is_dimensionless() && dim != hydrobond::expr::units::Dimension::TIME {
        return Err(usage(format!("a time is needed, not {dim}")));
    }
    Ok(value)
}

/// What a `NAME=VALUE` override sets.
#[derive(Clone, Copy)]
enum Target {
    Parameter,
    InitialValue,
}

/// `name=value` overrides of parameters or initial values, checked against the parameter's
/// or the state's dimension when the value has a unit.
fn overrides(
    derived: &hydrobond::Derived,
    target: Target,
    texts: &[String],
) -> Result<std::collections::BTreeMap<String, f64>, Failure> {
    let (option, example) = match target {
        Target::Parameter => ("--param", "B=1035 MPa"),
        Target::InitialValue => ("--init", "Pa=7 MPa"),
    };
    let dimensions = derived.equations.dimensions();
    let mut out = std::collections::BTreeMap::new();
    for text in texts {
        let usage = |why: String| Failure::Io(format!("{option} {text}: {why}"));
        let (name, value) = text
            .split_once('=')
            .ok_or_else(|| usage(format!("write NAME=VALUE, e.g. {example}")))?;
        let name = name.trim();
        let q = hydrobond::expr::units::parse_quantity(value.trim())
            .map_err(|e| usage(e.to_string()))?;
        let (si, dim) = q.si();
        let expected = match target {
            Target::Parameter => derived
                .equations
                .parameters
                .iter()
                .find(|p| p.name == name)
                .map(|p| p.dimension),
            Target::InitialValue => dimensions.get(name).copied(),
        };
        if let Some(expected) = expected
            && !q.unit_span.is_empty()
            && dim != expected
        {
            return Err(usage(format!(
                "`{name}` is {expected}, but the value is {dim}"
            )));
        }
        // A name that is no parameter or state is reported by the run, with its hint.
        let known = match target {
            Target::Parameter => true,
            Target::InitialValue => derived.state.states.iter().any(|s| s.name == name),
        };
        if let Some(expected) = expected
            && known
            && q.unit_span.is_empty()
            && !expected.is_dimensionless()
            && si != 0.0
        {
            return Err(Failure::Io(usage::plain_number(
                option,
                name,
                value.trim(),
                expected,
                &model_unit(derived, name, expected),
            )));
        }
        out.insert(name.to_string(), si);
    }
    Ok(out)
}

/// The unit the model writes `name` in (a parameter's own, else that of a parameter of the same
/// dimension), or the SI unit.
fn model_unit(
    derived: &hydrobond::Derived,
    name: &str,
    dimension: hydrobond::expr::units::Dimension,
) -> String {
    let parameters = &derived.equations.parameters;
    let own = parameters.iter().find(|p| p.name == name);
    let alike = || parameters.iter().find(|p| p.dimension == dimension);
    own.or_else(alike)
        .map(|p| p.unit.trim().to_string())
        .filter(|u| !u.is_empty())
        .unwrap_or_else(|| dimension.to_string())
}

fn simulate(args: &SimulateArgs) -> Result<(), Failure> {
    // Every option and output path is checked before the run, and nothing is written before
    // every output is complete in memory.
    let mut outputs = Outputs::new();
    outputs.input(&args.model);
    let out = args
        .out
        .as_deref()
        .map(|p| outputs.output(p, None))
        .transpose()
        .map_err(io)?;
    let plot_path = args
        .plot
        .as_deref()
        .map(|p| outputs.output(p, None))
        .transpose()
        .map_err(io)?;
    let t_end = seconds("t-end", &args.t_end)?;
    if !(t_end.is_finite() && t_end > 0.0) {
        return Err(Failure::Io(format!(
            "--t-end {}: the end time must be positive and finite",
            args.t_end
        )));
    }
    if args.dt.is_some() && args.solver != SolverChoice::Rk4 {
        return Err(Failure::Io(
            "--dt is the fixed step of --solver rk4; the adaptive methods choose their own \
             steps (bound them with --rtol and --atol): remove --dt or give --solver rk4"
                .into(),
        ));
    }
    let derived = derive(&args.model)?;
    let config = simulation_config(args, &derived, t_end)?;
    let sim = hydrobond::simulate(&derived, &config).map_err(|e| match e {
        hydrobond::SimulateError::UnknownParameter { .. }
        | hydrobond::SimulateError::NotAState { .. }
        | hydrobond::SimulateError::NotFinite { .. }
        | hydrobond::SimulateError::Config(_)
        | hydrobond::SimulateError::Solve(solve::SolveError::InvalidInput(_)) => {
            Failure::Io(e.to_string())
        }
        _ => Failure::Model(format!("{}: {e}", args.model.display())),
    })?;
    for warning in &sim.trajectory.warnings {
        report_error(&format!("warning: {warning}"));
    }
    let csv = sim.to_csv();
    let svg = match &plot_path {
        Some(_) => Some(plot(&derived, &sim, &args.plot_vars, &args.model)?),
        None => None,
    };
    let written = [
        (out, args.out.as_deref(), csv.as_str()),
        (
            plot_path,
            args.plot.as_deref(),
            svg.as_deref().unwrap_or_default(),
        ),
    ];
    let mut any = false;
    for (target, given, text) in written {
        if let (Some(target), Some(given)) = (target, given) {
            write_whole(&target, text.as_bytes()).map_err(io)?;
            print(&format!("wrote {}\n", given.display()))?;
            any = true;
        }
    }
    if !any {
        return print(&csv);
    }
    let s = &sim.trajectory.stats;
    // A fixed step rejects nothing: its only retaken steps are those landed on an event.
    let steps = match (args.solver, s.steps_rejected) {
        (SolverChoice::Rk4, 0) => format!("{} steps of dt", s.steps_accepted),
        (SolverChoice::Rk4, n) => format!(
            "{} steps of dt ({n} retaken to land on events)",
            s.steps_accepted
        ),
        (_, n) => format!("{} steps ({n} rejected)", s.steps_accepted),
    };
    print(&format!(
        "simulated {} s: {} output rows, {steps}, {} RHS calls, {} events, \
         {} stop times (input corners)\n",
        t_end,
        sim.times.len(),
        s.rhs_calls,
        sim.trajectory.events.len(),
        sim.trajectory.stops.len()
    ))
}

/// The run `simulate` makes: the solver, the size check before anything is allocated, the
/// overrides with their units, and the physical check of the overridden values.
fn simulation_config(
    args: &SimulateArgs,
    derived: &hydrobond::Derived,
    t_end: f64,
) -> Result<hydrobond::SimulationConfig, Failure> {
    let solver = match args.solver {
        SolverChoice::Rk4 => solve::Solver::Rk4 {
            dt: match &args.dt {
                Some(dt) => seconds("dt", dt)?,
                None => t_end / 1000.0,
            },
        },
        SolverChoice::Dopri5 => solve::Solver::Dopri5,
        SolverChoice::Stiff => solve::Solver::Stiff,
    };
    let plotted = if args.plot.is_none() {
        0
    } else if args.plot_vars.is_empty() {
        derived.state.states.len()
    } else {
        args.plot_vars.len()
    };
    let bytes = usage::output_bytes(
        args.points,
        derived.state.states.len(),
        derived.state.outputs.len() + derived.state.inputs.len(),
        plotted,
    );
    usage::check_output_size(args.points, bytes, args.max_points, args.max_memory)
        .map_err(Failure::Io)?;
    let config = hydrobond::SimulationConfig {
        t_end,
        points: args.points,
        solver,
        solve: solve::Config {
            rtol: solve::Tolerance::Scalar(args.rtol),
            atol: solve::Tolerance::Scalar(args.atol),
            ..solve::Config::default()
        },
        parameters: match &args.params_file {
            Some(file) => optimize_cmd::read_params(file, derived)?,
            None => std::collections::BTreeMap::new(),
        }
        .into_iter()
        .chain(overrides(derived, Target::Parameter, &args.params)?)
        .collect(),
        initial: overrides(derived, Target::InitialValue, &args.inits)?,
        backend: if args.interpreter {
            hydrobond::codegen::Backend::Interpreter
        } else {
            hydrobond::codegen::Backend::Jit
        },
        ..hydrobond::SimulationConfig::default()
    };
    if let Err(faults) = hydrobond::check_physical(&derived.checked.graph, &config.parameters) {
        let lines: Vec<String> = faults.iter().map(|f| format!("--param: {f}")).collect();
        return Err(Failure::Io(lines.join("\n")));
    }
    Ok(config)
}

/// An output path refused or not written: a usage or IO error (exit 2).
fn io(error: OutputError) -> Failure {
    Failure::Io(error.to_string())
}

/// The progress bar and Ctrl-C flag of a sweep.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    interrupted: std::sync::Arc<std::sync::atomic::AtomicBool>,
}

impl hydrobond::design::SweepObserver for Progress {
    fn started(&self, total: usize) {
        if let Some(bar) = &self.bar {
            bar.set_length(total as u64);
        }
    }
    fn point_done(&self, _index: usize, _succeeded: bool) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
    }
    fn cancelled(&self) -> bool {
        self.interrupted.load(std::sync::atomic::Ordering::Relaxed)
    }
}

fn sweep(args: &SweepArgs) -> Result<(), Failure> {
    if let Some(SweepAction::Merge { out, parts, force }) = &args.action {
        return merge(out, parts, *force);
    }
    let Some(path) = &args.study else {
        return Err(Failure::Io(
            "sweep: give a study file or a model file".into(),
        ));
    };
    let usage = |e: hydrobond::design::StudyError| Failure::Io(e.to_string());
    let is_study = path.extension().is_some_and(|e| e == "toml");
    let mut spec = if is_study {
        hydrobond::design::StudySpec::read(path).map_err(usage)?
    } else {
        let Some(t_end) = &args.t_end else {
            return Err(Failure::Io(format!(
                "sweep {}: a model file needs --t-end and --vary (or give a study file, .toml)",
                path.display()
            )));
        };
        let cli = hydrobond::design::CliStudy {
            model: path.clone(),
            t_end: t_end.clone(),
            points: args.points,
            solver: args.solver.map(|s| {
                match s {
                    SolverChoice::Rk4 => "rk4",
                    SolverChoice::Dopri5 => "dopri5",
                    SolverChoice::Stiff => "stiff",
                }
                .to_string()
            }),
            outputs: args.outputs.clone(),
            vary: args.vary.clone(),
            vary_init: args.vary_init.clone(),
            combine: args.combine.clone(),
            sample: args.sample.clone(),
            yes: args.yes,
            ..Default::default()
        };
        cli.to_spec().map_err(usage)?
    };
    if args.yes {
        spec.max_points = u64::MAX;
    }
    let derived = derive(&spec.model)?;
    let study = spec.resolve(&derived.state).map_err(usage)?;
    let shard = match &args.shard {
        None => None,
        Some(text) => {
            let parsed = text
                .split_once('/')
                .and_then(|(k, n)| Some((k.trim().parse().ok()?, n.trim().parse().ok()?)));
            match parsed {
                Some((k, n)) if k < n => Some((k, n)),
                _ => {
                    return Err(Failure::Io(format!(
                        "--shard {text}: write K/N with 0 ≤ K < N, e.g. --shard 3/8"
                    )));
                }
            }
        }
    };
    let mut outputs = Outputs::new();
    outputs.input(path);
    outputs.input(&spec.model);
    let mut target = |p: &Option<PathBuf>| {
        p.as_deref()
            .map(|p| outputs.output(p, Some(args.force)))
            .transpose()
            .map_err(io)
    };
    let (out_target, trajectories_target, plot_target) = (
        target(&args.out)?,
        target(&args.trajectories)?,
        target(&args.plot)?,
    );
    if let Some(dir) = &args.trajectory_dir {
        outputs.directory(dir, "point-").map_err(io)?;
        std::fs::create_dir_all(dir)
            .map_err(|e| Failure::Io(format!("cannot create `{}`: {e}", dir.display())))?;
        let taken = std::fs::read_dir(dir)
            .map_err(|e| Failure::Io(format!("cannot read `{}`: {e}", dir.display())))?
            .filter_map(Result::ok)
            .any(|e| e.file_name().to_string_lossy().starts_with("point-"));
        if taken && !args.force {
            return Err(Failure::Io(format!(
                "`{}` already holds point files; give --force to overwrite them",
                dir.display()
            )));
        }
    }
    let overlay = args.plot.as_ref().map(|_| {
        args.plot_var
            .clone()
            .or_else(|| study.outputs().first().cloned())
            .or_else(|| derived.state.states.first().map(|s| s.name.clone()))
            .unwrap_or_default()
    });
    let settings = hydrobond::sweep::SweepSettings {
        shard,
        options: hydrobond::design::SweepOptions {
            threads: args.threads,
            ..Default::default()
        },
        simulator: hydrobond::design::SimulatorConfig::with_backend(if args.interpreter {
            hydrobond::codegen::Backend::Interpreter
        } else {
            hydrobond::codegen::Backend::Jit
        }),
        trajectories: args.trajectories.is_some(),
        trajectory_dir: args.trajectory_dir.clone(),
        overlay,
    };
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    // Without the handler Ctrl-C kills the process: the finished points are written anyway.
    let _ = signal_hook::flag::register(signal_hook::consts::SIGINT, interrupted.clone());
    let show = !args.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let progress = Progress {
        bar: show.then(|| indicatif::ProgressBar::new(0)),
        interrupted,
    };
    // Written beside their targets and renamed over them only when the sweep is done.
    let create = |path: &Path| PendingFile::create(path).map_err(io);
    let mut summary_file = out_target.as_deref().map(create).transpose()?;
    let mut trajectory_file = trajectories_target.as_deref().map(create).transpose()?;
    let stdout = std::io::stdout();
    let mut stdout_lock = stdout.lock();
    let summary: &mut dyn Write = match summary_file.as_mut() {
        Some(f) => f,
        None => &mut stdout_lock,
    };
    let trajectories = trajectory_file.as_mut().map(|f| f as &mut dyn Write);
    let report = hydrobond::sweep::sweep(
        &derived,
        &study,
        &settings,
        summary,
        trajectories,
        &progress,
    )
    .map_err(|e| match e {
        hydrobond::sweep::SweepFailure::Compile(_) => {
            Failure::Model(format!("{}: {e}", spec.model.display()))
        }
        _ => Failure::Io(e.to_string()),
    })?;
    drop(stdout_lock);
    if let Some(bar) = &progress.bar {
        bar.finish_and_clear();
    }
    for file in [summary_file, trajectory_file].into_iter().flatten() {
        file.commit().map_err(io)?;
    }
    if let (Some(path), Some(svg)) = (&plot_target, &report.overlay) {
        write_whole(path, svg.as_bytes()).map_err(io)?;
    }
    let o = report.outcome;
    let not_run = report.range.len() - o.completed;
    let line = format!(
        "sweep: {} of {} points run ({}..{} of {}), {} failed{}",
        o.completed,
        report.range.len(),
        report.range.start,
        report.range.end,
        report.total,
        o.failed,
        if o.cancelled {
            format!(", interrupted: {not_run} not run")
        } else {
            String::new()
        }
    );
    if o.failed > 0 || o.cancelled {
        return Err(Failure::Model(line));
    }
    let mut stderr = std::io::stderr().lock();
    let _ = writeln!(stderr, "hydrobond: {line}");
    Ok(())
}

fn merge(out: &Path, parts: &[PathBuf], force: bool) -> Result<(), Failure> {
    let mut outputs = Outputs::new();
    for part in parts {
        outputs.input(part);
    }
    let target = outputs.output(out, Some(force)).map_err(io)?;
    let mut texts = Vec::with_capacity(parts.len());
    for part in parts {
        let text = std::fs::read_to_string(part)
            .map_err(|e| Failure::Io(format!("cannot read `{}`: {e}", part.display())))?;
        texts.push((part.display().to_string(), text));
    }
    let (merged, failed) =
        hydrobond::sweep::merge(&texts).map_err(|e| Failure::Io(e.to_string()))?;
    write_whole(&target, merged.as_bytes()).map_err(io)?;
    let line = format!(
        "merged {} parts into {}: {} failed points",
        parts.len(),
        out.display(),
        failed
    );
    if failed > 0 {
        return Err(Failure::Model(line));
    }
    let mut stderr = std::io::stderr().lock();
    let _ = writeln!(stderr, "hydrobond: {line}");
    Ok(())
}

fn plot(
    derived: &hydrobond::Derived,
    sim: &hydrobond::Simulation,
    vars: &[String],
    model: &Path,
) -> Result<String, Failure> {
    let names: Vec<String> = if vars.is_empty() {
        derived
            .state
            .states
            .iter()
            .map(|s| s.name.clone())
            .collect()
    } else {
        vars.to_vec()
    };
    let mut data = Vec::new();
    for name in &names {
        let values = sim.column(name).ok_or_else(|| {
            let known: Vec<&str> = sim.columns.iter().map(|c| c.name.as_str()).collect();
            Failure::Io(format!(
                "--plot-vars: no variable `{name}` (variables: {})",
                known.join(", ")
            ))
        })?;
        let unit = sim
            .columns
            .iter()
            .find(|c| &c.name == name)
            .map(|c| c.unit.clone())
            .unwrap_or_default();
        data.push((name.clone(), unit, values));
    }
    let series: Vec<report::Series<'_>> = data
        .iter()
        .map(|(name, unit, values)| report::Series { name, unit, values })
        .collect();
    let title = model
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    report::response_svg(&title, &sim.times, &series).map_err(|e| Failure::Io(e.to_string()))
}

fn draw(path: &Path, out_dir: &Path, no_causality: bool) -> Result<(), Failure> {
    let checked = load(path)?;
    let causal = (!no_causality).then_some(&checked.causal);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| String::from("model"));
    let mut outputs = Outputs::new();
    outputs.input(path);
    let dot = outputs
        .output_in(out_dir, &format!("{stem}.dot"))
        .map_err(io)?;
    let svg = outputs
        .output_in(out_dir, &format!("{stem}.svg"))
        .map_err(io)?;
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Failure::Io(format!("cannot create `{}`: {e}", out_dir.display())))?;
    let files = [
        (dot, report::dot(&checked.graph, causal), "dot"),
        (svg, report::svg(&checked.graph, causal), "svg"),
    ];
    for (file, text, extension) in files {
        write_whole(&file, text.as_bytes()).map_err(io)?;
        let shown = out_dir.join(format!("{stem}.{extension}"));
        print(&format!("wrote {}\n", shown.display()))?;
    }
    if checked.causal.report().is_valid() {
        Ok(())
    } else {
        // Drawn anyway: the picture is how a designer finds the conflict.
        Err(Failure::Model(format!(
            "{}: the causality has conflicts; the drawing shows the strokes SCAP could assign \
             (run `hydrobond check` for the conflicts and their causal paths)",
            path.display()
        )))
    }
}
