//! Textures for glTF materials: decoding (`decode.rs`), the GPU layout built here
//! ([`GpuTextures`]), the sampler's Rust twin (`sample.rs`, twin of
//! `shaders/texture/sample.wgsl`), the per-triangle attributes the sampler needs
//! (`attributes.rs`, twin of `shaders/texture/attributes.wgsl`) and MikkTSpace tangents for the
//! loader (`tangents.rs`).
//!
//! ## Layout (lavapipe: no binding arrays, 128 MiB per storage binding, 32 storage buffers)
//! Two storage buffers hold every texture of a scene:
//! * **binding 8, texels** (`array<u32>`): every used image, one after the other, row by row from
//!   the top (glTF's v = 0 is the image's first row), one texel per u32 as RGBA8 with R in the
//!   low byte (`unpack4x8unorm`). Values are stored as encoded: sRGB images stay sRGB and are
//!   decoded to linear per texel before filtering, as a GPU's sRGB texture formats do.
//! * **binding 7, texture slots** (`array<TextureSlot>`, [`GpuTextureSlot`], 48 bytes): one entry
//!   per (material, texture use). A slot is the material-side reference (the
//!   `KHR_texture_transform` 2×3 matrix and the TEXCOORD set) and the texture's descriptor
//!   (first texel, width, height, wrap modes, filter, sRGB flag) in one record: one lookup per
//!   sample, one binding for both. Materials reference up to four slots by index
//!   ([`GpuTextures::material_slots`], [`NO_SLOT`] = none) in the order [`SLOT_BASE_COLOR`],
//!   [`SLOT_METALLIC_ROUGHNESS`], [`SLOT_NORMAL`], [`SLOT_EMISSIVE`].
//! * binding 9 holds the per-triangle attributes (`attributes.rs`).
//!
//! When the texels exceed one binding ([`GpuTextures::new`]'s `max_binding_bytes`, the device's
//! `max_storage_buffer_binding_size`, 128 MiB on lavapipe), the largest image is halved (box
//! filter) until they fit, with a warning naming each halved image.
//!
//! ## Filtering
//! Bilinear in the decoded (linear) values with the glTF wrap modes on each axis, or nearest
//! when the sampler's magFilter is NEAREST. No mip maps: pathlab traces no ray differentials, so
//! there is no footprint to pick a level from; the many samples of a pixel each look up one
//! point of the footprint and their mean integrates the texture over it, which is what mip maps
//! approximate (with less aliasing per sample and no blur). minFilter is therefore not used.
//!
//! ## Colour spaces
//! baseColor and emissive textures are sRGB (the slot's sRGB flag), metallicRoughness and
//! normal textures linear, as glTF 2.0 §3.9 says. Alpha is always linear.

pub mod attributes;
pub mod decode;
pub mod sample;
pub mod tangents;

pub use attributes::{TriAttributeLayout, TriAttributes};
pub use decode::Decoded;

use crate::scene::{Filter, LoadError, Scene, Wrap};
use std::path::Path;

/// `@group(0) @binding(7)`: `array<TextureSlot>`.
pub const BINDING_SLOTS: u32 = 7;
/// `@group(0) @binding(8)`: `array<u32>` texels.
pub const BINDING_TEXELS: u32 = 8;
/// The texel buffer's first entries: linear values of the 256 sRGB-encoded bytes as f32 bits
/// (the sRGB transfer function of `sample::srgb_to_linear`), so that decoding is one load per
/// channel instead of a `pow` (smaller and faster kernels on lavapipe); images follow.
pub const SRGB_TABLE: usize = 256;
/// `@group(0) @binding(9)`: `array<TriAttributes>`.
pub const BINDING_TRI_ATTRIBUTES: u32 = 9;

/// Slot indices within [`GpuTextures::material_slots`]' per-material array.
pub const SLOT_BASE_COLOR: usize = 0;
pub const SLOT_METALLIC_ROUGHNESS: usize = 1;
pub const SLOT_NORMAL: usize = 2;
pub const SLOT_EMISSIVE: usize = 3;
/// "No texture" in a material's slot list; `texture_slot_sample` returns white for it.
pub const NO_SLOT: u32 = u32::MAX;

/// Wrap mode codes in [`GpuTextureSlot::flags`] (bits 0–1: S, bits 2–3: T).
pub const WRAP_REPEAT: u32 = 0;
pub const WRAP_MIRROR: u32 = 1;
pub const WRAP_CLAMP: u32 = 2;
/// Bit 4: nearest filter (else bilinear).
pub const FLAG_NEAREST: u32 = 1 << 4;
/// Bit 5: the texels are sRGB-encoded (RGB decoded to linear; alpha is linear).
pub const FLAG_SRGB: u32 = 1 << 5;

