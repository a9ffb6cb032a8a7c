//! `hydrobond optimize STUDY.toml` and `simulate --params FILE`: the command-line side of
//! [`hydrobond::optimize`] (progress, outputs, exit codes).

use crate::{Failure, derive, print};
use hydrobond::output::{Outputs, write_whole};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The options of `hydrobond optimize`.
#[derive(clap::Args)]
pub(crate) struct OptimizeArgs {
    /// The optimisation study (`.toml`; format in docs/study-format.md, "Optimisation
    /// studies").
    study: PathBuf,
    /// Write the history CSV here (default: `<study>-history.csv` in the current directory).
    #[arg(long)]
    history: Option<PathBuf>,
    /// Write the best point as a parameter file here (default: `<study>-best.toml`), for
    /// `hydrobond simulate MODEL --params FILE`.
    #[arg(long)]
    best: Option<PathBuf>,
    /// Write the desired-vs-optimum plot with the bounds' corners here (default:
    /// `<study>.svg`).
    #[arg(long)]
    plot: Option<PathBuf>,
    /// No progress line.
    #[arg(long)]
    quiet: bool,
    /// Overwrite existing output files.
    #[arg(long)]
    force: bool,
    /// Use the reference interpreter instead of the JIT.
    #[arg(long)]
    interpreter: bool,
}

/// The progress line: the number of trial simulations run.
struct Progress(Option<indicatif::ProgressBar>);

impl hydrobond::optimize::OptimizeObserver for Progress {
    fn evaluated(&self, count: usize) {
        if let Some(bar) = &self.0 {
            bar.set_message(format!("{count} evaluations"));
            bar.tick();
        }
    }
}

pub(crate) fn optimize(args: &OptimizeArgs) -> Result<(), Failure> {
    let usage = |e: hydrobond::design::StudyError| Failure::Io(e.to_string());
    let spec = hydrobond::design::OptimizationSpec::read(&args.study).map_err(usage)?;
    let stem = args.study.file_stem().map_or_else(
        || "optimize".to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let history = args
        .history
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}-history.csv")));
    let best = args
        .best
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}-best.toml")));
    let plot = args
        .plot
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{stem}.svg")));
    // Refuse, before anything runs, an output that is an input or another output (symlinks
    // followed), or that exists without --force; each is written whole through a temporary.
    let mut outputs = Outputs::new();
    outputs.input(&args.study);
    outputs.input(spec.model());
    let io = |e: hydrobond::output::OutputError| Failure::Io(e.to_string());
    let targets = [
        outputs.output(&history, Some(args.force)).map_err(io)?,
        outputs.output(&best, Some(args.force)).map_err(io)?,
        outputs.output(&plot, Some(args.force)).map_err(io)?,
    ];
    let derived = derive(spec.model())?;
    let study = spec.resolve(&derived.state).map_err(usage)?;
    let show = !args.quiet && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let progress = Progress(show.then(|| {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.set_message("0 evaluations");
        bar
    }));
    let simulator = hydrobond::design::SimulatorConfig::with_backend(if args.interpreter {
        hydrobond::codegen::Backend::Interpreter
    } else {
        hydrobond::codegen::Backend::Jit
    });
    let result = hydrobond::optimize::optimize(&derived, &study, &simulator, &progress);
    if let Some(bar) = &progress.0 {
        bar.finish_and_clear();
    }
    let report = result.map_err(|e| match &e {
        hydrobond::optimize::OptimizeFailure::Compile(_) => {
            Failure::Model(format!("{}: {e}", study.model.display()))
        }
        hydrobond::optimize::OptimizeFailure::Search(
            hydrobond::design::optimize::OptimizeError::Search(
                hydrobond::design::SearchError::StartFailed { .. },
            ),
        ) => Failure::Model(format!("{}: {e}", args.study.display())),
        _ => Failure::Io(format!("{}: {e}", args.study.display())),
    })?;
    for (path, text) in
        targets
            .iter()
            .zip([&report.history_csv, &report.parameter_file, &report.plot])
    {
        write_whole(path, text.as_bytes()).map_err(io)?;
    }
    print(&summary(&study, &report, [&history, &best, &plot]))?;
    let o = &report.outcome;
    if o.termination != hydrobond::design::Termination::Converged {
        return Err(Failure::Model(format!(
            "optimize: the search did not converge ({}) after {} evaluations; the best point \
             so far is written",
            match o.termination {
                hydrobond::design::Termination::ProgramFailed =>
                    "program failed: the worst and second-worst points gave repeaters down to θ",
                _ => "evaluation limit reached: raise optimize.max_evaluations or β",
            },
            o.evaluations
        )));
    }
    let mut stderr = std::io::stderr().lock();
    let _ = writeln!(
        stderr,
        "hydrobond: optimize: converged after {} evaluations ({} reflections)",
        o.evaluations, o.reflections
    );
    Ok(())
}

/// What stdout shows: the outcome, the best point with units, and the files written.
fn summary(
    study: &hydrobond::design::OptimizationStudy,
    report: &hydrobond::optimize::OptimizeReport,
    files: [&PathBuf; 3],
) -> String {
    let o = &report.outcome;
    let criterion = study.objective.criterion;
    let unit = hydrobond::optimize::criterion_unit(criterion, &study.output_unit);
    let mut out = format!(
        "{}: {} of {} over [0, {} s], {} evaluations, {} reflections, spread {}\n",
        study.source.display(),
        criterion,
        study.objective.output,
        study.objective.ts,
        o.evaluations,
        o.reflections,
        o.spread
            .map_or_else(|| "-".to_string(), |s| format!("{s:.3e} {unit}")),
    );
    out.push_str(&format!(
        "{:<12} {:>14} {:>14}  unit\n",
        "parameter", "best", "centroid"
    ));
    for ((p, u), (b, c)) in study
        .parameters
        .iter()
        .zip(&study.units)
        .zip(o.best.iter().zip(&o.centroid))
    {
        out.push_str(&format!("{:<12} {:>14.6e} {:>14.6e}  {u}\n", p.name, b, c));
    }
    out.push_str(&format!("best {criterion} = {:.6e} {unit}\n", o.best_value));
    for f in files {
        out.push_str(&format!("wrote {}\n", f.display()));
    }
    out
}

/// The parameters of a parameter file for `simulate --params`.
pub(crate) fn read_params(
    path: &Path,
    derived: &hydrobond::Derived,
) -> Result<std::collections::BTreeMap<String, f64>, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::Io(format!("--params: cannot read `{}`: {e}", path.display())))?;
    hydrobond::optimize::read_parameter_file(path, &text, derived)
        .map_err(|e| Failure::Io(format!("--params: {e}")))
}
