//! Compile once, run many: 1 000 runs of the valve–cylinder model with different viscous
//! friction `Kf`, from two threads, after one compile; each run equals a fresh simulator's.

mod common;

use design::{RunInput, Simulator, SimulatorConfig};

fn input(k: usize) -> RunInput {
    // Kf from 0.8 to 2.4 kN·s/m around the book's 1.57 kN·s/m (Table 8.7).
    let kf = 800.0 + 1600.0 * (k as f64 / 999.0);
    RunInput::new(0.5).with_points(101).with_parameter("Kf", kf)
}

// The only test in this binary, so the process-wide compile counter sees no other test.
#[test]
fn a_thousand_runs_from_two_threads_after_one_compile() {
    let state = common::state_model(common::VALVE_CYLINDER);
    let before = codegen::compilations();
    let simulator = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
    assert_eq!(
        codegen::compilations() - before,
        1,
        "Simulator::new compiles once"
    );

    let runs: Vec<(usize, design::Simulation)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..2)
            .map(|worker| {
                let simulator = &simulator;
                scope.spawn(move || {
                    (worker..1000)
                        .step_by(2)
                        .map(|k| (k, simulator.run(&input(k)).expect("the run succeeds")))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().expect("the worker does not panic"))
            .collect()
    });
    assert_eq!(runs.len(), 1000);
    assert_eq!(simulator.runs(), 1000);
    // One compile of the model, and one of its fused Dormand–Prince stages once the runs
    // together passed FUSE_AFTER_CALLS evaluations; nothing per run.
    let calls: u64 = runs.iter().map(|(_, s)| s.stats().rhs_calls).sum();
    assert!(calls > design::FUSE_AFTER_CALLS, "{calls}");
    assert_eq!(codegen::compilations() - before, 2);
    // Over a thousand evaluations a run: all but the first hundred or so runs take the fused stages.
    let fused_runs = runs
        .iter()
        .filter(|(_, s)| s.stats().fused_attempts > 0)
        .count();
    assert!(fused_runs > 600, "{fused_runs} runs took the fused stages");

    // The parameter reached the runs: the chamber pressure holding the friction force,
    // Pa ≈ Kf·v/A, is about three times higher at Kf = 2.4 kN·s/m than at 0.8 kN·s/m.
    let pa_end = |sim: &design::Simulation| sim.column("Pa").and_then(|c| c.last().copied());
    let mut by_k: Vec<_> = runs.iter().collect();
    by_k.sort_by_key(|(k, _)| *k);
    let first = pa_end(&by_k[0].1).expect("a pressure");
    let last = pa_end(&by_k[999].1).expect("a pressure");
    assert!(last > 2.5 * first && first > 0.0, "{first} {last}");

    // Run k equals a fresh simulator's first run with the same input, bit for bit (the fresh
    // one takes no fused stages: its run is far below FUSE_AFTER_CALLS evaluations).
    for k in [0, 1, 2, 317, 500, 998, 999] {
        let fresh = Simulator::new(&state, &SimulatorConfig::default()).expect("compiles");
        let alone = fresh.run(&input(k)).expect("the run succeeds");
        assert_eq!(alone.stats().fused_attempts, 0);
        let (_, shared) = by_k[k];
        assert_eq!(common::bits(shared), common::bits(&alone), "run {k}");
        assert_eq!(shared.trajectory.stops, alone.trajectory.stops);
    }
}
