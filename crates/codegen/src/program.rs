//! Programs: several compiled functions sharing one back end (one `JITModule`, or tapes for the
//! interpreter), with safe, length-checked calls.

use crate::error::CodegenError;
use crate::interp::{self, Inputs};
use crate::jit::{self, JitProgram, OptLevel, RawFn};
use crate::layout::Layout;
use crate::lower;
use crate::tape::Tape;
use expr::{ExprId, ExprPool};
use serde::{Deserialize, Serialize};

/// Which back end runs the compiled functions.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Backend {
    /// Machine code from Cranelift (the default).
    #[default]
    Jit,
    /// The reference interpreter: the oracle in tests, and the fallback where there is no JIT.
    Interpreter,
}

/// How to compile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct CompileConfig {
    /// The back end.
    pub backend: Backend,
    /// Cranelift's optimisation level (JIT only).
    pub opt_level: OptLevel,
    /// Run Cranelift's IR verifier on every function (JIT only; on by default in debug builds).
    pub verify: bool,
}

impl Default for CompileConfig {
    fn default() -> Self {
        CompileConfig {
            backend: Backend::Jit,
            opt_level: OptLevel::None,
            verify: cfg!(debug_assertions),
        }
    }
}

impl CompileConfig {
    /// The default configuration with this back end.
    pub fn with_backend(backend: Backend) -> Self {
        CompileConfig {
            backend,
            ..CompileConfig::default()
        }
    }
}

/// A function of a [`Program`], as returned by [`ProgramBuilder::add`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FunctionId(usize);

/// The arguments of a compiled function: the time, the states, the parameters and the
/// implicit-block unknowns (empty slices where the layout has none).
#[derive(Debug, Clone, Copy)]
pub struct Args<'a> {
    /// The time.
    pub t: f64,
    /// The states, `layout.n_states()` of them.
    pub x: &'a [f64],
    /// The parameters, `layout.n_parameters()` of them.
    pub p: &'a [f64],
    /// The unknowns, `layout.n_unknowns()` of them.
    pub z: &'a [f64],
}

/// Collects functions to compile together.
///
/// ```
/// use codegen::{Args, CompileConfig, Layout, ProgramBuilder};
/// let mut pool = expr::ExprPool::new();
/// let f = pool.parse("k*x^2 + t").unwrap();
/// let g = pool.parse("sign(x)").unwrap();
/// let mut layout = Layout::new();
/// layout.time("t")?;
/// layout.state("x")?;
/// layout.parameter("k")?;
/// let mut builder = ProgramBuilder::new(&pool);
/// let both = builder.add("both", &[(f, 0), (g, 1)], &layout)?;
/// let program = builder.build(&CompileConfig::default())?;
/// let mut scratch = program.scratch();
/// let mut out = [0.0; 2];
/// let args = Args { t: 1.0, x: &[-3.0], p: &[2.0], z: &[] };
/// program.eval(both, args, &mut out, &mut scratch)?;
/// assert_eq!(out, [19.0, -1.0]);
/// # Ok::<(), codegen::CodegenError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ProgramBuilder<'p> {
    pool: &'p ExprPool,
    tapes: Vec<Tape>,
}

impl<'p> ProgramBuilder<'p> {
    /// A builder for functions over expressions of `pool`.
    pub fn new(pool: &'p ExprPool) -> Self {
        ProgramBuilder {
            pool,
            tapes: Vec::new(),
        }
    }

    /// Add a function named `name` that writes `out[index] = value of root` for each
    /// `(root, index)`; `out` has length one more than the largest index, and indices not
    /// listed are left as they are.
    ///
    /// Fails if a root reads a variable `layout` does not name, if two roots share an index,
    /// or if a root is not a node of the pool.
    pub fn add(
        &mut self,
        name: &str,
        outputs: &[(ExprId, usize)],
        layout: &Layout,
    ) -> Result<FunctionId, CodegenError> {
        let tape = lower::lower(self.pool, name, outputs, layout)?;
        self.tapes.push(tape);
        Ok(FunctionId(self.tapes.len() - 1))
    }

