//! Classical 4th-order Runge–Kutta at a fixed step: the book's CSSL default.
//!
//! Steps land on the lattice `t0 + k·dt` (computed by multiplication, so no drift), on `t_end`
//! and on stop times; after an event restart or a stop time the next step goes to the next
//! lattice time. Dense output uses the
//! method's own 3rd-order continuous extension, so grid times off the lattice cost no extra
//! evaluation.
//!
//! A fixed step has no error test, so each step estimates how well it resolves the model's
//! fastest dynamics from the stages it already has: with `Y3 = x + h/2·k2` and `Y4 = x + h·k3`,
//! `h·‖f(Y4) − f(Y3)‖ / ‖Y4 − Y3‖ = ‖k4 − k3‖ / ‖k3 − k2/2‖` estimates `h·|λ|` of the dominant
//! local mode (exactly `h·λ` for `dx/dt = λx`), in the norm weighted by the tolerances. Beyond
//! [`STABILITY_LIMIT`] for [`UNSTABLE_STEPS`] steps in a row the run is unstable and stops with
//! an error (before the blow-up, so the last good state is good); above [`RESOLVED_LIMIT`] it
//! finishes with a [`SolveWarning`](crate::SolveWarning).

use crate::error::Failure;
use crate::output::SolveWarning;
use crate::rhs::Rhs;
use crate::stepper::{Ctx, Stepper, end_stage_time};

/// `h·|λ|` beyond which RK4 is unstable: its stability region reaches 2.785 on the negative real
/// axis and 2.83 on the imaginary axis, so beyond 3 no mode of that speed is damped.
pub(crate) const STABILITY_LIMIT: f64 = 3.0;

/// Steps in a row beyond [`STABILITY_LIMIT`] before the run stops: a single step across a
/// switch of the model can show a large ratio without any instability.
pub(crate) const UNSTABLE_STEPS: u32 = 3;

/// `h·|λ|` above which a step does not resolve the mode (its relative error per step is then
/// about `(h·|λ|)⁵/120`, and the dense output's much more); a run with [`UNSTABLE_STEPS`] such
/// steps or more is finished with a warning.
pub(crate) const RESOLVED_LIMIT: f64 = 1.0;

/// The smallest weighted stage difference `h·‖k3 − k2/2‖` the ratio is trusted on: below it the
/// state hardly moves and the ratio is rounding noise.
const RATIO_FLOOR: f64 = 1.0;

/// RK4 with its work vectors (allocated once per solve).
pub(crate) struct Rk4 {
    dt: f64,
    t0: f64,
    t: f64,
    t_prev: f64,
    x: Vec<f64>,
    x_prev: Vec<f64>,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    /// Steps in a row with `h·|λ|` beyond [`STABILITY_LIMIT`].
    unstable_run: u32,
    /// Steps with `h·|λ|` above [`RESOLVED_LIMIT`], and the largest ratio with its time.
    unresolved: u64,
    worst: (f64, f64),
}

impl Rk4 {
    /// RK4 at step `dt` for `n` states on the lattice starting at `t0`.
    pub(crate) fn new(n: usize, dt: f64, t0: f64) -> Self {
        Self {
            dt,
            t0,
            t: t0,
            t_prev: t0,
            x: vec![0.0; n],
            x_prev: vec![0.0; n],
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
            unstable_run: 0,
            unresolved: 0,
            worst: (t0, 0.0),
        }
    }

    /// The next lattice time after `t`, or `t_end` when that is within `1e-6·dt`.
    fn next_target(&self, t_end: f64) -> f64 {
        let mut k = ((self.t - self.t0) / self.dt).floor() + 1.0;
        let mut target = self.t0 + k * self.dt;
        while target <= self.t {
            k += 1.0;
            target = self.t0 + k * self.dt;
        }
        if target >= t_end || t_end - target <= 1e-6 * self.dt {
            t_end
        } else {
            target
        }
    }
}

