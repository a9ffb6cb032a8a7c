//! The reference interpreter: runs a [`Tape`] over a caller-owned register buffer.
//!
//! It is the oracle of the JIT in tests and the fallback where there is no JIT. Every
//! operation calls the same Rust function as `expr`'s evaluator (`f64::sin`, `f64::powf`,
//! [`expr::func::sign`], [`expr::Table::lookup`], …), so the interpreter, the JIT and
//! `expr::Evaluator` agree bit for bit.

use crate::tape::{Op, Reg, Tape};
use expr::{Func, Table, func};

/// `min(a, b)`: NaN if either is NaN, else `b` if `b < a`, else `a`.
///
/// This is [`expr::func::min`] with its tie made explicit: for `+0` and `−0` it returns the
/// first argument, which is what `f64::min` does at run time on x86-64 (Cranelift's `fmin`
/// would return `−0`). The JIT emits the same comparison and selects.
pub(crate) fn min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else if b < a {
        b
    } else {
        a
    }
}

/// `max(a, b)`: NaN if either is NaN, else `b` if `b > a`, else `a` (see [`min`]).
pub(crate) fn max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else if b > a {
        b
    } else {
        a
    }
}

/// A one-argument function, as `expr::func::apply` computes it.
pub(crate) fn unary(func: Func, a: f64) -> f64 {
    match func {
        Func::Sqrt => a.sqrt(),
        Func::Abs => a.abs(),
        Func::Sign => func::sign(a),
        Func::Ssqrt => func::ssqrt(a),
        Func::Exp => a.exp(),
        Func::Ln => a.ln(),
        Func::Sin => a.sin(),
        Func::Cos => a.cos(),
        Func::Tan => a.tan(),
        Func::Tanh => a.tanh(),
        // Lowering never makes a one-argument op of the others.
        _ => f64::NAN,
    }
}

/// A two-argument function.
pub(crate) fn pair(func: Func, a: f64, b: f64) -> f64 {
    match func {
        Func::Min => min(a, b),
        Func::Max => max(a, b),
        Func::Atan2 => a.atan2(b),
        Func::Pow => a.powf(b),
        // Lowering never makes a two-argument op of the others.
        _ => f64::NAN,
    }
}

/// The inputs of one call.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Inputs<'a> {
    pub(crate) t: f64,
    pub(crate) x: &'a [f64],
    pub(crate) p: &'a [f64],
    pub(crate) z: &'a [f64],
}

/// Run `tape`, writing its outputs to `out`.
///
/// The caller has checked the slice lengths against the tape; `regs` must hold at least
/// `tape.ops.len()` values.
pub(crate) fn run(tape: &Tape, inputs: Inputs<'_>, regs: &mut [f64], out: &mut [f64]) {
    for (i, op) in tape.ops.iter().enumerate() {
        regs[i] = eval_op(&tape.tables, *op, inputs, regs);
    }
    for &(reg, index) in &tape.outputs {
        out[index as usize] = regs[reg as usize];
    }
}

/// The value of `op`, its operands read from `r`.
#[inline]
pub(crate) fn eval_op(tables: &[Table], op: Op, inputs: Inputs<'_>, r: &[f64]) -> f64 {
    let g = |reg: Reg| r[reg as usize];
    match op {
        Op::Const(c) => c,
        Op::Time => inputs.t,
        Op::State(i) => inputs.x[i as usize],
        Op::Parameter(i) => inputs.p[i as usize],
        Op::Unknown(i) => inputs.z[i as usize],
        Op::Neg(a) => -g(a),
        Op::Binary(op, a, b) => op.apply(g(a), g(b)),
        Op::Compare(op, a, b) => op.apply(g(a), g(b)),
        Op::Select(c, a, b) => {
            if g(c) != 0.0 {
                g(a)
            } else {
                g(b)
            }
        }
        Op::Unary(f, a) => unary(f, g(a)),
        Op::Pair(f, a, b) => pair(f, g(a), g(b)),
        Op::Step([t, t0, from, to]) => func::step(g(t), g(t0), g(from), g(to)),
        Op::Ramp([t, t0, d, from, to]) => func::ramp(g(t), g(t0), g(d), g(from), g(to)),
        Op::Sine([t, a, f, ph, off]) => func::sine(g(t), g(a), g(f), g(ph), g(off)),
        Op::Table(k, a) => tables[k as usize].lookup(g(a)),
        Op::Slope(k, a) => tables[k as usize].slope(g(a)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_max_ties_and_nan() {
        assert_eq!(min(0.0, -0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(min(-0.0, 0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(max(-0.0, 0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(min(2.0, 1.0), 1.0);
        assert_eq!(max(2.0, 1.0), 2.0);
        assert!(min(f64::NAN, 1.0).is_nan() && max(1.0, f64::NAN).is_nan());
    }
}
