//! Probe for the sweep (issue 9): would *lanes* pay? Several independent Dormand–Prince
//! integrations advanced together, one attempt of each per iteration, so that the dependent
//! chain of one (each stage waits on the previous stage's RHS) overlaps with the others'.
//!
//! The integrator is `floor_probe`'s (the same tableau, PI controller, dense output and stop
//! times; states in registers, the hand-written RHS inlined), written once for `L` lanes with
//! their own parameters, step sizes, accept/reject decisions and output grids. `L = 1` is the
//! plain sequential integration, so "sequential" and "lanes" run the same code and arithmetic:
//! each lane's output is checked bit for bit against its sequential run before timing.
//!
//! The points are (K, Kf) pairs of the sweep's grid (`K` 5e-6..2e-5, `Kf` 0.5..3 kN·s/m),
//! spread over it, so lanes take different steps and finish at different iterations (a
//! finished lane idles until the slowest of its group is done: that waste is included).
//! Timed: every point once per batch, sequentially (`L = 1`) and in groups of 2, 4 and 8,
//! interleaved, best of 30 batches; one thread. Run:
//! `cd bench-peers/diffsol && cargo run --release --example lanes_probe`.

use std::hint::black_box;
use std::time::Instant;

use hydrobond_bench_diffsol::Setup;

/// `A, 1/Im, K, Kf, Ps, 1/Ca`.
type Params = [f64; 6];

#[inline(always)]
fn hand(t: f64, x: [f64; 2], p: &Params) -> [f64; 2] {
    let [a, inv_im, k, kf, ps, inv_ca] = *p;
    let xv = expr::func::ramp(t, 0.01, 0.05, 0.0, 0.002);
    [
        (a * x[1] - kf * x[0]) * inv_im,
        (k * xv * expr::func::ssqrt(ps - x[1]) - a * x[0]) * inv_ca,
    ]
}

/// `floor_probe`'s loop as it is there (one integration, the RHS a closure): the sequential
/// baseline, in case the lane code at `L = 1` is slower than the best single-lane code.
#[allow(clippy::excessive_precision)]
#[inline(never)]
fn floor_probe_run(
    mut f: impl FnMut(f64, [f64; 2]) -> [f64; 2],
    x0: [f64; 2],
    grid: &[f64],
    out: &mut Vec<f64>,
    stops: &[f64],
) -> usize {
    let (rtol, atol) = (1e-6, 1e-9);
    let mut calls = 1;
    let mut t = grid[0];
    let t_end = grid[grid.len() - 1];
    let mut x = x0;
    let mut k1 = f(t, x);
    let mut h_next: f64 = 1.3e-5;
    let mut facold: f64 = 1e-4;
    let (mut gi, mut si) = (1, 0);
    out.clear();
    out.extend_from_slice(&x0);
    let mut rejected = false;
    while t < t_end {
        let limit = if si < stops.len() { stops[si] } else { t_end };
        let last = t + 1.01 * h_next >= limit;
        let h = if last { limit - t } else { h_next };
        macro_rules! comb { ($($c:expr, $k:expr),* ; $cl:expr, $kl:expr) => { [0, 1].map(|i| (x[i] + h * (0.0 $(+ $c * $k[i])*)) + (h * $cl) * $kl[i]) } }
        let k2 = f(t + 0.2 * h, comb!(; 0.2, k1));
        let k3 = f(t + 0.3 * h, comb!(3.0 / 40.0, k1; 9.0 / 40.0, k2));
        let k4 = f(
            t + 0.8 * h,
            comb!(44.0 / 45.0, k1, -56.0 / 15.0, k2; 32.0 / 9.0, k3),
        );
        let k5 = f(
            t + 8.0 / 9.0 * h,
            comb!(19372.0 / 6561.0, k1, -25360.0 / 2187.0, k2, 64448.0 / 6561.0, k3; -212.0 / 729.0, k4),
        );
        let k6 = f(
            t + h,
            comb!(9017.0 / 3168.0, k1, -355.0 / 33.0, k2, 46732.0 / 5247.0, k3, 49.0 / 176.0, k4; -5103.0 / 18656.0, k5),
        );
        let y1 = comb!(35.0 / 384.0, k1, 500.0 / 1113.0, k3, 125.0 / 192.0, k4, -2187.0 / 6784.0, k5; 11.0 / 84.0, k6);
        let k7 = f(t + h, y1);
        calls += 6;
        let mut sum = 0.0;
        for i in 0..2 {
            let e = h
                * (71.0 / 57600.0 * k1[i] - 71.0 / 16695.0 * k3[i] + 71.0 / 1920.0 * k4[i]
                    - 17253.0 / 339200.0 * k5[i]
                    + 22.0 / 525.0 * k6[i]
                    - 1.0 / 40.0 * k7[i]);
            let sk = atol + rtol * x[i].abs().max(y1[i].abs());
            sum += (e / sk) * (e / sk);
        }
        let err = (sum / 2.0).sqrt();
        let fac11 = err.powf(0.17);
        if err > 1.0 {
            rejected = true;
            h_next = h / 5.0f64.min(fac11 / 0.9);
            continue;
        }
        let fac = (fac11 / facold.powf(0.04) / 0.9).clamp(0.1, 5.0);
        h_next = h / fac;
        facold = err.max(1e-4);
        if rejected {
            h_next = h_next.min(h);
        }
        rejected = false;
        let t_new = if last { limit } else { t + h };
        while gi < grid.len() && grid[gi] <= t_new {
            let s = (grid[gi] - t) / h;
            let s1 = 1.0 - s;
            for i in 0..2 {
                let ydiff = y1[i] - x[i];
                let bspl = h * k1[i] - ydiff;
                let r4 = h
                    * (-12715105075.0 / 11282082432.0 * k1[i]
                        + 87487479700.0 / 32700410799.0 * k3[i]
                        - 10690763975.0 / 1880347072.0 * k4[i]
                        + 701980252875.0 / 199316789632.0 * k5[i]
                        - 1453857185.0 / 822651844.0 * k6[i]
                        + 69997945.0 / 29380423.0 * k7[i]);
                out.push(
                    x[i] + s * (ydiff + s1 * (bspl + s * ((ydiff - h * k7[i] - bspl) + s1 * r4))),
                );
            }
            gi += 1;
        }
        t = t_new;
        x = y1;
        k1 = k7;
        if last && si < stops.len() {
            si += 1;
        }
    }
    calls
}

