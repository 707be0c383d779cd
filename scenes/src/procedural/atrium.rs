//! The `atrium` scene: an enclosed hall with two rows of columns and a few dense sculptures,
//! lit only through a skylight so that indirect light dominates, the stand-in for the paper's
//! Sponza and museum scenes.

use std::f32::consts::TAU;

use glam::Vec3;

use super::shapes::{CubeSphere, Grid, Topology, Waves, panel, tile_for};
use super::{ProceduralParams, frame_budget};
use crate::camera::Camera;
use crate::mesh::MeshBuilder;
use crate::rng::Rng;
use crate::scene::{Environment, Material, Scene, Sun};

/// Half the hall's length, along x.
const HALF_LENGTH: f32 = 20.0;
/// Half the hall's width, along z.
const HALF_WIDTH: f32 = 8.0;
/// The height of the ceiling.
const HEIGHT: f32 = 12.0;
/// The skylight, the open rectangle of the ceiling: x from `.0` to `.1`, z from `.2` to `.3`.
const SKYLIGHT: (f32, f32, f32, f32) = (-1.0, 11.0, -3.5, 3.5);
/// Distance of the two column rows from the hall's long axis.
const COLUMN_Z: f32 = 5.5;
/// Height of the sculptures' pedestals.
const PEDESTAL: f32 = 0.9;

/// Builds the atrium: a hall of light walls with a skylight in its ceiling, two rows of
/// columns, and three to five sculptures (displaced blobs, rings and twisted columns) on
/// pedestals, placed and shaped by the seed, that hold most triangles. The sun shines through
/// the skylight onto the floor; the camera looks along the hall.
pub fn atrium(p: &ProceduralParams) -> Scene {
    let mut m = MeshBuilder::new();
    let materials = Materials::new(&mut m);
    let frame = frame_budget(p.triangles);
    hall(&mut m, &materials, frame * 45 / 100);
    columns(&mut m, &materials, frame * 55 / 100);
    let mut sculptures = layout(&materials, &mut Rng::new(p.seed, 0));
    for s in &sculptures {
        let half = Vec3::new(0.9 * s.size, 0.0, 0.9 * s.size);
        m.cuboid(
            s.base - half.with_y(PEDESTAL),
            s.base + half,
            materials.pedestal,
        );
    }
    // Blobs go first: the grid-shaped forms fit their budget more finely, so one of them,
    // built last, takes up what the others left over.
    sculptures.sort_by_key(|s| !matches!(s.form, Form::Blob));
    let mut weight_left: f32 = sculptures.iter().map(|s| s.weight).sum();
    for s in &sculptures {
        let left = p.triangles.saturating_sub(m.triangle_count());
        s.add(
            &mut m,
            (left as f32 * (s.weight / weight_left).min(1.0)) as usize,
        );
        weight_left -= s.weight;
    }
    m.build("atrium", environment(), camera())
}

/// The atrium's material ids.
struct Materials {
    wall: u32,
    floor: u32,
    column: u32,
    pedestal: u32,
    sculpture: [u32; 3],
}

impl Materials {
    fn new(m: &mut MeshBuilder) -> Self {
        let mut diffuse = |name: &str, albedo: Vec3| m.material(Material::diffuse(name, albedo));
        Self {
            wall: diffuse("plaster", Vec3::new(0.72, 0.7, 0.66)),
            floor: diffuse("stone floor", Vec3::new(0.55, 0.5, 0.45)),
            column: diffuse("column", Vec3::new(0.75, 0.73, 0.7)),
            pedestal: diffuse("pedestal", Vec3::new(0.42, 0.42, 0.45)),
            sculpture: [
                diffuse("bronze", Vec3::new(0.55, 0.35, 0.2)),
                diffuse("marble", Vec3::new(0.8, 0.8, 0.78)),
                diffuse("terracotta", Vec3::new(0.7, 0.35, 0.25)),
            ],
        }
    }
}

