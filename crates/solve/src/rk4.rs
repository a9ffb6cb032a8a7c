//! Classical 4th-order Runge–Kutta at a fixed step: the book's CSSL default.
//!
//! Steps land on the lattice `t0 + k·dt` (computed by multiplication, so no drift), on `t_end`
//! and on stop times; after an event restart or a stop time the next step goes to the next
//! lattice time. Dense output uses the
//! method's own 3rd-order continuous extension, so grid times off the lattice cost no extra
//! evaluation.

use crate::error::Failure;
use crate::rhs::Rhs;
use crate::stepper::{Ctx, Stepper, end_stage_time};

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
        std::mem::swap(&mut self.x, &mut self.x_prev);
        let h6 = h / 6.0;
        for (i, y) in self.x.iter_mut().enumerate() {
            *y = self.x_prev[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        self.t_prev = t;
        self.t = target;
        ctx.stats.steps_accepted += 1;
        Ctx::<R>::check_state(target, &self.x)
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
