//! Integrator benchmarks on the book's valve–cylinder–load system (Fig. 5.12d, the parameters of
//! `examples/valve_cylinder_load.hbm`), with a hand-written Rust RHS:
//!
//! ```text
//! dPa/dt = (K·Xv(t)·ssqrt(Ps − Pa) − A·v)/Ca      Ca = V0/B
//! dv/dt  = (A·Pa − Kf·v)/Im
//! dx/dt  = v
//! ```
//!
//! `Xv` ramps from 0 to 2 mm between 10 ms and 60 ms. One simulation is 1 s at rtol 1e-6
//! (atol 1e-9, SI units) with 1 001 output times. Criterion times the RHS alone, then each
//! method's full simulation; a summary after the Criterion output (fastest of 11–15 batches, for
//! both scalar and per-state atol) gives the steps, RHS calls, the solver's own time per RHS call
//! (total minus RHS time, over calls) and the accuracy against an rtol 1e-12 reference.
//!
//! A second group, `sparse_lu`, compares Rodas4's dense (nalgebra) and sparse (faer) linear
//! solves on a stiff 1-D diffusion line (`DiffusionLine`, tridiagonal Jacobian, the same problem
//! as `crates/solve/tests/systems/sparse.rs`) of 500 states, and times the sparse path alone at
//! 2 000 states (a dense LU of 2 000² is about 5·10⁹ flops per factorisation: minutes per run).
//!
//! Run: `cargo bench --bench solvers` (`-- sparse` for the second group only).

#[path = "../crates/solve/tests/systems/diffusion.rs"]
mod diffusion;
use diffusion::DiffusionLine;
use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group};
use solve::{
    Config, LinearSolver, Rhs, RhsError, Solver, Tolerance, Trajectory, solve, uniform_grid,
};

/// The valve–cylinder–load equations in plain Rust.
struct ValveCylinder {
    ps: f64,
    k: f64,
    area: f64,
    kf: f64,
    im: f64,
    ca: f64,
    /// Whether to offer the analytic Jacobian (otherwise the stiff method differentiates).
    analytic_jacobian: bool,
}

impl ValveCylinder {
    fn book(analytic_jacobian: bool) -> Self {
        let (v0, b) = (2.5e-4, 1.38e9);
        Self {
            ps: 14e6,
            k: 10.5e-6,
            area: 1.14e-3,
            kf: 1570.0,
            im: 141.0,
            ca: v0 / b,
            analytic_jacobian,
        }
    }
}

/// The spool ramp: 0 until 10 ms, then linear to 2 mm at 60 ms.
#[inline]
fn spool(t: f64) -> f64 {
    2e-3 * ((t - 0.01) / 0.05).clamp(0.0, 1.0)
}

/// Signed square root, `sign(u)·√|u|` with `ssqrt(0) = 0`.
#[inline]
fn ssqrt(u: f64) -> f64 {
    if u == 0.0 {
        0.0
    } else {
        u.signum() * u.abs().sqrt()
    }
}

impl Rhs for ValveCylinder {
    fn n_states(&self) -> usize {
        3
    }

    #[inline]
    fn eval(&self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        let (pa, v) = (x[0], x[1]);
        dx[0] = (self.k * spool(t) * ssqrt(self.ps - pa) - self.area * v) / self.ca;
        dx[1] = (self.area * pa - self.kf * v) / self.im;
        dx[2] = v;
        Ok(())
    }

    fn jacobian(&self, t: f64, x: &[f64], j: &mut [f64]) -> Option<Result<(), RhsError>> {
        if !self.analytic_jacobian {
            return None;
        }
        let dp = self.ps - x[0];
        let dq = if dp == 0.0 {
            0.0
        } else {
            self.k * spool(t) * 0.5 / dp.abs().sqrt()
        };
        j.copy_from_slice(&[
            -dq / self.ca,
            -self.area / self.ca,
            0.0,
            self.area / self.im,
            -self.kf / self.im,
            0.0,
            0.0,
            1.0,
            0.0,
        ]);
        Some(Ok(()))
    }

