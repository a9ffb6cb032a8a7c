//! hydrobond's integrators against diffsol on the same equations: the book's valve–cylinder–load
//! system (Dransfield Fig. 5.12d, `examples/valve_cylinder_load.hbm`) compiled through hydrobond's
//! pipeline (parse, bond graph, causality, equation set, reduction, Cranelift JIT).
//!
//! Every method integrates exactly the same right-hand side: [`Jit`] wraps
//! [`CompiledModel::rhs`](codegen::CompiledModel::rhs) and
//! [`CompiledModel::jacobian`](codegen::CompiledModel::jacobian) with their workspace, and is
//! handed to hydrobond through `design::CompiledRhs` (the adapter every hydrobond simulation
//! uses, with the fused Dormand–Prince stages from the first step) and to diffsol through its
//! closure API ([`diffsol::OdeBuilder::rhs_implicit`]). [`Hand`] is the same equations written
//! in Rust, handed to hydrobond through a plain [`solve::Rhs`] wrapper.
//!
//! Each simulation runs from `t = 0` to [`T_END`] with output on a uniform grid of [`POINTS`]
//! times (dense output in both libraries), from the model's initial state (at rest).
//!
//! This package is outside the main workspace on purpose: diffsol and its dependency tree cost
//! the main build, tests and CI nothing. Run `cargo bench` here.

use std::cell::{Cell, RefCell};

pub mod sweep;

use codegen::{Backend, CompiledModel, ModelConfig, Workspace};
use diffsol::{
    DenseMatrix, MatrixCommon, NalgebraLU, NalgebraMat, OdeBuilder, OdeSolverMethod,
    OdeSolverStopReason,
};

/// The model file, compiled through the pipeline.
pub const MODEL: &str = include_str!("../../../examples/valve_cylinder_load.hbm");
/// End of the simulated span, seconds (the spool ramps over 10–60 ms; by 0.5 s the 1.1 kHz
/// hydraulic mode has decayed by e^−6.5 and the velocity has settled).
pub const T_END: f64 = 0.5;
/// Output times on `[0, T_END]` (every millisecond).
pub const POINTS: usize = 501;

/// The compiled model and everything a simulation needs.
pub struct Setup {
    /// The JIT-compiled model.
    pub model: CompiledModel,
    /// The full parameter vector (user parameters, then derived ones such as `Ca = V0/B`).
    pub p: Vec<f64>,
    /// Initial state (the model's, at rest).
    pub x0: Vec<f64>,
    /// Output grid.
    pub grid: Vec<f64>,
    /// The model's stop times (the spool ramp's corners, 10 and 60 ms), from
    /// `CompiledModel::stop_times`.
    pub stops: Vec<f64>,
}

impl Setup {
    /// Compiles `examples/valve_cylinder_load.hbm` to the JIT and runs the parameter prelude.
    pub fn new() -> Self {
        let graph = model::build_source("valve_cylinder_load.hbm", MODEL).expect("model parses");
        let causal = causality::assign(&graph);
        let set = algebra::derive(&graph, &causal).expect("model derives");
        let state = algebra::reduce(&set).expect("model reduces");
        // Compiled as `design::Simulator` compiles it: with solve's tableau for the fused stages.
        let config = ModelConfig {
            fused_stages: Some(design::fused_tableau()),
            ..ModelConfig::with_backend(Backend::Jit)
        };
        let model = CompiledModel::new(&state, &config).expect("model compiles");
        assert_eq!(model.state_names(), ["Xm_dot", "Pa"]);
        let mut ws = model.workspace();
        let mut p = vec![0.0; model.parameter_names().len()];
        model
            .prelude(model.default_parameters(), &mut p, &mut ws)
            .expect("prelude");
        let mut x0 = vec![0.0; model.n_states()];
        model
            .initial_state(&p, &mut x0, &mut ws)
            .expect("initial state");
        let grid = solve::uniform_grid(0.0, T_END, POINTS);
        let mut stops = vec![0.0; model.n_stop_times()];
        model
            .stop_times(&p, &mut stops, &mut ws)
            .expect("stop times");
        assert_eq!(stops, [0.01, 0.01 + 0.05]);
        Self {
            model,
            p,
            x0,
            grid,
            stops,
        }
    }

