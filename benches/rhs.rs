//! The compiled right-hand side of the book's valve–cylinder–load system (Fig. 5.12d,
//! `examples/valve_cylinder_load.hbm`), in one run: the Cranelift JIT, a hand-written Rust RHS
//! of the same equations, and the reference interpreter (ns per evaluation); the compile
//! time from text to callable functions; and one full simulation (group `full_simulation`:
//! 0–0.5 s, rtol 1e-6, atol 1e-9, 501 output times, hydrobond's Dopri5 and Stiff on the JIT RHS
//! and Jacobian). The same simulation against diffsol is in `bench-peers/diffsol`.
//!
//! The reduced model is
//! `dXm_dot/dt = (A*Pa - Kf*Xm_dot)/Im`, `dPa/dt = (K*Xv*ssqrt(Ps - Pa) - A*Xm_dot)/Ca`
//! with the spool displacement `Xv = ramp(t, 10 ms, 50 ms, 0, 2 mm)` and the derived parameter
//! `Ca = V0/B` (computed once by the prelude).
//! The hand-written RHS is called through a function pointer and reads its parameters from a
//! slice, as the compiled one does, so it is a fair baseline; both go through `black_box`.
//!
//! Run with `cargo bench --bench rhs` (`-- full_simulation` for that group alone). Each RHS
//! sample evaluates [`POINTS`] points (before, during and after the ramp), so criterion's
//! "elem/s" is evaluations per second.

use codegen::{Backend, CompiledModel, ModelConfig};
use criterion::{Criterion, Throughput, criterion_group};
use expr::func;
use std::hint::black_box;
use std::time::Duration;

const MODEL: &str = include_str!("../examples/valve_cylinder_load.hbm");
const POINTS: usize = 16;

/// Model text to a state model: parse, bond graph, causality, equation set, reduction.
fn state_model(text: &str) -> algebra::StateModel {
    let graph = model::build_source("valve_cylinder_load.hbm", text).expect("the example parses");
    let causal = causality::assign(&graph);
    let set = algebra::derive(&graph, &causal).expect("the example derives");
    algebra::reduce(&set).expect("the example reduces")
}

type HandRhs = fn(f64, &[f64], &[f64], &mut [f64]);

/// The same equations by hand, as one would write them for speed: the reciprocals of the
/// inertia and the capacitance are computed once with the parameters, not divided by on every
/// call. `p` is `A, B, Im, K, Kf, Ps, V0, Ca, 1/Im, 1/Ca` (the compiled model's parameter
/// order, asserted below), `x` is `Xm_dot, Pa`.
#[inline(never)]
fn hand_written(t: f64, x: &[f64], p: &[f64], dxdt: &mut [f64]) {
    let (a, k, kf, ps, inv_im, inv_ca) = (p[0], p[3], p[4], p[5], p[8], p[9]);
    let (v, pa) = (x[0], x[1]);
    let xv = func::ramp(t, 0.01, 0.05, 0.0, 0.002);
    dxdt[0] = (a * pa - kf * v) * inv_im;
    dxdt[1] = (k * xv * func::ssqrt(ps - pa) - a * v) * inv_ca;
}

fn points() -> Vec<(f64, [f64; 2])> {
    (0..POINTS)
        .map(|i| {
            let f = i as f64 / POINTS as f64;
            (0.1 * f, [0.08 * f, 1.4e7 * f])
        })
        .collect()
}

/// The model compiled as a `design::Simulator` compiles it: with `solve`'s tableau for the
/// fused Dormand–Prince stages (compiled on their first call).
fn compiled(model: &algebra::StateModel, backend: Backend) -> CompiledModel {
    let config = ModelConfig {
        fused_stages: Some(design::fused_tableau()),
        ..ModelConfig::with_backend(backend)
    };
    CompiledModel::new(model, &config).expect("the example compiles")
}

