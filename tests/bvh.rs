//! The BVH on the CPU: structure, depth cap, memory, and agreement of the traversal with brute
//! force over about 150k rays (random and adversarial soups, axis-parallel rays, rays starting
//! on or inside geometry, the Cornell box), plus watertightness on closed meshes.
//!
//! Agreement is exact: the BVH and the brute force use the same watertight test and resolve
//! ties in `t` to the lowest triangle index, so any difference at all is a lost or invented hit.
//! Every comparison also checks the brief's weaker rule (same triangle, or `t` within 1e-6
//! relative) and `any_hit == closest_hit.is_some()`.

use glam::{Mat3, Vec3};
use pathlab::bvh::synth::{self, Rng};
use pathlab::bvh::{
    brute_force_any, brute_force_closest, decode_leaf, wide, Bvh, GpuNode, GpuTriangle,
    GpuTriangleTail, GpuTriangleVerts, Hit, WideNode, MAX_DEPTH, MAX_LEAF_SIZE,
};
use pathlab::geometry::Ray;
use std::path::Path;

mod common;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// Checks every ray against brute force; returns how many hit.
fn check_agreement(label: &str, positions: &[[Vec3; 3]], bvh: &Bvh, rays: &[Ray]) -> usize {
    let mut hits = 0;
    for (k, ray) in rays.iter().enumerate() {
        let b = bvh.closest_hit(ray);
        let f = brute_force_closest(positions, ray);
        match (b, f) {
            (None, None) => {}
            (Some(b), Some(f)) => {
                let tie = (b.t - f.t).abs() <= 1e-6 * f.t.abs();
                assert!(
                    b.triangle == f.triangle || tie,
                    "{label}: ray {k} {ray:?}: BVH hit {b:?}, brute force {f:?}"
                );
                assert_eq!(b, f, "{label}: ray {k} {ray:?}: hits differ");
                check_hit_point(label, positions, ray, &b);
                hits += 1;
            }
            _ => panic!("{label}: ray {k} {ray:?}: BVH {b:?}, brute force {f:?}"),
        }
        let any = bvh.any_hit(ray);
        assert_eq!(
            any,
            b.is_some(),
            "{label}: ray {k} {ray:?}: any_hit disagrees with closest_hit"
        );
        assert_eq!(
            brute_force_any(positions, ray),
            any,
            "{label}: ray {k}: brute-force any_hit differs"
        );
    }
    hits
}

/// The barycentrics reproduce the hit point: `(1−u−v) p0 + u p1 + v p2 ≈ o + t d`, with `t` in
/// range and `u, v, 1−u−v` in [0, 1] (up to rounding).
fn check_hit_point(label: &str, positions: &[[Vec3; 3]], ray: &Ray, h: &Hit) {
    assert!(
        h.t >= ray.t_min && h.t <= ray.t_max,
        "{label}: t {} outside the ray's range",
        h.t
    );
    let p = &positions[h.triangle as usize];
    let w = 1.0 - h.u - h.v;
    for b in [h.u, h.v, w] {
        assert!(
            (-1e-4..=1.0 + 1e-4).contains(&b),
            "{label}: barycentric {b} out of range in {h:?}"
        );
    }
    // Grazing hits amplify the rounding of the edge functions; check the well-conditioned ones.
    let n = pathlab::geometry::triangle_normal(p);
    if n.normalize_or_zero().dot(ray.dir.normalize()).abs() < 0.1 {
        return;
    }
    let on_tri = w * p[0] + h.u * p[1] + h.v * p[2];
    let on_ray = ray.at(h.t);
    // o + t d rounds relative to |o| and |t d|, the vertices relative to their own size.
    let scale = p.iter().fold(
        ray.origin
            .abs()
            .max_element()
            .max((h.t * ray.dir).abs().max_element()),
        |m, q| m.max(q.abs().max_element()),
    );
    let edge = (p[1] - p[0])
        .length()
        .max((p[2] - p[0]).length())
        .max((p[2] - p[1]).length());
    assert!(
        (on_tri - on_ray).length() <= 1e-4 * (scale + edge),
        "{label}: hit point {on_ray} is not the barycentric point {on_tri} ({h:?})"
    );
}

fn built(positions: &[[Vec3; 3]]) -> Bvh {
    let bvh = Bvh::build(positions);
    let report = bvh.validate(positions).expect("the BVH layout is valid");
    assert!(
        report.depth <= MAX_DEPTH,
        "depth {} exceeds the cap {MAX_DEPTH}",
        report.depth
    );
    assert_eq!(report.depth, bvh.stats.depth);
    assert_eq!(report.leaves, bvh.stats.leaves);
    let wide = report
        .wide
        .as_ref()
        .expect("the builder's trees have a wide tree");
    assert_eq!(wide.nodes, bvh.stats.wide_nodes);
    assert!(wide.stack <= MAX_DEPTH);
    // The stack bound `pathlab info` prints is the one the check finds.
    assert_eq!(wide.stack, pathlab::bvh::wide::stack_bound(&bvh.wide));
    bvh
}

