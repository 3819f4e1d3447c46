//! The renderer driven one tile at a time, as the preview drives it, without a window: passes
//! of whole dispatches split into tiles of rows give `render`'s sums bit for bit, peeking at the
//! sums changes nothing, and a restart (or a camera set back) starts the same sequence again.

mod common;

use pathlab::render::{RenderSettings, Renderer};
use pathlab::scene::builtin;
use pathlab::stats::PixelSums;

fn settings() -> RenderSettings {
    RenderSettings {
        width: 24,
        height: 16,
        max_depth: 4,
        seed: 5,
        ..Default::default()
    }
}

/// Runs sweeps of `spp_per_pass` (the last one shorter) in tiles of the given row counts, in
/// turn, until `total` spp; peeks at the sums after every tile when `peek`.
fn tiled(r: &mut Renderer, total: u64, spp_per_pass: u32, rows: &[u32], peek: bool) {
    let mut turn = 0;
    while let Some(mut sweep) = r.begin_sweep(spp_per_pass, Some(total)) {
        loop {
            let done = r.run_tile(&mut sweep, rows[turn % rows.len()]).unwrap();
            turn += 1;
            if peek {
                r.peek_sums().unwrap();
            }
            if done {
                break;
            }
        }
    }
    assert_eq!(r.samples_done(), total);
}

#[test]
fn tiled_passes_give_render_sums_bit_for_bit() {
    let scene = common::prepare(builtin::cornell_box());
    let camera = scene.scene.camera(None).unwrap();
    let s = settings();
    let total = 28; // three whole dispatches and a partial one
    let reference: PixelSums = {
        let mut r = Renderer::new(scene, &camera, &s).unwrap();
        r.render_spp(total).unwrap();
        r.sums().unwrap()
    };
    assert!(reference.sum.iter().any(|p| p[3] > 0.0), "a black image");

    let mut r = Renderer::new(scene, &camera, &s).unwrap();
    tiled(&mut r, total, 8, &[3, 1, 5, 16], true);
    assert_eq!(
        r.peek_sums().unwrap(),
        reference,
        "tiles of 3, 1, 5, 16 rows"
    );

    // A restart starts the same sequence again; so does setting the camera back.
    r.restart().unwrap();
    assert_eq!(r.samples_done(), 0);
    assert_eq!(r.peek_sums().unwrap().n, 0);
    tiled(&mut r, total, 16, &[16], false);
    assert_eq!(
        r.sums().unwrap(),
        reference,
        "whole-image passes of 16 after a restart"
    );

    let mut moved = camera.clone();
    moved.position += moved.right() * 0.3;
    r.set_camera(&moved).unwrap();
    tiled(&mut r, total, 8, &[7], false);
    let elsewhere = r.peek_sums().unwrap();
    assert_ne!(
        elsewhere.sum, reference.sum,
        "the camera move changed nothing"
    );
    r.set_camera(&camera).unwrap();
    tiled(&mut r, total, 24, &[2, 9], false);
    assert_eq!(
        r.peek_sums().unwrap(),
        reference,
        "after setting the camera back"
    );

    // Sub-dispatch passes (1 spp) take the same samples; only the f32 summation order differs.
    r.restart().unwrap();
    tiled(&mut r, total, 1, &[16], false);
    let fine = r.peek_sums().unwrap();
    for (a, b) in fine.sum.iter().zip(&reference.sum) {
        for c in 0..4 {
            assert!(
                (a[c] - b[c]).abs() <= 1e-5 * b[c].abs().max(1e-3),
                "{a:?} vs {b:?}"
            );
        }
    }
}
