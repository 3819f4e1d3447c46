// ---------------------------------------------------------------------------------------------
// Brute-force traversal for small scenes: every triangle is tested.
//
// On llvmpipe a storage-buffer load is a per-lane gather, and inside the kernel's loops so is a
// uniform-buffer load, even at a constant offset (docs/performance/lavapipe-profile.md). So
// scenes of at most 64 triangles are tested in straight-line code on constants the host
// generates for the scene (the module pathlab::trace::brute_data: each triangle's affine map,
// its shading record, the lights' records), so that neither the tests nor the shading load
// anything, which beats walking a BVH whose nodes diverge across lanes (README "Where the time
// goes"); larger scenes take the BVH (a loop over the triangles in a uniform buffer, which the
// scenes of 65 to 512 triangles took until the 4-wide BVH, lost to it: README "Performance").
// The host picks this implementation of pathlab::trace instead of traverse.wgsl when the scene
// has at most `BRUTE_FORCE_MAX_TRIANGLES` (64) triangles, sets the shader def BRUTE_TRIS to
// their number and provides the module pathlab::trace::brute_data.
//
// The tests map the ray through each triangle's affine map to its barycentric frame (Baldwin &
// Weber 2016: brute_tested_map, a third of the arithmetic of Möller–Trumbore when the map is
// made of constants) and widen the barycentric bounds by 1e-6 so that no ray slips between two
// triangles that share an edge (a double hit there is harmless: the nearest is kept, ties to the
// lower index, as in the BVH traversal).
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::trace

#ifdef ALPHA
#import pathlab::render::alpha::{alpha_hit_counts, ALPHA_MAX_LAYERS}

// With MASK or BLEND materials, hits up to (brute_skip_t, brute_skip_tri) in the closest-hit
// order are passed over (see trace_closest); the alpha test stays out of the loop.
var<private> brute_skip_t: f32 = -1.0;
var<private> brute_skip_tri: u32 = 0u;
#endif

// The generated module (render::scene_data::brute_force_wgsl) holds, in scene order (a
// triangle's index is its position), `brute_const` (three rows of each triangle's affine map),
// `brute_shade` (its ShadeTri as four vec4), `brute_flat` and `brute_light` (a light's record
// and its triangle's ShadeTri, selected by index). The unrolled tests of brute_trace read them
// at literal indices, so the driver compiles them into the code: a load in the kernel's loops is
// an emulated per-lane gather on llvmpipe even from a uniform buffer at a constant offset
// (README "Loads, measured again").
#import pathlab::trace::brute_data::{brute_const, brute_shade, brute_flat, brute_light}
#import pathlab::render::scene::ShadeTri

const BRUTE_TRIS: u32 = #{BRUTE_TRIS}u;
// The straight-line tests below are written out for this many triangles.
const_assert BRUTE_TRIS <= 64u;

// The hit carries its triangle's shading record (ShadeTri as four vec4, from brute_shade:
// see hit_shade), selected from constants at each test that takes the hit, so that shading
// reads no buffer either: on llvmpipe the 64-byte record was a 16-component per-lane gather at
// every bounce. The any-hit call sites never read it, and the compiler drops it there.
struct Hit { t: f32, tri: u32, u: f32, v: f32, sa: vec4<f32>, sb: vec4<f32>, sc: vec4<f32>, sd: vec4<f32> }

fn brute_carry(best: ptr<function, Hit>, sa: vec4<f32>, sb: vec4<f32>, sc: vec4<f32>, sd: vec4<f32>) {
    (*best).sa = sa;
    (*best).sb = sb;
    (*best).sc = sc;
    (*best).sd = sd;
}

// The shading record of the hit triangle (hit.tri is not MISS). With flat triangles only (the
// module's brute_flat: every triangle's three corner normals equal) the first normal stands for
// all three, so the other two are never carried.
fn hit_shade(hit: Hit) -> ShadeTri {
    let na = hit.sa.xyz;
    let nb = select(hit.sb.xyz, na, brute_flat);
    let nc = select(hit.sc.xyz, na, brute_flat);
    return ShadeTri(na, u32(hit.sa.w), nb, hit.sb.w, nc, hit.sc.w, hit.sd.xyz, 0u);
}

