//! Linear float EXR output with per-pixel error layers, and reading EXR files back.
//!
//! # File layout
//!
//! One single-part, scan-line, ZIP-compressed (lossless) EXR image, so that every EXR reader
//! opens it. Its channels, all 32-bit float unless said otherwise, are
//!
//! | channel                                  | content                                        |
//! |------------------------------------------|------------------------------------------------|
//! | `R`, `G`, `B`                            | sample mean (the default layer viewers show)   |
//! | `variance.R`, `variance.G`, `variance.B` | unbiased variance of one sample                |
//! | `stderr.R`, `stderr.G`, `stderr.B`       | standard error of the mean, sqrt(variance / n) |
//! | `variance.Y`, `stderr.Y`                 | the same of the per-sample luminance           |
//! | `spp`                                    | samples per pixel, 32-bit unsigned integer     |
//!
//! The dotted names are the standard OpenEXR layer convention, so viewers (tev, oiiotool, Nuke,
//! Blender) list `variance` and `stderr` as layers beside the default RGB. With fewer than two
//! samples per pixel there is no variance estimate and the two error layers are left out.
//! The luminance channels are of the luminance accumulated sample by sample, so they include
//! the covariances between colour channels that R, G and B alone cannot give (src/stats.rs):
//! they are what the per-pixel relative error and `pathlab diff` use. `spp` is each pixel's own
//! count, which differs between pixels after adaptive sampling; n in sqrt(variance / n) is that
//! count. An `spp` above u32::MAX saturates in the channel; the text attribute keeps the exact
//! (mean) count.
//!
//! # Attributes
//!
//! `spp` (the statistics' `n`), `seconds`, `seed`, `adapter` and `scene` ([`EXR_META_KEYS`])
//! and each of `ImageMeta::extra` are text attributes (UTF-8 bytes); numbers are written in
//! Rust's shortest round-trip notation so they read back exactly. The standard `software`
//! attribute names pathlab. Extra keys must not collide with these or with a standard EXR
//! attribute name.

use super::{sanitize, warn_non_finite, write_atomically, ImageMeta, OutputFormat};
use crate::stats::PixelStats;
use ::exr::meta::header::standard_names;
use ::exr::prelude::*;
use anyhow::Context;
use std::collections::BTreeMap;
use std::path::Path;

/// The text attributes that carry [`ImageMeta`]'s fixed fields, in the order written.
pub const EXR_META_KEYS: [&str; 5] = ["spp", "seconds", "seed", "adapter", "scene"];

/// An EXR image read back: the RGB mean, the optional pathlab layers and the text attributes.
#[derive(Debug, Clone, PartialEq)]
pub struct ExrImage {
    pub width: u32,
    pub height: u32,
    /// `R`, `G`, `B` (or `Y` copied to all three for a luminance-only file), row-major from the
    /// top, converted to f32 from whatever sample type the file uses.
    pub mean: Vec<[f32; 3]>,
    /// `variance.R/G/B`, if all three are present.
    pub variance: Option<Vec<[f32; 3]>>,
    /// `stderr.R/G/B`, if all three are present.
    pub std_error: Option<Vec<[f32; 3]>>,
    /// `variance.Y`: the per-sample variance of the luminance, if present.
    pub luminance_variance: Option<Vec<f32>>,
    /// The `spp` channel, if present.
    pub spp: Option<Vec<u32>>,
    /// Custom attributes of the layer: text values as written, and scalar numeric values
    /// (i32, f32, f64) formatted with `to_string`. Standard EXR attributes are not included.
    pub attributes: BTreeMap<String, String>,
}

