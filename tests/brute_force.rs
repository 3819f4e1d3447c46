//! The brute-force traversal that small scenes use (`shaders/bvh/brute_force.wgsl`) agrees with
//! the CPU reference (watertight test, `pathlab::bvh::brute_force_closest`): on the Cornell box
//! (32 triangles: straight-line tests of the triangles' affine maps compiled in as constants)
//! and on the same box with every triangle cut in two (64 triangles, the most the straight-line
//! tests are written out for); a kernel for more is refused.

mod common;

use glam::Vec3;
use pathlab::bvh::{brute_force_any, brute_force_closest};
use pathlab::geometry::Ray;
use pathlab::gpu::util::{
    compute_pipeline, read_pod, run_once, storage_buffer, storage_buffer_zeroed,
};
use pathlab::render::kernel::brute_force_source;
use pathlab::render::scene_data::BRUTE_STRAIGHT_LINE_MAX;
use pathlab::shader::{Composition, Def};

const DRIVER: &str = r#"
#import pathlab::trace::{trace_closest, trace_any}
struct CastRay { origin: vec3<f32>, t_max: f32, dir: vec3<f32>, _pad: f32 }
struct CastOut { t: f32, tri: u32, any_hit: u32, _pad: u32, u: f32, v: f32, _pad2: vec2<u32> }
@group(0) @binding(1) var<storage, read> rays: array<CastRay>;
@group(0) @binding(2) var<storage, read_write> outs: array<CastOut>;
@compute @workgroup_size(64)
fn cast_rays(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= arrayLength(&outs) { return; }
    let r = rays[gid.x];
    let h = trace_closest(r.origin, r.dir, r.t_max);
    outs[gid.x] = CastOut(h.t, h.tri, select(0u, 1u, trace_any(r.origin, r.dir, r.t_max)), 0u,
                          h.u, h.v, vec2<u32>(0u));
}
"#;

/// A small counter-based generator for the test's rays (fixed seed).
fn uniform(i: u32, k: u32) -> f32 {
    pathlab::sampler::independent::sample_2d(i, 0, k, 0x5eed)[0]
}

#[test]
fn brute_force_matches_cpu_reference_on_the_cornell_box() {
    let scene = pathlab::scene::builtin::cornell_box();
    assert!(scene.positions.len() <= BRUTE_STRAIGHT_LINE_MAX);
    check(&scene.positions, scene.bounds());
}

#[test]
fn the_largest_straight_line_scene_matches_cpu_reference() {
    let scene = pathlab::scene::builtin::cornell_box();
    // Each triangle cut in two at its first edge's midpoint: the same surfaces, 64 triangles.
    let positions: Vec<[Vec3; 3]> = scene
        .positions
        .iter()
        .flat_map(|&[a, b, c]| {
            let ab = (a + b) * 0.5;
            [[a, ab, c], [ab, b, c]]
        })
        .collect();
    assert_eq!(positions.len(), BRUTE_STRAIGHT_LINE_MAX);
    check(&positions, scene.bounds());
}

/// The straight-line tests are written out for 64 triangles: the shader refuses more, and so
/// does the render kernel's composition, naming the limit.
#[test]
fn a_brute_force_kernel_for_more_triangles_is_refused() {
    let n = BRUTE_STRAIGHT_LINE_MAX as u32 + 1;
    let err = brute_force_source(
        Composition::inline("brute-force test", DRIVER)
            .bind("pathlab::trace", "bvh/brute_force.wgsl")
            .def("BRUTE_TRIS", Def::UInt(n)),
        "the test",
        &[],
    )
    .compose()
    .err()
    .expect("65 triangles composed");
    assert!(format!("{err:#}").contains("const_assert"), "{err:#}");
    let features = pathlab::render::kernel::KernelFeatures {
        brute_force: Some(n),
        ..pathlab::render::kernel::KernelFeatures::ALL
    };
    let e = pathlab::render::kernel::composition(
        &features,
        &pathlab::integrator::Estimator::default(),
        &Default::default(),
    )
    .expect_err("65 triangles accepted");
    assert!(e.contains("at most 64"), "{e}");
}

