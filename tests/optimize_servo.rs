//! End-to-end: the Ch. 9 worked example (Dransfield 1981, §9.5, Fig. 9.5; seed-applications.md
//! §2.5–2.6) on a surrogate, `examples/servo_surrogate.hbm`, through the library: Box's Complex
//! method (`design::Complex`, ask–tell) optimises the two servo coefficients K1 (feedback-lever
//! ratio, dimensionless) and K2 (compressed oil volume, m³) over the book's ranges, each point
//! one run of one compiled `design::Simulator`, the initial complex evaluated in parallel.
//!
//! The book's block diagram is not recoverable, so the numbers cannot be the book's; the test
//! asserts what the book reports qualitatively: a six-point complex seeded at the midpoints
//! converges in tens of reflections to its β spread; the ItAE optimum lies on the K2 lower
//! bound (non-modal, Fig. 9.2c); the rise/overshoot/settling optimum is another point.
//! `cargo test --test optimize_servo -- --nocapture` prints the searches.
//!
//! **The set-up** (all documented here, none of it the book's numbers except the ranges, σ,
//! the start and β's value):
//! - the output xo in **mm** (the unit of Fig. 9.5's axis ticks 4 and 8), a step of xi from 0
//!   to 8 mm at t = 0, ts = 0.3 s (the figure's time span), 601 output points (0.5 ms apart);
//! - the **desired response** X1 (Fig. 9.5c is not recoverable): a critically damped
//!   second-order step, X1(t) = 8 mm·[1 − (1 + t/τd)·e^(−t/τd)] with τd = 25 ms (10–90 % rise
//!   84 ms, 2 % settling 146 ms: well damped, settled well inside ts), tabulated every 0.5 ms;
//! - **ItAE** = ∫₀^ts t·|X1 − xo| dt in mm·s². Its optimum is about 3.5E-3 mm·s² and its value
//!   at the midpoints about 6.4E-3 mm·s², so the book's **β = 30E-6** is kept as printed, read
//!   in mm·s²: a spread below 1 % of the optimum;
//! - the **rise/overshoot/settling objective** (the book's "shortest rise time, minimum
//!   overshoot, and minimum settling time following step input", weights unprinted):
//!   J = t_r/(10 ms) + t_s/(10 ms) + OS/(1 %), from `response_metrics` with the 10–90 % rise
//!   time t_r, the 2 % settling time t_s (settling dwell 10 % of the record) and the overshoot OS
//!   in percent, all against the commanded 8 mm from 0; a response that never rises or settles
//!   takes t_r or t_s = ts. β = 0.01 (dimensionless; J is about 11 at its optimum).
//!
//! Both searches use ComplexConfig's defaults otherwise: α = 1.3, δ = 1E-6 of the range,
//! θ = 1E-3, seed 0.

use hydrobond::design::{
    Ask, Complex, ComplexConfig, ComplexOutcome, Criterion, DesiredResponse, Evaluation,
    MetricsConfig, RunInput, Simulator, SimulatorConfig, Termination, criterion_value,
    response_metrics,
};
use std::path::PathBuf;

/// ts, the simulation time and the criteria's upper limit (s).
const TS: f64 = 0.3;
/// Output points over [0, ts]: 0.5 ms apart.
const POINTS: usize = 601;
/// The desired response's time constant τd (s).
const TAU_D: f64 = 0.025;
/// The step of xi (mm), as in the model file.
const STEP_MM: f64 = 8.0;
/// The book's bounds: K1 (dimensionless), K2 (m³).
const BOUNDS: [(f64, f64); 2] = [(0.01, 0.05), (0.3e-3, 0.4e-3)];
/// The book's start, the range midpoints.
const START: [f64; 2] = [0.03, 0.35e-3];
/// β for ItAE (mm·s²): the book's 30E-6.
const BETA_ITAE: f64 = 30e-6;
/// β for the rise/overshoot/settling objective (dimensionless).
const BETA_RST: f64 = 0.01;

fn simulator() -> Simulator {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/servo_surrogate.hbm");
    let derived = hydrobond::derive_file(&path).unwrap_or_else(|e| panic!("{e}"));
    Simulator::new(&derived.state, &SimulatorConfig::default()).expect("the surrogate compiles")
}

/// X1(t) (mm), tabulated on the output grid.
fn desired() -> DesiredResponse {
    let n = POINTS - 1;
    DesiredResponse::Table(
        (0..=n)
            .map(|i| {
                let t = i as f64 * TS / n as f64;
                let x1 = STEP_MM * (1.0 - (1.0 + t / TAU_D) * (-t / TAU_D).exp());
                (t, x1)
            })
            .collect(),
    )
}

