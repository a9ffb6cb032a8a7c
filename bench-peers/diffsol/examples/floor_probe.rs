//! Probe: the fastest a Dopri5 of this algorithm could be on this model: states in registers
//! (`[f64; 2]`), the hand-written RHS inlined, no checks, no counters, the same controller.
//! Run: `cargo run --release --example floor_probe`.
use hydrobond_bench_diffsol::{Run, Setup, accuracy, reference};
use std::time::Instant;

#[inline(always)]
fn hand(t: f64, x: [f64; 2], p: &[f64; 6]) -> [f64; 2] {
    let [a, inv_im, k, kf, ps, inv_ca] = *p;
    let xv = expr::func::ramp(t, 0.01, 0.05, 0.0, 0.002);
    [
        (a * x[1] - kf * x[0]) * inv_im,
        (k * xv * expr::func::ssqrt(ps - x[1]) - a * x[0]) * inv_ca,
    ]
}

#[allow(clippy::excessive_precision)]
fn run(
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

fn main() {
    let setup = Setup::new();
    let reference = reference(&setup);
    let q = |n: &str| setup.param(n);
    let p = [
        q("A"),
        1.0 / q("Im"),
        q("K"),
        q("Kf"),
        q("Ps"),
        1.0 / q("Ca"),
    ];
    let x0 = [setup.x0[0], setup.x0[1]];
    let mut out = Vec::with_capacity(setup.grid.len() * 2);
    let stops = [0.01, 0.06];
    let model = &setup.model;
    let mut ws = model.workspace();
    // The same loop with the RHS inlined, and with the JIT RHS called through the safe
    // `CompiledModel::rhs` (slices in memory, length and workspace checks): the difference is
    // the price of calling compiled code.
    let mut jit = |t: f64, x: [f64; 2]| {
        let mut dx = [0.0; 2];
        model
            .rhs(t, &x, &setup.p, &mut dx, &mut ws)
            .expect("lengths match");
        dx
    };
    for label in [
        "inlined hand-written RHS",
        "JIT RHS through CompiledModel::rhs",
    ] {
        let inlined = label.starts_with("inlined");
        let mut once = |out: &mut Vec<f64>| {
            if inlined {
                run(|t, x| hand(t, x, &p), x0, &setup.grid, out, &stops)
            } else {
                run(&mut jit, x0, &setup.grid, out, &stops)
            }
        };
        let calls = once(&mut out);
        let acc = accuracy(
            &Run {
                states: out.clone(),
                rhs_calls: calls as u64,
                jac_calls: 0,
                steps: 0,
                rejected: 0,
            },
            &reference,
        );
        let mut best = f64::INFINITY;
        for _ in 0..30 {
            let start = Instant::now();
            for _ in 0..20 {
                std::hint::black_box(once(&mut out));
            }
            best = best.min(start.elapsed().as_secs_f64() / 20.0);
        }
        println!(
            "{label}, stops at 10 and 60 ms: {:.1} µs/sim, {calls} RHS calls, {:.1} ns/call, max err v {:.1e} Pa {:.1e}",
            best * 1e6,
            best * 1e9 / calls as f64,
            acc.max_rel[0],
            acc.max_rel[1]
        );
    }
}
