// BVH traversal: closest and any hit against the scene's triangles.
//
// One of the two implementations of the ray-casting interface pathlab::trace (the other is
// brute_force.wgsl): `Hit`, `trace_closest`, `trace_any`, and `hit_shade` (the hit triangle's
// shading record). It owns bindings 0, 1 and 10 of group 0.
// It mirrors src/bvh/intersect.rs and Bvh::traverse operation for operation, so that the GPU
// and the CPU reference agree (layout: src/bvh/mod.rs and src/bvh/wide.rs). Where the host
// hoists a scene's largest triangles out of the tree (shader def HOISTED, src/bvh/hoist.rs),
// trace_closest and trace_any test them first, in straight-line code.
#define_import_path pathlab::trace

#import pathlab::render::scene::{ShadeTri, shade_tri}
#ifdef BVH_INT64
#import pathlab::render::scene::{word_lo, word_hi, word_lo_f32, word_hi_f32}
#endif

#ifdef ALPHA
#import pathlab::render::alpha::{alpha_hit_counts, ALPHA_MAX_LAYERS}

// With MASK or BLEND materials, hits up to (bvh_skip_t, bvh_skip_tri) in the closest-hit order
// (t, then the lower index) are passed over, so that trace_closest can walk a ray's hits in that
// order until one counts; the alpha test itself stays out of the traversal loop.
var<private> bvh_skip_t: f32 = -1.0;
var<private> bvh_skip_tri: u32 = 0u;
#endif

// The records (src/bvh/mod.rs, src/bvh/wide.rs): a node is 64 bytes, the 4-wide node of
// WideNode: its grid origin, the biased exponents of its grid steps, four child references,
// the children's box corners as bytes per axis (qlo, qhi) and 8 bytes of padding; a triangle
// is 32 bytes in bvh_tris (p0, p1, p2.xy) and 8 in bvh_tri_tails (p2.z, then its index in the
// scene's arrays as bits). On llvmpipe every storage-buffer load is an emulated per-lane
// gather whose cost goes with the number of components loaded more than their width, so the
// records are fetched in as few loads as the device allows: with 64-bit integers (shader def
// BVH_INT64, where the device has SHADER_INT64) a node is three loads of seven 64-bit
// components (the padding is not read) and a triangle two loads, otherwise four and three
// vec4/vec2 loads (README "Where the time goes"). The bytes are the same either way.
#ifdef BVH_INT64
struct bvh_Node {
    a: vec4<u64>,
    b: vec2<u64>,
    c: u64,
    pad: u64,
}
struct bvh_Tri {
    a: vec4<u64>,
}
@group(0) @binding(0) var<storage, read> bvh_nodes: array<bvh_Node>;
@group(0) @binding(1) var<storage, read> bvh_tris: array<bvh_Tri>;
@group(0) @binding(10) var<storage, read> bvh_tri_tails: array<u64>;

fn bvh_node(i: u32) -> bvh_Unpacked {
    let a = bvh_nodes[i].a;
    let b = bvh_nodes[i].b;
    let c = bvh_nodes[i].c;
    return bvh_unpack(vec3<f32>(word_lo_f32(a.x), word_hi_f32(a.x), word_lo_f32(a.y)),
                      word_hi(a.y),
                      vec4<u32>(word_lo(a.z), word_hi(a.z), word_lo(a.w), word_hi(a.w)),
                      vec3<u32>(word_lo(b.x), word_hi(b.x), word_lo(b.y)),
                      vec3<u32>(word_hi(b.y), word_lo(c), word_hi(c)));
}

// Bvh::scene_scale: the largest magnitude over the root's grid origin and last grid line.
fn bvh_root_scale() -> f32 {
    let a = bvh_nodes[0].a;
    return bvh_scale_of(vec3<f32>(word_lo_f32(a.x), word_hi_f32(a.x), word_lo_f32(a.y)),
                        word_hi(a.y));
}

fn bvh_triangle_at(i: u32) -> bvh_Triangle {
    let a = bvh_tris[i].a;
    let t = bvh_tri_tails[i];
    return bvh_Triangle(
        vec3<f32>(word_lo_f32(a.x), word_hi_f32(a.x), word_lo_f32(a.y)),
        vec3<f32>(word_hi_f32(a.y), word_lo_f32(a.z), word_hi_f32(a.z)),
        vec3<f32>(word_lo_f32(a.w), word_hi_f32(a.w), word_lo_f32(t)),
        word_hi(t));
}
#else
struct bvh_Node {
    a: vec4<u32>,
    children: vec4<u32>,
    c: vec4<u32>,
    d: vec2<u32>,
    pad: vec2<u32>,
}
struct bvh_Tri {
    a: vec4<f32>,
    b: vec4<f32>,
}
@group(0) @binding(0) var<storage, read> bvh_nodes: array<bvh_Node>;
@group(0) @binding(1) var<storage, read> bvh_tris: array<bvh_Tri>;
@group(0) @binding(10) var<storage, read> bvh_tri_tails: array<vec2<u32>>;

