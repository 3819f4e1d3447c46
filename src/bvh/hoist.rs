//! Hoisted triangles: a scene's few largest triangles tested in straight-line code ahead of the
//! BVH, which then holds only the rest.
//!
//! A large triangle (a wall, a floor, a table top) has a box that overlaps most of the scene, so
//! in a BVH it widens the boxes of every node above it and sends rays that never come near the
//! detailed geometry down into it. Tested on its own it costs every ray one straight-line test
//! on constants (the same code as the brute force of small scenes,
//! `render::scene_data::hoisted_wgsl`), which on llvmpipe is a few dozen vector instructions
//! against roughly 1,700 for one node step of the 4-wide traversal (README "Where the time
//! goes"). The ray then enters the BVH with the hoisted hit's distance as its limit, so a ray
//! that hits a wall before it reaches the detailed geometry culls at the root
//! (`shaders/bvh/traverse.wgsl`, shader def HOISTED).
//!
//! Which triangles: those whose box has at least [`MIN_AREA_FRACTION`] of the scene box's
//! surface area are candidates, largest first, at most [`MAX_HOISTED`]; for prefixes of 8, 16,
//! 32 and 64 of them (and all of them) a BVH of the rest is built and its surface-area cost
//! per ray through the scene's box (the builder's SAH cost, scaled by the rest's box area) plus
//! [`HOISTED_TEST_COST`] per hoisted triangle is compared with the whole tree's cost (both on
//! a sample of the scene: [`split`]); the cheapest wins if it comes to at most [`MIN_SAVING`]
//! of the whole tree's. Scenes without candidates (a million
//! triangles of comparable size, as MetalRoughSpheresNoTextures) build one tree, as before.
//! Scenes the brute force traces (at most 64 triangles) and scenes with cut-out (MASK/BLEND)
//! materials, whose ray casts walk hits in order, hoist nothing.

use super::Bvh;
use glam::{DVec3, Vec3};

/// Most triangles hoisted (the straight-line tests are written out per triangle; the brute
/// force of small scenes has the same limit).
pub const MAX_HOISTED: usize = 64;

/// A triangle is a candidate when its box's surface area is at least this fraction of the
/// scene box's.
pub const MIN_AREA_FRACTION: f64 = 1.0 / 256.0;

/// The cost of one hoisted test per ray, in the SAH's units (a binary node visit and a leaf
/// triangle test cost 1, `bvh::COST_NODE`, `bvh::COST_TRIANGLE`): about 35 vector instructions
/// on llvmpipe against some 840 per binary node's share of a 4-wide node step.
pub const HOISTED_TEST_COST: f64 = 0.05;

/// The split is taken only when it brings the estimated cost per ray to at most this fraction
/// of the whole tree's: every hoisted test lengthens the kernel, and on lavapipe its compile
/// time, so a marginal estimate is not worth it.
pub const MIN_SAVING: f64 = 0.8;

/// The BVH a renderer traverses and the triangles tested ahead of it.
#[derive(Clone, Debug)]
pub struct Split {
    /// Over the triangles not hoisted; its triangles' indices are the scene's.
    pub bvh: Bvh,
    /// The hoisted triangles' indices in the scene, ascending (empty: none).
    pub hoisted: Vec<u32>,
    /// The estimated cost per ray through the scene's box without and with the split, in the
    /// SAH's units, on the trees of at most [`ESTIMATE_TRIANGLES`] that chose it (equal when
    /// nothing is hoisted; the whole tree's own cost when there were no candidates).
    pub cost_whole: f64,
    pub cost_split: f64,
}

