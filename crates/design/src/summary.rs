//! The summary table of a sweep: one CSV row per point, the point's values, then per output of
//! interest its [`ResponseMetrics`], then the error of a failed point.

use crate::error::SimulateError;
use crate::metrics::{MetricsConfig, ResponseMetrics, response_metrics};
use crate::simulation::Simulation;
use crate::simulator::Simulator;
use std::fmt::Write as _;

/// What the summary's columns are: the varied values (parameters or initial values, with
/// their SI units) and the outputs of interest (with their column in a [`Simulation`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryLayout {
    axes: Vec<(String, String)>,
    outputs: Vec<(String, String, usize)>,
    metrics: MetricsConfig,
}

impl SummaryLayout {
    /// The layout for `axes` (`(name, SI unit)`, in the point's order) and `outputs`, columns
    /// of `simulator`'s runs.
    ///
    /// # Errors
    /// An output that is not a column of the simulator's runs (with the columns), or a metrics
    /// configuration that does not validate.
    pub fn new(
        simulator: &Simulator,
        axes: Vec<(String, String)>,
        outputs: &[String],
        metrics: MetricsConfig,
    ) -> Result<Self, SimulateError> {
        metrics
            .validate()
            .map_err(|e| SimulateError::Config(format!("response metrics: {e}")))?;
        let columns = simulator.columns();
        let outputs = outputs
            .iter()
            .map(|name| {
                let index = columns
                    .iter()
                    .position(|c| &c.name == name)
                    .ok_or_else(|| {
                        let known: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
                        SimulateError::Config(format!(
                            "no output `{name}` in the model{} (outputs: {})",
                            expr::suggest::did_you_mean(&expr::suggest::suggest(
                                name,
                                known.iter().copied()
                            )),
                            known.join(", ")
                        ))
                    })?;
                Ok((name.clone(), columns[index].unit.clone(), index))
            })
            .collect::<Result<_, SimulateError>>()?;
        Ok(SummaryLayout {
            axes,
            outputs,
            metrics,
        })
    }

    /// The response metrics of each output of interest in `sim`, in the layout's output order.
    ///
    /// # Errors
    /// The first output whose metrics cannot be computed (a non-finite sample, say), named.
    pub fn metrics(&self, sim: &Simulation) -> Result<Vec<ResponseMetrics>, String> {
        self.outputs
            .iter()
            .map(|(name, _, column)| {
                let values: Vec<f64> = sim.rows().map(|r| r[*column]).collect();
                response_metrics(&sim.times, &values, &self.metrics)
                    .map_err(|e| format!("metrics of `{name}`: {e}"))
            })
            .collect()
    }

    /// The outputs of interest, `(name, SI unit)`, in order.
    pub fn outputs(&self) -> impl ExactSizeIterator<Item = (&str, &str)> + '_ {
        self.outputs
            .iter()
            .map(|(n, u, _)| (n.as_str(), u.as_str()))
    }

    /// The header line (with its newline): `point`, each axis `name [unit]`, `status`, each
    /// output's metrics `name.metric [unit]` (in [`ResponseMetrics::NAMES`] order), `error`.
    pub fn header(&self) -> String {
        let mut out = String::from("point");
        for (name, unit) in &self.axes {
            push_column(&mut out, name, unit);
        }
        out.push_str(",status");
        for (name, unit, _) in &self.outputs {
            for (metric, kind) in ResponseMetrics::NAMES.iter().zip(ResponseMetrics::UNITS) {
                push_column(&mut out, &format!("{name}.{metric}"), kind.symbol(unit));
            }
        }
        out.push_str(",error\n");
        out
    }

    /// The row of point `index` with its axis values and its run's result (with its
    /// newline), and whether the point succeeded. A failed run, or an output whose metrics
    /// cannot be computed, gives `status` `failed`, empty metrics and the error, quoted.
    pub fn row(
        &self,
        index: usize,
        axis_values: &[f64],
        result: &Result<Simulation, SimulateError>,
    ) -> (String, bool) {
        let mut out = index.to_string();
        for v in axis_values {
            let _ = write!(out, ",{v}");
        }
        let metrics = match result {
            Err(e) => Err(e.to_string()),
            Ok(sim) => self.metrics(sim),
        };
        let n_metrics = self.outputs.len() * ResponseMetrics::NAMES.len();
        match metrics {
            Ok(all) => {
                out.push_str(",ok");
                for m in &all {
                    for v in m.values() {
                        out.push(',');
                        if let Some(v) = v {
                            let _ = write!(out, "{v}");
                        }
                    }
                }
                out.push_str(",\n");
                (out, true)
            }
            Err(message) => {
                out.push_str(",failed");
                out.push_str(&",".repeat(n_metrics));
                out.push(',');
                out.push_str(&quoted(&message));
                out.push('\n');
                (out, false)
            }
        }
    }
}

fn push_column(out: &mut String, name: &str, unit: &str) {
    out.push(',');
    if unit.is_empty() {
        out.push_str(name);
    } else {
        let _ = write!(out, "{name} [{unit}]");
    }
}

/// A CSV field in double quotes, quotes doubled and line breaks as spaces (one row per line).
fn quoted(text: &str) -> String {
    let flat: String = text
        .chars()
        .map(|c| if c == '\n' || c == '\r' { ' ' } else { c })
        .collect();
    format!("\"{}\"", flat.replace('"', "\"\""))
}

#[cfg(test)]
mod tests {
    use super::quoted;

    #[test]
    fn errors_are_one_quoted_field() {
        assert_eq!(quoted("a \"b\"\nc, d"), "\"a \"\"b\"\" c, d\"");
    }
}
