//! The Cranelift back end: tapes into machine code in one `JITModule`.
//!
//! Arithmetic, `sqrt`, `abs`, negation, comparisons, `if`, `sign`, `ssqrt`, `min`, `max`,
//! `step` and `ramp` are native instructions; `exp ln sin cos tan tanh atan2 pow` (and `sine`,
//! through `sin`) call the `extern "C"` wrappers below, registered by name with
//! `JITBuilder::symbol`, which call the same `f64` methods as the interpreter; tables call a
//! lookup helper with a pointer to the table, owned by the [`JitProgram`].

use crate::error::CodegenError;
use crate::fused::{FusedStage, FusedTableau};
use crate::tape::{Op, Reg, Tape};
use cranelift_codegen::ir::condcodes::FloatCC;
use cranelift_codegen::ir::immediates::Ieee64;
use cranelift_codegen::ir::{
    AbiParam, BlockArg, FuncRef, Function, InstBuilder, MemFlagsData, Signature, UserFuncName,
    Value, types,
};
use cranelift_codegen::isa::TargetFrontendConfig;
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{FuncId, Linkage, Module};
use expr::{BinaryOp, CmpOp, Func, Table};
use std::collections::HashMap;
use std::mem::ManuallyDrop;
use std::sync::Mutex;

/// The machine-code signature of every compiled function: `(t, x, p, z, out)`.
pub(crate) type RawFn = unsafe extern "C" fn(f64, *const f64, *const f64, *const f64, *mut f64);

/// The machine-code signature of a fused Dormand–Prince attempt (see [`Body::Dopri5`]):
/// `(t, h, t_right, x, k1, p, rtol, atol, out)`.
pub(crate) type StepFn = unsafe extern "C" fn(
    f64,
    f64,
    f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *const f64,
    *mut f64,
);

/// What one compiled function computes.
#[derive(Clone, Copy)]
pub(crate) enum Body<'t> {
    /// The tape itself, with the [`RawFn`] signature.
    Tape(&'t Tape),
    /// The six new stages of one Dormand–Prince 5(4) attempt with this right-hand-side tape
    /// inlined six times, the states kept in registers between stages (no call, no memory
    /// round trip on the chain from one stage to the next), with the [`StepFn`] signature. It
    /// writes `k2 … k7` (`6n`), the 5th-order solution `y1` (`n`) and the sum of squares of
    /// the scaled error (1) to `out`, in exactly the operation order the [`FusedTableau`]
    /// states (the integrator's own), so the two agree bit for bit.
    Dopri5(&'t Tape, &'t FusedTableau),
}

impl<'t> Body<'t> {
    fn tape(self) -> &'t Tape {
        match self {
            Body::Tape(t) | Body::Dopri5(t, _) => t,
        }
    }
}

/// How hard Cranelift optimises.
///
/// On straight-line right-hand sides `Speed` gains nothing measurable and costs compile time
/// (rust-notes §3), so the default is `None`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum OptLevel {
    /// No optimisation (fastest compile).
    #[default]
    None,
    /// Optimise for speed.
    Speed,
    /// Optimise for speed and size.
    SpeedAndSize,
}

impl OptLevel {
    fn flag(self) -> &'static str {
        match self {
            OptLevel::None => "none",
            OptLevel::Speed => "speed",
            OptLevel::SpeedAndSize => "speed_and_size",
        }
    }
}

/// Compiled machine code for a list of tapes, and everything it points into.
pub(crate) struct JitProgram {
    /// One entry point per tape, in order.
    /// One entry per tape; `None` for a tape with no outputs (nothing to run, so nothing is
    /// compiled: each function costs Cranelift time, and models often have no events).
    pub(crate) functions: Vec<Option<RawFn>>,
    /// One entry per body; `Some` for a [`Body::Dopri5`].
    pub(crate) steps: Vec<Option<StepFn>>,
    /// The module owning the code pages (declared before the tables, so the code is freed
    /// before the data it reads). Never locked: the mutex only makes the owner `Sync`
    /// (`JITModule` holds a `RefCell`), since nothing touches the module after compilation.
    _module: Mutex<OwnedModule>,
    /// The tables the code reads through baked-in pointers (a boxed slice: never moves or
    /// grows).
    _tables: Box<[Table]>,
}

impl std::fmt::Debug for JitProgram {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JitProgram")
            .field("functions", &self.functions.len())
            .finish_non_exhaustive()
    }
}