// Light i's record and its triangle's shading record from the constants: seven vec4, for
// render::lights under the shader def CONST_LIGHTS (the generated module's brute_light).
fn brute_light_record(i: u32) -> array<vec4<f32>, 7> {
    return brute_light(i);
}

// No hit up to t_max.
fn brute_miss(t_max: f32) -> Hit {
    var h: Hit;
    h.t = t_max;
    h.tri = 0xffffffffu;
    return h;
}

// Keeps triangle k's hit at t with barycentrics (u, v) in `best` when it is one (inside the
// widened bounds, in front, not beyond t_max) and nearer than the best so far (ties to the
// lower index); whether it was kept.
fn brute_take(t: f32, u: f32, v: f32, k: u32, best: ptr<function, Hit>) -> bool {
    if u >= -1e-6 && v >= -1e-6 && u + v <= 1.000001 && t > 0.0 && t <= (*best).t
        && (t < (*best).t || k < (*best).tri)
#ifdef ALPHA
        && (t > brute_skip_t || (t == brute_skip_t && k > brute_skip_tri))
#endif
        {
        (*best).t = t;
        (*best).tri = k;
        (*best).u = clamp(u, 0.0, 1.0);
        (*best).v = clamp(v, 0.0, 1.0);
        return true;
    }
    return false;
}

// Triangle k, given as its linear map to (u, v, w) about its first corner (three rows, the
// corner in their w: render::scene_data::brute_force_transforms; Baldwin & Weber 2016), against
// the ray: the ray meets the plane w = 0 at t, where u and v are the barycentric weights of p1
// and p2, with the bounds widened as brute_take does. With the rows as constants a test is
// about a third of Möller–Trumbore's work. A degenerate triangle's rows are zero: t is NaN.
// The tests pass brute_const's entries at literal indices, which the compiler takes as
// constants (an index it cannot see would copy the whole array into a variable at every call,
// which costs llvmpipe seconds per pipeline).
fn brute_tested_map(r0: vec4<f32>, r1: vec4<f32>, r2: vec4<f32>, k: u32, org: vec3<f32>,
                    dir: vec3<f32>, best: ptr<function, Hit>) -> bool {
    let o = org - vec3<f32>(r0.w, r1.w, r2.w);
    let t = -dot(r2.xyz, o) / dot(r2.xyz, dir);
    let p = o + t * dir;
    let u = dot(r0.xyz, p);
    let v = dot(r1.xyz, p);
    return brute_take(t, u, v, k, best);
}

