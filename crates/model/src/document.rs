//! The parsed model document: plain data, exactly what the file says, serialisable to JSON.
//!
//! Nothing here is resolved or converted: names are strings, numbers keep the unit they were
//! written in, laws are expression text. [`Model::to_bond_graph`] does the resolving.

use crate::span::{Source, Span};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A model file, parsed: title, parameters, inputs, tables, elements, bonds, signals and the
/// initial values of states.
///
/// Serialises to the JSON form of the format (see `docs/model-format.md`); spans and the
/// source are skipped, and equality ignores them, so
/// `Model::from_json(&model.to_json())` equals `model`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// The model's title (`title …`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// Component definitions (`component NAME … end`), in file order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub components: Vec<ComponentDecl>,
    /// Parameters with a value (`param SP = 14 MPa`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<ParamDecl>,
    /// Derived parameters, in order (`param Ca = V0/B`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub derived: Vec<DerivedDecl>,
    /// Inputs: functions of time (`input Xv = ramp(…)`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<InputDecl>,
    /// Tables laws may call (`table Cd = […]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tables: Vec<TableDecl>,
    /// Elements, in declaration order (inline junctions `1:J1` where first used).
    #[serde(default)]
    pub elements: Vec<ElementDecl>,
    /// Power bonds, one per link of each `bond` chain, in file order.
    #[serde(default)]
    pub bonds: Vec<BondDecl>,
    /// Signal (activated) bonds, one per target.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub signals: Vec<SignalDecl>,
    /// Initial values of states, in file order (`init Pa = Ps/2`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inits: Vec<InitDecl>,
    /// Component instances (`use ReliefValve AS RV1 (Pset = 20 MPa)`), in file order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub uses: Vec<UseDecl>,
    /// Where the model came from (never serialised).
    #[serde(skip)]
    pub source: Source,
}

/// A number with the unit it was written in: `14 MPa`, `2.2e-5 m^3/s/Pa^0.5`, `0.5`.
///
/// Serialised as the string `"14 MPa"`, exactly as in a model file.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    /// The number as written (not converted to SI).
    pub value: f64,
    /// The unit text as written; empty for a plain number.
    pub unit: String,
    /// The number and unit in the source.
    pub span: Span,
    /// The unit alone in the source.
    pub unit_span: Span,
}

impl Quantity {
    /// `value` in `unit`, with no location.
    pub fn new(value: f64, unit: impl Into<String>) -> Quantity {
        Quantity {
            value,
            unit: unit.into(),
            span: Span::NONE,
            unit_span: Span::NONE,
        }
    }

    /// Parse quantity text: a number, then optionally whitespace and a unit.
    pub fn parse(text: &str) -> Result<Quantity, String> {
        let mut cursor = crate::lexer::Cursor::new(text, 0, text.len());
        cursor.skip_ws();
        let quantity = cursor.quantity().ok_or_else(|| {
            format!("expected a number with an optional unit, such as `14 MPa`, found `{text}`")
        })?;
        cursor.skip_ws();
        if !cursor.at_end() {
            return Err(format!(
                "unexpected `{}` after the quantity `{}`",
                cursor.rest().0,
                quantity
            ));
        }
        Ok(quantity.without_spans())
    }

    fn without_spans(mut self) -> Quantity {
        self.span = Span::NONE;
        self.unit_span = Span::NONE;
        self
    }
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let magnitude = self.value.abs();
        if magnitude != 0.0 && !(1e-3..1e6).contains(&magnitude) {
            write!(f, "{:e}", self.value)?;
        } else {
            write!(f, "{}", self.value)?;
        }
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        Ok(())
    }
}

impl Serialize for Quantity {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Quantity {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        Quantity::parse(&text).map_err(serde::de::Error::custom)
    }
}

/// `param NAME = QUANTITY`: a named parameter and its default value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamDecl {
    /// The name laws use.
    pub name: String,
    /// The default value (sweeps override it at run time).
    pub value: Quantity,
    /// The trailing comment of the line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
}