    /// A parameter of `p` by name.
    pub fn param(&self, name: &str) -> f64 {
        let i = self.model.parameter_index(name).expect("parameter exists");
        self.p[i]
    }
}

impl Default for Setup {
    fn default() -> Self {
        Self::new()
    }
}

/// Evaluation counters shared by every wrapper (one `Cell` increment per call, in every method
/// alike, so the comparison stays fair; hydrobond's own [`solve::Stats`] is checked against it).
#[derive(Default, Debug)]
pub struct Counters {
    /// Right-hand-side evaluations.
    pub rhs: Cell<u64>,
    /// Jacobian evaluations (for diffsol: Jacobian-vector products, one per column).
    pub jac: Cell<u64>,
}

impl Counters {
    fn reset(&self) {
        self.rhs.set(0);
        self.jac.set(0);
    }
}

/// The equations as the two libraries see them: `f(t, x, p)` and the dense row-major `∂f/∂x`.
pub trait Equations {
    /// `dxdt = f(t, x, p)`.
    fn rhs(&self, t: f64, x: &[f64], p: &[f64], dxdt: &mut [f64]);
    /// `jac = ∂f/∂x` (row-major, 2×2).
    fn jacobian(&self, t: f64, x: &[f64], p: &[f64], jac: &mut [f64]);
    /// The counters this wrapper increments.
    fn counters(&self) -> &Counters;
    /// One hydrobond solve through the equations' own `solve::Rhs` adapter, where they have
    /// one: the JIT goes through `design::CompiledRhs`, as every hydrobond simulation does
    /// (the hand-written equations return `None` and get a plain wrapper). Adds the RHS and
    /// Jacobian evaluations to the counters.
    fn hydrobond_solve(
        &self,
        setup: &Setup,
        solver: solve::Solver,
        config: &solve::Config,
    ) -> Option<Result<solve::Trajectory, solve::SolveError>> {
        let _ = (setup, solver, config);
        None
    }
}

/// hydrobond's JIT RHS and Jacobian with their workspace.
pub struct Jit<'m> {
    model: &'m CompiledModel,
    ws: RefCell<Workspace>,
    counters: Counters,
}

impl<'m> Jit<'m> {
    /// Wraps `model` with a fresh workspace.
    pub fn new(model: &'m CompiledModel) -> Self {
        Self {
            model,
            ws: RefCell::new(model.workspace()),
            counters: Counters::default(),
        }
    }
}

impl Equations for Jit<'_> {
    fn hydrobond_solve(
        &self,
        setup: &Setup,
        solver: solve::Solver,
        config: &solve::Config,
    ) -> Option<Result<solve::Trajectory, solve::SolveError>> {
        let mut ws = self.ws.borrow_mut();
        let rhs = design::CompiledRhs::new(self.model, &setup.p, &mut ws)
            .with_fused_stages_after(Some(0), 0);
        let solved = solve::solve(&rhs, &setup.x0, &setup.grid, solver, config);
        let c = &self.counters;
        c.rhs.set(c.rhs.get() + rhs.calls());
        if let Ok(traj) = &solved {
            c.jac.set(c.jac.get() + traj.stats.jacobian_calls);
        }
        Some(solved)
    }

    #[inline]
    fn rhs(&self, t: f64, x: &[f64], p: &[f64], dxdt: &mut [f64]) {
        self.counters.rhs.set(self.counters.rhs.get() + 1);
        let mut ws = self.ws.borrow_mut();
        if let Err(e) = self.model.rhs(t, x, p, dxdt, &mut ws) {
            panic!("JIT rhs: {e}");
        }
    }

    #[inline]
    fn jacobian(&self, t: f64, x: &[f64], p: &[f64], jac: &mut [f64]) {
        self.counters.jac.set(self.counters.jac.get() + 1);
        let mut ws = self.ws.borrow_mut();
        if let Err(e) = self.model.jacobian(t, x, p, jac, &mut ws) {
            panic!("JIT jacobian: {e}");
        }
    }

    fn counters(&self) -> &Counters {
        &self.counters
    }
}

