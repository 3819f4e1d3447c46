//! Every command and render flag end to end through the binary, each checked by what it does to
//! the image or the output (not only the exit status): a scene file, `--camera`, `--adapter` and
//! `PATHLAB_ADAPTER`, `--no-rr`, `--rr-depth`, `--pass-spp`, `--exposure`, `--time`, bare
//! `pathlab`, the default output name, automatic tiling, one-sided emission, `adapters`, `info`
//! and `stress`. Small images and few samples: the whole file is meant to take seconds.
//!
//! Statistical checks compare image means within 4 combined standard errors (fixed seeds; the
//! standard error of an image mean from its per-pixel standard errors, pixels independent).

mod common;

use pathlab::output::{encode_srgb8, read_exr, ExrImage};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn pathlab() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pathlab"))
}

fn tmp(name: &str) -> PathBuf {
    common::shared_temp_dir("commands").join(name)
}

fn data(rel: &str) -> String {
    format!("{}/tests/data/{rel}", env!("CARGO_MANIFEST_DIR"))
}

const BOX: &str = "Box/glTF-Embedded/Box.gltf";

/// Runs `cmd`, asserts it succeeded, returns (stdout, stderr).
fn ok(cmd: &mut Command) -> (String, String) {
    let out = cmd.output().unwrap();
    let (stdout, stderr) = texts(&out);
    assert!(out.status.success(), "{cmd:?} failed:\n{stdout}\n{stderr}");
    (stdout, stderr)
}

/// Runs `cmd`, asserts it failed with exit status 1 and a message containing `says`, without a
/// panic; returns stderr.
fn fails(cmd: &mut Command, says: &str) -> String {
    let out = cmd.output().unwrap();
    let (stdout, stderr) = texts(&out);
    assert_eq!(out.status.code(), Some(1), "{cmd:?}:\n{stdout}\n{stderr}");
    assert!(
        stderr.contains(says),
        "{cmd:?}: wanted {says:?} in:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{cmd:?}: {stderr}");
    stderr
}

fn texts(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `pathlab render` of `scene` (None: the built-in box) into an EXR named `name`, with `args`.
fn render_exr(scene: Option<&str>, name: &str, args: &[&str]) -> (ExrImage, String) {
    let exr = tmp(name);
    let mut cmd = pathlab();
    cmd.arg("render");
    if let Some(s) = scene {
        cmd.arg(s);
    }
    let (_, stderr) = ok(cmd.args(args).arg("-o").arg(&exr));
    (read_exr(&exr).unwrap(), stderr)
}

fn lum(m: [f32; 3]) -> f64 {
    0.2126 * m[0] as f64 + 0.7152 * m[1] as f64 + 0.0722 * m[2] as f64
}

/// The image mean of the luminance and its variance (from the per-pixel standard errors).
fn mean_and_var(img: &ExrImage) -> (f64, f64) {
    let p = img.mean.len() as f64;
    let mean = img.mean.iter().map(|&m| lum(m)).sum::<f64>() / p;
    let se = img.std_error.as_ref().unwrap();
    let var = se.iter().map(|&s| lum(s).powi(2)).sum::<f64>() / (p * p);
    (mean, var)
}

/// Asserts that two renders' image means agree within 4 combined standard errors.
fn same_mean(a: &ExrImage, b: &ExrImage, what: &str) {
    let ((ma, va), (mb, vb)) = (mean_and_var(a), mean_and_var(b));
    let z = (ma - mb) / (va + vb).sqrt();
    eprintln!(
        "{what}: {ma:.5} vs {mb:.5}, combined standard error {:.2}% of the mean, {z:.2} σ",
        100.0 * (va + vb).sqrt() / mb
    );
    assert!(
        z.abs() < 4.0,
        "{what}: image means {ma:.5} and {mb:.5} are {z:.2} σ apart"
    );
}

/// The file `scenes/cornell-box.gltf` is the built-in box: rendered from the command line it
/// gives the built-in box's image (the same mean within 4 σ, independent seeds; σ is 0.5% of
/// the mean at 64 × 64 and 256 spp, so a 2% brighter light in the file fails).
#[test]
fn a_scene_file_renders_as_the_builtin_scene_it_describes() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell-box.gltf");
    let args = |seed| {
        [
            "--width", "64", "--height", "64", "--spp", "256", "--seed", seed,
        ]
    };
    let (from_file, err) = render_exr(Some(file), "file-box.exr", &args("1"));
    assert!(err.contains("cornell-box.gltf: 256 spp at 64×64"), "{err}");
    let (builtin, err) = render_exr(None, "builtin-box.exr", &args("2"));
    assert!(
        err.contains("cornell-box (built-in): 256 spp at 64×64"),
        "{err}"
    );
    assert!(from_file
        .meta()
        .unwrap()
        .scene
        .ends_with("scenes/cornell-box.gltf"));
    same_mean(
        &from_file,
        &builtin,
        "scenes/cornell-box.gltf vs the built-in box",
    );
}

