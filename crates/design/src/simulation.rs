//! [`Simulation`]: one run's outputs on its time grid, as plain data.

use serde::{Deserialize, Serialize};

/// One column of a simulation result.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Column {
    /// The variable's name.
    pub name: String,
    /// Its SI unit (`Pa`, `m·s^-1`), empty when the model's units do not tell it.
    pub unit: String,
}

/// A simulation's outputs on the time grid: plain serde data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Simulation {
    /// The output times, in seconds.
    pub times: Vec<f64>,
    /// The columns after time: the model's variables (or the outputs chosen at compile time).
    pub columns: Vec<Column>,
    /// The values, row-major: one row per time, one value per column (SI units); the row at
    /// `times[i]` is `values[i·m .. (i+1)·m]` with `m = columns.len()` (use
    /// [`row`](Self::row) or [`rows`](Self::rows)). One flat buffer, so a run allocates its
    /// output once, not once per row.
    pub values: Vec<f64>,
    /// The integrator's trajectory of the states, with its statistics (`stats`), the events it
    /// located (`events`) and the stop times it landed on (`stops`).
    pub trajectory: solve::Trajectory,
    /// The law behind each event function, by the index in `trajectory.events`.
    pub event_origins: Vec<String>,
}

impl Simulation {
    /// The result as CSV: a header naming each column with its unit (`t [s],Pa [Pa],…`), then
    /// one row per output time, numbers in Rust's shortest round-trip form.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::from("t [s]");
        for c in &self.columns {
            out.push(',');
            if c.unit.is_empty() {
                out.push_str(&c.name);
            } else {
                let _ = write!(out, "{} [{}]", c.name, c.unit);
            }
        }
        out.push('\n');
        for (t, row) in self.times.iter().zip(self.rows()) {
            let _ = write!(out, "{t}");
            for v in row {
                let _ = write!(out, ",{v}");
            }
            out.push('\n');
        }
        out
    }

    /// The row of output time `i`, one value per column.
    pub fn row(&self, i: usize) -> Option<&[f64]> {
        let m = self.columns.len();
        self.values.get(i * m..(i + 1) * m)
    }

    /// Every row, in time order.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        let m = self.columns.len().max(1);
        let n = if self.columns.is_empty() {
            0
        } else {
            self.times.len()
        };
        self.values.chunks_exact(m).take(n)
    }

    /// The values of the column called `name`, one per time.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c.name == name)?;
        Some(self.rows().map(|r| r[i]).collect())
    }

    /// The solver's work counters.
    pub fn stats(&self) -> &solve::Stats {
        &self.trajectory.stats
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_header_has_units_and_rows_round_trip() {
        let sim = Simulation {
            times: vec![0.0, 0.5],
            columns: vec![
                Column {
                    name: "Pa".into(),
                    unit: "Pa".into(),
                },
                Column {
                    name: "n".into(),
                    unit: String::new(),
                },
            ],
            values: vec![1.5e6, 1.0, 0.1, -2.0],
            trajectory: solve::Trajectory {
                names: vec![],
                times: vec![],
                states: vec![],
                events: vec![],
                stops: vec![],
                stop: solve::StopReason::ReachedEnd,
                stats: solve::Stats::default(),
                warnings: vec![],
            },
            event_origins: vec![],
        };
        assert_eq!(sim.to_csv(), "t [s],Pa [Pa],n\n0,1500000,1\n0.5,0.1,-2\n");
        assert_eq!(sim.column("n"), Some(vec![1.0, -2.0]));
        assert_eq!(sim.column("x"), None);
        assert_eq!(sim.row(1), Some(&[0.1, -2.0][..]));
        assert_eq!(sim.row(2), None);
        assert_eq!(sim.rows().len(), 2);
        let json = serde_json::to_string(&sim).unwrap();
        let back: Simulation = serde_json::from_str(&json).unwrap();
        assert_eq!(back, sim);
    }
}
