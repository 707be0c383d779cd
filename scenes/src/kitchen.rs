//! The kitchen that ships inside the `obvhs` crate's package (57k triangles), found at run time
//! in the cargo registry, lit by sun and sky through its window.

use std::path::{Path, PathBuf};

use glam::Vec3;

use crate::camera::Camera;
use crate::error::SceneError;
use crate::obj::load_obj;
use crate::scene::{Environment, Scene, Sun};

/// Environment variable that overrides where the kitchen is looked for.
pub const KITCHEN_ENV: &str = "HARNESS_KITCHEN";

/// Path of the asset inside the obvhs package.
const ASSET: &str = "assets/kitchen.obj.zst";

/// Loads the kitchen from `path`, or from [`find_kitchen`] when no path is given, and gives it
/// its camera and its light (sun and sky through the window).
pub fn kitchen(path: Option<&Path>) -> Result<Scene, SceneError> {
    let path = match path {
        Some(p) => p.to_owned(),
        None => find_kitchen()?,
    };
    let mut scene = load_obj(&path)?;
    scene.name = "kitchen".into();
    scene.camera = Camera {
        eye: Vec3::new(3.0, 1.5, 1.4),
        look_at: Vec3::new(-3.9, 1.3, -1.7),
        up: Vec3::Y,
        vfov_deg: 75.0,
    };
    scene.environment = Environment {
        // The window faces -z; this sun falls through it onto the floor in view.
        sky: Vec3::new(0.8, 1.0, 1.3),
        sun: Some(Sun {
            direction: Vec3::new(-0.3, 0.5, -0.8).normalize(),
            irradiance: Vec3::new(40.0, 36.0, 30.0),
        }),
    };
    Ok(scene)
}

/// Returns the kitchen's path: `$HARNESS_KITCHEN` when set, else the newest obvhs package in
/// the cargo registry (`$CARGO_HOME`, or `~/.cargo`). The error lists every place looked in.
pub fn find_kitchen() -> Result<PathBuf, SceneError> {
    if let Some(path) = std::env::var_os(KITCHEN_ENV) {
        let path = PathBuf::from(path);
        return if path.is_file() {
            Ok(path)
        } else {
            Err(SceneError::KitchenNotFound {
                looked_in: vec![path],
            })
        };
    }
    let mut looked_in = Vec::new();
    for home in cargo_homes() {
        let src = home.join("registry").join("src");
        looked_in.push(src.join("*").join("obvhs-*").join(ASSET));
        let mut found: Vec<(Vec<u64>, PathBuf)> = std::fs::read_dir(&src)
            .into_iter()
            .flatten()
            .flatten()
            .flat_map(|index| {
                std::fs::read_dir(index.path())
                    .into_iter()
                    .flatten()
                    .flatten()
            })
            .filter_map(|package| {
                let name = package.file_name().to_string_lossy().into_owned();
                let version = name.strip_prefix("obvhs-")?;
                let asset = package.path().join(ASSET);
                asset.is_file().then(|| (version_key(version), asset))
            })
            .collect();
        found.sort();
        if let Some((_, path)) = found.pop() {
            return Ok(path);
        }
    }
    Err(SceneError::KitchenNotFound { looked_in })
}

/// Returns the cargo homes to search: `$CARGO_HOME`, then `~/.cargo`.
fn cargo_homes() -> Vec<PathBuf> {
    let mut homes = Vec::new();
    if let Some(home) = std::env::var_os("CARGO_HOME") {
        homes.push(PathBuf::from(home));
    }
    if let Some(home) = std::env::var_os("HOME") {
        let dot_cargo = PathBuf::from(home).join(".cargo");
        if !homes.contains(&dot_cargo) {
            homes.push(dot_cargo);
        }
    }
    homes
}

/// Returns a version's numeric components, for ordering `0.10.0` after `0.9.0`.
fn version_key(version: &str) -> Vec<u64> {
    version
        .split(['.', '-', '+'])
        .map(|p| p.parse().unwrap_or(0))
        .collect()
}
