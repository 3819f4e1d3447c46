// Texture sampling for glTF materials: `texture_slot_sample(slot, uv)` applies the slot's
// KHR_texture_transform, wraps (repeat, mirrored repeat, clamp to edge per axis), filters
// (bilinear, or nearest for magFilter NEAREST; no mip maps) and decodes to linear RGBA (sRGB
// slots: per texel, before filtering). Rust twin: src/texture/sample.rs (same operations in the
// same order); layouts and flags: src/texture/mod.rs.
#define_import_path pathlab::texture

#import pathlab::texture::attributes::surface_uv

// Twin of GpuTextureSlot (48 bytes): transform uv' = axis_u * u + axis_v * v + origin, the
// TEXCOORD set, flags (wrap S bits 0-1, wrap T bits 2-3: 0 repeat, 1 mirrored repeat, 2 clamp;
// bit 4 nearest; bit 5 sRGB), and the image: first texel, width, height.
struct TextureSlot {
    axis_u: vec2<f32>,
    axis_v: vec2<f32>,
    origin: vec2<f32>,
    texcoord: u32,
    flags: u32,
    offset: u32,
    width: u32,
    height: u32,
    pad: u32,
}

const TEXTURE_NO_SLOT: u32 = 0xffffffffu;

@group(0) @binding(7) var<storage, read> texture_slots: array<TextureSlot>;
// The sRGB table (256 f32 bits, texture::SRGB_TABLE), then RGBA8 per texel, R in the low byte;
// images row by row from the top.
@group(0) @binding(8) var<storage, read> texels: array<u32>;


// Keeps the texel index small: period 1 (repeat), 2 (mirrored repeat), [-1, 2] for clamp.
fn texture_reduce(u: f32, mode: u32) -> f32 {
    if mode == 2u {
        return clamp(u, -1.0, 2.0);
    }
    if mode == 1u {
        return u - 2.0 * floor(u * 0.5);
    }
    return u - floor(u);
}

fn texture_wrap(i: i32, n: i32, mode: u32) -> i32 {
    if mode == 2u {
        return clamp(i, 0, n - 1);
    }
    if mode == 1u {
        let p = 2 * n;
        var m = i % p;
        if m < 0 {
            m += p;
        }
        return select(m, p - 1 - m, m >= n);
    }
    var m = i % n;
    if m < 0 {
        m += n;
    }
    return m;
}

fn texture_fetch(s: TextureSlot, x: i32, y: i32) -> vec4<f32> {
    let t = texels[s.offset + u32(y) * s.width + u32(x)];
    let c = unpack4x8unorm(t);
    if (s.flags & 32u) != 0u {
        // sRGB by the table the buffer opens with (texture::SRGB_TABLE): one load per channel.
        let r = bitcast<f32>(texels[t & 255u]);
        let g = bitcast<f32>(texels[(t >> 8u) & 255u]);
        let b = bitcast<f32>(texels[(t >> 16u) & 255u]);
        return vec4<f32>(r, g, b, c.w);
    }
    return c;
}

fn texture_lerp(a: vec4<f32>, b: vec4<f32>, t: f32) -> vec4<f32> {
    return a * (1.0 - t) + b * t;
}

// Where a lookup of slot `s` at `uv` reads: the transform, the wrap modes and the filter turned
// into texel indices and weights. Nearest filtering reads (xa, ya) alone; bilinear blends the
// four texels by (tx, ty).
struct TextureTaps {
    xa: i32,
    xb: i32,
    ya: i32,
    yb: i32,
    tx: f32,
    ty: f32,
    nearest: bool,
}

fn texture_taps(s: TextureSlot, uv: vec2<f32>) -> TextureTaps {
    let st = s.axis_u * uv.x + s.axis_v * uv.y + s.origin;
    let ws = s.flags & 3u;
    let wt = (s.flags >> 2u) & 3u;
    let w = i32(s.width);
    let h = i32(s.height);
    let u = texture_reduce(st.x, ws) * f32(s.width);
    let v = texture_reduce(st.y, wt) * f32(s.height);
    if (s.flags & 16u) != 0u {
        let x = texture_wrap(i32(floor(u)), w, ws);
        let y = texture_wrap(i32(floor(v)), h, wt);
        return TextureTaps(x, x, y, y, 0.0, 0.0, true);
    }
    let fx = u - 0.5;
    let fy = v - 0.5;
    let x0 = floor(fx);
    let y0 = floor(fy);
    let ix = i32(x0);
    let iy = i32(y0);
    return TextureTaps(
        texture_wrap(ix, w, ws),
        texture_wrap(ix + 1, w, ws),
        texture_wrap(iy, h, wt),
        texture_wrap(iy + 1, h, wt),
        fx - x0,
        fy - y0,
        false,
    );
}

// Linear RGBA of texture slot `slot` at `uv` (coordinates of the slot's TEXCOORD set);
// white for TEXTURE_NO_SLOT.
fn texture_slot_sample(slot: u32, uv: vec2<f32>) -> vec4<f32> {
    if slot == TEXTURE_NO_SLOT {
        return vec4<f32>(1.0);
    }
    let s = texture_slots[slot];
    let k = texture_taps(s, uv);
    if k.nearest {
        return texture_fetch(s, k.xa, k.ya);
    }
    let top = texture_lerp(texture_fetch(s, k.xa, k.ya), texture_fetch(s, k.xb, k.ya), k.tx);
    let bottom = texture_lerp(texture_fetch(s, k.xa, k.yb), texture_fetch(s, k.xb, k.yb), k.tx);
    return texture_lerp(top, bottom, k.ty);
}

// The slot sampled at the hit (barycentrics b of triangle tri) through its own TEXCOORD set.
fn texture_slot_sample_at(slot: u32, tri: u32, b: vec2<f32>) -> vec4<f32> {
    if slot == TEXTURE_NO_SLOT {
        return vec4<f32>(1.0);
    }
    return texture_slot_sample(slot, surface_uv(tri, texture_slots[slot].texcoord, b));
}

// The alpha channel alone of `texture_slot_sample_at` (alpha is never sRGB-encoded, so this is
// its `.w` exactly): what the ray casters ask of a MASK or BLEND material's hits
// (shaders/render/alpha.wgsl), without the colour channels' loads and decoding.
fn texture_slot_alpha_at(slot: u32, tri: u32, b: vec2<f32>) -> f32 {
    if slot == TEXTURE_NO_SLOT {
        return 1.0;
    }
    let s = texture_slots[slot];
    let k = texture_taps(s, surface_uv(tri, s.texcoord, b));
    if k.nearest {
        return texture_alpha(s, k.xa, k.ya);
    }
    let top = texture_alpha(s, k.xa, k.ya) * (1.0 - k.tx) + texture_alpha(s, k.xb, k.ya) * k.tx;
    let bottom = texture_alpha(s, k.xa, k.yb) * (1.0 - k.tx) + texture_alpha(s, k.xb, k.yb) * k.tx;
    return top * (1.0 - k.ty) + bottom * k.ty;
}

fn texture_alpha(s: TextureSlot, x: i32, y: i32) -> f32 {
    return f32(texels[s.offset + u32(y) * s.width + u32(x)] >> 24u) / 255.0;
}
