//! A study's fingerprint: FNV-1a (64 bits) over a canonical text of what it runs.

use super::Study;
use super::spec::{Design, Target};
use super::{Spread, StudyAxis};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt::{self, Write as _};
use std::str::FromStr;

/// A stable 64-bit hash of a study's content ([`Study::fingerprint`]), printed as 16
/// lowercase hex digits (also its serde form).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Fingerprint(pub u64);

impl fmt::Display for Fingerprint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

impl FromStr for Fingerprint {
    type Err = std::num::ParseIntError;
    /// 1 to 16 hex digits.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        u64::from_str_radix(s, 16).map(Fingerprint)
    }
}

impl Serialize for Fingerprint {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Fingerprint {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let text = String::deserialize(deserializer)?;
        text.parse().map_err(serde::de::Error::custom)
    }
}

/// FNV-1a, 64 bits, over `bytes` from state `hash`.
fn fnv1a(mut hash: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        hash ^= u64::from(b);
        hash = hash.wrapping_mul(0x0000_0100_0000_01B3);
    }
    hash
}

const FNV_OFFSET: u64 = 0xCBF2_9CE4_8422_2325;

impl Study {
    /// The canonical text the [fingerprint](Study::fingerprint) hashes: one line per setting
    /// and per axis, numbers in SI units printed with Rust's shortest round-trip form
    /// (`{:e}`, the same on every platform), names quoted.
    ///
    /// It covers everything that decides the points and their runs: the end time, the
    /// output points, the solver (with RK4's step), the tolerances, the outputs of interest,
    /// the design (grid, zip, or the sample method, `n` and seed) and every axis in order
    /// (parameter or initial value, name, and its list, range or bounds as given, in SI).
    /// It does not cover how the file was written (units, number spelling, key order,
    /// comments), the limit on points, the study file's or the model's path, nor the model's
    /// content; [`Study::fingerprint_with`] adds bytes of the caller's (the model text).
    pub fn canonical_form(&self) -> String {
        let mut out = String::from("hydrobond-study 1\n");
        let run = self.run_input();
        let _ = writeln!(out, "t_end {:e}", run.t_end);
        let _ = writeln!(out, "points {}", run.points);
        match run.solver {
            solve::Solver::Rk4 { dt } => {
                let _ = writeln!(out, "solver rk4 dt {dt:e}");
            }
            solve::Solver::Dopri5 => out.push_str("solver dopri5\n"),
            solve::Solver::Stiff => out.push_str("solver stiff\n"),
        }
        for (key, tolerance) in [("rtol", &run.solve.rtol), ("atol", &run.solve.atol)] {
            match tolerance {
                solve::Tolerance::Scalar(v) => {
                    let _ = writeln!(out, "{key} {v:e}");
                }
                solve::Tolerance::PerState(vs) => {
                    let _ = write!(out, "{key} per-state");
                    for v in vs {
                        let _ = write!(out, " {v:e}");
                    }
                    out.push('\n');
                }
            }
        }
        for output in self.outputs() {
            let _ = writeln!(out, "output {output:?}");
        }
        match self.design() {
            Design::Grid => out.push_str("design grid\n"),
            Design::Zip => out.push_str("design zip\n"),
            Design::Sample(s) => {
                let _ = writeln!(
                    out,
                    "design sample {} n {} seed {}",
                    s.method.name(),
                    s.n,
                    s.seed
                );
            }
        }
        for axis in self.axes() {
            canonical_axis(&mut out, axis);
        }
        out
    }

    /// A stable hash of the study's content ([`Study::canonical_form`] says what it covers),
    /// for checking that shard outputs belong to one study: FNV-1a (64 bits) of the canonical
    /// text, the same on every platform and every build.
    pub fn fingerprint(&self) -> Fingerprint {
        Fingerprint(fnv1a(FNV_OFFSET, self.canonical_form().as_bytes()))
    }

    /// The [fingerprint](Study::fingerprint) continued over `extra` (e.g. the model file's
    /// text, to tie the shards to one model as well).
    pub fn fingerprint_with(&self, extra: &[u8]) -> Fingerprint {
        let hash = fnv1a(FNV_OFFSET, self.canonical_form().as_bytes());
        Fingerprint(fnv1a(fnv1a(hash, b"extra\n"), extra))
    }
}

fn canonical_axis(out: &mut String, axis: &StudyAxis) {
    let _ = match &axis.target {
        Target::Parameter(name) => write!(out, "axis parameter {name:?}"),
        Target::Initial(name) => write!(out, "axis initial {name:?}"),
    };
    let _ = match &axis.spread {
        Spread::List(values) => {
            out.push_str(" list");
            for v in values {
                let _ = write!(out, " {v:e}");
            }
            Ok(())
        }
        Spread::Linspace { from, to, n } => write!(out, " linspace {from:e} {to:e} {n}"),
        Spread::Logspace { from, to, n } => write!(out, " logspace {from:e} {to:e} {n}"),
        Spread::Bounds { from, to, log } => write!(
            out,
            " bounds {from:e} {to:e}{}",
            if *log { " log" } else { "" }
        ),
    };
    out.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_gives_its_reference_values() {
        // The FNV test suite (Noll): "" and "a".
        assert_eq!(fnv1a(FNV_OFFSET, b""), 0xCBF2_9CE4_8422_2325);
        assert_eq!(fnv1a(FNV_OFFSET, b"a"), 0xAF63_DC4C_8601_EC8C);
        assert_eq!(fnv1a(FNV_OFFSET, b"foobar"), 0x8594_4171_F739_67E8);
    }

    #[test]
    fn fingerprints_print_and_parse_as_hex() {
        let f = Fingerprint(0x00ab_cdef_0123_4567);
        assert_eq!(f.to_string(), "00abcdef01234567");
        assert_eq!("00abcdef01234567".parse::<Fingerprint>(), Ok(f));
        assert!("xyz".parse::<Fingerprint>().is_err());
        let json = serde_json::to_string(&f).unwrap_or_default();
        assert_eq!(json, "\"00abcdef01234567\"");
        assert_eq!(serde_json::from_str::<Fingerprint>(&json).ok(), Some(f));
    }
}
