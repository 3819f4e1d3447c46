//! The render state file: what `render --checkpoint` writes, `render --resume` continues,
//! `render --samples A..B` produces for one shard and `pathlab merge` combines.
//!
//! ## Format, version 1 (all numbers little-endian)
//!
//! | bytes | what |
//! |---|---|
//! | 8 | magic `PLSTATE\n` |
//! | 4 | format version (u32, 1) |
//! | 4 | header length H (u32) |
//! | H | header, UTF-8 JSON ([`Header`]): the render's [`Identity`], the sample range `[begin, end)` it holds, the dropped-sample count and, when the GPU held samples not yet folded, their layout ([`Partial`]) |
//! | 72 × pixels | per pixel, row 0 first: Σx (R, G, B, luminance: 4 × f64), Σx² (4 × f64), sample count (u64) |
//! | 32 × slices × pixels | only with `partial`: the GPU's f32 sums since the last fold (slices × pixels × 4 f32), then its f32 sums of squares, in the accumulators' layout |
//! | 8 | checksum: 64-bit FNV-1a of every byte before it |
//!
//! The f64 sums are the host's totals of every fold so far; the f32 partial sums are what the GPU
//! held at the pass boundary the state was taken at, so a resumed render uploads them again and
//! continues with exactly the additions the uninterrupted render would have made: a resumed
//! render is bit for bit the uninterrupted one. [`fold_slices`] (the renderer's own fold) turns
//! the partial sums into f64 sums where a state is merged or written out.
//!
//! A file is written whole to a temporary file in the same folder, flushed to disk (`fsync`)
//! and renamed over the old one, so the file on disk is always a complete state, the previous or
//! the new; the checksum catches anything else (a torn copy, a flipped byte).

use super::{fold_slices, PreparedScene, RenderSettings, Renderer};
use crate::integrator::Estimator;
use crate::render::kernel::KernelFeatures;
use crate::scene::{Camera, Scene};
use crate::stats::PixelSums;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The first bytes of every state file.
pub const MAGIC: [u8; 8] = *b"PLSTATE\n";
/// The format version this pathlab writes and reads.
pub const VERSION: u32 = 1;
/// Default seconds between two checkpoints.
pub const DEFAULT_CHECKPOINT_SECONDS: f64 = 300.0;

/// Bytes per pixel of the f64 section: 4 sums, 4 sums of squares, one count.
const PIXEL_BYTES: u64 = 72;
/// Bytes of magic, version and header length.
const PREAMBLE: usize = 16;
/// Largest header accepted (a real one is under 2 KiB).
const MAX_HEADER: u32 = 1 << 20;

/// What makes two states parts of one render: states merge or resume only when every field
/// is equal.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity {
    /// 64-bit FNV-1a (hex) of the loaded scene's content: geometry, materials, textures,
    /// lights, environment, cameras and BSDF, not its file name.
    pub scene_hash: String,
    pub width: u32,
    pub height: u32,
    /// The camera the render looks through (position, direction, up, field of view).
    pub camera: String,
    /// Integrator and strategy (`Estimator::name`).
    pub integrator: String,
    pub sampler: String,
    pub max_depth: u32,
    /// Russian roulette from this depth; `None` off.
    pub rr_depth: Option<u32>,
    pub seed: u32,
    /// The sampler's planned samples per pixel (`total_spp` of the kernels) where the sampler
    /// places a planned number (stratified, lhs, sobol, …); 0 for samplers that ignore it.
    pub total_spp: u64,
    /// The pathlab version that rendered it.
    pub version: String,
    /// The kernel variant's features (BSDF, lights, textures, traversal, sampler).
    pub kernel: String,
}

impl Identity {
    /// The identity of a render of `prepared` through `camera` with `settings`, `estimator` and
    /// the kernel `features`, whose sampler plans `total` samples per pixel (`None`: unplanned).
    pub fn of(
        prepared: &PreparedScene,
        camera: &Camera,
        settings: &RenderSettings,
        estimator: Estimator,
        features: &KernelFeatures,
        total: Option<u64>,
    ) -> Identity {
        Identity {
            scene_hash: format!("{:016x}", scene_hash(&prepared.scene)),
            width: settings.width,
            height: settings.height,
            camera: format!(
                "position {:?} forward {:?} up {:?} yfov {:?}",
                camera.position.to_array(),
                camera.forward.to_array(),
                camera.up.to_array(),
                camera.yfov
            ),
            integrator: estimator.name(),
            sampler: settings.sampler.name().to_string(),
            max_depth: settings.max_depth,
            rr_depth: settings.rr_depth,
            seed: settings.seed,
            total_spp: if settings.sampler.needs_total() {
                total.unwrap_or(0)
            } else {
                0
            },
            version: env!("CARGO_PKG_VERSION").to_string(),
            kernel: format!("{features:?}"),
        }
    }

