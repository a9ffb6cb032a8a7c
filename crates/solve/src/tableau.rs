//! The Dormand–Prince 5(4) tableau as plain data: the one copy of its coefficients.
//!
//! `dopri5.rs` computes its stages from these constants in a hand-written loop, and
//! [`DOPRI5_TABLEAU`] gives the same coefficients *with their operation order* to whoever
//! compiles the stages elsewhere (the `design` crate passes it to codegen's fused stages, which
//! must reproduce this crate's results bit for bit, so the order of the sums matters as much as
//! the numbers).

use serde::Serialize;

pub(crate) const C2: f64 = 1.0 / 5.0;
pub(crate) const C3: f64 = 3.0 / 10.0;
pub(crate) const C4: f64 = 4.0 / 5.0;
pub(crate) const C5: f64 = 8.0 / 9.0;
pub(crate) const A21: f64 = 1.0 / 5.0;
pub(crate) const A31: f64 = 3.0 / 40.0;
pub(crate) const A32: f64 = 9.0 / 40.0;
pub(crate) const A41: f64 = 44.0 / 45.0;
pub(crate) const A42: f64 = -56.0 / 15.0;
pub(crate) const A43: f64 = 32.0 / 9.0;
pub(crate) const A51: f64 = 19372.0 / 6561.0;
pub(crate) const A52: f64 = -25360.0 / 2187.0;
pub(crate) const A53: f64 = 64448.0 / 6561.0;
pub(crate) const A54: f64 = -212.0 / 729.0;
pub(crate) const A61: f64 = 9017.0 / 3168.0;
pub(crate) const A62: f64 = -355.0 / 33.0;
pub(crate) const A63: f64 = 46732.0 / 5247.0;
pub(crate) const A64: f64 = 49.0 / 176.0;
pub(crate) const A65: f64 = -5103.0 / 18656.0;
pub(crate) const A71: f64 = 35.0 / 384.0;
pub(crate) const A73: f64 = 500.0 / 1113.0;
pub(crate) const A74: f64 = 125.0 / 192.0;
pub(crate) const A75: f64 = -2187.0 / 6784.0;
pub(crate) const A76: f64 = 11.0 / 84.0;
pub(crate) const E1: f64 = 71.0 / 57600.0;
pub(crate) const E3: f64 = -71.0 / 16695.0;
pub(crate) const E4: f64 = 71.0 / 1920.0;
pub(crate) const E5: f64 = -17253.0 / 339200.0;
pub(crate) const E6: f64 = 22.0 / 525.0;
pub(crate) const E7: f64 = -1.0 / 40.0;

/// One new stage of an explicit Runge–Kutta attempt, with the operation order of its stage
/// point `y = x + h·Σ a_j·k_j` (stages `k_j` numbered from 0 = `k1`).
///
/// The point is `(x + h·(Σ prefix)) + (h·a_last)·k_last`: the earlier stages summed left to
/// right and multiplied by `h` once, then the newest stage added last, so only one multiply-add
/// waits for the newest derivative. With `split_first` a single prefix term is written
/// `x + (h·a)·k` instead of `x + h·(a·k)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StageRow {
    /// The stage's node `c` (its time is `t + c·h`); `None`: the step's end, evaluated at the
    /// end-stage time the driver gives (just left of a stop time).
    pub node: Option<f64>,
    /// `(j, a_j)` of the earlier stages, in summation order.
    pub prefix: &'static [(usize, f64)],
    /// Write a one-term prefix as `(h·a)·k` (see above).
    pub split_first: bool,
    /// `(j, a_j)` of the newest stage.
    pub last: (usize, f64),
}

/// The Dormand–Prince 5(4) attempt as data: six new stages (the sixth stage point is the
/// 5th-order solution `y1`, and the seventh stage `f(t + h, y1)` is the next step's first), and
/// the embedded error `h·Σ e_j·k_j + (h·e_7)·k_7`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Dopri5Tableau {
    /// The stage points of `k2 … k7`, in order (the last one is `y1`).
    pub stages: [StageRow; 6],
    /// `(j, e_j)` of the error estimate's sum, in summation order.
    pub error_prefix: [(usize, f64); 5],
    /// `(j, e_j)` of the newest stage in the error estimate.
    pub error_last: (usize, f64),
}

/// The tableau `solve`'s Dormand–Prince method uses, in its operation order.
pub const DOPRI5_TABLEAU: Dopri5Tableau = Dopri5Tableau {
    stages: [
        StageRow {
            node: Some(C2),
            prefix: &[],
            split_first: false,
            last: (0, A21),
        },
        StageRow {
            node: Some(C3),
            prefix: &[(0, A31)],
            split_first: true,
            last: (1, A32),
        },
        StageRow {
            node: Some(C4),
            prefix: &[(0, A41), (1, A42)],
            split_first: false,
            last: (2, A43),
        },
        StageRow {
            node: Some(C5),
            prefix: &[(0, A51), (1, A52), (2, A53)],
            split_first: false,
            last: (3, A54),
        },
        StageRow {
            node: None,
            prefix: &[(0, A61), (1, A62), (2, A63), (3, A64)],
            split_first: false,
            last: (4, A65),
        },
        StageRow {
            node: None,
            prefix: &[(0, A71), (2, A73), (3, A74), (4, A75)],
            split_first: false,
            last: (5, A76),
        },
    ],
    error_prefix: [(0, E1), (2, E3), (3, E4), (4, E5), (5, E6)],
    error_last: (6, E7),
};

#[cfg(test)]
mod tests {
    use super::*;

    /// The classical order conditions up to order 2 and the row sums `Σ_j a_ij = c_i`, as a
    /// check that the data is the Dormand–Prince tableau and not a mistyped copy.
    #[test]
    fn rows_sum_to_their_nodes_and_weights_to_one() {
        let nodes = [C2, C3, C4, C5, 1.0, 1.0];
        for (row, c) in DOPRI5_TABLEAU.stages.iter().zip(nodes) {
            let sum: f64 = row.prefix.iter().map(|&(_, a)| a).sum::<f64>() + row.last.1;
            assert!((sum - c).abs() < 1e-14, "{row:?}: {sum} != {c}");
            assert!(row.node.is_none_or(|n| n == c));
        }
        // The error weights are b − b̂ and sum to 0.
        let e: f64 = DOPRI5_TABLEAU
            .error_prefix
            .iter()
            .map(|&(_, e)| e)
            .sum::<f64>()
            + DOPRI5_TABLEAU.error_last.1;
        assert!(e.abs() < 1e-15, "{e}");
        // Σ b_j c_j = 1/2 for the 5th-order weights (the sixth stage row).
        let stage_nodes = [0.0, C2, C3, C4, C5, 1.0];
        let y1 = &DOPRI5_TABLEAU.stages[5];
        let bc: f64 = y1
            .prefix
            .iter()
            .chain(std::iter::once(&y1.last))
            .map(|&(j, b)| b * stage_nodes[j])
            .sum();
        assert!((bc - 0.5).abs() < 1e-14, "{bc}");
    }
}