/// One lane's integration state.
#[derive(Clone, Copy)]
struct Lane {
    t: f64,
    x: [f64; 2],
    k1: [f64; 2],
    h_next: f64,
    facold: f64,
    gi: usize,
    si: usize,
    rejected: bool,
    done: bool,
    calls: usize,
}

/// `L` independent integrations of `hand` over `grid` from `x0`, lane `l` with parameters
/// `p[l]`, its output (row-major, 2 per grid time) into `out[l]`; gives each lane's RHS
/// calls. The arithmetic per lane is exactly `floor_probe`'s.
#[allow(clippy::excessive_precision)]
#[inline(never)]
fn run_lanes<const L: usize>(
    p: &[Params; L],
    x0: [f64; 2],
    grid: &[f64],
    out: &mut [Vec<f64>; L],
    stops: &[f64],
) -> [usize; L] {
    let (rtol, atol) = (1e-6, 1e-9);
    let t_end = grid[grid.len() - 1];
    let mut lanes = [Lane {
        t: grid[0],
        x: x0,
        k1: [0.0; 2],
        h_next: 1.3e-5,
        facold: 1e-4,
        gi: 1,
        si: 0,
        rejected: false,
        done: false,
        calls: 1,
    }; L];
    for (l, lane) in lanes.iter_mut().enumerate() {
        lane.k1 = hand(lane.t, x0, &p[l]);
        out[l].clear();
        out[l].extend_from_slice(&x0);
    }
    let mut active = L;
    while active > 0 {
        // One attempt of every lane still running, stage by stage across the lanes.
        let mut h = [0.0; L];
        let mut last = [false; L];
        let mut limit = [0.0; L];
        for (l, lane) in lanes.iter().enumerate() {
            limit[l] = if lane.si < stops.len() {
                stops[lane.si]
            } else {
                t_end
            };
            last[l] = lane.t + 1.01 * lane.h_next >= limit[l];
            h[l] = if last[l] {
                limit[l] - lane.t
            } else {
                lane.h_next
            };
        }
        macro_rules! comb { ($l:expr, $($c:expr, $k:expr),* ; $cl:expr, $kl:expr) => {{
            let (x, h) = (lanes[$l].x, h[$l]);
            [0, 1].map(|i| (x[i] + h * (0.0 $(+ $c * $k[$l][i])*)) + (h * $cl) * $kl[$l][i])
        }} }
        macro_rules! stage {
            ($node:expr, |$l:ident| $input:expr) => {{
                let mut k = [[0.0; 2]; L];
                for $l in 0..L {
                    if !lanes[$l].done {
                        k[$l] = hand(lanes[$l].t + $node * h[$l], $input, &p[$l]);
                    }
                }
                k
            }};
        }
        let k1: [[f64; 2]; L] = std::array::from_fn(|l| lanes[l].k1);
        let k2 = stage!(0.2, |l| comb!(l, ; 0.2, k1));
        let k3 = stage!(0.3, |l| comb!(l, 3.0 / 40.0, k1; 9.0 / 40.0, k2));
        let k4 = stage!(
            0.8,
            |l| comb!(l, 44.0 / 45.0, k1, -56.0 / 15.0, k2; 32.0 / 9.0, k3)
        );
        let k5 = stage!(
            8.0 / 9.0,
            |l| comb!(l, 19372.0 / 6561.0, k1, -25360.0 / 2187.0, k2, 64448.0 / 6561.0, k3; -212.0 / 729.0, k4)
        );
        let k6 = stage!(
            1.0,
            |l| comb!(l, 9017.0 / 3168.0, k1, -355.0 / 33.0, k2, 46732.0 / 5247.0, k3, 49.0 / 176.0, k4; -5103.0 / 18656.0, k5)
        );
        let y1: [[f64; 2]; L] = std::array::from_fn(
            |l| comb!(l, 35.0 / 384.0, k1, 500.0 / 1113.0, k3, 125.0 / 192.0, k4, -2187.0 / 6784.0, k5; 11.0 / 84.0, k6),
        );
        let k7 = stage!(1.0, |l| y1[l]);
        for (l, lane) in lanes.iter_mut().enumerate() {
            if lane.done {
                continue;
            }
            let (h, x) = (h[l], lane.x);
            lane.calls += 6;
            let mut sum = 0.0;
            for i in 0..2 {
                let e = h
                    * (71.0 / 57600.0 * k1[l][i] - 71.0 / 16695.0 * k3[l][i]
                        + 71.0 / 1920.0 * k4[l][i]
                        - 17253.0 / 339200.0 * k5[l][i]
                        + 22.0 / 525.0 * k6[l][i]
                        - 1.0 / 40.0 * k7[l][i]);
                let sk = atol + rtol * x[i].abs().max(y1[l][i].abs());
                sum += (e / sk) * (e / sk);
            }
            let err = (sum / 2.0).sqrt();
            let fac11 = err.powf(0.17);
            if err > 1.0 {
                lane.rejected = true;
                lane.h_next = h / 5.0f64.min(fac11 / 0.9);
                continue;
            }
            let fac = (fac11 / lane.facold.powf(0.04) / 0.9).clamp(0.1, 5.0);
            lane.h_next = h / fac;
            lane.facold = err.max(1e-4);
            if lane.rejected {
                lane.h_next = lane.h_next.min(h);
            }
            lane.rejected = false;
            let t_new = if last[l] { limit[l] } else { lane.t + h };
            while lane.gi < grid.len() && grid[lane.gi] <= t_new {
                let s = (grid[lane.gi] - lane.t) / h;
                let s1 = 1.0 - s;
                for i in 0..2 {
                    let ydiff = y1[l][i] - x[i];
                    let bspl = h * k1[l][i] - ydiff;
                    let r4 = h
                        * (-12715105075.0 / 11282082432.0 * k1[l][i]
                            + 87487479700.0 / 32700410799.0 * k3[l][i]
                            - 10690763975.0 / 1880347072.0 * k4[l][i]
                            + 701980252875.0 / 199316789632.0 * k5[l][i]
                            - 1453857185.0 / 822651844.0 * k6[l][i]
                            + 69997945.0 / 29380423.0 * k7[l][i]);
                    out[l].push(
                        x[i] + s
                            * (ydiff + s1 * (bspl + s * ((ydiff - h * k7[l][i] - bspl) + s1 * r4))),
                    );
                }
                lane.gi += 1;
            }
            lane.t = t_new;
            lane.x = y1[l];
            lane.k1 = k7[l];
            if last[l] && lane.si < stops.len() {
                lane.si += 1;
            }
            if lane.t >= t_end {
                lane.done = true;
                active -= 1;
            }
        }
    }
    lanes.map(|lane| lane.calls)
}