fn rhs(c: &mut Criterion) {
    let model = state_model(MODEL);
    assert_eq!(model.state_names(), ["Xm_dot", "Pa"]);
    let jit = compiled(&model, Backend::Jit);
    assert_eq!(
        jit.parameter_names(),
        ["A", "B", "Im", "K", "Kf", "Ps", "V0", "Ca", "1/Im", "1/Ca"]
    );
    let interpreter = compiled(&model, Backend::Interpreter);
    let mut ws = jit.workspace();
    let mut p = vec![0.0; jit.parameter_names().len()];
    jit.prelude(jit.default_parameters(), &mut p, &mut ws)
        .expect("lengths match");
    let points = points();
    let hand: HandRhs = hand_written;
    // The three agree bit for bit before anything is timed.
    let mut interpreter_ws = interpreter.workspace();
    for (t, x) in &points {
        let (mut a, mut b, mut h) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        jit.rhs(*t, x, &p, &mut a, &mut ws).expect("lengths match");
        interpreter
            .rhs(*t, x, &p, &mut b, &mut interpreter_ws)
            .expect("lengths match");
        hand(*t, x, &p, &mut h);
        assert_eq!(a.map(f64::to_bits), h.map(f64::to_bits));
        assert_eq!(b.map(f64::to_bits), h.map(f64::to_bits));
    }
    let mut group = c.benchmark_group("valve_cylinder_rhs");
    group.throughput(Throughput::Elements(POINTS as u64));
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    let mut dx = [0.0; 2];
    group.bench_function("jit", |bench| {
        bench.iter(|| {
            for (t, x) in black_box(&points) {
                jit.rhs(*t, x, &p, &mut dx, &mut ws).expect("lengths match");
                black_box(&dx);
            }
        })
    });
    group.bench_function("hand_written", |bench| {
        let hand = black_box(hand);
        bench.iter(|| {
            for (t, x) in black_box(&points) {
                hand(*t, x, &p, &mut dx);
                black_box(&dx);
            }
        })
    });
    group.bench_function("interpreter", |bench| {
        bench.iter(|| {
            for (t, x) in black_box(&points) {
                interpreter
                    .rhs(*t, x, &p, &mut dx, &mut interpreter_ws)
                    .expect("lengths match");
                black_box(&dx);
            }
        })
    });
    group.finish();
}

fn compile_time(c: &mut Criterion) {
    let model = state_model(MODEL);
    let mut group = c.benchmark_group("valve_cylinder_compile");
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(5));
    // Everything from the model file's text to callable JIT functions.
    group.bench_function("model_text_to_jit", |bench| {
        bench.iter(|| compiled(&state_model(black_box(MODEL)), Backend::Jit))
    });
    // The code generator alone: state model to callable JIT functions (prelude, RHS, outputs,
    // Jacobian in one module).
    group.bench_function("state_model_to_jit", |bench| {
        bench.iter(|| compiled(black_box(&model), Backend::Jit))
    });
    // The same plus the fused Dormand–Prince stages, which compile on their first call.
    group.bench_function("state_model_to_jit_with_fused_stages", |bench| {
        bench.iter(|| {
            let jit = compiled(black_box(&model), Backend::Jit);
            let n = jit.n_states();
            let p = vec![0.0; jit.parameter_names().len()];
            let (x, tol, mut out) = (vec![0.0; n], vec![1e-6; n], vec![0.0; 7 * n + 1]);
            let times = (0.0, 1e-3, 1e-3);
            let done = jit.dopri5_stages(times, &x, &x, &p, (&tol, &tol), &mut out);
            assert_eq!(done.ok(), Some(true));
            jit
        })
    });
    group.bench_function("state_model_to_interpreter", |bench| {
        bench.iter(|| compiled(black_box(&model), Backend::Interpreter))
    });
    group.finish();
}

