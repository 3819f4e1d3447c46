//! The environment light (src/light/environment.rs, shaders/light/environment.wgsl) on lavapipe:
//! a constant environment against exact values, an importance-sampled map against f64
//! quadrature and its own histogram, and the map combined with area lights by next-event
//! estimation. Statistical checks: within 4 standard errors of the image mean (fixed seeds);
//! χ² at α = 10⁻⁴.

mod common;

use glam::{Vec2, Vec3};
use pathlab::integrator::Estimator;
use pathlab::light::{EnvMap, EnvSource, Environment};
use pathlab::render::{PreparedScene, RenderSettings, Renderer};
use pathlab::scene::builtin::{furnace_sphere, plane_under_rect_light, RectLightSetup};
use pathlab::scene::{Camera, Scene};
use pathlab::stats::PixelStats;
use std::f64::consts::PI;

const ALBEDO: f32 = 0.5;

/// A convex sphere (20 · 4² flat facets facing out) of albedo 0.5, seen from outside.
fn convex_sphere() -> Scene {
    let inward = furnace_sphere(ALBEDO, 0.0, 2);
    let mut scene = Scene {
        name: "convex sphere".into(),
        materials: inward.materials.clone(),
        ..Default::default()
    };
    for p in &inward.positions {
        scene.push_triangle([p[0], p[2], p[1]], 0);
    }
    scene.cameras.push(Camera::look_at(
        Vec3::new(0.0, 0.0, 3.0),
        Vec3::ZERO,
        Vec3::Y,
        50f32.to_radians(),
    ));
    scene.collect_area_lights();
    scene
}

/// The 20 × 20 plane of albedo 0.5 seen from above (camera at height 0.5, looking down), with
/// the 1 × 1 light of radiance 10 at height 1 emitting (`lit`) or black.
fn plane(lit: bool) -> Scene {
    let setup = RectLightSetup {
        radiance: if lit { 10.0 } else { 0.0 },
        ..Default::default()
    };
    let mut s = plane_under_rect_light(&setup);
    if !lit {
        s.materials[1].emission = Vec3::ZERO;
        s.collect_area_lights();
    }
    s
}

fn with_env(mut scene: Scene, env: Environment) -> Scene {
    scene.environment = Some(env);
    scene
}

fn map_env(map: EnvMap) -> Environment {
    Environment {
        source: EnvSource::Map(map),
        ..Environment::constant(Vec3::ONE)
    }
}

fn render(scene: Scene, size: u32, spp: u64, seed: u32) -> PixelStats {
    let p = common::prepare(scene);
    let s = RenderSettings {
        ..common::settings(size, 8, seed)
    };
    common::render(p, &s, Estimator::default(), spp)
}

/// Writes `texels` as a Radiance .hdr file and loads it back (the loader under test); the
/// returned map holds the file's RGBE-rounded values, which the expectations use.
fn hdr_map(name: &str, width: u32, height: u32, texels: &[Vec3]) -> EnvMap {
    let dir = common::shared_temp_dir("environment");
    let path = dir.join(format!("{name}.hdr"));
    let pixels: Vec<image::Rgb<f32>> = texels.iter().map(|t| image::Rgb(t.to_array())).collect();
    let file = std::fs::File::create(&path).unwrap();
    image::codecs::hdr::HdrEncoder::new(std::io::BufWriter::new(file))
        .encode(&pixels, width as usize, height as usize)
        .unwrap();
    let map = EnvMap::load(&path).unwrap();
    assert_eq!((map.width, map.height), (width, height));
    map
}

/// Radiance leaving a diffuse plane (normal +Y, albedo 0.5, nothing above it) under `map`, by
/// exact integration of cos θ over each texel: ρ/π · Σ L · Δφ · (sin²θ₁ − sin²θ₀)/2, upper
/// hemisphere only (rows end at the horizon for an even height).
fn plane_radiance(map: &EnvMap) -> f64 {
    let (w, h) = (map.width as usize, map.height as usize);
    let dphi = 2.0 * PI / w as f64;
    let mut e = 0.0;
    for j in 0..h / 2 {
        let (t0, t1) = (PI * j as f64 / h as f64, PI * (j + 1) as f64 / h as f64);
        let band = dphi * (t1.sin().powi(2) - t0.sin().powi(2)) / 2.0;
        for i in 0..w {
            e += map.texels[j * w + i].x as f64 * band;
        }
    }
    ALBEDO as f64 / PI * e
}

