//! Per-pixel statistics: unbiasedness of the variance, calibration of the standard error,
//! precision on large-offset data and the image-wide relative error.
//!
//! Each pixel of a synthetic image is an independent experiment fed by its own PCG32 stream, so
//! one `PixelSums::stats()` call gives thousands of replicate estimates. Every Monte Carlo
//! assertion states its expected value and a tolerance in standard errors of the replicate mean.

use pathlab::stats::{luminance, PixelStats, PixelSums, LUMINANCE_WEIGHTS};

// A small PCG32 (O'Neill, XSH-RR) so that the test data is fixed and independent of any crate.

struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Self {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(6364136223846793005).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform on [0, 1) with 53 random bits.
    fn uniform(&mut self) -> f64 {
        let hi = (self.next_u32() >> 5) as u64;
        let lo = (self.next_u32() >> 6) as u64;
        ((hi << 26) | lo) as f64 / (1u64 << 53) as f64
    }

    /// Exponential with rate 1 (mean 1, variance 1).
    fn exponential(&mut self) -> f64 {
        -(1.0 - self.uniform()).ln()
    }
}

/// Accumulates `n` RGB samples per pixel from `sample(rng)` into four-channel sums, the
/// luminance channel computed per sample as the renderer does. Samples are rounded to f32 first,
/// as GPU radiance is.
fn accumulate(
    width: u32,
    height: u32,
    n: u64,
    seed: u64,
    mut sample: impl FnMut(&mut Pcg32) -> [f64; 3],
) -> PixelSums {
    let mut sums = PixelSums::zeros(width, height);
    sums.n = n;
    for (pixel, (sum, sum_sq)) in sums.sum.iter_mut().zip(sums.sum_sq.iter_mut()).enumerate() {
        let mut rng = Pcg32::new(seed, pixel as u64);
        for _ in 0..n {
            let rgb = sample(&mut rng).map(|v| v as f32);
            let x = [rgb[0], rgb[1], rgb[2], luminance(rgb)].map(|v| v as f64);
            for c in 0..4 {
                sum[c] += x[c];
                sum_sq[c] += x[c] * x[c];
            }
        }
    }
    sums
}

/// Mean and standard error of the mean of a set of replicate values.
fn mean_and_error(values: impl Iterator<Item = f64> + Clone) -> (f64, f64) {
    let count = values.clone().count() as f64;
    let mean = values.clone().sum::<f64>() / count;
    let var = values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / (count - 1.0);
    (mean, (var / count).sqrt())
}

/// Asserts |observed − expected| ≤ k·σ and returns the deviation in σ.
fn assert_within(what: &str, observed: f64, expected: f64, sigma: f64, k: f64) -> f64 {
    let z = (observed - expected) / sigma;
    assert!(
        z.abs() <= k,
        "{what}: observed {observed}, expected {expected}, σ = {sigma}: {z:.2} σ (limit {k} σ)"
    );
    z
}

// Unbiasedness: R ~ U[0,1) (σ² = 1/12), G ~ Exp(1) (σ² = 1), B ~ 3 + 2·U (σ² = 4/12).

const REPLICATES_W: u32 = 160;
const REPLICATES_H: u32 = 125; // 20 000 independent pixels

fn mixed_sample(rng: &mut Pcg32) -> [f64; 3] {
    [rng.uniform(), rng.exponential(), 3.0 + 2.0 * rng.uniform()]
}

