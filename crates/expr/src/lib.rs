//! The symbolic core of hydrobond: a hash-consed expression DAG shared by every stage.
//!
//! (Skeleton: the parser, printers, evaluator and units are being filled in.)

use serde::{Deserialize, Serialize};
use std::collections::HashMap;

pub mod units;

/// The index of an expression node inside an [`ExprPool`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ExprId(pub u32);

/// One node of the expression DAG.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Node {
    /// A number, stored by its bits so that nodes hash.
    Const(u64),
    /// A named variable or parameter.
    Var(String),
}

/// A hash-consed store of expressions: structurally equal expressions share one [`ExprId`].
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct ExprPool {
    nodes: Vec<Node>,
    #[serde(skip)]
    index: HashMap<Node, ExprId>,
}

impl ExprPool {
    /// An empty pool.
    pub fn new() -> Self {
        Self::default()
    }

    /// Intern `node`, returning the id of the existing equal node if there is one.
    pub fn intern(&mut self, node: Node) -> ExprId {
        if let Some(id) = self.index.get(&node) {
            return *id;
        }
        let id = ExprId(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    /// The node behind `id`.
    pub fn node(&self, id: ExprId) -> &Node {
        &self.nodes[id.0 as usize]
    }
}
