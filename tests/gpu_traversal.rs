//! The GPU traversal (shaders/bvh/traverse.wgsl through src/bvh/gpu.rs) against the CPU
//! reference traversal, on a random soup, an adversarial soup and the Cornell box, plus
//! watertightness on the GPU and the traversal rate.
//!
//! These tests need a Vulkan adapter; CI installs lavapipe. Without one they fail, saying so.
//!
//! Agreement: for every ray the GPU's closest hit must be the CPU's (same triangle, `t` within
//! 1e-5 relative) and its any-hit answer must equal the CPU's. The CPU reference is asked for
//! `t` in `[max(t_min, 2⁻¹⁴⁹), t_max]`, which is the GPU's `t ≥ t_min, t > 0`. A different
//! triangle at a `t` within 1e-5 relative (two triangles meeting at the hit point, where the GPU's
//! division rounds differently) counts as a near tie; at most 0.1% of the rays may be near ties,
//! and none may disagree otherwise.

mod common;

use glam::{Mat3, Vec3};
use pathlab::bvh::gpu::{CastEntry, CastResult, RayCaster};
use pathlab::bvh::synth::{self, Rng};
use pathlab::bvh::Bvh;
use pathlab::geometry::Ray;
use pathlab::gpu::GpuContext;
use std::path::Path;

const REL_T: f32 = 1e-5;
/// Most near ties allowed, as a fraction of the rays.
const MAX_NEAR_TIES: f64 = 1e-3;

fn context() -> &'static GpuContext {
    common::ctx()
}

/// The ray the CPU reference must trace to mean what the GPU computes.
fn cpu_ray(r: &Ray) -> Ray {
    Ray {
        t_min: r.t_min.max(f32::from_bits(1)),
        ..*r
    }
}

#[derive(Debug, Default)]
struct Agreement {
    rays: usize,
    hits: usize,
    near_ties: usize,
}

fn compare(label: &str, bvh: &Bvh, rays: &[Ray], gpu: &[CastResult], check_any: bool) -> Agreement {
    compare_within(label, bvh, rays, gpu, check_any, 0.0)
}

/// [`compare`] with `t` allowed to differ by 1e-5 of `max(t, t_floor)`: for tests whose rounding
/// grows with the scene's size rather than with `t` (the straight-line test of the hoisted
/// triangles, which tests/brute_force.rs holds to 1e-5 of the scene's size).
fn compare_within(
    label: &str,
    bvh: &Bvh,
    rays: &[Ray],
    gpu: &[CastResult],
    check_any: bool,
    t_floor: f32,
) -> Agreement {
    assert_eq!(gpu.len(), rays.len(), "{label}: result count");
    let mut a = Agreement {
        rays: rays.len(),
        ..Default::default()
    };
    for (k, (ray, (g, g_any))) in rays.iter().zip(gpu).enumerate() {
        let r = cpu_ray(ray);
        let c = bvh.closest_hit(&r);
        match (c, g) {
            (None, None) => {}
            (Some(c), Some(g)) => {
                let close = (c.t - g.t).abs() <= REL_T * c.t.abs().max(t_floor);
                assert!(close, "{label}: ray {k} {ray:?}: CPU {c:?}, GPU {g:?}");
                if c.triangle != g.triangle {
                    a.near_ties += 1;
                } else {
                    assert!(
                        (c.u - g.u).abs() <= 1e-4 && (c.v - g.v).abs() <= 1e-4,
                        "{label}: ray {k}: barycentrics differ: CPU {c:?}, GPU {g:?}"
                    );
                }
                a.hits += 1;
            }
            _ => panic!("{label}: ray {k} {ray:?}: CPU {c:?}, GPU {g:?}"),
        }
        if check_any {
            assert_eq!(
                *g_any,
                bvh.any_hit(&r),
                "{label}: ray {k} {ray:?}: any-hit differs"
            );
        }
    }
    assert!(
        a.near_ties as f64 <= MAX_NEAR_TIES * a.rays as f64,
        "{label}: {} near ties in {} rays",
        a.near_ties,
        a.rays
    );
    eprintln!("{label}: {a:?}");
    a
}

