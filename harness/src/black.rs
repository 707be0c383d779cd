//! A frame that comes out black says so: an all-zero image, or one that traced no shadow
//! ray (no path met a lit surface), gets a warning naming the likely cause and how to set a
//! camera, so that a same-image check on it is not mistaken for a meaningful one.

use glam::Vec3;
use scenes::{LightSet, Scene};

/// Returns the warning for a frame of `scene` whose image is `radiance` and that traced
/// `shadow_rays`, or `None` when it is neither black nor without shadow rays.
pub fn warning(scene: &Scene, radiance: &[Vec3], shadow_rays: u64) -> Option<String> {
    let black = radiance.iter().all(|p| *p == Vec3::ZERO);
    if !black && shadow_rays > 0 {
        return None;
    }
    let what = match (black, shadow_rays) {
        (true, 0) => "the image is black and no shadow ray was traced",
        (true, _) => "the image is black",
        _ => "no shadow ray was traced",
    };
    Some(format!(
        "warning: {what}, so every same-image check on it is vacuous. {}",
        cause(scene)
    ))
}

/// Returns the likely cause of a black frame of `scene`, and what to do.
fn cause(scene: &Scene) -> String {
    let env = &scene.environment;
    if LightSet::new(scene).is_empty() && env.sky == Vec3::ZERO && env.sun.is_none() {
        return "The scene has no light: no emissive material, no sky and no sun. Give it \
                some in a scene file (`[[emission]]` for a material, `[environment]` for a \
                sky and a sun)."
            .into();
    }
    let bounds = scene.bounds();
    let eye = scene.camera.eye;
    let inside = eye.cmpge(Vec3::from(bounds.min)).all() && eye.cmple(Vec3::from(bounds.max)).all();
    let place = if inside {
        format!("The camera at {eye} sees no lit surface")
    } else {
        format!(
            "The camera at {eye} is outside the scene's bounds ({} to {}): a closed scene \
             (walls all around) shows it only its outside, and its lights are within",
            Vec3::from(bounds.min),
            Vec3::from(bounds.max)
        )
    };
    format!(
        "{place}. Set a camera in a scene file beside the OBJ: `obj = \"model.obj\"` and \
         `[camera]` with `eye`, `look_at` and `vfov_deg`, then pass the .toml as --scene."
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use scenes::catalog::{SceneOptions, load_scene};

    #[test]
    fn a_lit_frame_says_nothing_and_a_black_one_names_its_cause() {
        let mut scene = load_scene("cornell", &SceneOptions::default()).unwrap();
        assert_eq!(warning(&scene, &[Vec3::ONE], 10), None);
        let outside = warning(&scene, &[Vec3::ZERO; 4], 0).unwrap();
        assert!(outside.contains("no shadow ray"), "{outside}");
        scene.camera.eye = Vec3::splat(1e4);
        let outside = warning(&scene, &[Vec3::ZERO; 4], 0).unwrap();
        assert!(outside.contains("outside the scene's bounds"), "{outside}");
        assert!(outside.contains("[camera]"), "{outside}");
        for m in &mut scene.materials {
            m.emission = Vec3::ZERO;
        }
        scene.environment = scenes::Environment::black();
        let unlit = warning(&scene, &[Vec3::ZERO; 4], 0).unwrap();
        assert!(unlit.contains("no light"), "{unlit}");
    }
}
