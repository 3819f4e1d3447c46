//! BVH build benchmark: our binned SAH builder against obvhs 0.4.0's PLOC builder on 1M-triangle
//! meshes, single-threaded. Run with `cargo bench --bench bvh_build`.
//!
//! For each mesh it prints, per builder: build CPU seconds (this thread's time on CPU, from
//! /proc/thread-self/schedstat) and wall seconds, M triangles per CPU-second, SAH cost (one
//! formula for all: pathlab's `Bvh::validate` on the tree flattened into pathlab's GPU layout),
//! depth, inner nodes, leaves, bytes per triangle of that layout, and the CPU traversal rate of
//! pathlab's own closest-hit traversal over the same 200k rays, a direct measure of tree quality.
//!
//! Meshes: (a) MetalRoughSpheresNoTextures.glb (1,040,409 triangles) from /work/shared when it
//! is there and loads, (b) a deterministic displaced sphere of 1,000,000 triangles. Every build
//! is timed three times and the fastest kept (the first also pays for fresh pages).
//!
//! `cargo bench --bench bvh_build -- ours` leaves obvhs out; `-- profile [N]` only builds (b)
//! N times (default 5), for profiling the builder. Run as a test (`cargo test --benches`) it
//! only checks a 10k-triangle mesh.

use glam::{Vec3, Vec3A};
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::BvhBuildParams;
use pathlab::bvh::{synth, Bvh, BvhStats, GpuNode, GpuTriangle, MAX_DEPTH};
use pathlab::geometry::Ray;
use std::path::Path;
use std::time::{Duration, Instant};

const SPHERES_GLB: &str =
    "/work/shared/gltf-samples/MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb";
const RAYS: usize = 200_000;

/// The obvhs presets compared (leaves of up to 8 triangles, like ours, except `fastest_build`).
const PRESETS: [(&str, BvhBuildParams); 4] = [
    ("fastest_build", BvhBuildParams::fastest_build()),
    ("very_fast_build", BvhBuildParams::very_fast_build()),
    ("fast_build", BvhBuildParams::fast_build()),
    ("medium_build", BvhBuildParams::medium_build()),
];

// ---------------------------------------------------------------------------------------------
// CPU time
// ---------------------------------------------------------------------------------------------

/// This thread's time on CPU in seconds: the scheduler's nanosecond counter, which it brings up
/// to date at least every tick (a few ms), so it is exact to well under 1% for the builds here.
fn thread_cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace()
        .next()
        .and_then(|v| v.parse::<u64>().ok())
        .map_or(f64::NAN, |ns| ns as f64 * 1e-9)
}

/// `(result, cpu seconds, wall seconds)`.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (c0, w0) = (thread_cpu_seconds(), Instant::now());
    let r = f();
    let (c1, w1) = (thread_cpu_seconds(), w0.elapsed().as_secs_f64());
    (r, c1 - c0, w1)
}

// ---------------------------------------------------------------------------------------------
// obvhs trees in pathlab's layout
// ---------------------------------------------------------------------------------------------