    /// Compile every function added.
    pub fn build(self, config: &CompileConfig) -> Result<Program, CodegenError> {
        crate::jit::count_compilation();
        let jit = match config.backend {
            Backend::Jit => Some(Box::new(jit::compile(
                &self.tapes.iter().map(jit::Body::Tape).collect::<Vec<_>>(),
                config.opt_level,
                config.verify,
            )?)),
            Backend::Interpreter => None,
        };
        let entries = self
            .tapes
            .iter()
            .enumerate()
            .map(|(i, tape)| Entry {
                lengths: [
                    tape.n_states,
                    tape.n_parameters,
                    tape.n_unknowns,
                    tape.n_out,
                ],
                code: jit.as_ref().and_then(|program| program.functions[i]),
            })
            .collect();
        let scratch_len = self.tapes.iter().map(|t| t.ops.len()).max().unwrap_or(0);
        Ok(Program {
            entries,
            tapes: self.tapes,
            jit,
            scratch_len,
        })
    }
}

/// What a call needs, kept small and together: the slice lengths and the machine code.
#[derive(Debug, Clone, Copy)]
struct Entry {
    /// `x`, `p`, `z`, `out`.
    lengths: [usize; 4],
    /// The entry point, `None` for the interpreter (and for a function without outputs, which
    /// the interpreter runs as the no-op it is).
    code: Option<RawFn>,
}

/// Compiled functions, callable from any thread (`Program: Send + Sync`).
///
/// Calls never allocate; the interpreter keeps its registers in a caller-owned [`Scratch`].
#[derive(Debug)]
pub struct Program {
    entries: Vec<Entry>,
    tapes: Vec<Tape>,
    /// Owns the code the entries point into (freed on drop, after which nothing calls it).
    jit: Option<Box<JitProgram>>,
    scratch_len: usize,
}

/// Work space of the interpreter back end (unused by the JIT); one per caller.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    registers: Vec<f64>,
}

impl Program {
    /// The back end that runs the functions.
    pub fn backend(&self) -> Backend {
        match self.jit {
            Some(_) => Backend::Jit,
            None => Backend::Interpreter,
        }
    }

    /// A work space sized for every function of this program.
    pub fn scratch(&self) -> Scratch {
        Scratch {
            registers: vec![0.0; self.scratch_len],
        }
    }

    /// Number of functions.
    pub fn len(&self) -> usize {
        self.tapes.len()
    }

    /// Whether the program has no functions.
    pub fn is_empty(&self) -> bool {
        self.tapes.is_empty()
    }

    /// The length of `out` function `f` writes.
    pub fn output_len(&self, f: FunctionId) -> Result<usize, CodegenError> {
        self.tape(f).map(|t| t.n_out)
    }

    /// Number of tape operations of `f` (about one per distinct expression node).
    pub fn operation_count(&self, f: FunctionId) -> Result<usize, CodegenError> {
        self.tape(f).map(|t| t.ops.len())
    }

    /// The text form of function `f` as both back ends run it: a header with its slice
    /// lengths, one operation per line (registers `r0`, `r1`, … in execution order; arguments
    /// `t`, `x[i]`, `p[i]`, `z[i]`; constants exact), where each output comes from, and the
    /// tables it reads. Deterministic: the same expressions give the same text.
    ///
    /// ```
    /// use codegen::{CompileConfig, Layout, ProgramBuilder};
    /// let mut pool = expr::ExprPool::new();
    /// let f = pool.parse("k*x + 1").unwrap();
    /// let mut layout = Layout::new();
    /// layout.state("x")?;
    /// layout.parameter("k")?;
    /// let mut builder = ProgramBuilder::new(&pool);
    /// let id = builder.add("f", &[(f, 0)], &layout)?;
    /// let program = builder.build(&CompileConfig::default())?;
    /// assert_eq!(program.function_text(id)?, "\
    /// function `f` (x[1], p[1], z[0]) -> out[1]
    ///   r0 = p[0]
    ///   r1 = x[0]
    ///   r2 = mul r0, r1
    ///   r3 = const 1.0
    ///   r4 = add r2, r3
    ///   out[0] = r4
    /// ");
    /// # Ok::<(), codegen::CodegenError>(())
    /// ```
    pub fn function_text(&self, f: FunctionId) -> Result<String, CodegenError> {
        self.tape(f).map(|t| t.to_string())
    }

    /// The function called `name` (the first, if several are).
    #[cfg(test)]
    pub(crate) fn function_named(&self, name: &str) -> Option<FunctionId> {
        self.tapes
            .iter()
            .position(|t| t.name == name)
            .map(FunctionId)
    }

