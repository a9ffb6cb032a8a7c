//! [`CompiledModel`]: a [`StateModel`] compiled into safe, allocation-free functions.

use crate::error::CodegenError;
use crate::fused::FusedTableau;
use crate::layout::Layout;
use crate::newton::{self, Block, NewtonBuffers, NewtonConfig, Solve};
use crate::program::{Args, Backend, CompileConfig, FunctionId, Program, ProgramBuilder, Scratch};
use algebra::{CheckedStateModel, Definition, StateModel};
use expr::{ExprId, ExprPool};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeSet, HashMap};
use std::sync::atomic::{AtomicU64, Ordering};

/// Options of [`CompiledModel::new`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    /// Back end and Cranelift options.
    pub compile: CompileConfig,
    /// The outputs [`CompiledModel::outputs`] computes, by name: variables of the model
    /// (efforts, flows, displacements, momenta) or inputs. `None` gives every output of the
    /// model, in its order.
    pub outputs: Option<Vec<String>>,
    /// The Newton iteration on implicit blocks.
    pub newton: NewtonConfig,
    /// Keep divisions by parameters as divisions. By default (`false`) a division by an
    /// expression of parameters only, `(A·Pa − Kf·v)/Im`, becomes a multiplication by a derived
    /// parameter `1/Im` computed once in the prelude ([`algebra::hoist_reciprocals`]; listed
    /// among the [parameter names](CompiledModel::parameter_names)): a division's latency sits
    /// on the critical path of every explicit integration step. The product may differ from the
    /// quotient in the last bit; set this to get results bit-identical to evaluating the
    /// model's expressions.
    #[serde(default)]
    pub keep_divisions: bool,
    /// The integrator's Dormand–Prince tableau, to compile the fused attempt
    /// ([`CompiledModel::dopri5_stages`]) from; `None` (the default): no fused stages. The
    /// caller gives it (the `design` crate passes `solve`'s), so the one copy of the
    /// coefficients and their operation order stays with the integrator.
    #[serde(default)]
    pub fused_stages: Option<FusedTableau>,
}

impl ModelConfig {
    /// The default options with this back end.
    pub fn with_backend(backend: Backend) -> Self {
        ModelConfig {
            compile: CompileConfig::with_backend(backend),
            ..ModelConfig::default()
        }
    }
}

/// A compiled state model: the parameter prelude, the right-hand side, the requested outputs
/// and the Jacobian, with implicit blocks solved by Newton inside.
///
/// Parameters are run-time data: [`prelude`](Self::prelude) turns the user's parameters into
/// the full parameter vector `p_all` (user parameters, then derived ones), which every other
/// call reads. Changing them never recompiles.
///
/// `CompiledModel` is `Send + Sync`; each caller (thread) brings its own [`Workspace`], which
/// holds the Newton warm start and the interpreter's registers. No call allocates.
///
/// ```
/// use codegen::{CompiledModel, ModelConfig};
/// # use algebra::{Definition, ParameterValue, SparseMatrix, State, StateKind, StateModel};
/// // A first-order lag dx/dt = (u - x)/tau from x(0) = C/2, u = step(t, 1, 0, 5), tau = R*C
/// // derived.
/// # let mut pool = expr::ExprPool::new();
/// # let rhs = pool.parse("(u - x)/tau").unwrap();
/// # let d_rhs = pool.parse("-1/tau").unwrap();
/// # let (u, tau, zero) = (pool.parse("step(t, 1, 0, 5)").unwrap(), pool.parse("R*C").unwrap(), pool.num(0.0));
/// # let matrix = |rows, cols, pattern: Vec<(u32, u32)>, values| SparseMatrix { rows, cols, pattern, values, zero };
/// # let parameter = |name: &str, value| ParameterValue {
/// #     name: name.into(), value, unit: String::new(), dimension: expr::units::Dimension::DIMENSIONLESS,
/// # };
/// # let x0 = pool.parse("C/2").unwrap();
/// # let model = StateModel {
/// #     states: vec![State { name: "x".into(), kind: StateKind::CapacitorEffort, element: "C".into(), initial: x0, dimension: None }],
/// #     inputs: vec![Definition { name: "u".into(), value: u }],
/// #     parameters: vec![parameter("R", 2.0), parameter("C", 0.5)],
/// #     prelude: vec![Definition { name: "tau".into(), value: tau }],
/// #     outputs: Vec::new(),
/// #     rhs: vec![rhs],
/// #     jacobian: matrix(1, 1, vec![(0, 0)], vec![d_rhs]),
/// #     unknown_jacobian: matrix(1, 0, Vec::new(), Vec::new()),
/// #     implicit: Vec::new(),
/// #     execution_order: Vec::new(),
/// #     algebraic_loops: Vec::new(),
/// #     eliminations: Vec::new(),
/// #     events: Vec::new(),
/// #     pool,
/// # };
/// let compiled = CompiledModel::new(&model, &ModelConfig::default())?;
/// // `1/tau` is hoisted out of the RHS (see `ModelConfig::keep_divisions`).
/// assert_eq!(compiled.parameter_names(), ["R", "C", "tau", "1/tau"]);
/// let mut ws = compiled.workspace();
/// let mut p = [0.0; 4];
/// compiled.prelude(&[2.0, 0.5], &mut p, &mut ws)?;
/// assert_eq!(p, [2.0, 0.5, 1.0, 1.0]);
/// let (mut dxdt, mut jac) = ([0.0], [0.0]);
/// compiled.rhs(1.5, &[1.0], &p, &mut dxdt, &mut ws)?;
/// compiled.jacobian(1.5, &[1.0], &p, &mut jac, &mut ws)?;
/// assert_eq!((dxdt, jac), ([4.0], [-1.0]));
/// // The initial state x(0) = C/2, from the parameters.
/// let mut x0 = [0.0];
/// compiled.initial_state(&p, &mut x0, &mut ws)?;
/// assert_eq!(x0, [0.25]);
/// # Ok::<(), codegen::CodegenError>(())
/// ```
#[derive(Debug)]
pub struct CompiledModel {
    id: u64,
    program: Program,
    state_names: Vec<String>,
    parameter_names: Vec<String>,
    default_parameters: Vec<f64>,
    output_names: Vec<String>,
    unknown_names: Vec<String>,
    prelude: FunctionId,
    rhs: FunctionId,
    outputs: FunctionId,
    jacobian: FunctionId,
    events: FunctionId,
    event_origins: Vec<String>,
    stop_times: FunctionId,
    stop_time_origins: Vec<String>,
    /// The states' initial values from `p_all`.
    initial_state: FunctionId,
    direct_pattern: Vec<(u32, u32)>,
    jacobian_pattern: Vec<(u32, u32)>,
    /// Where each entry of `direct_pattern` sits in `jacobian_pattern`.
    direct_in_total: Vec<usize>,
    blocks: Vec<Block>,
    sensitivity: Option<Sensitivity>,
    newton: NewtonConfig,
    /// The fused Dormand–Prince attempt (see [`dopri5_stages`](Self::dopri5_stages)), for an
    /// eligible model: compiled on first use, because six inlined copies of the RHS cost more
    /// Cranelift time than everything else of the model (1.0–1.2 ms against 0.4 ms for the
    /// valve–cylinder model), which only a Dormand–Prince solve earns back.
    fused: Option<Fused>,
    /// The right-hand side reads neither `t` nor an input.
    autonomous: bool,
}

