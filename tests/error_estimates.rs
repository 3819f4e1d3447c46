//! The error a render reports about itself is right: the per-sample variance estimate is unbiased,
//! the standard error it implies matches the observed spread of the mean over seeds, and on the
//! Cornell box the predicted RMSE matches the true RMSE against an independent reference.

mod common;

use pathlab::render::{PreparedScene, RenderSettings, Renderer};
use pathlab::sampler::SamplerKind;
use pathlab::stats::{PixelStats, PixelSums};

/// SplitMix64: a small, well-mixed generator for the synthetic estimator.
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Sums of `n` samples of F = U² (U uniform) in each of `pixels` pixels, one seed per pixel:
/// E[F] = 1/3, V[F] = 1/5 − 1/9 = 4/45, a skewed integrand with a known answer.
fn synthetic_sums(pixels: u32, n: u64, seed: u64) -> PixelSums {
    let mut sums = PixelSums::zeros(pixels, 1);
    for p in 0..pixels as usize {
        let mut rng = SplitMix(seed ^ (p as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
        for _ in 0..n {
            let u = rng.next_f64();
            let f = u * u;
            for c in 0..4 {
                sums.sum[p][c] += f;
                sums.sum_sq[p][c] += f * f;
            }
        }
    }
    sums.n = n;
    sums
}

fn mean_and_var(xs: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let n = xs.clone().count() as f64;
    let m = xs.clone().sum::<f64>() / n;
    (m, xs.map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0))
}

/// 20 000 seeds (pixels) of 8 samples each. The mean over seeds of the variance estimate s² is
/// within 4 of its standard errors of 4/45 (standard error = spread of s² / √20000, ≈ 0.7%).
#[test]
fn variance_estimate_is_unbiased() {
    let seeds = 20_000;
    let stats = synthetic_sums(seeds, 8, 1).stats();
    let (mean_s2, var_s2) = mean_and_var(stats.luminance_variance.iter().map(|&v| v as f64));
    let se = (var_s2 / seeds as f64).sqrt();
    let exact = 4.0 / 45.0;
    assert!(
        (mean_s2 - exact).abs() <= 4.0 * se,
        "mean of s² {mean_s2:.6} vs V[F] {exact:.6}, standard error {se:.6}"
    );
    // And the means are unbiased too (E = 1/3), within 4 standard errors.
    let (mean_x, var_x) = mean_and_var(stats.luminance_mean.iter().map(|&v| v as f64));
    assert!((mean_x - 1.0 / 3.0).abs() <= 4.0 * (var_x / seeds as f64).sqrt());
}

/// The predicted variance of the mean, mean over seeds of s²/n, matches the observed variance of
/// the 16-sample means over 20 000 seeds. The observed variance is known to a relative standard
/// error of about √(2/(S−1)) · √(1 + κ/2) ≈ 1.2% here (κ the excess kurtosis of the mean, small at
/// n = 16); the bound is 5% (four of those), and the predicted one is far more precise.
#[test]
fn predicted_standard_error_matches_the_spread_of_the_mean_over_seeds() {
    let seeds = 20_000;
    for n in [4u64, 16, 64] {
        let stats = synthetic_sums(seeds, n, 7 + n).stats();
        let (_, observed) = mean_and_var(stats.luminance_mean.iter().map(|&v| v as f64));
        let predicted = stats
            .std_error
            .iter()
            .map(|s| (s[1] as f64).powi(2))
            .sum::<f64>()
            / seeds as f64;
        let exact = 4.0 / 45.0 / n as f64;
        let tol = if n == 4 { 0.06 } else { 0.05 };
        assert!(
            (predicted / observed - 1.0).abs() < tol,
            "n = {n}: predicted {predicted:.3e}, observed {observed:.3e}"
        );
        assert!((predicted / exact - 1.0).abs() < 0.02, "n = {n}");
    }
}

fn render(scene: &'static PreparedScene<'static>, seed: u32, spp: u64) -> PixelStats {
    render_with(scene, SamplerKind::Independent, seed, spp)
}

fn render_with(
    scene: &'static PreparedScene<'static>,
    sampler: SamplerKind,
    seed: u32,
    spp: u64,
) -> PixelStats {
    let camera = scene.scene.camera(None).unwrap();
    let settings = RenderSettings {
        width: 32,
        height: 32,
        max_depth: 8,
        seed,
        sampler,
        ..Default::default()
    };
    let mut r = Renderer::new(scene, &camera, &settings).unwrap();
    r.render_spp(spp).unwrap();
    r.sums().unwrap().stats()
}

/// The Cornell box's 2048-spp reference (seed 0xBEEF): its luminance and its own mean-square
/// error (predicted from its samples), subtracted from the observed MSE below.
fn reference(scene: &'static PreparedScene<'static>) -> (Vec<f64>, f64) {
    let reference = render(scene, 0xBEEF, 2048);
    let pixels = reference.luminance_mean.len() as f64;
    let ref_mse = reference
        .luminance_variance
        .iter()
        .map(|&v| v as f64 / reference.n as f64)
        .sum::<f64>()
        / pixels;
    let mean = reference.luminance_mean.iter().map(|&m| m as f64).collect();
    (mean, ref_mse)
}

/// One replica: its per-pixel luminance means and the per-pixel variance of those means that
/// its own samples predict (s²/n; unused by the replica-spread predictor).
struct Replica {
    mean: Vec<f64>,
    var_of_mean: Vec<f64>,
}

fn replica(img: &PixelStats) -> Replica {
    Replica {
        mean: img.luminance_mean.iter().map(|&m| m as f64).collect(),
        var_of_mean: img
            .luminance_variance
            .iter()
            .map(|&v| v as f64 / img.n as f64)
            .collect(),
    }
}

/// Predicted over true RMSE of `replicas` against `reference` (whose own MSE `ref_mse` is taken
/// off the observed MSE): the prediction from each replica's samples, or with `spread` the
/// unbiased variance of each pixel over the replicas.
fn rmse_ratio(replicas: &[&Replica], reference: &[f64], ref_mse: f64, spread: bool) -> f64 {
    let (r, px) = (replicas.len() as f64, reference.len() as f64);
    let mut predicted = 0.0;
    let mut observed = 0.0;
    for (p, &truth) in reference.iter().enumerate() {
        let mean = replicas.iter().map(|x| x.mean[p]).sum::<f64>() / r;
        predicted += if spread {
            replicas
                .iter()
                .map(|x| (x.mean[p] - mean).powi(2))
                .sum::<f64>()
                / (r - 1.0)
        } else {
            replicas.iter().map(|x| x.var_of_mean[p]).sum::<f64>() / r
        };
        observed += replicas
            .iter()
            .map(|x| (x.mean[p] - truth).powi(2))
            .sum::<f64>()
            / r;
    }
    (predicted / px / (observed / px - ref_mse)).sqrt()
}

/// Asserts predicted/true RMSE = 1 within 4 standard errors, the standard error by the
/// jackknife over the (independent) replicas. Returns the ratio and its standard error.
fn assert_prediction(
    name: &str,
    replicas: &[Replica],
    reference: &[f64],
    ref_mse: f64,
    spread: bool,
) -> (f64, f64) {
    let all: Vec<&Replica> = replicas.iter().collect();
    let ratio = rmse_ratio(&all, reference, ref_mse, spread);
    let r = replicas.len() as f64;
    let leave_one_out: Vec<f64> = (0..replicas.len())
        .map(|i| {
            let rest: Vec<&Replica> = all
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, x)| *x)
                .collect();
            rmse_ratio(&rest, reference, ref_mse, spread)
        })
        .collect();
    let m = leave_one_out.iter().sum::<f64>() / r;
    let se = ((r - 1.0) / r * leave_one_out.iter().map(|x| (x - m).powi(2)).sum::<f64>()).sqrt();
    let z = (ratio - 1.0) / se;
    println!("{name}: predicted/true RMSE {ratio:.3} ± {se:.3} (jackknife), {z:.2} σ");
    assert!(
        z.abs() < 4.0,
        "{name}: predicted/true RMSE {ratio:.3} ± {se:.3} is {z:.2} σ from 1"
    );
    (ratio, se)
}