    pub(crate) fn tape(&self, f: FunctionId) -> Result<&Tape, CodegenError> {
        self.tapes.get(f.0).ok_or(CodegenError::UnknownFunction {
            index: f.0,
            count: self.tapes.len(),
        })
    }

    /// Evaluate function `f`, writing its outputs to `out`.
    ///
    /// Fails (without evaluating anything) if a slice length differs from what the function's
    /// layout needs, or if `f` is not a function of this program. A `scratch` from another
    /// program is grown once, on first use.
    #[inline]
    pub fn eval(
        &self,
        f: FunctionId,
        args: Args<'_>,
        out: &mut [f64],
        scratch: &mut Scratch,
    ) -> Result<(), CodegenError> {
        let Some(entry) = self.entries.get(f.0) else {
            return Err(self.unknown_function(f));
        };
        // Four scalar compares: comparing the arrays at once compiles to a vector load of
        // freshly stored lengths, whose store-forwarding stall cost more than the RHS.
        let [n_x, n_p, n_z, n_out] = entry.lengths;
        if n_x != args.x.len() || n_p != args.p.len() || n_z != args.z.len() || n_out != out.len() {
            return Err(self.length_mismatch(f, &args, out.len()));
        }
        match entry.code {
            // SAFETY: the code reads `x`, `p`, `z` below the layout's counts and writes `out`
            // below `n_out`, and every slice was just checked to be exactly that long; the code
            // stays mapped while `self` (which owns it) is borrowed.
            Some(code) => unsafe {
                code(
                    args.t,
                    args.x.as_ptr(),
                    args.p.as_ptr(),
                    args.z.as_ptr(),
                    out.as_mut_ptr(),
                )
            },
            None => self.interpret(f, args, out, scratch),
        }
        Ok(())
    }

    fn interpret(&self, f: FunctionId, args: Args<'_>, out: &mut [f64], scratch: &mut Scratch) {
        let tape = &self.tapes[f.0];
        if scratch.registers.len() < tape.ops.len() {
            scratch.registers.resize(self.scratch_len, 0.0);
        }
        let inputs = Inputs {
            t: args.t,
            x: args.x,
            p: args.p,
            z: args.z,
        };
        interp::run(tape, inputs, &mut scratch.registers, out);
    }

    #[cold]
    #[inline(never)]
    fn unknown_function(&self, f: FunctionId) -> CodegenError {
        CodegenError::UnknownFunction {
            index: f.0,
            count: self.tapes.len(),
        }
    }

    #[cold]
    #[inline(never)]
    fn length_mismatch(&self, f: FunctionId, args: &Args<'_>, out: usize) -> CodegenError {
        let tape = &self.tapes[f.0];
        let checks = [
            ("x", tape.n_states, args.x.len()),
            ("p", tape.n_parameters, args.p.len()),
            ("z", tape.n_unknowns, args.z.len()),
            ("out", tape.n_out, out),
        ];
        let (argument, expected, found) = checks
            .into_iter()
            .find(|(_, expected, found)| expected != found)
            .unwrap_or(("out", tape.n_out, out));
        CodegenError::LengthMismatch {
            function: tape.name.clone(),
            argument: argument.to_string(),
            expected,
            found,
        }
    }
}

/// One compiled function with its own scratch space: the convenience form of
/// [`ProgramBuilder`].
#[derive(Debug)]
pub struct CompiledFunction {
    program: Program,
    scratch: Scratch,
}

/// Compile one function with the default configuration (the JIT); see
/// [`ProgramBuilder::add`] for `outputs`.
///
/// ```
/// let mut pool = expr::ExprPool::new();
/// let q = pool.parse("K*xv*ssqrt(Ps - P)").unwrap();
/// let mut layout = codegen::Layout::new();
/// layout.states(["P"])?;
/// layout.parameters(["K", "xv", "Ps"])?;
/// let mut f = codegen::compile(&pool, &[(q, 0)], &layout)?;
/// let mut out = [0.0];
/// f.call(0.0, &[19.0], &[2.0, 0.5, 10.0], &[], &mut out)?;
/// assert_eq!(out, [-3.0]);
/// # Ok::<(), codegen::CodegenError>(())
/// ```
pub fn compile(
    pool: &ExprPool,
    outputs: &[(ExprId, usize)],
    layout: &Layout,
) -> Result<CompiledFunction, CodegenError> {
    compile_with(pool, outputs, layout, &CompileConfig::default())
}

