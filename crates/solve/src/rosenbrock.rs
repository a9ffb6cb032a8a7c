//! Rodas4: the stiff method. A linearly implicit (Rosenbrock) method of order 4 with an embedded
//! order-3 error estimate, L-stable and stiffly accurate, after Hairer's RODAS (Hairer & Wanner,
//! *Solving ODEs II*, §IV.7, coefficient set 1 of `rodas.f`).
//!
//! Each step evaluates the Jacobian once (analytic, or forward differences), factorises
//! `I/(hγ) − J` once and reuses that factorisation for all six stages; a rejected step keeps the
//! Jacobian and refactorises with the new `h`. The linear solver is chosen once per solve
//! (`linear.rs`): nalgebra's dense LU, or, for a right-hand side with the Jacobian pattern of a large,
//! sparse system (`linear::auto_is_sparse`), faer's sparse LU whose symbolic analysis is done once per solve and only the
//! numeric factorisation repeated. Non-autonomous models get `∂f/∂t`
//! by a forward difference in `t`. Step control is Hairer's (ratio in `[0.2, 6]`, safety 0.9)
//! with Gustafsson's predictive controller. Dense output is the method's own 3rd-order
//! continuous extension.
//!
//! Stiff accuracy means the last stage is the solution and `u₆` is the error estimate, so the
//! method damps infinitely stiff components completely, which is what a 1e-12 m³/Pa pump-chamber
//! compliance beside a 1 s load needs.

use crate::config::LinearSolver;
use crate::error::{Failure, Quantity, first_non_finite};
use crate::linear::IterationMatrix;
use crate::rhs::Rhs;
use crate::stepper::{Ctx, Stepper, end_stage_time};

const GAMMA: f64 = 0.25;
/// Stage times `c_i`.
const C: [f64; 6] = [0.0, 0.386, 0.21, 0.63, 1.0, 1.0];
/// `γ_i` (the sums of the `Γ` rows), multiplying `h·∂f/∂t`.
const D: [f64; 6] = [0.25, -0.1043, 0.1035, -0.362_000_000_000_002_3e-1, 0.0, 0.0];
/// `A` (row i: coefficients of `u_1 … u_{i−1}` in the stage point); row 6 is row 5 plus `u_5`.
const A: [[f64; 5]; 6] = [
    [0.0; 5],
    [1.544, 0.0, 0.0, 0.0, 0.0],
    [
        0.946_678_528_081_582_6,
        0.255_701_169_898_328_4,
        0.0,
        0.0,
        0.0,
    ],
    [
        3.314_825_187_068_521,
        2.896_124_015_972_201,
        0.998_641_913_997_781_7,
        0.0,
        0.0,
    ],
    [
        1.221_224_509_226_641,
        6.019_134_481_288_629,
        12.537_083_329_320_87,
        -0.687_886_036_105_895,
        0.0,
    ],
    [
        1.221_224_509_226_641,
        6.019_134_481_288_629,
        12.537_083_329_320_87,
        -0.687_886_036_105_895,
        1.0,
    ],
];
/// `C` (row i: coefficients of `u_j/h` added to stage i's right-hand side).
const CC: [[f64; 5]; 6] = [
    [0.0; 5],
    [-5.6688, 0.0, 0.0, 0.0, 0.0],
    [
        -2.430_093_356_833_875,
        -0.206_359_915_709_191_5,
        0.0,
        0.0,
        0.0,
    ],
    [
        -0.107_352_905_815_137_5,
        -9.594_562_251_023_355,
        -20.470_286_148_096_16,
        0.0,
        0.0,
    ],
    [
        7.496_443_313_967_647,
        -10.246_804_314_643_52,
        -33.999_903_528_199_05,
        11.708_908_932_061_6,
        0.0,
    ],
    [
        8.083_246_795_921_522,
        -7.981_132_988_064_893,
        -31.521_594_328_743_71,
        16.319_305_431_231_36,
        -6.058_818_238_834_054,
    ],
];
/// Dense output: `x(θ) = (1−θ)x₀ + θ(x₁ + (1−θ)(Σ D2_j u_j + θ Σ D3_j u_j))`.
const D2: [f64; 5] = [
    10.126_235_083_445_86,
    -7.487_995_877_610_167,
    -34.800_918_615_557_47,
    -7.992_771_707_568_823,
    1.025_137_723_295_662,
];
const D3: [f64; 5] = [
    -0.676_280_339_280_125_3,
    6.087_714_651_680_015,
    16.430_843_208_924_78,
    24.767_225_114_183_86,
    -6.594_389_125_716_872,
];

