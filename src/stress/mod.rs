//! The stress suite (issue #7): scenes at the numerical extremes, each with an expected outcome
//! that is checked on the adapter (lavapipe in CI). The cases are data: each builds its scenes,
//! picks its settings, states what it expects with a tolerance, and returns one [`Row`] per
//! check with its verdict. `pathlab stress` prints them as a table and `tests/stress.rs` runs
//! the same definitions, one test per case.
//!
//! Monte Carlo checks pass when the measured value is within 4 standard errors of the expected
//! one (plus 1e-5 relative for f32 rounding); seeds are fixed. All statistics here are computed
//! in f64 from the renderer's f64 sums (the f32 [`crate::stats::PixelStats`] could not hold the
//! variance of emission 1e20).

pub mod cli;

use crate::gpu::GpuContext;
use crate::render::{PreparedScene, RenderReport, RenderSettings, Renderer};
use crate::scene::{builtin, Camera, Material, Scene};
use crate::stats::PixelSums;
use anyhow::{anyhow, Result};
use glam::{DVec3, Vec2, Vec3};
use std::time::Instant;

/// Standard errors a Monte Carlo check allows.
pub const Z: f64 = 4.0;

/// One check of a case.
#[derive(Clone, Debug)]
pub struct Row {
    pub case: u32,
    pub check: String,
    pub expected: String,
    pub measured: String,
    pub pass: bool,
}

/// What a case runs with.
pub struct Env<'a> {
    pub ctx: &'a GpuContext,
    /// Fewer samples and smaller images (the CLI's `--quick`); the tests run the full size.
    pub quick: bool,
}

/// A stress case: its number (the item), a title, and the function that runs it.
pub struct Case {
    pub id: u32,
    pub title: &'static str,
    pub run: fn(&Env) -> Result<Vec<Row>>,
}

pub const CASES: &[Case] = &[
    Case {
        id: 1,
        title: "tiny, very bright light",
        run: case_tiny_light,
    },
    Case {
        id: 2,
        title: "light at grazing angles",
        run: case_grazing,
    },
    Case {
        id: 3,
        title: "scale 1e-4 and 1e4",
        run: case_scale,
    },
    Case {
        id: 4,
        title: "far from the origin",
        run: case_far,
    },
    Case {
        id: 5,
        title: "degenerate input",
        run: case_degenerate,
    },
    Case {
        id: 6,
        title: "furnace: albedo 1, albedo 0.999 with Russian roulette",
        run: case_furnace,
    },
    Case {
        id: 7,
        title: "long accumulation",
        run: case_long,
    },
    Case {
        id: 8,
        title: "non-finite values",
        run: case_non_finite,
    },
    Case {
        id: 9,
        title: "extreme dynamic range",
        run: case_dynamic_range,
    },
    Case {
        id: 10,
        title: "extreme image sizes",
        run: case_images,
    },
];

/// Runs case `id`.
pub fn run_case(env: &Env, id: u32) -> Result<Vec<Row>> {
    let case = CASES
        .iter()
        .find(|c| c.id == id)
        .ok_or_else(|| anyhow!("no stress case {id} (cases are 1 to {})", CASES.len()))?;
    (case.run)(env)
}

/// The rows as a Markdown table: case, check, expected, measured, verdict.
pub fn table(rows: &[Row]) -> String {
    let mut s =
        String::from("| case | check | expected | measured | verdict |\n|---|---|---|---|---|\n");
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            r.case,
            r.check,
            r.expected,
            r.measured,
            if r.pass { "pass" } else { "FAIL" }
        ));
    }
    s
}

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn render_with(
    env: &Env,
    scene: &Scene,
    settings: &RenderSettings,
    spp: u64,
) -> Result<(PixelSums, RenderReport)> {
    let prepared = PreparedScene::new(env.ctx, scene.clone())?;
    let camera = scene.camera(None)?;
    let mut r = Renderer::new(&prepared, &camera, settings)?;
    let report = r.render_spp(spp)?;
    Ok((r.sums()?, report))
}

fn settings(
    width: u32,
    height: u32,
    max_depth: u32,
    rr_depth: Option<u32>,
    seed: u32,
) -> RenderSettings {
    RenderSettings {
        width,
        height,
        max_depth,
        seed,
        rr_depth,
        ..Default::default()
    }
}

/// Per-pixel mean and unbiased per-sample variance of channel `c` (3 = luminance), in f64.
fn pixel_moments(s: &PixelSums, i: usize, c: usize) -> (f64, f64) {
    let n = s.n as f64;
    let m = s.sum[i][c] / n;
    let v = if s.n > 1 {
        ((s.sum_sq[i][c] - n * m * m) / (n - 1.0)).max(0.0)
    } else {
        0.0
    };
    (m, v)
}