/// [`compile`] with a configuration (for example the interpreter back end).
pub fn compile_with(
    pool: &ExprPool,
    outputs: &[(ExprId, usize)],
    layout: &Layout,
    config: &CompileConfig,
) -> Result<CompiledFunction, CodegenError> {
    let mut builder = ProgramBuilder::new(pool);
    builder.add("function", outputs, layout)?;
    let program = builder.build(config)?;
    let scratch = program.scratch();
    Ok(CompiledFunction { program, scratch })
}

impl CompiledFunction {
    /// Evaluate the function (see [`Program::eval`]).
    pub fn call(
        &mut self,
        t: f64,
        x: &[f64],
        p: &[f64],
        z: &[f64],
        out: &mut [f64],
    ) -> Result<(), CodegenError> {
        let args = Args { t, x, p, z };
        self.program
            .eval(FunctionId(0), args, out, &mut self.scratch)
    }

    /// The length of `out`.
    pub fn output_len(&self) -> usize {
        self.program.tapes[0].n_out
    }

    /// The back end.
    pub fn backend(&self) -> Backend {
        self.program.backend()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use expr::Func;
    use proptest::prelude::*;
    use std::f64::consts::{FRAC_PI_4, SQRT_2};

    const NAN: f64 = f64::NAN;
    const INF: f64 = f64::INFINITY;

    /// `(expression, [t, x, k, w], expected)`: one case per node kind and edge, stated once
    /// and run through both back ends (`t` time, `x` state, `k` parameter, `w` unknown).
    const CASES: &[(&str, [f64; 4], f64)] = &[
        ("2.5", [0.0; 4], 2.5),
        ("t + x + k + w", [1.0, 2.0, 4.0, 8.0], 15.0),
        ("-x", [0.0, 2.0, 0.0, 0.0], -2.0),
        ("-x", [0.0; 4], -0.0),
        ("x - k", [0.0, 1.0, 3.0, 0.0], -2.0),
        ("x*k/w", [0.0, 3.0, 4.0, 8.0], 1.5),
        ("x/k", [0.0, 1.0, 0.0, 0.0], INF),
        ("x/k", [0.0, 0.0, 0.0, 0.0], NAN),
        ("x^k", [0.0, 2.0, 0.5, 0.0], SQRT_2),
        ("x^k", [0.0, -8.0, 1.0 / 3.0, 0.0], NAN),
        ("pow(x, k)", [0.0, 2.0, 10.0, 0.0], 1024.0),
        (
            "(x < k) + 2*(x <= k) + 4*(x > k) + 8*(x >= k) + 16*(x == k) + 32*(x != k)",
            [0.0, 1.0, 1.0, 0.0],
            26.0,
        ),
        (
            "(x < k) + 2*(x <= k) + 4*(x > k) + 8*(x >= k) + 16*(x == k) + 32*(x != k)",
            [0.0, 1.0, 2.0, 0.0],
            35.0,
        ),
        (
            "(x < k) + 2*(x <= k) + 4*(x > k) + 8*(x >= k) + 16*(x == k) + 32*(x != k)",
            [0.0, NAN, 2.0, 0.0],
            32.0,
        ),
        ("if(x, 1, 2)", [0.0, 0.0, 0.0, 0.0], 2.0),
        ("if(x, 1, 2)", [0.0, -0.0, 0.0, 0.0], 2.0),
        ("if(x, 1, 2)", [0.0, NAN, 0.0, 0.0], 1.0),
        ("if(x, 1, 2)", [0.0, -0.5, 0.0, 0.0], 1.0),
        ("sqrt(x)", [0.0, 16.0, 0.0, 0.0], 4.0),
        ("sqrt(x)", [0.0, -1.0, 0.0, 0.0], NAN),
        ("abs(x)", [0.0, -0.0, 0.0, 0.0], 0.0),
        ("abs(x)", [0.0, -INF, 0.0, 0.0], INF),
        ("sign(x)", [0.0, -3.0, 0.0, 0.0], -1.0),
        ("sign(x)", [0.0, 1e-310, 0.0, 0.0], 1.0),
        ("sign(x)", [0.0, 0.0, 0.0, 0.0], 0.0),
        ("sign(x)", [0.0, -0.0, 0.0, 0.0], -0.0),
        ("sign(x)", [0.0, NAN, 0.0, 0.0], NAN),
        ("ssqrt(x)", [0.0, -9.0, 0.0, 0.0], -3.0),
        ("ssqrt(x)", [0.0, 4.0, 0.0, 0.0], 2.0),
        ("ssqrt(x)", [0.0, -0.0, 0.0, 0.0], -0.0),
        ("min(x, k, w)", [0.0, 3.0, 1.0, 2.0], 1.0),
        ("max(x, k, w)", [0.0, 3.0, 1.0, 2.0], 3.0),
        ("min(x, k)", [0.0, 1.0, NAN, 0.0], NAN),
        ("max(x, k)", [0.0, NAN, 1.0, 0.0], NAN),
        ("min(x, k)", [0.0, 0.0, -0.0, 0.0], 0.0),
        ("min(x, k)", [0.0, -0.0, 0.0, 0.0], -0.0),
        ("max(x, k)", [0.0, 0.0, -0.0, 0.0], 0.0),
        ("exp(x) + ln(k)", [0.0, 0.0, 1.0, 0.0], 1.0),
        ("ln(x)", [0.0, 0.0, 0.0, 0.0], -INF),
        ("sin(x) + cos(x) + tan(x)", [0.0; 4], 1.0),
        ("tanh(x)", [0.0, INF, 0.0, 0.0], 1.0),
        ("atan2(x, k)", [0.0, 1.0, 1.0, 0.0], FRAC_PI_4),
        ("step(t, 1, 2, 5)", [0.999, 0.0, 0.0, 0.0], 2.0),
        ("step(t, 1, 2, 5)", [1.0, 0.0, 0.0, 0.0], 5.0),
        ("step(t, 1, 2, 5)", [NAN, 0.0, 0.0, 0.0], 5.0),
        ("ramp(t, 1, 2, 0, 4)", [0.5, 0.0, 0.0, 0.0], 0.0),
        ("ramp(t, 1, 2, 0, 4)", [2.0, 0.0, 0.0, 0.0], 2.0),
        ("ramp(t, 1, 2, 0, 4)", [3.0, 0.0, 0.0, 0.0], 4.0),
        ("ramp(t, 1, 0, 0, 4)", [1.0, 0.0, 0.0, 0.0], 4.0),
        ("sine(t, 2, 1, 0, 1)", [0.0; 4], 1.0),
        ("sine(t, 2, 1, 0, 1)", [0.25, 0.0, 0.0, 0.0], 3.0),
        ("cd(x)", [0.0, 0.5, 0.0, 0.0], 1.0),
        ("cd(x)", [0.0, -1.0, 0.0, 0.0], 0.0),
        ("cd(x)", [0.0, 10.0, 0.0, 0.0], 3.0),
        ("cd(x)", [0.0, NAN, 0.0, 0.0], NAN),
        ("cd'(x)", [0.0, 2.0, 0.0, 0.0], 0.5),
        ("cd'(x)", [0.0, -1.0, 0.0, 0.0], 0.0),
        ("cd'(x)", [0.0, 1.0, 0.0, 0.0], 0.5),
    ];

    fn layout() -> Layout {
        let mut layout = Layout::new();
        layout.time("t").unwrap();
        layout.state("x").unwrap();
        layout.parameter("k").unwrap();
        layout.unknown("w").unwrap();
        layout
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn every_node_kind_on_both_backends() {
        let mut pool = ExprPool::new();
        pool.define_table("cd", vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 3.0])
            .unwrap();
        let roots: Vec<(ExprId, usize)> = CASES
            .iter()
            .enumerate()
            .map(|(i, (text, _, _))| (pool.parse(text).unwrap(), i))
            .collect();
        for backend in [Backend::Jit, Backend::Interpreter] {
            let mut builder = ProgramBuilder::new(&pool);
            let f = builder.add("cases", &roots, &layout()).unwrap();
            let program = builder
                .build(&CompileConfig::with_backend(backend))
                .unwrap();
            let mut scratch = program.scratch();
            let mut out = vec![0.0; CASES.len()];
            for (i, (text, [t, x, k, w], expected)) in CASES.iter().enumerate() {
                let args = Args {
                    t: *t,
                    x: &[*x],
                    p: &[*k],
                    z: &[*w],
                };
                program.eval(f, args, &mut out, &mut scratch).unwrap();
                assert!(
                    same(out[i], *expected),
                    "{backend:?}: {text} at {:?} = {:?}, expected {expected:?}",
                    [t, x, k, w],
                    out[i]
                );
            }
        }
    }

    #[test]
    fn length_and_function_errors() {
        let mut pool = ExprPool::new();
        let e = pool.parse("x + k").unwrap();
        let mut builder = ProgramBuilder::new(&pool);
        let f = builder.add("f", &[(e, 0)], &layout()).unwrap();
        let program = builder.build(&CompileConfig::default()).unwrap();
        let mut scratch = program.scratch();
        let args = Args {
            t: 0.0,
            x: &[1.0, 2.0],
            p: &[1.0],
            z: &[0.0],
        };
        let err = program.eval(f, args, &mut [0.0], &mut scratch).unwrap_err();
        assert_eq!(err.to_string(), "`x` of `f` has length 2, expected 1");
        let err = program
            .eval(FunctionId(3), args, &mut [0.0], &mut scratch)
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "function 3 does not exist (the program has 1)"
        );
        assert_eq!((program.len(), program.output_len(f).unwrap()), (1, 1));
        assert_eq!(program.operation_count(f).unwrap(), 3);
    }