const SAFE: f64 = 0.9;
/// The step may grow to 6·h (`h/FAC_MIN`) and shrink to 0.2·h (`h/FAC_MAX`).
const FAC_MIN: f64 = 1.0 / 6.0;
const FAC_MAX: f64 = 5.0;
/// Halvings of a step whose iteration matrix is singular before giving up (Hairer's 5).
const MAX_SINGULAR: u32 = 5;

/// Rodas4 with its work vectors and matrices (allocated once per solve).
pub(crate) struct Rodas4 {
    n: usize,
    t: f64,
    t_prev: f64,
    h: f64,
    h_last: f64,
    x: Vec<f64>,
    x_prev: Vec<f64>,
    /// `f(t, x)`, `∂f/∂t` and the Jacobian at the current point: row-major `n × n` for the
    /// dense solver, one value per pattern entry for the sparse one.
    f0: Vec<f64>,
    ft: Vec<f64>,
    jac: Vec<f64>,
    jac_fresh: bool,
    lu: IterationMatrix,
    /// The right-hand side's Jacobian pattern (empty when it has none), and, for the dense
    /// solver, a buffer for the values on it (scattered into `jac`).
    pattern: Vec<(u32, u32)>,
    pattern_values: Vec<f64>,
    /// Stage increments `u_1 … u_6`.
    u: [Vec<f64>; 6],
    y: Vec<f64>,
    ynew: Vec<f64>,
    dy: Vec<f64>,
    /// Finite differences: perturbed state, its `f`, and the largest `|x_j|` seen.
    fd_x: Vec<f64>,
    fd_f: Vec<f64>,
    seen: Vec<f64>,
    /// Sparse differences (Curtis–Powell–Reid): columns that share no row are perturbed
    /// together, one evaluation per group. The columns of each group, the pattern entries each
    /// group's evaluation fills, and each column's increment. Empty for the dense solver.
    groups: Vec<Vec<u32>>,
    group_entries: Vec<Vec<u32>>,
    fd_delta: Vec<f64>,
    /// Gustafsson's controller memory.
    h_acc: f64,
    err_acc: f64,
    accepted: u64,
    rejected: bool,
    dense: [Vec<f64>; 2],
    dense_ready: bool,
}

/// Greedy column grouping for sparse differences: column `j` joins the first group that has no
/// column sharing a row with it. Returns each group's columns and the pattern entries (indices
/// into `pattern`) its evaluation fills. A banded pattern of bandwidth `w` needs about `w`
/// groups whatever `n`: a lumped line's Jacobian costs three evaluations.
fn column_groups(n: usize, pattern: &[(u32, u32)]) -> (Vec<Vec<u32>>, Vec<Vec<u32>>) {
    let mut rows_of: Vec<Vec<u32>> = vec![Vec::new(); n];
    let mut cols_of: Vec<Vec<u32>> = vec![Vec::new(); n];
    for &(i, j) in pattern {
        rows_of[j as usize].push(i);
        cols_of[i as usize].push(j);
    }
    let mut group_of: Vec<Option<usize>> = vec![None; n];
    let mut used: Vec<usize> = Vec::new();
    let mut groups: Vec<Vec<u32>> = Vec::new();
    for j in 0..n {
        if rows_of[j].is_empty() {
            continue;
        }
        used.clear();
        for &i in &rows_of[j] {
            for &other in &cols_of[i as usize] {
                if let Some(g) = group_of[other as usize] {
                    used.push(g);
                }
            }
        }
        let g = (0..).find(|g| !used.contains(g)).unwrap_or(0);
        if g == groups.len() {
            groups.push(Vec::new());
        }
        groups[g].push(j as u32);
        group_of[j] = Some(g);
    }
    let mut entries: Vec<Vec<u32>> = vec![Vec::new(); groups.len()];
    for (k, &(_, j)) in pattern.iter().enumerate() {
        if let Some(g) = group_of[j as usize] {
            entries[g].push(k as u32);
        }
    }
    (groups, entries)
}