impl Rk4 {
    /// Count a step of estimated `h·|λ|` = `ratio` from `t`; the third unstable step in a row
    /// is an error.
    fn watch(&mut self, t: f64, h: f64, ratio: f64) -> Result<(), Failure> {
        if ratio > RESOLVED_LIMIT {
            self.unresolved += 1;
        }
        if ratio > self.worst.1 {
            self.worst = (t, ratio);
        }
        if ratio > STABILITY_LIMIT {
            self.unstable_run += 1;
        } else {
            self.unstable_run = 0;
        }
        if self.unstable_run >= UNSTABLE_STEPS {
            // Reported at the lattice step (a step shortened to land on a stop time has a
            // proportionally smaller ratio).
            return Err(Failure::Unstable {
                t,
                h: self.dt,
                ratio: ratio * self.dt / h,
            });
        }
        Ok(())
    }
}

/// The estimate of `h·|λ|` of the dominant local mode from one step's stages, in the norm
/// weighted by `1/(atol + rtol·|x|)`; `None` when the stages hardly differ (at rest).
/// `y4` is the fourth stage's state `x + h·k3`.
fn step_ratio<R: Rhs + ?Sized>(
    ctx: &Ctx<'_, R>,
    x: &[f64],
    y4: &[f64],
    [k2, k3, k4]: [&[f64]; 3],
    h: f64,
) -> Option<f64> {
    let (rtol, atol) = (&ctx.settings.rtol, &ctx.settings.atol);
    let (mut numerator, mut denominator) = (0.0, 0.0);
    for i in 0..x.len() {
        let scale = atol[i] + rtol[i] * x[i].abs().max(y4[i].abs());
        if scale <= 0.0 {
            continue;
        }
        let (a, b) = ((k4[i] - k3[i]) / scale, (k3[i] - 0.5 * k2[i]) / scale);
        numerator += a * a;
        denominator += b * b;
    }
    let moved = h * denominator.sqrt();
    (moved.is_finite() && moved > RATIO_FLOOR).then(|| (numerator / denominator).sqrt())
}

impl Stepper for Rk4 {
    fn start<R: Rhs + ?Sized>(
        &mut self,
        _ctx: &mut Ctx<'_, R>,
        t: f64,
        x: &[f64],
    ) -> Result<(), Failure> {
        self.t = t;
        self.t_prev = t;
        self.x.copy_from_slice(x);
        self.x_prev.copy_from_slice(x);
        Ok(())
    }

