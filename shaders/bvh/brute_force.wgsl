// ---------------------------------------------------------------------------------------------
// Brute-force traversal for small scenes: every triangle is tested, from a uniform buffer.
//
// On llvmpipe a storage-buffer load is a per-lane gather, and so is a uniform-buffer load indexed
// by a loop counter (llvmpipe 22.3 treats the counter as per lane: docs/performance/
// lavapipe-profile.md); a uniform-buffer load at a constant offset is one scalar load. So scenes
// of at most 64 triangles are tested in straight-line code at constant offsets, larger small
// scenes in a loop; either beats walking a BVH whose nodes diverge across lanes. The host picks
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
// Scenes of at most 64 triangles get the unrolled tests of brute_trace, larger ones its loop.
// Three vec4 per triangle, and at least one triangle's worth (a binding may not be empty).
const BRUTE_VEC4S: u32 = 3u * max(BRUTE_TRIS, 1u);

// Per triangle: (p0, index as bits), (p1 − p0, 0), (p2 − p0, 0).
@group(0) @binding(0) var<uniform> brute_tris: array<vec4<f32>, BRUTE_VEC4S>;

struct Hit { t: f32, tri: u32, u: f32, v: f32 }

// Triangle k against the ray, keeping the nearest hit in `best`.
fn brute_test(k: u32, org: vec3<f32>, dir: vec3<f32>, best: ptr<function, Hit>) {
    let a = brute_tris[3u * k];
    let e1 = brute_tris[3u * k + 1u].xyz;
    let e2 = brute_tris[3u * k + 2u].xyz;
    let pv = cross(dir, e2);
    let det = dot(e1, pv);
    let inv = 1.0 / det;
    let tv = org - a.xyz;
    let u = dot(tv, pv) * inv;
    let q = cross(tv, e1);
    let v = dot(dir, q) * inv;
    let t = dot(e2, q) * inv;
    let tri = bitcast<u32>(a.w);
    if u >= -1e-6 && v >= -1e-6 && u + v <= 1.000001 && t > 0.0 && t <= (*best).t
        && (t < (*best).t || tri < (*best).tri) && det != 0.0
#ifdef ALPHA
        && (t > brute_skip_t || (t == brute_skip_t && tri > brute_skip_tri))
#endif
        {
        *best = Hit(t, tri, clamp(u, 0.0, 1.0), clamp(v, 0.0, 1.0));
    }
}