impl Rodas4 {
    /// A Rodas4 integrator for `rhs`, with the linear solver chosen for its size and pattern;
    /// an invalid pattern is an error (its message says why).
    pub(crate) fn new<R: Rhs + ?Sized>(rhs: &R, linear: LinearSolver) -> Result<Self, String> {
        let n = rhs.n_states();
        let pattern = rhs.jacobian_pattern();
        let lu = IterationMatrix::choose(n, pattern, linear)?;
        let pattern = pattern.map(<[_]>::to_vec).unwrap_or_default();
        let (groups, group_entries) = if lu.is_sparse() {
            column_groups(n, &pattern)
        } else {
            (Vec::new(), Vec::new())
        };
        let (jac_len, pattern_values) = if lu.is_sparse() {
            (pattern.len(), Vec::new())
        } else {
            (n * n, vec![0.0; pattern.len()])
        };
        let v = || vec![0.0; n];
        Ok(Self {
            n,
            t: 0.0,
            t_prev: 0.0,
            h: 0.0,
            h_last: 0.0,
            x: v(),
            x_prev: v(),
            f0: v(),
            ft: v(),
            jac: vec![0.0; jac_len],
            jac_fresh: false,
            lu,
            pattern,
            pattern_values,
            u: std::array::from_fn(|_| v()),
            y: v(),
            ynew: v(),
            dy: v(),
            fd_x: v(),
            fd_f: v(),
            seen: v(),
            groups,
            group_entries,
            fd_delta: v(),
            h_acc: 0.0,
            err_acc: 1.0,
            accepted: 0,
            rejected: false,
            dense: std::array::from_fn(|_| v()),
            dense_ready: false,
        })
    }

    /// `∂f/∂x` (analytic or forward differences) and, unless autonomous, `∂f/∂t` at `(t, x)`;
    /// `f0 = f(t, x)` must already be current.
    fn prepare_jacobian<R: Rhs + ?Sized>(&mut self, ctx: &mut Ctx<'_, R>) -> Result<(), Failure> {
        let t = self.t;
        ctx.stats.jacobian_calls += 1;
        let given = if self.lu.is_sparse() {
            ctx.rhs.jacobian_values(t, &self.x, &mut self.jac)
        } else {
            self.dense_analytic_jacobian(ctx)
        };
        let analytic = match given {
            Some(Err(e)) => {
                return Err(Failure::Rhs {
                    t,
                    error: e.in_call(crate::rhs::RhsCall::Jacobian),
                });
            }
            Some(Ok(())) => true,
            None => {
                self.difference_jacobian(ctx)?;
                false
            }
        };
        if first_non_finite(&self.jac).is_some() {
            // An infinite analytic slope at this very point (the strict orifice law at ΔP = 0,
            // typically at rest at t = 0), or its 0/0 and 0·∞ forms (`x/ssqrt(P)`-like terms,
            // `x·∂ssqrt(P)/∂P` with x = 0), which are NaN: f itself is finite there, so the
            // differences across the point are finite, and the step-size control judges the
            // result. Only when the differences are not finite either is an entry named, and
            // then it is the difference Jacobian's: the entry that really is undefined.
            if !analytic {
                return Err(self.non_finite_jacobian(t));
            }
            ctx.stats.difference_fallbacks += 1;
            self.difference_jacobian(ctx)?;
            if first_non_finite(&self.jac).is_some() {
                return Err(self.non_finite_jacobian(t));
            }
        }
        if !ctx.rhs.is_autonomous() {
            let delta = (f64::EPSILON * t.abs().max(1e-5)).sqrt();
            let t_delta = t + delta;
            ctx.eval(t_delta, &self.x, &mut self.fd_f)?;
            let delta = t_delta - t;
            for ((ft, fd), f0) in self.ft.iter_mut().zip(&self.fd_f).zip(&self.f0) {
                *ft = (fd - f0) / delta;
            }
        }
        self.jac_fresh = true;
        Ok(())
    }

