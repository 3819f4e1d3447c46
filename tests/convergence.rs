//! Convergence rates of the samplers on analytic pixel integrals over `[0, 1)²`, on the CPU with
//! the Rust twins (bit-identical to the WGSL samplers: `tests/sampler.rs` proves it).
//!
//! For each sample count N the root-mean-square error of the N-sample mean is measured over
//! independent replicas (seeds 0..63, one pixel), and the rate is the least-squares slope of
//! ln RMSE against ln N over N = 16, 64, 256, 1024, 4096. With 64 replicas each RMSE is known to
//! about ±9% (relative standard error 1/√(2·64)), so a fitted slope over a 256× range of N is
//! known to about ±0.02; the asserted margins are five times that or more around the theory:
//! - independent: −1/2 for any square-integrable integrand;
//! - jittered stratification in 2D: −1 on a smooth integrand, −3/4 with an edge
//!   (variance N^-(1+2/d) and N^-(1+1/d), d = 2);
//! - Owen-scrambled Sobol: −3/2 on a smooth integrand (up to a log factor), −3/4 with an edge;
//! - Latin hypercube: −3/2 on an additive smooth integrand (each 1D part is stratified), while on
//!   a non-additive one the interaction term eventually leaves −1/2.
//!
//! Run with `cargo test --release --test convergence -- --nocapture --test-threads=1` for the
//! table of fitted slopes.

use pathlab::sampler::{sample_2d, SamplerKind};
use std::f64::consts::PI;

const NS: [u32; 5] = [16, 64, 256, 1024, 4096];
const SEEDS: u32 = 64;
const PIXEL: u32 = 7;

/// An integrand on the unit square with its exact integral.
struct Integrand {
    name: &'static str,
    f: fn(f64, f64) -> f64,
    exact: f64,
}

/// cos(2x + 3y): smooth and not separable. ∫∫ = (cos 2 + cos 3 − cos 5 − 1) / 6.
fn smooth() -> Integrand {
    Integrand {
        name: "smooth cos(2x+3y)",
        f: |x, y| (2.0 * x + 3.0 * y).cos(),
        exact: (2f64.cos() + 3f64.cos() - 5f64.cos() - 1.0) / 6.0,
    }
}

/// The indicator of a disc of radius 0.45 centred at (0.52, 0.47), inside the square: π 0.45².
fn disc() -> Integrand {
    Integrand {
        name: "edge: disc",
        f: |x, y| ((x - 0.52).powi(2) + (y - 0.47).powi(2) < 0.45 * 0.45) as u8 as f64,
        exact: PI * 0.45 * 0.45,
    }
}

/// The half-plane y < 0.2 + 0.55 x (an edge at 29°, crossing the square): area 0.2 + 0.275.
fn half_plane() -> Integrand {
    Integrand {
        name: "edge: half-plane",
        f: |x, y| (y < 0.2 + 0.55 * x) as u8 as f64,
        exact: 0.475,
    }
}

/// x² + sin(πy): smooth and additive. ∫∫ = 1/3 + 2/π.
fn additive() -> Integrand {
    Integrand {
        name: "additive x²+sin(πy)",
        f: |x, y| x * x + (PI * y).sin(),
        exact: 1.0 / 3.0 + 2.0 / PI,
    }
}

/// The N-sample estimate of `g` in `pixel` with `seed`, from the first 2D pair.
fn estimate(kind: SamplerKind, g: &Integrand, pixel: u32, seed: u32, n: u32) -> f64 {
    let sum: f64 = (0..n)
        .map(|i| {
            let [x, y] = sample_2d(kind, pixel, i, 0, seed, n);
            (g.f)(x as f64, y as f64)
        })
        .sum();
    sum / n as f64
}

fn rmse(kind: SamplerKind, g: &Integrand, n: u32) -> f64 {
    let mse: f64 = (0..SEEDS)
        .map(|seed| (estimate(kind, g, PIXEL, seed, n) - g.exact).powi(2))
        .sum::<f64>()
        / SEEDS as f64;
    mse.sqrt()
}

