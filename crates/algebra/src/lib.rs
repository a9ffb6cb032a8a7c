//! The symbolic compiler of hydrobond: it turns a causal bond graph into the book's equation
//! set, one equation per distinct power variable ([`derive()`]), and that into the reduced state
//! model `dx/dt = f(t, x, u, p)` with its symbolic Jacobian ([`reduce`]).
//! It never edits the [`graph::BondGraph`], never evaluates anything numerically (only its
//! tests do), and never prints: it returns plain data ([`EquationSet`], [`StateModel`]) that
//! serialises with serde and prints itself with `Display`.
//!
//! # Example
//! The inertia load with friction of the book's Fig. 5.10, driven by a force input `Fa`:
//! ```
//! use expr::units::Dimension;
//! use graph::{Bond, BondGraph, Element, ElementKind, Input, Law, Parameter};
//!
//! let mut g = BondGraph::new();
//! let parameter = |name: &str, value| Parameter {
//!     name: name.into(), value, dimension: Dimension::DIMENSIONLESS, unit: String::new(), description: None,
//! };
//! g.add_parameter(parameter("Kf", 1570.0))?;
//! g.add_parameter(parameter("Im", 141.0))?;
//! let fa = g.exprs.parse("step(t, 0, 0, 1000)")?;
//! g.add_input(Input { name: "Fa".into(), value: fa, dimension: Dimension::FORCE, description: None })?;
//! let law = |g: &mut BondGraph, text: &str| g.exprs.parse(text);
//! let (source, friction, mass) = (law(&mut g, "Fa")?, law(&mut g, "Kf*v")?, law(&mut g, "Im")?);
//! let input = g.add_element(Element::new("IN", ElementKind::EffortSource).with_law(Law::Source(source)))?;
//! let j = g.add_element(Element::new("J1", ElementKind::OneJunction))?;
//! let rf = g.add_element(Element::new("Rf", ElementKind::Resistor).with_law(Law::EffortOfFlow(friction)))?;
//! let im = g.add_element(Element::new("Im", ElementKind::Inertia).with_law(Law::Inertance(mass)))?;
//! g.add_bond(input, j, Bond::with_variables("b1", "Fa", "v"))?;
//! g.add_bond(j, rf, Bond::with_variables("b2", "Ff", "v"))?;
//! g.add_bond(j, im, Bond::with_variables("b3", "Fm", "v"))?;
//!
//! let causal = causality::assign(&g);
//! let set = algebra::derive(&g, &causal)?;
//! assert_eq!(set.to_string(), "\
//! source IN:     Fa = Fa(t)
//! Im:            v = 1/Im ∫ Fm dt + v(0)
//! Rf:            Ff = Kf*v
//! 1-junction J1: Fm = Fa - Ff
//!
//! 4 power variables, 4 equations
//! ");
//!
//! let model = algebra::reduce(&set)?;
//! assert_eq!(model.state_names(), ["v"]);
//! assert_eq!(model.pool.display(model.rhs[0]).to_string(), "(Fa - Kf*v)/Im");
//! assert_eq!(model.pool.display(model.jacobian.values[0]).to_string(), "-Kf/Im");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # What goes in, what comes out
//! - [`derive()`] takes a [`graph::BondGraph`] (elements with their laws, bonds with their
//!   variable names, signals, parameters, derived parameters, inputs, initial values) and its
//!   [`causality::CausalGraph`], and gives an [`EquationSet`]: the variables, the equations in
//!   the book's order, the parameters, inputs, derived-parameter prelude and initial values,
//!   in an owned pool.
//! - [`reduce`] takes the [`EquationSet`] and gives a [`StateModel`]: states (with their
//!   initial values as expressions of the parameters, and their dimensions), inputs,
//!   parameters, the prelude in dependency order, every variable as an output, `dx/dt`, the
//!   sparse Jacobian `∂f/∂x`, implicit blocks for nonlinear loops, and the report lines.
//! - [`StateModel::check`] validates a model once (sizes, sparse patterns, names, what each
//!   expression may read) into a [`CheckedStateModel`], the form code generation takes;
//!   [`StateModel::expressions`] and [`StateModel::map_expressions`] are the one walk over
//!   every expression field ([`ExprRole`] says which).
//! - On a checked model, [`hoist_reciprocals`] turns divisions by parameter-only expressions
//!   into multiplications by derived parameters `1/Ca` of the prelude, and
//!   [`implicit_sensitivities`] gives `∂G/∂z`, `∂G/∂x` and `∂f/∂z` over all implicit blocks
//!   for the total Jacobian.
//! - [`linearize()`] derives `A = ∂f/∂x`, `B = ∂f/∂u`, `C = ∂y/∂x` and `D = ∂y/∂u` for named
//!   inputs and outputs as sparse matrices of expressions (inputs are named variables, so
//!   these are symbolic derivatives, never finite differences), with what the total
//!   derivatives through implicit blocks need.
//!
//! # Conventions
//! - **Effort is directed at the causal stroke**: the element at the stroke end receives the
//!   effort and returns the flow.
//! - **Distinct power variables** are found by union–find over the two slots of each bond: a
//!   0-junction merges the efforts of its bonds, a 1-junction their flows. A variable is named
//!   by the user's name (not the default `e_<bond>`/`f_<bond>`), preferring the name on the
//!   bond that sets it; its other names are aliases, and laws may use any of them.
//! - **One equation per power variable**, its object chosen by causality (§5.5.5): sources
//!   `E = law` / `Q = law`; a C in integral causality `E = 1/C ∫Q dt + E(0)` (derivative:
//!   `Q = C·dE/dt`); an I `Q = 1/I ∫E dt + Q(0)` (derivative: `E = I·dQ/dt`); an R
//!   `Q = φ(E)` with the stroke at the R, `E = φ(Q)` otherwise, a law written the other way
//!   being inverted when it is linear in the object and kept implicit otherwise;
//!   a TF (book convention `E2 = K·E1`, `Q1 = K·Q2`, port 1 the bond whose half-arrow points
//!   in) gives `E2 = E1·K`, `Q1 = Q2·K` with the stroke at port 1 and `E1 = E2/K`,
//!   `Q2 = Q1/K` with it at port 2; a GY (`Q2 = K·E1`, `Q1 = K·E2`) gives `Q2 = E1·K`,
//!   `Q1 = E2·K` with both strokes at it and `E1 = Q2/K`, `E2 = Q1/K` with none; a 0-junction
//!   gives the flow of the bond stroked at it, a 1-junction the effort of the bond not stroked
//!   at it, from Σ in = Σ out (in: the half-arrow points at the junction).
//! - **The book's order**: sources, I, C, R, TF/GY (effort then flow), junctions, each group in
//!   element order; then auxiliary integrals (positions read by signals or requested in
//!   [`DeriveConfig`]). Derived parameters (`Ca = V0/B`) stay a separate prelude.
//!
//! # State variables
//! Pressure on a C, velocity on an I (the integrator outputs the book uses; a chamber whose
//! capacitance moves with the piston is `dP/dt = ΔQ/C(x)`); generalised displacement and
//! momentum states only for `E = φ(q)` and `Q = φ(p)` laws. See [`StateKind`].
//!
//! # Algebraic loops and derivative causality
//! [`reduce`] sorts the algebraic equations into execution order (Tarjan's strongly connected
//! components). A loop is torn to a few unknowns; linear in them, it is solved symbolically
//! (Gaussian elimination over expressions); nonlinear, it stays an [`ImplicitBlock`]
//! `g(z, x, u, p) = 0` with `∂g/∂z` for a Newton solve in the compiled RHS. A C or I in
//! derivative causality is eliminated: its state-determining variable is an algebraic function
//! of the states, so its equation brings `d(state)/dt` into the right-hand sides, and that
//! system, linear in them, is solved symbolically; [`StateModel::eliminations`] states the
//! effective inertia or capacitance (`I1 + I2/K^2` for two masses through a TF of modulus K).
//!
//! # Cost
//! Linear-ish in the model size: every pass walks the hash-consed DAG bottom-up with one memo
//! entry per node, substitution never expands shared subexpressions, and the Jacobian is sparse.
//! `cargo bench --bench derive` times `derive` and `reduce` on hydraulic lines of 10² to 10⁵
//! segments.
//!
//! # Crate features
//! None.