    /// The dense Jacobian from [`Rhs::jacobian`], or else scattered from
    /// [`Rhs::jacobian_values`] on the pattern; `None` when the right-hand side has neither.
    fn dense_analytic_jacobian<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
    ) -> Option<Result<(), crate::rhs::RhsError>> {
        let (t, n) = (self.t, self.n);
        if let Some(result) = ctx.rhs.jacobian(t, &self.x, &mut self.jac) {
            return Some(result);
        }
        if self.pattern.is_empty() {
            return None;
        }
        let result = ctx
            .rhs
            .jacobian_values(t, &self.x, &mut self.pattern_values)?;
        self.jac.fill(0.0);
        for (&(r, c), v) in self.pattern.iter().zip(&self.pattern_values) {
            self.jac[r as usize * n + c as usize] = *v;
        }
        Some(result)
    }

    /// The failure naming the first non-finite Jacobian entry.
    fn non_finite_jacobian(&self, t: f64) -> Failure {
        let (k, value) = first_non_finite(&self.jac).unwrap_or((0, f64::NAN));
        let (row, col) = self.entry(k);
        Failure::NonFinite {
            t,
            quantity: Quantity::Jacobian(row, col),
            value,
        }
    }

    /// `(row, column)` of entry `k` of the Jacobian storage.
    fn entry(&self, k: usize) -> (usize, usize) {
        if self.lu.is_sparse() {
            let (r, c) = self.pattern[k];
            (r as usize, c as usize)
        } else {
            (k / self.n, k % self.n)
        }
    }

    /// Forward-difference Jacobian: one evaluation per state for the dense solver, one per
    /// group of structurally independent columns for the sparse one (the increment is
    /// documented on [`Rhs::jacobian`]).
    fn difference_jacobian<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
    ) -> Result<(), Failure> {
        let (t, n) = (self.t, self.n);
        let sqrt_eps = f64::EPSILON.sqrt();
        for j in 0..n {
            let xj = self.x[j];
            self.seen[j] = self.seen[j].max(xj.abs());
            let floor = ctx.settings.atol[j] / ctx.settings.rtol[j];
            let typical = self.seen[j]
                .max((self.h * self.f0[j]).abs())
                .max(floor)
                .max(1e-5);
            self.fd_delta[j] = (xj + sqrt_eps * typical) - xj;
        }
        self.fd_x.copy_from_slice(&self.x);
        if !self.lu.is_sparse() {
            for j in 0..n {
                let xj = self.x[j];
                self.fd_x[j] = xj + self.fd_delta[j];
                ctx.eval(t, &self.fd_x, &mut self.fd_f)?;
                self.fd_x[j] = xj;
                let inv_delta = 1.0 / self.fd_delta[j];
                for i in 0..n {
                    self.jac[i * n + j] = (self.fd_f[i] - self.f0[i]) * inv_delta;
                }
            }
            return Ok(());
        }
        for (columns, entries) in self.groups.iter().zip(&self.group_entries) {
            for &j in columns {
                let j = j as usize;
                self.fd_x[j] = self.x[j] + self.fd_delta[j];
            }
            ctx.eval(t, &self.fd_x, &mut self.fd_f)?;
            for &j in columns {
                let j = j as usize;
                self.fd_x[j] = self.x[j];
            }
            // Within a group no two columns share a row, so each row's change is one entry's.
            for &k in entries {
                let (i, j) = self.pattern[k as usize];
                let (i, j) = (i as usize, j as usize);
                self.jac[k as usize] = (self.fd_f[i] - self.f0[i]) / self.fd_delta[j];
            }
        }
        Ok(())
    }

    /// The six stages of a step of size `h` with the factorised matrix; returns the scaled error
    /// norm, or `None` when a linear solve was numerically singular.
    fn stages<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        h: f64,
        t_right: f64,
    ) -> Result<Option<f64>, Failure> {
        let autonomous = ctx.rhs.is_autonomous();
        let (n, inv_h) = (self.n, 1.0 / h);
        for i in 0..6 {
            let (done, rest) = self.u.split_at_mut(i);
            let ui = &mut rest[0][..n];
            let f = if i == 0 {
                &self.f0[..n]
            } else {
                // The stage point x + Σ a_ij u_j, accumulated one vector at a time.
                let y = &mut self.y[..n];
                y.copy_from_slice(&self.x[..n]);
                for (u, a) in done.iter().zip(&A[i]) {
                    for (y, u) in y.iter_mut().zip(&u[..n]) {
                        *y += a * u;
                    }
                }
                let t_stage = if C[i] == 1.0 {
                    t_right
                } else {
                    self.t + C[i] * h
                };
                ctx.eval(t_stage, y, &mut self.dy)?;
                &self.dy[..n]
            };
            // The right-hand side f + h·γ_i·∂f/∂t + Σ (c_ij/h) u_j, then the solve in place.
            if autonomous {
                ui.copy_from_slice(f);
            } else {
                let hd = h * D[i];
                for ((ui, f), ft) in ui.iter_mut().zip(f).zip(&self.ft[..n]) {
                    *ui = f + hd * ft;
                }
            }
            for (u, c) in done.iter().zip(&CC[i]) {
                let c = c * inv_h;
                for (ui, u) in ui.iter_mut().zip(&u[..n]) {
                    *ui += c * u;
                }
            }
            ctx.stats.linear_solves += 1;
            if !self.lu.solve(ui) {
                return Ok(None);
            }
        }
        // The stiffly accurate solution: the last stage point plus u₆; u₆ is the error estimate.
        for ((yn, y), u6) in self.ynew.iter_mut().zip(&self.y).zip(&self.u[5]) {
            *yn = y + u6;
        }
        Ok(Some(ctx.error_norm(&self.u[5], &self.x, &self.ynew)))
    }

    /// Accepts the step of size `h` with error `err`: moves to the new point, chooses the next h.
    fn accept<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        h: f64,
        err: f64,
        t_new: f64,
    ) -> Result<(), Failure> {
        let mut fac = (err.sqrt().sqrt() / SAFE).clamp(FAC_MIN, FAC_MAX);
        self.accepted += 1;
        if self.accepted > 1 {
            let gus = (self.h_acc / h) * (err * err / self.err_acc).sqrt().sqrt() / SAFE;
            fac = fac.max(gus.clamp(FAC_MIN, FAC_MAX));
        }
        self.h_acc = h;
        self.err_acc = err.max(1e-2);
        let mut h_new = h / fac;
        if self.rejected {
            h_new = h_new.min(h);
        }
        self.rejected = false;
        self.h = h_new.min(ctx.settings.h_max).max(ctx.settings.h_min);
        self.h_last = h;
        self.t_prev = self.t;
        self.t = t_new;
        std::mem::swap(&mut self.x, &mut self.x_prev);
        std::mem::swap(&mut self.x, &mut self.ynew);
        self.jac_fresh = false;
        self.dense_ready = false;
        ctx.stats.steps_accepted += 1;
        Ctx::<R>::check_state(self.t, &self.x)
    }
}