/// Cornell box, 32×32, independent sampler, 64 spp: the RMSE predicted from the samples,
/// sqrt(mean_p s²_p / n), against the true RMSE against a 2048-spp reference of another seed with
/// the reference's own error subtracted. Sixteen replicas (seeds 1..16), both sides averaged;
/// the ratio is 1 within 4 standard errors (see [`assert_prediction`]).
#[test]
fn cornell_box_predicted_and_true_rmse_agree_at_64_spp() {
    let scene = common::prepare(pathlab::scene::builtin::cornell_box());
    let (reference, ref_mse) = reference(scene);
    let replicas: Vec<Replica> = (1..=16)
        .map(|seed| replica(&render(scene, seed, 64)))
        .collect();
    assert_prediction("independent, 64 spp", &replicas, &reference, ref_mse, false);
}

/// The replica-spread predictor `pathlab converge` uses for dependent samplers: the unbiased
/// variance of each pixel over R = 16 replicas (seeds 1..16) of the Sobol sampler at 16 spp,
/// averaged over pixels, predicts the mean-square error against the reference. Ratio of RMSEs 1
/// within 4 standard errors (see [`assert_prediction`]).
#[test]
fn replica_spread_predicts_the_error_of_a_dependent_sampler() {
    let scene = common::prepare(pathlab::scene::builtin::cornell_box());
    let (reference, ref_mse) = reference(scene);
    let replicas: Vec<Replica> = (1..=16)
        .map(|seed| replica(&render_with(scene, SamplerKind::Sobol, seed, 16)))
        .collect();
    assert_prediction(
        "sobol replica spread, 16 spp",
        &replicas,
        &reference,
        ref_mse,
        true,
    );
}
