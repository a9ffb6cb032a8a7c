//! Symbolic differentiation; the rules are in the [crate docs](crate#symbolic-derivatives).

use crate::node::{BinaryOp, ExprId, Func, Node};
use crate::pool::ExprPool;
use std::collections::HashMap;

impl ExprPool {
    /// The derivative of `id` with respect to variable `var`, simplified.
    ///
    /// See the [module docs](crate#symbolic-derivatives) for the piecewise rules.
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("x^3 + sin(2*x) + abs(x)").unwrap();
    /// let d = pool.diff(e, "x");
    /// assert_eq!(pool.display(d).to_string(), "3*x^2 + sign(x) + 2*cos(2*x)");
    /// ```
    pub fn diff(&mut self, id: ExprId, var: &str) -> ExprId {
        self.diff_all(&[id], var)[0]
    }

    /// The simplified derivatives of several roots with respect to `var`, sharing the work.
    ///
    /// The roots are simplified first, then differentiated, then the derivatives simplified.
    pub fn diff_all(&mut self, roots: &[ExprId], var: &str) -> Vec<ExprId> {
        let roots = self.simplify_all(roots);
        let mut memo = HashMap::new();
        self.derive_into(&roots, var, &mut memo);
        let raw: Vec<ExprId> = roots
            .iter()
            .map(|r| memo.get(r).copied().unwrap_or(*r))
            .collect();
        self.simplify_all(&raw)
    }

    /// Fill `memo` with the (unsimplified) derivative of every node reachable from `roots`.
    fn derive_into(&mut self, roots: &[ExprId], var: &str, memo: &mut HashMap<ExprId, ExprId>) {
        for id in self.reachable(roots) {
            if memo.contains_key(&id) {
                continue;
            }
            let d = self.derive_node(id, var, memo);
            memo.insert(id, d);
        }
    }

    fn derive_node(&mut self, id: ExprId, var: &str, memo: &mut HashMap<ExprId, ExprId>) -> ExprId {
        let node = self.node(id).clone();
        let d = |c: &ExprId| memo.get(c).copied().unwrap_or(*c);
        match node {
            Node::Const(_) | Node::Compare(..) | Node::TableSlope(..) => self.num(0.0),
            Node::Var(name) => self.num(if name == var { 1.0 } else { 0.0 }),
            Node::Neg(a) => {
                let da = d(&a);
                self.d_neg(da)
            }
            Node::Binary(op, a, b) => {
                let (da, db) = (d(&a), d(&b));
                match op {
                    BinaryOp::Add => self.d_add(da, db),
                    BinaryOp::Sub => self.d_sub(da, db),
                    BinaryOp::Mul => {
                        let l = self.d_mul(da, b);
                        let r = self.d_mul(a, db);
                        self.d_add(l, r)
                    }
                    BinaryOp::Div => {
                        // (da·b − a·db) / b²
                        let l = self.d_mul(da, b);
                        let r = self.d_mul(a, db);
                        let n = self.d_sub(l, r);
                        let two = self.num(2.0);
                        let b2 = self.pow(b, two);
                        self.d_div(n, b2)
                    }
                    BinaryOp::Pow => self.d_pow(a, b, da, db),
                }
            }
            Node::If(c, a, b) => {
                let (da, db) = (d(&a), d(&b));
                if self.is_zero(da) && self.is_zero(db) {
                    da
                } else {
                    self.if_(c, da, db)
                }
            }
            Node::Table(t, x) => {
                let dx = d(&x);
                let slope = self.table_slope(t, x);
                self.d_mul(slope, dx)
            }
            Node::Call(func, args) => {
                let dargs: Vec<ExprId> = args.iter().map(d).collect();
                self.derive_call(func, &args, &dargs, var, memo)
            }
        }
    }

