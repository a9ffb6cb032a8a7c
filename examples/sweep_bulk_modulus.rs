//! The book's Fig. 8.4c study (Dransfield 1981, §8.4): the pump sub-system's discharge
//! pressure `Pv` after the swashplate ramp the model ships (θp from 0.10 to 0.15 rad between
//! 0.1 s and 0.3 s) for oil bulk moduli B = 1380, 1035 and 518 MPa, three runs of one compiled
//! model with the stiff solver (Rodas4).
//!
//! ```sh
//! cargo run --release --example sweep_bulk_modulus [PLOT.svg]
//! ```
//!
//! It prints a table of the response of `Pv` per bulk modulus (final value, 10–90 % rise time,
//! 2 % settling time, overshoot, and the time constant of the tail) and writes the overlay
//! plot of `Pv` for the three runs to `PLOT.svg` (default `pump_bulk_modulus.svg` in the
//! current directory).
//!
//! What the table shows: B enters the model only through the line and filter capacitance
//! `Cb = Vb/B`, so a softer oil (lower B) has a larger `Cb` and a slower pressure rise: the
//! rise time, the settling time and the time constant grow about as `Cb` does (2.66 times
//! from 1380 to 518 MPa), while the final pressure is the same, since at rest no flow charges
//! `Cb` and B does not enter the steady state (to 1 kPa in the table; the 518 MPa run is
//! still 0.7 kPa short of it at 5 s). The runs span 0–5 s: at 518 MPa `Pv` takes about 2.2 s
//! to settle within 2 %, so a 1.5 s window would end before it settles.
//!
//! Nothing is asserted here (it is an example); `tests/examples.rs` runs [`run`] and checks the
//! ordering of the rise times and the equal final values. The same study as a study file is
//! `examples/bulk_modulus_study.toml`, for `hydrobond sweep`.
//!
//! The library API it uses: [`hydrobond::derive_file`] (model file to state model),
//! [`design::StudySpec`] with [`design::Axis::parse_cli`] (the study),
//! [`design::Simulator`] (compiled once), [`design::run_points`] (the points, in parallel,
//! in order), [`design::response_metrics`] (the table) and [`report::overlay_svg`] (the
//! plot).

use hydrobond::design::{
    self, Axis, Located, Location, MetricsConfig, ResponseMetrics, Simulator, SimulatorConfig,
    SolverKind, StudyError, StudySpec, SweepOptions, Unobserved, Value,
};
use hydrobond::report;
use std::convert::Infallible;
use std::error::Error;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The pump sub-system model (DR-E8.3), with `B` a parameter and `Cb = Vb/B` derived.
pub const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/pump_subsystem.hbm");

/// The bulk moduli of Fig. 8.4c, in the command line's `--vary` form.
pub const AXIS: &str = "B=1380 MPa,1035 MPa,518 MPa";

/// The end time of every run: long enough for the softest oil to settle.
pub const T_END: &str = "5 s";

/// Output points from 0 to [`T_END`] (10 ms apart).
pub const POINTS: i64 = 501;

/// The response of interest: the system discharge pressure, a state (Pa).
pub const OUTPUT: &str = "Pv";

/// The plot's file when no path is given.
pub const DEFAULT_PLOT: &str = "pump_bulk_modulus.svg";

/// The swashplate ramp of the model's input `u_sw` ends here (s): 100 ms + 200 ms.
const RAMP_END: f64 = 0.3;

/// One point of the study: a bulk modulus and how `Pv` responds.
#[derive(Debug, Clone)]
pub struct Row {
    /// The bulk modulus (Pa).
    pub b: f64,
    /// The line and filter capacitance it gives, `Cb = Vb/B` (m³/Pa).
    pub cb: f64,
    /// The response of `Pv` (Pa, s, %), 10–90 % rise and 2 % settling.
    pub metrics: ResponseMetrics,
    /// The time constant of the tail (s): the time from the 10 % band to the 2 % band around
    /// the final value over ln 5, which is τ for a first-order lag `e^(−t/τ)`; `None` when the
    /// response is not in its 10 % band after the ramp ends or does not settle.
    pub tau: Option<f64>,
    /// `Pv` at the output times (Pa).
    pub pv: Vec<f64>,
}

