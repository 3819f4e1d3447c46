// BVH traversal: closest and any hit against the scene's triangles.
//
// One of the two implementations of the ray-casting interface pathlab::trace (the other is
// brute_force.wgsl): `Hit`, `trace_closest`, `trace_any`. It owns bindings 0 and 1 of group 0.
// It mirrors src/bvh/intersect.rs and Bvh::traverse operation for operation, so that the GPU
// and the CPU reference agree (layout: src/bvh/mod.rs).
#define_import_path pathlab::trace

#ifdef ALPHA
#import pathlab::render::alpha::{alpha_hit_counts, ALPHA_MAX_LAYERS}

// With MASK or BLEND materials, hits up to (bvh_skip_t, bvh_skip_tri) in the closest-hit order
// (t, then the lower index) are passed over, so that trace_closest can walk a ray's hits in that
// order until one counts; the alpha test itself stays out of the traversal loop.
var<private> bvh_skip_t: f32 = -1.0;
var<private> bvh_skip_tri: u32 = 0u;
#endif

// GpuNode (56 bytes): left box min, max, right box min, max, then the two child references.
// Declared as vec2 pairs (alignment 8, no padding) because lavapipe fetches a struct member per
// load: 7 loads instead of 14 scalar ones made traversal 1.4-2x faster there.
struct bvh_Node {
    lmin_xy: vec2<f32>,
    lmin_z_lmax_x: vec2<f32>,
    lmax_yz: vec2<f32>,
    rmin_xy: vec2<f32>,
    rmin_z_rmax_x: vec2<f32>,
    rmax_yz: vec2<f32>,
    refs: vec2<u32>,
}

// GpuTriangle (40 bytes): p0, p1, p2, then the triangle's index in the scene's arrays as bits.
struct bvh_Tri {
    p0_xy: vec2<f32>,
    p0_z_p1_x: vec2<f32>,
    p1_yz: vec2<f32>,
    p2_xy: vec2<f32>,
    p2_z_index: vec2<f32>,
}

@group(0) @binding(0) var<storage, read> bvh_nodes: array<bvh_Node>;
@group(0) @binding(1) var<storage, read> bvh_tris: array<bvh_Tri>;

// tri = 0xffffffffu on a miss; tri is the triangle's index in the scene's arrays.
// u, v: barycentric weights of p1 and p2.
struct Hit { t: f32, tri: u32, u: f32, v: f32 }

const bvh_STACK_SIZE: u32 = #{BVH_MAX_DEPTH}u;  // bvh::MAX_DEPTH (a shared def)
const bvh_LEAF_BIT: u32 = 0x80000000u;
const bvh_FAR_SCALE: f32 = 1.0000019073486328;  // 1 + 2^-19: Ize 2013, widened (intersect.rs)
const bvh_ZERO_AXIS_MARGIN: f32 = 3.814697265625e-6;  // 2^-18
const bvh_TINY_DIR: f32 = 1e-30;
const bvh_DET_EPS: f32 = 2.384185791015625e-7;  // 2^-22
const bvh_BIG_INV: f32 = 1e38;
const bvh_T_LIMIT: f32 = 3.40282347e38;
const bvh_MISS: u32 = 0xffffffffu;

struct bvh_Ray {
    org: vec3<f32>,
    org_lo: vec3<f32>,
    org_hi: vec3<f32>,
    inv: vec3<f32>,
    shear: vec3<f32>,
    kx: u32,
    ky: u32,
    kz: u32,
    t_min: f32,
}

fn bvh_pick(a: vec3<f32>, k: u32) -> f32 {
    return select(select(a.x, a.y, k == 1u), a.z, k == 2u);
}

// Near distance of the robust slab test; > far (x > y of the result) means a certain miss.
fn bvh_slab(r: bvh_Ray, lo: vec3<f32>, hi: vec3<f32>, t_far: f32) -> vec2<f32> {
    let t0 = (lo - r.org_lo) * r.inv;
    let t1 = (hi - r.org_hi) * r.inv;
    let mn = min(t0, t1);
    let mx = max(t0, t1);
    let near = max(max(mn.x, mn.y), max(mn.z, r.t_min));
    let far = min(min(mx.x, mx.y), min(mx.z, t_far)) * bvh_FAR_SCALE;
    return vec2<f32>(near, far);
}

