//! Textures (src/texture/, shaders/texture/) on lavapipe: the WGSL sampler equals its Rust twin
//! at random UVs (|WGSL − Rust| ≤ 10⁻⁵ of the larger value + 4·10⁻⁶ + 4 ulps of the transformed
//! coordinate in texels, per channel) for every wrap
//! mode, both filters and KHR_texture_transforms; texels land where the glTF specification puts
//! them for each wrap mode (exact values); sRGB decoding follows the IEC 61966-2-1 formula
//! (10⁻⁵ relative + 10⁻⁷); images decode from a bufferView (GLB), a data: URI and an external
//! file, PNG and JPEG; too many texels for one binding halve the largest image with a warning;
//! an absurd declared size is refused naming the image; the loader's attributes (TEXCOORD_1,
//! COLOR_0, TANGENT, MikkTSpace tangents) and their WGSL accessors; loader errors name the
//! element. Fixed seeds; every fixture is written by this file.

mod common;

use glam::{Vec2, Vec3, Vec4};
use pathlab::gpu::util::{
    compute_pipeline, read_pod, run_once, storage_buffer, storage_buffer_zeroed,
};
use pathlab::sampler::independent::{pcg4d, u32_to_unit};
use pathlab::scene::gltf::load_slice;
use pathlab::scene::{
    AlphaMode, Filter, Image, ImageSource, Material, Sampler, Scene, Texture, TextureRef,
    TextureTransform, Wrap,
};
use pathlab::texture::attributes::{surface_color, surface_tangent, surface_uv};
use pathlab::texture::sample::srgb_to_linear;
use pathlab::texture::{
    GpuTextureSlot, GpuTextures, TriAttributeLayout, TriAttributes, BINDING_SLOTS, BINDING_TEXELS,
    BINDING_TRI_ATTRIBUTES, NO_SLOT, SLOT_BASE_COLOR, SLOT_METALLIC_ROUGHNESS, SLOT_NORMAL,
};
use serde_json::json;
use std::sync::OnceLock;

const BIG: u64 = pathlab::texture::DEFAULT_MAX_BINDING_BYTES;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// Deterministic uniforms in [0, 1)⁴ (pcg4d, seed `seed`, draw `i`).
fn uniform4(seed: u32, i: usize) -> [f32; 4] {
    pcg4d([seed, i as u32, 0x7e57, 0xbeef]).map(u32_to_unit)
}

fn png(width: u32, height: u32, rgba: &[[u8; 4]]) -> Vec<u8> {
    let raw: Vec<u8> = rgba.iter().flatten().copied().collect();
    let img = image::RgbaImage::from_raw(width, height, raw).unwrap();
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn jpeg(width: u32, height: u32, rgb: [u8; 3]) -> Vec<u8> {
    let img = image::RgbImage::from_pixel(width, height, image::Rgb(rgb));
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Jpeg).unwrap();
    out.into_inner()
}

/// A scene without geometry: `images` (encoded bytes), `textures` (image, sampler) and
/// `materials`; enough for `GpuTextures::new`.
fn texture_scene(
    images: Vec<Vec<u8>>,
    textures: Vec<(u32, Sampler)>,
    materials: Vec<Material>,
) -> Scene {
    Scene {
        name: "texture test".into(),
        images: images
            .into_iter()
            .enumerate()
            .map(|(i, b)| Image {
                name: Some(format!("image{i}")),
                mime_type: None,
                source: ImageSource::Embedded(b.into()),
            })
            .collect(),
        textures: textures
            .into_iter()
            .map(|(image, sampler)| Texture {
                name: None,
                uri: None,
                image,
                sampler,
            })
            .collect(),
        materials,
        ..Default::default()
    }
}

fn tref(texture: u32, transform: TextureTransform) -> Option<TextureRef> {
    Some(TextureRef {
        texture,
        texcoord: 0,
        transform,
    })
}

fn sampler(wrap_s: Wrap, wrap_t: Wrap, filter: Filter) -> Sampler {
    Sampler {
        wrap_s,
        wrap_t,
        mag_filter: filter,
        min_filter: None,
    }
}

const WRAPS: [Wrap; 3] = [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge];

const SAMPLE_KERNEL: &str = r#"
#import pathlab::texture::texture_slot_sample
@group(0) @binding(0) var<storage, read> queries: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> results: array<vec4<f32>>;

@compute @workgroup_size(64)
fn sample_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&queries) {
        return;
    }
    let q = queries[i];
    results[i] = texture_slot_sample(bitcast<u32>(q.x), q.yz);
}
"#;

/// `texture_slot_sample(slot, uv)` on the GPU for each query.
fn gpu_sample(gt: &GpuTextures, queries: &[(u32, Vec2)]) -> Vec<Vec4> {
    static PIPELINE: OnceLock<wgpu::ComputePipeline> = OnceLock::new();
    let ctx = common::ctx();
    let pipeline = PIPELINE.get_or_init(|| {
        let kernel = pathlab::shader::Composition::inline("texture sample", SAMPLE_KERNEL)
            .compose()
            .unwrap();
        compute_pipeline(ctx, "texture sample", &kernel, "sample_main").unwrap()
    });
    let q: Vec<[f32; 4]> = queries
        .iter()
        .map(|&(s, uv)| [f32::from_bits(s), uv.x, uv.y, 0.0])
        .collect();
    let usage = wgpu::BufferUsages::empty();
    let q_buf = storage_buffer(ctx, "queries", bytemuck::cast_slice(&q), usage).unwrap();
    let slots = storage_buffer(ctx, "slots", bytemuck::cast_slice(&gt.slots), usage).unwrap();
    let texels = storage_buffer(ctx, "texels", bytemuck::cast_slice(&gt.texels), usage).unwrap();
    let out = storage_buffer_zeroed(
        ctx,
        "results",
        (q.len() * 16) as u64,
        wgpu::BufferUsages::COPY_SRC,
    )
    .unwrap();
    run_once(
        ctx,
        pipeline,
        0,
        &[
            (0, &q_buf),
            (1, &out),
            (BINDING_SLOTS, &slots),
            (BINDING_TEXELS, &texels),
        ],
        [q.len().div_ceil(64) as u32, 1, 1],
    )
    .unwrap();
    read_pod::<[f32; 4]>(ctx, &out, q.len())
        .unwrap()
        .into_iter()
        .map(Vec4::from_array)
        .collect()
}