/// The study's result: the output times and one row per bulk modulus, in the axis's order.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The swashplate angles before and after the ramp (rad), read from the model.
    pub theta: (f64, f64),
    /// The output times (s), the same for every run.
    pub times: Vec<f64>,
    /// One row per point.
    pub rows: Vec<Row>,
}

/// The Fig. 8.4c study of `model`, before it is checked against the model: [`AXIS`] over
/// 0–[`T_END`], [`POINTS`] output points, the stiff solver, `Pv` the output of interest. The
/// study file `examples/bulk_modulus_study.toml` is the same study.
///
/// # Errors
/// A constant above that does not parse.
pub fn spec(model: &Path) -> Result<StudySpec, StudyError> {
    let mut spec = StudySpec::new(model, Value::parse(T_END, Location::Code)?)
        .with_axis(Axis::parse_cli(AXIS)?);
    spec.points = Located::code(POINTS);
    spec.solver = Located::code(SolverKind::Stiff);
    spec.outputs = vec![Located::code(OUTPUT.to_string())];
    Ok(spec)
}

/// A user parameter's value in the model (SI).
fn parameter(derived: &hydrobond::Derived, name: &str) -> Result<f64, String> {
    derived
        .state
        .parameters
        .iter()
        .find(|p| p.name == name)
        .map(|p| p.value)
        .ok_or_else(|| format!("the model has no parameter `{name}`"))
}

/// Runs the study of [`spec`] on `model`: derives the model, compiles it once, runs the three
/// points in parallel and measures `Pv`.
///
/// # Errors
/// The model does not derive or compile, the study does not fit it, or a point fails.
pub fn run(model: &Path) -> Result<Outcome, Box<dyn Error>> {
    let derived = hydrobond::derive_file(model)?;
    let study = spec(model)?.resolve(&derived.state)?;
    let simulator = Simulator::new(&derived.state, &SimulatorConfig::default())?;
    let vb = parameter(&derived, "Vb")?; // m³
    let theta = (
        parameter(&derived, "theta_0")?,
        parameter(&derived, "theta_1")?,
    );
    let column = simulator
        .columns()
        .iter()
        .position(|c| c.name == OUTPUT)
        .ok_or_else(|| format!("the model has no output `{OUTPUT}`"))?;

    let indices: Vec<usize> = (0..study.len()).collect();
    let mut results: Vec<Result<(Vec<f64>, Row), String>> = Vec::with_capacity(study.len());
    design::run_points(
        &simulator,
        &indices,
        |k| study.point(k).expect("k < study.len()").run,
        |k, run, result| {
            let b = run.parameters["B"]; // Pa
            let measured = result
                .map_err(|e| e.to_string())
                .and_then(|sim| {
                    let pv: Vec<f64> = sim.rows().map(|r| r[column]).collect();
                    let metrics =
                        design::response_metrics(&sim.times, &pv, &MetricsConfig::default());
                    let band_10 = MetricsConfig {
                        settling_band: 0.1,
                        ..MetricsConfig::default()
                    };
                    let tail = design::response_metrics(&sim.times, &pv, &band_10);
                    match (metrics, tail) {
                        (Ok(metrics), Ok(tail)) => {
                            let tau = match (tail.settling_time, metrics.settling_time) {
                                (Some(t10), Some(t2)) if t10 >= RAMP_END => {
                                    Some((t2 - t10) / 5f64.ln())
                                }
                                _ => None,
                            };
                            let row = Row {
                                b,
                                cb: vb / b,
                                metrics,
                                tau,
                                pv,
                            };
                            Ok((sim.times, row))
                        }
                        (Err(e), _) | (_, Err(e)) => Err(format!("metrics of {OUTPUT}: {e}")),
                    }
                })
                .map_err(|e| format!("point {k} (B = {} MPa): {e}", b / 1e6));
            let ok = measured.is_ok();
            (measured, ok)
        },
        |_k, measured| {
            results.push(measured);
            Ok::<(), Infallible>(())
        },
        &SweepOptions::default(),
        &Unobserved,
    )?;
    let mut times = Vec::new();
    let mut rows = Vec::with_capacity(results.len());
    for result in results {
        let (t, row) = result?;
        times = t;
        rows.push(row);
    }
    Ok(Outcome { theta, times, rows })
}