    fn derive_call(
        &mut self,
        func: Func,
        args: &[ExprId],
        dargs: &[ExprId],
        var: &str,
        memo: &mut HashMap<ExprId, ExprId>,
    ) -> ExprId {
        let (a, da) = (args[0], dargs[0]);
        let two = self.num(2.0);
        // Most rules are `f'(a)·da`; compute f'(a) unless the rule is different.
        let outer = match func {
            Func::Sqrt => {
                let s = self.call1(Func::Sqrt, a);
                let den = self.mul(two, s);
                return self.d_div(da, den);
            }
            Func::Ssqrt => {
                let abs = self.call1(Func::Abs, a);
                let s = self.call1(Func::Sqrt, abs);
                let den = self.mul(two, s);
                return self.d_div(da, den);
            }
            Func::Abs => self.call1(Func::Sign, a),
            Func::Sign => return self.num(0.0),
            Func::Exp => self.call1(Func::Exp, a),
            Func::Ln => return self.d_div(da, a),
            Func::Sin => self.call1(Func::Cos, a),
            Func::Cos => {
                let s = self.call1(Func::Sin, a);
                self.neg(s)
            }
            Func::Tan => {
                let c = self.call1(Func::Cos, a);
                let c2 = self.pow(c, two);
                return self.d_div(da, c2);
            }
            Func::Tanh => {
                let t = self.call1(Func::Tanh, a);
                let t2 = self.pow(t, two);
                let one = self.num(1.0);
                self.sub(one, t2)
            }
            Func::Atan2 => {
                // d atan2(y, x) = (x·dy − y·dx) / (x² + y²)
                let (y, x, dy, dx) = (args[0], args[1], dargs[0], dargs[1]);
                let l = self.d_mul(x, dy);
                let r = self.d_mul(y, dx);
                let n = self.d_sub(l, r);
                let x2 = self.pow(x, two);
                let y2 = self.pow(y, two);
                let den = self.add(x2, y2);
                return self.d_div(n, den);
            }
            Func::Pow => return self.d_pow(args[0], args[1], dargs[0], dargs[1]),
            Func::Min | Func::Max => return self.d_min_max(func, args, dargs),
            Func::Step => {
                // step(t, t0, from, to) = if(t < t0, from, to); the jump has no derivative.
                let c = self.compare(crate::CmpOp::Lt, args[0], args[1]);
                let (df, dt) = (dargs[2], dargs[3]);
                return if self.is_zero(df) && self.is_zero(dt) {
                    df
                } else {
                    self.if_(c, df, dt)
                };
            }
            Func::Ramp | Func::Sine => {
                let expanded = self.expand_input(func, args);
                self.derive_into(&[expanded], var, memo);
                return memo.get(&expanded).copied().unwrap_or(expanded);
            }
        };
        self.d_mul(outer, da)
    }

    /// `ramp` and `sine` as plain expressions (the same values `func::ramp`/`func::sine` give).
    fn expand_input(&mut self, func: Func, args: &[ExprId]) -> ExprId {
        if func == Func::Ramp {
            let (t, t0, duration, from, to) = (args[0], args[1], args[2], args[3], args[4]);
            let before = self.compare(crate::CmpOp::Lt, t, t0);
            let end = self.add(t0, duration);
            let after = self.compare(crate::CmpOp::Ge, t, end);
            let rise = self.sub(to, from);
            let elapsed = self.sub(t, t0);
            let m = self.mul(rise, elapsed);
            let frac = self.div(m, duration);
            let on_ramp = self.add(from, frac);
            let inner = self.if_(after, to, on_ramp);
            self.if_(before, from, inner)
        } else {
            let (t, amplitude, frequency, phase, offset) =
                (args[0], args[1], args[2], args[3], args[4]);
            let tau = self.num(std::f64::consts::TAU);
            let w = self.mul(tau, frequency);
            let wt = self.mul(w, t);
            let angle = self.add(wt, phase);
            let s = self.call1(Func::Sin, angle);
            let wave = self.mul(amplitude, s);
            self.add(offset, wave)
        }
    }

    fn d_min_max(&mut self, func: Func, args: &[ExprId], dargs: &[ExprId]) -> ExprId {
        let op = if func == Func::Min {
            crate::CmpOp::Le
        } else {
            crate::CmpOp::Ge
        };
        let (mut acc, mut dacc) = (args[0], dargs[0]);
        for (&b, &db) in args[1..].iter().zip(&dargs[1..]) {
            let c = self.compare(op, acc, b);
            dacc = if self.is_zero(dacc) && self.is_zero(db) {
                dacc
            } else {
                self.if_(c, dacc, db)
            };
            acc = self.call(func, &[acc, b]);
        }
        dacc
    }