// Woop, Benthin, Wald 2013 watertight test, both faces, with a conditioning guard instead of
// their double-precision fallback. Returns (t, u, v, 1) on a hit with t in
// [t_min, t_max] and t > 0, else w = 0.
fn bvh_triangle(r: bvh_Ray, tri: bvh_Tri, t_max: f32) -> vec4<f32> {
    let a = vec3<f32>(tri.p0_xy, tri.p0_z_p1_x.x) - r.org;
    let b = vec3<f32>(tri.p0_z_p1_x.y, tri.p1_yz) - r.org;
    let c = vec3<f32>(tri.p2_xy, tri.p2_z_index.x) - r.org;
    let akz = bvh_pick(a, r.kz);
    let bkz = bvh_pick(b, r.kz);
    let ckz = bvh_pick(c, r.kz);
    let ax = bvh_pick(a, r.kx) - r.shear.x * akz;
    let ay = bvh_pick(a, r.ky) - r.shear.y * akz;
    let bx = bvh_pick(b, r.kx) - r.shear.x * bkz;
    let by = bvh_pick(b, r.ky) - r.shear.y * bkz;
    let cx = bvh_pick(c, r.kx) - r.shear.x * ckz;
    let cy = bvh_pick(c, r.ky) - r.shear.y * ckz;
    let p0 = cx * by;
    let p1 = cy * bx;
    let p2 = ax * cy;
    let p3 = ay * cx;
    let p4 = bx * ay;
    let p5 = by * ax;
    let u = p0 - p1;
    let v = p2 - p3;
    let w = p4 - p5;
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return vec4<f32>(0.0);
    }
    // Conditioning guard (DET_EPS in intersect.rs); also refuses det == 0.
    let det = u + v + w;
    let noise = bvh_DET_EPS * (abs(p0) + abs(p1) + abs(p2) + abs(p3) + abs(p4) + abs(p5));
    if (!(abs(det) > noise)) {
        return vec4<f32>(0.0);
    }
    let az = r.shear.z * akz;
    let bz = r.shear.z * bkz;
    let cz = r.shear.z * ckz;
    let t = (u * az + v * bz + w * cz) / det;
    if (t >= r.t_min && t > 0.0 && t <= t_max) {
        return vec4<f32>(t, v / det, w / det, 1.0);
    }
    return vec4<f32>(0.0);
}

