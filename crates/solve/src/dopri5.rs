//! Dormand–Prince 5(4): adaptive explicit Runge–Kutta, the default for non-stiff models.
//!
//! Follows Hairer's DOPRI5 (Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4–II.6): seven
//! stages with FSAL (the last stage is the next step's first, so six evaluations per step), the
//! PI step-size controller (`β = 0.04`, safety 0.9, step ratio in `[0.2, 10]`, no growth right
//! after a rejection), Hairer's initial step, and the 4th-order continuous extension (Shampine's
//! coefficients) for output and event location, built lazily only for steps that need it.

use crate::error::{Failure, Quantity, first_non_finite};
use crate::rhs::Rhs;
use crate::stepper::{Ctx, Stepper, end_stage_time};

// The coefficients are `tableau.rs`'s (the one copy, also given as data to codegen's fused
// stages); the loop below must keep the operation order `DOPRI5_TABLEAU` states.
use crate::tableau::{
    A21, A31, A32, A41, A42, A43, A51, A52, A53, A54, A61, A62, A63, A64, A65, A71, A73, A74, A75,
    A76, C2, C3, C4, C5, E1, E3, E4, E5, E6, E7,
};
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// PI controller constants (Hairer's defaults).
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;
const SAFE: f64 = 0.9;
/// `ln(1e-4)`: the smallest `facold`, and `facold^−β` for the first step (`facold = 1e-4`).
const LN_FACOLD_MIN: f64 = -9.210_340_371_976_182;
const FACOLD0_POW: f64 = 1.445_439_770_745_927_4;
/// `1/fac1` and `1/fac2`: the step may shrink to 0.2·h and grow to 10·h.
const FACC1: f64 = 1.0 / 0.2;
const FACC2: f64 = 1.0 / 10.0;

/// Dormand–Prince 5(4) with its work vectors (allocated once per solve).
pub(crate) struct Dopri5 {
    t: f64,
    t_prev: f64,
    h: f64,
    h_last: f64,
    /// `facold^−β` of the PI controller, `facold = max(err_prev, 1e-4)`.
    facold_pow: f64,
    rejected: bool,
    x: Vec<f64>,
    x_prev: Vec<f64>,
    /// Stages. After an accepted step `k[0]` is `f(t, x)` (the next step's first stage) and
    /// `k[6]` is the accepted step's first stage, so the dense output can still be built.
    k: [Vec<f64>; 7],
    y1: Vec<f64>,
    tmp: Vec<f64>,
    /// Dense output coefficients `x_prev + θ(r1 + (1−θ)(r2 + θ(r3 + (1−θ) r4)))`.
    r: [Vec<f64>; 4],
    dense_ready: bool,
    /// The fused stages' output: `k2 … k7`, `y1`, the error's sum of squares.
    fused: Vec<f64>,
}

impl Dopri5 {
    /// A Dormand–Prince integrator for `n` states.
    pub(crate) fn new(n: usize) -> Self {
        let v = || vec![0.0; n];
        Self {
            t: 0.0,
            t_prev: 0.0,
            h: 0.0,
            h_last: 0.0,
            facold_pow: FACOLD0_POW,
            rejected: false,
            x: v(),
            x_prev: v(),
            k: std::array::from_fn(|_| v()),
            y1: v(),
            tmp: v(),
            r: std::array::from_fn(|_| v()),
            dense_ready: false,
            fused: vec![0.0; 7 * n + 1],
        }
    }

