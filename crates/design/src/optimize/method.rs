//! [`Method`]: which search, with its settings, as plain serde data, and the one place that
//! builds a boxed [`Search`] from it.

use super::complex::{Complex, ComplexConfig, SearchError};
use super::golden::{GoldenSection, GoldenSectionConfig};
use super::nelder_mead::{NelderMead, NelderMeadConfig};
use super::rf::{ComplexRf, ComplexRfConfig};
use super::search::Search;
use serde::{Deserialize, Serialize};

/// A search method and its settings. Serialised with the tag `method` and the settings beside
/// it, every setting optional (its documented default), for example
/// `{"method": "complex-rf", "seed": 3}` or, in TOML, `method = "golden-section"`.
///
/// | `method` | search | settings |
/// |---|---|---|
/// | `complex` (default) | Box's Complex as the book gives it | [`ComplexConfig`] (σ, α, β, δ, θ, seed) |
/// | `complex-rf` | Complex-RF (Krus & Ölvander, Hopsan's default) | [`ComplexRfConfig`] (σ, α, rf, γ, β, seed) |
/// | `complex-rfp` | Complex-RFP: several worst points reflected at once | [`ComplexRfConfig`] with `candidates` |
/// | `nelder-mead` | Nelder–Mead with bounds | [`NelderMeadConfig`] (ρ, χ, γ, σ, β, step, seed) |
/// | `golden-section` | one parameter: scan, then golden section (§9.4.2) | [`GoldenSectionConfig`] |
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "kebab-case")]
pub enum Method {
    /// Box's Complex with LaBrooy's rules ([`Complex`]).
    Complex(ComplexConfig),
    /// Complex-RF ([`ComplexRf::new`]).
    ComplexRf(ComplexRfConfig),
    /// Complex-RFP ([`ComplexRf::parallel`]).
    ComplexRfp(ComplexRfConfig),
    /// Nelder–Mead ([`NelderMead`]).
    NelderMead(NelderMeadConfig),
    /// Golden-section search after a coarse scan ([`GoldenSection`]), one parameter only.
    GoldenSection(GoldenSectionConfig),
}

impl Default for Method {
    fn default() -> Self {
        Method::Complex(ComplexConfig::default())
    }
}

impl Method {
    /// The names `method` takes, in the table's order.
    pub const NAMES: [&'static str; 5] = [
        "complex",
        "complex-rf",
        "complex-rfp",
        "nelder-mead",
        "golden-section",
    ];

    /// The method's name, as serialised.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Complex(_) => "complex",
            Method::ComplexRf(_) => "complex-rf",
            Method::ComplexRfp(_) => "complex-rfp",
            Method::NelderMead(_) => "nelder-mead",
            Method::GoldenSection(_) => "golden-section",
        }
    }

    /// The method with its settings' defaults, by name.
    ///
    /// # Errors
    ///
    /// [`SearchError::UnknownMethod`] naming the known methods.
    pub fn from_name(name: &str) -> Result<Self, SearchError> {
        Ok(match name {
            "complex" => Method::Complex(ComplexConfig::default()),
            "complex-rf" => Method::ComplexRf(ComplexRfConfig::default()),
            "complex-rfp" => Method::ComplexRfp(ComplexRfConfig::default()),
            "nelder-mead" => Method::NelderMead(NelderMeadConfig::default()),
            "golden-section" => Method::GoldenSection(GoldenSectionConfig::default()),
            _ => {
                return Err(SearchError::UnknownMethod {
                    name: name.to_owned(),
                    known: Self::NAMES.join(", "),
                });
            }
        })
    }

    /// The seed, if the method has one (golden section has none).
    pub fn seed(&self) -> Option<u64> {
        match self {
            Method::Complex(c) => Some(c.seed),
            Method::ComplexRf(c) | Method::ComplexRfp(c) => Some(c.seed),
            Method::NelderMead(c) => Some(c.seed),
            Method::GoldenSection(_) => None,
        }
    }

    /// The method with its seed replaced (golden section has none and is returned as it is).
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        match &mut self {
            Method::Complex(c) => c.seed = seed,
            Method::ComplexRf(c) | Method::ComplexRfp(c) => c.seed = seed,
            Method::NelderMead(c) => c.seed = seed,
            Method::GoldenSection(_) => {}
        }
        self
    }

    /// Starts the search over the parameters bounded by `bounds` (each `(min, max)`,
    /// inclusive) from the feasible point `start`.
    ///
    /// # Errors
    ///
    /// [`SearchError`] for no parameters, bounds and start of different lengths, bounds with
    /// `min ≥ max` or not finite, a start value outside its bounds, σ < n + 1, golden section
    /// with other than one parameter, or a setting out of its range (naming the parameter or
    /// the setting).
    pub fn build(
        &self,
        bounds: &[(f64, f64)],
        start: &[f64],
    ) -> Result<Box<dyn Search>, SearchError> {
        Ok(match self {
            Method::Complex(c) => Box::new(Complex::new(bounds, start, c)?),
            Method::ComplexRf(c) => Box::new(ComplexRf::new(bounds, start, c)?),
            Method::ComplexRfp(c) => Box::new(ComplexRf::parallel(bounds, start, c)?),
            Method::NelderMead(c) => Box::new(NelderMead::new(bounds, start, c)?),
            Method::GoldenSection(c) => Box::new(GoldenSection::new(bounds, start, c)?),
        })
    }
}