/// The same equations written by hand (parameter indices looked up once by name), multiplying
/// by the reciprocals `1/Im` and `1/Ca` that the prelude computes, as the compiled model does.
pub struct Hand {
    /// Indices of `A, 1/Im, K, Kf, Ps, 1/Ca` in `p`.
    idx: [usize; 6],
    counters: Counters,
}

impl Hand {
    /// For the parameter layout of `setup.model`.
    pub fn new(setup: &Setup) -> Self {
        let i = |n: &str| setup.model.parameter_index(n).expect("parameter exists");
        Self {
            idx: [i("A"), i("1/Im"), i("K"), i("Kf"), i("Ps"), i("1/Ca")],
            counters: Counters::default(),
        }
    }
}

/// The spool: `ramp(t, 10 ms, 50 ms, 0, 2 mm)`.
#[inline]
fn spool(t: f64) -> f64 {
    expr::func::ramp(t, 0.01, 0.05, 0.0, 0.002)
}

impl Equations for Hand {
    #[inline]
    fn rhs(&self, t: f64, x: &[f64], p: &[f64], dxdt: &mut [f64]) {
        self.counters.rhs.set(self.counters.rhs.get() + 1);
        let [a, inv_im, k, kf, ps, inv_ca] = self.idx.map(|i| p[i]);
        let (v, pa) = (x[0], x[1]);
        dxdt[0] = (a * pa - kf * v) * inv_im;
        dxdt[1] = (k * spool(t) * expr::func::ssqrt(ps - pa) - a * v) * inv_ca;
    }

    #[inline]
    fn jacobian(&self, t: f64, x: &[f64], p: &[f64], jac: &mut [f64]) {
        self.counters.jac.set(self.counters.jac.get() + 1);
        let [a, inv_im, k, kf, ps, inv_ca] = self.idx.map(|i| p[i]);
        let dq = -k * spool(t) / (2.0 * (ps - x[1]).abs().sqrt());
        jac.copy_from_slice(&[-kf * inv_im, a * inv_im, -a * inv_ca, dq * inv_ca]);
    }

    fn counters(&self) -> &Counters {
        &self.counters
    }
}

/// An [`Equations`] with its parameters, as a [`solve::Rhs`].
struct AsRhs<'e, E> {
    eq: &'e E,
    p: &'e [f64],
    stops: &'e [f64],
}

impl<E: Equations> solve::Rhs for AsRhs<'_, E> {
    fn n_states(&self) -> usize {
        2
    }

    #[inline]
    fn eval(&self, t: f64, x: &[f64], dxdt: &mut [f64]) -> Result<(), solve::RhsError> {
        self.eq.rhs(t, x, self.p, dxdt);
        Ok(())
    }

    fn jacobian(&self, t: f64, x: &[f64], jac: &mut [f64]) -> Option<Result<(), solve::RhsError>> {
        self.eq.jacobian(t, x, self.p, jac);
        Some(Ok(()))
    }

    fn stop_times(&self) -> Result<Vec<f64>, solve::RhsError> {
        Ok(self.stops.to_vec())
    }
}

/// The integrators compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// hydrobond Dormand–Prince 5(4).
    HydrobondDopri5,
    /// hydrobond Rodas4 (Rosenbrock) with the model's Jacobian.
    HydrobondStiff,
    /// diffsol explicit RK with the Tsitouras 5(4) tableau.
    DiffsolTsit45,
    /// diffsol variable-order BDF (NDF) with nalgebra's dense LU.
    DiffsolBdf,
    /// diffsol Tsit45 told about the spool ramp's corners: `solve_dense` on the grid split at
    /// them, so diffsol's stop time lands a step on each (as hydrobond's stop times do).
    DiffsolTsit45Stops,
}