    fn d_pow(&mut self, a: ExprId, b: ExprId, da: ExprId, db: ExprId) -> ExprId {
        let one = self.num(1.0);
        if self.is_zero(db) {
            // b·a^(b−1)·da
            let bm1 = self.sub(b, one);
            let p = self.pow(a, bm1);
            let bp = self.mul(b, p);
            return self.d_mul(bp, da);
        }
        if self.is_zero(da) && self.is_zero(a) {
            // 0^b is 0 (b > 0) or infinite (b < 0): no slope where it is finite.
            return self.num(0.0);
        }
        // ln|a| rather than ln(a): the same for a > 0, and for a < 0 (where a^b is only defined
        // at integer b) it gives the right slope wherever db is 0 at run time.
        let ab = self.pow(a, b);
        let abs = self.call1(Func::Abs, a);
        let ln = self.call1(Func::Ln, abs);
        if self.is_zero(da) {
            // a^b·ln|a|·db
            let l = self.mul(ab, ln);
            return self.d_mul(l, db);
        }
        // a^b·(db·ln|a| + b·da/a)
        let l = self.d_mul(db, ln);
        let bda = self.d_mul(b, da);
        let r = self.d_div(bda, a);
        let s = self.d_add(l, r);
        self.d_mul(ab, s)
    }

    fn is_zero(&self, id: ExprId) -> bool {
        self.const_value(id) == Some(0.0)
    }