fn brute_trace(org: vec3<f32>, dir: vec3<f32>, t_max: f32, any_hit: bool) -> Hit {
    var best = brute_miss(t_max);
    // Straight-line tests at constant indices (scenes of at most 64 triangles), of constants:
    // see brute_const above. Any-hit queries stop at the first hit, checked after every eight
    // triangles.
#if BRUTE_TRIS > 0
    if brute_tested_map(brute_const[0], brute_const[1], brute_const[2], 0u, org, dir, &best) {
        brute_carry(&best, brute_shade[0], brute_shade[1], brute_shade[2], brute_shade[3]);
    }
#endif
#if BRUTE_TRIS > 1
    if brute_tested_map(brute_const[3], brute_const[4], brute_const[5], 1u, org, dir, &best) {
        brute_carry(&best, brute_shade[4], brute_shade[5], brute_shade[6], brute_shade[7]);
    }
#endif
#if BRUTE_TRIS > 2
    if brute_tested_map(brute_const[6], brute_const[7], brute_const[8], 2u, org, dir, &best) {
        brute_carry(&best, brute_shade[8], brute_shade[9], brute_shade[10], brute_shade[11]);
    }
#endif
#if BRUTE_TRIS > 3
    if brute_tested_map(brute_const[9], brute_const[10], brute_const[11], 3u, org, dir, &best) {
        brute_carry(&best, brute_shade[12], brute_shade[13], brute_shade[14], brute_shade[15]);
    }
#endif
#if BRUTE_TRIS > 4
    if brute_tested_map(brute_const[12], brute_const[13], brute_const[14], 4u, org, dir, &best) {
        brute_carry(&best, brute_shade[16], brute_shade[17], brute_shade[18], brute_shade[19]);
    }
#endif
#if BRUTE_TRIS > 5
    if brute_tested_map(brute_const[15], brute_const[16], brute_const[17], 5u, org, dir, &best) {
        brute_carry(&best, brute_shade[20], brute_shade[21], brute_shade[22], brute_shade[23]);
    }
#endif
#if BRUTE_TRIS > 6
    if brute_tested_map(brute_const[18], brute_const[19], brute_const[20], 6u, org, dir, &best) {
        brute_carry(&best, brute_shade[24], brute_shade[25], brute_shade[26], brute_shade[27]);
    }
#endif
#if BRUTE_TRIS > 7
    if brute_tested_map(brute_const[21], brute_const[22], brute_const[23], 7u, org, dir, &best) {
        brute_carry(&best, brute_shade[28], brute_shade[29], brute_shade[30], brute_shade[31]);
    }
#endif
#if BRUTE_TRIS > 8
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 8
    if brute_tested_map(brute_const[24], brute_const[25], brute_const[26], 8u, org, dir, &best) {
        brute_carry(&best, brute_shade[32], brute_shade[33], brute_shade[34], brute_shade[35]);
    }
#endif
#if BRUTE_TRIS > 9
    if brute_tested_map(brute_const[27], brute_const[28], brute_const[29], 9u, org, dir, &best) {
        brute_carry(&best, brute_shade[36], brute_shade[37], brute_shade[38], brute_shade[39]);
    }
#endif
#if BRUTE_TRIS > 10
    if brute_tested_map(brute_const[30], brute_const[31], brute_const[32], 10u, org, dir, &best) {
        brute_carry(&best, brute_shade[40], brute_shade[41], brute_shade[42], brute_shade[43]);
    }
#endif
#if BRUTE_TRIS > 11
    if brute_tested_map(brute_const[33], brute_const[34], brute_const[35], 11u, org, dir, &best) {
        brute_carry(&best, brute_shade[44], brute_shade[45], brute_shade[46], brute_shade[47]);
    }
#endif
#if BRUTE_TRIS > 12
    if brute_tested_map(brute_const[36], brute_const[37], brute_const[38], 12u, org, dir, &best) {
        brute_carry(&best, brute_shade[48], brute_shade[49], brute_shade[50], brute_shade[51]);
    }
#endif
#if BRUTE_TRIS > 13
    if brute_tested_map(brute_const[39], brute_const[40], brute_const[41], 13u, org, dir, &best) {
        brute_carry(&best, brute_shade[52], brute_shade[53], brute_shade[54], brute_shade[55]);
    }
#endif
#if BRUTE_TRIS > 14
    if brute_tested_map(brute_const[42], brute_const[43], brute_const[44], 14u, org, dir, &best) {
        brute_carry(&best, brute_shade[56], brute_shade[57], brute_shade[58], brute_shade[59]);
    }
#endif
#if BRUTE_TRIS > 15
    if brute_tested_map(brute_const[45], brute_const[46], brute_const[47], 15u, org, dir, &best) {
        brute_carry(&best, brute_shade[60], brute_shade[61], brute_shade[62], brute_shade[63]);
    }
#endif
#if BRUTE_TRIS > 16
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 16
    if brute_tested_map(brute_const[48], brute_const[49], brute_const[50], 16u, org, dir, &best) {
        brute_carry(&best, brute_shade[64], brute_shade[65], brute_shade[66], brute_shade[67]);
    }
#endif
#if BRUTE_TRIS > 17
    if brute_tested_map(brute_const[51], brute_const[52], brute_const[53], 17u, org, dir, &best) {
        brute_carry(&best, brute_shade[68], brute_shade[69], brute_shade[70], brute_shade[71]);
    }
#endif
#if BRUTE_TRIS > 18
    if brute_tested_map(brute_const[54], brute_const[55], brute_const[56], 18u, org, dir, &best) {
        brute_carry(&best, brute_shade[72], brute_shade[73], brute_shade[74], brute_shade[75]);
    }
#endif
#if BRUTE_TRIS > 19
    if brute_tested_map(brute_const[57], brute_const[58], brute_const[59], 19u, org, dir, &best) {
        brute_carry(&best, brute_shade[76], brute_shade[77], brute_shade[78], brute_shade[79]);
    }
#endif
#if BRUTE_TRIS > 20
    if brute_tested_map(brute_const[60], brute_const[61], brute_const[62], 20u, org, dir, &best) {
        brute_carry(&best, brute_shade[80], brute_shade[81], brute_shade[82], brute_shade[83]);
    }
#endif
#if BRUTE_TRIS > 21
    if brute_tested_map(brute_const[63], brute_const[64], brute_const[65], 21u, org, dir, &best) {
        brute_carry(&best, brute_shade[84], brute_shade[85], brute_shade[86], brute_shade[87]);
    }
#endif
#if BRUTE_TRIS > 22
    if brute_tested_map(brute_const[66], brute_const[67], brute_const[68], 22u, org, dir, &best) {
        brute_carry(&best, brute_shade[88], brute_shade[89], brute_shade[90], brute_shade[91]);
    }
#endif
#if BRUTE_TRIS > 23
    if brute_tested_map(brute_const[69], brute_const[70], brute_const[71], 23u, org, dir, &best) {
        brute_carry(&best, brute_shade[92], brute_shade[93], brute_shade[94], brute_shade[95]);
    }
#endif
#if BRUTE_TRIS > 24
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 24
    if brute_tested_map(brute_const[72], brute_const[73], brute_const[74], 24u, org, dir, &best) {
        brute_carry(&best, brute_shade[96], brute_shade[97], brute_shade[98], brute_shade[99]);
    }
#endif
#if BRUTE_TRIS > 25
    if brute_tested_map(brute_const[75], brute_const[76], brute_const[77], 25u, org, dir, &best) {
        brute_carry(&best, brute_shade[100], brute_shade[101], brute_shade[102], brute_shade[103]);
    }
#endif
#if BRUTE_TRIS > 26
    if brute_tested_map(brute_const[78], brute_const[79], brute_const[80], 26u, org, dir, &best) {
        brute_carry(&best, brute_shade[104], brute_shade[105], brute_shade[106], brute_shade[107]);
    }
#endif
#if BRUTE_TRIS > 27
    if brute_tested_map(brute_const[81], brute_const[82], brute_const[83], 27u, org, dir, &best) {
        brute_carry(&best, brute_shade[108], brute_shade[109], brute_shade[110], brute_shade[111]);
    }
#endif
#if BRUTE_TRIS > 28
    if brute_tested_map(brute_const[84], brute_const[85], brute_const[86], 28u, org, dir, &best) {
        brute_carry(&best, brute_shade[112], brute_shade[113], brute_shade[114], brute_shade[115]);
    }
#endif
#if BRUTE_TRIS > 29
    if brute_tested_map(brute_const[87], brute_const[88], brute_const[89], 29u, org, dir, &best) {
        brute_carry(&best, brute_shade[116], brute_shade[117], brute_shade[118], brute_shade[119]);
    }
#endif
#if BRUTE_TRIS > 30
    if brute_tested_map(brute_const[90], brute_const[91], brute_const[92], 30u, org, dir, &best) {
        brute_carry(&best, brute_shade[120], brute_shade[121], brute_shade[122], brute_shade[123]);
    }
#endif
#if BRUTE_TRIS > 31
    if brute_tested_map(brute_const[93], brute_const[94], brute_const[95], 31u, org, dir, &best) {
        brute_carry(&best, brute_shade[124], brute_shade[125], brute_shade[126], brute_shade[127]);
    }
#endif
#if BRUTE_TRIS > 32
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 32
    if brute_tested_map(brute_const[96], brute_const[97], brute_const[98], 32u, org, dir, &best) {
        brute_carry(&best, brute_shade[128], brute_shade[129], brute_shade[130], brute_shade[131]);
    }
#endif
#if BRUTE_TRIS > 33
    if brute_tested_map(brute_const[99], brute_const[100], brute_const[101], 33u, org, dir, &best) {
        brute_carry(&best, brute_shade[132], brute_shade[133], brute_shade[134], brute_shade[135]);
    }
#endif
#if BRUTE_TRIS > 34
    if brute_tested_map(brute_const[102], brute_const[103], brute_const[104], 34u, org, dir, &best) {
        brute_carry(&best, brute_shade[136], brute_shade[137], brute_shade[138], brute_shade[139]);
    }
#endif
#if BRUTE_TRIS > 35
    if brute_tested_map(brute_const[105], brute_const[106], brute_const[107], 35u, org, dir, &best) {
        brute_carry(&best, brute_shade[140], brute_shade[141], brute_shade[142], brute_shade[143]);
    }
#endif
#if BRUTE_TRIS > 36
    if brute_tested_map(brute_const[108], brute_const[109], brute_const[110], 36u, org, dir, &best) {
        brute_carry(&best, brute_shade[144], brute_shade[145], brute_shade[146], brute_shade[147]);
    }
#endif
#if BRUTE_TRIS > 37
    if brute_tested_map(brute_const[111], brute_const[112], brute_const[113], 37u, org, dir, &best) {
        brute_carry(&best, brute_shade[148], brute_shade[149], brute_shade[150], brute_shade[151]);
    }
#endif
#if BRUTE_TRIS > 38
    if brute_tested_map(brute_const[114], brute_const[115], brute_const[116], 38u, org, dir, &best) {
        brute_carry(&best, brute_shade[152], brute_shade[153], brute_shade[154], brute_shade[155]);
    }
#endif
#if BRUTE_TRIS > 39
    if brute_tested_map(brute_const[117], brute_const[118], brute_const[119], 39u, org, dir, &best) {
        brute_carry(&best, brute_shade[156], brute_shade[157], brute_shade[158], brute_shade[159]);
    }
#endif
#if BRUTE_TRIS > 40
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 40
    if brute_tested_map(brute_const[120], brute_const[121], brute_const[122], 40u, org, dir, &best) {
        brute_carry(&best, brute_shade[160], brute_shade[161], brute_shade[162], brute_shade[163]);
    }
#endif
#if BRUTE_TRIS > 41
    if brute_tested_map(brute_const[123], brute_const[124], brute_const[125], 41u, org, dir, &best) {
        brute_carry(&best, brute_shade[164], brute_shade[165], brute_shade[166], brute_shade[167]);
    }
#endif
#if BRUTE_TRIS > 42
    if brute_tested_map(brute_const[126], brute_const[127], brute_const[128], 42u, org, dir, &best) {
        brute_carry(&best, brute_shade[168], brute_shade[169], brute_shade[170], brute_shade[171]);
    }
#endif
#if BRUTE_TRIS > 43
    if brute_tested_map(brute_const[129], brute_const[130], brute_const[131], 43u, org, dir, &best) {
        brute_carry(&best, brute_shade[172], brute_shade[173], brute_shade[174], brute_shade[175]);
    }
#endif
#if BRUTE_TRIS > 44
    if brute_tested_map(brute_const[132], brute_const[133], brute_const[134], 44u, org, dir, &best) {
        brute_carry(&best, brute_shade[176], brute_shade[177], brute_shade[178], brute_shade[179]);
    }
#endif
#if BRUTE_TRIS > 45
    if brute_tested_map(brute_const[135], brute_const[136], brute_const[137], 45u, org, dir, &best) {
        brute_carry(&best, brute_shade[180], brute_shade[181], brute_shade[182], brute_shade[183]);
    }
#endif
#if BRUTE_TRIS > 46
    if brute_tested_map(brute_const[138], brute_const[139], brute_const[140], 46u, org, dir, &best) {
        brute_carry(&best, brute_shade[184], brute_shade[185], brute_shade[186], brute_shade[187]);
    }
#endif
#if BRUTE_TRIS > 47
    if brute_tested_map(brute_const[141], brute_const[142], brute_const[143], 47u, org, dir, &best) {
        brute_carry(&best, brute_shade[188], brute_shade[189], brute_shade[190], brute_shade[191]);
    }
#endif
#if BRUTE_TRIS > 48
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 48
    if brute_tested_map(brute_const[144], brute_const[145], brute_const[146], 48u, org, dir, &best) {
        brute_carry(&best, brute_shade[192], brute_shade[193], brute_shade[194], brute_shade[195]);
    }
#endif
#if BRUTE_TRIS > 49
    if brute_tested_map(brute_const[147], brute_const[148], brute_const[149], 49u, org, dir, &best) {
        brute_carry(&best, brute_shade[196], brute_shade[197], brute_shade[198], brute_shade[199]);
    }
#endif
#if BRUTE_TRIS > 50
    if brute_tested_map(brute_const[150], brute_const[151], brute_const[152], 50u, org, dir, &best) {
        brute_carry(&best, brute_shade[200], brute_shade[201], brute_shade[202], brute_shade[203]);
    }
#endif
#if BRUTE_TRIS > 51
    if brute_tested_map(brute_const[153], brute_const[154], brute_const[155], 51u, org, dir, &best) {
        brute_carry(&best, brute_shade[204], brute_shade[205], brute_shade[206], brute_shade[207]);
    }
#endif
#if BRUTE_TRIS > 52
    if brute_tested_map(brute_const[156], brute_const[157], brute_const[158], 52u, org, dir, &best) {
        brute_carry(&best, brute_shade[208], brute_shade[209], brute_shade[210], brute_shade[211]);
    }
#endif
#if BRUTE_TRIS > 53
    if brute_tested_map(brute_const[159], brute_const[160], brute_const[161], 53u, org, dir, &best) {
        brute_carry(&best, brute_shade[212], brute_shade[213], brute_shade[214], brute_shade[215]);
    }
#endif
#if BRUTE_TRIS > 54
    if brute_tested_map(brute_const[162], brute_const[163], brute_const[164], 54u, org, dir, &best) {
        brute_carry(&best, brute_shade[216], brute_shade[217], brute_shade[218], brute_shade[219]);
    }
#endif
#if BRUTE_TRIS > 55
    if brute_tested_map(brute_const[165], brute_const[166], brute_const[167], 55u, org, dir, &best) {
        brute_carry(&best, brute_shade[220], brute_shade[221], brute_shade[222], brute_shade[223]);
    }
#endif
#if BRUTE_TRIS > 56
    if any_hit && best.tri != 0xffffffffu {
        return best;
    }
#endif
#if BRUTE_TRIS > 56
    if brute_tested_map(brute_const[168], brute_const[169], brute_const[170], 56u, org, dir, &best) {
        brute_carry(&best, brute_shade[224], brute_shade[225], brute_shade[226], brute_shade[227]);
    }
#endif
#if BRUTE_TRIS > 57
    if brute_tested_map(brute_const[171], brute_const[172], brute_const[173], 57u, org, dir, &best) {
        brute_carry(&best, brute_shade[228], brute_shade[229], brute_shade[230], brute_shade[231]);
    }
#endif
#if BRUTE_TRIS > 58
    if brute_tested_map(brute_const[174], brute_const[175], brute_const[176], 58u, org, dir, &best) {
        brute_carry(&best, brute_shade[232], brute_shade[233], brute_shade[234], brute_shade[235]);
    }
#endif
#if BRUTE_TRIS > 59
    if brute_tested_map(brute_const[177], brute_const[178], brute_const[179], 59u, org, dir, &best) {
        brute_carry(&best, brute_shade[236], brute_shade[237], brute_shade[238], brute_shade[239]);
    }
#endif
#if BRUTE_TRIS > 60
    if brute_tested_map(brute_const[180], brute_const[181], brute_const[182], 60u, org, dir, &best) {
        brute_carry(&best, brute_shade[240], brute_shade[241], brute_shade[242], brute_shade[243]);
    }
#endif
#if BRUTE_TRIS > 61
    if brute_tested_map(brute_const[183], brute_const[184], brute_const[185], 61u, org, dir, &best) {
        brute_carry(&best, brute_shade[244], brute_shade[245], brute_shade[246], brute_shade[247]);
    }
#endif
#if BRUTE_TRIS > 62
    if brute_tested_map(brute_const[186], brute_const[187], brute_const[188], 62u, org, dir, &best) {
        brute_carry(&best, brute_shade[248], brute_shade[249], brute_shade[250], brute_shade[251]);
    }
#endif
#if BRUTE_TRIS > 63
    if brute_tested_map(brute_const[189], brute_const[190], brute_const[191], 63u, org, dir, &best) {
        brute_carry(&best, brute_shade[252], brute_shade[253], brute_shade[254], brute_shade[255]);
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
    var h = brute_miss(t_max);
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