/// `param NAME = EXPR`: a parameter computed from other parameters (`Ca = V0/B`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DerivedDecl {
    /// The name laws use.
    pub name: String,
    /// The defining expression, over parameters and earlier derived parameters (SI numbers).
    pub expr: String,
    /// The trailing comment of the line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
    /// The expression text in the source.
    #[serde(skip)]
    pub expr_span: Span,
}

/// `init NAME = VALUE`: the initial value of a state (`init Pa = 7 MPa`, `init Pa = Ps/2`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitDecl {
    /// The state's name: a C's effort, an I's flow, the `q_<C>`/`p_<I>` of a nonlinear C or I,
    /// or a displacement or momentum signal.
    pub name: String,
    /// The value: a quantity or an expression of parameters.
    pub value: InitValue,
    /// The trailing comment of the line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
    /// The value (quantity or expression text) in the source; expression error offsets are
    /// relative to it.
    #[serde(skip)]
    pub value_span: Span,
}

/// The value of an `init` or of a `use` argument, read like the value of a `param`: a quantity when the text is a
/// number with an optional unit (`7 MPa`, `0`), an expression of parameters and derived
/// parameters otherwise (`Ps/2`, numbers in it plain SI).
///
/// Serialised as the text after `=` (`"7 MPa"`, `"Ps/2"`), read back by the same rule.
#[derive(Debug, Clone, PartialEq)]
pub enum InitValue {
    /// A number with the unit it was written in; a plain number is in SI units of the state.
    Quantity(Quantity),
    /// Expression text over parameters, derived parameters and numbers (SI).
    Expression(String),
}

impl InitValue {
    /// Read value text: a quantity if it is one (see [`Quantity::parse`]), else expression text.
    pub fn parse(text: &str) -> InitValue {
        match Quantity::parse(text) {
            Ok(q) => InitValue::Quantity(q),
            Err(_) => InitValue::Expression(text.trim().to_string()),
        }
    }
}

impl fmt::Display for InitValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InitValue::Quantity(q) => write!(f, "{q}"),
            InitValue::Expression(text) => f.write_str(text),
        }
    }
}

impl Serialize for InitValue {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for InitValue {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Ok(InitValue::parse(&String::deserialize(deserializer)?))
    }
}

/// `input NAME = FUNCTION(…)`: a named function of time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputDecl {
    /// The name laws use.
    pub name: String,
    /// The function of time.
    pub function: InputFunction,
    /// The trailing comment of the line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
    /// The function name (`ramp`) in the source.
    #[serde(skip)]
    pub function_span: Span,
}

/// The function of time behind an input. Omitted arguments take the defaults shown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum InputFunction {
    /// `step(at: 0 s, from: 0, to: …)`: `from` before `at`, `to` from `at` on.
    Step {
        /// When it steps (default 0 s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<Quantity>,
        /// The value before (default 0 in the unit of `to`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        from: Option<Quantity>,
        /// The value after.
        to: Quantity,
    },
    /// `ramp(at: 0 s, over: …, from: 0, to: …)`: `from` before `at`, linear to `to` at
    /// `at + over`, then `to`.
    Ramp {
        /// When it starts (default 0 s).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        at: Option<Quantity>,
        /// How long it takes.
        over: Quantity,
        /// The starting value (default 0 in the unit of `to`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        from: Option<Quantity>,
        /// The final value.
        to: Quantity,
    },
    /// `sine(amplitude: …, frequency: …, phase: 0 rad, offset: 0)`:
    /// `offset + amplitude·sin(2π·frequency·t + phase)`.
    Sine {
        /// The amplitude.
        amplitude: Quantity,
        /// The frequency in cycles per time (`Hz`).
        frequency: Quantity,
        /// The phase at `t = 0` (default 0 rad).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        phase: Option<Quantity>,
        /// The mean value (default 0 in the unit of `amplitude`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        offset: Option<Quantity>,
    },
    /// `table [t1: y1, t2: y2, …]`: linear interpolation in time, held at the ends.
    Table(Vec<Point>),
}