/// Every point, `L` at a time (the points' count is a multiple of 8); gives the RHS calls.
fn all_points<const L: usize>(
    points: &[Params],
    x0: [f64; 2],
    grid: &[f64],
    outs: &mut [Vec<f64>],
    stops: &[f64],
) -> usize {
    let mut calls = 0;
    for (group, out) in points.chunks_exact(L).zip(outs.chunks_exact_mut(L)) {
        let p: &[Params; L] = group.try_into().expect("L points");
        let out: &mut [Vec<f64>; L] = out.try_into().expect("L outputs");
        calls += run_lanes::<L>(black_box(p), x0, grid, out, stops)
            .iter()
            .sum::<usize>();
    }
    calls
}

/// The same equations on `L` lanes at once, structure of arrays (`x[state][lane]`,
/// `p[parameter][lane]`), no branch on the lane: what a compiled `L`-lane RHS would be.
#[inline(always)]
fn hand_soa<const L: usize>(t: &[f64; L], x: &[[f64; L]; 2], p: &[[f64; L]; 6]) -> [[f64; L]; 2] {
    let [a, inv_im, k, kf, ps, inv_ca] = p;
    let mut d = [[0.0; L]; 2];
    for l in 0..L {
        let xv = expr::func::ramp(t[l], 0.01, 0.05, 0.0, 0.002);
        d[0][l] = (a[l] * x[1][l] - kf[l] * x[0][l]) * inv_im[l];
        d[1][l] = (k[l] * xv * expr::func::ssqrt(ps[l] - x[1][l]) - a[l] * x[0][l]) * inv_ca[l];
    }
    d
}

