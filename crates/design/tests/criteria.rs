//! The Ch. 9 error criteria of an actual `Simulator` run: an RC lag answering a unit step,
//! against the desired unit step, matches the lag's closed forms to the grid's tolerance.

mod common;

use design::{Criterion, DesiredResponse, RunInput, Simulator, SimulatorConfig, criterion_value};

/// An RC lag: dPc/dt = (1 − Pc)/(R·C), τ = R·C = 1 s, Pc(0) = 0, so E = 1 − Pc = e^(−t/τ).
const LAG: &str = "param R = 2\nparam Cv = 0.5\nSe Ps effort = 1\nR Rl Pr = R*Q\nC Cl C = Cv\n\
    bond Ps -> 1:J [b1: P / Q] -> Rl [b2: Pr / Q]\nbond J -> Cl [b3: Pc / Q]\n";

#[test]
fn simulated_lag_criteria_match_the_closed_forms() {
    let simulator = Simulator::new(&common::state_model(LAG), &SimulatorConfig::default())
        .expect("the lag compiles");
    let ts = 25.0;
    let points = 2501; // h = 0.01 s
    let mut input = RunInput::new(ts).with_points(points);
    input.solve = solve::Config::with_tolerances(1e-10, 1e-12);
    let sim = simulator.run(&input).expect("the lag runs");
    let pc = sim.column("Pc").expect("Pc is an output");
    let tau = 1.0;
    let h = ts / (points - 1) as f64;
    let r = h / tau;
    let desired = DesiredResponse::unit_step();
    let cases = [
        (Criterion::Ise, tau / 2.0),
        (Criterion::Itse, tau * tau / 4.0),
        (Criterion::Istse, tau.powi(3) / 4.0),
        (Criterion::Iae, tau),
        (Criterion::Itae, tau * tau),
        // ∫ e^(2Kt)·e^(−2t/τ) dt = 1/(2/τ − 2K).
        (Criterion::Ixse { k: 0.25 }, 1.0 / (2.0 / tau - 0.5)),
        // ∫ [1 − e^(−2Kt)]·e^(−2t/τ) dt = τ/2 − 1/(2/τ + 2K).
        (
            Criterion::Imxse { k: 1.0 },
            tau / 2.0 - 1.0 / (2.0 / tau + 2.0),
        ),
    ];
    for (c, exact) in cases {
        let got = criterion_value(c, &desired, &sim.times, &pc, ts).expect("the criterion");
        let absolute = matches!(c, Criterion::Iae | Criterion::Itae);
        // The grid bound of `criterion_value`'s docs, plus the solver's error (rtol 1e-10)
        // and the tail beyond ts (below e^(−37)).
        let rel = if absolute {
            r * r / 8.0 * r.exp()
        } else {
            r * r / 4.0 * (2.0 * r).exp()
        };
        let tol = rel * exact + 1e-8;
        assert!(
            (got - exact).abs() <= tol,
            "{c}: {got} vs {exact} (tolerance {tol})"
        );
    }
    // The same run's CSV column, read back as a desired response, scores zero.
    let same = DesiredResponse::from_csv_text(&sim.to_csv(), "Pc").expect("the CSV parses");
    let zero = criterion_value(Criterion::Itae, &same, &sim.times, &pc, ts).expect("ItAE");
    assert!(zero.abs() < 1e-12, "{zero}");
}
