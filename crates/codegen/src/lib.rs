//! The code generator of hydrobond: it takes a [`StateModel`](algebra::StateModel) (or plain
//! expressions of an [`expr::ExprPool`]) and gives callable, allocation-free functions, as
//! Cranelift machine code or through a reference interpreter with the same results.
//!
//! It never sees a bond graph, never integrates and never allocates per call: the `solve`
//! crate integrates what it compiles, and each caller brings its own work buffers.
//!
//! ```
//! use codegen::{Backend, CompileConfig, Layout, ProgramBuilder, Args};
//!
//! // The chamber pressure of a valve-fed cylinder, dPa/dt = (K·Xv·ssqrt(Ps − Pa) − A·v)/Ca,
//! // with the spool displacement Xv a ramp input computed inside the function.
//! let mut pool = expr::ExprPool::new();
//! let rate = pool.parse("(K*Xv*ssqrt(Ps - Pa) - A*v)/Ca").unwrap();
//! let spool = pool.parse("ramp(t, 0.01, 0.05, 0, 0.002)").unwrap();
//! let mut layout = Layout::new();
//! layout.time("t")?;
//! layout.states(["Pa", "v"])?;
//! layout.parameters(["K", "Ps", "A", "Ca"])?;
//! layout.bind("Xv", spool)?;
//!
//! let p = [10.5e-6, 14e6, 1.14e-3, 1.8e-13];
//! let args = Args { t: 0.1, x: &[10e6, 0.05], p: &p, z: &[] };
//! let mut results = Vec::new();
//! for backend in [Backend::Jit, Backend::Interpreter] {
//!     let mut builder = ProgramBuilder::new(&pool);
//!     let f = builder.add("dPa", &[(rate, 0)], &layout)?;
//!     let program = builder.build(&CompileConfig::with_backend(backend))?;
//!     let mut out = [0.0];
//!     program.eval(f, args, &mut out, &mut program.scratch())?;
//!     results.push(out[0]);
//! }
//! let by_hand = (10.5e-6 * 0.002 * 2000.0 - 1.14e-3 * 0.05) / 1.8e-13;
//! assert_eq!(results, [by_hand, by_hand]);
//! # Ok::<(), codegen::CodegenError>(())
//! ```
//!
//! # What it compiles
//!
//! [`CompiledModel::new`] compiles a state model into one program: the derived-parameter
//! prelude, the right-hand side, the requested outputs (any effort, flow, displacement or
//! momentum of the model, or an input) and the Jacobian `∂f/∂x` with its sparsity pattern.
//! Inputs (`step`, `ramp`, `sine`, tables) are compiled into every function that reads them.
//! Nonlinear algebraic loops (the model's implicit blocks) are solved inside `rhs`, `outputs`
//! and `jacobian` by a damped Newton iteration with the compiled loop Jacobian, warm-started
//! from the previous solution kept in the caller's [`Workspace`]; a failure is an error naming
//! the block, its unknowns, the time, the residual and the iterations. With loops, `jacobian`
//! is the total derivative `∂f/∂x + ∂f/∂z·dz/dx`.
//! The symbolic work before lowering is `algebra`'s: the model is checked once
//! ([`algebra::StateModel::check`]; [`CompiledModel::from_checked`] takes it checked), its
//! divisions by parameters become products by prelude reciprocals
//! ([`algebra::hoist_reciprocals`], unless [`ModelConfig::keep_divisions`]) and the implicit
//! blocks' sensitivities come from [`algebra::implicit_sensitivities`]; this crate lowers.
//! Parameters are run-time data: changing them never recompiles.
//!
//! Below the model, [`ProgramBuilder`] compiles any expressions over a [`Layout`] (time,
//! states `x`, parameters `p`, unknowns `z`, and bound definitions computed in the function)
//! into several functions sharing one module; [`compile`] is the one-function shortcut.
//! Every function has the machine signature
//! `extern "C" fn(t: f64, x: *const f64, p: *const f64, z: *const f64, out: *mut f64)` and is
//! called through length-checked safe wrappers: a wrong slice length is an error, never
//! undefined behaviour.
//!
//! # Semantics
//!
//! The JIT, the interpreter and `expr`'s own evaluator agree bit for bit (two NaNs count as
//! equal whatever their payload); a differential test checks 10⁵ random expression DAGs.
//! Each DAG node is computed once; `if(c, a, b)` computes both branches and picks `a` where
//! `c != 0` (NaN counts as true); comparisons give `1.0` or `0.0`; `sign(±0) = ±0`,
//! `sign(NaN) = NaN`; `min` and `max` return NaN when an argument is NaN and the first argument
//! on a tie, so `min(0, -0) = 0` as `f64::min` gives at run time (Cranelift's `fmin` would
//! give `-0`). `sqrt`, `abs`, negation, `copysign` (for `ssqrt`), comparisons, selects, `min`,
//! `max`, `step` and `ramp` are native instructions. `exp ln sin cos tan tanh atan2 pow` are
//! calls to this crate's `extern "C"` wrappers of the `f64` methods the interpreter calls,
//! registered by name (nothing is left to the dynamic linker), so no libm difference can
//! arise. Operations on constants only are folded at compile time with the same code.
//!
//! # Threads and memory
//!
//! [`Program`] and [`CompiledModel`] are `Send + Sync`: compile once, share by reference, and
//! give each thread its own [`Workspace`] (or [`Scratch`]). Dropping a program frees its code
//! pages (a plain `JITModule` leaks them), so sweeps may recompile freely.
//!
//! # Crate features
//!
//! None: both back ends are always built, and [`Backend`] chooses at run time. Where Cranelift
//! does not support the host, [`Backend::Jit`] fails with [`CodegenError::JitUnavailable`] and
//! [`Backend::Interpreter`] still works.

// This crate alone may use `unsafe`: it calls the function pointers of JIT-compiled code and
// frees the JIT's code pages. Each unsafe block is small and carries a SAFETY comment.
#![allow(unsafe_code)]
#![deny(missing_docs)]

mod error;
#[cfg(test)]
mod fixtures;
mod fused;
mod interp;
mod jit;
mod layout;
mod lower;
mod model;
mod newton;
mod program;
mod tape;

pub use error::CodegenError;
pub use fused::{FusedStage, FusedTableau};
pub use jit::{OptLevel, compilations};
pub use layout::{Layout, Slot};
pub use model::{CompiledModel, ModelConfig, Workspace};
pub use newton::NewtonConfig;
pub use program::{
    Args, Backend, CompileConfig, CompiledFunction, FunctionId, Program, ProgramBuilder, Scratch,
    compile, compile_with,
};
