//! The `pathlab` binary end to end: render to PNG and EXR and read both back, and the clear
//! failures a user meets (unknown flags and formats, no Vulkan driver).

mod common;

use std::process::Command;

fn pathlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pathlab"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    common::shared_temp_dir("cli").join(name)
}

#[test]
fn render_writes_png_and_exr_that_read_back() {
    let png = tmp("box.png");
    let exr = tmp("box.exr");
    let out = pathlab()
        .args([
            "render", "--spp", "4", "--width", "24", "--height", "20", "--seed", "3", "-o",
        ])
        .arg(&png)
        .arg("-o")
        .arg(&exr)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (24, 20));
    assert!(
        img.pixels().any(|p| p.0.iter().any(|&c| c > 0)),
        "the PNG is not all black"
    );
    let e = pathlab::output::read_exr(&exr).unwrap();
    assert_eq!((e.width, e.height), (24, 20));
    assert!(e.mean.iter().flatten().all(|x| x.is_finite()));
    let meta = e.meta().unwrap();
    assert_eq!(meta.spp, 4);
    assert_eq!(meta.seed, 3);
    assert!(meta.scene.contains("cornell-box"));
    assert!(e.variance.is_some() && e.std_error.is_some());
    // The PNG shows the EXR's mean through the default curve (Khronos PBR Neutral), sRGB-encoded.
    let i = 10 * 24 + 12;
    let want = pathlab::output::Tonemap::Neutral
        .apply(e.mean[i])
        .map(pathlab::output::encode_srgb8);
    assert_eq!(img.get_pixel(12, 10).0, want);
}

#[test]
fn unknown_output_format_writes_nothing_and_fails() {
    let bad = tmp("box.jpg");
    let out = pathlab()
        .args(["render", "--spp", "1", "--width", "8", "-o"])
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("box.jpg") && err.contains(".png"), "{err}");
    assert!(!bad.exists());
}

/// Each bad value is refused with its own message (so a run that failed for another reason,
/// say no adapter, does not pass), exit status 1 for pathlab's checks and 2 for clap's.
#[test]
fn unknown_flag_and_bad_values_fail_cleanly() {
    for (args, code, says) in [
        (
            vec!["render", "--no-such-flag"],
            2,
            "unexpected argument '--no-such-flag'",
        ),
        (vec!["render", "--spp", "0"], 1, "--spp must be at least 1"),
        (
            vec!["render", "--width", "0", "--spp", "1"],
            1,
            "image size 0×1: both sides must be at least 1 pixel",
        ),
        (
            vec!["render", "--max-depth", "0", "--spp", "1"],
            1,
            "--max-depth must be at least 1",
        ),
        (
            vec!["render", "--sampler", "bogus"],
            2,
            "invalid value 'bogus' for '--sampler",
        ),
        (
            vec!["render", "--sampler", "stratified", "--time", "1"],
            1,
            "--sampler stratified places a planned number of samples: give --spp",
        ),
        (
            vec![
                "render", "--width", "100000", "--height", "100000", "--spp", "1",
            ],
            1,
            "image size 100000×100000 needs about",
        ),
    ] {
        let png = tmp("bad-value.png");
        let out = pathlab().args(&args).arg("-o").arg(&png).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: wanted {says:?} in {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!png.exists(), "{args:?} wrote a file");
    }
}

#[test]
fn no_vulkan_driver_says_how_to_install_lavapipe() {
    let out = pathlab()
        .args(["render", "--spp", "1", "--width", "8", "-o"])
        .arg(tmp("none.png"))
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("mesa-vulkan-drivers"), "{err}");
    assert!(!tmp("none.png").exists());
}

