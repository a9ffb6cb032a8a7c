//! The `hydrobond` command line: verbs named after the steps of the book's design procedure.
//!
//! Exit codes: 0 the model is valid, 1 the model has modelling errors (syntax, names, units,
//! causal conflicts), 2 usage or IO errors. Every diagnostic line starts with `hydrobond: `.

use clap::{Parser, Subcommand};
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
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { model, json } => check(&model, json),
        Command::Equations { model, form, json } => equations(&model, form, json),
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
    let derived = hydrobond::derive_file(path).map_err(|error| match &error {
        hydrobond::DeriveError::Load(hydrobond::LoadError::Io { .. }) => {
            Failure::Io(error.to_string())
        }
        _ => Failure::Model(error.to_string()),
    })?;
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

fn draw(path: &Path, out_dir: &Path, no_causality: bool) -> Result<(), Failure> {
    let checked = load(path)?;
    let causal = (!no_causality).then_some(&checked.causal);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| String::from("model"));
    std::fs::create_dir_all(out_dir)
        .map_err(|e| Failure::Io(format!("cannot create `{}`: {e}", out_dir.display())))?;
    let outputs = [
        (
            out_dir.join(format!("{stem}.dot")),
            report::dot(&checked.graph, causal),
        ),
        (
            out_dir.join(format!("{stem}.svg")),
            report::svg(&checked.graph, causal),
        ),
    ];
    for (file, text) in outputs {
        std::fs::write(&file, text)
            .map_err(|e| Failure::Io(format!("cannot write `{}`: {e}", file.display())))?;
        print(&format!("wrote {}\n", file.display()))?;
    }
    Ok(())
}
