//! Scene files: a TOML file that names an OBJ and sets its camera, sky, sun and emission.
//!
//! ```toml
//! obj = "model.obj.zst"           # relative to this file
//!
//! [camera]                        # optional: without it the camera frames the bounds
//! eye = [3.0, 1.5, 1.4]
//! look_at = [0.0, 1.0, 0.0]
//! up = [0.0, 1.0, 0.0]            # optional, +y
//! vfov_deg = 60.0                 # optional, 45
//!
//! [environment]                   # optional: black sky and no sun
//! sky = [0.8, 0.9, 1.2]
//! sun = { direction = [0.3, 1.0, 0.2], irradiance = [8.0, 8.0, 7.0] }
//!
//! [[emission]]                    # optional, repeatable: makes a material emit
//! material = "Lamp"
//! radiance = [10.0, 10.0, 8.0]
//! ```

use std::path::Path;

use glam::Vec3;
use serde::Deserialize;

use crate::camera::Camera;
use crate::error::SceneError;
use crate::obj::{load_obj, resolve};
use crate::scene::{Environment, Scene, Sun};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    obj: String,
    camera: Option<CameraSection>,
    environment: Option<EnvironmentSection>,
    #[serde(default)]
    emission: Vec<EmissionSection>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraSection {
    eye: [f32; 3],
    look_at: [f32; 3],
    up: Option<[f32; 3]>,
    vfov_deg: Option<f32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvironmentSection {
    #[serde(default)]
    sky: [f32; 3],
    sun: Option<SunSection>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SunSection {
    direction: [f32; 3],
    irradiance: [f32; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EmissionSection {
    material: String,
    radiance: [f32; 3],
}

/// Loads a scene file and the OBJ it names.
pub fn load_scene_file(path: &Path) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        path: path.to_owned(),
        source,
    })?;
    let file: SceneFile = toml::from_str(&text).map_err(|e| toml_error(path, &text, &e))?;
    let field = |field: &str, message: String| SceneError::Field {
        path: path.to_owned(),
        field: field.into(),
        message,
    };
    let base = path.parent().unwrap_or(Path::new("."));
    let mut scene = load_obj(&resolve(base, Path::new(&file.obj)))?;
    scene.name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or(scene.name);

    if let Some(camera) = file.camera {
        let eye = finite_vec(camera.eye)
            .ok_or_else(|| field("camera.eye", "must be three finite numbers".into()))?;
        let look_at = finite_vec(camera.look_at)
            .ok_or_else(|| field("camera.look_at", "must be three finite numbers".into()))?;
        let up = finite_vec(camera.up.unwrap_or([0.0, 1.0, 0.0]))
            .filter(|u| u.length() > 0.0)
            .ok_or_else(|| field("camera.up", "must be a non-zero finite vector".into()))?;
        let vfov_deg = camera.vfov_deg.unwrap_or(45.0);
        if !(vfov_deg > 0.0 && vfov_deg < 180.0) {
            return Err(field(
                "camera.vfov_deg",
                format!("{vfov_deg} is not in (0, 180)"),
            ));
        }
        if (look_at - eye).length() == 0.0 || (look_at - eye).cross(up).length() == 0.0 {
            return Err(field(
                "camera.look_at",
                "must differ from eye and not lie along up".into(),
            ));
        }
        scene.camera = Camera {
            eye,
            look_at,
            up,
            vfov_deg,
        };
    }
    if let Some(environment) = file.environment {
        let sky = non_negative(environment.sky).ok_or_else(|| {
            field(
                "environment.sky",
                "must be three non-negative numbers".into(),
            )
        })?;
        let sun = match environment.sun {
            None => None,
            Some(sun) => Some(Sun {
                direction: finite_vec(sun.direction)
                    .filter(|d| d.length() > 0.0)
                    .ok_or_else(|| {
                        field(
                            "environment.sun.direction",
                            "must be a non-zero finite vector".into(),
                        )
                    })?
                    .normalize(),
                irradiance: non_negative(sun.irradiance).ok_or_else(|| {
                    field(
                        "environment.sun.irradiance",
                        "must be three non-negative numbers".into(),
                    )
                })?,
            }),
        };
        scene.environment = Environment { sky, sun };
    }
    for (i, emission) in file.emission.iter().enumerate() {
        let radiance = non_negative(emission.radiance).ok_or_else(|| {
            field(
                &format!("emission[{i}].radiance"),
                "must be three non-negative numbers".into(),
            )
        })?;
        let material = scene
            .materials
            .iter_mut()
            .find(|m| m.name == emission.material)
            .ok_or_else(|| {
                field(
                    &format!("emission[{i}].material"),
                    format!("no material named `{}` in the OBJ", emission.material),
                )
            })?;
        material.emission = radiance;
    }
    Ok(scene)
}

/// Returns the vector when every component is finite.
fn finite_vec(v: [f32; 3]) -> Option<Vec3> {
    let v = Vec3::from(v);
    v.is_finite().then_some(v)
}

/// Returns the vector when every component is finite and non-negative.
fn non_negative(v: [f32; 3]) -> Option<Vec3> {
    finite_vec(v).filter(|v| v.min_element() >= 0.0)
}

/// Turns a TOML error into one that names the line.
fn toml_error(path: &Path, text: &str, error: &toml::de::Error) -> SceneError {
    let message = error.message().to_owned();
    match error.span() {
        Some(span) => SceneError::Parse {
            path: path.to_owned(),
            line: text[..span.start.min(text.len())].matches('\n').count() + 1,
            message,
        },
        None => SceneError::Malformed {
            path: path.to_owned(),
            message,
        },
    }
}
