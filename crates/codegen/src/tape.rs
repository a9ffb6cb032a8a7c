//! The tape: the straight-line SSA program both back ends run, one [`Op`] per line.
//!
//! [`crate::lower`] makes tapes from expressions, [`crate::interp`] runs them and
//! [`crate::jit`] turns them into Cranelift functions; this module is the data they share.
//! A tape prints as text ([`Tape`]'s `Display`), one operation per line with registers as
//! `r12` and argument slots as `x[0]`, `p[3]`, `z[1]`, so what a model lowers to can be read
//! and snapshot-tested.

use expr::{BinaryOp, CmpOp, Func, Table};
use std::fmt;

/// A register: the index of the operation that computed it.
pub(crate) type Reg = u32;

/// One operation of a tape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    /// A constant.
    Const(f64),
    /// The time argument.
    Time,
    /// `x[i]`.
    State(u32),
    /// `p[i]`.
    Parameter(u32),
    /// `z[i]`.
    Unknown(u32),
    /// `-a`.
    Neg(Reg),
    /// `a op b` (`^` is `powf`).
    Binary(BinaryOp, Reg, Reg),
    /// `a op b`, `1.0` or `0.0`.
    Compare(CmpOp, Reg, Reg),
    /// `if(c, a, b)`: `a` where `c != 0` (NaN counts as true), else `b`.
    Select(Reg, Reg, Reg),
    /// A one-argument function: sqrt, abs, sign, ssqrt, exp, ln, sin, cos, tan, tanh.
    Unary(Func, Reg),
    /// A two-argument function: min, max (n-ary calls are folded left), atan2, pow.
    Pair(Func, Reg, Reg),
    /// `step(t, t0, from, to)`.
    Step([Reg; 4]),
    /// `ramp(t, t0, duration, from, to)`.
    Ramp([Reg; 5]),
    /// `sine(t, amplitude, frequency_hz, phase_rad, offset)`.
    Sine([Reg; 5]),
    /// Lookup in the tape's table `i`.
    Table(u32, Reg),
    /// Segment slope of the tape's table `i`.
    Slope(u32, Reg),
}

/// A lowered function: operations, where its results go, the tables it reads and the slice
/// lengths it needs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Tape {
    /// The function's name, for errors.
    pub(crate) name: String,
    /// The operations, in execution order.
    pub(crate) ops: Vec<Op>,
    /// `(register, output index)`, in the order the roots were given.
    pub(crate) outputs: Vec<(Reg, u32)>,
    /// Length of `out`: one more than the largest output index.
    pub(crate) n_out: usize,
    /// The tables the function reads, indexed by [`Op::Table`].
    pub(crate) tables: Vec<Table>,
    /// Length of `x`.
    pub(crate) n_states: usize,
    /// Length of `p`.
    pub(crate) n_parameters: usize,
    /// Length of `z`.
    pub(crate) n_unknowns: usize,
}

impl Op {
    /// The registers the operation reads: the first `n` of the array.
    pub(crate) fn operands(&self) -> ([Reg; 5], usize) {
        match *self {
            Op::Const(_) | Op::Time | Op::State(_) | Op::Parameter(_) | Op::Unknown(_) => {
                ([0; 5], 0)
            }
            Op::Neg(a) | Op::Unary(_, a) | Op::Table(_, a) | Op::Slope(_, a) => {
                ([a, 0, 0, 0, 0], 1)
            }
            Op::Binary(_, a, b) | Op::Compare(_, a, b) | Op::Pair(_, a, b) => ([a, b, 0, 0, 0], 2),
            Op::Select(c, a, b) => ([c, a, b, 0, 0], 3),
            Op::Step([a, b, c, d]) => ([a, b, c, d, 0], 4),
            Op::Ramp(args) | Op::Sine(args) => (args, 5),
        }
    }

    /// The operation's name in the text form (`mul`, `lt`, `ssqrt`, `lookup`).
    fn mnemonic(&self) -> &'static str {
        match self {
            Op::Const(_) => "const",
            Op::Time | Op::State(_) | Op::Parameter(_) | Op::Unknown(_) => "load",
            Op::Neg(_) => "neg",
            Op::Binary(op, _, _) => binary_name(*op),
            Op::Compare(op, _, _) => compare_name(*op),
            Op::Select(..) => "select",
            Op::Unary(func, _) | Op::Pair(func, _, _) => func.name(),
            Op::Step(_) => Func::Step.name(),
            Op::Ramp(_) => Func::Ramp.name(),
            Op::Sine(_) => Func::Sine.name(),
            Op::Table(..) => "lookup",
            Op::Slope(..) => "slope",
        }
    }
}

fn binary_name(op: BinaryOp) -> &'static str {
    match op {
        BinaryOp::Add => "add",
        BinaryOp::Sub => "sub",
        BinaryOp::Mul => "mul",
        BinaryOp::Div => "div",
        BinaryOp::Pow => "pow",
    }
}

fn compare_name(op: CmpOp) -> &'static str {
    match op {
        CmpOp::Lt => "lt",
        CmpOp::Le => "le",
        CmpOp::Gt => "gt",
        CmpOp::Ge => "ge",
        CmpOp::Eq => "eq",
        CmpOp::Ne => "ne",
    }
}