    /// The fields that differ from `other`'s: (name, this value, other's value).
    pub fn differences(&self, other: &Identity) -> Vec<(String, String, String)> {
        let (serde_json::Value::Object(a), serde_json::Value::Object(b)) = (
            serde_json::to_value(self).unwrap_or_default(),
            serde_json::to_value(other).unwrap_or_default(),
        ) else {
            return vec![];
        };
        a.iter()
            .filter(|(k, v)| b.get(*k) != Some(v))
            .map(|(k, v)| {
                let w = b.get(k).map_or("(none)".to_string(), |w| w.to_string());
                (k.clone(), v.to_string(), w)
            })
            .collect()
    }

    /// Refuses `other` (read from `other_file`) unless it is this render (of `this_file`), naming
    /// both files and the first field that differs.
    pub fn check_same(&self, this_file: &str, other: &Identity, other_file: &str) -> Result<()> {
        let differences = self.differences(other);
        if !differences.is_empty() {
            let list: Vec<String> = differences
                .iter()
                .map(|(field, a, b)| format!("{field} ({this_file}: {a}, {other_file}: {b})"))
                .collect();
            bail!(
                "{other_file} is not part of the same render as {this_file}: {} differ{}",
                list.join(", "),
                if list.len() == 1 { "s" } else { "" }
            );
        }
        Ok(())
    }
}

/// The GPU's unfolded f32 sums a state holds (see the module header).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Partial {
    /// Sample slices of the accumulators (copies of the image).
    pub slices: u32,
    /// The pixel-major kernel layout (passes of under 8 samples per pixel).
    pub pixel_major: bool,
    /// Samples per pixel in the partial sums.
    pub unfolded: u64,
    /// f32 additions each slice's entries received since the last fold.
    pub additions: Vec<u32>,
    /// The factor the f32 sums are multiplied by when folded (squares: its square).
    pub radiance_scale: f64,
}

/// The JSON header of a state file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    pub identity: Identity,
    /// The scene's name (its file), for messages only: not part of the identity.
    pub scene: String,
    /// The samples of every pixel it holds: indices `begin..end`.
    pub begin: u64,
    pub end: u64,
    /// Non-finite samples the kernels dropped over that range.
    pub dropped_samples: u64,
    pub partial: Option<Partial>,
}

/// The GPU's f32 sums and sums of squares (slices × pixels entries each).
pub type GpuSums = (Vec<[f32; 4]>, Vec<[f32; 4]>);

/// A render state in memory: the header, the folded f64 sums and any unfolded f32 sums.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderState {
    pub header: Header,
    /// Everything folded so far (`n` = samples in them).
    pub sums: PixelSums,
    /// With `header.partial`: the GPU's f32 sums and sums of squares (slices × pixels).
    pub partial_sums: Option<GpuSums>,
}

/// 64-bit FNV-1a, fed in pieces.
#[derive(Clone, Copy)]
pub struct Fnv1a(pub u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    pub fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

impl std::fmt::Write for Fnv1a {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        self.update(s.as_bytes());
        Ok(())
    }
}

/// FNV-1a of the scene's content: every field the kernels or the loader's result depend on
/// (Rust's `Debug` form of floats is exact and round-trips), the name and the loader's warnings
/// left out, so the same content under another path hashes the same.
pub fn scene_hash(scene: &Scene) -> u64 {
    use std::fmt::Write;
    let mut h = Fnv1a::default();
    let Scene {
        name: _,
        warnings: _,
        positions,
        normals,
        texcoords,
        texcoords1,
        colors,
        tangents,
        material_ids,
        materials,
        textures,
        images,
        cameras,
        punctual_lights,
        area_lights,
        origin,
        environment,
        bsdf,
    } = scene; // no `..`: a new field of Scene must be added here (or named as left out)
    let _ = write!(
        h,
        "{positions:?}{normals:?}{texcoords:?}{texcoords1:?}{colors:?}{tangents:?}\
         {material_ids:?}{materials:?}{textures:?}{images:?}{cameras:?}{punctual_lights:?}\
         {area_lights:?}{origin:?}{environment:?}{bsdf:?}"
    );
    h.0
}