/// Adds the floor, the four walls and the ceiling around the skylight, in tiles, within
/// `budget`.
fn hall(m: &mut MeshBuilder, materials: &Materials, budget: usize) {
    let (x0, x1, z0, z1) = SKYLIGHT;
    let (l, w, h) = (2.0 * HALF_LENGTH, 2.0 * HALF_WIDTH, HEIGHT);
    let corner = Vec3::new(-HALF_LENGTH, 0.0, -HALF_WIDTH);
    let area = 2.0 * l * w - (x1 - x0) * (z1 - z0) + 2.0 * (l + w) * h;
    let tile = tile_for(area, budget);
    let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
    panel(m, materials.floor, corner, x * l, z * w, tile);
    for (origin, edge) in [
        (corner, x * l),
        (corner + z * w, x * l),
        (corner, z * w),
        (corner + x * l, z * w),
    ] {
        panel(m, materials.wall, origin, edge, y * h, tile);
    }
    // The ceiling is four panels that leave the skylight open.
    let ceiling = corner.with_y(HEIGHT);
    let panels = [
        (ceiling, x * (x0 + HALF_LENGTH), z * w),
        (ceiling.with_x(x1), x * (HALF_LENGTH - x1), z * w),
        (ceiling.with_x(x0), x * (x1 - x0), z * (z0 + HALF_WIDTH)),
        (
            Vec3::new(x0, HEIGHT, z1),
            x * (x1 - x0),
            z * (HALF_WIDTH - z1),
        ),
    ];
    for (origin, edge_u, edge_v) in panels {
        panel(m, materials.wall, origin, edge_u, edge_v, tile);
    }
}

/// Adds two rows of columns along the hall, each a base, a slightly swelling shaft and a
/// capital up to the ceiling, within `budget`.
fn columns(m: &mut MeshBuilder, materials: &Materials, budget: usize) {
    const RADIUS: f32 = 0.42;
    const PER_ROW: usize = 9;
    let shaft = Grid::fit(
        Topology::Tube,
        (budget / (2 * PER_ROW)).saturating_sub(24),
        0.3,
    );
    for z in [-COLUMN_Z, COLUMN_Z] {
        for i in 0..PER_ROW {
            let x = -16.0 + 32.0 * i as f32 / (PER_ROW - 1) as f32;
            let foot = Vec3::new(x, 0.0, z);
            m.cuboid(
                foot - Vec3::new(0.6, 0.0, 0.6),
                foot + Vec3::new(0.6, 0.5, 0.6),
                materials.column,
            );
            m.cuboid(
                foot + Vec3::new(-0.65, HEIGHT - 0.7, -0.65),
                foot + Vec3::new(0.65, HEIGHT, 0.65),
                materials.column,
            );
            let (bottom, top) = (0.5, HEIGHT - 0.7);
            shaft.add(m, materials.column, |u, v| {
                let (sin, cos) = (TAU * u).sin_cos();
                // Entasis: the shaft swells a little at a third of its height.
                let radius = RADIUS
                    * (1.0 + 0.08 * (std::f32::consts::PI * (1.0 - (1.0 - v).powi(2))).sin());
                foot + Vec3::new(cos * radius, bottom + (top - bottom) * v, sin * radius)
            });
        }
    }
}

/// A sculpture's form.
#[derive(Clone, Copy, Debug)]
enum Form {
    /// A displaced, vertically stretched sphere.
    Blob,
    /// A displaced torus standing upright, its axis horizontal.
    Ring { axis: Vec3 },
    /// A lobed column twisting as it rises.
    Twist { lobes: usize, turns: f32 },
}

/// A sculpture on its pedestal.
struct Sculpture {
    /// The middle of the pedestal's top.
    base: Vec3,
    /// Scale, about one metre.
    size: f32,
    form: Form,
    /// The displacement of its surface, in units of `size`.
    waves: Waves,
    material: u32,
    /// Its share of the sculptures' triangles, relative to the others'.
    weight: f32,
}

