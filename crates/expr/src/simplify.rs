//! The simplifier; the rules and the NaN policy are in the [crate docs](crate#simplifier).

use crate::func;
use crate::node::{BinaryOp, CmpOp, ExprId, Func, Node};
use crate::pool::ExprPool;
use std::cmp::Ordering;
use std::collections::HashMap;

/// A product `coef · Π base^exponent`, with the bases in canonical order.
struct Product {
    coef: f64,
    factors: Vec<(ExprId, f64)>,
}

/// The factors of a product: each base with its exponent.
type Factors = Vec<(ExprId, f64)>;

/// A sum `constant + Σ coef · term`, one entry per distinct term.
struct Sum {
    constant: f64,
    terms: Vec<(f64, Factors)>,
}

fn is_integer(e: f64) -> bool {
    e.fract() == 0.0
}

/// The kind order of [`ExprPool::canonical_cmp`]: sums sort after other factors, so products
/// read `B*(Qi - Qo)`.
fn rank(node: &Node) -> u8 {
    match node {
        Node::Const(_) => 0,
        Node::Var(_) => 1,
        Node::Table(..) => 2,
        Node::TableSlope(..) => 3,
        Node::Call(..) => 4,
        Node::Binary(BinaryOp::Mul | BinaryOp::Div | BinaryOp::Pow, ..) => 5,
        Node::Neg(_) => 6,
        Node::Binary(BinaryOp::Add | BinaryOp::Sub, ..) => 7,
        Node::Compare(..) => 8,
        Node::If(..) => 9,
    }
}

impl ExprPool {
    /// The canonical structural order used for operands: constants, variables (by name),
    /// tables, calls, products and powers, negations, sums, comparisons, `if`; then by
    /// contents, argument by argument.
    pub fn canonical_cmp(&self, a: ExprId, b: ExprId) -> Ordering {
        let mut stack = vec![(a, b)];
        while let Some((x, y)) = stack.pop() {
            if x == y {
                continue;
            }
            let (nx, ny) = (self.node(x), self.node(y));
            let head = rank(nx).cmp(&rank(ny)).then_with(|| match (nx, ny) {
                (Node::Const(p), Node::Const(q)) => {
                    f64::from_bits(*p).total_cmp(&f64::from_bits(*q))
                }
                (Node::Var(p), Node::Var(q)) => p.cmp(q),
                (Node::Binary(p, ..), Node::Binary(q, ..)) => p.cmp(q),
                (Node::Compare(p, ..), Node::Compare(q, ..)) => p.cmp(q),
                (Node::Call(f, p), Node::Call(g, q)) => f.cmp(g).then(p.len().cmp(&q.len())),
                (Node::Table(p, _), Node::Table(q, _))
                | (Node::TableSlope(p, _), Node::TableSlope(q, _)) => p.cmp(q),
                _ => Ordering::Equal,
            });
            if head != Ordering::Equal {
                return head;
            }
            let (cx, cy): (Vec<ExprId>, Vec<ExprId>) =
                (nx.children().collect(), ny.children().collect());
            stack.extend(cx.into_iter().zip(cy).rev());
        }
        Ordering::Equal
    }

    fn cmp_factors(&self, a: &[(ExprId, f64)], b: &[(ExprId, f64)]) -> Ordering {
        for ((x, ex), (y, ey)) in a.iter().zip(b) {
            let o = self.canonical_cmp(*x, *y).then_with(|| ey.total_cmp(ex));
            if o != Ordering::Equal {
                return o;
            }
        }
        a.len().cmp(&b.len())
    }

    /// `v` as a simplified constant: `-(c)` for negative values, `0` for `-0.0`.
    fn number(&mut self, v: f64) -> ExprId {
        if v == 0.0 {
            self.num(0.0)
        } else if v < 0.0 {
            let c = self.num(-v);
            self.neg(c)
        } else {
            self.num(v)
        }
    }

