//! Tessellated shapes shared by the procedural scenes: parametric grids (sheets, tubes, tori),
//! cube-spheres, tiled panels and a smooth random displacement field, each sized to a
//! triangle budget.

use std::f32::consts::{FRAC_PI_4, TAU};

use glam::Vec3;

use crate::mesh::MeshBuilder;
use crate::rng::Rng;

/// How a parametric grid's edges join up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Topology {
    /// An open patch: no edge joins another.
    Sheet,
    /// `u` wraps around (a cross-section), the two ends stay open.
    Tube,
    /// A tube whose end rings are closed by fans to their centroids.
    CappedTube,
    /// Both `u` and `v` wrap around.
    Torus,
}

impl Topology {
    /// Returns the fewest columns and rows that give non-degenerate triangles.
    fn minimum(self) -> (usize, usize) {
        match self {
            Topology::Sheet => (1, 1),
            Topology::Tube | Topology::CappedTube => (3, 1),
            Topology::Torus => (3, 3),
        }
    }

    /// Returns how many rows of quads the caps cost: two fans of `nu` triangles are one row.
    fn cap_rows(self) -> usize {
        usize::from(self == Topology::CappedTube)
    }
}

/// A grid of `nu` x `nv` quads over a parametric surface `f(u, v)` with `u, v` in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Grid {
    /// How the edges join.
    pub topology: Topology,
    /// Quads along `u` (around a tube).
    pub nu: usize,
    /// Quads along `v` (along a tube).
    pub nv: usize,
}

impl Grid {
    /// Returns the grid of `topology` with the most triangles that fit `budget` (but at least
    /// the topology's minimum), with `nu / nv` near `aspect`.
    pub fn fit(topology: Topology, budget: usize, aspect: f32) -> Self {
        let (min_u, min_v) = topology.minimum();
        let cap_rows = topology.cap_rows();
        let quads = budget / 2;
        let min_rows = min_v + cap_rows;
        let rows = ((quads as f32 / aspect).sqrt() as usize).max(min_rows);
        let nu = (quads / rows).max(min_u);
        // A minimum on columns can overrun the budget: rows are traded back for it.
        let rows = rows.min(quads / nu).max(min_rows);
        let nu = (quads / rows).max(min_u);
        Self {
            topology,
            nu,
            nv: rows - cap_rows,
        }
    }

    /// Returns the number of triangles [`Grid::add`] adds.
    pub fn triangles(&self) -> usize {
        2 * self.nu * (self.nv + self.topology.cap_rows())
    }

    /// Returns the point at `(u, v)` of the surface `f` as this grid tessellates it (bilinear
    /// between the four grid points around it), so that small parts placed there sit on the
    /// facets instead of floating above a coarse tessellation.
    pub fn on_facets(&self, u: f32, v: f32, f: impl Fn(f32, f32) -> Vec3) -> Vec3 {
        let cell = |t: f32, n: usize| {
            let x = t.clamp(0.0, 1.0) * n as f32;
            let i = (x as usize).min(n - 1);
            (i, x - i as f32)
        };
        let ((i, s), (j, t)) = (cell(u, self.nu), cell(v, self.nv));
        let p = |i: usize, j: usize| f(i as f32 / self.nu as f32, j as f32 / self.nv as f32);
        p(i, j)
            .lerp(p(i + 1, j), s)
            .lerp(p(i, j + 1).lerp(p(i + 1, j + 1), s), t)
    }

    /// Adds the grid's quads (and caps) over the surface `f`.
    pub fn add(&self, m: &mut MeshBuilder, material: u32, f: impl Fn(f32, f32) -> Vec3) {
        let wrap_u = matches!(
            self.topology,
            Topology::Tube | Topology::CappedTube | Topology::Torus
        );
        let wrap_v = self.topology == Topology::Torus;
        // A wrapped seam reuses the first column or row, so the surface closes exactly.
        let columns = if wrap_u { self.nu } else { self.nu + 1 };
        let row = |j: usize, out: &mut Vec<Vec3>| {
            out.clear();
            let v = j as f32 / self.nv as f32;
            out.extend((0..columns).map(|i| f(i as f32 / self.nu as f32, v)));
        };
        let next = |i: usize| if wrap_u { (i + 1) % columns } else { i + 1 };
        let mut first = Vec::with_capacity(columns);
        row(0, &mut first);
        let mut previous = first.clone();
        let mut current = Vec::with_capacity(columns);
        for j in 1..=self.nv {
            if wrap_v && j == self.nv {
                current.clone_from(&first);
            } else {
                row(j, &mut current);
            }
            for i in 0..self.nu {
                let k = next(i);
                m.quad(previous[i], previous[k], current[k], current[i], material);
            }
            std::mem::swap(&mut previous, &mut current);
        }
        if self.topology == Topology::CappedTube {
            for ring in [&first, &previous] {
                let centroid = ring.iter().sum::<Vec3>() / ring.len() as f32;
                for i in 0..self.nu {
                    m.triangle(centroid, ring[next(i)], ring[i], material);
                }
            }
        }
    }
}

