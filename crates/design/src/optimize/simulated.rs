//! Any search driven by simulations: each evaluation is a run of one compiled [`Simulator`]
//! with the trial parameters, scored by a Table 9.1 criterion of one output against a desired
//! response. The points of every batch a search asks for run in parallel.

use super::complex::{Ask, Evaluation, HistoryEntry, Outcome, SearchError};
use super::method::Method;
use crate::criteria::{Criterion, DesiredResponse, criterion_value};
use crate::simulation::Simulation;
use crate::simulator::{RunInput, Simulator};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What an optimisation minimises: `criterion` of output `output` (X2) against `desired` (X1)
/// over `[0, ts]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResponseObjective {
    /// The output compared, a column of the simulator's runs (`Xm_dot`).
    pub output: String,
    /// The desired response X1(t).
    pub desired: DesiredResponse,
    /// The error criterion (ItAE is the book's choice).
    pub criterion: Criterion,
    /// The end of the integration, seconds; at most the run's `t_end`.
    pub ts: f64,
}

/// One optimised parameter: its name and its explicit bounds (SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// The model parameter's name.
    pub name: String,
    /// `(min, max)`, SI.
    pub bounds: (f64, f64),
}

/// Why an optimisation could not run (a failing trial point is not one: it gets the worst
/// value and the search goes on).
#[derive(Debug, thiserror::Error)]
pub enum OptimizeError {
    /// The search refused its input (bounds, start, σ, a setting, an infeasible start).
    #[error(transparent)]
    Search(#[from] SearchError),
    /// The objective does not fit the simulator or the run.
    #[error("{0}")]
    Objective(String),
}

/// An implicit constraint: given the trial parameters (in the order of the optimised
/// parameters) and the trial's simulation, `Some(name)` of a violated constraint, or `None`.
/// For example the peak chamber pressure ≤ 13.8 MPa.
pub type Constraint<'a> = &'a (dyn Fn(&[f64], &Simulation) -> Option<String> + Sync);

/// Minimise `objective` over `parameters` with the search `method` (Box's Complex, Complex-RF,
/// Complex-RFP, Nelder–Mead, golden section), from `start`, each trial a run of `simulator`
/// with `base` and the trial's parameter values; the points of every batch the search asks for
/// (an initial complex or simplex, a scan, Complex-RFP's reflections and retractions, a shrink)
/// run in parallel on rayon's threads, and are told in the order asked, so the result does not
/// depend on the thread count. A trial whose simulation fails, or
/// whose criterion cannot be computed, is told [`Evaluation::Failed`] with the reason (the
/// history keeps it); one that violates `constraint` is told infeasible with its name.
///
/// # Errors
/// [`OptimizeError::Objective`] when `ts` is beyond `base.t_end`, an output is unknown or a
/// parameter is not a parameter of the model (checked by running the start point);
/// [`OptimizeError::Search`] for bad bounds, start or settings, or an infeasible or failing
/// start point.
pub fn optimize_response(
    simulator: &Simulator,
    base: &RunInput,
    parameters: &[Parameter],
    start: &[f64],
    objective: &ResponseObjective,
    constraint: Option<Constraint<'_>>,
    method: &Method,
) -> Result<(Outcome, Vec<HistoryEntry>), OptimizeError> {
    if !(objective.ts > 0.0 && objective.ts <= base.t_end) {
        return Err(OptimizeError::Objective(format!(
            "ts = {} s must be in (0, t_end = {} s]",
            objective.ts, base.t_end
        )));
    }
    objective
        .desired
        .validate()
        .map_err(|e| OptimizeError::Objective(format!("desired response: {e}")))?;
    let column = simulator
        .columns()
        .iter()
        .position(|c| c.name == objective.output)
        .ok_or_else(|| {
            let known: Vec<&str> = simulator
                .columns()
                .iter()
                .map(|c| c.name.as_str())
                .collect();
            OptimizeError::Objective(format!(
                "no output `{}` (outputs: {})",
                objective.output,
                known.join(", ")
            ))
        })?;
    let evaluate = |point: &[f64]| -> Evaluation {
        let mut run = base.clone();
        for (p, &v) in parameters.iter().zip(point) {
            run.parameters.insert(p.name.clone(), v);
        }
        let sim = match simulator.run(&run) {
            Ok(sim) => sim,
            Err(e) => return Evaluation::failed(e.to_string()),
        };
        if let Some(violated) = constraint.and_then(|c| c(point, &sim)) {
            return Evaluation::infeasible(violated);
        }
        let x2: Vec<f64> = sim.rows().map(|r| r[column]).collect();
        match criterion_value(
            objective.criterion,
            &objective.desired,
            &sim.times,
            &x2,
            objective.ts,
        ) {
            Ok(value) => Evaluation::Feasible(value),
            Err(e) => Evaluation::failed(format!("{}: {e}", objective.criterion)),
        }
    };
    // A wrong parameter name is the caller's mistake, not a failing trial: say it up front.
    let mut first = base.clone();
    for (p, &v) in parameters.iter().zip(start) {
        first.parameters.insert(p.name.clone(), v);
    }
    if let Err(e @ crate::SimulateError::UnknownParameter { .. }) = simulator.run(&first) {
        return Err(OptimizeError::Objective(e.to_string()));
    }
    let bounds: Vec<(f64, f64)> = parameters.iter().map(|p| p.bounds).collect();
    let mut search = method.build(&bounds, start)?;
    loop {
        match search.ask() {
            Ask::Evaluate(points) => {
                let results = points.par_iter().map(|p| evaluate(p)).collect();
                search.tell(results)?;
            }
            Ask::Done(outcome) => return Ok((outcome, search.history().to_vec())),
        }
    }
}
