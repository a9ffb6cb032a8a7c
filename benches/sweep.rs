//! Sweeps of the book's valve–cylinder–load system (Fig. 5.12d,
//! `examples/valve_cylinder_load.hbm`) over the orifice coefficient `K` and the friction `Kf`,
//! 0–0.5 s, Dopri5 at rtol 1e-6, atol 1e-9, 501 output times, summary only (issue 9): each point
//! is one `design::Simulator::run`, reduced on its worker thread to its summary row
//! (`design::SummaryLayout::row`, the response metrics of the two states) and dropped, as
//! `hydrobond sweep … --out file` does. The rows go to a sink that only counts their bytes.
//!
//! The study is the command line's `--vary "K=5e-6..2e-5 m^2/s/Pa^0.5:100"
//! --vary "Kf=0.5..3 kN*s/m:100"`: a 100 × 100 grid, 10⁴ points (`K` the slow axis).
//!
//! - criterion (`sweep_1e3_points`): 10³ of those points per iteration (every 10th), on 1 and
//!   on 2 threads; "elem/s" is points per second.
//! - the plain run (`cargo bench --bench sweep`, no filter) then measures, interleaved and best
//!   of [`ROUNDS`] (`SWEEP_ROUNDS` overrides it), all 10⁴ points:
//!   1. on 1 thread (one `run_points` with `threads: Some(1)`),
//!   2. on 2 threads (one `run_points` with `threads: Some(2)`),
//!   3. in two single-thread processes side by side, each running half of the points (this
//!      bench binary again, `--sweep-worker J 2`: the even or the odd points, so the halves
//!      carry the same work; each compiles and warms up first, then runs its half when told
//!      to, and the time is the parent's wall clock from telling both to both answering).
//!
//!   It prints points per second and the scaling: speedup(2 threads) = t1 / t2,
//!   speedup(2 processes) = t1 / tp, and their ratio tp / t2 against the target (≥ 0.90 of
//!   what two independent processes get from this machine).
//!
//! `cargo bench --bench sweep -- --scaling-only` skips criterion; `--diagnose` compares
//! `run_points` (default chunk, one chunk) with plain `std::thread`s on the one simulator;
//! `--profile THREADS [SECONDS]` runs the full sweep again and again (for `perf record`).
//!
//! Every simulator uses `SimulatorConfig::default()`, as the CLI does (the fused Dormand–Prince
//! stages after 10⁵ RHS evaluations: from the second point of a warm sweep on).

use criterion::{Criterion, Throughput, criterion_group};
use design::{
    CliStudy, Simulator, SimulatorConfig, Study, SummaryLayout, SweepOptions, run_points,
};
use std::hint::black_box;
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::{Duration, Instant};

const MODEL: &str = include_str!("../examples/valve_cylinder_load.hbm");
/// Interleaved rounds of the plain run (best of).
const ROUNDS: usize = 5;
/// Points of the full sweep.
const FULL: usize = 10_000;

/// Model text to a state model: parse, bond graph, causality, equation set, reduction.
fn state_model() -> algebra::StateModel {
    let graph = model::build_source("valve_cylinder_load.hbm", MODEL).expect("the example parses");
    let causal = causality::assign(&graph);
    let set = algebra::derive(&graph, &causal).expect("the example derives");
    algebra::reduce(&set).expect("the example reduces")
}

/// The (K, Kf) study of `hydrobond sweep examples/valve_cylinder_load.hbm --t-end 0.5 s
/// --vary "K=5e-6..2e-5 m^2/s/Pa^0.5:100" --vary "Kf=0.5..3 kN*s/m:100"`.
fn study(state: &algebra::StateModel) -> Study {
    let cli = CliStudy {
        model: "examples/valve_cylinder_load.hbm".into(),
        t_end: "0.5 s".into(),
        rtol: Some(1e-6),
        atol: Some(1e-9),
        vary: vec![
            "K=5e-6..2e-5 m^2/s/Pa^0.5:100".into(),
            "Kf=0.5..3 kN*s/m:100".into(),
        ],
        ..CliStudy::default()
    };
    let study = cli
        .to_spec()
        .expect("the study parses")
        .resolve(state)
        .expect("the study fits the model");
    assert_eq!(study.len(), FULL);
    study
}