/// Casts 16 384 rays at `positions` through the brute-force kernel and compares every answer
/// with the CPU reference.
fn check(positions: &[[Vec3; 3]], b: pathlab::geometry::Aabb) {
    let ctx = common::ctx();
    let n = positions.len() as u32;
    let kernel = brute_force_source(
        Composition::inline("brute-force test", DRIVER)
            .bind("pathlab::trace", "bvh/brute_force.wgsl")
            .def("BRUTE_TRIS", Def::UInt(n)),
        "the test",
        positions,
    )
    .compose()
    .unwrap();
    let pipeline = compute_pipeline(ctx, "brute-force test", &kernel, "cast_rays").unwrap();

    // 16 384 rays: from random points inside the box in uniform directions, half of them with a
    // finite t_max (any-hit queries of shadow-ray length).
    let count = 16_384u32;
    let rays: Vec<Ray> = (0..count)
        .map(|i| {
            let o =
                b.min + (b.max - b.min) * Vec3::new(uniform(i, 0), uniform(i, 1), uniform(i, 2));
            let z = 2.0 * uniform(i, 3) - 1.0;
            let phi = std::f32::consts::TAU * uniform(i, 4);
            let s = (1.0 - z * z).max(0.0).sqrt();
            let d = Vec3::new(s * phi.cos(), s * phi.sin(), z);
            let mut r = Ray::new(o, d);
            if i % 2 == 1 {
                r.t_max = 0.5 + 4.0 * uniform(i, 5);
            }
            r
        })
        .collect();
    let packed: Vec<[f32; 8]> = rays
        .iter()
        .map(|r| {
            [
                r.origin.x,
                r.origin.y,
                r.origin.z,
                r.t_max.min(f32::MAX),
                r.dir.x,
                r.dir.y,
                r.dir.z,
                0.0,
            ]
        })
        .collect();
    let ray_buf = storage_buffer(
        ctx,
        "rays",
        bytemuck::cast_slice(&packed),
        wgpu::BufferUsages::empty(),
    )
    .unwrap();
    let out_buf =
        storage_buffer_zeroed(ctx, "hits", count as u64 * 32, wgpu::BufferUsages::COPY_SRC)
            .unwrap();
    // The triangles are constants: the kernel binds only the rays and the answers.
    let used = kernel.used_bindings("cast_rays").unwrap();
    assert_eq!(used.len(), 2, "{used:?}");
    let bindings = vec![(1, &ray_buf), (2, &out_buf)];
    run_once(ctx, &pipeline, 0, &bindings, [count.div_ceil(64), 1, 1]).unwrap();
    let out: Vec<[u32; 8]> = read_pod(ctx, &out_buf, count as usize).unwrap();

    // Agreement: the same triangle with the same barycentrics, or (at a shared edge) the same
    // distance; and any-hit agrees with the CPU's any-hit. The GPU's widened edge test may only
    // ever add hits at edges, so the few allowed disagreements are counted and bounded.
    let size = (b.max - b.min).max_element();
    let mut edge_ties = 0;
    for (i, (r, o)) in rays.iter().zip(&out).enumerate() {
        let cpu = brute_force_closest(positions, r);
        let gpu_t = f32::from_bits(o[0]);
        let gpu_tri = o[1];
        match cpu {
            Some(h) => {
                assert_ne!(
                    gpu_tri,
                    u32::MAX,
                    "ray {i}: the CPU hits triangle {} at t = {}, the GPU misses",
                    h.triangle,
                    h.t
                );
                // Relative 1e-4, or 1e-5 of the scene's size: the straight-line tests compute t
                // through the triangle's linear map rounded to f32, whose error grows with the
                // ray's distance from the triangle (at most 2.2e-7 of the size on the box).
                let tol = 1e-4 * h.t + 1e-5 * size;
                assert!(
                    (gpu_t - h.t).abs() <= tol,
                    "ray {i}: t {gpu_t} vs {} (tolerance {tol:e})",
                    h.t
                );
                if gpu_tri != h.triangle {
                    edge_ties += 1;
                } else {
                    // The barycentrics (which shading interpolates) agree too.
                    let (u, v) = (f32::from_bits(o[4]), f32::from_bits(o[5]));
                    assert!(
                        (u - h.u).abs() < 1e-4 && (v - h.v).abs() < 1e-4,
                        "ray {i}: barycentrics ({u}, {v}) vs ({}, {})",
                        h.u,
                        h.v
                    );
                }
            }
            None => assert_eq!(
                gpu_tri,
                u32::MAX,
                "ray {i}: the GPU hits {gpu_tri} at {gpu_t}, the CPU misses"
            ),
        }
        assert_eq!(
            o[2] == 1,
            brute_force_any(positions, r),
            "ray {i}: any-hit differs"
        );
    }
    assert!(
        edge_ties <= count as usize / 1000,
        "{edge_ties} hits on a different triangle at the same t"
    );
}

