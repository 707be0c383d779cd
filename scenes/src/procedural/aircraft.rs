//! The `aircraft` scene: a twin-engined airliner about 60 m long above a ground plane, the
//! stand-in for the paper's Boeing 777, with a coarse skin and most triangles in small dense
//! parts (fan blades, landing gear, cabin seats, pipe bundles at the wing roots, rivet rows).

use std::f32::consts::{PI, TAU};

use glam::Vec3;

use super::shapes::{CubeSphere, Grid, Topology, cylinder, panel, tile_for};
use super::{ProceduralParams, frame_budget, share};
use crate::camera::Camera;
use crate::mesh::MeshBuilder;
use crate::rng::Rng;
use crate::scene::{Environment, Material, Scene, Sun};

/// Half the fuselage's length: it runs along x from the tail at `-HALF_LENGTH` to the nose.
const HALF_LENGTH: f32 = 30.0;
/// The fuselage's radius along the cabin.
const RADIUS: f32 = 3.1;
/// Height of the fuselage's axis above the ground (y = 0).
const AXIS_Y: f32 = 5.6;
/// Height of the cabin floor.
const FLOOR_Y: f32 = AXIS_Y - 0.45 * RADIUS;
/// The cabin's extent along x, where the fuselage has its full radius.
const CABIN: (f32, f32) = (-14.0, 22.0);
/// Distance of the engines from the aircraft's centre plane.
const ENGINE_SPAN: f32 = 9.8;
/// Half-side of the square ground plane.
const GROUND: f32 = 120.0;

/// Builds the aircraft: fuselage, wings, stabilisers and fin as a coarse skin over a ground
/// plane; engines with fan blades, landing gear, cabin seats, pipe bundles and rivet rows,
/// placed by the seed, hold most of the triangles. Lit by a sun and a sky, seen from a 3/4
/// front view.
pub fn aircraft(p: &ProceduralParams) -> Scene {
    let mut m = MeshBuilder::new();
    let materials = Materials::new(&mut m);
    let skin = skin(&mut m, &materials, frame_budget(p.triangles));
    let rest = p.triangles.saturating_sub(m.triangle_count());
    let percent = |share: usize| rest * share / 100;
    // Both engines draw from the same stream, so they are identical, as on a real airliner.
    for wing in &skin.wings {
        engine(
            &mut m,
            &materials,
            wing,
            percent(17),
            &mut Rng::new(p.seed, 1),
        );
    }
    landing_gear(&mut m, &materials, percent(12));
    seats(&mut m, &materials, percent(25), &mut Rng::new(p.seed, 2));
    pipes(&mut m, &materials, percent(13), &mut Rng::new(p.seed, 3));
    // Rivets come last: their fine granularity absorbs what the other parts left over.
    let left = p.triangles.saturating_sub(m.triangle_count());
    rivets(&mut m, &materials, &skin, left, &mut Rng::new(p.seed, 4));
    m.build("aircraft", environment(), camera())
}

/// The aircraft's material ids.
struct Materials {
    ground: u32,
    skin: u32,
    floor: u32,
    nacelle: u32,
    fan: u32,
    gear: u32,
    tire: u32,
    seat: u32,
    pipe: u32,
    rivet: u32,
}

impl Materials {
    fn new(m: &mut MeshBuilder) -> Self {
        let mut diffuse = |name: &str, albedo: Vec3| m.material(Material::diffuse(name, albedo));
        Self {
            ground: diffuse("tarmac", Vec3::new(0.3, 0.3, 0.28)),
            skin: diffuse("skin", Vec3::new(0.7, 0.7, 0.72)),
            floor: diffuse("cabin floor", Vec3::new(0.25, 0.22, 0.2)),
            nacelle: diffuse("nacelle", Vec3::new(0.6, 0.62, 0.65)),
            fan: diffuse("fan", Vec3::new(0.15, 0.15, 0.17)),
            gear: diffuse("gear", Vec3::new(0.5, 0.5, 0.5)),
            tire: diffuse("tire", Vec3::new(0.04, 0.04, 0.04)),
            seat: diffuse("seat", Vec3::new(0.12, 0.18, 0.45)),
            pipe: diffuse("pipe", Vec3::new(0.7, 0.45, 0.2)),
            rivet: diffuse("rivet", Vec3::new(0.65, 0.65, 0.68)),
        }
    }
}

