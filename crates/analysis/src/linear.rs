//! The linear model `dx/dt = A·x + B·u`, `y = C·x + D·u` at an operating point: the symbolic
//! derivatives of `algebra::linearize`, compiled and evaluated once.

use crate::AnalysisError;
use crate::point::{Analysis, OperatingPoint, unit_text, unknown};
use algebra::SparseMatrix;
use codegen::{CompileConfig, Layout, ProgramBuilder};
use expr::ExprId;
use expr::units::Dimension;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::fmt;

/// A named signal of the linear model: a state, an input or an output, with its value at the
/// operating point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Signal {
    /// The name.
    pub name: String,
    /// Its SI unit (empty when unknown).
    pub unit: String,
    /// Its value at the operating point, SI.
    pub value: f64,
}

/// A dense matrix with named rows and columns; the unit of entry `(i, j)` is the unit of row
/// `i` over the unit of column `j` ([`Matrix::units`] spells each one out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Matrix {
    /// What it is (`A = ∂f/∂x`).
    pub title: String,
    /// The row names (`dPa/dt` for a row of `A`, the output name for `C`).
    pub rows: Vec<String>,
    /// The unit of each row (`Pa/s`).
    pub row_units: Vec<String>,
    /// The column names.
    pub columns: Vec<String>,
    /// The unit of each column.
    pub column_units: Vec<String>,
    /// The entries, row by row.
    pub values: Vec<Vec<f64>>,
    /// The unit of each entry, row by row (`1/s`, `Pa·m^-1·s`…; empty when unknown).
    pub units: Vec<Vec<String>>,
}

impl Matrix {
    fn new(
        title: &str,
        (rows, row_dims): (Vec<String>, Vec<Option<Dimension>>),
        (columns, column_dims): (Vec<String>, Vec<Option<Dimension>>),
        per_second: bool,
        values: &DMatrix<f64>,
    ) -> Matrix {
        let units = (row_dims.iter())
            .map(|r| {
                (column_dims.iter())
                    .map(|c| match (r, c) {
                        (Some(r), Some(c)) => {
                            let d = *r / *c;
                            let d = if per_second { d / Dimension::TIME } else { d };
                            if d.is_dimensionless() {
                                "1".to_string()
                            } else {
                                d.to_string()
                            }
                        }
                        _ => String::new(),
                    })
                    .collect()
            })
            .collect();
        Matrix {
            title: title.to_string(),
            row_units: row_dims.iter().map(|d| unit_text(*d, per_second)).collect(),
            column_units: column_dims.iter().map(|d| unit_text(*d, false)).collect(),
            rows,
            columns,
            values: (0..values.nrows())
                .map(|i| values.row(i).iter().copied().collect())
                .collect(),
            units,
        }
    }

    /// The matrix as nalgebra's.
    pub fn to_dmatrix(&self) -> DMatrix<f64> {
        let (n, m) = (self.rows.len(), self.columns.len());
        DMatrix::from_fn(n, m, |i, j| self.values[i][j])
    }
}

/// `name [unit]` or `name`.
fn label(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        name.to_string()
    } else {
        format!("{name} [{unit}]")
    }
}

impl fmt::Display for Matrix {
    /// The title, then a header of column labels and one line per row; an entry's unit is its
    /// row's unit over its column's.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.rows.is_empty() || self.columns.is_empty() {
            return writeln!(
                f,
                "{}: empty ({} × {})",
                self.title,
                self.rows.len(),
                self.columns.len()
            );
        }
        writeln!(f, "{} (entry unit = row unit / column unit)", self.title)?;
        let row_labels: Vec<String> = (self.rows.iter().zip(&self.row_units))
            .map(|(n, u)| label(n, u))
            .collect();
        let width = row_labels
            .iter()
            .map(|l| l.chars().count())
            .max()
            .unwrap_or(0);
        let column_labels: Vec<String> = (self.columns.iter().zip(&self.column_units))
            .map(|(n, u)| label(n, u))
            .collect();
        let cell = column_labels
            .iter()
            .map(|l| l.chars().count())
            .max()
            .unwrap_or(0)
            .max(11);
        write!(f, "  {:width$}", "")?;
        for l in &column_labels {
            write!(f, " {l:>cell$}")?;
        }
        writeln!(f)?;
        for (l, row) in row_labels.iter().zip(&self.values) {
            write!(f, "  {l:<width$}")?;
            for v in row {
                write!(f, " {:>cell$}", format!("{v:.4e}"))?;
            }
            writeln!(f)?;
        }
        Ok(())
    }
}

