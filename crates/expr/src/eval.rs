//! The reference evaluator: a flat tape over the DAG, each shared node computed once.

use crate::func;
use crate::node::{BinaryOp, CmpOp, ExprId, Func, Node, TableId};
use crate::pool::ExprPool;
use crate::table::Table;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};

/// Why an expression could not be evaluated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error, Serialize, Deserialize)]
pub enum EvalError {
    /// A variable has no value.
    #[error("unknown variable `{name}`")]
    UnknownVariable {
        /// The variable name.
        name: String,
    },
    /// [`Evaluator::eval_values`] got the wrong number of values.
    #[error("expected {expected} variable values, found {found}")]
    WrongValueCount {
        /// Number of variables of the evaluator.
        expected: usize,
        /// Number of values given.
        found: usize,
    },
}

#[derive(Debug, Clone)]
enum Op {
    Const(f64),
    Var(u32),
    Neg(u32),
    Bin(BinaryOp, u32, u32),
    Cmp(CmpOp, u32, u32),
    Call(Func, u32, u32),
    If(u32, u32, u32),
    Table(u32, u32),
    Slope(u32, u32),
}

/// Evaluates a fixed set of root expressions many times, sharing one value per DAG node.
///
/// Built once from a pool (the expressions are flattened into a tape in bottom-up order, so
/// neither huge sharing nor deep nesting is a problem); it does not borrow the pool afterwards.
///
/// ```
/// let mut pool = expr::ExprPool::new();
/// let q = pool.parse("K*xv*ssqrt(Ps - P)").unwrap();
/// let dp = pool.parse("Ps - P").unwrap();
/// let mut ev = expr::Evaluator::new(&pool, &[q, dp]);
/// assert_eq!(ev.variables(), ["K", "P", "Ps", "xv"]);
/// let values = ev.eval_values(&[2.0, 5.0, 14.0, 0.5]).unwrap();
/// assert_eq!(values, [3.0, 9.0]);
/// ```
#[derive(Debug, Clone)]
pub struct Evaluator {
    ids: Vec<ExprId>,
    ops: Vec<Op>,
    args: Vec<u32>,
    tables: Vec<Table>,
    variables: Vec<String>,
    roots: Vec<u32>,
    values: Vec<f64>,
    var_values: Vec<f64>,
    out: Vec<f64>,
}

impl Evaluator {
    /// Compile `roots` of `pool` into an evaluator.
    ///
    /// # Panics
    /// If a root is not a node of `pool`.
    pub fn new(pool: &ExprPool, roots: &[ExprId]) -> Evaluator {
        let ids = pool.reachable(roots);
        let slot: HashMap<ExprId, u32> = ids
            .iter()
            .enumerate()
            .map(|(i, &id)| (id, i as u32))
            .collect();
        let s = |id: &ExprId| slot[id];
        let mut var_slots: BTreeMap<&str, u32> = BTreeMap::new();
        for &id in &ids {
            if let Node::Var(name) = pool.node(id) {
                var_slots.insert(name, 0);
            }
        }
        for (i, v) in var_slots.values_mut().enumerate() {
            *v = i as u32;
        }
        let mut table_slots: BTreeMap<TableId, u32> = BTreeMap::new();
        let mut tables = Vec::new();
        let mut table_slot = |t: TableId| {
            *table_slots.entry(t).or_insert_with(|| {
                tables.push(pool.table(t).clone());
                (tables.len() - 1) as u32
            })
        };
        let mut args = Vec::new();
        let ops = ids
            .iter()
            .map(|&id| match pool.node(id) {
                Node::Const(bits) => Op::Const(f64::from_bits(*bits)),
                Node::Var(name) => Op::Var(var_slots[name.as_str()]),
                Node::Neg(a) => Op::Neg(s(a)),
                Node::Binary(op, a, b) => Op::Bin(*op, s(a), s(b)),
                Node::Compare(op, a, b) => Op::Cmp(*op, s(a), s(b)),
                Node::Call(f, call_args) => {
                    let start = args.len() as u32;
                    args.extend(call_args.iter().map(s));
                    Op::Call(*f, start, args.len() as u32)
                }
                Node::If(c, a, b) => Op::If(s(c), s(a), s(b)),
                Node::Table(t, a) => Op::Table(table_slot(*t), s(a)),
                Node::TableSlope(t, a) => Op::Slope(table_slot(*t), s(a)),
            })
            .collect();
        let variables: Vec<String> = var_slots.keys().map(|k| k.to_string()).collect();
        Evaluator {
            values: vec![f64::NAN; ids.len()],
            var_values: vec![f64::NAN; variables.len()],
            out: vec![f64::NAN; roots.len()],
            roots: roots.iter().map(s).collect(),
            ids,
            ops,
            args,
            tables,
            variables,
        }
    }