impl ExrImage {
    /// The [`ImageMeta`] stored by [`write_exr`]; an error naming the first missing or malformed
    /// attribute. `extra` holds every other attribute, sorted by key.
    pub fn meta(&self) -> anyhow::Result<ImageMeta> {
        let get = |key: &str| {
            self.attributes
                .get(key)
                .with_context(|| format!("EXR image has no `{key}` attribute"))
        };
        let spp = get("spp")?;
        let seconds = get("seconds")?;
        let seed = get("seed")?;
        Ok(ImageMeta {
            spp: spp
                .parse()
                .with_context(|| format!("EXR attribute `spp` = `{spp}` is not an integer"))?,
            seconds: seconds.parse().with_context(|| {
                format!("EXR attribute `seconds` = `{seconds}` is not a number")
            })?,
            seed: seed
                .parse()
                .with_context(|| format!("EXR attribute `seed` = `{seed}` is not an integer"))?,
            adapter: get("adapter")?.clone(),
            scene: get("scene")?.clone(),
            extra: self
                .attributes
                .iter()
                .filter(|(key, _)| !EXR_META_KEYS.contains(&key.as_str()))
                .map(|(key, value)| (key.clone(), value.clone()))
                .collect(),
        })
    }
}

// Writing

/// Writes `stats` as a linear float EXR with error layers and `meta` attributes (see the module
/// documentation for the layout). Non-finite values are written as 0 and counted.
pub fn write_exr(path: &Path, stats: &PixelStats, meta: &ImageMeta) -> anyhow::Result<()> {
    anyhow::ensure!(
        OutputFormat::from_path(path)? == OutputFormat::Exr,
        "cannot write {}: write_exr needs a .exr path",
        path.display()
    );
    let (width, height) = (stats.width as usize, stats.height as usize);
    anyhow::ensure!(
        width > 0 && height > 0,
        "cannot write {}: image size {width}x{height} is empty",
        path.display()
    );
    let count = width * height;
    for (name, len) in [
        ("mean", stats.mean.len()),
        ("variance", stats.variance.len()),
        ("std_error", stats.std_error.len()),
        ("luminance variance", stats.luminance_variance.len()),
    ] {
        anyhow::ensure!(
            len == count,
            "cannot write {}: a {width}x{height} image needs {count} {name} values, got {len}",
            path.display()
        );
    }
    let attributes = layer_attributes(path, stats.n, meta)?;

    // Channels, one planar f32 vector each, non-finite values counted per layer.
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    let mut planar = |layer: &str, what: &str, data: &[[f32; 3]]| {
        let mut non_finite = 0u64;
        for (c, name) in ["R", "G", "B"].into_iter().enumerate() {
            let samples = data
                .iter()
                .map(|p| sanitize(p[c], &mut non_finite))
                .collect();
            let name = if layer.is_empty() {
                name.to_string()
            } else {
                format!("{layer}.{name}")
            };
            channels.push(AnyChannel::new(name.as_str(), FlatSamples::F32(samples)));
        }
        warn_non_finite(path, what, non_finite);
    };
    planar("", "mean", &stats.mean);
    if stats.has_error_estimate() {
        planar("variance", "variance", &stats.variance);
        planar("stderr", "standard error", &stats.std_error);
        let mut non_finite = 0u64;
        let variance: Vec<f32> = stats
            .luminance_variance
            .iter()
            .map(|&v| sanitize(v, &mut non_finite))
            .collect();
        let std_error: Vec<f32> = (0..count)
            .map(|i| {
                sanitize(
                    stats.luminance_variance_of_mean(i).sqrt() as f32,
                    &mut non_finite,
                )
            })
            .collect();
        warn_non_finite(path, "luminance variance", non_finite);
        channels.push(AnyChannel::new("variance.Y", FlatSamples::F32(variance)));
        channels.push(AnyChannel::new("stderr.Y", FlatSamples::F32(std_error)));
    }
    let spp = (0..count)
        .map(|i| u32::try_from(stats.count(i)).unwrap_or(u32::MAX))
        .collect();
    channels.push(AnyChannel::new("spp", FlatSamples::U32(spp)));

    let layer = Layer::new(
        (width, height),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(SmallVec::from_vec(channels)),
    );
    let image = Image::from_layer(layer);
    write_atomically(path, |writer| {
        image.write().to_buffered(writer)?;
        Ok(())
    })
}

/// A text attribute value holding the UTF-8 bytes of `text`.
fn text(text: &str) -> Text {
    Text::from_slice_unchecked(text.as_bytes())
}