/// `--camera N` picks the file's N-th camera: `--camera 0` is the default, bit for bit, `--camera
/// 1` (a second camera added to the Cornell box file, 2 units closer) sees another image, and a
/// camera the file does not have is refused, naming the count.
#[test]
fn camera_option_picks_the_files_camera() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/cornell-box.gltf"
    ))
    .unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let camera = doc["cameras"][0].clone();
    doc["cameras"].as_array_mut().unwrap().push(camera);
    let mut node = doc["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n.get("camera").is_some())
        .unwrap()
        .clone();
    node["camera"] = serde_json::json!(1);
    node["translation"] = serde_json::json!([2.78, 2.73, -6.0]);
    let root = doc["nodes"].as_array().unwrap().len();
    doc["nodes"].as_array_mut().unwrap().push(node);
    doc["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!(root));
    let path = tmp("two-cameras.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    let file = path.display().to_string();
    let args = ["--width", "16", "--height", "16", "--spp", "2"];
    let (first, _) = render_exr(Some(&file), "camera-default.exr", &args);
    let (zero, _) = render_exr(
        Some(&file),
        "camera-0.exr",
        &[&args[..], &["--camera", "0"]].concat(),
    );
    let (one, _) = render_exr(
        Some(&file),
        "camera-1.exr",
        &[&args[..], &["--camera", "1"]].concat(),
    );
    assert_eq!(first.mean, zero.mean, "--camera 0 is the default camera");
    assert_ne!(
        first.mean, one.mean,
        "--camera 1 sees the same image as camera 0"
    );
    let lit = |img: &ExrImage| img.mean.iter().filter(|m| lum(**m) > 0.0).count();
    assert!(lit(&one) > 0 && lit(&first) > 0);
    fails(
        pathlab()
            .args(["render", &file, "--camera", "2", "-o"])
            .arg(tmp("camera-2.png")),
        "no camera 2 (the scene has 2)",
    );
    assert!(!tmp("camera-2.png").exists());
}

/// The first adapter `pathlab adapters` lists, by name.
fn first_adapter() -> String {
    let (stdout, stderr) = ok(pathlab().arg("adapters"));
    assert!(stderr.trim().is_empty(), "{stderr}");
    let line = stdout
        .lines()
        .next()
        .expect("adapters lists one adapter at least");
    assert!(line.contains("(backend Vulkan, type "), "{line}");
    line.split(" (backend").next().unwrap().to_string()
}

/// `--adapter` and `PATHLAB_ADAPTER` pick the adapter by part of its name (the EXR records
/// which one rendered), and a name that matches none is refused, listing the adapters.
#[test]
fn adapter_option_and_variable_pick_the_adapter() {
    let name = first_adapter();
    let part = &name[..name.len().min(6)];
    let args = ["--width", "8", "--height", "8", "--spp", "1"];
    let (by_flag, _) = render_exr(
        None,
        "adapter-flag.exr",
        &[&args[..], &["--adapter", part]].concat(),
    );
    assert_eq!(by_flag.meta().unwrap().adapter, name);
    let exr = tmp("adapter-env.exr");
    ok(pathlab()
        .arg("render")
        .args(args)
        .arg("-o")
        .arg(&exr)
        .env("PATHLAB_ADAPTER", part));
    assert_eq!(read_exr(&exr).unwrap().meta().unwrap().adapter, name);
    let wanted = format!("no adapter matches \"no-such-gpu\"; available: {name}");
    fails(
        pathlab()
            .args(["render", "--adapter", "no-such-gpu", "-o"])
            .arg(tmp("adapter-bad.png")),
        &wanted,
    );
    fails(
        pathlab()
            .args(["render", "-o"])
            .arg(tmp("adapter-bad.png"))
            .env("PATHLAB_ADAPTER", "no-such-gpu"),
        &wanted,
    );
    assert!(!tmp("adapter-bad.png").exists());
}

/// Russian roulette changes which paths end, not what they estimate: `--no-rr`, the default
/// (`--rr-depth 4`) and `--rr-depth 1` give three different images (the flags take effect) with
/// the same mean (4 σ; roulette without its 1/q weight would darken the image far beyond that).
#[test]
fn russian_roulette_flags_change_the_paths_not_the_mean() {
    let args = [
        "--width", "48", "--height", "48", "--spp", "64", "--seed", "4",
    ];
    let (rr4, _) = render_exr(None, "rr-default.exr", &args);
    let (none, _) = render_exr(None, "rr-off.exr", &[&args[..], &["--no-rr"]].concat());
    let (rr1, _) = render_exr(
        None,
        "rr-1.exr",
        &[&args[..], &["--rr-depth", "1"]].concat(),
    );
    assert_ne!(rr4.mean, none.mean, "--no-rr changed nothing");
    assert_ne!(rr4.mean, rr1.mean, "--rr-depth 1 changed nothing");
    same_mean(&rr4, &none, "--rr-depth 4 vs --no-rr");
    same_mean(&rr1, &none, "--rr-depth 1 vs --no-rr");
}

/// `--pass-spp` splits the same samples into passes of another size: only the order of the
/// f32 additions changes, so the means agree to f32 rounding.
#[test]
fn pass_spp_splits_the_same_samples() {
    let args = [
        "--width", "16", "--height", "16", "--spp", "16", "--seed", "2",
    ];
    let (one, _) = render_exr(
        None,
        "pass-1.exr",
        &[&args[..], &["--pass-spp", "1"]].concat(),
    );
    let (eight, _) = render_exr(
        None,
        "pass-8.exr",
        &[&args[..], &["--pass-spp", "8"]].concat(),
    );
    assert_eq!(one.meta().unwrap().spp, 16);
    for (a, b) in one.mean.iter().zip(&eight.mean) {
        for c in 0..3 {
            assert!(
                (a[c] - b[c]).abs() <= 1e-5 * a[c].abs().max(1.0),
                "{} vs {}",
                a[c],
                b[c]
            );
        }
    }
    // A different seed is a different image: the comparison above can fail.
    let (other, _) = render_exr(
        None,
        "pass-seed.exr",
        &[
            "--width",
            "16",
            "--height",
            "16",
            "--spp",
            "16",
            "--seed",
            "3",
            "--pass-spp",
            "8",
        ],
    );
    assert_ne!(other.mean, eight.mean);
}

/// `--exposure S` multiplies the linear image by 2^S before the tone curve: with `--tonemap
/// clamp` every PNG pixel is the sRGB encoding of the EXR's mean × 2^S, exactly.
#[test]
fn exposure_scales_the_png_by_two_to_the_stops() {
    for stops in ["-1", "0", "1.5"] {
        let (png, exr) = (
            tmp(&format!("exposure{stops}.png")),
            tmp(&format!("exposure{stops}.exr")),
        );
        ok(pathlab()
            .args("render --width 16 --height 16 --spp 4 --tonemap clamp".split(' '))
            .arg(format!("--exposure={stops}"))
            .arg("-o")
            .arg(&png)
            .arg("-o")
            .arg(&exr));
        let scale = (stops.parse::<f64>().unwrap()).exp2();
        let img = image::open(&png).unwrap().to_rgb8();
        let e = read_exr(&exr).unwrap();
        let mut lit = 0;
        for (i, p) in img.pixels().enumerate() {
            let want = e.mean[i].map(|v| encode_srgb8((v as f64 * scale) as f32));
            assert_eq!(p.0, want, "--exposure {stops}, pixel {i}");
            lit += (p.0 != [0, 0, 0] && p.0 != [255, 255, 255]) as usize;
        }
        assert!(
            lit > 16,
            "--exposure {stops}: {lit} pixels between black and white"
        );
    }
}

/// `--time` alone renders until the time is up (at least one pass), and with `--spp` stops at
/// whichever comes first: the sample count, long before a generous time.
#[test]
fn time_limit_renders_and_stops() {
    let (timed, err) = render_exr(
        None,
        "time.exr",
        &["--width", "16", "--height", "16", "--time", "0.5"],
    );
    let spp = timed.meta().unwrap().spp;
    assert!(spp >= 1, "{err}");
    assert!(
        err.contains(&format!("cornell-box (built-in): {spp} spp at 16×16")),
        "{err}"
    );
    let (both, _) = render_exr(
        None,
        "time-spp.exr",
        &[
            "--width", "16", "--height", "16", "--time", "600", "--spp", "4",
        ],
    );
    assert_eq!(both.meta().unwrap().spp, 4);
}

/// Bare `pathlab` is `pathlab render` with the defaults: the built-in box at 256 × 256 and 64
/// spp, written to `cornell-box.png` in the current folder; `render SCENE` names the file after
/// the scene file.
#[test]
fn bare_pathlab_and_default_output_names() {
    let dir = common::temp_dir("commands-bare");
    let (_, err) = ok(pathlab().current_dir(&dir));
    assert!(
        err.contains("cornell-box (built-in): 64 spp at 256×256"),
        "{err}"
    );
    assert!(err.contains("wrote cornell-box.png"), "{err}");
    let img = image::open(dir.join("cornell-box.png")).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (256, 256));
    // The same image `render` writes with the same (default) options, bit for bit.
    let (_, err) = ok(pathlab()
        .args(["render", "-o", "render-default.png"])
        .current_dir(&dir));
    assert!(err.contains("wrote render-default.png"), "{err}");
    let again = image::open(dir.join("render-default.png"))
        .unwrap()
        .to_rgb8();
    assert_eq!(img, again, "bare pathlab is not render's default image");

    ok(pathlab()
        .args(["render", &data(BOX), "--width", "8", "--spp", "1"])
        .current_dir(&dir));
    let boxed = image::open(dir.join("Box.png")).unwrap().to_rgb8();
    assert_eq!(
        boxed.dimensions(),
        (8, 8),
        "the Box has no camera: square by default"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// An image larger than one storage binding holds renders in tiles without being asked (and
/// says so): at depth 1 every pixel sees the light or nothing, so each pixel is black or the
/// light's colour, on both sides of every tile seam.
#[test]
fn large_images_tile_automatically() {
    let ctx = common::ctx();
    // 16 bytes per pixel per accumulation buffer: one more row than one binding holds.
    let max_pixels = ctx.limits.max_storage_buffer_binding_size / 16;
    let width = 4096u64;
    let height = max_pixels / width + 1;
    let png = tmp("tiled-auto.png");
    let (_, err) = ok(pathlab()
        .args([
            "render",
            "--spp",
            "1",
            "--max-depth",
            "1",
            "--tonemap",
            "clamp",
        ])
        .args([
            "--width",
            &width.to_string(),
            "--height",
            &height.to_string(),
            "-o",
        ])
        .arg(&png));
    assert!(err.contains(" tiles, "), "{err}");
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (width as u32, height as u32));
    let mut colours = std::collections::BTreeMap::new();
    for p in img.pixels() {
        *colours.entry(p.0).or_insert(0u64) += 1;
    }
    assert!(colours.get(&[0, 0, 0]).copied().unwrap_or(0) > width * height / 2);
    // The light (radiance 17 × its colour) clamps to one colour; its edge pixels, covered in
    // part by the one sample, are either.
    assert_eq!(colours.len(), 2, "colours {colours:?}");
    let _ = std::fs::remove_file(&png);
}

/// The Cornell box light is one-sided: flipped to face the ceiling (turned 180° about x around
/// its own centre) the camera sees its back, black, at depth 1; marked double-sided it shows
/// again, with the light's radiance where the original did.
#[test]
fn one_sided_emission_is_dark_from_behind() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/cornell-box.gltf"
    ))
    .unwrap();
    let write = |name: &str, flip: bool, double_sided: bool| -> PathBuf {
        let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        // Resources are embedded (data URIs), so the copy can live anywhere.
        let light = doc["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .position(|n| n["name"] == "light")
            .unwrap();
        if flip {
            // (x, y, z) → (x, −y, −z), then back up to the ceiling: y = 5.487 and the same z
            // range [2.27, 3.32] about its centre 2.795.
            doc["nodes"][light]["rotation"] = serde_json::json!([1.0, 0.0, 0.0, 0.0]);
            doc["nodes"][light]["translation"] = serde_json::json!([0.0, 2.0 * 5.487, 2.0 * 2.795]);
        }
        let m = doc["materials"]
            .as_array()
            .unwrap()
            .iter()
            .position(|m| m["name"] == "light")
            .unwrap();
        doc["materials"][m]["doubleSided"] = serde_json::json!(double_sided);
        let path = tmp(name);
        std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
        path
    };
    let args = [
        "--width",
        "32",
        "--height",
        "32",
        "--spp",
        "4",
        "--max-depth",
        "1",
    ];
    let render = |scene: &Path, name: &str| -> ExrImage {
        render_exr(Some(scene.to_str().unwrap()), name, &args).0
    };
    let front = render(&write("light-front.gltf", false, false), "light-front.exr");
    let back = render(&write("light-back.gltf", true, false), "light-back.exr");
    let both = render(&write("light-both.gltf", true, true), "light-both.exr");
    let light_pixels = |img: &ExrImage| img.mean.iter().filter(|m| lum(**m) > 0.0).count();
    assert!(light_pixels(&front) > 4, "the light is in view");
    assert_eq!(
        light_pixels(&back),
        0,
        "the back of a one-sided light glows"
    );
    // Flipped in place, double-sided: the same pixels see the light's full radiance (17 × its
    // colour) wherever the original covered a pixel wholly.
    let full = front.mean.iter().map(|m| lum(*m)).fold(0.0, f64::max);
    for (i, (f, b)) in front.mean.iter().zip(&both.mean).enumerate() {
        if lum(*f) == full {
            assert!(
                (lum(*b) - full).abs() < 1e-4 * full,
                "pixel {i}: {} vs {full}",
                lum(*b)
            );
        }
    }
    assert!(light_pixels(&both) > 4);
}

