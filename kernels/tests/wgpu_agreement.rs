//! The wgpu kernel agrees with the CPU kernel on the same rays: camera rays and diffuse bounce
//! rays of the Cornell box and of a 20k-triangle atrium, as block-local batches (each ray against
//! the first block on its list) for one block and for eight.
//!
//! What "agrees" means, per scene, block count and ray kind:
//! - closest hit: the same triangle (or the same miss) for every ray, and on the same triangle
//!   distances within `DISTANCE_TOLERANCE` (1e-4) relative;
//! - any hit (the same rays, `tmax` drawn between half and one and a half times the CPU's
//!   closest distance): the same occluded-or-not answer;
//! - in both, a disagreement is excused only near an edge, and at most 0.1% of rays may be
//!   excused (so at least 99.9% of hits are on the same triangle). Near an edge means the ray
//!   passes within [`EDGE_EPSILON`] (1e-4) of the boundary of a triangle that one of the two
//!   kernels reported: that triangle is re-intersected in f64, and either its smallest
//!   barycentric coordinate is below 1e-4 in magnitude (the ray grazes an edge or a vertex,
//!   where float rounding decides the side) or its distance lies within 1e-4 relative of `tmin`
//!   or `tmax` (where rounding decides whether the hit counts);
//! - work counters: every ray visits at least one node, the totals of nodes and triangles are
//!   within [`COUNTER_TOLERANCE`] relative of the CPU's, and at least [`EXACT_COUNTER_SHARE`]
//!   of rays have exactly the CPU's counts. The traversal order is obvhs's on both sides, so
//!   the counts are expected to be identical (on lavapipe they are, for every ray); the test
//!   prints the share of rays whose counts are exactly equal.
//!
//! Without a wgpu adapter every test prints "skipped: no wgpu adapter (<reason>)" and passes,
//! unless `REQUIRE_WGPU=1`, which makes the missing adapter a failure.

use glam::{DVec3, Vec3, Vec3A};
use kernels::compare::DISTANCE_TOLERANCE;
use kernels::sample_rays::{block_local, camera_and_bounce_rays, unit_hash};
use kernels::{CpuKernel, IntersectKernel, KernelError, KernelHit, KernelRay, WgpuKernel};
use scenes::procedural::{ProceduralParams, atrium};
use scenes::{BlockSet, Scene, SceneBlock, Subdivision};

/// Barycentric and relative-distance margin within which a disagreement counts as "near an edge".
const EDGE_EPSILON: f64 = 1e-4;

/// Largest share of rays whose disagreement may be excused as near an edge, and smallest share
/// of hits on the same triangle.
const EXCUSED_SHARE: f64 = 1e-3;

/// Relative tolerance on the total node and triangle counts.
const COUNTER_TOLERANCE: f64 = 1e-2;

/// Smallest share of rays whose node and triangle counts are exactly the CPU's: a float
/// difference in a box test changes a ray's count only where the ray grazes a box.
const EXACT_COUNTER_SHARE: f64 = 0.95;

/// Returns the wgpu kernel, or `None` after printing why when there is no adapter and
/// `REQUIRE_WGPU` is not 1.
fn wgpu_kernel() -> Option<WgpuKernel> {
    match WgpuKernel::new() {
        Ok(kernel) => Some(kernel),
        Err(KernelError::Backend { message, .. })
            if message.starts_with("no wgpu adapter")
                && std::env::var("REQUIRE_WGPU").as_deref() != Ok("1") =>
        {
            eprintln!("skipped: {message}");
            None
        }
        Err(e) => panic!("{e}"),
    }
}

/// Runs one kernel's closest-hit or any-hit query and returns the hits.
fn trace(
    kernel: &dyn IntersectKernel,
    block: &SceneBlock,
    rays: &[KernelRay],
    any_hit: bool,
) -> Vec<KernelHit> {
    let mut hits = vec![KernelHit::MISS; rays.len()];
    let run = if any_hit {
        IntersectKernel::any_hit
    } else {
        IntersectKernel::closest_hit
    };
    run(kernel, block, rays, &mut hits)
        .unwrap_or_else(|e| panic!("{} kernel failed: {e}", kernel.name()));
    hits
}

