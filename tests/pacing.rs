//! Submissions sized from their measured time (src/render/pacing.rs), on lavapipe with a pass
//! made slow on purpose: one pass of the glTF-materials Cornell box at 128² × 32 spp with 8
//! bounces is one submission of about 1 s unpaced (the Lambertian box, which this test used
//! before its kernel got 2.5× faster, now takes 0.15 s: too few submissions to test); paced at
//! 40 ms it must split into submissions near that target (on lavapipe: a few rows of 4096
//! samples each), and the image must stay bit for bit the unpaced one.

mod common;

use pathlab::integrator::Estimator;
use pathlab::render::{Pacing, RenderSettings, Renderer};
use pathlab::scene::builtin::{cornell_box, cornell_box_materials};
use std::time::Duration;

const TARGET: Duration = Duration::from_millis(40);

#[test]
fn paced_submissions_follow_the_target_and_keep_the_image() {
    let p = common::prepare(cornell_box_materials());
    let camera = p.scene.camera(None).unwrap();
    let base = RenderSettings {
        pass_spp: Some(32),
        ..common::settings(128, 8, 3)
    };
    let spp = 32;

    let mut unpaced = Renderer::with_estimator(
        p,
        &camera,
        &RenderSettings {
            pacing: Pacing::Unpaced,
            ..base.clone()
        },
        Estimator::default(),
    )
    .unwrap();
    unpaced.render_spp(spp).unwrap();
    assert_eq!(
        unpaced.pacer().submissions,
        0,
        "unpaced renders keep one submission per pass"
    );
    let want = unpaced.sums().unwrap();

    let mut paced = Renderer::with_estimator(
        p,
        &camera,
        &RenderSettings {
            pacing: Pacing::Target(TARGET),
            ..base
        },
        Estimator::default(),
    )
    .unwrap();
    paced.render_spp(spp).unwrap();
    let got = paced.sums().unwrap();
    assert_eq!(got.n, want.n);
    assert!(
        got.sum == want.sum && got.sum_sq == want.sum_sq,
        "pacing changed the image: it may only split passes at dispatch and row boundaries"
    );

    // The pass (one dispatch of 32 samples per pixel: 4 slices × 8) was split into tiles of
    // rows; after the first few submissions (which start at 65 536 samples, 16 rows, and grow at
    // most 4× a step) the
    // pacer aims at 60% of the target from the measured rate. The machine's load changes the
    // rate, but the pacer measures under the same load, so the typical submission stays near
    // the target; the bounds leave room for a noisy shared machine.
    let pacer = paced.pacer();
    let h = &pacer.history;
    eprintln!("{} submissions (s): {h:.3?}", h.len());
    let t = TARGET.as_secs_f64();
    if !common::ctx().is_cpu() {
        // On a GPU the whole render is a few milliseconds: nothing to split, nothing long.
        assert!(pacer.longest <= 3.0 * t, "{h:?}");
        return;
    }
    assert!(
        h.len() >= 8,
        "a ~1 s pass at 40 ms must take many submissions: {h:?}"
    );
    let mut settled: Vec<f64> = h[3..].to_vec();
    settled.sort_by(f64::total_cmp);
    let median = settled[settled.len() / 2];
    let p90 = settled[settled.len() * 9 / 10];
    assert!(
        median <= 1.5 * t && median >= 0.15 * t,
        "median submission {median:.4} s for a target of {t} s: {h:?}"
    );
    assert!(
        p90 <= 3.0 * t,
        "90th percentile {p90:.4} s for a target of {t} s: {h:?}"
    );
}

#[test]
fn cpu_drivers_are_unpaced_and_gpus_paced_by_default() {
    let p = common::prepare(cornell_box());
    let camera = p.scene.camera(None).unwrap();
    let mut r = Renderer::with_estimator(
        p,
        &camera,
        &common::settings(16, 2, 0),
        Estimator::default(),
    )
    .unwrap();
    r.render_spp(16).unwrap();
    if common::ctx().is_cpu() {
        assert_eq!(r.pacer().target(), None);
        assert_eq!(r.pacer().submissions, 0);
    } else {
        assert_eq!(r.pacer().target(), Some(pathlab::render::GPU_TARGET));
        assert!(r.pacer().submissions > 0);
    }
}