/// A tapered, swept wing-like surface (wing, stabiliser, fin, pylon): a symmetric airfoil
/// section lofted from a root to a tip leading edge, its chord along -x.
#[derive(Clone, Copy, Debug)]
struct Foil {
    root: Vec3,
    tip: Vec3,
    root_chord: f32,
    tip_chord: f32,
    /// Thickness as a fraction of the chord.
    thickness: f32,
    /// The direction the thickness points to (up for a wing, sideways for a fin).
    normal: Vec3,
}

impl Foil {
    /// Returns the surface point at section parameter `u` (0 the trailing edge, then the
    /// upper side, 1/2 the leading edge, then the lower side) and span fraction `v`.
    fn point(&self, u: f32, v: f32) -> Vec3 {
        let (sin, cos) = (TAU * u).sin_cos();
        let x = 0.5 * (1.0 + cos);
        // The NACA four-digit half-thickness for a thickness of one chord; non-zero at the
        // trailing edge, so the section never folds onto itself.
        let half = 5.0
            * (0.2969 * x.sqrt() - 0.126 * x - 0.3516 * x * x + 0.2843 * x.powi(3)
                - 0.1015 * x.powi(4));
        let chord = self.root_chord + (self.tip_chord - self.root_chord) * v;
        self.root.lerp(self.tip, v)
            + Vec3::NEG_X * (x * chord)
            + self.normal * (half * self.thickness * chord * sin.signum())
    }

    /// Returns the span fraction at distance `d` from the aircraft's centre plane.
    fn span_at(&self, d: f32) -> f32 {
        (d - self.root.z.abs()) / (self.tip.z.abs() - self.root.z.abs())
    }

    /// Returns this foil mirrored to the other side of the aircraft.
    fn mirrored(self) -> Self {
        let flip = Vec3::new(1.0, 1.0, -1.0);
        Self {
            root: self.root * flip,
            tip: self.tip * flip,
            normal: self.normal * flip,
            ..self
        }
    }

    /// Adds the foil, capped at both ends, over `grid`.
    fn add(&self, m: &mut MeshBuilder, grid: Grid, material: u32) {
        grid.add(m, material, |u, v| self.point(u, v));
    }
}

/// Returns the fuselage's axis height and radius at `x`: a cylinder with an ellipsoidal nose
/// and a tail cone swept up so that its top stays nearly level.
fn section(x: f32) -> (f32, f32) {
    let t = (x + HALF_LENGTH) / (2.0 * HALF_LENGTH);
    if t > 0.88 {
        let s = (t - 0.88) / 0.12;
        // The nose ends in a small ring rather than a point, so its cap fan is not degenerate.
        (
            AXIS_Y - 0.3 * RADIUS * s * s,
            RADIUS * (1.0 - s * s).max(0.0025).sqrt(),
        )
    } else if t < 0.25 {
        let r = RADIUS * (1.0 - 0.78 * (1.0 - t / 0.25));
        (AXIS_Y + 0.85 * (RADIUS - r), r)
    } else {
        (AXIS_Y, RADIUS)
    }
}

/// Returns the fuselage's point at parameters `(u, v)`: `u` the angle around from the
/// starboard side (+z) over the top, `v` from tail to nose.
fn fuselage(u: f32, v: f32) -> Vec3 {
    let x = HALF_LENGTH * (2.0 * v - 1.0);
    let (y, r) = section(x);
    let (sin, cos) = (TAU * u).sin_cos();
    Vec3::new(x, y + r * sin, r * cos)
}

/// The skin's tessellations, which the rivets follow.
struct Skin {
    fuselage: Grid,
    wing: Grid,
    wings: [Foil; 2],
}