    fn state_names(&self) -> Vec<String> {
        vec!["Pa".into(), "v".into(), "x".into()]
    }
}

const CASES: [(&str, Solver, bool); 4] = [
    ("dopri5", Solver::Dopri5, true),
    ("stiff (analytic J)", Solver::Stiff, true),
    ("stiff (difference J)", Solver::Stiff, false),
    ("rk4 dt=1e-4", Solver::Rk4 { dt: 1e-4 }, true),
];

fn simulate(model: &ValveCylinder, solver: Solver, cfg: &Config, grid: &[f64]) -> Trajectory {
    match solve(model, &[0.0, 0.0, 0.0], grid, solver, cfg) {
        Ok(traj) => traj,
        Err(e) => panic!("{solver:?}: {e}"),
    }
}

fn bench_rhs(c: &mut Criterion) {
    let model = ValveCylinder::book(true);
    let mut dx = [0.0; 3];
    let mut t = 0.0;
    c.bench_function("valve_cylinder/rhs", |b| {
        b.iter(|| {
            t = if t > 1.0 { 0.0 } else { t + 1e-3 };
            let x = [1e5 + t * 1e6, 0.05 * t, 0.01 * t];
            let _ = model.eval(black_box(t), black_box(&x), &mut dx);
            black_box(dx[0])
        });
    });
}

fn bench_simulations(c: &mut Criterion) {
    let grid = uniform_grid(0.0, 1.0, 1001);
    let cfg = Config::with_tolerances(1e-6, 1e-9);
    let mut group = c.benchmark_group("valve_cylinder/simulate_1s");
    for (name, solver, analytic) in CASES {
        let model = ValveCylinder::book(analytic);
        group.bench_function(name, |b| {
            b.iter(|| black_box(simulate(&model, solver, &cfg, &grid)))
        });
    }
    group.finish();
}