/// The per-pixel sample counts of `sums`, as the file stores them (each pixel's own count);
/// this and [`sums_from_counts`] are the one place that maps between the two.
fn pixel_counts(sums: &PixelSums) -> Vec<u64> {
    (0..sums.sum.len()).map(|i| sums.count(i)).collect()
}

/// Sums from the file's per-pixel rows: equal counts give a uniform render's sums, unequal
/// ones (an adaptive render's) keep each pixel's own.
fn sums_from_counts(
    width: u32,
    height: u32,
    sum: Vec<[f64; 4]>,
    sum_sq: Vec<[f64; 4]>,
    counts: &[u64],
) -> Result<PixelSums> {
    let mut sums = PixelSums::new(width, height, 0, sum, sum_sq)?;
    anyhow::ensure!(
        counts.len() == sums.sum.len(),
        "{} sample counts for {} pixels",
        counts.len(),
        sums.sum.len()
    );
    sums.add_counts(counts);
    Ok(sums)
}

fn f64s(bytes: &[u8]) -> impl Iterator<Item = f64> + '_ {
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap_or_default()))
}

fn f32x4s(bytes: &[u8]) -> Vec<[f32; 4]> {
    bytes
        .chunks_exact(16)
        .map(|c| {
            std::array::from_fn(|k| {
                f32::from_le_bytes([c[4 * k], c[4 * k + 1], c[4 * k + 2], c[4 * k + 3]])
            })
        })
        .collect()
}

impl RenderState {
    /// The file's bytes, checksum included.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let header = serde_json::to_vec(&self.header)?;
        let pixels = self.sums.sum.len();
        let partial_len = self.partial_sums.as_ref().map_or(0, |(s, _)| s.len());
        let mut out =
            Vec::with_capacity(PREAMBLE + header.len() + pixels * 72 + partial_len * 32 + 8);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        let counts = pixel_counts(&self.sums);
        for ((s, q), c) in self.sums.sum.iter().zip(&self.sums.sum_sq).zip(&counts) {
            for v in s.iter().chain(q) {
                out.extend_from_slice(&v.to_le_bytes());
            }
            out.extend_from_slice(&c.to_le_bytes());
        }
        if let Some((s, q)) = &self.partial_sums {
            for v in s.iter().chain(q).flatten() {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        let mut h = Fnv1a::default();
        h.update(&out);
        out.extend_from_slice(&h.0.to_le_bytes());
        Ok(out)
    }

    /// Parses a state file's bytes; `name` (the file) is in every error.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<RenderState> {
        let len = bytes.len();
        let prefix = len.min(MAGIC.len());
        if bytes[..prefix] != MAGIC[..prefix] || len == 0 {
            bail!("{name} is not a pathlab render state (it does not start with {MAGIC:?})");
        }
        if len < PREAMBLE + 8 {
            bail!("{name} is truncated: {len} bytes, shorter than a state file's fixed parts");
        }
        let word = |at: usize| {
            u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
        };
        let version = word(8);
        if version != VERSION {
            bail!(
                "{name} is a render state of format version {version}; this pathlab reads \
                 version {VERSION}"
            );
        }
        let header_len = word(12);
        if header_len > MAX_HEADER || PREAMBLE + header_len as usize + 8 > len {
            bail!(
                "{name} is truncated or corrupt: its header length {header_len} does not fit in \
                 its {len} bytes"
            );
        }
        let body_at = PREAMBLE + header_len as usize;
        let header: Option<Header> = serde_json::from_slice(&bytes[PREAMBLE..body_at]).ok();
        let expected = header
            .as_ref()
            .and_then(expected_len)
            .map(|b| body_at as u64 + b + 8);
        let mut h = Fnv1a::default();
        h.update(&bytes[..len - 8]);
        let stored = u64::from_le_bytes(bytes[len - 8..].try_into().unwrap_or_default());
        match (header, expected) {
            (Some(_), Some(e)) if e != len as u64 => {
                bail!("{name} is truncated or corrupt: {len} bytes, its header declares {e}")
            }
            _ if h.0 != stored => bail!(
                "{name} is corrupt: its checksum does not match its content (stored {stored:016x}, \
                 computed {:016x})",
                h.0
            ),
            (None, _) => bail!("{name} is corrupt: its header is not a valid state header"),
            (Some(_), None) => bail!("{name} is corrupt: its header declares an impossible size"),
            (Some(header), Some(_)) => {
                let header: Header = header;
                Self::parse_body(header, &bytes[body_at..len - 8]).with_context(|| name.to_string())
            }
        }
    }

