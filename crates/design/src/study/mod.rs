//! Parameter studies: the book's Ch. 9 "set of discrete solutions of the system model, with the
//! chosen parameter varied over its allowed range". A study names a model, the run settings,
//! the outputs of interest and axes (parameters or initial values, each with its values), and
//! expands into points, each a [`RunInput`] for the [`Simulator`](crate::Simulator).
//!
//! The file format is documented in `docs/study-format.md`. In brief:
//!
//! ```toml
//! model = "valve_cylinder_load.hbm"   # relative to the study file
//! t_end = "0.5 s"                     # a time, or seconds
//! points = 501                        # output grid (default 501)
//! solver = "dopri5"                   # or "rk4" (with optional dt = "1 ms") or "stiff"
//! rtol = 1e-6
//! atol = 1e-9
//! outputs = ["Pa", "Xm_dot"]
//! combine = "grid"                    # or "zip"
//!
//! [[axis]]
//! name = "B"                          # a parameter of the model
//! values = ["1380 MPa", "1035 MPa", "518 MPa"]
//!
//! [[axis]]
//! name = "Kf"
//! linspace = { from = "1 kN*s/m", to = "3 kN*s/m", n = 11 }   # also logspace
//!
//! [[axis]]
//! init = "Pa"                         # the initial value of a state
//! values = ["0 MPa", "7 MPa"]
//! ```
//!
//! A sampled study replaces `combine` by a `[sample]` table (`method = "random"` or
//! `"latin-hypercube"`, `n`, `seed`) and gives each axis `bounds = { from, to }` (with
//! `log = true` to draw in the logarithm).
//!
//! # The flow
//!
//! 1. [`StudySpec::parse`] (or [`StudySpec::read`]) reads a study file, [`CliStudy::to_spec`]
//!    builds one from command-line pieces ([`Axis::parse_cli`]: `--vary "Kf=1..3 kN*s/m:11"`),
//!    [`StudySpec::new`] from code. Nothing is checked against the model yet, and nothing but
//!    the study file is read: [`StudySpec::model`] is the model's path, for the caller to load.
//! 2. [`StudySpec::resolve`] checks it against the model's [`StateModel`](algebra::StateModel)
//!    and gives a [`Study`].
//! 3. [`Study::len`] and [`Study::point`] give point `k` in O(number of axes), without the
//!    others ([`Study::shard`] splits the indices for `--shard K/N`); [`Study::points`]
//!    iterates over all of them. [`Study::fingerprint`] tells whether shard outputs belong to
//!    one study.
//!
//! # The order of the points
//!
//! - `grid`: the Cartesian product, first axis slowest, last fastest: with axes `B` (3
//!   values) and `Kf` (11), point `k` takes `B[k / 11]` and `Kf[k % 11]`.
//! - `zip`: point `k` takes value `k` of every axis.
//! - `random`: value `j` of point `k` is `from + u·(to − from)` (or `exp` of that in the
//!   logarithm with `log = true`), with `u = unit(draw(seed, k·m + j))` for `m` axes.
//! - `latin-hypercube`: the same with `u = (π_j[k] + unit(draw(seed, k·m + j))) / n`, where
//!   `π_j` is a permutation of the `n` strata of axis `j`, so each stratum `[from + i·w, from +
//!   (i+1)·w)` holds exactly one point.
//!
//! `draw` is SplitMix64 with random access, written out with the permutation in the `random`
//! module's source (and in `docs/study-format.md`): the points of a seed are the same on every
//! platform and with every build.
//!
//! # Example
//!
//! ```
//! use design::{Axis, Design, StudySpec, Value};
//! # fn state_model() -> algebra::StateModel {
//! #     let text = "param R = 2 Pa*s/m^3\nparam Cv = 0.5 m^3/Pa\nparam P0 = 1 Pa\n\
//! #         Se Ps effort = P0\n\
//! #         R Rl Pr = R*Q\nC Cl C = Cv\n\
//! #         bond Ps -> 1:J [b1: P / Q] -> Rl [b2: Pr / Q]\nbond J -> Cl [b3: Pc / Q]\n";
//! #     let graph = model::build_source("lag.hbm", text).unwrap();
//! #     let causal = causality::assign(&graph);
//! #     algebra::reduce(&algebra::derive(&graph, &causal).unwrap()).unwrap()
//! # }
//! let spec = StudySpec::new("lag.hbm", Value::parse_cli("--t-end", "2 s")?)
//!     .with_axis(Axis::parse_cli("R=1..4 Pa*s/m^3:4")?)
//!     .with_axis(Axis::parse_cli_init("Pc=0 Pa,0.5 Pa")?)
//!     .with_design(Design::Grid);
//! let study = spec.resolve(&state_model())?;
//! assert_eq!(study.len(), 8);
//! let point = study.point(5).unwrap(); // R = 3, Pc(0) = 0.5: the last axis is fastest
//! assert_eq!(point.values, [3.0, 0.5]);
//! assert_eq!(point.run.parameters["R"], 3.0);
//! assert_eq!(point.run.initial["Pc"], 0.5);
//! assert_eq!(point.run.t_end, 2.0);
//! # Ok::<(), design::StudyError>(())
//! ```

