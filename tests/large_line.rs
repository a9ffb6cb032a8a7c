//! End-to-end on a large model: a lumped hydraulic line of 1 000 segments (2 001 states), built
//! through the graph API as `benches/derive.rs` builds it, derived, compiled and simulated with
//! the stiff method, whose iteration matrix then goes through the sparse LU.
//!
//! The line: `Sf → 0(C0) → 1(R0, I0) → 0(C1) → … → 0(C1000) → R(load)`, with a constant inflow
//! from t = 0. Checked: the sparse path is taken, the pressure wave reaches the far end, and
//! volume is conserved (what flowed in is what is stored plus what left through the load).

#[path = "common/lumped_line.rs"]
mod lumped_line;

use hydrobond::causality;
use hydrobond::solve::Solver;
use hydrobond::{Checked, Derived, SimulationConfig, simulate};
use lumped_line::{LineParameters, lumped_line};

const SEGMENTS: usize = 1_000;
/// Per segment: compliance (m³/Pa), resistance (Pa·s/m³), inertance (Pa·s²/m³).
const C: f64 = 1e-13;
const R: f64 = 1e6;
const I: f64 = 1e3;
/// The load resistance at the far end and the inflow (m³/s).
const R_LOAD: f64 = 1e9;
const Q_IN: f64 = 1e-4;

fn line() -> graph::BondGraph {
    lumped_line(
        SEGMENTS,
        LineParameters {
            c: C,
            r: R,
            i: I,
            r_load: R_LOAD,
            q_in: Q_IN,
        },
    )
}

fn derived() -> Derived {
    let graph = line();
    let causal = causality::assign(&graph);
    assert!(causal.is_valid(), "the line has no causal conflicts");
    let equations = hydrobond::algebra::derive(&graph, &causal).expect("the line derives");
    let state = hydrobond::algebra::reduce(&equations).expect("the line reduces");
    Derived {
        checked: Checked { graph, causal },
        equations,
        state,
    }
}

#[test]
fn a_thousand_segment_line_fills_with_volume_conserved() {
    let start = std::time::Instant::now();
    let derived = derived();
    let n = derived.state.states.len();
    assert_eq!(n, 2 * SEGMENTS + 1);
    let derive_time = start.elapsed();
    let t_end = 0.02;
    let sim = simulate(
        &derived,
        &SimulationConfig {
            t_end,
            points: 401,
            solver: Solver::Stiff,
            solve: hydrobond::solve::Config::with_tolerances(1e-5, 1e-10),
            ..SimulationConfig::default()
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let traj = &sim.trajectory;
    let s = traj.stats;
    eprintln!(
        "line of {SEGMENTS} segments ({n} states): derived in {derive_time:?}, simulated in {:?}: \
         {} steps ({} rejected), {} RHS calls, {} Jacobians, {} LU ({} sparse)",
        start.elapsed() - derive_time,
        s.steps_accepted,
        s.steps_rejected,
        s.rhs_calls,
        s.jacobian_calls,
        s.lu_factorisations,
        s.sparse_factorisations
    );
    assert!(s.sparse_factorisations > 0);
    assert_eq!(s.sparse_factorisations, s.lu_factorisations);

    // The capacitors' pressures are the effort states; the far end's is C1000's bond, b5002.
    let pressures: Vec<usize> = (0..n)
        .filter(|&i| traj.names[i].starts_with("e_"))
        .collect();
    assert_eq!(pressures.len(), SEGMENTS + 1);
    let far = traj
        .names
        .iter()
        .position(|name| name == &format!("e_b{}", 5 * SEGMENTS + 2))
        .expect("the far end's pressure is a state");
    let far_end: Vec<f64> = traj.rows().map(|row| row[far]).collect();
    // The wave needs about SEGMENTS·√(I·C) = 10 ms to cross; before that the far end is quiet,
    // after it the far end's pressure rises.
    let mean = Q_IN * t_end / (C * (SEGMENTS + 1) as f64);
    let at = |t: f64| far_end[((t / t_end) * 400.0).round() as usize];
    assert!(
        at(0.004).abs() < 1e-6 * mean,
        "far end at 4 ms: {}",
        at(0.004)
    );
    assert!(
        at(t_end) > 0.1 * mean,
        "far end {} Pa, mean {mean} Pa",
        at(t_end)
    );
    assert!(at(t_end) > at(0.75 * t_end) && at(0.75 * t_end) > at(0.5 * t_end));

    // Volume balance: ∫Q_in dt = C·ΣP(t_end) + ∫P_far/R_load dt (trapezoid on the grid).
    let stored: f64 = pressures
        .iter()
        .map(|&i| C * traj.states[(400) * n + i])
        .sum();
    let dt = t_end / 400.0;
    let out: f64 = far_end
        .windows(2)
        .map(|w| 0.5 * (w[0] + w[1]) * dt / R_LOAD)
        .sum();
    let inflow = Q_IN * t_end;
    eprintln!(
        "far end {:.4e} Pa (mean {mean:.4e} Pa); stored {stored:.6e} m³ + out {out:.6e} m³ = {:.6e} m³, in {inflow:.6e} m³",
        at(t_end),
        stored + out
    );
    assert!(
        ((stored + out) - inflow).abs() < 1e-4 * inflow,
        "stored {stored} + out {out} against in {inflow}"
    );
}
