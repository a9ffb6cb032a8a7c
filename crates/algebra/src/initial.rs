//! The initial value of each state: the model's `init`s ([`graph::InitialValue`]), checked to
//! name states and to have their dimensions, overridden by [`ReduceConfig::initial`], else 0.

use crate::equations::{EquationKind, EquationSet};
use crate::error::AlgebraError;
use crate::state_model::ReduceConfig;
use causality::Causality;
use expr::units::Dimension;
use expr::{Dim, ExprId, ExprPool};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// One expression per state, in the order of `states`: an expression of parameters, derived
/// parameters and numbers in `pool`, or the constant 0.
///
/// Fails when an initial value names something that is not a state (saying what it is
/// instead), when two name one state, when a value reads anything but parameters, or when its
/// dimension is not the state's (`dimensions` from [`EquationSet::dimensions`]).
pub(crate) fn initial_values(
    set: &EquationSet,
    pool: &mut ExprPool,
    states: &[String],
    config: &ReduceConfig,
    dimensions: &BTreeMap<String, Dimension>,
) -> Result<Vec<ExprId>, AlgebraError> {
    let index: HashMap<&str, usize> = states
        .iter()
        .enumerate()
        .map(|(k, s)| (s.as_str(), k))
        .collect();
    let names = names(set);
    let state_of = |name: &str| -> Result<usize, AlgebraError> {
        names
            .get(name)
            .and_then(|n| index.get(n).copied())
            .ok_or_else(|| AlgebraError::InitialValueNotAState {
                name: name.to_string(),
                what: what_it_is(set, names.get(name).copied(), name),
                states: states.to_vec(),
            })
    };
    let parameters: BTreeSet<&str> = set
        .parameters
        .iter()
        .map(|p| p.name.as_str())
        .chain(set.prelude.iter().map(|d| d.name.as_str()))
        .collect();
    let mut values: Vec<Option<(ExprId, &str)>> = vec![None; states.len()];
    for init in &set.initial_values {
        let k = state_of(&init.name)?;
        if let Some((_, first)) = values[k] {
            return Err(AlgebraError::InitialValueTwice {
                state: states[k].clone(),
                first: first.to_string(),
                second: init.name.clone(),
            });
        }
        if let Some(reads) = pool
            .free_vars(init.value)
            .into_iter()
            .find(|v| !parameters.contains(v.as_str()))
        {
            return Err(AlgebraError::InitialValueReads {
                name: init.name.clone(),
                reads,
            });
        }
        check_dimension(pool, init, &states[k], dimensions)?;
        values[k] = Some((init.value, &init.name));
    }
    let mut out: Vec<ExprId> = values
        .into_iter()
        .map(|v| v.map_or_else(|| pool.num(0.0), |(id, _)| id))
        .collect();
    for (name, &value) in &config.initial {
        let k = state_of(name)?;
        out[k] = pool.num(value);
    }
    Ok(out)
}

/// Every name of every variable (its own and its aliases) → its own name.
fn names(set: &EquationSet) -> HashMap<&str, &str> {
    let mut names = HashMap::new();
    for v in &set.variables {
        names.insert(v.name.as_str(), v.name.as_str());
        for alias in &v.aliases {
            names.entry(alias.as_str()).or_insert(v.name.as_str());
        }
    }
    names
}

/// What a name that is not a state is, for the message: "a flow set by Rv", "a parameter".
/// `variable` is the variable's own name when `name` names one.
fn what_it_is(set: &EquationSet, variable: Option<&str>, name: &str) -> Option<String> {
    if let Some(id) = variable.and_then(|n| set.variable_by_name(n)) {
        let word = set.variable(id).kind.word();
        let article = if word == "effort" { "an" } else { "a" };
        let Some(equation) = set.equation_for(id) else {
            return Some(format!("{article} {word}"));
        };
        let derivative = if equation.kind == EquationKind::Storage(Causality::Derivative) {
            " in derivative causality"
        } else {
            ""
        };
        return Some(format!(
            "{article} {word} set by {}{derivative}",
            equation.label
        ));
    }
    if set.is_parameter(name) {
        Some("a parameter".to_string())
    } else if set.prelude.iter().any(|d| d.name == name) {
        Some("a derived parameter".to_string())
    } else if set.is_input(name) {
        Some("an input".to_string())
    } else {
        None
    }
}

