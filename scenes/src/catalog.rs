//! The scenes the command line can name, and how to build each.

use std::path::{Path, PathBuf};

use crate::cornell::cornell;
use crate::error::SceneError;
use crate::kitchen::kitchen;
use crate::obj::load_obj;
use crate::procedural::{ProceduralParams, aircraft, atrium};
use crate::scene::Scene;
use crate::scene_file::load_scene_file;

/// The named scenes with a one-line description each.
pub const SCENES: [(&str, &str); 4] = [
    ("cornell", "the Cornell box, built in code (36 triangles)"),
    (
        "kitchen",
        "the 57k-triangle kitchen from the obvhs package, lit by sun and sky through its window",
    ),
    (
        "aircraft",
        "procedural aircraft: elongated, very non-uniform density, many small dense parts (--triangles)",
    ),
    (
        "atrium",
        "procedural hall with columns and dense sculptures, lit through a skylight (--triangles)",
    ),
];

/// Options that some scenes take.
#[derive(Clone, Debug, Default)]
pub struct SceneOptions {
    /// Triangle count for the procedural scenes (their default when `None`).
    pub triangles: Option<usize>,
    /// Layout seed for the procedural scenes.
    pub scene_seed: u64,
    /// Where the kitchen is, overriding the search of the cargo registry.
    pub kitchen: Option<PathBuf>,
}

/// Builds the scene that `name` names: one of [`SCENES`], or a path to a `.obj`, `.obj.zst`
/// or `.toml` scene file.
pub fn load_scene(name: &str, options: &SceneOptions) -> Result<Scene, SceneError> {
    let procedural = || -> Result<ProceduralParams, SceneError> {
        let mut params = ProceduralParams {
            seed: options.scene_seed,
            ..Default::default()
        };
        if let Some(triangles) = options.triangles {
            if triangles < 1_000 {
                return Err(SceneError::Parameter {
                    name: "triangles".into(),
                    message: format!("{triangles} is below the smallest procedural scene (1000)"),
                });
            }
            params.triangles = triangles;
        }
        Ok(params)
    };
    let scene = match name {
        "cornell" => cornell(),
        "kitchen" => kitchen(options.kitchen.as_deref())?,
        "aircraft" => aircraft(&procedural()?),
        "atrium" => atrium(&procedural()?),
        path if is_scene_path(path) => {
            let path = Path::new(path);
            if path.extension().is_some_and(|e| e == "toml") {
                load_scene_file(path)?
            } else {
                load_obj(path)?
            }
        }
        _ => {
            return Err(SceneError::UnknownScene {
                name: name.into(),
                known: SCENES
                    .iter()
                    .map(|(n, _)| *n)
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
    };
    scene.validate()?;
    Ok(scene)
}

/// Returns true when the name looks like a scene file rather than a scene name.
fn is_scene_path(name: &str) -> bool {
    name.ends_with(".obj") || name.ends_with(".obj.zst") || name.ends_with(".toml")
}
