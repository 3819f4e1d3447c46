//! Per-triangle-corner surface attributes for texturing, the GPU buffer at binding 9 and the
//! Rust twin of `shaders/texture/attributes.wgsl` (`pathlab::texture::attributes`): TEXCOORD_0
//! always, and TEXCOORD_1, COLOR_0 and tangents only when the scene has them (shader defs
//! `TEXTURE_UV1`, `TEXTURE_COLOR`, `TEXTURE_TANGENT` keep or drop the struct's fields and the
//! accessors' reads).
//!
//! Layout of one `TriAttributes` record (std430; the test compares it with naga's):
//!
//! | field | type | offset |
//! |---|---|---|
//! | `uv_first` | `array<vec2<f32>, 3>` | 0 |
//! | `uv_second` (`TEXTURE_UV1`) | `array<vec2<f32>, 3>` | 24 |
//! | `color` (`TEXTURE_COLOR`) | `array<vec4<f32>, 3>` | next multiple of 16 |
//! | `tangent` (`TEXTURE_TANGENT`) | `array<vec4<f32>, 3>` | next multiple of 16 |
//!
//! and the record's size is rounded up to its alignment (16 with colour or tangent, else 8).
//! Interpolation: barycentrics b = (u, v) of the hit weight the corners 1 − u − v, u, v.

use crate::scene::{LoadError, Scene};
use crate::shader::Composition;
use glam::{Vec2, Vec3, Vec4};

/// Which optional attributes a scene's buffer holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct TriAttributeLayout {
    pub uv1: bool,
    pub color: bool,
    pub tangent: bool,
}

/// Byte offsets of the fields present and the record's stride.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TriAttributeOffsets {
    pub uv_first: u32,
    pub uv_second: Option<u32>,
    pub color: Option<u32>,
    pub tangent: Option<u32>,
    pub stride: u32,
}

fn align(x: u32, a: u32) -> u32 {
    x.div_ceil(a) * a
}

impl TriAttributeLayout {
    pub fn of(scene: &Scene) -> Self {
        TriAttributeLayout {
            uv1: !scene.texcoords1.is_empty(),
            color: !scene.colors.is_empty(),
            tangent: !scene.tangents.is_empty(),
        }
    }

    pub fn offsets(&self) -> TriAttributeOffsets {
        let mut at = 24;
        let uv_second = self.uv1.then(|| {
            let o = at;
            at += 24;
            o
        });
        let mut vec4 = |on: bool| {
            on.then(|| {
                let o = align(at, 16);
                at = o + 48;
                o
            })
        };
        let color = vec4(self.color);
        let tangent = vec4(self.tangent);
        let stride = align(at, if self.color || self.tangent { 16 } else { 8 });
        TriAttributeOffsets {
            uv_first: 0,
            uv_second,
            color,
            tangent,
            stride,
        }
    }

    /// (field name, offset) of the fields present, in order, as `Kernel::struct_layout` lists
    /// them.
    pub fn members(&self) -> Vec<(String, u32)> {
        let o = self.offsets();
        let mut m = vec![("uv_first".to_string(), 0)];
        for (name, off) in [
            ("uv_second", o.uv_second),
            ("color", o.color),
            ("tangent", o.tangent),
        ] {
            if let Some(off) = off {
                m.push((name.to_string(), off));
            }
        }
        m
    }

    /// The shader defs that select this layout in `shaders/texture/attributes.wgsl`.
    pub fn defs(&self) -> [(&'static str, bool); 3] {
        [
            ("TEXTURE_UV1", self.uv1),
            ("TEXTURE_COLOR", self.color),
            ("TEXTURE_TANGENT", self.tangent),
        ]
    }

    /// `composition` with this layout's defs set.
    pub fn apply(&self, mut composition: Composition) -> Composition {
        for (name, on) in self.defs() {
            composition = composition.flag(name, on);
        }
        composition
    }
}

/// The attribute buffer of a scene, ready to upload to binding 9 (`words`, at least one record).
#[derive(Clone, Debug)]
pub struct TriAttributes {
    pub layout: TriAttributeLayout,
    pub words: Vec<u32>,
}

impl TriAttributes {
    /// Packs the scene's per-corner attributes; an error naming the scene if they exceed
    /// `max_binding_bytes`.
    pub fn new(scene: &Scene, max_binding_bytes: u64) -> Result<TriAttributes, LoadError> {
        let layout = TriAttributeLayout::of(scene);
        let o = layout.offsets();
        let n = scene.triangle_count();
        let bytes = n as u64 * o.stride as u64;
        if bytes > max_binding_bytes {
            return Err(LoadError::Format {
                path: scene.name.clone().into(),
                message: format!(
                    "the texture coordinates, colours and tangents of its {n} triangles take \
                     {bytes} bytes, more than one storage binding ({max_binding_bytes} bytes)"
                ),
            });
        }
        let stride = (o.stride / 4) as usize;
        let mut words = vec![0u32; n.max(1) * stride];
        for t in 0..n {
            let rec = &mut words[t * stride..(t + 1) * stride];
            let mut put = |at: u32, values: &[f32]| {
                let w = (at / 4) as usize;
                for (k, v) in values.iter().enumerate() {
                    rec[w + k] = v.to_bits();
                }
            };
            let uv2 = |c: &[Vec2; 3]| [c[0].x, c[0].y, c[1].x, c[1].y, c[2].x, c[2].y];
            let v4 = |c: &[Vec4; 3]| {
                let mut a = [0.0; 12];
                for k in 0..3 {
                    a[4 * k..4 * k + 4].copy_from_slice(&c[k].to_array());
                }
                a
            };
            put(o.uv_first, &uv2(&scene.texcoords[t]));
            if let Some(at) = o.uv_second {
                put(at, &uv2(&scene.texcoords1[t]));
            }
            if let Some(at) = o.color {
                put(at, &v4(&scene.colors[t]));
            }
            if let Some(at) = o.tangent {
                put(at, &v4(&scene.tangents[t]));
            }
        }
        Ok(TriAttributes { layout, words })
    }
}

fn interpolate<T>(c: [T; 3], b: Vec2) -> T
where
    T: std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T> + Copy,
{
    c[0] * (1.0 - b.x - b.y) + c[1] * b.x + c[2] * b.y
}

/// Twin of WGSL `surface_uv`: TEXCOORD_`set` at barycentrics `b` of triangle `tri` (set 1 reads
/// as zero when the scene has no TEXCOORD_1).
pub fn surface_uv(scene: &Scene, tri: u32, set: u32, b: Vec2) -> Vec2 {
    let t = tri as usize;
    if set == 1 {
        match scene.texcoords1.get(t) {
            Some(c) => interpolate(*c, b),
            None => Vec2::ZERO,
        }
    } else {
        interpolate(scene.texcoords[t], b)
    }
}

/// Twin of WGSL `surface_color`: COLOR_0 (white without one).
pub fn surface_color(scene: &Scene, tri: u32, b: Vec2) -> Vec4 {
    match scene.colors.get(tri as usize) {
        Some(c) => interpolate(*c, b),
        None => Vec4::ONE,
    }
}

/// Twin of WGSL `surface_tangent`: the interpolated tangent direction (not normalised; zero when
/// the triangle has none) and the first corner's handedness w.
pub fn surface_tangent(scene: &Scene, tri: u32, b: Vec2) -> Vec4 {
    match scene.tangents.get(tri as usize) {
        Some(c) => {
            let xyz: Vec3 = interpolate(c.map(|t| t.truncate()), b);
            xyz.extend(c[0].w)
        }
        None => Vec4::ZERO,
    }
}
