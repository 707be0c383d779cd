//! The path tracer: diffuse surfaces, emissive triangles, sky and sun, next-event estimation
//! with one shadow ray per bounce, Russian roulette and a depth limit, with counter-based
//! random numbers and fixed-point accumulation, so every order of work renders the same bits.
//!
//! It runs two ways: [`reference::render_in_core`], path by path against one BVH over the
//! whole scene, and as jobs on SceneData blocks ([`jobs`]), which the engine schedules on
//! devices; `harness render --blocks` is the engine on one CPU device.

pub mod film;
pub mod jobs;
pub mod limits;
pub mod reference;
pub mod rng;
pub mod sampling;
pub mod shading;
pub mod stats;
pub mod work_items;
pub mod workload;