/// One compiled model, its study and its summary layout: what `hydrobond sweep` sets up.
struct Sweep {
    simulator: Simulator,
    study: Study,
    layout: SummaryLayout,
}

impl Sweep {
    fn new() -> Self {
        let state = state_model();
        let study = study(&state);
        let simulator =
            Simulator::new(&state, &SimulatorConfig::default()).expect("the example compiles");
        let axes = study
            .axes()
            .iter()
            .map(|a| (a.target.name().to_string(), a.unit()))
            .collect();
        // No outputs named: the states, as the CLI does.
        let outputs: Vec<String> = state.states.iter().map(|s| s.name.clone()).collect();
        let layout = SummaryLayout::new(&simulator, axes, &outputs, Default::default())
            .expect("the outputs exist");
        Sweep {
            simulator,
            study,
            layout,
        }
    }

    /// Runs `indices` on `threads` threads, summary rows only; gives the rows' bytes.
    fn run(&self, indices: &[usize], threads: usize) -> usize {
        let study = &self.study;
        let mut bytes = 0;
        let outcome = run_points(
            &self.simulator,
            indices,
            |k| study.point(k).expect("a point of the study").run,
            |k, _run, result| {
                let values = study.point(k).map(|p| p.values).unwrap_or_default();
                self.layout.row(k, &values, &result)
            },
            |_k, row: String| {
                bytes += black_box(row).len();
                Ok::<(), std::convert::Infallible>(())
            },
            &SweepOptions {
                threads: Some(threads),
                ..SweepOptions::default()
            },
            &design::Unobserved,
        )
        .expect("the sweep runs");
        assert_eq!(outcome.completed, indices.len());
        assert_eq!(outcome.failed, 0, "every point of the study succeeds");
        bytes
    }
}

fn sweep(c: &mut Criterion) {
    let sweep = Sweep::new();
    let indices: Vec<usize> = (0..FULL).step_by(10).collect();
    // Warm: the fused stages are compiled and taken from here on.
    sweep.run(&indices, 2);
    let mut group = c.benchmark_group("sweep_1e3_points");
    group.throughput(Throughput::Elements(indices.len() as u64));
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(8));
    for threads in [1, 2] {
        group.bench_function(format!("threads_{threads}"), |bench| {
            bench.iter(|| sweep.run(black_box(&indices), threads))
        });
    }
    group.finish();
}

/// One single-thread worker process (this binary with `--sweep-worker J N`), compiled and warm.
struct Worker {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl Worker {
    fn spawn(j: usize, n: usize) -> Worker {
        let exe = std::env::current_exe().expect("this bench's path");
        let mut child = Command::new(exe)
            .args(["--sweep-worker", &j.to_string(), &n.to_string()])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("the worker starts");
        let stdin = child.stdin.take().expect("piped");
        let mut stdout = BufReader::new(child.stdout.take().expect("piped"));
        let mut line = String::new();
        stdout.read_line(&mut line).expect("the worker answers");
        assert_eq!(line.trim(), "ready", "worker {j}/{n}");
        Worker {
            child,
            stdin,
            stdout,
        }
    }

    fn go(&mut self) {
        self.stdin.write_all(b"go\n").expect("the worker listens");
        self.stdin.flush().expect("the worker listens");
    }