#[test]
fn grid_sampler_and_rectangle_strategies_are_checked_by_render() {
    // Refused, with the reason, and no output file.
    let refused = tmp("refused.png");
    for (args, says) in [
        (
            vec!["--spp", "1", "--sampler", "grid"],
            "--integrator direct",
        ),
        (
            vec!["--spp", "1", "--strategy", "light-centre"],
            "direct or irradiance",
        ),
        (
            vec!["--sampler", "grid", "--integrator", "direct", "--time", "1"],
            "give --spp",
        ),
    ] {
        let out = pathlab()
            .args(["render", "--width", "8"])
            .args(&args)
            .arg("-o")
            .arg(&refused)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert!(!refused.exists(), "{args:?} wrote a file");
    }
    // Accepted: the Cornell box's light is one parallelogram.
    let ok = tmp("centre.png");
    let ok_exr = tmp("centre.exr");
    let out = pathlab()
        .args([
            "render",
            "--width",
            "8",
            "--spp",
            "1",
            "--integrator",
            "direct",
            "--strategy",
            "light-centre",
            "--sampler",
            "grid",
            "-o",
        ])
        .arg(&ok)
        .arg("-o")
        .arg(&ok_exr)
        .args(["--tonemap", "clamp", "--height", "8"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The EXR says which estimator and sampler rendered it, and the PNG is its mean.
    let e = pathlab::output::read_exr(&ok_exr).unwrap();
    let meta = e.meta().unwrap();
    assert_eq!(meta.spp, 1);
    assert_eq!(
        e.attributes.get("integrator").map(String::as_str),
        Some("direct/light-centre")
    );
    assert_eq!(
        e.attributes.get("sampler").map(String::as_str),
        Some("grid")
    );
    let img = image::open(&ok).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (8, 8));
    for (i, p) in img.pixels().enumerate() {
        assert_eq!(
            p.0,
            e.mean[i].map(pathlab::output::encode_srgb8),
            "pixel {i}"
        );
    }
    assert!(img.pixels().any(|p| p.0 != [0, 0, 0]), "the box is lit");
}

/// `render --tile-pixels` (what images larger than one storage binding use automatically): the
/// tiles make one image with the statistics of the untiled render. Expected: equal image means of
/// the luminance, within 4 combined standard errors (fixed seeds; each image mean's standard
/// error from its per-pixel standard errors, pixels independent).
#[test]
fn tiled_render_matches_the_untiled_image() {
    let render = |name: &str, extra: &[&str]| -> (pathlab::output::ExrImage, String) {
        let exr = tmp(name);
        let out = pathlab()
            .args([
                "render", "--spp", "64", "--width", "40", "--height", "24", "--seed", "5", "-o",
            ])
            .arg(&exr)
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{err}");
        (pathlab::output::read_exr(&exr).unwrap(), err)
    };
    let (whole, _) = render("whole.exr", &[]);
    let (tiled, err) = render("tiled.exr", &["--tile-pixels", "100"]);
    assert!(err.contains("in 10 tiles"), "{err}");
    assert_eq!((tiled.width, tiled.height), (40, 24));
    assert_eq!(
        tiled.attributes.get("tile_count").map(String::as_str),
        Some("10")
    );
    let lum = |m: [f32; 3]| 0.2126 * m[0] as f64 + 0.7152 * m[1] as f64 + 0.0722 * m[2] as f64;
    let stats = |img: &pathlab::output::ExrImage| {
        let p = img.mean.len() as f64;
        let mean = img.mean.iter().map(|&m| lum(m)).sum::<f64>() / p;
        let se = img.std_error.as_ref().unwrap();
        let var = se.iter().map(|&s| lum(s).powi(2)).sum::<f64>() / (p * p);
        (mean, var)
    };
    let ((a, va), (b, vb)) = (stats(&whole), stats(&tiled));
    let sigma = (va + vb).sqrt();
    assert!(
        (a - b).abs() <= 4.0 * sigma,
        "untiled {a} vs tiled {b}: {} σ",
        (a - b).abs() / sigma
    );
    // Every tile was rendered: no pixel of the tiled image is left at zero where the untiled
    // one is lit.
    for (i, (w, t)) in whole.mean.iter().zip(&tiled.mean).enumerate() {
        assert!(
            lum(*w) < 1e-3 || lum(*t) > 0.0,
            "pixel {i} missing from the tiles"
        );
    }
    // Tiles need the path integrator and a sample count.
    for (bad, says) in [
        (
            &["--tile-pixels", "100", "--integrator", "direct"][..],
            "path integrator only",
        ),
        (&["--tile-pixels", "100", "--time", "1"][..], "--spp only"),
        (&["--tile-pixels", "0"][..], "at least 1"),
    ] {
        let out = pathlab()
            .args(["render", "--width", "16", "--height", "16", "-o"])
            .arg(tmp("bad-tiles.png"))
            .args(bad)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains(says),
            "{bad:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// What cannot work is refused before the first dispatch, naming the option: a render must not
/// be lost at the end to a missing folder or a tone-mapping value without meaning, and options
/// outside their range are errors, not slow or repeating renders.
#[test]
fn bad_options_and_outputs_are_refused_before_rendering() {
    let missing = tmp("no-such-folder").join("x.png");
    let folder = common::shared_temp_dir("cli");
    let dir_png = tmp("a-folder.png");
    std::fs::create_dir_all(&dir_png).unwrap();
    let ok_png = tmp("never-written.png");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["-o".into(), missing.display().to_string()],
            "does not exist",
        ),
        (
            vec!["-o".into(), format!("{}/", folder.display())],
            "no file extension",
        ),
        (
            vec!["-o".into(), dir_png.display().to_string()],
            "is a folder",
        ),
        (
            vec![
                "--exposure".into(),
                "nan".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "--exposure",
        ),
        (
            vec![
                "--pass-spp".into(),
                "0".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "--pass-spp",
        ),
        (
            vec![
                "--spp".into(),
                "99999999999".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "--spp",
        ),
        (
            vec![
                "--rr-depth".into(),
                "0".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "--no-rr",
        ),
        (
            vec![
                "--max-depth".into(),
                "0".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "--max-depth",
        ),
        (
            vec![
                "--env-scale".into(),
                "nan".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "--env-scale",
        ),
        (
            vec![
                "--env-rotate".into(),
                "inf".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "--env-rotate",
        ),
        (
            vec![
                "--env".into(),
                "/nonexistent/sky.hdr".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "/nonexistent/sky.hdr",
        ),
        (
            vec![
                "--env".into(),
                "sky.png".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            ".hdr or .exr",
        ),
        (
            vec![
                "--env".into(),
                "sky.hdr".into(),
                "--env-color".into(),
                "1".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "give one of them",
        ),
        (
            vec![
                "--env-color".into(),
                "1,2".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "--env-color",
        ),
        (
            vec![
                "--env-color=-1".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "not negative",
        ),
        (
            vec![
                "--env-color".into(),
                "1".into(),
                "--integrator".into(),
                "direct".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "environment",
        ),
        // 30 G pixels: its statistics alone need terabytes of host memory.
        (
            vec![
                "--width".into(),
                "500000".into(),
                "--height".into(),
                "60000".into(),
                "-o".into(),
                ok_png.display().to_string(),
            ],
            "GiB of host memory",
        ),
    ];
    for (args, needle) in cases {
        let out = pathlab().arg("render").args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} must fail");
        assert!(err.contains(needle), "{args:?}: {err}");
        // Refused before any render: no progress, no summary, no file.
        assert!(
            !err.contains("samples/s"),
            "{args:?} rendered before failing: {err}"
        );
        assert!(
            !ok_png.exists() && !missing.exists(),
            "{args:?} wrote a file"
        );
    }
    // --rr-depth 0 is fine with Russian roulette off.
    let out = pathlab()
        .args([
            "render",
            "--no-rr",
            "--rr-depth",
            "0",
            "--spp",
            "1",
            "--width",
            "8",
            "-q",
            "-o",
        ])
        .arg(&ok_png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_file(&ok_png);
}

/// Headless commands print nothing about the Vulkan loader's device-select layer: on a machine
/// without a display it would print `XDG_RUNTIME_DIR is invalid` on every run.
#[test]
fn headless_commands_are_quiet_about_the_display() {
    let out = pathlab()
        .arg("adapters")
        .env_remove("NODEVICE_SELECT")
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    assert!(err.trim().is_empty(), "adapters printed to stderr: {err}");
}

/// A model without any light is lit by the default white environment (and says so in one line);
/// `--env none` renders it black on purpose; `--env-color` and `--no-env-background` do what they
/// say to the pixels.
#[test]
fn a_scene_without_lights_gets_the_default_environment() {
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/Box/glTF-Embedded/Box.gltf"
    );
    let run = |extra: &[&str], name: &str| {
        let png = tmp(name);
        let out = pathlab()
            .args([
                "render", model, "--width", "32", "--height", "32", "--spp", "8",
            ])
            // No curve: radiance 1 is white (255), 0 black.
            .args(["--tonemap", "clamp", "-o"])
            .arg(&png)
            .args(extra)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{extra:?}: {err}");
        let img = image::open(&png).unwrap().to_rgb8();
        (img, err)
    };
    let (lit, err) = run(&[], "env-default.png");
    let notes: Vec<&str> = err
        .lines()
        .filter(|l| l.contains("uniform white environment"))
        .collect();
    assert_eq!(notes.len(), 1, "one line says how the scene is lit: {err}");
    // The corner sees the sky (radiance 1: white), the centre the (red) box, lit but not white.
    assert_eq!(lit.get_pixel(0, 0).0, [255, 255, 255]);
    let centre = lit.get_pixel(16, 16).0;
    assert!(centre[0] > 20 && centre[0] < 255, "box pixel {centre:?}");

    let (black, err) = run(&["--env", "none"], "env-none.png");
    assert!(!err.contains("uniform white environment"), "{err}");
    assert!(
        black.pixels().all(|p| p.0 == [0, 0, 0]),
        "--env none must render black"
    );

    let (half, _) = run(
        &["--env-color", "0.2", "--no-env-background"],
        "env-dim.png",
    );
    assert_eq!(half.get_pixel(0, 0).0, [0, 0, 0], "the background is off");
    let dim = half.get_pixel(16, 16).0;
    assert!(
        dim[0] > 0 && dim[0] < centre[0],
        "a dimmer sky lights the box less: {dim:?}"
    );
}

/// `pathlab bench` without a scene measures the Lambertian Cornell box and the one with glTF
/// materials, each with its specialised and its general kernel, and counts rays on the GPU: every
/// sample casts at least its camera ray and at most two rays (extension and shadow) per segment.
#[test]
fn bench_measures_both_cornell_boxes_and_counts_rays() {
    let out = pathlab()
        .args([
            "bench",
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "8",
            "--max-depth",
            "4",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| l.starts_with("path+"))
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(rows.len(), 4, "two scenes × two kernels:\n{text}");
    let with_materials = rows
        .iter()
        .filter(|r| r[0].contains("+metal_rough"))
        .count();
    assert_eq!(
        with_materials, 2,
        "the materials box's two kernels:\n{text}"
    );
    for r in &rows {
        let num = |i: usize| -> f64 { r[r.len() - i].parse().unwrap() };
        let (rays_per_sample, samples_per_s) = (num(1), num(3));
        assert!(
            (1.0..=8.0).contains(&rays_per_sample),
            "{}: {rays_per_sample} rays per sample at depth 4",
            r[0]
        );
        assert!(samples_per_s > 0.0, "{}: {samples_per_s}", r[0]);
    }
}

/// `--bsdf lambert` shades a glTF model as clay: `info` names the BSDF either way, and the image
/// changes (the default metallic-roughness BSDF of Box.gltf's red dielectric adds a specular
/// lobe that the white sky lights).
#[test]
fn bsdf_option_picks_the_bsdf() {
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/Box/glTF-Embedded/Box.gltf"
    );
    let info = |extra: &[&str]| {
        let out = pathlab()
            .args(["info", model])
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    assert!(
        info(&[]).contains("bsdf:         metal_rough"),
        "{}",
        info(&[])
    );
    let lambert = info(&["--bsdf", "lambert"]);
    assert!(lambert.contains("bsdf:         lambert"), "{lambert}");
    let render = |extra: &[&str], name: &str| {
        let png = tmp(name);
        let out = pathlab()
            .args([
                "render", model, "--width", "16", "--height", "16", "--spp", "64",
            ])
            .args(["--tonemap", "clamp", "-o"])
            .arg(&png)
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        image::open(&png).unwrap().to_rgb8()
    };
    let mr = render(&[], "bsdf-default.png");
    let clay = render(&["--bsdf", "lambert"], "bsdf-lambert.png");
    let diff: u32 = mr
        .pixels()
        .zip(clay.pixels())
        .map(|(a, b)| (a.0[1] as i32 - b.0[1] as i32).unsigned_abs())
        .sum();
    assert!(
        diff > 16 * 16,
        "the BSDFs give the same image (sum of |Δg| = {diff})"
    );
    let out = pathlab()
        .args(["render", model, "--bsdf", "velvet", "-o"])
        .arg(tmp("bsdf-bad.png"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("velvet"));
    assert!(!tmp("bsdf-bad.png").exists());
}

/// `pathlab info | head -1`: when the reader closes the pipe, `info` ends quietly with success
/// (as `ls` and `cat` do), not with a panic about a broken pipe. The pipe's read end is closed
/// before the listing is written (the scene loads first), so the first line's write fails.
#[test]
fn info_into_a_closed_pipe_ends_quietly() {
    let mut child = pathlab()
        .arg("info")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}
