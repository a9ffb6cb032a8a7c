//! What every integrator offers the driver ([`Stepper`]), the evaluation context they share
//! ([`Ctx`]: the RHS, the settings and the counters), and the common step-size helpers.

use crate::config::Settings;
use crate::error::{Failure, Quantity, first_non_finite};
use crate::rhs::Rhs;
use crate::stats::Stats;

/// The right-hand side with its counters and the checked settings of one solve.
pub(crate) struct Ctx<'a, R: ?Sized> {
    pub(crate) rhs: &'a R,
    pub(crate) settings: Settings,
    pub(crate) stats: Stats,
    non_finite_retries: u32,
}

/// How many attempted steps of the adaptive methods may hit a non-finite derivative (and be
/// retried at a quarter of the step) before the solve stops with [`Failure::NonFinite`].
const MAX_NON_FINITE_RETRIES: u32 = 10;

impl<'a, R: Rhs + ?Sized> Ctx<'a, R> {
    pub(crate) fn new(rhs: &'a R, settings: Settings) -> Self {
        Self {
            rhs,
            settings,
            stats: Stats::default(),
            non_finite_retries: 0,
        }
    }

    /// Whether a failed step attempt may be retried with a smaller step: only for a non-finite
    /// derivative at a trial stage (a stage that overshot into a region where the model is
    /// undefined), at most [`MAX_NON_FINITE_RETRIES`] times per solve. The retries also pin down
    /// where the derivative first becomes non-finite, so the final error names a time close to it.
    pub(crate) fn may_retry(&mut self, failure: &Failure) -> bool {
        let retry = matches!(
            failure,
            Failure::NonFinite {
                quantity: Quantity::Derivative(_),
                ..
            }
        ) && self.non_finite_retries < MAX_NON_FINITE_RETRIES;
        if retry {
            self.non_finite_retries += 1;
            self.stats.steps_rejected += 1;
        }
        retry
    }

    /// `out = f(t, x)`, counted and checked for NaN/Inf. Always inlined: the integrators call it
    /// in their innermost loop, and inlining lets a small RHS be scheduled with the stage sums.
    #[inline(always)]
    pub(crate) fn eval(&mut self, t: f64, x: &[f64], out: &mut [f64]) -> Result<(), Failure> {
        self.stats.rhs_calls += 1;
        if let Err(e) = self.rhs.eval(t, x, out) {
            return Err(Failure::Rhs {
                t,
                error: e.in_call(crate::rhs::RhsCall::Derivatives),
            });
        }
        match first_non_finite(out) {
            None => Ok(()),
            Some((i, value)) => Err(Failure::NonFinite {
                t,
                quantity: Quantity::Derivative(i),
                value,
            }),
        }
    }

    /// Fails when the step budget is spent; called before each step attempt.
    #[inline]
    pub(crate) fn check_budget(&self, t: f64) -> Result<(), Failure> {
        if self.stats.steps_attempted() >= self.settings.max_steps {
            Err(Failure::TooManySteps { t })
        } else {
            Ok(())
        }
    }

    /// The weighted RMS norm of `err` against `sk_i = atol_i + rtol_i·max(|y0_i|, |y1_i|)`;
    /// a non-finite result counts as a huge error (the step is rejected and shrunk).
    #[inline]
    pub(crate) fn error_norm(&self, err: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        let n = err.len();
        let (y0, y1) = (&y0[..n], &y1[..n]);
        let (rtol, atol) = (&self.settings.rtol[..n], &self.settings.atol[..n]);
        let mut sum = 0.0;
        for i in 0..n {
            let sk = atol[i] + rtol[i] * y0[i].abs().max(y1[i].abs());
            let r = err[i] / sk;
            sum += r * r;
        }
        let norm = (sum / n.max(1) as f64).sqrt();
        if norm.is_nan() { f64::INFINITY } else { norm }
    }

    /// Fails when the accepted state has a NaN or infinite entry.
    #[inline]
    pub(crate) fn check_state(t: f64, x: &[f64]) -> Result<(), Failure> {
        match first_non_finite(x) {
            None => Ok(()),
            Some((i, value)) => Err(Failure::NonFinite {
                t,
                quantity: Quantity::State(i),
                value,
            }),
        }
    }