/// A `JITModule` whose code pages are freed on drop (a dropped `JITModule` leaks them).
struct OwnedModule(ManuallyDrop<JITModule>);

impl Drop for OwnedModule {
    fn drop(&mut self) {
        // SAFETY: `drop` runs once, and the module is not used after `take`.
        let module = unsafe { ManuallyDrop::take(&mut self.0) };
        // SAFETY: the only pointers into this module's memory are the `RawFn`s of the
        // `JitProgram` that owns it, which is being dropped, so none is called afterwards.
        unsafe { module.free_memory() };
    }
}

static COMPILATIONS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Counts one program build (JIT or interpreter tapes) or one fused-stage compile.
pub(crate) fn count_compilation() {
    COMPILATIONS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}

/// How many programs this process has compiled so far: every [`ProgramBuilder::build`]
/// (each [`CompiledModel::new`] is one) and every first-use compile of a model's fused
/// Dormand–Prince stages. For tests and diagnostics of compile-once code paths (a sweep must
/// show one compile, however many runs).
///
/// [`ProgramBuilder::build`]: crate::ProgramBuilder::build
/// [`CompiledModel::new`]: crate::CompiledModel::new
pub fn compilations() -> u64 {
    COMPILATIONS.load(std::sync::atomic::Ordering::Relaxed)
}

