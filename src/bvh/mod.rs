//! The bounding volume hierarchy: a binned SAH BVH over the scene's triangles, collapsed into a
//! 4-wide tree with quantized boxes for the GPU, with the CPU reference traversal and a
//! brute-force reference beside it.
//!
//! ## Layout
//! The builder makes a binary tree that stores only inner nodes ([`Bvh::nodes`]). Each
//! [`GpuNode`] (64 bytes) holds the boxes of its two children and a reference to each; a
//! reference is either the index of another inner node or a leaf — a run of consecutive entries
//! of the reordered triangle array — so leaves cost no node of their own. Node 0 is the root;
//! nodes are in depth-first order. The traversals read its collapse into 4-wide nodes
//! ([`Bvh::wide`], [`WideNode`], 64 bytes, `wide.rs`): four children per node with their boxes on
//! an 8-bit grid, the same references, so a ray fetches one node per step, tests four boxes and
//! takes about half the steps of the binary tree. Triangles ([`GpuTriangle`], 40 bytes) carry
//! their three vertices and their index in the scene's arrays; the GPU gets each as 32 bytes
//! ([`GpuTriangleVerts`]) and 8 ([`GpuTriangleTail`]) in two buffers, so that both parts load in
//! few, wide loads (`shaders/bvh/traverse.wgsl`).
//!
//! ## Guarantees
//! - No root-to-leaf path has more than [`MAX_DEPTH`] binary inner nodes, and the collapse keeps
//!   the traversal stack of the wide tree within [`MAX_DEPTH`] entries (the builder falls back
//!   to median splits near the cap; the collapse merges fewer nodes near it).
//! - Leaves hold at most [`MAX_LEAF_SIZE`] triangles.
//! - Hit tests are watertight (Woop, Benthin, Wald 2013, with a conditioning guard in place of
//!   their double-precision fallback, see `intersect.rs`) and hit both faces; ties in `t`
//!   resolve to the lower original triangle index. Box tests are conservative beyond every
//!   hit the triangle test can report (a quantized box contains its exact box as decoded in
//!   f32), so the BVH and the brute-force reference return the same hit, bit for bit; the WGSL
//!   traversal repeats the same operations.

mod build;
pub mod gpu;
pub mod hoist;
mod intersect;
pub mod synth;
pub mod wide;

use crate::geometry::Ray;
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use intersect::PreparedRay;

pub use build::{COST_NODE, COST_TRIANGLE};
pub use wide::WideNode;

// ---------------------------------------------------------------------------------------------
// Layout constants
// ---------------------------------------------------------------------------------------------

/// Most inner nodes on any root-to-leaf path, and the traversal stack size on CPU and GPU
/// (`bvh_STACK_SIZE` in `shaders/bvh/traverse.wgsl`, whose stack registers are written out for
/// this depth: the shader asserts it).
pub const MAX_DEPTH: u32 = 32;

/// Most triangles in one leaf.
pub const MAX_LEAF_SIZE: usize = 8;

/// `@group(0) @binding(10)`: the triangles' tails ([`GpuTriangleTail`]); the nodes are binding 0
/// and the triangles' vertices ([`GpuTriangleVerts`]) binding 1.
pub const BINDING_TRI_TAILS: u32 = 10;

/// A child reference with this bit set is a leaf.
pub const LEAF_BIT: u32 = 1 << 31;
const LEAF_COUNT_SHIFT: u32 = 27;
const LEAF_FIRST_MASK: u32 = (1 << LEAF_COUNT_SHIFT) - 1;

/// Largest triangle count a leaf reference can address.
pub const MAX_TRIANGLES: usize = 1 << LEAF_COUNT_SHIFT;

/// Reference to a leaf of `count` (≤ 15) triangles starting at `first` in [`Bvh::triangles`].
pub(crate) fn leaf_ref(first: u32, count: u32) -> u32 {
    debug_assert!(count < 16 && (first as usize) < MAX_TRIANGLES);
    LEAF_BIT | (count << LEAF_COUNT_SHIFT) | first
}