/// A time or percentage cell: the number, or `—` when undefined.
fn cell(value: Option<f64>, decimals: usize) -> String {
    value.map_or_else(|| "—".to_string(), |v| format!("{v:.decimals$}"))
}

/// The table the example prints: a title line, the header with units, one line per point.
pub fn table(outcome: &Outcome) -> String {
    let (theta_0, theta_1) = outcome.theta;
    let t_end = outcome.times.last().copied().unwrap_or_default();
    let mut out = format!(
        "Fig. 8.4c: pump sub-system, swashplate ramp {theta_0} → {theta_1} rad over 0.1–0.3 s, \
         stiff solver, 0–{t_end} s, {} points, one compiled model\n",
        outcome.rows.len()
    );
    let _ = writeln!(
        out,
        "{:>8}  {:>11}  {:>14}  {:>16}  {:>16}  {:>13}  {:>7}",
        "B [MPa]",
        "Cb [m³/Pa]",
        "final Pv [MPa]",
        "rise 10–90 % [s]",
        "settling 2 % [s]",
        "overshoot [%]",
        "τ [s]"
    );
    for row in &outcome.rows {
        let m = &row.metrics;
        let _ = writeln!(
            out,
            "{:>8}  {:>11.3e}  {:>14.3}  {:>16}  {:>16}  {:>13}  {:>7}",
            row.b / 1e6,
            row.cb,
            m.final_value / 1e6,
            cell(m.rise_time, 3),
            cell(m.settling_time, 3),
            cell(m.overshoot_percent, 2),
            cell(row.tau, 3),
        );
    }
    out
}

/// The overlay plot of `Pv` (in MPa) for every point, labelled with its bulk modulus.
///
/// # Errors
/// The plot cannot be drawn (no points).
pub fn overlay(outcome: &Outcome) -> Result<String, report::PlotError> {
    let curves: Vec<(String, Vec<f64>)> = outcome
        .rows
        .iter()
        .map(|row| {
            let mpa = row.pv.iter().map(|p| p / 1e6).collect();
            (format!("B = {} MPa", row.b / 1e6), mpa)
        })
        .collect();
    let plotted: Vec<report::Curve<'_>> = curves
        .iter()
        .map(|(label, values)| report::Curve { label, values })
        .collect();
    let variable = report::Series {
        name: OUTPUT,
        unit: "MPa",
        values: &[],
    };
    report::overlay_svg(
        "Pump sub-system: Pv for three bulk moduli (Fig. 8.4c)",
        variable,
        &outcome.times,
        &plotted,
    )
}

/// Runs the study, prints the table and writes the plot to the first argument or
/// [`DEFAULT_PLOT`].
fn main() {
    let plot = std::env::args_os()
        .nth(1)
        .map_or_else(|| PathBuf::from(DEFAULT_PLOT), PathBuf::from);
    let outcome = run(Path::new(MODEL)).unwrap_or_else(|e| {
        eprintln!("sweep_bulk_modulus: {e}");
        std::process::exit(1)
    });
    print!("{}", table(&outcome));
    let svg = overlay(&outcome).expect("three curves of 501 points draw");
    std::fs::write(&plot, svg)
        .unwrap_or_else(|e| panic!("cannot write the plot to {}: {e}", plot.display()));
    println!("wrote {}", plot.display());
}