fn bvh_node(i: u32) -> bvh_Unpacked {
    let a = bvh_nodes[i].a;
    let children = bvh_nodes[i].children;
    let c = bvh_nodes[i].c;
    let d = bvh_nodes[i].d;
    return bvh_unpack(bitcast<vec3<f32>>(a.xyz), a.w, children, c.xyz,
                      vec3<u32>(c.w, d.x, d.y));
}

fn bvh_root_scale() -> f32 {
    let a = bvh_nodes[0].a;
    return bvh_scale_of(bitcast<vec3<f32>>(a.xyz), a.w);
}

fn bvh_triangle_at(i: u32) -> bvh_Triangle {
    let tri = bvh_tris[i];
    let t = bvh_tri_tails[i];
    return bvh_Triangle(tri.a.xyz, vec3<f32>(tri.a.w, tri.b.xy),
                        vec3<f32>(tri.b.zw, bitcast<f32>(t.x)), t.y);
}
#endif

// A node as traversal reads it: the four children's decoded boxes, one vec4 per axis and
// corner (component c is child c), and their references.
struct bvh_Unpacked {
    lo_x: vec4<f32>,
    lo_y: vec4<f32>,
    lo_z: vec4<f32>,
    hi_x: vec4<f32>,
    hi_y: vec4<f32>,
    hi_z: vec4<f32>,
    children: vec4<u32>,
}

// The grid step 2^(e - 127) of the biased exponent in byte `k` of `exps`.
fn bvh_step(exps: u32, k: u32) -> f32 {
    return bitcast<f32>(((exps >> (8u * k)) & 0xffu) << 23u);
}

fn bvh_scale_of(origin: vec3<f32>, exps: u32) -> f32 {
    let top = origin
        + vec3<f32>(bvh_step(exps, 0u), bvh_step(exps, 1u), bvh_step(exps, 2u)) * 255.0;
    let m = max(abs(origin), abs(top));
    return max(max(m.x, m.y), m.z);
}

// Bytes 0..3 of `w` as floats.
fn bvh_bytes(w: u32) -> vec4<f32> {
    return vec4<f32>((vec4<u32>(w) >> vec4<u32>(0u, 8u, 16u, 24u)) & vec4<u32>(0xffu));
}