/// Default binding limit (lavapipe's `max_storage_buffer_binding_size`).
pub const DEFAULT_MAX_BINDING_BYTES: u64 = 128 << 20;

/// One texture slot, the twin of WGSL's `TextureSlot` (std430, 48 bytes):
///
/// | offset | field | meaning |
/// |---|---|---|
/// | 0 | `axis_u: vec2<f32>` | transform column multiplying u |
/// | 8 | `axis_v: vec2<f32>` | transform column multiplying v |
/// | 16 | `origin: vec2<f32>` | transform offset: `uv' = axis_u·u + axis_v·v + origin` |
/// | 24 | `texcoord: u32` | TEXCOORD set, 0 or 1 |
/// | 28 | `flags: u32` | wrap S (bits 0–1), wrap T (2–3), [`FLAG_NEAREST`], [`FLAG_SRGB`] |
/// | 32 | `offset: u32` | first texel in the texel buffer |
/// | 36 | `width: u32` | texels |
/// | 40 | `height: u32` | texels |
/// | 44 | `pad: u32` | zero |
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GpuTextureSlot {
    pub axis_u: [f32; 2],
    pub axis_v: [f32; 2],
    pub origin: [f32; 2],
    pub texcoord: u32,
    pub flags: u32,
    pub offset: u32,
    pub width: u32,
    pub height: u32,
    pub pad: u32,
}

fn wrap_code(w: Wrap) -> u32 {
    match w {
        Wrap::Repeat => WRAP_REPEAT,
        Wrap::MirroredRepeat => WRAP_MIRROR,
        Wrap::ClampToEdge => WRAP_CLAMP,
    }
}

/// One decoded image as stored in the texel buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredImage {
    /// Index into [`Scene::images`].
    pub image: u32,
    /// First texel in [`GpuTextures::texels`].
    pub offset: u32,
    /// Size as stored (after any halving).
    pub width: u32,
    pub height: u32,
    /// Size as decoded from the file.
    pub decoded_width: u32,
    pub decoded_height: u32,
}

/// A scene's textures, ready to upload: [`GpuTextures::slots`] to binding 7,
/// [`GpuTextures::texels`] to binding 8 (both at least one element, so they can always be
/// bound).
#[derive(Clone, Debug, Default)]
pub struct GpuTextures {
    pub slots: Vec<GpuTextureSlot>,
    pub texels: Vec<u32>,
    /// Per scene material: its slot for base colour, metallic-roughness, normal and emissive
    /// (indices into `slots`, [`NO_SLOT`] where the material has no such texture).
    pub material_slots: Vec<[u32; 4]>,
    pub images: Vec<StoredImage>,
    /// The halvings done to fit one binding (also logged).
    pub warnings: Vec<String>,
}

