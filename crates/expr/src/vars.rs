//! Free variables and substitution.

use crate::node::{ExprId, Node};
use crate::pool::ExprPool;
use std::collections::{BTreeMap, BTreeSet, HashMap};

impl ExprPool {
    /// The names of the variables in `id`, sorted.
    pub fn free_vars(&self, id: ExprId) -> BTreeSet<String> {
        self.free_vars_all(&[id])
    }

    /// The names of the variables in any of `roots`, sorted.
    pub fn free_vars_all(&self, roots: &[ExprId]) -> BTreeSet<String> {
        self.reachable(roots)
            .into_iter()
            .filter_map(|id| match self.node(id) {
                Node::Var(name) => Some(name.clone()),
                _ => None,
            })
            .collect()
    }

    /// Whether variable `name` occurs in `id`.
    pub fn depends_on(&self, id: ExprId, name: &str) -> bool {
        self.reachable(&[id])
            .into_iter()
            .any(|n| matches!(self.node(n), Node::Var(v) if v == name))
    }

    /// `id` with each variable named in `map` replaced by its expression (simultaneously: the
    /// replacements are not themselves substituted into).
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("C*dp + x").unwrap();
    /// let v = pool.parse("V0/B").unwrap();
    /// let e = pool.substitute(e, &[("C".to_string(), v)].into());
    /// assert_eq!(pool.display(e).to_string(), "V0/B*dp + x");
    /// ```
    pub fn substitute(&mut self, id: ExprId, map: &BTreeMap<String, ExprId>) -> ExprId {
        self.substitute_all(&[id], map)[0]
    }

    /// [`substitute`](Self::substitute) on several roots at once, sharing the rebuilt nodes.
    pub fn substitute_all(
        &mut self,
        roots: &[ExprId],
        map: &BTreeMap<String, ExprId>,
    ) -> Vec<ExprId> {
        self.rebuild(roots, |pool, id| match pool.node(id) {
            Node::Var(name) => map.get(name).copied(),
            _ => None,
        })
    }

    /// `id` with every occurrence of a subexpression that is a key of `map` replaced by its value
    /// (simultaneously; outermost matches win).
    pub fn replace(&mut self, id: ExprId, map: &HashMap<ExprId, ExprId>) -> ExprId {
        self.rebuild(&[id], |_, old| map.get(&old).copied())[0]
    }

    /// `id` with each variable replaced by `f(pool, name)` where that is `Some` (simultaneously).
    ///
    /// ```
    /// let mut pool = expr::ExprPool::new();
    /// let e = pool.parse("x + y").unwrap();
    /// let e = pool.map_vars(e, |pool, name| (name == "y").then(|| pool.num(2.0)));
    /// assert_eq!(pool.display(e).to_string(), "x + 2");
    /// ```
    pub fn map_vars(
        &mut self,
        id: ExprId,
        mut f: impl FnMut(&mut ExprPool, &str) -> Option<ExprId>,
    ) -> ExprId {
        self.rebuild(&[id], |pool, old| match pool.node(old) {
            Node::Var(name) => {
                let name = name.clone();
                f(pool, &name)
            }
            _ => None,
        })[0]
    }

    /// `id` with variables renamed by `f` (`None` keeps the name).
    pub fn rename_vars(&mut self, id: ExprId, mut f: impl FnMut(&str) -> Option<String>) -> ExprId {
        self.rebuild(&[id], |pool, old| match pool.node(old) {
            Node::Var(name) => f(name).map(|new| pool.var(&new)),
            _ => None,
        })[0]
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn free_vars_sorted_and_deduplicated() {
        let mut p = ExprPool::new();
        let e = p.parse("z + y*x + if(t > 1, x, sin(w))").unwrap();
        let vars: Vec<String> = p.free_vars(e).into_iter().collect();
        assert_eq!(vars, ["t", "w", "x", "y", "z"]);
        assert!(p.depends_on(e, "w"));
        assert!(!p.depends_on(e, "q"));
        let c = p.parse("1 + 2").unwrap();
        assert!(p.free_vars(c).is_empty());
    }

    #[test]
    fn substitution_is_simultaneous() {
        let mut p = ExprPool::new();
        let e = p.parse("x + y").unwrap();
        let x = p.var("x");
        let y = p.var("y");
        let swapped = p.substitute(e, &[("x".to_string(), y), ("y".to_string(), x)].into());
        assert_eq!(p.display(swapped).to_string(), "y + x");
        let same = p.substitute(e, &BTreeMap::new());
        assert_eq!(same, e);
    }

    #[test]
    fn replace_subexpressions_and_rename() {
        let mut p = ExprPool::new();
        let e = p.parse("(a + b)*(a + b) + a").unwrap();
        let ab = p.parse("a + b").unwrap();
        let s = p.var("s");
        let r = p.replace(e, &[(ab, s)].into());
        assert_eq!(p.display(r).to_string(), "s*s + a");
        let r = p.rename_vars(e, |n| (n == "a").then(|| "A".to_string()));
        assert_eq!(p.display(r).to_string(), "(A + b)*(A + b) + A");
    }

    #[test]
    fn deep_substitution_does_not_overflow() {
        let mut p = ExprPool::new();
        let x = p.var("x");
        let mut e = x;
        for _ in 0..100_000 {
            e = p.add(e, x);
        }
        let y = p.var("y");
        let r = p.substitute(e, &[("x".to_string(), y)].into());
        assert_eq!(p.free_vars(r).into_iter().collect::<Vec<_>>(), ["y"]);
    }
}
