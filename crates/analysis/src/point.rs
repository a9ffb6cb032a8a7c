//! [`Analysis`]: a state model compiled once with its parameters and held inputs, and the
//! operating point `f(x, u, p) = 0` found by Newton's method.

use crate::AnalysisError;
use crate::steady::{self, SteadyConfig};
use algebra::{CheckedStateModel, StateModel, VariableKind};
use codegen::{Backend, CompiledModel, ModelConfig, Workspace};
use expr::units::Dimension;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// What an analysis holds fixed: parameters, inputs and the time the inputs are read at.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct AnalysisConfig {
    /// Parameter values overriding the model's defaults, by name, in SI units.
    pub parameters: BTreeMap<String, f64>,
    /// Inputs held at a value, by name, in SI units: each replaces the input's function of
    /// time everywhere (the operating point, the linearisation, a simulation).
    pub inputs: BTreeMap<String, f64>,
    /// The time at which the other inputs are read, in seconds. `None`: the last stop time of
    /// the model (its last input step or ramp corner, after which steps, ramps and tables hold
    /// their final values), or 0 when it has none.
    pub at_time: Option<f64>,
    /// Initial values by state name (SI), overriding the model's `init`s: the start of a
    /// simulation and of the Newton iteration.
    pub initial: BTreeMap<String, f64>,
    /// The SI dimension of each input, for units in the output (the equation set's
    /// `input_dimensions`); inputs without one print no unit.
    pub input_dimensions: BTreeMap<String, Dimension>,
    /// The back end (default: the JIT).
    pub backend: Backend,
    /// The steady-state iteration.
    pub steady: SteadyConfig,
}

/// One named value with its SI unit (empty when the model's units do not tell it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Quantity {
    /// The name.
    pub name: String,
    /// The value, SI.
    pub value: f64,
    /// Its SI unit.
    pub unit: String,
}

/// A variable of the model at the operating point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariableValue {
    /// The name.
    pub name: String,
    /// Effort, flow, displacement or momentum.
    pub kind: VariableKind,
    /// The value, SI.
    pub value: f64,
    /// Its SI unit.
    pub unit: String,
}

/// How the operating point was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Full Newton steps from the initial state.
    Newton,
    /// Newton steps shortened by the natural monotonicity test.
    DampedNewton,
    /// Pseudo-transient continuation (implicit Euler steps of growing length), then Newton.
    PseudoTransient,
    /// Not a steady state: the state of a simulation at [`OperatingPoint::time`].
    Simulation,
}

/// The state, inputs and every variable of the model at one point `(t, x, u)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OperatingPoint {
    /// The time the inputs are read at, s.
    pub time: f64,
    /// How it was found.
    pub method: Method,
    /// Iterations used (0 for a simulation).
    pub iterations: usize,
    /// The states `x`, in the model's order.
    pub states: Vec<Quantity>,
    /// The inputs `u` at the point.
    pub inputs: Vec<Quantity>,
    /// `dx/dt` at the point (≈ 0 at a steady state), unit of the state per second.
    pub residuals: Vec<Quantity>,
    /// Every variable of the model (efforts, flows, displacements, momenta).
    pub variables: Vec<VariableValue>,
}

impl OperatingPoint {
    /// The state vector, in the model's order.
    pub fn state_vector(&self) -> Vec<f64> {
        self.states.iter().map(|q| q.value).collect()
    }

    /// The value of the state, input or variable `name`.
    pub fn value(&self, name: &str) -> Option<f64> {
        let mut states = self.states.iter().chain(&self.inputs);
        (states.find(|q| q.name == name).map(|q| q.value)).or_else(|| {
            self.variables
                .iter()
                .find(|v| v.name == name)
                .map(|v| v.value)
        })
    }
}

/// A state model compiled once with its parameters and held inputs: operating points
/// ([`steady`](Self::steady), [`at_state`](Self::at_state), [`simulate_to`](Self::simulate_to))
/// and linearisations ([`linearize`](Self::linearize)) at them.
#[derive(Debug)]
pub struct Analysis {
    pub(crate) model: CheckedStateModel,
    pub(crate) compiled: CompiledModel,
    pub(crate) p_all: Vec<f64>,
    pub(crate) x0: Vec<f64>,
    pub(crate) time: f64,
    pub(crate) config: AnalysisConfig,
    /// Where each model input sits in the compiled outputs (after the variables).
    n_variables: usize,
}