fn close(a: f32, b: f32, rel: f32, abs: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

// ---------------------------------------------------------------------------------------------
// 1. WGSL sampler = Rust twin
// ---------------------------------------------------------------------------------------------

/// A 5 × 3 image of random texels; 18 textures (3 × 3 wrap pairs × 2 filters) each used by one
/// material three times: baseColor (sRGB) without a transform, metallicRoughness (linear) and
/// emissive (sRGB) with rotated, scaled (one mirrored) and offset KHR_texture_transforms. 300
/// random UVs in [−3, 3]² per slot.
#[test]
fn wgsl_sampling_matches_the_rust_twin() {
    let (w, h) = (5, 3);
    let texels: Vec<[u8; 4]> = (0..w * h)
        .map(|i| uniform4(1, i as usize).map(|x| (x * 256.0) as u8))
        .collect();
    let mut textures = Vec::new();
    for &ws in &WRAPS {
        for &wt in &WRAPS {
            for f in [Filter::Linear, Filter::Nearest] {
                textures.push((0, sampler(ws, wt, f)));
            }
        }
    }
    let rotated = TextureTransform {
        offset: Vec2::new(0.25, -0.5),
        rotation: 0.7,
        scale: Vec2::new(2.0, 0.5),
        texcoord: None,
    };
    let flipped = TextureTransform {
        offset: Vec2::new(-1.3, 2.1),
        rotation: -2.0,
        scale: Vec2::new(-1.5, 3.0),
        texcoord: None,
    };
    let materials: Vec<Material> = (0..textures.len() as u32)
        .map(|t| Material {
            base_color_texture: tref(t, TextureTransform::default()),
            metallic_roughness_texture: tref(t, rotated),
            emissive_texture: tref(t, flipped),
            ..Material::default()
        })
        .collect();
    let scene = texture_scene(vec![png(w, h, &texels)], textures, materials);
    let gt = GpuTextures::new(&scene, None, BIG).unwrap();
    assert_eq!(gt.slots.len(), 18 * 3, "one slot per (material, use)");
    assert!(gt.warnings.is_empty());
    let mut queries = Vec::new();
    for slot in 0..gt.slots.len() as u32 {
        for k in 0..300 {
            let r = uniform4(2 + slot, k);
            queries.push((slot, Vec2::new(6.0 * r[0] - 3.0, 6.0 * r[1] - 3.0)));
        }
    }
    // Exactly on texel centres and edges too, and NO_SLOT.
    for slot in [0, 1, 3] {
        for (u, v) in [
            (0.1, 0.5),
            (0.0, 0.0),
            (1.0, 1.0),
            (-0.2, 1.5),
            (0.5, 1.0 / 3.0),
        ] {
            queries.push((slot, Vec2::new(u, v)));
        }
    }
    queries.push((NO_SLOT, Vec2::new(0.3, 0.3)));
    let gpu = gpu_sample(&gt, &queries);
    let mut worst = 0.0f32;
    for (&(slot, uv), g) in queries.iter().zip(&gpu) {
        let r = gt.sample(slot, uv);
        // The transform's rounding: lavapipe may contract a·u + b·v + c into fused
        // multiply-adds, which moves the texture coordinate by a few ulps of the terms' size;
        // bilinear weights (texel units) move by that times the image size, and the result by
        // that times the texel contrast (≤ 1).
        let abs = match gt.slots.get(slot as usize) {
            Some(s) => {
                let terms = Vec2::from_array(s.axis_u).abs() * uv.x.abs()
                    + Vec2::from_array(s.axis_v).abs() * uv.y.abs()
                    + Vec2::from_array(s.origin).abs();
                4e-6 + 4.0 * f32::EPSILON * terms.max_element() * s.width.max(s.height) as f32
            }
            None => 0.0,
        };
        for c in 0..4 {
            assert!(
                close(r[c], g[c], 1e-5, abs),
                "slot {slot} ({:?}) at {uv}: Rust {r} vs WGSL {g}",
                gt.slots.get(slot as usize)
            );
            worst = worst.max((r[c] - g[c]).abs());
        }
    }
    assert_eq!(gpu.last().copied(), Some(Vec4::ONE), "NO_SLOT is white");
    println!(
        "{} queries; largest |WGSL − Rust| {worst:.2e}",
        queries.len()
    );
}

// ---------------------------------------------------------------------------------------------
// 2. Texels land where the specification says
// ---------------------------------------------------------------------------------------------

/// A 4 × 4 image whose texel (x, y) is (40x, 40y, 7, 255): the texel a lookup read is known
/// from the value.
fn index_image() -> Vec<u8> {
    let t: Vec<[u8; 4]> = (0..16)
        .map(|i| [40 * (i % 4) as u8, 40 * (i / 4) as u8, 7, 255])
        .collect();
    png(4, 4, &t)
}

fn texel_value(x: u32, y: u32) -> Vec4 {
    Vec4::new(40.0 * x as f32, 40.0 * y as f32, 7.0, 255.0) / 255.0
}

/// The texel the glTF sampler reads at coordinate `u` for `n` texels, written from the
/// specification's definitions (not from the code under test): repeat uses the fractional part,
/// mirrored repeat reflects every other period, clamp-to-edge clamps to [0, 1].
fn spec_texel(u: f64, n: u32, wrap: Wrap) -> u32 {
    let folded = match wrap {
        Wrap::Repeat => u - u.floor(),
        Wrap::MirroredRepeat => {
            let period = u - 2.0 * (u / 2.0).floor();
            if period > 1.0 {
                2.0 - period
            } else {
                period
            }
        }
        Wrap::ClampToEdge => u.clamp(0.0, 1.0),
    };
    ((folded * n as f64).floor() as u32).min(n - 1)
}

/// Nearest lookups at texel centres beyond [0, 1] read exactly the texel the specification
/// names (e.g. mirrored repeat at u = 1.375 reads the texel of u = 0.625, repeat the texel of
/// 0.375, clamp the last one), on both axes independently, on the GPU and in the twin; bilinear
/// at texel centres returns the texel itself, and halfway across the u = 0 edge it averages the
/// texels the wrap mode joins there; a 90° rotation with offset moves the texels as
/// KHR_texture_transform's matrix says.
#[test]
fn texels_land_where_the_spec_says() {
    let mut textures = Vec::new();
    for &ws in &WRAPS {
        for &wt in &WRAPS {
            textures.push((0, sampler(ws, wt, Filter::Nearest)));
            textures.push((0, sampler(ws, wt, Filter::Linear)));
        }
    }
    let quarter_turn = TextureTransform {
        offset: Vec2::new(0.0, 1.0),
        rotation: std::f32::consts::FRAC_PI_2,
        scale: Vec2::ONE,
        texcoord: None,
    };
    let materials: Vec<Material> = (0..textures.len() as u32)
        .map(|t| Material {
            // Linear (not sRGB) so that values compare exactly.
            metallic_roughness_texture: tref(t, TextureTransform::default()),
            normal_texture: tref(t, quarter_turn),
            ..Material::default()
        })
        .collect();
    let scene = texture_scene(vec![index_image()], textures.clone(), materials);
    let gt = GpuTextures::new(&scene, None, BIG).unwrap();
    let centres: Vec<f64> = (-9..=13).map(|k| (k as f64 + 0.5) / 4.0).collect();
    let mut queries = Vec::new();
    let mut expected = Vec::new();
    for (m, &(_, s)) in textures.iter().enumerate() {
        let ms = gt.material_slots[m];
        let (plain, turned) = (ms[SLOT_METALLIC_ROUGHNESS], ms[SLOT_NORMAL]);
        for (i, &u) in centres.iter().enumerate() {
            let v = centres[(i * 7 + 3) % centres.len()];
            let (x, y) = (spec_texel(u, 4, s.wrap_s), spec_texel(v, 4, s.wrap_t));
            queries.push((plain, Vec2::new(u as f32, v as f32)));
            expected.push((texel_value(x, y), format!("{s:?} at ({u}, {v})")));
            // Rotation by 90° then offset (0, 1): (u, v) ↦ (v, 1 − u).
            let (x, y) = (spec_texel(v, 4, s.wrap_s), spec_texel(1.0 - u, 4, s.wrap_t));
            queries.push((turned, Vec2::new(u as f32, v as f32)));
            expected.push((texel_value(x, y), format!("{s:?} rotated at ({u}, {v})")));
        }
        if s.mag_filter == Filter::Linear {
            // Halfway between texel 0 and the texel the wrap joins to its left, at v = 0.625.
            let left = match s.wrap_s {
                Wrap::Repeat => 3,
                _ => 0,
            };
            let y = spec_texel(0.625, 4, s.wrap_t);
            queries.push((plain, Vec2::new(0.0, 0.625)));
            expected.push((
                (texel_value(0, y) + texel_value(left, y)) * 0.5,
                format!("{s:?} bilinear across u = 0"),
            ));
        }
    }
    let gpu = gpu_sample(&gt, &queries);
    for (k, ((&(slot, uv), (want, what)), g)) in queries.iter().zip(&expected).zip(&gpu).enumerate()
    {
        let twin = gt.sample(slot, uv);
        for c in 0..4 {
            assert!(
                close(g[c], want[c], 1e-6, 1e-6),
                "query {k} {what}: WGSL {g} vs spec {want}"
            );
            assert!(
                close(twin[c], want[c], 1e-6, 1e-6),
                "query {k} {what}: Rust {twin} vs spec {want}"
            );
        }
    }
    // The examples spelled out: mirrored repeat at u = 1.375 reads the texel of u = 0.625.
    assert_eq!(spec_texel(1.375, 4, Wrap::MirroredRepeat), 2);
    assert_eq!(spec_texel(0.625, 4, Wrap::MirroredRepeat), 2);
    assert_eq!(spec_texel(1.375, 4, Wrap::Repeat), 1);
    assert_eq!(spec_texel(-0.125, 4, Wrap::ClampToEdge), 0);
}

/// The extension's own example: offset (0, 1), rotation π/2, scale (0.5, 0.5) "utilizes only the
/// lower left quadrant of the source image, rotated clockwise 90°": the unit square's corners
/// land on that quadrant's (glTF's v = 0 is the image's top), its top edge (v = 0) on the
/// image's left edge read upwards.
#[test]
fn texture_transform_follows_the_extension_example() {
    let t = TextureTransform {
        offset: Vec2::new(0.0, 1.0),
        rotation: std::f32::consts::FRAC_PI_2, // the example's 1.57079632679
        scale: Vec2::splat(0.5),
        texcoord: None,
    };
    let [a, b, c] = t.columns();
    let map = |u: f32, v: f32| a * u + b * v + c;
    for ((u, v), want) in [
        ((0.0, 0.0), (0.0, 1.0)),
        ((1.0, 0.0), (0.0, 0.5)),
        ((0.0, 1.0), (0.5, 1.0)),
        ((1.0, 1.0), (0.5, 0.5)),
    ] {
        let got = map(u, v);
        assert!(
            (got - Vec2::new(want.0, want.1)).abs().max_element() < 1e-6,
            "({u}, {v}) ↦ {got}, expected {want:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 3. sRGB
// ---------------------------------------------------------------------------------------------

/// Every 8-bit value through a baseColor slot (sRGB) decodes as IEC 61966-2-1 says (f64
/// formula; 10⁻⁵ relative + 10⁻⁷), alpha stays linear, and through a metallicRoughness slot
/// (linear) reads as value / 255.
#[test]
fn srgb_decoding_follows_the_formula() {
    let t: Vec<[u8; 4]> = (0..=255u8).map(|i| [i, i, 255 - i, i]).collect();
    let scene = texture_scene(
        vec![png(256, 1, &t)],
        vec![(0, sampler(Wrap::Repeat, Wrap::Repeat, Filter::Nearest))],
        vec![Material {
            base_color_texture: tref(0, TextureTransform::default()),
            metallic_roughness_texture: tref(0, TextureTransform::default()),
            ..Material::default()
        }],
    );
    let gt = GpuTextures::new(&scene, None, BIG).unwrap();
    let [srgb, linear, ..] = gt.material_slots[0];
    let mut queries = Vec::new();
    for i in 0..256 {
        let uv = Vec2::new((i as f32 + 0.5) / 256.0, 0.5);
        queries.push((srgb, uv));
        queries.push((linear, uv));
    }
    let gpu = gpu_sample(&gt, &queries);
    let formula = |c: f64| {
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    for i in 0..256usize {
        let c = i as f64 / 255.0;
        let (s, l) = (gpu[2 * i], gpu[2 * i + 1]);
        let want = [formula(c), formula(c), formula(1.0 - c)];
        for k in 0..3 {
            assert!(
                close(s[k], want[k] as f32, 1e-5, 1e-7),
                "sRGB {i}: WGSL {s} vs {want:?}"
            );
            assert!(close(
                srgb_to_linear(c as f32),
                formula(c) as f32,
                1e-5,
                1e-7
            ));
        }
        assert_eq!(s.w, i as f32 / 255.0, "alpha is linear");
        assert!(close(l.x, c as f32, 1e-6, 0.0) && close(l.z, 1.0 - c as f32, 1e-6, 1e-7));
    }
}

// ---------------------------------------------------------------------------------------------
// glTF fixtures
// ---------------------------------------------------------------------------------------------

fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

enum ImageAt {
    BufferView,
    DataUri,
    File(&'static str),
}

/// Options of the quad fixture: the unit quad (0,0,0)–(1,1,0), normal +Z, TEXCOORD_0 (x, 1 − y),
/// one material with a baseColorTexture (and optionally a normalTexture) on one image.
struct Quad {
    image: Vec<u8>,
    at: ImageAt,
    uv1: bool,
    /// COLOR_0: None, Some(false) as normalized u8 VEC4, Some(true) as float VEC3.
    color: Option<bool>,
    tangent: bool,
    normal_map: bool,
    /// Node scale −1 on x (a mirroring world matrix).
    mirrored: bool,
}

impl Quad {
    fn new(image: Vec<u8>, at: ImageAt) -> Self {
        Quad {
            image,
            at,
            uv1: false,
            color: None,
            tangent: false,
            normal_map: false,
            mirrored: false,
        }
    }

    const COLORS: [[u8; 4]; 4] = [
        [255, 0, 0, 255],
        [0, 255, 0, 128],
        [0, 0, 255, 0],
        [51, 102, 153, 204],
    ];

    /// (JSON, BIN) of the file; with `glb` the buffer is the BIN chunk, else a data: URI.
    fn build(&self, glb: bool) -> (serde_json::Value, Vec<u8>) {
        let mut bin: Vec<u8> = Vec::new();
        let mut views = Vec::new();
        let mut accessors = Vec::new();
        let mut attributes = serde_json::Map::new();
        let mut add = |bin: &mut Vec<u8>, data: Vec<u8>, acc: serde_json::Value| -> usize {
            while bin.len() % 4 != 0 {
                bin.push(0);
            }
            views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": data.len()}));
            bin.extend(data);
            if acc.is_null() {
                return views.len() - 1;
            }
            let mut acc = acc;
            acc["bufferView"] = json!(views.len() - 1);
            accessors.push(acc);
            accessors.len() - 1
        };
        let f32s = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        let p = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 0.0];
        let a = add(
            &mut bin,
            f32s(&p),
            json!({"componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}),
        );
        attributes.insert("POSITION".into(), json!(a));
        let n = [0.0, 0.0, 1.0].repeat(4);
        let a = add(
            &mut bin,
            f32s(&n),
            json!({"componentType": 5126, "count": 4, "type": "VEC3"}),
        );
        attributes.insert("NORMAL".into(), json!(a));
        let uv = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];
        let a = add(
            &mut bin,
            f32s(&uv),
            json!({"componentType": 5126, "count": 4, "type": "VEC2"}),
        );
        attributes.insert("TEXCOORD_0".into(), json!(a));
        if self.uv1 {
            let uv1 = [0.0, 0.0, 2.0, 0.0, 2.0, 3.0, 0.0, 3.0];
            let a = add(
                &mut bin,
                f32s(&uv1),
                json!({"componentType": 5126, "count": 4, "type": "VEC2"}),
            );
            attributes.insert("TEXCOORD_1".into(), json!(a));
        }
        match self.color {
            Some(false) => {
                let c: Vec<u8> = Self::COLORS.iter().flatten().copied().collect();
                let a = add(
                    &mut bin,
                    c,
                    json!({"componentType": 5121, "normalized": true, "count": 4, "type": "VEC4"}),
                );
                attributes.insert("COLOR_0".into(), json!(a));
            }
            Some(true) => {
                let c: Vec<f32> = (0..4).flat_map(|i| [0.25 * i as f32, 0.5, 1.0]).collect();
                let a = add(
                    &mut bin,
                    f32s(&c),
                    json!({"componentType": 5126, "count": 4, "type": "VEC3"}),
                );
                attributes.insert("COLOR_0".into(), json!(a));
            }
            None => {}
        }
        if self.tangent {
            // Deliberately not the MikkTSpace answer, to see that the file's tangents are kept.
            let t = [0.0, 1.0, 0.0, -1.0].repeat(4);
            let a = add(
                &mut bin,
                f32s(&t),
                json!({"componentType": 5126, "count": 4, "type": "VEC4"}),
            );
            attributes.insert("TANGENT".into(), json!(a));
        }
        let idx: Vec<u8> = [0u16, 1, 2, 0, 2, 3]
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let indices = add(
            &mut bin,
            idx,
            json!({"componentType": 5123, "count": 6, "type": "SCALAR"}),
        );
        let image = match self.at {
            ImageAt::BufferView => {
                let v = add(&mut bin, self.image.clone(), serde_json::Value::Null);
                json!({"bufferView": v, "mimeType": "image/png", "name": "quad texture"})
            }
            ImageAt::DataUri => {
                json!({"uri": format!("data:image/png;base64,{}", base64(&self.image))})
            }
            ImageAt::File(name) => json!({"uri": name}),
        };
        while bin.len() % 4 != 0 {
            bin.push(0);
        }
        let buffer = if glb {
            json!({"byteLength": bin.len()})
        } else {
            json!({"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bin))})
        };
        let mut material = json!({
            "name": "quad",
            "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
            "occlusionTexture": {"index": 0},
            "alphaMode": "MASK",
            "alphaCutoff": 0.25
        });
        if self.normal_map {
            material["normalTexture"] = json!({"index": 0, "scale": 0.5});
        }
        let mut node = json!({"mesh": 0});
        if self.mirrored {
            node["scale"] = json!([-1.0, 1.0, 1.0]);
        }
        let doc = json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": [0]}],
            "nodes": [node],
            "meshes": [{"primitives": [{"attributes": attributes, "indices": indices, "material": 0}]}],
            "materials": [material, {"name": "unused occlusion", "occlusionTexture": {"index": 0}}],
            "textures": [{"source": 0, "sampler": 0}],
            "samplers": [{"magFilter": 9728, "wrapS": 33648, "wrapT": 33071}],
            "images": [image],
            "accessors": accessors,
            "bufferViews": views,
            "buffers": [buffer],
        });
        (doc, bin)
    }

    fn glb(&self) -> Vec<u8> {
        let (doc, bin) = self.build(true);
        let mut json = serde_json::to_vec(&doc).unwrap();
        while json.len() % 4 != 0 {
            json.push(b' ');
        }
        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut out = Vec::new();
        out.extend(b"glTF");
        out.extend(2u32.to_le_bytes());
        out.extend((total as u32).to_le_bytes());
        out.extend((json.len() as u32).to_le_bytes());
        out.extend(b"JSON");
        out.extend(json);
        out.extend((bin.len() as u32).to_le_bytes());
        out.extend(b"BIN\0");
        out.extend(bin);
        out
    }

    fn gltf(&self) -> Vec<u8> {
        serde_json::to_vec(&self.build(false).0).unwrap()
    }
}

/// A 2 × 2 image: red, green / blue, white (opaque).
fn rgbw() -> Vec<u8> {
    png(
        2,
        2,
        &[
            [255, 0, 0, 255],
            [0, 255, 0, 255],
            [0, 0, 255, 255],
            [255, 255, 255, 255],
        ],
    )
}

// ---------------------------------------------------------------------------------------------
// 4. Decoding from each source
// ---------------------------------------------------------------------------------------------

fn assert_rgbw(gt: &GpuTextures, what: &str) {
    let slot = gt.material_slots[0][SLOT_BASE_COLOR];
    let at = |u: f32, v: f32| gt.sample(slot, Vec2::new(u, v));
    assert_eq!(
        at(0.25, 0.25),
        Vec4::new(1.0, 0.0, 0.0, 1.0),
        "{what}: top left is red"
    );
    assert_eq!(
        at(0.75, 0.25),
        Vec4::new(0.0, 1.0, 0.0, 1.0),
        "{what}: top right is green"
    );
    assert_eq!(
        at(0.25, 0.75),
        Vec4::new(0.0, 0.0, 1.0, 1.0),
        "{what}: bottom left is blue"
    );
    assert_eq!(at(0.75, 0.75), Vec4::ONE, "{what}: bottom right is white");
}

/// The same 2 × 2 PNG read from a GLB bufferView, a data: URI and a file beside the .gltf
/// decodes to the same texels; the sampler (NEAREST, MIRRORED_REPEAT × CLAMP_TO_EDGE), the alpha
/// mode and the one occlusion warning are loaded; a JPEG decodes too.
#[test]
fn images_decode_from_buffer_view_data_uri_and_file() {
    let glb = Quad::new(rgbw(), ImageAt::BufferView).glb();
    let s = load_slice(&glb, "quad.glb", None).unwrap();
    assert!(matches!(s.images[0].source, ImageSource::Embedded(_)));
    assert_eq!(s.images[0].name.as_deref(), Some("quad texture"));
    assert_eq!(
        s.textures[0].sampler,
        Sampler {
            wrap_s: Wrap::MirroredRepeat,
            wrap_t: Wrap::ClampToEdge,
            mag_filter: Filter::Nearest,
            min_filter: None
        }
    );
    assert_eq!(s.materials[0].alpha_mode, AlphaMode::Mask);
    assert_eq!(s.materials[0].alpha_cutoff, 0.25);
    let occlusion: Vec<&String> = s
        .warnings
        .iter()
        .filter(|w| w.contains("occlusion"))
        .collect();
    assert_eq!(
        occlusion.len(),
        1,
        "one occlusion warning per scene: {:?}",
        s.warnings
    );
    assert!(occlusion[0].contains("materials[0]") && occlusion[0].contains("materials[1]"));
    assert_rgbw(&GpuTextures::new(&s, None, BIG).unwrap(), "bufferView");

    let gltf = Quad::new(rgbw(), ImageAt::DataUri).gltf();
    let s = load_slice(&gltf, "quad.gltf", None).unwrap();
    assert_rgbw(&GpuTextures::new(&s, None, BIG).unwrap(), "data URI");

    let dir = common::shared_temp_dir("texture");
    std::fs::write(dir.join("quad texture.png"), rgbw()).unwrap();
    let path = dir.join("quad.gltf");
    std::fs::write(
        &path,
        Quad::new(rgbw(), ImageAt::File("quad%20texture.png")).gltf(),
    )
    .unwrap();
    let s = pathlab::scene::gltf::load(&path).unwrap();
    assert_eq!(
        s.images[0].source,
        ImageSource::File(dir.join("quad texture.png"))
    );
    assert_rgbw(&GpuTextures::new(&s, None, BIG).unwrap(), "external file");
    // Loaded from memory without a folder, the path stays relative and `base_dir` places it.
    let bytes = std::fs::read(&path).unwrap();
    let s = load_slice(&bytes, "quad.gltf", None).unwrap();
    assert_eq!(
        s.images[0].source,
        ImageSource::File("quad texture.png".into())
    );
    assert_rgbw(&GpuTextures::new(&s, Some(&dir), BIG).unwrap(), "base_dir");
    // In the wrong folder the file is missing: an error naming the image, no panic.
    let e = GpuTextures::new(&s, Some(&dir.join("nowhere")), BIG)
        .unwrap_err()
        .to_string();
    assert!(e.contains("images[0]") && e.contains("quad.gltf"), "{e}");

    // JPEG (lossy: a flat colour comes back within 3/255 in sRGB).
    let jpg = jpeg(16, 8, [200, 100, 50]);
    let scene = texture_scene(
        vec![jpg],
        vec![(0, Sampler::default())],
        vec![Material {
            metallic_roughness_texture: tref(0, TextureTransform::default()),
            ..Material::default()
        }],
    );
    let gt = GpuTextures::new(&scene, None, BIG).unwrap();
    assert_eq!((gt.images[0].width, gt.images[0].height), (16, 8));
    let c = gt.sample(
        gt.material_slots[0][SLOT_METALLIC_ROUGHNESS],
        Vec2::new(0.4, 0.6),
    );
    let want = Vec4::new(200.0, 100.0, 50.0, 255.0) / 255.0;
    assert!(
        (c - want).abs().max_element() <= 3.0 / 255.0,
        "JPEG {c} vs {want}"
    );
}

/// The Khronos TextureCoordinateTest (embedded PNG) decodes, and its four quads' materials
/// share one slot.
#[test]
fn texture_coordinate_test_decodes() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/TextureCoordinateTest/glTF-Embedded/TextureCoordinateTest.gltf");
    let s = pathlab::scene::gltf::load(&path).unwrap();
    let gt = GpuTextures::new(&s, path.parent(), BIG).unwrap();
    assert_eq!(gt.images.len(), 1);
    let im = &gt.images[0];
    assert!(im.width > 1 && im.height > 1);
    // The sRGB table, then the image.
    assert_eq!(
        gt.texels.len() as u32,
        pathlab::texture::SRGB_TABLE as u32 + im.width * im.height
    );
    let slots: Vec<u32> = gt.material_slots[1..]
        .iter()
        .map(|m| m[SLOT_BASE_COLOR])
        .collect();
    assert!(
        slots.iter().all(|&s| s == slots[0] && s != NO_SLOT),
        "{slots:?}"
    );
    assert_eq!(gt.material_slots[0], [NO_SLOT; 4]);
}

// ---------------------------------------------------------------------------------------------
// 5. Limits
// ---------------------------------------------------------------------------------------------

/// A 64 × 64 and a 32 × 32 image in a binding of 2048 texels beside the sRGB table (256 entries,
/// `texture::SRGB_TABLE`): the larger is halved once,
/// with a warning naming it and both sizes, and the texels fit; flat colours survive the box
/// filter exactly.
#[test]
fn too_many_texels_halve_the_largest_image_with_a_warning() {
    let big = png(64, 64, &vec![[10, 20, 30, 255]; 64 * 64]);
    let small = png(32, 32, &vec![[90, 80, 70, 255]; 32 * 32]);
    let scene = texture_scene(
        vec![big, small],
        vec![(0, Sampler::default()), (1, Sampler::default())],
        vec![Material {
            metallic_roughness_texture: tref(0, TextureTransform::default()),
            normal_texture: tref(1, TextureTransform::default()),
            ..Material::default()
        }],
    );
    let table = pathlab::texture::SRGB_TABLE;
    let limit = (2048 + table as u64) * 4;
    let gt = GpuTextures::new(&scene, None, limit).unwrap();
    assert!(gt.texel_bytes() <= limit, "{} bytes", gt.texel_bytes());
    assert_eq!(gt.texels.len(), 2048 + table);
    assert_eq!((gt.images[0].width, gt.images[0].height), (32, 32));
    assert_eq!(
        (gt.images[0].decoded_width, gt.images[0].decoded_height),
        (64, 64)
    );
    assert_eq!(gt.warnings.len(), 1, "{:?}", gt.warnings);
    let w = &gt.warnings[0];
    assert!(
        w.contains("images[0]") && w.contains("64×64 to 32×32"),
        "{w}"
    );
    let c = gt.sample(
        gt.material_slots[0][SLOT_METALLIC_ROUGHNESS],
        Vec2::new(0.3, 0.9),
    );
    let want = Vec4::new(10.0, 20.0, 30.0, 255.0) / 255.0;
    assert!((c - want).abs().max_element() < 1e-6, "{c} vs {want}");
    // A binding too small for even one texel per image is an error, not a crash.
    assert!(GpuTextures::new(&scene, None, 4).is_err());
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

/// A PNG header declaring `width × height` RGBA8, with one tiny IDAT and IEND.
fn png_header(width: u32, height: u32) -> Vec<u8> {
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        out.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend(data);
        out.extend(&body);
        out.extend(crc32(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend(width.to_be_bytes());
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]);
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    chunk(b"IEND", &[]);
    out
}

/// PNGs declaring 65535 × 65535, or 4096 × 4096 in 60 bytes, are refused from the header with
/// an error naming the file and the image; loading alone does not decode them. A truncated PNG
/// and a GIF are errors naming the image too.
#[test]
fn absurd_declared_sizes_are_refused_naming_the_image() {
    for (w, h) in [(65535, 65535), (4096, 4096)] {
        let glb = Quad::new(png_header(w, h), ImageAt::BufferView).glb();
        let s = load_slice(&glb, "absurd.glb", None).expect("loading does not decode images");
        let e = GpuTextures::new(&s, None, BIG).unwrap_err().to_string();
        assert!(
            e.contains("absurd.glb") && e.contains("images[0]") && e.contains(&format!("{w}×{h}")),
            "{e}"
        );
    }
    // A real PNG cut short after its header: a decoding error naming the image.
    let mut cut = rgbw();
    cut.truncate(45);
    let glb = Quad::new(cut, ImageAt::BufferView).glb();
    let s = load_slice(&glb, "cut.glb", None).unwrap();
    let e = GpuTextures::new(&s, None, BIG).unwrap_err().to_string();
    assert!(e.contains("cut.glb") && e.contains("images[0]"), "{e}");
    // Not an image at all.
    let glb = Quad::new(b"GIF89a not really".to_vec(), ImageAt::BufferView).glb();
    let s = load_slice(&glb, "gif.glb", None).unwrap();
    let e = GpuTextures::new(&s, None, BIG).unwrap_err().to_string();
    assert!(e.contains("images[0]"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// 6. Loader: attributes and errors
// ---------------------------------------------------------------------------------------------

/// The world-space direction in which texture coordinate `k` (0: u, 1: v) grows on triangle
/// `t`, from its positions and TEXCOORD_0.
fn uv_gradient(s: &Scene, t: usize, k: usize) -> Vec3 {
    let p = s.positions[t];
    let uv = s.texcoords[t];
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (d1, d2) = (uv[1] - uv[0], uv[2] - uv[0]);
    let det = d1.x * d2.y - d2.x * d1.y;
    if k == 0 {
        (e1 * d2.y - e2 * d1.y) / det
    } else {
        (e2 * d1.x - e1 * d2.x) / det
    }
}

/// A flat normal-mapped quad without TANGENT gets MikkTSpace tangents: +X with w = −1 (UV v runs
/// along −Y: bitangent w·(n × t) = −Y); under a node that mirrors x, −X with w = +1; at every
/// corner the tangent follows u and the bitangent follows v in world space. A file's own
/// TANGENT is kept (transformed). Without a normal map no tangents are made.
#[test]
fn mikktspace_tangents_on_a_flat_quad() {
    for mirrored in [false, true] {
        let mut q = Quad::new(rgbw(), ImageAt::DataUri);
        q.normal_map = true;
        q.mirrored = mirrored;
        let s = load_slice(&q.gltf(), "mikk.gltf", None).unwrap();
        assert_eq!(s.materials[0].normal_scale, 0.5);
        assert_eq!(s.tangents.len(), s.triangle_count());
        let want = if mirrored {
            Vec4::new(-1.0, 0.0, 0.0, 1.0)
        } else {
            Vec4::new(1.0, 0.0, 0.0, -1.0)
        };
        for (t, corners) in s.tangents.iter().enumerate() {
            let (du, dv) = (uv_gradient(&s, t, 0), uv_gradient(&s, t, 1));
            for (k, &tan) in corners.iter().enumerate() {
                assert!(
                    (tan - want).abs().max_element() < 1e-5,
                    "mirrored {mirrored}: {tan}"
                );
                let n = s.normals[t][k];
                let bitangent = tan.w * n.cross(tan.truncate());
                assert!(tan.truncate().dot(du) > 0.0 && bitangent.dot(dv) > 0.0);
            }
        }
    }
    let mut q = Quad::new(rgbw(), ImageAt::DataUri);
    q.tangent = true;
    q.mirrored = true;
    let s = load_slice(&q.gltf(), "tangent.gltf", None).unwrap();
    for c in s.tangents.iter().flatten() {
        // (0, 1, 0, −1) through diag(−1, 1, 1): direction kept, handedness flipped.
        assert_eq!(*c, Vec4::new(0.0, 1.0, 0.0, 1.0));
    }
    let s = load_slice(
        &Quad::new(rgbw(), ImageAt::DataUri).gltf(),
        "plain.gltf",
        None,
    )
    .unwrap();
    assert!(s.tangents.is_empty() && s.colors.is_empty() && s.texcoords1.is_empty());
}

/// COLOR_0 as normalized u8 VEC4 and as float VEC3 (alpha 1), and TEXCOORD_1, land per corner;
/// the Khronos BoxVertexColors loads its colours.
#[test]
fn color_and_second_texcoord_are_loaded() {
    let mut q = Quad::new(rgbw(), ImageAt::DataUri);
    q.color = Some(false);
    q.uv1 = true;
    let s = load_slice(&q.gltf(), "colors.gltf", None).unwrap();
    let want = |i: usize| Vec4::from_array(Quad::COLORS[i].map(|c| c as f32 / 255.0));
    // Triangles (0, 1, 2) and (0, 2, 3).
    assert_eq!(
        s.colors,
        vec![[want(0), want(1), want(2)], [want(0), want(2), want(3)]]
    );
    assert_eq!(
        s.texcoords1[1],
        [
            Vec2::new(0.0, 0.0),
            Vec2::new(2.0, 3.0),
            Vec2::new(0.0, 3.0)
        ]
    );
    q.color = Some(true);
    let s = load_slice(&q.gltf(), "colors.gltf", None).unwrap();
    assert_eq!(s.colors[1][2], Vec4::new(0.75, 0.5, 1.0, 1.0));

    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/BoxVertexColors/glTF-Embedded/BoxVertexColors.gltf");
    let s = pathlab::scene::gltf::load(&path).unwrap();
    assert_eq!(s.colors.len(), s.triangle_count());
    let distinct: std::collections::BTreeSet<[u32; 4]> = s
        .colors
        .iter()
        .flatten()
        .map(|c| c.to_array().map(f32::to_bits))
        .collect();
    assert!(distinct.len() > 4, "{} distinct colours", distinct.len());
    assert!(s
        .colors
        .iter()
        .flatten()
        .all(|c| c.min_element() >= 0.0 && c.max_element() <= 1.0));
}

const ATTRIBUTE_KERNEL: &str = r#"
#import pathlab::texture::attributes::{surface_uv, surface_color, surface_tangent}
#import pathlab::texture::texture_slot_sample_at
@group(0) @binding(0) var<storage, read> queries: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> results: array<vec4<f32>>;

@compute @workgroup_size(64)
fn attribute_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&queries) {
        return;
    }
    let q = queries[i];
    let tri = bitcast<u32>(q.x);
    let b = q.yz;
    results[4u * i] = vec4<f32>(surface_uv(tri, 0u, b), surface_uv(tri, 1u, b));
    results[4u * i + 1u] = surface_color(tri, b);
    results[4u * i + 2u] = surface_tangent(tri, b);
    results[4u * i + 3u] = texture_slot_sample_at(bitcast<u32>(q.w), tri, b);
}
"#;

/// The WGSL `TriAttributes` has the Rust layout for all 8 combinations of optional fields, and
/// `TextureSlot` that of `GpuTextureSlot`; on a quad with TEXCOORD_1, COLOR_0 and tangents the
/// WGSL accessors return what the Rust twins do (10⁻⁶ relative + 10⁻⁶), and
/// `texture_slot_sample_at` samples through the slot's own TEXCOORD set.
#[test]
fn triangle_attributes_match_their_twins() {
    for bits in 0..8 {
        let layout = TriAttributeLayout {
            uv1: bits & 1 != 0,
            color: bits & 2 != 0,
            tangent: bits & 4 != 0,
        };
        let kernel = layout
            .apply(pathlab::shader::Composition::inline(
                "attributes",
                ATTRIBUTE_KERNEL,
            ))
            .compose()
            .unwrap();
        assert_eq!(
            kernel.struct_layout("TriAttributes"),
            Some((layout.members(), layout.offsets().stride)),
            "{layout:?}"
        );
        if bits == 0 || bits == 7 {
            println!(
                "test kernel with {layout:?}: {} bytes of composed WGSL",
                kernel.wgsl().unwrap().len()
            );
        }
        if bits == 0 {
            let slot = kernel.struct_layout("TextureSlot").unwrap();
            assert_eq!(slot.1 as usize, std::mem::size_of::<GpuTextureSlot>());
            let names: Vec<&str> = slot.0.iter().map(|(n, _)| n.as_str()).collect();
            assert_eq!(
                names,
                [
                    "axis_u", "axis_v", "origin", "texcoord", "flags", "offset", "width", "height",
                    "pad"
                ]
            );
            let offsets: Vec<usize> = slot.0.iter().map(|m| m.1 as usize).collect();
            use std::mem::offset_of;
            let rust = [
                offset_of!(GpuTextureSlot, axis_u),
                offset_of!(GpuTextureSlot, axis_v),
                offset_of!(GpuTextureSlot, origin),
                offset_of!(GpuTextureSlot, texcoord),
                offset_of!(GpuTextureSlot, flags),
                offset_of!(GpuTextureSlot, offset),
                offset_of!(GpuTextureSlot, width),
                offset_of!(GpuTextureSlot, height),
                offset_of!(GpuTextureSlot, pad),
            ];
            assert_eq!(offsets, rust);
            assert_eq!(
                offsets,
                [0, 8, 16, 24, 28, 32, 36, 40, 44],
                "the documented layout"
            );
        }
    }

    let mut q = Quad::new(rgbw(), ImageAt::BufferView);
    q.uv1 = true;
    q.color = Some(false);
    q.normal_map = true;
    let mut scene = load_slice(&q.glb(), "attributes.glb", None).unwrap();
    // The normal map reads TEXCOORD_1 through a transform, to exercise both.
    scene.materials[0].normal_texture = Some(TextureRef {
        texture: 0,
        texcoord: 1,
        transform: TextureTransform {
            offset: Vec2::new(0.1, 0.2),
            rotation: 0.3,
            scale: Vec2::new(0.5, 0.25),
            texcoord: Some(1),
        },
    });
    let gt = GpuTextures::new(&scene, None, BIG).unwrap();
    let attrs = TriAttributes::new(&scene, BIG).unwrap();
    assert_eq!(
        attrs.layout,
        TriAttributeLayout {
            uv1: true,
            color: true,
            tangent: true
        }
    );
    let ctx = common::ctx();
    let kernel = attrs
        .layout
        .apply(pathlab::shader::Composition::inline(
            "attributes",
            ATTRIBUTE_KERNEL,
        ))
        .compose()
        .unwrap();
    let pipeline = compute_pipeline(ctx, "attributes", &kernel, "attribute_main").unwrap();
    let mut queries = Vec::new();
    for k in 0..64 {
        let r = uniform4(50, k);
        let (mut u, mut v) = (r[0], r[1]);
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let slot = gt.material_slots[0][if k % 2 == 0 {
            SLOT_BASE_COLOR
        } else {
            SLOT_NORMAL
        }];
        queries.push((k as u32 % 2, Vec2::new(u, v), slot));
    }
    let q: Vec<[f32; 4]> = queries
        .iter()
        .map(|&(t, b, s)| [f32::from_bits(t), b.x, b.y, f32::from_bits(s)])
        .collect();
    let usage = wgpu::BufferUsages::empty();
    let q_buf = storage_buffer(ctx, "queries", bytemuck::cast_slice(&q), usage).unwrap();
    let a_buf =
        storage_buffer(ctx, "attributes", bytemuck::cast_slice(&attrs.words), usage).unwrap();
    let slots = storage_buffer(ctx, "slots", bytemuck::cast_slice(&gt.slots), usage).unwrap();
    let texels = storage_buffer(ctx, "texels", bytemuck::cast_slice(&gt.texels), usage).unwrap();
    let out = storage_buffer_zeroed(
        ctx,
        "results",
        (q.len() * 64) as u64,
        wgpu::BufferUsages::COPY_SRC,
    )
    .unwrap();
    run_once(
        ctx,
        &pipeline,
        0,
        &[
            (0, &q_buf),
            (1, &out),
            (BINDING_SLOTS, &slots),
            (BINDING_TEXELS, &texels),
            (BINDING_TRI_ATTRIBUTES, &a_buf),
        ],
        [1, 1, 1],
    )
    .unwrap();
    let gpu: Vec<Vec4> = read_pod::<[f32; 4]>(ctx, &out, q.len() * 4)
        .unwrap()
        .into_iter()
        .map(Vec4::from_array)
        .collect();
    let near = |a: Vec4, b: Vec4| (0..4).all(|c| close(a[c], b[c], 1e-6, 1e-6));
    for (k, &(tri, b, slot)) in queries.iter().enumerate() {
        let g = &gpu[4 * k..4 * k + 4];
        let uv0 = surface_uv(&scene, tri, 0, b);
        let uv1 = surface_uv(&scene, tri, 1, b);
        assert!(
            near(g[0], Vec4::new(uv0.x, uv0.y, uv1.x, uv1.y)),
            "{k}: uv {:?}",
            g[0]
        );
        assert!(
            near(g[1], surface_color(&scene, tri, b)),
            "{k}: colour {:?}",
            g[1]
        );
        assert!(
            near(g[2], surface_tangent(&scene, tri, b)),
            "{k}: tangent {:?}",
            g[2]
        );
        let set = gt.slots[slot as usize].texcoord;
        let want = gt.sample(slot, surface_uv(&scene, tri, set, b));
        assert!(
            near(g[3], want),
            "{k}: slot {slot} sample {:?} vs {want}",
            g[3]
        );
    }
}

/// Bad texture references are errors naming the file and the element, never panics.
#[test]
fn bad_texture_references_name_the_element() {
    let (doc, _) = Quad::new(rgbw(), ImageAt::DataUri).build(false);
    let case = |edit: &dyn Fn(&mut serde_json::Value), name: &str| -> String {
        let mut d = doc.clone();
        edit(&mut d);
        let bytes = serde_json::to_vec(&d).unwrap();
        match load_slice(&bytes, name, None) {
            Ok(s) => match GpuTextures::new(&s, None, BIG) {
                Ok(_) => panic!("{name} loaded and decoded"),
                Err(e) => e.to_string(),
            },
            Err(e) => e.to_string(),
        }
    };
    let e = case(
        &|d| d["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = json!(2),
        "texcoord.gltf",
    );
    assert!(
        e.contains("texcoord.gltf")
            && e.contains("materials[0].pbrMetallicRoughness.baseColorTexture")
            && e.contains("TEXCOORD_2"),
        "{e}"
    );
    let e = case(
        &|d| {
            d["materials"][0]["normalTexture"] =
                json!({"index": 0, "extensions": {"KHR_texture_transform": {"rotation": 1e39}}})
        },
        "transform.gltf",
    );
    assert!(
        e.contains("materials[0].normalTexture") && e.contains("finite"),
        "{e}"
    );
    let e = case(
        &|d| d["materials"][0]["emissiveTexture"] = json!({"index": 5}),
        "index.gltf",
    );
    assert!(
        e.contains("index.gltf") && e.contains("emissiveTexture"),
        "{e}"
    );
    let e = case(
        &|d| d["images"][0] = json!({"name": "nothing"}),
        "missing.gltf",
    );
    assert!(e.contains("missing.gltf") && e.contains("images[0]"), "{e}");
    let e = case(
        &|d| d["images"][0] = json!({"uri": "data:image/png;base64,!!!!"}),
        "base64.gltf",
    );
    assert!(e.contains("images[0]"), "{e}");
    let e = case(
        &|d| d["images"][0] = json!({"uri": "https://example.com/a.png"}),
        "http.gltf",
    );
    assert!(e.contains("images[0]") && e.contains("scheme"), "{e}");
}

/// The Khronos NormalTangentMirrorTest: its TANGENTs are loaded (unit xyz, w = ±1, both
/// handednesses present: the model mirrors its UVs on purpose), its three PNGs decode, and the
/// normal map slot is linear while the base colour slot is sRGB.
#[test]
fn normal_tangent_mirror_test_loads_tangents_and_decodes() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb");
    let s = pathlab::scene::gltf::load(&path).unwrap();
    assert_eq!(s.tangents.len(), s.triangle_count());
    let (mut left, mut right) = (0, 0);
    for t in s.tangents.iter().flatten() {
        assert!((t.truncate().length() - 1.0).abs() < 1e-4, "{t}");
        assert!(t.w == 1.0 || t.w == -1.0, "{t}");
        if t.w < 0.0 {
            left += 1
        } else {
            right += 1
        }
    }
    assert!(
        left > 0 && right > 0,
        "handedness: {left} left, {right} right"
    );
    let gt = GpuTextures::new(&s, path.parent(), BIG).unwrap();
    assert_eq!(gt.images.len(), 3);
    assert!(gt.images.iter().all(|i| i.width >= 64 && i.height >= 64));
    let ms = gt.material_slots[0];
    let flags = |k: usize| gt.slots[ms[k] as usize].flags;
    assert_ne!(flags(SLOT_BASE_COLOR) & pathlab::texture::FLAG_SRGB, 0);
    assert_eq!(flags(SLOT_NORMAL) & pathlab::texture::FLAG_SRGB, 0);
    assert_eq!(ms[pathlab::texture::SLOT_EMISSIVE], NO_SLOT);
}

/// Every fuzz-corpus glTF/GLB input that loads also goes through `GpuTextures::new` and
/// `TriAttributes::new` without a panic (errors are fine: they are the corpus' point).
#[test]
fn fuzz_corpus_inputs_never_panic_in_texture_preparation() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus-replay");
    let (mut loaded, mut textured) = (0, 0);
    for dir in ["gltf_json", "glb"] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        for f in files {
            let bytes = std::fs::read(&f).unwrap();
            let name = f.display().to_string();
            let Ok(scene) = load_slice(&bytes, &name, None) else {
                continue;
            };
            loaded += 1;
            textured += !scene.images.is_empty() as usize;
            let outcome = std::panic::catch_unwind(|| {
                let _ = GpuTextures::new(&scene, None, BIG);
                let _ = TriAttributes::new(&scene, BIG);
            });
            assert!(outcome.is_ok(), "{name} panicked");
        }
    }
    assert!(loaded > 0);
    println!("{loaded} corpus inputs loaded, {textured} with images");
}

/// KHR_texture_transform is read from a textureInfo (typed by the gltf crate) and from a
/// normalTextureInfo (its extension JSON), its texCoord overrides the textureInfo's, and a file
/// that requires the extension loads; the metallicRoughness and emissive references land in
/// their fields.
#[test]
fn texture_transforms_are_read_from_the_file() {
    let mut q = Quad::new(rgbw(), ImageAt::DataUri);
    q.uv1 = true;
    let (mut doc, _) = q.build(false);
    let ext = json!({"KHR_texture_transform": {
        "offset": [0.5, -0.25], "rotation": 0.75, "scale": [2.0, 3.0], "texCoord": 1
    }});
    doc["extensionsUsed"] = json!(["KHR_texture_transform"]);
    doc["extensionsRequired"] = json!(["KHR_texture_transform"]);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = ext.clone();
    doc["materials"][0]["pbrMetallicRoughness"]["metallicRoughnessTexture"] =
        json!({"index": 0, "texCoord": 1});
    doc["materials"][0]["emissiveTexture"] = json!({"index": 0});
    doc["materials"][0]["normalTexture"] =
        json!({"index": 0, "scale": 2.0, "texCoord": 0, "extensions": ext});
    let s = load_slice(&serde_json::to_vec(&doc).unwrap(), "transform.gltf", None).unwrap();
    let m = &s.materials[0];
    let want = TextureTransform {
        offset: Vec2::new(0.5, -0.25),
        rotation: 0.75,
        scale: Vec2::new(2.0, 3.0),
        texcoord: Some(1),
    };
    for (what, r) in [
        ("baseColor", m.base_color_texture),
        ("normal", m.normal_texture),
    ] {
        let r = r.unwrap();
        assert_eq!((r.texture, r.texcoord, r.transform), (0, 1, want), "{what}");
    }
    assert_eq!(m.normal_scale, 2.0);
    let mr = m.metallic_roughness_texture.unwrap();
    assert_eq!(
        (mr.texcoord, mr.transform),
        (1, TextureTransform::default())
    );
    assert_eq!(m.emissive_texture, Some(TextureRef::new(0)));
    // The slots carry the matrix and the set.
    let gt = GpuTextures::new(&s, None, BIG).unwrap();
    let slot = gt.slots[gt.material_slots[0][SLOT_BASE_COLOR] as usize];
    let [a, b, c] = want.columns();
    assert_eq!(
        (slot.axis_u, slot.axis_v, slot.origin, slot.texcoord),
        (a.to_array(), b.to_array(), c.to_array(), 1)
    );
}
