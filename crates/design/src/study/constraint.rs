//! Implicit (functional) constraints of an optimisation study: `LHS OP LIMIT`, the left side an
//! expression of the optimised parameters and of response features of the trial's simulation
//! (`peak(Pa) <= 13.8 MPa`, `overshoot(xo) + 0*K1 < 5`), the limit a quantity.

use crate::metrics::{MetricsConfig, response_metrics};
use crate::simulation::Simulation;
use expr::ExprPool;
use expr::units::{Dimension, parse_quantity};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A response feature a constraint can read, of one output, measured by
/// [`response_metrics`](crate::response_metrics) on the trial's whole run (default
/// [`MetricsConfig`]: 10–90 % rise, 2 % settling band).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Feature {
    /// `peak(X)`: the greatest sample ([`ResponseMetrics::max`](crate::ResponseMetrics)), in X's unit.
    Peak,
    /// `min(X)`: the least sample, in X's unit.
    Min,
    /// `final(X)`: the last sample, in X's unit.
    Final,
    /// `peak_time(X)`: the time of the extreme in the response's direction, s.
    PeakTime,
    /// `rise(X)`: the 10–90 % rise time, s (undefined when the response does not move).
    Rise,
    /// `overshoot(X)`: the overshoot in percent of the change (a bare number).
    Overshoot,
    /// `settling(X)`: the 2 % settling time, s (undefined when it does not settle in the run).
    Settling,
}

impl Feature {
    /// The names written in a constraint, in the order of the variants.
    pub const NAMES: [&'static str; 7] = [
        "peak",
        "min",
        "final",
        "peak_time",
        "rise",
        "overshoot",
        "settling",
    ];
    const ALL: [Feature; 7] = [
        Feature::Peak,
        Feature::Min,
        Feature::Final,
        Feature::PeakTime,
        Feature::Rise,
        Feature::Overshoot,
        Feature::Settling,
    ];

    /// The feature written `name`.
    pub fn from_name(name: &str) -> Option<Feature> {
        Feature::NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Feature::ALL[i])
    }

    /// Its name as written.
    pub fn name(self) -> &'static str {
        Feature::NAMES[Feature::ALL
            .iter()
            .position(|f| *f == self)
            .unwrap_or_default()]
    }

    /// Its dimension, given the output's (`None`: the output's is not known).
    fn dimension(self, output: Option<Dimension>) -> Option<Dimension> {
        match self {
            Feature::Peak | Feature::Min | Feature::Final => output,
            Feature::PeakTime | Feature::Rise | Feature::Settling => Some(Dimension::TIME),
            Feature::Overshoot => Some(Dimension::DIMENSIONLESS),
        }
    }
}

/// The comparison of a constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Comparison {
    /// `<=`
    AtMost,
    /// `<`
    Below,
    /// `>=`
    AtLeast,
    /// `>`
    Above,
}

/// One implicit constraint, checked against the model: evaluate it with
/// [`ImplicitConstraint::value`] and [`ImplicitConstraint::holds`].
#[derive(Debug, Clone)]
pub struct ImplicitConstraint {
    /// The constraint as written (`peak(Pa) <= 13.8 MPa`): its name in the history.
    pub text: String,
    /// The left side's SI unit when it is known (a single feature or parameter), for headers.
    pub unit: Option<String>,
    /// The comparison.
    pub comparison: Comparison,
    /// The limit, SI.
    pub limit: f64,
    pool: ExprPool,
    root: expr::ExprId,
    /// The features read, as (feature, output name), named `__feature{i}` in `pool`.
    features: Vec<(Feature, String)>,
    /// The optimised parameters the left side reads, as (name, index in the trial point).
    parameters: Vec<(String, usize)>,
}

/// What a constraint may read: the optimised parameters and the simulator's outputs.
pub(crate) struct Scope<'a> {
    /// The optimised parameters' names and dimensions, in the trial point's order.
    pub(crate) parameters: &'a [(String, Option<Dimension>)],
    /// The run's columns (outputs and inputs) and their dimensions, in column order.
    pub(crate) outputs: &'a [(String, Option<Dimension>)],
}

