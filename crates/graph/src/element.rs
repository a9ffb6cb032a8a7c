//! Elements of a power bond graph: the book's symbols (Figs. 5.1 and 5.9) and their laws.

use expr::ExprId;
use serde::{Deserialize, Serialize};
use std::fmt;

/// What an element is, in the book's vocabulary.
///
/// A modulated form (MSe, MSf, MR, MC, MI, MTF, MGY) is the same kind with
/// [`Element::modulated`] set: its law reads one or more signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum ElementKind {
    /// `Se` (the book's SE, SP, ST): imposes an effort, independent of the system.
    EffortSource,
    /// `Sf` (the book's SQ, Sω): imposes a flow, independent of the system.
    FlowSource,
    /// `R`: an algebraic relation between effort and flow that dissipates power.
    Resistor,
    /// `C`: net flow in raises the effort (oil volumes, springs, accumulators).
    Capacitor,
    /// `I`: flow depends on the time integral of effort (masses, rotating inertias).
    Inertia,
    /// `TF`: ideal power-conserving transformer, book convention `E2 = K·E1`, `Q1 = K·Q2`.
    Transformer,
    /// `GY`: ideal gyrator, book convention `Q2 = K·E1`, `Q1 = K·E2`.
    Gyrator,
    /// `0`: common effort, flows sum to zero (signs from the half-arrows).
    ZeroJunction,
    /// `1`: common flow, efforts sum to zero (signs from the half-arrows).
    OneJunction,
}

/// How many power bonds an element kind takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum PortCount {
    /// Exactly this many bonds.
    Exactly(usize),
    /// At least this many bonds.
    AtLeast(usize),
}

impl PortCount {
    /// Whether `n` bonds satisfy this count.
    pub fn admits(self, n: usize) -> bool {
        match self {
            PortCount::Exactly(k) => n == k,
            PortCount::AtLeast(k) => n >= k,
        }
    }
}

impl fmt::Display for PortCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PortCount::Exactly(1) => write!(f, "exactly 1 bond"),
            PortCount::Exactly(k) => write!(f, "exactly {k} bonds"),
            PortCount::AtLeast(k) => write!(f, "at least {k} bonds"),
        }
    }
}

impl ElementKind {
    /// Every kind, in the book's order (sources, R, C, I, TF, GY, junctions).
    pub const ALL: [ElementKind; 9] = [
        ElementKind::EffortSource,
        ElementKind::FlowSource,
        ElementKind::Resistor,
        ElementKind::Capacitor,
        ElementKind::Inertia,
        ElementKind::Transformer,
        ElementKind::Gyrator,
        ElementKind::ZeroJunction,
        ElementKind::OneJunction,
    ];

    /// The bond-graph symbol, with the `M` prefix when modulated (`Se`, `MSe`, `MTF`, `0`).
    pub fn symbol(self, modulated: bool) -> &'static str {
        use ElementKind::*;
        match (self, modulated) {
            (EffortSource, false) => "Se",
            (EffortSource, true) => "MSe",
            (FlowSource, false) => "Sf",
            (FlowSource, true) => "MSf",
            (Resistor, false) => "R",
            (Resistor, true) => "MR",
            (Capacitor, false) => "C",
            (Capacitor, true) => "MC",
            (Inertia, false) => "I",
            (Inertia, true) => "MI",
            (Transformer, false) => "TF",
            (Transformer, true) => "MTF",
            (Gyrator, false) => "GY",
            (Gyrator, true) => "MGY",
            (ZeroJunction, _) => "0",
            (OneJunction, _) => "1",
        }
    }

    /// Parse a symbol: `Se SE SP ST MSe Sf SQ Sw MSf R MR C MC I MI TF MTF GY MGY 0 1`.
    ///
    /// Returns the kind and whether the symbol names the modulated form. The book's
    /// domain names (SP a pressure source, SQ a flowrate source, Sw a speed source) are accepted.
    pub fn from_symbol(symbol: &str) -> Option<(ElementKind, bool)> {
        use ElementKind::*;
        Some(match symbol {
            "Se" | "SE" | "SP" | "ST" | "SF" => (EffortSource, false),
            "MSe" | "MSE" => (EffortSource, true),
            "Sf" | "SQ" | "Sw" | "Sv" => (FlowSource, false),
            "MSf" | "MSQ" => (FlowSource, true),
            "R" => (Resistor, false),
            "MR" => (Resistor, true),
            "C" => (Capacitor, false),
            "MC" => (Capacitor, true),
            "I" => (Inertia, false),
            "MI" => (Inertia, true),
            "TF" => (Transformer, false),
            "MTF" => (Transformer, true),
            "GY" => (Gyrator, false),
            "MGY" => (Gyrator, true),
            "0" => (ZeroJunction, false),
            "1" => (OneJunction, false),
            _ => return None,
        })
    }

    /// The symbols [`ElementKind::from_symbol`] accepts, for error messages.
    pub const SYMBOLS: &'static str =
        "Se (SE, SP), MSe, Sf (SQ, Sw), MSf, R, MR, C, MC, I, MI, TF, MTF, GY, MGY, 0, 1";

    /// How many power bonds the kind takes.
    pub fn ports(self) -> PortCount {
        use ElementKind::*;
        match self {
            EffortSource | FlowSource | Resistor | Capacitor | Inertia => PortCount::Exactly(1),
            Transformer | Gyrator => PortCount::Exactly(2),
            ZeroJunction | OneJunction => PortCount::AtLeast(2),
        }
    }

    /// Whether a signal (activated bond) may modulate this kind. Junctions cannot be modulated.
    pub fn can_be_modulated(self) -> bool {
        !self.is_junction()
    }

    /// 0- or 1-junction.
    pub fn is_junction(self) -> bool {
        matches!(self, ElementKind::ZeroJunction | ElementKind::OneJunction)
    }

    /// Se or Sf.
    pub fn is_source(self) -> bool {
        matches!(self, ElementKind::EffortSource | ElementKind::FlowSource)
    }

    /// C or I: the energy-storing elements that carry states.
    pub fn is_storage(self) -> bool {
        matches!(self, ElementKind::Capacitor | ElementKind::Inertia)
    }

    /// TF or GY: the two-port power-conserving elements.
    pub fn is_two_port(self) -> bool {
        matches!(self, ElementKind::Transformer | ElementKind::Gyrator)
    }
}