/// Flattens an obvhs BVH2 into pathlab's child-pair layout and collapses it into the wide tree
/// (same traversal, same SAH formula).
/// `None` when a leaf holds more triangles than a leaf reference can encode.
fn flatten_obvhs(b: &obvhs::bvh2::Bvh2, positions: &[[Vec3; 3]]) -> Option<Bvh> {
    let mut nodes: Vec<GpuNode> = Vec::new();
    let mut triangles: Vec<GpuTriangle> = Vec::new();
    let aabb = |i: usize| {
        let a = b.nodes[i].aabb();
        (Vec3::from(a.min).to_array(), Vec3::from(a.max).to_array())
    };
    // (obvhs node, our parent node, side)
    let mut todo = vec![(0usize, u32::MAX, 0u8)];
    while let Some((i, parent, side)) = todo.pop() {
        let n = &b.nodes[i];
        let r = if n.is_leaf() {
            if n.prim_count > 15 {
                return None;
            }
            let first = triangles.len() as u32;
            for k in 0..n.prim_count {
                let idx = b.primitive_indices[(n.first_index + k) as usize];
                let p = &positions[idx as usize];
                triangles.push(GpuTriangle {
                    p0: p[0].to_array(),
                    p1: p[1].to_array(),
                    p2: p[2].to_array(),
                    index: idx,
                });
            }
            (1u32 << 31) | (n.prim_count << 27) | first
        } else {
            let k = nodes.len() as u32;
            let (lmin, lmax) = aabb(n.first_index as usize);
            let (rmin, rmax) = aabb(n.first_index as usize + 1);
            nodes.push(GpuNode {
                left_min: lmin,
                left_max: lmax,
                right_min: rmin,
                right_max: rmax,
                left: 0,
                right: 0,
                pad: [0; 2],
            });
            todo.push((n.first_index as usize + 1, k, 1));
            todo.push((n.first_index as usize, k, 0));
            k
        };
        if parent == u32::MAX {
            if n.is_leaf() {
                let (lo, hi) = aabb(i);
                nodes.push(GpuNode {
                    left_min: lo,
                    left_max: hi,
                    right_min: lo,
                    right_max: hi,
                    left: r,
                    right: 1 << 31,
                    pad: [0; 2],
                });
            }
        } else if side == 0 {
            nodes[parent as usize].left = r;
        } else {
            nodes[parent as usize].right = r;
        }
    }
    Some(Bvh {
        // Trees deeper than MAX_DEPTH get none (and are not traversed: `row_for`).
        wide: pathlab::bvh::wide::collapse(&nodes).unwrap_or_default(),
        nodes,
        triangles,
        stats: BvhStats::default(),
    })
}

// ---------------------------------------------------------------------------------------------
// Measurements
// ---------------------------------------------------------------------------------------------

struct Row {
    name: String,
    cpu: f64,
    wall: f64,
    sah: f32,
    depth: u32,
    nodes: usize,
    leaves: usize,
    avg_leaf: f64,
    bytes_per_tri: f64,
    /// Closest-hit traversal, M rays per CPU-second; `None` when the tree is deeper than the
    /// traversal stack.
    mrays: Option<f64>,
}

fn traversal_rate(bvh: &Bvh, rays: &[Ray]) -> (f64, usize) {
    let (hits, cpu, _) = timed(|| rays.iter().filter(|r| bvh.closest_hit(r).is_some()).count());
    (rays.len() as f64 / cpu * 1e-6, hits)
}

fn row_for(
    name: String,
    bvh: &Bvh,
    positions: &[[Vec3; 3]],
    cpu: f64,
    wall: f64,
    rays: &[Ray],
) -> Row {
    let report = bvh.validate(positions);
    let (sah, depth, leaves) = match &report {
        Ok(r) => (r.sah_cost, r.depth, r.leaves),
        Err(e) => panic!("{name}: invalid tree: {e}"),
    };
    let mrays = (depth <= MAX_DEPTH).then(|| traversal_rate(bvh, rays).0);
    Row {
        name,
        cpu,
        wall,
        sah,
        depth,
        nodes: bvh.nodes.len(),
        leaves,
        avg_leaf: positions.len() as f64 / leaves as f64,
        bytes_per_tri: (bvh.node_bytes().len() + std::mem::size_of_val(bvh.triangles.as_slice()))
            as f64
            / positions.len() as f64,
        mrays,
    }
}