/// `pathlab info` on a good file: the counts, bounds, BVH and kernel of the Box and the two
/// cameras of Cameras.gltf.
#[test]
fn info_describes_a_good_file() {
    let (text, _) = ok(pathlab().args(["info", &data(BOX)]));
    for line in [
        "triangles:    12",
        "materials:    1",
        "textures:     0",
        "area lights:  0 emissive triangles",
        "punctual:     0 lights",
        "cameras:      0",
        "bounds:       [-0.5000, -0.5000, -0.5000] .. [0.5000, 0.5000, 0.5000]",
        "bvh:          ",
        "kernel:       path+independent+brute_force(12)+env+metal_rough",
    ] {
        assert!(text.contains(line), "info lacks {line:?}:\n{text}");
    }
    let (text, _) = ok(pathlab().args(["info", &data("Cameras/glTF-Embedded/Cameras.gltf")]));
    // Two cameras, the orthographic one skipped (and said so).
    assert!(text.contains("cameras:      1"), "{text}");
    assert!(
        text.contains("cameras[1] (on nodes[2]) is orthographic"),
        "{text}"
    );
    let (text, _) = ok(pathlab().arg("info"));
    for line in [
        "scene:        cornell-box (built-in)",
        "triangles:    32",
        "materials:    4",
        "area lights:  2 emissive triangles, total power 53.5408",
        "bounds:       [0.0000, 0.0000, 0.0000] .. [5.5600, 5.4880, 5.5920]",
        "features:     area_lights",
    ] {
        assert!(text.contains(line), "info lacks {line:?}:\n{text}");
    }
}