fn bench_sparse(c: &mut Criterion) {
    let grid = uniform_grid(0.0, 0.05, 11);
    let cfg = Config::with_tolerances(1e-6, 1e-9);
    let mut group = c.benchmark_group("sparse_lu/diffusion_rodas4");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    for (n, sparse) in [(500, false), (500, true), (2000, true)] {
        let line = DiffusionLine::new(n, sparse);
        let x0 = vec![0.0; n];
        let name = format!("{}/{n}", if sparse { "sparse" } else { "dense" });
        group.bench_function(name, |b| {
            b.iter(|| black_box(solve(&line, &x0, &grid, Solver::Stiff, &cfg)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_rhs, bench_simulations, bench_sparse);

/// The fastest over `batches` of the time per call of `f`, each batch `reps` calls (the least
/// disturbed by other work on a shared machine).
fn best_time(batches: usize, reps: u32, mut f: impl FnMut()) -> Duration {
    (0..batches)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..reps {
                f();
            }
            start.elapsed() / reps
        })
        .min()
        .unwrap_or_default()
}

/// The table after the Criterion output: work, solver overhead per RHS call, accuracy; for the
/// benchmarked settings and for per-state absolute tolerances (1 Pa for the pressure).
fn summary() {
    let grid = uniform_grid(0.0, 1.0, 1001);
    let model = ValveCylinder::book(true);
    let mut dx = [0.0; 3];
    let x = [1e5, 0.05, 0.01];
    let rhs = best_time(15, 2_000_000, || {
        let _ = model.eval(black_box(0.03), black_box(&x), &mut dx);
        black_box(dx[0]);
    });
    // The RHS on the critical path: each call depends on the previous one, as in an integrator.
    let mut xs = x;
    let latency = best_time(15, 2_000_000, || {
        let _ = model.eval(0.03, &xs, &mut dx);
        for (x, d) in xs.iter_mut().zip(&dx) {
            *x += 1e-30 * d;
        }
    });
    black_box(xs);
    let reference = simulate(
        &model,
        Solver::Dopri5,
        &Config::with_tolerances(1e-12, 1e-15),
        &grid,
    );
    println!(
        "\nsolvers summary: 1 s, 1001 output times; RHS alone {:.1} ns/call (throughput), {:.1} ns/call \
         (dependent chain); overhead = (time/sim − calls × RHS throughput time)/calls",
        rhs.as_secs_f64() * 1e9,
        latency.as_secs_f64() * 1e9
    );
    let per_state = Config {
        atol: Tolerance::PerState(vec![1.0, 1e-9, 1e-9]),
        ..Config::with_tolerances(1e-6, 1e-9)
    };
    for (label, cfg) in [
        ("rtol 1e-6, atol 1e-9", Config::with_tolerances(1e-6, 1e-9)),
        ("rtol 1e-6, atol [1 Pa, 1e-9, 1e-9]", per_state),
    ] {
        println!("{label}");
        println!(
            "  {:<22} {:>10} {:>6} {:>7} {:>9} {:>13} {:>11}",
            "method", "time/sim", "steps", "rejects", "RHS calls", "overhead/call", "max rel err"
        );
        for (name, solver, analytic) in CASES {
            let model = ValveCylinder::book(analytic);
            let traj = simulate(&model, solver, &cfg, &grid);
            let sim = best_time(11, 20, || {
                black_box(simulate(&model, solver, &cfg, &grid));
            });
            let calls = traj.stats.rhs_calls as f64;
            let overhead = (sim.as_secs_f64() - calls * rhs.as_secs_f64()) / calls;
            println!(
                "  {name:<22} {:>7.1} µs {:>6} {:>7} {:>9} {:>10.1} ns {:>11.1e}",
                sim.as_secs_f64() * 1e6,
                traj.stats.steps_accepted,
                traj.stats.steps_rejected,
                traj.stats.rhs_calls,
                overhead * 1e9,
                max_relative_error(&traj, &reference)
            );
        }
    }
}

/// The largest error of each state over the grid relative to its peak in the reference, maxed.
fn max_relative_error(traj: &Trajectory, reference: &Trajectory) -> f64 {
    (0..3)
        .map(|j| {
            let peak = reference.rows().map(|r| r[j].abs()).fold(0.0, f64::max);
            let err = traj
                .rows()
                .zip(reference.rows())
                .map(|(a, b)| (a[j] - b[j]).abs())
                .fold(0.0, f64::max);
            err / peak
        })
        .fold(0.0, f64::max)
}

/// `dx/dt = A·x + 1` with `A` a seeded random sparse matrix of the given density (each
/// off-diagonal entry present with that probability, values in `[−1, 1]·100`) and a
/// diagonal that makes it stiff and stable (`−(row sum + rate)`, rates from 1 to 10⁴ /s):
/// a stand-in for a coupled circuit's Jacobian, denser than a line's.
struct RandomCoupled {
    n: usize,
    pattern: Vec<(u32, u32)>,
    values: Vec<f64>,
}

impl RandomCoupled {
    fn new(n: usize, density: f64, seed: u64) -> Self {
        let mut state = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut uniform = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut pattern, mut values) = (Vec::new(), Vec::new());
        for i in 0..n {
            let mut row = Vec::new();
            for j in 0..n {
                if i != j && uniform() < density {
                    row.push((j, 100.0 * (2.0 * uniform() - 1.0)));
                }
            }
            let rate = 10f64.powf(4.0 * i as f64 / n as f64);
            let sum: f64 = row.iter().map(|(_, v): &(usize, f64)| v.abs()).sum();
            row.push((i, -(sum + rate)));
            row.sort_by_key(|&(j, _)| j);
            for (j, v) in row {
                pattern.push((i as u32, j as u32));
                values.push(v);
            }
        }
        Self { n, pattern, values }
    }
}

impl Rhs for RandomCoupled {
    fn n_states(&self) -> usize {
        self.n
    }
    fn eval(&self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), RhsError> {
        dx.fill(1.0);
        for (&(i, j), v) in self.pattern.iter().zip(&self.values) {
            dx[i as usize] += v * x[j as usize];
        }
        Ok(())
    }
    fn jacobian(&self, _t: f64, _x: &[f64], jac: &mut [f64]) -> Option<Result<(), RhsError>> {
        jac.fill(0.0);
        for (&(i, j), v) in self.pattern.iter().zip(&self.values) {
            jac[i as usize * self.n + j as usize] = *v;
        }
        Some(Ok(()))
    }
    fn jacobian_pattern(&self) -> Option<&[(u32, u32)]> {
        Some(&self.pattern)
    }
    fn jacobian_values(
        &self,
        _t: f64,
        _x: &[f64],
        values: &mut [f64],
    ) -> Option<Result<(), RhsError>> {
        values.copy_from_slice(&self.values);
        Some(Ok(()))
    }
    fn is_autonomous(&self) -> bool {
        true
    }
}

/// Rodas4 on `system` from rest over `grid` with the dense and the sparse LU forced, batch by
/// batch in alternation so that machine load hits both alike: the best time of each.
fn dense_and_sparse<R: Rhs>(system: &R, grid: &[f64]) -> (Duration, Duration) {
    let n = system.n_states();
    let x0 = vec![0.0; n];
    let run = |linear_solver| {
        let cfg = Config {
            linear_solver,
            ..Config::with_tolerances(1e-6, 1e-9)
        };
        let x0 = &x0;
        move || drop(black_box(solve(system, x0, grid, Solver::Stiff, &cfg)))
    };
    let (mut dense, mut sparse) = (run(LinearSolver::Dense), run(LinearSolver::Sparse));
    let reps = (20_000 / n as u32).max(2);
    let (mut best_dense, mut best_sparse) = (Duration::MAX, Duration::MAX);
    for _ in 0..9 {
        best_dense = best_dense.min(best_time(1, reps, &mut dense));
        best_sparse = best_sparse.min(best_time(1, reps, &mut sparse));
    }
    (best_dense, best_sparse)
}

/// Where the sparse LU starts to pay: the measurements behind `LinearSolver::Auto`, on the
/// stiff diffusion line (tridiagonal, the pattern declared) and on seeded random coupled
/// systems (where the sparse LU fills in).
fn threshold_summary() {
    let grid = uniform_grid(0.0, 0.05, 11);
    println!(
        "\nlinear solver threshold: Rodas4 on the diffusion line, 0–0.05 s, rtol 1e-6, best of 9 alternating batches"
    );
    println!("  states      dense      sparse   dense/sparse");
    for n in [8, 16, 32, 64, 128, 256] {
        let (dense, sparse) = dense_and_sparse(&DiffusionLine::new(n, true), &grid);
        let ratio = dense.as_secs_f64() / sparse.as_secs_f64();
        println!("  {n:6} {dense:>10.1?} {sparse:>11.1?}   {ratio:.2}");
    }
    println!("\nthe same on a seeded random coupled system (dx/dt = A·x + 1, 0–0.05 s)");
    println!("  states  density  entries      dense      sparse   dense/sparse");
    for (n, density) in [
        (16, 0.1),
        (16, 0.3),
        (32, 0.05),
        (32, 0.1),
        (32, 0.3),
        (64, 0.05),
        (64, 0.1),
        (64, 0.3),
    ] {
        let system = RandomCoupled::new(n, density, 7);
        let (dense, sparse) = dense_and_sparse(&system, &grid);
        let ratio = dense.as_secs_f64() / sparse.as_secs_f64();
        let entries = system.pattern.len();
        println!("  {n:6}  {density:7.2}  {entries:7} {dense:>10.1?} {sparse:>11.1?}   {ratio:.2}");
    }
}

fn main() {
    benches();
    Criterion::default().configure_from_args().final_summary();
    // `--profile-time` runs are for a profiler: keep them to the benchmark asked for.
    if !std::env::args().any(|a| a == "--profile-time") {
        summary();
        threshold_summary();
    }
}