    fn d_add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if self.is_zero(a) {
            b
        } else if self.is_zero(b) {
            a
        } else {
            self.add(a, b)
        }
    }

    fn d_sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if self.is_zero(b) {
            a
        } else if self.is_zero(a) {
            self.neg(b)
        } else {
            self.sub(a, b)
        }
    }

    fn d_neg(&mut self, a: ExprId) -> ExprId {
        if self.is_zero(a) { a } else { self.neg(a) }
    }

    fn d_mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if self.is_zero(a) || self.const_value(b) == Some(1.0) {
            a
        } else if self.is_zero(b) || self.const_value(a) == Some(1.0) {
            b
        } else {
            self.mul(a, b)
        }
    }

    fn d_div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        if self.is_zero(a) || self.const_value(b) == Some(1.0) {
            a
        } else {
            self.div(a, b)
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::print::tests::{VARS, build, pool_with_table, seeded, tree};
    use proptest::prelude::*;

    fn d(text: &str, var: &str) -> String {
        let mut p = ExprPool::new();
        p.define_table("cd", vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 3.0])
            .unwrap();
        let id = p.parse(text).unwrap();
        let dd = p.diff(id, var);
        p.display(dd).to_string()
    }

    #[test]
    fn rules() {
        let cases = [
            ("x", "1"),
            ("y", "0"),
            ("3*x^2", "6*x"),
            ("x*y", "y"),
            ("x/y", "1/y"),
            ("y/x", "-y/x^2"),
            ("-x", "-1"),
            ("sqrt(x)", "1/(2*sqrt(x))"),
            ("ssqrt(x)", "1/(2*sqrt(abs(x)))"),
            ("K*xv*ssqrt(Ps - x)", "-K*xv/(2*sqrt(abs(Ps - x)))"),
            ("abs(x)", "sign(x)"),
            ("sign(x)", "0"),
            ("exp(2*x)", "2*exp(2*x)"),
            ("ln(x)", "1/x"),
            ("sin(x)", "cos(x)"),
            ("cos(x)", "-sin(x)"),
            ("tan(x)", "1/cos(x)^2"),
            ("tanh(x)", "1 - tanh(x)^2"),
            ("atan2(y, x)", "-y/(x^2 + y^2)"),
            ("2^x", "0.6931471805599453*2^x"),
            ("x^y", "y*x^(y - 1)"),
            ("pow(x, x)", "x^x*(ln(abs(x)) + 1)"),
            ("min(x, y)", "if(x <= y, 1, 0)"),
            (
                "max(x, 2*x, 1)",
                "if(max(1, x) >= 2*x, if(1 >= x, 0, 1), 2)",
            ),
            ("if(x > 0, x^2, -x)", "if(x > 0, 2*x, -1)"),
            ("x < 1", "0"),
            ("cd(x^2)", "2*x*cd'(x^2)"),
            ("cd'(x)", "0"),
            ("step(t, 1, x, 2*x)", "if(t < 1, 1, 2)"),
            (
                "ramp(t, 1, 2, 0, x)",
                "if(t < 1, 0, if(t >= 3, 1, (t - 1)/2))",
            ),
            ("ramp(x, 1, 2, 0, 4)", "if(x < 1, 0, if(x >= 3, 0, 2))"),
            (
                "sine(x, 2, 50, 0, 1)",
                "628.3185307179587*cos(314.1592653589793*x)",
            ),
        ];
        let wrong: Vec<String> = cases
            .iter()
            .filter(|(text, expected)| d(text, "x") != *expected)
            .map(|(text, expected)| {
                format!("d/dx {text}: expected {expected}, got {}", d(text, "x"))
            })
            .collect();
        assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    }

    #[test]
    fn shared_subexpressions_are_differentiated_once() {
        let mut p = ExprPool::new();
        let mut e = p.var("x");
        for _ in 0..200 {
            e = p.mul(e, e);
        }
        let d = p.diff(e, "x");
        let v = p.eval(d, &|_| Some(1.0)).unwrap();
        assert_eq!(v, 2f64.powi(200));
    }

    fn central(p: &ExprPool, id: ExprId, point: [f64; 4], h: f64) -> f64 {
        let at = |x: f64| {
            let vars = |n: &str| match n {
                "x" => Some(x),
                _ => VARS.iter().position(|v| *v == n).map(|i| point[i]),
            };
            p.eval(id, &vars).unwrap()
        };
        (at(point[0] + h) - at(point[0] - h)) / (2.0 * h)
    }

    /// Whether some `a^b` with a non-constant `b` has `a = 0` at the point: there
    /// `a^b·ln(a)·db` is NaN although `0^b` is flat (a documented limitation).
    fn zero_base_of_variable_power(
        p: &ExprPool,
        id: ExprId,
        vars: &dyn Fn(&str) -> Option<f64>,
    ) -> bool {
        p.reachable(&[id]).into_iter().any(|n| match p.node(n) {
            Node::Binary(BinaryOp::Pow, a, b) => {
                p.const_value(*b).is_none() && p.eval(*a, vars) == Ok(0.0)
            }
            Node::Call(Func::Pow, args) => {
                p.const_value(args[1]).is_none() && p.eval(args[0], vars) == Ok(0.0)
            }
            _ => false,
        })
    }

    proptest! {
        #![proptest_config(seeded(1500))]

        /// Symbolic derivatives agree with central finite differences wherever the function is
        /// smooth near the point (two step sizes agree).
        #[test]
        fn derivatives_match_finite_differences(t in tree(), point in proptest::array::uniform4(-3.0..3.0f64)) {
            let mut p = pool_with_table();
            let id = build(&mut p, &t);
            let d = p.diff(id, "x");
            let vars = |n: &str| VARS.iter().position(|v| *v == n).map(|i| point[i]);
            let f = p.eval(id, &vars).unwrap();
            let sym = p.eval(d, &vars).unwrap();
            let h = 1e-5 * (1.0 + point[0].abs());
            let (fd1, fd2) = (central(&p, id, point, h), central(&p, id, point, h / 2.0));
            let smooth = f.is_finite() && f.abs() < 1e6 && fd1.is_finite() && fd2.is_finite()
                && (fd1 - fd2).abs() <= 1e-6 * (1.0 + fd1.abs());
            if smooth && !(sym.is_nan() && zero_base_of_variable_power(&p, id, &vars)) {
                prop_assert!(
                    (sym - fd2).abs() <= 1e-4 * (1.0 + fd2.abs()),
                    "d/dx {} = {} gives {} but finite differences give {}", p.display(id), p.display(d), sym, fd2
                );
            }
        }
    }
}