/// `pathlab stress --quick` runs every case and passes (its table ends in "0 failed"); one
/// case runs alone with `--case`; a case that does not exist is a failed check, exit status 1.
#[test]
fn stress_quick_passes_and_a_bad_case_fails() {
    let (table, _) = ok(pathlab().args(["stress", "--quick"]));
    let last = table.lines().rev().find(|l| !l.trim().is_empty()).unwrap();
    assert!(last.contains(" checks, 0 failed"), "{table}");
    for case in 1..=10 {
        assert!(
            table.contains(&format!("\n| {case} |")),
            "case {case} missing:\n{table}"
        );
    }
    let (one, _) = ok(pathlab().args(["stress", "--quick", "--case", "5"]));
    assert!(one.contains("| 5 |") && !one.contains("| 4 |"), "{one}");
    let out = pathlab().args(["stress", "--case", "99"]).output().unwrap();
    let (stdout, stderr) = texts(&out);
    assert_eq!(out.status.code(), Some(1), "{stdout}{stderr}");
    assert!(stdout.contains("1 checks, 1 failed"), "{stdout}");
    assert!(
        stdout.contains("| 99 |") && stdout.contains("error:"),
        "{stdout}"
    );
    assert!(stderr.contains("1 stress checks failed"), "{stderr}");
}

