//! Textures, normal maps, vertex colours and alpha in rendered images (tests/texture.rs tests the
//! texture module on its own): each scene is a flat quad (y = 0, front +Y) under a camera at
//! height 0.5 looking straight down with a 90° field of view, shaded with the Lambert BSDF, so
//! that a pixel's expected value has a closed form.
//!
//! - **Lookups land where the sampler says**: in a uniform white sky at depth 2 every sample of
//!   a Lambertian pixel is exactly its base colour (camera → quad → sky), so with nearest
//!   filtering and texel edges on pixel edges, each pixel equals the texture's value at the
//!   pixel's centre (the texture module's Rust twin, itself checked against the glTF rules in
//!   tests/texture.rs) to f32 rounding: each wrap mode, a KHR_texture_transform, sRGB decoding,
//!   COLOR_0 × factor × texture, and an emissive texture seen directly.
//! - **Normal maps** turn the shading normal: under a directional light of illuminance E, a
//!   constant normal-map texel gives ρ/π · E · (m · L) with m the mapped normal computed here in
//!   f64 from the stored texel (exact to f32 rounding); also at normalTexture.scale 0.5.
//! - **MASK** cuts geometry out for camera and shadow rays: through the cut-out half of an
//!   occluder the floor is seen, lit where the light passes the cut-out and in the opaque
//!   half's shadow elsewhere (exact values per pixel).
//! - **BLEND** at alpha 0.5: the camera sees through half the time and the shadow ray passes
//!   half the time, so the floor's image mean is (1 − α)² of the lit value, within 4σ.

mod common;

use glam::{DVec3, Vec2, Vec3, Vec4};
use pathlab::integrator::Estimator;
use pathlab::light::Environment;
use pathlab::render::RenderSettings;
use pathlab::scene::{
    AlphaMode, Camera, Filter, Image, ImageSource, Material, PunctualKind, PunctualLight, Sampler,
    Scene, Texture, TextureRef, TextureTransform, Wrap,
};
use pathlab::stats::PixelStats;
use pathlab::texture::GpuTextures;

const SIZE: u32 = 16;

