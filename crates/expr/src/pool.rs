//! The hash-consed pool: interning, builders, tables, traversal and serde.

use crate::node::{BinaryOp, CmpOp, ExprId, Func, Node, TableId, canonical_bits};
use crate::table::{Table, TableError};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// A hash-consed store of expressions: structurally equal expressions share one [`ExprId`].
///
/// Builders such as [`add`](Self::add) intern exactly the node asked for (no simplification), so
/// parsed text keeps its shape; [`simplify`](Self::simplify) produces canonical forms.
/// The pool also holds the named tables that `Table` nodes refer to.
///
/// Serialised as its node list and tables; deserialising checks every node and rebuilds the
/// hash-consing index.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(try_from = "PoolData")]
pub struct ExprPool {
    nodes: Vec<Node>,
    #[serde(default)]
    tables: Vec<Table>,
    #[serde(skip)]
    index: HashMap<Node, ExprId>,
}

/// The serialised form of a pool, checked by `TryFrom` before it becomes an [`ExprPool`].
#[derive(Deserialize)]
struct PoolData {
    nodes: Vec<Node>,
    #[serde(default)]
    tables: Vec<Table>,
}

/// A node that cannot be interned, or a serialised pool that is not valid.
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize, Deserialize)]
pub enum PoolError {
    /// A child id is not an existing node (it must be smaller than the new node's id).
    #[error("node {node} refers to child {child}, which does not come before it in the pool")]
    ChildOutOfRange {
        /// The id the node has or would get.
        node: u32,
        /// The offending child id.
        child: u32,
    },
    /// A call has the wrong number of arguments.
    #[error("{message}")]
    WrongArity {
        /// The function.
        func: Func,
        /// Number of arguments given.
        found: usize,
        /// The full message, e.g. `step takes 4 arguments (t, t0, from, to), found 2`.
        message: String,
    },
    /// A table node refers to a table the pool does not have.
    #[error("node refers to table {table}, but the pool has {count} tables")]
    UnknownTable {
        /// The table id.
        table: u32,
        /// How many tables the pool has.
        count: usize,
    },
    /// A serialised pool lists the same node twice.
    #[error("serialised pool has node {index} twice (first at {first})")]
    DuplicateNode {
        /// The later position.
        index: u32,
        /// The earlier position.
        first: u32,
    },
    /// A serialised pool stores a NaN constant with non-canonical bits.
    #[error("serialised pool has a NaN constant with non-canonical bits at node {index}")]
    NonCanonicalNan {
        /// The node position.
        index: u32,
    },
    /// A serialised table is invalid, or two tables share a name.
    #[error(transparent)]
    Table(#[from] TableError),
}

impl TryFrom<PoolData> for ExprPool {
    type Error = PoolError;

    fn try_from(data: PoolData) -> Result<Self, PoolError> {
        let mut pool = ExprPool::new();
        for table in data.tables {
            pool.define_table(table.name(), table.xs().to_vec(), table.ys().to_vec())?;
        }
        for (i, node) in data.nodes.into_iter().enumerate() {
            let index = i as u32;
            if let Node::Const(bits) = node
                && f64::from_bits(bits).is_nan()
                && bits != f64::NAN.to_bits()
            {
                return Err(PoolError::NonCanonicalNan { index });
            }
            pool.check(&node)?;
            if let Some(first) = pool.index.get(&node) {
                return Err(PoolError::DuplicateNode {
                    index,
                    first: first.0,
                });
            }
            pool.push(node);
        }
        Ok(pool)
    }
}

impl ExprPool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes in the pool.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the pool has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// Check that `node` can be interned: children exist, arity matches, tables exist.
    fn check(&self, node: &Node) -> Result<(), PoolError> {
        let next = self.nodes.len() as u32;
        if let Some(child) = node.children().find(|c| c.index() >= self.nodes.len()) {
            return Err(PoolError::ChildOutOfRange {
                node: next,
                child: child.0,
            });
        }
        match node {
            Node::Call(func, args) if !func.arity().accepts(args.len()) => {
                Err(PoolError::WrongArity {
                    func: *func,
                    found: args.len(),
                    message: func.arity_message(args.len()),
                })
            }
            Node::Table(t, _) | Node::TableSlope(t, _) if t.index() >= self.tables.len() => {
                Err(PoolError::UnknownTable {
                    table: t.0,
                    count: self.tables.len(),
                })
            }
            _ => Ok(()),
        }
    }