/// Compile `bodies` into one module.
pub(crate) fn compile(
    bodies: &[Body<'_>],
    opt_level: OptLevel,
    verify: bool,
) -> Result<JitProgram, CodegenError> {
    let isa = build_isa(opt_level, verify)?;
    let mut builder = JITBuilder::with_isa(isa, cranelift_module::default_libcall_names());
    for import in Import::ALL {
        builder.symbol(import.name(), import.address());
    }
    let mut owned = OwnedModule(ManuallyDrop::new(JITModule::new(builder)));
    let module: &mut JITModule = &mut owned.0;
    // Every table of every tape, made before any address is taken, then never changed.
    let tables: Box<[Table]> = bodies
        .iter()
        .flat_map(|b| b.tape().tables.iter().cloned())
        .collect();
    let mut next_table = 0;
    let mut ids = Vec::with_capacity(bodies.len());
    let mut ctx = module.make_context();
    let mut builder_context = FunctionBuilderContext::new();
    let mut imports: HashMap<Import, FuncId> = HashMap::new();
    let signature = entry_signature(module);
    let step_signature = step_signature(module);
    for (index, &body) in bodies.iter().enumerate() {
        let tape = body.tape();
        if tape.outputs.is_empty() {
            ids.push(None);
            continue;
        }
        let table_addresses: Vec<i64> = tables[next_table..next_table + tape.tables.len()]
            .iter()
            .map(|table| table as *const Table as i64)
            .collect();
        next_table += tape.tables.len();
        let cranelift_error = |e: cranelift_module::ModuleError| CodegenError::Cranelift {
            function: tape.name.clone(),
            message: e.to_string(),
        };
        let signature = match body {
            Body::Tape(_) => &signature,
            Body::Dopri5(..) => &step_signature,
        };
        let id = module
            .declare_function(&format!("hydrobond_fn{index}"), Linkage::Local, signature)
            .map_err(cranelift_error)?;
        ctx.func.signature = signature.clone();
        ctx.func.name = UserFuncName::user(0, id.as_u32());
        let mut refs = ImportRefs {
            module: &mut *module,
            ids: &mut imports,
            refs: HashMap::new(),
        };
        let target = refs.module.target_config();
        match body {
            Body::Tape(_) => emit(
                &mut ctx.func,
                &mut builder_context,
                tape,
                &mut refs,
                &table_addresses,
                target,
            )?,
            Body::Dopri5(_, tableau) => emit_dopri5(
                &mut ctx.func,
                &mut builder_context,
                tape,
                tableau,
                &mut refs,
                &table_addresses,
                target,
            )?,
        }
        module
            .define_function(id, &mut ctx)
            .map_err(cranelift_error)?;
        module.clear_context(&mut ctx);
        ids.push(Some(id));
    }
    check_imports(module)?;
    module
        .finalize_definitions()
        .map_err(|e| CodegenError::Cranelift {
            function: String::new(),
            message: e.to_string(),
        })?;
    let code = |id: Option<FuncId>| id.map(|id| module.get_finalized_function(id));
    let functions = ids
        .iter()
        .zip(bodies)
        .map(|(&id, body)| match body {
            // SAFETY: `code` is the finalised entry of a function defined with
            // `entry_signature`, the C ABI of `RawFn` on this host.
            Body::Tape(_) => {
                code(id).map(|c| unsafe { std::mem::transmute::<*const u8, RawFn>(c) })
            }
            Body::Dopri5(..) => None,
        })
        .collect();
    let steps = ids
        .iter()
        .zip(bodies)
        .map(|(&id, body)| match body {
            Body::Tape(_) => None,
            // SAFETY: `code` is the finalised entry of a function defined with
            // `step_signature`, the C ABI of `StepFn` on this host.
            Body::Dopri5(..) => {
                code(id).map(|c| unsafe { std::mem::transmute::<*const u8, StepFn>(c) })
            }
        })
        .collect();
    Ok(JitProgram {
        functions,
        steps,
        _module: Mutex::new(owned),
        _tables: tables,
    })
}

fn build_isa(
    opt_level: OptLevel,
    verify: bool,
) -> Result<cranelift_codegen::isa::OwnedTargetIsa, CodegenError> {
    let setting = |e: settings::SetError| CodegenError::Cranelift {
        function: String::new(),
        message: e.to_string(),
    };
    let mut flags = settings::builder();
    flags.set("opt_level", opt_level.flag()).map_err(setting)?;
    // cranelift-jit requires non-PIC code and long-range libcalls (rust-notes §6.3).
    flags.set("is_pic", "false").map_err(setting)?;
    flags
        .set("use_colocated_libcalls", "false")
        .map_err(setting)?;
    flags
        .set("enable_verifier", if verify { "true" } else { "false" })
        .map_err(setting)?;
    let isa_builder =
        cranelift_native::builder().map_err(|reason| CodegenError::JitUnavailable {
            reason: reason.to_string(),
        })?;
    isa_builder
        .finish(settings::Flags::new(flags))
        .map_err(|e| CodegenError::JitUnavailable {
            reason: e.to_string(),
        })
}

fn entry_signature(module: &JITModule) -> Signature {
    let pointer = module.target_config().pointer_type();
    let mut signature = module.make_signature();
    signature.params.push(AbiParam::new(types::F64));
    for _ in 0..4 {
        signature.params.push(AbiParam::new(pointer));
    }
    signature
}

fn step_signature(module: &JITModule) -> Signature {
    let pointer = module.target_config().pointer_type();
    let mut signature = module.make_signature();
    for _ in 0..3 {
        signature.params.push(AbiParam::new(types::F64));
    }
    for _ in 0..6 {
        signature.params.push(AbiParam::new(pointer));
    }
    signature
}

/// Every imported name must be one this crate registered: cranelift-jit panics on an
/// unresolved symbol at finalisation instead of returning an error.
fn check_imports(module: &JITModule) -> Result<(), CodegenError> {
    for (id, declaration) in module.declarations().get_functions() {
        if declaration.linkage == Linkage::Import {
            let name = declaration.linkage_name(id);
            if !Import::ALL.iter().any(|i| i.name() == name) {
                return Err(CodegenError::UnregisteredSymbol {
                    name: name.into_owned(),
                });
            }
        }
    }
    Ok(())
}

/// A function the generated code calls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Import {
    Exp,
    Ln,
    Sin,
    Cos,
    Tan,
    Tanh,
    Atan2,
    Pow,
    TableLookup,
    TableSlope,
}

impl Import {
    const ALL: [Import; 10] = [
        Import::Exp,
        Import::Ln,
        Import::Sin,
        Import::Cos,
        Import::Tan,
        Import::Tanh,
        Import::Atan2,
        Import::Pow,
        Import::TableLookup,
        Import::TableSlope,
    ];

