//! The 4-wide BVH the GPU traverses: the binary SAH tree collapsed to nodes of up to four
//! children, with the children's boxes quantized to 8 bits per coordinate (Ylitie, Karras and
//! Laine's compressed wide BVH, "Efficient incoherent ray traversal on GPUs through compressed
//! wide BVHs", HPG 2017, at width 4 and in a 64-byte node).
//!
//! ## Why
//! On llvmpipe every storage load is a per-lane scalar loop per component, so a traversal costs
//! about what it loads (README "Every branch runs"). A binary node is 64 bytes for two child
//! boxes; a [`WideNode`] is 64 bytes for four, and a ray takes about half the node steps.
//!
//! ## Layout
//! A node holds the origin of its quantization grid (the smallest corner of its children's
//! boxes), one power-of-two scale per axis (as a biased exponent byte), the four child
//! references (the binary layout's encoding: an inner node's index, or a leaf of consecutive
//! triangles, see [`super::decode_leaf`]) and each child's box as bytes `q`: the corner
//! coordinate is `origin + scale · q`, computed in f32. `scale · q` is exact (an 8-bit integer
//! times a power of two; finite, as the step is the smallest whose 255 steps cover the node, at
//! most 2^120 unless a node spans more than 3.4e38), so the decoded value is the same whether a
//! device fuses the multiply and add or not, and the builder picks each `q` so that the decoded
//! box contains the child's exact box: the slab test on decoded boxes stays conservative, and
//! the wide BVH returns the binary BVH's and brute force's hits bit for bit. Unused slots are
//! empty leaves (count 0).
//!
//! ## Stack bound
//! A step pushes all but the nearest of the inner children it enters. The collapse merges
//! binary nodes into a wide node only where every path below still fits [`super::MAX_DEPTH`]
//! stack entries (see [`collapse`]), so the traversal stack of `MAX_DEPTH` entries never
//! overflows.

use super::{decode_leaf, GpuNode, GpuTriangle, MAX_DEPTH};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// Children per node.
pub const WIDTH: usize = 4;

/// An empty slot: a leaf of no triangles.
pub const EMPTY_REF: u32 = super::LEAF_BIT;

/// A wide node (64 bytes). Matches `bvh_Node` in `shaders/bvh/traverse.wgsl` in both of its
/// load layouts.
#[repr(C)]
#[derive(Pod, Zeroable, Clone, Copy, Debug, PartialEq)]
pub struct WideNode {
    /// The quantization grid's origin: the smallest corner over the children's boxes.
    pub origin: [f32; 3],
    /// Bytes 0–2: the biased exponent `e + 127` of the grid step `2^e` on x, y and z (1 to 254);
    /// byte 3 zero.
    pub exponents: u32,
    /// Child references: inner node indices or leaves ([`super::decode_leaf`]); [`EMPTY_REF`]
    /// for an unused slot.
    pub children: [u32; WIDTH],
    /// Per axis, byte `c` is child `c`'s lower box corner on the grid.
    pub qlo: [u32; 3],
    /// Per axis, byte `c` is child `c`'s upper box corner on the grid.
    pub qhi: [u32; 3],
    /// Zero: pads the node to 64 bytes.
    pub pad: [u32; 2],
}

const _: () = assert!(std::mem::size_of::<WideNode>() == 64);

/// `2^(biased − 127)` as the f32 whose exponent field is `biased` (1 ≤ biased ≤ 254).
#[inline(always)]
fn step_of(biased: u32) -> f32 {
    f32::from_bits(biased << 23)
}

impl WideNode {
    /// The grid steps on x, y and z.
    #[inline(always)]
    pub fn steps(&self) -> Vec3 {
        let e = self.exponents;
        Vec3::new(
            step_of(e & 0xff),
            step_of((e >> 8) & 0xff),
            step_of((e >> 16) & 0xff),
        )
    }

    /// Child `c`'s decoded box, as traversal computes it: `origin + step · q` per coordinate.
    #[inline(always)]
    pub fn child_box(&self, c: usize) -> (Vec3, Vec3) {
        let step = self.steps();
        let o = Vec3::from(self.origin);
        let byte = |words: &[u32; 3], axis: usize| ((words[axis] >> (8 * c)) & 0xff) as f32;
        let q = |w: &[u32; 3]| Vec3::new(byte(w, 0), byte(w, 1), byte(w, 2));
        (o + step * q(&self.qlo), o + step * q(&self.qhi))
    }
}