/// Adds the coarse frame within `budget`: ground, fuselage, wings, stabilisers, fin and cabin
/// floor.
fn skin(m: &mut MeshBuilder, materials: &Materials, budget: usize) -> Skin {
    let percent = |share: usize| budget * share / 100;
    // Tiles keep each ground triangle's bounds local for the block subdivision.
    let side = 2.0 * GROUND;
    panel(
        m,
        materials.ground,
        Vec3::new(-GROUND, 0.0, -GROUND),
        Vec3::X * side,
        Vec3::Z * side,
        tile_for(side * side, percent(10)),
    );

    let fuselage_grid = Grid::fit(Topology::CappedTube, percent(40), 0.5);
    fuselage_grid.add(m, materials.skin, fuselage);
    let floor_width = 2.0 * (RADIUS * RADIUS - (FLOOR_Y - AXIS_Y).powi(2)).sqrt();
    let floor_corner = Vec3::new(CABIN.0, FLOOR_Y, -0.5 * floor_width);
    let floor_length = CABIN.1 - CABIN.0;
    panel(
        m,
        materials.floor,
        floor_corner,
        Vec3::X * floor_length,
        Vec3::Z * floor_width,
        tile_for(floor_length * floor_width, percent(2)),
    );

    let wing = Foil {
        root: Vec3::new(8.0, AXIS_Y - 0.55 * RADIUS, 0.5),
        tip: Vec3::new(-11.0, AXIS_Y - 0.55 * RADIUS + 3.0, 30.0),
        root_chord: 13.0,
        tip_chord: 2.6,
        thickness: 0.13,
        normal: Vec3::Y,
    };
    let stabiliser = Foil {
        root: Vec3::new(-21.5, AXIS_Y + 0.3, 0.3),
        tip: Vec3::new(-27.5, AXIS_Y + 1.5, 10.5),
        root_chord: 6.5,
        tip_chord: 2.3,
        thickness: 0.1,
        normal: Vec3::Y,
    };
    let fin = Foil {
        root: Vec3::new(-19.0, AXIS_Y + 1.5, 0.0),
        tip: Vec3::new(-27.0, 17.5, 0.0),
        root_chord: 9.5,
        tip_chord: 3.5,
        thickness: 0.11,
        normal: Vec3::Z,
    };
    let wing_grid = Grid::fit(Topology::CappedTube, percent(15), 0.5);
    let stabiliser_grid = Grid::fit(Topology::CappedTube, percent(5), 1.0);
    for (foil, grid) in [(wing, wing_grid), (stabiliser, stabiliser_grid)] {
        foil.add(m, grid, materials.skin);
        foil.mirrored().add(m, grid, materials.skin);
    }
    fin.add(
        m,
        Grid::fit(Topology::CappedTube, percent(6), 1.2),
        materials.skin,
    );
    Skin {
        fuselage: fuselage_grid,
        wing: wing_grid,
        wings: [wing, wing.mirrored()],
    }
}