    /// The variables the roots depend on, sorted by name; the order [`eval_values`](Self::eval_values) expects.
    pub fn variables(&self) -> &[String] {
        &self.variables
    }

    /// Evaluate every root, looking variables up by name; the first variable (by name) without
    /// a value is an error.
    pub fn eval(&mut self, vars: &dyn Fn(&str) -> Option<f64>) -> Result<&[f64], EvalError> {
        for (value, name) in self.var_values.iter_mut().zip(&self.variables) {
            *value = vars(name).ok_or_else(|| EvalError::UnknownVariable { name: name.clone() })?;
        }
        self.run();
        Ok(&self.out)
    }

    /// Evaluate every root with `values[i]` for variable [`variables()[i]`](Self::variables).
    pub fn eval_values(&mut self, values: &[f64]) -> Result<&[f64], EvalError> {
        if values.len() != self.variables.len() {
            return Err(EvalError::WrongValueCount {
                expected: self.variables.len(),
                found: values.len(),
            });
        }
        self.var_values.copy_from_slice(values);
        self.run();
        Ok(&self.out)
    }

    /// The value node `id` had in the last evaluation (NaN before the first), if it is reachable
    /// from the roots.
    pub fn value(&self, id: ExprId) -> Option<f64> {
        self.ids.binary_search(&id).ok().map(|i| self.values[i])
    }

    fn run(&mut self) {
        let v = &mut self.values;
        let mut call_args: Vec<f64> = Vec::new();
        for (i, op) in self.ops.iter().enumerate() {
            let g = |v: &[f64], j: u32| v[j as usize];
            v[i] = match *op {
                Op::Const(c) => c,
                Op::Var(k) => self.var_values[k as usize],
                Op::Neg(a) => -g(v, a),
                Op::Bin(op, a, b) => op.apply(g(v, a), g(v, b)),
                Op::Cmp(op, a, b) => op.apply(g(v, a), g(v, b)),
                Op::Call(f, start, end) => {
                    call_args.clear();
                    call_args.extend(
                        self.args[start as usize..end as usize]
                            .iter()
                            .map(|&j| g(v, j)),
                    );
                    func::apply(f, &call_args)
                }
                Op::If(c, a, b) => {
                    if g(v, c) != 0.0 {
                        g(v, a)
                    } else {
                        g(v, b)
                    }
                }
                Op::Table(t, a) => self.tables[t as usize].lookup(g(v, a)),
                Op::Slope(t, a) => self.tables[t as usize].slope(g(v, a)),
            };
        }
        for (o, &r) in self.out.iter_mut().zip(&self.roots) {
            *o = v[r as usize];
        }
    }
}

impl ExprPool {
    /// Evaluate `id`, looking variables up with `vars`; a variable without a value is an error.
    ///
    /// Every shared subexpression is computed once, and nothing recurses. Both branches of an
    /// `if` are evaluated (so their variables need values); arithmetic follows IEEE 754 (`1/0`
    /// is infinite, `sqrt(-1)` is NaN); comparisons give `1.0` or `0.0`.
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("if(x > 1, ssqrt(-x), sign(0))").unwrap();
    /// assert_eq!(pool.eval(e, &|name| (name == "x").then_some(4.0)), Ok(-2.0));
    /// assert_eq!(
    ///     pool.eval(e, &|_| None).unwrap_err().to_string(),
    ///     "unknown variable `x`"
    /// );
    /// ```
    ///
    /// # Panics
    /// If `id` is not a node of this pool.
    pub fn eval(&self, id: ExprId, vars: &dyn Fn(&str) -> Option<f64>) -> Result<f64, EvalError> {
        let mut ev = Evaluator::new(self, &[id]);
        ev.eval(vars).map(|out| out[0])
    }