fn png(width: u32, height: u32, rgba: &[[u8; 4]]) -> Vec<u8> {
    let raw: Vec<u8> = rgba.iter().flatten().copied().collect();
    let img = image::RgbaImage::from_raw(width, height, raw).unwrap();
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

fn camera() -> Camera {
    Camera::look_at(
        Vec3::new(0.0, 0.5, 0.0),
        Vec3::ZERO,
        Vec3::Z,
        90f32.to_radians(),
    )
}

/// Where the camera ray through the centre of pixel (x, y) meets the plane y = `height`.
fn pixel_point(x: u32, y: u32, size: u32, height: f32) -> Vec3 {
    let c = camera();
    let ndc = (Vec2::new(x as f32 + 0.5, y as f32 + 0.5) / size as f32) * 2.0 - 1.0;
    let t = (c.yfov * 0.5).tan();
    let d = (c.forward + ndc.x * t * c.right() - ndc.y * t * c.up).normalize();
    c.position + d * ((height - c.position.y) / d.y)
}

/// The quad |x|, |z| ≤ `half` at height `y`, front +Y, TEXCOORD_0 = `uv_scale` · (x, z), with
/// material `material`, appended to `scene`.
fn push_plane(scene: &mut Scene, half: f32, y: f32, uv_scale: f32, material: u32) {
    let a = Vec3::new(-half, y, -half);
    let b = Vec3::new(-half, y, half);
    let c = Vec3::new(half, y, half);
    let d = Vec3::new(half, y, -half);
    scene.push_quad(a, b, c, d, material);
    let uv = |p: Vec3| Vec2::new(p.x, p.z) * uv_scale;
    let n = scene.texcoords.len();
    scene.texcoords[n - 2] = [uv(a), uv(b), uv(c)];
    scene.texcoords[n - 1] = [uv(a), uv(c), uv(d)];
}

fn textured(images: Vec<Vec<u8>>, samplers: Vec<Sampler>) -> Scene {
    let mut scene = Scene {
        name: "texture render test".into(),
        ..Default::default()
    };
    for (i, bytes) in images.into_iter().enumerate() {
        scene.images.push(Image {
            name: Some(format!("image{i}")),
            mime_type: None,
            source: ImageSource::Embedded(bytes.into()),
        });
    }
    for (i, sampler) in samplers.into_iter().enumerate() {
        scene.textures.push(Texture {
            name: None,
            uri: None,
            image: i as u32,
            sampler,
        });
    }
    scene.cameras.push(camera());
    scene
}

fn tref(texture: u32, transform: TextureTransform) -> Option<TextureRef> {
    Some(TextureRef {
        texture,
        texcoord: 0,
        transform,
    })
}

fn nearest(wrap: Wrap) -> Sampler {
    Sampler {
        wrap_s: wrap,
        wrap_t: wrap,
        mag_filter: Filter::Nearest,
        min_filter: None,
    }
}

fn white_material() -> Material {
    Material {
        base_color: Vec4::ONE,
        metallic: 0.0,
        roughness: 1.0,
        ..Default::default()
    }
}

fn render(scene: Scene, size: u32, max_depth: u32, spp: u64, seed: u32) -> PixelStats {
    render_with(scene, size, max_depth, spp, seed, false)
}

/// `general`: the BVH kernel instead of the brute-force one small scenes get.
fn render_with(
    scene: Scene,
    size: u32,
    max_depth: u32,
    spp: u64,
    seed: u32,
    general: bool,
) -> PixelStats {
    let p = common::prepare(scene);
    let s = RenderSettings {
        width: size,
        height: size,
        general_kernel: general,
        ..common::settings(size, max_depth, seed)
    };
    common::render(p, &s, Estimator::default(), spp)
}

/// The four texels of the 2 × 2 test image (sRGB-encoded RGBA).
const TEXELS: [[u8; 4]; 4] = [
    [255, 0, 0, 255],
    [0, 128, 0, 255],
    [0, 0, 64, 255],
    [200, 200, 200, 255],
];

#[test]
fn texture_lookups_land_where_the_sampler_says() {
    let image = png(2, 2, &TEXELS);
    let cases = [
        ("repeat", Wrap::Repeat, TextureTransform::default()),
        (
            "mirrored repeat",
            Wrap::MirroredRepeat,
            TextureTransform::default(),
        ),
        (
            "clamp to edge",
            Wrap::ClampToEdge,
            TextureTransform::default(),
        ),
        (
            "repeat, KHR_texture_transform",
            Wrap::Repeat,
            TextureTransform {
                offset: Vec2::new(0.25, 0.5),
                rotation: std::f32::consts::FRAC_PI_2,
                scale: Vec2::new(2.0, 1.0),
                texcoord: None,
            },
        ),
    ];
    for (k, (label, wrap, transform)) in cases.into_iter().enumerate() {
        let mut scene = textured(vec![image.clone()], vec![nearest(wrap)]);
        scene.materials.push(Material {
            base_color_texture: tref(0, transform),
            ..white_material()
        });
        // u, v = 2x, 2z: the visible square is (−1, 1)², 16 pixels of 0.125 each.
        push_plane(&mut scene, 2.0, 0.0, 2.0, 0);
        scene.bsdf = pathlab::bsdf::BsdfKind::Lambert;
        scene.environment = Some(Environment::constant(Vec3::ONE));
        let gt =
            GpuTextures::new(&scene, None, pathlab::texture::DEFAULT_MAX_BINDING_BYTES).unwrap();
        let slot = gt.material_slots[0][pathlab::texture::SLOT_BASE_COLOR];
        let stats = render(scene, SIZE, 2, 8, 10 + k as u32);
        let mut seen = std::collections::HashSet::new();
        for y in 0..SIZE {
            for x in 0..SIZE {
                let p = pixel_point(x, y, SIZE, 0.0);
                let want = gt.sample(slot, Vec2::new(p.x, p.z) * 2.0);
                let got = stats.mean[(y * SIZE + x) as usize];
                for c in 0..3 {
                    assert!(
                        (got[c] - want[c]).abs() <= 1e-5,
                        "{label}: pixel ({x}, {y}) at uv {:?} channel {c}: {} vs {}",
                        Vec2::new(p.x, p.z) * 2.0,
                        got[c],
                        want[c]
                    );
                }
                seen.insert(want.to_array().map(f32::to_bits));
            }
        }
        // Every texel shows somewhere (the wrap mode did not pin one colour everywhere).
        assert_eq!(seen.len(), 4, "{label}: texels seen {seen:?}");
    }
    // sRGB decoding, by the formula: the green texel's 128 is 0.2158605 linear.
    let mut scene = textured(vec![png(1, 1, &[TEXELS[1]])], vec![nearest(Wrap::Repeat)]);
    scene.materials.push(Material {
        base_color_texture: tref(0, TextureTransform::default()),
        ..white_material()
    });
    push_plane(&mut scene, 2.0, 0.0, 2.0, 0);
    scene.bsdf = pathlab::bsdf::BsdfKind::Lambert;
    scene.environment = Some(Environment::constant(Vec3::ONE));
    let stats = render(scene, 4, 2, 8, 20);
    let srgb = |c: f64| {
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let want = srgb(128.0 / 255.0);
    for m in &stats.mean {
        assert!(
            (m[1] as f64 - want).abs() < 2e-6,
            "green {} vs {want}",
            m[1]
        );
        assert_eq!(m[0], 0.0);
    }
}

#[test]
fn vertex_colours_and_emissive_textures_shade() {
    // COLOR_0 × base colour factor × texture, per corner colour constant over each triangle
    // pair so that every pixel has one value.
    let mut scene = textured(
        vec![png(1, 1, &[[255, 128, 255, 255]])],
        vec![nearest(Wrap::Repeat)],
    );
    scene.materials.push(Material {
        base_color: Vec4::new(0.5, 1.0, 1.0, 1.0),
        base_color_texture: tref(0, TextureTransform::default()),
        ..white_material()
    });
    push_plane(&mut scene, 2.0, 0.0, 1.0, 0);
    let colour = Vec4::new(1.0, 0.5, 0.25, 1.0);
    scene.colors = vec![[colour; 3]; 2];
    scene.bsdf = pathlab::bsdf::BsdfKind::Lambert;
    scene.environment = Some(Environment::constant(Vec3::ONE));
    let stats = render(scene, 4, 2, 8, 30);
    let g = 0.2158605f32; // sRGB 128
    let want = [0.5 * 1.0, 1.0 * 0.5 * g, 1.0 * 0.25];
    for m in &stats.mean {
        for c in 0..3 {
            assert!(
                (m[c] - want[c]).abs() < 2e-6,
                "channel {c}: {} vs {}",
                m[c],
                want[c]
            );
        }
    }

    // An emissive texture seen directly (depth 1): emission factor × the decoded texel.
    let image = png(2, 2, &TEXELS);
    let mut scene = textured(vec![image], vec![nearest(Wrap::Repeat)]);
    scene.materials.push(Material {
        base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
        emission: Vec3::splat(3.0),
        emissive_texture: tref(0, TextureTransform::default()),
        ..white_material()
    });
    push_plane(&mut scene, 2.0, 0.0, 2.0, 0);
    scene.bsdf = pathlab::bsdf::BsdfKind::Lambert;
    scene.collect_area_lights();
    let gt = GpuTextures::new(&scene, None, pathlab::texture::DEFAULT_MAX_BINDING_BYTES).unwrap();
    let slot = gt.material_slots[0][pathlab::texture::SLOT_EMISSIVE];
    let stats = render(scene, SIZE, 1, 8, 31);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let p = pixel_point(x, y, SIZE, 0.0);
            let want = gt.sample(slot, Vec2::new(p.x, p.z) * 2.0) * 3.0;
            let got = stats.mean[(y * SIZE + x) as usize];
            for c in 0..3 {
                assert!(
                    (got[c] - want[c]).abs() <= 1e-5 * want[c].max(1.0),
                    "emissive pixel ({x}, {y}) channel {c}: {} vs {}",
                    got[c],
                    want[c]
                );
            }
        }
    }
}