impl GpuTextures {
    /// Decodes the images the scene's materials use (each once, in order of first use) and lays
    /// them out. Image files the loader could not place (scenes loaded from memory without a
    /// base directory) resolve against `base_dir`; for a file loaded by `gltf::load`, `None` does.
    /// Texels beyond `max_binding_bytes` make the largest images halve until they fit, with a
    /// warning naming each. Errors (unreadable, undecodable or absurdly large images) name the
    /// scene file and the image.
    pub fn new(
        scene: &Scene,
        base_dir: Option<&Path>,
        max_binding_bytes: u64,
    ) -> Result<GpuTextures, LoadError> {
        // Images in order of first use, and each use's (texture ref, sRGB).
        let mut order: Vec<u32> = Vec::new();
        for m in &scene.materials {
            for r in m.texture_refs().into_iter().flatten() {
                let t = scene.textures.get(r.texture as usize).ok_or_else(|| {
                    LoadError::element(
                        &scene.name,
                        format!("textures[{}]", r.texture),
                        format!("does not exist (the scene has {})", scene.textures.len()),
                    )
                })?;
                if !order.contains(&t.image) {
                    order.push(t.image);
                }
            }
        }
        let mut decoded = Vec::with_capacity(order.len());
        for &i in &order {
            decoded.push(decode::decode_image(scene, i as usize, base_dir)?);
        }
        let sizes: Vec<(u32, u32)> = decoded.iter().map(|d| (d.width, d.height)).collect();

        // Fit one binding (less the sRGB table): halve the largest image until the texels fit.
        let max_texels = (max_binding_bytes / 4)
            .saturating_sub(SRGB_TABLE as u64)
            .max(1);
        let mut halved = vec![0u32; decoded.len()];
        loop {
            let total: u64 = decoded.iter().map(|d| d.texels.len() as u64).sum();
            if total <= max_texels {
                break;
            }
            let (k, largest) = decoded
                .iter()
                .enumerate()
                .max_by_key(|(_, d)| d.texels.len())
                .expect("texels exceed the limit, so there is an image");
            if largest.texels.len() <= 1 {
                return Err(LoadError::Format {
                    path: scene.name.clone().into(),
                    message: format!(
                        "{} images of one texel each do not fit a storage binding of \
                         {max_binding_bytes} bytes",
                        decoded.len()
                    ),
                });
            }
            decoded[k] = decode::halve(&decoded[k]);
            halved[k] += 1;
        }
        let mut warnings = Vec::new();
        for (k, &times) in halved.iter().enumerate() {
            if times > 0 {
                let w = format!(
                    "{}: {} is downscaled from {}×{} to {}×{} ({} halving(s)) so that the scene's \
                     textures fit one storage binding of {} MiB",
                    scene.name,
                    decode::image_element(scene, order[k] as usize),
                    sizes[k].0,
                    sizes[k].1,
                    decoded[k].width,
                    decoded[k].height,
                    times,
                    max_binding_bytes >> 20
                );
                log::warn!("{w}");
                warnings.push(w);
            }
        }

        // The buffer opens with the sRGB decoding table (SRGB_TABLE entries), then the images.
        let mut texels: Vec<u32> = (0..SRGB_TABLE as u32)
            .map(|i| sample::srgb_to_linear(i as f32 / 255.0).to_bits())
            .collect();
        let mut images = Vec::with_capacity(decoded.len());
        for (k, d) in decoded.iter().enumerate() {
            images.push(StoredImage {
                image: order[k],
                offset: texels.len() as u32,
                width: d.width,
                height: d.height,
                decoded_width: sizes[k].0,
                decoded_height: sizes[k].1,
            });
            texels.extend_from_slice(&d.texels);
        }

        let mut slots = Vec::new();
        let mut material_slots = Vec::with_capacity(scene.materials.len());
        for m in &scene.materials {
            let mut ms = [NO_SLOT; 4];
            for (kind, r) in m.texture_refs().into_iter().enumerate() {
                let Some(r) = r else { continue };
                let t = &scene.textures[r.texture as usize];
                let stored = images.iter().find(|s| s.image == t.image).expect("decoded");
                let srgb = kind == SLOT_BASE_COLOR || kind == SLOT_EMISSIVE;
                let [axis_u, axis_v, origin] = r.transform.columns();
                let slot = GpuTextureSlot {
                    axis_u: axis_u.to_array(),
                    axis_v: axis_v.to_array(),
                    origin: origin.to_array(),
                    texcoord: r.texcoord,
                    flags: wrap_code(t.sampler.wrap_s)
                        | wrap_code(t.sampler.wrap_t) << 2
                        | if t.sampler.mag_filter == Filter::Nearest {
                            FLAG_NEAREST
                        } else {
                            0
                        }
                        | if srgb { FLAG_SRGB } else { 0 },
                    offset: stored.offset,
                    width: stored.width,
                    height: stored.height,
                    pad: 0,
                };
                ms[kind] = match slots.iter().position(|s| *s == slot) {
                    Some(i) => i as u32,
                    None => {
                        slots.push(slot);
                        (slots.len() - 1) as u32
                    }
                };
            }
            material_slots.push(ms);
        }
        if texels.is_empty() {
            texels.push(0);
        }
        if slots.is_empty() {
            slots.push(GpuTextureSlot::zeroed());
        }
        Ok(GpuTextures {
            slots,
            texels,
            material_slots,
            images,
            warnings,
        })
    }

    /// Whether any material has a texture.
    pub fn is_empty(&self) -> bool {
        self.images.is_empty()
    }

    /// The Rust twin of WGSL `texture_slot_sample(slot, uv)`.
    pub fn sample(&self, slot: u32, uv: glam::Vec2) -> glam::Vec4 {
        sample::texture_slot_sample(&self.slots, &self.texels, slot, uv)
    }

    /// Bytes of the texel buffer (what must fit one binding).
    pub fn texel_bytes(&self) -> u64 {
        self.texels.len() as u64 * 4
    }
}

use bytemuck::Zeroable;
