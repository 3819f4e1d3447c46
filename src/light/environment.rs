//! The environment light: radiance arriving from infinitely far away in every direction that
//! leaves the scene, either one constant colour (a uniform sky, and the default light of a scene
//! that has none) or an equirectangular image (`.hdr` or `.exr`).
//!
//! ## Directions and texels (Y up, as glTF)
//! A direction `d` has polar angle θ = acos(d.y) from +Y and azimuth φ = atan2(d.z, d.x); the
//! image's column is u = (φ + rotation) / 2π wrapped into [0, 1) and its row v = θ / π from the
//! top. The map's radiance is piecewise constant over texels (nearest lookup), the function its
//! sampling distribution describes exactly.
//!
//! ## Importance sampling (shaders/light/environment.wgsl is the WGSL twin)
//! Texel (i, j) is picked with probability p ∝ luminance · sin θ_j (θ_j at the row's centre) by
//! Walker's alias table, then a point uniformly inside it in (u, v). Since dω = 2π² sin θ du dv,
//! the solid-angle density is `p · W · H / (2π² sin θ)`. Texels of zero luminance are never
//! sampled; BSDF sampling still finds them, and the MIS weight is 1 there.
//!
//! Large maps are halved (2 × 2 box filter, which keeps the mean radiance) until their texel
//! table fits one storage binding, with a warning naming the image.

use crate::render::scene_data::alias_table;
use crate::scene::luminance;
use anyhow::{bail, Context, Result};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use std::f64::consts::PI;
use std::path::Path;

/// What lights the scene from outside.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    pub source: EnvSource,
    /// Multiplies the radiance (`--env-scale`).
    pub scale: f32,
    /// Turns the map about +Y by this many degrees (`--env-rotate`).
    pub rotate_degrees: f32,
    /// Camera rays that leave the scene see the environment (else they see black, while
    /// every other path is still lit by it).
    pub background: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub enum EnvSource {
    /// The same linear RGB radiance from every direction.
    Constant(Vec3),
    Map(EnvMap),
}

impl Environment {
    /// A uniform environment of radiance `color`, visible to the camera.
    pub fn constant(color: Vec3) -> Self {
        Environment {
            source: EnvSource::Constant(color),
            scale: 1.0,
            rotate_degrees: 0.0,
            background: true,
        }
    }

    /// The largest radiance component it emits (after the scale).
    pub fn max_radiance(&self) -> f32 {
        let m = match &self.source {
            EnvSource::Constant(c) => c.max_element(),
            EnvSource::Map(m) => m.texels.iter().fold(0.0f32, |a, t| a.max(t.max_element())),
        };
        m * self.scale
    }

    pub fn map(&self) -> Option<&EnvMap> {
        match &self.source {
            EnvSource::Map(m) => Some(m),
            EnvSource::Constant(_) => None,
        }
    }

    /// Rotation about +Y in radians.
    pub fn rotation(&self) -> f32 {
        self.rotate_degrees.to_radians()
    }

    /// Radiance arriving from direction `d` (unit; the direction the light travels is −d).
    pub fn radiance(&self, d: Vec3) -> Vec3 {
        self.scale
            * match &self.source {
                EnvSource::Constant(c) => *c,
                EnvSource::Map(m) => m.texels[m.texel_of(d, self.rotation())],
            }
    }

    /// The texel table the kernels sample, for a map (`None` for a constant environment):
    /// radiance times the scale, divided by the render's `radiance_scale`; halved (with a
    /// warning naming the map and `device`) until it has at most `max_texels`; with the map's
    /// power for the light choice over a scene of bounding radius `radius`, `None` for a black
    /// map, which is never sampled.
    pub fn gpu_table(
        &self,
        max_texels: u64,
        radiance_scale: f64,
        radius: f32,
        device: &str,
    ) -> Option<EnvTable> {
        let map = self.map()?;
        let fitted;
        let map = if map.texels.len() as u64 > max_texels {
            let mut m = map.clone();
            let halved = m.fit(max_texels);
            log::warn!(
                "environment {}: {}×{} texels do not fit one storage binding of {device}; \
                 halved {halved}× to {}×{}",
                m.name,
                map.width,
                map.height,
                m.width,
                m.height
            );
            fitted = m;
            &fitted
        } else {
            map
        };
        let texels = map.gpu_texels((self.scale as f64 / radiance_scale) as f32);
        let power = texels
            .iter()
            .any(|t| t.pmf > 0.0)
            .then(|| power(self, radius));
        Some(EnvTable {
            texels,
            width: map.width,
            height: map.height,
            power,
        })
    }

    /// A short description for messages: `constant (1, 1, 1)` or the map's name and size.
    pub fn describe(&self) -> String {
        let what = match &self.source {
            EnvSource::Constant(c) => format!("constant radiance ({}, {}, {})", c.x, c.y, c.z),
            EnvSource::Map(m) => format!("{} ({}×{})", m.name, m.width, m.height),
        };
        if self.scale != 1.0 {
            format!("{what} × {}", self.scale)
        } else {
            what
        }
    }
}