impl Analysis {
    /// Apply `config` to `model` (held inputs replace their functions of time) and compile it.
    ///
    /// # Errors
    /// An unknown parameter, input or state name (with the names the model has), a value
    /// that is not finite, or a model that does not compile.
    pub fn new(model: &StateModel, config: &AnalysisConfig) -> Result<Analysis, AnalysisError> {
        let mut model = model.clone();
        let input_names: Vec<String> = model.inputs.iter().map(|d| d.name.clone()).collect();
        for (name, &value) in &config.inputs {
            finite(&format!("input {name}"), value)?;
            let Some(index) = input_names.iter().position(|n| n == name) else {
                return Err(unknown("input", name, &input_names));
            };
            model.inputs[index].value = model.pool.num(value);
        }
        let mut outputs: Vec<String> = model.outputs.iter().map(|o| o.name.clone()).collect();
        let n_variables = outputs.len();
        outputs.extend(input_names);
        let model = model.check()?;
        let model_config = ModelConfig {
            outputs: Some(outputs),
            ..ModelConfig::with_backend(config.backend)
        };
        let compiled = CompiledModel::from_checked(model.clone(), &model_config)?;
        let mut p_user = compiled.default_parameters().to_vec();
        let names = &compiled.parameter_names()[..p_user.len()];
        for (name, &value) in &config.parameters {
            finite(&format!("parameter {name}"), value)?;
            let Some(index) = names.iter().position(|n| n == name) else {
                return Err(unknown("parameter", name, names));
            };
            p_user[index] = value;
        }
        let mut ws = compiled.workspace();
        let mut p_all = vec![0.0; compiled.parameter_names().len()];
        compiled.prelude(&p_user, &mut p_all, &mut ws)?;
        let mut x0 = vec![0.0; compiled.n_states()];
        compiled.initial_state(&p_all, &mut x0, &mut ws)?;
        for (name, &value) in &config.initial {
            finite(&format!("initial value {name}"), value)?;
            let Some(index) = compiled.state_names().iter().position(|n| n == name) else {
                return Err(unknown("state", name, compiled.state_names()));
            };
            x0[index] = value;
        }
        let time = match config.at_time {
            Some(t) => {
                finite("the time", t)?;
                t
            }
            None => {
                let mut stops = vec![0.0; compiled.n_stop_times()];
                compiled.stop_times(&p_all, &mut stops, &mut ws)?;
                stops
                    .into_iter()
                    .filter(|t| t.is_finite())
                    .fold(0.0, f64::max)
            }
        };
        Ok(Analysis {
            model,
            compiled,
            p_all,
            x0,
            time,
            config: config.clone(),
            n_variables,
        })
    }

    /// The time the inputs are read at, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The state model as analysed (held inputs replaced by their values).
    pub fn model(&self) -> &StateModel {
        &self.model
    }

    /// The compiled model.
    pub fn compiled(&self) -> &CompiledModel {
        &self.compiled
    }

    /// The initial state (the model's `init`s and [`AnalysisConfig::initial`]), SI.
    pub fn initial_state(&self) -> &[f64] {
        &self.x0
    }

    /// The steady state `f(x, u(T), p) = 0` from the initial state: Newton's method on the
    /// compiled right-hand side and its symbolic Jacobian, damped when a full step does not
    /// pass the natural monotonicity test, and pseudo-transient continuation when Newton fails.
    ///
    /// # Errors
    /// [`AnalysisError::SingularJacobian`] naming the states without a unique steady value,
    /// [`AnalysisError::NotConverged`] with the last residual per state.
    pub fn steady(&self) -> Result<OperatingPoint, AnalysisError> {
        let mut ws = self.compiled.workspace();
        let found = steady::solve(self, &mut ws)?;
        self.point(&found.x, found.method, found.iterations, &mut ws)
    }

    /// The operating point at the state `x` (SI, in the model's order), as given.
    ///
    /// # Errors
    /// A state vector of the wrong length, or a failure of the compiled model.
    pub fn at_state(&self, x: &[f64]) -> Result<OperatingPoint, AnalysisError> {
        let n = self.compiled.n_states();
        if x.len() != n {
            return Err(AnalysisError::BadValue {
                what: "the state vector".to_string(),
                why: format!("{} values for {n} states", x.len()),
            });
        }
        let mut ws = self.compiled.workspace();
        self.point(x, Method::Simulation, 0, &mut ws)
    }

