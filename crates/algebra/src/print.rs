//! Printing the equation set like the book's tables (§5.5.4, Table 8.1), and the state model.

use crate::equations::{Equation, EquationKind, EquationSet, Form};
use expr::{ExprId, ExprPool, Node};
use std::fmt;

/// An expression as printed inside a larger form: wrapped in parentheses unless it is a
/// variable, a number or a call.
fn atom(pool: &ExprPool, id: ExprId) -> String {
    let text = pool.display(id).to_string();
    match pool.node(id) {
        Node::Var(_) | Node::Call(..) | Node::Table(..) | Node::TableSlope(..) => text,
        Node::Const(_) if !text.starts_with('-') => text,
        _ => format!("({text})"),
    }
}

impl EquationSet {
    /// One equation as the book writes it, without its label:
    /// `Pa = 1/Ca ∫ Qc dt + Pa(0)`, `Qc = Qs - Qa`, `SP = constant`.
    pub fn equation_text(&self, equation: &Equation) -> String {
        let pool = &self.pool;
        let object = &self.variables[equation.object.index()].name;
        let rhs = equation.rhs;
        match equation.form {
            Form::Explicit => {
                let same = pool.var_name(rhs) == Some(object.as_str());
                if equation.kind == EquationKind::Source && same && self.is_input(object) {
                    format!("{object} = {object}(t)")
                } else if equation.kind == EquationKind::Source && same {
                    format!("{object} = constant")
                } else {
                    format!("{object} = {}", pool.display(rhs))
                }
            }
            Form::Integral { coefficient } => {
                let scale = coefficient.map_or(String::new(), |k| format!("1/{} ", atom(pool, k)));
                format!("{object} = {scale}∫ {} dt + {object}(0)", atom(pool, rhs))
            }
            Form::Derivative { coefficient } => {
                format!(
                    "{object} = {}*d{}/dt",
                    atom(pool, coefficient),
                    atom(pool, rhs)
                )
            }
            Form::Implicit => {
                let law = match pool.node(rhs) {
                    Node::Binary(expr::BinaryOp::Sub, l, r) => {
                        format!("{} = {}", pool.display(*l), pool.display(*r))
                    }
                    _ => format!("0 = {}", pool.display(rhs)),
                };
                format!("{law}    (implicit: solved numerically for {object})")
            }
        }
    }
}