impl Method {
    /// All of them, in table order.
    pub const ALL: [Method; 5] = [
        Method::HydrobondDopri5,
        Method::HydrobondStiff,
        Method::DiffsolTsit45,
        Method::DiffsolTsit45Stops,
        Method::DiffsolBdf,
    ];

    /// Short name for tables and benchmark ids.
    pub fn name(self) -> &'static str {
        match self {
            Method::HydrobondDopri5 => "hydrobond_dopri5",
            Method::HydrobondStiff => "hydrobond_stiff",
            Method::DiffsolTsit45 => "diffsol_tsit45",
            Method::DiffsolBdf => "diffsol_bdf",
            Method::DiffsolTsit45Stops => "diffsol_tsit45_stops",
        }
    }
}

/// What one simulation produced.
#[derive(Clone, Debug)]
pub struct Run {
    /// States on the grid, row-major (`[v, Pa]` per time).
    pub states: Vec<f64>,
    /// RHS evaluations (counted by the wrapper).
    pub rhs_calls: u64,
    /// Jacobian evaluations (diffsol: Jacobian-vector products).
    pub jac_calls: u64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts (error test; for diffsol BDF also Newton failures).
    pub rejected: u64,
}

/// One simulation with `method` on `eq` at `(rtol, atol)`.
///
/// For diffsol the problem (builder, closures, tolerances) is built once per call too, like
/// hydrobond's `solve` checks its settings and allocates its work vectors per call; use
/// [`Prepared`] to time the solve alone.
pub fn simulate<E: Equations>(setup: &Setup, eq: &E, method: Method, rtol: f64, atol: f64) -> Run {
    prepare(setup, eq, method, rtol, atol).run()
}

/// A simulation ready to run repeatedly (the diffsol problem built once).
pub struct Prepared<'a> {
    run: Box<dyn FnMut() -> Run + 'a>,
}

impl Prepared<'_> {
    /// Runs one simulation.
    pub fn run(&mut self) -> Run {
        (self.run)()
    }
}

/// Builds what `method` needs once; [`Prepared::run`] then runs one full simulation.
pub fn prepare<'a, E: Equations>(
    setup: &'a Setup,
    eq: &'a E,
    method: Method,
    rtol: f64,
    atol: f64,
) -> Prepared<'a> {
    match method {
        Method::HydrobondDopri5 | Method::HydrobondStiff => {
            let solver = if method == Method::HydrobondDopri5 {
                solve::Solver::Dopri5
            } else {
                solve::Solver::Stiff
            };
            let config = solve::Config {
                max_steps: 10_000_000,
                ..solve::Config::with_tolerances(rtol, atol)
            };
            Prepared {
                run: Box::new(move || {
                    eq.counters().reset();
                    let solved = eq
                        .hydrobond_solve(setup, solver, &config)
                        .unwrap_or_else(|| {
                            let rhs = AsRhs {
                                eq,
                                p: &setup.p,
                                stops: &setup.stops,
                            };
                            solve::solve(&rhs, &setup.x0, &setup.grid, solver, &config)
                        });
                    let traj = solved.unwrap_or_else(|e| panic!("{}: {e}", method.name()));
                    debug_assert_eq!(traj.stats.rhs_calls, eq.counters().rhs.get());
                    Run {
                        states: traj.states,
                        rhs_calls: eq.counters().rhs.get(),
                        jac_calls: eq.counters().jac.get(),
                        steps: traj.stats.steps_accepted,
                        rejected: traj.stats.steps_rejected,
                    }
                }),
            }
        }
        Method::DiffsolTsit45 | Method::DiffsolBdf | Method::DiffsolTsit45Stops => {
            diffsol_prepared(setup, eq, method, rtol, atol)
        }
    }
}

type M = NalgebraMat<f64>;