    #[test]
    fn dropping_a_program_frees_its_module() {
        // Compiling and dropping many modules must not keep their code pages (a plain
        // `JITModule` drop leaks them); the RSS check is in tests/memory.rs.
        let mut pool = ExprPool::new();
        let e = pool.parse("tanh(x)*k").unwrap();
        for _ in 0..20 {
            let mut f = compile(&pool, &[(e, 0)], &layout()).unwrap();
            let mut out = [0.0];
            f.call(0.0, &[0.0], &[2.0], &[0.0], &mut out).unwrap();
            assert_eq!(out, [0.0]);
        }
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<u64>().prop_map(f64::from_bits),
            prop::sample::select(vec![
                0.0, -0.0, 1.0, -1.0, 0.5, 1e300, 5e-324, INF, -INF, NAN
            ]),
            -10.0..10.0f64,
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Each function of `expr::func` and each operator, at arbitrary bits, on both back
        /// ends, against `expr`'s own definitions.
        #[test]
        fn functions_match_expr_at_any_bits(a in any_f64(), b in any_f64(), c in any_f64()) {
            let mut pool = ExprPool::new();
            let (x, k, w) = (pool.var("x"), pool.var("k"), pool.var("w"));
            let mut roots = Vec::new();
            let mut expected = Vec::new();
            for func in Func::ALL {
                let args: Vec<ExprId> = match func.arity() {
                    expr::Arity::AtLeast(_) => vec![x, k, w],
                    expr::Arity::Exact(n) => [x, k, w, x, k].into_iter().take(n).collect(),
                };
                let values: Vec<f64> = [a, b, c, a, b].into_iter().take(args.len()).collect();
                roots.push(pool.call(func, &args));
                expected.push(expr::func::apply(func, &values));
            }
            for op in [expr::BinaryOp::Add, expr::BinaryOp::Sub, expr::BinaryOp::Mul, expr::BinaryOp::Div, expr::BinaryOp::Pow] {
                roots.push(pool.binary(op, x, k));
                expected.push(op.apply(a, b));
            }
            for op in expr::CmpOp::ALL {
                roots.push(pool.compare(op, x, k));
                expected.push(op.apply(a, b));
            }
            let outputs: Vec<(ExprId, usize)> = roots.iter().copied().enumerate().map(|(i, r)| (r, i)).collect();
            let mut builder = ProgramBuilder::new(&pool);
            let f = builder.add("all", &outputs, &layout()).unwrap();
            for backend in [Backend::Jit, Backend::Interpreter] {
                let program = builder.clone().build(&CompileConfig::with_backend(backend)).unwrap();
                let mut out = vec![0.0; roots.len()];
                let args = Args { t: a, x: &[a], p: &[b], z: &[c] };
                program.eval(f, args, &mut out, &mut program.scratch()).unwrap();
                for (i, (got, want)) in out.iter().zip(&expected).enumerate() {
                    prop_assert!(same(*got, *want), "{:?} root {}: {:?} vs {:?}", backend, pool.display(roots[i]), got, want);
                }
            }
        }
    }
}
