//! LaTeX forms of the equation set and the state model, for reports and papers.

use crate::equations::{EquationSet, Form};
use crate::state_model::StateModel;
use expr::latex_name;

impl EquationSet {
    /// The set as a LaTeX `align*` environment, one equation per line in the book's order,
    /// each tagged with its element's label: `P_{a} &= \frac{1}{C_{a}} \int Q_{c}\,dt + P_{a}(0)`.
    pub fn to_latex(&self) -> String {
        let pool = &self.pool;
        let mut out = String::from("\\begin{align*}\n");
        for (i, e) in self.equations.iter().enumerate() {
            let object = latex_name(&self.variables[e.object.index()].name);
            let rhs = pool.latex(e.rhs).to_string();
            let body = match e.form {
                Form::Explicit => format!("{object} &= {rhs}"),
                Form::Integral { coefficient } => {
                    let scale = coefficient.map_or(String::new(), |k| {
                        format!("\\frac{{1}}{{{}}} ", pool.latex(k))
                    });
                    format!("{object} &= {scale}\\int {rhs}\\,dt + {object}(0)")
                }
                Form::Derivative { coefficient } => format!(
                    "{object} &= {} \\frac{{d}}{{dt}}\\left({rhs}\\right)",
                    pool.latex(coefficient)
                ),
                Form::Implicit => format!("0 &= {rhs} \\quad \\text{{(implicit in }} {object})"),
            };
            let end = if i + 1 < self.equations.len() {
                " \\\\"
            } else {
                ""
            };
            out.push_str(&format!(
                "  {body} && \\text{{{}}}{end}\n",
                escape_text(&e.label)
            ));
        }
        out.push_str("\\end{align*}\n");
        if !self.prelude.is_empty() {
            out.push_str("\\begin{align*}\n");
            let n = self.prelude.len();
            for (i, d) in self.prelude.iter().enumerate() {
                let end = if i + 1 < n { " \\\\" } else { "" };
                out.push_str(&format!(
                    "  {} &= {}{end}\n",
                    latex_name(&d.name),
                    pool.latex(d.value)
                ));
            }
            out.push_str("\\end{align*}\n");
        }
        out
    }
}

impl StateModel {
    /// The reduced state equations as a LaTeX `align*` environment:
    /// `\frac{dP_{a}}{dt} &= …`, then each implicit block's residuals `0 = g(z, x)`.
    pub fn to_latex(&self) -> String {
        let pool = &self.pool;
        let mut lines: Vec<String> = self
            .states
            .iter()
            .zip(&self.rhs)
            .map(|(s, rhs)| {
                format!(
                    "\\frac{{d{}}}{{dt}} &= {}",
                    latex_name(&s.name),
                    pool.latex(*rhs)
                )
            })
            .collect();
        for block in &self.implicit {
            for g in &block.residuals {
                lines.push(format!("0 &= {}", pool.latex(*g)));
            }
        }
        format!(
            "\\begin{{align*}}\n  {}\n\\end{{align*}}\n",
            lines.join(" \\\\\n  ")
        )
    }
}

/// Escape text for `\text{…}`.
fn escape_text(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '_' | '&' | '%' | '$' | '#' | '{' | '}' => {
                out.push('\\');
                out.push(c);
            }
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use crate::fixtures;

    #[test]
    fn valve_cylinder_load_in_latex() {
        let set = fixtures::valve_cylinder_load().derive();
        let latex = set.to_latex();
        insta::assert_snapshot!(latex);
        let model = crate::reduce(&set).unwrap();
        insta::assert_snapshot!(model.to_latex());
    }

    #[test]
    fn label_text_is_escaped() {
        assert_eq!(super::escape_text("J_1 & 50%"), "J\\_1 \\& 50\\%");
    }
}
