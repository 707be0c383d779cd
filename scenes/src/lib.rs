//! Scenes for the out-of-core ray batching harness.
//!
//! A [`Scene`] is a triangle soup with one material id per triangle, a material table
//! (diffuse albedo and emission only: every other material term is ignored by design), an
//! [`Environment`] (sky colour and an optional sun) and a [`Camera`]. Scenes come from code
//! ([`cornell`], [`procedural`]), from Wavefront OBJ files ([`obj`]), from the kitchen that
//! ships inside the `obvhs` package ([`kitchen`]) or from a scene file ([`scene_file`]); the
//! [`catalog`] maps the names the command line accepts to these sources.
//!
//! [`blocks`] subdivides a scene into SceneData blocks, each with its own BVH, and builds the
//! small replicated top level that orders the blocks along a ray.
#![warn(missing_docs)]

pub mod blocks;
pub mod camera;
pub mod catalog;
pub mod cornell;
pub mod cpu_features;
pub mod error;
pub mod kitchen;
pub mod light;
pub mod mesh;
pub mod obj;
pub mod procedural;
pub mod rng;
pub mod scene;
pub mod scene_file;

pub use blocks::{BlockId, BlockSet, SceneBlock, Subdivision};
pub use camera::Camera;
pub use error::SceneError;
pub use light::LightSet;
pub use scene::{Environment, Material, Scene, Sun};