/// A child of a node being collapsed: a reference into the binary tree and its exact box.
#[derive(Clone, Copy)]
struct Child {
    r: u32,
    lo: Vec3,
    hi: Vec3,
}

/// Half the surface area of `[lo, hi]`, in f64: boxes of f32 coordinates up to f32's range have
/// areas far beyond it (a box 1e20 on a side: 3e40), which the collapse's costs must order.
fn half_area(lo: Vec3, hi: Vec3) -> f64 {
    let e = (hi.as_dvec3() - lo.as_dvec3()).max(glam::DVec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// The binary node's non-empty children.
fn children_of(nodes: &[GpuNode], i: u32) -> impl Iterator<Item = Child> + '_ {
    binary_children(nodes, i)
        .into_iter()
        .filter(|c| decode_leaf(c.r).is_none_or(|(_, count)| count > 0))
}

/// Inner nodes on the longest path down from each binary node (1 for a node whose children are
/// leaves). Nodes come in depth-first order, children after parents.
fn heights(nodes: &[GpuNode]) -> Vec<u32> {
    let mut h = vec![1u32; nodes.len()];
    for i in (0..nodes.len()).rev() {
        let n = &nodes[i];
        for c in [n.left, n.right] {
            if decode_leaf(c).is_none() {
                h[i] = h[i].max(h[c as usize] + 1);
            }
        }
    }
    h
}

/// The collapse's plan for one binary node, from the dynamic programme of Ylitie, Karras and
/// Laine (2017, section 3.1) over the binary tree: `cost[i − 1]` is the least SAH cost of the
/// subtree when it may take up to `i` slots of its parent's wide node (for `i = 1`, as a wide
/// node of its own), and `split[i − 1]` how those slots are shared: `k` slots to the left child
/// and `i − k` to the right, or 0 where `i − 1` slots cost as little.
#[derive(Clone, Copy)]
struct Plan {
    cost: [f64; WIDTH],
    split: [u8; WIDTH],
}

/// Costs of a child reference: a leaf costs its triangle tests whatever its slots (an empty
/// leaf nothing), an inner node its plan.
fn child_cost(plans: &[Plan], r: u32, area: f64) -> [f64; WIDTH] {
    match decode_leaf(r) {
        Some((_, count)) => [super::COST_TRIANGLE as f64 * count as f64 * area; WIDTH],
        None => plans[r as usize].cost,
    }
}

fn plan(nodes: &[GpuNode]) -> Vec<Plan> {
    let mut plans = vec![
        Plan {
            cost: [0.0; WIDTH],
            split: [0; WIDTH],
        };
        nodes.len()
    ];
    // Children come after their parents, so a reverse sweep sees them first.
    for i in (0..nodes.len()).rev() {
        let n = &nodes[i];
        let (la, ra) = (
            half_area(Vec3::from(n.left_min), Vec3::from(n.left_max)),
            half_area(Vec3::from(n.right_min), Vec3::from(n.right_max)),
        );
        let area = half_area(
            Vec3::from(n.left_min).min(Vec3::from(n.right_min)),
            Vec3::from(n.left_max).max(Vec3::from(n.right_max)),
        );
        let (lc, rc) = (
            child_cost(&plans, n.left, la),
            child_cost(&plans, n.right, ra),
        );
        // Sharing j slots between the children, j = 2 ..= WIDTH.
        // (Starting from the first split, so that a plan always names one even if every
        // cost compared were NaN.)
        let mut shared = [f64::INFINITY; WIDTH];
        let mut shared_k = [1u8; WIDTH];
        for j in 2..=WIDTH {
            for k in 1..j {
                let c = lc[k - 1] + rc[j - k - 1];
                if c < shared[j - 1] {
                    (shared[j - 1], shared_k[j - 1]) = (c, k as u8);
                }
            }
        }
        let mut p = Plan {
            cost: [0.0; WIDTH],
            split: [0; WIDTH],
        };
        p.cost[0] = super::COST_NODE as f64 * area + shared[WIDTH - 1];
        p.split[0] = shared_k[WIDTH - 1];
        for j in 2..=WIDTH {
            if shared[j - 1] < p.cost[j - 2] {
                (p.cost[j - 1], p.split[j - 1]) = (shared[j - 1], shared_k[j - 1]);
            } else {
                (p.cost[j - 1], p.split[j - 1]) = (p.cost[j - 2], 0);
            }
        }
        plans[i] = p;
    }
    plans
}

/// The slots that binary reference `c` takes when it may take up to `slots` (its plan).
fn gather(nodes: &[GpuNode], plans: &[Plan], c: Child, slots: usize, out: &mut Vec<Child>) {
    if decode_leaf(c.r).is_some_and(|(_, count)| count == 0) {
        return;
    }
    if decode_leaf(c.r).is_some() || slots == 1 {
        out.push(c);
        return;
    }
    let p = &plans[c.r as usize];
    let mut j = slots;
    while j > 1 && p.split[j - 1] == 0 {
        j -= 1;
    }
    if j == 1 {
        out.push(c);
        return;
    }
    let k = p.split[j - 1] as usize;
    let [l, r] = binary_children(nodes, c.r);
    gather(nodes, plans, l, k, out);
    gather(nodes, plans, r, j - k, out);
}

/// Both children of binary node `i`, empty leaves included.
fn binary_children(nodes: &[GpuNode], i: u32) -> [Child; 2] {
    let n = &nodes[i as usize];
    [
        Child {
            r: n.left,
            lo: Vec3::from(n.left_min),
            hi: Vec3::from(n.left_max),
        },
        Child {
            r: n.right,
            lo: Vec3::from(n.right_min),
            hi: Vec3::from(n.right_max),
        },
    ]
}

/// Collapses the binary tree `nodes` (root 0, children after parents) into wide nodes (root 0,
/// children after parents, depth-first).
///
/// Which binary nodes merge into which wide node is the SAH-optimal choice of Ylitie, Karras
/// and Laine's dynamic programme ([`Plan`]; binary leaves stay leaves), taken where it keeps
/// the stack bound and replaced by the binary node's two children where it does not:
/// a step that enters `k` inner children pushes `k − 1`, and below a binary node of height `h`
/// (inner nodes on its longest path down) a binary traversal pushes at most `h − 1` more. With
/// `d` entries on the stack when a wide node is visited, its children are taken only if
/// `d + (k − 1) + (h_c − 1) ≤ MAX_DEPTH` for each inner child `c`; otherwise the node keeps the
/// binary node's two children, which always satisfy it (by induction from the root, whose
/// height is at most `MAX_DEPTH`), so the bound holds on every path.
///
/// The bound needs the binary tree's height within `MAX_DEPTH` (which [`super::Bvh::build`]
/// guarantees); a deeper tree is refused.
pub fn collapse(nodes: &[GpuNode]) -> Result<Vec<WideNode>, String> {
    let height = heights(nodes);
    if height.first().is_none_or(|&h| h > MAX_DEPTH) {
        return Err(format!(
            "a binary tree of height {} (at most {MAX_DEPTH} can be collapsed)",
            height.first().copied().unwrap_or(0)
        ));
    }
    let plans = plan(nodes);
    let mut out: Vec<WideNode> = Vec::with_capacity(nodes.len() / 2 + 1);
    // (binary node, the wide node slot to fill, stack entries when it is visited)
    let mut todo = vec![(0u32, 0usize, 0u32)];
    out.push(WideNode::zeroed());
    while let Some((b, slot, depth)) = todo.pop() {
        let fits = |kids: &[Child]| {
            let inner = kids.iter().filter(|c| decode_leaf(c.r).is_none()).count() as u32;
            kids.iter()
                .filter(|c| decode_leaf(c.r).is_none())
                .all(|c| depth + inner.saturating_sub(1) + height[c.r as usize] - 1 <= MAX_DEPTH)
        };
        let k = plans[b as usize].split[0] as usize;
        let [l, r] = binary_children(nodes, b);
        let mut kids = Vec::with_capacity(WIDTH);
        gather(nodes, &plans, l, k, &mut kids);
        gather(nodes, &plans, r, WIDTH - k, &mut kids);
        if !fits(&kids) {
            kids = children_of(nodes, b).collect();
        }
        debug_assert!(fits(&kids) && !kids.is_empty() && kids.len() <= WIDTH);
        let inner = kids.iter().filter(|c| decode_leaf(c.r).is_none()).count() as u32;
        let mut refs = [EMPTY_REF; WIDTH];
        for (k, c) in kids.iter().enumerate() {
            refs[k] = match decode_leaf(c.r) {
                Some(_) => c.r,
                None => {
                    out.push(WideNode::zeroed());
                    (out.len() - 1) as u32
                }
            };
        }
        // Reversed, so that the first child's subtree comes first in the array.
        for (k, c) in kids.iter().enumerate().rev() {
            if decode_leaf(c.r).is_none() {
                todo.push((c.r, refs[k] as usize, depth + inner.saturating_sub(1)));
            }
        }
        out[slot] = quantize(&kids, refs);
    }
    Ok(out)
}

/// The most entries the traversal stack holds on `wide` (the bound [`collapse`] keeps within
/// `MAX_DEPTH`): a step that enters `k` inner children pushes `k − 1` of them, so a node is
/// visited with at most its parent's entries plus its parent's inner children less one.
pub fn stack_bound(wide: &[WideNode]) -> u32 {
    let mut most = 0;
    let mut todo = vec![(0u32, 0u32)];
    while let Some((i, stack)) = todo.pop() {
        most = most.max(stack);
        let inner = wide[i as usize]
            .children
            .iter()
            .filter(|&&r| decode_leaf(r).is_none());
        let pushed = inner.clone().count().saturating_sub(1) as u32;
        todo.extend(inner.map(|&r| (r, stack + pushed)));
    }
    most
}

/// A node over `kids` (1 to [`WIDTH`] of them, boxes exact) with references `refs`.
fn quantize(kids: &[Child], refs: [u32; WIDTH]) -> WideNode {
    let lo = kids.iter().fold(Vec3::INFINITY, |m, c| m.min(c.lo));
    let hi = kids.iter().fold(Vec3::NEG_INFINITY, |m, c| m.max(c.hi));
    let mut node = WideNode {
        origin: lo.to_array(),
        children: refs,
        ..WideNode::zeroed()
    };
    for axis in 0..3 {
        let (o, top) = (lo[axis], hi[axis]);
        // The smallest step whose 255th grid line, as decoded, reaches the top of every box.
        let extent = (top as f64 - o as f64) / 255.0;
        let mut biased = if extent > 0.0 {
            (extent.log2().ceil() as i32 + 127).clamp(1, 254) as u32
        } else {
            1
        };
        while biased < 254 && o + step_of(biased) * 255.0 < top {
            biased += 1;
        }
        while biased > 1 && o + step_of(biased - 1) * 255.0 >= top {
            biased -= 1;
        }
        node.exponents |= biased << (8 * axis);
        let step = step_of(biased);
        let decode = |q: u32| o + step * q as f32;
        for (c, kid) in kids.iter().enumerate() {
            // The largest grid line at or below the box's lower corner, the smallest at or
            // above its upper one, as decoded in f32.
            let mut ql = (((kid.lo[axis] - o) / step).floor().clamp(0.0, 255.0)) as u32;
            while ql > 0 && decode(ql) > kid.lo[axis] {
                ql -= 1;
            }
            while ql < 255 && decode(ql + 1) <= kid.lo[axis] {
                ql += 1;
            }
            let mut qh = (((kid.hi[axis] - o) / step).ceil().clamp(0.0, 255.0)) as u32;
            while qh < 255 && decode(qh) < kid.hi[axis] {
                qh += 1;
            }
            while qh > 0 && decode(qh - 1) >= kid.hi[axis] {
                qh -= 1;
            }
            node.qlo[axis] |= ql << (8 * c);
            node.qhi[axis] |= qh << (8 * c);
        }
    }
    node
}

/// What [`validate`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct WideReport {
    pub nodes: usize,
    /// Most wide nodes on a root-to-leaf path.
    pub depth: u32,
    /// Most stack entries a traversal can hold ([`collapse`]'s bound), at most `MAX_DEPTH`.
    pub stack: u32,
    /// Mean non-empty children per node.
    pub mean_children: f64,
    /// Mean over children of (decoded box's surface area / exact box's): the quantization's
    /// loosening.
    pub mean_area_ratio: f64,
}