/// A cube whose six faces are split into `n` x `n` quads and pushed onto the unit sphere:
/// unlike a latitude-longitude sphere it has no poles, hence no degenerate triangles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CubeSphere {
    /// Quads along each edge of a face.
    pub n: usize,
}

impl CubeSphere {
    /// Returns the finest cube-sphere that fits `budget` (at least one quad per face).
    pub fn fit(budget: usize) -> Self {
        Self {
            n: ((budget as f32 / 12.0).sqrt() as usize).max(1),
        }
    }

    /// Returns the number of triangles [`CubeSphere::add`] adds.
    pub fn triangles(&self) -> usize {
        12 * self.n * self.n
    }

    /// Adds the sphere, each unit direction `d` placed at `f(d)`.
    pub fn add(&self, m: &mut MeshBuilder, material: u32, f: impl Fn(Vec3) -> Vec3) {
        let grid = Grid {
            topology: Topology::Sheet,
            nu: self.n,
            nv: self.n,
        };
        // The equal-angle mapping keeps the quads near the cube's corners from shrinking.
        let warp = |t: f32| ((2.0 * t - 1.0) * FRAC_PI_4).tan();
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            for normal in [axis, -axis] {
                let (a, b) = normal.any_orthonormal_pair();
                grid.add(m, material, |u, v| {
                    f((normal + a * warp(u) + b * warp(v)).normalize())
                });
            }
        }
    }

    /// Adds an ellipsoid centred at `center` with semi-axis `axial` along the unit `axis` and
    /// `radial` across it.
    pub fn add_ellipsoid(
        &self,
        m: &mut MeshBuilder,
        material: u32,
        center: Vec3,
        axis: Vec3,
        axial: f32,
        radial: f32,
    ) {
        self.add(m, material, |d| {
            let along = axis * axis.dot(d);
            center + along * axial + (d - along) * radial
        });
    }

    /// Adds a box with rounded edges (a superellipsoid) centred at `center` with half extents
    /// `half`.
    pub fn add_rounded_box(&self, m: &mut MeshBuilder, material: u32, center: Vec3, half: Vec3) {
        // The 8-norm of the direction flattens the sphere into a box with softly rounded edges.
        const P: f32 = 8.0;
        self.add(m, material, |d| {
            let norm = (d.x.abs().powf(P) + d.y.abs().powf(P) + d.z.abs().powf(P)).powf(1.0 / P);
            center + half * d / norm
        });
    }
}

/// Adds a cylinder of `radius` from `a` to `b` over `grid` (a tube, capped or not).
pub fn cylinder(m: &mut MeshBuilder, grid: Grid, material: u32, a: Vec3, b: Vec3, radius: f32) {
    let (e1, e2) = (b - a).normalize().any_orthonormal_pair();
    grid.add(m, material, |u, v| {
        let (s, c) = (TAU * u).sin_cos();
        a.lerp(b, v) + (e1 * c + e2 * s) * radius
    });
}

/// Adds the parallelogram from `corner` spanned by `edge_u` and `edge_v`, split into square-ish
/// tiles of side about `tile`, so that no triangle spans a whole wall or floor.
pub fn panel(
    m: &mut MeshBuilder,
    material: u32,
    corner: Vec3,
    edge_u: Vec3,
    edge_v: Vec3,
    tile: f32,
) {
    let count = |edge: Vec3| ((edge.length() / tile).ceil() as usize).max(1);
    let grid = Grid {
        topology: Topology::Sheet,
        nu: count(edge_u),
        nv: count(edge_v),
    };
    grid.add(m, material, |u, v| corner + edge_u * u + edge_v * v);
}

/// Returns the tile side that splits `area` into about `budget` triangles.
pub fn tile_for(area: f32, budget: usize) -> f32 {
    (2.0 * area / budget.max(2) as f32).sqrt()
}

/// One plane wave of a [`Waves`] field.
#[derive(Clone, Copy, Debug)]
struct Wave {
    /// Direction times angular frequency.
    k: Vec3,
    phase: f32,
    amplitude: f32,
}

/// A smooth random scalar field: a sum of plane sine waves of random direction, frequency and
/// phase. It displaces surfaces into organic shapes at any tessellation, cheaply.
#[derive(Clone, Debug)]
pub struct Waves(Vec<Wave>);