/// Reference to inner node `index`.
pub(crate) fn child_ref(index: u32) -> u32 {
    debug_assert!(index & LEAF_BIT == 0);
    index
}

/// `(first, count)` of a leaf reference, `None` for an inner-node reference.
#[inline(always)]
pub fn decode_leaf(r: u32) -> Option<(u32, u32)> {
    if r & LEAF_BIT != 0 {
        Some((r & LEAF_FIRST_MASK, (r >> LEAF_COUNT_SHIFT) & 0xf))
    } else {
        None
    }
}

// ---------------------------------------------------------------------------------------------
// GPU records
// ---------------------------------------------------------------------------------------------

/// An inner node: the boxes of both children and a reference to each (see [`decode_leaf`]).
/// Matches `bvh_Node` in `shaders/bvh/traverse.wgsl` (either of its layouts: 64 bytes, so that it
/// loads as two 32-byte or four 16-byte vectors).
#[repr(C)]
#[derive(Pod, Zeroable, Clone, Copy, Debug, PartialEq)]
pub struct GpuNode {
    pub left_min: [f32; 3],
    pub left_max: [f32; 3],
    pub right_min: [f32; 3],
    pub right_max: [f32; 3],
    pub left: u32,
    pub right: u32,
    /// Zero: pads the node to 64 bytes.
    pub pad: [u32; 2],
}

/// A triangle in BVH order, as the CPU traversal reads it; the GPU gets it split
/// ([`Bvh::gpu_triangles`]).
#[repr(C)]
#[derive(Pod, Zeroable, Clone, Copy, Debug, PartialEq)]
pub struct GpuTriangle {
    pub p0: [f32; 3],
    pub p1: [f32; 3],
    pub p2: [f32; 3],
    /// Index of the triangle in the scene's arrays.
    pub index: u32,
}

/// A triangle's first 32 bytes on the GPU. Matches `bvh_Tri` in `shaders/bvh/traverse.wgsl`.
#[repr(C)]
#[derive(Pod, Zeroable, Clone, Copy, Debug, PartialEq)]
pub struct GpuTriangleVerts {
    pub p0: [f32; 3],
    pub p1: [f32; 3],
    pub p2_xy: [f32; 2],
}

/// A triangle's last 8 bytes on the GPU (`bvh_tri_tails` in `shaders/bvh/traverse.wgsl`).
#[repr(C)]
#[derive(Pod, Zeroable, Clone, Copy, Debug, PartialEq)]
pub struct GpuTriangleTail {
    pub p2_z: f32,
    /// Index of the triangle in the scene's arrays.
    pub index: u32,
}

const _: () = assert!(std::mem::size_of::<GpuNode>() == 64);
const _: () = assert!(std::mem::size_of::<GpuTriangle>() == 40);
const _: () = assert!(std::mem::size_of::<GpuTriangleVerts>() == 32);
const _: () = assert!(std::mem::size_of::<GpuTriangleTail>() == 8);

// ---------------------------------------------------------------------------------------------
// Public types
// ---------------------------------------------------------------------------------------------

/// What the builder made.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BvhStats {
    pub triangles: usize,
    /// Inner nodes, i.e. entries of [`Bvh::nodes`].
    pub nodes: usize,
    pub leaves: usize,
    /// Most inner nodes on a root-to-leaf path (≤ [`MAX_DEPTH`]).
    pub depth: u32,
    pub min_leaf_size: u32,
    pub max_leaf_size: u32,
    pub avg_leaf_size: f32,
    /// Surface-area-heuristic cost of the tree, `(COST_NODE · Σ_inner A + COST_TRIANGLE ·
    /// Σ_leaf n·A) / A_root`: the expected cost of a ray through the root box.
    pub sah_cost: f32,
    /// Nodes of the 4-wide tree the traversals read ([`Bvh::wide`]).
    pub wide_nodes: usize,
    /// Nodes taken by the median fallback (coincident centroids or the depth cap).
    pub median_splits: usize,
    /// Size of the arrays the GPU gets: wide nodes and triangles together.
    pub bytes: usize,
    pub bytes_per_triangle: f64,
    /// Wall-clock build time, including the reordering of triangles and the collapse.
    pub build_seconds: f64,
}

