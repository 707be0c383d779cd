//! Direction sampling.

use glam::Vec3;

/// Returns a cosine-distributed direction about the unit normal `n` from two uniform numbers.
pub fn cosine_hemisphere(n: Vec3, u: f32, v: f32) -> Vec3 {
    let (t, b) = orthonormal_basis(n);
    let r = u.sqrt();
    let phi = 2.0 * std::f32::consts::PI * v;
    (t * (r * phi.cos()) + b * (r * phi.sin()) + n * (1.0 - u).max(0.0).sqrt()).normalize()
}

/// Returns two unit vectors that complete `n` to an orthonormal basis (Duff et al. 2017).
fn orthonormal_basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = 1.0f32.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_lie_in_the_hemisphere_with_mean_cosine_two_thirds() {
        for n in [Vec3::Z, -Vec3::Z, Vec3::new(0.3, -0.8, 0.52).normalize()] {
            let k = 64;
            let mut mean = 0.0;
            for i in 0..k {
                for j in 0..k {
                    let d = cosine_hemisphere(
                        n,
                        (i as f32 + 0.5) / k as f32,
                        (j as f32 + 0.5) / k as f32,
                    );
                    assert!((d.length() - 1.0).abs() < 1e-4);
                    assert!(d.dot(n) >= -1e-6);
                    mean += d.dot(n);
                }
            }
            mean /= (k * k) as f32;
            assert!((mean - 2.0 / 3.0).abs() < 1e-2, "{mean}");
        }
    }
}