/// Image mean of channel `c` over the pixels `idx` (all when `None`) and its standard error.
fn image_mean(s: &PixelSums, c: usize, idx: Option<&[usize]>) -> (f64, f64) {
    let all: Vec<usize>;
    let idx = match idx {
        Some(i) => i,
        None => {
            all = (0..s.sum.len()).collect();
            &all
        }
    };
    let p = idx.len() as f64;
    let (mut m, mut v) = (0.0, 0.0);
    for &i in idx {
        let (a, b) = pixel_moments(s, i, c);
        m += a;
        v += b;
    }
    (m / p, (v / s.n as f64).sqrt() / p)
}

/// Every sum and square finite.
fn all_finite(s: &PixelSums) -> bool {
    s.sum
        .iter()
        .chain(&s.sum_sq)
        .flatten()
        .all(|x| x.is_finite())
}

fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if (1e-3..1e4).contains(&x.abs()) {
        format!("{x:.5}")
    } else {
        format!("{x:.4e}")
    }
}

/// A check that `measured` (mean ± se) equals `expected` within [`Z`] standard errors (plus
/// 1e-5 relative), with no dropped sample and every sum finite.
fn mc_row(
    case: u32,
    check: impl Into<String>,
    expected: f64,
    (mean, se): (f64, f64),
    sums: &PixelSums,
    report: &RenderReport,
) -> Row {
    let tol = Z * se + 1e-5 * expected.abs();
    let z = (mean - expected) / se.max(1e-300);
    let finite = all_finite(sums) && mean.is_finite() && se.is_finite();
    Row {
        case,
        check: check.into(),
        expected: format!("{} ± {Z}σ, finite, 0 dropped", sci(expected)),
        measured: format!(
            "{} (σ {}, z {:+.2}), {}, {} dropped",
            sci(mean),
            sci(se),
            z,
            if finite { "finite" } else { "NOT FINITE" },
            report.dropped_samples
        ),
        pass: finite && (mean - expected).abs() <= tol && report.dropped_samples == 0,
    }
}

/// A check that two independent renders agree: their image means differ by `expected_diff`
/// within [`Z`] combined standard errors.
fn diff_row(
    case: u32,
    check: impl Into<String>,
    expected_diff: f64,
    a: (f64, f64),
    b: (f64, f64),
    finite: bool,
    dropped: u64,
) -> Row {
    let d = a.0 - b.0;
    let se = (a.1 * a.1 + b.1 * b.1).sqrt();
    let z = (d - expected_diff) / se.max(1e-300);
    Row {
        case,
        check: check.into(),
        expected: format!("difference {} ± {Z}σ", sci(expected_diff)),
        measured: format!(
            "{} vs {}: {} (σ {}, z {:+.2}){}",
            sci(a.0),
            sci(b.0),
            sci(d),
            sci(se),
            z,
            if finite && dropped == 0 {
                String::new()
            } else {
                format!(", NOT FINITE or {dropped} dropped")
            }
        ),
        pass: finite
            && dropped == 0
            && (d - expected_diff).abs() <= Z * se + 1e-5 * a.0.abs().max(b.0.abs()),
    }
}

fn bool_row(
    case: u32,
    check: impl Into<String>,
    expected: &str,
    measured: String,
    pass: bool,
) -> Row {
    Row {
        case,
        check: check.into(),
        expected: expected.into(),
        measured,
        pass,
    }
}

// ---------------------------------------------------------------------------------------------
// Closed form for the plane under a rectangular light
// ---------------------------------------------------------------------------------------------

/// The expected image mean of the path tracer on [`builtin::plane_under_rect_light`] (with the
/// scene's camera, which must see only the plane): ρ E(x) / π averaged over each pixel's
/// footprint (6 × 6 midpoints per pixel, through the camera model of
/// shaders/render/camera.wgsl), with E by Lambert's formula in f64, taken at the height the
/// kernel shades at (`offset_ray` lifts the point by 3·10⁻⁵ × the scene's size).
fn plane_expected_mean(setup: &builtin::RectLightSetup, scene: &Scene, w: u32, h: u32) -> f64 {
    let cam = scene.camera(None).expect("the plane scene has a camera");
    let (eye, fwd, right, up) = (
        cam.position.as_dvec3(),
        cam.forward.as_dvec3(),
        cam.right().as_dvec3(),
        cam.up.as_dvec3(),
    );
    let tan = (0.5 * cam.yfov as f64).tan();
    let aspect = w as f64 / h as f64;
    let lift = 3.0e-5 * scene.bounds().extent().max_element() as f64;
    let corners: Vec<DVec3> = setup.light_corners().iter().map(|c| c.as_dvec3()).collect();
    let sub = 6;
    let mut total = 0.0;
    for py in 0..h {
        for px in 0..w {
            for a in 0..sub {
                for b in 0..sub {
                    let jx = (a as f64 + 0.5) / sub as f64;
                    let jy = (b as f64 + 0.5) / sub as f64;
                    let nx = (px as f64 + jx) / w as f64 * 2.0 - 1.0;
                    let ny = (py as f64 + jy) / h as f64 * 2.0 - 1.0;
                    let d = (fwd + right * (nx * tan * aspect) + up * (-ny * tan)).normalize();
                    let t = -eye.y / d.y;
                    let p = eye + d * t;
                    let x = DVec3::new(p.x, lift, p.z);
                    total += crate::closed_form::polygon_irradiance(
                        x,
                        DVec3::Y,
                        &corners,
                        setup.radiance as f64,
                    );
                }
            }
        }
    }
    setup.albedo as f64 / std::f64::consts::PI * total / (w as f64 * h as f64 * (sub * sub) as f64)
}

