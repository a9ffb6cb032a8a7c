//! The sparse linear solves of the stiff method: faer's sparse LU of `diag·I − J` on the
//! Jacobian's pattern plus the diagonal.
//!
//! The compressed-column structure, the position of every Jacobian entry and diagonal entry in
//! it, faer's symbolic analysis (COLAMD column ordering, elimination tree, simplicial or
//! supernodal choice) and the scratch memory are all made once per solve, in [`SparseLu::new`].
//! A factorisation only writes the values and runs faer's numeric LU with the reused symbolic
//! analysis.
//!
//! What faer still allocates per numeric factorisation: on the simplicial path (what faer picks
//! for the banded, low-fill Jacobians of lumped lines) only growth of the `L` and `U` buffers
//! when a new pivot sequence makes more fill than any before (their capacity is kept from one
//! factorisation to the next, so in practice nothing after the first); on the supernodal path
//! a small per-supernode work list. The triangular solves allocate nothing.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::lu::{
    LuRef, LuSymbolicParams, NumericLu, SymbolicLu, factorize_symbolic_lu,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par};

/// A sparse LU of `diag·I − J` for one Jacobian pattern, refactorised in place.
pub(crate) struct SparseLu {
    n: usize,
    /// Compressed columns of the pattern ∪ diagonal: column starts and row indices.
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// The matrix values, in compressed-column order.
    values: Vec<f64>,
    /// Where Jacobian entry `k` (pattern order) and diagonal entry `i` sit in `values`.
    jac_slot: Vec<usize>,
    diag_slot: Vec<usize>,
    symbolic: SymbolicLu<usize>,
    numeric: NumericLu<usize, f64>,
    factored: bool,
    scratch: MemBuffer,
}

impl SparseLu {
    /// The structure for the `n × n` Jacobian with entries at `pattern` (row, column), checked
    /// (in range, sorted row-major, no duplicates), and faer's symbolic analysis of it.
    pub(crate) fn new(n: usize, pattern: &[(u32, u32)]) -> Result<Self, String> {
        check_pattern(n, pattern)?;
        // Count per column (each column also holds its diagonal entry, once).
        let mut count = vec![1usize; n];
        for &(r, c) in pattern {
            if r != c {
                count[c as usize] += 1;
            }
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        for c in 0..n {
            col_ptr.push(col_ptr[c] + count[c]);
        }
        let nnz = col_ptr[n];
        let mut row_idx = vec![0usize; nnz];
        let mut diag_slot = vec![0usize; n];
        let mut jac_slot = vec![0usize; pattern.len()];
        // Walking the pattern row by row fills every column in increasing row order; the
        // diagonal is placed when its row is reached (before any entry of a later row).
        let mut next: Vec<usize> = col_ptr[..n].to_vec();
        let mut k = 0;
        for (r, diag) in diag_slot.iter_mut().enumerate() {
            let row_start = k;
            while k < pattern.len() && pattern[k].0 as usize == r {
                k += 1;
            }
            let row = &pattern[row_start..k];
            let mut place = |c: usize, row_idx: &mut [usize]| {
                let slot = next[c];
                next[c] += 1;
                row_idx[slot] = r;
                slot
            };
            // Entries left of the diagonal, the diagonal, then entries right of it; column
            // order inside a row does not matter for the column-wise order of rows.
            for (offset, &(_, c)) in row.iter().enumerate() {
                let c = c as usize;
                if c == r {
                    continue;
                }
                jac_slot[row_start + offset] = place(c, &mut row_idx);
            }
            *diag = place(r, &mut row_idx);
            if let Some(offset) = row.iter().position(|&(_, c)| c as usize == r) {
                jac_slot[row_start + offset] = *diag;
            }
        }
        let structure = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let symbolic = factorize_symbolic_lu(structure, LuSymbolicParams::default())
            .map_err(|e| format!("sparse LU symbolic analysis failed: {e:?}"))?;
        let par = Par::Seq;
        let req = StackReq::or(
            symbolic.factorize_numeric_lu_scratch::<f64>(par, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, par),
        );
        let scratch = MemBuffer::try_new(req)
            .map_err(|_| "cannot allocate the sparse LU work space".to_owned())?;
        Ok(Self {
            n,
            col_ptr,
            row_idx,
            values: vec![0.0; nnz],
            jac_slot,
            diag_slot,
            symbolic,
            numeric: NumericLu::new(),
            factored: false,
            scratch,
        })
    }

    /// Entries of the factorised matrix (the pattern plus the diagonal).
    #[cfg(test)]
    pub(crate) fn nnz(&self) -> usize {
        self.values.len()
    }

    /// Factorises `diag·I − J` with the Jacobian values `jac` in pattern order; `false` when
    /// faer finds it singular.
    pub(crate) fn factor_shifted(&mut self, diag: f64, jac: &[f64]) -> bool {
        self.values.fill(0.0);
        for &slot in &self.diag_slot {
            self.values[slot] = diag;
        }
        for (&slot, &v) in self.jac_slot.iter().zip(jac) {
            self.values[slot] -= v;
        }
        let structure = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        let matrix = SparseColMatRef::new(structure, &self.values);
        let stack = MemStack::new(&mut self.scratch);
        self.factored = self
            .symbolic
            .factorize_numeric_lu(
                &mut self.numeric,
                matrix,
                Par::Seq,
                stack,
                Default::default(),
            )
            .is_ok();
        self.factored
    }

    /// Solves the last factorised system in place; `false` when there is no usable
    /// factorisation or the solution is not finite (a numerically singular matrix).
    pub(crate) fn solve(&mut self, b: &mut [f64]) -> bool {
        if !self.factored {
            return false;
        }
        let lu = LuRef::new_unchecked(&self.symbolic, &self.numeric);
        let n = b.len();
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        lu.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.scratch));
        b.iter().all(|v| v.is_finite())
    }
}

