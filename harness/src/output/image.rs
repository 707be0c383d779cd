//! Images: a tone-mapped sRGB PNG and a float PFM of the same radiance.

use std::path::Path;

use glam::Vec3;

use super::write_atomically;
use crate::error::HarnessError;

/// Encodes radiance as an 8-bit sRGB PNG after exposure and a filmic curve (Narkowicz's fit of ACES).
pub fn png_bytes(
    radiance: &[Vec3],
    width: u32,
    height: u32,
    exposure: f32,
) -> Result<Vec<u8>, String> {
    let pixels: Vec<u8> = radiance
        .iter()
        .flat_map(|&c| {
            let x = c * exposure;
            let mapped = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
            mapped
                .clamp(Vec3::ZERO, Vec3::ONE)
                .to_array()
                .map(|v| (srgb(v) * 255.0 + 0.5) as u8)
        })
        .collect();
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(&pixels, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| e.to_string())?;
    Ok(bytes)
}

use image::ImageEncoder;

/// Returns the sRGB encoding of a linear value in `[0, 1]`.
fn srgb(linear: f32) -> f32 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// Encodes radiance as a little-endian colour PFM (rows bottom to top, as the format has them).
pub fn pfm_bytes(radiance: &[Vec3], width: u32, height: u32) -> Vec<u8> {
    let mut bytes = format!("PF\n{width} {height}\n-1.0\n").into_bytes();
    for row in (0..height as usize).rev() {
        for c in &radiance[row * width as usize..(row + 1) * width as usize] {
            for v in c.to_array() {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    bytes
}

/// Writes the PNG at `png` and the PFM beside it (same name, `.pfm`).
pub fn write_images(
    png: &Path,
    radiance: &[Vec3],
    width: u32,
    height: u32,
    exposure: f32,
) -> Result<(), HarnessError> {
    let encoded =
        png_bytes(radiance, width, height, exposure).map_err(|message| HarnessError::Output {
            path: png.to_owned(),
            message,
        })?;
    write_atomically(png, &encoded)?;
    write_atomically(
        &png.with_extension("pfm"),
        &pfm_bytes(radiance, width, height),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pfm_has_its_header_and_three_floats_per_pixel() {
        let bytes = pfm_bytes(&[Vec3::ONE, Vec3::ZERO], 2, 1);
        assert!(bytes.starts_with(b"PF\n2 1\n-1.0\n"));
        assert_eq!(bytes.len(), b"PF\n2 1\n-1.0\n".len() + 2 * 3 * 4);
    }

    #[test]
    fn png_round_trips_through_the_decoder() {
        let bytes = png_bytes(&[Vec3::splat(0.5); 6], 3, 2, 1.0).unwrap();
        let decoded = image::load_from_memory(&bytes).unwrap();
        assert_eq!((decoded.width(), decoded.height()), (3, 2));
    }
}
