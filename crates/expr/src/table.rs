//! Named 1-D tables: linear interpolation, clamped at the ends.

use serde::{Deserialize, Serialize};

/// A named 1-D table with strictly increasing, finite breakpoints.
///
/// Build one with [`Table::new`] (or [`ExprPool::define_table`](crate::ExprPool::define_table)),
/// which checks the data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    name: String,
    xs: Vec<f64>,
    ys: Vec<f64>,
}

/// What is wrong with a table definition.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum TableError {
    /// The table name is not an identifier, or is the name of a built-in function.
    #[error("table name `{name}` {reason}")]
    InvalidName {
        /// The name given.
        name: String,
        /// Why it cannot be used.
        reason: String,
    },
    /// A table of this name is already defined in the pool.
    #[error("table `{name}` is already defined")]
    Duplicate {
        /// The table name.
        name: String,
    },
    /// `xs` and `ys` differ in length.
    #[error("table `{name}` has {xs} x values but {ys} y values")]
    LengthMismatch {
        /// The table name.
        name: String,
        /// Number of x values.
        xs: usize,
        /// Number of y values.
        ys: usize,
    },
    /// Fewer than two points.
    #[error("table `{name}` needs at least 2 points, found {found}")]
    TooFewPoints {
        /// The table name.
        name: String,
        /// Number of points given.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("table `{name}` has a non-finite {axis} value at index {index}")]
    NotFinite {
        /// The table name.
        name: String,
        /// `"x"` or `"y"`.
        axis: String,
        /// The index of the bad value.
        index: usize,
    },
    /// The x values are not strictly increasing.
    #[error(
        "table `{name}`: x values must be strictly increasing, but x[{index}] = {x} follows {previous}"
    )]
    NotIncreasing {
        /// The table name.
        name: String,
        /// The index of the first value out of order.
        index: usize,
        /// The value at `index`.
        x: f64,
        /// The value before it.
        previous: f64,
    },
}

impl Table {
    /// A checked table: equal lengths, at least two points, finite values, strictly increasing `xs`.
    pub fn new(name: impl Into<String>, xs: Vec<f64>, ys: Vec<f64>) -> Result<Table, TableError> {
        let name = name.into();
        if xs.len() != ys.len() {
            return Err(TableError::LengthMismatch {
                name,
                xs: xs.len(),
                ys: ys.len(),
            });
        }
        if xs.len() < 2 {
            return Err(TableError::TooFewPoints {
                name,
                found: xs.len(),
            });
        }
        for (axis, values) in [("x", &xs), ("y", &ys)] {
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                return Err(TableError::NotFinite {
                    name,
                    axis: axis.to_string(),
                    index,
                });
            }
        }
        if let Some(index) = (1..xs.len()).find(|&i| xs[i] <= xs[i - 1]) {
            return Err(TableError::NotIncreasing {
                name,
                index,
                x: xs[index],
                previous: xs[index - 1],
            });
        }
        Ok(Table { name, xs, ys })
    }

    /// The table name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The breakpoints.
    pub fn xs(&self) -> &[f64] {
        &self.xs
    }

    /// The values at the breakpoints.
    pub fn ys(&self) -> &[f64] {
        &self.ys
    }

    /// The index `i` of the segment `[x_i, x_{i+1}]` used for `x` (clamped to the first and last
    /// segment).
    fn segment(&self, x: f64) -> usize {
        let last = self.xs.len() - 2;
        // Number of breakpoints <= x, minus one, clamped to a valid segment.
        self.xs
            .partition_point(|&b| b <= x)
            .saturating_sub(1)
            .min(last)
    }

    /// Linear interpolation at `x`, clamped to the end values outside the table; NaN for NaN.
    pub fn lookup(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        let n = self.xs.len();
        if x <= self.xs[0] {
            return self.ys[0];
        }
        if x >= self.xs[n - 1] {
            return self.ys[n - 1];
        }
        let i = self.segment(x);
        let (x0, x1, y0, y1) = (self.xs[i], self.xs[i + 1], self.ys[i], self.ys[i + 1]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    /// The slope used by the derivative of [`lookup`](Self::lookup): the slope of the segment
    /// `[x_i, x_{i+1})` containing `x`, the last segment's slope at the last breakpoint, and 0
    /// outside the table (where the lookup is clamped); NaN for NaN.
    pub fn slope(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        let n = self.xs.len();
        if x < self.xs[0] || x > self.xs[n - 1] {
            return 0.0;
        }
        let i = self.segment(x);
        (self.ys[i + 1] - self.ys[i]) / (self.xs[i + 1] - self.xs[i])
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn t() -> Table {
        Table::new("cd", vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 3.0]).unwrap()
    }

    #[test]
    fn lookup_interpolates_and_clamps() {
        let t = t();
        assert_eq!(t.lookup(-1.0), 0.0);
        assert_eq!(t.lookup(0.0), 0.0);
        assert_eq!(t.lookup(0.5), 1.0);
        assert_eq!(t.lookup(1.0), 2.0);
        assert_eq!(t.lookup(2.0), 2.5);
        assert_eq!(t.lookup(3.0), 3.0);
        assert_eq!(t.lookup(10.0), 3.0);
        assert!(t.lookup(f64::NAN).is_nan());
    }

    #[test]
    fn slope_by_segment() {
        let t = t();
        assert_eq!(t.slope(-1.0), 0.0);
        assert_eq!(t.slope(0.0), 2.0);
        assert_eq!(t.slope(0.5), 2.0);
        assert_eq!(t.slope(1.0), 0.5);
        assert_eq!(t.slope(3.0), 0.5);
        assert_eq!(t.slope(3.5), 0.0);
    }

    #[test]
    fn validation() {
        assert!(matches!(
            Table::new("a", vec![0.0], vec![1.0]),
            Err(TableError::TooFewPoints { found: 1, .. })
        ));
        assert!(matches!(
            Table::new("a", vec![0.0, 1.0], vec![1.0]),
            Err(TableError::LengthMismatch { xs: 2, ys: 1, .. })
        ));
        assert!(matches!(
            Table::new("a", vec![0.0, 1.0, 1.0], vec![1.0, 2.0, 3.0]),
            Err(TableError::NotIncreasing { index: 2, .. })
        ));
        assert!(matches!(
            Table::new("a", vec![0.0, 1.0], vec![1.0, f64::INFINITY]),
            Err(TableError::NotFinite { index: 1, .. })
        ));
        let e = Table::new("a", vec![0.0, 2.0, 1.0], vec![0.0; 3]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "table `a`: x values must be strictly increasing, but x[2] = 1 follows 2"
        );
    }
}