/// The response xo (mm) at `k = [K1, K2]` (K2 in m³), with its times (s).
fn response(sim: &Simulator, k: &[f64]) -> Result<(Vec<f64>, Vec<f64>), String> {
    let input = RunInput::new(TS)
        .with_points(POINTS)
        .with_parameter("K1", k[0])
        .with_parameter("K2", k[1]);
    let run = sim.run(&input).map_err(|e| e.to_string())?;
    let xo = run.column("xo").ok_or("no column xo")?;
    Ok((run.times.clone(), xo.iter().map(|x| x * 1e3).collect()))
}

/// ItAE of xo against X1 (mm·s²).
fn itae(desired: &DesiredResponse, times: &[f64], xo: &[f64]) -> Result<f64, String> {
    criterion_value(Criterion::Itae, desired, times, xo, TS).map_err(|e| e.to_string())
}

/// J = t_r/(10 ms) + t_s/(10 ms) + OS/(1 %) (dimensionless).
fn rise_overshoot_settling(times: &[f64], xo: &[f64]) -> Result<f64, String> {
    let config = MetricsConfig {
        reference: Some(0.0),
        steady_state: Some(STEP_MM),
        ..MetricsConfig::default()
    };
    let m = response_metrics(times, xo, &config).map_err(|e| e.to_string())?;
    let (rise, settling) = (m.rise_time.unwrap_or(TS), m.settling_time.unwrap_or(TS));
    Ok(rise / 0.01 + settling / 0.01 + m.overshoot_percent.unwrap_or(0.0))
}

/// The objective of one point: `objective(times, xo)` of its run.
fn evaluate<F>(sim: &Simulator, objective: &F, k: &[f64]) -> Evaluation
where
    F: Fn(&[f64], &[f64]) -> Result<f64, String>,
{
    match response(sim, k).and_then(|(t, x)| objective(&t, &x)) {
        Ok(value) => Evaluation::Feasible(value),
        Err(reason) => Evaluation::failed(reason),
    }
}

/// The objective at `k`, which must run.
fn value<F>(sim: &Simulator, objective: &F, k: &[f64]) -> f64
where
    F: Fn(&[f64], &[f64]) -> Result<f64, String>,
{
    let (t, x) = response(sim, k).expect("runs");
    objective(&t, &x).expect("a value")
}

/// The Complex search (σ = 6, from the midpoints, `beta`) driven by ask–tell: a batch (the
/// initial complex) is evaluated in parallel on scoped threads sharing the one Simulator.
fn search<F>(sim: &Simulator, beta: f64, objective: &F) -> ComplexOutcome
where
    F: Fn(&[f64], &[f64]) -> Result<f64, String> + Sync,
{
    let config = ComplexConfig {
        sigma: Some(6),
        beta,
        ..ComplexConfig::default()
    };
    let mut complex = Complex::new(&BOUNDS, &START, &config).expect("a valid search");
    loop {
        match complex.ask() {
            Ask::Evaluate(points) => {
                let results = std::thread::scope(|scope| {
                    let handles: Vec<_> = points
                        .iter()
                        .map(|k| scope.spawn(move || evaluate(sim, objective, k)))
                        .collect();
                    handles
                        .into_iter()
                        .map(|h| h.join().expect("an evaluation thread"))
                        .collect()
                });
                complex.tell(results).expect("one result per point");
            }
            Ask::Done(outcome) => return outcome,
        }
    }
}

fn print_outcome(name: &str, unit: &str, outcome: &ComplexOutcome) {
    println!(
        "{name}: {:?} after {} reflections ({} evaluations); spread {:.3e} {unit}",
        outcome.termination,
        outcome.reflections,
        outcome.evaluations,
        outcome.spread.unwrap_or(f64::NAN),
    );
    println!(
        "  centroid (the optimum): K1 = {:.4}, K2 = {:.4e} m^3; best point K1 = {:.4}, \
         K2 = {:.4e} m^3, {name} = {:.6e} {unit}",
        outcome.centroid[0],
        outcome.centroid[1],
        outcome.best[0],
        outcome.best[1],
        outcome.best_value,
    );
    for v in &outcome.complex {
        println!(
            "  vertex K1 = {:.5}, K2 = {:.5e} m^3: {:.6e} {unit}",
            v.point[0],
            v.point[1],
            v.value.unwrap_or(f64::NAN)
        );
    }
}