    fn name(self) -> &'static str {
        match self {
            Import::Exp => "hydrobond_exp",
            Import::Ln => "hydrobond_ln",
            Import::Sin => "hydrobond_sin",
            Import::Cos => "hydrobond_cos",
            Import::Tan => "hydrobond_tan",
            Import::Tanh => "hydrobond_tanh",
            Import::Atan2 => "hydrobond_atan2",
            Import::Pow => "hydrobond_pow",
            Import::TableLookup => "hydrobond_table_lookup",
            Import::TableSlope => "hydrobond_table_slope",
        }
    }

    fn address(self) -> *const u8 {
        match self {
            Import::Exp => helpers::exp as *const u8,
            Import::Ln => helpers::ln as *const u8,
            Import::Sin => helpers::sin as *const u8,
            Import::Cos => helpers::cos as *const u8,
            Import::Tan => helpers::tan as *const u8,
            Import::Tanh => helpers::tanh as *const u8,
            Import::Atan2 => helpers::atan2 as *const u8,
            Import::Pow => helpers::pow as *const u8,
            Import::TableLookup => helpers::table_lookup as *const u8,
            Import::TableSlope => helpers::table_slope as *const u8,
        }
    }

    /// Parameter types: `(f64)`, `(f64, f64)` or `(table pointer, f64)`; the result is `f64`.
    fn signature(self, module: &JITModule) -> Signature {
        let mut signature = module.make_signature();
        let params: &[types::Type] = match self {
            Import::Atan2 | Import::Pow => &[types::F64, types::F64],
            Import::TableLookup | Import::TableSlope => {
                &[module.target_config().pointer_type(), types::F64]
            }
            _ => &[types::F64],
        };
        signature
            .params
            .extend(params.iter().map(|&t| AbiParam::new(t)));
        signature.returns.push(AbiParam::new(types::F64));
        signature
    }
}

/// The Rust side of the imports: the same `f64` methods and table code the interpreter and
/// `expr`'s evaluator call, so results are bit-identical.
mod helpers {
    use expr::Table;

    pub(super) extern "C" fn exp(x: f64) -> f64 {
        x.exp()
    }
    pub(super) extern "C" fn ln(x: f64) -> f64 {
        x.ln()
    }
    pub(super) extern "C" fn sin(x: f64) -> f64 {
        x.sin()
    }
    pub(super) extern "C" fn cos(x: f64) -> f64 {
        x.cos()
    }
    pub(super) extern "C" fn tan(x: f64) -> f64 {
        x.tan()
    }
    pub(super) extern "C" fn tanh(x: f64) -> f64 {
        x.tanh()
    }
    pub(super) extern "C" fn atan2(y: f64, x: f64) -> f64 {
        y.atan2(x)
    }
    pub(super) extern "C" fn pow(x: f64, y: f64) -> f64 {
        x.powf(y)
    }
    /// # Safety
    /// `table` points to a live `Table` (generated code passes only pointers to the tables of
    /// its own `JitProgram`).
    pub(super) unsafe extern "C" fn table_lookup(table: *const Table, x: f64) -> f64 {
        // SAFETY: see the function's contract.
        unsafe { (*table).lookup(x) }
    }
    /// # Safety
    /// As [`table_lookup`].
    pub(super) unsafe extern "C" fn table_slope(table: *const Table, x: f64) -> f64 {
        // SAFETY: see the function's contract.
        unsafe { (*table).slope(x) }
    }
}

/// Imports declared in the module (shared by its functions) and in the current function.
struct ImportRefs<'m> {
    module: &'m mut JITModule,
    ids: &'m mut HashMap<Import, FuncId>,
    refs: HashMap<Import, FuncRef>,
}

impl ImportRefs<'_> {
    fn get(&mut self, import: Import, func: &mut Function) -> Result<FuncRef, CodegenError> {
        if let Some(&r) = self.refs.get(&import) {
            return Ok(r);
        }
        let id = match self.ids.get(&import) {
            Some(&id) => id,
            None => {
                let signature = import.signature(self.module);
                let id = self
                    .module
                    .declare_function(import.name(), Linkage::Import, &signature)
                    .map_err(|e| CodegenError::Cranelift {
                        function: String::new(),
                        message: e.to_string(),
                    })?;
                self.ids.insert(import, id);
                id
            }
        };
        let r = self.module.declare_func_in_func(id, func);
        self.refs.insert(import, r);
        Ok(r)
    }
}