/// Random `[t_min, t_max]` for some rays: (0, ∞), (0, d), (d, ∞), (d1, d2).
fn with_random_ranges(rays: &mut [Ray], scale: f32, rng: &mut Rng) {
    for r in rays.iter_mut() {
        let len = r.dir.length();
        match rng.below(4) {
            0 => {}
            1 => r.t_max = rng.range(0.0, 2.0 * scale) / len,
            2 => r.t_min = rng.range(0.0, scale) / len,
            _ => {
                let a = rng.range(0.0, 2.0 * scale) / len;
                let b = rng.range(0.0, 2.0 * scale) / len;
                (r.t_min, r.t_max) = (a.min(b), a.max(b));
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Agreement with brute force
// ---------------------------------------------------------------------------------------------

#[test]
fn random_soups_match_brute_force() {
    let mut rng = Rng::new(1);
    let mut total = 0;
    for &(n, size, rays) in &[
        (1usize, 0.5f32, 2000usize),
        (2, 0.5, 2000),
        (7, 0.3, 3000),
        (100, 0.1, 8000),
        (3000, 0.03, 30000),
    ] {
        let soup = synth::random_soup(n, size, &mut rng);
        let bvh = built(&soup);
        let bounds = synth::bounds(&soup);
        let mut rs = synth::random_rays(&bounds, rays / 2, &mut rng);
        rs.extend(synth::aimed_rays(&soup, &bounds, rays - rays / 2, &mut rng));
        with_random_ranges(&mut rs, 1.0, &mut rng);
        let hits = check_agreement(&format!("soup of {n}"), &soup, &bvh, &rs);
        assert!(
            hits * 5 >= rs.len(),
            "soup of {n}: only {hits} of {} rays hit",
            rs.len()
        );
        total += rs.len();
    }
    assert_eq!(total, 45_000);
}

#[test]
fn adversarial_soups_match_brute_force() {
    let mut rng = Rng::new(2);
    for offset in [
        Vec3::ZERO,
        Vec3::new(1e5, -1e5, 1e5),
        Vec3::new(-3.3e4, 7.0, 0.0),
    ] {
        let soup = synth::adversarial_soup(offset, &mut rng);
        let bvh = built(&soup);
        let bounds = synth::bounds(&soup);
        let mut rays = synth::aimed_rays(&soup, &bounds, 7000, &mut rng);
        rays.extend(synth::random_rays(&bounds, 3000, &mut rng));
        with_random_ranges(&mut rays, 1e4, &mut rng);
        let hits = check_agreement(&format!("adversarial soup at {offset}"), &soup, &bvh, &rays);
        assert!(
            hits >= 3000,
            "adversarial soup at {offset}: only {hits} hits"
        );
    }
}

#[test]
fn axis_parallel_rays_match_brute_force() {
    let mut rng = Rng::new(3);
    let soup = synth::adversarial_soup(Vec3::ZERO, &mut rng);
    let bvh = built(&soup);
    let mut rays = Vec::new();
    // Origins on the grid of axis-aligned quads (planes 0, 0.25, …, 1, i.e. exactly on node box
    // faces and shared edges), and random ones; directions ±eᵢ with signed zeros, plus ones with
    // a component far below the slab test's zero threshold.
    let grid = |rng: &mut Rng| rng.below(13) as f32 * 0.125 - 0.25;
    for k in 0..15_000 {
        let origin = if k % 2 == 0 {
            Vec3::new(grid(&mut rng), grid(&mut rng), grid(&mut rng))
        } else {
            rng.vec3(Vec3::splat(-0.5), Vec3::splat(1.5))
        };
        let axis = rng.below(3);
        let sign = if rng.below(2) == 0 { 1.0 } else { -1.0 };
        let mut dir = Vec3::ZERO;
        dir[axis] = sign * rng.range(0.5, 2.0);
        for other in [(axis + 1) % 3, (axis + 2) % 3] {
            dir[other] = match rng.below(4) {
                0 => -0.0,
                1 => 0.0,
                2 => 1e-35 * sign,
                _ => rng.range(-1e-3, 1e-3),
            };
        }
        rays.push(Ray::new(origin, dir));
    }
    let hits = check_agreement("axis-parallel rays", &soup, &bvh, &rays);
    assert!(hits >= 3000, "axis-parallel rays: only {hits} hits");
}

#[test]
fn rays_starting_on_and_inside_geometry_match_brute_force() {
    let mut rng = Rng::new(4);
    let mut cube = synth::tessellated_cube(6);
    cube.transform(
        Mat3::from_rotation_y(0.3) * Mat3::from_rotation_x(-0.7),
        Vec3::new(0.5, 0.25, -2.0),
    );
    let mut soup = cube.triangles();
    soup.extend(synth::random_soup(1500, 0.05, &mut rng));
    let bvh = built(&soup);
    let mut rays = Vec::new();
    for k in 0..15_000 {
        let tri = &soup[rng.below(soup.len())];
        let origin = match k % 3 {
            0 => rng.point_on(tri),
            1 => tri[rng.below(3)],
            _ => rng.vec3(Vec3::splat(-0.5), Vec3::splat(1.0)),
        };
        let mut ray = Ray::new(origin, rng.unit_vector());
        if k % 5 == 0 {
            ray.t_min = 1e-4;
        }
        rays.push(ray);
    }
    let hits = check_agreement("rays from surfaces", &soup, &bvh, &rays);
    assert!(hits >= 7000, "rays from surfaces: only {hits} hits");
}

#[test]
fn cornell_box_matches_brute_force() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell-box.gltf");
    if !path.exists() {
        eprintln!("{} is missing; skipping the Cornell box", path.display());
        return;
    }
    let scene = pathlab::scene::gltf::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let bvh = built(&scene.positions);
    let camera = scene.camera(None).unwrap();
    let mut rng = Rng::new(5);
    let mut rays = Vec::new();
    // Camera rays through a jittered 60 × 60 grid, and rays between random points of the box.
    let tan = (0.5 * camera.yfov).tan();
    for j in 0..60 {
        for i in 0..60 {
            let x = ((i as f32 + rng.f32()) / 60.0 * 2.0 - 1.0) * tan;
            let y = ((j as f32 + rng.f32()) / 60.0 * 2.0 - 1.0) * tan;
            let d = camera.forward + x * camera.right() + y * camera.up;
            rays.push(Ray::new(camera.position, d));
        }
    }
    let bounds = scene.bounds();
    for _ in 0..6400 {
        let o = rng.vec3(bounds.min, bounds.max);
        rays.push(Ray::new(o, rng.unit_vector()));
    }
    let hits = check_agreement("Cornell box", &scene.positions, &bvh, &rays);
    assert!(
        hits >= 8000,
        "Cornell box: only {hits} of {} rays hit",
        rays.len()
    );
}

// ---------------------------------------------------------------------------------------------
// Watertightness
// ---------------------------------------------------------------------------------------------

/// Rays from inside a closed convex mesh aimed exactly at its edges and vertices must all hit,
/// at `t ≈ 1` (the aim point is `origin + dir`).
fn check_watertight(
    label: &str,
    mesh: &synth::IndexedMesh,
    interior: &dyn Fn(&mut Rng) -> Vec3,
    rng: &mut Rng,
) -> usize {
    let tris = mesh.triangles();
    let bvh = built(&tris);
    let edges = mesh.edges();
    let mut count = 0;
    for (k, &(a, b)) in edges.iter().enumerate() {
        let (pa, pb) = (mesh.vertices[a as usize], mesh.vertices[b as usize]);
        for s in [0.0, 0.5, rng.f32(), rng.f32()] {
            let target = if s == 0.0 { pa } else { pa + s * (pb - pa) };
            let origin = interior(rng);
            let ray = Ray::new(origin, target - origin);
            let hit = bvh.closest_hit(&ray);
            let h =
                hit.unwrap_or_else(|| panic!("{label}: ray {ray:?} at edge {k} (s = {s}) escaped"));
            assert!(
                (h.t - 1.0).abs() < 1e-3,
                "{label}: edge {k}: hit at t = {} instead of 1",
                h.t
            );
            assert!(bvh.any_hit(&ray));
            assert!(
                brute_force_closest(&tris, &ray).is_some(),
                "{label}: brute force let ray {ray:?} through"
            );
            count += 1;
        }
    }
    count
}

#[test]
fn closed_meshes_are_watertight() {
    let mut rng = Rng::new(6);
    let m = Mat3::from_rotation_z(0.41)
        * Mat3::from_rotation_x(1.1)
        * Mat3::from_diagonal(Vec3::new(1.7, 0.9, 1.3));
    let offset = Vec3::new(3.1, -0.7, 12.5);
    let mut cube = synth::tessellated_cube(9);
    cube.transform(m, offset);
    let inside_cube = |rng: &mut Rng| m * rng.vec3(Vec3::splat(-0.8), Vec3::splat(0.8)) + offset;
    let n = check_watertight("cube", &cube, &inside_cube, &mut rng);

    let mut sphere = synth::uv_sphere(40, 80, |_| 2.0);
    sphere.transform(
        Mat3::from_diagonal(Vec3::new(1.0, 0.7, 1.3)),
        Vec3::new(-1e3, 2e3, 5e2),
    );
    let inside_sphere =
        |rng: &mut Rng| Vec3::new(-1e3, 2e3, 5e2) + rng.vec3(Vec3::splat(-0.5), Vec3::splat(0.5));
    let n2 = check_watertight("sphere", &sphere, &inside_sphere, &mut rng);
    assert!(n + n2 > 40_000, "only {} watertightness rays", n + n2);
}

// ---------------------------------------------------------------------------------------------
// Structure, depth cap and memory
// ---------------------------------------------------------------------------------------------

#[test]
fn layout_sizes_match_the_shader() {
    assert_eq!(std::mem::size_of::<GpuNode>(), 64);
    assert_eq!(std::mem::size_of::<GpuTriangle>(), 40);
    assert_eq!(std::mem::offset_of!(GpuNode, left), 48);
    assert_eq!(std::mem::offset_of!(GpuNode, right), 52);
    assert_eq!(std::mem::offset_of!(GpuTriangle, index), 36);
    assert_eq!(std::mem::size_of::<GpuTriangleVerts>(), 32);
    assert_eq!(std::mem::size_of::<GpuTriangleTail>(), 8);
    assert_eq!(std::mem::offset_of!(GpuTriangleTail, index), 4);
    // The stack size is the shared def BVH_MAX_DEPTH (from MAX_DEPTH), never a literal.
    let wgsl = pathlab::shader::source("bvh/traverse.wgsl").unwrap();
    assert!(
        wgsl.contains("const bvh_STACK_SIZE: u32 = #{BVH_MAX_DEPTH}u;"),
        "traverse.wgsl's stack size must be the shared def"
    );
    // The stack is MAX_DEPTH entries in registers of four (st0 ... st7), which the shader
    // asserts is its depth.
    assert!(wgsl.contains("const_assert bvh_STACK_SIZE == 32u;"));
    let composed = pathlab::bvh::gpu::raycast_kernel(false)
        .unwrap()
        .wgsl()
        .unwrap();
    let last = MAX_DEPTH / 4 - 1;
    assert!(
        composed.contains(&format!("var st{last}"))
            && !composed.contains(&format!("var st{}", last + 1)),
        "the composed traversal's stack holds MAX_DEPTH entries"
    );
    // The wide node the GPU reads (src/bvh/wide.rs).
    assert_eq!(std::mem::size_of::<WideNode>(), 64);
    assert_eq!(std::mem::offset_of!(WideNode, exponents), 12);
    assert_eq!(std::mem::offset_of!(WideNode, children), 16);
    assert_eq!(std::mem::offset_of!(WideNode, qlo), 32);
    assert_eq!(std::mem::offset_of!(WideNode, qhi), 44);
}

#[test]
fn stats_are_sane_on_a_100k_soup() {
    let mut rng = Rng::new(7);
    let soup = synth::random_soup(100_000, 0.004, &mut rng);
    let bvh = built(&soup);
    let s = &bvh.stats;
    let report = bvh.validate(&soup).unwrap();
    eprintln!("100k soup: {s:?}");
    assert_eq!(s.triangles, 100_000);
    assert_eq!(s.nodes, bvh.nodes.len());
    assert_eq!(
        s.nodes + 1,
        s.leaves,
        "a binary tree has one leaf more than inner nodes"
    );
    assert!(s.max_leaf_size as usize <= MAX_LEAF_SIZE && s.min_leaf_size >= 1);
    assert_eq!(
        (report.min_leaf_size, report.max_leaf_size),
        (s.min_leaf_size, s.max_leaf_size)
    );
    assert!((s.avg_leaf_size - 100_000.0 / s.leaves as f32).abs() < 1e-3);
    assert!(
        (report.sah_cost - s.sah_cost).abs() <= 1e-3 * s.sah_cost,
        "builder SAH {} vs measured {}",
        s.sah_cost,
        report.sah_cost
    );
    // Every ray through the root pays at least one node visit (the root's area is the unit);
    // binned_sah_beats_median_splits compares the cost with a tree of median splits.
    assert!(
        s.sah_cost >= pathlab::bvh::COST_NODE && s.sah_cost < 1000.0,
        "SAH cost {}",
        s.sah_cost
    );
    let (verts, tails) = bvh.gpu_triangles();
    assert_eq!(
        s.bytes,
        bvh.node_bytes().len()
            + std::mem::size_of_val(&verts[..])
            + std::mem::size_of_val(&tails[..])
    );
    assert_eq!(s.bytes, 64 * s.wide_nodes + 40 * s.triangles);
    assert_eq!(s.wide_nodes, bvh.wide.len());
    // The collapse fills the wide nodes: on this soup 3.12 children per node of 4 (the binary
    // tree's leaves hold 1 to 3 triangles), boxes 4.6% larger in surface area than exact ones
    // (8-bit grids).
    let wide = report.wide.as_ref().unwrap();
    eprintln!("100k soup, wide tree: {wide:?}");
    assert!(
        wide.mean_children >= 3.0,
        "{} children per wide node",
        wide.mean_children
    );
    assert!(
        wide.mean_area_ratio >= 1.0 && wide.mean_area_ratio < 1.1,
        "quantized boxes {}x the exact area",
        wide.mean_area_ratio
    );
    assert!(
        s.bytes_per_triangle <= 72.0,
        "{} bytes per triangle",
        s.bytes_per_triangle
    );
    assert!(s.depth >= 12 && s.depth <= MAX_DEPTH, "depth {}", s.depth);
    assert_eq!(s.median_splits, 0, "a random soup needs no fallback splits");
}

/// 400 triangles, each 1.15× farther out than the last and proportionally larger: binned SAH
/// peels them off a few at a time and the tree gets deep.
fn exponential_chain() -> Vec<[Vec3; 3]> {
    (0..400)
        .map(|i| {
            let x = 1.15f32.powi(i - 200);
            [
                Vec3::new(x, 0.0, 0.0),
                Vec3::new(1.1 * x, 0.1 * x, 0.0),
                Vec3::new(x, 0.0, 0.1 * x),
            ]
        })
        .collect()
}

#[test]
fn depth_cap_holds_on_exponentially_spaced_triangles() {
    // Each triangle sits 1.15× farther out than the last and is proportionally larger: binned
    // SAH peels them off a few at a time and the tree gets deep. (Float range limits how deep:
    // about 35 levels, so the fallback is tested with lower caps too.)
    let soup = exponential_chain();
    let mut rng = Rng::new(8);
    let mut rays = Vec::new();
    for t in &soup {
        let target = (t[0] + t[1] + t[2]) / 3.0;
        let origin = target + Vec3::new(0.0, 0.01, -1.0) * target.x;
        rays.push(Ray::new(origin, target - origin));
        let o = Vec3::new(0.0, 0.02, -0.5);
        rays.push(Ray::new(o, rng.point_on(t) - o));
    }
    let natural = built(&soup);
    assert!(
        natural.stats.depth >= 25,
        "the chain is only {} deep",
        natural.stats.depth
    );
    check_agreement("exponential chain", &soup, &natural, &rays);
    for cap in [20, 12] {
        let bvh = Bvh::build_with_depth_cap(&soup, cap);
        let report = bvh.validate(&soup).unwrap();
        assert!(report.depth <= cap, "cap {cap}: depth {}", report.depth);
        assert!(bvh.stats.median_splits > 0, "cap {cap} never engaged");
        let hits = check_agreement(&format!("exponential chain, cap {cap}"), &soup, &bvh, &rays);
        assert!(
            hits >= 600,
            "cap {cap}: only {hits} of {} rays hit",
            rays.len()
        );
    }
}

#[test]
fn binned_sah_beats_median_splits() {
    // The lowest depth cap forces median splits from the root down (as far as the cap binds).
    // Median splits are close to optimal on uniform soups, so each case states its own margin:
    // uniform (SAH no worse), the adversarial mix of sizes, and clustered geometry (dense
    // clumps and a few large triangles far apart), where SAH should win by far.
    let mut rng = Rng::new(9);
    let mut clustered = Vec::new();
    for _ in 0..12 {
        let centre = rng.vec3(Vec3::splat(-10.0), Vec3::splat(10.0));
        let radius = rng.range(0.02, 0.3);
        for t in synth::random_soup(1500, 0.01, &mut rng) {
            clustered.push(t.map(|p| centre + radius * (p - Vec3::splat(0.5))));
        }
    }
    clustered.extend(
        synth::random_soup(40, 3.0, &mut rng)
            .into_iter()
            .map(|t| t.map(|p| 20.0 * p - Vec3::splat(10.0))),
    );
    for (label, soup, ratio) in [
        ("uniform", synth::random_soup(20_000, 0.01, &mut rng), 1.0),
        (
            "adversarial",
            synth::adversarial_soup(Vec3::ZERO, &mut rng),
            0.8,
        ),
        ("clustered", clustered, 0.5),
    ] {
        let sah = built(&soup);
        let median = Bvh::build_with_depth_cap(&soup, 1);
        median.validate(&soup).unwrap();
        // The lowest cap leaves room for (almost) nothing but median splits near the root.
        assert!(median.stats.median_splits > 0 && median.stats.depth <= sah.stats.depth);
        eprintln!(
            "{label}: SAH cost {} (binned) vs {} (median)",
            sah.stats.sah_cost, median.stats.sah_cost
        );
        assert!(
            sah.stats.sah_cost <= ratio * median.stats.sah_cost,
            "{label}: binned SAH {} vs median splits {}",
            sah.stats.sah_cost,
            median.stats.sah_cost
        );
    }
}

#[test]
fn coincident_triangles_use_median_splits_and_the_lowest_index_wins() {
    let tri = [
        Vec3::new(0.0, 0.0, 1.0),
        Vec3::new(1.0, 0.0, 1.0),
        Vec3::new(0.0, 1.0, 1.0),
    ];
    let soup = vec![tri; 1000];
    let bvh = built(&soup);
    assert!(bvh.stats.median_splits > 0);
    assert!(bvh.stats.max_leaf_size as usize <= MAX_LEAF_SIZE);
    let ray = Ray::new(Vec3::new(0.2, 0.2, 0.0), Vec3::Z);
    let h = bvh.closest_hit(&ray).unwrap();
    assert_eq!(h.triangle, 0);
    assert_eq!(h.t, 1.0);
    assert!((h.u - 0.2).abs() < 1e-6 && (h.v - 0.2).abs() < 1e-6);
}

#[test]
fn a_single_triangle_is_one_wrapped_leaf() {
    let tri = [
        Vec3::new(-1.0, -1.0, 3.0),
        Vec3::new(1.0, -1.0, 3.0),
        Vec3::new(0.0, 1.0, 3.0),
    ];
    let bvh = built(&[tri]);
    assert_eq!(bvh.nodes.len(), 1);
    assert_eq!(bvh.stats.depth, 1);
    assert_eq!(decode_leaf(bvh.nodes[0].left), Some((0, 1)));
    assert_eq!(decode_leaf(bvh.nodes[0].right), Some((0, 0)));
    assert_eq!(bvh.wide.len(), 1);
    assert_eq!(
        bvh.wide[0].children,
        [
            bvh.nodes[0].left,
            wide::EMPTY_REF,
            wide::EMPTY_REF,
            wide::EMPTY_REF
        ]
    );
    let front = Ray::new(Vec3::ZERO, Vec3::Z);
    let back = Ray::new(Vec3::new(0.0, 0.0, 6.0), -Vec3::Z);
    for ray in [front, back] {
        let h = bvh.closest_hit(&ray).expect("both faces are hit");
        assert_eq!((h.triangle, h.t), (0, 3.0));
    }
    assert!(bvh.closest_hit(&Ray::new(Vec3::ZERO, -Vec3::Z)).is_none());
    let mut short = front;
    short.t_max = 2.999;
    assert!(!bvh.any_hit(&short));
    short.t_max = 3.0;
    assert!(bvh.any_hit(&short), "t_max is inclusive");
    let mut late = front;
    late.t_min = 3.0;
    assert!(bvh.any_hit(&late), "t_min is inclusive");
    late.t_min = 3.001;
    assert!(!bvh.any_hit(&late));
    assert!(
        bvh.closest_hit(&Ray::new(Vec3::ZERO, Vec3::ZERO)).is_none(),
        "a zero direction hits nothing"
    );
}

// ---------------------------------------------------------------------------------------------
// The wide tree
// ---------------------------------------------------------------------------------------------

/// Quantization keeps every decoded box around what it holds, at any scale and offset: 1-cm,
/// 1e-9 and 1e9 triangles, around the origin and far from it, each grid step a power of two
/// that f32 adds exactly. (The watertight test's numerator is cubic in the coordinates, so it
/// underflows below about 1e-12 and overflows above 1e12, with or without a BVH.) `validate` checks the containment per child; the rays check that
/// no hit is lost to a box that rounded inwards.
#[test]
fn quantized_boxes_contain_their_children_at_every_scale() {
    let mut rng = Rng::new(21);
    for (scale, offset) in [
        (0.01f32, Vec3::ZERO),
        (0.01, Vec3::new(1e6, -5e5, 1e6)),
        (1e-9, Vec3::ZERO),
        (1e-9, Vec3::splat(3e-6)),
        (1e9, Vec3::new(-3e10, 0.0, 1e10)),
    ] {
        let soup: Vec<[Vec3; 3]> = synth::random_soup(2000, 0.05, &mut rng)
            .into_iter()
            .map(|t| t.map(|p| offset + p * scale * 20.0))
            .collect();
        let bvh = built(&soup);
        let bounds = synth::bounds(&soup);
        let mut rays = synth::aimed_rays(&soup, &bounds, 3000, &mut rng);
        rays.extend(synth::random_rays(&bounds, 1000, &mut rng));
        let hits = check_agreement(&format!("scale {scale} at {offset}"), &soup, &bvh, &rays);
        assert!(hits >= 2500, "scale {scale} at {offset}: only {hits} hits");
    }
}

/// `validate` finds a box that lost the lowest grid step of one child, and a wrong exponent.
#[test]
fn the_wide_check_finds_a_box_rounded_inwards() {
    let mut rng = Rng::new(22);
    let soup = synth::random_soup(500, 0.05, &mut rng);
    let bvh = built(&soup);
    // Some child whose upper x corner is above the bottom of the grid: lower it by one step.
    let (i, c) = (0..bvh.wide.len())
        .flat_map(|i| (0..wide::WIDTH).map(move |c| (i, c)))
        .find(|&(i, c)| {
            bvh.wide[i].children[c] != wide::EMPTY_REF && (bvh.wide[i].qhi[0] >> (8 * c)) & 0xff > 1
        })
        .unwrap();
    let mut shrunk = bvh.clone();
    shrunk.wide[i].qhi[0] -= 1 << (8 * c);
    let err = wide::validate(&shrunk.wide, &shrunk.triangles).unwrap_err();
    assert!(err.contains("does not contain"), "{err}");
    let mut coarse = bvh.clone();
    coarse.wide[i].exponents -= 1; // halves the x step: every box on x shrinks towards the origin
    assert!(wide::validate(&coarse.wide, &coarse.triangles).is_err());
    assert!(wide::validate(&bvh.wide, &bvh.triangles).is_ok());
}

/// The collapse keeps the traversal stack within MAX_DEPTH entries on the deepest trees the
/// builder makes (the exponential chain reaches the depth cap), where merging nodes freely
/// would not: a step pushes up to three children.
#[test]
fn the_collapse_keeps_the_stack_bound_on_deep_trees() {
    let soup = exponential_chain();
    for cap in [MAX_DEPTH, 20] {
        let bvh = Bvh::build_with_depth_cap(&soup, cap);
        let report = bvh.validate(&soup).unwrap();
        let wide = report.wide.as_ref().unwrap();
        eprintln!("chain, cap {cap}: binary depth {}, {wide:?}", report.depth);
        assert!(wide.stack <= MAX_DEPTH);
        assert!(wide.depth < report.depth, "the wide tree is shallower");
    }
    // A binary tree deeper than the bound allows is refused, not collapsed into one that could
    // overflow the stack: a chain of MAX_DEPTH + 1 inner nodes.
    let chain: Vec<GpuNode> = (0..=MAX_DEPTH)
        .map(|i| GpuNode {
            left_min: [0.0; 3],
            left_max: [1.0; 3],
            right_min: [0.0; 3],
            right_max: [1.0; 3],
            left: if i == MAX_DEPTH {
                leaf_ref_for_test(0)
            } else {
                i + 1
            },
            right: leaf_ref_for_test(i + 1),
            pad: [0; 2],
        })
        .collect();
    assert!(wide::collapse(&chain).is_err());
    assert!(wide::collapse(
        &chain[1..]
            .iter()
            .map(|n| GpuNode {
                left: if n.left & (1 << 31) == 0 {
                    n.left - 1
                } else {
                    n.left
                },
                ..*n
            })
            .collect::<Vec<_>>()
    )
    .is_ok());
}

/// A leaf of one triangle at `first` (the layout's encoding: src/bvh/mod.rs).
fn leaf_ref_for_test(first: u32) -> u32 {
    (1 << 31) | (1 << 27) | first
}

/// Boxes whose surface areas exceed f32's range (a ground quad 2e20 across beside ordinary
/// triangles) still collapse: the collapse orders its costs in f64.
#[test]
fn huge_triangles_collapse_and_match_brute_force() {
    let mut rng = Rng::new(23);
    let mut soup = synth::random_soup(300, 0.05, &mut rng);
    soup.push([
        Vec3::new(-1e20, -1.0, -1e20),
        Vec3::new(1e20, -1.0, -1e20),
        Vec3::new(1e20, -1.0, 1e20),
    ]);
    soup.push([
        Vec3::new(-1e20, -1.0, -1e20),
        Vec3::new(1e20, -1.0, 1e20),
        Vec3::new(-1e20, -1.0, 1e20),
    ]);
    let bvh = built(&soup);
    let bounds = synth::bounds(&soup[..300]);
    let mut rays = synth::aimed_rays(&soup[..300], &bounds, 2000, &mut rng);
    rays.extend((0..500).map(|_| {
        let o = rng.vec3(Vec3::ZERO, Vec3::ONE);
        Ray::new(
            o,
            Vec3::new(rng.range(-1.0, 1.0), -1.0, rng.range(-1.0, 1.0)),
        )
    }));
    let hits = check_agreement("huge ground", &soup, &bvh, &rays);
    assert!(hits >= 2000, "only {hits} hits");
}

/// 300k more rays over 30 adversarial soups: `cargo test --release --test bvh -- --ignored`.
#[test]
#[ignore = "slow (300k rays, minutes on lavapipe): run with -- --ignored"]
fn stress_adversarial_soups_match_brute_force() {
    let mut total = 0;
    for seed in 100..130 {
        let mut rng = Rng::new(seed);
        let offset = [
            Vec3::ZERO,
            Vec3::new(1e5, -1e5, 1e5),
            Vec3::new(-3.3e4, 7.0, 0.0),
        ][seed as usize % 3];
        let soup = synth::adversarial_soup(offset, &mut rng);
        let bvh = built(&soup);
        let bounds = synth::bounds(&soup);
        let mut rays = synth::aimed_rays(&soup, &bounds, 7000, &mut rng);
        rays.extend(synth::random_rays(&bounds, 3000, &mut rng));
        with_random_ranges(&mut rays, 1e4, &mut rng);
        check_agreement(&format!("stress {seed}"), &soup, &bvh, &rays);
        total += rays.len();
    }
    assert_eq!(total, 300_000);
}

/// The README's "53 bytes per triangle for nodes and triangles together" for the million-triangle
/// Khronos sample (tests/data, CC0): the build is deterministic, so the figure is asserted to
/// the README's rounding (±0.5 byte).
#[test]
fn the_million_triangle_sample_takes_53_bytes_per_triangle() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb"
    );
    let scene = pathlab::scene::gltf::load(std::path::Path::new(path)).unwrap();
    let bvh = built(&scene.positions);
    let s = &bvh.stats;
    eprintln!(
        "MetalRoughSpheresNoTextures: {} bytes per triangle",
        s.bytes_per_triangle
    );
    assert_eq!(s.triangles, 1_040_409);
    assert!(
        (s.bytes_per_triangle - 53.0).abs() <= 0.5,
        "{} bytes per triangle",
        s.bytes_per_triangle
    );
}

// ---------------------------------------------------------------------------------------------
// Hoisted triangles (src/bvh/hoist.rs)
// ---------------------------------------------------------------------------------------------

/// Half the surface area of the box of `tris`.
fn half_area(tris: &[[Vec3; 3]]) -> f64 {
    let b = synth::bounds(tris);
    let e = (b.max - b.min).as_dvec3();
    e.x * e.y + e.y * e.z + e.z * e.x
}

#[test]
fn hoisting_takes_the_large_triangles_out_of_the_tree() {
    use pathlab::bvh::hoist;
    let scene = common::cornell_with_sphere(40, 80);
    let pos = &scene.positions;
    assert_eq!(pos.len(), 32 + 6400);
    let split = hoist::split(pos, true);
    // The box's large triangles, and none of the sphere's, leave the tree: each has at least
    // MIN_AREA_FRACTION of the scene box's surface area.
    assert!(!split.hoisted.is_empty() && split.hoisted.len() <= hoist::MAX_HOISTED);
    assert!(split.hoisted.windows(2).all(|w| w[0] < w[1]));
    let root = half_area(pos);
    for &i in &split.hoisted {
        assert!(i < 32, "triangle {i} of the sphere hoisted");
        let a = half_area(&[pos[i as usize]]) / root;
        assert!(
            a >= hoist::MIN_AREA_FRACTION,
            "triangle {i}: area fraction {a}"
        );
    }
    // The five walls (two triangles each, the largest boxes of the scene) are among them.
    let mut by_area: Vec<(f64, u32)> = (0..32u32)
        .map(|i| (half_area(&[pos[i as usize]]), i))
        .collect();
    by_area.sort_by(|a, b| b.0.total_cmp(&a.0));
    for &(_, i) in &by_area[..10] {
        assert!(split.hoisted.contains(&i), "wall triangle {i} not hoisted");
    }
    // The tree holds exactly the others, under their scene indices.
    let mut in_tree: Vec<u32> = split.bvh.triangles.iter().map(|t| t.index).collect();
    in_tree.sort_unstable();
    let others: Vec<u32> = (0..pos.len() as u32)
        .filter(|i| !split.hoisted.contains(i))
        .collect();
    assert_eq!(in_tree, others);
    for t in &split.bvh.triangles {
        assert_eq!(
            [t.p0, t.p1, t.p2],
            pos[t.index as usize].map(|p| p.to_array())
        );
    }
}

#[test]
fn hoisted_triangles_and_the_rest_find_the_hits_of_the_whole_tree() {
    // The nearest of the hoisted triangles' hit (brute force, the same watertight test) and the
    // rest's tree, ties to the lower scene index as in the tree, is the whole tree's hit, bit
    // for bit: a lost or invented hit, or a wrong index, would differ.
    use pathlab::bvh::hoist;
    let scene = common::cornell_with_sphere(40, 80);
    let pos = &scene.positions;
    let split = hoist::split(pos, true);
    let whole = Bvh::build(pos);
    let hoisted: Vec<[Vec3; 3]> = split.hoisted.iter().map(|&i| pos[i as usize]).collect();
    let mut rng = Rng::new(31);
    let bounds = synth::bounds(pos);
    let mut rays = synth::random_rays(&bounds, 20_000, &mut rng);
    rays.extend(synth::aimed_rays(pos, &bounds, 20_000, &mut rng));
    let mut hits = 0;
    for (k, ray) in rays.iter().enumerate() {
        let h = brute_force_closest(&hoisted, ray).map(|h| Hit {
            triangle: split.hoisted[h.triangle as usize],
            ..h
        });
        let t = split.bvh.closest_hit(ray);
        let got = match (h, t) {
            (Some(a), Some(b)) => Some(if b.t < a.t || (b.t == a.t && b.triangle < a.triangle) {
                b
            } else {
                a
            }),
            (a, b) => a.or(b),
        };
        assert_eq!(got, whole.closest_hit(ray), "ray {k} {ray:?}");
        let any = brute_force_any(&hoisted, ray) || split.bvh.any_hit(ray);
        assert_eq!(any, got.is_some(), "ray {k}: any-hit");
        hits += got.is_some() as usize;
    }
    assert!(hits >= 20_000, "only {hits} hits");
}

#[test]
fn scenes_without_large_triangles_hoist_nothing() {
    use pathlab::bvh::hoist;
    // A sphere of like triangles: no candidate, one tree over all.
    let sphere = synth::uv_sphere(40, 80, |_| 1.0).triangles();
    assert!(hoist::candidates(&sphere).is_empty());
    let split = hoist::split(&sphere, true);
    assert!(split.hoisted.is_empty());
    assert_eq!(split.bvh.triangles.len(), sphere.len());
    assert_eq!(split.cost_split, split.cost_whole);
    // Scenes the brute force traces (at most 64 triangles) have no candidates either.
    let cube = synth::tessellated_cube(2).triangles();
    assert!(cube.len() <= 64);
    assert!(hoist::candidates(&cube).is_empty());
    // Nor a sliver across the scene (its map to barycentrics would round badly): the sphere
    // with one needle of a triangle through it.
    let mut needle = sphere.clone();
    needle.push([
        Vec3::new(-3.0, -3.0, -3.0),
        Vec3::new(3.0, 3.0, 3.0),
        Vec3::new(3.0, 3.0, 3.0001),
    ]);
    assert!(hoist::candidates(&needle).is_empty());
    // And `allow: false` hoists nothing where there would be candidates.
    let boxed = common::cornell_with_sphere(40, 80);
    assert!(!hoist::candidates(&boxed.positions).is_empty());
    let none = hoist::split(&boxed.positions, false);
    assert!(none.hoisted.is_empty());
    assert_eq!(none.bvh.triangles.len(), boxed.positions.len());
}