fn plane_scene(setup: &builtin::RectLightSetup, camera: Option<Camera>) -> Scene {
    let mut s = builtin::plane_under_rect_light(setup);
    if let Some(c) = camera {
        s.cameras = vec![c];
    }
    s
}

// ---------------------------------------------------------------------------------------------
// 1. A tiny, very bright light
// ---------------------------------------------------------------------------------------------

fn case_tiny_light(env: &Env) -> Result<Vec<Row>> {
    // Depth 2 is all there is: the plane is the only reflector (see plane_under_rect_light).
    let (size, spp) = if env.quick { (16, 32) } else { (32, 64) };
    let base = builtin::RectLightSetup {
        light_size: Vec2::splat(0.25),
        ..Default::default()
    };
    let mut rows = Vec::new();
    let mut first: Option<((f64, f64), f64)> = None;
    for (k, shrink) in [(0, 1.0f64), (3, 1e3), (6, 1e6)] {
        let setup = builtin::RectLightSetup {
            light_size: base.light_size / shrink.sqrt() as f32,
            radiance: (base.radiance as f64 * shrink) as f32,
            ..base
        };
        let scene = plane_scene(&setup, None);
        let want = plane_expected_mean(&setup, &scene, size, size);
        let (sums, report) = render_with(env, &scene, &settings(size, size, 2, None, 1 + k), spp)?;
        let got = image_mean(&sums, 3, None);
        let label = if k == 0 {
            "light 0.25², radiance 10: image mean vs Lambert".to_string()
        } else {
            format!("area / 1e{k}, radiance × 1e{k}: image mean vs Lambert")
        };
        rows.push(mc_row(1, label, want, got, &sums, &report));
        match first {
            None => first = Some((got, want)),
            Some((g0, w0)) => rows.push(diff_row(
                1,
                format!("area / 1e{k} vs the large light's render"),
                want - w0,
                got,
                g0,
                all_finite(&sums),
                report.dropped_samples,
            )),
        }
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// 2. A light at grazing angles
// ---------------------------------------------------------------------------------------------

fn case_grazing(env: &Env) -> Result<Vec<Row>> {
    let (size, spp) = if env.quick { (16, 32) } else { (32, 64) };
    let camera = Camera::look_at(Vec3::Y, Vec3::ZERO, Vec3::NEG_Z, 90f32.to_radians());
    let mut rows = Vec::new();
    // A 1 × 1 light, facing down, beside the seen part of the plane (x ∈ [−1, 1]) at heights
    // 0.05 and 0.005: the light reaches the plane at 0.3° to 3° from edge-on.
    for (k, height) in [(0u32, 0.05f32), (1, 0.005)] {
        let setup = builtin::RectLightSetup {
            light_center: Vec3::new(1.7, height, 0.0),
            light_size: Vec2::splat(1.0),
            radiance: 100.0,
            ..Default::default()
        };
        let scene = plane_scene(&setup, Some(camera.clone()));
        let want = plane_expected_mean(&setup, &scene, size, size);
        let (sums, report) = render_with(env, &scene, &settings(size, size, 2, None, 5 + k), spp)?;
        rows.push(mc_row(
            2,
            format!("light {height} above the plane, edge-on: image mean vs Lambert"),
            want,
            image_mean(&sums, 3, None),
            &sums,
            &report,
        ));
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// 3. Scale
// ---------------------------------------------------------------------------------------------

fn scaled(mut scene: Scene, s: f32) -> Scene {
    for t in &mut scene.positions {
        for p in t {
            *p *= s;
        }
    }
    for c in &mut scene.cameras {
        c.position *= s;
        c.znear *= s;
    }
    scene.collect_area_lights();
    scene
}

fn box_settings(env: &Env, seed: u32) -> (RenderSettings, u64) {
    let (size, spp) = if env.quick { (24, 32) } else { (32, 64) };
    (settings(size, size, 6, Some(3), seed), spp)
}

fn case_scale(env: &Env) -> Result<Vec<Row>> {
    let (s, spp) = box_settings(env, 11);
    let (ref_sums, ref_rep) = render_with(env, &builtin::cornell_box(), &s, spp)?;
    let reference = image_mean(&ref_sums, 3, None);
    let mut rows = Vec::new();
    for (k, f) in [(12u32, 1e-4f32), (13, 1e4)] {
        let (s, _) = box_settings(env, k);
        let (sums, rep) = render_with(env, &scaled(builtin::cornell_box(), f), &s, spp)?;
        rows.push(diff_row(
            3,
            format!("Cornell box × {f:e} vs × 1: image mean luminance"),
            0.0,
            image_mean(&sums, 3, None),
            reference,
            all_finite(&sums) && all_finite(&ref_sums),
            rep.dropped_samples + ref_rep.dropped_samples,
        ));
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// 4. Far from the origin
// ---------------------------------------------------------------------------------------------

const CORNELL_BOX_GLTF: &str = include_str!("../../scenes/cornell-box.gltf");

/// The Cornell box glTF under a new root node translated by `offset`: the loader sees world
/// positions of magnitude |offset|.
pub fn cornell_box_translated(offset: [f64; 3]) -> Result<Scene> {
    let mut doc: serde_json::Value = serde_json::from_str(CORNELL_BOX_GLTF)?;
    let nodes = doc["nodes"]
        .as_array_mut()
        .ok_or_else(|| anyhow!("cornell-box.gltf has no nodes"))?;
    let root = nodes.len();
    let scene = doc["scene"].as_u64().unwrap_or(0) as usize;
    let old_roots = doc["scenes"][scene]["nodes"].clone();
    doc["nodes"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({
            "name": "far away",
            "translation": offset,
            "children": old_roots,
        }));
    doc["scenes"][scene]["nodes"] = serde_json::json!([root]);
    let text = serde_json::to_vec(&doc)?;
    Ok(crate::scene::gltf::load_slice(
        &text,
        &format!("cornell-box translated by {offset:?}"),
        None,
    )?)
}

fn case_far(env: &Env) -> Result<Vec<Row>> {
    let (s, spp) = box_settings(env, 21);
    let (ref_sums, ref_rep) = render_with(env, &builtin::cornell_box(), &s, spp)?;
    let mut rows = Vec::new();
    let n = ref_sums.width as usize;
    // Acne darkens, leaks brighten, and both are local: the left and right halves must match
    // as well as the whole.
    let left: Vec<usize> = (0..ref_sums.sum.len()).filter(|i| i % n < n / 2).collect();
    let right: Vec<usize> = (0..ref_sums.sum.len()).filter(|i| i % n >= n / 2).collect();
    for (k, d) in [(22u32, 1e5f64), (23, 1e6)] {
        let scene = cornell_box_translated([d, -0.5 * d, d])?;
        let (s, _) = box_settings(env, k);
        let (sums, rep) = render_with(env, &scene, &s, spp)?;
        let finite = all_finite(&sums) && all_finite(&ref_sums);
        let dropped = rep.dropped_samples + ref_rep.dropped_samples;
        for (part, idx) in [
            ("whole image", None),
            ("left half", Some(&left[..])),
            ("right half", Some(&right[..])),
        ] {
            rows.push(diff_row(
                4,
                format!("box at {d:e} vs at the origin, {part}"),
                0.0,
                image_mean(&sums, 3, idx),
                image_mean(&ref_sums, 3, idx),
                finite,
                dropped,
            ));
        }
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// 5. Degenerate input
// ---------------------------------------------------------------------------------------------

/// The Cornell box plus triangles that must change nothing: zero-area and needle triangles,
/// coincident duplicates of eight non-emissive triangles, a zero-area emitter and a mesh of one
/// vertex repeated; 61 triangles, so that the brute force (at most 64) traces it too.
pub fn degenerate_box() -> Scene {
    let mut scene = builtin::cornell_box();
    scene.name = "cornell-box with degenerate triangles".into();
    let white = scene
        .materials
        .iter()
        .position(|m| !m.is_emissive())
        .unwrap_or(0) as u32;
    let n = scene.triangle_count();
    let plain: Vec<usize> = (0..n)
        .filter(|&i| !scene.materials[scene.material_ids[i] as usize].is_emissive())
        .take(8)
        .collect();
    for i in plain {
        let (p, m) = (scene.positions[i], scene.material_ids[i]);
        scene.push_triangle(p, m);
    }
    let c = Vec3::new(2.78, 2.7, 2.8);
    // Zero area: three collinear points, and two coincident ones.
    scene.push_triangle([c, c + Vec3::X, c + 2.0 * Vec3::X], white);
    scene.push_triangle([c, c, c + Vec3::Y], white);
    // Needles: 1e-6 wide, 2 long, in two orientations.
    scene.push_triangle(
        [
            c,
            c + Vec3::new(1e-6, 0.0, 0.0),
            c + Vec3::new(0.0, 2.0, 0.0),
        ],
        white,
    );
    scene.push_triangle(
        [
            c,
            c + Vec3::new(0.0, 1e-6, 1e-6),
            c + Vec3::new(2.0, 0.0, 0.0),
        ],
        white,
    );
    // A zero-area emitter (skipped with a warning).
    scene
        .materials
        .push(Material::emitter(Vec3::ONE, Vec3::splat(50.0), true));
    let glow = scene.materials.len() as u32 - 1;
    scene.push_triangle([c, c + Vec3::Z, c + 2.0 * Vec3::Z], glow);
    // A mesh of one vertex repeated.
    for _ in 0..16 {
        scene.push_triangle([c; 3], white);
    }
    scene.collect_area_lights();
    debug_assert!(scene.triangle_count() <= crate::render::kernel::BRUTE_FORCE_MAX_TRIANGLES);
    scene
}

fn case_degenerate(env: &Env) -> Result<Vec<Row>> {
    let scene = degenerate_box();
    let mut rows = vec![bool_row(
        5,
        "zero-area emitter",
        "skipped with a warning",
        format!(
            "{} warning(s): {}",
            scene.warnings.len(),
            scene.warnings.join("; ")
        ),
        scene.warnings.iter().any(|w| w.contains("zero area")),
    )];
    let (s, spp) = box_settings(env, 31);
    let (ref_sums, ref_rep) = render_with(env, &builtin::cornell_box(), &s, spp)?;
    for (k, general) in [(32u32, false), (33, true)] {
        let (mut s, _) = box_settings(env, k);
        s.general_kernel = general;
        let (sums, rep) = render_with(env, &scene, &s, spp)?;
        rows.push(diff_row(
            5,
            format!(
                "{} triangles ({}) vs the plain box",
                scene.triangle_count(),
                if general { "BVH" } else { "brute force" }
            ),
            0.0,
            image_mean(&sums, 3, None),
            image_mean(&ref_sums, 3, None),
            all_finite(&sums) && all_finite(&ref_sums),
            rep.dropped_samples + ref_rep.dropped_samples,
        ));
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// 6. Furnace with a large depth, and Russian roulette
// ---------------------------------------------------------------------------------------------

fn case_furnace(env: &Env) -> Result<Vec<Row>> {
    // Depth 256: long paths, yet within lavapipe's 65 535 loop iterations per invocation
    // (256 segments × 2 rays × 20 triangles of brute force ≈ 10 600).
    let depth = 256u32;
    let le = 0.5f64;
    let (size, spp) = if env.quick { (8, 16) } else { (16, 32) };
    let mut rows = Vec::new();
    for (k, albedo, rr) in [
        (41u32, 1.0f32, None),
        (42, 1.0, Some(2)),
        (43, 0.999, Some(2)),
    ] {
        let scene = builtin::furnace_sphere(albedo, le as f32, 0);
        let want = crate::closed_form::furnace(albedo as f64, le, depth);
        let (sums, report) = render_with(env, &scene, &settings(size, size, depth, rr, k), spp)?;
        let label = format!(
            "albedo {albedo}, depth {depth}, {}",
            if rr.is_some() {
                "Russian roulette"
            } else {
                "no RR"
            }
        );
        rows.push(mc_row(
            6,
            format!("{label}: energy"),
            want,
            image_mean(&sums, 1, None),
            &sums,
            &report,
        ));
        // Every vertex adds at most L_e (emission hit, MIS weight ≤ 1) + L_e / 2 (next-event
        // estimation under the power heuristic) times a throughput that Russian roulette must
        // keep ≤ 1: a sample lies in [0, 1.5 d L_e], so its variance is at most (1.5 d L_e)²/4.
        let bound = (1.5 * depth as f64 * le).powi(2) / 4.0;
        let worst = (0..sums.sum.len())
            .map(|i| pixel_moments(&sums, i, 1).1)
            .fold(0.0f64, f64::max);
        rows.push(bool_row(
            6,
            format!("{label}: per-sample variance"),
            &format!("≤ {} (bounded samples)", sci(bound)),
            format!("largest pixel variance {}", sci(worst)),
            worst.is_finite() && worst <= bound,
        ));
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// 7. Long accumulation
// ---------------------------------------------------------------------------------------------

fn case_long(env: &Env) -> Result<Vec<Row>> {
    // Max depth 1 in the furnace: every sample is exactly L_e (an f32), so the f64 reference of
    // the mean is L_e itself, with no statistical error to hide behind. 2^22 samples per pixel
    // (2^19 quick) on 8 × 1 pixels.
    let le = 0.1f32;
    let spp: u64 = if env.quick { 1 << 19 } else { 1 << 22 };
    let scene = builtin::furnace_sphere(0.5, le, 0);
    let s = settings(8, 1, 1, None, 1);
    let t = Instant::now();
    let (sums, report) = render_with(env, &scene, &s, spp)?;
    let secs = t.elapsed().as_secs_f64();
    let worst = (0..sums.sum.len())
        .flat_map(|i| (0..4).map(move |c| (i, c)))
        .map(|(i, c)| {
            let want = if c == 3 {
                crate::stats::luminance([le; 3]) as f64
            } else {
                le as f64
            };
            (sums.sum[i][c] / sums.n as f64 - want).abs() / want
        })
        .fold(0.0f64, f64::max);
    // The check can fail: with the host's folds turned off it reads 4e-6 (tests/README.md).
    Ok(vec![bool_row(
        7,
        format!("{spp} spp × 8 pixels, mean vs the f64 reference"),
        "relative error ≤ 1e-6",
        format!(
            "{worst:.2e} ({} spp done, {} dropped, {secs:.1} s)",
            report.spp, report.dropped_samples
        ),
        worst <= 1e-6 && report.spp == spp && report.dropped_samples == 0,
    )])
}

// ---------------------------------------------------------------------------------------------
// 8. Non-finite values
// ---------------------------------------------------------------------------------------------

const NAN_POSITION: &[u8] = include_bytes!("../../tests/data/bad/nan-position.gltf");
const INF_POSITION: &[u8] = include_bytes!("../../tests/data/bad/inf-position.gltf");

fn rejected(
    case: u32,
    what: &str,
    result: Result<Scene, crate::scene::LoadError>,
    needle: &str,
) -> Row {
    let (measured, pass) = match result {
        Ok(_) => ("loaded".to_string(), false),
        Err(e) => {
            let msg = e.to_string();
            let pass = msg.contains(needle);
            (msg, pass)
        }
    };
    bool_row(
        case,
        what,
        &format!("rejected at load, naming {needle}"),
        measured,
        pass,
    )
}

fn case_non_finite(env: &Env) -> Result<Vec<Row>> {
    use crate::scene::gltf::load_slice;
    let mut rows = vec![
        rejected(
            8,
            "NaN vertex position",
            load_slice(NAN_POSITION, "nan-position.gltf", None),
            "accessors[0]",
        ),
        rejected(
            8,
            "Inf vertex position",
            load_slice(INF_POSITION, "inf-position.gltf", None),
            "accessors[0]",
        ),
    ];
    // An emissive factor of 1e39 overflows f32 to Inf when read.
    let mut doc: serde_json::Value = serde_json::from_str(CORNELL_BOX_GLTF)?;
    doc["materials"][0]["emissiveFactor"] = serde_json::json!([1e39, 0.0, 0.0]);
    let text = serde_json::to_vec(&doc)?;
    rows.push(rejected(
        8,
        "emissiveFactor 1e39 (Inf in f32)",
        load_slice(&text, "inf-emission", None),
        "materials[0]",
    ));
    let mut doc: serde_json::Value = serde_json::from_str(CORNELL_BOX_GLTF)?;
    doc["nodes"][0]["translation"] = serde_json::json!([1e39, 0.0, 0.0]);
    let text = serde_json::to_vec(&doc)?;
    rows.push(rejected(
        8,
        "node translation 1e39 (Inf in f32)",
        load_slice(&text, "inf-node", None),
        "nodes[0]",
    ));

    // A kernel that makes every fourth sample NaN: each is dropped and counted, none reaches
    // the image. Depth 1 in the furnace: every other sample is exactly L_e.
    let le = 0.75f32;
    let scene = builtin::furnace_sphere(0.5, le, 0);
    let camera = scene.camera(None)?;
    let prepared = PreparedScene::new(env.ctx, scene)?;
    let (w, h, spp, every) = (16u32, 8u32, 16u64, 4u32);
    let s = settings(w, h, 1, None, 3);
    let mut r = Renderer::with_injected_nans(&prepared, &camera, &s, every)?;
    let report = r.render_spp(spp)?;
    let sums = r.sums()?;
    let expected_dropped = (w * h) as u64 * spp.div_ceil(every as u64);
    let kept = (spp - spp.div_ceil(every as u64)) as f64 / spp as f64;
    let want = le as f64 * kept;
    let worst = (0..sums.sum.len())
        .map(|i| (sums.sum[i][1] / sums.n as f64 - want).abs())
        .fold(0.0f64, f64::max);
    rows.push(bool_row(
        8,
        "NaN made in the kernel, every 4th sample",
        &format!(
            "{expected_dropped} dropped and counted; image finite, every pixel {}",
            sci(want)
        ),
        format!(
            "{} dropped; {}; largest pixel error {worst:.1e}",
            report.dropped_samples,
            if all_finite(&sums) {
                "finite"
            } else {
                "NOT FINITE"
            }
        ),
        report.dropped_samples == expected_dropped && all_finite(&sums) && worst <= 1e-6 * want,
    ));
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// 9. Extreme dynamic range
// ---------------------------------------------------------------------------------------------

fn case_dynamic_range(env: &Env) -> Result<Vec<Row>> {
    // Furnace, albedo 0.5, depth 2: expected 1.5 L_e per pixel, with a non-zero variance whose
    // squares are 1e40 (f32 overflows), 1e-40 (an f32 denormal, which llvmpipe may flush) or
    // 1e-50 (below every f32): outside f32's normal range unless the radiance is rescaled.
    let (size, spp) = if env.quick { (8, 16) } else { (16, 32) };
    let mut rows = Vec::new();
    for (k, le) in [(51u32, 1e20f32), (52, 1e-20), (53, 1e-25)] {
        let scene = builtin::furnace_sphere(0.5, le, 0);
        let (sums, report) = render_with(env, &scene, &settings(size, size, 2, None, k), spp)?;
        let want = 1.5 * le as f64;
        rows.push(mc_row(
            9,
            format!("emission {le:e}: image mean"),
            want,
            image_mean(&sums, 1, None),
            &sums,
            &report,
        ));
        // The mean square of a pixel's samples is at least the square of their mean (Cauchy–
        // Schwarz: n Σx² ≥ (Σx)², exactly, whatever the samples); squares that overflowed or
        // were flushed to zero break it. Against the sample mean, not the expected one: the
        // sample mean's own noise (z ≈ −2 at --quick's 16 spp) would otherwise move the ratio
        // below 1 with nothing wrong.
        let worst = sums
            .sum
            .iter()
            .zip(&sums.sum_sq)
            .map(|(s, q)| {
                let n = sums.n as f64;
                if s[1] == 0.0 {
                    f64::INFINITY
                } else {
                    n * q[1] / (s[1] * s[1])
                }
            })
            .fold(f64::INFINITY, f64::min);
        rows.push(bool_row(
            9,
            format!("emission {le:e}: per-pixel mean square / mean², the least"),
            "finite, ≥ 1 − 1e-6 (squares neither overflow nor flush to zero)",
            sci(worst),
            worst.is_finite() && worst >= 1.0 - 1e-6,
        ));
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------------
// 10. Extreme images
// ---------------------------------------------------------------------------------------------

/// A two-sided emissive square (2 triangles) of half-size `h` at distance 1 before a 90° camera
/// (h > 1 fills the view): at depth 1 every sample on it is exactly `le`, at the least cost.
pub fn emitter_wall(le: f32, h: f32) -> Scene {
    let mut scene = Scene {
        name: "emitter wall".into(),
        ..Default::default()
    };
    scene
        .materials
        .push(Material::emitter(Vec3::ZERO, Vec3::splat(le), true));
    scene.push_quad(
        Vec3::new(-h, -h, -1.0),
        Vec3::new(h, -h, -1.0),
        Vec3::new(h, h, -1.0),
        Vec3::new(-h, h, -1.0),
        0,
    );
    scene.cameras.push(Camera::look_at(
        Vec3::ZERO,
        Vec3::NEG_Z,
        Vec3::Y,
        90f32.to_radians(),
    ));
    scene.collect_area_lights();
    scene
}

fn case_images(env: &Env) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    // Depth 1 before a wall of light: every sample of every pixel is exactly L_e, so a missing,
    // doubled or misplaced pixel shows.
    let le = 0.25f32;
    let furnace = emitter_wall(le, 4.0);
    let cam = furnace.camera(None)?;
    let exact = |s: &PixelSums| {
        s.sum
            .iter()
            .filter(|p| p[1] / s.n as f64 != le as f64)
            .count()
    };

    let (sums, report) = render_with(env, &furnace, &settings(1, 4096, 1, None, 61), 8)?;
    let bad = exact(&sums);
    rows.push(bool_row(
        10,
        "1 × 4096, 8 spp",
        "every pixel exactly L_e",
        format!("{bad} pixels differ, {} dropped", report.dropped_samples),
        bad == 0 && report.dropped_samples == 0,
    ));

    // The big image: 1 spp (a dispatch pays for 8 lanes whatever the spp, and one sample per
    // pixel is all the check needs) at depth 1 (one ray per sample) keeps it within the suite's
    // budget on lavapipe.
    let side = if env.quick { 4096 } else { 8192 };
    let untiled = crate::render::check_size(env.ctx, side, side);
    rows.push(bool_row(
        10,
        format!("{side} × {side} untiled"),
        "refused if one binding cannot hold it, with the limit",
        match &untiled {
            Ok(()) => "fits one binding".into(),
            Err(e) => e.to_string(),
        },
        // Refused exactly when its accumulator exceeds the binding, naming the limit.
        match &untiled {
            Ok(()) => {
                side as u64 * side as u64 * 16 <= env.ctx.limits.max_storage_buffer_binding_size
            }
            Err(e) => {
                side as u64 * side as u64 * 16 > env.ctx.limits.max_storage_buffer_binding_size
                    && e.to_string().contains("MiB per storage binding")
            }
        },
    ));
    let t = Instant::now();
    let (mut pixels, mut bad, mut tiles) = (0u64, 0usize, 0u32);
    let prepared = PreparedScene::new(env.ctx, furnace)?;
    let report = Renderer::render_tiled(
        &prepared,
        &cam,
        &settings(side, side, 1, None, 62),
        1,
        None,
        |_, s| {
            pixels += s.sum.len() as u64;
            bad += exact(s);
            tiles += 1;
            Ok(())
        },
    )?;
    rows.push(bool_row(
        10,
        format!("{side} × {side} in tiles, 1 spp, depth 1"),
        &format!(
            "{} pixels, every one exactly L_e",
            side as u64 * side as u64
        ),
        format!(
            "{pixels} pixels in {tiles} tiles, {bad} differ, {} dropped, {:.1} s",
            report.dropped_samples,
            t.elapsed().as_secs_f64()
        ),
        pixels == side as u64 * side as u64 && bad == 0 && report.dropped_samples == 0,
    ));

    // Tiled = untiled: the Cornell box at 36 × 26 in tiles of at most 100 pixels (8 × 12, edge
    // tiles narrower and shorter), against the same image untiled, pixel by pixel.
    let boxs = builtin::cornell_box();
    let bcam = boxs.camera(None)?;
    let spp = if env.quick { 32 } else { 128 };
    let s = settings(36, 26, 3, None, 63);
    let (whole, wrep) = render_with(env, &boxs, &settings(36, 26, 3, None, 64), spp)?;
    let mut tiled = PixelSums::zeros(36, 26);
    let prepared = PreparedScene::new(env.ctx, boxs)?;
    let trep = Renderer::render_tiled(&prepared, &bcam, &s, spp, Some(100), |t, ts| {
        tiled.paste(t.x, t.y, ts);
        tiled.n = ts.n;
        Ok(())
    })?;
    let finite = all_finite(&tiled) && all_finite(&whole);
    let dropped = wrep.dropped_samples + trep.dropped_samples;
    rows.push(diff_row(
        10,
        "36 × 26 in tiles ≤ 100 px vs untiled: image mean",
        0.0,
        image_mean(&tiled, 3, None),
        image_mean(&whole, 3, None),
        finite,
        dropped,
    ));
    // Pixel by pixel: Σ z² over pixels with variance is χ² with P degrees of freedom; a pixel
    // mapped to the wrong place (or a seam) adds far more than 5 √(2P).
    let (mut chi2, mut dof) = (0.0, 0usize);
    for i in 0..tiled.sum.len() {
        let (ma, va) = pixel_moments(&tiled, i, 3);
        let (mb, vb) = pixel_moments(&whole, i, 3);
        let v = (va + vb) / spp as f64;
        if v > 0.0 {
            chi2 += (ma - mb).powi(2) / v;
            dof += 1;
        } else if ma != mb {
            chi2 = f64::INFINITY;
        }
    }
    let limit = dof as f64 + 5.0 * (2.0 * dof as f64).sqrt();
    rows.push(bool_row(
        10,
        "36 × 26 tiled vs untiled: per-pixel χ²",
        &format!("≤ {limit:.0} ({dof} pixels)"),
        format!("{chi2:.0}"),
        chi2 <= limit,
    ));

    // The pixel-major layout (under 8 spp) maps pixels too: a light covering the middle of the
    // view at depth 1, where a pixel wholly on it (exactly L_e) or wholly off it (exactly 0) must
    // be the same in both.
    let wall = emitter_wall(le, 0.5);
    let s = settings(36, 26, 1, None, 65);
    let (whole, _) = render_with(env, &wall, &s, 4)?;
    let mut tiled = PixelSums::zeros(36, 26);
    let wcam = wall.camera(None)?;
    let prepared = PreparedScene::new(env.ctx, wall)?;
    Renderer::render_tiled(&prepared, &wcam, &s, 4, Some(100), |t, ts| {
        tiled.paste(t.x, t.y, ts);
        tiled.n = ts.n;
        Ok(())
    })?;
    let (mut same, mut differ, mut lit) = (0, 0, 0);
    for i in 0..whole.sum.len() {
        let (ma, va) = pixel_moments(&whole, i, 3);
        let (mb, vb) = pixel_moments(&tiled, i, 3);
        if va == 0.0 && vb == 0.0 {
            if ma == mb {
                same += 1;
                lit += (ma > 0.0) as usize;
            } else {
                differ += 1;
            }
        }
    }
    rows.push(bool_row(
        10,
        "36 × 26 depth 1, 4 spp: pixel-major tiles vs untiled",
        "pixels wholly on or off the light identical",
        format!("{same} identical ({lit} on the light), {differ} differ"),
        differ == 0 && lit > 0 && same > 500,
    ));
    Ok(rows)
}