    /// The six new stages of a step of size `h` from `(t, x)`; leaves the 5th-order solution in
    /// `y1`, `f(t + h, y1)` in `k[6]`, and returns the scaled error norm. The stages at the
    /// step's end are evaluated at `t_right` (see [`end_stage_time`]).
    fn attempt<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        h: f64,
        t_right: f64,
    ) -> Result<f64, Failure> {
        // Asked every attempt: a right-hand side may start offering them mid-solve.
        if let Some(result) = self.attempt_fused(ctx, h, t_right) {
            return result;
        }
        let t = self.t;
        let n = self.x.len();
        // Re-slicing every vector to `n` once lets the compiler drop the bounds checks below. Each
        // stage point adds the newest stage last, so only one multiply-add per stage waits for
        // the RHS (floating-point sums are not reassociated by the compiler).
        let x = &self.x[..n];
        let y = &mut self.tmp[..n];
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let k1 = &k1[..n];
        for i in 0..n {
            y[i] = x[i] + h * A21 * k1[i];
        }
        ctx.eval(t + C2 * h, y, k2)?;
        let k2 = &k2[..n];
        for i in 0..n {
            y[i] = (x[i] + h * A31 * k1[i]) + h * A32 * k2[i];
        }
        ctx.eval(t + C3 * h, y, k3)?;
        let k3 = &k3[..n];
        for i in 0..n {
            y[i] = (x[i] + h * (A41 * k1[i] + A42 * k2[i])) + h * A43 * k3[i];
        }
        ctx.eval(t + C4 * h, y, k4)?;
        let k4 = &k4[..n];
        for i in 0..n {
            y[i] = (x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i])) + h * A54 * k4[i];
        }
        ctx.eval(t + C5 * h, y, k5)?;
        let k5 = &k5[..n];
        for i in 0..n {
            y[i] = (x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i]))
                + h * A65 * k5[i];
        }
        ctx.eval(t_right, y, k6)?;
        let k6 = &k6[..n];
        let y1 = &mut self.y1[..n];
        for i in 0..n {
            y1[i] = (x[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i]))
                + h * A76 * k6[i];
        }
        ctx.eval(t_right, y1, k7)?;
        let k7 = &k7[..n];
        // The embedded error estimate, reusing `tmp`.
        for i in 0..n {
            y[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i])
                + h * E7 * k7[i];
        }
        Ok(ctx.error_norm(y, x, y1))
    }

    /// [`attempt`](Self::attempt) through [`Rhs::dopri5_stages`]; `None` when the right-hand
    /// side has no fused stages. The same stages, solution and error norm (bit for bit), the same
    /// failures (the first non-finite stage, at its time).
    fn attempt_fused<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        h: f64,
        t_right: f64,
    ) -> Option<Result<f64, Failure>> {
        let (t, n) = (self.t, self.x.len());
        let tolerances = (&ctx.settings.rtol[..], &ctx.settings.atol[..]);
        let given = ctx.rhs.dopri5_stages(
            (t, h, t_right),
            &self.x,
            &self.k[0],
            tolerances,
            &mut self.fused,
        )?;
        ctx.stats.rhs_calls += 6;
        ctx.stats.fused_attempts += 1;
        if let Err(e) = given {
            return Some(Err(Failure::Rhs {
                t,
                error: e.in_call(crate::rhs::RhsCall::Derivatives),
            }));
        }
        let times = [
            t + C2 * h,
            t + C3 * h,
            t + C4 * h,
            t + C5 * h,
            t_right,
            t_right,
        ];
        for (s, stage_time) in times.into_iter().enumerate() {
            let stage = &self.fused[s * n..(s + 1) * n];
            if let Some((i, value)) = first_non_finite(stage) {
                return Some(Err(Failure::NonFinite {
                    t: stage_time,
                    quantity: Quantity::Derivative(i),
                    value,
                }));
            }
            self.k[s + 1].copy_from_slice(stage);
        }
        self.y1.copy_from_slice(&self.fused[6 * n..7 * n]);
        let norm = (self.fused[7 * n] / n.max(1) as f64).sqrt();
        Some(Ok(if norm.is_nan() { f64::INFINITY } else { norm }))
    }

    /// Builds the dense output coefficients of the last accepted step.
    fn prepare_dense(&mut self) {
        let h = self.h_last;
        // After acceptance k[0] holds f at the new point (stage 7) and k[6] the old first stage.
        let [k7, _, k3, k4, k5, k6, k1] = &self.k;
        let [r1, r2, r3, r4] = &mut self.r;
        for i in 0..self.x.len() {
            let ydiff = self.x[i] - self.x_prev[i];
            let bspl = h * k1[i] - ydiff;
            r1[i] = ydiff;
            r2[i] = bspl;
            r3[i] = ydiff - h * k7[i] - bspl;
            r4[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        self.dense_ready = true;
    }
}

impl Stepper for Dopri5 {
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
        ctx.eval(t, x, &mut self.k[0])?;
        self.h = match ctx.settings.h0 {
            Some(h0) => h0,
            None => {
                let [k1, k2, k3, ..] = &mut self.k;
                ctx.initial_step(t, x, k1, (k2, k3), 5)?
            }
        };
        self.facold_pow = FACOLD0_POW;
        self.rejected = false;
        self.dense_ready = false;
        Ok(())
    }

    fn step<R: Rhs + ?Sized>(&mut self, ctx: &mut Ctx<'_, R>, t_end: f64) -> Result<(), Failure> {
        loop {
            ctx.check_budget(self.t)?;
            let mut h = self.h.min(ctx.settings.h_max);
            if 0.1 * h <= self.t.abs() * f64::EPSILON {
                return Err(Failure::StepTooSmall { t: self.t, h });
            }
            let last = self.t + 1.01 * h >= t_end;
            if last {
                h = t_end - self.t;
            }
            let err = match self.attempt(ctx, h, end_stage_time(self.t, h, last, t_end)) {
                Ok(err) => err,
                Err(f) if ctx.may_retry(&f) => {
                    self.rejected = true;
                    self.h = (0.25 * h).max(ctx.settings.h_min);
                    continue;
                }
                Err(f) => return Err(f),
            };
            // err^EXPO1 and facold^−BETA through one logarithm per attempt (two `powf` cost
            // more than the rest of the controller).
            let ln_err = err.ln();
            let fac11 = (EXPO1 * ln_err).exp();
            if err <= 1.0 {
                let fac = (fac11 * self.facold_pow / SAFE).clamp(FACC2, FACC1);
                let mut h_new = h / fac;
                self.facold_pow = (-BETA * ln_err.max(LN_FACOLD_MIN)).exp();
                if self.rejected {
                    h_new = h_new.min(h);
                }
                self.rejected = false;
                self.h = h_new.min(ctx.settings.h_max).max(ctx.settings.h_min);
                self.h_last = h;
                self.t_prev = self.t;
                self.t = if last { t_end } else { self.t + h };
                std::mem::swap(&mut self.x, &mut self.x_prev);
                std::mem::swap(&mut self.x, &mut self.y1);
                self.k.swap(0, 6);
                self.dense_ready = false;
                ctx.stats.steps_accepted += 1;
                return Ctx::<R>::check_state(self.t, &self.x);
            }
            ctx.stats.steps_rejected += 1;
            if h <= ctx.settings.h_min {
                return Err(Failure::StepTooSmall { t: self.t, h });
            }
            let h_new = h / FACC1.min(fac11 / SAFE);
            self.rejected = true;
            self.h = h_new.max(ctx.settings.h_min);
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

    fn resume<R: Rhs + ?Sized>(&mut self, ctx: &mut Ctx<'_, R>) -> Result<(), Failure> {
        // FSAL would reuse f from the left of the corner; the next step needs it from the right.
        self.dense_ready = false;
        self.h_last = 0.0;
        self.x_prev.copy_from_slice(&self.x);
        self.t_prev = self.t;
        ctx.eval(self.t, &self.x, &mut self.k[0])
    }

    fn rollback(&mut self) {
        std::mem::swap(&mut self.x, &mut self.x_prev);
        self.k.swap(0, 6);
        self.t = self.t_prev;
        self.h = self.h_last;
        self.h_last = 0.0;
        self.dense_ready = false;
    }

    fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        if self.h_last <= 0.0 {
            out.copy_from_slice(&self.x);
            return;
        }
        if !self.dense_ready {
            self.prepare_dense();
        }
        let s = (t - self.t_prev) / self.h_last;
        let s1 = 1.0 - s;
        let [r1, r2, r3, r4] = &self.r;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.x_prev[i] + s * (r1[i] + s1 * (r2[i] + s * (r3[i] + s1 * r4[i])));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn controller_constants() {
        assert!((LN_FACOLD_MIN - 1e-4f64.ln()).abs() < 1e-15);
        assert!((FACOLD0_POW - 1e-4f64.powf(-BETA)).abs() < 1e-15);
    }
}