/// `run_lanes` with the stages in structure-of-arrays form and no per-lane branch in them (a
/// finished lane runs with `h = 0` until its group is done); the controller, the dense output
/// and the bookkeeping stay per lane. The same arithmetic per lane, so the same bits.
#[allow(clippy::excessive_precision)]
#[inline(never)]
fn run_soa<const L: usize>(
    params: &[Params; L],
    x0: [f64; 2],
    grid: &[f64],
    out: &mut [Vec<f64>; L],
    stops: &[f64],
) -> [usize; L] {
    let (rtol, atol) = (1e-6, 1e-9);
    let t_end = grid[grid.len() - 1];
    let p: [[f64; L]; 6] = std::array::from_fn(|j| std::array::from_fn(|l| params[l][j]));
    let mut t = [grid[0]; L];
    let mut x = [[x0[0]; L], [x0[1]; L]];
    let mut k1 = hand_soa(&t, &x, &p);
    let mut h_next = [1.3e-5; L];
    let mut facold: [f64; L] = [1e-4; L];
    let (mut gi, mut si) = ([1usize; L], [0usize; L]);
    let mut rejected = [false; L];
    let mut done = [false; L];
    let mut calls = [1usize; L];
    for o in out.iter_mut() {
        o.clear();
        o.extend_from_slice(&x0);
    }
    let mut active = L;
    while active > 0 {
        let mut h = [0.0; L];
        let mut last = [false; L];
        let mut limit = [0.0; L];
        for l in 0..L {
            limit[l] = if si[l] < stops.len() {
                stops[si[l]]
            } else {
                t_end
            };
            last[l] = t[l] + 1.01 * h_next[l] >= limit[l];
            h[l] = if done[l] {
                0.0
            } else if last[l] {
                limit[l] - t[l]
            } else {
                h_next[l]
            };
        }
        macro_rules! comb { ($($c:expr, $k:expr),* ; $cl:expr, $kl:expr) => {{
            let mut y = [[0.0; L]; 2];
            for i in 0..2 {
                for l in 0..L {
                    y[i][l] = (x[i][l] + h[l] * (0.0 $(+ $c * $k[i][l])*)) + (h[l] * $cl) * $kl[i][l];
                }
            }
            y
        }} }
        let at = |c: f64| -> [f64; L] { std::array::from_fn(|l| t[l] + c * h[l]) };
        let k2 = hand_soa(&at(0.2), &comb!(; 0.2, k1), &p);
        let k3 = hand_soa(&at(0.3), &comb!(3.0 / 40.0, k1; 9.0 / 40.0, k2), &p);
        let k4 = hand_soa(
            &at(0.8),
            &comb!(44.0 / 45.0, k1, -56.0 / 15.0, k2; 32.0 / 9.0, k3),
            &p,
        );
        let k5 = hand_soa(
            &at(8.0 / 9.0),
            &comb!(19372.0 / 6561.0, k1, -25360.0 / 2187.0, k2, 64448.0 / 6561.0, k3; -212.0 / 729.0, k4),
            &p,
        );
        let k6 = hand_soa(
            &at(1.0),
            &comb!(9017.0 / 3168.0, k1, -355.0 / 33.0, k2, 46732.0 / 5247.0, k3, 49.0 / 176.0, k4; -5103.0 / 18656.0, k5),
            &p,
        );
        let y1 = comb!(35.0 / 384.0, k1, 500.0 / 1113.0, k3, 125.0 / 192.0, k4, -2187.0 / 6784.0, k5; 11.0 / 84.0, k6);
        let k7 = hand_soa(&at(1.0), &y1, &p);
        for l in 0..L {
            if done[l] {
                continue;
            }
            let h = h[l];
            calls[l] += 6;
            let mut sum = 0.0;
            for i in 0..2 {
                let e = h
                    * (71.0 / 57600.0 * k1[i][l] - 71.0 / 16695.0 * k3[i][l]
                        + 71.0 / 1920.0 * k4[i][l]
                        - 17253.0 / 339200.0 * k5[i][l]
                        + 22.0 / 525.0 * k6[i][l]
                        - 1.0 / 40.0 * k7[i][l]);
                let sk = atol + rtol * x[i][l].abs().max(y1[i][l].abs());
                sum += (e / sk) * (e / sk);
            }
            let err = (sum / 2.0).sqrt();
            let fac11 = err.powf(0.17);
            if err > 1.0 {
                rejected[l] = true;
                h_next[l] = h / 5.0f64.min(fac11 / 0.9);
                continue;
            }
            let fac = (fac11 / facold[l].powf(0.04) / 0.9).clamp(0.1, 5.0);
            h_next[l] = h / fac;
            facold[l] = err.max(1e-4);
            if rejected[l] {
                h_next[l] = h_next[l].min(h);
            }
            rejected[l] = false;
            let t_new = if last[l] { limit[l] } else { t[l] + h };
            while gi[l] < grid.len() && grid[gi[l]] <= t_new {
                let s = (grid[gi[l]] - t[l]) / h;
                let s1 = 1.0 - s;
                for i in 0..2 {
                    let ydiff = y1[i][l] - x[i][l];
                    let bspl = h * k1[i][l] - ydiff;
                    let r4 = h
                        * (-12715105075.0 / 11282082432.0 * k1[i][l]
                            + 87487479700.0 / 32700410799.0 * k3[i][l]
                            - 10690763975.0 / 1880347072.0 * k4[i][l]
                            + 701980252875.0 / 199316789632.0 * k5[i][l]
                            - 1453857185.0 / 822651844.0 * k6[i][l]
                            + 69997945.0 / 29380423.0 * k7[i][l]);
                    out[l].push(
                        x[i][l]
                            + s * (ydiff
                                + s1 * (bspl + s * ((ydiff - h * k7[i][l] - bspl) + s1 * r4))),
                    );
                }
                gi[l] += 1;
            }
            t[l] = t_new;
            for i in 0..2 {
                x[i][l] = y1[i][l];
                k1[i][l] = k7[i][l];
            }
            if last[l] && si[l] < stops.len() {
                si[l] += 1;
            }
            if t[l] >= t_end {
                done[l] = true;
                active -= 1;
            }
        }
    }
    calls
}

