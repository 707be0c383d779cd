//! Seeded noise on simulated job durations: each job's duration is multiplied by a factor
//! drawn from its id, so a noisy run is as reproducible as an exact one.

use schedulers::JobId;

use crate::tracer::rng::PathKey;

/// Returns the factor of job `job`'s duration: 1 + `relative` * N(0, 1), at least 0.05, the
/// normal deviate drawn by the Box-Muller transform from the counter-based hash of (`seed`,
/// job); exactly 1 without noise.
pub fn duration_factor(relative: f64, seed: u64, job: JobId) -> f64 {
    if relative == 0.0 {
        return 1.0;
    }
    let key = PathKey {
        seed,
        pixel: job.0 as u32,
        sample: (job.0 >> 32) as u32,
    };
    let (u, v) = (
        f64::from(key.uniform(0, 0)).max(1e-9),
        f64::from(key.uniform(0, 1)),
    );
    let gaussian = (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos();
    (1.0 + relative * gaussian).max(0.05)
}