/// A Jacobian pattern the solver can build on: entries in range, sorted row-major, no repeats.
pub(crate) fn check_pattern(n: usize, pattern: &[(u32, u32)]) -> Result<(), String> {
    if let Some(&(r, c)) = pattern
        .iter()
        .find(|&&(r, c)| r as usize >= n || c as usize >= n)
    {
        return Err(format!(
            "the Jacobian pattern has entry ({r}, {c}) outside the {n} × {n} matrix"
        ));
    }
    if let Some(w) = pattern.windows(2).find(|w| w[1] <= w[0]) {
        return Err(format!(
            "the Jacobian pattern must be sorted row-major without repeats, but ({}, {}) is followed by ({}, {})",
            w[0].0, w[0].1, w[1].0, w[1].1
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_shifted_system_on_a_pattern_without_the_diagonal() {
        // J = [[0, 2, 0], [3, 0, 1], [0, 0, 4]] (no diagonal except (2, 2)).
        let pattern = [(0, 1), (1, 0), (1, 2), (2, 2)];
        let jac = [2.0, 3.0, 1.0, 4.0];
        let mut lu = SparseLu::new(3, &pattern).expect("valid pattern");
        assert_eq!(lu.nnz(), 6);
        // 5I − J = [[5, −2, 0], [−3, 5, −1], [0, 0, 1]]; x = (1, 2, 3).
        assert!(lu.factor_shifted(5.0, &jac));
        let mut b = [5.0 - 4.0, -3.0 + 10.0 - 3.0, 3.0];
        assert!(lu.solve(&mut b));
        for (got, want) in b.iter().zip([1.0, 2.0, 3.0]) {
            approx::assert_relative_eq!(*got, want, epsilon = 1e-13);
        }
        // Refactorise with other values on the same structure.
        assert!(lu.factor_shifted(2.0, &[1.0, 1.0, 0.0, 0.0]));
        let mut b = [2.0 - 1.0, -1.0 + 2.0, 2.0]; // x = (1, 1, 1)
        assert!(lu.solve(&mut b));
        approx::assert_relative_eq!(b[2], 1.0, epsilon = 1e-13);
    }

    #[test]
    fn bad_patterns_are_rejected() {
        assert!(check_pattern(2, &[(0, 2)]).is_err_and(|e| e.contains("outside")));
        assert!(check_pattern(2, &[(1, 0), (0, 1)]).is_err_and(|e| e.contains("sorted")));
        assert!(check_pattern(2, &[(0, 1), (0, 1)]).is_err_and(|e| e.contains("repeats")));
        assert!(check_pattern(2, &[(0, 0), (1, 1)]).is_ok());
    }
}