    fn parse_body(header: Header, body: &[u8]) -> Result<RenderState> {
        let (w, h) = (header.identity.width, header.identity.height);
        let pixels = w as usize * h as usize;
        let (rows, rest) = body.split_at(pixels * PIXEL_BYTES as usize);
        let mut sum = Vec::with_capacity(pixels);
        let mut sum_sq = Vec::with_capacity(pixels);
        let mut counts = Vec::with_capacity(pixels);
        for row in rows.chunks_exact(PIXEL_BYTES as usize) {
            let v: Vec<f64> = f64s(&row[..64]).collect();
            sum.push([v[0], v[1], v[2], v[3]]);
            sum_sq.push([v[4], v[5], v[6], v[7]]);
            counts.push(u64::from_le_bytes(row[64..].try_into().unwrap_or_default()));
        }
        let sums = sums_from_counts(w, h, sum, sum_sq, &counts)?;
        let held = sums.n + header.partial.as_ref().map_or(0, |p| p.unfolded);
        // Fewer samples than the range spans: a merge with --allow-gaps.
        if header.end < header.begin || header.end - header.begin < held {
            bail!(
                "its sample range {}..{} does not match the {} samples per pixel it holds",
                header.begin,
                header.end,
                held
            );
        }
        let partial_sums = header.partial.as_ref().map(|_| {
            let (s, q) = rest.split_at(rest.len() / 2);
            (f32x4s(s), f32x4s(q))
        });
        Ok(RenderState {
            header,
            sums,
            partial_sums,
        })
    }

    /// Reads and checks a state file.
    pub fn read(path: &Path) -> Result<RenderState> {
        let name = path.display().to_string();
        let bytes =
            std::fs::read(path).with_context(|| format!("cannot read the render state {name}"))?;
        Self::from_bytes(&bytes, &name)
    }

    /// Writes the state to `path` atomically: a temporary file in the same folder, flushed to
    /// disk, renamed over `path`, and the folder flushed.
    pub fn write(&self, path: &Path) -> Result<()> {
        use std::io::Write;
        let bytes = self.to_bytes()?;
        crate::output::write_atomically(path, |w| Ok(w.write_all(&bytes)?))
            .with_context(|| format!("cannot write the render state {}", path.display()))
    }

    /// Samples per pixel it holds.
    pub fn samples(&self) -> u64 {
        self.header.end - self.header.begin
    }

    /// Folds any partial f32 sums into the f64 sums (the renderer's fold, slice by slice).
    pub fn fold_partial(&mut self) {
        if let (Some(p), Some((s, q))) = (self.header.partial.take(), self.partial_sums.take()) {
            fold_slices(
                &mut self.sums,
                &s,
                &q,
                p.slices,
                p.radiance_scale,
                p.unfolded,
            );
        }
    }
}

/// Bytes after the header that a header declares (`None`: impossible sizes).
fn expected_len(h: &Header) -> Option<u64> {
    let pixels = (h.identity.width as u64).checked_mul(h.identity.height as u64)?;
    let rows = pixels.checked_mul(PIXEL_BYTES)?;
    let partial = match &h.partial {
        Some(p) => {
            if p.additions.len() != p.slices as usize {
                return None;
            }
            pixels.checked_mul(p.slices as u64)?.checked_mul(32)?
        }
        None => 0,
    };
    rows.checked_add(partial)
}

/// A probe file beside `path` for [`check_writable`].
fn probe_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or("state".into(), |n| n.to_string_lossy().into_owned());
    crate::output::parent_dir(path).join(format!(".{name}.probe-{}", std::process::id()))
}