#[test]
fn convex_sphere_in_a_white_environment_reflects_exactly_its_albedo() {
    // Every path: camera → facet → leaves the (convex) sphere → environment of radiance 1, so
    // each sample of a sphere pixel is 0.5 · 1 exactly, and a background pixel 1 exactly.
    let stats = render(
        with_env(convex_sphere(), Environment::constant(Vec3::ONE)),
        32,
        16,
        1,
    );
    let px = |x: usize, y: usize| stats.mean[y * 32 + x][0];
    assert_eq!(px(16, 16), ALBEDO, "a sphere pixel");
    assert_eq!(px(0, 0), 1.0, "a background pixel");
    for m in &stats.mean {
        assert!(
            m[0] >= ALBEDO - 1e-6 && m[0] <= 1.0 + 1e-6,
            "{m:?} is not between the sphere's 0.5 and the sky's 1"
        );
    }
    // Without the background the sky is black to the camera and still lights the sphere.
    let env = Environment {
        background: false,
        ..Environment::constant(Vec3::splat(2.0))
    };
    let stats = render(with_env(convex_sphere(), env), 32, 16, 1);
    assert_eq!(stats.mean[16 * 32 + 16][0], 2.0 * ALBEDO);
    assert_eq!(stats.mean[0][0], 0.0);
}

#[test]
fn one_bright_texel_converges_to_its_direct_light() {
    let (w, h) = (32, 16);
    let mut texels = vec![Vec3::ZERO; (w * h) as usize];
    texels[(3 * w + 5) as usize] = Vec3::splat(50.0);
    let map = hdr_map("one-texel", w, h, &texels);
    let want = plane_radiance(&map);
    let stats = render(with_env(common::bare_plane(), map_env(map)), 32, 64, 2);
    let (mean, se) = stats.image_mean(0);
    assert!(
        (mean - want).abs() <= 4.0 * se,
        "plane under one texel: {mean} ± {se}, expected {want}"
    );
    // Importance sampling finds the texel with every light sample: the error is small.
    assert!(se < 0.01 * want, "standard error {se} of {want}");
}

#[test]
fn a_varied_map_lights_a_plane_as_quadrature_says() {
    let (w, h) = (64, 32);
    let texels: Vec<Vec3> = (0..w * h)
        .map(|i| {
            let x = pathlab::sampler::independent::pcg4d([i, 7, 0, 0])[0];
            let v = (x >> 8) as f32 / (1u32 << 24) as f32;
            // Some black texels, some bright ones.
            Vec3::splat(if v < 0.2 { 0.0 } else { 3.0 * v * v })
        })
        .collect();
    let map = hdr_map("varied", w, h, &texels);
    let want = plane_radiance(&map);
    let env = Environment {
        rotate_degrees: 37.0,
        ..map_env(map)
    };
    let stats = render(with_env(common::bare_plane(), env), 32, 64, 3);
    let (mean, se) = stats.image_mean(0);
    assert!(
        (mean - want).abs() <= 4.0 * se,
        "plane under a varied map: {mean} ± {se}, expected {want}"
    );
}

#[test]
fn area_light_and_environment_map_add_up() {
    // E[light + map] = E[light alone] + E[map alone, the light's quad as an occluder]: next-event
    // estimation picks between them by power and MIS weights each against cosine sampling.
    let (w, h) = (16, 8);
    let texels: Vec<Vec3> = (0..w * h)
        .map(|i| Vec3::splat(0.5 + (i % 5) as f32 * 0.3))
        .collect();
    let map = hdr_map("add-up", w, h, &texels);
    let both = render(with_env(plane(true), map_env(map.clone())), 32, 64, 4);
    let light = render(plane(true), 32, 64, 5);
    let sky = render(with_env(plane(false), map_env(map)), 32, 64, 6);
    let (b, sb) = both.image_mean(0);
    let (l, sl) = light.image_mean(0);
    let (s, ss) = sky.image_mean(0);
    let se = (sb * sb + sl * sl + ss * ss).sqrt();
    assert!(
        (b - (l + s)).abs() <= 4.0 * se,
        "light and map together {b} ± {sb}; apart {l} ± {sl} + {s} ± {ss}"
    );
}

// ---------------------------------------------------------------------------------------------
// The WGSL sampler against its own density and the Rust twin
// ---------------------------------------------------------------------------------------------