mod cli;
mod constraint;
mod error;
mod file;
mod fingerprint;
mod optimization;
pub(crate) mod random;
mod resolve;
mod spec;
#[cfg(test)]
mod tests;

pub use cli::{CliStudy, VARY_INIT_OPTION, VARY_OPTION};
pub use constraint::{Comparison, Feature, ImplicitConstraint};
pub use error::{Location, Position, StudyError, StudyErrorKind};
pub use fingerprint::Fingerprint;
pub use optimization::{METHOD_NAMES, OptimizationSpec, OptimizationStudy};
pub use spec::{
    Axis, AxisValues, Bounds, DEFAULT_MAX_POINTS, Design, Located, Sample, SampleMethod,
    SolverKind, Steps, StudySpec, Target, Value,
};

use crate::RunInput;
use expr::units::Dimension;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The values of a checked axis, in SI units, as given.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Spread {
    /// These values, in this order.
    List(Vec<f64>),
    /// `n` evenly spaced values from `from` to `to`, both included (one value: `from`).
    Linspace {
        /// The first value.
        from: f64,
        /// The last value.
        to: f64,
        /// How many.
        n: usize,
    },
    /// `n` values evenly spaced in their logarithm from `from` to `to` (both positive and
    /// included; one value: `from`).
    Logspace {
        /// The first value.
        from: f64,
        /// The last value.
        to: f64,
        /// How many.
        n: usize,
    },
    /// The bounds of a sampled axis.
    Bounds {
        /// The lower bound.
        from: f64,
        /// The upper bound.
        to: f64,
        /// Uniform in the logarithm rather than in the value.
        log: bool,
    },
}

impl Spread {
    /// The number of values (0 for bounds: a sampled study's `n` counts the points).
    pub fn len(&self) -> usize {
        match self {
            Spread::List(values) => values.len(),
            Spread::Linspace { n, .. } | Spread::Logspace { n, .. } => *n,
            Spread::Bounds { .. } => 0,
        }
    }

    /// Whether there are no values (only bounds have none).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values, in SI: the list, or the range's points with the end points exact (empty
    /// for bounds). A logarithmic range's inner points use the platform's `ln` and `exp`,
    /// which may differ in the last bit between platforms.
    pub fn values(&self) -> Vec<f64> {
        match *self {
            Spread::List(ref values) => values.clone(),
            Spread::Linspace { from, to, n } => spaced(n, from, to, |t| from + (to - from) * t),
            Spread::Logspace { from, to, n } => {
                let (a, b) = (from.ln(), to.ln());
                spaced(n, from, to, |t| (a + (b - a) * t).exp())
            }
            Spread::Bounds { .. } => Vec::new(),
        }
    }

    /// The value at `u ∈ [0, 1)` between bounds (clamped to them); `None` for other spreads.
    fn at(&self, u: f64) -> Option<f64> {
        match *self {
            Spread::Bounds { from, to, log } => {
                let v = if log {
                    let (a, b) = (from.ln(), to.ln());
                    (a + (b - a) * u).exp()
                } else {
                    from + (to - from) * u
                };
                Some(v.clamp(from, to))
            }
            _ => None,
        }
    }
}

/// `n` values at `t = i/(n−1)`, the first `from` and the last `to` exactly.
#[allow(clippy::cast_precision_loss)]
fn spaced(n: usize, from: f64, to: f64, at: impl Fn(f64) -> f64) -> Vec<f64> {
    (0..n)
        .map(|i| match i {
            0 => from,
            i if i + 1 == n => to,
            i => at(i as f64 / (n - 1) as f64),
        })
        .collect()
}

/// One checked axis of a [`Study`].
#[derive(Debug, Clone, PartialEq)]
pub struct StudyAxis {
    /// The parameter or state it varies.
    pub target: Target,
    /// The SI dimension of its values (the parameter's or state's); `None` for a state whose
    /// dimension the model's units do not tell.
    pub dimension: Option<Dimension>,
    /// Its values as given, in SI.
    pub spread: Spread,
    /// `spread.values()`, computed once.
    values: Vec<f64>,
}

impl StudyAxis {
    fn new(target: Target, dimension: Option<Dimension>, spread: Spread) -> StudyAxis {
        StudyAxis {
            target,
            dimension,
            values: spread.values(),
            spread,
        }
    }

    /// The values in SI (empty for the bounds of a sampled study).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The SI unit of the values (`Pa`, `kg·s^-1`), empty when unknown or dimensionless: for
    /// column headers.
    pub fn unit(&self) -> String {
        match self.dimension {
            Some(d) if !d.is_dimensionless() => d.to_string(),
            _ => String::new(),
        }
    }
}

