// ---------------------------------------------------------------------------------------------
// Brute-force traversal for small scenes: every triangle is tested, from a uniform buffer.
//
// On llvmpipe a storage-buffer load is a per-lane gather, while a uniform-buffer load at an index
// that is the same in every lane is one scalar load: with the loop index uniform, testing all of
// a small scene's triangles beats walking a BVH whose nodes diverge across lanes. The host picks
// this implementation of pathlab::trace instead of traverse.wgsl when the scene has at most
// `BRUTE_FORCE_MAX_TRIANGLES` triangles, and sets the shader def BRUTE_TRIS to their number.
//
// Möller–Trumbore on precomputed edges, with the barycentric bounds widened by 1e-6 so that no
// ray slips between two triangles that share an edge (a double hit there is harmless: the nearest
// is kept, ties to the lower index, as in the BVH traversal).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::trace

#ifdef ALPHA
#import pathlab::render::alpha::{alpha_hit_counts, ALPHA_MAX_LAYERS}

// With MASK or BLEND materials, hits up to (brute_skip_t, brute_skip_tri) in the closest-hit
// order are passed over (see trace_closest); the alpha test stays out of the loop.
var<private> brute_skip_t: f32 = -1.0;
var<private> brute_skip_tri: u32 = 0u;
#endif

const BRUTE_TRIS: u32 = #{BRUTE_TRIS}u;
// Three vec4 per triangle, and at least one triangle's worth (a binding may not be empty).
const BRUTE_VEC4S: u32 = 3u * max(BRUTE_TRIS, 1u);

// Per triangle: (p0, index as bits), (p1 − p0, 0), (p2 − p0, 0).
@group(0) @binding(0) var<uniform> brute_tris: array<vec4<f32>, BRUTE_VEC4S>;

struct Hit { t: f32, tri: u32, u: f32, v: f32 }

fn brute_trace(org: vec3<f32>, dir: vec3<f32>, t_max: f32, any_hit: bool) -> Hit {
    var best = Hit(t_max, 0xffffffffu, 0.0, 0.0);
    for (var i = 0u; i < BRUTE_TRIS; i++) {
        let a = brute_tris[3u * i];
        let e1 = brute_tris[3u * i + 1u].xyz;
        let e2 = brute_tris[3u * i + 2u].xyz;
        let pv = cross(dir, e2);
        let det = dot(e1, pv);
        let inv = 1.0 / det;
        let tv = org - a.xyz;
        let u = dot(tv, pv) * inv;
        let q = cross(tv, e1);
        let v = dot(dir, q) * inv;
        let t = dot(e2, q) * inv;
        let tri = bitcast<u32>(a.w);
        if u >= -1e-6 && v >= -1e-6 && u + v <= 1.000001 && t > 0.0 && t <= best.t
            && (t < best.t || tri < best.tri) && det != 0.0
#ifdef ALPHA
            && (t > brute_skip_t || (t == brute_skip_t && tri > brute_skip_tri))
#endif
            {
            best = Hit(t, tri, clamp(u, 0.0, 1.0), clamp(v, 0.0, 1.0));
            if any_hit {
                return best;
            }
        }
    }
    return best;
}

fn trace_closest(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> Hit {
#ifdef ALPHA
    return brute_alpha_trace(origin, dir, t_max);
#else
    return brute_trace(origin, dir, t_max, false);
#endif
}

fn trace_any(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> bool {
#ifdef ALPHA
    return brute_alpha_trace(origin, dir, t_max).tri != 0xffffffffu;
#else
    return brute_trace(origin, dir, t_max, true).tri != 0xffffffffu;
#endif
}

#ifdef ALPHA
// The nearest hit that counts (shaders/render/alpha.wgsl): hits in closest-hit order until one
// does; after ALPHA_MAX_LAYERS cut-out layers the last is taken as opaque.
fn brute_alpha_trace(origin: vec3<f32>, dir: vec3<f32>, t_max: f32) -> Hit {
    brute_skip_t = -1.0;
    brute_skip_tri = 0u;
    var h = Hit(t_max, 0xffffffffu, 0.0, 0.0);
    for (var k = 0u; k < ALPHA_MAX_LAYERS; k++) {
        h = brute_trace(origin, dir, t_max, false);
        if h.tri == 0xffffffffu || alpha_hit_counts(h.tri, h.u, h.v, origin, dir) {
            return h;
        }
        brute_skip_t = h.t;
        brute_skip_tri = h.tri;
    }
    return h;
}
#endif