/// One point `x: y` of a table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point(pub Quantity, pub Quantity);

/// `table NAME = [x1: y1, …]`: a function of one argument laws call as `NAME(x)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableDecl {
    /// The name laws call.
    pub name: String,
    /// The points, x strictly increasing.
    pub points: Vec<Point>,
    /// The trailing comment of the line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
}

/// `KIND NAME [prefers …] [LAW]`: one element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementDecl {
    /// The bond-graph symbol as written (`R`, `MTF`, `SP`, `0`); see
    /// [`graph::ElementKind::from_symbol`].
    pub kind: String,
    /// The element's unique name.
    pub name: String,
    /// The preferred causal form of an R, where the physics has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prefers: Option<Preference>,
    /// The constitutive law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<LawDecl>,
    /// The trailing comment of the line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The kind symbol in the source.
    #[serde(skip)]
    pub kind_span: Span,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
    /// The `prefers …` clause in the source.
    #[serde(skip)]
    pub prefers_span: Span,
}

/// The preferred causal form of an R element (book §5.4.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preference {
    /// `prefers conductance`: flow = φ(effort), the stroke at the R (a valve orifice).
    Conductance,
    /// `prefers resistance`: effort = φ(flow), the stroke at the junction (motor slip).
    Resistance,
}

impl Preference {
    /// The word used in model files.
    pub fn word(self) -> &'static str {
        match self {
            Preference::Conductance => "conductance",
            Preference::Resistance => "resistance",
        }
    }
}

/// `OBJECT = EXPR`: a law, its object (left-hand side) naming its form.
///
/// Objects: `effort`/`flow` (or the bond's variable names) for sources; the bond's effort or
/// flow name (or `e`/`f`) for R; `C` or the effort name for C; `I` or the flow name for I;
/// `modulus` for TF, GY, MTF and MGY.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LawDecl {
    /// The left-hand side.
    pub object: String,
    /// The right-hand side, expression text (SI numbers).
    pub expr: String,
    /// The object in the source.
    #[serde(skip)]
    pub object_span: Span,
    /// The expression text in the source; expression error offsets are relative to it.
    #[serde(skip)]
    pub expr_span: Span,
}

/// One power bond, from → to in the power direction (the half-arrow at `to`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BondDecl {
    /// The bond's name; `b<n>` (n = 1-based position among all bonds) when omitted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The element power leaves.
    pub from: String,
    /// The element power enters.
    pub to: String,
    /// The effort variable's name, if given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<String>,
    /// The flow variable's name, if given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flow: Option<String>,
    /// The `from` name in the source.
    #[serde(skip)]
    pub from_span: Span,
    /// The `to` name in the source.
    #[serde(skip)]
    pub to_span: Span,
    /// The bond name in the source (or the link, when unnamed).
    #[serde(skip)]
    pub name_span: Span,
    /// The effort name in the source.
    #[serde(skip)]
    pub effort_span: Span,
    /// The flow name in the source.
    #[serde(skip)]
    pub flow_span: Span,
}

/// `signal NAME = VARIABLE of SOURCE -> TARGET`: one variable carried, without power, into a
/// modulated element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalDecl {
    /// The name the target's law uses.
    pub name: String,
    /// Where the variable comes from.
    pub of: SignalOf,
    /// The modulated element.
    pub to: String,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
    /// The source bond or junction name in the source.
    #[serde(skip)]
    pub of_span: Span,
    /// The target name in the source.
    #[serde(skip)]
    pub to_span: Span,
}

/// The variable a signal carries, named by a bond or a junction.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SignalOf {
    /// `effort of b4`, or `effort of J0` for a 0-junction's common effort.
    Effort(String),
    /// `flow of b4`, or `flow of J1` for a 1-junction's common flow.
    Flow(String),
    /// `displacement of b8`: the time integral of the bond's flow (a piston position).
    Displacement(String),
    /// `momentum of b8`: the time integral of the bond's effort.
    Momentum(String),
}