/// One operation: `const 0.5`, `t`, `x[0]`, `p[3]`, `z[1]`, or its mnemonic and operands
/// (`mul r4, r7`; a table operand is `table[0]`). Constants print in Rust's shortest
/// round-trip form, so the text is exact and deterministic.
impl fmt::Display for Op {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Op::Const(c) => return write!(f, "const {c:?}"),
            Op::Time => return write!(f, "t"),
            Op::State(i) => return write!(f, "x[{i}]"),
            Op::Parameter(i) => return write!(f, "p[{i}]"),
            Op::Unknown(i) => return write!(f, "z[{i}]"),
            _ => {}
        }
        write!(f, "{}", self.mnemonic())?;
        let mut separator = " ";
        if let Op::Table(k, _) | Op::Slope(k, _) = *self {
            write!(f, " table[{k}]")?;
            separator = ", ";
        }
        let (operands, n) = self.operands();
        for reg in &operands[..n] {
            write!(f, "{separator}r{reg}")?;
            separator = ", ";
        }
        Ok(())
    }
}

/// The text form: a header with the slice lengths, one line per operation (`r5 = mul r3,
/// r4`), one per output (`out[0] = r5`), then the tables the tape reads.
///
/// ```text
/// function `rhs` (x[1], p[2], z[0]) -> out[1]
///   r0 = x[0]
///   r1 = p[1]
///   r2 = mul r0, r1
///   out[0] = r2
/// ```
impl fmt::Display for Tape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "function `{}` (x[{}], p[{}], z[{}]) -> out[{}]",
            self.name, self.n_states, self.n_parameters, self.n_unknowns, self.n_out
        )?;
        for (i, op) in self.ops.iter().enumerate() {
            writeln!(f, "  r{i} = {op}")?;
        }
        for (reg, index) in &self.outputs {
            writeln!(f, "  out[{index}] = r{reg}")?;
        }
        for (k, table) in self.tables.iter().enumerate() {
            writeln!(
                f,
                "  table[{k}] = `{}` ({} points)",
                table.name(),
                table.xs().len()
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::fixtures::{self, Spec};
    use crate::layout::Layout;
    use crate::lower::lower;
    use crate::{Backend, CompiledModel, ModelConfig};
    use expr::ExprPool;

    /// The text of the function `name` of `model` compiled with `config` (interpreter: the
    /// tapes are the same for both back ends).
    fn function(model: &algebra::StateModel, config: ModelConfig, name: &str) -> String {
        let config = ModelConfig {
            compile: crate::CompileConfig::with_backend(Backend::Interpreter),
            ..config
        };
        let m = CompiledModel::new(model, &config).unwrap();
        let program = m.program();
        program
            .function_text(program.function_named(name).unwrap())
            .unwrap()
    }

    #[test]
    fn every_operation_prints() {
        let mut pool = ExprPool::new();
        let table = pool
            .define_table("flow", vec![0.0, 1.0, 2.0], vec![0.0, 1e-3, 4e-3])
            .unwrap();
        let q = pool.parse("flow(t)").unwrap();
        let slope = {
            let t = pool.var("t");
            pool.table_slope(table, t)
        };
        let u = pool
            .parse("step(t, 1, 0, 2) + ramp(t, 0, 1, 0, 1) + sine(t, 1, 50, 0, 0)")
            .unwrap();
        let e = pool
            .parse(
                "-x/k + x^2 - w*u + if(x < k, sqrt(x), abs(x)) + min(x, k, w) + atan2(x, k) \
                 + pow(x, 3) + exp(x) + (x >= 0.5) + (x != k)",
            )
            .unwrap();
        let mut layout = Layout::new();
        layout.time("t").unwrap();
        layout.state("x").unwrap();
        layout.parameter("k").unwrap();
        layout.unknown("w").unwrap();
        layout.bind("u", u).unwrap();
        let tape = lower(&pool, "every op", &[(e, 0), (q, 2), (slope, 1)], &layout).unwrap();
        insta::assert_snapshot!("every_operation", tape.to_string());
    }

    #[test]
    fn valve_cylinder_rhs_with_and_without_hoisted_reciprocals() {
        let model = fixtures::valve_cylinder();
        let hoisted = function(&model, ModelConfig::default(), "rhs");
        let kept = ModelConfig {
            keep_divisions: true,
            ..ModelConfig::default()
        };
        let divisions = function(&model, kept, "rhs");
        // Hoisted: the RHS multiplies by `1/Ca` and `1/Im`, p[8] and p[9]; kept: it divides.
        assert!(
            hoisted.contains("= p[8]") && !hoisted.contains("div"),
            "{hoisted}"
        );
        assert_eq!(divisions.matches("div").count(), 2, "{divisions}");
        insta::assert_snapshot!("valve_cylinder_rhs", hoisted);
        insta::assert_snapshot!("valve_cylinder_rhs_keep_divisions", divisions);
        let prelude = function(&model, ModelConfig::default(), "prelude");
        insta::assert_snapshot!("valve_cylinder_prelude", prelude);
    }

    #[test]
    fn an_implicit_blocks_residual_jacobian_and_sensitivity() {
        let model = fixtures::state_model(&Spec {
            states: &[("P", "(Q - K2*ssqrt(p0))/C", 1e6)],
            parameters: &[("Q", 1e-4), ("K1", 2e-5), ("K2", 3e-5), ("C", 1e-11)],
            blocks: &[(&["p0"], &["K1*ssqrt(P - p0) - K2*ssqrt(p0)"], &[0.0])],
            ..Spec::default()
        });
        let text: Vec<String> = [
            "implicit block 0 residual",
            "implicit block 0 jacobian",
            "implicit sensitivity",
        ]
        .iter()
        .map(|name| function(&model, ModelConfig::default(), name))
        .collect();
        // The sensitivity writes ∂g/∂z, ∂g/∂x and ∂f/∂z: three outputs.
        assert_eq!(
            text[2].lines().next(),
            Some("function `implicit sensitivity` (x[1], p[5], z[1]) -> out[3]")
        );
        insta::assert_snapshot!("series_orifices_block", text.join("\n"));
    }
}