/// Adds an engine under `wing` within `budget`: a nacelle, a spinner, fan blades (their count
/// drawn from `rng`), an exhaust plug and a pylon up to the wing.
fn engine(m: &mut MeshBuilder, materials: &Materials, wing: &Foil, budget: usize, rng: &mut Rng) {
    const LENGTH: f32 = 7.0;
    const HUB: f32 = 0.5;
    const TIP: f32 = 1.47;
    const CHORD: f32 = 0.5;
    let percent = |share: usize| budget * share / 100;
    let leading_edge = wing.point(0.5, wing.span_at(ENGINE_SPAN));
    let front = leading_edge + Vec3::new(3.2, -2.3, 0.0);
    let axis = Vec3::NEG_X;
    let around = |angle: f32| Vec3::new(0.0, angle.cos(), angle.sin());

    // The nacelle revolves a closed lip-shaped meridian around the axis: outer and inner skin.
    Grid::fit(Topology::Torus, percent(15), 0.7).add(m, materials.nacelle, |u, v| {
        let (sin, cos) = (TAU * v).sin_cos();
        let a = 0.5 * LENGTH * (1.0 - cos);
        let radius = 1.7 - 0.45 * a / LENGTH + 0.16 * sin;
        front + axis * a + around(TAU * u) * radius
    });
    let fan = front + axis * 1.0;
    CubeSphere::fit(percent(8)).add_ellipsoid(m, materials.nacelle, fan, axis, 0.8, 0.55);
    CubeSphere::fit(percent(5)).add_ellipsoid(
        m,
        materials.nacelle,
        front + axis * LENGTH,
        axis,
        1.3,
        0.7,
    );

    let blades = rng.int(18, 24);
    let blade = Grid::fit(Topology::Sheet, percent(67) / blades, 0.5);
    for k in 0..blades {
        let base = TAU * k as f32 / blades as f32;
        blade.add(m, materials.fan, |u, v| {
            let r = HUB + (TIP - HUB) * v;
            let c = (u - 0.5) * CHORD;
            // Pitch falls from hub to tip: the blade twists; a small camber bows it.
            let pitch = 1.0 - 0.5 * v;
            let along = c * pitch.sin() + 0.04 * (1.0 - (2.0 * u - 1.0).powi(2));
            fan + axis * along + around(base + c * pitch.cos() / r) * r
        });
    }

    let pylon = Foil {
        root: front + axis * 1.2 + Vec3::Y * 1.55,
        tip: leading_edge + Vec3::new(0.5, -0.1, 0.0),
        root_chord: 6.0,
        tip_chord: 6.5,
        thickness: 0.1,
        normal: Vec3::Z,
    };
    pylon.add(
        m,
        Grid::fit(Topology::CappedTube, percent(4), 1.0),
        materials.nacelle,
    );
}

/// Adds the landing gear within `budget`: a nose gear with two wheels and two main bogies of
/// three axles with two wheels each, with struts, beams and braces.
fn landing_gear(m: &mut MeshBuilder, materials: &Materials, budget: usize) {
    const MAJOR: f32 = 0.42;
    const MINOR: f32 = 0.22;
    // The axle sits a little lower than the tyre's radius: the tyre rests on the ground.
    const AXLE_Y: f32 = MAJOR + MINOR - 0.02;
    let mut wheels = Vec::new();
    let mut struts: Vec<(Vec3, Vec3, f32)> = Vec::new();
    let nose = Vec3::new(23.0, AXLE_Y, 0.0);
    wheels.extend([nose - Vec3::Z * 0.45, nose + Vec3::Z * 0.45]);
    struts.push((nose - Vec3::Z * 0.6, nose + Vec3::Z * 0.6, 0.08));
    struts.push((nose, nose.with_y(3.0), 0.14));
    for side in [-1.0, 1.0] {
        let bogie = Vec3::new(1.5, AXLE_Y, 5.5 * side);
        for k in [-1.0, 0.0, 1.0] {
            let axle = bogie + Vec3::X * (1.45 * k);
            wheels.extend([axle - Vec3::Z * 0.72, axle + Vec3::Z * 0.72]);
            struts.push((axle - Vec3::Z * 0.95, axle + Vec3::Z * 0.95, 0.09));
        }
        let beam = bogie + Vec3::Y * 0.15;
        struts.push((beam - Vec3::X * 1.75, beam + Vec3::X * 1.75, 0.14));
        struts.push((beam, beam.with_y(4.2), 0.2));
        struts.push((beam.with_y(2.4), Vec3::new(1.8, 3.8, 2.6 * side), 0.09));
    }
    let percent = |share: usize| budget * share / 100;
    let tire = Grid::fit(Topology::Torus, percent(60) / wheels.len(), 3.0);
    let hub = Grid::fit(Topology::CappedTube, percent(15) / wheels.len(), 1.0);
    for &w in &wheels {
        tire.add(m, materials.tire, |u, v| {
            let (su, cu) = (TAU * u).sin_cos();
            let (sv, cv) = (TAU * v).sin_cos();
            w + Vec3::new(cu, su, 0.0) * (MAJOR + MINOR * cv) + Vec3::Z * (MINOR * sv)
        });
        cylinder(
            m,
            hub,
            materials.gear,
            w - Vec3::Z * 0.16,
            w + Vec3::Z * 0.16,
            MAJOR - 0.3 * MINOR,
        );
    }
    let strut = Grid::fit(Topology::CappedTube, percent(25) / struts.len(), 0.3);
    for (a, b, radius) in struts {
        cylinder(m, strut, materials.gear, a, b, radius);
    }
}

