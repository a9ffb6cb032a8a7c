//! Programs: several compiled functions sharing one back end (one `JITModule`, or tapes for the
//! interpreter), with safe, length-checked calls.

use crate::error::CodegenError;
use crate::interp::{self, Inputs};
use crate::jit::{self, JitProgram, OptLevel};
use crate::layout::Layout;
use crate::lower::{self, Tape};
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
        let engine = match config.backend {
            Backend::Jit => Engine::Jit(jit::compile(&self.tapes, config.opt_level, config.verify)?),
            Backend::Interpreter => Engine::Interpreter,
        };
        let scratch_len = self.tapes.iter().map(|t| t.ops.len()).max().unwrap_or(0);
        Ok(Program {
            tapes: self.tapes,
            engine,
            scratch_len,
        })
    }
}

#[derive(Debug)]
enum Engine {
    Jit(JitProgram),
    Interpreter,
}

/// Compiled functions, callable from any thread (`Program: Send + Sync`).
///
/// Calls never allocate; the interpreter keeps its registers in a caller-owned [`Scratch`].
#[derive(Debug)]
pub struct Program {
    tapes: Vec<Tape>,
    engine: Engine,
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
        match self.engine {
            Engine::Jit(_) => Backend::Jit,
            Engine::Interpreter => Backend::Interpreter,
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

    fn tape(&self, f: FunctionId) -> Result<&Tape, CodegenError> {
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
    pub fn eval(
        &self,
        f: FunctionId,
        args: Args<'_>,
        out: &mut [f64],
        scratch: &mut Scratch,
    ) -> Result<(), CodegenError> {
        let tape = self.tape(f)?;
        check_lengths(tape, &args, out.len())?;
        match &self.engine {
            Engine::Jit(program) => {
                let code = program.functions[f.0];
                // SAFETY: `code` reads `x`, `p`, `z` at slot indices below the layout's counts and
                // writes `out` below `n_out`, and `check_lengths` verified every slice is exactly
                // that long; the code stays mapped while `self` (its owner) is borrowed.
                unsafe {
                    code(
                        args.t,
                        args.x.as_ptr(),
                        args.p.as_ptr(),
                        args.z.as_ptr(),
                        out.as_mut_ptr(),
                    )
                };
            }
            Engine::Interpreter => {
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
        }
        Ok(())
    }
}

fn check_lengths(tape: &Tape, args: &Args<'_>, out: usize) -> Result<(), CodegenError> {
    let checks = [
        ("x", tape.n_states, args.x.len()),
        ("p", tape.n_parameters, args.p.len()),
        ("z", tape.n_unknowns, args.z.len()),
        ("out", tape.n_out, out),
    ];
    for (argument, expected, found) in checks {
        if expected != found {
            return Err(CodegenError::LengthMismatch {
                function: tape.name.clone(),
                argument: argument.to_string(),
                expected,
                found,
            });
        }
    }
    Ok(())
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