/// The value's dimension (as written, or from its parameters) must be the state's, where both
/// are known.
fn check_dimension(
    pool: &ExprPool,
    init: &graph::InitialValue,
    state: &str,
    dimensions: &BTreeMap<String, Dimension>,
) -> Result<(), AlgebraError> {
    let found = match init.dimension {
        Some(d) => Some(d),
        None => {
            let env = |n: &str| dimensions.get(n).copied();
            match pool.dimension_of(init.value, &env) {
                Ok(Dim::Known(d)) => Some(d),
                Ok(Dim::Number | Dim::Unknown) => None,
                Err(e) => {
                    return Err(AlgebraError::InitialValueInconsistent {
                        name: init.name.clone(),
                        reason: e.to_string(),
                    });
                }
            }
        }
    };
    match (dimensions.get(state), found) {
        (Some(&expected), Some(found)) if expected != found => {
            Err(AlgebraError::InitialValueDimension {
                name: init.name.clone(),
                state: state.to_string(),
                expected,
                found,
            })
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::fixtures::{self, eval};
    use crate::{AlgebraError, ReduceConfig, StateModel, reduce, reduce_with};
    use expr::units::Dimension;
    use std::collections::BTreeMap;

    fn initial_text(m: &StateModel, state: &str) -> String {
        let k = m.state_index(state).unwrap();
        m.pool.display(m.states[k].initial).to_string()
    }

    #[test]
    fn an_init_is_an_expression_of_parameters_in_the_state_model() {
        let mut f = fixtures::valve_cylinder_load();
        f.init("Pa", "SP/2 + 0*Ca", None);
        let m = reduce(&f.derive()).unwrap();
        assert_eq!(initial_text(&m, "Pa"), "SP/2 + 0*Ca");
        assert_eq!(initial_text(&m, "Xm_dot"), "0");
        // It follows the parameters: evaluated with the model's, and with another SP.
        let k = m.state_index("Pa").unwrap();
        let mut at: BTreeMap<String, f64> = m
            .parameters
            .iter()
            .map(|p| (p.name.clone(), p.value))
            .collect();
        at.insert("Ca".into(), 1.0);
        assert_eq!(eval(&m, m.states[k].initial, &at), 7e6);
        at.insert("SP".into(), 10e6);
        assert_eq!(eval(&m, m.states[k].initial, &at), 5e6);
        assert!(m.to_string().contains("\nPa(0) = SP/2 + 0*Ca\n"), "{m}");
        assert!(!m.to_string().contains("Xm_dot(0)"), "{m}");
        let doc = m.document();
        assert_eq!(doc.states[k].initial, "SP/2 + 0*Ca");
        assert_eq!(doc.states[1 - k].initial, "0");
    }

    #[test]
    fn reduce_config_overrides_the_models_init() {
        let mut f = fixtures::valve_cylinder_load();
        f.init("Pa", "SP/2", None);
        let set = f.derive();
        let config = |name: &str, value| ReduceConfig {
            initial: [(name.to_string(), value)].into(),
            ..Default::default()
        };
        let m = reduce_with(&set, &config("Pa", 5e6)).unwrap();
        assert_eq!(initial_text(&m, "Pa"), "5000000");
        let m = reduce_with(&set, &config("Xm_dot", 0.25)).unwrap();
        assert_eq!(initial_text(&m, "Pa"), "SP/2");
        assert_eq!(initial_text(&m, "Xm_dot"), "0.25");
        let err = reduce_with(&set, &config("Ff", 1.0)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`Ff` is an effort set by Rf, not a state; the states are Xm_dot, Pa"
        );
    }

    /// A name that is a variable but not a state says what it is instead.
    #[test]
    fn an_init_of_a_variable_that_is_not_a_state_says_what_it_is() {
        let cases = [
            ("Qs", "`Qs` is a flow set by Rv, not a state"),
            ("Qc", "`Qc` is a flow set by 0-junction J0, not a state"),
            ("Fa", "`Fa` is an effort set by TF, not a state"),
            ("K", "`K` is a parameter, not a state"),
            ("Ca", "`Ca` is a derived parameter, not a state"),
            ("xv", "`xv` is an input, not a state"),
            (
                "Pb",
                "`Pb` is not a variable of the model, so it is not a state",
            ),
        ];
        for (name, message) in cases {
            let mut f = fixtures::valve_cylinder_load();
            f.init(name, "0", None);
            let err = reduce(&f.derive()).unwrap_err();
            assert_eq!(
                err.to_string(),
                format!("{message}; the states are Xm_dot, Pa"),
                "{name}"
            );
            assert_eq!(err.initial_value_name(), Some(name));
            let AlgebraError::InitialValueNotAState { states, .. } = err else {
                panic!("{name}: {err:?}");
            };
            assert_eq!(states, ["Xm_dot", "Pa"]);
        }
    }

    #[test]
    fn an_init_of_the_wrong_dimension_is_refused() {
        let mut f = fixtures::valve_cylinder_load_si();
        f.init("Pa", "0.007", Some(Dimension::LENGTH));
        let err = reduce(&f.derive()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "the initial value of `Pa` is in m, but `Pa` is in Pa"
        );
        assert_eq!(err.initial_value_name(), Some("Pa"));

        let mut f = fixtures::valve_cylinder_load_si();
        f.init("Xm_dot", "V0/A", None);
        let err = reduce(&f.derive()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "the initial value of `Xm_dot` is in m, but `Xm_dot` is in m·s^-1"
        );

        let mut f = fixtures::valve_cylinder_load_si();
        f.init("Pa", "SP + V0", None);
        let err = reduce(&f.derive()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "the initial value of `Pa` mixes dimensions: `SP` is Pa but `V0` is m^3"
        );

        // The right dimension, written or inferred, and a plain SI number all pass.
        let mut f = fixtures::valve_cylinder_load_si();
        f.init("Pa", "7e6", Some(Dimension::PRESSURE))
            .init("Xm_dot", "0.1", None);
        reduce(&f.derive()).unwrap();
        let mut f = fixtures::valve_cylinder_load_si();
        f.init("Pa", "SP/2", None)
            .init("Xm_dot", "V0/A/Im*Kf", None);
        reduce(&f.derive()).unwrap();
    }

    #[test]
    fn states_and_outputs_carry_their_dimensions() {
        let m = reduce(&fixtures::valve_cylinder_load_si().derive()).unwrap();
        let state = |name: &str| m.states[m.state_index(name).unwrap()].dimension;
        assert_eq!(state("Pa"), Some(Dimension::PRESSURE));
        assert_eq!(state("Xm_dot"), Some(Dimension::VELOCITY));
        let output = |name: &str| m.output(name).unwrap().dimension;
        assert_eq!(output("Qs"), Some(Dimension::VOLUME_FLOW));
        assert_eq!(output("Fa"), Some(Dimension::FORCE));
        let doc = m.document();
        assert_eq!(doc.states[0].si_unit.as_deref(), Some("m·s^-1"));
        let qs = doc.outputs.iter().find(|o| o.name == "Qs").unwrap();
        assert_eq!(qs.si_unit.as_deref(), Some("m^3·s^-1"));
    }

    #[test]
    fn an_init_may_read_parameters_only() {
        let mut f = fixtures::valve_cylinder_load();
        f.init("Pa", "SP*xv", None);
        let err = reduce(&f.derive()).unwrap_err();
        assert_eq!(
            err.to_string(),
            "the initial value of `Pa` reads `xv`, which is not a parameter (initial values are computed from parameters and numbers only)"
        );
    }

    /// Two names of one state (a requested position and a signal of the same displacement)
    /// cannot both give it an initial value.
    #[test]
    fn two_inits_of_one_state_under_two_names_are_refused() {
        let mut f = fixtures::valve_cylinder_load();
        let b8 = f.graph.bond_by_name("b8").unwrap();
        let rf = f.graph.element_by_name("Rf").unwrap();
        f.graph
            .add_signal(graph::Signal {
                name: "Ym".into(),
                source: graph::SignalSource::Displacement(b8),
                target: rf,
            })
            .unwrap();
        f.init("Xm", "0.01", None).init("Ym", "0.02", None);
        let config = crate::DeriveConfig {
            positions: vec![crate::PositionRequest {
                element: "Im".into(),
                name: "Xm".into(),
            }],
        };
        let set = f.derive_with(&config);
        let err = reduce(&set).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`Xm` and `Ym` both give the initial value of the state `Xm`"
        );
        assert_eq!(err.initial_value_name(), Some("Ym"));
        // One of them is enough, under either name.
        let mut f = fixtures::valve_cylinder_load();
        f.init("Xm", "0.01", None);
        let m = reduce(&f.derive_with(&config)).unwrap();
        assert_eq!(initial_text(&m, "Xm"), "0.01");
    }
}