    /// The operating point on a simulation from the initial state to [`time`](Self::time)
    /// (Dormand–Prince at `rtol` 1e-9): where the system is at that time, not a steady state.
    ///
    /// # Errors
    /// A time that is not positive, or the simulation's failure.
    pub fn simulate_to(&self) -> Result<OperatingPoint, AnalysisError> {
        if self.time <= 0.0 {
            return self.at_state(&self.x0);
        }
        let simulator = design::Simulator::new(
            &self.model,
            &design::SimulatorConfig::with_backend(self.config.backend),
        )?;
        let mut run = design::RunInput::new(self.time).with_points(2);
        run.solve.rtol = solve::Tolerance::Scalar(1e-9);
        run.solve.atol = solve::Tolerance::Scalar(1e-12);
        run.parameters = self.config.parameters.clone();
        for (name, &value) in self.compiled.state_names().iter().zip(&self.x0) {
            run.initial.insert(name.clone(), value);
        }
        let sim = simulator.run(&run)?;
        let x: Vec<f64> = (self.compiled.state_names().iter())
            .map(|name| {
                sim.column(name)
                    .and_then(|c| c.last().copied())
                    .unwrap_or(f64::NAN)
            })
            .collect();
        self.at_state(&x)
    }

    /// The unit of state `i`, input or output `name`.
    pub(crate) fn unit_of(&self, name: &str) -> Option<Dimension> {
        let state = self.model.states.iter().find(|s| s.name == name);
        let output = || self.model.output(name).and_then(|o| o.dimension);
        let input = || self.config.input_dimensions.get(name).copied();
        state
            .and_then(|s| s.dimension)
            .or_else(output)
            .or_else(input)
    }

    fn point(
        &self,
        x: &[f64],
        method: Method,
        iterations: usize,
        ws: &mut Workspace,
    ) -> Result<OperatingPoint, AnalysisError> {
        let compiled = &self.compiled;
        let mut dxdt = vec![0.0; compiled.n_states()];
        compiled.rhs(self.time, x, &self.p_all, &mut dxdt, ws)?;
        let mut y = vec![0.0; compiled.output_names().len()];
        compiled.outputs(self.time, x, &self.p_all, &mut y, ws)?;
        let quantity = |name: &str, value: f64, per_second: bool| Quantity {
            name: name.to_string(),
            value,
            unit: unit_text(self.unit_of(name), per_second),
        };
        let names = compiled.state_names();
        Ok(OperatingPoint {
            time: self.time,
            method,
            iterations,
            states: (names.iter().zip(x))
                .map(|(n, &v)| quantity(n, v, false))
                .collect(),
            inputs: (compiled.output_names()[self.n_variables..].iter())
                .zip(&y[self.n_variables..])
                .map(|(n, &v)| quantity(n, v, false))
                .collect(),
            residuals: (names.iter().zip(&dxdt))
                .map(|(n, &v)| quantity(n, v, true))
                .collect(),
            variables: (self.model.outputs.iter().zip(&y))
                .map(|(o, &value)| VariableValue {
                    name: o.name.clone(),
                    kind: o.kind,
                    value,
                    unit: unit_text(o.dimension, false),
                })
                .collect(),
        })
    }

    /// The input values at the point's time, in the model's input order.
    pub(crate) fn input_values(
        &self,
        x: &[f64],
        ws: &mut Workspace,
    ) -> Result<Vec<f64>, AnalysisError> {
        let mut y = vec![0.0; self.compiled.output_names().len()];
        self.compiled
            .outputs(self.time, x, &self.p_all, &mut y, ws)?;
        Ok(y.split_off(self.n_variables))
    }
}

/// `Pa`, or `Pa/s` for a rate; empty when unknown.
pub(crate) fn unit_text(dimension: Option<Dimension>, per_second: bool) -> String {
    match (dimension, per_second) {
        (None, _) => String::new(),
        (Some(d), false) => d.to_string(),
        (Some(d), true) if d.is_dimensionless() => "1/s".to_string(),
        (Some(d), true) => format!("{d}/s"),
    }
}

pub(crate) fn unknown<S: AsRef<str>>(what: &'static str, name: &str, known: &[S]) -> AnalysisError {
    let known: Vec<&str> = known.iter().map(AsRef::as_ref).collect();
    AnalysisError::UnknownName {
        what,
        name: name.to_string(),
        known: if known.is_empty() {
            "(none)".to_string()
        } else {
            known.join(", ")
        },
    }
}

fn finite(what: &str, value: f64) -> Result<(), AnalysisError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(AnalysisError::BadValue {
            what: what.to_string(),
            why: format!("{value} is not a finite number"),
        })
    }
}