const SHADE_DRIVER: &str = r#"
#import pathlab::trace::{trace_closest, hit_shade, brute_light_record}
#import pathlab::render::scene::ShadeTri
struct CastRay { origin: vec3<f32>, t_max: f32, dir: vec3<f32>, _pad: f32 }
@group(0) @binding(1) var<storage, read> rays: array<CastRay>;
@group(0) @binding(12) var<storage, read_write> hit_tris: array<u32>;
@group(0) @binding(13) var<storage, read_write> hit_shades: array<ShadeTri>;
@group(0) @binding(14) var<storage, read_write> light_rows: array<vec4<f32>>;
@compute @workgroup_size(64)
fn shade_hits(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= arrayLength(&hit_tris) { return; }
    let r = rays[gid.x];
    let h = trace_closest(r.origin, r.dir, r.t_max);
    hit_tris[gid.x] = h.tri;
    if h.tri != 0xffffffffu {
        hit_shades[gid.x] = hit_shade(h);
    }
    if gid.x < arrayLength(&light_rows) / 7u {
        let rec = brute_light_record(gid.x);
        for (var k = 0u; k < 7u; k++) {
            light_rows[7u * gid.x + k] = rec[k];
        }
    }
}
"#;

/// The straight-line brute force hands out the scene's shading data from its constants: a hit
/// carries its triangle's `ShadeTri` (what `hit_shade` returns is what the buffer holds), and `brute_light_record(i)` is light `i`'s table entry followed by its triangle's
/// `ShadeTri` (render::lights reads them under CONST_LIGHTS).
#[test]
fn the_constants_carry_the_shading_and_light_records() {
    // The box's triangles are flat (their corners' normals equal: only one is carried) ...
    let flat = pathlab::scene::builtin::cornell_box();
    check_records(&flat);
    // ... and the same box with every triangle's second and third corner normals tilted apart.
    let mut smooth = flat.clone();
    for n in &mut smooth.normals {
        n[1] = (n[1] + Vec3::new(0.25, 0.0, 0.0)).normalize();
        n[2] = (n[2] + Vec3::new(0.0, 0.0, 0.25)).normalize();
    }
    check_records(&smooth);
    // ... and the box whose side walls glow too: six lights of unequal power, so that the alias
    // table sends some to others and the chain of selects has more than two entries.
    let mut glowing = flat.clone();
    for m in &mut glowing.materials {
        let c = m.base_color;
        if m.emission == Vec3::ZERO && (c.x > 2.0 * c.y || c.y > 2.0 * c.x) {
            m.emission = m.base_color.truncate() * 0.5;
        }
    }
    glowing.collect_area_lights();
    assert_eq!(glowing.area_lights.len(), 6);
    check_records(&glowing);
}

