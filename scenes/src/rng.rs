//! Deterministic random numbers on SplitMix64 (the `rand_xoshiro` crate's): streams for the
//! procedural layouts, and the generator's output function as a 64-bit hash for the counter-based
//! numbers of the path tracer and the kernels' ray sets.

use glam::Vec3;
use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::{Rng as _, SeedableRng as _};

/// The increment SplitMix64 adds to its state at each step (2^64 over the golden ratio).
pub const GOLDEN_GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// Returns SplitMix64's output function of `z` (its finaliser: a bijective 64-bit mixer with
/// full avalanche), that is the generator's first draw from the state one step before `z`.
pub fn mix(z: u64) -> u64 {
    SplitMix64::seed_from_u64(z.wrapping_sub(GOLDEN_GAMMA)).next_u64()
}

/// SplitMix64: a 64-bit state stepped by a constant and hashed on output, so every seed,
/// including 0, gives a good stream.
#[derive(Clone, Debug)]
pub struct Rng(SplitMix64);

impl Rng {
    /// Returns the generator for `stream` of `seed`: each part of a scene draws from its own
    /// stream, so changing how one part draws leaves the others' layouts alone.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Self(SplitMix64::seed_from_u64(
            seed ^ stream.wrapping_mul(0xd1b5_4a32_d192_ed03),
        ));
        // One step mixes the stream into the state before the first draw.
        rng.next_u64();
        rng
    }

    /// Returns the next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Returns a uniform number in `[0, 1)`.
    pub fn unit(&mut self) -> f32 {
        // The top 24 bits fill an f32 mantissa exactly.
        (self.next_u64() >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }

    /// Returns a uniform number in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// Returns a uniform integer in `lo..=hi`.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }

    /// Returns a uniform direction on the unit sphere.
    pub fn direction(&mut self) -> Vec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_and_hashes_keep_their_values() {
        let draw = |seed, stream| {
            let mut rng = Rng::new(seed, stream);
            (0..3).map(|_| rng.next_u64()).collect::<Vec<_>>()
        };
        assert_eq!(
            draw(1, 0),
            [
                0xbeeb_8da1_658e_ec67,
                0xf893_a2ee_fb32_555e,
                0x71c1_8690_ee42_c90b
            ]
        );
        assert_eq!(
            draw(7, 3)[..2],
            [0xa503_ef88_e857_d4c3, 0x7bf0_ffc2_ab3b_7e72]
        );
        // SplitMix64's first draw from state 0, as its reference implementation gives.
        assert_eq!(mix(GOLDEN_GAMMA), 0xe220_a839_7b1d_cdaf);
        assert_eq!(mix(12345 + GOLDEN_GAMMA), 0x2211_8258_a9d1_11a0);
    }

    #[test]
    fn streams_repeat_for_a_seed_and_differ_between_seeds_and_streams() {
        let draw = |seed, stream| {
            let mut rng = Rng::new(seed, stream);
            (0..8).map(|_| rng.next_u64()).collect::<Vec<_>>()
        };
        assert_eq!(draw(1, 0), draw(1, 0));
        assert_ne!(draw(1, 0), draw(2, 0));
        assert_ne!(draw(1, 0), draw(1, 1));
    }

    #[test]
    fn draws_stay_in_their_ranges() {
        let mut rng = Rng::new(7, 3);
        for _ in 0..1000 {
            let u = rng.unit();
            assert!((0.0..1.0).contains(&u));
            let i = rng.int(3, 5);
            assert!((3..=5).contains(&i));
            assert!((rng.direction().length() - 1.0).abs() < 1e-4);
        }
    }
}
