//! SI units: parse unit text such as `MPa`, `m^2/s/Pa^0.5`, convert to SI.

use serde::{Deserialize, Serialize};

/// Exponents of the SI base dimensions (kg, m, s, A, K, mol, cd), in halves so that
/// orifice coefficients (`Pa^0.5`) are exact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Dimension(pub [i16; 7]);

/// A unit: a scale to SI and a dimension.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    /// Multiply a value in this unit by `scale` to get SI.
    pub scale: f64,
    /// The dimension.
    pub dimension: Dimension,
}