fn check_records(scene: &pathlab::scene::Scene) {
    use pathlab::render::scene_data::{brute_force_wgsl, SceneData};
    let ctx = common::ctx();
    let data = SceneData::new(scene, &scene.positions);
    assert!(!data.lights.is_empty());
    let kernel = pathlab::render::kernel::with_brute_module(
        Composition::inline("shading-constants test", SHADE_DRIVER)
            .bind("pathlab::trace", "bvh/brute_force.wgsl")
            .def("BRUTE_TRIS", Def::UInt(scene.positions.len() as u32)),
        "the test",
        brute_force_wgsl(&scene.positions, &data.shade_tris, &data.lights),
    )
    .compose()
    .unwrap();
    let pipeline = compute_pipeline(ctx, "shading-constants test", &kernel, "shade_hits").unwrap();

    // Rays from the box's centre in uniform directions.
    let b = scene.bounds();
    let centre = 0.5 * (b.min + b.max);
    let count = 4096u32;
    let packed: Vec<[f32; 8]> = (0..count)
        .map(|i| {
            let z = 2.0 * uniform(i, 3) - 1.0;
            let phi = std::f32::consts::TAU * uniform(i, 4);
            let s = (1.0 - z * z).max(0.0).sqrt();
            [
                centre.x,
                centre.y,
                centre.z,
                f32::MAX,
                s * phi.cos(),
                s * phi.sin(),
                z,
                0.0,
            ]
        })
        .collect();
    let usage = wgpu::BufferUsages::COPY_SRC;
    let ray_buf = storage_buffer(ctx, "rays", bytemuck::cast_slice(&packed), usage).unwrap();
    let tri_buf = storage_buffer_zeroed(ctx, "hit tris", count as u64 * 4, usage).unwrap();
    let shade_buf = storage_buffer_zeroed(ctx, "hit shades", count as u64 * 64, usage).unwrap();
    let rows = 7 * data.lights.len();
    let light_buf = storage_buffer_zeroed(ctx, "light rows", rows as u64 * 16, usage).unwrap();
    let bindings = [
        (1, &ray_buf),
        (12, &tri_buf),
        (13, &shade_buf),
        (14, &light_buf),
    ];
    run_once(ctx, &pipeline, 0, &bindings, [count.div_ceil(64), 1, 1]).unwrap();
    let tris: Vec<u32> = read_pod(ctx, &tri_buf, count as usize).unwrap();
    let shades: Vec<pathlab::render::scene_data::ShadeTri> =
        read_pod(ctx, &shade_buf, count as usize).unwrap();
    let light_rows: Vec<[f32; 4]> = read_pod(ctx, &light_buf, rows).unwrap();

    let mut hits = 0;
    for (i, (&tri, st)) in tris.iter().zip(&shades).enumerate() {
        if tri == u32::MAX {
            continue;
        }
        hits += 1;
        // Equal as numbers: a zero's sign may not survive the compiler (fast math), and no
        // result depends on it.
        let want = &data.shade_tris[tri as usize];
        let fields = |s: &pathlab::render::scene_data::ShadeTri| {
            let f = [s.normal_a, s.normal_b, s.normal_c, s.ng].concat();
            (f, s.material, s.light_pmf, s.area)
        };
        assert_eq!(
            fields(st),
            fields(want),
            "ray {i}: triangle {tri}'s shading record {st:?}, the buffer's {want:?}"
        );
    }
    assert!(hits > count / 2, "only {hits} of {count} rays hit the box");
    let lit: std::collections::BTreeSet<u32> = tris
        .iter()
        .filter(|&&t| t != u32::MAX && data.shade_tris[t as usize].light_pmf > 0.0)
        .copied()
        .collect();
    assert!(!lit.is_empty(), "no ray reached a light");

    for (i, (l, r)) in data.lights.iter().zip(light_rows.chunks(7)).enumerate() {
        let st = &data.shade_tris[l.tri as usize];
        let v3 = |r: &[f32; 4]| [r[0], r[1], r[2]];
        assert_eq!(v3(&r[0]), l.corner, "light {i}");
        assert_eq!(r[0][3], l.tri as f32, "light {i}");
        assert_eq!((v3(&r[1]), r[1][3]), (l.edge_a, l.threshold), "light {i}");
        assert_eq!(
            (v3(&r[2]), r[2][3]),
            (l.edge_b, l.alias_index as f32),
            "light {i}"
        );
        assert_eq!(
            (v3(&r[3]), r[3][3]),
            (st.normal_a, st.material as f32),
            "light {i}"
        );
        assert_eq!(
            (v3(&r[4]), r[4][3]),
            (st.normal_b, st.light_pmf),
            "light {i}"
        );
        assert_eq!((v3(&r[5]), r[5][3]), (st.normal_c, st.area), "light {i}");
        assert_eq!(v3(&r[6]), st.ng, "light {i}");
    }
}
