//! Binned SAH construction straight into the GPU layout.
//!
//! The builder follows Wald's binned SAH ("On fast Construction of SAH-based Bounding Volume
//! Hierarchies", 2007), top-down on one thread:
//!
//! - Each range of more than [`SMALL`] primitives bins its centroids into 16 slabs per axis (8
//!   below 256 primitives), sweeps the bins for the cut of least surface-area cost and
//!   partitions. Ranges above `4 · SAMPLES` bin an even sample of about [`SAMPLES`] primitives
//!   and let the partition measure the children's boxes.
//! - Ranges of at most [`SMALL`] primitives sort along their widest centroid axis and cost every
//!   cut exactly; this is also where the leaf-or-split decision of the SAH is made.
//! - Primitive references (box and original index, 32 bytes) are moved, not indexed: a binned
//!   partition streams a range from one buffer into the other, so both passes read contiguous
//!   memory and every reference moves once per level.
//! - Children's centroid bounds are not measured: the child box (which the bins give exactly)
//!   bounds them, intersected with the parent's.
//! - The depth cap ([`MAX_DEPTH`]): an SAH cut is allowed only while median splits below it
//!   could still finish within the cap; past that, ranges are halved by count.
//!
//! Nodes are emitted depth-first as they are split, each one holding the boxes of its two
//! children (see [`GpuNode`]), and leaves write their triangles in order as they are made, so
//! the tree never exists in any other form.

use super::{child_ref, leaf_ref, BvhStats, GpuNode, GpuTriangle, MAX_DEPTH, MAX_LEAF_SIZE};
use glam::{Vec3, Vec3A, Vec4};
use std::time::Instant;

// ---------------------------------------------------------------------------------------------
// Cost model
// ---------------------------------------------------------------------------------------------

/// Number of centroid bins per axis.
const BINS: usize = 16;

/// Ranges of more than `4 · SAMPLES` primitives bin a sample of about this many.
const SAMPLES: usize = 1024;

/// Ranges of at most this many primitives get the exact SAH (sorted sweep) instead of bins.
const SMALL: usize = 16;

/// SAH cost of visiting an inner node, relative to [`COST_TRIANGLE`], for the binary build and
/// for the collapse into the wide tree the GPU traverses (`wide.rs`). On lavapipe the binary
/// traversal ran within a few percent with trees built with 1.5, 3 and 5; the wide traversal
/// runs fastest with 1 (README "A wide BVH": on the dense benchmark scene 0.70 M samples/s
/// against 0.60 with 3, 0.66 with 2, 0.69 with 0.5): a wide step tests four boxes for one
/// fetch, and a leaf loop runs as long as its lane with the most triangles, so small leaves pay.
pub const COST_NODE: f32 = 1.0;

/// SAH cost of one ray–triangle test.
pub const COST_TRIANGLE: f32 = 1.0;

// ---------------------------------------------------------------------------------------------
// Working data
// ---------------------------------------------------------------------------------------------

/// A primitive reference: the triangle's box, with its original index in the `w` lane of
/// `lo` (see [`PrimRef::new`]), so that moving a reference is one 32-byte copy.
#[derive(Clone, Copy)]
struct PrimRef {
    lo4: Vec4,
    hi4: Vec4,
}

/// Index `i` is stored as the float with bits `INDEX_BIAS + i`: a normal number in [1, 2¹⁶)
/// for every index below 2²⁷, so the SIMD arithmetic that also runs on the `w` lanes never
/// meets a denormal (which would cost a microcode assist per operation).
const INDEX_BIAS: u32 = 0x3f80_0000;

impl PrimRef {
    fn new(lo: Vec3A, hi: Vec3A, index: u32) -> PrimRef {
        let w = f32::from_bits(INDEX_BIAS + index);
        PrimRef {
            lo4: lo.extend(w),
            hi4: hi.extend(1.0),
        }
    }

    #[inline(always)]
    fn lo(&self) -> Vec3A {
        Vec3A::from_vec4(self.lo4)
    }

    #[inline(always)]
    fn hi(&self) -> Vec3A {
        Vec3A::from_vec4(self.hi4)
    }