/// Checks the wide tree over `triangles` (the BVH's triangle array): every wide node is reached
/// once from the root and its index is above its parent's, every triangle is in exactly one
/// leaf of at most [`super::MAX_LEAF_SIZE`], each decoded child box contains everything below
/// it (so traversal stays conservative), the exponents are in range and the stack bound holds.
pub fn validate(wide: &[WideNode], triangles: &[GpuTriangle]) -> Result<WideReport, String> {
    if wide.is_empty() {
        return Err("no root node".into());
    }
    // Exact boxes below each node, bottom-up (children have higher indices than parents).
    let mut exact = vec![(Vec3::INFINITY, Vec3::NEG_INFINITY); wide.len()];
    let mut slot_seen = vec![false; triangles.len()];
    for i in (0..wide.len()).rev() {
        let n = &wide[i];
        for b in 0..3 {
            let e = (n.exponents >> (8 * b)) & 0xff;
            if !(1..=254).contains(&e) {
                return Err(format!("wide node {i}: exponent byte {e} out of range"));
            }
        }
        let mut lo = Vec3::INFINITY;
        let mut hi = Vec3::NEG_INFINITY;
        for (c, &r) in n.children.iter().enumerate() {
            if r == EMPTY_REF {
                continue;
            }
            let (clo, chi) = match decode_leaf(r) {
                Some((first, count)) => {
                    let (first, count) = (first as usize, count as usize);
                    if count == 0 || count > super::MAX_LEAF_SIZE || first + count > triangles.len()
                    {
                        return Err(format!("wide node {i} child {c}: bad leaf {r:#x}"));
                    }
                    let slots = &mut slot_seen[first..first + count];
                    if let Some(k) = slots.iter().position(|&seen| seen) {
                        return Err(format!("triangles[{}] is in two leaves", first + k));
                    }
                    slots.fill(true);
                    leaf_box(triangles, r)
                }
                None => {
                    if r as usize <= i || r as usize >= wide.len() {
                        return Err(format!("wide node {i} child {c}: bad node index {r}"));
                    }
                    exact[r as usize]
                }
            };
            let (dlo, dhi) = n.child_box(c);
            if !(dlo.cmple(clo).all() && dhi.cmpge(chi).all()) {
                return Err(format!(
                    "wide node {i} child {c}: decoded box {dlo}..{dhi} does not contain {clo}..{chi}"
                ));
            }
            lo = lo.min(clo);
            hi = hi.max(chi);
        }
        exact[i] = (lo, hi);
    }
    if let Some(k) = slot_seen.iter().position(|s| !s) {
        return Err(format!("triangles[{k}] is in no leaf"));
    }

    let mut report = WideReport {
        nodes: wide.len(),
        depth: 0,
        stack: 0,
        mean_children: 0.0,
        mean_area_ratio: 0.0,
    };
    let mut seen = vec![false; wide.len()];
    let (mut children, mut ratio_sum) = (0usize, 0.0f64);
    // (wide node, its depth, stack entries when it is visited)
    let mut todo = vec![(0u32, 1u32, 0u32)];
    while let Some((i, depth, stack)) = todo.pop() {
        let n = &wide[i as usize];
        if std::mem::replace(&mut seen[i as usize], true) {
            return Err(format!("wide node {i} is reached twice"));
        }
        report.depth = report.depth.max(depth);
        report.stack = report.stack.max(stack);
        let inner = n
            .children
            .iter()
            .filter(|&&r| decode_leaf(r).is_none())
            .count() as u32;
        if stack + inner.saturating_sub(1) > MAX_DEPTH {
            return Err(format!("wide node {i} can overflow the traversal stack"));
        }
        for (c, &r) in n.children.iter().enumerate() {
            if r == EMPTY_REF {
                continue;
            }
            children += 1;
            let (dlo, dhi) = n.child_box(c);
            let (lo, hi) = match decode_leaf(r) {
                Some(_) => leaf_box(triangles, r),
                None => {
                    todo.push((r, depth + 1, stack + inner - 1));
                    exact[r as usize]
                }
            };
            let exact_area = half_area(lo, hi);
            ratio_sum += if exact_area > 0.0 {
                half_area(dlo, dhi) / exact_area
            } else {
                1.0
            };
        }
    }
    if let Some(i) = seen.iter().position(|s| !s) {
        return Err(format!("wide node {i} is unreachable"));
    }
    report.mean_children = children as f64 / wide.len() as f64;
    report.mean_area_ratio = ratio_sum / children.max(1) as f64;
    Ok(report)
}

fn leaf_box(triangles: &[GpuTriangle], r: u32) -> (Vec3, Vec3) {
    let (first, count) = decode_leaf(r).expect("a leaf reference");
    let tris = &triangles[first as usize..(first + count) as usize];
    tris.iter()
        .flat_map(|t| [t.p0, t.p1, t.p2])
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(Vec3::from(p)), hi.max(Vec3::from(p)))
        })
}
