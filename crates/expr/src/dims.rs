//! Dimensional analysis of expressions: the SI dimension an expression has, given the
//! dimensions of its variables, and the first inconsistency (adding a pressure to a flow).

use crate::node::{BinaryOp, ExprId, Func, Node};
use crate::pool::ExprPool;
use crate::units::Dimension;
use thiserror::Error;

/// What is known of an expression's dimension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// A definite dimension.
    Known(Dimension),
    /// A bare number: dimensionless where it multiplies, whatever its partner is where it adds
    /// (`x + 0`, `if(c, x, 0)`).
    Number,
    /// Nothing is known (a variable without a dimension, a table lookup).
    Unknown,
}

/// Two parts of an expression that must have one dimension do not.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("`{left}` is {left_dimension} but `{right}` is {right_dimension}")]
pub struct DimensionError {
    /// The first operand, printed.
    pub left: String,
    /// Its dimension.
    pub left_dimension: Dimension,
    /// The second operand, printed.
    pub right: String,
    /// Its dimension.
    pub right_dimension: Dimension,
}

impl Dim {
    /// The dimension where one is known.
    pub fn known(self) -> Option<Dimension> {
        match self {
            Dim::Known(d) => Some(d),
            Dim::Number | Dim::Unknown => None,
        }
    }

    fn factor(self) -> Option<Dimension> {
        match self {
            Dim::Known(d) => Some(d),
            Dim::Number => Some(Dimension::DIMENSIONLESS),
            Dim::Unknown => None,
        }
    }
}

impl ExprPool {
    /// The dimension of `id`, given the dimensions of variables (`None`: unknown).
    ///
    /// Sums, `min`/`max`, comparisons and the branches of `if` must agree; products and
    /// quotients combine; `sqrt` and `ssqrt` halve the exponents; `^` needs a constant exponent;
    /// `sign`, `exp`, `ln`, trigonometric functions and comparisons are dimensionless; `step` and
    /// `ramp` take the dimension of their `from`/`to` values, `sine` that of its amplitude.
    /// Bare numbers adapt to what they are added to. Tables are of unknown dimension.
    pub fn dimension_of(
        &self,
        id: ExprId,
        env: &dyn Fn(&str) -> Option<Dimension>,
    ) -> Result<Dim, DimensionError> {
        let order = self.reachable(&[id]);
        let mut dims: std::collections::HashMap<ExprId, Dim> =
            std::collections::HashMap::with_capacity(order.len());
        for node_id in order {
            let get = |c: ExprId| dims.get(&c).copied().unwrap_or(Dim::Unknown);
            let dim = match self.node(node_id) {
                Node::Const(_) => Dim::Number,
                Node::Var(name) => env(name).map_or(Dim::Unknown, Dim::Known),
                Node::Neg(a) => get(*a),
                Node::Binary(op, a, b) => self.binary_dim(*op, (*a, get(*a)), (*b, get(*b)))?,
                Node::Compare(_, a, b) => {
                    self.unify((*a, get(*a)), (*b, get(*b)))?;
                    Dim::Known(Dimension::DIMENSIONLESS)
                }
                Node::If(_, a, b) => self.unify((*a, get(*a)), (*b, get(*b)))?,
                Node::Call(func, args) => {
                    let args: Vec<(ExprId, Dim)> = args.iter().map(|&a| (a, get(a))).collect();
                    self.call_dim(*func, &args)?
                }
                Node::Table(..) | Node::TableSlope(..) => Dim::Unknown,
            };
            dims.insert(node_id, dim);
        }
        Ok(dims.get(&id).copied().unwrap_or(Dim::Unknown))
    }

    fn unify(&self, a: (ExprId, Dim), b: (ExprId, Dim)) -> Result<Dim, DimensionError> {
        Ok(match (a.1, b.1) {
            (Dim::Known(x), Dim::Known(y)) if x != y => {
                return Err(DimensionError {
                    left: self.display(a.0).to_string(),
                    left_dimension: x,
                    right: self.display(b.0).to_string(),
                    right_dimension: y,
                });
            }
            (Dim::Known(x), _) | (_, Dim::Known(x)) => Dim::Known(x),
            (Dim::Unknown, _) | (_, Dim::Unknown) => Dim::Unknown,
            (Dim::Number, Dim::Number) => Dim::Number,
        })
    }

    fn binary_dim(
        &self,
        op: BinaryOp,
        a: (ExprId, Dim),
        b: (ExprId, Dim),
    ) -> Result<Dim, DimensionError> {
        let combine = |f: fn(Dimension, Dimension) -> Option<Dimension>| match (a.1, b.1) {
            (Dim::Number, Dim::Number) => Dim::Number,
            _ => match (a.1.factor(), b.1.factor()) {
                (Some(x), Some(y)) => f(x, y).map_or(Dim::Unknown, Dim::Known),
                _ => Dim::Unknown,
            },
        };
        Ok(match op {
            BinaryOp::Add | BinaryOp::Sub => self.unify(a, b)?,
            BinaryOp::Mul => combine(Dimension::checked_mul),
            BinaryOp::Div => combine(Dimension::checked_div),
            BinaryOp::Pow => self.pow_dim(a.1, b.0),
        })
    }

