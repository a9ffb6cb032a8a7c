//! Lowering: expression roots and a [`Layout`] into a [`Tape`], the straight-line SSA program
//! both back ends run.
//!
//! The tape lists one operation per reachable DAG node, in ascending id order (children before
//! parents), so every shared subexpression is computed once. Registers are tape positions.
//! The JIT turns each operation into Cranelift instructions and the interpreter executes it,
//! so the two agree on the order and the grouping of every floating-point operation.

use crate::error::CodegenError;
use crate::interp::{self, Inputs};
use crate::layout::{Layout, Slot};
use crate::tape::{Op, Reg, Tape};
use expr::{ExprId, ExprPool, Func, Node, Table, TableId};
use std::collections::{BTreeMap, HashMap, HashSet};

/// The builder of one tape.
struct Lowering<'a> {
    pool: &'a ExprPool,
    layout: &'a Layout,
    name: &'a str,
    ops: Vec<Op>,
    /// Per register: its value if it is a constant (NaN otherwise, see `is_constant`).
    constant_values: Vec<f64>,
    is_constant: Vec<bool>,
    reg_of: HashMap<ExprId, Reg>,
    /// The register of each computed binding.
    bound: HashMap<&'a str, Reg>,
    tables: Vec<Table>,
    table_slot: BTreeMap<TableId, u32>,
}

/// Lower `outputs` (`(root, output index)` pairs) of `pool` into a tape named `name`.
pub(crate) fn lower(
    pool: &ExprPool,
    name: &str,
    outputs: &[(ExprId, usize)],
    layout: &Layout,
) -> Result<Tape, CodegenError> {
    let mut seen = HashSet::new();
    for &(root, index) in outputs {
        check_root(pool, name, root)?;
        if !seen.insert(index) {
            return Err(CodegenError::DuplicateOutput {
                index,
                function: name.to_string(),
            });
        }
    }
    let roots: Vec<ExprId> = outputs.iter().map(|&(root, _)| root).collect();
    let mut lowering = Lowering {
        pool,
        layout,
        name,
        ops: Vec::new(),
        constant_values: Vec::new(),
        is_constant: Vec::new(),
        reg_of: HashMap::new(),
        bound: HashMap::new(),
        tables: Vec::new(),
        table_slot: BTreeMap::new(),
    };
    for (binding, value) in needed_bindings(pool, layout, &roots) {
        check_root(pool, name, value)?;
        let reg = lowering.emit(value)?;
        lowering.bound.insert(binding, reg);
    }
    let mut out_regs = Vec::with_capacity(outputs.len());
    for &(root, index) in outputs {
        let reg = lowering.emit(root)?;
        out_regs.push((reg, to_u32(index, name)?));
    }
    Ok(Tape {
        name: name.to_string(),
        ops: lowering.ops,
        outputs: out_regs,
        n_out: outputs.iter().map(|&(_, i)| i + 1).max().unwrap_or(0),
        tables: lowering.tables,
        n_states: layout.n_states(),
        n_parameters: layout.n_parameters(),
        n_unknowns: layout.n_unknowns(),
    })
}

fn check_root(pool: &ExprPool, function: &str, root: ExprId) -> Result<(), CodegenError> {
    if pool.get(root).is_none() {
        return Err(CodegenError::InvalidExpression {
            function: function.to_string(),
            detail: format!(
                "root {} is not a node of the pool ({} nodes)",
                root.0,
                pool.len()
            ),
        });
    }
    Ok(())
}

fn to_u32(value: usize, function: &str) -> Result<u32, CodegenError> {
    u32::try_from(value).map_err(|_| CodegenError::InvalidExpression {
        function: function.to_string(),
        detail: format!("index {value} does not fit in 32 bits"),
    })
}

/// The bindings the roots need (directly or through other bindings), in layout order.
fn needed_bindings<'a>(
    pool: &ExprPool,
    layout: &'a Layout,
    roots: &[ExprId],
) -> Vec<(&'a str, ExprId)> {
    let valid: Vec<ExprId> = roots
        .iter()
        .copied()
        .filter(|r| pool.get(*r).is_some())
        .collect();
    let mut needed: HashSet<String> = pool.free_vars_all(&valid).into_iter().collect();
    let mut out = Vec::new();
    for (name, value) in layout.bindings().iter().rev() {
        if needed.contains(name) && pool.get(*value).is_some() {
            needed.extend(pool.free_vars(*value));
            out.push((name.as_str(), *value));
        }
    }
    out.reverse();
    out
}