/// Draws three to five sculptures spread along the hall's axis, away from the camera's end.
fn layout(materials: &Materials, rng: &mut Rng) -> Vec<Sculpture> {
    let count = rng.int(3, 5);
    // The camera's end of the hall stays clear, so no sculpture fills the view.
    let spacing = 24.0 / count as f32;
    let mut sculptures: Vec<Sculpture> = (0..count)
        .map(|i| {
            let x = -16.0 + (i as f32 + 0.5) * spacing + rng.range(-0.2, 0.2) * spacing;
            // Alternate sides of the axis, so that from the camera they hide each other less.
            let side = if i % 2 == 0 { 1.0 } else { -1.0 };
            let base = Vec3::new(x, PEDESTAL, side * rng.range(0.6, 1.8));
            let form = match rng.int(0, 2) {
                0 => Form::Blob,
                1 => {
                    let angle = rng.range(0.0, TAU);
                    Form::Ring {
                        axis: Vec3::new(angle.cos(), 0.0, angle.sin()),
                    }
                }
                _ => Form::Twist {
                    lobes: rng.int(3, 6),
                    turns: rng.range(0.3, 1.2),
                },
            };
            Sculpture {
                base,
                size: rng.range(0.8, 1.2),
                form,
                waves: Waves::random(rng, 7, (1.5, 6.0), 1.0),
                material: materials.sculpture[rng.int(0, 2)],
                weight: rng.range(0.6, 1.4),
            }
        })
        .collect();
    // At least one grid-shaped form, to be built last and fill the budget exactly.
    if sculptures.iter().all(|s| matches!(s.form, Form::Blob)) {
        sculptures[count - 1].form = Form::Twist {
            lobes: 4,
            turns: 0.7,
        };
    }
    sculptures
}

/// Returns where to put a sculpture's local origin so that its lowest point, `bottom`, sinks a
/// little into the pedestal's top at `base` rather than floating above it.
fn sunk(base: Vec3, size: f32, bottom: Vec3) -> Vec3 {
    base - bottom - Vec3::Y * (0.05 * size)
}

impl Sculpture {
    /// Adds the sculpture in about `budget` triangles (never more, unless below its minimum).
    fn add(&self, m: &mut MeshBuilder, budget: usize) {
        let (base, size) = (self.base, self.size);
        match self.form {
            Form::Blob => {
                let stretch = Vec3::new(1.0, 1.35, 1.0) * size;
                let local = |d: Vec3| d * stretch * (1.0 + 0.22 * self.waves.at(d));
                let lift = sunk(base, size, local(Vec3::NEG_Y));
                CubeSphere::fit(budget).add(m, self.material, |d| lift + local(d));
            }
            Form::Ring { axis } => {
                let (major, minor) = (1.0, 0.34);
                let across = axis.cross(Vec3::Y);
                let local = |u: f32, v: f32| {
                    let (su, cu) = (TAU * u).sin_cos();
                    let (sv, cv) = (TAU * v).sin_cos();
                    let out = Vec3::Y * cu + across * su;
                    let tube = out * cv + axis * sv;
                    let swell = 1.0 + 0.35 * self.waves.at(out * major + tube * minor);
                    (out * major + tube * (minor * swell)) * size
                };
                // At u = 1/2 the ring points down and v = 0 is the tube's outside: the lowest point.
                let lift = sunk(base, size, local(0.5, 0.0));
                Grid::fit(Topology::Torus, budget, 3.0)
                    .add(m, self.material, |u, v| lift + local(u, v));
            }
            Form::Twist { lobes, turns } => {
                let height = 3.0;
                Grid::fit(Topology::CappedTube, budget, 1.5).add(m, self.material, |u, v| {
                    let angle = TAU * (u + turns * v);
                    let radius =
                        0.55 * (0.75 + 0.25 * (lobes as f32 * TAU * u).cos()) * (1.0 - 0.35 * v);
                    let local = Vec3::new(angle.cos() * radius, height * v, angle.sin() * radius);
                    base + local.with_y(0.0) * (1.0 + 0.15 * self.waves.at(local)) * size
                        + Vec3::Y * (local.y * size)
                });
            }
        }
    }
}