/// A cabin class: seat pitch and width and the seats per group between aisles.
struct SeatClass {
    pitch: f32,
    width: f32,
    groups: &'static [usize],
}

/// Adds rows of seats along the cabin within `budget`: first, business and economy classes
/// whose row counts, and the place of a galley, come from `rng`.
fn seats(m: &mut MeshBuilder, materials: &Materials, budget: usize, rng: &mut Rng) {
    const AISLE: f32 = 0.5;
    const FIRST: SeatClass = SeatClass {
        pitch: 2.0,
        width: 0.85,
        groups: &[1, 2, 1],
    };
    const BUSINESS: SeatClass = SeatClass {
        pitch: 1.45,
        width: 0.6,
        groups: &[2, 3, 2],
    };
    const ECONOMY: SeatClass = SeatClass {
        pitch: 0.82,
        width: 0.46,
        groups: &[3, 3, 3],
    };
    let galley = rng.range(CABIN.0 + 5.0, CABIN.1 - 18.0);
    let mut galley_passed = false;
    let mut seats = Vec::new();
    let mut x = CABIN.1;
    for (class, rows) in [
        (FIRST, rng.int(2, 4)),
        (BUSINESS, rng.int(4, 8)),
        (ECONOMY, usize::MAX),
    ] {
        for _ in 0..rows {
            x -= class.pitch;
            if !galley_passed && x < galley {
                x -= 2.5;
                galley_passed = true;
            }
            if x < CABIN.0 + 0.5 {
                break;
            }
            let total: f32 = class.groups.iter().sum::<usize>() as f32 * class.width
                + AISLE * (class.groups.len() - 1) as f32;
            let mut z = -0.5 * total;
            for &group in class.groups {
                for k in 0..group {
                    seats.push((
                        Vec3::new(x, FLOOR_Y, z + (k as f32 + 0.5) * class.width),
                        class.width,
                    ));
                }
                z += group as f32 * class.width + AISLE;
            }
        }
        // A bulkhead gap separates the classes.
        x -= 0.6;
    }
    let (seats, each) = share(seats, budget, 2 * CubeSphere::fit(0).triangles());
    let sphere = CubeSphere::fit(each / 2);
    for (base, width) in seats {
        let half_width = 0.42 * width;
        sphere.add_rounded_box(
            m,
            materials.seat,
            base + Vec3::new(0.0, 0.42, 0.0),
            Vec3::new(0.25, 0.07, half_width),
        );
        sphere.add_rounded_box(
            m,
            materials.seat,
            base + Vec3::new(-0.28, 0.78, 0.0),
            Vec3::new(0.06, 0.34, half_width),
        );
    }
}

/// A pipe: a planar cubic Bézier centre line, the unit normal of its plane, and a radius.
struct Pipe {
    points: [Vec3; 4],
    normal: Vec3,
    radius: f32,
}

impl Pipe {
    /// Returns the point of the pipe's surface at angle parameter `u` and length parameter `v`.
    fn point(&self, u: f32, v: f32) -> Vec3 {
        let [p0, p1, p2, p3] = self.points;
        let w = 1.0 - v;
        let centre =
            p0 * (w * w * w) + p1 * (3.0 * w * w * v) + p2 * (3.0 * w * v * v) + p3 * (v * v * v);
        let tangent =
            (p1 - p0) * (3.0 * w * w) + (p2 - p1) * (6.0 * w * v) + (p3 - p2) * (3.0 * v * v);
        // The plane's normal is perpendicular to every tangent, so the frame never degenerates.
        let binormal = tangent.cross(self.normal).normalize();
        let (sin, cos) = (TAU * u).sin_cos();
        centre + (self.normal * cos + binormal * sin) * self.radius
    }
}