/// Build the body of one function from its tape.
fn emit(
    func: &mut Function,
    builder_context: &mut FunctionBuilderContext,
    tape: &Tape,
    imports: &mut ImportRefs<'_>,
    table_addresses: &[i64],
    target: TargetFrontendConfig,
) -> Result<(), CodegenError> {
    let mut b = FunctionBuilder::new(func, builder_context);
    let block = b.create_block();
    b.append_block_params_for_function_params(block);
    b.switch_to_block(block);
    b.seal_block(block);
    let params = b.block_params(block).to_vec();
    let mut e = Emitter {
        b,
        imports,
        table_addresses,
        pointer: target.pointer_type(),
        t: params[0],
        x: params[1],
        p: params[2],
        z: params[3],
        regs: Vec::with_capacity(tape.ops.len()),
        constants: HashMap::new(),
        states: None,
        parameters: HashMap::new(),
        name: &tape.name,
    };
    for op in &tape.ops {
        let value = e.op(*op)?;
        e.regs.push(value);
    }
    let out = params[4];
    for &(reg, index) in &tape.outputs {
        let offset = byte_offset(index, &tape.name)?;
        let value = e.regs[reg as usize];
        e.b.ins().store(MemFlagsData::trusted(), value, out, offset);
    }
    e.b.ins().return_(&[]);
    e.b.finalize(target);
    Ok(())
}

impl Emitter<'_, '_, '_> {
    /// `h·Σ a_j·k_j[i]` summed left to right, or `(h·a)·k[i]` for a single term.
    fn weighted(&mut self, h: Value, terms: &[(usize, f64)], k: &[Vec<Value>], i: usize) -> Value {
        let mut sum: Option<Value> = None;
        for &(j, a) in terms {
            let a = self.constant(a);
            let term = self.b.ins().fmul(a, k[j][i]);
            sum = Some(match sum {
                None => term,
                Some(s) => self.b.ins().fadd(s, term),
            });
        }
        let sum = sum.unwrap_or_else(|| self.constant(0.0));
        self.b.ins().fmul(h, sum)
    }

    /// `(h·a)·k[j][i]`.
    fn scaled(&mut self, h: Value, (j, a): (usize, f64), k: &[Vec<Value>], i: usize) -> Value {
        let a = self.constant(a);
        let ha = self.b.ins().fmul(h, a);
        self.b.ins().fmul(ha, k[j][i])
    }

    /// The stage point of `row` for state `i`, in `solve`'s operation order.
    fn stage_point(
        &mut self,
        row: &FusedStage,
        x: Value,
        h: Value,
        k: &[Vec<Value>],
        i: usize,
    ) -> Value {
        let base = match &row.prefix[..] {
            [] => x,
            [first] if row.split_first => {
                let t = self.scaled(h, *first, k, i);
                self.b.ins().fadd(x, t)
            }
            terms => {
                let t = self.weighted(h, terms, k, i);
                self.b.ins().fadd(x, t)
            }
        };
        let last = self.scaled(h, row.last, k, i);
        self.b.ins().fadd(base, last)
    }
}