const SAMPLE_KERNEL: &str = r#"
#import pathlab::light::environment::{env_sample, env_pdf}
#import pathlab::render::common::{params, params_buffer}
@group(0) @binding(0) var<storage, read> us: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn sample_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    // The kernels read the parameters from a private copy each entry point makes.
    params = params_buffer;
    let i = gid.x;
    if i >= arrayLength(&us) {
        return;
    }
    let s = env_sample(us[i]);
    out[2u * i] = vec4<f32>(s.dir, s.pdf);
    // The density the path tracer's MIS evaluates at that direction (times the choice).
    out[2u * i + 1u] = vec4<f32>(s.radiance.x, env_pdf(s.dir), params.env_light_prob, 0.0);
}
"#;

#[test]
fn map_sampling_draws_from_the_density_it_reports() {
    use pathlab::gpu::util::{read_pod, storage_buffer, storage_buffer_zeroed};
    use pathlab::shader::Composition;
    let ctx = common::ctx();
    let (w, h) = (16u32, 8u32);
    let texels: Vec<Vec3> = (0..w * h)
        .map(|i| {
            let x = pathlab::sampler::independent::pcg4d([i, 11, 0, 0])[0];
            let v = (x >> 8) as f32 / (1u32 << 24) as f32;
            Vec3::splat(if v < 0.15 { 0.0 } else { v * 4.0 })
        })
        .collect();
    let map = EnvMap {
        name: "random".into(),
        width: w,
        height: h,
        texels,
    };
    let rotation = 40f32.to_radians();
    let n = 400_000usize;
    let us: Vec<[f32; 4]> = (0..n)
        .map(|i| {
            let r = pathlab::sampler::independent::pcg4d([i as u32, 3, 5, 7]);
            r.map(|x| (x >> 8) as f32 / (1u32 << 24) as f32)
        })
        .collect();

    let kernel = Composition::inline("env sampling", SAMPLE_KERNEL)
        .flag("ENV", true)
        .flag("ENV_MAP", true)
        .compose()
        .unwrap();
    let pipeline =
        pathlab::gpu::util::compute_pipeline(ctx, "env sampling", &kernel, "sample_main").unwrap();
    let gpu_texels = map.gpu_texels(1.0);
    let params = pathlab::render::kernel::Params {
        env_width: w,
        env_height: h,
        env_rotation: rotation,
        env_light_prob: 0.5,
        ..Default::default()
    };
    let usage = wgpu::BufferUsages::empty();
    let in_buf = storage_buffer(ctx, "uniforms", bytemuck::cast_slice(&us), usage).unwrap();
    let out_buf = storage_buffer_zeroed(
        ctx,
        "samples",
        (n * 32) as u64,
        wgpu::BufferUsages::COPY_SRC,
    )
    .unwrap();
    let tex_buf =
        storage_buffer(ctx, "env texels", bytemuck::cast_slice(&gpu_texels), usage).unwrap();
    let params_buf = wgpu::util::DeviceExt::create_buffer_init(
        &ctx.device,
        &wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::STORAGE,
        },
    );
    let bind = |group: u32, entries: &[(u32, &wgpu::Buffer)]| {
        let entries: Vec<wgpu::BindGroupEntry> = entries
            .iter()
            .map(|&(binding, b)| wgpu::BindGroupEntry {
                binding,
                resource: b.as_entire_binding(),
            })
            .collect();
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(group),
            entries: &entries,
        })
    };
    let g0 = bind(0, &[(0, &in_buf), (1, &out_buf), (5, &tex_buf)]);
    let g1 = bind(1, &[(0, &params_buf)]);
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &g0, &[]);
        pass.set_bind_group(1, &g1, &[]);
        pass.dispatch_workgroups(n.div_ceil(64) as u32, 1, 1);
    }
    ctx.queue.submit([enc.finish()]);
    let out: Vec<[f32; 4]> = read_pod(ctx, &out_buf, 2 * n).unwrap();

    let weights = map.weights();
    let total: f64 = weights.iter().sum();
    let mut observed = vec![0u64; (w * h) as usize];
    let mut worst_pdf = 0.0f64;
    let mut border = 0usize;
    for k in 0..n {
        let [x, y, z, pdf] = out[2 * k];
        let [radiance, mis_pdf, prob, _] = out[2 * k + 1];
        let d = Vec3::new(x, y, z);
        assert!(
            (d.length() - 1.0).abs() < 1e-5,
            "sample {k}: {d} is not unit"
        );
        let t = map.texel_of(d, rotation);
        observed[t] += 1;
        // On a texel's border f32 rounding (of the sample, or of either side's lookup) may put
        // the direction in a neighbour.
        // At a pole (sin θ rounds to 0) the sampler gives no sample: pdf 0.
        if pdf == 0.0
            || map.texels[t].x != radiance
            || ((mis_pdf as f64) - prob as f64 * pdf as f64).abs() > 1e-4 * mis_pdf as f64
        {
            border += 1;
            continue;
        }
        assert!(weights[t] > 0.0, "sample {k} in black texel {t}");
        let want = map.pdf(d, rotation);
        worst_pdf = worst_pdf.max(((pdf as f64 - want) / want).abs());
    }
    // env_pdf (what MIS evaluates) is the choice times the sampled density everywhere else.
    assert!(
        border <= n / 1000,
        "{border} of {n} samples fell across a texel border"
    );
    assert!(
        worst_pdf < 1e-3,
        "WGSL pdf differs from the Rust twin by {worst_pdf}"
    );
    // Over texels (by the Rust twin's lookup) against N · pmf; black texels must get none.
    let expected: Vec<f64> = weights.iter().map(|w| n as f64 * w / total).collect();
    common::chi2::chi2_test("environment map sampling", n, &observed, &expected);
}