/// An equirectangular radiance map, linear RGB, rows from the top (+Y).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvMap {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
}

/// What the kernels get of a map: its texel table and size, and its power (see
/// [`Environment::gpu_table`]).
pub struct EnvTable {
    pub texels: Vec<GpuEnvTexel>,
    pub width: u32,
    pub height: u32,
    pub power: Option<f64>,
}

/// One texel as the kernels read it: radiance, its sampling probability and its alias-table
/// entry. Twin of `EnvTexel` in shaders/light/environment.wgsl (tests/layout.rs).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuEnvTexel {
    pub radiance: [f32; 3],
    /// Probability that sampling picks this texel.
    pub pmf: f32,
    /// Alias method: keep this texel when the second uniform is below `threshold`.
    pub threshold: f32,
    pub alias_index: u32,
    pub pad_a: u32,
    pub pad_b: u32,
}

/// Most texels of one map: its table must fit one storage binding (and lavapipe's is 128 MiB,
/// 4 M texels of 32 bytes).
pub fn max_texels(binding_bytes: u64) -> u64 {
    binding_bytes / std::mem::size_of::<GpuEnvTexel>() as u64
}

/// Largest side of a map pathlab reads; beyond it the file is refused before decoding.
pub const MAX_SIDE: u32 = 32_768;

/// Most texels of a map pathlab decodes (2^26: 768 MiB of f32 RGB), and the most texels per
/// byte of the file (no image format compresses radiance 2048:1; a header that claims more is
/// refused before anything is allocated).
pub const MAX_TEXELS: u64 = 1 << 26;
pub const MAX_TEXELS_PER_BYTE: u64 = 2048;

impl EnvMap {
    /// Reads a Radiance `.hdr` or OpenEXR `.exr` file (its first RGB(A) layer).
    pub fn load(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let name = path.display().to_string();
        let map = match ext.as_deref() {
            Some("hdr") => Self::load_hdr(path),
            Some("exr") => Self::load_exr(path),
            _ => bail!("--env {name}: expected a .hdr or .exr image, or a colour via --env-color"),
        }
        .with_context(|| format!("--env {name}"))?;
        if let Some((i, t)) = map
            .texels
            .iter()
            .enumerate()
            .find(|(_, t)| !t.is_finite() || t.min_element() < 0.0)
        {
            bail!(
                "--env {name}: texel {} (column {}, row {}) is {t}: radiance must be finite and \
                 not negative",
                i,
                i as u32 % map.width,
                i as u32 / map.width
            );
        }
        Ok(map)
    }

