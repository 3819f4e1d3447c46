//! Images equal the stored pre-refactor outputs: every sampler × estimator on the Cornell box
//! (8×8 pixels, 16 spp, fixed seeds), the path tracer also with the general (BVH) kernel and in
//! the pixel-major layout of small passes. The stored file `tests/data/golden/cornell.json` was
//! written by this test (`PATHLAB_WRITE_GOLDEN=1`) from the kernels as they were before the
//! technique modules and the WGSL composer (issue 12); it keeps, per configuration, a hash of the
//! exact f64 sums and sums of squares, and each pixel's luminance mean and standard error.
//!
//! A configuration passes when its sums are the same bit for bit, or else when every pixel's
//! luminance mean is within 4 standard errors of the stored one (lavapipe's JIT may reorder float
//! operations when the code around them moves; such a difference is far below the noise, while a
//! changed estimator is not). The test prints which configurations were not bit-identical.
//! Configurations refused then must be refused now, and the other way round; every stored
//! configuration must still exist (a new technique's configurations are listed, not compared).

mod common;

use pathlab::integrator::Estimator;
use pathlab::render::{PreparedScene, RenderSettings, Renderer};
use pathlab::sampler::SamplerKind;
use pathlab::stats::PixelSums;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

const SIZE: u32 = 8;
const SPP: u64 = 16;

#[derive(Serialize, Deserialize, Debug, Clone, PartialEq)]
struct Golden {
    name: String,
    /// The refusal, when the renderer refused the configuration.
    refused: Option<String>,
    /// FNV-1a over the bits of every f64 sum and sum of squares.
    hash: String,
    luminance_mean: Vec<f64>,
    luminance_std_error: Vec<f64>,
}

struct Config {
    name: String,
    sampler: SamplerKind,
    estimator: Estimator,
    general: bool,
    pass_spp: Option<u32>,
}

fn configs() -> Vec<Config> {
    let mut out = Vec::new();
    for &sampler in SamplerKind::ALL {
        for estimator in Estimator::all() {
            out.push(Config {
                name: format!("{}/{}", sampler.name(), estimator.name()),
                sampler,
                estimator,
                general: false,
                pass_spp: None,
            });
        }
        out.push(Config {
            name: format!("{}/path general", sampler.name()),
            sampler,
            estimator: Estimator::default(),
            general: true,
            pass_spp: None,
        });
        out.push(Config {
            name: format!("{}/path pixel-major", sampler.name()),
            sampler,
            estimator: Estimator::default(),
            general: false,
            pass_spp: Some(4),
        });
    }
    out
}

fn fnv(sums: &PixelSums) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for v in sums.sum.iter().chain(&sums.sum_sq) {
        for x in v {
            for b in x.to_bits().to_le_bytes() {
                h ^= b as u64;
                h = h.wrapping_mul(0x100000001b3);
            }
        }
    }
    format!("{h:016x}")
}

fn render(prepared: &PreparedScene, c: &Config) -> Golden {
    let camera = prepared.scene.camera(None).unwrap();
    let settings = RenderSettings {
        width: SIZE,
        height: SIZE,
        max_depth: 8,
        seed: 7,
        rr_depth: Some(3),
        pass_spp: c.pass_spp,
        count_rays: false,
        general_kernel: c.general,
        pacing: Default::default(),
        sampler: c.sampler,
    };
    let mut golden = Golden {
        name: c.name.clone(),
        refused: None,
        hash: String::new(),
        luminance_mean: vec![],
        luminance_std_error: vec![],
    };
    let mut r = match Renderer::with_estimator(prepared, &camera, &settings, c.estimator) {
        Ok(r) => r,
        Err(e) => {
            golden.refused = Some(format!("{e:#}"));
            return golden;
        }
    };
    r.render_spp(SPP).unwrap();
    let sums = r.sums().unwrap();
    let stats = sums.stats();
    golden.hash = fnv(&sums);
    golden.luminance_mean = stats.luminance_mean.iter().map(|&m| m as f64).collect();
    golden.luminance_std_error = stats
        .luminance_variance
        .iter()
        .map(|&v| (v as f64 / SPP as f64).sqrt())
        .collect();
    golden
}

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden/cornell.json")
}

#[test]
fn every_sampler_and_estimator_renders_as_before_the_refactor() {
    let prepared = common::prepare(pathlab::scene::builtin::cornell_box());
    let now: Vec<Golden> = configs().iter().map(|c| render(prepared, c)).collect();
    if std::env::var_os("PATHLAB_WRITE_GOLDEN").is_some() {
        std::fs::create_dir_all(golden_path().parent().unwrap()).unwrap();
        std::fs::write(golden_path(), serde_json::to_string(&now).unwrap()).unwrap();
        eprintln!("wrote {}", golden_path().display());
        return;
    }
    let stored: Vec<Golden> =
        serde_json::from_str(&std::fs::read_to_string(golden_path()).unwrap()).unwrap();
    // Every stored configuration must still exist; new techniques add configurations that the
    // stored file cannot know (listed, not compared).
    let added: Vec<&str> = now
        .iter()
        .filter(|n| !stored.iter().any(|s| s.name == n.name))
        .map(|n| n.name.as_str())
        .collect();
    if !added.is_empty() {
        eprintln!(
            "not in the stored outputs (new techniques): {}",
            added.join(", ")
        );
    }
    let mut identical = 0;
    let mut within = Vec::new();
    for s in &stored {
        let n = now
            .iter()
            .find(|n| n.name == s.name)
            .unwrap_or_else(|| panic!("{}: stored, but no longer rendered", s.name));
        assert_eq!(
            s.refused.is_some(),
            n.refused.is_some(),
            "{}: refused before: {:?}, now: {:?}",
            s.name,
            s.refused,
            n.refused
        );
        if s.refused.is_some() {
            continue;
        }
        if s.hash == n.hash {
            identical += 1;
            continue;
        }
        // Not bit-identical: every pixel within 4 standard errors of the stored mean.
        let mut worst = 0.0f64;
        for (i, (&a, &b)) in s.luminance_mean.iter().zip(&n.luminance_mean).enumerate() {
            let se = s.luminance_std_error[i].max(n.luminance_std_error[i]);
            let z = if se > 0.0 {
                (a - b).abs() / se
            } else if a == b {
                0.0
            } else {
                // No variance (a deterministic pixel): allow f32 rounding only.
                if (a - b).abs() <= 1e-5 * a.abs().max(1e-6) {
                    0.0
                } else {
                    f64::INFINITY
                }
            };
            worst = worst.max(z);
        }
        assert!(
            worst <= 4.0,
            "{}: a pixel's luminance differs from the stored one by {worst:.2} standard errors",
            s.name
        );
        within.push(format!("{} (max |z| {worst:.2e})", s.name));
    }
    eprintln!(
        "{identical} configurations bit-identical, {} within 4σ: {}",
        within.len(),
        within.join(", ")
    );
}