    /// Evaluate `id` with variable values from a map.
    pub fn eval_map(&self, id: ExprId, vars: &BTreeMap<String, f64>) -> Result<f64, EvalError> {
        self.eval(id, &|name| vars.get(name).copied())
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn eval(text: &str, vars: &[(&str, f64)]) -> f64 {
        let mut p = ExprPool::new();
        p.define_table("cd", vec![0.0, 1.0, 3.0], vec![0.0, 2.0, 3.0])
            .unwrap();
        let id = p.parse(text).unwrap();
        let map: BTreeMap<String, f64> = vars.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        p.eval_map(id, &map).unwrap()
    }

    #[test]
    fn semantics() {
        let cases: &[(&str, f64)] = &[
            ("1 + 2*3 - 4/2", 5.0),
            ("-2^2", -4.0),
            ("2^3^2", 512.0),
            ("sign(0) + sign(-3) + sign(2)", 0.0),
            ("ssqrt(-9) + ssqrt(4)", -1.0),
            (
                "(1 < 2) + (2 <= 2) + (3 > 4) + (4 >= 4) + (1 == 1) + (1 != 1)",
                4.0,
            ),
            ("if(0, 1, 2) + if(-0.5, 10, 20)", 12.0),
            ("min(3, 1, 2) + max(3, 1, 2)", 4.0),
            ("abs(-2) + sqrt(16) + exp(0) + ln(1)", 7.0),
            ("atan2(0, 1) + pow(2, 10)", 1024.0),
            ("step(0.5, 1, 2, 5) + step(1, 1, 2, 5)", 7.0),
            ("ramp(2, 1, 2, 0, 4)", 2.0),
            ("cd(0.5) + cd(-1) + cd(10) + cd'(2)", 4.5),
            ("tanh(0) + sin(0) + cos(0) + tan(0)", 1.0),
        ];
        for &(text, expected) in cases {
            assert_eq!(eval(text, &[]), expected, "{text}");
        }
        assert!((eval("sine(t, 2, 50, 0, 1)", &[("t", 0.005)]) - 3.0).abs() < 1e-12);
        assert!(eval("sqrt(-1)", &[]).is_nan());
        assert_eq!(eval("1/0", &[]), f64::INFINITY);
    }

    #[test]
    fn unknown_variable_names_it() {
        let mut p = ExprPool::new();
        let id = p.parse("a + b*c").unwrap();
        let e = p.eval(id, &|n| (n == "a").then_some(1.0)).unwrap_err();
        assert_eq!(e, EvalError::UnknownVariable { name: "b".into() });
    }

    #[test]
    fn huge_sharing_is_linear() {
        // x1 = x0 + x0, x2 = x1 + x1, …: 2^200 leaves as a tree, 201 nodes as a DAG.
        let mut p = ExprPool::new();
        let mut e = p.var("x");
        for _ in 0..200 {
            e = p.add(e, e);
        }
        let v = p.eval(e, &|_| Some(1.0)).unwrap();
        assert_eq!(v, 2f64.powi(200));
    }

    #[test]
    fn deep_chains_do_not_overflow() {
        let mut p = ExprPool::new();
        let x = p.var("x");
        let mut e = x;
        for _ in 0..200_000 {
            e = p.sub(e, x);
        }
        assert_eq!(p.eval(e, &|_| Some(1.0)).unwrap(), -199_999.0);
    }

    #[test]
    fn batch_evaluator_shares_and_reuses() {
        let mut p = ExprPool::new();
        let a = p.parse("x*y + 1").unwrap();
        let b = p.parse("x*y - 1").unwrap();
        let xy = p.parse("x*y").unwrap();
        let mut ev = Evaluator::new(&p, &[a, b]);
        assert_eq!(ev.variables(), ["x", "y"]);
        assert_eq!(ev.eval_values(&[2.0, 3.0]).unwrap(), [7.0, 5.0]);
        assert_eq!(ev.value(xy), Some(6.0));
        assert_eq!(
            ev.eval(&|n| Some(if n == "x" { 1.0 } else { 4.0 }))
                .unwrap(),
            [5.0, 3.0]
        );
        assert_eq!(
            ev.eval_values(&[1.0]).unwrap_err(),
            EvalError::WrongValueCount {
                expected: 2,
                found: 1
            }
        );
        let c = p.num(3.0);
        assert_eq!(ev.value(c), None);
        let mut empty = Evaluator::new(&p, &[]);
        assert_eq!(empty.eval_values(&[]).unwrap(), [] as [f64; 0]);
    }
}