impl SignalOf {
    /// The bond or junction named.
    pub fn name(&self) -> &str {
        match self {
            SignalOf::Effort(n)
            | SignalOf::Flow(n)
            | SignalOf::Displacement(n)
            | SignalOf::Momentum(n) => n,
        }
    }

    /// The variable's word in model files.
    pub fn word(&self) -> &'static str {
        match self {
            SignalOf::Effort(_) => "effort",
            SignalOf::Flow(_) => "flow",
            SignalOf::Displacement(_) => "displacement",
            SignalOf::Momentum(_) => "momentum",
        }
    }
}

/// `component NAME … end`: a reusable sub-model with typed ports and parameters (book Ch. 7,
/// composing a circuit "the way the hardware is assembled").
///
/// Its body is ordinary elements, bonds, signals, `init`s and further `use`s; its `param`s are
/// its parameters, with their defaults; an instance (`use`) overrides them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentDecl {
    /// The component's name, as `use` writes it.
    pub name: String,
    /// The comment on the `component` line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Its ports, in order.
    #[serde(default)]
    pub ports: Vec<PortDecl>,
    /// Its parameters and their defaults.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub params: Vec<ParamDecl>,
    /// Its derived parameters, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub derived: Vec<DerivedDecl>,
    /// Its elements (inline junctions where first used).
    #[serde(default)]
    pub elements: Vec<ElementDecl>,
    /// Its power bonds, one per link.
    #[serde(default)]
    pub bonds: Vec<BondDecl>,
    /// Its signals, one per target.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub signals: Vec<SignalDecl>,
    /// Initial values of its states.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inits: Vec<InitDecl>,
    /// The instances of other components it is built from.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub uses: Vec<UseDecl>,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
}

/// `port NAME: DOMAIN at ELEMENT [effort / flow] [requires effort|flow]`: where a component
/// is bonded from outside.
///
/// A port takes exactly one bond from outside, which the flattening bonds to `at`, an element
/// of the component (usually a junction).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PortDecl {
    /// The port's name; outside, `INST.NAME`.
    pub name: String,
    /// The energy domain of the bond it takes.
    pub domain: Domain,
    /// The element of the component the outside bond is bonded to (for a signal port, the
    /// modulated element the signal enters).
    pub at: String,
    /// The port bond's effort name inside the component, if given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effort: Option<String>,
    /// The port bond's flow name inside the component, if given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flow: Option<String>,
    /// The causality the component needs at this port, checked after SCAP.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub requires: Option<Requirement>,
    /// The comment on the line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
    /// The `at` element in the source.
    #[serde(skip)]
    pub at_span: Span,
    /// The effort name in the source.
    #[serde(skip)]
    pub effort_span: Span,
    /// The flow name in the source.
    #[serde(skip)]
    pub flow_span: Span,
}

/// The energy domain of a port (book Table 5.1): what its bond's effort and flow are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Domain {
    /// Pressure and volumetric flowrate (Pa, m³/s).
    Hydraulic,
    /// Force and velocity (N, m/s): `mechanical` in model text.
    Mechanical,
    /// Torque and angular velocity (N·m, rad/s).
    Rotational,
    /// Voltage and current (V, A).
    Electrical,
    /// A signal: one variable, no power, into a modulated element.
    Signal,
}

impl Domain {
    /// Every domain, in the order the format lists them.
    pub const ALL: [Domain; 5] = [
        Domain::Hydraulic,
        Domain::Mechanical,
        Domain::Rotational,
        Domain::Electrical,
        Domain::Signal,
    ];

    /// The word used in model files.
    pub fn word(self) -> &'static str {
        match self {
            Domain::Hydraulic => "hydraulic",
            Domain::Mechanical => "mechanical",
            Domain::Rotational => "rotational",
            Domain::Electrical => "electrical",
            Domain::Signal => "signal",
        }
    }

    /// What the word means, for messages (`mechanical (translational: force and velocity)`).
    pub fn describe(self) -> &'static str {
        match self {
            Domain::Hydraulic => "hydraulic (pressure and flowrate)",
            Domain::Mechanical => "mechanical translational (force and velocity)",
            Domain::Rotational => "mechanical rotational (torque and angular velocity)",
            Domain::Electrical => "electrical (voltage and current)",
            Domain::Signal => "a signal (no power)",
        }
    }
}