/// A ray–triangle hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f32,
    /// Index of the triangle in the scene's arrays.
    pub triangle: u32,
    /// Barycentric weights of `p1` and `p2`: the point is `(1 − u − v) p0 + u p1 + v p2`.
    pub u: f32,
    pub v: f32,
}

/// A BVH over a triangle soup in the layout the GPU traverses.
#[derive(Clone, Debug)]
pub struct Bvh {
    /// The binary tree the builder made (validated by [`Bvh::validate`], measured in
    /// [`BvhStats`]); traversal reads its collapsed form, [`Bvh::wide`].
    pub nodes: Vec<GpuNode>,
    /// The 4-wide tree with quantized boxes that the CPU and GPU traversals read
    /// ([`wide`]).
    pub wide: Vec<WideNode>,
    pub triangles: Vec<GpuTriangle>,
    pub stats: BvhStats,
}

impl Bvh {
    /// Builds a BVH over `positions` (at least one triangle; zero-area triangles are fine, NaN
    /// coordinates are not).
    pub fn build(positions: &[[Vec3; 3]]) -> Bvh {
        Self::build_with_depth_cap(positions, MAX_DEPTH)
    }

    /// [`Bvh::build`] with a lower depth cap (clamped to `[levels a median-split tree needs,
    /// MAX_DEPTH]`), for testing the fallback and for comparison: a cap of 1 forces median
    /// splits wherever the depth budget binds, which is most of the way down from the root.
    pub fn build_with_depth_cap(positions: &[[Vec3; 3]], max_depth: u32) -> Bvh {
        let clock = std::time::Instant::now();
        let (nodes, triangles, mut stats) = build::build(positions, max_depth);
        let wide = wide::collapse(&nodes).expect("the builder caps the depth at MAX_DEPTH");
        stats.wide_nodes = wide.len();
        stats.bytes =
            std::mem::size_of_val(wide.as_slice()) + std::mem::size_of_val(triangles.as_slice());
        stats.bytes_per_triangle = stats.bytes as f64 / triangles.len() as f64;
        stats.build_seconds = clock.elapsed().as_secs_f64();
        Bvh {
            nodes,
            wide,
            triangles,
            stats,
        }
    }

    /// [`Bvh::build`] over the triangles `subset` of `positions` (indices, ascending, at least
    /// one): its triangles carry their indices in `positions`, so hits name them as a tree over
    /// all of `positions` would, ties resolving to the lower of those indices as there.
    pub fn build_subset(positions: &[[Vec3; 3]], subset: &[u32]) -> Bvh {
        debug_assert!(subset.windows(2).all(|w| w[0] < w[1]));
        let picked: Vec<[Vec3; 3]> = subset.iter().map(|&i| positions[i as usize]).collect();
        let mut bvh = Self::build(&picked);
        for t in &mut bvh.triangles {
            t.index = subset[t.index as usize];
        }
        bvh
    }