fn cast_and_compare(
    ctx: &GpuContext,
    label: &str,
    positions: &[[Vec3; 3]],
    rays: &[Ray],
) -> Agreement {
    let bvh = Bvh::build(positions);
    let caster = RayCaster::new(ctx, &bvh, CastEntry::Range).unwrap();
    let gpu = caster
        .cast(rays)
        .unwrap_or_else(|e| panic!("{label}: {e:#}"));
    compare(label, &bvh, rays, &gpu, true)
}

// ---------------------------------------------------------------------------------------------
// Agreement
// ---------------------------------------------------------------------------------------------

#[test]
fn gpu_matches_cpu_on_a_random_soup() {
    let ctx = context();
    let mut rng = Rng::new(11);
    let soup = synth::random_soup(20_000, 0.01, &mut rng);
    let bounds = synth::bounds(&soup);
    let mut rays = synth::random_rays(&bounds, 10_000, &mut rng);
    rays.extend(synth::aimed_rays(&soup, &bounds, 10_000, &mut rng));
    for (k, r) in rays.iter_mut().enumerate() {
        if k % 3 == 0 {
            r.t_max = rng.range(0.0, 1.5) / r.dir.length();
        }
    }
    let a = cast_and_compare(ctx, "random soup", &soup, &rays);
    assert!(a.hits >= 8_000, "only {} hits", a.hits);
}

/// The two ways the traversal reads its records (64-bit vectors with shader def BVH_INT64, or
/// 32-bit vec4/vec2 loads) are the same computation on the same bytes: every ray's closest hit
/// (t, triangle, barycentrics) and any-hit answer must be bit-identical between them, and agree
/// with the CPU. A third of the rays have a zero direction component, which reads the root
/// node's boxes for the scene's scale.
#[test]
fn both_record_loads_give_bit_identical_hits() {
    let ctx = context();
    assert!(
        ctx.int64,
        "{} has no SHADER_INT64 (lavapipe has): this test needs both layouts",
        ctx.info
    );
    let mut rng = Rng::new(21);
    let soup = synth::random_soup(20_000, 0.01, &mut rng);
    let bounds = synth::bounds(&soup);
    let mut rays = synth::random_rays(&bounds, 8_000, &mut rng);
    rays.extend(synth::aimed_rays(&soup, &bounds, 8_000, &mut rng));
    for (k, r) in rays.iter_mut().enumerate() {
        if k % 3 == 0 {
            let mut d = r.dir.to_array();
            d[k % 9 / 3] = 0.0;
            if Vec3::from_array(d).length() > 0.0 {
                r.dir = Vec3::from_array(d);
            }
        }
    }
    let bvh = Bvh::build(&soup);
    let wide = RayCaster::with_loads(ctx, &bvh, CastEntry::Range, true)
        .unwrap()
        .cast(&rays)
        .unwrap();
    let narrow = RayCaster::with_loads(ctx, &bvh, CastEntry::Range, false)
        .unwrap()
        .cast(&rays)
        .unwrap();
    let bits = |r: &CastResult| {
        (
            r.0.map(|h| (h.t.to_bits(), h.triangle, h.u.to_bits(), h.v.to_bits())),
            r.1,
        )
    };
    let mut hits = 0;
    for (k, (w, n)) in wide.iter().zip(&narrow).enumerate() {
        assert_eq!(bits(w), bits(n), "ray {k} {:?}", rays[k]);
        hits += w.0.is_some() as usize;
    }
    assert!(hits >= 6_000, "only {hits} hits");
    compare("64-bit loads", &bvh, &rays, &wide, true);
}