/// For an R element: the causal form the designer prefers, where the physics has one
/// (book §5.4.3: a valve orifice is `Q = R(ΔP)`, induction-motor slip is `T = R(Δω)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RPreference {
    /// `flow = f(effort)`: the causal stroke at the R end (effort is the cause).
    Conductance,
    /// `effort = f(flow)`: the causal stroke at the junction end (flow is the cause).
    Resistance,
}

/// A constitutive law, stored as expressions in the graph's [`expr::ExprPool`].
///
/// The expressions name the element's own effort and flow by the variable names of its
/// bond, parameters and inputs by their names, and signals by the signal's name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Law {
    /// Se or Sf: the imposed effort or flow, possibly a function of time `t`.
    Source(ExprId),
    /// R: `flow = φ(effort)`, the conductance form.
    FlowOfEffort(ExprId),
    /// R: `effort = φ(flow)`, the resistance form.
    EffortOfFlow(ExprId),
    /// C: a capacitance `C` (possibly modulated), `dE/dt = Q/C`; for a chamber `C = V(x)/B`.
    Capacitance(ExprId),
    /// C: a nonlinear spring law `E = φ(q)`, `q = ∫Q dt` named by the law's `q`.
    EffortOfDisplacement(ExprId),
    /// I: an inertance `I` (possibly modulated), `dQ/dt = E/I`.
    Inertance(ExprId),
    /// I: a nonlinear law `Q = φ(p)`, `p = ∫E dt` named by the law's `p`.
    FlowOfMomentum(ExprId),
    /// TF or GY: the modulus K in the book's convention.
    Modulus(ExprId),
}

impl Law {
    /// The expression behind the law.
    pub fn expr(self) -> ExprId {
        match self {
            Law::Source(e)
            | Law::FlowOfEffort(e)
            | Law::EffortOfFlow(e)
            | Law::Capacitance(e)
            | Law::EffortOfDisplacement(e)
            | Law::Inertance(e)
            | Law::FlowOfMomentum(e)
            | Law::Modulus(e) => e,
        }
    }

    /// A short name of the law's form, for messages (`"capacitance"`, `"flow = φ(effort)"`).
    pub fn form(self) -> &'static str {
        match self {
            Law::Source(_) => "source value",
            Law::FlowOfEffort(_) => "flow = φ(effort)",
            Law::EffortOfFlow(_) => "effort = φ(flow)",
            Law::Capacitance(_) => "capacitance",
            Law::EffortOfDisplacement(_) => "effort = φ(displacement)",
            Law::Inertance(_) => "inertance",
            Law::FlowOfMomentum(_) => "flow = φ(momentum)",
            Law::Modulus(_) => "modulus",
        }
    }

    /// Whether this form of law belongs on an element of `kind`.
    pub fn fits(self, kind: ElementKind) -> bool {
        use ElementKind::*;
        match self {
            Law::Source(_) => kind.is_source(),
            Law::FlowOfEffort(_) | Law::EffortOfFlow(_) => kind == Resistor,
            Law::Capacitance(_) | Law::EffortOfDisplacement(_) => kind == Capacitor,
            Law::Inertance(_) | Law::FlowOfMomentum(_) => kind == Inertia,
            Law::Modulus(_) => kind.is_two_port(),
        }
    }
}

/// One element (a node of the bond graph).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Element {
    /// Unique name, as the book labels it (`Rv`, `Ca`, `Im`).
    pub name: String,
    /// What it is.
    pub kind: ElementKind,
    /// Whether its law reads signals (MTF, MGY, `Rv(Xv)`…).
    pub modulated: bool,
    /// Its constitutive law, when known. Causality needs none; equations do.
    pub law: Option<Law>,
    /// For R elements: the preferred causal form, if the physics has one.
    pub preference: Option<RPreference>,
    /// A free description, printed in reports.
    pub description: Option<String>,
}

impl Element {
    /// A plain element of `kind` with no law yet.
    pub fn new(name: impl Into<String>, kind: ElementKind) -> Self {
        Element {
            name: name.into(),
            kind,
            modulated: false,
            law: None,
            preference: None,
            description: None,
        }
    }

    /// The same element with `law`.
    pub fn with_law(mut self, law: Law) -> Self {
        self.law = Some(law);
        self
    }

    /// The same element marked as modulated.
    pub fn modulated(mut self) -> Self {
        self.modulated = true;
        self
    }

    /// The same element with a preferred R form.
    pub fn prefers(mut self, preference: RPreference) -> Self {
        self.preference = Some(preference);
        self
    }

    /// The symbol shown in drawings and reports (`MTF`, `R`, `0`).
    pub fn symbol(&self) -> &'static str {
        self.kind.symbol(self.modulated)
    }
}