/// Least-squares slope of ln y against ln x.
fn log_slope(xs: &[f64], ys: &[f64]) -> f64 {
    let lx: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
    let ly: Vec<f64> = ys.iter().map(|y| y.ln()).collect();
    let n = lx.len() as f64;
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// The fitted rate of `kind` on `g` over the counts `ns`, printed with its RMSEs.
fn rate_over(kind: SamplerKind, g: &Integrand, ns: &[u32]) -> f64 {
    let errs: Vec<f64> = ns.iter().map(|&n| rmse(kind, g, n)).collect();
    let xs: Vec<f64> = ns.iter().map(|&n| n as f64).collect();
    let slope = log_slope(&xs, &errs);
    let cells: Vec<String> = ns
        .iter()
        .zip(&errs)
        .map(|(n, e)| format!("N={n}: {e:.2e}"))
        .collect();
    println!(
        "| {:<11} | {:<20} | {slope:+.3} | {} |",
        kind.name(),
        g.name,
        cells.join(", ")
    );
    slope
}

fn rate(kind: SamplerKind, g: &Integrand) -> f64 {
    rate_over(kind, g, &NS)
}

#[test]
fn independent_converges_at_rate_one_half() {
    for g in [smooth(), disc(), half_plane(), additive()] {
        let s = rate(SamplerKind::Independent, &g);
        assert!((-0.6..=-0.4).contains(&s), "{}: slope {s}", g.name);
    }
}

#[test]
fn stratified_and_sobol_converge_faster_on_a_smooth_integrand() {
    let g = smooth();
    let strat = rate(SamplerKind::Stratified, &g);
    assert!(
        strat <= -0.85,
        "stratified smooth slope {strat} (theory −1)"
    );
    let sobol = rate(SamplerKind::Sobol, &g);
    assert!(sobol <= -1.2, "sobol smooth slope {sobol} (theory −1.5)");
}

#[test]
fn stratified_and_sobol_converge_at_three_quarters_with_an_edge() {
    for g in [disc(), half_plane()] {
        for kind in [SamplerKind::Stratified, SamplerKind::Sobol] {
            let s = rate(kind, &g);
            assert!(
                (-0.95..=-0.6).contains(&s),
                "{} {}: slope {s} (theory −0.75)",
                kind.name(),
                g.name
            );
        }
    }
}

#[test]
fn stratified_converges_with_non_square_counts() {
    // N = 12, 50, 200, 800, 3200: column layouts 3×4, 7 columns of 7 or 8, 14 of 14 or 15, …
    let s = rate_over(
        SamplerKind::Stratified,
        &smooth(),
        &[12, 50, 200, 800, 3200],
    );
    assert!(
        s <= -0.85,
        "stratified smooth slope {s} at non-square N (theory −1)"
    );
}

#[test]
fn lhs_stratifies_additive_integrands_only() {
    let s = rate(SamplerKind::Lhs, &additive());
    assert!(s <= -1.2, "lhs additive slope {s} (theory −1.5)");
    // On the non-additive integrand the interaction term is not stratified: the rate tends to
    // −1/2, but LHS is never worse than independent sampling (Owen 1997: variance ≤ N/(N−1) of
    // it), so its RMSE stays below independent's at every N (within their ±9% sampling errors).
    let g = smooth();
    let lhs = rate(SamplerKind::Lhs, &g);
    assert!(lhs <= -0.4, "lhs smooth slope {lhs}");
    for n in NS {
        let (a, b) = (
            rmse(SamplerKind::Lhs, &g, n),
            rmse(SamplerKind::Independent, &g, n),
        );
        assert!(a < 1.3 * b, "N {n}: lhs RMSE {a} vs independent {b}");
    }
}

#[test]
fn fixed_converges_like_independent_with_errors_shared_by_pixels() {
    // Per pixel, `fixed` is an independent sampler: rate −1/2.
    let g = smooth();
    let s = rate(SamplerKind::Fixed, &g);
    assert!((-0.6..=-0.4).contains(&s), "fixed slope {s}");

    // Across pixels: two pixels integrating the same function make exactly the same error.
    let same: Vec<(f64, f64)> = (0..64)
        .map(|seed| {
            (
                estimate(SamplerKind::Fixed, &g, 100, seed, 64),
                estimate(SamplerKind::Fixed, &g, 101, seed, 64),
            )
        })
        .collect();
    assert!(same.iter().all(|(a, b)| a == b), "fixed: pixels differ");

    // Two neighbouring pixels integrating slightly different functions
    // (cos(2x + 3y) and cos(2x + 3y + 0.2)); their errors over 1024 replicas at N = 64 are almost
    // the same for `fixed` (correlation ≥ 0.95) and uncorrelated for `independent` (|r| < 4
    // standard errors, 4/√1024 = 0.125).
    let g2 = Integrand {
        name: "shifted",
        f: |x, y| (2.0 * x + 3.0 * y + 0.2).cos(),
        exact: ((2.2f64).cos() + (3.2f64).cos() - (5.2f64).cos() - (0.2f64).cos()) / 6.0,
    };
    let replicas = 1024;
    for kind in [SamplerKind::Fixed, SamplerKind::Independent] {
        let (mut e1, mut e2) = (Vec::new(), Vec::new());
        for seed in 0..replicas {
            e1.push(estimate(kind, &g, 100, seed, 64) - g.exact);
            e2.push(estimate(kind, &g2, 101, seed, 64) - g2.exact);
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (m1, m2) = (mean(&e1), mean(&e2));
        // Both estimators are unbiased: the mean error is within 4 standard errors of 0.
        for (m, e) in [(m1, &e1), (m2, &e2)] {
            let sd =
                (e.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (replicas - 1) as f64).sqrt();
            assert!(
                m.abs() < 4.0 * sd / (replicas as f64).sqrt(),
                "{} biased",
                kind.name()
            );
        }
        let cov: f64 = e1.iter().zip(&e2).map(|(a, b)| (a - m1) * (b - m2)).sum();
        let v1: f64 = e1.iter().map(|a| (a - m1).powi(2)).sum();
        let v2: f64 = e2.iter().map(|b| (b - m2).powi(2)).sum();
        let r = cov / (v1 * v2).sqrt();
        println!(
            "{}: correlation of neighbouring pixels' errors {r:+.4}",
            kind.name()
        );
        if kind == SamplerKind::Fixed {
            assert!(r >= 0.95, "fixed: r = {r}");
        } else {
            assert!(r.abs() < 0.125, "independent: r = {r}");
        }
    }
}