/// Build the body of a fused Dormand–Prince attempt ([`Body::Dopri5`]) from the RHS tape.
fn emit_dopri5(
    func: &mut Function,
    builder_context: &mut FunctionBuilderContext,
    tape: &Tape,
    tableau: &FusedTableau,
    imports: &mut ImportRefs<'_>,
    table_addresses: &[i64],
    target: TargetFrontendConfig,
) -> Result<(), CodegenError> {
    tableau.validate()?;
    let n = tape.n_states;
    let mut b = FunctionBuilder::new(func, builder_context);
    let block = b.create_block();
    b.append_block_params_for_function_params(block);
    b.switch_to_block(block);
    b.seal_block(block);
    let params = b.block_params(block).to_vec();
    let [t, h, t_right, x, k1, p, rtol, atol, out] = params[..] else {
        return Err(CodegenError::InvalidExpression {
            function: tape.name.clone(),
            detail: "the fused step's signature has nine parameters".to_string(),
        });
    };
    let mut e = Emitter {
        b,
        imports,
        table_addresses,
        pointer: target.pointer_type(),
        t,
        x,
        p,
        // A right-hand side with implicit unknowns is never fused (see `CompiledModel`).
        z: x,
        regs: Vec::with_capacity(tape.ops.len()),
        constants: HashMap::new(),
        states: None,
        parameters: HashMap::new(),
        name: &tape.name,
    };
    let index = |i: usize| u32::try_from(i).unwrap_or(u32::MAX);
    let mut xs = Vec::with_capacity(n);
    let mut first = Vec::with_capacity(n);
    for i in 0..n {
        xs.push(e.load(x, index(i))?);
        first.push(e.load(k1, index(i))?);
    }
    let mut k: Vec<Vec<Value>> = vec![first];
    let mut y1 = Vec::new();
    for (s, row) in tableau.stages.iter().enumerate() {
        let point: Vec<Value> = (0..n)
            .map(|i| e.stage_point(row, xs[i], h, &k, i))
            .collect();
        let time = match row.node {
            Some(c) => {
                let c = e.constant(c);
                let ch = e.b.ins().fmul(c, h);
                e.b.ins().fadd(t, ch)
            }
            None => t_right,
        };
        if s == tableau.stages.len() - 1 {
            y1.clone_from(&point);
        }
        e.t = time;
        e.states = Some(point);
        e.regs.clear();
        for op in &tape.ops {
            let value = e.op(*op)?;
            e.regs.push(value);
        }
        let zero = e.constant(0.0);
        let mut stage = vec![zero; n];
        for &(reg, i) in &tape.outputs {
            stage[i as usize] = e.regs[reg as usize];
        }
        for (i, &v) in stage.iter().enumerate() {
            let offset = byte_offset(index(s * n + i), &tape.name)?;
            e.b.ins().store(MemFlagsData::trusted(), v, out, offset);
        }
        k.push(stage);
    }
    // The embedded error and its weighted RMS sum, as `Ctx::error_norm` (before the root).
    let (terms, last) = (&tableau.error_prefix[..], tableau.error_last);
    let mut sum = e.constant(0.0);
    for i in 0..n {
        let offset = byte_offset(index(6 * n + i), &tape.name)?;
        e.b.ins().store(MemFlagsData::trusted(), y1[i], out, offset);
        let weighted = e.weighted(h, terms, &k, i);
        let newest = e.scaled(h, last, &k, i);
        let err = e.b.ins().fadd(weighted, newest);
        let (a, r) = (e.load(atol, index(i))?, e.load(rtol, index(i))?);
        let (x_abs, y_abs) = (e.b.ins().fabs(xs[i]), e.b.ins().fabs(y1[i]));
        let larger = e.b.ins().fmax(x_abs, y_abs);
        let scaled_tol = e.b.ins().fmul(r, larger);
        let sk = e.b.ins().fadd(a, scaled_tol);
        let ratio = e.b.ins().fdiv(err, sk);
        let square = e.b.ins().fmul(ratio, ratio);
        sum = e.b.ins().fadd(sum, square);
    }
    let offset = byte_offset(index(7 * n), &tape.name)?;
    e.b.ins().store(MemFlagsData::trusted(), sum, out, offset);
    e.b.ins().return_(&[]);
    e.b.finalize(target);
    Ok(())
}

fn byte_offset(index: u32, function: &str) -> Result<i32, CodegenError> {
    index
        .checked_mul(8)
        .and_then(|o| i32::try_from(o).ok())
        .ok_or_else(|| CodegenError::InvalidExpression {
            function: function.to_string(),
            detail: format!("slot {index} is beyond the 2 GiB reach of a load"),
        })
}

/// Emits the instructions of one tape.
struct Emitter<'a, 'f, 'm> {
    b: FunctionBuilder<'f>,
    imports: &'a mut ImportRefs<'m>,
    table_addresses: &'a [i64],
    pointer: types::Type,
    t: Value,
    x: Value,
    p: Value,
    z: Value,
    regs: Vec<Value>,
    /// `f64const`s by bits, so `0`, `1`, `-1` and NaN are materialised once.
    constants: HashMap<u64, Value>,
    /// The states as values (a fused step's stage point) instead of loads from `x`.
    states: Option<Vec<Value>>,
    /// Parameters loaded so far (a fused step reads each once for its six stages).
    parameters: HashMap<u32, Value>,
    name: &'a str,
}