impl<'a> Lowering<'a> {
    /// Emit every not yet emitted node reachable from `root`; returns the root's register.
    fn emit(&mut self, root: ExprId) -> Result<Reg, CodegenError> {
        if let Some(&reg) = self.reg_of.get(&root) {
            return Ok(reg);
        }
        for id in self.pool.reachable(&[root]) {
            if self.reg_of.contains_key(&id) {
                continue;
            }
            let reg = self.node(id)?;
            self.reg_of.insert(id, reg);
        }
        Ok(self.reg_of[&root])
    }

    /// Append `op`, folded to a constant when all its operands are constants.
    ///
    /// Folding evaluates the operation with the interpreter's own code, the same IEEE
    /// operation or `f64` method the JIT would run, so it changes no result (a NaN's payload
    /// aside). A select with a constant condition becomes the chosen operand.
    fn push(&mut self, op: Op) -> Reg {
        let (operands, n_operands) = op.operands();
        if let Op::Select(c, a, b) = op
            && self.is_constant[c as usize]
        {
            return if self.constant_values[c as usize] != 0.0 {
                a
            } else {
                b
            };
        }
        let folded = match op {
            Op::Const(_) | Op::Time | Op::State(_) | Op::Parameter(_) | Op::Unknown(_) => op,
            _ if operands[..n_operands]
                .iter()
                .all(|&r| self.is_constant[r as usize]) =>
            {
                let none = Inputs {
                    t: f64::NAN,
                    x: &[],
                    p: &[],
                    z: &[],
                };
                Op::Const(interp::eval_op(
                    &self.tables,
                    op,
                    none,
                    &self.constant_values,
                ))
            }
            _ => op,
        };
        let constant = match folded {
            Op::Const(c) => Some(c),
            _ => None,
        };
        self.ops.push(folded);
        self.is_constant.push(constant.is_some());
        self.constant_values.push(constant.unwrap_or(f64::NAN));
        (self.ops.len() - 1) as Reg
    }

    fn reg(&self, id: ExprId) -> Reg {
        // Children have smaller ids than their parent and are emitted first (ascending order).
        self.reg_of[&id]
    }

    /// Lower one node whose children are emitted; returns its register.
    fn node(&mut self, id: ExprId) -> Result<Reg, CodegenError> {
        let op = match self.pool.node(id) {
            Node::Const(bits) => Op::Const(f64::from_bits(*bits)),
            Node::Var(name) => return self.var(name),
            Node::Neg(a) => Op::Neg(self.reg(*a)),
            Node::Binary(op, a, b) => Op::Binary(*op, self.reg(*a), self.reg(*b)),
            Node::Compare(op, a, b) => Op::Compare(*op, self.reg(*a), self.reg(*b)),
            Node::If(c, a, b) => Op::Select(self.reg(*c), self.reg(*a), self.reg(*b)),
            Node::Call(func, args) => {
                let regs: Vec<Reg> = args.iter().map(|a| self.reg(*a)).collect();
                return self.call(*func, &regs);
            }
            Node::Table(t, a) => Op::Table(self.table(*t)?, self.reg(*a)),
            Node::TableSlope(t, a) => Op::Slope(self.table(*t)?, self.reg(*a)),
        };
        Ok(self.push(op))
    }

    fn var(&mut self, name: &str) -> Result<Reg, CodegenError> {
        let function = || self.name.to_string();
        let op = match self.layout.slot(name) {
            None => {
                return Err(CodegenError::UnknownVariable {
                    name: name.to_string(),
                    function: function(),
                });
            }
            Some(Slot::Bound(_)) => {
                return self.bound.get(name).copied().ok_or_else(|| {
                    CodegenError::UsedBeforeDefinition {
                        name: name.to_string(),
                        function: function(),
                    }
                });
            }
            Some(Slot::Time) => Op::Time,
            Some(Slot::State(i)) => Op::State(to_u32(i, self.name)?),
            Some(Slot::Parameter(i)) => Op::Parameter(to_u32(i, self.name)?),
            Some(Slot::Unknown(i)) => Op::Unknown(to_u32(i, self.name)?),
        };
        Ok(self.push(op))
    }

