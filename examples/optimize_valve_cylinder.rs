//! The hydraulic case of Ch. 9: Box's Complex method adjusts the orifice coefficient `K` and
//! the viscous friction `Kf` of the valve-controlled cylinder (Fig. 5.12d,
//! `examples/valve_cylinder_load.hbm`) so that the piston velocity `Xm_dot` follows a required
//! trapezoidal profile (0 until 20 ms, a linear rise to 0.1 m/s at 120 ms, then 0.1 m/s: the
//! acceleration and constant-velocity legs of the move, since the model's spool opens once and
//! stays open), scored by ItAE over 0.5 s, with the implicit constraint `peak(Pa) <= 0.5 MPa`
//! on the chamber pressure.
//!
//! ```sh
//! cargo run --release --example optimize_valve_cylinder [PLOT.svg]
//! ```
//!
//! The study is `examples/optimize_valve_cylinder.toml` (the same file `hydrobond optimize`
//! runs); this example reads it with [`design::OptimizationSpec`], runs it with
//! [`hydrobond::optimize::optimize`] on one compiled model, prints the start and the optimum
//! with the peak pressure at each, and writes the Fig. 9.5d/e-style plot (desired, optimum,
//! the bounds' corners). `tests/examples.rs` runs [`run`] and checks the physics: converged,
//! the constraint respected, the optimum far better than the start.

use hydrobond::design::{self, OptimizationSpec, SimulatorConfig, Termination};
use std::error::Error;
use std::path::Path;

/// The optimisation study.
pub const STUDY: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/optimize_valve_cylinder.toml"
);

/// One evaluated point.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    /// The orifice coefficient (m²/(s·Pa^½)).
    pub k: f64,
    /// The viscous friction (N·s/m).
    pub kf: f64,
    /// ItAE of `Xm_dot` against the trapezoid (m/s·s²).
    pub itae: f64,
    /// The peak chamber pressure (Pa).
    pub peak_pa: f64,
}

/// What the optimisation found.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The start point.
    pub start: Point,
    /// The best point.
    pub best: Point,
    /// How the search ended.
    pub termination: Termination,
    /// Evaluations and accepted reflections.
    pub evaluations: usize,
    /// Accepted reflections.
    pub reflections: usize,
    /// Evaluations rejected as infeasible (peak pressure above the limit).
    pub infeasible: usize,
    /// The limit of the constraint (Pa).
    pub limit: f64,
    /// The plot (SVG).
    pub plot: String,
}

/// Run the study at `path`.
///
/// # Errors
/// The study, the model, the search or a re-run of a point failing.
pub fn run(path: &Path) -> Result<Outcome, Box<dyn Error>> {
    let spec = OptimizationSpec::read(path)?;
    let derived = hydrobond::derive_file(spec.model())?;
    let study = spec.resolve(&derived.state)?;
    let report = hydrobond::optimize::optimize(
        &derived,
        &study,
        &SimulatorConfig::default(),
        &hydrobond::optimize::Unobserved,
    )?;
    let simulator = design::Simulator::new(&derived.state, &SimulatorConfig::default())?;
    let point = |p: &[f64]| -> Result<Point, Box<dyn Error>> {
        let sim = simulator.run(&study.run_at(p))?;
        let velocity = sim.column("Xm_dot").ok_or("no column Xm_dot")?;
        let pressure = sim.column("Pa").ok_or("no column Pa")?;
        let o = &study.objective;
        Ok(Point {
            k: p[0],
            kf: p[1],
            itae: design::criterion_value(o.criterion, &o.desired, &sim.times, &velocity, o.ts)?,
            peak_pa: pressure.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        })
    };
    let o = &report.outcome;
    Ok(Outcome {
        start: point(&study.start)?,
        best: point(&o.best)?,
        termination: o.termination,
        evaluations: o.evaluations,
        reflections: o.reflections,
        infeasible: report
            .history
            .iter()
            .filter(|h| matches!(h.rejection, Some(design::Rejection::Infeasible { .. })))
            .count(),
        limit: study.constraints.first().map_or(f64::INFINITY, |c| c.limit),
        plot: report.plot,
    })
}

fn main() -> Result<(), Box<dyn Error>> {
    let outcome = run(Path::new(STUDY))?;
    println!(
        "valve–cylinder load (Fig. 5.12d): K and Kf so that Xm_dot follows the trapezoid \
         0 → 0.1 m/s over 20–120 ms, ItAE over 0.5 s, peak Pa ≤ {:.1} MPa",
        outcome.limit / 1e6
    );
    println!(
        "{:<7} {:>17} {:>12} {:>18} {:>14}",
        "point", "K [m²/(s·Pa^½)]", "Kf [kN·s/m]", "ItAE [m/s·s²]", "peak Pa [MPa]"
    );
    for (name, p) in [("start", outcome.start), ("optimum", outcome.best)] {
        println!(
            "{name:<7} {:>17.4e} {:>12.3} {:>18.4e} {:>14.3}",
            p.k,
            p.kf / 1e3,
            p.itae,
            p.peak_pa / 1e6
        );
    }
    println!(
        "{:?} after {} evaluations ({} reflections, {} infeasible points moved towards the \
         centroid); ItAE {:.1}× lower than at the start",
        outcome.termination,
        outcome.evaluations,
        outcome.reflections,
        outcome.infeasible,
        outcome.start.itae / outcome.best.itae
    );
    let plot = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "optimize_valve_cylinder.svg".to_string());
    std::fs::write(&plot, &outcome.plot)?;
    println!("wrote {plot}");
    Ok(())
}