/// The causality a component needs at a port (seed-components.md §4.3: an induction motor's
/// shaft needs its speed returned).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Requirement {
    /// `requires effort`: what is connected sets the effort; the component returns the flow.
    Effort,
    /// `requires flow`: what is connected sets the flow; the component returns the effort.
    Flow,
}

impl Requirement {
    /// The word used in model files.
    pub fn word(self) -> &'static str {
        match self {
            Requirement::Effort => "effort",
            Requirement::Flow => "flow",
        }
    }
}

/// `use COMPONENT AS INST (param = value, …)`: one instance of a component.
///
/// Its names are the component's with the prefix `INST.` (`RV1.Rr`, `RV1.Qr`); outside it is
/// bonded to `INST.port`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UseDecl {
    /// The component used.
    pub component: String,
    /// The instance's name, the prefix of its names.
    pub name: String,
    /// Parameter values, overriding the component's defaults.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub args: Vec<UseArg>,
    /// The comment on the line, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The component name in the source.
    #[serde(skip)]
    pub component_span: Span,
    /// The instance name in the source.
    #[serde(skip)]
    pub name_span: Span,
}

/// `param = value` in a `use`: a quantity (a parameter of the instance, overridable with
/// `--param INST.param=…`) or an expression of the enclosing model's parameters (a derived
/// parameter of the instance).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UseArg {
    /// The component's parameter.
    pub name: String,
    /// Its value in this instance.
    pub value: InitValue,
    /// The name in the source.
    #[serde(skip)]
    pub name_span: Span,
    /// The value in the source; expression error offsets are relative to it.
    #[serde(skip)]
    pub value_span: Span,
}

impl Model {
    /// The model as pretty-printed JSON (the format's exact JSON equivalent).
    pub fn to_json(&self) -> String {
        // Serialising plain data with string keys cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default() + "\n"
    }

    /// The `init` statement of `name`, if the model has one (the first, if it has several).
    ///
    /// Problems with an initial value that only the equations can tell (not a state, the wrong
    /// dimension; see `algebra::reduce`) are reported at its spans with
    /// [`Diagnostic::new`](crate::Diagnostic::new) and the model's [`source`](Model::source).
    pub fn init(&self, name: &str) -> Option<&InitDecl> {
        self.inits.iter().find(|i| i.name == name)
    }

    /// Read a model from its JSON form; `path` names it in diagnostics.
    pub fn from_json(path: &str, text: &str) -> Result<Model, crate::Diagnostics> {
        let source = Source {
            path: path.to_string(),
            text: Some(text.to_string()),
            scopes: Vec::new(),
        };
        match serde_json::from_str::<Model>(text) {
            Ok(mut model) => {
                model.source = Source {
                    path: path.to_string(),
                    text: None,
                    scopes: Vec::new(),
                };
                Ok(model)
            }
            Err(e) => Err(crate::Diagnostics(vec![json_diagnostic(&source, text, &e)])),
        }
    }
}

fn json_diagnostic(source: &Source, text: &str, e: &serde_json::Error) -> crate::Diagnostic {
    // serde_json reports 1-based lines and columns (column 0 at the very start); find the byte.
    let offset = text
        .split_inclusive('\n')
        .take(e.line().saturating_sub(1))
        .map(str::len)
        .sum::<usize>()
        + e.column().saturating_sub(1);
    let message = e.to_string();
    // Drop serde_json's own " at line L column C" suffix: the position is shown already.
    let message = match message.rfind(" at line ") {
        Some(i) => message[..i].to_string(),
        None => message,
    };
    crate::Diagnostic::new(source, Span::new(offset, offset + 1), message)
        .with_help("the JSON form is described in docs/model-format.md")
}