    fn push(&mut self, node: Node) -> ExprId {
        let id = ExprId(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    /// Intern `node`, returning the id of the existing equal node if there is one.
    ///
    /// NaN constants are made canonical first.
    ///
    /// # Panics
    /// If the node is invalid for this pool (see [`try_intern`](Self::try_intern)).
    pub fn intern(&mut self, node: Node) -> ExprId {
        match self.try_intern(node) {
            Ok(id) => id,
            Err(e) => panic!("ExprPool::intern: {e}"),
        }
    }

    /// Intern `node`, or say why it is not valid here: a child id that is not in the pool, a
    /// call with the wrong number of arguments, or an unknown table.
    pub fn try_intern(&mut self, node: Node) -> Result<ExprId, PoolError> {
        let node = match node {
            Node::Const(bits) => Node::Const(canonical_bits(f64::from_bits(bits))),
            other => other,
        };
        if let Some(id) = self.index.get(&node) {
            return Ok(*id);
        }
        self.check(&node)?;
        Ok(self.push(node))
    }

    /// The node behind `id`.
    ///
    /// # Panics
    /// If `id` is not from this pool (out of range).
    pub fn node(&self, id: ExprId) -> &Node {
        &self.nodes[id.index()]
    }

    /// The node behind `id`, or `None` if `id` is out of range.
    pub fn get(&self, id: ExprId) -> Option<&Node> {
        self.nodes.get(id.index())
    }

    /// The value of `id` if it is a constant node.
    pub fn const_value(&self, id: ExprId) -> Option<f64> {
        self.get(id).and_then(Node::as_const)
    }

    /// The name of `id` if it is a variable node.
    pub fn var_name(&self, id: ExprId) -> Option<&str> {
        match self.get(id) {
            Some(Node::Var(name)) => Some(name),
            _ => None,
        }
    }

    /// The id of the existing node equal to `node`, without interning it.
    pub fn find(&self, node: &Node) -> Option<ExprId> {
        self.index.get(node).copied()
    }

    // ----- builders -------------------------------------------------------------------------

    /// A constant (kept bit-exact, `-0.0` included; every NaN is the same node).
    pub fn num(&mut self, value: f64) -> ExprId {
        self.intern(Node::constant(value))
    }

    /// A variable. Names that are not identifiers (`[A-Za-z_][A-Za-z0-9_]*`) print as they
    /// are and do not parse back.
    pub fn var(&mut self, name: &str) -> ExprId {
        if let Some(id) = self.index.get(&Node::Var(name.to_string())) {
            return *id;
        }
        self.intern(Node::Var(name.to_string()))
    }

    /// `-a`.
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.intern(Node::Neg(a))
    }

    /// `a op b`.
    pub fn binary(&mut self, op: BinaryOp, a: ExprId, b: ExprId) -> ExprId {
        self.intern(Node::Binary(op, a, b))
    }

    /// `a + b`.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Add, a, b)
    }