/// A fused Dormand–Prince attempt, compiled on first use.
#[derive(Debug)]
struct Fused {
    config: CompileConfig,
    tableau: FusedTableau,
    code: std::sync::OnceLock<Result<Box<crate::jit::JitProgram>, CodegenError>>,
}

/// The largest model whose right-hand side is also compiled into a fused Dormand–Prince
/// attempt: six inlined copies of the RHS cost six times its compile time, and the gain (no
/// call and no memory round trip between stages) matters for small, latency-bound models.
const FUSED_MAX_STATES: usize = 32;

const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<CompiledModel>();
    send_sync::<Program>();
};

static NEXT_ID: AtomicU64 = AtomicU64::new(0);

/// The per-caller work buffers of a [`CompiledModel`]: the implicit unknowns (the Newton warm
/// start), Newton's and the Jacobian's buffers, and the interpreter's registers.
#[derive(Debug, Clone)]
pub struct Workspace {
    model: u64,
    scratch: Scratch,
    z: Vec<f64>,
    newton: NewtonBuffers,
    values: Vec<f64>,
    sensitivity: SensitivityBuffers,
}

impl Workspace {
    /// The implicit-block unknowns of the last solve (the next solve starts from them).
    pub fn unknowns(&self) -> &[f64] {
        &self.z
    }

    /// Newton iterations done with this workspace so far.
    pub fn newton_iterations(&self) -> u64 {
        self.newton.iterations
    }
}

/// `∂G/∂z`, `∂G/∂x` and `∂f/∂z` for the total Jacobian with implicit blocks.
#[derive(Debug, Clone)]
struct Sensitivity {
    function: FunctionId,
    dg_dz: Vec<(u32, u32)>,
    dg_dx: Vec<(u32, u32)>,
    df_dz: Vec<(u32, u32)>,
}

#[derive(Debug, Clone, Default)]
struct SensitivityBuffers {
    values: Vec<f64>,
    dg_dz: Vec<f64>,
    dz_dx: Vec<f64>,
    df_dz: Vec<f64>,
    pivots: Vec<usize>,
    column: Vec<f64>,
}

/// The names a model's functions read and the order of its slots.
struct Names<'m> {
    layout: Layout,
    parameter_names: Vec<String>,
    unknown_names: Vec<String>,
    model: &'m StateModel,
}