#[test]
fn normal_maps_turn_the_shading_normal() {
    // Tangent-space normal (sin φ, 0, cos φ), stored as linear RGB8.
    let phi = 20f64.to_radians();
    let enc = |c: f64| ((c + 1.0) * 0.5 * 255.0).round() as u8;
    let texel = [enc(phi.sin()), enc(0.0), enc(phi.cos()), 255];
    // The light points along −L, L = (sin ψ, cos ψ, 0) at ψ = 30° from the normal.
    let psi = 30f64.to_radians();
    let l = DVec3::new(psi.sin(), psi.cos(), 0.0);
    let e = 2.0;
    for (k, scale) in [1.0f32, 0.5].into_iter().enumerate() {
        let mut scene = textured(vec![png(1, 1, &[texel])], vec![nearest(Wrap::Repeat)]);
        scene.materials.push(Material {
            normal_texture: tref(0, TextureTransform::default()),
            normal_scale: scale,
            ..white_material()
        });
        push_plane(&mut scene, 2.0, 0.0, 2.0, 0);
        // u grows along +x, v along +z: tangent +X; bitangent w · (n × t) = w · (−Z) must be
        // +Z (the direction v grows), so w = −1.
        scene.tangents = vec![[Vec4::new(1.0, 0.0, 0.0, -1.0); 3]; 2];
        scene.bsdf = pathlab::bsdf::BsdfKind::Lambert;
        scene.punctual_lights.push(PunctualLight {
            name: None,
            kind: PunctualKind::Directional,
            intensity: Vec3::splat(e as f32),
            position: Vec3::ZERO,
            direction: (-l).as_vec3(),
            range: None,
        });
        let stats = render(scene, 4, 2, 8, 40 + k as u32);
        // The mapped normal from the stored texel: t · (c.x s) + b · (c.y s) + n · c.z.
        let c = DVec3::new(texel[0] as f64, texel[1] as f64, texel[2] as f64) / 255.0 * 2.0
            - DVec3::ONE;
        let s = scale as f64;
        let m = (DVec3::X * (c.x * s) + DVec3::Z * (c.y * s) + DVec3::Y * c.z).normalize();
        let want = e / std::f64::consts::PI * m.dot(l);
        let flat = e / std::f64::consts::PI * l.y;
        assert!((want - flat).abs() > 0.05 * flat, "the map must matter");
        for px in &stats.mean {
            assert!(
                (px[0] as f64 - want).abs() < 1e-5 * want,
                "scale {scale}: {} vs {want} (unmapped {flat})",
                px[0]
            );
        }
    }
}

