//! How closely two kernels' answers to the same rays agree: the shares of rays whose hit is
//! the same bit for bit, the same within [`DISTANCE_TOLERANCE`], and found with the same work.

use crate::KernelHit;

/// Largest relative difference of two distances to the same triangle that still agree.
pub const DISTANCE_TOLERANCE: f32 = 1e-4;

/// Agreement counts of one kernel's hits against a reference's, ray by ray.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HitAgreement {
    /// Rays compared.
    pub rays: usize,
    /// Rays with the same triangle (or both a miss) and the same distance bits.
    pub exact: usize,
    /// Rays with the same triangle (or both a miss) and, on a hit, distances within
    /// [`DISTANCE_TOLERANCE`] relative of the reference's.
    pub within_tolerance: usize,
    /// Rays with the same node and triangle counts.
    pub same_counters: usize,
}

impl HitAgreement {
    /// Compares `other[i]` with `reference[i]` for every ray `i`.
    pub fn of(reference: &[KernelHit], other: &[KernelHit]) -> Self {
        assert_eq!(reference.len(), other.len(), "one hit of each per ray");
        let mut a = Self {
            rays: reference.len(),
            ..Self::default()
        };
        for (r, o) in reference.iter().zip(other) {
            let same_triangle = r.triangle == o.triangle;
            let close = !r.is_hit()
                || (o.t - r.t).abs() <= DISTANCE_TOLERANCE * r.t.abs().max(f32::MIN_POSITIVE);
            a.exact += usize::from(same_triangle && r.t.to_bits() == o.t.to_bits());
            a.within_tolerance += usize::from(same_triangle && close);
            a.same_counters += usize::from((r.nodes, r.triangles) == (o.nodes, o.triangles));
        }
        a
    }

    /// Returns `count` as a share of the rays compared (0 when there were none).
    pub fn share(&self, count: usize) -> f64 {
        count as f64 / self.rays.max(1) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_exact_close_and_differing_hits() {
        let hit = |t: f32, triangle, nodes| KernelHit {
            t,
            triangle,
            nodes,
            triangles: 1,
        };
        let reference = [
            hit(2.0, 1, 3),
            hit(2.0, 1, 3),
            hit(2.0, 1, 3),
            KernelHit::MISS,
        ];
        let other = [
            hit(2.0, 1, 3),
            hit(2.0001, 1, 4),
            hit(2.0, 2, 3),
            KernelHit::MISS,
        ];
        let a = HitAgreement::of(&reference, &other);
        assert_eq!(
            a,
            HitAgreement {
                rays: 4,
                exact: 2,
                within_tolerance: 3,
                same_counters: 3,
            }
        );
        assert_eq!(a.share(a.within_tolerance), 0.75);
    }
}