impl Emitter<'_, '_, '_> {
    fn op(&mut self, op: Op) -> Result<Value, CodegenError> {
        Ok(match op {
            Op::Const(c) => self.constant(c),
            Op::Time => self.t,
            Op::State(i) => match &self.states {
                Some(states) => states[i as usize],
                None => self.load(self.x, i)?,
            },
            Op::Parameter(i) => match self.parameters.get(&i) {
                Some(&v) => v,
                None => {
                    let v = self.load(self.p, i)?;
                    self.parameters.insert(i, v);
                    v
                }
            },
            Op::Unknown(i) => self.load(self.z, i)?,
            Op::Neg(a) => {
                let a = self.reg(a);
                self.b.ins().fneg(a)
            }
            Op::Binary(op, a, b) => {
                let (a, b) = (self.reg(a), self.reg(b));
                self.binary(op, a, b)?
            }
            Op::Compare(op, a, b) => {
                let (a, b) = (self.reg(a), self.reg(b));
                let c = self.b.ins().fcmp(float_cc(op), a, b);
                let (one, zero) = (self.constant(1.0), self.constant(0.0));
                self.b.ins().select(c, one, zero)
            }
            Op::Select(c, a, b) => {
                let (c, a, b) = (self.reg(c), self.reg(a), self.reg(b));
                let zero = self.constant(0.0);
                let c = self.b.ins().fcmp(FloatCC::NotEqual, c, zero);
                self.b.ins().select(c, a, b)
            }
            Op::Unary(f, a) => {
                let a = self.reg(a);
                self.unary(f, a)?
            }
            Op::Pair(f, a, b) => {
                let (a, b) = (self.reg(a), self.reg(b));
                self.pair(f, a, b)?
            }
            Op::Step(args) => {
                let [t, t0, from, to] = args.map(|r| self.reg(r));
                let before = self.b.ins().fcmp(FloatCC::LessThan, t, t0);
                self.b.ins().select(before, from, to)
            }
            Op::Ramp(args) => {
                let args = args.map(|r| self.reg(r));
                self.ramp(args)
            }
            Op::Sine(args) => {
                let args = args.map(|r| self.reg(r));
                self.sine(args)?
            }
            Op::Table(k, a) => {
                let a = self.reg(a);
                self.table(Import::TableLookup, k, a)?
            }
            Op::Slope(k, a) => {
                let a = self.reg(a);
                self.table(Import::TableSlope, k, a)?
            }
        })
    }

    fn reg(&self, reg: Reg) -> Value {
        self.regs[reg as usize]
    }

    fn constant(&mut self, value: f64) -> Value {
        let bits = value.to_bits();
        if let Some(&v) = self.constants.get(&bits) {
            return v;
        }
        let v = self.b.ins().f64const(Ieee64::with_bits(bits));
        self.constants.insert(bits, v);
        v
    }

    fn load(&mut self, base: Value, index: u32) -> Result<Value, CodegenError> {
        let offset = byte_offset(index, self.name)?;
        Ok(self
            .b
            .ins()
            .load(types::F64, MemFlagsData::trusted(), base, offset))
    }

    fn call(&mut self, import: Import, args: &[Value]) -> Result<Value, CodegenError> {
        let r = self.imports.get(import, self.b.func)?;
        let call = self.b.ins().call(r, args);
        Ok(self.b.inst_results(call)[0])
    }

    fn binary(&mut self, op: BinaryOp, a: Value, b: Value) -> Result<Value, CodegenError> {
        Ok(match op {
            BinaryOp::Add => self.b.ins().fadd(a, b),
            BinaryOp::Sub => self.b.ins().fsub(a, b),
            BinaryOp::Mul => self.b.ins().fmul(a, b),
            BinaryOp::Div => self.b.ins().fdiv(a, b),
            BinaryOp::Pow => self.call(Import::Pow, &[a, b])?,
        })
    }

    /// `sign(x)`: 1 if `x > 0`, −1 if `x < 0`, else `x` itself (±0 and NaN), as
    /// [`expr::func::sign`].
    fn sign(&mut self, x: Value) -> Value {
        let (zero, one, minus_one) = (self.constant(0.0), self.constant(1.0), self.constant(-1.0));
        let negative = self.b.ins().fcmp(FloatCC::LessThan, x, zero);
        let s = self.b.ins().select(negative, minus_one, x);
        let positive = self.b.ins().fcmp(FloatCC::GreaterThan, x, zero);
        self.b.ins().select(positive, one, s)
    }

    fn unary(&mut self, func: Func, a: Value) -> Result<Value, CodegenError> {
        Ok(match func {
            Func::Sqrt => self.b.ins().sqrt(a),
            Func::Abs => self.b.ins().fabs(a),
            Func::Sign => self.sign(a),
            Func::Ssqrt => {
                // expr::func::ssqrt is sign(x)·sqrt(|x|). For x ≠ 0 that is ±sqrt(|x|) exactly,
                // for ±0 it is ±0, for NaN it is NaN: the same as copysign(sqrt(|x|), x),
                // which needs no compare.
                let magnitude = self.b.ins().fabs(a);
                let root = self.b.ins().sqrt(magnitude);
                self.b.ins().fcopysign(root, a)
            }
            Func::Exp => self.call(Import::Exp, &[a])?,
            Func::Ln => self.call(Import::Ln, &[a])?,
            Func::Sin => self.call(Import::Sin, &[a])?,
            Func::Cos => self.call(Import::Cos, &[a])?,
            Func::Tan => self.call(Import::Tan, &[a])?,
            Func::Tanh => self.call(Import::Tanh, &[a])?,
            other => return Err(self.unsupported(other)),
        })
    }

    fn pair(&mut self, func: Func, a: Value, b: Value) -> Result<Value, CodegenError> {
        let pick = match func {
            Func::Min => FloatCC::LessThan,
            Func::Max => FloatCC::GreaterThan,
            Func::Atan2 => return self.call(Import::Atan2, &[a, b]),
            Func::Pow => return self.call(Import::Pow, &[a, b]),
            other => return Err(self.unsupported(other)),
        };
        // NaN if either is NaN, else b if b < a (b > a for max), else a: see interp::min.
        let nan = self.constant(f64::NAN);
        let unordered = self.b.ins().fcmp(FloatCC::Unordered, a, b);
        let take_b = self.b.ins().fcmp(pick, b, a);
        let m = self.b.ins().select(take_b, b, a);
        Ok(self.b.ins().select(unordered, nan, m))
    }

    /// `ramp(t, t0, duration, from, to)` with the operations of [`expr::func::ramp`], as
    /// branches: before and after the ramp nothing is divided (the branch predicts well, since
    /// simulation time moves one way).
    fn ramp(&mut self, [t, t0, duration, from, to]: [Value; 5]) -> Value {
        let (check_end, on_ramp, done) = (
            self.b.create_block(),
            self.b.create_block(),
            self.b.create_block(),
        );
        let result = self.b.append_block_param(done, types::F64);
        let before = self.b.ins().fcmp(FloatCC::LessThan, t, t0);
        self.b
            .ins()
            .brif(before, done, &[BlockArg::Value(from)], check_end, &[]);
        self.b.switch_to_block(check_end);
        self.b.seal_block(check_end);
        let end = self.b.ins().fadd(t0, duration);
        let after = self.b.ins().fcmp(FloatCC::GreaterThanOrEqual, t, end);
        self.b
            .ins()
            .brif(after, done, &[BlockArg::Value(to)], on_ramp, &[]);
        self.b.switch_to_block(on_ramp);
        self.b.seal_block(on_ramp);
        let rise = self.b.ins().fsub(to, from);
        let elapsed = self.b.ins().fsub(t, t0);
        let scaled = self.b.ins().fmul(rise, elapsed);
        let fraction = self.b.ins().fdiv(scaled, duration);
        let linear = self.b.ins().fadd(from, fraction);
        self.b.ins().jump(done, &[BlockArg::Value(linear)]);
        self.b.switch_to_block(done);
        self.b.seal_block(done);
        result
    }

    /// `offset + amplitude·sin(2π·f·t + phase)`, in the order of [`expr::func::sine`].
    fn sine(
        &mut self,
        [t, amplitude, f, phase, offset]: [Value; 5],
    ) -> Result<Value, CodegenError> {
        let tau = self.constant(std::f64::consts::TAU);
        let w = self.b.ins().fmul(tau, f);
        let wt = self.b.ins().fmul(w, t);
        let angle = self.b.ins().fadd(wt, phase);
        let s = self.call(Import::Sin, &[angle])?;
        let scaled = self.b.ins().fmul(amplitude, s);
        Ok(self.b.ins().fadd(offset, scaled))
    }

    fn table(&mut self, import: Import, k: u32, x: Value) -> Result<Value, CodegenError> {
        let address = self.table_addresses[k as usize];
        let pointer = self.b.ins().iconst(self.pointer, address);
        self.call(import, &[pointer, x])
    }

    fn unsupported(&self, func: Func) -> CodegenError {
        CodegenError::UnsupportedNode {
            function: self.name.to_string(),
            detail: format!("`{func}` in this position"),
        }
    }
}

fn float_cc(op: CmpOp) -> FloatCC {
    match op {
        CmpOp::Lt => FloatCC::LessThan,
        CmpOp::Le => FloatCC::LessThanOrEqual,
        CmpOp::Gt => FloatCC::GreaterThan,
        CmpOp::Ge => FloatCC::GreaterThanOrEqual,
        CmpOp::Eq => FloatCC::Equal,
        CmpOp::Ne => FloatCC::NotEqual,
    }
}