    /// Hairer's initial step (`hinit` of DOPRI5): from `‖f0‖`, `‖x0‖` and the change of `f`
    /// over a trial explicit Euler step, for a method whose local error is `O(h^order)`.
    /// Uses `x1` and `f1` as scratch; costs one RHS evaluation.
    pub(crate) fn initial_step(
        &mut self,
        t: f64,
        x0: &[f64],
        f0: &[f64],
        scratch: (&mut [f64], &mut [f64]),
        order: i32,
    ) -> Result<f64, Failure> {
        let (x1, f1) = scratch;
        let h_max = self.settings.h_max;
        let (mut dnf, mut dny) = (0.0, 0.0);
        for i in 0..x0.len() {
            let sk = self.settings.atol[i] + self.settings.rtol[i] * x0[i].abs();
            dnf += (f0[i] / sk).powi(2);
            dny += (x0[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        h = h.min(h_max);
        for i in 0..x0.len() {
            x1[i] = x0[i] + h * f0[i];
        }
        self.eval(t + h, x1, f1)?;
        let mut der2: f64 = 0.0;
        for i in 0..x0.len() {
            let sk = self.settings.atol[i] + self.settings.rtol[i] * x0[i].abs();
            der2 += ((f1[i] - f0[i]) / sk).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(1.0 / f64::from(order))
        };
        Ok((100.0 * h).min(h1).min(h_max).max(self.settings.h_min))
    }
}

/// The time at which a step from `t` of size `h` evaluates its stages at the step's end.
///
/// A step that lands on its limit `t_end` (a stop time, an event, the end of the span) belongs
/// to the interval left of it, so those stages see `f` just before `t_end`: at the largest
/// float below it. Where `f` jumps at `t_end` (`step(t, t0, …)` is `to` from `t0` on), the
/// step then integrates the branch it actually covers; where `f` is continuous it makes no
/// difference.
#[inline]
pub(crate) fn end_stage_time(t: f64, h: f64, last: bool, t_end: f64) -> f64 {
    if last { t_end.next_down() } else { t + h }
}

/// One integrator, driven step by step by the driver, which owns the output grid and the events.
///
/// The stepper keeps the last accepted point `(t, x)` and the one before, `(t_prev, x_prev)`;
/// [`interpolate`](Stepper::interpolate) is valid on `[t_prev, t]`.
pub(crate) trait Stepper {
    /// (Re)starts at `(t, x)`: fresh first stage, fresh step size.
    fn start<R: Rhs + ?Sized>(
        &mut self,
        ctx: &mut Ctx<'_, R>,
        t: f64,
        x: &[f64],
    ) -> Result<(), Failure>;

    /// Takes one accepted step, never past `t_end`, retrying rejected attempts internally.
    fn step<R: Rhs + ?Sized>(&mut self, ctx: &mut Ctx<'_, R>, t_end: f64) -> Result<(), Failure>;

    /// Time of the last accepted point.
    fn t(&self) -> f64;

    /// State at the last accepted point.
    fn x(&self) -> &[f64];

    /// Start time of the last accepted step.
    fn t_prev(&self) -> f64;

    /// Dense output: the state at `t` in `[t_prev, t]` into `out`.
    fn interpolate(&mut self, t: f64, out: &mut [f64]);

    /// The right-hand side may change at the current point (a stop time: an input's step or
    /// corner): refresh whatever the next step would reuse from the last one, keeping the step
    /// size. Called after the output through the current point has been written.
    fn resume<R: Rhs + ?Sized>(&mut self, ctx: &mut Ctx<'_, R>) -> Result<(), Failure>;

    /// Discards the last accepted step: back to `(t_prev, x_prev)`, ready to step again (the
    /// driver does this to land a step on an event instead of stepping across it).
    fn rollback(&mut self);

    /// What the solve should tell its caller although it finished (RK4's unresolved steps).
    fn warnings(&self) -> Vec<crate::output::SolveWarning> {
        Vec::new()
    }
}