/// Refuses, before anything is rendered, a state path (`option` names it) whose folder is
/// missing or cannot be written, or that is a folder.
pub fn check_writable(path: &Path, option: &str) -> Result<()> {
    let dir = crate::output::parent_dir(path);
    if !dir.is_dir() {
        bail!(
            "{option} {}: the folder {} does not exist (create it first)",
            path.display(),
            dir.display()
        );
    }
    if path.is_dir() {
        bail!("{option} {}: is a folder, not a file", path.display());
    }
    let probe = probe_path(path);
    std::fs::write(&probe, b"").with_context(|| {
        format!(
            "{option} {}: cannot write in {}",
            path.display(),
            dir.display()
        )
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Writes a state every `every` (at the first pass boundary after it elapsed) while a render
/// runs.
pub struct Checkpointer {
    pub path: PathBuf,
    pub every: Duration,
    pub identity: Identity,
    pub scene: String,
    last: Instant,
    /// States written so far.
    pub written: u64,
    /// A write that fails warns and the render goes on (`--checkpoint-keep-going`), instead of
    /// ending it.
    pub keep_going: bool,
}

impl Checkpointer {
    pub fn new(path: PathBuf, every: Duration, identity: Identity, scene: String) -> Self {
        Checkpointer {
            path,
            every,
            identity,
            scene,
            last: Instant::now(),
            written: 0,
            keep_going: false,
        }
    }

    /// Writes `renderer`'s state now.
    pub fn write(&mut self, renderer: &Renderer) -> Result<()> {
        let t = Instant::now();
        let state = renderer.state(&self.identity, &self.scene)?;
        state.write(&self.path)?;
        log::info!(
            "checkpoint {}: samples {}..{} in {:.3} s",
            self.path.display(),
            state.header.begin,
            state.header.end,
            t.elapsed().as_secs_f64()
        );
        self.written += 1;
        self.last = Instant::now();
        Ok(())
    }

    /// [`Checkpointer::write`], where a failure ends the render unless `keep_going`, which
    /// warns instead; whether the state was written.
    pub fn write_or_warn(&mut self, renderer: &Renderer) -> Result<bool> {
        match self.write(renderer) {
            Ok(()) => Ok(true),
            Err(e) if self.keep_going => {
                log::warn!("{e:#}; the render goes on (--checkpoint-keep-going)");
                self.last = Instant::now();
                Ok(false)
            }
            Err(e) => Err(e.context(
                "the checkpoint failed, so the render stops (--checkpoint-keep-going renders on \
                 without it)",
            )),
        }
    }

    /// Called after each pass: writes when the interval has elapsed.
    pub(crate) fn after_pass(&mut self, renderer: &Renderer) -> Result<()> {
        if self.last.elapsed() >= self.every {
            self.write_or_warn(renderer)?;
        }
        Ok(())
    }
}

impl Renderer<'_> {
    /// Writes the state to the checkpoint file now, if there is one; returns its path (`None`
    /// also where the write failed and the checkpoint keeps going).
    pub fn write_checkpoint(&mut self) -> Result<Option<PathBuf>> {
        let Some(mut c) = self.checkpoint.take() else {
            return Ok(None);
        };
        let written = c.write_or_warn(self);
        let path = c.path.clone();
        self.checkpoint = Some(c);
        written.map(|w| w.then_some(path))
    }

    /// The render's state now, at a pass boundary: the folded totals and, when the GPU holds
    /// samples not yet folded, those f32 sums as they are (read, not cleared).
    pub fn state(&self, identity: &Identity, scene: &str) -> Result<RenderState> {
        let (partial, partial_sums) = if self.unfolded > 0 {
            let m = self.totals.sum.len() * self.slices as usize;
            let s = crate::gpu::util::read_pod(self.ctx, &self.accum[0], m)?;
            let q = crate::gpu::util::read_pod(self.ctx, &self.accum[1], m)?;
            (
                Some(Partial {
                    slices: self.slices,
                    pixel_major: self.pixel_major,
                    unfolded: self.unfolded,
                    additions: self.additions.clone(),
                    radiance_scale: self.radiance_scale,
                }),
                Some((s, q)),
            )
        } else {
            (None, None)
        };
        let c: Vec<u32> = crate::gpu::util::read_pod(self.ctx, &self.counters, 4)?;
        Ok(RenderState {
            header: Header {
                identity: identity.clone(),
                scene: scene.to_string(),
                begin: self.sample_begin,
                end: self.samples_done,
                dropped_samples: self.dropped + c[1] as u64,
                partial,
            },
            sums: self.totals.clone(),
            partial_sums,
        })
    }

    /// Continues from `state` (its identity already checked): its totals, its sample index and,
    /// where this renderer has the same accumulator layout, its unfolded GPU sums, so that the
    /// passes that follow add exactly what they would have added in one uninterrupted render.
    /// With another layout (another adapter's limits) the partial sums are folded first: the
    /// render then differs from an uninterrupted one by rounding only.
    pub fn resume_from(&mut self, mut state: RenderState) -> Result<()> {
        if self.samples_done != 0 || self.unfolded != 0 {
            bail!("internal: a render resumes only before its first pass");
        }
        let same_layout = state
            .header
            .partial
            .as_ref()
            .is_some_and(|p| p.slices == self.slices && p.pixel_major == self.pixel_major);
        if !same_layout && state.header.partial.is_some() {
            log::warn!(
                "the state's GPU sums were taken with another accumulator layout: folded first, \
                 so the result differs from an uninterrupted render by rounding"
            );
            state.fold_partial();
        }
        if let (Some(p), Some((s, q))) = (&state.header.partial, &state.partial_sums) {
            self.ctx
                .queue
                .write_buffer(&self.accum[0], 0, bytemuck::cast_slice(s));
            self.ctx
                .queue
                .write_buffer(&self.accum[1], 0, bytemuck::cast_slice(q));
            self.unfolded = p.unfolded;
            self.additions.clone_from(&p.additions);
        }
        self.totals = state.sums;
        self.sample_begin = state.header.begin;
        self.samples_done = state.header.end;
        self.dropped = state.header.dropped_samples;
        self.generation += 1;
        self.ctx.wait()
    }
}

/// A state read from a file, with the file's name for messages.
pub struct NamedState {
    pub name: String,
    pub state: RenderState,
}

/// Combines states of one render over disjoint sample ranges into the state of their union:
/// refuses other renders' states and overlapping ranges (naming the files), and gaps between
/// the ranges or short of the declared total unless `allow_gaps`. The shards are sorted by
/// range and added in f64 in that order, so any order of the arguments gives the same bytes.
pub fn merge(mut states: Vec<NamedState>, allow_gaps: bool) -> Result<RenderState> {
    if states.is_empty() {
        bail!("merge needs at least one render state");
    }
    let first = &states[0];
    for s in &states[1..] {
        first
            .state
            .header
            .identity
            .check_same(&first.name, &s.state.header.identity, &s.name)?;
    }
    states.sort_by_key(|s| (s.state.header.begin, s.state.header.end));
    let mut gaps = Vec::new();
    for pair in states.windows(2) {
        let (a, b) = (&pair[0], &pair[1]);
        let (ra, rb) = (&a.state.header, &b.state.header);
        if rb.begin < ra.end {
            bail!(
                "{} (samples {}..{}) and {} (samples {}..{}) overlap: a sample would be counted \
                 twice",
                a.name,
                ra.begin,
                ra.end,
                b.name,
                rb.begin,
                rb.end
            );
        }
        if rb.begin > ra.end {
            gaps.push(format!(
                "{}..{} (between {} and {})",
                ra.end, rb.begin, a.name, b.name
            ));
        }
    }
    let begin = states[0].state.header.begin;
    let end = states.last().map_or(0, |s| s.state.header.end);
    if begin > 0 {
        gaps.push(format!("0..{begin} (before {})", states[0].name));
    }
    let total = states[0].state.header.identity.total_spp;
    if total > end {
        gaps.push(format!(
            "{end}..{total} (after {}; the declared total is {total})",
            states.last().map_or("", |s| &s.name)
        ));
    }
    if !gaps.is_empty() {
        let list = gaps.join(", ");
        if !allow_gaps {
            bail!("the states leave samples out: {list} (--allow-gaps merges them anyway)");
        }
        log::warn!("the merged states leave samples out: {list}");
    }
    let id = states[0].state.header.clone();
    let mut merged = PixelSums::zeros(id.identity.width, id.identity.height);
    let mut dropped = 0;
    for s in &mut states {
        s.state.fold_partial();
        merged
            .merge(&s.state.sums)
            .with_context(|| s.name.clone())?;
        dropped += s.state.header.dropped_samples;
    }
    Ok(RenderState {
        header: Header {
            identity: id.identity,
            scene: id.scene,
            begin,
            end,
            dropped_samples: dropped,
            partial: None,
        },
        sums: merged,
        partial_sums: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn identity() -> Identity {
        Identity {
            scene_hash: "0123456789abcdef".into(),
            width: 3,
            height: 2,
            camera: "c".into(),
            integrator: "path".into(),
            sampler: "independent".into(),
            max_depth: 4,
            rr_depth: Some(3),
            seed: 1,
            total_spp: 0,
            version: "0".into(),
            kernel: "k".into(),
        }
    }

    /// A state of samples `begin..end` whose sums are made-up values of that range.
    fn state(begin: u64, end: u64, partial: bool) -> RenderState {
        let n = end - begin;
        let folded = if partial { n - 1 } else { n };
        let sum: Vec<[f64; 4]> = (0..6)
            .map(|i| [0.1 * i as f64 + begin as f64, 1.0 / 3.0, 2.5, end as f64])
            .collect();
        let sum_sq = sum.iter().map(|s| s.map(|x| x * x)).collect();
        let sums = PixelSums::new(3, 2, folded, sum, sum_sq).unwrap();
        let (partial, partial_sums) = if partial {
            let s = (0..12).map(|i| [i as f32 * 0.25; 4]).collect();
            let q = (0..12).map(|i| [i as f32; 4]).collect();
            let p = Partial {
                slices: 2,
                pixel_major: false,
                unfolded: 1,
                additions: vec![1, 0],
                radiance_scale: 0.5,
            };
            (Some(p), Some((s, q)))
        } else {
            (None, None)
        };
        RenderState {
            header: Header {
                identity: identity(),
                scene: "s".into(),
                begin,
                end,
                dropped_samples: begin,
                partial,
            },
            sums,
            partial_sums,
        }
    }

    fn named(s: RenderState, name: &str) -> NamedState {
        NamedState {
            name: name.into(),
            state: s,
        }
    }

    #[test]
    fn states_round_trip_and_every_damage_is_named() {
        for partial in [false, true] {
            let s = state(8, 24, partial);
            let bytes = s.to_bytes().unwrap();
            assert_eq!(RenderState::from_bytes(&bytes, "f").unwrap(), s);
            // Every truncation and every flipped byte is refused, never read as a state.
            for cut in [0, 7, 8, 20, bytes.len() / 2, bytes.len() - 1] {
                let e = RenderState::from_bytes(&bytes[..cut], "f.state").unwrap_err();
                assert!(format!("{e:#}").contains("f.state"), "{e:#}");
            }
            for at in (0..bytes.len()).step_by(7) {
                let mut b = bytes.clone();
                b[at] ^= 0x40;
                let e = RenderState::from_bytes(&b, "f.state").unwrap_err();
                assert!(format!("{e:#}").contains("f.state"), "byte {at}: {e:#}");
            }
        }
    }

    #[test]
    fn merge_is_independent_of_order_and_refuses_overlaps_and_other_renders() {
        let parts = [(0, 8), (8, 16), (16, 24)];
        let forward: Vec<NamedState> = parts
            .iter()
            .map(|&(a, b)| named(state(a, b, a == 8), &format!("{a}")))
            .collect();
        let backward: Vec<NamedState> = parts
            .iter()
            .rev()
            .map(|&(a, b)| named(state(a, b, a == 8), &format!("{a}")))
            .collect();
        let (m1, m2) = (
            merge(forward, false).unwrap(),
            merge(backward, false).unwrap(),
        );
        assert_eq!(m1.to_bytes().unwrap(), m2.to_bytes().unwrap());
        assert_eq!((m1.header.begin, m1.header.end, m1.sums.n), (0, 24, 24));
        assert_eq!(m1.header.dropped_samples, 8 + 16);
        let overlap = merge(
            vec![
                named(state(0, 8, false), "a"),
                named(state(4, 12, false), "b"),
            ],
            false,
        );
        let e = format!("{:#}", overlap.unwrap_err());
        assert!(
            e.contains("a (samples 0..8) and b (samples 4..12) overlap"),
            "{e}"
        );
        let gap = merge(
            vec![
                named(state(0, 8, false), "a"),
                named(state(16, 24, false), "b"),
            ],
            false,
        );
        assert!(format!("{:#}", gap.unwrap_err()).contains("8..16"));
        let mut other = state(8, 16, false);
        other.header.identity.max_depth = 5;
        let e = merge(
            vec![named(state(0, 8, false), "a"), named(other, "b")],
            false,
        )
        .unwrap_err();
        assert!(format!("{e:#}").contains("max_depth (a: 4, b: 5)"), "{e:#}");
    }
}