impl Waves {
    /// Returns `count` waves with angular frequencies in `frequencies`, their amplitudes falling
    /// as one over the frequency and summing to `amplitude`, so the field stays within
    /// `±amplitude`.
    pub fn random(rng: &mut Rng, count: usize, frequencies: (f32, f32), amplitude: f32) -> Self {
        let mut waves: Vec<Wave> = (0..count)
            .map(|_| {
                let frequency = rng.range(frequencies.0, frequencies.1);
                Wave {
                    k: rng.direction() * frequency,
                    phase: rng.range(0.0, TAU),
                    amplitude: 1.0 / frequency,
                }
            })
            .collect();
        let total: f32 = waves.iter().map(|w| w.amplitude).sum();
        for w in &mut waves {
            w.amplitude *= amplitude / total;
        }
        Self(waves)
    }

    /// Returns the field's value at `p`.
    pub fn at(&self, p: Vec3) -> f32 {
        self.0
            .iter()
            .map(|w| w.amplitude * (w.k.dot(p) + w.phase).sin())
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::tests::assert_well_formed;

    /// Returns the triangles `add` makes into a fresh builder.
    fn count(add: impl FnOnce(&mut MeshBuilder)) -> usize {
        let mut m = MeshBuilder::new();
        add(&mut m);
        m.triangle_count()
    }

    #[test]
    fn grids_fit_their_budget_and_add_what_they_announce() {
        for topology in [
            Topology::Sheet,
            Topology::Tube,
            Topology::CappedTube,
            Topology::Torus,
        ] {
            for budget in [0, 5, 40, 333, 10_000] {
                for aspect in [0.05, 1.0, 8.0] {
                    let grid = Grid::fit(topology, budget, aspect);
                    let (nu, nv) = topology.minimum();
                    let floor = Grid { topology, nu, nv }.triangles();
                    assert!(
                        grid.triangles() <= budget.max(floor),
                        "{grid:?} over {budget}"
                    );
                    if budget >= 1000 {
                        assert!(
                            grid.triangles() as f32 >= 0.9 * budget as f32,
                            "{grid:?} under {budget}"
                        );
                    }
                    let added = count(|m| grid.add(m, 0, |u, v| Vec3::new(u, v, u * v)));
                    assert_eq!(added, grid.triangles());
                }
            }
        }
    }

    #[test]
    fn closed_shapes_are_well_formed() {
        let mut m = MeshBuilder::new();
        let material = m.material(crate::scene::Material::diffuse("grey", Vec3::splat(0.5)));
        let sphere = CubeSphere::fit(500);
        assert!(sphere.triangles() <= 500);
        sphere.add_ellipsoid(&mut m, material, Vec3::ONE, Vec3::Y, 0.5, 2.0);
        sphere.add_rounded_box(&mut m, material, Vec3::ZERO, Vec3::new(0.3, 0.05, 0.2));
        cylinder(
            &mut m,
            Grid::fit(Topology::CappedTube, 300, 1.0),
            material,
            Vec3::ZERO,
            Vec3::X,
            0.1,
        );
        panel(
            &mut m,
            material,
            Vec3::ZERO,
            Vec3::X * 10.0,
            Vec3::Z * 3.0,
            tile_for(30.0, 60),
        );
        let mut rng = Rng::new(1, 0);
        let waves = Waves::random(&mut rng, 5, (1.0, 4.0), 0.2);
        Grid::fit(Topology::Torus, 400, 3.0).add(&mut m, material, |u, v| {
            let (su, cu) = (TAU * u).sin_cos();
            let (sv, cv) = (TAU * v).sin_cos();
            let p = Vec3::new(cu * (1.0 + 0.3 * cv), 0.3 * sv, su * (1.0 + 0.3 * cv));
            p * (1.0 + waves.at(p))
        });
        let scene = m.build(
            "shapes",
            crate::scene::Environment::black(),
            crate::camera::Camera {
                eye: Vec3::Z,
                look_at: Vec3::ZERO,
                up: Vec3::Y,
                vfov_deg: 45.0,
            },
        );
        assert_well_formed(&scene);
    }

    #[test]
    fn waves_stay_within_their_amplitude() {
        let mut rng = Rng::new(3, 0);
        let waves = Waves::random(&mut rng, 6, (1.0, 5.0), 0.25);
        for i in 0..200 {
            let p = Vec3::new(i as f32 * 0.37, i as f32 * -0.11, 1.0);
            assert!(waves.at(p).abs() <= 0.25 + 1e-5);
        }
    }
}