/// One full simulation of the model: 0–0.5 s (the spool ramps over 10–60 ms; the 1.1 kHz
/// hydraulic mode has decayed and the velocity settled by 0.5 s), rtol 1e-6, atol 1e-9, output
/// every millisecond, from the model's initial state; ns per simulation. Steps land on the
/// spool ramp's corners (the compiled model's stop times) and Dopri5 takes the fused compiled
/// stages, as in `hydrobond simulate`.
fn full_simulation(c: &mut Criterion) {
    let model = state_model(MODEL);
    let jit = compiled(&model, Backend::Jit);
    let mut ws = jit.workspace();
    let mut p = vec![0.0; jit.parameter_names().len()];
    jit.prelude(jit.default_parameters(), &mut p, &mut ws)
        .expect("lengths match");
    let mut x0 = vec![0.0; jit.n_states()];
    jit.initial_state(&p, &mut x0, &mut ws)
        .expect("lengths match");
    let x0 = x0.as_slice();
    // The one adapter, fused stages from the first step.
    let rhs = design::CompiledRhs::new(&jit, &p, &mut ws).with_fused_stages_after(Some(0), 0);
    let grid = solve::uniform_grid(0.0, 0.5, 501);
    let config = solve::Config::with_tolerances(1e-6, 1e-9);
    let mut group = c.benchmark_group("full_simulation");
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    for (name, solver) in [
        ("dopri5_jit", solve::Solver::Dopri5),
        ("stiff_jit", solve::Solver::Stiff),
    ] {
        let traj = solve::solve(&rhs, x0, &grid, solver, &config).expect("the simulation runs");
        let v_end = traj.final_state().expect("a final state")[0];
        // The flow-limited steady velocity, A·v = K·Xv·sqrt(Ps − Kf·v/A) (≈ 0.069 m/s).
        assert!((v_end - 0.0687).abs() < 1e-3, "{name}: v(0.5 s) = {v_end}");
        group.bench_function(name, |bench| {
            bench.iter(|| solve::solve(&rhs, black_box(x0), &grid, solver, &config))
        });
    }
    group.finish();
}

/// The per-run overhead of `design::Simulator::run` over a bare `solve::solve` on the same
/// compiled model (the simulator's own): the same 0–0.5 s Dopri5 run with fused stages from
/// the first step. `run` also resets the work space, evaluates the prelude and the initial
/// values, and computes the model's 10 output variables on each of the 501 output times.
fn simulator_overhead(c: &mut Criterion) {
    let model = state_model(MODEL);
    let config = design::SimulatorConfig {
        fuse_after: Some(0),
        ..design::SimulatorConfig::default()
    };
    let simulator = design::Simulator::new(&model, &config).expect("the example compiles");
    let input = design::RunInput::new(0.5).with_points(501);
    let input = design::RunInput {
        solve: solve::Config::with_tolerances(1e-6, 1e-9),
        ..input
    };
    let mut group = c.benchmark_group("simulator_run");
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    group.bench_function("bare_solve", |bench| {
        bench.iter(|| bare_solve(&simulator, black_box(&input)))
    });
    group.bench_function("simulator_run", |bench| {
        bench.iter(|| {
            simulator
                .run(black_box(&input))
                .expect("the simulation runs")
        })
    });
    group.finish();
}

/// `solve::solve` on the simulator's compiled model with the default parameters.
fn bare_solve(simulator: &design::Simulator, input: &design::RunInput) -> solve::Trajectory {
    let jit = simulator.model();
    let mut ws = jit.workspace();
    let mut p = vec![0.0; jit.parameter_names().len()];
    jit.prelude(jit.default_parameters(), &mut p, &mut ws)
        .expect("lengths match");
    let mut x0 = vec![0.0; jit.n_states()];
    jit.initial_state(&p, &mut x0, &mut ws)
        .expect("lengths match");
    let rhs = design::CompiledRhs::new(jit, &p, &mut ws).with_fused_stages_after(Some(0), 0);
    let grid = solve::uniform_grid(0.0, input.t_end, input.points);
    solve::solve(&rhs, &x0, &grid, input.solver, &input.solve).expect("the simulation runs")
}

