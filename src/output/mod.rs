//! Image output: 8-bit sRGB PNG for looking at, linear float EXR with error layers for measuring.
//!
//! Every writer goes through one atomic-write helper: the file is written to a hidden temporary
//! file in the target directory and renamed over the target only once it is complete, so a
//! failed or interrupted write never leaves a truncated image behind. Paths are checked (known
//! extension, existing parent directory) before any byte is written.
//!
//! No NaN or infinity ever reaches a file: non-finite values are written as 0 and counted, and
//! the count is reported with `log::warn!`.

mod exr;
mod png;
pub mod tonemap;

pub use self::exr::{read_exr, read_exr_bytes, write_exr, ExrImage, EXR_META_KEYS};
pub use self::png::{
    encode_srgb8, linear_to_srgb, write_png, write_png_tonemapped, write_rgb8_png,
};
pub use self::tonemap::Tonemap;

use crate::stats::PixelStats;
use anyhow::Context;
use std::fs::{self, File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// What produced an image, stored as text attributes in EXR files.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ImageMeta {
    /// Samples per pixel.
    pub spp: u64,
    /// Render wall-clock time in seconds.
    pub seconds: f64,
    /// Base seed of the random number streams.
    pub seed: u64,
    /// GPU adapter description.
    pub adapter: String,
    /// Scene file or name.
    pub scene: String,
    /// Further key/value pairs (integrator, camera, …), each written as its own attribute.
    pub extra: Vec<(String, String)>,
}

/// An output file format, chosen by file extension (case-insensitive).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    Png,
    Exr,
}

impl OutputFormat {
    /// The format for `path`'s extension; an error naming the path for anything else.
    pub fn from_path(path: &Path) -> anyhow::Result<Self> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("png") => Ok(Self::Png),
            Some("exr") => Ok(Self::Exr),
            Some(other) => anyhow::bail!(
                "cannot write {}: unknown image extension `.{other}` (expected .png or .exr)",
                path.display()
            ),
            None => anyhow::bail!(
                "cannot write {}: no file extension (expected .png or .exr)",
                path.display()
            ),
        }
    }
}

/// Writes `stats` to every path, the format chosen by each path's extension.
///
/// PNG files get the mean at `exposure` stops through `tonemap` ([`write_png_tonemapped`]); EXR
/// files get the linear mean, error layers and `meta` ([`write_exr`]). All paths are checked
/// (extension, parent directory) before the first file is written, so a typo in the last path
/// writes nothing.
pub fn write_outputs(
    paths: &[PathBuf],
    stats: &PixelStats,
    meta: &ImageMeta,
    exposure: f32,
    tonemap: Tonemap,
) -> anyhow::Result<()> {
    let mut formats = Vec::with_capacity(paths.len());
    for path in paths {
        formats.push(OutputFormat::from_path(path)?);
        check_parent_dir(path)?;
    }
    for (path, format) in paths.iter().zip(formats) {
        match format {
            OutputFormat::Png => {
                write_png_tonemapped(
                    path,
                    stats.width,
                    stats.height,
                    &stats.mean,
                    exposure,
                    tonemap,
                )?;
            }
            OutputFormat::Exr => write_exr(path, stats, meta)?,
        }
        log::info!("wrote {}", path.display());
    }
    Ok(())
}

// Atomic file writing

/// The directory a file at `path` goes into ("." for a bare file name).
pub(crate) fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    }
}

/// An error naming `path` unless its parent directory exists.
fn check_parent_dir(path: &Path) -> anyhow::Result<()> {
    let dir = parent_dir(path);
    match fs::metadata(dir) {
        Ok(meta) if meta.is_dir() => Ok(()),
        Ok(_) => anyhow::bail!(
            "cannot write {}: {} is not a directory",
            path.display(),
            dir.display()
        ),
        Err(error) => anyhow::bail!(
            "cannot write {}: directory {} does not exist or is not accessible ({error})",
            path.display(),
            dir.display()
        ),
    }
}

/// Writes a file through `write` into a temporary sibling and renames it to `path` on success.
///
/// On any failure the temporary file is removed and the error names `path`; an existing file at
/// `path` is left untouched.
pub(crate) fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    check_parent_dir(path)?;
    let file_name = path
        .file_name()
        .with_context(|| format!("cannot write {}: the path has no file name", path.display()))?;
    let temp = parent_dir(path).join(format!(
        ".{}.{}-{}.tmp",
        file_name.to_string_lossy(),
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp)
        .with_context(|| {
            format!(
                "cannot write {}: cannot create {}",
                path.display(),
                temp.display()
            )
        })?;
    let result = (|| {
        let mut writer = BufWriter::new(file);
        write(&mut writer)?;
        let file = writer.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        fs::rename(&temp, path)?;
        // The rename survives a crash once the folder is flushed too (not possible on every
        // platform: a failure here is ignored).
        if let Ok(dir) = File::open(parent_dir(path)) {
            let _ = dir.sync_all();
        }
        Ok(())
    })();
    result.map_err(|error: anyhow::Error| {
        let _ = fs::remove_file(&temp);
        error.context(format!("cannot write {}", path.display()))
    })
}

// Non-finite values

/// Replaces non-finite values by 0 and returns how many there were.
pub(crate) fn sanitize(value: f32, count: &mut u64) -> f32 {
    if value.is_finite() {
        value
    } else {
        *count += 1;
        0.0
    }
}

/// Logs a warning if `count` values of `what` in `path` were non-finite.
pub(crate) fn warn_non_finite(path: &Path, what: &str, count: u64) {
    if count > 0 {
        log::warn!(
            "{}: {count} non-finite {what} values written as 0",
            path.display()
        );
    }
}