/// A white floor (y = 0) under an occluder quad at height 0.25 whose left half (x < 0) is cut
/// out (texture alpha 0) and whose right half is opaque and black, lit by a directional light
/// slanted 45° toward −x: floor points with x < −0.25 are lit through the cut-out; those with
/// −0.25 < x < 0 lie in the opaque half's shadow; the camera sees the floor through the
/// cut-out half (x < 0 in the image) and the black occluder elsewhere.
fn occluder_scene(alpha_mode: AlphaMode, base_alpha: f32, textured_alpha: bool) -> Scene {
    let cut = [0, 0, 0, 0];
    let opaque = [0, 0, 0, 255];
    let image = png(2, 1, &[cut, opaque]);
    let mut scene = textured(
        vec![image],
        vec![Sampler {
            wrap_s: Wrap::ClampToEdge,
            wrap_t: Wrap::ClampToEdge,
            mag_filter: Filter::Nearest,
            min_filter: None,
        }],
    );
    scene.materials.push(white_material());
    scene.materials.push(Material {
        base_color: Vec4::new(0.0, 0.0, 0.0, base_alpha),
        base_color_texture: textured_alpha.then_some(TextureRef {
            texture: 0,
            texcoord: 0,
            transform: TextureTransform::default(),
        }),
        alpha_mode,
        alpha_cutoff: 0.5,
        ..white_material()
    });
    push_plane(&mut scene, 4.0, 0.0, 1.0, 0);
    // u = x + 0.5 over |x| ≤ 0.5 … clamped beyond: u < 0.5 (x < 0) reads the cut-out texel.
    push_plane(&mut scene, 4.0, 0.25, 0.5, 1);
    let n = scene.texcoords.len();
    for t in &mut scene.texcoords[n - 2..] {
        for uv in t.iter_mut() {
            *uv = Vec2::new(uv.x + 0.5, 0.5);
        }
    }
    scene.bsdf = pathlab::bsdf::BsdfKind::Lambert;
    scene.punctual_lights.push(PunctualLight {
        name: None,
        kind: PunctualKind::Directional,
        intensity: Vec3::splat(2.0),
        position: Vec3::ZERO,
        direction: Vec3::new(-1.0, -1.0, 0.0).normalize(),
        range: None,
    });
    scene
}