impl ImplicitConstraint {
    /// Parse `text` against `scope`.
    ///
    /// # Errors
    /// Why it is not a constraint, as a sentence: no comparison, an unknown feature or output,
    /// a name that is not an optimised parameter, a limit that is not a quantity or has another
    /// dimension than a single feature or parameter on the left.
    pub(crate) fn parse(text: &str, scope: &Scope<'_>) -> Result<ImplicitConstraint, String> {
        let (lhs, comparison, rhs) = split(text)?;
        let limit = parse_quantity(rhs.trim())
            .map_err(|e| format!("the limit `{}` is not a quantity: {e}", rhs.trim()))?;
        let (limit_si, limit_dim) = limit.si();
        if !limit_si.is_finite() {
            return Err(format!("the limit `{}` is not a finite number", rhs.trim()));
        }
        let (rewritten, features) = rewrite_features(lhs, scope)?;
        let mut pool = ExprPool::new();
        let root = pool
            .parse(&rewritten)
            .map_err(|e| format!("`{}` is not an expression: {}", lhs.trim(), e.message))?;
        let names = expr::Evaluator::new(&pool, &[root]).variables().to_vec();
        let mut parameters = Vec::new();
        for name in names.iter().filter(|n| !n.starts_with("__feature")) {
            let index = scope
                .parameters
                .iter()
                .position(|(p, _)| p == name)
                .ok_or_else(|| {
                    let known: Vec<&str> = scope.parameters.iter().map(|p| p.0.as_str()).collect();
                    format!(
                        "`{name}` is not an optimised parameter (a constraint reads the \
                         optimised parameters {} and the features {}(OUTPUT))",
                        known.join(", "),
                        Feature::NAMES.join(", ")
                    )
                })?;
            parameters.push((name.clone(), index));
        }
        // A single feature or parameter on the left has a known dimension: check the limit's.
        let single = if rewritten.trim() == "__feature0" && features.len() == 1 {
            let (feature, output) = &features[0];
            let dimension = scope
                .outputs
                .iter()
                .find(|o| &o.0 == output)
                .and_then(|o| o.1);
            Some(feature.dimension(dimension))
        } else if features.is_empty() && parameters.len() == 1 && lhs.trim() == parameters[0].0 {
            Some(scope.parameters[parameters[0].1].1)
        } else {
            None
        };
        if let Some(Some(expected)) = single
            && !limit.unit_span.is_empty()
            && limit_dim != expected
        {
            return Err(format!(
                "the limit `{}` is in {limit_dim}, but `{}` is in {}",
                rhs.trim(),
                lhs.trim(),
                unit_name(expected)
            ));
        }
        Ok(ImplicitConstraint {
            text: text.trim().to_string(),
            unit: single.flatten().map(unit_name),
            comparison,
            limit: limit_si,
            pool,
            root,
            features,
            parameters,
        })
    }

    /// The left side's value at trial `point` (the optimised parameters' values) with its
    /// simulation `sim`.
    ///
    /// # Errors
    /// Why there is none: a feature the response does not have (a rise time of a response
    /// that does not move, a settling time of one that does not settle in the run), or the
    /// response could not be measured.
    pub fn value(&self, point: &[f64], sim: &Simulation) -> Result<f64, String> {
        let mut values = Vec::with_capacity(self.features.len());
        for (feature, name) in &self.features {
            let feature = *feature;
            let series = sim
                .column(name)
                .ok_or_else(|| format!("the run has no column `{name}`"))?;
            let m = response_metrics(&sim.times, &series, &MetricsConfig::default())
                .map_err(|e| format!("{}({name}): {e}", feature.name()))?;
            let v = match feature {
                Feature::Peak => Some(m.max),
                Feature::Min => Some(m.min),
                Feature::Final => Some(m.final_value),
                Feature::PeakTime => Some(m.peak_time),
                Feature::Rise => m.rise_time,
                Feature::Overshoot => m.overshoot_percent,
                Feature::Settling => m.settling_time,
            };
            values.push(v.ok_or_else(|| {
                format!("{}({name}) is undefined for this response", feature.name())
            })?);
        }
        let lookup = |name: &str| {
            if let Some(i) = name.strip_prefix("__feature") {
                return i.parse::<usize>().ok().and_then(|i| values.get(i).copied());
            }
            self.parameters
                .iter()
                .find(|(p, _)| p == name)
                .and_then(|(_, i)| point.get(*i).copied())
        };
        self.pool
            .eval(self.root, &lookup)
            .map_err(|e| format!("`{}`: {e}", self.text))
    }

    /// Whether left-side value `value` satisfies the constraint.
    pub fn holds(&self, value: f64) -> bool {
        match self.comparison {
            Comparison::AtMost => value <= self.limit,
            Comparison::Below => value < self.limit,
            Comparison::AtLeast => value >= self.limit,
            Comparison::Above => value > self.limit,
        }
    }
}

impl fmt::Display for ImplicitConstraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// A dimension for messages and headers: its unit, or `1`.
fn unit_name(d: Dimension) -> String {
    if d.is_dimensionless() {
        "1".to_string()
    } else {
        d.to_string()
    }
}