#[test]
fn variance_is_unbiased_for_uniform_and_exponential_samples() {
    // With n = 8 the biased 1/n estimator is low by σ²/8, which this test resolves at > 7 σ
    // in every channel, so passing it really distinguishes 1/(n−1) from 1/n.
    let n = 8;
    let stats = accumulate(REPLICATES_W, REPLICATES_H, n, 0x5eed_0001, mixed_sample).stats();
    let true_var = [1.0 / 12.0, 1.0, 4.0 / 12.0];
    for c in 0..3 {
        let (mean_var, sigma) = mean_and_error(stats.variance.iter().map(|v| v[c] as f64));
        assert_within(
            &format!("mean variance, channel {c}"),
            mean_var,
            true_var[c],
            sigma,
            4.0,
        );
        let biased = mean_var * (n - 1) as f64 / n as f64;
        assert!(
            ((biased - true_var[c]) / sigma).abs() > 7.0,
            "channel {c}: the test cannot tell the 1/n estimator ({biased}) from the truth"
        );
    }
    // Channels are independent here, so Var(L) = Σ w_c² σ_c².
    let true_lum_var: f64 = (0..3)
        .map(|c| (LUMINANCE_WEIGHTS[c] as f64).powi(2) * true_var[c])
        .sum();
    let (mean_var, sigma) = mean_and_error(stats.luminance_variance.iter().map(|&v| v as f64));
    assert_within(
        "mean luminance variance",
        mean_var,
        true_lum_var,
        sigma,
        4.0,
    );
}

#[test]
fn mean_is_unbiased_and_standard_error_matches_spread_over_replicates() {
    // n = 64 per pixel: the predicted variance of the mean, averaged over pixels, must match
    // (a) the true σ²/n and (b) the observed variance of the pixel means about the true mean.
    let n = 64;
    let stats = accumulate(REPLICATES_W, REPLICATES_H, n, 0x5eed_0002, mixed_sample).stats();
    let pixels = stats.mean.len() as f64;
    let true_mean = [0.5, 1.0, 4.0];
    let true_var = [1.0 / 12.0, 1.0, 4.0 / 12.0];
    // Excess kurtosis of one sample: uniform −6/5, exponential 6.
    let kurtosis = [-1.2, 6.0, -1.2];
    for c in 0..3 {
        let (mean, sigma) = mean_and_error(stats.mean.iter().map(|m| m[c] as f64));
        assert_within(
            &format!("mean, channel {c}"),
            mean,
            true_mean[c],
            sigma,
            4.0,
        );

        let predicted: f64 = stats
            .std_error
            .iter()
            .map(|e| (e[c] as f64).powi(2))
            .sum::<f64>()
            / pixels;
        let observed: f64 = stats
            .mean
            .iter()
            .map(|m| (m[c] as f64 - true_mean[c]).powi(2))
            .sum::<f64>()
            / pixels;
        let expected = true_var[c] / n as f64;
        // Relative standard deviations: of the mean of s²/n over pixels,
        // sqrt((2/(n−1) + κ/n) / P); of the mean squared deviation of means (kurtosis of a mean
        // of n samples is κ/n), sqrt((2 + κ/n) / P).
        let rel_predicted = ((2.0 / (n - 1) as f64 + kurtosis[c] / n as f64) / pixels).sqrt();
        let rel_observed = ((2.0 + kurtosis[c] / n as f64) / pixels).sqrt();
        assert_within(
            &format!("predicted var of mean, channel {c}"),
            predicted,
            expected,
            rel_predicted * expected,
            4.0,
        );
        assert_within(
            &format!("observed var of mean, channel {c}"),
            observed,
            expected,
            rel_observed * expected,
            4.0,
        );
        // Calibration: the ratio of observed to predicted spread is 1 within 4 σ of the ratio
        // (about ±4 % here), i.e. the standard errors are neither optimistic nor pessimistic.
        let rel_ratio = (rel_predicted.powi(2) + rel_observed.powi(2)).sqrt();
        let ratio = observed / predicted;
        assert_within(
            &format!("calibration, channel {c}"),
            ratio,
            1.0,
            rel_ratio,
            4.0,
        );
    }
}

// Precision

