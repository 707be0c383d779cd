//! Subdivision of a scene's triangles into groups by their centroids.

use std::str::FromStr;

use glam::Vec3A;
use obvhs::aabb::Aabb;

use crate::scene::Scene;

/// How a scene is cut into blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Subdivision {
    /// A kd-tree over triangle centroids that splits the most populous block at its median
    /// along its longest axis until the target count is reached. Blocks come out in tree order.
    #[default]
    KdTree,
    /// A uniform grid over the scene bounds with about the target number of cells, shaped like
    /// the bounds; empty cells are dropped, so the count can be lower than asked.
    Grid,
}

impl FromStr for Subdivision {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "kdtree" => Ok(Self::KdTree),
            "grid" => Ok(Self::Grid),
            _ => Err(format!("unknown subdivision `{s}`; known: kdtree, grid")),
        }
    }
}

impl Subdivision {
    /// Returns the triangle indices of each block, each list ascending.
    pub(super) fn partition(self, scene: &Scene, count: usize) -> Vec<Vec<u32>> {
        let centroids: Vec<Vec3A> = scene
            .triangles
            .iter()
            .map(|t| (t.v0 + t.v1 + t.v2) * (1.0 / 3.0))
            .collect();
        let mut groups = match self {
            Self::KdTree => kd_tree(&centroids, count),
            Self::Grid => grid(&centroids, count),
        };
        for group in &mut groups {
            group.sort_unstable();
        }
        groups
    }
}

/// Splits the most populous leaf at its centroid median until there are `count` leaves or no
/// leaf has two triangles.
fn kd_tree(centroids: &[Vec3A], count: usize) -> Vec<Vec<u32>> {
    let mut leaves = vec![(0..centroids.len() as u32).collect::<Vec<u32>>()];
    while leaves.len() < count {
        let (index, _) = leaves
            .iter()
            .enumerate()
            .max_by_key(|(i, leaf)| (leaf.len(), std::cmp::Reverse(*i)))
            .expect("at least one leaf");
        if leaves[index].len() < 2 {
            break;
        }
        let mut leaf = std::mem::take(&mut leaves[index]);
        let axis = centroid_bounds(centroids, &leaf).largest_axis();
        let key = |i: &u32| (centroids[*i as usize][axis], *i);
        let middle = leaf.len() / 2;
        leaf.select_nth_unstable_by(middle, |a, b| {
            key(a).partial_cmp(&key(b)).expect("finite centroids")
        });
        let right = leaf.split_off(middle);
        leaves[index] = leaf;
        leaves.insert(index + 1, right);
    }
    leaves
}

/// Bins centroids into a grid of about `count` cells shaped like their bounds.
fn grid(centroids: &[Vec3A], count: usize) -> Vec<Vec<u32>> {
    let all: Vec<u32> = (0..centroids.len() as u32).collect();
    let bounds = centroid_bounds(centroids, &all);
    let extent = bounds
        .diagonal()
        .max(Vec3A::splat(bounds.diagonal().max_element() * 1e-3));
    let scale = (count as f32 / (extent.x * extent.y * extent.z)).cbrt();
    let dims = (extent * scale).round().max(Vec3A::ONE);
    let cell_of = |c: Vec3A| {
        let rel = ((c - bounds.min) / extent * dims)
            .floor()
            .min(dims - Vec3A::ONE)
            .max(Vec3A::ZERO);
        ((rel.z * dims.y + rel.y) * dims.x + rel.x) as usize
    };
    let mut cells = vec![Vec::new(); (dims.x * dims.y * dims.z) as usize];
    for (i, &c) in centroids.iter().enumerate() {
        cells[cell_of(c)].push(i as u32);
    }
    cells.retain(|c| !c.is_empty());
    cells
}

/// Returns the bounds of the centroids at `indices`.
fn centroid_bounds(centroids: &[Vec3A], indices: &[u32]) -> Aabb {
    let mut bounds = Aabb::empty();
    for &i in indices {
        bounds.extend(centroids[i as usize]);
    }
    bounds
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cornell::cornell;

    #[test]
    fn kd_tree_reaches_the_target_count_and_covers_every_triangle_once() {
        let scene = cornell();
        for count in [1, 2, 5, 8, 36, 100] {
            let groups = Subdivision::KdTree.partition(&scene, count);
            assert_eq!(groups.len(), count.min(scene.triangles.len()));
            let mut all: Vec<u32> = groups.concat();
            all.sort_unstable();
            assert_eq!(all, (0..scene.triangles.len() as u32).collect::<Vec<_>>());
        }
    }

    #[test]
    fn grid_covers_every_triangle_once_within_the_target_count() {
        let scene = cornell();
        for count in [1, 8, 27, 64] {
            let groups = Subdivision::Grid.partition(&scene, count);
            assert!(!groups.is_empty() && groups.len() <= 2 * count);
            let mut all: Vec<u32> = groups.concat();
            all.sort_unstable();
            assert_eq!(all, (0..scene.triangles.len() as u32).collect::<Vec<_>>());
        }
    }
}
