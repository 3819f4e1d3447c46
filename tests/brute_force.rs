//! The brute-force traversal that small scenes use (`shaders/bvh/brute_force.wgsl`) agrees with
//! the CPU reference (watertight test, `pathlab::bvh::brute_force_closest`): on the Cornell box
//! (32 triangles: straight-line tests of triangles compiled in as constants) and on the same box
//! with every triangle cut in four (128 triangles: the loop over the uniform buffer).

mod common;

use glam::Vec3;
use pathlab::bvh::{brute_force_any, brute_force_closest};
use pathlab::geometry::Ray;
use pathlab::gpu::util::{
    compute_pipeline, read_pod, run_once, storage_buffer, storage_buffer_zeroed,
};
use pathlab::render::kernel::brute_force_source;
use pathlab::render::scene_data::{brute_force_triangles, BRUTE_STRAIGHT_LINE_MAX};
use pathlab::shader::{Composition, Def};
use wgpu::util::DeviceExt;

const DRIVER: &str = r#"
#import pathlab::trace::{trace_closest, trace_any}
struct CastRay { origin: vec3<f32>, t_max: f32, dir: vec3<f32>, _pad: f32 }
struct CastOut { t: f32, tri: u32, any_hit: u32, _pad: u32 }
@group(0) @binding(1) var<storage, read> rays: array<CastRay>;
@group(0) @binding(2) var<storage, read_write> outs: array<CastOut>;
@compute @workgroup_size(64)
fn cast_rays(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= arrayLength(&outs) { return; }
    let r = rays[gid.x];
    let h = trace_closest(r.origin, r.dir, r.t_max);
    outs[gid.x] = CastOut(h.t, h.tri, select(0u, 1u, trace_any(r.origin, r.dir, r.t_max)), 0u);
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
fn the_brute_force_loop_matches_cpu_reference() {
    let scene = pathlab::scene::builtin::cornell_box();
    // Each triangle cut into four at its edges' midpoints: the same surfaces, 128 triangles.
    let positions: Vec<[Vec3; 3]> = scene
        .positions
        .iter()
        .flat_map(|&[a, b, c]| {
            let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
            [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
        })
        .collect();
    assert!(positions.len() > BRUTE_STRAIGHT_LINE_MAX);
    check(&positions, scene.bounds());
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
    // The uniform buffer, which only the loop reads (a straight-line kernel has no binding 0).
    let tris = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("triangles"),
            contents: bytemuck::cast_slice(&brute_force_triangles(positions)),
            usage: wgpu::BufferUsages::UNIFORM,
        });
    let ray_buf = storage_buffer(
        ctx,
        "rays",
        bytemuck::cast_slice(&packed),
        wgpu::BufferUsages::empty(),
    )
    .unwrap();
    let out_buf =
        storage_buffer_zeroed(ctx, "hits", count as u64 * 16, wgpu::BufferUsages::COPY_SRC)
            .unwrap();
    let used = kernel.used_bindings("cast_rays").unwrap();
    assert_eq!(
        used.contains(&(0, 0)),
        positions.len() > BRUTE_STRAIGHT_LINE_MAX
    );
    let mut bindings = vec![(1, &ray_buf), (2, &out_buf)];
    if used.contains(&(0, 0)) {
        bindings.push((0, &tris));
    }
    run_once(ctx, &pipeline, 0, &bindings, [count.div_ceil(64), 1, 1]).unwrap();
    let out: Vec<[u32; 4]> = read_pod(ctx, &out_buf, count as usize).unwrap();

    // Agreement: the same triangle, or (at a shared edge) the same distance; and any-hit agrees
    // with the CPU's any-hit. The GPU's widened edge test may only ever add hits at edges, so the
    // few allowed disagreements are counted and bounded.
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
                let rel = (gpu_t - h.t).abs() / h.t.max(1e-3);
                assert!(rel < 1e-4, "ray {i}: t {gpu_t} vs {}", h.t);
                if gpu_tri != h.triangle {
                    edge_ties += 1;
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
