// ---------------------------------------------------------------------------------------------
// Brute-force traversal for small scenes: every triangle is tested.
//
// On llvmpipe a storage-buffer load is a per-lane gather, and inside the kernel's loops so is a
// uniform-buffer load, even at a constant offset (docs/performance/lavapipe-profile.md; with the
// constants below the Cornell box runs at 3.52-3.58 against 1.55-1.63 M samples/s). So scenes
// of at most 64 triangles are tested in straight-line code on triangles compiled into the
// kernel as constants, larger small scenes in a loop over a uniform buffer; either beats
// walking a BVH whose nodes diverge across lanes. The host picks this implementation of
// pathlab::trace instead of traverse.wgsl when the scene has at most
// `BRUTE_FORCE_MAX_TRIANGLES` triangles, sets the shader def BRUTE_TRIS to their number and
// provides the module pathlab::trace::brute_data.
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

// Per triangle, in scene order (its index is its position): (p0, 0), (p1 − p0, 0),
// (p2 − p0, 0). Scenes of at most 64 triangles get the unrolled tests of brute_trace and read
// them from `brute_const`, constants the host generates for the scene (render::scene_data::
// brute_force_wgsl): the driver compiles them into the code, where a load in the kernel's loops
// is an emulated per-lane gather on llvmpipe even from a uniform buffer at a constant offset
// (README "Loads, measured again"). Larger scenes
// loop over the uniform buffer.
#import pathlab::trace::brute_data::brute_const

const BRUTE_TRIS: u32 = #{BRUTE_TRIS}u;

#if BRUTE_TRIS > 64
// Three vec4 per triangle.
@group(0) @binding(0) var<uniform> brute_tris: array<vec4<f32>, 3u * BRUTE_TRIS>;
#endif



struct Hit { t: f32, tri: u32, u: f32, v: f32 }

#if BRUTE_TRIS > 64
// Triangle k of the uniform buffer against the ray.
fn brute_test(k: u32, org: vec3<f32>, dir: vec3<f32>, best: ptr<function, Hit>) {
    brute_tested(brute_tris[3u * k], brute_tris[3u * k + 1u], brute_tris[3u * k + 2u], k, org,
                 dir, best);
}
#endif