#[test]
fn gpu_matches_cpu_on_adversarial_soups() {
    let ctx = context();
    let mut rng = Rng::new(12);
    for offset in [Vec3::ZERO, Vec3::new(1e5, -1e5, 1e5)] {
        let soup = synth::adversarial_soup(offset, &mut rng);
        let bounds = synth::bounds(&soup);
        let mut rays = synth::aimed_rays(&soup, &bounds, 7_000, &mut rng);
        rays.extend(synth::random_rays(&bounds, 3_000, &mut rng));
        // Axis-parallel rays with signed zeros, from the grid of axis-aligned quads.
        for _ in 0..2_000 {
            let o = offset
                + Vec3::new(
                    rng.below(9) as f32,
                    rng.below(9) as f32,
                    rng.below(9) as f32,
                ) * 0.125;
            let mut d = Vec3::ZERO;
            d[rng.below(3)] = if rng.below(2) == 0 { 1.0 } else { -1.0 };
            d = Vec3::select(
                d.cmpeq(Vec3::ZERO),
                Vec3::splat(if rng.below(2) == 0 { 0.0 } else { -0.0 }),
                d,
            );
            rays.push(Ray::new(o, d));
        }
        // Rays leaving surfaces, the shape of shadow and bounce rays.
        for _ in 0..2_000 {
            let o = {
                let tri = soup[rng.below(soup.len())];
                rng.point_on(&tri)
            };
            let mut r = Ray::new(o, rng.unit_vector());
            r.t_min = 1e-4;
            rays.push(r);
        }
        let a = cast_and_compare(ctx, &format!("adversarial soup at {offset}"), &soup, &rays);
        assert!(a.hits >= 5_000, "only {} hits", a.hits);
    }
}

#[test]
fn gpu_matches_cpu_on_the_cornell_box() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.gltf");
    let scene = pathlab::scene::gltf::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let ctx = context();
    let camera = scene.camera(None).unwrap();
    let mut rng = Rng::new(13);
    let mut rays = Vec::new();
    let tan = (0.5 * camera.yfov).tan();
    for j in 0..100 {
        for i in 0..100 {
            let x = ((i as f32 + rng.f32()) / 100.0 * 2.0 - 1.0) * tan;
            let y = ((j as f32 + rng.f32()) / 100.0 * 2.0 - 1.0) * tan;
            rays.push(Ray::new(
                camera.position,
                camera.forward + x * camera.right() + y * camera.up,
            ));
        }
    }
    let bounds = scene.bounds();
    for _ in 0..5_000 {
        let o = {
            let tri = scene.positions[rng.below(scene.positions.len())];
            rng.point_on(&tri)
        };
        let mut r = Ray::new(o, rng.unit_vector());
        r.t_min = 1e-4;
        rays.push(r);
        rays.push(Ray::new(
            rng.vec3(bounds.min, bounds.max),
            rng.unit_vector(),
        ));
    }
    let a = cast_and_compare(ctx, "Cornell box", &scene.positions, &rays);
    assert!(a.hits >= 15_000, "only {} hits", a.hits);
}