impl CompiledModel {
    /// Compile `model`, after checking it ([`StateModel::check`], on a copy).
    ///
    /// Fails if the model does not pass the check ([`CodegenError::InvalidModel`]: sizes,
    /// sparse patterns, names, an expression reading a name that is not a state, parameter,
    /// derived parameter, input, implicit unknown or `t`), if a requested output does not
    /// exist, or if the JIT is unavailable (choose [`Backend::Interpreter`] then).
    pub fn new(model: &StateModel, config: &ModelConfig) -> Result<CompiledModel, CodegenError> {
        CompiledModel::from_checked(model.clone().check()?, config)
    }

    /// Compile a model already checked by [`StateModel::check`]: the reciprocals are hoisted
    /// (unless [`ModelConfig::keep_divisions`]) and the implicit-block sensitivities derived
    /// by `algebra` in `model` itself, then everything is lowered.
    ///
    /// Fails as [`new`](Self::new) does, except that the model is not checked again.
    pub fn from_checked(
        mut model: CheckedStateModel,
        config: &ModelConfig,
    ) -> Result<CompiledModel, CodegenError> {
        if !config.keep_divisions {
            algebra::hoist_reciprocals(&mut model);
        }
        let sensitivities = algebra::implicit_sensitivities(&mut model);
        let model: &StateModel = &model;
        let names = Names::new(model)?;
        let (output_names, output_roots) = select_outputs(model, config.outputs.as_deref())?;
        let mut builder = ProgramBuilder::new(&model.pool);
        let prelude = names.prelude(&mut builder)?;
        let rhs = builder.add("rhs", &indexed(&model.rhs), &names.layout)?;
        let outputs = builder.add("outputs", &indexed(&output_roots), &names.layout)?;
        let jacobian = builder.add("jacobian", &indexed(&model.jacobian.values), &names.layout)?;
        // Switches at a time known from the parameters are stop times, not zero crossings.
        let (timed, state_events): (Vec<_>, Vec<_>) =
            model.events.iter().partition(|e| e.at.is_some());
        let event_roots: Vec<ExprId> = state_events.iter().map(|e| e.value).collect();
        let events = builder.add("events", &indexed(&event_roots), &names.layout)?;
        let stop_roots: Vec<ExprId> = timed.iter().filter_map(|e| e.at).collect();
        let stop_times = names.stop_times(&mut builder, &stop_roots)?;
        let blocks = names.blocks(&mut builder)?;
        let initial_state = names.initial_state(&mut builder)?;
        let sensitivity = match sensitivities {
            Some(s) => {
                let roots = [s.dg_dz.values, s.dg_dx.values, s.df_dz.values].concat();
                let function =
                    builder.add("implicit sensitivity", &indexed(&roots), &names.layout)?;
                Some(Sensitivity {
                    function,
                    dg_dz: s.dg_dz.pattern,
                    dg_dx: s.dg_dx.pattern,
                    df_dz: s.df_dz.pattern,
                })
            }
            None => None,
        };
        let program = builder.build(&config.compile)?;
        let eligible = config.compile.backend == Backend::Jit
            && model.implicit.is_empty()
            && model.states.len() <= FUSED_MAX_STATES;
        let fused = match &config.fused_stages {
            Some(tableau) if eligible => {
                tableau.validate()?;
                Some(Fused {
                    config: config.compile,
                    tableau: tableau.clone(),
                    code: std::sync::OnceLock::new(),
                })
            }
            _ => None,
        };
        let jacobian_pattern = total_pattern(&model.jacobian.pattern, sensitivity.as_ref());
        let direct_in_total = model
            .jacobian
            .pattern
            .iter()
            .map(|entry| {
                jacobian_pattern
                    .binary_search(entry)
                    // A checked model's pattern is sorted without repeats: this cannot fail.
                    .map_err(|_| CodegenError::InvalidModel {
                        detail: format!(
                            "Jacobian entry {entry:?} is missing from the total pattern \
                             (an unsorted or repeated Jacobian pattern)"
                        ),
                    })
            })
            .collect::<Result<_, _>>()?;
        let autonomous = is_autonomous(model);
        Ok(CompiledModel {
            autonomous,
            id: NEXT_ID.fetch_add(1, Ordering::Relaxed),
            program,
            state_names: model.states.iter().map(|s| s.name.clone()).collect(),
            parameter_names: names.parameter_names,
            default_parameters: model.parameters.iter().map(|p| p.value).collect(),
            output_names,
            unknown_names: names.unknown_names,
            prelude,
            rhs,
            outputs,
            jacobian,
            events,
            event_origins: state_events.iter().map(|e| e.origin.clone()).collect(),
            stop_times,
            stop_time_origins: timed.iter().map(|e| e.origin.clone()).collect(),
            initial_state,
            direct_pattern: model.jacobian.pattern.clone(),
            jacobian_pattern,
            direct_in_total,
            blocks,
            sensitivity,
            newton: config.newton,
            fused,
        })
    }

    /// The compiled functions (for tests that read their tapes).
    #[cfg(test)]
    pub(crate) fn program(&self) -> &Program {
        &self.program
    }

