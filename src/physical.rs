//! Physical sanity of a model's values: every capacitance and inertance that the parameters
//! alone fix is finite and positive, and so is every parameter that is a volume or an area.
//!
//! The check runs on the bond graph with one set of parameter values: the model's defaults
//! (when a model is derived, [`crate::derive_source`], so `check`, `equations` and every run
//! refuse a negative `C`, reported at the element's line), and each run's overrides (the CLI's
//! `--param`, a sweep's points), because `--param B=-1380 MPa` makes the `C = V/B` of a model
//! whose defaults are sound negative. It belongs here rather than in `design`: design starts
//! from a state model, which no longer knows which expression was an element's capacitance.
//! A bulk modulus has no rule of its own: it reaches the model through a capacitance
//! (`C = V/B`), where `B = 0` gives an infinite and `B < 0` a negative `C`.
//! A modulated C or I (`C = V(x)/B`) reads the states and is not checked: its value is known
//! only during the run.

use graph::{BondGraph, ElementKind, Law};
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// A value no physical system has.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PhysicalError {
    /// A C's capacitance or an I's inertance is zero, negative, infinite or NaN.
    #[error(
        "{kind} element `{element}`: its {form} `{law}` is {value:e}{reads}; a {form} must be positive and finite{help}"
    )]
    Storage {
        /// `C` or `I`.
        kind: &'static str,
        /// The element's name.
        element: String,
        /// `capacitance` or `inertance`.
        form: &'static str,
        /// The law's expression, printed.
        law: String,
        /// Its value, in SI units.
        value: f64,
        /// `" with B = -1.38e9, Vb = 4.52e-3"`: the parameters it reads and their SI values.
        reads: String,
        /// What to change.
        help: String,
    },
    /// A parameter that is a volume or an area is zero, negative, infinite or NaN.
    #[error("parameter `{name}` = {value:e} {unit} is {what}; it must be positive and finite")]
    Parameter {
        /// The parameter's name.
        name: String,
        /// Its value, in SI units.
        value: f64,
        /// Its SI unit.
        unit: &'static str,
        /// `a volume` or `an area`.
        what: &'static str,
    },
}

impl PhysicalError {
    /// The element or parameter at fault.
    pub fn subject(&self) -> &str {
        match self {
            PhysicalError::Storage { element, .. } => element,
            PhysicalError::Parameter { name, .. } => name,
        }
    }
}

/// Check `graph`'s values with `overrides` (parameter name → SI value) in place of the
/// defaults; every fault is listed, in element then parameter order.
///
/// Overrides that name no parameter are ignored here (the run reports them).
pub fn check_physical(
    graph: &BondGraph,
    overrides: &BTreeMap<String, f64>,
) -> Result<(), Vec<PhysicalError>> {
    let values = parameter_values(graph, overrides);
    let mut faults = Vec::new();
    for (_, element) in graph.elements() {
        let (kind, form, law) = match (element.kind, element.law) {
            (ElementKind::Capacitor, Some(Law::Capacitance(e))) => ("C", "capacitance", e),
            (ElementKind::Inertia, Some(Law::Inertance(e))) => ("I", "inertance", e),
            _ => continue,
        };
        // Reads a state or a signal (modulated): known only during the run.
        let Ok(value) = graph.exprs.eval_map(law, &values) else {
            continue;
        };
        if value.is_finite() && value > 0.0 {
            continue;
        }
        let read = parameters_read(graph, law);
        let mut reads = String::new();
        for (i, name) in read.iter().enumerate() {
            let v = values.get(name).copied().unwrap_or(f64::NAN);
            let _ = write!(
                reads,
                "{} {name} = {v:e}",
                if i == 0 { " with" } else { "," }
            );
        }
        let help = if read.is_empty() {
            String::new()
        } else {
            let names: Vec<&str> = read.iter().map(String::as_str).collect();
            format!(" (check {})", names.join(", "))
        };
        faults.push(PhysicalError::Storage {
            kind,
            element: element.name.clone(),
            form,
            law: graph.exprs.display(law).to_string(),
            value,
            reads,
            help,
        });
    }
    for (name, parameter) in graph.parameters() {
        let (what, unit) = match parameter.dimension {
            d if d == expr::units::Dimension::VOLUME => ("a volume", "m³"),
            d if d == expr::units::Dimension::AREA => ("an area", "m²"),
            _ => continue,
        };
        let value = values.get(name).copied().unwrap_or(parameter.value);
        if !(value.is_finite() && value > 0.0) {
            faults.push(PhysicalError::Parameter {
                name: name.clone(),
                value,
                unit,
                what,
            });
        }
    }
    if faults.is_empty() {
        Ok(())
    } else {
        Err(faults)
    }
}