#[test]
fn gpu_hoisted_triangles_ahead_of_the_bvh_match_the_whole_tree() {
    // The render kernels' ray casts for a scene split by bvh::hoist (shader def HOISTED): the
    // box's large triangles in straight-line code, then the BVH of the sphere from their hit.
    // Against the CPU reference's tree over every triangle, with the agreement rules above (the
    // straight-line test rounds differently from the watertight one, by up to about 1e-5 of
    // the scene's size, not of t: same triangle or a near tie at a shared edge).
    use pathlab::bvh::{gpu::hoisted_raycast_composition, hoist};
    let ctx = context();
    let scene = common::cornell_with_sphere(40, 80);
    let pos = &scene.positions;
    let split = hoist::split(pos, true);
    assert!(!split.hoisted.is_empty());
    let tris: Vec<[Vec3; 3]> = split.hoisted.iter().map(|&i| pos[i as usize]).collect();
    let kernel = hoisted_raycast_composition(ctx.int64, &tris, &split.hoisted)
        .compose()
        .unwrap();
    let caster = RayCaster::from_kernel(ctx, &split.bvh, &kernel, "cast_main").unwrap();
    // Rays from inside the box, and shadow-like rays of finite reach, none starting on a
    // surface (the public interface takes t in (0, t_max]).
    // A finite reach is kept away from the nearest hit by more than the straight-line test's
    // rounding, so that hit or miss does not hang on it.
    let mut rng = Rng::new(21);
    let b = scene.bounds();
    let size = (b.max - b.min).max_element();
    let whole = Bvh::build(pos);
    let inside = |rng: &mut Rng| {
        rng.vec3(
            b.min + 0.05 * (b.max - b.min),
            b.max - 0.05 * (b.max - b.min),
        )
    };
    let mut rays = Vec::new();
    while rays.len() < 20_000 {
        let mut r = Ray::new(inside(&mut rng), rng.unit_vector());
        if rays.len() % 2 == 1 {
            r.t_max = rng.range(0.0, 6.0);
            let far = whole.closest_hit(&Ray {
                t_max: f32::INFINITY,
                ..r
            });
            if far.is_some_and(|h| (h.t - r.t_max).abs() <= 10.0 * REL_T * size) {
                continue;
            }
        }
        rays.push(r);
    }
    let gpu = caster.cast(&rays).unwrap();
    let a = compare_within("hoisted", &whole, &rays, &gpu, true, size);
    let sphere_hits = gpu
        .iter()
        .filter(|(h, _)| h.is_some_and(|h| h.triangle >= 32))
        .count();
    assert!(
        a.hits >= 10_000 && sphere_hits >= 500,
        "{a:?}, {sphere_hits} sphere hits"
    );
}

#[test]
fn gpu_hoisted_and_tree_triangles_leave_no_gap_along_a_shared_edge() {
    // The unit square at y = 0 cut along its diagonal x = z: the half x ≥ z one triangle tested
    // ahead of the BVH (shader def HOISTED), the half x ≤ z 400 small triangles of a 20 × 20
    // grid in the BVH, whose diagonal vertices lie on the big triangle's edge. Every ray aimed
    // from above at a point of the square, most of them at the shared edge, must hit the plane:
    // a ray slipping between the two sets' tests would miss.
    use pathlab::bvh::gpu::hoisted_raycast_composition;
    let ctx = context();
    let n = 20;
    let p = |i: u32, j: u32| Vec3::new(i as f32 / n as f32, 0.0, j as f32 / n as f32);
    let mut pos = vec![[
        Vec3::ZERO,
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 1.0),
    ]];
    for i in 0..n {
        for j in i..n {
            if j == i {
                pos.push([p(i, i), p(i, i + 1), p(i + 1, i + 1)]);
            } else {
                pos.push([p(i, j), p(i + 1, j), p(i + 1, j + 1)]);
                pos.push([p(i, j), p(i + 1, j + 1), p(i, j + 1)]);
            }
        }
    }
    assert_eq!(pos.len(), 1 + n as usize * n as usize);
    let rest: Vec<u32> = (1..pos.len() as u32).collect();
    let bvh = Bvh::build_subset(&pos, &rest);
    let kernel = hoisted_raycast_composition(ctx.int64, &pos[..1], &[0])
        .compose()
        .unwrap();
    let caster = RayCaster::from_kernel(ctx, &bvh, &kernel, "cast_main").unwrap();
    let mut rng = Rng::new(22);
    let mut rays = Vec::new();
    for k in 0..20_000 {
        // Targets inside the square by 1e-3, most on the diagonal to within an ulp or so.
        let d = rng.range(1e-3, 1.0 - 1e-3);
        let target = if k % 4 == 0 {
            Vec3::new(d, 0.0, rng.range(1e-3, 1.0 - 1e-3))
        } else {
            Vec3::new(d + rng.range(-1e-7, 1e-7), 0.0, d)
        };
        let o = Vec3::new(
            rng.range(-1.0, 2.0),
            rng.range(0.2, 2.0),
            rng.range(-1.0, 2.0),
        );
        rays.push(Ray::new(o, target - o));
    }
    let gpu = caster.cast(&rays).unwrap();
    for (k, (r, (h, any))) in rays.iter().zip(&gpu).enumerate() {
        let h = h.unwrap_or_else(|| panic!("ray {k} {r:?}: no hit, it slipped through"));
        let y = r.origin.y + h.t * r.dir.y;
        assert!(
            y.abs() <= 1e-5 && *any,
            "ray {k}: hit {h:?} at y = {y}, any-hit {any}"
        );
    }
}

