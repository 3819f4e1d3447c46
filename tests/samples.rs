//! Every Khronos glTF sample model kept in tests/data (licences in tests/data/LICENSES.md)
//! renders as `pathlab render` would without options: with its own lights, or with the default
//! uniform white environment when it has none. Each image must be free of NaN/Inf samples and
//! not black (image mean luminance above 1% of the sky's radiance 1: every model here covers a
//! fair part of the frame, and the sky pixels alone are 1).

mod common;

use pathlab::integrator::Estimator;
use pathlab::render::RenderSettings;
use std::path::{Path, PathBuf};

fn models() -> Vec<PathBuf> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let mut out = Vec::new();
    for model in std::fs::read_dir(&data).unwrap().flatten() {
        let name = model.file_name().to_string_lossy().to_string();
        // Our own fixtures and broken files live beside the samples.
        if !model.path().is_dir() || ["bad", "fixtures", "fuzz", "golden"].contains(&name.as_str())
        {
            continue;
        }
        for variant in std::fs::read_dir(model.path()).unwrap().flatten() {
            for file in std::fs::read_dir(variant.path())
                .into_iter()
                .flatten()
                .flatten()
            {
                let p = file.path();
                if matches!(p.extension().and_then(|e| e.to_str()), Some("gltf" | "glb")) {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

#[test]
fn every_sample_model_renders_finite_and_not_black() {
    let models = models();
    assert!(models.len() >= 14, "sample models found: {models:?}");
    for path in models {
        let mut scene = pathlab::scene::gltf::load(&path).unwrap_or_else(|e| panic!("{e}"));
        pathlab::cli::EnvArgs::default().apply(&mut scene).unwrap();
        let p = common::prepare(scene);
        let s = RenderSettings {
            ..common::settings(16, 8, 1)
        };
        // common::render asserts that no sample was NaN or Inf.
        let stats = common::render(p, &s, Estimator::default(), 8);
        let (mean, _) = stats.image_mean(3);
        assert!(
            mean > 0.01,
            "{}: image mean luminance {mean} (black?)",
            path.display()
        );
        eprintln!("{}: mean luminance {mean:.4}", path.display());
    }
}