// origin + step * q per child (WideNode::child_box): step * q is exact.
fn bvh_unpack(origin: vec3<f32>, exps: u32, children: vec4<u32>, qlo: vec3<u32>,
              qhi: vec3<u32>) -> bvh_Unpacked {
    let sx = bvh_step(exps, 0u);
    let sy = bvh_step(exps, 1u);
    let sz = bvh_step(exps, 2u);
    return bvh_Unpacked(
        origin.x + sx * bvh_bytes(qlo.x), origin.y + sy * bvh_bytes(qlo.y),
        origin.z + sz * bvh_bytes(qlo.z), origin.x + sx * bvh_bytes(qhi.x),
        origin.y + sy * bvh_bytes(qhi.y), origin.z + sz * bvh_bytes(qhi.z), children);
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

#ifdef HOISTED
// The scene's largest triangles, tested in straight-line code before the BVH, which holds the
// rest (src/bvh/hoist.rs; the host generates brute_hoisted into the scene's constants module:
// render::scene_data::hoisted_wgsl). Not with ALPHA: cut-out materials hoist nothing.
#import pathlab::trace::brute_data::brute_hoisted
#endif

#ifdef CONST_LIGHTS
#import pathlab::trace::brute_data::brute_light

// Light i's record and its triangle's shading record from the constants the host generates
// (src/render/scene_data.rs, brute_force_wgsl: seven vec4), for render::lights under the shader
// def CONST_LIGHTS.
fn brute_light_record(i: u32) -> array<vec4<f32>, 7> {
    return brute_light(i);
}
#endif

// The shading record of the hit triangle (hit.tri is not MISS).
fn hit_shade(hit: Hit) -> ShadeTri {
    return shade_tri(hit.tri);
}

const bvh_STACK_SIZE: u32 = #{BVH_MAX_DEPTH}u;  // bvh::MAX_DEPTH (a shared def)
// The stack's registers in bvh_traverse (st0 ... st7, four entries each) are written out for
// this depth.
const_assert bvh_STACK_SIZE == 32u;
const bvh_LEAF_BIT: u32 = 0x80000000u;
const bvh_FAR_SCALE: f32 = 1.0000019073486328;  // 1 + 2^-19: Ize 2013, widened (intersect.rs)
const bvh_ZERO_AXIS_MARGIN: f32 = 3.814697265625e-6;  // 2^-18
const bvh_TINY_DIR: f32 = 1e-30;
const bvh_DET_EPS: f32 = 2.384185791015625e-7;  // 2^-22
const bvh_BIG_INV: f32 = 1e38;
const bvh_T_LIMIT: f32 = 3.40282347e38;
const bvh_MISS: u32 = 0xffffffffu;
// Sort keys of the children a step enters are their near distances clamped to bvh_KEY_MAX, so
// that they sort before the others (bvh_LAST), whatever the distances (bvh::KEY_MAX).
const bvh_KEY_MAX: f32 = 1e38;
const bvh_LAST: f32 = 3.40282347e38;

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

// The robust slab test (PreparedRay::slab) for the four children of a node at once (component
// c is child c): the same operations per child, in the same order. Returns the near distances and which children the
// ray may touch.
struct bvh_Slab4 {
    near: vec4<f32>,
    hit: vec4<bool>,
}

fn bvh_slab4(r: bvh_Ray, nd: bvh_Unpacked, t_far: f32) -> bvh_Slab4 {
    let t0x = (nd.lo_x - r.org_lo.x) * r.inv.x;
    let t0y = (nd.lo_y - r.org_lo.y) * r.inv.y;
    let t0z = (nd.lo_z - r.org_lo.z) * r.inv.z;
    let t1x = (nd.hi_x - r.org_hi.x) * r.inv.x;
    let t1y = (nd.hi_y - r.org_hi.y) * r.inv.y;
    let t1z = (nd.hi_z - r.org_hi.z) * r.inv.z;
    let near = max(max(min(t0x, t1x), min(t0y, t1y)), max(min(t0z, t1z), vec4<f32>(r.t_min)));
    let far = min(min(max(t0x, t1x), max(t0y, t1y)), min(max(t0z, t1z), vec4<f32>(t_far)))
        * bvh_FAR_SCALE;
    return bvh_Slab4(near, near <= far);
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

// One comparator of the sort network: the pair (db, rb) goes before (da, ra) only when strictly
// nearer (bvh::sort4).
fn bvh_order(da: ptr<function, f32>, ra: ptr<function, u32>, db: ptr<function, f32>,
             rb: ptr<function, u32>) {
    let swap = *db < *da;
    let d = *da;
    let r = *ra;
    *da = select(d, *db, swap);
    *db = select(*db, d, swap);
    *ra = select(r, *rb, swap);
    *rb = select(*rb, r, swap);
}

// Stack register `cur` after the stack shifts by d entries (-1 to 3; the entry below the top
// moves down on a push), between its neighbours `prev` (nearer the top) and `next`.
fn bvh_shift(prev: vec4<u32>, cur: vec4<u32>, next: vec4<u32>, d: i32) -> vec4<u32> {
    var v = select(cur, vec4<u32>(cur.yzw, next.x), d == -1);
    v = select(v, vec4<u32>(prev.w, cur.xyz), d == 1);
    v = select(v, vec4<u32>(prev.zw, cur.xy), d == 2);
    return select(v, vec4<u32>(prev.yzw, cur.x), d == 3);
}

fn bvh_traverse(org: vec3<f32>, dir: vec3<f32>, t_min: f32, t_max_in: f32, any_hit: bool) -> Hit {
    return bvh_traverse_from(org, dir, t_min, Hit(min(t_max_in, bvh_T_LIMIT), bvh_MISS, 0.0, 0.0),
                             any_hit);
}

// bvh_traverse from a hit found before (or a miss at the ray's t_max): `best_in.t` limits the
// ray, and a triangle of the tree replaces `best_in` where it is nearer or, at the same t, of
// a lower index, as within the tree (the hoisted triangles' hit, shader def HOISTED).
fn bvh_traverse_from(org: vec3<f32>, dir: vec3<f32>, t_min: f32, best_in: Hit,
                     any_hit: bool) -> Hit {
    var best = best_in;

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
        // The zero-axis margin needs the scene's scale: the largest coordinate magnitude over
        // the root's grid origin and its last grid line (Bvh::scene_scale). Rays without a
        // zero component skip this load.
        delta = (abs(org) + bvh_root_scale()) * bvh_ZERO_AXIS_MARGIN;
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

    // The traversal stack, in registers: st0.x is its top, sp its depth. On llvmpipe an array
    // indexed by a per-lane depth is an emulated scatter at every push and a gather at every pop
    // (and both run in every iteration, since a branch that no lane takes is still executed
    // there), where shifting registers is a select each: 1.13x the samples per second on the
    // dense benchmark scene (README "Every branch runs"). bvh::MAX_DEPTH bounds the depth
    // (the collapse in src/bvh/wide.rs keeps every path within it).
    var st0 = vec4<u32>(0u); var st1 = vec4<u32>(0u); var st2 = vec4<u32>(0u); var st3 = vec4<u32>(0u);
    var st4 = vec4<u32>(0u); var st5 = vec4<u32>(0u); var st6 = vec4<u32>(0u); var st7 = vec4<u32>(0u);
    var sp = 0u;
    var node = 0u;
    loop {
        let nd = bvh_node(node);
        let sl = bvh_slab4(r, nd, best.t);
        let refs = nd.children;
        let leaf = (refs & vec4<u32>(bvh_LEAF_BIT)) != vec4<u32>(0u);

        // The leaf children's triangles in one loop, child 0's first.
        let counts = select(vec4<u32>(0u), (refs >> vec4<u32>(27u)) & vec4<u32>(15u),
                            sl.hit & leaf);
        let firsts = refs & vec4<u32>(0x07ffffffu);
        let end0 = counts.x;
        let end1 = end0 + counts.y;
        let end2 = end1 + counts.z;
        let end3 = end2 + counts.w;
        for (var k = 0u; k < end3; k++) {
            var i = firsts.w + (k - end2);
            i = select(i, firsts.z + (k - end1), k < end2);
            i = select(i, firsts.y + (k - end0), k < end1);
            i = select(i, firsts.x + k, k < end0);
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

        // The inner children the ray enters before its closest hit, nearest first (the
        // network of bvh::sort4; the others sort last).
        let limit = best.t * bvh_FAR_SCALE;
        let go = sl.hit & !leaf & (sl.near <= vec4<f32>(limit));
        let d = select(vec4<f32>(bvh_LAST), min(sl.near, vec4<f32>(bvh_KEY_MAX)), go);
        var d0 = d.x; var d1 = d.y; var d2 = d.z; var d3 = d.w;
        var r0 = refs.x; var r1 = refs.y; var r2 = refs.z; var r3 = refs.w;
        bvh_order(&d0, &r0, &d1, &r1);
        bvh_order(&d2, &r2, &d3, &r3);
        bvh_order(&d0, &r0, &d2, &r2);
        bvh_order(&d1, &r1, &d3, &r3);
        bvh_order(&d1, &r1, &d2, &r2);
        let n_go = dot(select(vec4<u32>(0u), vec4<u32>(1u), go), vec4<u32>(1u));

        // One update of the stack for pop and push alike: a shift by `shift` entries, -1 to pop
        // (no child entered) or the number of farther children pushed, 0 to 3, the nearest of
        // them on top. llvmpipe runs both sides of a branch anyway, and a pop and a push in the
        // two sides of an `if` cost it a merge of all 32 registers besides: this form ran at
        // 1.15x the samples per second on the dense benchmark scene (README "A wide BVH").
        if (n_go == 0u && sp == 0u) {
            break;
        }
        let pop = n_go == 0u;
        node = select(r0, st0.x, pop);
        let shift = select(i32(n_go) - 1, -1, pop);
        sp = u32(i32(sp) + shift);
        let o0 = st0; let o1 = st1; let o2 = st2; let o3 = st3;
        let o4 = st4; let o5 = st5; let o6 = st6; let o7 = st7;
        st0 = bvh_shift(vec4<u32>(0u, r3, r2, r1), o0, o1, shift);
        st0 = select(st0, vec4<u32>(r1, r2, o0.xy), shift == 2);
        st0 = select(st0, vec4<u32>(r1, r2, r3, o0.x), shift == 3);
        st1 = bvh_shift(o0, o1, o2, shift); st2 = bvh_shift(o1, o2, o3, shift);
        st3 = bvh_shift(o2, o3, o4, shift); st4 = bvh_shift(o3, o4, o5, shift);
        st5 = bvh_shift(o4, o5, o6, shift); st6 = bvh_shift(o5, o6, o7, shift);
        st7 = bvh_shift(o6, o7, vec4<u32>(0u), shift);
    }
    return best;
}

// Nearest hit with t in (0, t_max].
fn trace_closest(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> Hit {
#ifdef ALPHA
    return bvh_alpha_trace(origin, dir, t_max);
#else
#ifdef HOISTED
    let h = brute_hoisted(origin, dir, min(t_max, bvh_T_LIMIT), false);
    return bvh_traverse_from(origin, dir, 0.0, Hit(h.t, h.tri, h.u, h.v), false);
#else
    return bvh_traverse(origin, dir, 0.0, t_max, false);
#endif
#endif
}

// Whether anything is hit with t in (0, t_max].
fn trace_any(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> bool {
#ifdef ALPHA
    return bvh_alpha_trace(origin, dir, t_max).tri != bvh_MISS;
#else
#ifdef HOISTED
    // A lane the hoisted triangles block is done; the others traverse (the loop runs while any
    // lane does).
    if brute_hoisted(origin, dir, min(t_max, bvh_T_LIMIT), true).tri != bvh_MISS {
        return true;
    }
#endif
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
