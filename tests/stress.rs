//! The stress suite (issue #7), one test per case, from the case definitions in
//! `pathlab::stress` that `pathlab stress` prints. Each case states its expected values and
//! tolerances there (Monte Carlo checks: 4 standard errors, fixed seeds). Run with
//! `--nocapture` to see each case's table.

mod common;

use common::ctx;
use pathlab::stress::{run_case, table, Env};

fn check(id: u32) {
    check_mode(id, false);
}

fn check_mode(id: u32, quick: bool) {
    let env = Env { ctx: ctx(), quick };
    let t = std::time::Instant::now();
    let rows = run_case(&env, id).unwrap_or_else(|e| panic!("case {id} did not run: {e:#}"));
    let t = t.elapsed().as_secs_f64();
    let text = table(&rows);
    println!("case {id}, {t:.1} s\n{text}");
    assert!(!rows.is_empty());
    assert!(rows.iter().all(|r| r.pass), "case {id} failed:\n{text}");
}

#[test]
fn case_01_tiny_bright_light() {
    check(1);
}

#[test]
fn case_02_grazing_light() {
    check(2);
}

#[test]
fn case_03_scale() {
    check(3);
}

#[test]
fn case_04_far_from_origin() {
    check(4);
}

#[test]
fn case_05_degenerate_input() {
    check(5);
}

#[test]
fn case_06_furnace_depth_and_russian_roulette() {
    check(6);
}

#[test]
fn case_07_long_accumulation() {
    check(7);
}

#[test]
fn case_08_non_finite_values() {
    check(8);
}

#[test]
fn case_09_dynamic_range() {
    check(9);
}

#[test]
fn case_10_extreme_images() {
    check(10);
}

/// Tiles never exceed their pixel budget and never exceed the image.
#[test]
fn tile_sizes_fit_the_limit() {
    use pathlab::render::tile_size;
    for (w, h, max) in [
        (8192, 8192, 1 << 20),
        (1, 4096, 100),
        (36, 26, 100),
        (5, 3, 1),
    ] {
        let (tw, th) = tile_size(w, h, max);
        assert!(
            tw >= 1 && th >= 1 && tw as u64 * th as u64 <= max,
            "{w}×{h}: {tw}×{th}"
        );
        assert!(tw <= w && th <= h);
    }
    assert_eq!(tile_size(8192, 8192, 1 << 20), (1024, 1024));
    assert_eq!(tile_size(36, 26, 100), (8, 12));
}

/// The radiance scale is the power of two nearest the largest emission, 1 without emitters.
#[test]
fn radiance_scale_is_a_power_of_two_near_the_largest_emission() {
    use pathlab::render::radiance_scale;
    use pathlab::scene::builtin;
    // The Cornell box's light is (17, 12, 4): 2^4.09 → 16.
    assert_eq!(radiance_scale(&builtin::cornell_box()), 16.0);
    assert_eq!(
        radiance_scale(&builtin::furnace_sphere(0.5, 1e20, 0)),
        2f64.powi(66)
    );
    assert_eq!(
        radiance_scale(&builtin::furnace_sphere(0.5, 1e-20, 0)),
        2f64.powi(-66)
    );
    let mut dark = builtin::cornell_box();
    for m in &mut dark.materials {
        m.emission = glam::Vec3::ZERO;
    }
    assert_eq!(radiance_scale(&dark), 1.0);
}

/// `pathlab stress --quick` (smaller images, fewer samples) passes too: every case, so that the
/// quick mode users run first cannot regress.
#[test]
fn quick_mode_passes_every_case() {
    for case in pathlab::stress::CASES {
        check_mode(case.id, true);
    }
}
