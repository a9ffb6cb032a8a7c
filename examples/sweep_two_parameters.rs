//! A two-parameter grid on the valve-controlled cylinder with an inertia load (Fig. 5.12d):
//! the orifice coefficient `K` (4 values, log-spaced from 5e-6 to 2e-5 m²/(s·Pa^½)) against
//! the viscous friction `Kf` (5 values from 1 to 3 kN·s/m), 20 runs of one compiled model
//! after the model's spool ramp (0 → 2 mm over 10–60 ms), 0–1 s.
//!
//! ```sh
//! cargo run --release --example sweep_two_parameters
//! ```
//!
//! It prints, per point, the steady piston velocity `Xm_dot`, its 2 % settling time and
//! overshoot, and the peak chamber pressure `Pa`, then names the point whose velocity settles
//! fastest: the book's Ch. 9 §9.1, "a set of discrete solutions of the system model, with the
//! chosen parameter varied over its allowed range, quickly leads to the optimum value".
//!
//! What the table shows: the steady velocity is set by the valve, `A·v = K·Xv·√(Ps − Pa)`
//! with `Pa = Kf·v/A` small against `Ps`, so it grows about in proportion to `K` and hardly
//! depends on `Kf`; more friction lowers the velocity's overshoot and raises the chamber
//! pressure that drives the load; a larger valve and more friction both shorten the settling,
//! so the fastest point lies at the grid's corner (the example says so: the optimum may lie
//! beyond the range). Nothing is asserted here; `tests/examples.rs` runs [`run`] and checks
//! the steady velocities against the valve equation and the optimum against the table.
//!
//! The library API it uses: [`hydrobond::derive_file`], [`design::StudySpec`] with two
//! [`design::Axis::parse_cli`] axes combined as a grid (first axis slowest),
//! [`design::Simulator`], [`design::run_points`] and [`design::response_metrics`].

use hydrobond::design::{
    self, Axis, Located, Location, MetricsConfig, ResponseMetrics, Simulator, SimulatorConfig,
    StudyError, StudySpec, SweepOptions, Unobserved, Value,
};
use std::convert::Infallible;
use std::error::Error;
use std::fmt::Write as _;
use std::path::Path;

/// The valve–cylinder model of Fig. 5.12d.
pub const MODEL: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/valve_cylinder_load.hbm"
);

/// The two axes in the command line's `--vary` form: `K` slowest, `Kf` fastest.
pub const AXES: [&str; 2] = ["K=log:5e-6..2e-5 m^2/s/Pa^0.5:4", "Kf=1..3 kN*s/m:5"];

/// The end time of every run: every point's velocity and pressure settle well before it.
pub const T_END: &str = "1 s";

/// The piston velocity (m/s) and the chamber pressure (Pa): the outputs of interest.
pub const OUTPUTS: [&str; 2] = ["Xm_dot", "Pa"];

/// One point of the grid.
#[derive(Debug, Clone)]
pub struct Row {
    /// The point's index in the study (grid order: `K` slowest).
    pub index: usize,
    /// The orifice coefficient (m²/(s·Pa^½)).
    pub k: f64,
    /// The viscous friction (N·s/m).
    pub kf: f64,
    /// The response of the piston velocity `Xm_dot` (m/s, s, %).
    pub velocity: ResponseMetrics,
    /// The response of the chamber pressure `Pa` (Pa, s, %).
    pub pressure: ResponseMetrics,
}

/// The grid's points, in study order.
#[derive(Debug, Clone)]
pub struct Grid {
    /// The values of `K` (m²/(s·Pa^½)) and of `Kf` (N·s/m).
    pub axes: (Vec<f64>, Vec<f64>),
    /// One row per point.
    pub rows: Vec<Row>,
}

/// The study of `model`, before it is checked against the model: the grid of [`AXES`] over
/// 0–[`T_END`] with Dormand–Prince (the default) and 501 output points.
///
/// # Errors
/// A constant above that does not parse.
pub fn spec(model: &Path) -> Result<StudySpec, StudyError> {
    let mut spec = StudySpec::new(model, Value::parse(T_END, Location::Code)?);
    for axis in AXES {
        spec = spec.with_axis(Axis::parse_cli(axis)?);
    }
    spec.outputs = OUTPUTS
        .iter()
        .map(|o| Located::code((*o).to_string()))
        .collect();
    Ok(spec)
}