// Triangle k, given as its three vec4s, against the ray, keeping the nearest hit in `best`.
// The straight-line tests pass brute_const's entries at literal indices, which the compiler
// takes as constants (an index it cannot see would copy the whole array into a variable at
// every call, which costs llvmpipe seconds per pipeline).
fn brute_tested(a: vec4<f32>, ea: vec4<f32>, eb: vec4<f32>, k: u32, org: vec3<f32>,
                dir: vec3<f32>, best: ptr<function, Hit>) {
    let e1 = ea.xyz;
    let e2 = eb.xyz;
    let pv = cross(dir, e2);
    let det = dot(e1, pv);
    let inv = 1.0 / det;
    let tv = org - a.xyz;
    let u = dot(tv, pv) * inv;
    let q = cross(tv, e1);
    let v = dot(dir, q) * inv;
    let t = dot(e2, q) * inv;
    let tri = k;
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
    // Straight-line tests at constant indices (scenes of at most 64 triangles), of constants:
    // see brute_const above. Any-hit queries stop at the first hit, checked after every eight
    // triangles.
#if BRUTE_TRIS > 0
    brute_tested(brute_const[0], brute_const[1], brute_const[2], 0u, org, dir, &best);
#endif
#if BRUTE_TRIS > 1
    brute_tested(brute_const[3], brute_const[4], brute_const[5], 1u, org, dir, &best);
#endif
#if BRUTE_TRIS > 2
    brute_tested(brute_const[6], brute_const[7], brute_const[8], 2u, org, dir, &best);
#endif
#if BRUTE_TRIS > 3
    brute_tested(brute_const[9], brute_const[10], brute_const[11], 3u, org, dir, &best);
#endif
#if BRUTE_TRIS > 4
    brute_tested(brute_const[12], brute_const[13], brute_const[14], 4u, org, dir, &best);
#endif
#if BRUTE_TRIS > 5
    brute_tested(brute_const[15], brute_const[16], brute_const[17], 5u, org, dir, &best);
#endif
#if BRUTE_TRIS > 6
    brute_tested(brute_const[18], brute_const[19], brute_const[20], 6u, org, dir, &best);
#endif
#if BRUTE_TRIS > 7
    brute_tested(brute_const[21], brute_const[22], brute_const[23], 7u, org, dir, &best);
#endif
#if BRUTE_TRIS > 8
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 8
    brute_tested(brute_const[24], brute_const[25], brute_const[26], 8u, org, dir, &best);
#endif
#if BRUTE_TRIS > 9
    brute_tested(brute_const[27], brute_const[28], brute_const[29], 9u, org, dir, &best);
#endif
#if BRUTE_TRIS > 10
    brute_tested(brute_const[30], brute_const[31], brute_const[32], 10u, org, dir, &best);
#endif
#if BRUTE_TRIS > 11
    brute_tested(brute_const[33], brute_const[34], brute_const[35], 11u, org, dir, &best);
#endif
#if BRUTE_TRIS > 12
    brute_tested(brute_const[36], brute_const[37], brute_const[38], 12u, org, dir, &best);
#endif
#if BRUTE_TRIS > 13
    brute_tested(brute_const[39], brute_const[40], brute_const[41], 13u, org, dir, &best);
#endif
#if BRUTE_TRIS > 14
    brute_tested(brute_const[42], brute_const[43], brute_const[44], 14u, org, dir, &best);
#endif
#if BRUTE_TRIS > 15
    brute_tested(brute_const[45], brute_const[46], brute_const[47], 15u, org, dir, &best);
#endif
#if BRUTE_TRIS > 16
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 16
    brute_tested(brute_const[48], brute_const[49], brute_const[50], 16u, org, dir, &best);
#endif
#if BRUTE_TRIS > 17
    brute_tested(brute_const[51], brute_const[52], brute_const[53], 17u, org, dir, &best);
#endif
#if BRUTE_TRIS > 18
    brute_tested(brute_const[54], brute_const[55], brute_const[56], 18u, org, dir, &best);
#endif
#if BRUTE_TRIS > 19
    brute_tested(brute_const[57], brute_const[58], brute_const[59], 19u, org, dir, &best);
#endif
#if BRUTE_TRIS > 20
    brute_tested(brute_const[60], brute_const[61], brute_const[62], 20u, org, dir, &best);
#endif
#if BRUTE_TRIS > 21
    brute_tested(brute_const[63], brute_const[64], brute_const[65], 21u, org, dir, &best);
#endif
#if BRUTE_TRIS > 22
    brute_tested(brute_const[66], brute_const[67], brute_const[68], 22u, org, dir, &best);
#endif
#if BRUTE_TRIS > 23
    brute_tested(brute_const[69], brute_const[70], brute_const[71], 23u, org, dir, &best);
#endif
#if BRUTE_TRIS > 24
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 24
    brute_tested(brute_const[72], brute_const[73], brute_const[74], 24u, org, dir, &best);
#endif
#if BRUTE_TRIS > 25
    brute_tested(brute_const[75], brute_const[76], brute_const[77], 25u, org, dir, &best);
#endif
#if BRUTE_TRIS > 26
    brute_tested(brute_const[78], brute_const[79], brute_const[80], 26u, org, dir, &best);
#endif
#if BRUTE_TRIS > 27
    brute_tested(brute_const[81], brute_const[82], brute_const[83], 27u, org, dir, &best);
#endif
#if BRUTE_TRIS > 28
    brute_tested(brute_const[84], brute_const[85], brute_const[86], 28u, org, dir, &best);
#endif
#if BRUTE_TRIS > 29
    brute_tested(brute_const[87], brute_const[88], brute_const[89], 29u, org, dir, &best);
#endif
#if BRUTE_TRIS > 30
    brute_tested(brute_const[90], brute_const[91], brute_const[92], 30u, org, dir, &best);
#endif
#if BRUTE_TRIS > 31
    brute_tested(brute_const[93], brute_const[94], brute_const[95], 31u, org, dir, &best);
#endif
#if BRUTE_TRIS > 32
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 32
    brute_tested(brute_const[96], brute_const[97], brute_const[98], 32u, org, dir, &best);
#endif
#if BRUTE_TRIS > 33
    brute_tested(brute_const[99], brute_const[100], brute_const[101], 33u, org, dir, &best);
#endif
#if BRUTE_TRIS > 34
    brute_tested(brute_const[102], brute_const[103], brute_const[104], 34u, org, dir, &best);
#endif
#if BRUTE_TRIS > 35
    brute_tested(brute_const[105], brute_const[106], brute_const[107], 35u, org, dir, &best);
#endif
#if BRUTE_TRIS > 36
    brute_tested(brute_const[108], brute_const[109], brute_const[110], 36u, org, dir, &best);
#endif
#if BRUTE_TRIS > 37
    brute_tested(brute_const[111], brute_const[112], brute_const[113], 37u, org, dir, &best);
#endif
#if BRUTE_TRIS > 38
    brute_tested(brute_const[114], brute_const[115], brute_const[116], 38u, org, dir, &best);
#endif
#if BRUTE_TRIS > 39
    brute_tested(brute_const[117], brute_const[118], brute_const[119], 39u, org, dir, &best);
#endif
#if BRUTE_TRIS > 40
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 40
    brute_tested(brute_const[120], brute_const[121], brute_const[122], 40u, org, dir, &best);
#endif
#if BRUTE_TRIS > 41
    brute_tested(brute_const[123], brute_const[124], brute_const[125], 41u, org, dir, &best);
#endif
#if BRUTE_TRIS > 42
    brute_tested(brute_const[126], brute_const[127], brute_const[128], 42u, org, dir, &best);
#endif
#if BRUTE_TRIS > 43
    brute_tested(brute_const[129], brute_const[130], brute_const[131], 43u, org, dir, &best);
#endif
#if BRUTE_TRIS > 44
    brute_tested(brute_const[132], brute_const[133], brute_const[134], 44u, org, dir, &best);
#endif
#if BRUTE_TRIS > 45
    brute_tested(brute_const[135], brute_const[136], brute_const[137], 45u, org, dir, &best);
#endif
#if BRUTE_TRIS > 46
    brute_tested(brute_const[138], brute_const[139], brute_const[140], 46u, org, dir, &best);
#endif
#if BRUTE_TRIS > 47
    brute_tested(brute_const[141], brute_const[142], brute_const[143], 47u, org, dir, &best);
#endif
#if BRUTE_TRIS > 48
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 48
    brute_tested(brute_const[144], brute_const[145], brute_const[146], 48u, org, dir, &best);
#endif
#if BRUTE_TRIS > 49
    brute_tested(brute_const[147], brute_const[148], brute_const[149], 49u, org, dir, &best);
#endif
#if BRUTE_TRIS > 50
    brute_tested(brute_const[150], brute_const[151], brute_const[152], 50u, org, dir, &best);
#endif
#if BRUTE_TRIS > 51
    brute_tested(brute_const[153], brute_const[154], brute_const[155], 51u, org, dir, &best);
#endif
#if BRUTE_TRIS > 52
    brute_tested(brute_const[156], brute_const[157], brute_const[158], 52u, org, dir, &best);
#endif
#if BRUTE_TRIS > 53
    brute_tested(brute_const[159], brute_const[160], brute_const[161], 53u, org, dir, &best);
#endif
#if BRUTE_TRIS > 54
    brute_tested(brute_const[162], brute_const[163], brute_const[164], 54u, org, dir, &best);
#endif
#if BRUTE_TRIS > 55
    brute_tested(brute_const[165], brute_const[166], brute_const[167], 55u, org, dir, &best);
#endif
#if BRUTE_TRIS > 56
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 56
    brute_tested(brute_const[168], brute_const[169], brute_const[170], 56u, org, dir, &best);
#endif
#if BRUTE_TRIS > 57
    brute_tested(brute_const[171], brute_const[172], brute_const[173], 57u, org, dir, &best);
#endif
#if BRUTE_TRIS > 58
    brute_tested(brute_const[174], brute_const[175], brute_const[176], 58u, org, dir, &best);
#endif
#if BRUTE_TRIS > 59
    brute_tested(brute_const[177], brute_const[178], brute_const[179], 59u, org, dir, &best);
#endif
#if BRUTE_TRIS > 60
    brute_tested(brute_const[180], brute_const[181], brute_const[182], 60u, org, dir, &best);
#endif
#if BRUTE_TRIS > 61
    brute_tested(brute_const[183], brute_const[184], brute_const[185], 61u, org, dir, &best);
#endif
#if BRUTE_TRIS > 62
    brute_tested(brute_const[186], brute_const[187], brute_const[188], 62u, org, dir, &best);
#endif
#if BRUTE_TRIS > 63
    brute_tested(brute_const[189], brute_const[190], brute_const[191], 63u, org, dir, &best);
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
