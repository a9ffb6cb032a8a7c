//! One full simulation of the valve–cylinder–load model (Fig. 5.12d, compiled by hydrobond's
//! pipeline to the Cranelift JIT), 0–0.5 s, rtol 1e-6, atol 1e-9, 501 output times, in one run:
//! hydrobond Dopri5 and Stiff (Rodas4) against diffsol Tsit45 and BDF, all on the same JIT RHS
//! (and Jacobian), then the same on a hand-written RHS.
//!
//! After criterion's output a summary prints, per method: time per simulation (best of many
//! interleaved batches, so other load on the machine hits every method alike), steps, rejected
//! steps, RHS and Jacobian calls, the solver's own time per RHS call, and the error against a
//! tight-tolerance reference (hydrobond Dopri5, rtol 1e-12, atol 1e-15), over the grid and at
//! the final time; then the ratio diffsol-fastest / hydrobond-Dopri5 against the 3× target, and
//! a work–precision sweep (each method at several rtol) so accuracy can be matched.
//!
//! Run: `cd bench-peers/diffsol && cargo bench` (`cargo bench -- --summary-only` skips criterion).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use hydrobond_bench_diffsol::{
    Accuracy, Equations, Hand, Jit, Method, Run, Setup, accuracy, prepare, reference,
};

const RTOL: f64 = 1e-6;
const ATOL: f64 = 1e-9;

fn criterion_groups(c: &mut Criterion, setup: &Setup) {
    let jit = Jit::new(&setup.model);
    let hand = Hand::new(setup);
    let mut group = c.benchmark_group("full_simulation_0.5s_rtol1e-6");
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    for method in Method::ALL {
        let mut sim = prepare(setup, &jit, method, RTOL, ATOL);
        group.bench_function(format!("{}/jit", method.name()), |b| {
            b.iter(|| black_box(sim.run()))
        });
    }
    for method in Method::ALL {
        let mut sim = prepare(setup, &hand, method, RTOL, ATOL);
        group.bench_function(format!("{}/hand_written", method.name()), |b| {
            b.iter(|| black_box(sim.run()))
        });
    }
    group.finish();
}

/// Best time per call of each closure over `rounds` rounds of one batch each, interleaved.
fn interleaved_best(rounds: usize, reps: u32, fs: &mut [&mut dyn FnMut()]) -> Vec<Duration> {
    let mut best = vec![Duration::MAX; fs.len()];
    for _ in 0..rounds {
        for (f, b) in fs.iter_mut().zip(best.iter_mut()) {
            let start = Instant::now();
            for _ in 0..reps {
                f();
            }
            *b = (*b).min(start.elapsed() / reps);
        }
    }
    best
}

/// ns per RHS evaluation of `eq` at points along the trajectory: `(throughput, latency)`, the
/// latter with each call's input depending on the previous call's output, as in an integrator's
/// stages.
fn rhs_ns<E: Equations>(setup: &Setup, eq: &E, reference: &Run) -> (f64, f64) {
    let points: Vec<(f64, [f64; 2])> = setup
        .grid
        .iter()
        .zip(reference.states.chunks_exact(2))
        .map(|(t, x)| (*t, [x[0], x[1]]))
        .collect();
    let mut dx = [0.0; 2];
    let mut dy = [0.0; 2];
    let best = interleaved_best(
        50,
        20,
        &mut [
            &mut || {
                for (t, x) in black_box(&points) {
                    eq.rhs(*t, x, &setup.p, &mut dx);
                    black_box(&dx);
                }
            },
            &mut || {
                for (t, x) in black_box(&points) {
                    let y = [x[0] + 1e-300 * dy[0], x[1] + 1e-300 * dy[1]];
                    eq.rhs(*t, &y, &setup.p, &mut dy);
                }
                black_box(&dy);
            },
        ],
    );
    let per = |d: Duration| d.as_secs_f64() * 1e9 / points.len() as f64;
    (per(best[0]), per(best[1]))
}

struct Row {
    label: String,
    method: Method,
    time: Duration,
    run: Run,
    acc: Accuracy,
}

fn table(rows: &[Row], rhs_ns: f64) {
    println!(
        "  {:<32} {:>10} {:>6} {:>5} {:>7} {:>5} {:>10} {:>8} {:>8} {:>5} {:>8} {:>8} {:>8} {:>8}",
        "method",
        "time/sim",
        "steps",
        "rej",
        "RHS",
        "jac",
        "own ns/RHS",
        "max v",
        "max Pa",
        "at ms",
        "late v",
        "late Pa",
        "final v",
        "final Pa"
    );
    for r in rows {
        let own =
            (r.time.as_secs_f64() * 1e9 - r.run.rhs_calls as f64 * rhs_ns) / r.run.rhs_calls as f64;
        println!(
            "  {:<32} {:>7.1} µs {:>6} {:>5} {:>7} {:>5} {:>10.1} {:>8.1e} {:>8.1e} {:>5} {:>8.1e} {:>8.1e} {:>8.1e} {:>8.1e}",
            r.label,
            r.time.as_secs_f64() * 1e6,
            r.run.steps,
            r.run.rejected,
            r.run.rhs_calls,
            r.run.jac_calls,
            own,
            r.acc.max_rel[0],
            r.acc.max_rel[1],
            r.acc.argmax[1],
            r.acc.late_rel[0],
            r.acc.late_rel[1],
            r.acc.final_rel[0],
            r.acc.final_rel[1]
        );
    }
}