    /// The nearest hit with `t` in `[ray.t_min, ray.t_max]`.
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        self.traverse::<false>(ray)
    }

    /// Whether anything is hit with `t` in `[ray.t_min, ray.t_max]`.
    pub fn any_hit(&self, ray: &Ray) -> bool {
        self.traverse::<true>(ray).is_some()
    }

    /// A bound on the largest coordinate magnitude in the scene: the largest over the root's
    /// grid origin and its last grid line (`origin + 255 · step`), as the GPU computes it.
    fn scene_scale(&self) -> f32 {
        let n = &self.wide[0];
        let o = Vec3::from(n.origin);
        let top = o + n.steps() * 255.0;
        o.abs().max(top.abs()).max_element()
    }

    /// The wide node array as bytes, for upload (binding 0 of the traversal).
    pub fn node_bytes(&self) -> &[u8] {
        bytemuck::cast_slice(&self.wide)
    }

    /// The triangle array as the GPU reads it: each triangle's vertices but p2's z (binding 1 of
    /// the traversal) and the rest (binding 10), in BVH order.
    pub fn gpu_triangles(&self) -> (Vec<GpuTriangleVerts>, Vec<GpuTriangleTail>) {
        self.triangles
            .iter()
            .map(|t| {
                (
                    GpuTriangleVerts {
                        p0: t.p0,
                        p1: t.p1,
                        p2_xy: [t.p2[0], t.p2[1]],
                    },
                    GpuTriangleTail {
                        p2_z: t.p2[2],
                        index: t.index,
                    },
                )
            })
            .unzip()
    }

    /// Stack traversal of the wide tree, nearest child first; leaves met as children are tested
    /// at once, in slot order. With `ANY` it returns the first hit found. The operations and
    /// their order are those of `bvh_traverse` in `shaders/bvh/traverse.wgsl`.
    fn traverse<const ANY: bool>(&self, ray: &Ray) -> Option<Hit> {
        let r = PreparedRay::new(ray, self.scene_scale())?;
        let mut best = Hit {
            t: r.t_max,
            triangle: u32::MAX,
            u: 0.0,
            v: 0.0,
        };
        let mut stack = [0u32; MAX_DEPTH as usize];
        let mut sp = 0usize;
        let mut node = 0usize;
        loop {
            let n = &self.wide[node];
            let mut near = [0f32; wide::WIDTH];
            let mut hit = [false; wide::WIDTH];
            for c in 0..wide::WIDTH {
                let (lo, hi) = n.child_box(c);
                if let Some(t) = r.slab(lo, hi, best.t) {
                    (near[c], hit[c]) = (t, true);
                }
            }
            for (&child, &entered) in n.children.iter().zip(&hit) {
                let Some((first, count)) = decode_leaf(child).filter(|_| entered) else {
                    continue;
                };
                for tri in &self.triangles[first as usize..(first + count) as usize] {
                    let Some((t, u, v)) = r.triangle(
                        Vec3::from(tri.p0),
                        Vec3::from(tri.p1),
                        Vec3::from(tri.p2),
                        best.t,
                    ) else {
                        continue;
                    };
                    if t < best.t || tri.index < best.triangle {
                        best = Hit {
                            t,
                            triangle: tri.index,
                            u,
                            v,
                        };
                        if ANY {
                            return Some(best);
                        }
                    }
                }
            }
            // A leaf hit may have brought the closest hit in front of an inner child.
            let limit = best.t * intersect::FAR_SCALE;
            let mut order = [(f32::MAX, 0u32); wide::WIDTH];
            let mut count = 0;
            for c in 0..wide::WIDTH {
                let child = n.children[c];
                if hit[c] && decode_leaf(child).is_none() && near[c] <= limit {
                    order[c] = (near[c].min(KEY_MAX), child);
                    count += 1;
                }
            }
            sort4(&mut order);
            if count == 0 {
                if sp == 0 {
                    break;
                }
                sp -= 1;
                node = stack[sp] as usize;
            } else {
                for &(_, far) in order[1..count].iter().rev() {
                    stack[sp] = far;
                    sp += 1;
                }
                node = order[0].1 as usize;
            }
        }
        (best.triangle != u32::MAX).then_some(best)
    }
}

/// The largest sort key of a child a step enters (its near distance, clamped), below the key
/// `f32::MAX` of the others, so that the entered children sort first whatever their distances.
const KEY_MAX: f32 = 1e38;

