// Per-triangle-corner surface attributes for texturing (binding 9): TEXCOORD_0 always;
// TEXCOORD_1, COLOR_0 and tangents with the defs TEXTURE_UV1, TEXTURE_COLOR, TEXTURE_TANGENT.
// Barycentrics b = (u, v) weight the corners 1 - u - v, u, v. Rust twin (layout, builder and the
// same interpolation): src/texture/attributes.rs.
#define_import_path pathlab::texture::attributes

struct TriAttributes {
    uv_first: array<vec2<f32>, 3>,
#ifdef TEXTURE_UV1
    uv_second: array<vec2<f32>, 3>,
#endif
#ifdef TEXTURE_COLOR
    color: array<vec4<f32>, 3>,
#endif
#ifdef TEXTURE_TANGENT
    tangent: array<vec4<f32>, 3>,
#endif
}

@group(0) @binding(9) var<storage, read> tri_attributes: array<TriAttributes>;

// TEXCOORD_`uv_set` (0 or 1) at b; set 1 is zero without TEXTURE_UV1.
fn surface_uv(tri: u32, uv_set: u32, b: vec2<f32>) -> vec2<f32> {
    let w = 1.0 - b.x - b.y;
#ifdef TEXTURE_UV1
    if uv_set == 1u {
        let c = tri_attributes[tri].uv_second;
        return c[0] * w + c[1] * b.x + c[2] * b.y;
    }
#else
    if uv_set == 1u {
        return vec2<f32>(0.0);
    }
#endif
    let c = tri_attributes[tri].uv_first;
    return c[0] * w + c[1] * b.x + c[2] * b.y;
}

// COLOR_0 at b (linear RGBA; white without TEXTURE_COLOR).
fn surface_color(tri: u32, b: vec2<f32>) -> vec4<f32> {
#ifdef TEXTURE_COLOR
    let c = tri_attributes[tri].color;
    return c[0] * (1.0 - b.x - b.y) + c[1] * b.x + c[2] * b.y;
#else
    return vec4<f32>(1.0);
#endif
}

// The interpolated tangent direction (not normalised; zero where the triangle has none) and the
// first corner's handedness w (bitangent = w * cross(n, t)); zero without TEXTURE_TANGENT.
fn surface_tangent(tri: u32, b: vec2<f32>) -> vec4<f32> {
#ifdef TEXTURE_TANGENT
    let c = tri_attributes[tri].tangent;
    let t = c[0].xyz * (1.0 - b.x - b.y) + c[1].xyz * b.x + c[2].xyz * b.y;
    return vec4<f32>(t, c[0].w);
#else
    return vec4<f32>(0.0);
#endif
}
