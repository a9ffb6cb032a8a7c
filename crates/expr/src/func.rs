//! The numeric meaning of the built-in functions, shared by the evaluator and by generated Rust.
//!
//! Code printed by [`ExprPool::rust`](crate::ExprPool::rust) calls [`sign`], [`ssqrt`], [`min`],
//! [`max`], [`step`], [`ramp`] and [`sine`] from here, so a compiled right-hand side and the
//! interpreter agree bit for bit.
//! Every function propagates NaN: `min` and `max` give NaN when either argument is NaN (like
//! Cranelift's `fmin`/`fmax`, unlike `f64::min`), so a NaN is never hidden.

use crate::node::Func;

/// `sign(x)`: `-1.0` for negative, `1.0` for positive, `x` itself for ±0 and NaN (so `sign(0) = 0`).
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

/// The smaller of `a` and `b`, NaN if either is NaN.
pub fn min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

/// The larger of `a` and `b`, NaN if either is NaN.
pub fn max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// The signed square root `sign(x)·sqrt(|x|)` of the turbulent orifice law `Q = K·ssqrt(ΔP)`.
pub fn ssqrt(x: f64) -> f64 {
    sign(x) * x.abs().sqrt()
}

/// `step(t, t0, from, to)`: `from` for `t < t0`, `to` for `t >= t0`.
pub fn step(t: f64, t0: f64, from: f64, to: f64) -> f64 {
    if t < t0 { from } else { to }
}

/// `ramp(t, t0, duration, from, to)`: `from` before `t0`, then linear to reach `to` at
/// `t0 + duration`, then `to`. A zero (or negative) duration is a step at `t0`.
pub fn ramp(t: f64, t0: f64, duration: f64, from: f64, to: f64) -> f64 {
    if t < t0 {
        from
    } else if t >= t0 + duration {
        to
    } else {
        from + (to - from) * (t - t0) / duration
    }
}

/// `sine(t, amplitude, frequency_hz, phase_rad, offset) = offset + amplitude·sin(2π·f·t + phase)`.
pub fn sine(t: f64, amplitude: f64, frequency_hz: f64, phase_rad: f64, offset: f64) -> f64 {
    offset + amplitude * (std::f64::consts::TAU * frequency_hz * t + phase_rad).sin()
}

/// Apply `func` to `args`, which must match its arity; a wrong count gives NaN.
pub fn apply(func: Func, args: &[f64]) -> f64 {
    let arg = |i: usize| args.get(i).copied().unwrap_or(f64::NAN);
    match func {
        Func::Sqrt => arg(0).sqrt(),
        Func::Abs => arg(0).abs(),
        Func::Sign => sign(arg(0)),
        Func::Min => args.iter().copied().reduce(min).unwrap_or(f64::NAN),
        Func::Max => args.iter().copied().reduce(max).unwrap_or(f64::NAN),
        Func::Exp => arg(0).exp(),
        Func::Ln => arg(0).ln(),
        Func::Sin => arg(0).sin(),
        Func::Cos => arg(0).cos(),
        Func::Tan => arg(0).tan(),
        Func::Tanh => arg(0).tanh(),
        Func::Atan2 => arg(0).atan2(arg(1)),
        Func::Pow => arg(0).powf(arg(1)),
        Func::Ssqrt => ssqrt(arg(0)),
        Func::Step => step(arg(0), arg(1), arg(2), arg(3)),
        Func::Ramp => ramp(arg(0), arg(1), arg(2), arg(3), arg(4)),
        Func::Sine => sine(arg(0), arg(1), arg(2), arg(3), arg(4)),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn sign_and_ssqrt() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-2.0), -1.0);
        assert_eq!(sign(3.0), 1.0);
        assert!(sign(f64::NAN).is_nan());
        assert_eq!(ssqrt(-4.0), -2.0);
        assert_eq!(ssqrt(9.0), 3.0);
        assert_eq!(ssqrt(0.0), 0.0);
    }

    #[test]
    fn inputs() {
        assert_eq!(step(0.9, 1.0, 2.0, 5.0), 2.0);
        assert_eq!(step(1.0, 1.0, 2.0, 5.0), 5.0);
        assert_eq!(ramp(0.5, 1.0, 2.0, 0.0, 4.0), 0.0);
        assert_eq!(ramp(2.0, 1.0, 2.0, 0.0, 4.0), 2.0);
        assert_eq!(ramp(3.0, 1.0, 2.0, 0.0, 4.0), 4.0);
        assert_eq!(ramp(9.0, 1.0, 2.0, 0.0, 4.0), 4.0);
        assert_eq!(ramp(1.0, 1.0, 0.0, 0.0, 4.0), 4.0);
        assert_eq!(sine(0.0, 2.0, 1.0, 0.0, 1.0), 1.0);
        assert!((sine(0.25, 2.0, 1.0, 0.0, 1.0) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn apply_min_max() {
        assert_eq!(apply(Func::Min, &[3.0, 1.0, 2.0]), 1.0);
        assert_eq!(apply(Func::Max, &[3.0, 1.0, 2.0]), 3.0);
        assert!(apply(Func::Sqrt, &[]).is_nan());
        assert!(apply(Func::Min, &[1.0, f64::NAN]).is_nan());
        assert!(apply(Func::Max, &[f64::NAN, 1.0]).is_nan());
    }
}
