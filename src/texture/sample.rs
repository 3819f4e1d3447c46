//! The Rust twin of `shaders/texture/sample.wgsl`: `texture_slot_sample` (transform, wrap,
//! filter, decode to linear RGBA), written with the same f32 operations in the same order so
//! that tests/texture.rs can compare the two at random UVs. The texel and slot layouts are
//! documented in `src/texture/mod.rs`.

use super::{GpuTextureSlot, FLAG_NEAREST, FLAG_SRGB, NO_SLOT, WRAP_CLAMP, WRAP_MIRROR};
use glam::{Vec2, Vec4};

/// sRGB electro-optical transfer function (IEC 61966-2-1), one channel in [0, 1] → linear.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Reduces a texture coordinate before it becomes a texel index, so the index stays small:
/// repeat has period 1, mirrored repeat period 2; clamp-to-edge is limited to [−1, 2] (the
/// same texels as unbounded).
fn reduce(u: f32, mode: u32) -> f32 {
    if mode == WRAP_CLAMP {
        u.clamp(-1.0, 2.0)
    } else if mode == WRAP_MIRROR {
        u - 2.0 * (u * 0.5).floor()
    } else {
        u - u.floor()
    }
}

/// glTF wrap of texel index `i` into `0..n` (repeat: modulo; mirrored repeat: modulo 2n
/// folded back; clamp to edge).
pub fn wrap(i: i32, n: i32, mode: u32) -> i32 {
    if mode == WRAP_CLAMP {
        return i.clamp(0, n - 1);
    }
    if mode == WRAP_MIRROR {
        let p = 2 * n;
        let m = i.rem_euclid(p);
        return if m >= n { p - 1 - m } else { m };
    }
    i.rem_euclid(n)
}

/// The texel at (x, y) of `slot`'s image, decoded (8-bit unorm, then sRGB → linear on RGB when
/// the slot says so).
pub fn fetch(s: &GpuTextureSlot, texels: &[u32], x: i32, y: i32) -> Vec4 {
    let t = texels[(s.offset + y as u32 * s.width + x as u32) as usize].to_le_bytes();
    let c = Vec4::new(t[0] as f32, t[1] as f32, t[2] as f32, t[3] as f32) / 255.0;
    if s.flags & FLAG_SRGB != 0 {
        // The table at the start of the texel buffer (super::SRGB_TABLE).
        let lut = |b: u8| f32::from_bits(texels[b as usize]);
        Vec4::new(lut(t[0]), lut(t[1]), lut(t[2]), c.w)
    } else {
        c
    }
}

fn lerp(a: Vec4, b: Vec4, t: f32) -> Vec4 {
    a * (1.0 - t) + b * t
}

/// The slot's transformed coordinates of `uv`.
pub fn transform(s: &GpuTextureSlot, uv: Vec2) -> Vec2 {
    Vec2::from_array(s.axis_u) * uv.x
        + Vec2::from_array(s.axis_v) * uv.y
        + Vec2::from_array(s.origin)
}

/// Samples texture slot `slot` at `uv` (the slot's texcoord set): linear RGBA. [`NO_SLOT`]
/// gives white (1, 1, 1, 1), the neutral factor.
pub fn texture_slot_sample(slots: &[GpuTextureSlot], texels: &[u32], slot: u32, uv: Vec2) -> Vec4 {
    if slot == NO_SLOT {
        return Vec4::ONE;
    }
    let s = &slots[slot as usize];
    let st = transform(s, uv);
    let (ws, wt) = (s.flags & 3, (s.flags >> 2) & 3);
    let (w, h) = (s.width as i32, s.height as i32);
    let u = reduce(st.x, ws) * s.width as f32;
    let v = reduce(st.y, wt) * s.height as f32;
    if s.flags & FLAG_NEAREST != 0 {
        let x = wrap(u.floor() as i32, w, ws);
        let y = wrap(v.floor() as i32, h, wt);
        return fetch(s, texels, x, y);
    }
    let (fx, fy) = (u - 0.5, v - 0.5);
    let (x0, y0) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - x0, fy - y0);
    let (ix, iy) = (x0 as i32, y0 as i32);
    let (xa, xb) = (wrap(ix, w, ws), wrap(ix + 1, w, ws));
    let (ya, yb) = (wrap(iy, h, wt), wrap(iy + 1, h, wt));
    let top = lerp(fetch(s, texels, xa, ya), fetch(s, texels, xb, ya), tx);
    let bottom = lerp(fetch(s, texels, xa, yb), fetch(s, texels, xb, yb), tx);
    lerp(top, bottom, ty)
}