/// Adds bundles of pipes within `budget` that run from the fuselage's belly out into the wing
/// roots, their number, paths and sizes drawn from `rng`.
fn pipes(m: &mut MeshBuilder, materials: &Materials, budget: usize, rng: &mut Rng) {
    let mut pipes = Vec::new();
    for bundle in 0..rng.int(6, 10) {
        let side = if bundle % 2 == 0 { 1.0 } else { -1.0 };
        let start = Vec3::new(rng.range(-4.0, 7.0), rng.range(2.8, 3.3), 0.3 * side);
        let end = Vec3::new(
            start.x + rng.range(-1.5, 1.5),
            rng.range(3.4, 3.8),
            rng.range(3.5, 6.0) * side,
        );
        let sag = rng.range(-0.5, 0.3);
        let chord = end - start;
        let points = [
            start,
            start + chord / 3.0 + Vec3::Y * sag,
            start + chord * (2.0 / 3.0) + Vec3::Y * (0.5 * sag),
            end,
        ];
        let normal = chord.cross(Vec3::Y).normalize();
        let radius = rng.range(0.015, 0.04);
        let (columns, rows) = (rng.int(3, 6), rng.int(1, 3));
        for c in 0..columns {
            for r in 0..rows {
                // Shifting within the bundle keeps each pipe's plane parallel to the bundle's.
                let offset = normal * ((c as f32 - 0.5 * (columns - 1) as f32) * 2.5 * radius)
                    + Vec3::Y * (r as f32 * 2.5 * radius);
                pipes.push(Pipe {
                    points: points.map(|p| p + offset),
                    normal,
                    radius,
                });
            }
        }
    }
    let (pipes, each) = share(pipes, budget, Grid::fit(Topology::Tube, 0, 1.0).triangles());
    let grid = Grid::fit(Topology::Tube, each, 0.04);
    for pipe in &pipes {
        grid.add(m, materials.pipe, |u, v| pipe.point(u, v));
    }
}

/// A line of rivets on the skin.
enum Seam {
    /// Around the fuselage at `x`, over the angles from `from` to `to` (0 at +z, up first).
    Frame { x: f32, from: f32, to: f32 },
    /// Along the fuselage at `angle`, from `x0` to `x1`.
    Stringer { angle: f32, x0: f32, x1: f32 },
    /// Along a wing's upper surface at a chord fraction.
    Spar { wing: usize, chord: f32 },
}

impl Seam {
    /// Returns the point on the skin's facets at fraction `t` along the seam, and the
    /// direction out of the skin there.
    fn at(&self, skin: &Skin, t: f32) -> (Vec3, Vec3) {
        let along_fuselage = |angle: f32, x: f32| {
            let (u, v) = (angle / TAU, (x / HALF_LENGTH + 1.0) * 0.5);
            (
                skin.fuselage.on_facets(u, v, fuselage),
                Vec3::new(0.0, angle.sin(), angle.cos()),
            )
        };
        match *self {
            Seam::Frame { x, from, to } => along_fuselage(from + (to - from) * t, x),
            Seam::Stringer { angle, x0, x1 } => along_fuselage(angle, x0 + (x1 - x0) * t),
            Seam::Spar { wing, chord } => {
                let foil = &skin.wings[wing];
                // The upper surface's section parameter where the chord fraction is `chord`.
                let u = (2.0 * chord - 1.0).acos() / TAU;
                let v = 0.03 + 0.92 * t;
                (skin.wing.on_facets(u, v, |u, v| foil.point(u, v)), Vec3::Y)
            }
        }
    }

    /// Returns the seam's length, from a polyline through it.
    fn length(&self, skin: &Skin) -> f32 {
        let points: Vec<Vec3> = (0..=32).map(|i| self.at(skin, i as f32 / 32.0).0).collect();
        points.windows(2).map(|w| w[0].distance(w[1])).sum()
    }
}