/// Returns the unit direction toward the sun: steep enough to shine through the skylight onto
/// the middle of the floor, where the camera sees it.
fn sun_direction() -> Vec3 {
    Vec3::new(0.3, 1.0, 0.2).normalize()
}

/// Returns the sky, seen only through the skylight, and the sun.
fn environment() -> Environment {
    Environment {
        sky: Vec3::new(0.9, 1.0, 1.25),
        sun: Some(Sun {
            direction: sun_direction(),
            irradiance: Vec3::new(10.0, 9.5, 8.6),
        }),
    }
}

/// Returns a view from near one end of the hall, from a gallery's height, along it.
fn camera() -> Camera {
    Camera {
        eye: Vec3::new(19.0, 6.0, 3.8),
        look_at: Vec3::new(-10.0, 1.0, -1.0),
        up: Vec3::Y,
        vfov_deg: 60.0,
    }
}

#[cfg(test)]
mod tests {
    use obvhs::ray::Ray;

    use super::*;
    use crate::procedural::tests::{assert_scales_and_repeats, assert_well_formed};
    use crate::scene::Scene;

    #[test]
    fn scales_to_the_target_and_repeats_for_a_seed() {
        assert_scales_and_repeats(atrium);
    }

    /// Returns whether a ray from `origin` along `direction` leaves the scene unblocked.
    fn escapes(scene: &Scene, origin: Vec3, direction: Vec3) -> bool {
        let ray = Ray::new_inf(origin.into(), direction.into());
        scene
            .triangles
            .iter()
            .all(|t| t.intersect(&ray) == f32::INFINITY)
    }

    /// Returns whether the ray from `origin` along `direction` crosses the ceiling's plane in
    /// the skylight.
    fn through_skylight(origin: Vec3, direction: Vec3) -> bool {
        let (x0, x1, z0, z1) = SKYLIGHT;
        let p = origin + direction * ((HEIGHT - origin.y) / direction.y);
        direction.y > 0.0 && (x0..=x1).contains(&p.x) && (z0..=z1).contains(&p.z)
    }

    #[test]
    fn the_hall_is_closed_but_for_the_skylight_and_the_sun_shines_through_it_onto_the_floor() {
        let scene = atrium(&ProceduralParams {
            triangles: 10_000,
            seed: 5,
        });
        assert_well_formed(&scene);
        let sun = scene.environment.sun.unwrap().direction;
        assert!(scene.environment.sky.max_element() > 0.0);
        let (x0, x1, z0, z1) = SKYLIGHT;
        let middle = Vec3::new(0.5 * (x0 + x1), HEIGHT, 0.5 * (z0 + z1));
        assert!(escapes(&scene, middle - sun, sun));
        let lit = middle - sun * (HEIGHT / sun.y);
        assert!(
            lit.x.abs() < HALF_LENGTH - 2.0 && lit.z.abs() < HALF_WIDTH - 1.0,
            "{lit}"
        );
        let mut rng = Rng::new(1, 9);
        let inside = Vec3::new(0.0, 8.0, 0.0);
        for _ in 0..300 {
            let d = rng.direction();
            assert!(
                !escapes(&scene, inside, d) || through_skylight(inside, d),
                "escapes along {d}"
            );
        }
    }

    #[test]
    fn sculptures_hold_most_triangles_and_walls_are_light() {
        let scene = atrium(&ProceduralParams {
            triangles: 50_000,
            seed: 2,
        });
        let sculpture_ids: Vec<u32> = ["bronze", "marble", "terracotta"]
            .iter()
            .map(|name| {
                scene
                    .materials
                    .iter()
                    .position(|m| m.name == *name)
                    .unwrap() as u32
            })
            .collect();
        let in_sculptures = scene
            .material_ids
            .iter()
            .filter(|id| sculpture_ids.contains(id))
            .count();
        assert!(
            in_sculptures as f32 > 0.85 * scene.triangles.len() as f32,
            "{in_sculptures}"
        );
        let wall = scene
            .materials
            .iter()
            .find(|m| m.name == "plaster")
            .unwrap();
        assert!(wall.albedo.min_element() >= 0.6);
    }
}