fn measure<E: Equations>(
    setup: &Setup,
    eq: &E,
    reference: &Run,
    label: &str,
    configs: &[(Method, f64)],
) -> Vec<Row> {
    let mut sims: Vec<_> = configs
        .iter()
        .map(|&(m, rtol)| prepare(setup, eq, m, rtol, ATOL * rtol / RTOL))
        .collect();
    let runs: Vec<Run> = sims.iter_mut().map(|s| s.run()).collect();
    let mut closures: Vec<Box<dyn FnMut() + '_>> = sims
        .iter_mut()
        .map(|s| Box::new(move || drop(black_box(s.run()))) as Box<dyn FnMut()>)
        .collect();
    let mut refs: Vec<&mut dyn FnMut()> = closures.iter_mut().map(|c| &mut **c as _).collect();
    let times = interleaved_best(30, 10, &mut refs);
    configs
        .iter()
        .zip(runs)
        .zip(times)
        .map(|((&(method, rtol), run), time)| Row {
            label: format!("{} {label} rtol {rtol:.0e}", method.name()),
            method,
            acc: accuracy(&run, reference),
            time,
            run,
        })
        .collect()
}

fn summary(setup: &Setup) {
    let reference = reference(setup);
    let jit = Jit::new(&setup.model);
    let hand = Hand::new(setup);
    // The JIT and the hand-written equations agree (RHS and Jacobian) along the trajectory.
    for (t, x) in setup.grid.iter().zip(reference.states.chunks_exact(2)) {
        let (mut a, mut b, mut ja, mut jb) = ([0.0; 2], [0.0; 2], [0.0; 4], [0.0; 4]);
        jit.rhs(*t, x, &setup.p, &mut a);
        hand.rhs(*t, x, &setup.p, &mut b);
        jit.jacobian(*t, x, &setup.p, &mut ja);
        hand.jacobian(*t, x, &setup.p, &mut jb);
        assert_eq!(a, b, "rhs at t = {t}");
        for (u, w) in ja.iter().zip(&jb) {
            assert!(
                (u - w).abs() <= 1e-12 * w.abs(),
                "jacobian at t = {t}: {ja:?} vs {jb:?}"
            );
        }
    }
    let (v_end, pa_end) = (
        reference.states[2 * (setup.grid.len() - 1)],
        reference.states[2 * setup.grid.len() - 1],
    );
    println!(
        "\nsummary: valve–cylinder–load (2 states: Xm_dot, Pa), 0–{} s, {} output times, x0 = {:?}",
        hydrobond_bench_diffsol::T_END,
        setup.grid.len(),
        setup.x0
    );
    println!(
        "reference: hydrobond Dopri5 rtol 1e-12 atol 1e-15 ({} steps); v(T) = {v_end:.9} m/s, Pa(T) = {pa_end:.6} Pa",
        reference.steps
    );
    let check =
        hydrobond_bench_diffsol::simulate(setup, &hand, Method::DiffsolTsit45, 1e-11, 1e-14);
    println!(
        "reference check: diffsol Tsit45 at rtol 1e-11 differs from it by {:.1e} (max over the grid, relative to peak)",
        accuracy(&check, &reference).max()
    );
    let (jit_tp, jit_ns) = rhs_ns(setup, &jit, &reference);
    let (hand_tp, hand_ns) = rhs_ns(setup, &hand, &reference);
    println!(
        "RHS alone (incl. the wrapper's counter), throughput / dependent chain: JIT {jit_tp:.1} / {jit_ns:.1} ns, \
         hand-written {hand_tp:.1} / {hand_ns:.1} ns per call"
    );
    println!(
        "errors: max over the grid of |x − ref| / peak |ref| (\"at ms\": where, for Pa; \"late\": over t ≥ 0.1 s only), and |x(T) − ref(T)| / |ref(T)|; \
         own ns/RHS = (time/sim − RHS calls × dependent-chain RHS ns) / RHS calls"
    );
    let at = |r: f64| Method::ALL.map(|m| (m, r));
    println!("\nrtol 1e-6, atol 1e-9, JIT RHS:");
    let jit_rows = measure(setup, &jit, &reference, "jit", &at(RTOL));
    table(&jit_rows, jit_ns);
    println!("\nrtol 1e-6, atol 1e-9, hand-written RHS:");
    let hand_rows = measure(setup, &hand, &reference, "hand", &at(RTOL));
    table(&hand_rows, hand_ns);

    let get =
        |rows: &[Row], m: Method| rows.iter().find(|r| r.method == m).map(|r| (r.time, r.acc));
    let (dopri, dopri_acc) = get(&jit_rows, Method::HydrobondDopri5).expect("row");
    let (fastest, fastest_time, fastest_acc) = [
        Method::DiffsolTsit45,
        Method::DiffsolTsit45Stops,
        Method::DiffsolBdf,
    ]
    .into_iter()
    .filter_map(|m| get(&jit_rows, m).map(|(t, a)| (m, t, a)))
    .min_by_key(|(_, t, _)| *t)
    .expect("rows");
    let ratio = fastest_time.as_secs_f64() / dopri.as_secs_f64();
    println!(
        "\nratio (JIT RHS, rtol 1e-6): {} / hydrobond_dopri5 = {ratio:.2}× (target ≥ 3×: {}); \
         max error {:.1e} vs {:.1e} ({})",
        fastest.name(),
        if ratio >= 3.0 { "met" } else { "missed" },
        fastest_acc.max(),
        dopri_acc.max(),
        if dopri_acc.max() <= fastest_acc.max() {
            "hydrobond equal or better"
        } else {
            "hydrobond less accurate"
        }
    );
    for m in [
        Method::HydrobondStiff,
        Method::DiffsolTsit45,
        Method::DiffsolTsit45Stops,
        Method::DiffsolBdf,
    ] {
        let (t, _) = get(&jit_rows, m).expect("row");
        println!(
            "  {} / hydrobond_dopri5 = {:.2}×",
            m.name(),
            t.as_secs_f64() / dopri.as_secs_f64()
        );
    }

    // Work–precision: the same accuracy may need a different rtol in each library.
    println!("\nwork–precision, JIT RHS (atol scaled with rtol, atol = 1e-3·rtol):");
    let sweep: Vec<(Method, f64)> = [1e-5, 1e-6, 5e-7, 2e-7, 1e-7, 1e-8]
        .into_iter()
        .flat_map(|r| {
            [
                (Method::HydrobondDopri5, r),
                (Method::DiffsolTsit45, r),
                (Method::DiffsolTsit45Stops, r),
            ]
        })
        .chain(
            [1e-5, 1e-6, 1e-7]
                .into_iter()
                .flat_map(|r| [(Method::HydrobondStiff, r), (Method::DiffsolBdf, r)]),
        )
        .collect();
    let rows = measure(setup, &jit, &reference, "jit", &sweep);
    table(&rows, jit_ns);
    // At matched accuracy: the loosest hydrobond Dopri5 run at least as accurate (max over the
    // grid, worse state) as diffsol's fastest at rtol 1e-6.
    let matched = rows
        .iter()
        .filter(|r| r.method == Method::HydrobondDopri5 && r.acc.max() <= fastest_acc.max())
        .min_by_key(|r| r.time);
    if let Some(r) = matched {
        println!(
            "\nat matched accuracy: {} rtol 1e-6 ({:.1} µs, max error {:.1e}) / {} ({:.1} µs, max error {:.1e}) = {:.2}×",
            fastest.name(),
            fastest_time.as_secs_f64() * 1e6,
            fastest_acc.max(),
            r.label,
            r.time.as_secs_f64() * 1e6,
            r.acc.max(),
            fastest_time.as_secs_f64() / r.time.as_secs_f64()
        );
    }
}