/// Adds rivets along seams of the fuselage and the wings' upper surfaces, as many as fit
/// `budget`; the seams' places come from `rng`.
fn rivets(m: &mut MeshBuilder, materials: &Materials, skin: &Skin, budget: usize, rng: &mut Rng) {
    let mut seams = Vec::new();
    for _ in 0..rng.int(10, 18) {
        seams.push(Seam::Frame {
            x: rng.range(CABIN.0, CABIN.1),
            from: -0.35,
            to: PI + 0.35,
        });
    }
    for _ in 0..rng.int(2, 5) {
        seams.push(Seam::Stringer {
            angle: rng.range(0.2, PI - 0.2),
            x0: CABIN.0,
            x1: CABIN.1,
        });
    }
    for wing in 0..2 {
        for _ in 0..rng.int(2, 4) {
            seams.push(Seam::Spar {
                wing,
                chord: rng.range(0.15, 0.75),
            });
        }
    }
    // Rivets get finer, not only more numerous, as the budget grows: their count grows as
    // the budget's square root.
    let sphere =
        CubeSphere::fit((budget / (20.0 * (budget as f32).sqrt()).max(1.0) as usize).max(12));
    let count = budget / sphere.triangles();
    let lengths: Vec<f32> = seams.iter().map(|s| s.length(skin)).collect();
    let total: f32 = lengths.iter().sum();
    let radius = (0.35 * total / count.max(1) as f32).min(0.015);
    // Rounding the running total gives each seam its share and all of them `count` exactly.
    let mut covered = 0.0;
    let mut placed = 0;
    for (seam, length) in seams.iter().zip(&lengths) {
        covered += length;
        let upto = ((covered / total * count as f32).round() as usize).min(count);
        let n = upto - placed;
        placed = upto;
        for i in 0..n {
            let (centre, normal) = seam.at(skin, (i as f32 + 0.5) / n as f32);
            sphere.add_ellipsoid(m, materials.rivet, centre, normal, 0.4 * radius, radius);
        }
    }
}

/// Returns the sky and a high sun from the front and the starboard side (+z).
fn environment() -> Environment {
    Environment {
        sky: Vec3::new(0.35, 0.45, 0.65),
        sun: Some(Sun {
            direction: Vec3::new(0.35, 0.8, 0.45).normalize(),
            irradiance: Vec3::new(2.4, 2.3, 2.1),
        }),
    }
}

/// Returns a 3/4 view from the front, starboard side (+z) and above that shows the whole
/// aircraft, its sunlit side toward the camera.
fn camera() -> Camera {
    Camera {
        eye: Vec3::new(55.0, 31.0, 52.0),
        look_at: Vec3::new(-1.0, 5.0, 0.0),
        up: Vec3::Y,
        vfov_deg: 50.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::procedural::tests::{assert_scales_and_repeats, assert_well_formed};

    #[test]
    fn scales_to_the_target_and_repeats_for_a_seed() {
        assert_scales_and_repeats(aircraft);
    }

    #[test]
    fn is_an_elongated_airliner_above_the_ground_with_dense_small_parts() {
        let scene = aircraft(&ProceduralParams {
            triangles: 50_000,
            seed: 3,
        });
        assert_well_formed(&scene);
        assert!(scene.environment.sky.max_element() > 0.0 && scene.environment.sun.is_some());
        let skin = scene
            .materials
            .iter()
            .position(|mat| mat.name == "skin")
            .unwrap() as u32;
        let ground = scene
            .materials
            .iter()
            .position(|mat| mat.name == "tarmac")
            .unwrap() as u32;
        let mut lo = Vec3::splat(f32::MAX);
        let mut hi = Vec3::splat(f32::MIN);
        let mut skin_triangles = 0;
        for (t, &id) in scene.triangles.iter().zip(&scene.material_ids) {
            if id == ground {
                assert!(t.v0.y == 0.0 && t.v1.y == 0.0 && t.v2.y == 0.0);
                continue;
            }
            skin_triangles += usize::from(id == skin);
            for v in [t.v0, t.v1, t.v2] {
                lo = lo.min(v.into());
                hi = hi.max(v.into());
            }
        }
        let size = hi - lo;
        assert!(
            lo.y > -0.05 && (55.0..70.0).contains(&size.x) && (50.0..70.0).contains(&size.z),
            "{lo} {hi}"
        );
        // The skin covers most of the area with few triangles.
        assert!(
            skin_triangles * 10 < scene.triangles.len(),
            "{skin_triangles} of {}",
            scene.triangles.len()
        );
    }
}