/// Returns true when `ray` meets triangle `index` of `block` within `EDGE_EPSILON` of the
/// triangle's boundary or of the ray's range, computed in f64.
fn near_edge(block: &SceneBlock, index: u32, ray: &KernelRay) -> bool {
    let tri = &block.triangles[index as usize];
    let [v0, v1, v2] = [tri.v0, tri.v1, tri.v2].map(|v| Vec3::from(v).as_dvec3());
    let (o, d) = (
        DVec3::from(ray.origin.map(f64::from)),
        DVec3::from(ray.direction.map(f64::from)),
    );
    let (e1, e2) = (v1 - v0, v2 - v0);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 {
        return true;
    }
    let s = o - v0;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let t = e2.dot(q) / det;
    let edge = u.min(v).min(1.0 - u - v);
    let (tmin, tmax) = (f64::from(ray.tmin), f64::from(ray.tmax));
    let near_range = (t - tmin).abs() <= EDGE_EPSILON * tmin.abs().max(1.0)
        || (tmax.is_finite() && (t - tmax).abs() <= EDGE_EPSILON * tmax);
    edge.abs() < EDGE_EPSILON || (edge >= 0.0 && near_range)
}

/// Agreement counts over many batches.
#[derive(Default)]
struct Agreement {
    rays: usize,
    /// Rays the CPU found a hit for (occluded rays, for any hit).
    hits: usize,
    same_triangle: usize,
    /// Disagreements near an edge.
    excused: usize,
    max_relative_dt: f32,
    /// Rays whose node and triangle counts are equal.
    exact_counters: usize,
    /// CPU and wgpu totals.
    nodes: [u64; 2],
    triangles: [u64; 2],
}

impl Agreement {
    /// Compares one batch's CPU and wgpu answers.
    fn add(
        &mut self,
        block: &SceneBlock,
        rays: &[KernelRay],
        cpu: &[KernelHit],
        gpu: &[KernelHit],
        any_hit: bool,
    ) {
        for ((ray, c), g) in rays.iter().zip(cpu).zip(gpu) {
            self.rays += 1;
            assert!(g.nodes > 0, "a wgpu ray visited no node: {ray:?} {g:?}");
            self.nodes[0] += u64::from(c.nodes);
            self.nodes[1] += u64::from(g.nodes);
            self.triangles[0] += u64::from(c.triangles);
            self.triangles[1] += u64::from(g.triangles);
            self.exact_counters += usize::from((c.nodes, c.triangles) == (g.nodes, g.triangles));
            let agrees = if any_hit {
                c.is_hit() == g.is_hit()
            } else {
                c.triangle == g.triangle
            };
            if c.is_hit() && c.triangle == g.triangle && !any_hit {
                self.same_triangle += 1;
                let dt = (g.t - c.t).abs() / c.t.abs().max(f32::MIN_POSITIVE);
                assert!(
                    dt <= DISTANCE_TOLERANCE,
                    "distances differ: cpu {c:?} wgpu {g:?} for {ray:?}"
                );
                self.max_relative_dt = self.max_relative_dt.max(dt);
            }
            self.hits += usize::from(c.is_hit());
            if !agrees {
                let excuse = [c, g]
                    .iter()
                    .any(|h| h.is_hit() && near_edge(block, h.triangle, ray));
                assert!(
                    excuse,
                    "{} disagree away from any edge: cpu {c:?} wgpu {g:?} for {ray:?}",
                    query(any_hit)
                );
                self.excused += 1;
            }
        }
    }

    /// Asserts the agreement stated in the file's documentation and prints it.
    fn check(&self, label: &str, any_hit: bool) {
        let share = |n: usize, of: usize| n as f64 / of.max(1) as f64;
        let answers = if any_hit {
            format!("{} occluded", self.hits)
        } else {
            format!(
                "{} hits, {:.3}% on the same triangle, max |dt|/t {:.1e}",
                self.hits,
                100.0 * share(self.same_triangle, self.hits),
                self.max_relative_dt
            )
        };
        eprintln!(
            "{label} {}: {} rays, {answers}, {} excused near an edge; counters equal on {:.3}% of rays, \
             nodes cpu {} wgpu {}, triangles cpu {} wgpu {}",
            query(any_hit),
            self.rays,
            self.excused,
            100.0 * share(self.exact_counters, self.rays),
            self.nodes[0],
            self.nodes[1],
            self.triangles[0],
            self.triangles[1],
        );
        assert!(self.rays > 0, "{label}: no rays");
        assert!(
            share(self.excused, self.rays) <= EXCUSED_SHARE,
            "{label}: too many disagreements near edges"
        );
        if !any_hit {
            assert!(self.hits > 0, "{label}: no hits");
            assert!(
                share(self.same_triangle, self.hits) >= 1.0 - EXCUSED_SHARE,
                "{label}: too few hits on the same triangle"
            );
        }
        assert!(
            share(self.exact_counters, self.rays) >= EXACT_COUNTER_SHARE,
            "{label}: too few rays with the CPU's work counts"
        );
        for (what, [cpu, gpu]) in [("nodes", self.nodes), ("triangles", self.triangles)] {
            assert!(cpu > 0 && gpu > 0, "{label}: no {what} counted");
            let relative = (gpu as f64 - cpu as f64).abs() / cpu as f64;
            assert!(
                relative <= COUNTER_TOLERANCE,
                "{label}: {what} cpu {cpu} wgpu {gpu}"
            );
        }
    }
}