#![deny(missing_docs)]

mod check;
mod derivative;
mod derive;
mod dimensions;
mod document;
mod elements;
mod equations;
mod error;
mod events;
mod hoist;
mod initial;
mod jacobian;
mod latex;
mod linearize;
mod loops;
mod print;
mod reduce;
mod sensitivity;
mod sort;
mod state_model;
mod strokes;
mod symbolic;
mod variables;
mod visit;

pub use check::CheckedStateModel;
pub use derive::{DeriveConfig, PositionRequest, derive, derive_with};
pub use document::{
    ImplicitBlockEntry, JacobianEntry, NamedExpression, OutputEntry, ParameterEntry, StateEntry,
    StateModelDocument, SwitchEntry,
};
pub use equations::{
    CountCheck, Definition, Equation, EquationKind, EquationSet, Form, ParameterValue,
};
pub use error::AlgebraError;
pub use hoist::hoist_reciprocals;
pub use linearize::{ImplicitLinearization, Linearization, linearize};
pub use reduce::{reduce, reduce_with};
pub use sensitivity::{ImplicitSensitivities, implicit_sensitivities};
pub use state_model::{
    ImplicitBlock, Output, ReduceConfig, SparseMatrix, State, StateKind, StateModel,
    SwitchingFunction,
};
pub use variables::{Variable, VariableId, VariableKind};
pub use visit::{ExprRole, MatrixRole};

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod fixtures;
