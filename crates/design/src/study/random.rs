//! The random numbers of sampled studies: SplitMix64 (Steele, Lea & Flood 2014, Vigna's
//! reference constants), written here rather than taken from `rand`/`rand_chacha`.
//!
//! Why hand-written: a study's points must be the same from its seed on every platform and
//! with every future build, because shards computed on different machines (or re-run a year
//! later) are merged by index. `rand_chacha`'s stream is stable, but the conversions on top of
//! it (`random_range`, float sampling) are `rand`'s and have changed between major versions;
//! pinning them means pinning `rand`. SplitMix64 is ten lines, passes BigCrush, allows O(1)
//! random access (output `i` is a pure function of `seed` and `i`, which lets a shard draw
//! point `k` without the points before it), and costs no build time. The tests pin its
//! published reference outputs, so any change to it fails.
//!
//! The derivations, fixed forever (they are part of the study format):
//! - `draw(seed, i)`: output `i` (from 0) of SplitMix64 seeded with `seed`, i.e.
//!   `mix(seed + (i + 1)·γ)` with `γ = 0x9E3779B97F4A7C15` (wrapping arithmetic);
//! - `unit(x) = (x >> 11) · 2⁻⁵³`, in `[0, 1)`;
//! - `below(x, b) = (x · b) >> 64` (128-bit product), in `0..b`;
//! - the Latin-hypercube permutation of axis `j` over `n` strata: Fisher–Yates from the last
//!   element, `for i in (1..n).rev() { swap(i, below(draw(s_j, n − 1 − i), i + 1)) }` on
//!   `0..n`, with `s_j = draw(seed ^ 0x4C48535F5045524D, j)` (`"LHS_PERM"` in ASCII).

/// SplitMix64's increment, the golden ratio in 64 bits.
const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;
/// Separates the permutation streams from the points' stream.
const PERMUTATION_TAG: u64 = 0x4C48_535F_5045_524D;

/// SplitMix64's output function.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Output `i` (from 0) of SplitMix64 seeded with `seed`.
pub(crate) fn draw(seed: u64, i: u64) -> u64 {
    mix(seed.wrapping_add(GAMMA.wrapping_mul(i.wrapping_add(1))))
}

/// A uniform number in `[0, 1)` from the top 53 bits of `x`.
#[allow(clippy::cast_precision_loss)]
pub(crate) fn unit(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A number in `0..bound` from `x` (Lemire's multiply-shift; the bias is below `bound / 2⁶⁴`).
fn below(x: u64, bound: u64) -> u64 {
    // The high half of a 64×64-bit product is below 2⁶⁴, so the cast is exact.
    #[allow(clippy::cast_possible_truncation)]
    let high = ((u128::from(x) * u128::from(bound)) >> 64) as u64;
    high
}

/// The Latin-hypercube permutation of axis `axis` over `n` strata: point `k` lies in stratum
/// `permutation[k]` of that axis.
#[allow(clippy::cast_possible_truncation)]
pub(crate) fn permutation(seed: u64, axis: usize, n: usize) -> Vec<usize> {
    let stream = draw(seed ^ PERMUTATION_TAG, axis as u64);
    let mut perm: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        // `below(…, i + 1) ≤ i`, which is a `usize`.
        let j = below(draw(stream, (n - 1 - i) as u64), i as u64 + 1) as usize;
        perm.swap(i, j);
    }
    perm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_gives_its_reference_outputs() {
        // Seed 0 and Vigna's seed 1234567 (splitmix64.c).
        assert_eq!(
            [draw(0, 0), draw(0, 1), draw(0, 2)],
            [
                0xE220_A839_7B1D_CDAF,
                0x6E78_9E6A_A1B9_65F4,
                0x06C4_5D18_8009_454F
            ]
        );
        assert_eq!(
            [draw(1_234_567, 0), draw(1_234_567, 1), draw(1_234_567, 2)],
            [
                6_457_827_717_110_365_317,
                3_203_168_211_198_807_973,
                9_817_491_932_198_370_423
            ]
        );
    }

    #[test]
    fn units_and_bounded_draws_stay_in_range() {
        assert_eq!(unit(0), 0.0);
        assert!(unit(u64::MAX) < 1.0);
        assert_eq!(below(u64::MAX, 7), 6);
        assert_eq!(below(0, 7), 0);
        for i in 0..1000 {
            assert!(below(draw(3, i), 10) < 10);
        }
    }

    #[test]
    fn permutations_are_permutations_and_pinned() {
        for n in [0, 1, 2, 7, 100] {
            let mut p = permutation(7, 1, n);
            p.sort_unstable();
            assert_eq!(p, (0..n).collect::<Vec<_>>());
        }
        assert_ne!(permutation(7, 0, 10), permutation(7, 1, 10));
        assert_ne!(permutation(7, 0, 10), permutation(8, 0, 10));
        // Pinned: the study format promises these forever.
        assert_eq!(permutation(7, 0, 8), [6, 1, 7, 2, 0, 3, 4, 5]);
    }
}