/// Layer attributes carrying `meta`, with extra keys checked before anything is written.
///
/// The `spp` attribute is the `n` of the statistics being written, which is authoritative: a
/// different `meta.spp` is a caller's bookkeeping slip, warned about rather than allowed to make
/// the attribute disagree with the `spp` channel (or to throw away a finished render).
fn layer_attributes(path: &Path, n: u64, meta: &ImageMeta) -> anyhow::Result<LayerAttributes> {
    if meta.spp != n {
        log::warn!(
            "{}: metadata says {} spp but the statistics hold {n}; writing {n}",
            path.display(),
            meta.spp
        );
    }
    let mut attributes = LayerAttributes {
        software_name: Some(text(concat!("pathlab ", env!("CARGO_PKG_VERSION")))),
        ..LayerAttributes::default()
    };
    let fixed = [
        n.to_string(),
        meta.seconds.to_string(),
        meta.seed.to_string(),
        meta.adapter.clone(),
        meta.scene.clone(),
    ];
    for (key, value) in EXR_META_KEYS.iter().zip(&fixed) {
        attributes
            .other
            .insert(text(key), AttributeValue::Text(text(value)));
    }
    for (key, value) in &meta.extra {
        let problem = if key.is_empty() {
            Some("is empty")
        } else if key.len() > 255 {
            Some("is longer than 255 bytes")
        } else if key.as_bytes().contains(&0) {
            Some("contains a NUL byte")
        } else if EXR_META_KEYS.contains(&key.as_str()) {
            Some("is one of pathlab's own attributes")
        } else if standard_names::ALL.contains(&key.as_bytes()) {
            Some("is a standard EXR attribute name")
        } else if attributes.other.contains_key(&text(key)) {
            Some("appears twice")
        } else {
            None
        };
        if let Some(problem) = problem {
            anyhow::bail!(
                "cannot write {}: metadata key `{key}` {problem}",
                path.display()
            );
        }
        attributes
            .other
            .insert(text(key), AttributeValue::Text(text(value)));
    }
    Ok(attributes)
}

// Reading

/// The channel of `layer` named exactly `name`.
fn find<'l>(
    layer: &'l Layer<AnyChannels<FlatSamples>>,
    name: &str,
) -> Option<&'l AnyChannel<FlatSamples>> {
    layer
        .channel_data
        .list
        .iter()
        .find(|channel| channel.name.eq(name))
}

/// Reads an EXR file: the first layer with `R`, `G`, `B` (or `Y`) channels, the pathlab error
/// layers and `spp` channel where present, and the layer's custom attributes.
pub fn read_exr(path: &Path) -> anyhow::Result<ExrImage> {
    let bytes =
        std::fs::read(path).with_context(|| format!("cannot read EXR image {}", path.display()))?;
    read_exr_bytes(&bytes, &path.display().to_string())
}

/// The most bytes of decoded samples an EXR file may declare per byte of file. Above what any
/// compression the `exr` crate reads achieves (deflate's 1032:1 for ZIP, stretched by 4/3 when
/// PXR24 widens 24-bit floats back to 32; RLE 64:1, B44A 32:3), so only headers whose pixel
/// data cannot be in the file are refused.
const MAX_EXPANSION: u64 = 2048;

/// Refuses headers that declare more pixel data than the file can hold, before the `exr` crate
/// allocates every channel of every layer at its full declared size (it does so before reading
/// a single chunk, so a 300-byte file could ask for terabytes).
fn check_declared_size(bytes: &[u8], file: &str) -> anyhow::Result<()> {
    let meta = ::exr::meta::MetaData::read_from_buffered(bytes, false)
        .with_context(|| format!("cannot read EXR image {file}"))?;
    let len = bytes.len() as u64;
    let budget = len.saturating_mul(MAX_EXPANSION);
    let mut total: u64 = 0;
    for (i, header) in meta.headers.iter().enumerate() {
        let layer = match &header.own_attributes.layer_name {
            Some(name) => format!("layer {i} (\"{name}\")"),
            None => format!("layer {i}"),
        };
        let (width, height) = (header.layer_size.width(), header.layer_size.height());
        // Every chunk has an 8-byte entry in the offset table.
        let table = (header.chunk_count as u64).saturating_mul(8);
        anyhow::ensure!(
            table <= len,
            "EXR image {file}: {layer}: its {width}x{height} data window needs {} chunks, whose \
             offset table alone would be {table} bytes, but the file has {len} bytes",
            header.chunk_count
        );
        let pixels = (width as u64).saturating_mul(height as u64);
        for channel in &header.channels.list {
            let size = channel.sample_type.bytes_per_sample() as u64;
            total = total.saturating_add(pixels.saturating_mul(size));
        }
        anyhow::ensure!(
            total <= budget,
            "EXR image {file}: {layer}: its {width}x{height} data window of {} channel(s) \
             brings the decoded samples to {total} bytes, more than a {len}-byte file can hold \
             (at most {MAX_EXPANSION} times its size)",
            header.channels.list.len()
        );
    }
    Ok(())
}

