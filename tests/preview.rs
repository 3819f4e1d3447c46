//! `pathlab preview` end to end, in a window on a virtual X server (xvfb-run) with lavapipe:
//! a fixed-spp preview saves its image, and it is `pathlab render`'s image with the same scene,
//! seed, spp and size. The windowless half (camera, keys, resets, resizes, pass sizes) is
//! unit-tested in `src/preview/control.rs`.
//!
//! ## Tolerance
//! None for the saved image: the preview runs `render`'s kernel through the same `Renderer`, in
//! passes of whole dispatches (8 samples per pixel, the last one possibly partial), so every
//! dispatch has the same parameters as one of `render`'s and the GPU adds the same f32 values in
//! the same order; the means, variances and PNG bytes are equal bit for bit, whatever pass sizes
//! the frame budget picked. The screenshot (what the window displays) is tone mapped on the GPU
//! in f32 from the f32 sums, the PNG on the host in f64 from the folded sums: they may round to
//! neighbouring 8-bit levels, so it is allowed 1 level per channel outside the statistics
//! overlay's box at the top left; inside it, the screenshot must differ (the box darkens the frame
//! and the text is white), and the saved images never show it.
#![cfg(feature = "preview")]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

fn dir() -> PathBuf {
    common::shared_temp_dir("preview")
}

fn has_xvfb_run() -> bool {
    Command::new("sh")
        .args(["-c", "command -v xvfb-run"])
        .output()
        .is_ok_and(|o| o.status.success())
}

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{cmd:?} failed:\n{stderr}");
    stderr
}

fn rgb8(path: &Path) -> image::RgbImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8()
}

/// Passes and tiles from the preview's summary line ("… in P passes … as T tiles …").
fn passes_and_tiles(log: &str) -> (u64, u64) {
    let line = log
        .lines()
        .find(|l| l.starts_with("preview: "))
        .unwrap_or_else(|| panic!("no summary line in\n{log}"));
    let number_before = |word: &str| -> u64 {
        let words: Vec<&str> = line.split_whitespace().collect();
        let i = words.iter().position(|w| *w == word).unwrap();
        words[i - 1].parse().unwrap()
    };
    (number_before("passes"), number_before("tiles"))
}