#[test]
fn mask_cut_outs_let_camera_and_shadow_rays_through() {
    const N: u32 = 32;
    // Both ray casters: brute force (this small scene's own kernel) and the BVH.
    for general in [false, true] {
        mask_check(render_with(
            occluder_scene(AlphaMode::Mask, 1.0, true),
            N,
            2,
            8,
            50,
            general,
        ));
    }
}

fn mask_check(stats: PixelStats) {
    const N: u32 = 32;
    let lit = 2.0 / std::f32::consts::PI * std::f32::consts::FRAC_1_SQRT_2;
    let (mut n_lit, mut n_shadow, mut n_occluder) = (0, 0, 0);
    for y in 0..N {
        for x in 0..N {
            // What the pixel's centre sees; pixels within one pixel of an edge are skipped.
            let at_occluder = pixel_point(x, y, N, 0.25);
            let at_floor = pixel_point(x, y, N, 0.0);
            let margin = 2.0 / N as f32;
            let want = if at_occluder.x > margin * 0.5 {
                n_occluder += 1;
                0.0
            } else if at_occluder.x < -margin * 0.5 && at_floor.x < -0.25 - margin {
                n_lit += 1;
                lit
            } else if at_occluder.x < -margin * 0.5 && at_floor.x > -0.25 + margin {
                n_shadow += 1;
                0.0
            } else {
                continue;
            };
            let got = stats.mean[(y * N + x) as usize][0];
            assert!(
                (got - want).abs() <= 1e-5,
                "pixel ({x}, {y}), floor x = {}: {got} vs {want}",
                at_floor.x
            );
        }
    }
    assert!(
        n_lit > 50 && n_shadow > 50 && n_occluder > 200,
        "{n_lit} {n_shadow} {n_occluder}"
    );
}

#[test]
fn blend_at_half_alpha_passes_half_the_light_each_way() {
    const N: u32 = 32;
    // No texture: alpha 0.5 everywhere (the factor), so every floor pixel under the occluder
    // has expectation (1 − α)² · lit: the camera ray passes with 1 − α and so does the shadow
    // ray (independent decisions: another ray, another hash).
    for general in [false, true] {
        let stats = render_with(
            occluder_scene(AlphaMode::Blend, 0.5, false),
            N,
            2,
            256,
            60,
            general,
        );
        blend_check(stats, general);
    }
}

fn blend_check(stats: PixelStats, general: bool) {
    const N: u32 = 32;
    let lit = 2.0 / std::f64::consts::PI * std::f64::consts::FRAC_1_SQRT_2;
    let want = 0.25 * lit;
    let (mut sum, mut var, mut n) = (0.0f64, 0.0f64, 0usize);
    for y in 0..N {
        for x in 0..N {
            // Pixels whose floor point's light path crosses the occluder plane within |x| ≤ 4.
            let f = pixel_point(x, y, N, 0.0);
            if f.x.abs() > 0.4 || f.z.abs() > 0.4 {
                continue;
            }
            let i = (y * N + x) as usize;
            sum += stats.mean[i][0] as f64;
            var += stats.variance[i][0] as f64;
            n += 1;
        }
    }
    let mean = sum / n as f64;
    // `variance` is the per-sample variance: the pixel mean's is variance / spp.
    let se = (var / stats.n as f64).sqrt() / n as f64;
    assert!(
        (mean - want).abs() <= 4.0 * se,
        "BLEND floor (general kernel {general}): {mean} ± {se}, expected {want} = (1 − 0.5)² × {lit}"
    );
    // The estimate is not degenerate: both outcomes occur.
    assert!(se > 0.0 && mean > 0.1 * want);
}