fn diffsol_prepared<'a, E: Equations>(
    setup: &'a Setup,
    eq: &'a E,
    method: Method,
    rtol: f64,
    atol: f64,
) -> Prepared<'a> {
    let x0 = setup.x0.clone();
    let n = x0.len();
    // The closure API: `f(x, p, t, y)` and the Jacobian action `J(x, p, t)·v`, here from the
    // compiled dense Jacobian (diffsol assembles its matrix column by column from J·e_j).
    let problem = OdeBuilder::<M>::new()
        .rtol(rtol)
        .atol([atol])
        .p(setup.p.iter().copied())
        .rhs_implicit(
            move |x: &[f64], p: &[f64], t: f64, y: &mut [f64]| eq.rhs(t, x, p, y),
            move |x: &[f64], p: &[f64], t: f64, v: &[f64], y: &mut [f64]| {
                let mut j = [0.0; 4];
                eq.jacobian(t, x, p, &mut j);
                y[0] = j[0] * v[0] + j[1] * v[1];
                y[1] = j[2] * v[0] + j[3] * v[1];
            },
        )
        .init(
            move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&x0),
            n,
        );
    let mut problem = problem.build().expect("diffsol problem builds");
    problem.ode_options.max_number_timesteps = 10_000_000;
    let grid: &'a [f64] = &setup.grid;
    // Grid indices where the pieces between stop times end (the corners lie on the grid).
    let mut pieces: Vec<usize> = setup
        .stops
        .iter()
        .map(|&s| {
            grid.iter()
                .position(|&t| (t - s).abs() < 1e-12)
                .expect("the corners are grid times")
        })
        .collect();
    pieces.push(grid.len() - 1);
    Prepared {
        run: Box::new(move || {
            eq.counters().reset();
            let (ys, stats) = match method {
                Method::DiffsolTsit45 => {
                    let mut s = problem.tsit45().expect("tsit45 starts");
                    let (ys, stop) = s.solve_dense(grid).expect("tsit45 solves");
                    assert!(matches!(stop, OdeSolverStopReason::TstopReached));
                    (ys, s.get_statistics().clone())
                }
                Method::DiffsolTsit45Stops => {
                    // One solve_dense per piece between corners; each continues from the
                    // solver's current state and sets the stop time to the piece's end.
                    let mut s = problem.tsit45().expect("tsit45 starts");
                    let mut ys = Vec::with_capacity(grid.len() * n);
                    let mut from = 0;
                    for &end in pieces.iter() {
                        let (piece, stop) = s.solve_dense(&grid[from..=end]).expect("solves");
                        assert!(matches!(stop, OdeSolverStopReason::TstopReached));
                        let skip = usize::from(from > 0);
                        for j in skip..piece.ncols() {
                            for i in 0..n {
                                ys.push(piece.get_index(i, j));
                            }
                        }
                        from = end;
                    }
                    let stats = s.get_statistics().clone();
                    return Run {
                        states: ys,
                        rhs_calls: eq.counters().rhs.get(),
                        jac_calls: eq.counters().jac.get(),
                        steps: stats.number_of_steps as u64,
                        rejected: stats.number_of_error_test_failures as u64,
                    };
                }
                _ => {
                    let mut s = problem.bdf::<NalgebraLU<f64>>().expect("bdf starts");
                    let (ys, stop) = s.solve_dense(grid).expect("bdf solves");
                    assert!(matches!(stop, OdeSolverStopReason::TstopReached));
                    (ys, s.get_statistics().clone())
                }
            };
            let mut states = Vec::with_capacity(ys.ncols() * n);
            for j in 0..ys.ncols() {
                for i in 0..n {
                    states.push(ys.get_index(i, j));
                }
            }
            Run {
                states,
                rhs_calls: eq.counters().rhs.get(),
                jac_calls: eq.counters().jac.get(),
                steps: stats.number_of_steps as u64,
                rejected: (stats.number_of_error_test_failures
                    + stats.number_of_nonlinear_solver_fails) as u64,
            }
        }),
    }
}