/// The book's §9.5 result, qualitatively, and the other criterion's optimum.
#[test]
fn complex_finds_the_itae_optimum_on_the_k2_lower_bound() {
    let sim = simulator();
    let desired = desired();
    let by_itae = |t: &[f64], x: &[f64]| itae(&desired, t, x);

    // The model at the midpoints: settled at the commanded 8 mm within ts (Fig. 9.5's scale).
    let (t, x) = response(&sim, &START).expect("runs");
    let final_mm = *x.last().expect("points");
    assert!((final_mm - STEP_MM).abs() < 0.01, "xo(ts) = {final_mm} mm");
    let m = response_metrics(&t, &x, &MetricsConfig::default()).expect("metrics");
    let settling = m.settling_time.expect("settles");
    assert!((0.1..0.3).contains(&settling), "settling {settling} s");
    let itae_mid = value(&sim, &by_itae, &START);
    println!("midpoints K1 = 0.03, K2 = 0.35e-3 m^3: ItAE = {itae_mid:.6e} mm*s^2");

    // ItAE: the book's set-up (σ = 6, midpoints, β = 30E-6).
    let opt = search(&sim, BETA_ITAE, &by_itae);
    print_outcome("ItAE", "mm*s^2", &opt);
    assert_eq!(opt.termination, Termination::Converged);
    let spread = opt.spread.expect("every vertex has a value");
    assert!(spread <= BETA_ITAE, "spread {spread}");
    // "Tens" of reflections (the book: 18): the search moved, and did not wander.
    assert!(
        (10..=60).contains(&opt.reflections),
        "{} reflections",
        opt.reflections
    );
    assert!(opt.best_value < 0.7 * itae_mid, "ItAE {}", opt.best_value);
    // K1 interior (observed 0.024), clearly away from the start and from both bounds.
    let (k1, k2) = (opt.centroid[0], opt.centroid[1]);
    assert!((0.02..0.028).contains(&k1), "K1 = {k1}");
    // K2 on its lower bound (within 1 % of the range): the non-modal case of Fig. 9.2c. Why:
    // K2 is the compressed volume, and near the optimum a smaller volume is better. It raises
    // the hydraulic natural frequency ωh = A/√(C·M) and the leakage damping Kc/C (C = Vt/4B),
    // so the lightly damped load mode (≈ 200 rad/s) dies out sooner, which ItAE's time weight
    // rewards. The loop's bandwidth is set by Kv = K1·Kq/A (≈ 24 1/s here), well below ωh, so
    // the effect is small (about 1 % of ItAE across the range) but one-signed: no interior
    // minimum in K2, and lowering the bound would help, as the book remarks.
    let (k2_min, k2_max) = BOUNDS[1];
    assert!(k2 - k2_min < 0.01 * (k2_max - k2_min), "K2 = {k2}");
    let along_k2: Vec<f64> = (0..=4)
        .map(|j| {
            value(
                &sim,
                &by_itae,
                &[k1, k2_min + 0.25 * j as f64 * (k2_max - k2_min)],
            )
        })
        .collect();
    println!("ItAE along K2 at K1 = {k1:.4}: {along_k2:.6?} mm*s^2");
    assert!(
        along_k2.windows(2).all(|w| w[0] < w[1]),
        "ItAE not increasing in K2: {along_k2:?}"
    );

    // The rise/overshoot/settling optimum, by the same Complex.
    let rst = search(&sim, BETA_RST, &rise_overshoot_settling);
    print_outcome("J(rise, overshoot, settling)", "", &rst);
    assert_eq!(rst.termination, Termination::Converged);
    let (r1, r2) = (rst.centroid[0], rst.centroid[1]);
    // Observed: the top of K1 (the fastest loop), K2 again at its lower bound. The surrogate
    // does not overshoot over this range at the smallest volume (its closed loop stays
    // overdamped while Kv ≤ 50 1/s is well below 2ζωh ≈ 150 1/s), so nothing checks the gain:
    // the fastest response wins. (The book's combined optimum, K1 = 0.0182, was below its
    // ItAE one; its plant overshot.)
    let (k1_min, k1_max) = BOUNDS[0];
    assert!(k1_max - r1 < 0.01 * (k1_max - k1_min), "K1 = {r1}");
    assert!(r2 - k2_min < 0.05 * (k2_max - k2_min), "K2 = {r2}");
    // The two optima differ, each better by its own measure.
    assert!((r1 - k1).abs() > 0.25 * (k1_max - k1_min));
    let itae_at_rst = value(&sim, &by_itae, &rst.centroid);
    let rst_at_itae = value(&sim, &rise_overshoot_settling, &opt.centroid);
    let rst_at_rst = value(&sim, &rise_overshoot_settling, &rst.centroid);
    let itae_at_opt = value(&sim, &by_itae, &opt.centroid);
    println!(
        "ItAE at the ItAE optimum {itae_at_opt:.6e}, at the J optimum {itae_at_rst:.6e} mm*s^2; \
         J at the J optimum {rst_at_rst:.3}, at the ItAE optimum {rst_at_itae:.3}"
    );
    assert!(itae_at_opt < 0.5 * itae_at_rst);
    assert!(rst_at_rst < 0.8 * rst_at_itae);

    // One compiled Simulator served every evaluation.
    let runs = 2 + along_k2.len() + opt.evaluations + rst.evaluations + 4;
    assert_eq!(sim.runs(), runs as u64);
}
