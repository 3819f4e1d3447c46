//! 8-bit sRGB PNG output.
//!
//! # Tone mapping
//!
//! `render` and `preview` write through a tone-mapping curve (`--tonemap`, default `neutral`;
//! src/output/tonemap.rs). Without one (`clamp`, and every `figures` image):
//! linear RGB is scaled by 2^exposure, then clamped to [0, 1] per channel and encoded with the
//! exact sRGB transfer function (IEC 61966-2-1: 12.92·v below 0.0031308, else
//! 1.055·v^(1/2.4) − 0.055), rounded to the nearest of 256 levels. The clamp is deliberate: values
//! inside [0, 1] stay exactly linear, so the PNG is a faithful picture of the estimate wherever it
//! is in range, and over-exposed highlights saturate per channel (which may shift their hue)
//! rather than being compressed by a curve that would change every mid-tone too. Negative values
//! (from signed estimators) clamp to black. Non-finite values are written as 0 and counted.

use super::{sanitize, warn_non_finite, write_atomically, OutputFormat, Tonemap};
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};
use std::path::Path;

/// The sRGB transfer function of a linear value, clamped to [0, 1] first (NaN gives 0).
pub fn linear_to_srgb(linear: f32) -> f32 {
    srgb_encode(linear) as f32
}

/// The 8-bit sRGB code of a linear value: clamp to [0, 1], encode, round to nearest.
pub fn encode_srgb8(linear: f32) -> u8 {
    (srgb_encode(linear) * 255.0 + 0.5)
        .floor()
        .clamp(0.0, 255.0) as u8
}

/// Clamp and sRGB-encode in f64, so that the 8-bit rounding is not perturbed by f32 error.
fn srgb_encode(linear: f32) -> f64 {
    let v = if linear > 0.0 {
        (linear as f64).min(1.0)
    } else {
        0.0
    };
    if v <= 0.0031308 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// Writes linear `rgb` (row-major, top row first) as an 8-bit sRGB PNG at `exposure_stops`,
/// clamped (the laboratory's faithful picture; see [`write_png_tonemapped`] for the curves).
pub fn write_png(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[[f32; 3]],
    exposure_stops: f32,
) -> anyhow::Result<()> {
    write_png_tonemapped(path, width, height, rgb, exposure_stops, Tonemap::Clamp)
}

/// [`write_png`] through `tonemap` (src/output/tonemap.rs) after the exposure.
pub fn write_png_tonemapped(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[[f32; 3]],
    exposure_stops: f32,
    tonemap: Tonemap,
) -> anyhow::Result<()> {
    anyhow::ensure!(
        OutputFormat::from_path(path)? == OutputFormat::Png,
        "cannot write {}: write_png needs a .png path",
        path.display()
    );
    anyhow::ensure!(
        width > 0 && height > 0,
        "cannot write {}: image size {width}x{height} is empty",
        path.display()
    );
    anyhow::ensure!(
        rgb.len() == width as usize * height as usize,
        "cannot write {}: a {width}x{height} image needs {} pixels, got {}",
        path.display(),
        width as usize * height as usize,
        rgb.len()
    );
    anyhow::ensure!(
        exposure_stops.is_finite(),
        "cannot write {}: exposure {exposure_stops} stops is not a finite number",
        path.display()
    );

    // Tone map into 8-bit sRGB; the scale is applied after sanitising so that only non-finite
    // inputs are counted, while finite values that overflow under a large exposure saturate.
    let scale = (exposure_stops as f64).exp2();
    let mut non_finite = 0u64;
    let mut bytes = Vec::with_capacity(rgb.len() * 3);
    for pixel in rgb {
        let exposed = pixel.map(|v| (sanitize(v, &mut non_finite) as f64 * scale) as f32);
        let shown = match tonemap {
            // Clamping is what encode_srgb8 does: keep its exact path (no f32 round trip).
            Tonemap::Clamp => exposed,
            t => t.apply(exposed),
        };
        bytes.extend(shown.map(encode_srgb8));
    }
    warn_non_finite(path, "pixel", non_finite);
    write_rgb8_png(path, width, height, &bytes)
}

/// Writes 8-bit RGB bytes (already encoded: figure strips, window screenshots) as a PNG, through
/// a temporary file like every output.
pub fn write_rgb8_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> anyhow::Result<()> {
    write_atomically(path, |writer| {
        PngEncoder::new(writer).write_image(rgb, width, height, ExtendedColorType::Rgb8)?;
        Ok(())
    })
}