impl Stepper for Rodas4 {
    fn start<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        t: f64,
        x: &[f64],
    ) -> Result<(), Failure> {
        self.t = t;
        self.t_prev = t;
        self.h_last = 0.0;
        self.x.copy_from_slice(x);
        self.x_prev.copy_from_slice(x);
        ctx.eval(t, x, &mut self.f0)?;
        self.h = match ctx.settings.h0 {
            Some(h0) => h0,
            None => ctx.initial_step(t, x, &self.f0, (&mut self.fd_x, &mut self.fd_f), 4)?,
        };
        self.h_acc = self.h;
        self.err_acc = 1.0;
        self.accepted = 0;
        self.rejected = false;
        self.dense_ready = false;
        self.prepare_jacobian(ctx)
    }

    fn step<R: Rhs + ?Sized>(&mut self, ctx: &mut Ctx<'_, R>, t_end: f64) -> Result<(), Failure> {
        if !self.jac_fresh {
            ctx.eval(self.t, &self.x, &mut self.f0)?;
            self.prepare_jacobian(ctx)?;
        }
        let mut singular = 0;
        loop {
            ctx.check_budget(self.t)?;
            let mut h = self.h.min(ctx.settings.h_max);
            if 0.1 * h <= self.t.abs() * f64::EPSILON {
                return Err(Failure::StepTooSmall { t: self.t, h });
            }
            let last = self.t + 1.0001 * h >= t_end;
            if last {
                h = t_end - self.t;
            }
            ctx.stats.lu_factorisations += 1;
            if self.lu.is_sparse() {
                ctx.stats.sparse_factorisations += 1;
            }
            let err = if self.lu.factor_shifted(1.0 / (h * GAMMA), &self.jac) {
                match self.stages(ctx, h, end_stage_time(self.t, h, last, t_end)) {
                    Ok(err) => err,
                    Err(f) if ctx.may_retry(&f) => {
                        self.rejected = true;
                        self.h = (0.25 * h).max(ctx.settings.h_min);
                        continue;
                    }
                    Err(f) => return Err(f),
                }
            } else {
                None
            };
            let Some(err) = err else {
                singular += 1;
                ctx.stats.steps_rejected += 1;
                if singular >= MAX_SINGULAR {
                    return Err(Failure::Singular { t: self.t, h });
                }
                self.h = 0.5 * h;
                self.rejected = true;
                continue;
            };
            if err <= 1.0 {
                let t_new = if last { t_end } else { self.t + h };
                return self.accept(ctx, h, err, t_new);
            }
            ctx.stats.steps_rejected += 1;
            if h <= ctx.settings.h_min {
                return Err(Failure::StepTooSmall { t: self.t, h });
            }
            self.rejected = true;
            self.h =
                (h / (err.sqrt().sqrt() / SAFE).clamp(FAC_MIN, FAC_MAX)).max(ctx.settings.h_min);
        }
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn x(&self) -> &[f64] {
        &self.x
    }

    fn t_prev(&self) -> f64 {
        self.t_prev
    }

    fn resume<R: Rhs + ?Sized>(&mut self, _ctx: &mut Ctx<'_, R>) -> Result<(), Failure> {
        // The next step re-evaluates f and the Jacobian at the current point.
        self.jac_fresh = false;
        self.dense_ready = false;
        self.h_last = 0.0;
        self.x_prev.copy_from_slice(&self.x);
        self.t_prev = self.t;
        Ok(())
    }

    fn rollback(&mut self) {
        std::mem::swap(&mut self.x, &mut self.x_prev);
        self.t = self.t_prev;
        self.h = self.h_last;
        self.h_last = 0.0;
        self.jac_fresh = false;
        self.dense_ready = false;
    }

    fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        if self.h_last <= 0.0 {
            out.copy_from_slice(&self.x);
            return;
        }
        if !self.dense_ready {
            let [c2, c3] = &mut self.dense;
            c2.fill(0.0);
            c3.fill(0.0);
            for ((u, d2), d3) in self.u[..5].iter().zip(&D2).zip(&D3) {
                for ((c2, c3), u) in c2.iter_mut().zip(c3.iter_mut()).zip(u) {
                    *c2 += d2 * u;
                    *c3 += d3 * u;
                }
            }
            self.dense_ready = true;
        }
        let s = (t - self.t_prev) / self.h_last;
        let [c2, c3] = &self.dense;
        for (k, o) in out.iter_mut().enumerate() {
            *o = (1.0 - s) * self.x_prev[k] + s * (self.x[k] + (1.0 - s) * (c2[k] + s * c3[k]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The groups cover every column with entries, and no two columns of a group share a row.
    fn check_groups(n: usize, pattern: &[(u32, u32)]) -> usize {
        let (groups, entries) = column_groups(n, pattern);
        let mut covered = vec![false; n];
        for (columns, entries) in groups.iter().zip(&entries) {
            let mut rows = std::collections::BTreeSet::new();
            for &k in entries {
                let (i, j) = pattern[k as usize];
                assert!(columns.contains(&j));
                assert!(rows.insert(i), "row {i} twice in one group");
                covered[j as usize] = true;
            }
        }
        let with_entries: Vec<bool> = (0..n as u32)
            .map(|j| pattern.iter().any(|&(_, c)| c == j))
            .collect();
        assert_eq!(covered, with_entries);
        assert_eq!(entries.iter().map(Vec::len).sum::<usize>(), pattern.len());
        groups.len()
    }

    #[test]
    fn column_groups_of_a_band_and_of_a_full_matrix() {
        let n = 50;
        let tridiagonal: Vec<(u32, u32)> = (0..n as u32)
            .flat_map(|i| {
                [
                    i.checked_sub(1),
                    Some(i),
                    (i + 1 < n as u32).then_some(i + 1),
                ]
                .into_iter()
                .flatten()
                .map(move |j| (i, j))
            })
            .collect();
        assert_eq!(check_groups(n, &tridiagonal), 3);
        let full: Vec<(u32, u32)> = (0..4).flat_map(|i| (0..4).map(move |j| (i, j))).collect();
        assert_eq!(check_groups(4, &full), 4);
        // An empty column (a state nothing depends on) belongs to no group.
        assert_eq!(check_groups(3, &[(0, 0), (1, 0), (2, 2)]), 1);
    }
}
