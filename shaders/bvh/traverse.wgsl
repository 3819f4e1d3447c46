// BVH traversal: closest and any hit against the scene's triangles.
//
// One of the two implementations of the ray-casting interface pathlab::trace (the other is
// brute_force.wgsl): `Hit`, `trace_closest`, `trace_any`, and `hit_shade` (the hit triangle's
// shading record). It owns bindings 0, 1 and 10 of group 0.
// It mirrors src/bvh/intersect.rs and Bvh::traverse operation for operation, so that the GPU
// and the CPU reference agree (layout: src/bvh/mod.rs).
#define_import_path pathlab::trace

#import pathlab::render::scene::{ShadeTri, shade_tris}

#ifdef ALPHA
#import pathlab::render::alpha::{alpha_hit_counts, ALPHA_MAX_LAYERS}

// With MASK or BLEND materials, hits up to (bvh_skip_t, bvh_skip_tri) in the closest-hit order
// (t, then the lower index) are passed over, so that trace_closest can walk a ray's hits in that
// order until one counts; the alpha test itself stays out of the traversal loop.
var<private> bvh_skip_t: f32 = -1.0;
var<private> bvh_skip_tri: u32 = 0u;
#endif

// The records (src/bvh/mod.rs): a node is 64 bytes, the left box's min and max, the right's,
// the two child references and 8 bytes of padding; a triangle is 32 bytes in bvh_tris (p0, p1,
// p2.xy) and 8 in bvh_tri_tails (p2.z, then its index in the scene's arrays as bits). On
// llvmpipe every storage-buffer load is an emulated per-lane gather whose cost goes with the
// number of loads more than their width, so the records are fetched in as few loads as the
// device allows: with 64-bit integers (shader def BVH_INT64, where the device has
// SHADER_INT64) a node is two vec4<u64> loads and a triangle two loads, otherwise four and
// three vec4/vec2 loads (README "Where the time goes": on the dense benchmark scene the earlier
// layout of seven and five vec2 loads ran at 0.73x the samples per second of the 64-bit loads,
// the 32-bit ones at 0.89x). The bytes are the same either way.
#ifdef BVH_INT64
struct bvh_Node {
    a: vec4<u64>,
    b: vec4<u64>,
}
struct bvh_Tri {
    a: vec4<u64>,
}
@group(0) @binding(0) var<storage, read> bvh_nodes: array<bvh_Node>;
@group(0) @binding(1) var<storage, read> bvh_tris: array<bvh_Tri>;
@group(0) @binding(10) var<storage, read> bvh_tri_tails: array<u64>;

// The f32 in the low and the high half of a 64-bit word (little-endian records).
fn bvh_lo(x: u64) -> f32 {
    return bitcast<f32>(u32(x & 0xfffffffflu));
}
fn bvh_hi(x: u64) -> f32 {
    return bitcast<f32>(u32(x >> 32u));
}

fn bvh_node(i: u32) -> bvh_Unpacked {
    let a = bvh_nodes[i].a;
    let b = bvh_nodes[i].b;
    return bvh_Unpacked(
        vec3<f32>(bvh_lo(a.x), bvh_hi(a.x), bvh_lo(a.y)),
        vec3<f32>(bvh_hi(a.y), bvh_lo(a.z), bvh_hi(a.z)),
        vec3<f32>(bvh_lo(a.w), bvh_hi(a.w), bvh_lo(b.x)),
        vec3<f32>(bvh_hi(b.x), bvh_lo(b.y), bvh_hi(b.y)),
        u32(b.z & 0xfffffffflu),
        u32(b.z >> 32u));
}

fn bvh_triangle_at(i: u32) -> bvh_Triangle {
    let a = bvh_tris[i].a;
    let t = bvh_tri_tails[i];
    return bvh_Triangle(
        vec3<f32>(bvh_lo(a.x), bvh_hi(a.x), bvh_lo(a.y)),
        vec3<f32>(bvh_hi(a.y), bvh_lo(a.z), bvh_hi(a.z)),
        vec3<f32>(bvh_lo(a.w), bvh_hi(a.w), bvh_lo(t)),
        u32(t >> 32u));
}
#else
struct bvh_Node {
    a: vec4<f32>,
    b: vec4<f32>,
    c: vec4<f32>,
    refs: vec2<u32>,
}
struct bvh_Tri {
    a: vec4<f32>,
    b: vec4<f32>,
}
@group(0) @binding(0) var<storage, read> bvh_nodes: array<bvh_Node>;
@group(0) @binding(1) var<storage, read> bvh_tris: array<bvh_Tri>;
@group(0) @binding(10) var<storage, read> bvh_tri_tails: array<vec2<u32>>;

fn bvh_node(i: u32) -> bvh_Unpacked {
    let nd = bvh_nodes[i];
    return bvh_Unpacked(nd.a.xyz, vec3<f32>(nd.a.w, nd.b.xy), vec3<f32>(nd.b.zw, nd.c.x),
                        nd.c.yzw, nd.refs.x, nd.refs.y);
}