    fn pow_dim(&self, base: Dim, exponent: ExprId) -> Dim {
        match (base, self.const_value(exponent)) {
            (Dim::Number, _) => Dim::Number,
            (Dim::Known(d), Some(e)) => d.checked_pow(e).map_or(Dim::Unknown, Dim::Known),
            _ => Dim::Unknown,
        }
    }

    fn call_dim(&self, func: Func, args: &[(ExprId, Dim)]) -> Result<Dim, DimensionError> {
        let arg = |i: usize| args.get(i).copied().unwrap_or((ExprId(0), Dim::Unknown));
        let half = |d: Dim| match d {
            Dim::Known(x) => x.checked_pow_halves(1).map_or(Dim::Unknown, Dim::Known),
            other => other,
        };
        Ok(match func {
            Func::Sqrt | Func::Ssqrt => half(arg(0).1),
            Func::Abs => arg(0).1,
            Func::Min | Func::Max => {
                let mut acc = arg(0);
                for &next in &args[1.min(args.len())..] {
                    acc = (next.0, self.unify(acc, next)?);
                }
                acc.1
            }
            Func::Pow => self.pow_dim(arg(0).1, arg(1).0),
            Func::Step => self.unify(arg(2), arg(3))?,
            Func::Ramp => self.unify(arg(3), arg(4))?,
            Func::Sine => self.unify(arg(1), arg(4))?,
            Func::Sign
            | Func::Exp
            | Func::Ln
            | Func::Sin
            | Func::Cos
            | Func::Tan
            | Func::Tanh
            | Func::Atan2 => Dim::Known(Dimension::DIMENSIONLESS),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dim_of(text: &str) -> Result<Dim, DimensionError> {
        let mut pool = ExprPool::new();
        let id = pool.parse(text).unwrap();
        let env = |name: &str| match name {
            "K" => crate::units::parse_unit("m^2/s/Pa^0.5")
                .ok()
                .map(|u| u.dimension),
            "Xv" | "x" => Some(Dimension::LENGTH),
            "dP" | "Pa" | "SP" => Some(Dimension::PRESSURE),
            "A" => Some(Dimension::AREA),
            "v" => Some(Dimension::VELOCITY),
            "Q" => Some(Dimension::VOLUME_FLOW),
            "t" => Some(Dimension::TIME),
            _ => None,
        };
        pool.dimension_of(id, &env)
    }

    #[test]
    fn orifice_law_gives_a_volume_flow() {
        assert_eq!(
            dim_of("K*Xv*ssqrt(dP)"),
            Ok(Dim::Known(Dimension::VOLUME_FLOW))
        );
        assert_eq!(
            dim_of("K*Xv*sqrt(abs(dP))*sign(dP)").unwrap().known(),
            Some(Dimension::VOLUME_FLOW)
        );
    }

    #[test]
    fn products_quotients_and_powers_combine() {
        assert_eq!(dim_of("Pa*A").unwrap().known(), Some(Dimension::FORCE));
        assert_eq!(dim_of("A*v").unwrap().known(), Some(Dimension::VOLUME_FLOW));
        assert_eq!(
            dim_of("1/A").unwrap().known(),
            Dimension::AREA.checked_pow(-1.0)
        );
        assert_eq!(dim_of("x^2").unwrap().known(), Some(Dimension::AREA));
        assert_eq!(dim_of("2*x + 0").unwrap().known(), Some(Dimension::LENGTH));
    }

    #[test]
    fn inputs_take_the_dimension_of_their_values() {
        assert_eq!(
            dim_of("step(t, 0.01, 0, Xv)").unwrap().known(),
            Some(Dimension::LENGTH)
        );
        assert_eq!(
            dim_of("if(Pa > SP, Q, 0)").unwrap().known(),
            Some(Dimension::VOLUME_FLOW)
        );
        assert_eq!(dim_of("ramp(t, 0, 1, 0, 2)"), Ok(Dim::Number));
    }

    #[test]
    fn unknowns_stay_unknown() {
        assert_eq!(dim_of("mystery*Pa"), Ok(Dim::Unknown));
        assert_eq!(
            dim_of("mystery + Pa").unwrap().known(),
            Some(Dimension::PRESSURE)
        );
    }

    #[test]
    fn adding_a_pressure_to_a_flow_is_an_error_naming_both() {
        let err = dim_of("Pa + Q").unwrap_err();
        assert_eq!(err.left, "Pa");
        assert_eq!(err.right, "Q");
        assert_eq!(err.to_string(), "`Pa` is Pa but `Q` is m^3·s^-1");
        assert!(dim_of("max(Pa, v)").is_err());
        assert!(dim_of("if(Pa > Q, 1, 0)").is_err());
    }
}
