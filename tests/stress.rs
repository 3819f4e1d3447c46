//! The stress suite (issue #7), one test per case, from the case definitions in
//! `pathlab::stress` that `pathlab stress` prints. Each case states its expected values and
//! tolerances there (Monte Carlo checks: 4 standard errors, fixed seeds). Run with
//! `--nocapture` to see each case's table.

use pathlab::gpu::GpuContext;
use pathlab::stress::{run_case, table, Env};
use std::sync::OnceLock;

fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        GpuContext::new(None).expect(
            "these tests need a Vulkan adapter: install lavapipe (apt-get install -y mesa-vulkan-drivers)",
        )
    })
}

fn check(id: u32) {
    let env = Env {
        ctx: ctx(),
        quick: false,
    };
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
