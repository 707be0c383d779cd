//! Procedural stand-ins for the paper's massive models, scalable in triangle count and
//! deterministic for a seed.
//!
//! Both scenes spend a small share of the target on a coarse frame (the aircraft's skin and the
//! ground, the atrium's hall and columns) that grows as the square root of the target, and the
//! rest on small dense parts, so the density contrast grows with the count. The part built
//! last takes whatever the others left, which keeps the total within a few percent of the
//! target from ten thousand to tens of millions of triangles.

mod aircraft;
mod atrium;
mod shapes;

pub use aircraft::aircraft;
pub use atrium::atrium;

/// Parameters shared by the procedural scenes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProceduralParams {
    /// Target triangle count; the built scene has this many triangles to within a few percent.
    pub triangles: usize,
    /// Seed of the scene's layout.
    pub seed: u64,
}

impl Default for ProceduralParams {
    fn default() -> Self {
        Self {
            triangles: DEFAULT_TRIANGLES,
            seed: 1,
        }
    }
}

/// The triangle count used when none is given.
pub const DEFAULT_TRIANGLES: usize = 100_000;

/// Returns the triangles a scene spends on its coarse frame for a target of `triangles`.
fn frame_budget(triangles: usize) -> usize {
    // 2 000 at 10k, 20 000 at 1M, 63 000 at 10M: the frame's share shrinks as the count grows.
    (20.0 * (triangles as f64).sqrt()) as usize
}

/// Splits `budget` over `items`, first dropping evenly spread items until each gets at least
/// `min_cost`; returns the kept items and each one's share.
fn share<T>(items: Vec<T>, budget: usize, min_cost: usize) -> (Vec<T>, usize) {
    let keep = (budget / min_cost).clamp(1, items.len().max(1));
    let items: Vec<T> = if keep < items.len() {
        let step = items.len().div_ceil(keep);
        items.into_iter().step_by(step).collect()
    } else {
        items
    };
    let each = budget / items.len().max(1);
    (items, each)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::scene::Scene;

    /// Checks `Scene::validate` and that every triangle has a non-zero area.
    pub(crate) fn assert_well_formed(scene: &Scene) {
        scene.validate().unwrap();
        for (i, t) in scene.triangles.iter().enumerate() {
            let area = (t.v1 - t.v0).cross(t.v2 - t.v0).length();
            assert!(
                area > 0.0 && area.is_finite(),
                "{}: triangle {i} has area {area}: {t:?}",
                scene.name
            );
        }
    }

    /// Checks that `build` makes well-formed scenes within 5% of the target at 10k, 100k and
    /// 1M triangles, bit-identical for equal parameters and different for different seeds.
    pub(crate) fn assert_scales_and_repeats(build: fn(&ProceduralParams) -> Scene) {
        let cases = [
            (10_000, 1),
            (10_000, 2),
            (10_000, 3),
            (100_000, 1),
            (1_000_000, 1),
        ];
        for (triangles, seed) in cases {
            let scene = build(&ProceduralParams { triangles, seed });
            let error = (scene.triangles.len() as f64 / triangles as f64 - 1.0).abs();
            assert!(
                error < 0.05,
                "{}: {} triangles for a target of {triangles}",
                scene.name,
                scene.triangles.len()
            );
            assert_well_formed(&scene);
        }
        let params = ProceduralParams {
            triangles: 20_000,
            seed: 7,
        };
        let (a, b) = (build(&params), build(&params));
        assert_eq!(
            bytemuck::cast_slice::<_, u8>(&a.triangles),
            bytemuck::cast_slice::<_, u8>(&b.triangles)
        );
        assert_eq!(a.material_ids, b.material_ids);
        let c = build(&ProceduralParams { seed: 8, ..params });
        assert_ne!(
            bytemuck::cast_slice::<_, u8>(&a.triangles),
            bytemuck::cast_slice::<_, u8>(&c.triangles)
        );
    }

    #[test]
    fn share_drops_items_only_when_the_budget_is_short() {
        let (kept, each) = share((0..10).collect(), 1000, 24);
        assert_eq!((kept.len(), each), (10, 100));
        let (kept, each) = share((0..10).collect::<Vec<u32>>(), 100, 24);
        assert!(
            kept.len() <= 4 && kept.len() * each <= 100 && each >= 24,
            "{kept:?} {each}"
        );
        assert_eq!(kept[0], 0);
    }
}