/// Names the query.
fn query(any_hit: bool) -> &'static str {
    if any_hit { "any hit" } else { "closest hit" }
}

/// Returns the rays with `tmax` between half and one and a half times their closest hit's
/// distance (or the block's diagonal on a miss), so that about half are occluded; every
/// fourth is unbounded, as a shadow ray toward the sun is.
fn shadow_rays(block: &SceneBlock, rays: &[KernelRay], closest: &[KernelHit]) -> Vec<KernelRay> {
    let diagonal = block.bounds.diagonal().length();
    rays.iter()
        .zip(closest)
        .enumerate()
        .map(|(i, (ray, hit))| {
            let reach = if hit.is_hit() { hit.t } else { diagonal };
            let tmax = if i % 4 == 0 {
                f32::INFINITY
            } else {
                reach * (0.5 + unit_hash(i, 3))
            };
            KernelRay { tmax, ..*ray }
        })
        .collect()
}

/// Checks agreement on `scene` with `side` x `side` camera rays, for one block and for eight.
fn agrees_on(name: &str, scene: &Scene, side: u32) {
    let Some(gpu) = wgpu_kernel() else { return };
    eprintln!("adapter: {}", gpu.adapter_name());
    let whole = BlockSet::build(scene, 1, Subdivision::KdTree).unwrap();
    let (camera, bounce) =
        camera_and_bounce_rays(&scene.camera, &whole.blocks[0], side, side).unwrap();
    let ray_sets = [("camera", camera), ("bounce", bounce)];
    let eight = BlockSet::build(scene, 8, Subdivision::KdTree).unwrap();
    for blocks in [&whole, &eight] {
        for (kind, rays) in &ray_sets {
            let mut closest = Agreement::default();
            let mut any = Agreement::default();
            for (block, rays) in blocks.blocks.iter().zip(block_local(blocks, rays)) {
                if rays.is_empty() {
                    continue;
                }
                let cpu = trace(&CpuKernel, block, &rays, false);
                closest.add(block, &rays, &cpu, &trace(&gpu, block, &rays, false), false);
                let shadow = shadow_rays(block, &rays, &cpu);
                let cpu_any = trace(&CpuKernel, block, &shadow, true);
                any.add(
                    block,
                    &shadow,
                    &cpu_any,
                    &trace(&gpu, block, &shadow, true),
                    true,
                );
            }
            let label = format!("{name} blocks={} {kind}", blocks.blocks.len());
            closest.check(&label, false);
            any.check(&label, true);
        }
    }
}

#[test]
fn agrees_with_cpu_on_cornell() {
    agrees_on("cornell", &scenes::cornell::cornell(), 48);
}

#[test]
fn agrees_with_cpu_on_atrium() {
    agrees_on(
        "atrium",
        &atrium(&ProceduralParams {
            triangles: 20_000,
            seed: 1,
        }),
        64,
    );
}

#[test]
fn keeps_blocks_resident_until_evicted() {
    let Some(gpu) = wgpu_kernel() else { return };
    let blocks = BlockSet::build(&scenes::cornell::cornell(), 2, Subdivision::KdTree).unwrap();
    assert_eq!(gpu.resident_bytes(), 0);
    let geometry = |b: &SceneBlock| (b.bvh.nodes.len() * 80 + b.triangles.len() * 48) as u64;
    let ray = KernelRay::new(Vec3A::new(0.05, 0.1, -1.0), Vec3A::Z, f32::INFINITY);
    trace(&gpu, &blocks.blocks[0], &[ray], false);
    gpu.make_resident(&blocks.blocks[1]).unwrap();
    gpu.make_resident(&blocks.blocks[1]).unwrap();
    let both = geometry(&blocks.blocks[0]) + geometry(&blocks.blocks[1]);
    assert_eq!(gpu.resident_bytes(), both);
    assert!(gpu.evict(blocks.blocks[0].uid));
    assert!(!gpu.evict(blocks.blocks[0].uid));
    assert_eq!(gpu.resident_bytes(), geometry(&blocks.blocks[1]));
    // An evicted block comes back on its next batch.
    let (g, c) = (
        trace(&gpu, &blocks.blocks[0], &[ray], false)[0],
        trace(&CpuKernel, &blocks.blocks[0], &[ray], false)[0],
    );
    assert_eq!(
        (g.triangle, g.nodes, g.triangles),
        (c.triangle, c.nodes, c.triangles)
    );
    assert_eq!(gpu.resident_bytes(), both);
}