    /// A fresh work space for this model, with the unknowns at the blocks' initial guesses.
    pub fn workspace(&self) -> Workspace {
        let (n_x, n_z) = (self.n_states(), self.unknown_names.len());
        let sensitivity = match &self.sensitivity {
            None => SensitivityBuffers::default(),
            Some(s) => SensitivityBuffers {
                values: vec![0.0; s.dg_dz.len() + s.dg_dx.len() + s.df_dz.len()],
                dg_dz: vec![0.0; n_z * n_z],
                dz_dx: vec![0.0; n_z * n_x],
                df_dz: vec![0.0; n_x * n_z],
                pivots: vec![0; n_z],
                column: vec![0.0; n_z],
            },
        };
        Workspace {
            model: self.id,
            scratch: self.program.scratch(),
            z: self
                .blocks
                .iter()
                .flat_map(|b| b.initial_guess.iter().copied())
                .collect(),
            newton: NewtonBuffers::new(&self.blocks),
            values: vec![0.0; self.direct_pattern.len()],
            sensitivity,
        }
    }

    /// Returns `ws` to the state [`workspace`](Self::workspace) gives: the implicit unknowns
    /// at the blocks' initial guesses (so the next Newton solve does not warm-start from an
    /// earlier run) and the iteration count at 0. No allocation: a run that reuses a workspace
    /// after this gives bit for bit the results of a fresh one.
    pub fn reset(&self, ws: &mut Workspace) -> Result<(), CodegenError> {
        self.check(ws)?;
        let guesses = self.blocks.iter().flat_map(|b| b.initial_guess.iter());
        for (z, &guess) in ws.z.iter_mut().zip(guesses) {
            *z = guess;
        }
        ws.newton.iterations = 0;
        Ok(())
    }

    /// `true` when the right-hand side reads neither `t` nor an input (an integrator may then
    /// skip `∂f/∂t`).
    pub fn is_autonomous(&self) -> bool {
        self.autonomous
    }

    /// The back end running the functions.
    pub fn backend(&self) -> Backend {
        self.program.backend()
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.state_names.len()
    }

    /// The state names, in the order of `x`.
    pub fn state_names(&self) -> &[String] {
        &self.state_names
    }

    /// The states' initial values `x0` (length [`n_states`](Self::n_states)) for the full
    /// parameter vector `p_all` (from [`prelude`](Self::prelude)): each state's
    /// [`initial`](algebra::State::initial) expression, evaluated, so that an initial value
    /// such as `Ps/2` follows the parameters.
    pub fn initial_state(
        &self,
        p_all: &[f64],
        x0: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.check(ws)?;
        let checks = [
            ("p_all", self.parameter_names.len(), p_all.len()),
            ("x0", self.n_states(), x0.len()),
        ];
        if let Some(&(argument, expected, found)) = checks.iter().find(|(_, e, f)| e != f) {
            return Err(CodegenError::LengthMismatch {
                function: "initial_state".to_string(),
                argument: argument.to_string(),
                expected,
                found,
            });
        }
        let args = Args {
            t: 0.0,
            x: &[],
            p: p_all,
            z: &[],
        };
        self.program
            .eval(self.initial_state, args, x0, &mut ws.scratch)
    }

    /// Number of user parameters (the length of `p_user`).
    pub fn n_user_parameters(&self) -> usize {
        self.default_parameters.len()
    }

    /// The names of `p_all`: the user parameters, then the derived ones.
    pub fn parameter_names(&self) -> &[String] {
        &self.parameter_names
    }

    /// The user parameters' default values (SI), in the order of `p_user`.
    pub fn default_parameters(&self) -> &[f64] {
        &self.default_parameters
    }