/// Two-pass f64 mean and unbiased variance of one pixel's f32-rounded samples.
fn two_pass(samples: &[f64]) -> (f64, f64) {
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

#[test]
fn large_offset_keeps_variance_precision() {
    // Mean 1e4, variance 1: x = 1e4 + sqrt(12)·(u − 1/2). In f32 the samples are quantised to
    // 1/1024, which the two-pass reference sees too; the sums must reproduce its variance.
    // x̄²/σ² = 1e8, so the textbook formula in f32 would keep no digit at all.
    let (width, height, n) = (16u32, 16u32, 100_000u64);
    let offset_sample =
        |rng: &mut Pcg32| [1.0e4 + 12f64.sqrt() * (rng.uniform() - 0.5), 1.0e4, 0.25];
    let stats = accumulate(width, height, n, 0x5eed_0003, offset_sample).stats();
    let mut worst = 0.0f64;
    for pixel in 0..(width * height) as usize {
        let mut rng = Pcg32::new(0x5eed_0003, pixel as u64);
        let samples: Vec<f64> = (0..n)
            .map(|_| offset_sample(&mut rng)[0] as f32 as f64)
            .collect();
        let (mean, var) = two_pass(&samples);
        assert!(
            (stats.mean[pixel][0] as f64 - mean).abs() <= 1e-3,
            "pixel {pixel} mean"
        );
        let rel = (stats.variance[pixel][0] as f64 - var).abs() / var;
        worst = worst.max(rel);
        // Constant channels: round-off must clamp to a non-negative, essentially zero variance.
        assert!(stats.variance[pixel][1] >= 0.0 && stats.variance[pixel][1] < 1e-6);
        assert!(stats.variance[pixel][2] >= 0.0 && stats.variance[pixel][2] < 1e-12);
        assert!(stats.std_error[pixel]
            .iter()
            .all(|e| e.is_finite() && *e >= 0.0));
    }
    // The limit is the rounding inside the f64 Σx² (about ε·sqrt(n)·x̄²/σ² = 4e-6 typical);
    // f32 sums of the same data would be wrong by orders of magnitude, not by 1e-4.
    assert!(
        worst < 1e-4,
        "worst relative variance error {worst:e} (limit 1e-4)"
    );
}

#[test]
fn constant_samples_give_zero_variance_never_negative_or_nan() {
    // 0.1 is not representable, so Σx² − Σx·x̄ is a tiny number of either sign before clamping.
    // The variance may only be round-off: at most 1e-12 of x̄².
    let stats = accumulate(64, 64, 1000, 7, |_| [0.1, 1.0e3, 1.0e-7]).stats();
    for ((mean, variance), std_error) in
        stats.mean.iter().zip(&stats.variance).zip(&stats.std_error)
    {
        for c in 0..3 {
            let limit = 1e-12 * (mean[c] as f64).powi(2);
            assert!(
                variance[c] >= 0.0 && variance[c] as f64 <= limit,
                "channel {c}: variance {} of a constant (limit {limit:e})",
                variance[c]
            );
            assert!(std_error[c].is_finite() && std_error[c] >= 0.0);
        }
    }
}

// Few samples

#[test]
fn fewer_than_two_samples_have_no_error_estimate() {
    let one = accumulate(4, 3, 1, 9, mixed_sample).stats();
    assert!(!one.has_error_estimate());
    assert_eq!(one.relative_std_error(), f64::INFINITY);
    for i in 0..12 {
        assert_eq!(one.variance[i], [0.0; 3]);
        assert_eq!(one.std_error[i], [f32::INFINITY; 3]);
        assert_eq!(one.luminance_variance[i], 0.0);
        assert!(
            one.mean[i].iter().all(|m| m.is_finite() && *m > 0.0),
            "mean = the sample"
        );
    }
    let none = PixelSums::zeros(2, 2).stats();
    assert_eq!(none.mean, vec![[0.0; 3]; 4]);
    assert_eq!(none.variance, vec![[0.0; 3]; 4]);
    assert_eq!(none.relative_std_error(), f64::INFINITY);
    assert!(accumulate(2, 2, 2, 9, mixed_sample)
        .stats()
        .has_error_estimate());
}

#[test]
fn sums_of_wrong_length_are_an_error_and_merge_adds_passes() {
    let err = PixelSums::new(4, 4, 2, vec![[0.0; 4]; 15], vec![[0.0; 4]; 16]).unwrap_err();
    assert!(err.to_string().contains("4x4"), "{err}");

    // Merging two 10-sample passes adds their sums element by element and their counts.
    let mut a = accumulate(3, 2, 10, 1, mixed_sample);
    let b = accumulate(3, 2, 10, 2, mixed_sample);
    let mut expected = a.clone();
    expected.n = 20;
    for i in 0..6 {
        for c in 0..4 {
            expected.sum[i][c] += b.sum[i][c];
            expected.sum_sq[i][c] += b.sum_sq[i][c];
        }
    }
    a.merge(&b).unwrap();
    assert_eq!(a, expected);
    assert!(a.merge(&PixelSums::zeros(2, 3)).is_err());
}

// Image-wide relative error

#[test]
fn luminance_weights_are_rec709() {
    assert_eq!(luminance([1.0, 0.0, 0.0]), 0.2126);
    assert_eq!(luminance([0.0, 1.0, 0.0]), 0.7152);
    assert_eq!(luminance([0.0, 0.0, 1.0]), 0.0722);
    assert!((luminance([1.0, 1.0, 1.0]) - 1.0).abs() < 1e-6);
}

#[test]
fn relative_std_error_uses_the_luminance_channel_with_covariance() {
    // Grey samples R = G = B = x with x ~ Exp(1): the luminance is x itself, so Var(L) = 1,
    // while Σ w_c² var_c (which drops the covariances) would give only 0.565.
    let n = 32;
    let stats: PixelStats = accumulate(REPLICATES_W, REPLICATES_H, n, 0x5eed_0004, |rng| {
        [rng.exponential(); 3]
    })
    .stats();
    let (mean_lum_var, sigma) = mean_and_error(stats.luminance_variance.iter().map(|&v| v as f64));
    // Var(s²) for Exp(1): σ⁴ (2/(n−1) + 6/n).
    assert_within("luminance variance", mean_lum_var, 1.0, sigma, 4.0);
    let per_channel: f64 = LUMINANCE_WEIGHTS.iter().map(|&w| (w as f64).powi(2)).sum();
    assert!(per_channel < 0.6 && ((per_channel - 1.0) / sigma).abs() > 20.0);

    // Relative error = sqrt(mean s²/n) / mean L; expected sqrt(1/32) / 1. Its relative σ is
    // dominated by the mean of s² (σ ≈ mean_lum_var's σ, halved by the square root).
    let rse = stats.relative_std_error();
    let mean_lum = stats.mean_luminance();
    let expected = (1.0 / n as f64).sqrt();
    let direct = (stats
        .luminance_variance
        .iter()
        .map(|&v| v as f64)
        .sum::<f64>()
        / stats.luminance_variance.len() as f64
        / n as f64)
        .sqrt()
        / mean_lum;
    assert!(
        (rse - direct).abs() <= 1e-12 * direct,
        "rse {rse} vs formula {direct}"
    );
    let (mean_l, sigma_l) = mean_and_error(stats.luminance_mean.iter().map(|&v| v as f64));
    assert!((mean_l - mean_lum).abs() < 1e-12);
    assert_within("mean luminance", mean_lum, 1.0, sigma_l, 4.0);
    let rel_sigma = (0.5 * sigma).hypot(sigma_l);
    assert_within(
        "relative std error",
        rse,
        expected,
        rel_sigma * expected,
        4.0,
    );

    // And it falls as 1/sqrt(n): four times the samples halve it; the ratio's σ is about
    // 0.005 here, so ±0.05 is a loose 10 σ bound that still rejects 1/n or no decay.
    let rse4 = accumulate(REPLICATES_W, REPLICATES_H, 4 * n, 0x5eed_0005, |rng| {
        [rng.exponential(); 3]
    })
    .stats()
    .relative_std_error();
    assert!(
        (rse / rse4 - 2.0).abs() < 0.05,
        "rse(n) / rse(4n) = {}",
        rse / rse4
    );
}

#[test]
fn relative_std_error_edge_cases() {
    // Zero variance: converged, 0 even for a black image.
    let black = accumulate(4, 4, 16, 1, |_| [0.0; 3]).stats();
    assert_eq!(black.relative_std_error(), 0.0);
    assert_eq!(black.mean_luminance(), 0.0);
    // Noise about a negative mean (a signed estimator) has no relative scale: +∞.
    let signed = accumulate(4, 4, 16, 1, |rng| [rng.uniform() - 1.0; 3]).stats();
    assert!(signed.mean_luminance() < 0.0);
    assert_eq!(signed.relative_std_error(), f64::INFINITY);
}