/// The same two, interleaved (bare, run, bare, …), best of many: the ratio in one run.
fn interleaved_overhead() {
    let model = state_model(MODEL);
    let config = design::SimulatorConfig {
        fuse_after: Some(0),
        ..design::SimulatorConfig::default()
    };
    let simulator = design::Simulator::new(&model, &config).expect("the example compiles");
    let input = design::RunInput {
        solve: solve::Config::with_tolerances(1e-6, 1e-9),
        ..design::RunInput::new(0.5).with_points(501)
    };
    let mut best = [f64::INFINITY; 2];
    for _ in 0..200 {
        let start = std::time::Instant::now();
        black_box(bare_solve(&simulator, &input));
        best[0] = best[0].min(start.elapsed().as_secs_f64() * 1e6);
        let start = std::time::Instant::now();
        black_box(simulator.run(&input).expect("the simulation runs"));
        best[1] = best[1].min(start.elapsed().as_secs_f64() * 1e6);
    }
    println!(
        "interleaved best of 200: bare solve {:.1} us, Simulator::run {:.1} us; run / bare = {:.3}",
        best[0],
        best[1],
        best[1] / best[0]
    );
}

/// Nanoseconds per evaluation of each RHS, measured interleaved (JIT, hand-written, interpreter,
/// JIT, …) and taking each one's best of many short batches, so that load from other processes
/// on a shared machine hits all three alike; printed with the ratios.
fn interleaved_ratios() {
    let model = state_model(MODEL);
    let jit = compiled(&model, Backend::Jit);
    let interpreter = compiled(&model, Backend::Interpreter);
    let (mut ws, mut interpreter_ws) = (jit.workspace(), interpreter.workspace());
    let mut p = vec![0.0; jit.parameter_names().len()];
    jit.prelude(jit.default_parameters(), &mut p, &mut ws)
        .expect("lengths match");
    let points = points();
    let hand: HandRhs = black_box(hand_written);
    let mut dx = [0.0; 2];
    let mut batch = |which: usize, ws: &mut codegen::Workspace, iws: &mut codegen::Workspace| {
        const REPEAT: usize = 2_000;
        let start = std::time::Instant::now();
        for _ in 0..REPEAT {
            for (t, x) in black_box(&points) {
                match which {
                    0 => jit.rhs(*t, x, &p, &mut dx, ws).expect("lengths match"),
                    1 => hand(*t, x, &p, &mut dx),
                    _ => interpreter
                        .rhs(*t, x, &p, &mut dx, iws)
                        .expect("lengths match"),
                }
                black_box(&dx);
            }
        }
        start.elapsed().as_secs_f64() * 1e9 / (REPEAT * POINTS) as f64
    };
    let mut best = [f64::INFINITY; 3];
    for _ in 0..300 {
        for (which, b) in best.iter_mut().enumerate() {
            *b = b.min(batch(which, &mut ws, &mut interpreter_ws));
        }
    }
    let [jit_ns, hand_ns, interpreter_ns] = best;
    println!(
        "interleaved best of 300 batches: jit {jit_ns:.2} ns, hand-written {hand_ns:.2} ns, interpreter {interpreter_ns:.2} ns per evaluation"
    );
    println!(
        "ratios: jit / hand-written = {:.2} (target <= 1.15), interpreter / jit = {:.1} (target >= 20)",
        jit_ns / hand_ns,
        interpreter_ns / jit_ns
    );
}

criterion_group!(
    benches,
    rhs,
    compile_time,
    full_simulation,
    simulator_overhead
);

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    // With a filter (`cargo bench --bench rhs -- jit`) or `--list`, only criterion's part runs.
    let plain = std::env::args().skip(1).all(|a| a == "--bench");
    if plain {
        interleaved_ratios();
        interleaved_overhead();
    }
}