    /// `a - b`.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Sub, a, b)
    }

    /// `a * b`.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Mul, a, b)
    }

    /// `a / b`.
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Div, a, b)
    }

    /// `a ^ b`.
    pub fn pow(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Pow, a, b)
    }

    /// `terms[0] + terms[1] + …` (left-associated); `0` for no terms.
    pub fn sum(&mut self, terms: &[ExprId]) -> ExprId {
        match terms.split_first() {
            None => self.num(0.0),
            Some((&first, rest)) => rest.iter().fold(first, |acc, &t| self.add(acc, t)),
        }
    }

    /// `factors[0] * factors[1] * …` (left-associated); `1` for no factors.
    pub fn product(&mut self, factors: &[ExprId]) -> ExprId {
        match factors.split_first() {
            None => self.num(1.0),
            Some((&first, rest)) => rest.iter().fold(first, |acc, &f| self.mul(acc, f)),
        }
    }

    /// `func(args…)`.
    ///
    /// # Panics
    /// If the number of arguments is wrong for `func` (see [`try_call`](Self::try_call)).
    pub fn call(&mut self, func: Func, args: &[ExprId]) -> ExprId {
        self.intern(Node::Call(func, args.to_vec()))
    }

    /// `func(args…)`, or [`PoolError::WrongArity`] if the count is wrong.
    pub fn try_call(&mut self, func: Func, args: &[ExprId]) -> Result<ExprId, PoolError> {
        self.try_intern(Node::Call(func, args.to_vec()))
    }

    /// `func(a)` for a one-argument function.
    ///
    /// # Panics
    /// If `func` does not take exactly one argument.
    pub fn call1(&mut self, func: Func, a: ExprId) -> ExprId {
        self.call(func, &[a])
    }

    /// `if(condition, then, otherwise)`: `then` where the condition is not `0.0`.
    pub fn if_(&mut self, condition: ExprId, then: ExprId, otherwise: ExprId) -> ExprId {
        self.intern(Node::If(condition, then, otherwise))
    }

    /// `a op b`, `1.0` when true and `0.0` when false.
    pub fn compare(&mut self, op: CmpOp, a: ExprId, b: ExprId) -> ExprId {
        self.intern(Node::Compare(op, a, b))
    }

    /// `table(x)`: linear interpolation, clamped at the ends.
    ///
    /// # Panics
    /// If `table` is not a table of this pool.
    pub fn table_lookup(&mut self, table: TableId, x: ExprId) -> ExprId {
        self.intern(Node::Table(table, x))
    }

    /// `table'(x)`: the slope of the table segment at `x` (see [`Table::slope`]).
    ///
    /// # Panics
    /// If `table` is not a table of this pool.
    pub fn table_slope(&mut self, table: TableId, x: ExprId) -> ExprId {
        self.intern(Node::TableSlope(table, x))
    }

    // ----- tables ---------------------------------------------------------------------------

    /// Define a named 1-D table. `name(x)` in parsed text then looks it up.
    ///
    /// The name must be an identifier that is not a built-in function (or `if`), and not
    /// already a table; the data must pass [`Table::new`].
    pub fn define_table(
        &mut self,
        name: &str,
        xs: Vec<f64>,
        ys: Vec<f64>,
    ) -> Result<TableId, TableError> {
        if !crate::is_identifier(name) {
            return Err(TableError::InvalidName {
                name: name.to_string(),
                reason: "is not an identifier ([A-Za-z_][A-Za-z0-9_]*)".to_string(),
            });
        }
        if Func::from_name(name).is_some() || name == "if" {
            return Err(TableError::InvalidName {
                name: name.to_string(),
                reason: "is the name of a built-in function".to_string(),
            });
        }
        if self.table_id(name).is_some() {
            return Err(TableError::Duplicate {
                name: name.to_string(),
            });
        }
        let table = Table::new(name, xs, ys)?;
        let id = TableId(self.tables.len() as u32);
        self.tables.push(table);
        Ok(id)
    }

    /// The id of the table called `name`.
    pub fn table_id(&self, name: &str) -> Option<TableId> {
        self.tables
            .iter()
            .position(|t| t.name() == name)
            .map(|i| TableId(i as u32))
    }

    /// The table behind `id`.
    ///
    /// # Panics
    /// If `id` is not a table of this pool.
    pub fn table(&self, id: TableId) -> &Table {
        &self.tables[id.index()]
    }

    /// Every table, indexed by [`TableId`].
    pub fn tables(&self) -> &[Table] {
        &self.tables
    }

    // ----- traversal ------------------------------------------------------------------------

    /// Every node reachable from `roots`, each once, children before parents (ascending id).
    pub fn reachable(&self, roots: &[ExprId]) -> Vec<ExprId> {
        self.reachable_until(roots, |_| false)
    }

    /// Like [`reachable`](Self::reachable), but does not descend below nodes where `stop` is
    /// true (those nodes are still listed).
    pub(crate) fn reachable_until(
        &self,
        roots: &[ExprId],
        stop: impl Fn(ExprId) -> bool,
    ) -> Vec<ExprId> {
        // Ids are small dense integers: SipHash (std's default) costs more than the walk.
        let mut seen: rustc_hash::FxHashSet<ExprId> = rustc_hash::FxHashSet::default();
        let mut stack: Vec<ExprId> = roots.to_vec();
        let mut out = Vec::new();
        while let Some(id) = stack.pop() {
            if !seen.insert(id) {
                continue;
            }
            out.push(id);
            if !stop(id) {
                stack.extend(self.node(id).children().filter(|c| !seen.contains(c)));
            }
        }
        out.sort_unstable();
        out
    }

    /// Rebuild the expressions `roots` bottom-up: `f` may give a replacement for a node (given
    /// its old id); nodes without one are re-interned with their children mapped.
    /// Replaced nodes are not descended into.
    pub(crate) fn rebuild(
        &mut self,
        roots: &[ExprId],
        mut f: impl FnMut(&mut ExprPool, ExprId) -> Option<ExprId>,
    ) -> Vec<ExprId> {
        // First decide which nodes are replaced (without mutating), then rebuild in order.
        let order = self.reachable(roots);
        let mut map: HashMap<ExprId, ExprId> = HashMap::with_capacity(order.len());
        let mut replaced: HashMap<ExprId, ExprId> = HashMap::new();
        for &id in &order {
            if let Some(new) = f(self, id) {
                replaced.insert(id, new);
            }
        }
        let order = self.reachable_until(roots, |id| replaced.contains_key(&id));
        for id in order {
            let new = match replaced.get(&id) {
                Some(&new) => new,
                None => {
                    let node = self
                        .node(id)
                        .map_children(|c| map.get(&c).copied().unwrap_or(c));
                    self.intern(node)
                }
            };
            map.insert(id, new);
        }
        roots
            .iter()
            .map(|r| map.get(r).copied().unwrap_or(*r))
            .collect()
    }
}