/// Runs the grid on `model`: derives the model, compiles it once, runs the 20 points in
/// parallel and measures both outputs of each.
///
/// # Errors
/// The model does not derive or compile, the study does not fit it, or a point fails.
pub fn run(model: &Path) -> Result<Grid, Box<dyn Error>> {
    let derived = hydrobond::derive_file(model)?;
    let study = spec(model)?.resolve(&derived.state)?;
    let simulator = Simulator::new(&derived.state, &SimulatorConfig::default())?;
    let columns: Vec<usize> = OUTPUTS
        .iter()
        .map(|name| {
            simulator
                .columns()
                .iter()
                .position(|c| c.name == *name)
                .ok_or_else(|| format!("the model has no output `{name}`"))
        })
        .collect::<Result<_, _>>()?;
    let [k_axis, kf_axis] = study.axes() else {
        return Err("the study has two axes".into());
    };
    let axes = (k_axis.values().to_vec(), kf_axis.values().to_vec());

    let indices: Vec<usize> = (0..study.len()).collect();
    let mut results: Vec<Result<Row, String>> = Vec::with_capacity(study.len());
    design::run_points(
        &simulator,
        &indices,
        |k| study.point(k).expect("k < study.len()").run,
        |index, run, result| {
            let (k, kf) = (run.parameters["K"], run.parameters["Kf"]);
            let measured = result
                .map_err(|e| e.to_string())
                .and_then(|sim| {
                    let metrics = |column: usize| {
                        let values: Vec<f64> = sim.rows().map(|r| r[column]).collect();
                        design::response_metrics(&sim.times, &values, &MetricsConfig::default())
                            .map_err(|e| e.to_string())
                    };
                    Ok(Row {
                        index,
                        k,
                        kf,
                        velocity: metrics(columns[0])?,
                        pressure: metrics(columns[1])?,
                    })
                })
                .map_err(|e| format!("point {index} (K = {k:e}, Kf = {kf}): {e}"));
            let ok = measured.is_ok();
            (measured, ok)
        },
        |_index, measured| {
            results.push(measured);
            Ok::<(), Infallible>(())
        },
        &SweepOptions::default(),
        &Unobserved,
    )?;
    let rows = results.into_iter().collect::<Result<Vec<_>, _>>()?;
    Ok(Grid { axes, rows })
}

/// The point whose piston velocity settles fastest into its 2 % band; `None` when none
/// settles.
pub fn fastest(grid: &Grid) -> Option<&Row> {
    grid.rows
        .iter()
        .filter(|r| r.velocity.settling_time.is_some())
        .min_by(|a, b| {
            let t = |r: &Row| r.velocity.settling_time.unwrap_or(f64::INFINITY);
            t(a).total_cmp(&t(b))
        })
}

/// A time or percentage cell: the number, or `—` when undefined.
fn cell(value: Option<f64>, decimals: usize) -> String {
    value.map_or_else(|| "—".to_string(), |v| format!("{v:.decimals$}"))
}

/// Whether `value` is the first or last of `values`.
fn at_edge(value: f64, values: &[f64]) -> bool {
    values.first() == Some(&value) || values.last() == Some(&value)
}

/// The table the example prints, then the fastest point.
pub fn table(grid: &Grid) -> String {
    let mut out = format!(
        "valve–cylinder load (Fig. 5.12d): {} × {} grid over K and Kf, spool ramp 0 → 2 mm, \
         0–1 s, one compiled model\n",
        grid.axes.0.len(),
        grid.axes.1.len()
    );
    let _ = writeln!(
        out,
        "{:>5}  {:>16}  {:>11}  {:>21}  {:>16}  {:>13}  {:>14}",
        "point",
        "K [m²/(s·Pa^½)]",
        "Kf [kN·s/m]",
        "steady Xm_dot [m/s]",
        "settling 2 % [s]",
        "overshoot [%]",
        "peak Pa [MPa]"
    );
    for row in &grid.rows {
        let v = &row.velocity;
        let _ = writeln!(
            out,
            "{:>5}  {:>16.3e}  {:>11.2}  {:>21.4}  {:>16}  {:>13}  {:>14.3}",
            row.index,
            row.k,
            row.kf / 1e3,
            v.final_value,
            cell(v.settling_time, 3),
            cell(v.overshoot_percent, 1),
            row.pressure.max / 1e6,
        );
    }
    match fastest(grid) {
        Some(best) => {
            let _ = writeln!(
                out,
                "fastest 2 % settling of Xm_dot: point {}, K = {:.3e} m²/(s·Pa^½), Kf = {:.2} kN·s/m: \
                 {:.3} s to {:.4} m/s, peak Pa {:.3} MPa",
                best.index,
                best.k,
                best.kf / 1e3,
                best.velocity.settling_time.unwrap_or(f64::NAN),
                best.velocity.final_value,
                best.pressure.max / 1e6
            );
            if at_edge(best.k, &grid.axes.0) || at_edge(best.kf, &grid.axes.1) {
                let _ = writeln!(
                    out,
                    "(on the edge of the grid: the optimum may lie beyond this range)"
                );
            }
        }
        None => {
            let _ = writeln!(out, "no point's Xm_dot settles within {T_END}");
        }
    }
    out
}

/// Runs the grid and prints the table.
fn main() {
    let grid = run(Path::new(MODEL)).unwrap_or_else(|e| {
        eprintln!("sweep_two_parameters: {e}");
        std::process::exit(1)
    });
    print!("{}", table(&grid));
}