fn bvh_triangle_at(i: u32) -> bvh_Triangle {
    let tri = bvh_tris[i];
    let t = bvh_tri_tails[i];
    return bvh_Triangle(tri.a.xyz, vec3<f32>(tri.a.w, tri.b.xy),
                        vec3<f32>(tri.b.zw, bitcast<f32>(t.x)), t.y);
}
#endif

// A node as traversal reads it: the children's boxes and references.
struct bvh_Unpacked {
    lmin: vec3<f32>,
    lmax: vec3<f32>,
    rmin: vec3<f32>,
    rmax: vec3<f32>,
    left: u32,
    right: u32,
}

// A triangle's vertices p0, p1, p2 and its index in the scene's arrays.
struct bvh_Triangle {
    pa: vec3<f32>,
    pb: vec3<f32>,
    pc: vec3<f32>,
    index: u32,
}

// tri = 0xffffffffu on a miss; tri is the triangle's index in the scene's arrays.
// u, v: barycentric weights of p1 and p2.
struct Hit { t: f32, tri: u32, u: f32, v: f32 }

// The shading record of the hit triangle (hit.tri is not MISS).
fn hit_shade(hit: Hit) -> ShadeTri {
    return shade_tris[hit.tri];
}

const bvh_STACK_SIZE: u32 = #{BVH_MAX_DEPTH}u;  // bvh::MAX_DEPTH (a shared def)
// The stack's registers in bvh_traverse (s0 ... s31) are written out for this depth.
const_assert bvh_STACK_SIZE == 32u;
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
fn bvh_triangle(r: bvh_Ray, tri: bvh_Triangle, t_max: f32) -> vec4<f32> {
    let a = tri.pa - r.org;
    let b = tri.pb - r.org;
    let c = tri.pc - r.org;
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
        let root = bvh_node(0u);
        let m = max(max(abs(root.lmin), abs(root.lmax)), max(abs(root.rmin), abs(root.rmax)));
        delta = (abs(org) + max(max(m.x, m.y), m.z)) * bvh_ZERO_AXIS_MARGIN;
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

    // The traversal stack, in registers: s0 is its top, sp its depth. On llvmpipe an array
    // indexed by a per-lane depth is an emulated scatter at every push and a gather at every pop
    // (and both run in every iteration, since a branch that no lane takes is still executed
    // there), where shifting 32 registers is a select each: 1.13x the samples per second on the
    // dense benchmark scene (README "Every branch runs"). bvh::MAX_DEPTH bounds the depth.
    var s0 = 0u; var s1 = 0u; var s2 = 0u; var s3 = 0u; var s4 = 0u; var s5 = 0u; var s6 = 0u; var s7 = 0u;
    var s8 = 0u; var s9 = 0u; var s10 = 0u; var s11 = 0u; var s12 = 0u; var s13 = 0u; var s14 = 0u; var s15 = 0u;
    var s16 = 0u; var s17 = 0u; var s18 = 0u; var s19 = 0u; var s20 = 0u; var s21 = 0u; var s22 = 0u; var s23 = 0u;
    var s24 = 0u; var s25 = 0u; var s26 = 0u; var s27 = 0u; var s28 = 0u; var s29 = 0u; var s30 = 0u; var s31 = 0u;
    var sp = 0u;
    var node = 0u;
    loop {
        let nd = bvh_node(node);
        let sl = bvh_slab(r, nd.lmin, nd.lmax, best.t);
        let sr = bvh_slab(r, nd.rmin, nd.rmax, best.t);
        let n_left = nd.left;
        let n_right = nd.right;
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
            let tri = bvh_triangle_at(i);
            let h = bvh_triangle(r, tri, best.t);
            if (h.w != 0.0 && (h.x < best.t || tri.index < best.tri)
#ifdef ALPHA
                && (h.x > bvh_skip_t || (h.x == bvh_skip_t && tri.index > bvh_skip_tri))
#endif
                ) {
                best = Hit(h.x, tri.index, h.y, h.z);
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
            s31 = s30; s30 = s29; s29 = s28; s28 = s27; s27 = s26; s26 = s25; s25 = s24; s24 = s23;
            s23 = s22; s22 = s21; s21 = s20; s20 = s19; s19 = s18; s18 = s17; s17 = s16; s16 = s15;
            s15 = s14; s14 = s13; s13 = s12; s12 = s11; s11 = s10; s10 = s9; s9 = s8; s8 = s7;
            s7 = s6; s6 = s5; s5 = s4; s4 = s3; s3 = s2; s2 = s1; s1 = s0;
            s0 = select(n_left, n_right, left_first);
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
            node = s0;
            s0 = s1; s1 = s2; s2 = s3; s3 = s4; s4 = s5; s5 = s6; s6 = s7; s7 = s8;
            s8 = s9; s9 = s10; s10 = s11; s11 = s12; s12 = s13; s13 = s14; s14 = s15; s15 = s16;
            s16 = s17; s17 = s18; s18 = s19; s19 = s20; s20 = s21; s21 = s22; s22 = s23; s23 = s24;
            s24 = s25; s25 = s26; s26 = s27; s27 = s28; s28 = s29; s29 = s30; s30 = s31;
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