fn bvh_traverse(org: vec3<f32>, dir: vec3<f32>, t_min: f32, t_max_in: f32, any_hit: bool) -> Hit {
    var best = Hit(min(t_max_in, bvh_T_LIMIT), bvh_MISS, 0.0, 0.0);

    // Ray set-up (PreparedRay::new).
    let ad = abs(dir);
    var kz = 2u;
    if (ad.x >= ad.y && ad.x >= ad.z) {
        kz = 0u;
    } else if (ad.y >= ad.z) {
        kz = 1u;
    }
    let dz = bvh_pick(dir, kz);
    if (!(abs(dz) > 0.0) || !(t_min <= best.t)) {
        return best;
    }
    var kx = select(kz + 1u, 0u, kz == 2u);
    var ky = select(kx + 1u, 0u, kx == 2u);
    if (dz < 0.0) {
        let tmp = kx;
        kx = ky;
        ky = tmp;
    }
    let zero = ad < vec3<f32>(bvh_TINY_DIR);
    var delta = vec3<f32>(0.0);
    if (any(zero)) {
        // The zero-axis margin needs the scene's scale: the largest coordinate in the root's
        // child boxes. Rays without a zero component skip this load.
        let root = bvh_nodes[0];
        let m0 = max(max(abs(root.lmin_xy), abs(root.lmin_z_lmax_x)),
                     max(abs(root.lmax_yz), abs(root.rmin_xy)));
        let m1 = max(abs(root.rmin_z_rmax_x), abs(root.rmax_yz));
        let m = max(m0, m1);
        delta = (abs(org) + max(m.x, m.y)) * bvh_ZERO_AXIS_MARGIN;
    }
    var r: bvh_Ray;
    r.org = org;
    r.inv = select(1.0 / dir, vec3<f32>(bvh_BIG_INV), zero);
    r.org_lo = select(org, org + delta, zero);
    r.org_hi = select(org, org - delta, zero);
    r.shear = vec3<f32>(bvh_pick(dir, kx) / dz, bvh_pick(dir, ky) / dz, 1.0 / dz);
    r.kx = kx;
    r.ky = ky;
    r.kz = kz;
    r.t_min = t_min;

    var stack: array<u32, bvh_STACK_SIZE>;
    var sp = 0u;
    var node = 0u;
    loop {
        let nd = bvh_nodes[node];
        let sl = bvh_slab(r, vec3<f32>(nd.lmin_xy, nd.lmin_z_lmax_x.x),
                          vec3<f32>(nd.lmin_z_lmax_x.y, nd.lmax_yz), best.t);
        let sr = bvh_slab(r, vec3<f32>(nd.rmin_xy, nd.rmin_z_rmax_x.x),
                          vec3<f32>(nd.rmin_z_rmax_x.y, nd.rmax_yz), best.t);
        let n_left = nd.refs.x;
        let n_right = nd.refs.y;
        let hit_l = sl.x <= sl.y;
        let hit_r = sr.x <= sr.y;
        let leaf_l = (n_left & bvh_LEAF_BIT) != 0u;
        let leaf_r = (n_right & bvh_LEAF_BIT) != 0u;

        // Both leaf children in one loop: first the left's triangles, then the right's.
        let count_l = select(0u, (n_left >> 27u) & 15u, hit_l && leaf_l);
        let count_r = select(0u, (n_right >> 27u) & 15u, hit_r && leaf_r);
        let first_l = n_left & 0x07ffffffu;
        let first_r = n_right & 0x07ffffffu;
        for (var k = 0u; k < count_l + count_r; k++) {
            let i = select(first_l + k, first_r + k - count_l, k >= count_l);
            let tri = bvh_tris[i];
            let h = bvh_triangle(r, tri, best.t);
            if (h.w != 0.0 && (h.x < best.t || bitcast<u32>(tri.p2_z_index.y) < best.tri)
#ifdef ALPHA
                && (h.x > bvh_skip_t || (h.x == bvh_skip_t && bitcast<u32>(tri.p2_z_index.y) > bvh_skip_tri))
#endif
                ) {
                best = Hit(h.x, bitcast<u32>(tri.p2_z_index.y), h.y, h.z);
                if (any_hit) {
                    return best;
                }
            }
        }

        let limit = best.t * bvh_FAR_SCALE;
        let go_l = hit_l && !leaf_l && sl.x <= limit;
        let go_r = hit_r && !leaf_r && sr.x <= limit;
        if (go_l && go_r) {
            let left_first = sl.x <= sr.x;
            stack[sp] = select(n_left, n_right, left_first);
            sp++;
            node = select(n_right, n_left, left_first);
        } else if (go_l) {
            node = n_left;
        } else if (go_r) {
            node = n_right;
        } else {
            if (sp == 0u) {
                break;
            }
            sp--;
            node = stack[sp];
        }
    }
    return best;
}

// Nearest hit with t in (0, t_max].
fn trace_closest(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> Hit {
#ifdef ALPHA
    return bvh_alpha_trace(origin, dir, t_max);
#else
    return bvh_traverse(origin, dir, 0.0, t_max, false);
#endif
}

// Whether anything is hit with t in (0, t_max].
fn trace_any(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> bool {
#ifdef ALPHA
    return bvh_alpha_trace(origin, dir, t_max).tri != bvh_MISS;
#else
    return bvh_traverse(origin, dir, 0.0, t_max, true).tri != bvh_MISS;
#endif
}

#ifdef ALPHA
// The nearest hit that counts (shaders/render/alpha.wgsl): hits in closest-hit order until one
// does; after ALPHA_MAX_LAYERS cut-out layers the last is taken as opaque.
fn bvh_alpha_trace(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> Hit {
    bvh_skip_t = -1.0;
    bvh_skip_tri = 0u;
    var t_min = 0.0;
    var h = Hit(t_max, bvh_MISS, 0.0, 0.0);
    for (var k = 0u; k < ALPHA_MAX_LAYERS; k++) {
        h = bvh_traverse(origin, dir, t_min, t_max, false);
        if h.tri == bvh_MISS || alpha_hit_counts(h.tri, h.u, h.v, origin, dir) {
            return h;
        }
        bvh_skip_t = h.t;
        bvh_skip_tri = h.tri;
        t_min = h.t;
    }
    return h;
}
#endif