/// The set as the book prints it: each equation under its element's label, then the
/// derived-parameter prelude and the count check.
impl fmt::Display for EquationSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let width = self
            .equations
            .iter()
            .map(|e| e.label.chars().count() + 1)
            .max()
            .unwrap_or(0);
        let mut previous: Option<&str> = None;
        for e in &self.equations {
            let label = if previous == Some(e.label.as_str()) {
                String::new()
            } else {
                format!("{}:", e.label)
            };
            previous = Some(&e.label);
            writeln!(f, "{label:<width$} {}", self.equation_text(e))?;
        }
        if !self.prelude.is_empty() {
            writeln!(f)?;
            writeln!(f, "derived parameters:")?;
            for d in &self.prelude {
                writeln!(f, "  {} = {}", d.name, self.pool.display(d.value))?;
            }
        }
        writeln!(f)?;
        match self.check() {
            Ok(c) => {
                write!(
                    f,
                    "{} power variables, {} equations",
                    c.power_variables, c.power_equations
                )?;
                if c.auxiliary > 0 {
                    write!(f, " (+{} auxiliary)", c.auxiliary)?;
                }
                writeln!(f)
            }
            Err(e) => writeln!(f, "{e}"),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    //! The printed equation set of every Chapter 5 example, each checked term by term and sign
    //! by sign against the book's text (seed-bondgraphs.md §7) before it was accepted.
    //! Variable names are ASCII: `Xm_dot` is the book's Ẋm, `dPv` its ΔPv, `w…` its ω….

    use crate::derive::{DeriveConfig, PositionRequest};
    use crate::fixtures;

    /// §7.1 (Fig. 5.10, equations of §5.5.2). The book writes the Im equation first ("starting
    /// with the dominating inertia effect"); we keep §5.5.5's formal order, sources first.
    /// Erratum: the book's "causal bar being away from Im" for the Rf equation should read "away
    /// from Rf" (the Rf bond's bar is at the junction); our `Ff = Kf*Xm_dot` is that form.
    /// The book's `Fa = ?` is the external input: `Fa = Fa(t)`.
    #[test]
    fn inertia_load_with_friction() {
        let set = fixtures::inertia_load().derive();
        insta::assert_snapshot!(set.to_string(), @r"
        source IN:     Fa = Fa(t)
        Im:            Xm_dot = 1/Im ∫ Fm dt + Xm_dot(0)
        Rf:            Ff = Kf*Xm_dot
        1-junction J1: Fm = Fa - Ff

        4 power variables, 4 equations
        ");
    }

    /// §7.2 (Fig. 5.7). The book prints no equations here; these match the set the seed
    /// derives from the book's rules. The effort labels `F` and `F1` of bonds b4 and b6 are
    /// illegible in the figure (the seed's guesses), and the OCR's `Fo` on b8 is taken as `Fa`.
    #[test]
    fn detailed_cylinder() {
        let set = fixtures::detailed_cylinder().derive();
        insta::assert_snapshot!(set.to_string(), @r"
        source IN:      Q = Q(t)
        source OUT:     Fa = Fa(t)
        Ia:             Xa_dot = 1/Ia ∫ F2 dt + Xa_dot(0)
        Ca:             P = 1/Ca ∫ Qc dt + P(0)
        Rfa:            Ffa = Kfa*Xa_dot
        TF:             F = P*A
                        Qa = Xa_dot*A
        0-junction J0:  Qc = Q - Qa
        1-junction J1a: F1 = F - Ffa
        1-junction J1b: F2 = F1 - Fa

        10 power variables, 10 equations
        ");
    }

    /// §7.3 (Fig. 5.8). The book prints no equations; these match the seed's derived set term
    /// by term (`Sw = K·E` and `i = K·Ti` from the GY with both strokes at it, `Ti = Rω(Δω)`
    /// the slip law). The slip element's symbol is garbled in the OCR (`R~`, `Re`…): it is Rω.
    #[test]
    fn induction_motor() {
        let set = fixtures::induction_motor().derive();
        insta::assert_snapshot!(set.to_string(), @r"
        source SE:      E = constant
        source OUT:     wo = wo(t)
        Ix:             wx = 1/Ix ∫ Tx dt + wx(0)
        Ck:             To = 1/Ck ∫ wk dt + To(0)
        Rw:             Ti = Kw*dw
        Rf:             Tf = Kf*wx
        GY:             Sw = E*K
                        i = Ti*K
        0-junction J0a: dw = Sw - wx
        1-junction J1a: T6 = Ti - Tf
        1-junction J1b: Tx = T6 - To
        0-junction J0b: wk = wx - wo

        12 power variables, 12 equations
        ");
    }

    /// §7.4 (Fig. 5.11, equations 1–8 of §5.5.3): the book works back from the load; the
    /// terms and signs are the book's, in §5.5.5's order. `Qs = ?` (from the next upstream
    /// component) is the input `Qs = Qs(t)`.
    #[test]
    fn cylinder_load() {
        let set = fixtures::cylinder_load().derive();
        insta::assert_snapshot!(set.to_string(), @r"
        source IN:     Qs = Qs(t)
        Im:            Xm_dot = 1/Im ∫ Fm dt + Xm_dot(0)
        Ca:            Pa = 1/Ca ∫ Qc dt + Pa(0)
        Rf:            Ff = Kf*Xm_dot
        TF:            Fa = Pa*A
                       Qa = Xm_dot*A
        0-junction J0: Qc = Qs - Qa
        1-junction J1: Fm = Fa - Ff

        8 power variables, 8 equations
        ");
    }

    /// §7.5 (Fig. 5.12d, §5.5.4): exactly the book's ten equations, in its order (sources, I,
    /// C, R, TF, junctions left to right), term by term and sign by sign. The Rv law's
    /// `sgn ΔPv·|ΔPv|^0.5` (lost in the OCR, reconstructed from eq. 5.3 and eq. 7.20) is our
    /// `ssqrt(dPv)`; the capacitance `Ca = V0/B` is a derived parameter.
    #[test]
    fn valve_cylinder_load() {
        let set = fixtures::valve_cylinder_load().derive();
        insta::assert_snapshot!(set.to_string(), @r"
        source SP:      SP = constant
        Im:             Xm_dot = 1/Im ∫ Fm dt + Xm_dot(0)
        Ca:             Pa = 1/Ca ∫ Qc dt + Pa(0)
        Rf:             Ff = Kf*Xm_dot
        Rv:             Qs = K*xv*ssqrt(dPv)
        TF:             Fa = Pa*A
                        Qa = Xm_dot*A
        1-junction J1L: dPv = SP - Pa
        0-junction J0:  Qc = Qs - Qa
        1-junction J1R: Fm = Fa - Ff

        derived parameters:
          Ca = V0/B

        10 power variables, 10 equations
        ");
    }

    /// The book's auxiliary equation `Xm = ∫Ẋm dt` (the desired primary response).
    #[test]
    fn valve_cylinder_load_with_position() {
        let config = DeriveConfig {
            positions: vec![PositionRequest {
                element: "Im".into(),
                name: "Xm".into(),
            }],
        };
        let set = fixtures::valve_cylinder_load().derive_with(&config);
        let text = set.to_string();
        assert!(
            text.contains("auxiliary:      Xm = ∫ Xm_dot dt + Xm(0)\n"),
            "{text}"
        );
        assert!(
            text.ends_with("10 power variables, 10 equations (+1 auxiliary)\n"),
            "{text}"
        );
    }
}
