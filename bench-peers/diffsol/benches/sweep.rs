//! A 10⁴-point (K, Kf) sweep of the valve–cylinder–load model, summary only (issue 9), in both
//! libraries on the same compiled RHS (see `src/sweep.rs` for what each side does per point):
//! hydrobond's `design::run_points` against diffsol Tsit45 (with the stop times) point by
//! point under rayon, each on 2 threads and on 1, interleaved (hydrobond 2, diffsol 2,
//! hydrobond 1, diffsol 1, …) and best of `SWEEP_ROUNDS` rounds (default 5), so load from
//! other processes hits both alike. Prints points per second and the ratio diffsol /
//! hydrobond on 2 threads against the 3× target.
//!
//! Before timing, one checking run of each compares their rows (final and peak values of both
//! states) and counts their RHS evaluations.
//!
//! Run: `cd bench-peers/diffsol && cargo bench --bench sweep`.

use std::time::Instant;

use hydrobond_bench_diffsol::sweep::{FULL, SweepResult, SweepSetup};

/// The numeric cells of a summary row (empty cells as NaN).
fn cells(row: &str) -> Vec<f64> {
    row.trim_end()
        .split(',')
        .map(|c| c.parse().unwrap_or(f64::NAN))
        .collect()
}

/// The largest relative difference of the cells at `columns` over all rows.
fn max_rel_difference(a: &SweepResult, b: &SweepResult, columns: &[usize]) -> f64 {
    a.rows
        .iter()
        .zip(&b.rows)
        .flat_map(|(x, y)| {
            let (x, y) = (cells(x), cells(y));
            columns
                .iter()
                .map(move |&c| (x[c] - y[c]).abs() / y[c].abs().max(f64::MIN_POSITIVE))
        })
        .fold(0.0, f64::max)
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

fn main() {
    let rounds: usize = std::env::var("SWEEP_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(5);
    let setup = SweepSetup::new();
    let pools: Vec<rayon::ThreadPool> = [2, 1]
        .into_iter()
        .map(|threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a thread pool")
        })
        .collect();
    let all: Vec<usize> = (0..FULL).collect();

    // Checking runs (also the warm-up: hydrobond's fused stages are compiled here).
    let hb = setup.hydrobond(&all, 2, false, true);
    let hb_states = setup.hydrobond(&all, 2, true, true);
    assert_eq!(
        hb.rows, hb_states.rows,
        "the same rows with fewer outputs computed"
    );
    let ds = setup.diffsol(&pools[0], &all, true);
    assert_eq!((hb.failed, ds.failed), (0, 0), "every point succeeds");
    assert_eq!(hb.rows.len(), ds.rows.len());
    // point, K, Kf, status, then 8 metrics per state (Xm_dot, Pa): final_value is the first,
    // max the third.
    let header = setup.layout.header();
    let names: Vec<&str> = header.trim_end().split(',').collect();
    assert!(names[4].starts_with("Xm_dot.final_value") && names[12].starts_with("Pa.final_value"));
    println!(
        "\nsweep: valve–cylinder–load over (K, Kf), {FULL} points, 0–{} s, rtol 1e-6, atol 1e-9, {} output times, summary only",
        hydrobond_bench_diffsol::T_END,
        hydrobond_bench_diffsol::POINTS
    );
    println!(
        "check: RHS evaluations per point: hydrobond Dopri5 {:.0}, diffsol Tsit45 (stops) {:.0}; \
         rows agree to {:.1e} (final values), {:.1e} (peak values), relative",
        hb.rhs_calls as f64 / FULL as f64,
        ds.rhs_calls as f64 / FULL as f64,
        max_rel_difference(&ds, &hb, &[4, 12]),
        max_rel_difference(&ds, &hb, &[6, 14]),
    );

    let (started, cpu_before) = (Instant::now(), cpu_seconds());
    // hydrobond 2 threads, diffsol 2 threads, hydrobond 1 thread, diffsol 1 thread,
    // hydrobond (states only) 2 threads, …
    let mut best = [f64::INFINITY; 5];
    for _ in 0..rounds {
        for (which, b) in best.iter_mut().enumerate() {
            let threads = if which < 2 || which == 4 { 2 } else { 1 };
            let start = Instant::now();
            let r = match which {
                4 => setup.hydrobond(&all, threads, true, false),
                0 | 2 => setup.hydrobond(&all, threads, false, false),
                _ => setup.diffsol(&pools[which / 2], &all, false),
            };
            *b = b.min(start.elapsed().as_secs_f64());
            assert_eq!(r.failed, 0);
        }
    }
    let load = others(
        cpu_before,
        cpu_seconds(),
        started.elapsed().as_secs_f64(),
        2.0,
    );
    let rate = |t: f64| FULL as f64 / t;
    println!("interleaved best of {rounds} rounds ({load}):");
    for (label, t) in [
        ("hydrobond run_points, 2 threads", best[0]),
        ("diffsol Tsit45 + rayon, 2 threads", best[1]),
        ("hydrobond run_points, 1 thread", best[2]),
        ("diffsol Tsit45 + rayon, 1 thread", best[3]),
        ("hydrobond, outputs = states, 2 threads", best[4]),
    ] {
        println!(
            "  {label:<40} {t:>7.3} s  {:>8.0} points/s  {:>6.1} µs/point·thread",
            rate(t),
            t * 1e6 / FULL as f64
                * if label.contains("2 threads") {
                    2.0
                } else {
                    1.0
                }
        );
    }
    let ratio = best[1] / best[0];
    println!(
        "ratio (2 threads): diffsol / hydrobond = {ratio:.2}× (target ≥ 3×: {}); on 1 thread {:.2}×; \
         speedup from 2 threads: hydrobond {:.2}×, diffsol {:.2}×",
        if ratio >= 3.0 { "met" } else { "missed" },
        best[3] / best[2],
        best[2] / best[0],
        best[3] / best[1],
    );
    println!(
        "with only the two states computed on the grid (ModelConfig::outputs): diffsol / hydrobond = {:.2}× on 2 threads",
        best[1] / best[4]
    );
}