fn bench_mesh(label: &str, positions: &[[Vec3; 3]], with_obvhs: bool) {
    let n = positions.len();
    println!("\n== {label}: {n} triangles ==");
    let mut rng = synth::Rng::new(7);
    let bounds = synth::bounds(positions);
    let rays = synth::aimed_rays(positions, &bounds, RAYS, &mut rng);
    let mut rows = Vec::new();

    // Ours, best of three.
    let mut best: Option<(Bvh, f64, f64)> = None;
    for _ in 0..3 {
        let (bvh, cpu, wall) = timed(|| Bvh::build(positions));
        if best.as_ref().is_none_or(|b| cpu < b.1) {
            best = Some((bvh, cpu, wall));
        }
    }
    let (bvh, cpu, wall) = best.unwrap();
    let stats = bvh.stats.clone();
    rows.push(row_for(
        "pathlab binned SAH".into(),
        &bvh,
        positions,
        cpu,
        wall,
        &rays,
    ));
    assert!(
        (stats.sah_cost - rows[0].sah).abs() <= 1e-3 * rows[0].sah,
        "builder's SAH {} disagrees with the walk's {}",
        stats.sah_cost,
        rows[0].sah
    );
    drop(bvh);

    // obvhs: triangles in its own type, built with its presets (leaves of up to 8, like ours).
    let tris: Vec<obvhs::triangle::Triangle> = positions
        .iter()
        .map(|p| obvhs::triangle::Triangle {
            v0: Vec3A::from(p[0]),
            v1: Vec3A::from(p[1]),
            v2: Vec3A::from(p[2]),
        })
        .collect();
    let presets = if with_obvhs { &PRESETS[..] } else { &[] };
    for &(preset, params) in presets {
        // Best of three, as for ours.
        let (b2, cpu, wall) = (0..3)
            .map(|_| timed(|| build_bvh2_from_tris(&tris, params, &mut Duration::default())))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        match flatten_obvhs(&b2, positions) {
            Some(flat) => rows.push(row_for(
                format!("obvhs {preset}"),
                &flat,
                positions,
                cpu,
                wall,
                &rays,
            )),
            None => println!("obvhs {preset}: a leaf holds more than 15 triangles; not comparable"),
        }
    }

    println!(
        "{:<22} {:>9} {:>9} {:>9} {:>8} {:>6} {:>9} {:>9} {:>6} {:>8} {:>10}",
        "builder",
        "cpu s",
        "wall s",
        "Mtris/s",
        "SAH",
        "depth",
        "nodes",
        "leaves",
        "leaf",
        "B/tri",
        "Mrays/s"
    );
    for r in &rows {
        println!(
            "{:<22} {:>9.3} {:>9.3} {:>9.2} {:>8.2} {:>6} {:>9} {:>9} {:>6.2} {:>8.1} {:>10}",
            r.name,
            r.cpu,
            r.wall,
            n as f64 / r.cpu.max(r.wall.min(1e-3)) * 1e-6,
            r.sah,
            r.depth,
            r.nodes,
            r.leaves,
            r.avg_leaf,
            r.bytes_per_tri,
            r.mrays
                .map_or(format!("deep>{MAX_DEPTH}"), |m| format!("{m:.3}")),
        );
    }
    println!(
        "pathlab: {} median-split nodes; leaf sizes {}..{}; CPU traversal over {RAYS} aimed rays (1 thread)",
        stats.median_splits, stats.min_leaf_size, stats.max_leaf_size
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(k) = args.iter().position(|a| a == "profile") {
        let runs = args.get(k + 1).and_then(|r| r.parse().ok()).unwrap_or(5);
        let positions = synth::displaced_sphere_1m();
        for _ in 0..runs {
            let (bvh, cpu, wall) = timed(|| Bvh::build(&positions));
            println!(
                "build: cpu {cpu:.3} s, wall {wall:.3} s, SAH {:.2}",
                bvh.stats.sah_cost
            );
        }
        return;
    }
    let with_obvhs = !args.iter().any(|a| a == "ours");
    // `cargo bench` passes --bench; run as a test (`cargo test --benches`), only a quick check
    // on a small mesh.
    if !args.iter().any(|a| a == "--bench") {
        let mesh = synth::uv_sphere(50, 100, |d| 1.0 + 0.05 * (13.0 * d.x).sin()).triangles();
        bench_mesh("smoke test: small sphere", &mesh, with_obvhs);
        return;
    }
    println!("bvh_build: one thread; CPU time from /proc/thread-self/schedstat");
    if Path::new(SPHERES_GLB).exists() {
        match pathlab::scene::gltf::load(Path::new(SPHERES_GLB)) {
            Ok(scene) => bench_mesh(
                "MetalRoughSpheresNoTextures.glb",
                &scene.positions,
                with_obvhs,
            ),
            Err(e) => println!("skipping {SPHERES_GLB}: {e}"),
        }
    } else {
        println!("skipping {SPHERES_GLB}: not found");
    }
    bench_mesh(
        "synthetic displaced sphere",
        &synth::displaced_sphere_1m(),
        with_obvhs,
    );
}