    fn step<R: Rhs + ?Sized>(&mut self, ctx: &mut Ctx<'_, R>, t_end: f64) -> Result<(), Failure> {
        ctx.check_budget(self.t)?;
        let t = self.t;
        let target = self.next_target(t_end);
        let h = target - t;
        let [k1, k2, k3, k4] = &mut self.k;
        let (x, tmp) = (&self.x, &mut self.tmp);
        ctx.eval(t, x, k1)?;
        for ((y, x), k) in tmp.iter_mut().zip(x).zip(k1.iter()) {
            *y = x + 0.5 * h * k;
        }
        ctx.eval(t + 0.5 * h, tmp, k2)?;
        for ((y, x), k) in tmp.iter_mut().zip(x).zip(k2.iter()) {
            *y = x + 0.5 * h * k;
        }
        ctx.eval(t + 0.5 * h, tmp, k3)?;
        for ((y, x), k) in tmp.iter_mut().zip(x).zip(k3.iter()) {
            *y = x + h * k;
        }
        ctx.eval(end_stage_time(t, h, target == t_end, t_end), tmp, k4)?;
        let ratio = step_ratio(
            ctx,
            x,
            tmp,
            [k2.as_slice(), k3.as_slice(), k4.as_slice()],
            h,
        );
        let h6 = h / 6.0;
        for (i, y) in tmp.iter_mut().enumerate() {
            *y = x[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        // Nothing is committed before these checks, so a failure keeps the last good state.
        Ctx::<R>::check_state(target, tmp)?;
        if let Some(ratio) = ratio {
            self.watch(t, h, ratio)?;
        }
        std::mem::swap(&mut self.x, &mut self.x_prev);
        std::mem::swap(&mut self.x, &mut self.tmp);
        self.t_prev = t;
        self.t = target;
        ctx.stats.steps_accepted += 1;
        Ok(())
    }

    fn warnings(&self) -> Vec<SolveWarning> {
        if self.unresolved < u64::from(UNSTABLE_STEPS) {
            return Vec::new();
        }
        let (t, ratio) = self.worst;
        vec![SolveWarning::Rk4Unresolved {
            dt: self.dt,
            steps: self.unresolved,
            t,
            ratio,
        }]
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
        // Every RK4 step evaluates its first stage afresh.
        Ok(())
    }

    fn rollback(&mut self) {
        std::mem::swap(&mut self.x, &mut self.x_prev);
        self.t = self.t_prev;
    }

    fn interpolate(&mut self, t: f64, out: &mut [f64]) {
        let h = self.t - self.t_prev;
        if h <= 0.0 {
            out.copy_from_slice(&self.x);
            return;
        }
        let s = (t - self.t_prev) / h;
        let (s2, s3) = (s * s, s * s * s);
        let b1 = s - 1.5 * s2 + 2.0 / 3.0 * s3;
        let b23 = s2 - 2.0 / 3.0 * s3;
        let b4 = -0.5 * s2 + 2.0 / 3.0 * s3;
        let [k1, k2, k3, k4] = &self.k;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.x_prev[i] + h * (b1 * k1[i] + b23 * (k2[i] + k3[i]) + b4 * k4[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Config, FnRhs, SolveError, SolveWarning, Solver, solve, uniform_grid};

    fn decay(dt: f64) -> Result<crate::Trajectory, SolveError> {
        // dx/dt = −1000·x: h·λ = −1000·dt.
        let rhs = FnRhs::new(1, |_, x: &[f64], dx: &mut [f64]| dx[0] = -1000.0 * x[0]);
        let grid = uniform_grid(0.0, 1.0, 11);
        solve(&rhs, &[1.0], &grid, Solver::Rk4 { dt }, &Config::default())
    }

    #[test]
    fn an_unstable_step_stops_the_run_before_the_blow_up() {
        // issue 13: at h·λ = −10 RK4 grows by ~290 per step; it used to exit with 1e72.
        let Err(SolveError::Unstable { ratio, h, last, .. }) = decay(0.01) else {
            panic!("{:?}", decay(0.01))
        };
        assert!(
            (ratio - 10.0).abs() < 1e-9,
            "h·|λ| of a linear decay is exact: {ratio}"
        );
        assert_eq!(h, 0.01);
        assert!(
            last.values.iter().all(|v| v.is_finite() && v.abs() < 1e6),
            "{last}"
        );
        let message = decay(0.01).err().map(|e| e.to_string()).unwrap_or_default();
        assert!(message.contains("take dt ≤ 1.0e-3 s"), "{message}");
    }

    #[test]
    fn an_unresolved_but_stable_run_finishes_with_a_warning() {
        let Ok(run) = decay(0.0015) else {
            panic!("{:?}", decay(0.0015))
        };
        let [SolveWarning::Rk4Unresolved { ratio, steps, .. }] = run.warnings[..] else {
            panic!("{:?}", run.warnings)
        };
        assert!((ratio - 1.5).abs() < 1e-9, "{ratio}");
        assert!(steps >= 3, "{steps}");
        let resolved = decay(1e-4).map(|r| r.warnings);
        assert_eq!(resolved, Ok(vec![]));
    }

    #[test]
    fn steps_return_to_the_lattice_after_a_restart() {
        let mut rk4 = Rk4::new(1, 0.1, 0.0);
        rk4.t = 0.25; // restarted at an event between lattice times
        assert!((rk4.next_target(1.0) - 0.3).abs() < 1e-15);
        rk4.t = 0.1 + 0.2; // 0.30000000000000004: a lattice time, up to rounding
        assert!((rk4.next_target(1.0) - 0.4).abs() < 1e-15);
        rk4.t = 0.95;
        assert_eq!(rk4.next_target(0.98), 0.98, "never past the limit");
        rk4.t = 0.9;
        assert_eq!(
            rk4.next_target(1.0 + 1e-9),
            1.0 + 1e-9,
            "no sliver step before t_end"
        );
    }
}
