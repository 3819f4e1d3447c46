// BVH traversal: closest and any hit against the scene's triangles.
//
// A fragment for concatenation into kernels. It owns bindings 0 and 1 of group 0 and the
// identifiers `Hit`, `trace_closest`, `trace_any`; everything else is prefixed `bvh_`.
// It mirrors src/bvh/intersect.rs and Bvh::traverse operation for operation, so that the GPU
// and the CPU reference agree (layout: src/bvh/mod.rs).

struct bvh_Node {
    lmin_x: f32, lmin_y: f32, lmin_z: f32,
    lmax_x: f32, lmax_y: f32, lmax_z: f32,
    rmin_x: f32, rmin_y: f32, rmin_z: f32,
    rmax_x: f32, rmax_y: f32, rmax_z: f32,
    left: u32,
    right: u32,
}

struct bvh_Tri {
    p0x: f32, p0y: f32, p0z: f32,
    p1x: f32, p1y: f32, p1z: f32,
    p2x: f32, p2y: f32, p2z: f32,
    index: u32,
}

@group(0) @binding(0) var<storage, read> bvh_nodes: array<bvh_Node>;
@group(0) @binding(1) var<storage, read> bvh_tris: array<bvh_Tri>;

// tri = 0xffffffffu on a miss; tri is the triangle's index in the scene's arrays.
// u, v: barycentric weights of p1 and p2.
struct Hit { t: f32, tri: u32, u: f32, v: f32 }

const bvh_STACK_SIZE: u32 = 48u;           // = MAX_DEPTH in src/bvh/mod.rs
const bvh_LEAF_BIT: u32 = 0x80000000u;
const bvh_FAR_SCALE: f32 = 1.0000004;      // 1 + 2 gamma(3), Ize 2013
const bvh_TINY_DIR: f32 = 1e-30;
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

// Woop, Benthin, Wald 2013 watertight test, both faces. Returns (t, u, v, 1) on a hit with t in
// [t_min, t_max] and t > 0, else w = 0.
fn bvh_triangle(r: bvh_Ray, tri: bvh_Tri, t_max: f32) -> vec4<f32> {
    let a = vec3<f32>(tri.p0x, tri.p0y, tri.p0z) - r.org;
    let b = vec3<f32>(tri.p1x, tri.p1y, tri.p1z) - r.org;
    let c = vec3<f32>(tri.p2x, tri.p2y, tri.p2z) - r.org;
    let akz = bvh_pick(a, r.kz);
    let bkz = bvh_pick(b, r.kz);
    let ckz = bvh_pick(c, r.kz);
    let ax = bvh_pick(a, r.kx) - r.shear.x * akz;
    let ay = bvh_pick(a, r.ky) - r.shear.y * akz;
    let bx = bvh_pick(b, r.kx) - r.shear.x * bkz;
    let by = bvh_pick(b, r.ky) - r.shear.y * bkz;
    let cx = bvh_pick(c, r.kx) - r.shear.x * ckz;
    let cy = bvh_pick(c, r.ky) - r.shear.y * ckz;
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let det = u + v + w;
    let mixed = (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0);
    if (mixed || det == 0.0) {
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
    let delta = (abs(org) + 1.0) * (1.0 / 1048576.0);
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
        let n = bvh_nodes[node];
        let sl = bvh_slab(r, vec3<f32>(n.lmin_x, n.lmin_y, n.lmin_z),
                          vec3<f32>(n.lmax_x, n.lmax_y, n.lmax_z), best.t);
        let sr = bvh_slab(r, vec3<f32>(n.rmin_x, n.rmin_y, n.rmin_z),
                          vec3<f32>(n.rmax_x, n.rmax_y, n.rmax_z), best.t);
        let hit_l = sl.x <= sl.y;
        let hit_r = sr.x <= sr.y;
        let leaf_l = (n.left & bvh_LEAF_BIT) != 0u;
        let leaf_r = (n.right & bvh_LEAF_BIT) != 0u;

        // Both leaf children in one loop: first the left's triangles, then the right's.
        let count_l = select(0u, (n.left >> 27u) & 15u, hit_l && leaf_l);
        let count_r = select(0u, (n.right >> 27u) & 15u, hit_r && leaf_r);
        let first_l = n.left & 0x07ffffffu;
        let first_r = n.right & 0x07ffffffu;
        for (var k = 0u; k < count_l + count_r; k++) {
            let i = select(first_l + k, first_r + k - count_l, k >= count_l);
            let tri = bvh_tris[i];
            let h = bvh_triangle(r, tri, best.t);
            if (h.w != 0.0 && (h.x < best.t || tri.index < best.tri)) {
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
            stack[sp] = select(n.left, n.right, left_first);
            sp++;
            node = select(n.right, n.left, left_first);
        } else if (go_l) {
            node = n.left;
        } else if (go_r) {
            node = n.right;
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
    return bvh_traverse(origin, dir, 0.0, t_max, false);
}

// Whether anything is hit with t in (0, t_max].
fn trace_any(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> bool {
    return bvh_traverse(origin, dir, 0.0, t_max, true).tri != bvh_MISS;
}