/// Whether `name` matches `[A-Za-z_][A-Za-z0-9_]*`.
pub fn is_identifier(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_shares_equal_nodes() {
        let mut p = ExprPool::new();
        let x = p.var("x");
        let y = p.var("y");
        let a = p.add(x, y);
        let b = p.add(x, y);
        assert_eq!(a, b);
        assert_ne!(p.add(y, x), a);
        let n1 = p.num(f64::NAN);
        let n2 = p.num(-f64::NAN);
        assert_eq!(n1, n2);
        assert_ne!(p.num(0.0), p.num(-0.0));
        assert_eq!(p.len(), 7);
        assert_eq!(p.var("x"), x);
    }

    #[test]
    fn invalid_nodes_are_rejected() {
        let mut p = ExprPool::new();
        let x = p.var("x");
        assert_eq!(
            p.try_intern(Node::Neg(ExprId(5))),
            Err(PoolError::ChildOutOfRange { node: 1, child: 5 })
        );
        let e = p.try_call(Func::Step, &[x, x]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "step takes 4 arguments (t, t0, from, to), found 2"
        );
        assert!(matches!(
            p.try_intern(Node::Table(TableId(0), x)),
            Err(PoolError::UnknownTable { table: 0, count: 0 })
        ));
        assert_eq!(p.len(), 1);
    }

    #[test]
    fn tables_are_named_and_checked() {
        let mut p = ExprPool::new();
        let t = p
            .define_table("cd", vec![0.0, 1.0], vec![0.6, 0.7])
            .unwrap();
        assert_eq!(p.table_id("cd"), Some(t));
        assert_eq!(p.table(t).name(), "cd");
        assert!(matches!(
            p.define_table("cd", vec![0.0, 1.0], vec![0.0, 0.0]),
            Err(TableError::Duplicate { .. })
        ));
        assert!(matches!(
            p.define_table("sqrt", vec![0.0, 1.0], vec![0.0, 0.0]),
            Err(TableError::InvalidName { .. })
        ));
        assert!(matches!(
            p.define_table("a b", vec![0.0, 1.0], vec![0.0, 0.0]),
            Err(TableError::InvalidName { .. })
        ));
    }

    #[test]
    fn serde_round_trip_rebuilds_index() {
        let mut p = ExprPool::new();
        let t = p
            .define_table("cd", vec![0.0, 1.0], vec![0.6, 0.7])
            .unwrap();
        let x = p.var("x");
        let n = p.num(f64::NAN);
        let l = p.table_lookup(t, x);
        let e = p.add(l, n);
        let json = serde_json::to_string(&p).unwrap();
        let mut q: ExprPool = serde_json::from_str(&json).unwrap();
        assert_eq!(q.len(), p.len());
        let x2 = q.var("x");
        let n2 = q.num(f64::NAN);
        let l2 = q.table_lookup(t, x2);
        assert_eq!(q.add(l2, n2), e);
        assert_eq!(q.len(), p.len());
    }

    #[test]
    fn serde_rejects_invalid_pools() {
        let bad = [
            r#"{"nodes":[{"Neg":0}]}"#,
            r#"{"nodes":[{"Var":"x"},{"Var":"x"}]}"#,
            r#"{"nodes":[{"Var":"x"},{"Call":["Sqrt",[0,0]]}]}"#,
            r#"{"nodes":[{"Var":"x"},{"Table":[0,0]}]}"#,
            r#"{"nodes":[{"Const":9221120237041090561}]}"#,
            r#"{"nodes":[],"tables":[{"name":"a","xs":[1.0,0.0],"ys":[0.0,0.0]}]}"#,
        ];
        for text in bad {
            assert!(serde_json::from_str::<ExprPool>(text).is_err(), "{text}");
        }
        let ok: ExprPool = serde_json::from_str(r#"{"nodes":[{"Var":"x"},{"Neg":0}]}"#).unwrap();
        assert_eq!(ok.len(), 2);
    }

    #[test]
    fn reachable_is_bottom_up() {
        let mut p = ExprPool::new();
        let x = p.var("x");
        let y = p.var("y");
        let s = p.add(x, x);
        let _unused = p.mul(y, y);
        let r = p.mul(s, s);
        assert_eq!(p.reachable(&[r]), vec![x, s, r]);
    }

    #[test]
    fn sum_and_product() {
        let mut p = ExprPool::new();
        let zero = p.sum(&[]);
        assert_eq!(p.const_value(zero), Some(0.0));
        let one = p.product(&[]);
        assert_eq!(p.const_value(one), Some(1.0));
        let x = p.var("x");
        assert_eq!(p.sum(&[x]), x);
    }
}