fn brute_trace(org: vec3<f32>, dir: vec3<f32>, t_max: f32, any_hit: bool) -> Hit {
    var best = Hit(t_max, 0xffffffffu, 0.0, 0.0);
#if BRUTE_TRIS <= 64
    // Straight-line tests at constant indices (scenes of at most 64 triangles): on llvmpipe a
    // uniform-buffer load at a constant offset is one scalar load, while one indexed by a loop
    // counter is an emulated 8-lane gather (the counter is per lane to it); 1.24× the samples
    // per second on the Cornell box, side by side (README, "Where the time goes"). Any-hit queries
    // stop at the first hit, checked after every eight triangles.
#if BRUTE_TRIS > 0
    brute_test(0u, org, dir, &best);
#endif
#if BRUTE_TRIS > 1
    brute_test(1u, org, dir, &best);
#endif
#if BRUTE_TRIS > 2
    brute_test(2u, org, dir, &best);
#endif
#if BRUTE_TRIS > 3
    brute_test(3u, org, dir, &best);
#endif
#if BRUTE_TRIS > 4
    brute_test(4u, org, dir, &best);
#endif
#if BRUTE_TRIS > 5
    brute_test(5u, org, dir, &best);
#endif
#if BRUTE_TRIS > 6
    brute_test(6u, org, dir, &best);
#endif
#if BRUTE_TRIS > 7
    brute_test(7u, org, dir, &best);
#endif
#if BRUTE_TRIS > 8
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 8
    brute_test(8u, org, dir, &best);
#endif
#if BRUTE_TRIS > 9
    brute_test(9u, org, dir, &best);
#endif
#if BRUTE_TRIS > 10
    brute_test(10u, org, dir, &best);
#endif
#if BRUTE_TRIS > 11
    brute_test(11u, org, dir, &best);
#endif
#if BRUTE_TRIS > 12
    brute_test(12u, org, dir, &best);
#endif
#if BRUTE_TRIS > 13
    brute_test(13u, org, dir, &best);
#endif
#if BRUTE_TRIS > 14
    brute_test(14u, org, dir, &best);
#endif
#if BRUTE_TRIS > 15
    brute_test(15u, org, dir, &best);
#endif
#if BRUTE_TRIS > 16
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 16
    brute_test(16u, org, dir, &best);
#endif
#if BRUTE_TRIS > 17
    brute_test(17u, org, dir, &best);
#endif
#if BRUTE_TRIS > 18
    brute_test(18u, org, dir, &best);
#endif
#if BRUTE_TRIS > 19
    brute_test(19u, org, dir, &best);
#endif
#if BRUTE_TRIS > 20
    brute_test(20u, org, dir, &best);
#endif
#if BRUTE_TRIS > 21
    brute_test(21u, org, dir, &best);
#endif
#if BRUTE_TRIS > 22
    brute_test(22u, org, dir, &best);
#endif
#if BRUTE_TRIS > 23
    brute_test(23u, org, dir, &best);
#endif
#if BRUTE_TRIS > 24
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 24
    brute_test(24u, org, dir, &best);
#endif
#if BRUTE_TRIS > 25
    brute_test(25u, org, dir, &best);
#endif
#if BRUTE_TRIS > 26
    brute_test(26u, org, dir, &best);
#endif
#if BRUTE_TRIS > 27
    brute_test(27u, org, dir, &best);
#endif
#if BRUTE_TRIS > 28
    brute_test(28u, org, dir, &best);
#endif
#if BRUTE_TRIS > 29
    brute_test(29u, org, dir, &best);
#endif
#if BRUTE_TRIS > 30
    brute_test(30u, org, dir, &best);
#endif
#if BRUTE_TRIS > 31
    brute_test(31u, org, dir, &best);
#endif
#if BRUTE_TRIS > 32
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 32
    brute_test(32u, org, dir, &best);
#endif
#if BRUTE_TRIS > 33
    brute_test(33u, org, dir, &best);
#endif
#if BRUTE_TRIS > 34
    brute_test(34u, org, dir, &best);
#endif
#if BRUTE_TRIS > 35
    brute_test(35u, org, dir, &best);
#endif
#if BRUTE_TRIS > 36
    brute_test(36u, org, dir, &best);
#endif
#if BRUTE_TRIS > 37
    brute_test(37u, org, dir, &best);
#endif
#if BRUTE_TRIS > 38
    brute_test(38u, org, dir, &best);
#endif
#if BRUTE_TRIS > 39
    brute_test(39u, org, dir, &best);
#endif
#if BRUTE_TRIS > 40
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 40
    brute_test(40u, org, dir, &best);
#endif
#if BRUTE_TRIS > 41
    brute_test(41u, org, dir, &best);
#endif
#if BRUTE_TRIS > 42
    brute_test(42u, org, dir, &best);
#endif
#if BRUTE_TRIS > 43
    brute_test(43u, org, dir, &best);
#endif
#if BRUTE_TRIS > 44
    brute_test(44u, org, dir, &best);
#endif
#if BRUTE_TRIS > 45
    brute_test(45u, org, dir, &best);
#endif
#if BRUTE_TRIS > 46
    brute_test(46u, org, dir, &best);
#endif
#if BRUTE_TRIS > 47
    brute_test(47u, org, dir, &best);
#endif
#if BRUTE_TRIS > 48
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 48
    brute_test(48u, org, dir, &best);
#endif
#if BRUTE_TRIS > 49
    brute_test(49u, org, dir, &best);
#endif
#if BRUTE_TRIS > 50
    brute_test(50u, org, dir, &best);
#endif
#if BRUTE_TRIS > 51
    brute_test(51u, org, dir, &best);
#endif
#if BRUTE_TRIS > 52
    brute_test(52u, org, dir, &best);
#endif
#if BRUTE_TRIS > 53
    brute_test(53u, org, dir, &best);
#endif
#if BRUTE_TRIS > 54
    brute_test(54u, org, dir, &best);
#endif
#if BRUTE_TRIS > 55
    brute_test(55u, org, dir, &best);
#endif
#if BRUTE_TRIS > 56
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 56
    brute_test(56u, org, dir, &best);
#endif
#if BRUTE_TRIS > 57
    brute_test(57u, org, dir, &best);
#endif
#if BRUTE_TRIS > 58
    brute_test(58u, org, dir, &best);
#endif
#if BRUTE_TRIS > 59
    brute_test(59u, org, dir, &best);
#endif
#if BRUTE_TRIS > 60
    brute_test(60u, org, dir, &best);
#endif
#if BRUTE_TRIS > 61
    brute_test(61u, org, dir, &best);
#endif
#if BRUTE_TRIS > 62
    brute_test(62u, org, dir, &best);
#endif
#if BRUTE_TRIS > 63
    brute_test(63u, org, dir, &best);
#endif
#else
    for (var i = 0u; i < BRUTE_TRIS; i++) {
        brute_test(i, org, dir, &best);
        if any_hit && best.tri != 0xffffffffu {
            return best;
        }
    }
#endif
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