#[test]
fn gpu_public_interface_matches_the_range_kernel() {
    // trace_closest / trace_any mean t in (0, t_max]: the Range kernel with t_min = 0.
    let ctx = context();
    let mut rng = Rng::new(14);
    let soup = synth::adversarial_soup(Vec3::ZERO, &mut rng);
    let bvh = Bvh::build(&soup);
    let bounds = synth::bounds(&soup);
    let mut rays = synth::aimed_rays(&soup, &bounds, 10_000, &mut rng);
    for (k, r) in rays.iter_mut().enumerate() {
        if k % 2 == 0 {
            r.t_max = rng.range(0.0, 2.0);
        }
    }
    let range = RayCaster::new(ctx, &bvh, CastEntry::Range)
        .unwrap()
        .cast(&rays)
        .unwrap();
    let public = RayCaster::new(ctx, &bvh, CastEntry::Public)
        .unwrap()
        .cast(&rays)
        .unwrap();
    let mut range_hits = 0;
    for (k, (a, b)) in range.iter().zip(&public).enumerate() {
        assert_eq!(
            a, b,
            "ray {k}: the public entry points differ from bvh_traverse"
        );
        range_hits += a.0.is_some() as usize;
    }
    assert!(range_hits >= 5_000);
    compare("public interface", &bvh, &rays, &public, true);
}

#[test]
fn gpu_traversal_is_watertight() {
    let ctx = context();
    let mut rng = Rng::new(15);
    let m = Mat3::from_rotation_z(0.41)
        * Mat3::from_rotation_x(1.1)
        * Mat3::from_diagonal(Vec3::new(1.7, 0.9, 1.3));
    let offset = Vec3::new(3.1, -0.7, 12.5);
    let mut cube = synth::tessellated_cube(12);
    cube.transform(m, offset);
    let tris = cube.triangles();
    let bvh = Bvh::build(&tris);
    let mut rays = Vec::new();
    for &(a, b) in &cube.edges() {
        let (pa, pb) = (cube.vertices[a as usize], cube.vertices[b as usize]);
        for s in [0.0, 0.5, rng.f32(), rng.f32()] {
            let target = if s == 0.0 { pa } else { pa + s * (pb - pa) };
            let origin = m * rng.vec3(Vec3::splat(-0.8), Vec3::splat(0.8)) + offset;
            rays.push(Ray::new(origin, target - origin));
        }
    }
    let gpu = RayCaster::new(ctx, &bvh, CastEntry::Range)
        .unwrap()
        .cast(&rays)
        .unwrap();
    for (k, (ray, (hit, any))) in rays.iter().zip(&gpu).enumerate() {
        let h = hit.unwrap_or_else(|| panic!("ray {k} {ray:?} escaped the closed cube on the GPU"));
        assert!((h.t - 1.0).abs() < 1e-3, "ray {k}: t = {}", h.t);
        assert!(any, "ray {k}: any-hit missed");
    }
    assert!(rays.len() > 10_000);
    compare("watertight cube", &bvh, &rays, &gpu, true);
}

