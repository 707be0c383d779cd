//! Wavefront OBJ (plain or zstd-compressed `.obj.zst`) with its MTL materials, through `tobj`.
//!
//! Only `Kd` (diffuse albedo) and `Ke` (emission) are read from materials; every other term is
//! ignored by design. Faces without a material get a grey diffuse default. Before `tobj` parses
//! the text of an OBJ or an MTL, our own check (`validate`) reads it line by line, so that a
//! malformed file is reported with the line at fault.

mod validate;

use std::io::{BufReader, Cursor, Read};
use std::path::{Path, PathBuf};

use glam::{Vec3, Vec3A};
use obvhs::triangle::Triangle;

use crate::camera::Camera;
use crate::error::SceneError;
use crate::scene::{Environment, Material, Scene};

/// Albedo of faces that name no material.
const DEFAULT_ALBEDO: f32 = 0.7;

/// Loads an OBJ file (`.obj` or `.obj.zst`) and the MTL files it names. The scene gets a
/// camera that frames its bounds and a black environment; scene files and named scenes
/// replace them.
pub fn load_obj(path: &Path) -> Result<Scene, SceneError> {
    let text = read_maybe_compressed(path)?;
    validate::validate_obj(path, &text)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mtl_error = std::cell::RefCell::new(None::<SceneError>);
    let loaded = tobj::load_obj_buf(&mut Cursor::new(&text), &options, |mtl| {
        let mtl_path = dir.join(mtl);
        let fail = |error: SceneError| {
            *mtl_error.borrow_mut() = Some(error);
            Err(tobj::LoadError::OpenFileFailed)
        };
        let bytes = match std::fs::read(&mtl_path) {
            Ok(bytes) => bytes,
            Err(source) => {
                return fail(SceneError::Io {
                    path: mtl_path.clone(),
                    source,
                });
            }
        };
        // tobj panics on a colour of fewer than three numbers: checked first, by line.
        if let Err(error) = validate::validate_mtl(&mtl_path, &bytes) {
            return fail(error);
        }
        tobj::load_mtl_buf(&mut Cursor::new(&bytes)).inspect_err(|e| {
            *mtl_error.borrow_mut() = Some(SceneError::Malformed {
                path: mtl_path.clone(),
                message: e.to_string(),
            });
        })
    });
    if let Some(error) = mtl_error.into_inner() {
        return Err(error);
    }
    let (models, materials) = loaded.map_err(|e| SceneError::Malformed {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    let materials = materials.map_err(|e| SceneError::Malformed {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    build_scene(path, &models, &materials)
}

/// Reads a file whole, decompressing it when its name ends in `.zst`.
fn read_maybe_compressed(path: &Path) -> Result<Vec<u8>, SceneError> {
    let io = |source| SceneError::Io {
        path: path.to_owned(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    if path.extension().is_some_and(|e| e == "zst") {
        let mut decoder =
            ruzstd::decoding::StreamingDecoder::new(BufReader::new(file)).map_err(|e| {
                SceneError::Malformed {
                    path: path.to_owned(),
                    message: format!("zstd: {e}"),
                }
            })?;
        decoder
            .read_to_end(&mut bytes)
            .map_err(|e| SceneError::Malformed {
                path: path.to_owned(),
                message: format!("zstd: {e}"),
            })?;
    } else {
        BufReader::new(file).read_to_end(&mut bytes).map_err(io)?;
    }
    Ok(bytes)
}

/// Turns tobj's models and materials into a scene.
fn build_scene(
    path: &Path,
    models: &[tobj::Model],
    obj_materials: &[tobj::Material],
) -> Result<Scene, SceneError> {
    let mut materials: Vec<Material> = obj_materials
        .iter()
        .map(|m| Material {
            name: m.name.clone(),
            albedo: Vec3::from(m.diffuse.unwrap_or([DEFAULT_ALBEDO; 3]))
                .clamp(Vec3::ZERO, Vec3::ONE),
            emission: Vec3::from(m.emissive.unwrap_or([0.0; 3])).max(Vec3::ZERO),
        })
        .collect();
    let default_material = materials.len() as u32;
    let mut default_used = false;
    let mut triangles = Vec::new();
    let mut material_ids = Vec::new();
    for model in models {
        let mesh = &model.mesh;
        let vertex = |i: u32| {
            let i = i as usize * 3;
            Vec3A::new(
                mesh.positions[i],
                mesh.positions[i + 1],
                mesh.positions[i + 2],
            )
        };
        let material = match mesh.material_id {
            Some(id) if id < obj_materials.len() => id as u32,
            _ => {
                default_used = true;
                default_material
            }
        };
        for face in mesh.indices.chunks_exact(3) {
            triangles.push(Triangle {
                v0: vertex(face[0]),
                v1: vertex(face[1]),
                v2: vertex(face[2]),
            });
            material_ids.push(material);
        }
    }
    if default_used {
        materials.push(Material::diffuse("default", Vec3::splat(DEFAULT_ALBEDO)));
    }
    let source = path.display().to_string();
    if triangles.is_empty() {
        return Err(SceneError::NoTriangles { scene: source });
    }
    let mut scene = Scene {
        name: scene_name(path),
        triangles,
        material_ids,
        materials,
        environment: Environment::black(),
        camera: Camera::framing(&obvhs::aabb::Aabb::empty()),
    };
    scene.frame_camera();
    scene.validate()?;
    Ok(scene)
}

/// Returns the file name without `.obj` / `.obj.zst`.
fn scene_name(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    name.trim_end_matches(".zst")
        .trim_end_matches(".obj")
        .to_owned()
}

/// Returns `path` made absolute against `base` when it is relative.
pub(crate) fn resolve(base: &Path, path: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_owned()
    } else {
        base.join(path)
    }
}
