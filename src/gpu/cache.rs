//! Compiled kernels are cached across runs in two places under the user's cache folder
//! (`$PATHLAB_CACHE_DIR`, else `$XDG_CACHE_HOME/pathlab`, else `~/.cache/pathlab`):
//! - Mesa's shader cache (`mesa/`), which holds lavapipe's JIT output: the JIT runs at the first
//!   dispatch, so this is the cache that makes a second run start fast on lavapipe. It is only
//!   pointed somewhere stable, never disabled.
//! - wgpu's `PipelineCache` (`wgpu/`), where the adapter has the feature: the Vulkan pipeline
//!   cache, which hardware drivers fill at pipeline creation.

use std::path::PathBuf;

/// pathlab's cache folder, or `None` when no home or cache directory is known.
pub fn cache_dir() -> Option<PathBuf> {
    let env = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    env("PATHLAB_CACHE_DIR")
        .or_else(|| env("XDG_CACHE_HOME").map(|p| p.join("pathlab")))
        .or_else(|| env("HOME").map(|p| p.join(".cache").join("pathlab")))
}

/// Points Mesa's shader cache at `<cache>/mesa` unless the user chose a folder already. Call it
/// at the start of `main`, before any thread exists (it sets an environment variable).
pub fn configure_mesa_shader_cache() {
    if std::env::var_os("MESA_SHADER_CACHE_DIR").is_some() {
        return;
    }
    if let Some(dir) = cache_dir().map(|d| d.join("mesa")) {
        if std::fs::create_dir_all(&dir).is_ok() {
            std::env::set_var("MESA_SHADER_CACHE_DIR", dir);
        }
    }
}

/// Turns off the Vulkan loader's implicit Mesa device-select layer (`NODEVICE_SELECT=1`, the
/// layer's own switch) unless the user set that variable. pathlab picks its adapter itself
/// (`--adapter`, `PATHLAB_ADAPTER`), and on a headless machine the layer probes Wayland and prints
/// `error: XDG_RUNTIME_DIR is invalid or not set in the environment.` twice on every run, though
/// nothing is wrong. The preview window leaves it on. Call it at the start of `main`, before any
/// thread exists (it sets an environment variable).
pub fn quiet_headless_loader() {
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}

/// wgpu's pipeline cache with the file it is loaded from and saved to.
pub struct PipelineCacheFile {
    pub cache: wgpu::PipelineCache,
    path: PathBuf,
}

impl PipelineCacheFile {
    /// Opens (or starts) the cache for `adapter`, when the device has `PIPELINE_CACHE`.
    pub fn open(device: &wgpu::Device, info: &wgpu::AdapterInfo) -> Option<Self> {
        if !device.features().contains(wgpu::Features::PIPELINE_CACHE) {
            return None;
        }
        let key = wgpu::util::pipeline_cache_key(info)?;
        let path = cache_dir()?.join("wgpu").join(key);
        let data = std::fs::read(&path).ok();
        // SAFETY: the data was written by `get_data` of a cache with the same key (adapter
        // vendor and device); wgpu and the driver validate the header and fall back to an
        // empty cache when it does not match.
        let cache = unsafe {
            device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                label: Some("pathlab pipeline cache"),
                data: data.as_deref(),
                fallback: true,
            })
        };
        Some(PipelineCacheFile { cache, path })
    }

    /// Writes the cache back (to a temporary file of this process, then renamed, so that two
    /// processes saving at once each replace the file whole and the last one wins). Failure
    /// only costs a recompile next time, so it is logged, not returned.
    pub fn save(&self) {
        let Some(data) = self.cache.get_data() else {
            return;
        };
        let tmp = self
            .path
            .with_extension(format!("tmp-{}", std::process::id()));
        let result = self
            .path
            .parent()
            .map_or(Ok(()), std::fs::create_dir_all)
            .and_then(|_| std::fs::write(&tmp, &data))
            .and_then(|_| std::fs::rename(&tmp, &self.path));
        if let Err(e) = result {
            log::debug!(
                "could not save the pipeline cache {}: {e}",
                self.path.display()
            );
        }
    }
}