/// Accuracy of a run against a reference on the same grid.
#[derive(Clone, Copy, Debug)]
pub struct Accuracy {
    /// Per state: max over the grid of `|x − ref|`, divided by the state's peak `|ref|`.
    pub max_rel: [f64; 2],
    /// Per state: `|x(T) − ref(T)| / |ref(T)|`.
    pub final_rel: [f64; 2],
    /// Per state: the grid index where the error over the grid is largest.
    pub argmax: [usize; 2],
    /// Per state: as `max_rel`, over the grid times from [`LATE`] on (away from the spool
    /// ramp's corners at 10 and 60 ms).
    pub late_rel: [f64; 2],
}

/// Start of the "late" window of [`Accuracy::late_rel`], seconds.
pub const LATE: f64 = 0.1;

impl Accuracy {
    /// The worse of the two states, over the grid.
    pub fn max(&self) -> f64 {
        self.max_rel[0].max(self.max_rel[1])
    }
    /// The worse of the two states, at the final time.
    pub fn final_max(&self) -> f64 {
        self.final_rel[0].max(self.final_rel[1])
    }
}

/// Errors of `run` against `reference` (both on the same grid).
pub fn accuracy(run: &Run, reference: &Run) -> Accuracy {
    let late_from = ((LATE / T_END) * (POINTS - 1) as f64).round() as usize;
    assert_eq!(run.states.len(), reference.states.len(), "same grid");
    let rows = |r: &'_ Run| {
        r.states
            .chunks_exact(2)
            .map(|c| [c[0], c[1]])
            .collect::<Vec<_>>()
    };
    let (a, b) = (rows(run), rows(reference));
    let mut max_rel = [0.0; 2];
    let mut final_rel = [0.0; 2];
    let mut argmax = [0; 2];
    let mut late_rel = [0.0; 2];
    for j in 0..2 {
        let peak = b.iter().map(|r| r[j].abs()).fold(0.0, f64::max);
        let (i, err) = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x[j] - y[j]).abs())
            .enumerate()
            .fold((0, 0.0), |m, (i, e)| if e > m.1 { (i, e) } else { m });
        max_rel[j] = err / peak;
        argmax[j] = i;
        let late = a[late_from..]
            .iter()
            .zip(&b[late_from..])
            .map(|(x, y)| (x[j] - y[j]).abs())
            .fold(0.0, f64::max);
        late_rel[j] = late / peak;
        let (x, y) = (a[a.len() - 1][j], b[b.len() - 1][j]);
        final_rel[j] = (x - y).abs() / y.abs();
    }
    Accuracy {
        max_rel,
        final_rel,
        argmax,
        late_rel,
    }
}

/// The reference: hydrobond Dopri5 at rtol 1e-12, atol 1e-15, on the hand-written RHS.
pub fn reference(setup: &Setup) -> Run {
    simulate(
        setup,
        &Hand::new(setup),
        Method::HydrobondDopri5,
        1e-12,
        1e-15,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_methods_agree_with_the_reference() {
        let setup = Setup::new();
        let reference = reference(&setup);
        // A second, independent reference: diffsol's Tsit45 at a tight tolerance.
        let check = simulate(
            &setup,
            &Hand::new(&setup),
            Method::DiffsolTsit45,
            1e-11,
            1e-14,
        );
        assert!(accuracy(&check, &reference).max() < 1e-8);
        let jit = Jit::new(&setup.model);
        for method in Method::ALL {
            let run = simulate(&setup, &jit, method, 1e-6, 1e-9);
            let acc = accuracy(&run, &reference);
            assert!(acc.max() < 1e-3, "{method:?}: {acc:?}");
        }
        // Steady velocity: A·v = K·Xv·sqrt(Ps − Kf·v/A).
        let v = reference.states[reference.states.len() - 2];
        let (a, k, kf, ps) = (
            setup.param("A"),
            setup.param("K"),
            setup.param("Kf"),
            setup.param("Ps"),
        );
        let residual = a * v - k * 0.002 * (ps - kf * v / a).sqrt();
        assert!(residual.abs() < 1e-3 * a * v, "v = {v}");
    }
}