/// The parameters [`check_physical`] can find fault with: those behind a capacitance or an
/// inertance, and the volumes and areas. A run that overrides none of them needs no check.
pub fn physical_parameters(graph: &BondGraph) -> std::collections::BTreeSet<String> {
    let mut names = std::collections::BTreeSet::new();
    for (_, element) in graph.elements() {
        if let Some(Law::Capacitance(law) | Law::Inertance(law)) = element.law {
            names.extend(parameters_read(graph, law));
        }
    }
    let shapes = [expr::units::Dimension::VOLUME, expr::units::Dimension::AREA];
    names.extend(
        graph
            .parameters()
            .iter()
            .filter(|(_, p)| shapes.contains(&p.dimension))
            .map(|(name, _)| name.clone()),
    );
    names.retain(|n| graph.parameters().contains_key(n));
    names
}

/// The names `law` reads, with the parameters behind each derived parameter among them (so
/// `C = Cb` with `Cb = Vb/B` names `B`, `Cb` and `Vb`), sorted.
fn parameters_read(graph: &BondGraph, law: expr::ExprId) -> std::collections::BTreeSet<String> {
    let mut read = graph.exprs.free_vars(law);
    // The prelude is in definition order, so one pass from the end reaches every level.
    for derived in graph.derived_parameters().iter().rev() {
        if read.contains(&derived.name) {
            read.extend(graph.exprs.free_vars(derived.value));
        }
    }
    read
}

/// The parameters with `overrides`, then the derived parameters computed from them in their
/// definition order (one that cannot be computed is left out).
fn parameter_values(graph: &BondGraph, overrides: &BTreeMap<String, f64>) -> BTreeMap<String, f64> {
    let mut values: BTreeMap<String, f64> = graph
        .parameters()
        .iter()
        .map(|(name, p)| {
            (
                name.clone(),
                overrides.get(name).copied().unwrap_or(p.value),
            )
        })
        .collect();
    for derived in graph.derived_parameters() {
        if let Ok(v) = graph.exprs.eval_map(derived.value, &values) {
            values.insert(derived.name.clone(), v);
        }
    }
    values
}

#[cfg(test)]
mod tests {
    use super::*;

    const CHAMBER: &str = "
param V = 1 L
param B = 1380 MPa
param Cb = V/B
param Q0 = 1 L/min
Sf Pump flow = Q0
C Cv C = Cb
bond Pump -> 0:J [b1: P / Qp]
bond J -> Cv [b2: P / Qc]
";

    fn graph(text: &str) -> BondGraph {
        model::build_source("chamber.hbm", text).expect("the model builds")
    }

    #[test]
    fn sound_values_pass_and_a_negative_bulk_modulus_names_the_capacitor() {
        let g = graph(CHAMBER);
        assert_eq!(check_physical(&g, &BTreeMap::new()), Ok(()));
        let negative = BTreeMap::from([("B".to_string(), -1.38e9)]);
        let faults = check_physical(&g, &negative).expect_err("C < 0");
        assert_eq!(faults.len(), 1);
        let message = faults[0].to_string();
        assert!(
            message.starts_with("C element `Cv`: its capacitance `Cb` is -7.246"),
            "{message}"
        );
        assert!(message.contains("B = -1.38e9, Cb = -7.246"), "{message}");
        assert!(message.ends_with("(check B, Cb, V)"), "{message}");
        let zero = BTreeMap::from([("B".to_string(), 0.0)]);
        let faults = check_physical(&g, &zero).expect_err("C infinite");
        assert!(faults[0].to_string().contains("is inf"), "{}", faults[0]);
    }

    #[test]
    fn a_volume_must_be_positive() {
        let g = graph(CHAMBER);
        let faults =
            check_physical(&g, &BTreeMap::from([("V".to_string(), -1e-3)])).expect_err("V < 0");
        let subjects: Vec<&str> = faults.iter().map(PhysicalError::subject).collect();
        assert_eq!(subjects, ["Cv", "V"]);
        assert!(
            faults[1].to_string().contains("is a volume"),
            "{}",
            faults[1]
        );
        let names: Vec<String> = physical_parameters(&g).into_iter().collect();
        assert_eq!(names, ["B", "V"]);
    }
}