    /// The index of `name` in `p_all`.
    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.parameter_names.iter().position(|n| n == name)
    }

    /// The names of the outputs, in the order of `y`.
    pub fn output_names(&self) -> &[String] {
        &self.output_names
    }

    /// The implicit-block unknowns, in the order of [`Workspace::unknowns`].
    pub fn unknown_names(&self) -> &[String] {
        &self.unknown_names
    }

    /// `(row, column)` of every structurally non-zero entry of [`jacobian`](Self::jacobian),
    /// row-major (with implicit blocks: including the entries that come through them).
    pub fn jacobian_pattern(&self) -> &[(u32, u32)] {
        &self.jacobian_pattern
    }

    fn check(&self, ws: &Workspace) -> Result<(), CodegenError> {
        if ws.model != self.id {
            return Err(CodegenError::ForeignWorkspace);
        }
        Ok(())
    }

    /// The full parameter vector: `p_all[..n_user] = p_user`, then every derived parameter.
    pub fn prelude(
        &self,
        p_user: &[f64],
        p_all: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.check(ws)?;
        let n_user = self.n_user_parameters();
        if p_user.len() != n_user || p_all.len() != self.parameter_names.len() {
            let (argument, expected, found) = if p_user.len() != n_user {
                ("p_user", n_user, p_user.len())
            } else {
                ("p_all", self.parameter_names.len(), p_all.len())
            };
            return Err(CodegenError::LengthMismatch {
                function: "prelude".to_string(),
                argument: argument.to_string(),
                expected,
                found,
            });
        }
        let (user, derived) = p_all.split_at_mut(n_user);
        user.copy_from_slice(p_user);
        let args = Args {
            t: 0.0,
            x: &[],
            p: p_user,
            z: &[],
        };
        self.program
            .eval(self.prelude, args, derived, &mut ws.scratch)
    }

    /// Solve every implicit block at `(t, x)`, leaving the unknowns in the workspace.
    pub fn solve_implicit(
        &self,
        t: f64,
        x: &[f64],
        p_all: &[f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.check(ws)?;
        let (program, config) = (&self.program, &self.newton);
        for (index, block) in self.blocks.iter().enumerate() {
            let solve = Solve {
                program,
                config,
                index,
                t,
                x,
                p: p_all,
            };
            newton::solve_block(&solve, block, &mut ws.z, &mut ws.newton, &mut ws.scratch)?;
        }
        Ok(())
    }

    /// `dxdt = f(t, x, p_all)`, after solving the implicit blocks.
    #[inline]
    pub fn rhs(
        &self,
        t: f64,
        x: &[f64],
        p_all: &[f64],
        dxdt: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.eval_after_blocks(self.rhs, t, x, p_all, dxdt, ws)
    }

    /// Solve the implicit blocks at `(t, x)`, then evaluate `function` into `out`.
    #[inline]
    fn eval_after_blocks(
        &self,
        function: FunctionId,
        t: f64,
        x: &[f64],
        p_all: &[f64],
        out: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.check(ws)?;
        if !self.blocks.is_empty() {
            self.solve_implicit(t, x, p_all, ws)?;
        }
        let args = Args {
            t,
            x,
            p: p_all,
            z: &ws.z,
        };
        self.program.eval(function, args, out, &mut ws.scratch)
    }

    /// Whether [`dopri5_stages`](Self::dopri5_stages) is available: a tableau given in
    /// [`ModelConfig::fused_stages`], the JIT back end, no implicit blocks, at most 32 states.
    /// (It is compiled on its first call.)
    pub fn has_dopri5_stages(&self) -> bool {
        self.fused.is_some()
    }

    /// The six new stages of one Dormand–Prince 5(4) attempt of size `h` from `(t, x)`, in one
    /// compiled function with the states in registers from stage to stage (six inlined copies
    /// of the RHS): `k1 = f(t, x)` is given, the stages at the step's end are evaluated at
    /// `t_right`. Writes `k2 … k7` (`6n` values, stage after stage), the 5th-order solution
    /// `y1` (`n`) and `Σ ((err_i)/(atol_i + rtol_i·max(|x_i|, |y1_i|)))²` (1) to `out`
    /// (length `7n + 1`), in the operation order of the [`FusedTableau`] given, so the results
    /// are bit for bit those of six [`rhs`](Self::rhs) calls and that tableau's stage sums.
    ///
    /// Returns `Ok(false)` (and writes nothing) when the model has no fused step (see
    /// [`has_dopri5_stages`](Self::has_dopri5_stages)). The first call compiles the fused code
    /// (about a millisecond for a small model; the only call of a `CompiledModel` that
    /// allocates), thread-safely, once for all threads.
    #[allow(clippy::too_many_arguments)]
    pub fn dopri5_stages(
        &self,
        (t, h, t_right): (f64, f64, f64),
        x: &[f64],
        k1: &[f64],
        p_all: &[f64],
        (rtol, atol): (&[f64], &[f64]),
        out: &mut [f64],
    ) -> Result<bool, CodegenError> {
        let Some(fused) = &self.fused else {
            return Ok(false);
        };
        let code = fused.code.get_or_init(|| {
            let tape = self.program.tape(self.rhs)?;
            crate::jit::count_compilation();
            let body = [crate::jit::Body::Dopri5(tape, &fused.tableau)];
            let config = &fused.config;
            crate::jit::compile(&body, config.opt_level, config.verify).map(Box::new)
        });
        let Some(step) = code
            .as_ref()
            .map_err(Clone::clone)?
            .steps
            .first()
            .copied()
            .flatten()
        else {
            return Ok(false);
        };
        let n = self.n_states();
        let checks = [
            ("x", n, x.len()),
            ("k1", n, k1.len()),
            ("p_all", self.parameter_names.len(), p_all.len()),
            ("rtol", n, rtol.len()),
            ("atol", n, atol.len()),
            ("out", 7 * n + 1, out.len()),
        ];
        if let Some(&(argument, expected, found)) = checks.iter().find(|(_, e, f)| e != f) {
            return Err(CodegenError::LengthMismatch {
                function: "dopri5_stages".to_string(),
                argument: argument.to_string(),
                expected,
                found,
            });
        }
        // SAFETY: the fused code reads `x`, `k1`, `rtol`, `atol` below `n`, `p_all` below the
        // RHS layout's parameter count (the length of `p_all`), and writes `out` below
        // `7n + 1`; every slice was just checked to be exactly that long, and the code stays
        // mapped while `self` (which owns it) is borrowed.
        unsafe {
            step(
                t,
                h,
                t_right,
                x.as_ptr(),
                k1.as_ptr(),
                p_all.as_ptr(),
                rtol.as_ptr(),
                atol.as_ptr(),
                out.as_mut_ptr(),
            );
        }
        Ok(true)
    }

    /// Number of switching (zero-crossing) functions: where the model's laws switch branch
    /// depending on the state (relief cracking, friction sign). Switches at a time known from
    /// the parameters (input steps and ramp corners) are [stop times](Self::stop_times) instead.
    pub fn n_events(&self) -> usize {
        self.event_origins.len()
    }

    /// Number of stop times: switches of the model at a time that depends on the parameters
    /// only (the jump of `step(t, t0, …)`, the corners of `ramp(t, t0, d, …)`, the breakpoints
    /// of a table of time).
    pub fn n_stop_times(&self) -> usize {
        self.stop_time_origins.len()
    }

    /// The law each stop time comes from, printed, in order.
    pub fn stop_time_origins(&self) -> &[String] {
        &self.stop_time_origins
    }

    /// The stop times in seconds for the parameters `p_all` (length
    /// [`n_stop_times`](Self::n_stop_times)), in the order of
    /// [`stop_time_origins`](Self::stop_time_origins): the solver lands a step on each.
    pub fn stop_times(
        &self,
        p_all: &[f64],
        times: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.check(ws)?;
        let args = Args {
            t: 0.0,
            x: &[],
            p: p_all,
            z: &[],
        };
        self.program
            .eval(self.stop_times, args, times, &mut ws.scratch)
    }

    /// The law each switching function comes from, printed, in order.
    pub fn event_origins(&self) -> &[String] {
        &self.event_origins
    }

    /// The switching functions `g(t, x)` (length [`n_events`](Self::n_events)); a law switches
    /// where one crosses zero. The implicit unknowns are those last solved in `ws`.
    pub fn events(
        &self,
        t: f64,
        x: &[f64],
        p_all: &[f64],
        g: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.eval_after_blocks(self.events, t, x, p_all, g, ws)
    }

    /// The requested outputs at `(t, x)`, in the order of [`output_names`](Self::output_names).
    pub fn outputs(
        &self,
        t: f64,
        x: &[f64],
        p_all: &[f64],
        y: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.eval_after_blocks(self.outputs, t, x, p_all, y, ws)
    }

    /// The dense Jacobian `∂f/∂x` (row-major, `n_states²` entries). With implicit blocks it is
    /// the total derivative `∂f/∂x + ∂f/∂z·dz/dx`, `dz/dx = −(∂g/∂z)⁻¹·∂g/∂x`.
    pub fn jacobian(
        &self,
        t: f64,
        x: &[f64],
        p_all: &[f64],
        jac: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        let n = self.n_states();
        if jac.len() != n * n {
            return Err(CodegenError::LengthMismatch {
                function: "jacobian".to_string(),
                argument: "J".to_string(),
                expected: n * n,
                found: jac.len(),
            });
        }
        self.direct_jacobian(t, x, p_all, ws)?;
        newton::scatter(jac, n, &self.direct_pattern, &ws.values);
        if let Some(s) = &self.sensitivity {
            self.implicit_sensitivity(s, (t, x, p_all), ws)?;
            let (n_x, n_z) = (n, self.unknown_names.len());
            let b = &ws.sensitivity;
            for i in 0..n_x {
                for j in 0..n_z {
                    let d = b.df_dz[i * n_z + j];
                    if d != 0.0 {
                        for k in 0..n_x {
                            jac[i * n_x + k] += d * b.dz_dx[j * n_x + k];
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// `∂f/∂x` with the implicit unknowns held fixed, into `ws.values` (at `direct_pattern`),
    /// after solving the implicit blocks at `(t, x)`.
    fn direct_jacobian(
        &self,
        t: f64,
        x: &[f64],
        p_all: &[f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        self.check(ws)?;
        if !self.blocks.is_empty() {
            self.solve_implicit(t, x, p_all, ws)?;
        }
        let args = Args {
            t,
            x,
            p: p_all,
            z: &ws.z,
        };
        self.program
            .eval(self.jacobian, args, &mut ws.values, &mut ws.scratch)
    }

    /// The Jacobian `∂f/∂x` as its entries at [`jacobian_pattern`](Self::jacobian_pattern), in
    /// that order (`values` has one per entry): the same numbers as [`jacobian`](Self::jacobian)
    /// without the dense `n_states²` matrix. With implicit blocks it is the total derivative,
    /// as there; its implicit part still goes through the blocks' dense `dz/dx`
    /// (`n_unknowns × n_states`), which is small for the loops hydraulic models have.
    pub fn jacobian_values(
        &self,
        t: f64,
        x: &[f64],
        p_all: &[f64],
        values: &mut [f64],
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        if values.len() != self.jacobian_pattern.len() {
            return Err(CodegenError::LengthMismatch {
                function: "jacobian_values".to_string(),
                argument: "values".to_string(),
                expected: self.jacobian_pattern.len(),
                found: values.len(),
            });
        }
        self.direct_jacobian(t, x, p_all, ws)?;
        values.fill(0.0);
        for (&slot, &v) in self.direct_in_total.iter().zip(&ws.values) {
            values[slot] = v;
        }
        if let Some(s) = &self.sensitivity {
            self.implicit_sensitivity(s, (t, x, p_all), ws)?;
            let (n_x, n_z) = (self.n_states(), self.unknown_names.len());
            let b = &ws.sensitivity;
            for (v, &(i, k)) in values.iter_mut().zip(&self.jacobian_pattern) {
                let (i, k) = (i as usize, k as usize);
                let mut sum = 0.0;
                for j in 0..n_z {
                    sum += b.df_dz[i * n_z + j] * b.dz_dx[j * n_x + k];
                }
                *v += sum;
            }
        }
        Ok(())
    }

    /// `∂f/∂z` and `dz/dx = −(∂g/∂z)⁻¹·∂g/∂x` (dense, into the workspace's sensitivity buffers).
    fn implicit_sensitivity(
        &self,
        s: &Sensitivity,
        (t, x, p): (f64, &[f64], &[f64]),
        ws: &mut Workspace,
    ) -> Result<(), CodegenError> {
        let (n_x, n_z) = (self.n_states(), self.unknown_names.len());
        let b = &mut ws.sensitivity;
        let args = Args { t, x, p, z: &ws.z };
        self.program
            .eval(s.function, args, &mut b.values, &mut ws.scratch)?;
        let (dg_dz, rest) = b.values.split_at(s.dg_dz.len());
        let (dg_dx, df_dz) = rest.split_at(s.dg_dx.len());
        newton::scatter(&mut b.dg_dz, n_z, &s.dg_dz, dg_dz);
        newton::scatter(&mut b.dz_dx, n_x, &s.dg_dx, dg_dx);
        newton::scatter(&mut b.df_dz, n_z, &s.df_dz, df_dz);
        if !newton::lu_factor(&mut b.dg_dz, n_z, &mut b.pivots) {
            return Err(CodegenError::NewtonFailed {
                block: 0,
                unknowns: self.unknown_names.join(", "),
                time: t,
                residual: 0.0,
                iterations: 0,
                reason: "singular loop Jacobian ∂g/∂z at the solution".to_string(),
            });
        }
        // dz/dx = −(∂g/∂z)⁻¹ ∂g/∂x, column by column.
        for k in 0..n_x {
            for j in 0..n_z {
                b.column[j] = -b.dz_dx[j * n_x + k];
            }
            newton::lu_solve(&b.dg_dz, n_z, &b.pivots, &mut b.column);
            for j in 0..n_z {
                b.dz_dx[j * n_x + k] = b.column[j];
            }
        }
        Ok(())
    }
}

/// `(root, i)` for each root.
fn indexed(roots: &[ExprId]) -> Vec<(ExprId, usize)> {
    roots
        .iter()
        .copied()
        .enumerate()
        .map(|(i, r)| (r, i))
        .collect()
}

impl<'m> Names<'m> {
    fn new(model: &'m StateModel) -> Result<Self, CodegenError> {
        let mut layout = Layout::new();
        layout.time("t")?;
        layout.states(model.states.iter().map(|s| s.name.as_str()))?;
        let parameter_names: Vec<String> = model
            .parameters
            .iter()
            .map(|p| p.name.clone())
            .chain(model.prelude.iter().map(|d| d.name.clone()))
            .collect();
        layout.parameters(&parameter_names)?;
        let unknown_names: Vec<String> = model
            .implicit
            .iter()
            .flat_map(|b| b.unknowns.iter().cloned())
            .collect();
        layout.unknowns(&unknown_names)?;
        for input in dependency_order(&model.pool, &model.inputs) {
            layout.bind(&input.name, input.value)?;
        }
        Ok(Names {
            layout,
            parameter_names,
            unknown_names,
            model,
        })
    }

    /// The prelude reads the user parameters and computes the derived ones in order.
    fn prelude(&self, builder: &mut ProgramBuilder<'_>) -> Result<FunctionId, CodegenError> {
        let mut layout = Layout::new();
        layout.parameters(self.model.parameters.iter().map(|p| p.name.as_str()))?;
        for d in &self.model.prelude {
            layout.bind(&d.name, d.value)?;
        }
        let roots: Vec<ExprId> = self.model.prelude.iter().map(|d| d.value).collect();
        builder.add("prelude", &indexed(&roots), &layout)
    }

    /// The stop times read the full parameter vector only.
    fn stop_times(
        &self,
        builder: &mut ProgramBuilder<'_>,
        roots: &[ExprId],
    ) -> Result<FunctionId, CodegenError> {
        let mut layout = Layout::new();
        layout.parameters(&self.parameter_names)?;
        builder.add("stop times", &indexed(roots), &layout)
    }

    /// The initial state reads the full parameter vector only.
    fn initial_state(&self, builder: &mut ProgramBuilder<'_>) -> Result<FunctionId, CodegenError> {
        let roots: Vec<ExprId> = self.model.states.iter().map(|s| s.initial).collect();
        let mut layout = Layout::new();
        layout.parameters(&self.parameter_names)?;
        builder.add("initial state", &indexed(&roots), &layout)
    }

    fn blocks(&self, builder: &mut ProgramBuilder<'_>) -> Result<Vec<Block>, CodegenError> {
        let mut offset = 0;
        let mut blocks = Vec::with_capacity(self.model.implicit.len());
        for (i, block) in self.model.implicit.iter().enumerate() {
            let residual = builder.add(
                &format!("implicit block {i} residual"),
                &indexed(&block.residuals),
                &self.layout,
            )?;
            let jacobian = builder.add(
                &format!("implicit block {i} jacobian"),
                &indexed(&block.jacobian.values),
                &self.layout,
            )?;
            let n = block.unknowns.len();
            let mut initial_guess = block.initial_guess.clone();
            initial_guess.resize(n, 0.0);
            blocks.push(Block {
                residual,
                jacobian,
                pattern: block.jacobian.pattern.clone(),
                offset,
                initial_guess,
                unknowns: block.unknowns.join(", "),
            });
            offset += n;
        }
        Ok(blocks)
    }
}

/// Inputs ordered so that each comes after the inputs it reads (they usually read only `t`).
fn dependency_order<'d>(pool: &ExprPool, inputs: &'d [Definition]) -> Vec<&'d Definition> {
    let names: HashMap<&str, usize> = inputs
        .iter()
        .enumerate()
        .map(|(i, d)| (d.name.as_str(), i))
        .collect();
    let mut done = vec![false; inputs.len()];
    let mut order = Vec::with_capacity(inputs.len());
    // Repeatedly take every input whose dependencies are done; what is left at the end is a
    // cycle, appended as is so that lowering reports it.
    loop {
        let before = order.len();
        for (i, d) in inputs.iter().enumerate() {
            if done[i] {
                continue;
            }
            let ready = pool
                .free_vars(d.value)
                .iter()
                .all(|v| names.get(v.as_str()).is_none_or(|&j| done[j] && j != i));
            if ready {
                done[i] = true;
                order.push(d);
            }
        }
        if order.len() == before {
            break;
        }
    }
    order.extend(
        inputs
            .iter()
            .enumerate()
            .filter(|(i, _)| !done[*i])
            .map(|(_, d)| d),
    );
    order
}

/// The output names and roots `requested` selects (variables of the model or inputs).
fn select_outputs(
    model: &StateModel,
    requested: Option<&[String]>,
) -> Result<(Vec<String>, Vec<ExprId>), CodegenError> {
    let Some(requested) = requested else {
        let names = model.outputs.iter().map(|o| o.name.clone()).collect();
        return Ok((names, model.outputs.iter().map(|o| o.value).collect()));
    };
    let roots = requested
        .iter()
        .map(|name| {
            let output = model.output(name).map(|o| o.value);
            output
                .or_else(|| {
                    model
                        .inputs
                        .iter()
                        .find(|d| &d.name == name)
                        .map(|d| d.value)
                })
                .ok_or_else(|| CodegenError::UnknownOutput { name: name.clone() })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok((requested.to_vec(), roots))
}

/// Whether the state model's right-hand side (with its implicit blocks) reads time: through
/// `t` itself or an input.
fn is_autonomous(model: &StateModel) -> bool {
    let mut roots: Vec<ExprId> = model.rhs.clone();
    roots.extend(
        model
            .implicit
            .iter()
            .flat_map(|b| b.residuals.iter().copied()),
    );
    let reads = model.pool.free_vars_all(&roots);
    !reads.contains("t") && !model.inputs.iter().any(|d| reads.contains(d.name.as_str()))
}

/// `∂f/∂x`'s pattern, plus every `(i, k)` that can be non-zero through the unknowns: rows of
/// `f` reading an unknown, times the states any residual reads (a superset, row-major).
fn total_pattern(direct: &[(u32, u32)], sensitivity: Option<&Sensitivity>) -> Vec<(u32, u32)> {
    let mut pattern: BTreeSet<(u32, u32)> = direct.iter().copied().collect();
    if let Some(s) = sensitivity {
        let rows: BTreeSet<u32> = s.df_dz.iter().map(|&(i, _)| i).collect();
        let columns: BTreeSet<u32> = s.dg_dx.iter().map(|&(_, k)| k).collect();
        for &i in &rows {
            pattern.extend(columns.iter().map(|&k| (i, k)));
        }
    }
    pattern.into_iter().collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
#[path = "model_tests.rs"]
mod tests;