/// The overlay's box from the preview's log ("wrote … (overlay W×H at the top left)").
fn overlay_box(log: &str) -> (u32, u32) {
    let line = log
        .lines()
        .find(|l| l.contains("(overlay "))
        .unwrap_or_else(|| panic!("no overlay size in\n{log}"));
    let size = line
        .split("(overlay ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .unwrap();
    let (w, h) = size.split_once('×').unwrap();
    (w.parse().unwrap(), h.parse().unwrap())
}

/// Runs the preview (`preview_options` on top of `options`) and `render` with the same `options`
/// at `w`×`h`, compares what they write and returns the preview's (passes, tiles).
fn preview_matches_render(
    name: &str,
    w: u32,
    h: u32,
    options: &[&str],
    preview_options: &[&str],
) -> (u64, u64) {
    let d = dir();
    let (png, shot, out_png) = (
        d.join(format!("{name}-preview.png")),
        d.join(format!("{name}-shot.png")),
        d.join(format!("{name}-render.png")),
    );
    let size = [
        "--width".to_string(),
        w.to_string(),
        "--height".to_string(),
        h.to_string(),
    ];
    let t = Instant::now();
    let log = run(Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 320x240x24"])
        .arg(env!("CARGO_BIN_EXE_pathlab"))
        .arg("preview")
        .args(&size)
        .args(options)
        .args(preview_options)
        .arg("--save")
        .arg(&png)
        .arg("--screenshot")
        .arg(&shot));
    eprintln!(
        "{name}: preview in {:.1} s\n{log}",
        t.elapsed().as_secs_f64()
    );
    let t = Instant::now();
    run(Command::new(env!("CARGO_BIN_EXE_pathlab"))
        .arg("render")
        .args(&size)
        .args(options)
        .arg("--quiet")
        .arg("-o")
        .arg(&out_png)
        .arg("-o")
        .arg(out_png.with_extension("exr")));
    eprintln!("{name}: render in {:.1} s", t.elapsed().as_secs_f64());

    // The saved images: equal bit for bit.
    let a = pathlab::output::read_exr(&png.with_extension("exr")).unwrap();
    let b = pathlab::output::read_exr(&out_png.with_extension("exr")).unwrap();
    assert_eq!((a.width, a.height), (w, h));
    assert_eq!((b.width, b.height), (w, h));
    assert!(
        a.mean.iter().flatten().any(|&v| v > 0.0),
        "{name}: the preview's image is black"
    );
    let differing = a.mean.iter().zip(&b.mean).filter(|(x, y)| x != y).count();
    assert_eq!(
        differing, 0,
        "{name}: {differing} pixels of the mean differ"
    );
    assert_eq!(a.variance, b.variance, "{name}: the variance layers differ");
    assert_eq!(a.spp, b.spp);
    assert_eq!(a.attributes.get("spp"), b.attributes.get("spp"));
    assert_eq!(rgb8(&png), rgb8(&out_png), "{name}: the PNGs differ");

    // The window's frame: the same picture, within one 8-bit level, outside the overlay's box.
    let s = rgb8(&shot);
    assert_eq!(
        s.dimensions(),
        (w, h),
        "{name}: the window is not the image's size"
    );
    let reference = rgb8(&out_png);
    let (bw, bh) = overlay_box(&log);
    assert!(
        bw > 0 && bh > 0 && bh < h,
        "{name}: overlay box {bw}×{bh} in a {w}×{h} frame"
    );
    let (mut worst, mut inside, mut text, mut darker, mut brighter) = (0, 0, 0, 0, 0);
    for (x, y, p) in s.enumerate_pixels() {
        let r = reference.get_pixel(x, y);
        if x < bw && y < bh {
            // Inside the box: white text, the rest darker than the image (black stays black).
            inside += 1;
            if p.0 == [255; 3] {
                text += 1;
            } else if p.0.iter().zip(r.0).all(|(&a, b)| a <= b) {
                darker += (p != r) as u32;
            } else {
                brighter += 1;
            }
        } else {
            worst =
                p.0.iter()
                    .zip(r.0)
                    .map(|(&a, b)| a.abs_diff(b))
                    .fold(worst, u8::max);
        }
    }
    eprintln!(
        "{name}: overlay {bw}×{bh}: {inside} pixels, {text} text, {darker} darkened, {brighter} brighter"
    );
    assert!(
        worst <= 1,
        "{name}: the window shows a pixel {worst} levels off outside the overlay"
    );
    assert!(text > 0, "{name}: no text in the overlay's box");
    assert_eq!(
        brighter, 0,
        "{name}: pixels of the overlay's box are brighter"
    );
    assert!(
        2 * (text + darker) > inside,
        "{name}: the overlay's box hardly differs from the saved image"
    );
    passes_and_tiles(&log)
}

#[test]
fn preview_saves_the_image_render_writes() {
    // The README's bit-for-bit claim rests on this test: without a virtual X server it fails,
    // it never passes unrun.
    assert!(
        has_xvfb_run(),
        "xvfb-run is not installed: this test needs it (apt-get install xvfb xauth, as .ci/setup \
         does); the headless build (--no-default-features) has no preview and no such test"
    );
    // 36 spp: four whole dispatches and a partial one; a non-square image catches row/column
    // mix-ups between the accumulator, the display and the screenshot.
    // A 1 ms frame budget makes the passes run as tiles of a few rows.
    let (passes, tiles) = preview_matches_render(
        "path",
        48,
        40,
        &["--spp", "36", "--seed", "7"],
        &["--frame-ms", "1"],
    );
    assert!(
        tiles > passes,
        "{passes} passes ran as {tiles} tiles: none was tiled"
    );
    // A sampler that needs the planned total, and another integrator.
    preview_matches_render(
        "direct",
        40,
        32,
        &[
            "--spp",
            "20",
            "--seed",
            "3",
            "--sampler",
            "stratified",
            "--integrator",
            "direct",
            "--strategy",
            "light-area",
        ],
        &[],
    );
}

#[test]
fn preview_refuses_bad_options_before_opening_a_window() {
    for (args, wanted) in [
        (&["--spp", "0"][..], "--spp must be at least 1"),
        (&["--screenshot", "x.png"][..], "--screenshot needs --spp"),
        (&["--spp", "4", "--save", "x.jpg"][..], "x.jpg"),
        (&["--frame-ms", "0"][..], "--frame-ms"),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_pathlab"))
            .arg("preview")
            .args(args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(stderr.contains(wanted), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    // No display at all: a clear error, not a panic.
    let out = Command::new(env!("CARGO_BIN_EXE_pathlab"))
        .args(["preview", "--spp", "1", "--save"])
        .arg(dir().join("nodisplay.png"))
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("display"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}
