//! Shards by sample range (`render --samples A..B --spp TOTAL`) and `pathlab merge`: the merged
//! statistics are those of one render over the union, bit for bit where the design says so
//! (README, "Long renders: checkpoints, shards, merge"), and merges of other renders,
//! overlapping ranges and gaps are refused naming the files.

mod common;

use common::{pathlab_err, pathlab_ok, temp_dir};
use pathlab::render::state::RenderState;
use std::path::Path;

/// A small, quick render: 32 × 32, max depth 3 (the Cornell box).
const SMALL: [&str; 6] = ["--width", "32", "--height", "32", "--max-depth", "3"];

fn render_state(dir: &Path, name: &str, extra: &[&str]) -> RenderState {
    let mut args = vec!["render", "-q", "--checkpoint", name];
    args.extend(SMALL);
    args.extend(extra);
    pathlab_ok(dir, &args);
    RenderState::read(&dir.join(name)).unwrap()
}

/// Shards `ranges` of a `total`-spp render with `extra` options; returns their file names.
fn shards(dir: &Path, total: u64, ranges: &[(u64, u64)], extra: &[&str]) -> Vec<String> {
    let spp = total.to_string();
    ranges
        .iter()
        .map(|&(a, b)| {
            let name = format!("shard-{a}-{b}.state");
            let range = format!("{a}..{b}");
            let mut args = vec!["--spp", &spp, "--samples", &range];
            args.extend(extra);
            render_state(dir, &name, &args);
            name
        })
        .collect()
}

fn merge(dir: &Path, states: &[String], out: &str) -> Vec<u8> {
    let mut args = vec!["merge", "-q", "-o", out];
    args.extend(states.iter().map(String::as_str));
    pathlab_ok(dir, &args);
    std::fs::read(dir.join(out)).unwrap()
}

/// 8 shards of 8 samples of a 64-spp render merge to exactly the one-shot render's sums (each
/// shard's samples reach the host as the same f32 sums of 8, which the fold and the merge add
/// in f64 in the same order), in any order of the arguments, for an independent and a
/// quasi-random (sobol: one declared total) sampler.
#[test]
fn eight_shards_equal_one_shot_bit_for_bit() {
    let dir = temp_dir("merge-eight");
    for sampler in ["independent", "sobol"] {
        let opts = ["--sampler", sampler];
        let whole = format!("whole-{sampler}.state");
        let mut one = render_state(&dir, &whole, &[&opts[..], &["--spp", "64"]].concat());
        let ranges: Vec<(u64, u64)> = (0..8).map(|i| (8 * i, 8 * i + 8)).collect();
        let names = shards(&dir, 64, &ranges, &opts);
        let forward = merge(&dir, &names, "forward.state");
        let mut shuffled = names.clone();
        shuffled.reverse();
        shuffled.swap(1, 5);
        let backward = merge(&dir, &shuffled, "shuffled.state");
        assert!(
            forward == backward,
            "{sampler}: merge order changed the file"
        );
        let merged = RenderState::from_bytes(&forward, "forward.state").unwrap();
        one.fold_partial();
        assert_eq!(merged.sums.n, 64);
        assert!(
            merged.sums == one.sums,
            "{sampler}: the merged sums differ from the one-shot render's"
        );
        // The one-shot state through merge is the same file as the shards' merge.
        assert!(merge(&dir, &[whole], "one.state") == forward, "{sampler}");
    }
}

/// Where a slice's f32 sum holds more than one block of 8 samples in the one-shot render
/// (32 × 32 has 64 slices: beyond 512 spp), shards sum those blocks in f64 instead: the same
/// samples, rounded differently. Expected difference 0; every pixel's mean must agree within
/// 4 standard errors of that pixel, and to 1e-5 relative (the f32 rounding of a few thousand
/// additions).
#[test]
fn shards_beyond_one_block_per_slice_agree_within_rounding() {
    let dir = temp_dir("merge-rounding");
    let mut one = render_state(&dir, "whole.state", &["--spp", "1024"]);
    one.fold_partial();
    let names = shards(&dir, 1024, &[(0, 384), (384, 1024)], &[]);
    let merged = RenderState::from_bytes(&merge(&dir, &names, "m.state"), "m.state").unwrap();
    let (a, b) = (one.sums.stats(), merged.sums.stats());
    assert_eq!(a.n, b.n);
    let mut worst: f64 = 0.0;
    for i in 0..a.mean.len() {
        for c in 0..3 {
            let (x, y) = (a.mean[i][c] as f64, b.mean[i][c] as f64);
            let sigma = a.std_error[i][c] as f64;
            assert!(
                (x - y).abs() <= 4.0 * sigma,
                "pixel {i} channel {c}: one-shot {x}, merged {y}, σ {sigma}"
            );
            worst = worst.max((x - y).abs() / x.abs().max(1e-3));
        }
    }
    assert!(worst < 1e-5, "largest relative difference {worst}");
}

#[test]
fn merge_refuses_other_renders_overlaps_and_gaps() {
    let dir = temp_dir("merge-refuse");
    let a = shards(&dir, 24, &[(0, 8)], &[]);
    let other = shards(&dir, 24, &[(8, 16)], &["--seed", "7"]);
    let err = pathlab_err(&dir, &["merge", &a[0], &other[0], "-o", "x.exr"]);
    assert!(
        err.contains(&a[0]) && err.contains(&other[0]) && err.contains("seed"),
        "{err}"
    );
    let overlap = shards(&dir, 24, &[(4, 12)], &[]);
    let err = pathlab_err(&dir, &["merge", &a[0], &overlap[0], "-o", "x.exr"]);
    assert!(
        err.contains("overlap") && err.contains("0..8") && err.contains("4..12"),
        "{err}"
    );
    assert!(err.contains(&a[0]) && err.contains(&overlap[0]), "{err}");
    let last = shards(&dir, 24, &[(16, 24)], &[]);
    let err = pathlab_err(&dir, &["merge", &a[0], &last[0], "-o", "x.exr"]);
    assert!(
        err.contains("8..16") && err.contains("--allow-gaps"),
        "{err}"
    );
    assert!(
        !dir.join("x.exr").exists(),
        "a refused merge wrote its output"
    );
    pathlab_ok(
        &dir,
        &[
            "merge",
            "-q",
            "--allow-gaps",
            &a[0],
            &last[0],
            "-o",
            "gaps.state",
            "-o",
            "gaps.exr",
        ],
    );
    let gaps = RenderState::read(&dir.join("gaps.state")).unwrap();
    assert_eq!(
        (gaps.sums.n, gaps.header.begin, gaps.header.end),
        (16, 0, 24)
    );
    // A shard needs the whole render's total.
    let err = pathlab_err(
        &dir,
        &["render", "--samples", "0..8", "--checkpoint", "s.state"],
    );
    assert!(err.contains("--spp TOTAL"), "{err}");
}