/// `--profile NAME`: run one method (JIT RHS, rtol 1e-6) for about 10 s, for `perf record`.
fn profile(setup: &Setup, name: &str) {
    let method = Method::ALL
        .into_iter()
        .find(|m| m.name() == name)
        .unwrap_or_else(|| panic!("--profile takes one of {:?}", Method::ALL.map(Method::name)));
    let jit = Jit::new(&setup.model);
    let mut sim = prepare(setup, &jit, method, RTOL, ATOL);
    let start = Instant::now();
    let mut n = 0u64;
    while start.elapsed() < Duration::from_secs(10) {
        black_box(sim.run());
        n += 1;
    }
    println!(
        "{name}: {n} simulations, {:.1} µs each",
        start.elapsed().as_secs_f64() * 1e6 / n as f64
    );
}

fn main() {
    let setup = Setup::new();
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--profile") {
        profile(&setup, args.get(i + 1).map_or("", String::as_str));
        return;
    }
    let summary_only = std::env::args().any(|a| a == "--summary-only");
    if !summary_only {
        let mut c = Criterion::default().configure_from_args();
        criterion_groups(&mut c, &setup);
        c.final_summary();
    }
    // With a filter or `--list`, only criterion's part runs.
    let plain = std::env::args()
        .skip(1)
        .all(|a| a == "--bench" || a == "--summary-only");
    if plain {
        summary(&setup);
    }
}
