//! The framebuffer: radiance summed in fixed point, so the sum does not depend on order.

use glam::Vec3;
use sha2::{Digest, Sha256};

/// Fractional bits of the fixed-point radiance.
const FRACTION_BITS: u32 = 24;
/// Largest radiance one contribution may add per channel (fireflies are clamped, identically
/// for every schedule, so the image stays the same bit for bit).
const MAX_CONTRIBUTION: f32 = 4096.0;

/// One contribution in fixed point, ready to be added to a pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Deposit {
    /// Pixel index, row-major.
    pub pixel: u32,
    /// Radiance per channel in fixed point.
    pub value: [u64; 3],
    /// Where on its path it comes from.
    pub origin: DepositOrigin,
}

/// Where on its path a deposit comes from, which tells it from the path's other deposits:
/// each vertex adds at most one of its own (emission, or the sky) and one through its shadow
/// ray.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DepositOrigin {
    /// The path's sample index within the pixel.
    pub sample: u32,
    /// The depth of the vertex (of the ray that found it, or of the one that sent the shadow
    /// ray).
    pub depth: u32,
    /// True for a shadow ray's contribution.
    pub shadow: bool,
    /// True when the path was traced again after a fault.
    pub replay: bool,
}

impl Deposit {
    /// Converts a radiance contribution to fixed point; `None` when it is zero.
    pub fn new(pixel: u32, radiance: Vec3) -> Option<Self> {
        let scale = (1u64 << FRACTION_BITS) as f32;
        let fixed = |c: f32| {
            // NaN and negative values contribute nothing (neither can arise from valid scenes).
            if c > 0.0 {
                (c.min(MAX_CONTRIBUTION) * scale).round() as u64
            } else {
                0
            }
        };
        let value = [fixed(radiance.x), fixed(radiance.y), fixed(radiance.z)];
        (value != [0; 3]).then_some(Self {
            pixel,
            value,
            origin: DepositOrigin::default(),
        })
    }
}

/// A partial or whole image in fixed point. Adding is wrapping integer addition, which is
/// associative and commutative, so any order of deposits gives the same bits.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    sums: Vec<[u64; 3]>,
}

impl Film {
    /// Returns a black film.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            sums: vec![[0; 3]; width as usize * height as usize],
        }
    }

    /// Adds a deposit.
    pub fn add(&mut self, deposit: &Deposit) {
        let sum = &mut self.sums[deposit.pixel as usize];
        for (s, v) in sum.iter_mut().zip(deposit.value) {
            *s = s.wrapping_add(v);
        }
    }

    /// Adds another film of the same size (AdditiveCompose).
    pub fn add_film(&mut self, other: &Film) {
        assert_eq!(
            (self.width, self.height),
            (other.width, other.height),
            "films of one size"
        );
        for (s, o) in self.sums.iter_mut().zip(&other.sums) {
            for c in 0..3 {
                s[c] = s[c].wrapping_add(o[c]);
            }
        }
    }

    /// Returns the mean radiance per pixel for `spp` samples, row-major.
    pub fn radiance(&self, spp: u32) -> Vec<Vec3> {
        let scale = 1.0 / ((1u64 << FRACTION_BITS) as f64 * f64::from(spp));
        self.sums
            .iter()
            .map(|s| {
                Vec3::new(
                    (s[0] as f64 * scale) as f32,
                    (s[1] as f64 * scale) as f32,
                    (s[2] as f64 * scale) as f32,
                )
            })
            .collect()
    }

    /// Returns the root-mean-square difference of this film's mean radiance for `spp` samples
    /// from `reference` (row-major, one value per pixel), over pixels and channels.
    pub fn rmse(&self, spp: u32, reference: &[Vec3]) -> f64 {
        assert_eq!(
            self.sums.len(),
            reference.len(),
            "an image of the film's size"
        );
        let squares: f64 = self
            .radiance(spp)
            .iter()
            .zip(reference)
            .map(|(a, b)| f64::from((*a - *b).length_squared()))
            .sum();
        (squares / (3 * reference.len().max(1)) as f64).sqrt()
    }

    /// Returns true when the reference is an image of the film's size (a similar frame cut
    /// in pixels is not).
    pub fn measurable_against(&self, reference: &[Vec3]) -> bool {
        self.sums.len() == reference.len()
    }

    /// Returns the SHA-256 of the size and the fixed-point sums, in hex: equal images, equal digests.
    pub fn hash(&self) -> String {
        let mut hasher = Sha256::new();
        hasher.update(self.width.to_le_bytes());
        hasher.update(self.height.to_le_bytes());
        for s in &self.sums {
            for c in s {
                hasher.update(c.to_le_bytes());
            }
        }
        hasher
            .finalize()
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_of_deposits_does_not_change_the_hash() {
        let deposits: Vec<Deposit> = (0..100)
            .filter_map(|i| Deposit::new(i % 7, Vec3::new(i as f32 * 0.37, 1e-3, 3000.0)))
            .collect();
        let mut forward = Film::new(7, 1);
        let mut backward = Film::new(7, 1);
        deposits.iter().for_each(|d| forward.add(d));
        deposits.iter().rev().for_each(|d| backward.add(d));
        assert_eq!(forward.hash(), backward.hash());
        assert_ne!(forward.hash(), Film::new(7, 1).hash());
    }

    #[test]
    fn rmse_is_zero_against_itself_and_grows_with_the_difference() {
        let mut film = Film::new(2, 1);
        film.add(&Deposit::new(0, Vec3::splat(2.0)).unwrap());
        let image = film.radiance(1);
        assert_eq!(film.rmse(1, &image), 0.0);
        // Pixel 0 is 2 in every channel against 1: a squared error of 1 in 3 of 6 values.
        let reference = [Vec3::ONE, Vec3::ZERO];
        assert!((film.rmse(1, &reference) - 0.5f64.sqrt()).abs() < 1e-6);
        assert!(
            film.rmse(2, &reference) < 1e-6,
            "two samples halve the mean"
        );
    }

    #[test]
    fn zero_and_nan_contribute_nothing() {
        assert_eq!(Deposit::new(0, Vec3::ZERO), None);
        assert_eq!(Deposit::new(0, Vec3::splat(f32::NAN)), None);
    }
}