/// [`read_exr`] for an EXR file already in memory; `name` is the file name used in error
/// messages.
pub fn read_exr_bytes(bytes: &[u8], name: &str) -> anyhow::Result<ExrImage> {
    let file = name;
    check_declared_size(bytes, file)?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .with_context(|| format!("cannot read EXR image {file}"))?;

    let layer = image
        .layer_data
        .iter()
        .find(|layer| {
            ["R", "G", "B"]
                .iter()
                .all(|name| find(layer, name).is_some())
        })
        .or_else(|| {
            image
                .layer_data
                .iter()
                .find(|layer| find(layer, "Y").is_some())
        })
        .with_context(|| format!("EXR image {file} has no layer with R, G, B (or Y) channels"))?;

    let (width, height) = (layer.size.width(), layer.size.height());
    let count = width * height;
    let channel = |name: &str| -> anyhow::Result<Option<Vec<f32>>> {
        let Some(channel) = find(layer, name) else {
            return Ok(None);
        };
        let values: Vec<f32> = channel.sample_data.values_as_f32().collect();
        anyhow::ensure!(
            values.len() == count,
            "EXR image {file}: channel `{name}` has {} samples for {width}x{height} pixels \
             (subsampled channels are not supported)",
            values.len()
        );
        Ok(Some(values))
    };
    let rgb = |prefix: &str| -> anyhow::Result<Option<Vec<[f32; 3]>>> {
        let names = ["R", "G", "B"].map(|c| format!("{prefix}{c}"));
        let (Some(r), Some(g), Some(b)) = (
            channel(&names[0])?,
            channel(&names[1])?,
            channel(&names[2])?,
        ) else {
            return Ok(None);
        };
        Ok(Some((0..count).map(|i| [r[i], g[i], b[i]]).collect()))
    };

    let mean = match rgb("")? {
        Some(mean) => mean,
        None => channel("Y")?
            .unwrap_or_default()
            .into_iter()
            .map(|y| [y; 3])
            .collect(),
    };
    let spp = match find(layer, "spp") {
        Some(channel) => {
            let values: Vec<u32> = match &channel.sample_data {
                FlatSamples::U32(values) => values.clone(),
                other => other.values_as_f32().map(|v| v.max(0.0) as u32).collect(),
            };
            anyhow::ensure!(
                values.len() == count,
                "EXR image {file}: channel `spp` has {} samples for {width}x{height} pixels",
                values.len()
            );
            Some(values)
        }
        None => None,
    };

    let mut attributes = BTreeMap::new();
    for (key, value) in image.attributes.other.iter().chain(&layer.attributes.other) {
        let value = match value {
            AttributeValue::Text(text) => match std::str::from_utf8(text.bytes()) {
                Ok(utf8) => utf8.to_string(),
                Err(_) => text.chars().collect(),
            },
            AttributeValue::I32(v) => v.to_string(),
            AttributeValue::F32(v) => v.to_string(),
            AttributeValue::F64(v) => v.to_string(),
            _ => continue,
        };
        attributes.insert(String::from_utf8_lossy(key.bytes()).into_owned(), value);
    }

    Ok(ExrImage {
        width: u32::try_from(width)
            .with_context(|| format!("EXR image {file}: width {width} overflows u32"))?,
        height: u32::try_from(height)
            .with_context(|| format!("EXR image {file}: height {height} overflows u32"))?,
        mean,
        variance: rgb("variance.")?,
        std_error: rgb("stderr.")?,
        luminance_variance: channel("variance.Y")?,
        spp,
        attributes,
    })
}
