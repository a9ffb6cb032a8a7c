//! From the book's "parallel statement" to execution order (the CSSL sort of Ch. 6): Tarjan's
//! strongly connected components over the algebraic equations' dependency graph.
//!
//! A component of more than one equation, or one equation that reads its own object, is an
//! algebraic loop.

/// The strongly connected components of the graph `adjacency` (node `v` depends on each
/// `adjacency[v][k]`), dependencies first: every component comes after the components it
/// depends on. Nodes within a component are sorted ascending.
///
/// Iterative (no recursion), so 10⁶-node chains are fine.
pub(crate) fn components(adjacency: &[Vec<u32>]) -> Vec<Vec<u32>> {
    let n = adjacency.len();
    let mut t = Tarjan {
        index: vec![UNVISITED; n],
        low: vec![0; n],
        on_stack: vec![false; n],
        stack: Vec::new(),
        calls: Vec::new(),
        next: 0,
    };
    let mut out = Vec::new();
    for start in 0..n as u32 {
        if t.index[start as usize] == UNVISITED {
            t.visit(start);
            t.run(adjacency, &mut out);
        }
    }
    out
}

const UNVISITED: u32 = u32::MAX;

/// Tarjan's bookkeeping, with an explicit call stack of `(node, next edge)`.
struct Tarjan {
    index: Vec<u32>,
    low: Vec<u32>,
    on_stack: Vec<bool>,
    stack: Vec<u32>,
    calls: Vec<(u32, usize)>,
    next: u32,
}

impl Tarjan {
    fn visit(&mut self, v: u32) {
        self.index[v as usize] = self.next;
        self.low[v as usize] = self.next;
        self.next += 1;
        self.stack.push(v);
        self.on_stack[v as usize] = true;
        self.calls.push((v, 0));
    }

    fn run(&mut self, adjacency: &[Vec<u32>], out: &mut Vec<Vec<u32>>) {
        while let Some(&(v, pos)) = self.calls.last() {
            let vi = v as usize;
            if let Some(&w) = adjacency[vi].get(pos) {
                if let Some(top) = self.calls.last_mut() {
                    top.1 += 1;
                }
                if self.index[w as usize] == UNVISITED {
                    self.visit(w);
                } else if self.on_stack[w as usize] {
                    self.low[vi] = self.low[vi].min(self.index[w as usize]);
                }
                continue;
            }
            self.calls.pop();
            if let Some(&(u, _)) = self.calls.last() {
                self.low[u as usize] = self.low[u as usize].min(self.low[vi]);
            }
            if self.low[vi] == self.index[vi] {
                let mut component = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on_stack[w as usize] = false;
                    component.push(w);
                    if w == v {
                        break;
                    }
                }
                component.sort_unstable();
                out.push(component);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn dependencies_come_first_and_cycles_group() {
        // 0 → 1 → 2 → 1, 3 → 0, 4 alone.
        let adjacency = vec![vec![1], vec![2], vec![1], vec![0], vec![]];
        let c = components(&adjacency);
        assert_eq!(c, vec![vec![1, 2], vec![0], vec![3], vec![4]]);
    }

    #[test]
    fn self_loop_is_its_own_component() {
        let c = components(&[vec![0], vec![0]]);
        assert_eq!(c, vec![vec![0], vec![1]]);
    }

    #[test]
    fn long_chains_do_not_overflow() {
        let n = 1_000_000u32;
        let adjacency: Vec<Vec<u32>> = (0..n)
            .map(|i| if i + 1 < n { vec![i + 1] } else { vec![] })
            .collect();
        let c = components(&adjacency);
        assert_eq!(c.len(), n as usize);
        assert_eq!(c[0], vec![n - 1]);
        let ring: Vec<Vec<u32>> = (0..n).map(|i| vec![(i + 1) % n]).collect();
        assert_eq!(components(&ring).len(), 1);
    }
}
