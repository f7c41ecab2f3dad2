//! The one small random generator of ronray: seeded, deterministic, and the same on every
//! machine. `ronray bench` casts its random rays with it, and the tests draw their random
//! cases from it, so a failing case comes back with the same seed.
//!
//! It is xorshift64* (Vigna, "An experimental exploration of Marsaglia's xorshift
//! generators"): not for cryptography, plenty for picking rays and test cases.

use glam::DVec3;

/// A seeded xorshift64* generator.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator starting from `seed` (a zero seed is replaced, as xorshift needs a
    /// non-zero state).
    #[must_use]
    pub fn seeded(seed: u64) -> Self {
        Self(if seed == 0 {
            0x9e37_79b9_7f4a_7c15
        } else {
            seed
        })
    }

    /// The next 64 random bits.
    pub fn u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in [0, 1), with 24 random bits.
    pub fn f32(&mut self) -> f32 {
        (self.u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [0, 1), with 53 random bits.
    pub fn f64(&mut self) -> f64 {
        (self.u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.f64()
    }

    /// `10^e` with `e` uniform in `[lo, hi]`, with a random sign when `signed`.
    pub fn log_uniform(&mut self, lo: f64, hi: f64, signed: bool) -> f64 {
        let v = 10f64.powf(self.range(lo, hi));
        if signed && self.u64() & 1 == 1 { -v } else { v }
    }

    /// A uniformly distributed unit vector.
    pub fn unit(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l = v.length_squared();
            if l > 1e-4 && l <= 1.0 {
                return v / l.sqrt();
            }
        }
    }
}

/// SplitMix64's finaliser (Steele, Lea and Flood): a bijection of `u64` whose every output
/// bit depends on every input bit. Keys made of packed coordinates become well-spread
/// random bits this way; the area lights' sample pattern is built on it.
#[inline]
#[must_use]
pub fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The library's property tests' configuration: `cases` cases, a fixed seed so every run
/// checks the same cases, and failures saved beside the test's source
/// (`*.proptest-regressions`, to commit) and replayed first on the next run. The
/// integration tests' twin is `tests/common/mod.rs`.
#[cfg(test)]
pub(crate) fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    use proptest::test_runner::{Config, FileFailurePersistence, RngSeed};
    Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        rng_seed: RngSeed::Fixed(0x0006_5eed),
        ..Config::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_numbers_and_in_range() {
        let (mut a, mut b) = (Rng::seeded(7), Rng::seeded(7));
        for _ in 0..1000 {
            assert_eq!(a.u64(), b.u64());
        }
        for _ in 0..1000 {
            let (x, y) = (a.f32(), a.f64());
            assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
            assert!((a.unit().length() - 1.0).abs() < 1e-12);
        }
        assert_ne!(Rng::seeded(0).u64(), 0);
    }
}
