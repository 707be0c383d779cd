//! Counter-based random numbers: a hash of (seed, pixel, sample, depth, dimension), never a
//! stream, so that a value does not depend on the order in which work runs.

use scenes::rng::{GOLDEN_GAMMA, mix};

/// The dimensions a path consumes at each depth.
pub mod dim {
    /// Horizontal position inside the pixel (camera rays only).
    pub const PIXEL_X: u32 = 0;
    /// Vertical position inside the pixel (camera rays only).
    pub const PIXEL_Y: u32 = 1;
    /// Choice between the sun and the emissive triangles.
    pub const LIGHT_PICK: u32 = 2;
    /// Choice of emitter.
    pub const LIGHT_SELECT: u32 = 3;
    /// First barycentric coordinate on the emitter.
    pub const LIGHT_U: u32 = 4;
    /// Second barycentric coordinate on the emitter.
    pub const LIGHT_V: u32 = 5;
    /// First coordinate of the bounce direction.
    pub const BOUNCE_U: u32 = 6;
    /// Second coordinate of the bounce direction.
    pub const BOUNCE_V: u32 = 7;
    /// Russian roulette.
    pub const ROULETTE: u32 = 8;
}

/// Identifies one path: the render's seed, its pixel and its sample index.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathKey {
    /// The render's seed.
    pub seed: u64,
    /// Pixel index, row-major.
    pub pixel: u32,
    /// Sample index within the pixel.
    pub sample: u32,
}

impl PathKey {
    /// Returns a uniform number in `[0, 1)` for the path's vertex at `depth`, dimension `dim`.
    pub fn uniform(&self, depth: u32, dim: u32) -> f32 {
        let h = mix(mix(mix(self.seed ^ GOLDEN_GAMMA)
            .wrapping_add(u64::from(self.pixel) | (u64::from(self.sample) << 32)))
        .wrapping_add(u64::from(dim) | (u64::from(depth) << 32)));
        (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_uniform_and_depend_on_every_coordinate() {
        let key = PathKey {
            seed: 7,
            pixel: 3,
            sample: 1,
        };
        let n = 100_000;
        let mean: f64 = (0..n)
            .map(|i| f64::from(PathKey { pixel: i, ..key }.uniform(0, 0)))
            .sum::<f64>()
            / f64::from(n);
        assert!((mean - 0.5).abs() < 0.01, "{mean}");
        let base = key.uniform(2, 3);
        assert!((0.0..1.0).contains(&base));
        assert_ne!(base, PathKey { seed: 8, ..key }.uniform(2, 3));
        assert_ne!(base, PathKey { pixel: 4, ..key }.uniform(2, 3));
        assert_ne!(base, PathKey { sample: 2, ..key }.uniform(2, 3));
        assert_ne!(base, key.uniform(3, 3));
        assert_ne!(base, key.uniform(2, 4));
        assert_eq!(base, key.uniform(2, 3));
    }

    #[test]
    fn values_keep_their_bits() {
        let bits = |seed, pixel, sample, depth, dim| {
            PathKey {
                seed,
                pixel,
                sample,
            }
            .uniform(depth, dim)
                * (1u64 << 24) as f32
        };
        assert_eq!(bits(7, 3, 1, 2, 3), 10_245_859.0);
        assert_eq!(bits(0, 0, 0, 0, 0), 3_407_499.0);
        assert_eq!(bits(12345, 640, 7, 4, 8), 13_184_793.0);
    }
}