    /// The worker's own time for its share, in seconds.
    fn done(&mut self) -> f64 {
        let mut line = String::new();
        self.stdout
            .read_line(&mut line)
            .expect("the worker answers");
        line.trim().parse().expect("a time")
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.stdin.write_all(b"quit\n");
        let _ = self.stdin.flush();
        let _ = self.child.wait();
    }
}

/// The points of worker `j` of `n`: every `n`-th point from `j` (so the shares carry the same
/// mix of slow and fast points).
fn share(j: usize, n: usize) -> Vec<usize> {
    (j..FULL).step_by(n).collect()
}

/// `--sweep-worker J N`: compile, warm up, say `ready`; then on each `go` run share `j` of `n`
/// on one thread and print the seconds it took; stop at `quit` or end of input.
fn worker(j: usize, n: usize) {
    let sweep = Sweep::new();
    let indices = share(j, n);
    sweep.run(&indices, 1);
    let mut out = std::io::stdout().lock();
    writeln!(out, "ready").expect("stdout");
    out.flush().expect("stdout");
    for line in std::io::stdin().lock().lines() {
        match line.as_deref().map(str::trim) {
            Ok("go") => {
                let start = Instant::now();
                black_box(sweep.run(&indices, 1));
                writeln!(out, "{}", start.elapsed().as_secs_f64()).expect("stdout");
                out.flush().expect("stdout");
            }
            _ => break,
        }
    }
}

/// CPU seconds the whole machine has spent busy (all cores, from `/proc/stat`), and this process
/// with its waited-for children (from `/proc/self/stat`); `None` off Linux. Their difference over
/// a measurement is what other processes took from it.
fn cpu_seconds() -> Option<(f64, f64)> {
    let tick = 100.0; // USER_HZ: 100 on Linux, whatever the kernel's HZ
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let cpu: Vec<f64> = stat
        .lines()
        .next()?
        .split_whitespace()
        .skip(1)
        .filter_map(|v| v.parse().ok())
        .collect();
    // user nice system idle iowait irq softirq steal: busy is all but idle and iowait.
    let busy = cpu.iter().take(8).sum::<f64>() - cpu.get(3)? - cpu.get(4)?;
    let own = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command's closing parenthesis: utime, stime, cutime, cstime are 14–17.
    let fields: Vec<f64> = own
        .rsplit_once(')')?
        .1
        .split_whitespace()
        .skip(11)
        .take(4)
        .filter_map(|v| v.parse().ok())
        .collect();
    Some((busy / tick, fields.iter().sum::<f64>() / tick))
}

/// The share of the machine (`cores` cores over `wall` seconds) that other processes used
/// between two [`cpu_seconds`] readings, as a sentence for the report.
fn others(before: Option<(f64, f64)>, after: Option<(f64, f64)>, wall: f64, cores: f64) -> String {
    match (before, after) {
        (Some((b0, o0)), Some((b1, o1))) => {
            let other = ((b1 - b0) - (o1 - o0)).max(0.0);
            format!(
                "other processes (and steal time) used {other:.1} CPU-s meanwhile, {:.0} % of the machine (0 % is a quiet run)",
                100.0 * other / (cores * wall)
            )
        }
        _ => "the load from other processes is not known here (no /proc)".to_string(),
    }
}

/// The full 10⁴-point sweep on 1 thread, on 2 threads, and as two single-thread processes side
/// by side, interleaved, best of `rounds`; printed with points per second and the scaling.
fn scaling(rounds: usize) {
    let sweep = Sweep::new();
    let all: Vec<usize> = (0..FULL).collect();
    sweep.run(&all[..1_000], 2);
    let mut workers = [Worker::spawn(0, 2), Worker::spawn(1, 2)];
    let (started, cpu_before) = (Instant::now(), cpu_seconds());
    let mut best = [f64::INFINITY; 3];
    let mut own = [f64::INFINITY; 2];
    let mut bytes = 0;
    for _ in 0..rounds {
        for (threads, b) in [1, 2].into_iter().zip(&mut best) {
            let start = Instant::now();
            bytes = sweep.run(&all, threads);
            *b = b.min(start.elapsed().as_secs_f64());
        }
        let start = Instant::now();
        for w in &mut workers {
            w.go();
        }
        let times = workers.each_mut().map(Worker::done);
        best[2] = best[2].min(start.elapsed().as_secs_f64());
        for (o, t) in own.iter_mut().zip(times) {
            *o = o.min(t);
        }
    }
    drop(workers);
    let load = others(
        cpu_before,
        cpu_seconds(),
        started.elapsed().as_secs_f64(),
        2.0,
    );
    let [t1, t2, tp] = best;
    let rate = |t: f64| FULL as f64 / t;
    println!(
        "\nsweep of {FULL} points (K × Kf, 0–0.5 s, Dopri5 rtol 1e-6 atol 1e-9, summary rows only, {bytes} bytes), \
         interleaved best of {rounds}:"
    );
    println!(
        "  1 thread:              {:>7.3} s  {:>8.0} points/s",
        t1,
        rate(t1)
    );
    println!(
        "  2 threads (one sweep): {:>7.3} s  {:>8.0} points/s",
        t2,
        rate(t2)
    );
    println!(
        "  2 processes × 1 thread, {} points each, side by side: {:>7.3} s  {:>8.0} points/s \
         (each process's own best: {:.3} s, {:.3} s)",
        FULL / 2,
        tp,
        rate(tp),
        own[0],
        own[1]
    );
    let (s_threads, s_processes) = (t1 / t2, t1 / tp);
    let ratio = s_threads / s_processes;
    println!(
        "  speedup: 2 threads {s_threads:.2}×, 2 processes {s_processes:.2}× (this machine's ceiling); \
         threads / processes = {ratio:.3} (target ≥ 0.90: {})",
        if ratio >= 0.90 { "met" } else { "missed" }
    );
    println!("  {load}");
}

/// `--profile THREADS [SECONDS]`: the full sweep on `THREADS` threads, again and again for
/// about `SECONDS` (default 10), for `perf record`; prints the time per point.
fn profile(threads: usize, seconds: f64) {
    let sweep = Sweep::new();
    let all: Vec<usize> = (0..FULL).collect();
    sweep.run(&all[..1_000], threads);
    let (start, mut sweeps) = (Instant::now(), 0);
    while start.elapsed().as_secs_f64() < seconds {
        black_box(sweep.run(&all, threads));
        sweeps += 1;
    }
    let t = start.elapsed().as_secs_f64() / sweeps as f64;
    println!(
        "{sweeps} sweeps of {FULL} points on {threads} threads: {t:.3} s each, {:.0} points/s",
        FULL as f64 / t
    );
}

/// `--diagnose`: where the 2-thread sweep loses against two processes. The full sweep on 2
/// threads through `run_points` with its default chunk (256 points) and with one chunk of all
/// points, and on two plain `std::thread`s sharing the one simulator (each running every
/// second point through `Simulator::run` and `SummaryLayout::row`, no rayon), and on one
/// thread; interleaved, best of `rounds`.
fn diagnose(rounds: usize) {
    let sweep = Sweep::new();
    let all: Vec<usize> = (0..FULL).collect();
    sweep.run(&all[..1_000], 2);
    let plain_threads = |n: usize| {
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..n)
                .map(|j| {
                    let sweep = &sweep;
                    scope.spawn(move || {
                        let mut bytes = 0;
                        for k in share(j, n) {
                            let point = sweep.study.point(k).expect("a point");
                            let result = sweep.simulator.run(&point.run);
                            bytes += black_box(sweep.layout.row(k, &point.values, &result).0).len();
                        }
                        bytes
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().expect("the thread runs"))
                .sum::<usize>()
        })
    };
    let chunked = |chunk: usize| {
        let study = &sweep.study;
        run_points(
            &sweep.simulator,
            &all,
            |k| study.point(k).expect("a point of the study").run,
            |k, _run, result| {
                let values = study.point(k).map(|p| p.values).unwrap_or_default();
                sweep.layout.row(k, &values, &result)
            },
            |_k, row: String| {
                black_box(row);
                Ok::<(), std::convert::Infallible>(())
            },
            &SweepOptions {
                threads: Some(2),
                chunk,
            },
            &design::Unobserved,
        )
        .expect("the sweep runs");
    };
    let labels = [
        "run_points, 1 thread",
        "run_points, 2 threads, chunk 256 (default)",
        "run_points, 2 threads, one chunk of 10^4",
        "1 std::thread, Simulator::run + row",
        "2 std::threads sharing the simulator",
    ];
    let mut best = [f64::INFINITY; 5];
    for _ in 0..rounds {
        for (which, b) in best.iter_mut().enumerate() {
            let start = Instant::now();
            match which {
                0 => drop(sweep.run(&all, 1)),
                1 => chunked(256),
                2 => chunked(FULL),
                3 => drop(plain_threads(1)),
                _ => drop(plain_threads(2)),
            }
            *b = b.min(start.elapsed().as_secs_f64());
        }
    }
    println!("diagnosis, {FULL} points, interleaved best of {rounds}:");
    // Ten sweeps of 10³ points on 2 threads, back to back, and with a 50 ms pause before each
    // (not timed): each `run_points` builds its own pool, and the last pool's threads may still
    // be running when the next one starts.
    let thousand: Vec<usize> = (0..FULL).step_by(10).collect();
    let mut pairs = [f64::INFINITY; 2];
    for _ in 0..rounds {
        for (pause, b) in [false, true].into_iter().zip(&mut pairs) {
            let mut total = 0.0;
            for _ in 0..10 {
                if pause {
                    std::thread::sleep(Duration::from_millis(50));
                }
                let start = Instant::now();
                sweep.run(&thousand, 2);
                total += start.elapsed().as_secs_f64();
            }
            *b = b.min(total / 10.0);
        }
    }
    println!(
        "  10 sweeps of 10^3 points, 2 threads: back to back {:.1} ms each ({:.0} points/s), \
         after a 50 ms pause {:.1} ms each ({:.0} points/s)",
        pairs[0] * 1e3,
        1e3 / pairs[0],
        pairs[1] * 1e3,
        1e3 / pairs[1]
    );
    for (label, t) in labels.iter().zip(best) {
        println!(
            "  {label:<44} {t:.3} s  {:>8.0} points/s  speedup over 1 thread {:.2}×",
            FULL as f64 / t,
            best[0] / t
        );
    }
}

criterion_group!(benches, sweep);

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--sweep-worker") {
        let arg = |k: usize| -> usize {
            args.get(i + k)
                .and_then(|a| a.parse().ok())
                .expect("--sweep-worker J N")
        };
        worker(arg(1), arg(2));
        return;
    }
    if let Some(i) = args.iter().position(|a| a == "--profile") {
        let threads = args.get(i + 1).and_then(|a| a.parse().ok());
        let seconds = args.get(i + 2).and_then(|a| a.parse().ok()).unwrap_or(10.0);
        profile(threads.expect("--profile THREADS [SECONDS]"), seconds);
        return;
    }
    if args.iter().any(|a| a == "--diagnose") {
        diagnose(5);
        return;
    }
    let scaling_only = args.iter().any(|a| a == "--scaling-only");
    if !scaling_only {
        benches();
        Criterion::default().configure_from_args().final_summary();
    }
    // With a filter (`cargo bench --bench sweep -- threads_1`) or `--list`, only criterion's
    // part runs.
    let plain = args
        .iter()
        .skip(1)
        .all(|a| a == "--bench" || a == "--scaling-only");
    if plain {
        let rounds = std::env::var("SWEEP_ROUNDS")
            .ok()
            .and_then(|r| r.parse().ok())
            .unwrap_or(ROUNDS);
        scaling(rounds);
    }
}