    fn call(&mut self, func: Func, args: &[Reg]) -> Result<Reg, CodegenError> {
        if !func.arity().accepts(args.len()) {
            return Err(CodegenError::UnsupportedNode {
                function: self.name.to_string(),
                detail: func.arity_message(args.len()),
            });
        }
        let op = match func {
            Func::Min | Func::Max => {
                let mut acc = args[0];
                for &next in &args[1..args.len() - 1] {
                    acc = self.push(Op::Pair(func, acc, next));
                }
                Op::Pair(func, acc, args[args.len() - 1])
            }
            Func::Atan2 | Func::Pow => Op::Pair(func, args[0], args[1]),
            Func::Step => Op::Step([args[0], args[1], args[2], args[3]]),
            Func::Ramp => Op::Ramp([args[0], args[1], args[2], args[3], args[4]]),
            Func::Sine => Op::Sine([args[0], args[1], args[2], args[3], args[4]]),
            _ => Op::Unary(func, args[0]),
        };
        Ok(self.push(op))
    }

    fn table(&mut self, table: TableId) -> Result<u32, CodegenError> {
        if let Some(&slot) = self.table_slot.get(&table) {
            return Ok(slot);
        }
        if table.index() >= self.pool.tables().len() {
            return Err(CodegenError::InvalidExpression {
                function: self.name.to_string(),
                detail: format!("table {} is not a table of the pool", table.0),
            });
        }
        self.tables.push(self.pool.table(table).clone());
        let slot = (self.tables.len() - 1) as u32;
        self.table_slot.insert(table, slot);
        Ok(slot)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn shared_nodes_are_emitted_once_and_bindings_first() {
        let mut pool = ExprPool::new();
        let u = pool.parse("2*t").unwrap();
        let e = pool.parse("(x + u)*(x + u) + min(x, 1, u)").unwrap();
        let mut layout = Layout::new();
        layout.time("t").unwrap();
        layout.state("x").unwrap();
        layout.bind("u", u).unwrap();
        layout.bind("unused", u).unwrap();
        let tape = lower(&pool, "f", &[(e, 2)], &layout).unwrap();
        // 2, t, 2*t | x, x+u, (x+u)^2, 1, min(x,1), min(.., u), sum
        assert_eq!(tape.ops.len(), 10);
        assert_eq!(tape.ops[1], Op::Time);
        assert_eq!(tape.n_out, 3);
        assert_eq!(tape.outputs, vec![(9, 2)]);
    }

    #[test]
    fn errors_name_the_culprit() {
        let mut pool = ExprPool::new();
        let e = pool.parse("a + b").unwrap();
        let mut layout = Layout::new();
        layout.parameter("a").unwrap();
        let err = lower(&pool, "rhs", &[(e, 0)], &layout).unwrap_err();
        assert_eq!(err.to_string(), "unknown variable `b` in function `rhs`");
        let err = lower(&pool, "rhs", &[(ExprId(999), 0)], &layout).unwrap_err();
        assert!(err.to_string().contains("root 999 is not a node"), "{err}");
        let a = pool.var("a");
        let err = lower(&pool, "rhs", &[(a, 0), (a, 0)], &layout).unwrap_err();
        assert_eq!(
            err.to_string(),
            "output 0 of function `rhs` is written twice"
        );
        // A binding that reads a later binding.
        let mut pool = ExprPool::new();
        let u = pool.parse("w + 1").unwrap();
        let w = pool.parse("2").unwrap();
        let e = pool.parse("u").unwrap();
        let mut layout = Layout::new();
        layout.bind("u", u).unwrap();
        layout.bind("w", w).unwrap();
        let err = lower(&pool, "rhs", &[(e, 0)], &layout).unwrap_err();
        assert_eq!(
            err.to_string(),
            "`w` is used before it is defined in function `rhs`"
        );
    }
}