/// One point of a study: plain data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Its index `k` in the study, from 0.
    pub index: usize,
    /// The value of each axis, in axis order, in SI units.
    pub values: Vec<f64>,
    /// The run: the study's settings with the parameter values (`run.parameters`, by name,
    /// SI) and initial values (`run.initial`, by state name, SI) of this point.
    pub run: RunInput,
}

impl Point {
    /// The parameter values of this point, by name, in SI units.
    pub fn parameters(&self) -> &BTreeMap<String, f64> {
        &self.run.parameters
    }

    /// The initial values of this point, by state name, in SI units.
    pub fn initial(&self) -> &BTreeMap<String, f64> {
        &self.run.initial
    }
}

/// A checked study ([`StudySpec::resolve`]): its run settings, axes and design, ready to give
/// its points in a deterministic order (see the [module documentation](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    source: Option<PathBuf>,
    model: PathBuf,
    run: RunInput,
    outputs: Vec<String>,
    axes: Vec<StudyAxis>,
    design: Design,
    len: usize,
    /// The Latin-hypercube permutations, one per axis (empty otherwise).
    strata: Vec<Vec<usize>>,
}

impl Study {
    /// The study file, or `None` for a study from the command line or code.
    pub fn source(&self) -> Option<&Path> {
        self.source.as_deref()
    }

    /// The model file.
    pub fn model_path(&self) -> &Path {
        &self.model
    }

    /// The settings every run shares (no parameters or initial values set).
    pub fn run_input(&self) -> &RunInput {
        &self.run
    }

    /// The outputs of interest, as listed (empty: none named).
    pub fn outputs(&self) -> &[String] {
        &self.outputs
    }

    /// The axes, in order.
    pub fn axes(&self) -> &[StudyAxis] {
        &self.axes
    }

    /// How the axes combine.
    pub fn design(&self) -> Design {
        self.design
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the study has no points (never, once resolved).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Point `k`, computed alone in O(number of axes); `None` when `k >= len()`.
    pub fn point(&self, k: usize) -> Option<Point> {
        (k < self.len).then(|| self.point_unchecked(k))
    }

    /// Every point, in order.
    pub fn points(&self) -> impl ExactSizeIterator<Item = Point> + '_ {
        (0..self.len).map(|k| self.point_unchecked(k))
    }

    /// The indices of shard `index` of `count` (from 0): contiguous blocks whose sizes differ
    /// by at most one, in order, covering `0..len()` once. `None` when `count == 0` or
    /// `index >= count`.
    pub fn shard(&self, index: usize, count: usize) -> Option<Range<usize>> {
        if count == 0 || index >= count {
            return None;
        }
        let bound = |i: usize| -> usize {
            // `len · i / count ≤ len` fits in usize; the product is taken in u128.
            usize::try_from(self.len as u128 * i as u128 / count as u128).unwrap_or(self.len)
        };
        Some(bound(index)..bound(index + 1))
    }

    fn point_unchecked(&self, k: usize) -> Point {
        let m = self.axes.len();
        let mut values = vec![0.0; m];
        match self.design {
            Design::Grid => {
                let mut rest = k;
                for (v, axis) in values.iter_mut().zip(&self.axes).rev() {
                    let n = axis.values.len().max(1);
                    *v = axis.values.get(rest % n).copied().unwrap_or(f64::NAN);
                    rest /= n;
                }
            }
            Design::Zip => {
                for (v, axis) in values.iter_mut().zip(&self.axes) {
                    *v = axis.values.get(k).copied().unwrap_or(f64::NAN);
                }
            }
            Design::Sample(sample) => {
                // The invariants of `resolve` (values and strata as long as the study) make
                // the `NAN`s above and below unreachable; they keep this function panic-free.
                for (j, (v, axis)) in values.iter_mut().zip(&self.axes).enumerate() {
                    let i = (k as u64).wrapping_mul(m as u64).wrapping_add(j as u64);
                    let mut u = random::unit(random::draw(sample.seed, i));
                    if let Some(&stratum) = self.strata.get(j).and_then(|perm| perm.get(k)) {
                        #[allow(clippy::cast_precision_loss)]
                        let t = (stratum as f64 + u) / self.len as f64;
                        u = t;
                    }
                    *v = axis.spread.at(u).unwrap_or(f64::NAN);
                }
            }
        }
        let mut run = self.run.clone();
        for (axis, &v) in self.axes.iter().zip(&values) {
            match &axis.target {
                Target::Parameter(name) => run.parameters.insert(name.clone(), v),
                Target::Initial(name) => run.initial.insert(name.clone(), v),
            };
        }
        Point {
            index: k,
            values,
            run,
        }
    }
}