/// The linear model at an operating point: `dx/dt = A·x + B·u`, `y = C·x + D·u` in deviations
/// from the point, every matrix with named rows and columns and SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearModel {
    /// The time the inputs are read at, s.
    pub time: f64,
    /// The states `x`.
    pub states: Vec<Signal>,
    /// The inputs `u`.
    pub inputs: Vec<Signal>,
    /// The outputs `y`.
    pub outputs: Vec<Signal>,
    /// `A = ∂f/∂x` (with implicit loops, the total derivative through them).
    pub a: Matrix,
    /// `B = ∂f/∂u`.
    pub b: Matrix,
    /// `C = ∂y/∂x`.
    pub c: Matrix,
    /// `D = ∂y/∂u`.
    pub d: Matrix,
}

impl fmt::Display for LinearModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "linear model at t = {:.6e} s: dx/dt = A·x + B·u, y = C·x + D·u (deviations from the point)",
            self.time
        )?;
        for m in [&self.a, &self.b, &self.c, &self.d] {
            writeln!(f)?;
            write!(f, "{m}")?;
        }
        Ok(())
    }
}

impl Analysis {
    /// Linearise at `point` for the inputs and outputs named (empty `inputs`: every input of
    /// the model; empty `outputs`: the states). The matrices are the symbolic derivatives of
    /// [`algebra::linearize`] evaluated at the point; with implicit loops the paths through
    /// their unknowns are added (`dz/dx = −(∂G/∂z)⁻¹·∂G/∂x`, likewise for `u`).
    ///
    /// # Errors
    /// An unknown input or output name (with the model's names), a singular implicit loop, or
    /// a failure of the compiled model.
    pub fn linearize(
        &self,
        point: &OperatingPoint,
        inputs: &[String],
        outputs: &[String],
    ) -> Result<LinearModel, AnalysisError> {
        let model_inputs: Vec<String> = self.model.inputs.iter().map(|d| d.name.clone()).collect();
        let inputs = if inputs.is_empty() {
            model_inputs.clone()
        } else {
            inputs.to_vec()
        };
        for name in &inputs {
            if !model_inputs.contains(name) {
                return Err(unknown("input", name, &model_inputs));
            }
        }
        let state_names: Vec<String> = self.compiled.state_names().to_vec();
        let outputs = if outputs.is_empty() {
            state_names.clone()
        } else {
            outputs.to_vec()
        };
        for name in &outputs {
            if self.model.output(name).is_none() && !model_inputs.contains(name) {
                let known: Vec<&str> = (self.model.outputs.iter().map(|o| o.name.as_str()))
                    .chain(model_inputs.iter().map(String::as_str))
                    .collect();
                return Err(unknown("output", name, &known));
            }
        }
        let x = point.state_vector();
        let mut ws = self.compiled.workspace();
        let u_all = self.input_values(&x, &mut ws)?;
        // `outputs` above solved the implicit loops at the point: their unknowns are in `ws`.
        let z = ws.unknowns().to_vec();

        let mut model = self.model.clone();
        let lin = algebra::linearize(&mut model, &inputs, &outputs)?;
        let mut layout = Layout::new();
        layout.time("t")?;
        layout.states(&state_names)?;
        layout.parameters(self.compiled.parameter_names())?;
        layout.parameters(&model_inputs)?;
        layout.unknowns(self.compiled.unknown_names())?;
        let mut matrices: Vec<&SparseMatrix> = vec![&lin.a, &lin.b, &lin.c, &lin.d];
        if let Some(implicit) = &lin.implicit {
            let s = &implicit.sensitivities;
            matrices.extend([
                &s.dg_dz,
                &s.dg_dx,
                &s.df_dz,
                &implicit.dg_du,
                &implicit.dy_dz,
            ]);
        }
        let roots: Vec<(ExprId, usize)> = (matrices.iter().flat_map(|m| m.values.iter()))
            .copied()
            .enumerate()
            .map(|(k, v)| (v, k))
            .collect();
        let mut builder = ProgramBuilder::new(&model.pool);
        let function = builder.add("linearisation", &roots, &layout)?;
        let program = builder.build(&CompileConfig::with_backend(self.config.backend))?;
        let mut values = vec![0.0; roots.len()];
        let mut p = self.p_all.clone();
        p.extend(&u_all);
        let args = codegen::Args {
            t: self.time,
            x: &x,
            p: &p,
            z: &z,
        };
        program.eval(function, args, &mut values, &mut program.scratch())?;
        let mut offset = 0;
        let mut dense: Vec<DMatrix<f64>> = matrices
            .iter()
            .map(|m| {
                let mut d = DMatrix::zeros(m.rows, m.cols);
                for (k, &(r, c)) in m.pattern.iter().enumerate() {
                    d[(r as usize, c as usize)] = values[offset + k];
                }
                offset += m.nnz();
                d
            })
            .collect();
        if dense.len() == 9 {
            let (g_z, g_x, f_z, g_u, y_z) = (&dense[4], &dense[5], &dense[6], &dense[7], &dense[8]);
            let lu = g_z.clone().lu();
            let (Some(dz_dx), Some(dz_du)) = (lu.solve(g_x), lu.solve(g_u)) else {
                return Err(AnalysisError::SingularLoop {
                    unknowns: self.compiled.unknown_names().join(", "),
                });
            };
            let (a, b) = (f_z * &dz_dx, f_z * &dz_du);
            let (c, d) = (y_z * &dz_dx, y_z * &dz_du);
            dense[0] -= a;
            dense[1] -= b;
            dense[2] -= c;
            dense[3] -= d;
        }
        let dims = |names: &[String]| -> Vec<Option<Dimension>> {
            names.iter().map(|n| self.unit_of(n)).collect()
        };
        let rates: Vec<String> = state_names.iter().map(|n| format!("d{n}/dt")).collect();
        let signals = |names: &[String]| -> Vec<Signal> {
            names
                .iter()
                .map(|n| Signal {
                    name: n.clone(),
                    unit: unit_text(self.unit_of(n), false),
                    value: point.value(n).unwrap_or(f64::NAN),
                })
                .collect()
        };
        let (sx, su, sy) = (dims(&state_names), dims(&inputs), dims(&outputs));
        Ok(LinearModel {
            time: self.time,
            states: signals(&state_names),
            inputs: signals(&inputs),
            outputs: signals(&outputs),
            a: Matrix::new(
                "A = ∂f/∂x",
                (rates.clone(), sx.clone()),
                (state_names.clone(), sx.clone()),
                true,
                &dense[0],
            ),
            b: Matrix::new(
                "B = ∂f/∂u",
                (rates, sx.clone()),
                (inputs.clone(), su.clone()),
                true,
                &dense[1],
            ),
            c: Matrix::new(
                "C = ∂y/∂x",
                (outputs.clone(), sy.clone()),
                (state_names, sx),
                false,
                &dense[2],
            ),
            d: Matrix::new("D = ∂y/∂u", (outputs, sy), (inputs, su), false, &dense[3]),
        })
    }
}