    #[inline(always)]
    fn index(&self) -> u32 {
        self.lo4.w.to_bits() - INDEX_BIAS
    }

    /// Twice the box centre; binning only needs centroids up to a common scale.
    #[inline(always)]
    fn centroid2(&self) -> Vec3A {
        Vec3A::from_vec4(self.lo4 + self.hi4)
    }
}

#[derive(Clone, Copy)]
struct Bounds {
    lo: Vec3A,
    hi: Vec3A,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        lo: Vec3A::splat(f32::INFINITY),
        hi: Vec3A::splat(f32::NEG_INFINITY),
    };

    #[inline(always)]
    fn grow_box(&mut self, lo: Vec3A, hi: Vec3A) {
        self.lo = self.lo.min(lo);
        self.hi = self.hi.max(hi);
    }

    #[inline(always)]
    fn grow_point(&mut self, p: Vec3A) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    #[inline(always)]
    fn union(&self, o: &Bounds) -> Bounds {
        Bounds {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    /// A range holding the doubled centroids of every primitive inside this box that also lies
    /// in `parent`: `[2·lo, 2·hi] ∩ parent`. Doubling is exact and `lo + hi` of a box inside
    /// rounds into it, so no centroid falls outside. The partition uses it instead of measuring
    /// the children's centroids; the bins lose a little resolution on wide primitives.
    #[inline(always)]
    fn centroid_range(&self, parent: &Bounds) -> Bounds {
        Bounds {
            lo: (self.lo * 2.0).max(parent.lo),
            hi: (self.hi * 2.0).min(parent.hi),
        }
    }

    /// Half the surface area; only ratios of areas enter the SAH. Zero for an empty box.
    #[inline(always)]
    fn half_area(&self) -> f32 {
        let e = (self.hi - self.lo).max(Vec3A::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }
}

/// A primitive range waiting to become a leaf or an inner node.
struct Task {
    start: usize,
    end: usize,
    bounds: Bounds,
    /// Bounds of the doubled centroids.
    centroids: Bounds,
    /// Number of inner nodes above this one.
    depth: u32,
    /// Which of [`Builder::prims`] holds the range.
    buf: u8,
    /// The node whose child slot this task fills, and which slot (0 left, 1 right).
    parent: u32,
    side: u8,
}

const NO_PARENT: u32 = u32::MAX;

/// What a partition measured: the children's boxes (only when asked) and the left size.
struct Sides {
    left: Bounds,
    right: Bounds,
    left_count: usize,
}

/// The best binned split of a range.
struct Split {
    grid: BinGrid,
    /// Whether every primitive was binned. When only a sample was, `left`, `right` and
    /// `left_count` describe the sample, and the partition measures the children itself.
    exact: bool,
    axis: usize,
    /// Bins `0..=bin` go left.
    bin: usize,
    /// `COST_NODE · A + COST_TRIANGLE · (A_l n_l + A_r n_r)` in half-area units.
    cost: f32,
    left: Bounds,
    right: Bounds,
    left_count: usize,
}

/// The map from doubled centroids to bins, shared by binning and partitioning so that both
/// put every primitive in the same bin.
#[derive(Clone, Copy)]
struct BinGrid {
    origin: Vec3A,
    /// Bins per unit length, zero on axes where all centroids coincide.
    scale: Vec3A,
    /// `bins − 1` as a float, the clamp of the bin coordinate.
    last: Vec3A,
}

impl BinGrid {
    /// A grid of `bins` (≤ [`BINS`]) per axis; `None` when the centroids coincide on every
    /// axis.
    fn new(centroids: &Bounds, bins: usize) -> Option<BinGrid> {
        let extent = centroids.hi - centroids.lo;
        // Slightly under `bins` per extent, so the largest centroid lands in the last bin; axes
        // too thin to divide get scale 0 and are skipped.
        let scale = Vec3A::splat(bins as f32 * 0.999_99) / extent;
        let usable = extent.cmpgt(Vec3A::ZERO) & scale.is_finite_mask();
        if !usable.any() {
            return None;
        }
        Some(BinGrid {
            origin: centroids.lo,
            scale: Vec3A::select(usable, scale, Vec3A::ZERO),
            last: Vec3A::splat((bins - 1) as f32),
        })
    }

    /// The bin of each coordinate of `c`. `floor` is done by rounding `x − ½` to an integer
    /// with the magic constant 1.5·2²³ (the sum's low mantissa bits are the integer), which
    /// costs two vector additions instead of three saturating float-to-int conversions.
    #[inline(always)]
    fn bin3(&self, c: Vec3A) -> [usize; 3] {
        let g = (((c - self.origin) * self.scale).min(self.last) - Vec3A::splat(0.5))
            + Vec3A::splat(ROUND_MAGIC);
        let [x, y, z] = g.to_array();
        [
            (x.to_bits() & BIN_MASK) as usize,
            (y.to_bits() & BIN_MASK) as usize,
            (z.to_bits() & BIN_MASK) as usize,
        ]
    }

    /// One coordinate through [`BinGrid::bin3`]'s operations, before the bits are taken: the bin
    /// index plus [`ROUND_MAGIC`], exactly.
    #[inline(always)]
    fn round(c: f32, origin: f32, scale: f32, last: f32) -> f32 {
        let f = (c - origin) * scale;
        // `minps` semantics, as in `bin3` (no NaN can occur here).
        let f = if f < last { f } else { last };
        (f - 0.5) + ROUND_MAGIC
    }

    /// The largest coordinate in `[lo, hi]` whose bin on `axis` is at most `bin`. The bin is a
    /// monotone function of the coordinate (every step of [`BinGrid::round`] is), so "bin ≤
    /// `bin`" is exactly "coordinate ≤ this": the partition compares once per primitive instead
    /// of recomputing bins. Found by bisection over the floats in order (at most 32 steps).
    fn last_left(&self, axis: usize, bin: usize, lo: f32, hi: f32) -> f32 {
        let (origin, scale, last) = (self.origin[axis], self.scale[axis], self.last[axis]);
        let threshold = bin as f32 + ROUND_MAGIC;
        let left = |c: f32| BinGrid::round(c, origin, scale, last) <= threshold;
        // Floats as integers in numeric order.
        let key = |f: f32| {
            let b = f.to_bits() as i32;
            (b ^ (((b >> 31) as u32) >> 1) as i32) as i64
        };
        let from_key = |k: i64| {
            let k = k as i32;
            f32::from_bits((k ^ (((k >> 31) as u32) >> 1) as i32) as u32)
        };
        if left(hi) {
            return hi;
        }
        // Invariant: left(from_key(a)) and !left(from_key(b)).
        let (mut a, mut b) = (key(lo), key(hi));
        debug_assert!(left(lo));
        while b - a > 1 {
            let m = a + (b - a) / 2;
            if left(from_key(m)) {
                a = m;
            } else {
                b = m;
            }
        }
        from_key(a)
    }
}

/// Adding 1.5·2²³ to a float in [−½, 2²²) rounds it to an integer held in the low mantissa bits.
const ROUND_MAGIC: f32 = 12_582_912.0;
const BIN_MASK: u32 = BINS as u32 - 1;
const _: () = assert!(BINS.is_power_of_two());

/// Levels of median splits needed below a node of `n` primitives before every leaf has at most
/// [`MAX_LEAF_SIZE`] of them.
fn median_levels(mut n: usize) -> u32 {
    let mut levels = 0;
    while n > MAX_LEAF_SIZE {
        n = n.div_ceil(2);
        levels += 1;
    }
    levels
}

struct Builder<'a> {
    /// Most inner nodes on a path (≤ [`MAX_DEPTH`]).
    max_depth: u32,
    /// Two buffers of references: a binned partition reads a range from one and writes it to
    /// the other, so every reference moves once per level.
    prims: [Vec<PrimRef>; 2],
    nodes: Vec<GpuNode>,
    /// The output triangles, appended leaf by leaf (leaves come in range order).
    triangles: Vec<GpuTriangle>,
    positions: &'a [[Vec3; 3]],
    stats: BvhStats,
    /// Σ over inner nodes of their half area, and Σ over leaves of half area × count.
    inner_area: f64,
    leaf_area: f64,
}

// ---------------------------------------------------------------------------------------------
// Construction
// ---------------------------------------------------------------------------------------------

/// Builds the node array and the reordered triangles for `positions` (at least one triangle).
pub(super) fn build(
    positions: &[[Vec3; 3]],
    max_depth: u32,
) -> (Vec<GpuNode>, Vec<GpuTriangle>, BvhStats) {
    let clock = Instant::now();
    let n = positions.len();
    assert!(n > 0, "a BVH needs at least one triangle");
    assert!(
        n <= super::MAX_TRIANGLES,
        "{n} triangles exceed the BVH layout's limit of {}",
        super::MAX_TRIANGLES
    );

    let mut bounds = Bounds::EMPTY;
    let mut centroids = Bounds::EMPTY;
    let mut prims = Vec::with_capacity(n);
    for (i, p) in positions.iter().enumerate() {
        let a = Vec3A::from(p[0]);
        let b = Vec3A::from(p[1]);
        let c = Vec3A::from(p[2]);
        let r = PrimRef::new(a.min(b).min(c), a.max(b).max(c), i as u32);
        bounds.grow_box(r.lo(), r.hi());
        centroids.grow_point(r.centroid2());
        prims.push(r);
    }

    // The root must leave room for median splits all the way down.
    let max_depth = max_depth.clamp(median_levels(n).max(1), MAX_DEPTH);
    let mut b = Builder {
        max_depth,
        prims: [prims, vec![PrimRef::new(Vec3A::ZERO, Vec3A::ZERO, 0); n]],
        nodes: Vec::with_capacity(n / 2 + 1),
        triangles: Vec::with_capacity(n),
        positions,
        stats: BvhStats {
            triangles: n,
            min_leaf_size: u32::MAX,
            ..Default::default()
        },
        inner_area: 0.0,
        leaf_area: 0.0,
    };
    let root_area = bounds.half_area();
    b.run(Task {
        start: 0,
        end: n,
        bounds,
        centroids,
        depth: 0,
        buf: 0,
        parent: NO_PARENT,
        side: 0,
    });

    let triangles = std::mem::take(&mut b.triangles);
    debug_assert_eq!(triangles.len(), n);

    let mut stats = b.stats;
    stats.nodes = b.nodes.len();
    stats.sah_cost = if root_area > 0.0 {
        ((COST_NODE as f64 * b.inner_area + COST_TRIANGLE as f64 * b.leaf_area) / root_area as f64)
            as f32
    } else {
        // Every box is the same point: every ray that reaches the root visits everything.
        COST_NODE * stats.nodes as f32 + COST_TRIANGLE * n as f32
    };
    stats.avg_leaf_size = n as f32 / stats.leaves as f32;
    stats.bytes =
        std::mem::size_of_val(b.nodes.as_slice()) + std::mem::size_of_val(triangles.as_slice());
    stats.bytes_per_triangle = stats.bytes as f64 / n as f64;
    stats.build_seconds = clock.elapsed().as_secs_f64();
    (b.nodes, triangles, stats)
}

impl Builder<'_> {
    fn run(&mut self, root: Task) {
        let mut tasks = Vec::with_capacity(2 * self.max_depth as usize);
        tasks.push(root);
        while let Some(t) = tasks.pop() {
            let n = t.end - t.start;

            let leaf_cost = COST_TRIANGLE * n as f32 * t.bounds.half_area();
            // The depth cap: an SAH split may peel off a single primitive, so it is allowed only
            // while the worst case still leaves room for median splits below it.
            let sah_allowed = t.depth + 1 + median_levels(n - 1) <= self.max_depth;
            let split = if n == 1 {
                None
            } else if !sah_allowed {
                (n > MAX_LEAF_SIZE).then(|| self.median_split(&t))
            } else if n <= SMALL {
                self.split_small(&t, leaf_cost)
            } else {
                match self.find_split(&t) {
                    Some(s) if n > MAX_LEAF_SIZE || s.cost < leaf_cost => {
                        Some(self.partition(&t, s))
                    }
                    Some(_) => None,
                    None if n > MAX_LEAF_SIZE => Some(self.median_split(&t)),
                    None => None,
                }
            };

            match split {
                None => self.emit_leaf(&t),
                Some((left, right)) => {
                    let k = self.nodes.len() as u32;
                    self.nodes.push(GpuNode {
                        left_min: Vec3::from(left.bounds.lo).to_array(),
                        left_max: Vec3::from(left.bounds.hi).to_array(),
                        right_min: Vec3::from(right.bounds.lo).to_array(),
                        right_max: Vec3::from(right.bounds.hi).to_array(),
                        left: 0,
                        right: 0,
                        pad: [0; 2],
                    });
                    if t.parent != NO_PARENT {
                        self.set_child(t.parent, t.side, child_ref(k));
                    }
                    self.inner_area += t.bounds.half_area() as f64;
                    for (side, mut c) in [(1u8, right), (0u8, left)] {
                        c.depth = t.depth + 1;
                        c.parent = k;
                        c.side = side;
                        tasks.push(c);
                    }
                }
            }
        }
    }

    fn set_child(&mut self, parent: u32, side: u8, r: u32) {
        let node = &mut self.nodes[parent as usize];
        if side == 0 {
            node.left = r;
        } else {
            node.right = r;
        }
    }

    fn emit_leaf(&mut self, t: &Task) {
        debug_assert_eq!(self.triangles.len(), t.start);
        for p in &self.prims[t.buf as usize][t.start..t.end] {
            let i = p.index();
            let v = &self.positions[i as usize];
            self.triangles.push(GpuTriangle {
                p0: v[0].to_array(),
                p1: v[1].to_array(),
                p2: v[2].to_array(),
                index: i,
            });
        }
        let n = (t.end - t.start) as u32;
        let r = leaf_ref(t.start as u32, n);
        if t.parent == NO_PARENT {
            // The whole scene is one leaf. Traversal starts at an inner node, so wrap it in one
            // whose second child is an empty leaf with the same box.
            let lo = Vec3::from(t.bounds.lo).to_array();
            let hi = Vec3::from(t.bounds.hi).to_array();
            self.nodes.push(GpuNode {
                left_min: lo,
                left_max: hi,
                right_min: lo,
                right_max: hi,
                left: r,
                right: leaf_ref(0, 0),
                pad: [0; 2],
            });
            self.inner_area += t.bounds.half_area() as f64;
            self.stats.depth = 1;
        } else {
            self.set_child(t.parent, t.side, r);
            self.stats.depth = self.stats.depth.max(t.depth);
        }
        self.leaf_area += (t.bounds.half_area() * n as f32) as f64;
        self.stats.leaves += 1;
        self.stats.min_leaf_size = self.stats.min_leaf_size.min(n);
        self.stats.max_leaf_size = self.stats.max_leaf_size.max(n);
    }

    /// Bins the range's centroids and returns the cheapest split, or `None` when all centroids
    /// coincide (nothing to bin).
    #[inline(never)]
    fn find_split(&self, t: &Task) -> Option<Split> {
        // Fewer bins below 256 primitives, where the per-node sweep would dominate.
        if t.end - t.start < 256 {
            self.find_split_with::<8>(t)
        } else {
            self.find_split_with::<BINS>(t)
        }
    }

    fn find_split_with<const NB: usize>(&self, t: &Task) -> Option<Split> {
        let n = t.end - t.start;
        let grid = BinGrid::new(&t.centroids, NB)?;
        let nb = NB;

        // Large ranges bin an evenly strided sample: the cost curve needs only a few thousand
        // primitives to be located well, and the partition measures the children exactly.
        let stride = if n > 4 * SAMPLES { n / SAMPLES } else { 1 };
        let m = n / stride;
        let prims = &self.prims[t.buf as usize][t.start..t.end];

        // Two sets of bins for alternate primitives: neighbouring primitives usually share bins,
        // and one set would make every update wait for the previous one's store.
        let mut boxes = [[Bounds::EMPTY; NB]; 3];
        let mut counts = [[0u32; NB]; 3];
        let bin_one = |boxes: &mut [[Bounds; NB]; 3], counts: &mut [[u32; NB]; 3], p: &PrimRef| {
            let b = grid.bin3(p.centroid2());
            for axis in 0..3 {
                boxes[axis][b[axis]].grow_box(p.lo(), p.hi());
                counts[axis][b[axis]] += 1;
            }
        };
        if m >= 256 {
            let mut boxes2 = [[Bounds::EMPTY; NB]; 3];
            let mut counts2 = [[0u32; NB]; 3];
            if stride == 1 {
                let mut pairs = prims.chunks_exact(2);
                for pair in &mut pairs {
                    bin_one(&mut boxes, &mut counts, &pair[0]);
                    bin_one(&mut boxes2, &mut counts2, &pair[1]);
                }
                for p in pairs.remainder() {
                    bin_one(&mut boxes, &mut counts, p);
                }
            } else {
                let mut sample = prims.iter().step_by(stride).take(m);
                while let Some(p) = sample.next() {
                    bin_one(&mut boxes, &mut counts, p);
                    if let Some(q) = sample.next() {
                        bin_one(&mut boxes2, &mut counts2, q);
                    }
                }
            }
            for axis in 0..3 {
                for i in 0..nb {
                    boxes[axis][i] = boxes[axis][i].union(&boxes2[axis][i]);
                    counts[axis][i] += counts2[axis][i];
                }
            }
        } else {
            for p in prims {
                bin_one(&mut boxes, &mut counts, p);
            }
        }

        // Sweep the three axes together (independent chains of box unions), left to right
        // storing the left costs, then right to left finding the cheapest cut.
        let mut left_cost = [[f32::INFINITY; NB]; 3];
        let mut acc = [Bounds::EMPTY; 3];
        let mut count = [0u32; 3];
        for i in 0..nb - 1 {
            for a in 0..3 {
                acc[a] = acc[a].union(&boxes[a][i]);
                count[a] += counts[a][i];
                let c = acc[a].half_area() * count[a] as f32;
                left_cost[a][i] = if count[a] > 0 { c } else { f32::INFINITY };
            }
        }
        let mut acc = [Bounds::EMPTY; 3];
        let mut count = [0u32; 3];
        let mut best_cost = [f32::INFINITY; 3];
        let mut best_bin = [0usize; 3];
        for i in (1..nb).rev() {
            for a in 0..3 {
                acc[a] = acc[a].union(&boxes[a][i]);
                count[a] += counts[a][i];
                let c = left_cost[a][i - 1] + acc[a].half_area() * count[a] as f32;
                if count[a] > 0 && c < best_cost[a] {
                    best_cost[a] = c;
                    best_bin[a] = i - 1;
                }
            }
        }
        let mut best: Option<(usize, usize, f32)> = None;
        for a in 0..3 {
            if grid.scale[a] != 0.0 && best.is_none_or(|(_, _, c)| best_cost[a] < c) {
                best = Some((a, best_bin[a], best_cost[a]));
            }
        }
        let (axis, bin, cost) = best?;
        if !cost.is_finite() {
            return None;
        }
        let mut left = Bounds::EMPTY;
        let mut right = Bounds::EMPTY;
        let mut left_count = 0usize;
        for i in 0..nb {
            if i <= bin {
                left = left.union(&boxes[axis][i]);
                left_count += counts[axis][i] as usize;
            } else {
                right = right.union(&boxes[axis][i]);
            }
        }
        Some(Split {
            grid,
            exact: stride == 1,
            axis,
            bin,
            cost: COST_NODE * t.bounds.half_area() + COST_TRIANGLE * cost,
            left,
            right,
            left_count,
        })
    }

    /// Moves the range's references to the sides `s` assigns them (the same bin arithmetic as in
    /// [`Builder::find_split`], so the counts agree).
    fn partition(&mut self, t: &Task, s: Split) -> (Task, Task) {
        let m = match (s.axis, s.exact) {
            (0, true) => self.partition_on::<0, false>(t, &s),
            (1, true) => self.partition_on::<1, false>(t, &s),
            (_, true) => self.partition_on::<2, false>(t, &s),
            (0, false) => self.partition_on::<0, true>(t, &s),
            (1, false) => self.partition_on::<1, true>(t, &s),
            (_, false) => self.partition_on::<2, true>(t, &s),
        };
        let (left, right) = if s.exact {
            (s.left, s.right)
        } else {
            (m.left, m.right)
        };
        let mid = t.start + m.left_count;
        (
            Task {
                start: t.start,
                end: mid,
                bounds: left,
                centroids: left.centroid_range(&t.centroids),
                depth: 0,
                buf: 1 - t.buf,
                parent: 0,
                side: 0,
            },
            Task {
                start: mid,
                end: t.end,
                bounds: right,
                centroids: right.centroid_range(&t.centroids),
                depth: 0,
                buf: 1 - t.buf,
                parent: 0,
                side: 0,
            },
        )
    }

    /// [`Builder::partition`] along axis `A`: branch-free, from the range's buffer into the
    /// other one, the left side written forwards from the start and the right side backwards
    /// from the end. With `MEASURE` it also measures the children's boxes, with lookup tables
    /// instead of branches: a box is clamped to ±∞ for the side it is not on.
    #[inline(always)]
    fn partition_on<const A: usize, const MEASURE: bool>(&mut self, t: &Task, s: &Split) -> Sides {
        let plane = s
            .grid
            .last_left(A, s.bin, t.centroids.lo[A], t.centroids.hi[A]);
        const INF: Vec3A = Vec3A::splat(f32::INFINITY);
        const NEG_INF: Vec3A = Vec3A::splat(f32::NEG_INFINITY);
        // Indexed by "is on this side": keep the value, or make it neutral.
        const FLOOR: [Vec3A; 2] = [INF, NEG_INF];
        const CEIL: [Vec3A; 2] = [NEG_INF, INF];

        let n = t.end - t.start;
        let [p0, p1] = &mut self.prims;
        let (src, dst) = if t.buf == 0 { (p0, p1) } else { (p1, p0) };
        let src = &src[t.start..t.end];
        let dst = &mut dst[t.start..t.end];
        let mut lb = Bounds::EMPTY;
        let mut rb = Bounds::EMPTY;
        let mut w = 0usize;
        let mut r = n;
        for p in src {
            let left = p.centroid2()[A] <= plane;
            let at = if left { w } else { r - 1 };
            dst[at] = *p;
            let (l, rt) = (left as usize, !left as usize);
            if MEASURE {
                let (lo, hi) = (p.lo(), p.hi());
                lb.lo = lb.lo.min(lo.max(FLOOR[l]));
                lb.hi = lb.hi.max(hi.min(CEIL[l]));
                rb.lo = rb.lo.min(lo.max(FLOOR[rt]));
                rb.hi = rb.hi.max(hi.min(CEIL[rt]));
            }
            w += l;
            r -= rt;
        }
        debug_assert!(w == r && (MEASURE || w == s.left_count));
        Sides {
            left: lb,
            right: rb,
            left_count: w,
        }
    }

    /// The exact SAH split of a small range: on each axis the references are sorted by centroid
    /// and every one of the `n − 1` cuts is costed. Returns `None` for a leaf, which it chooses
    /// only when the range fits in one and no cut is cheaper.
    fn split_small(&mut self, t: &Task, leaf_cost: f32) -> Option<(Task, Task)> {
        let n = t.end - t.start;
        debug_assert!((2..=SMALL).contains(&n));
        let b = t.buf as usize;
        let prims = &self.prims[b][t.start..t.end];
        // Every cut costs at least one node visit plus each primitive's own box: when that
        // already loses to a leaf, no cut needs costing.
        if n <= MAX_LEAF_SIZE {
            let own: f32 = prims
                .iter()
                .map(|p| {
                    Bounds {
                        lo: p.lo(),
                        hi: p.hi(),
                    }
                    .half_area()
                })
                .sum();
            if leaf_cost <= COST_NODE * t.bounds.half_area() + COST_TRIANGLE * own {
                return None;
            }
        }
        // Only the widest centroid axis is swept: at this size the other two rarely win, and
        // sorting three axes was a fifth of the build time.
        let e = t.centroids.hi - t.centroids.lo;
        let axis = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        let mut order = [0u8; SMALL];
        let mut keys = [0f32; SMALL];
        for (i, p) in prims.iter().enumerate() {
            let key = p.centroid2()[axis];
            // Insertion sort; ties keep their order.
            let mut j = i;
            while j > 0 && keys[j - 1] > key {
                keys[j] = keys[j - 1];
                order[j] = order[j - 1];
                j -= 1;
            }
            keys[j] = key;
            order[j] = i as u8;
        }
        let mut right_cost = [0f32; SMALL];
        let mut right_box = [Bounds::EMPTY; SMALL];
        let mut acc = Bounds::EMPTY;
        for i in (1..n).rev() {
            let p = &prims[order[i] as usize];
            acc.grow_box(p.lo(), p.hi());
            right_cost[i] = acc.half_area() * (n - i) as f32;
            right_box[i] = acc;
        }
        // With no finite cost (overflowing areas) the cut stays at the median of the order.
        let mut best = (f32::INFINITY, n / 2);
        let mut acc = Bounds::EMPTY;
        for i in 0..n - 1 {
            let p = &prims[order[i] as usize];
            acc.grow_box(p.lo(), p.hi());
            let cost = acc.half_area() * (i + 1) as f32 + right_cost[i + 1];
            if cost < best.0 {
                best = (cost, i + 1);
            }
        }
        let (cost, left_count) = best;
        let split_cost = COST_NODE * t.bounds.half_area() + COST_TRIANGLE * cost;
        let cheaper = split_cost < leaf_cost;
        if n <= MAX_LEAF_SIZE && !cheaper {
            return None;
        }

        let mut sorted = [prims[0]; SMALL];
        let mut left = Bounds::EMPTY;
        for (k, &o) in order[..n].iter().enumerate() {
            let p = prims[o as usize];
            if k < left_count {
                left.grow_box(p.lo(), p.hi());
            }
            sorted[k] = p;
        }
        self.prims[b][t.start..t.end].copy_from_slice(&sorted[..n]);
        let right = right_box[left_count];
        let mid = t.start + left_count;
        let child = |start, end, bounds: Bounds| Task {
            start,
            end,
            bounds,
            centroids: bounds.centroid_range(&t.centroids),
            depth: 0,
            buf: t.buf,
            parent: 0,
            side: 0,
        };
        Some((child(t.start, mid, left), child(mid, t.end, right)))
    }

    /// A task for `start..end` of buffer `buf` with its bounds measured.
    fn measured(&self, start: usize, end: usize, buf: u8) -> Task {
        let mut bounds = Bounds::EMPTY;
        let mut centroids = Bounds::EMPTY;
        for p in &self.prims[buf as usize][start..end] {
            bounds.grow_box(p.lo(), p.hi());
            centroids.grow_point(p.centroid2());
        }
        Task {
            start,
            end,
            bounds,
            centroids,
            depth: 0,
            buf,
            parent: 0,
            side: 0,
        }
    }

    /// Halves the range by count along the widest centroid axis: the fallback when centroids
    /// coincide or the depth cap forbids SAH splits.
    fn median_split(&mut self, t: &Task) -> (Task, Task) {
        let extent = t.centroids.hi - t.centroids.lo;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let b = t.buf as usize;
        let range = &mut self.prims[b][t.start..t.end];
        let half = range.len() / 2;
        range.select_nth_unstable_by(half, |x, y| {
            x.centroid2()[axis].total_cmp(&y.centroid2()[axis])
        });
        self.stats.median_splits += 1;
        let mid = t.start + half;
        (
            self.measured(t.start, mid, t.buf),
            self.measured(mid, t.end, t.buf),
        )
    }
}
