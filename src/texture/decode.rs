//! Decoding glTF images (PNG and JPEG, through the `image` crate) into RGBA8 texels, from the
//! bytes the loader kept ([`ImageSource::Embedded`]: a bufferView or a `data:` URI) or from a
//! file beside the scene ([`ImageSource::File`]). The declared size is read from the header and
//! checked before anything is decoded, so a corrupt or hostile header cannot make the decoder
//! allocate gigabytes. The texels are stored as encoded (sRGB values stay sRGB): the sampler
//! (`src/texture/sample.rs`, `shaders/texture/sample.wgsl`) decodes to linear per texel before
//! filtering. 16-bit images are rounded to 8 bits; grey and grey-alpha images are expanded to
//! RGBA. No WGSL twin.

use crate::scene::{ImageSource, LoadError, Scene};
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// Largest side of an image pathlab decodes.
pub const MAX_SIDE: u32 = 16_384;
/// Most texels of one image (2^26, 256 MiB as RGBA8).
pub const MAX_TEXELS: u64 = 1 << 26;
/// Most texels per byte of the encoded file: PNG's deflate cannot compress beyond about 1032:1
/// per byte of RGBA, JPEG far less; a header that claims more than this is corrupt.
pub const MAX_TEXELS_PER_BYTE: u64 = 2048;

/// A decoded image: `width × height` texels, row by row from the top (glTF's v = 0), each
/// RGBA8 packed little-endian in a u32 (R in the low byte), as WGSL's `unpack4x8unorm` reads it.
#[derive(Clone, Debug, PartialEq)]
pub struct Decoded {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<u32>,
}

/// Packs RGBA8 as `unpack4x8unorm` reads it.
pub fn pack_rgba8(c: [u8; 4]) -> u32 {
    u32::from_le_bytes(c)
}

/// The element name of `images[i]` with its name, for messages.
pub fn image_element(scene: &Scene, i: usize) -> String {
    match scene.images.get(i).and_then(|im| im.name.as_deref()) {
        Some(n) => format!("images[{i}] (\"{n}\")"),
        None => format!("images[{i}]"),
    }
}

/// Refuses an absurd declared size before decoding: sides, texel count, texels per byte.
pub fn check_size(width: u32, height: u32, file_bytes: u64) -> Result<(), String> {
    if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
        return Err(format!(
            "declares a size of {width}×{height}; each side must be 1 to {MAX_SIDE} texels"
        ));
    }
    let texels = width as u64 * height as u64;
    if texels > MAX_TEXELS {
        return Err(format!(
            "declares a size of {width}×{height}; at most {MAX_TEXELS} texels are decoded"
        ));
    }
    if texels > file_bytes.saturating_mul(MAX_TEXELS_PER_BYTE) {
        return Err(format!(
            "declares a size of {width}×{height} in {file_bytes} bytes: more than \
             {MAX_TEXELS_PER_BYTE} texels per byte, the header is corrupt"
        ));
    }
    Ok(())
}

/// Decodes `scene.images[index]`; relative file paths (left so by a loader that had no base
/// directory) resolve against `base_dir` (`None`: the current directory). Errors name the scene
/// file and the image.
pub fn decode_image(
    scene: &Scene,
    index: usize,
    base_dir: Option<&Path>,
) -> Result<Decoded, LoadError> {
    let element = image_element(scene, index);
    let err = |message: String| LoadError::element(&scene.name, &element, message);
    let Some(image) = scene.images.get(index) else {
        return Err(err(format!(
            "does not exist (the scene has {} images)",
            scene.images.len()
        )));
    };
    let bytes: std::borrow::Cow<[u8]> = match &image.source {
        ImageSource::Embedded(b) => std::borrow::Cow::Borrowed(&b[..]),
        ImageSource::File(rel) => {
            let path: PathBuf = match base_dir {
                Some(base) if rel.is_relative() => base.join(rel),
                _ => rel.clone(),
            };
            std::borrow::Cow::Owned(std::fs::read(&path).map_err(|e| {
                err(format!(
                    "cannot read the image file {}: {e}",
                    path.display()
                ))
            })?)
        }
        ImageSource::NotLoaded => {
            return Err(err(
                "was not read by the loader (no material uses it)".into()
            ))
        }
    };
    decode_bytes(&bytes).map_err(err)
}

/// Decodes PNG or JPEG bytes (the format is guessed from the bytes), checking the declared
/// size first.
pub fn decode_bytes(bytes: &[u8]) -> Result<Decoded, String> {
    let reader = || {
        image::ImageReader::new(Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("cannot read it: {e}"))
    };
    let format = reader()?.format();
    match format {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => {}
        Some(f) => return Err(format!("is a {f:?} image; glTF images are PNG or JPEG")),
        None => return Err("is neither a PNG nor a JPEG image (unknown signature)".into()),
    }
    let (width, height) = reader()?
        .into_dimensions()
        .map_err(|e| format!("has an unreadable header: {e}"))?;
    check_size(width, height, bytes.len() as u64)?;
    let mut r = reader()?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_SIDE);
    limits.max_image_height = Some(MAX_SIDE);
    // RGBA16 of the largest image allowed, plus the decoder's own buffers.
    limits.max_alloc = Some(MAX_TEXELS * 8 + (64 << 20));
    r.limits(limits);
    let img = r.decode().map_err(|e| format!("cannot be decoded: {e}"))?;
    let rgba = img.to_rgba8();
    Ok(Decoded {
        width: rgba.width(),
        height: rgba.height(),
        texels: rgba.pixels().map(|p| pack_rgba8(p.0)).collect(),
    })
}

/// Halves an image (each side to ⌈n/2⌉, box filter over the 2×2 texels, or 2×1 / 1×2 at odd
/// edges), averaging the stored 8-bit values.
pub fn halve(d: &Decoded) -> Decoded {
    let (w, h) = (d.width.div_ceil(2).max(1), d.height.div_ceil(2).max(1));
    let mut texels = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut sum = [0u32; 4];
            let mut n = 0;
            for sy in [2 * y, 2 * y + 1] {
                for sx in [2 * x, 2 * x + 1] {
                    if sx < d.width && sy < d.height {
                        let t = d.texels[(sy * d.width + sx) as usize].to_le_bytes();
                        for c in 0..4 {
                            sum[c] += t[c] as u32;
                        }
                        n += 1;
                    }
                }
            }
            texels.push(pack_rgba8(sum.map(|s| ((s + n / 2) / n) as u8)));
        }
    }
    Decoded {
        width: w,
        height: h,
        texels,
    }
}