// ---------------------------------------------------------------------------------------------
// Throughput
// ---------------------------------------------------------------------------------------------

/// This process's CPU time in seconds, all threads (lavapipe's workers included), from
/// /proc/self/stat (clock ticks of 1/100 s).
fn process_cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<f64> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|f| f.parse().ok())
        .collect();
    // After the command name: state (not numeric, dropped), then utime and stime are the 12th
    // and 13th numeric fields.
    fields
        .get(10)
        .zip(fields.get(11))
        .map_or(f64::NAN, |(u, s)| (u + s) / 100.0)
}

/// Rays per second of the closest-hit and any-hit kernels, by wall clock over the dispatches
/// and per CPU-second (lavapipe's threads share the machine with everything else, so the CPU
/// figure is the steadier one), after a warm-up cast that pays for the driver's shader
/// compilation. Printed, not asserted: it measures the machine as much as the code. The results
/// of the timed casts are checked against the CPU reference on a sample.
#[test]
fn gpu_traversal_rate() {
    let ctx = context();
    let mut rng = Rng::new(16);
    let cornell = pathlab::scene::gltf::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.gltf"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let soup = synth::random_soup(100_000, 0.004, &mut rng);
    let sphere = synth::uv_sphere(250, 500, |d| {
        1.0 + 0.05 * (13.0 * d.x).sin() * (11.0 * d.y).cos()
    })
    .triangles();
    for (label, positions, n) in [
        ("Cornell box (32 tris)", &cornell.positions, 1 << 18),
        ("random soup (100k tris)", &soup, 1 << 17),
        ("bumpy sphere (250k tris)", &sphere, 1 << 17),
    ] {
        let bvh = Bvh::build(positions);
        let bounds = synth::bounds(positions);
        // Half primary-like rays from outside aimed at the geometry, half bounce-like rays
        // leaving surfaces in random directions.
        let mut rays = Vec::with_capacity(n);
        let e = bounds.extent();
        let eye = bounds.center() - Vec3::new(0.0, 0.0, 1.5 * e.max_element());
        for k in 0..n {
            if k % 2 == 0 {
                let target = rng.vec3(bounds.min, bounds.max);
                rays.push(Ray::new(eye, target - eye));
            } else {
                let o = {
                    let tri = positions[rng.below(positions.len())];
                    rng.point_on(&tri)
                };
                let mut r = Ray::new(o, rng.unit_vector());
                r.t_min = 1e-4;
                rays.push(r);
            }
        }
        for (entry, what) in [
            (CastEntry::ClosestOnly, "closest"),
            (CastEntry::AnyOnly, "any"),
        ] {
            let caster = RayCaster::new(ctx, &bvh, entry).unwrap();
            let (_, first) = caster.cast_timed(&rays[..4096]).unwrap();
            let cpu0 = process_cpu_seconds();
            let (results, seconds) = caster.cast_timed(&rays).unwrap();
            let cpu = process_cpu_seconds() - cpu0;
            eprintln!(
                "{label}: {what}-hit {:.2} M rays/s wall, {:.2} M rays/CPU-s ({n} rays; \
                 first dispatch incl. compile {:.2} s) on {}",
                n as f64 / seconds * 1e-6,
                n as f64 / cpu * 1e-6,
                first,
                ctx.info.name
            );
            let sample: Vec<usize> = (0..n).step_by(97).collect();
            for &k in &sample {
                let r = cpu_ray(&rays[k]);
                match entry {
                    CastEntry::ClosestOnly => {
                        let (c, g) = (bvh.closest_hit(&r), results[k].0);
                        assert_eq!(
                            c.is_some(),
                            g.is_some(),
                            "{label}: ray {k}: CPU {c:?}, GPU {g:?}"
                        );
                    }
                    _ => assert_eq!(
                        bvh.any_hit(&r),
                        results[k].1,
                        "{label}: ray {k}: any-hit differs"
                    ),
                }
            }
        }
    }
}