/// Every point through [`run_soa`], `L` at a time.
fn all_points_soa<const L: usize>(
    points: &[Params],
    x0: [f64; 2],
    grid: &[f64],
    outs: &mut [Vec<f64>],
    stops: &[f64],
) -> usize {
    let mut calls = 0;
    for (group, out) in points.chunks_exact(L).zip(outs.chunks_exact_mut(L)) {
        let p: &[Params; L] = group.try_into().expect("L points");
        let out: &mut [Vec<f64>; L] = out.try_into().expect("L outputs");
        calls += run_soa::<L>(black_box(p), x0, grid, out, stops)
            .iter()
            .sum::<usize>();
    }
    calls
}

fn main() {
    let setup = Setup::new();
    let q = |n: &str| setup.param(n);
    // 64 points spread over the sweep's (K, Kf) grid (a 100 × 100 grid, every 157th point).
    let points: Vec<Params> = (0..64)
        .map(|j| {
            let index = j * 157 % 10_000;
            let (ki, kfi) = (index / 100, index % 100);
            let k = 5e-6 + (2e-5 - 5e-6) * ki as f64 / 99.0;
            let kf = 500.0 + (3000.0 - 500.0) * kfi as f64 / 99.0;
            [q("A"), 1.0 / q("Im"), k, kf, q("Ps"), 1.0 / q("Ca")]
        })
        .collect();
    let x0 = [setup.x0[0], setup.x0[1]];
    let stops = [0.01, 0.06];
    let grid = &setup.grid;
    let fresh = || vec![Vec::with_capacity(grid.len() * 2); points.len()];
    let (mut o1, mut o2, mut o4, mut o8) = (fresh(), fresh(), fresh(), fresh());
    let calls = all_points::<1>(&points, x0, grid, &mut o1, &stops);
    assert_eq!(calls, all_points::<2>(&points, x0, grid, &mut o2, &stops));
    assert_eq!(calls, all_points::<4>(&points, x0, grid, &mut o4, &stops));
    assert_eq!(calls, all_points::<8>(&points, x0, grid, &mut o8, &stops));
    for outs in [&o2, &o4, &o8] {
        for (a, b) in o1.iter().zip(outs) {
            assert_eq!(a.len(), grid.len() * 2);
            assert!(
                a.iter().zip(b).all(|(u, v)| u.to_bits() == v.to_bits()),
                "lanes change the results"
            );
        }
    }
    // floor_probe's own loop, point after point: the same results.
    let floor = |outs: &mut [Vec<f64>]| {
        let mut calls = 0;
        for (p, out) in points.iter().zip(outs.iter_mut()) {
            let p = black_box(p);
            calls += floor_probe_run(|t, x| hand(t, x, p), x0, grid, out, &stops);
        }
        calls
    };
    let mut of = fresh();
    assert_eq!(calls, floor(&mut of));
    assert_eq!(of, o1);
    let (mut s2, mut s4) = (fresh(), fresh());
    assert_eq!(
        calls,
        all_points_soa::<2>(&points, x0, grid, &mut s2, &stops)
    );
    assert_eq!(
        calls,
        all_points_soa::<4>(&points, x0, grid, &mut s4, &stops)
    );
    assert_eq!(s2, o1);
    assert_eq!(s4, o1);
    let mut best = [f64::INFINITY; 7];
    for _ in 0..30 {
        for (which, b) in best.iter_mut().enumerate() {
            let start = Instant::now();
            for _ in 0..5 {
                black_box(match which {
                    0 => all_points::<1>(&points, x0, grid, &mut o1, &stops),
                    1 => all_points::<2>(&points, x0, grid, &mut o2, &stops),
                    2 => all_points::<4>(&points, x0, grid, &mut o4, &stops),
                    3 => all_points::<8>(&points, x0, grid, &mut o8, &stops),
                    4 => floor(&mut of),
                    5 => all_points_soa::<2>(&points, x0, grid, &mut s2, &stops),
                    _ => all_points_soa::<4>(&points, x0, grid, &mut s4, &stops),
                });
            }
            *b = b.min(start.elapsed().as_secs_f64() / 5.0 / points.len() as f64);
        }
    }
    println!(
        "{} points of the (K, Kf) grid, {:.0} RHS calls per point on average, one thread, \
         interleaved best of 30 (results bit for bit equal in every grouping):",
        points.len(),
        calls as f64 / points.len() as f64
    );
    let sequential = best[0].min(best[4]);
    for (label, t) in [
        "lane code, L = 1",
        "2 lanes",
        "4 lanes",
        "8 lanes",
        "floor_probe's loop",
        "2 lanes, SoA",
        "4 lanes, SoA",
    ]
    .iter()
    .zip(best)
    {
        println!(
            "  {label:<20} {:>6.1} µs/point  {:>5.1} ns per RHS call  best sequential / this = {:.2}×",
            t * 1e6,
            t * 1e9 * points.len() as f64 / calls as f64,
            sequential / t
        );
    }
}