    /// The value of `c` or `-(c)`.
    fn const_of(&self, id: ExprId) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(*bits)),
            Node::Neg(a) => self.const_value(*a).map(|v| -v),
            _ => None,
        }
    }

    /// Simplify `id` (see the [module docs](crate#simplifier) for what is and is not done).
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("-(Qa - Qs)/Ca + 0*x").unwrap();
    /// let s = pool.simplify(e);
    /// assert_eq!(pool.display(s).to_string(), "(Qs - Qa)/Ca");
    /// let e = pool.parse("2*x + 3*x - x*x/x^3").unwrap();
    /// let s = pool.simplify(e);
    /// assert_eq!(pool.display(s).to_string(), "5*x - 1/x");
    /// ```
    pub fn simplify(&mut self, id: ExprId) -> ExprId {
        self.simplify_all(&[id])[0]
    }

    /// [`simplify`](Self::simplify) several roots, sharing the work.
    pub fn simplify_all(&mut self, roots: &[ExprId]) -> Vec<ExprId> {
        let order = self.reachable(roots);
        let mut memo: HashMap<ExprId, ExprId> = HashMap::with_capacity(order.len());
        for id in order {
            let node = self
                .node(id)
                .map_children(|c| memo.get(&c).copied().unwrap_or(c));
            let new = self.simplify_node(node);
            memo.insert(id, new);
        }
        roots
            .iter()
            .map(|r| memo.get(r).copied().unwrap_or(*r))
            .collect()
    }

    /// Simplify one node whose children are already simplified.
    fn simplify_node(&mut self, node: Node) -> ExprId {
        match node {
            Node::Const(bits) => self.number(f64::from_bits(bits)),
            Node::Var(_) => self.intern(node),
            Node::Neg(_)
            | Node::Binary(BinaryOp::Add | BinaryOp::Sub | BinaryOp::Mul | BinaryOp::Div, ..) => {
                let raw = self.intern(node);
                self.algebraic(raw).unwrap_or(raw)
            }
            Node::Binary(BinaryOp::Pow, a, b) => self.simplify_pow(a, b),
            Node::Call(func, args) => self.simplify_call(func, args),
            Node::Compare(op, a, b) => self.simplify_compare(op, a, b),
            Node::If(c, a, b) => match self.const_of(c) {
                Some(v) if v != 0.0 => a,
                Some(_) => b,
                None if a == b => a,
                None => self.if_(c, a, b),
            },
            Node::Table(t, x) => match self.const_of(x) {
                Some(v) => {
                    let y = self.table(t).lookup(v);
                    self.number(y)
                }
                None => self.table_lookup(t, x),
            },
            Node::TableSlope(t, x) => match self.const_of(x) {
                Some(v) => {
                    let y = self.table(t).slope(v);
                    self.number(y)
                }
                None => self.table_slope(t, x),
            },
        }
    }

    /// Flatten `raw` into a sum of products and rebuild it canonically; `None` if a
    /// coefficient is not finite (then the node is kept as it is).
    fn algebraic(&mut self, raw: ExprId) -> Option<ExprId> {
        let sum = self.as_sum(raw)?;
        Some(self.build_sum(sum, 0))
    }

    fn simplify_pow(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let (ca, cb) = (self.const_of(a), self.const_of(b));
        if let (Some(x), Some(y)) = (ca, cb) {
            let v = x.powf(y);
            if v.is_finite() {
                return self.number(v);
            }
        }
        match (ca, cb) {
            (_, Some(0.0)) | (Some(1.0), _) => self.num(1.0),
            (_, Some(1.0)) => a,
            (_, Some(_)) => {
                let raw = self.pow(a, b);
                self.algebraic(raw).unwrap_or(raw)
            }
            _ => self.pow(a, b),
        }
    }

    fn simplify_call(&mut self, func: Func, mut args: Vec<ExprId>) -> ExprId {
        if func == Func::Pow && args.len() == 2 {
            return self.simplify_pow(args[0], args[1]);
        }
        let values: Option<Vec<f64>> = args.iter().map(|&a| self.const_of(a)).collect();
        if let Some(values) = values {
            let v = func::apply(func, &values);
            if v.is_finite() {
                return self.number(v);
            }
        }
        let first = args.first().copied().unwrap_or(ExprId(0));
        let inner = args.first().map(|&a| self.node(a).clone());
        match (func, inner) {
            (Func::Min | Func::Max, _) => {
                args.sort_by(|&x, &y| self.canonical_cmp(x, y));
                args.dedup();
                if args.len() == 1 {
                    return args[0];
                }
            }
            (Func::Abs, Some(Node::Neg(a))) => return self.call1(Func::Abs, a),
            (Func::Abs, Some(Node::Call(Func::Abs | Func::Sqrt | Func::Exp, _))) => return first,
            (Func::Sign, Some(Node::Call(Func::Sign, _))) => return first,
            (Func::Sign | Func::Ssqrt, Some(Node::Neg(a))) => {
                let inner = self.call1(func, a);
                return self.neg(inner);
            }
            (Func::Sqrt, Some(Node::Binary(BinaryOp::Pow, x, two)))
                if self.const_of(two) == Some(2.0) =>
            {
                return self.call1(Func::Abs, x);
            }
            (Func::Exp, Some(Node::Call(Func::Ln, inner)))
            | (Func::Ln, Some(Node::Call(Func::Exp, inner))) => {
                return inner[0];
            }
            _ => {}
        }
        self.call(func, &args)
    }

    fn simplify_compare(&mut self, op: CmpOp, a: ExprId, b: ExprId) -> ExprId {
        if let (Some(x), Some(y)) = (self.const_of(a), self.const_of(b)) {
            return self.num(op.apply(x, y));
        }
        if a == b {
            // Variables are assumed finite, so x == x.
            return self.num(op.apply(0.0, 0.0));
        }
        self.compare(op, a, b)
    }

    /// Decompose into a coefficient and canonical factors; `None` if the coefficient is not finite.
    fn as_product(&self, id: ExprId) -> Option<Product> {
        let mut coef = 1.0;
        let mut stack = vec![(id, 1.0)];
        let mut factors: Vec<(ExprId, f64)> = Vec::new();
        // A merged factor can reach an integer exponent ((x*y)^0.5 twice); then decompose again.
        for round in 0..8 {
            while let Some((x, e)) = stack.pop() {
                let int = is_integer(e);
                match self.node(x) {
                    Node::Const(bits) => {
                        let c = f64::from_bits(*bits);
                        if int || c > 0.0 {
                            coef *= if e == 1.0 { c } else { c.powf(e) };
                        } else {
                            factors.push((x, e));
                        }
                    }
                    Node::Neg(a) if int => {
                        if e % 2.0 != 0.0 {
                            coef = -coef;
                        }
                        stack.push((*a, e));
                    }
                    Node::Binary(BinaryOp::Mul, a, b) if int => {
                        stack.push((*a, e));
                        stack.push((*b, e));
                    }
                    Node::Binary(BinaryOp::Div, a, b) if int => {
                        stack.push((*a, e));
                        stack.push((*b, -e));
                    }
                    Node::Binary(BinaryOp::Pow, base, k) if int && self.const_of(*k).is_some() => {
                        stack.push((*base, e * self.const_of(*k).unwrap_or(1.0)));
                    }
                    _ => factors.push((x, e)),
                }
            }
            // Merge equal bases.
            factors.sort_by_key(|f| f.0);
            let mut merged: Vec<(ExprId, f64)> = Vec::with_capacity(factors.len());
            for (base, e) in factors.drain(..) {
                match merged.last_mut() {
                    Some(last) if last.0 == base => last.1 += e,
                    _ => merged.push((base, e)),
                }
            }
            merged.retain(|f| f.1 != 0.0);
            let decomposable = |pool: &ExprPool, (base, e): (ExprId, f64)| {
                is_integer(e)
                    && matches!(
                        pool.node(base),
                        Node::Const(_)
                            | Node::Neg(_)
                            | Node::Binary(BinaryOp::Mul | BinaryOp::Div | BinaryOp::Pow, ..)
                    )
            };
            if round < 7 && merged.iter().any(|&f| decomposable(self, f)) {
                stack.extend(merged);
                continue;
            }
            factors = merged;
            break;
        }
        if !coef.is_finite() || factors.iter().any(|f| !f.1.is_finite()) {
            return None;
        }
        factors.sort_by(|x, y| self.canonical_cmp(x.0, y.0).then(y.1.total_cmp(&x.1)));
        Some(Product { coef, factors })
    }

    /// Decompose into a constant and coefficients of distinct terms; `None` if not finite.
    fn as_sum(&mut self, id: ExprId) -> Option<Sum> {
        let mut constant = 0.0;
        let mut terms: Vec<(ExprId, f64, Factors)> = Vec::new();
        let mut stack = vec![(id, 1.0)];
        while let Some((x, c)) = stack.pop() {
            match self.node(x) {
                Node::Binary(BinaryOp::Add, a, b) => {
                    stack.push((*a, c));
                    stack.push((*b, c));
                }
                Node::Binary(BinaryOp::Sub, a, b) => {
                    stack.push((*a, c));
                    stack.push((*b, -c));
                }
                Node::Neg(a) => stack.push((*a, -c)),
                _ => {
                    let p = self.as_product(x)?;
                    let k = c * p.coef;
                    match p.factors[..] {
                        [] => constant += k,
                        [(base, e)]
                            if e == 1.0
                                && p.coef.abs() == 1.0
                                && matches!(
                                    self.node(base),
                                    Node::Binary(BinaryOp::Add | BinaryOp::Sub, ..)
                                ) =>
                        {
                            stack.push((base, k));
                        }
                        _ => {
                            let key = self.build_product(1.0, &p.factors, 0);
                            terms.push((key, k, p.factors));
                        }
                    }
                }
            }
        }
        terms.sort_by_key(|t| t.0);
        let mut merged: Vec<(ExprId, f64, Factors)> = Vec::with_capacity(terms.len());
        for t in terms {
            match merged.last_mut() {
                Some(last) if last.0 == t.0 => last.1 += t.1,
                _ => merged.push(t),
            }
        }
        merged.retain(|t| t.1 != 0.0);
        if !constant.is_finite() || merged.iter().any(|t| !t.1.is_finite()) {
            return None;
        }
        let mut terms: Vec<(f64, Factors)> = merged.into_iter().map(|t| (t.1, t.2)).collect();
        terms.sort_by(|a, b| self.cmp_factors(&a.1, &b.1));
        Some(Sum { constant, terms })
    }

    /// The canonical form of `-sum`; `None` if a coefficient is not finite.
    fn negate_sum(&mut self, sum: ExprId, depth: u32) -> Option<ExprId> {
        let mut s = self.as_sum(sum)?;
        s.constant = -s.constant;
        for t in &mut s.terms {
            t.0 = -t.0;
        }
        Some(self.build_sum(s, depth))
    }

    /// Build `constant + Σ coef·term`: positive terms, a positive constant, then the
    /// subtracted terms and constant. `depth` bounds the nesting of sign folding.
    fn build_sum(&mut self, sum: Sum, depth: u32) -> ExprId {
        let mut acc: Option<ExprId> = None;
        let (pos, neg): (Vec<_>, Vec<_>) = sum.terms.into_iter().partition(|t| t.0 > 0.0);
        for (coef, factors) in pos {
            let t = self.build_product(coef, &factors, depth);
            acc = Some(match acc {
                None => t,
                Some(a) => self.add(a, t),
            });
        }
        if sum.constant > 0.0 {
            let c = self.num(sum.constant);
            acc = Some(match acc {
                None => c,
                Some(a) => self.add(a, c),
            });
        }
        for (coef, factors) in neg {
            acc = Some(match acc {
                None => self.build_product(coef, &factors, depth),
                Some(a) => {
                    let t = self.build_product(-coef, &factors, depth);
                    self.sub(a, t)
                }
            });
        }
        if sum.constant < 0.0 {
            acc = Some(match acc {
                None => self.number(sum.constant),
                Some(a) => {
                    let c = self.num(-sum.constant);
                    self.sub(a, c)
                }
            });
        }
        match acc {
            Some(a) => a,
            None => self.num(0.0),
        }
    }

    /// Build `coef · Π base^e` in textbook form: `-2*x*y/(3*z^2)`, `x/2`, `-1/x`.
    fn build_product(&mut self, coef: f64, factors: &[(ExprId, f64)], depth: u32) -> ExprId {
        if coef == 0.0 {
            return self.num(0.0);
        }
        let mut k = coef.abs();
        let mut den_const = None;
        if k != 1.0 && !is_integer(k) && !factors.is_empty() {
            let r = 1.0 / k;
            if is_integer(r) && r <= 1e9 && 1.0 / r == k {
                den_const = Some(r);
                k = 1.0;
            }
        }
        let mut num: Vec<ExprId> = Vec::new();
        let mut den: Vec<ExprId> = Vec::new();
        if k != 1.0 || factors.is_empty() {
            num.push(self.num(k));
        }
        if let Some(r) = den_const {
            den.push(self.num(r));
        }
        for &(base, e) in factors {
            let side = if e > 0.0 { &mut num } else { &mut den };
            let f = if e.abs() == 1.0 {
                base
            } else {
                let p = self.num(e.abs());
                self.pow(base, p)
            };
            side.push(f);
        }
        if num.is_empty() {
            num.push(self.num(1.0));
        }
        if coef < 0.0 {
            // A leading sum takes the sign itself (`(b - a)/c`, not `-(a - b)/c`), so the
            // product has no `-(sum)` inside that would simplify differently on its own.
            let negated = match self.node(num[0]) {
                Node::Binary(BinaryOp::Add | BinaryOp::Sub, ..) if depth < 32 => {
                    self.negate_sum(num[0], depth + 1)
                }
                _ => None,
            };
            num[0] = match negated {
                Some(n) => n,
                None => self.neg(num[0]),
            };
        }
        let n = self.product(&num);
        if den.is_empty() {
            n
        } else {
            let d = self.product(&den);
            self.div(n, d)
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::print::tests::{VARS, build, pool_with_table, seeded, tree};
    use proptest::prelude::*;

    fn simp(text: &str) -> String {
        let mut p = ExprPool::new();
        let id = p.parse(text).unwrap();
        let s = p.simplify(id);
        p.display(s).to_string()
    }

    #[test]
    fn textbook_forms() {
        let cases = [
            ("(Qs - Qa)/Ca", "(Qs - Qa)/Ca"),
            ("-(Qa - Qs)/Ca", "(Qs - Qa)/Ca"),
            ("Qs/Ca - Qa/Ca", "Qs/Ca - Qa/Ca"),
            ("-Kf*v + Pa*A", "A*Pa - Kf*v"),
            ("K*xv*ssqrt(Ps - P)", "K*xv*ssqrt(Ps - P)"),
            ("ssqrt(Ps - P)*xv*K", "K*xv*ssqrt(Ps - P)"),
            ("2*x + 3*x", "5*x"),
            ("x*x", "x^2"),
            ("x*x*x/x", "x^2"),
            ("x + 0", "x"),
            ("1*x", "x"),
            ("0*x", "0"),
            ("x - x", "0"),
            ("--x", "x"),
            ("-(-(-x))", "-x"),
            ("x/2", "x/2"),
            ("x*0.5*y", "x*y/2"),
            ("-x/3", "-x/3"),
            ("2*(a + b)", "2*(a + b)"),
            ("2*(a + b) - 2*a", "2*(a + b) - 2*a"),
            ("-(a - b)/c", "(b - a)/c"),
            ("-(a - b)*c", "c*(b - a)"),
            ("-(a + b)", "-a - b"),
            ("(x + 1)*(-2)", "-2*(x + 1)"),
            ("-(a - b)", "b - a"),
            ("1 - x^2", "1 - x^2"),
            ("x - 1", "x - 1"),
            ("-x - 1", "-x - 1"),
            ("-3", "-3"),
            ("2 + 3*4 - 1", "13"),
            ("1/0", "1/0"),
            ("0/0", "0/0"),
            ("x^0", "1"),
            ("x^1", "x"),
            ("1^x", "1"),
            ("(x*y)^2", "x^2*y^2"),
            ("(x^2)^0.5", "(x^2)^0.5"),
            ("(x^0.5)^2", "x"),
            ("(2*x)^2", "4*x^2"),
            ("x^-1", "1/x"),
            ("a/(b/c)", "a*c/b"),
            ("V0/B*(Qi - Qo)", "V0*(Qi - Qo)/B"),
            ("b + a", "a + b"),
            ("pow(x, 2)", "x^2"),
            ("sqrt(4) + sqrt(x^2)", "abs(x) + 2"),
            (
                "abs(-x) + sign(-x) + ssqrt(-x)",
                "abs(x) - sign(x) - ssqrt(x)",
            ),
            ("exp(ln(x)) + ln(exp(y))", "x + y"),
            ("min(b, a, b) + max(x, x)", "x + min(a, b)"),
            ("if(1, a, b) + if(0, a, b) + if(c, x, x)", "a + b + x"),
            ("(x < x) + (x <= x) + (1 < 2)", "2"),
            ("step(1, 0, 2, 3)", "3"),
            ("-2*x*y", "-2*x*y"),
            ("x*(-2)", "-2*x"),
            ("-x*y", "-x*y"),
            ("3 - x*2 + y", "y + 3 - 2*x"),
        ];
        let wrong: Vec<String> = cases
            .iter()
            .filter(|(text, expected)| simp(text) != *expected)
            .map(|(text, expected)| format!("{text}: expected {expected}, got {}", simp(text)))
            .collect();
        assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    }

    #[test]
    fn commutative_forms_share_an_id() {
        let mut p = ExprPool::new();
        let pairs = [
            ("a*b + c", "c + b*a"),
            ("(a + b)*(c + d)", "(d + c)*(b + a)"),
            ("x/y/z", "x/(z*y)"),
            ("min(a, b, c)", "min(c, a, b)"),
        ];
        for (l, r) in pairs {
            let (l, r) = (p.parse(l).unwrap(), p.parse(r).unwrap());
            assert_eq!(p.simplify(l), p.simplify(r));
        }
    }

    #[test]
    fn long_chains_and_sharing() {
        let mut p = ExprPool::new();
        let x = p.var("x");
        let mut e = x;
        for _ in 0..500 {
            e = p.add(e, x);
        }
        let s = p.simplify(e);
        assert_eq!(p.display(s).to_string(), "501*x");
        let mut e = x;
        for _ in 0..300 {
            e = p.mul(e, e);
        }
        let s = p.simplify(e);
        assert!(p.display(s).to_string().starts_with("x^"));
    }

    fn close(a: f64, b: f64, scale: f64) -> bool {
        (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-6 * (1.0 + scale)
    }

    proptest! {
        #![proptest_config(seeded(1500))]

        #[test]
        fn simplified_values_agree(t in tree(), point in proptest::array::uniform4(-3.0..3.0f64)) {
            let mut p = pool_with_table();
            let id = build(&mut p, &t);
            let s = p.simplify(id);
            let vars = |n: &str| VARS.iter().position(|v| *v == n).map(|i| point[i]);
            let (a, b) = (p.eval(id, &vars).unwrap(), p.eval(s, &vars).unwrap());
            if a.is_finite() && a.abs() < 1e6 {
                prop_assert!(close(a, b, a.abs()), "{} = {} but {} = {}", p.display(id), a, p.display(s), b);
            }
        }

        #[test]
        fn simplify_is_idempotent_and_prints_back(t in tree()) {
            let mut p = pool_with_table();
            let id = build(&mut p, &t);
            let s = p.simplify(id);
            prop_assert_eq!(p.simplify(s), s, "{} -> {}", p.display(id), p.display(s));
            let text = p.display(s).to_string();
            prop_assert_eq!(p.parse(&text), Ok(s), "{}", text);
        }
    }
}