/// `(lhs, comparison, rhs)` at the one comparison operator of `text`.
fn split(text: &str) -> Result<(&str, Comparison, &str), String> {
    let found: Vec<(usize, &str)> = ["<=", ">=", "<", ">"]
        .iter()
        .flat_map(|op| text.match_indices(op).collect::<Vec<_>>())
        .collect();
    let (at, op) = found
        .iter()
        .min_by_key(|(i, op)| (*i, usize::MAX - op.len()))
        .copied()
        .ok_or_else(|| {
            format!(
                "`{}` has no comparison: write `EXPRESSION <= LIMIT` (or >=, <, >), e.g. \
                 `peak(Pa) <= 13.8 MPa`",
                text.trim()
            )
        })?;
    let rhs = &text[at + op.len()..];
    if rhs.contains(['<', '>']) {
        return Err(format!("`{}` has more than one comparison", text.trim()));
    }
    let comparison = match op {
        "<=" => Comparison::AtMost,
        ">=" => Comparison::AtLeast,
        "<" => Comparison::Below,
        _ => Comparison::Above,
    };
    if text[..at].trim().is_empty() {
        return Err(format!("`{}` has nothing left of `{op}`", text.trim()));
    }
    Ok((&text[..at], comparison, rhs))
}

/// `lhs` with each `feature(OUTPUT)` replaced by `__feature{i}`, and the features read.
fn rewrite_features(
    lhs: &str,
    scope: &Scope<'_>,
) -> Result<(String, Vec<(Feature, String)>), String> {
    let mut out = String::with_capacity(lhs.len());
    let mut features = Vec::new();
    let mut rest = lhs;
    while let Some(open) = rest.find('(') {
        let before = &rest[..open];
        let name_start = before
            .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .map_or(0, |i| i + 1);
        let name = &before[name_start..];
        let Some(feature) = Feature::from_name(name) else {
            // Not a feature: a function of the expression language, or a bracket.
            out.push_str(&rest[..=open]);
            rest = &rest[open + 1..];
            continue;
        };
        let close = rest[open..]
            .find(')')
            .map(|i| open + i)
            .ok_or_else(|| format!("`{name}(` is not closed"))?;
        let output = rest[open + 1..close].trim();
        if output.contains(',') {
            // `min(a, b)`: the expression language's function, not the feature.
            out.push_str(&rest[..=open]);
            rest = &rest[open + 1..];
            continue;
        }
        if !scope.outputs.iter().any(|(o, _)| o == output) {
            return Err({
                let known: Vec<&str> = scope.outputs.iter().map(|o| o.0.as_str()).collect();
                format!(
                    "{name}({output}): no output `{output}` (outputs: {})",
                    known.join(", ")
                )
            });
        }
        out.push_str(&before[..name_start]);
        out.push_str(&format!("__feature{}", features.len()));
        features.push((feature, output.to_string()));
        rest = &rest[close + 1..];
    }
    out.push_str(rest);
    Ok((out, features))
}

#[cfg(test)]
mod tests {
    use super::*;

    type Names = Vec<(String, Option<Dimension>)>;

    fn scope_parts() -> (Names, Names) {
        (
            vec![("K".into(), None), ("Kf".into(), None)],
            vec![
                ("Pa".into(), Some(Dimension::PRESSURE)),
                ("Xm_dot".into(), None),
            ],
        )
    }

    #[test]
    fn constraints_parse_features_parameters_and_limits() {
        let (parameters, outputs) = scope_parts();
        let scope = Scope {
            parameters: &parameters,
            outputs: &outputs,
        };
        let c = ImplicitConstraint::parse("peak(Pa) <= 13.8 MPa", &scope).expect("parses");
        assert_eq!(c.comparison, Comparison::AtMost);
        assert_eq!(c.limit, 13.8e6);
        assert_eq!(c.features, vec![(Feature::Peak, "Pa".to_string())]);
        assert_eq!(c.unit.as_deref(), Some("Pa"));
        assert!(c.holds(13.8e6) && !c.holds(13.9e6));
        let c =
            ImplicitConstraint::parse("overshoot(Xm_dot) + 1e3*Kf > 2", &scope).expect("parses");
        assert_eq!(c.comparison, Comparison::Above);
        assert_eq!(c.parameters, vec![("Kf".to_string(), 1)]);
        assert_eq!(c.unit, None);
    }

    #[test]
    fn bad_constraints_say_why() {
        let (parameters, outputs) = scope_parts();
        let scope = Scope {
            parameters: &parameters,
            outputs: &outputs,
        };
        let cases = [
            ("peak(Pa) 13.8 MPa", "has no comparison"),
            (
                "peak(Pb) <= 13.8 MPa",
                "no output `Pb` (outputs: Pa, Xm_dot)",
            ),
            ("peak(Pa) <= 13.8 furlongs", "is not a quantity"),
            ("peak(Pa) <= 13.8 s", "is in s, but `peak(Pa)` is in Pa"),
            ("B <= 1", "`B` is not an optimised parameter"),
            ("<= 1", "nothing left of `<=`"),
            ("1 < K < 2", "more than one comparison"),
        ];
        for (text, expected) in cases {
            let e = ImplicitConstraint::parse(text, &scope).expect_err(text);
            assert!(e.contains(expected), "{text}: {e}");
        }
    }
}
