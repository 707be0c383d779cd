//! The synthetic workload the engine's tests drive it with: rays that hop from block to
//! block by a hash of their id, cast one shadow ray each, and deposit a known value when they
//! end. No scene, no path tracer: the image the rules give is known.

use engine::{Counters, Film, GivenUp, JobInput, JobOutput, PathPlace, RayQueue, Workload};
use schedulers::{DevicePlan, JobKind, SchedulerView};

pub const BLOCKS: usize = 8;
pub const BLOCK_BYTES: u64 = 1 << 16;
pub const PIXELS: u32 = 64;

/// Returns every device's plan as it stands (the jobs a plan would keep), for a test policy to
/// add its jobs to.
pub fn kept_plans(view: &SchedulerView) -> Vec<DevicePlan> {
    view.dcg
        .devices
        .iter()
        .map(|d| DevicePlan::after_kept(view, d.id, Vec::new()))
        .collect()
}

/// A ray: which path it belongs to, the hops left before it ends, and whether the path is
/// traced again after a fault.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub path: u32,
    pub hops: u32,
    pub replay: bool,
}

/// A deposit: its pixel and value, and the ray that made it (its path, its kind, its mark).
#[derive(Clone, Copy, Debug)]
pub struct Drop {
    pub pixel: u32,
    pub value: u64,
    pub path: u32,
    pub shadow: bool,
    pub replay: bool,
}

/// Rays that walk `hops` blocks each, then end; each sends one shadow ray when it starts.
/// Paths `p` and `p + routes` walk the same blocks.
pub struct Walk {
    pub paths: u32,
    pub hops: u32,
    pub routes: u32,
}

/// Returns the block a ray of `path` waits for with `hops` hops left.
pub fn block_of(path: u32, hops: u32) -> usize {
    let h = (u64::from(path) << 32 | u64::from(hops)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    (h >> 59) as usize % BLOCKS
}

#[derive(Default)]
pub struct Stats {
    pub created: [u64; 2],
    pub finished: [u64; 2],
    pub tests: u64,
}

impl Counters for Stats {
    fn add(&mut self, other: &Self) {
        for k in 0..2 {
            self.created[k] += other.created[k];
            self.finished[k] += other.finished[k];
        }
        self.tests += other.tests;
    }

    fn work(&self) -> (u64, u64) {
        (self.tests * 20, self.tests * 4)
    }

    fn rays(&self) -> u64 {
        self.created.iter().sum()
    }

    fn finished(&self) -> u64 {
        self.finished.iter().sum()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Sums(pub Vec<u64>);

impl Film for Sums {
    type Deposit = Drop;

    fn add(&mut self, drop: &Drop) {
        self.0[drop.pixel as usize] += drop.value;
    }

    fn add_film(&mut self, other: &Self) {
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            *a += b;
        }
    }

    fn wire_bytes(&self) -> u64 {
        self.0.len() as u64 * 8
    }
}

impl Walk {
    /// Returns the block a ray of `path` waits for with `hops` hops left: its route's.
    pub fn block(&self, path: u32, hops: u32) -> usize {
        block_of(path % self.routes, hops)
    }

    /// Returns the camera rays of `paths`: each path's ray and shadow ray.
    pub fn rays_of(&self, paths: impl Iterator<Item = u32>, replay: bool) -> JobOutput<Self> {
        let mut output = self.output();
        for path in paths {
            let ray = Ray {
                path,
                hops: self.hops,
                replay,
            };
            output.rays[self.block(path, ray.hops)].push(ray);
            output.shadows[self.block(path, u32::MAX)].push(ray);
            output.stats.created = [output.stats.created[0] + 1, output.stats.created[1] + 1];
        }
        output
    }

    pub fn output(&self) -> JobOutput<Self> {
        JobOutput {
            rays: (0..BLOCKS).map(|_| RayQueue::new()).collect(),
            shadows: (0..BLOCKS).map(|_| RayQueue::new()).collect(),
            ..JobOutput::default()
        }
    }

    /// Returns the image the rays' rules give: every path deposits its id once when its ray
    /// ends and once when its shadow ray does.
    pub fn expected(&self) -> Sums {
        let mut film = self.film();
        for path in 0..self.paths {
            film.0[(path % PIXELS) as usize] += 2 * u64::from(path);
        }
        film
    }
}

impl Workload for Walk {
    type Ray = Ray;
    type Shadow = Ray;
    type Film = Sums;
    type Stats = Stats;
    type Error = String;
    const RAY_BYTES: u64 = 64;
    const SHADOW_RAY_BYTES: u64 = 48;

    fn blocks(&self) -> usize {
        BLOCKS
    }

    fn samples(&self) -> u32 {
        1
    }

    fn film(&self) -> Sums {
        Sums(vec![0; PIXELS as usize])
    }

    fn camera_rays(&self, _sample: u32) -> JobOutput<Self> {
        self.rays_of(0..self.paths, false)
    }

    fn paths(&self) -> u64 {
        u64::from(self.paths)
    }

    fn ray_place(&self, ray: &Ray) -> PathPlace {
        PathPlace {
            path: u64::from(ray.path),
            depth: 0,
            replay: ray.replay,
        }
    }

    fn shadow_place(&self, ray: &Ray) -> PathPlace {
        self.ray_place(ray)
    }

    fn deposit_place(&self, drop: &Drop) -> (PathPlace, bool) {
        let place = PathPlace {
            path: u64::from(drop.path),
            depth: 0,
            replay: drop.replay,
        };
        (place, drop.shadow)
    }

    fn keep_ray(ray: &mut Ray) {
        ray.replay = false;
    }

    fn keep_shadow(ray: &mut Ray) {
        ray.replay = false;
    }

    fn replay(&self, paths: &[u64]) -> JobOutput<Self> {
        self.rays_of(paths.iter().map(|&p| p as u32), true)
    }

    fn run(&self, job: JobInput<Self>) -> Result<JobOutput<Self>, String> {
        let mut output = self.output();
        let (queue, k) = match job.kind {
            JobKind::RayIntersect => (&job.rays, 0),
            JobKind::ShadowRayIntersect => (&job.shadows, 1),
        };
        for ray in queue.iter() {
            output.stats.tests += 1;
            let at = if k == 0 {
                self.block(ray.path, ray.hops)
            } else {
                self.block(ray.path, u32::MAX)
            };
            if at != job.block.0 as usize {
                return Err(format!("ray of path {} ran on the wrong block", ray.path));
            }
            if k == 0 && ray.hops > 0 {
                let next = Ray {
                    hops: ray.hops - 1,
                    ..*ray
                };
                output.rays[self.block(ray.path, next.hops)].push(next);
            } else {
                output.stats.finished[k] += 1;
                output.deposits.push(Drop {
                    pixel: ray.path % PIXELS,
                    value: u64::from(ray.path),
                    path: ray.path,
                    shadow: k == 1,
                    replay: ray.replay,
                });
            }
        }
        Ok(output)
    }

    fn check(&self, stats: &Stats, given_up: GivenUp) -> Result<(), String> {
        let finished = [
            stats.finished[0] + given_up.radiance,
            stats.finished[1] + given_up.shadow,
        ];
        if stats.created == finished {
            Ok(())
        } else {
            Err(format!(
                "created {:?}, finished {:?}",
                stats.created, stats.finished
            ))
        }
    }
}