/// Kernels are built without wgpu's shader runtime checks (src/gpu/util.rs), and
/// `PATHLAB_SHADER_CHECKS=1` puts them back: a kernel that never indexes out of bounds gives the
/// same image either way, bit for bit. Three kernel variants: the brute-force Lambertian box, the
/// textured glTF-BSDF box, and a normal-mapped sample model, which takes the BVH kernel.
#[test]
fn shader_runtime_checks_do_not_change_the_image() {
    let scenes = [
        None,
        Some(data("../../scenes/cornell-box-materials.gltf")),
        Some(data(
            "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
        )),
    ];
    same_image_with_env_flag(&scenes, "PATHLAB_SHADER_CHECKS", "shader runtime checks on");
}

/// Renders each scene (`None`: the built-in box) at 24², 8 spp with the environment variable
/// `flag` unset and set to 1, and requires the same image bit for bit (mean and standard error),
/// not black; `what` names the difference in the message.
fn same_image_with_env_flag(scenes: &[Option<String>], flag: &str, what: &str) {
    for (i, scene) in scenes.iter().enumerate() {
        let render = |on: bool| {
            let exr = tmp(&format!("{flag}-{i}-{on}.exr"));
            let mut cmd = pathlab();
            cmd.arg("render");
            if let Some(s) = scene {
                cmd.arg(s);
            }
            if on {
                cmd.env(flag, "1");
            } else {
                cmd.env_remove(flag);
            }
            ok(cmd
                .args(["--width", "24", "--height", "24", "--spp", "8", "-o"])
                .arg(&exr));
            read_exr(&exr).unwrap()
        };
        let (off, on) = (render(false), render(true));
        assert!(
            off.mean.iter().any(|m| lum(*m) > 0.0),
            "scene {scene:?} rendered black"
        );
        assert_eq!(
            off.mean, on.mean,
            "scene {scene:?}: the image differs with {what}"
        );
        assert_eq!(off.std_error, on.std_error, "scene {scene:?}");
    }
}

/// The BVH traversal reads its records in 64-bit loads where the device has `SHADER_INT64`
/// (lavapipe has) and in 32-bit ones where it does not, or with `PATHLAB_NO_INT64=1`: the same
/// bytes and the same arithmetic, so the same image bit for bit. Two BVH-kernel scenes: a
/// normal-mapped sample model and the million-triangle MetalRoughSpheresNoTextures.
#[test]
fn bvh_record_loads_do_not_change_the_image() {
    let scenes = [
        Some(data(
            "NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb",
        )),
        Some(data(
            "MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb",
        )),
    ];
    same_image_with_env_flag(&scenes, "PATHLAB_NO_INT64", "the 32-bit record loads");
}