    /// Refuses a declared size before decoding: sides, texel count, texels per byte of the file.
    fn checked_size(width: u32, height: u32, path: &Path) -> Result<()> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            bail!("image size {width}×{height}: each side must be 1 to {MAX_SIDE} texels");
        }
        let texels = width as u64 * height as u64;
        if texels > MAX_TEXELS {
            bail!("image size {width}×{height}: at most {MAX_TEXELS} texels");
        }
        let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        if texels > bytes.saturating_mul(MAX_TEXELS_PER_BYTE) {
            bail!(
                "image size {width}×{height} declared by a file of {bytes} bytes: more than \
                 {MAX_TEXELS_PER_BYTE} texels per byte, the header is corrupt"
            );
        }
        Ok(())
    }

    fn load_hdr(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).context("cannot open it")?;
        let decoder = image::codecs::hdr::HdrDecoder::new(std::io::BufReader::new(file))
            .context("not a Radiance HDR image")?;
        let meta = decoder.metadata();
        Self::checked_size(meta.width, meta.height, path)?;
        let img = image::DynamicImage::from_decoder(decoder).context("cannot decode it")?;
        let rgb = img.to_rgb32f();
        Ok(EnvMap {
            name: path.display().to_string(),
            width: rgb.width(),
            height: rgb.height(),
            texels: rgb.pixels().map(|p| Vec3::from_array(p.0)).collect(),
        })
    }

    fn load_exr(path: &Path) -> Result<Self> {
        use exr::prelude::*;
        let meta = MetaData::read_from_file(path, false).context("not an OpenEXR image")?;
        let header = meta.headers.first().context("no layer")?;
        let size = header.layer_size;
        let side = |v: usize| u32::try_from(v).unwrap_or(u32::MAX);
        Self::checked_size(side(size.width()), side(size.height()), path)?;
        let image = read_first_rgba_layer_from_file(
            path,
            |res, _| (vec![Vec3::ZERO; res.width() * res.height()], res.width()),
            |(texels, width): &mut (Vec<Vec3>, usize), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                texels[pos.y() * *width + pos.x()] = Vec3::new(r, g, b);
            },
        )
        .context("cannot decode its RGB layer")?;
        let (texels, width) = image.layer_data.channel_data.pixels;
        Ok(EnvMap {
            name: path.display().to_string(),
            width: width as u32,
            height: (texels.len() / width.max(1)) as u32,
            texels,
        })
    }

    /// Halves the map (2 × 2 box filter; an odd last row or column is averaged alone) until it
    /// has at most `max` texels, returning how many times it did.
    pub fn fit(&mut self, max: u64) -> u32 {
        let mut times = 0;
        while self.texels.len() as u64 > max && (self.width > 1 || self.height > 1) {
            let (w, h) = (self.width.div_ceil(2), self.height.div_ceil(2));
            let mut out = vec![Vec3::ZERO; (w * h) as usize];
            for y in 0..h {
                for x in 0..w {
                    let mut sum = Vec3::ZERO;
                    let mut n = 0.0;
                    for (sx, sy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (ix, iy) = (2 * x + sx, 2 * y + sy);
                        if ix < self.width && iy < self.height {
                            sum += self.texels[(iy * self.width + ix) as usize];
                            n += 1.0;
                        }
                    }
                    out[(y * w + x) as usize] = sum / n;
                }
            }
            self.width = w;
            self.height = h;
            self.texels = out;
            times += 1;
        }
        times
    }

    /// The texel that direction `d` sees, with the map turned by `rotation` radians about +Y.
    pub fn texel_of(&self, d: Vec3, rotation: f32) -> usize {
        let (u, v) = direction_to_uv(d, rotation);
        let x = ((u * self.width as f32) as u32).min(self.width - 1);
        let y = ((v * self.height as f32) as u32).min(self.height - 1);
        (y * self.width + x) as usize
    }

    /// Sampling weights: luminance × sin θ at each row's centre.
    pub fn weights(&self) -> Vec<f64> {
        let (w, h) = (self.width as usize, self.height as usize);
        (0..w * h)
            .map(|i| {
                let theta = PI * ((i / w) as f64 + 0.5) / h as f64;
                (luminance(self.texels[i]) as f64).max(0.0) * theta.sin()
            })
            .collect()
    }

    /// The texel table the kernels sample (radiance times `scale`).
    pub fn gpu_texels(&self, scale: f32) -> Vec<GpuEnvTexel> {
        let weights = self.weights();
        let (threshold, alias, pmf) = alias_table(&weights);
        let total: f64 = weights.iter().sum();
        self.texels
            .iter()
            .enumerate()
            .map(|(i, t)| GpuEnvTexel {
                radiance: (*t * scale).to_array(),
                // A black map: nothing to sample (light selection skips it).
                pmf: if total > 0.0 { pmf[i] as f32 } else { 0.0 },
                threshold: threshold[i],
                alias_index: alias[i],
                pad_a: 0,
                pad_b: 0,
            })
            .collect()
    }

    /// Solid-angle density of sampling direction `d` (f64 reference for the tests).
    pub fn pdf(&self, d: Vec3, rotation: f32) -> f64 {
        let weights = self.weights();
        let total: f64 = weights.iter().sum();
        if total <= 0.0 {
            return 0.0;
        }
        let (_, v) = direction_to_uv(d, rotation);
        let sin_theta = (PI * v as f64).sin();
        if sin_theta <= 0.0 {
            return 0.0;
        }
        let p = weights[self.texel_of(d, rotation)] / total;
        p * (self.width as f64 * self.height as f64) / (2.0 * PI * PI * sin_theta)
    }
}

/// (u, v) in [0, 1)² of unit direction `d` on a map turned by `rotation` radians about +Y.
pub fn direction_to_uv(d: Vec3, rotation: f32) -> (f32, f32) {
    let theta = d.y.clamp(-1.0, 1.0).acos();
    let phi = d.z.atan2(d.x) + rotation;
    let tau = 2.0 * std::f32::consts::PI;
    let u = (phi / tau).rem_euclid(1.0);
    (if u >= 1.0 { 0.0 } else { u }, theta / std::f32::consts::PI)
}

/// The unit direction at (u, v) of a map turned by `rotation` radians about +Y.
pub fn uv_to_direction(u: f32, v: f32, rotation: f32) -> Vec3 {
    let theta = v * std::f32::consts::PI;
    let phi = u * 2.0 * std::f32::consts::PI - rotation;
    let s = theta.sin();
    Vec3::new(s * phi.cos(), theta.cos(), s * phi.sin())
}

/// The rough power of the environment as seen by a scene inside a sphere of radius `r`:
/// π · (π r²) · mean radiance (by luminance, solid-angle weighted for a map). Used only to
/// share next-event samples between the environment and the area lights.
pub fn power(env: &Environment, r: f32) -> f64 {
    let mean = match &env.source {
        EnvSource::Constant(c) => luminance(*c) as f64,
        EnvSource::Map(m) => {
            let w = m.weights();
            let sin_sum: f64 = (0..m.height as usize)
                .map(|j| (PI * (j as f64 + 0.5) / m.height as f64).sin())
                .sum::<f64>()
                * m.width as f64;
            w.iter().sum::<f64>() / sin_sum.max(1e-30)
        }
    };
    PI * PI * (r as f64) * (r as f64) * mean * env.scale as f64
}