/// Half the surface area of the box of `tris`, in f64.
fn half_area_of<'a>(tris: impl Iterator<Item = &'a [Vec3; 3]>) -> f64 {
    let (mut lo, mut hi) = (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN));
    for t in tris {
        for p in t {
            lo = lo.min(p.as_dvec3());
            hi = hi.max(p.as_dvec3());
        }
    }
    let e = (hi - lo).max(DVec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// Whether the straight-line test may stand in for the BVH's watertight one on `t`: its area is
/// at least [`MIN_FILL`] of its box's largest face (a sliver's map to barycentrics has huge
/// entries, and rounds badly), and its box's largest side is within 1e-30 to 1e30 (the map's
/// entries, about 1 / size, stay normal f32 numbers; a non-finite map would lose the triangle,
/// which is no longer in the BVH).
fn well_shaped(t: &[Vec3; 3]) -> bool {
    let [a, b, c] = t.map(|p| p.as_dvec3());
    let area = 0.5 * (b - a).cross(c - a).length();
    let e = a.max(b).max(c) - a.min(b).min(c);
    let face = (e.x * e.y).max(e.y * e.z).max(e.z * e.x);
    (1e-30..1e30).contains(&e.max_element()) && area >= MIN_FILL * face
}

/// See [`well_shaped`]: a right triangle filling half its box's face has 0.5.
pub const MIN_FILL: f64 = 1e-3;

/// The candidates of `positions`, largest box first: at most [`MAX_HOISTED`], each with at least
/// [`MIN_AREA_FRACTION`] of the scene box's surface area and well shaped (not a sliver: its
/// area at least [`MIN_FILL`] of its box's largest face). Empty for scenes of at most
/// [`MAX_HOISTED`] triangles (the brute force tests them all).
pub fn candidates(positions: &[[Vec3; 3]]) -> Vec<u32> {
    if positions.len() <= MAX_HOISTED {
        return Vec::new();
    }
    let root = half_area_of(positions.iter());
    if !(root.is_finite() && root > 0.0) {
        return Vec::new();
    }
    let mut c: Vec<(f64, u32)> = positions
        .iter()
        .enumerate()
        .filter(|(_, t)| well_shaped(t))
        .map(|(i, t)| (half_area_of(std::iter::once(t)) / root, i as u32))
        .filter(|&(a, _)| a >= MIN_AREA_FRACTION)
        .collect();
    c.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    c.truncate(MAX_HOISTED);
    c.into_iter().map(|(_, i)| i).collect()
}

/// The indices below `n` that are not in `taken`, ascending.
fn complement(n: usize, taken: &[u32]) -> Vec<u32> {
    let mut out = vec![false; n];
    for &i in taken {
        out[i as usize] = true;
    }
    (0..n as u32).filter(|&i| !out[i as usize]).collect()
}

/// Most triangles of the trees [`split`] builds to compare costs: scenes of more are
/// represented by every n-th triangle that is not a candidate, with all the candidates.
pub const ESTIMATE_TRIANGLES: usize = 1 << 14;

/// Builds the BVH for `positions` and chooses the triangles hoisted ahead of it (module doc);
/// `allow: false` builds the whole tree and hoists nothing. The costs are compared on trees
/// over at most [`ESTIMATE_TRIANGLES`] triangles (every n-th of the non-candidates with all
/// the candidates), so that the choice costs a few trees of that size
/// (tens of milliseconds) whatever the scene's size;
/// then the chosen tree is built over the whole scene.
pub fn split(positions: &[[Vec3; 3]], allow: bool) -> Split {
    let cand = if allow {
        candidates(positions)
    } else {
        Vec::new()
    };
    if cand.is_empty() {
        let bvh = Bvh::build(positions);
        let cost = bvh.stats.sah_cost as f64;
        return Split {
            bvh,
            hoisted: Vec::new(),
            cost_whole: cost,
            cost_split: cost,
        };
    }
    let others = complement(positions.len(), &cand);
    let stride = others.len().div_ceil(ESTIMATE_TRIANGLES).max(1);
    let sample: Vec<[Vec3; 3]> = others
        .iter()
        .step_by(stride)
        .map(|&i| positions[i as usize])
        .collect();
    // The sample's trees with the candidates from the k-th on: cost per ray through the box of
    // the sample and all candidates, plus the tests of the first k.
    let with = |k: usize| -> Vec<[Vec3; 3]> {
        let mut t = sample.clone();
        t.extend(cand[k..].iter().map(|&i| positions[i as usize]));
        t
    };
    let all = with(0);
    let root = half_area_of(all.iter());
    let cost_of = |k: usize| -> f64 {
        let tris = with(k);
        let tree = Bvh::build(&tris);
        tree.stats.sah_cost as f64 * half_area_of(tris.iter()) / root + HOISTED_TEST_COST * k as f64
    };
    let cost_whole = Bvh::build(&all).stats.sah_cost as f64;
    let mut best = (cost_whole, 0usize);
    for k in [8, 16, 32, 64]
        .into_iter()
        .filter(|&k| k < cand.len())
        .chain([cand.len()])
    {
        let c = cost_of(k);
        if c.is_finite() && c < best.0 {
            best = (c, k);
        }
    }
    let (cost_split, k) = best;
    if k == 0 || cost_split > MIN_SAVING * cost_whole {
        return Split {
            bvh: Bvh::build(positions),
            hoisted: Vec::new(),
            cost_whole,
            cost_split: cost_whole,
        };
    }
    let mut hoisted = cand[..k].to_vec();
    hoisted.sort_unstable();
    Split {
        bvh: Bvh::build_subset(positions, &complement(positions.len(), &hoisted)),
        hoisted,
        cost_whole,
        cost_split,
    }
}
