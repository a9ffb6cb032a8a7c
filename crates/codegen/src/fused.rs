//! The tableau a fused Dormand–Prince attempt compiles: given by the caller as data, because
//! the coefficients and their operation order belong to the integrator (`solve`'s
//! `DOPRI5_TABLEAU`; the `design` crate converts it), and codegen does not depend on solve.

use crate::error::CodegenError;
use serde::{Deserialize, Serialize};

/// One new stage of the attempt: its stage point is
/// `(x + h·(Σ_prefix a_j·k_j)) + (h·a_last)·k_last`, or `(x + (h·a)·k) + (h·a_last)·k_last`
/// with `split_first` and a single prefix term; stages `k_j` are numbered from 0 (`k1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FusedStage {
    /// The stage's node `c` (time `t + c·h`); `None`: the step's end, at the `t_right` given.
    pub node: Option<f64>,
    /// `(j, a_j)` of the earlier stages, in summation order.
    pub prefix: Vec<(usize, f64)>,
    /// Write a single prefix term as `(h·a)·k`.
    pub split_first: bool,
    /// `(j, a_j)` of the newest stage, added last.
    pub last: (usize, f64),
}

/// A Dormand–Prince 5(4) attempt as data: six new stages (the sixth stage point is the
/// 5th-order solution `y1`) and the embedded error `h·Σ e_j·k_j + (h·e_last)·k_last`, whose
/// scaled sum of squares the fused code returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FusedTableau {
    /// The stage points of `k2 … k7`, in order.
    pub stages: Vec<FusedStage>,
    /// `(j, e_j)` of the error estimate's sum, in summation order.
    pub error_prefix: Vec<(usize, f64)>,
    /// `(j, e_j)` of the newest stage in the error estimate.
    pub error_last: (usize, f64),
}

impl FusedTableau {
    /// Checks the shape the fused code assumes: six stages, each reading only earlier stages,
    /// and an error estimate over the seven stages.
    pub(crate) fn validate(&self) -> Result<(), CodegenError> {
        let invalid = |detail: String| {
            Err(CodegenError::InvalidModel {
                detail: format!("fused Dormand–Prince tableau: {detail}"),
            })
        };
        if self.stages.len() != 6 {
            return invalid(format!("{} stages, 6 expected", self.stages.len()));
        }
        for (s, stage) in self.stages.iter().enumerate() {
            // Stage s computes k_{s+1} from k_0 … k_s.
            let reads = stage.prefix.iter().chain(std::iter::once(&stage.last));
            if let Some(&(j, _)) = reads.clone().find(|&&(j, _)| j > s) {
                return invalid(format!("stage {} reads stage {j}, not yet computed", s + 2));
            }
            if reads.clone().any(|&(_, a)| !a.is_finite())
                || stage.node.is_some_and(|c| !c.is_finite())
            {
                return invalid(format!("stage {} has a non-finite coefficient", s + 2));
            }
            if stage.split_first && stage.prefix.len() != 1 {
                return invalid(format!(
                    "stage {} splits a prefix of {} terms",
                    s + 2,
                    stage.prefix.len()
                ));
            }
        }
        let error = self
            .error_prefix
            .iter()
            .chain(std::iter::once(&self.error_last));
        if error.clone().any(|&(j, e)| j > 6 || !e.is_finite()) {
            return invalid("the error estimate reads beyond k7 or has a non-finite weight".into());
        }
        Ok(())
    }
}