#[test]
fn map_density_integrates_to_one_and_uv_round_trips() {
    let map = EnvMap {
        name: "gradient".into(),
        width: 24,
        height: 12,
        texels: (0..24 * 12)
            .map(|i| Vec3::splat(((i % 24) as f32 + 1.0) * ((i / 24) as f32 + 0.5)))
            .collect(),
    };
    let rotation = 1.3;
    // Midpoint quadrature on a 720 × 1440 (θ, φ) grid.
    let (nt, np) = (720, 1440);
    let mut integral = 0.0;
    for i in 0..nt {
        let theta = PI * (i as f64 + 0.5) / nt as f64;
        for j in 0..np {
            let phi = 2.0 * PI * (j as f64 + 0.5) / np as f64;
            let d = Vec3::new(
                (theta.sin() * phi.cos()) as f32,
                theta.cos() as f32,
                (theta.sin() * phi.sin()) as f32,
            );
            integral +=
                map.pdf(d, rotation) * theta.sin() * (PI / nt as f64) * (2.0 * PI / np as f64);
        }
    }
    assert!((integral - 1.0).abs() < 2e-3, "∫ pdf dω = {integral}");
    for (u, v) in [(0.1f32, 0.2f32), (0.6, 0.7), (0.95, 0.5), (0.01, 0.99)] {
        let d = pathlab::light::environment::uv_to_direction(u, v, rotation);
        let (u2, v2) = pathlab::light::environment::direction_to_uv(d, rotation);
        assert!(
            (u - u2).abs() < 1e-5 && (v - v2).abs() < 1e-5,
            "({u}, {v}) → ({u2}, {v2})"
        );
    }
    // Halving keeps the mean radiance.
    let mut small = map.clone();
    assert_eq!(small.fit(24 * 12 / 4), 1);
    let mean =
        |m: &EnvMap| m.texels.iter().map(|t| t.x as f64).sum::<f64>() / m.texels.len() as f64;
    assert!((mean(&small) - mean(&map)).abs() < 1e-4 * mean(&map));
    let _ = Vec2::ZERO;
}

#[test]
fn direct_and_irradiance_integrators_refuse_an_environment() {
    let p: &'static PreparedScene<'static> =
        common::prepare(with_env(plane(true), Environment::constant(Vec3::ONE)));
    let camera = p.scene.camera(None).unwrap();
    for name in ["direct", "irradiance"] {
        let estimator = Estimator {
            integrator: name.parse().unwrap(),
            ..Default::default()
        };
        let err = Renderer::with_estimator(p, &camera, &common::settings(8, 2, 0), estimator)
            .err()
            .unwrap_or_else(|| panic!("{name} accepted an environment"));
        assert!(format!("{err:#}").contains("environment"), "{err:#}");
    }
}

#[test]
fn a_map_header_that_declares_too_much_is_refused_before_decoding() {
    let dir = common::shared_temp_dir("environment");
    let cases: [(&str, &[u8], &str); 4] = [
        // 8000² texels claimed by a 60-byte file, and 30000² beyond any file.
        (
            "huge.hdr",
            b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 8000 +X 8000\n\x01\x02",
            "texels per byte",
        ),
        (
            "vast.hdr",
            b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 30000 +X 30000\n",
            "at most",
        ),
        (
            "wide.hdr",
            b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 40000\n",
            "each side",
        ),
        ("garbage.exr", b"not an exr at all", "--env"),
    ];
    for (name, bytes, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = EnvMap::load(&path).expect_err(name);
        let msg = format!("{err:#}");
        assert!(msg.contains(needle) && msg.contains(name), "{name}: {msg}");
    }
}