/// Sorts four (distance, reference) pairs by distance with the network of `bvh_traverse`
/// (comparators (0,1), (2,3), (0,2), (1,3), (1,2); a pair moves only when strictly nearer).
fn sort4(v: &mut [(f32, u32); wide::WIDTH]) {
    for (a, b) in [(0, 1), (2, 3), (0, 2), (1, 3), (1, 2)] {
        if v[b].0 < v[a].0 {
            v.swap(a, b);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Structural check
// ---------------------------------------------------------------------------------------------

/// What [`Bvh::validate`] measured by walking the tree.
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutReport {
    pub depth: u32,
    pub leaves: usize,
    pub min_leaf_size: u32,
    pub max_leaf_size: u32,
    /// SAH cost with [`COST_NODE`] and [`COST_TRIANGLE`], as in [`BvhStats::sah_cost`].
    pub sah_cost: f32,
    /// The wide tree's own check ([`wide::validate`]); `None` for a tree without one (a
    /// binary tree from elsewhere deeper than [`MAX_DEPTH`], which no traversal may read).
    pub wide: Option<wide::WideReport>,
}

fn half_area(lo: Vec3, hi: Vec3) -> f64 {
    let e = (hi - lo).max(Vec3::ZERO).as_dvec3();
    e.x * e.y + e.y * e.z + e.z * e.x
}

impl Bvh {
    /// Checks every invariant of the layout against the triangles it was built from: the
    /// triangle array is a permutation of `positions` carrying the right indices, every node is
    /// reached exactly once from the root, every triangle lies in exactly one leaf, each child
    /// box contains everything below it and leaves hold at most [`MAX_LEAF_SIZE`] triangles.
    /// The wide tree is checked too ([`wide::validate`]), where there is one.
    /// Returns the first violation found. The depth is reported, not checked, so that trees
    /// from other builders can be measured too; [`Bvh::build`]'s trees have
    /// `depth <= MAX_DEPTH`, which the collapse into the wide tree and its stack bound rely on.
    pub fn validate(&self, positions: &[[Vec3; 3]]) -> Result<LayoutReport, String> {
        if self.triangles.len() != positions.len() {
            return Err(format!(
                "{} triangles in the BVH, {} given",
                self.triangles.len(),
                positions.len()
            ));
        }
        let mut seen_index = vec![false; positions.len()];
        for (k, t) in self.triangles.iter().enumerate() {
            let i = t.index as usize;
            if i >= positions.len() || std::mem::replace(&mut seen_index[i], true) {
                return Err(format!("triangles[{k}] has a bad or repeated index {i}"));
            }
            let p = &positions[i];
            if [t.p0, t.p1, t.p2] != [p[0].to_array(), p[1].to_array(), p[2].to_array()] {
                return Err(format!("triangles[{k}] does not match positions[{i}]"));
            }
        }
        if self.nodes.is_empty() {
            return Err("no root node".into());
        }

        let mut node_seen = vec![false; self.nodes.len()];
        let mut slot_seen = vec![false; self.triangles.len()];
        let wide = if self.wide.is_empty() {
            None
        } else {
            Some(
                wide::validate(&self.wide, &self.triangles)
                    .map_err(|e| format!("wide tree: {e}"))?,
            )
        };
        let mut report = LayoutReport {
            depth: 0,
            leaves: 0,
            min_leaf_size: u32::MAX,
            max_leaf_size: 0,
            sah_cost: 0.0,
            wide,
        };
        let root = &self.nodes[0];
        let root_lo = Vec3::from(root.left_min).min(Vec3::from(root.right_min));
        let root_hi = Vec3::from(root.left_max).max(Vec3::from(root.right_max));
        let (mut inner_area, mut leaf_area) = (0.0f64, 0.0f64);
        // (reference, box, depth of the reference's node counted in inner nodes)
        let mut todo = vec![(child_ref(0), root_lo, root_hi, 1u32)];
        while let Some((r, lo, hi, depth)) = todo.pop() {
            let inside = |p: Vec3| p.cmpge(lo).all() && p.cmple(hi).all();
            match decode_leaf(r) {
                Some((first, count)) => {
                    let (first, count) = (first as usize, count as usize);
                    if count > MAX_LEAF_SIZE || first + count > self.triangles.len() {
                        return Err(format!("bad leaf reference {r:#x}"));
                    }
                    let slots = slot_seen[first..first + count].iter_mut();
                    for (k, (seen, t)) in (first..).zip(slots.zip(&self.triangles[first..])) {
                        if std::mem::replace(seen, true) {
                            return Err(format!("triangles[{k}] is in two leaves"));
                        }
                        if ![t.p0, t.p1, t.p2]
                            .into_iter()
                            .all(|p| inside(Vec3::from(p)))
                        {
                            return Err(format!("triangles[{k}] sticks out of its leaf box"));
                        }
                    }
                    if count > 0 {
                        report.leaves += 1;
                        report.min_leaf_size = report.min_leaf_size.min(count as u32);
                        report.max_leaf_size = report.max_leaf_size.max(count as u32);
                        leaf_area += half_area(lo, hi) * count as f64;
                    }
                    report.depth = report.depth.max(depth - 1);
                }
                None => {
                    let i = r as usize;
                    if i >= self.nodes.len() || std::mem::replace(&mut node_seen[i], true) {
                        return Err(format!("node {i} is missing or reached twice"));
                    }
                    let n = &self.nodes[i];
                    inner_area += half_area(lo, hi);
                    for (c, clo, chi) in [
                        (n.left, n.left_min, n.left_max),
                        (n.right, n.right_min, n.right_max),
                    ] {
                        let (clo, chi) = (Vec3::from(clo), Vec3::from(chi));
                        let empty_leaf = decode_leaf(c).is_some_and(|(_, count)| count == 0);
                        if !empty_leaf && (!inside(clo) || !inside(chi)) {
                            return Err(format!("a child box of node {i} sticks out of the node"));
                        }
                        todo.push((c, clo, chi, depth + 1));
                    }
                }
            }
        }
        if let Some(i) = node_seen.iter().position(|s| !s) {
            return Err(format!("node {i} is unreachable"));
        }
        if let Some(k) = slot_seen.iter().position(|s| !s) {
            return Err(format!("triangles[{k}] is in no leaf"));
        }
        let root_area = half_area(root_lo, root_hi);
        report.sah_cost = if root_area > 0.0 {
            ((COST_NODE as f64 * inner_area + COST_TRIANGLE as f64 * leaf_area) / root_area) as f32
        } else {
            COST_NODE * self.nodes.len() as f32 + COST_TRIANGLE * self.triangles.len() as f32
        };
        Ok(report)
    }
}

// ---------------------------------------------------------------------------------------------
// Brute-force references
// ---------------------------------------------------------------------------------------------

/// The nearest hit over all of `positions` with the same watertight test and tie rule as
/// [`Bvh::closest_hit`].
pub fn brute_force_closest(positions: &[[Vec3; 3]], ray: &Ray) -> Option<Hit> {
    // The scene scale only matters to the box test, which brute force does not do.
    let r = PreparedRay::new(ray, 0.0)?;
    let mut best: Option<Hit> = None;
    let mut t_max = r.t_max;
    for (i, p) in positions.iter().enumerate() {
        if let Some((t, u, v)) = r.triangle(p[0], p[1], p[2], t_max) {
            // Triangles come in index order, so on a tie the first one found stays.
            if best.is_none() || t < t_max {
                best = Some(Hit {
                    t,
                    triangle: i as u32,
                    u,
                    v,
                });
                t_max = t;
            }
        }
    }
    best
}

/// Whether anything in `positions` is hit, with the same test as [`Bvh::any_hit`].
pub fn brute_force_any(positions: &[[Vec3; 3]], ray: &Ray) -> bool {
    let Some(r) = PreparedRay::new(ray, 0.0) else {
        return false;
    };
    positions
        .iter()
        .any(|p| r.triangle(p[0], p[1], p[2], r.t_max).is_some())
}
