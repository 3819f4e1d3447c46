//! Per-pixel Monte Carlo statistics from accumulated sums.
//!
//! The GPU accumulator keeps, for every pixel, the running sums Σx and Σx² of the radiance
//! samples in four channels: red, green, blue and luminance (index 3). The host converts them to
//! f64 and this module turns them into the per-pixel sample mean, the unbiased variance of one
//! sample and the standard error of the mean, plus one image-wide relative error figure that
//! progressive rendering uses as a stopping criterion.
//!
//! # Why a separate luminance channel
//!
//! The variance of a weighted sum of channels is Σ_c w_c² var_c + 2 Σ_{c<d} w_c w_d cov_cd.
//! Per-channel sums of squares alone cannot recover the covariance terms, and in a renderer the
//! channels are strongly correlated (a white surface scales all three by the same path
//! throughput), so the per-channel approximation can under-estimate the luminance variance by a
//! factor of up to three. Accumulating luminance and luminance² directly, as channel 3, gives the
//! exact sample variance of luminance with no approximation; the image-wide error uses it.
//!
//! # Numerical care
//!
//! The textbook form n·Σx² − (Σx)² subtracts two numbers of size n²·x̄² to get one of size
//! n²·σ², losing log10(x̄²/σ²) digits. Here the mean is formed first and the variance is
//! (Σx² − Σx·x̄)/(n − 1) in f64, clamped at zero so that round-off on (nearly) constant pixels
//! can never produce a negative variance or a NaN standard error. Once the sums exist, the
//! precision limit is the rounding already inside Σx² (relative error about ε·sqrt(n)·x̄²/σ²),
//! which no formula applied afterwards can undo: with f64 sums, a pixel with mean 1e4 and
//! variance 1 over 1e5 samples keeps its variance to about 1e-5 relative (tests/stats.rs). The
//! sums must therefore be accumulated in f64, or merged into f64 pass by pass with
//! [`PixelSums::merge`]; f32 sums of such data (ε = 6e-8, x̄²/σ² = 1e8) have lost the variance
//! entirely before the host sees them.

/// Rec. 709 / sRGB luminance weights for linear RGB.
pub const LUMINANCE_WEIGHTS: [f32; 3] = [0.2126, 0.7152, 0.0722];

/// Rec. 709 relative luminance of a linear RGB triple.
pub fn luminance(rgb: [f32; 3]) -> f32 {
    LUMINANCE_WEIGHTS[0] * rgb[0] + LUMINANCE_WEIGHTS[1] * rgb[1] + LUMINANCE_WEIGHTS[2] * rgb[2]
}

/// Per-pixel running sums of `n` samples in channels (R, G, B, luminance).
///
/// `sum[i][c]` is Σ x_c and `sum_sq[i][c]` is Σ x_c² over the samples of pixel
/// `i = y * width + x` (row 0 at the top). Channel 3 must be the Rec. 709 luminance
/// ([`luminance`]) of each sample, accumulated sample by sample.
///
/// A uniform render gives every pixel `n` samples and has `counts: None`; an adaptive render
/// (src/render/adaptive.rs) gives each pixel its own count, `counts[i]`, and `n` is then the
/// mean count rounded down (what a summary reports as its spp). Every statistic uses the
/// pixel's own count ([`PixelSums::count`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PixelSums {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel: every pixel's count, or the mean count when `counts` is set.
    pub n: u64,
    /// Each pixel's own sample count, when they differ (adaptive sampling).
    pub counts: Option<Vec<u64>>,
    pub sum: Vec<[f64; 4]>,
    pub sum_sq: Vec<[f64; 4]>,
}

/// Per-pixel sample statistics derived from [`PixelSums`].
///
/// With `n < 2` there is no variance estimate: `variance` (and `luminance_variance`) are 0 and
/// `std_error` is +∞ in every channel, meaning "unknown", and [`PixelStats::has_error_estimate`]
/// is false. A tolerance check of the form |x − ref| ≤ k·σ passes trivially with σ = +∞, so
/// callers that test convergence must check `has_error_estimate()` first. The EXR writer omits the
/// variance and standard-error layers in that case rather than write a made-up value.
#[derive(Debug, Clone, PartialEq)]
pub struct PixelStats {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel (the mean count when `counts` is set; see [`PixelSums`]).
    pub n: u64,
    /// Each pixel's own sample count, when they differ (adaptive sampling).
    pub counts: Option<Vec<u64>>,
    /// Sample mean x̄ = Σx / n (0 when n = 0).
    pub mean: Vec<[f32; 3]>,
    /// Unbiased sample variance of ONE sample, 1/(n−1) Σ(x − x̄)².
    pub variance: Vec<[f32; 3]>,
    /// Standard error of the mean, sqrt(variance / n) with the pixel's own n.
    pub std_error: Vec<[f32; 3]>,
    /// Sample mean of the per-sample luminance (channel 3 of the sums).
    pub luminance_mean: Vec<f32>,
    /// Unbiased sample variance of the per-sample luminance, covariances included.
    pub luminance_variance: Vec<f32>,
}

// Sums: construction and pass merging

impl PixelSums {
    /// Copies `tile`'s sums into these with its top-left pixel at (`x`, `y`); the tile must fit.
    pub fn paste(&mut self, x: u32, y: u32, tile: &PixelSums) {
        let at = (self.width, x, y, tile.width, tile.height);
        paste_rows(&mut self.sum, &tile.sum, at);
        paste_rows(&mut self.sum_sq, &tile.sum_sq, at);
    }

    /// All-zero sums for a `width × height` image (n = 0).
    pub fn zeros(width: u32, height: u32) -> Self {
        let count = width as usize * height as usize;
        Self {
            width,
            height,
            n: 0,
            counts: None,
            sum: vec![[0.0; 4]; count],
            sum_sq: vec![[0.0; 4]; count],
        }
    }

    /// Sums with their lengths checked against `width × height`.
    pub fn new(
        width: u32,
        height: u32,
        n: u64,
        sum: Vec<[f64; 4]>,
        sum_sq: Vec<[f64; 4]>,
    ) -> anyhow::Result<Self> {
        let sums = Self {
            width,
            height,
            n,
            counts: None,
            sum,
            sum_sq,
        };
        sums.check_shape()?;
        Ok(sums)
    }

    fn check_shape(&self) -> anyhow::Result<()> {
        let count = self.width as usize * self.height as usize;
        anyhow::ensure!(
            self.sum.len() == count && self.sum_sq.len() == count,
            "pixel sums for a {}x{} image need {count} entries, got {} sums and {} sums of squares",
            self.width,
            self.height,
            self.sum.len(),
            self.sum_sq.len()
        );
        if let Some(c) = &self.counts {
            anyhow::ensure!(
                c.len() == count,
                "pixel sums for a {}x{} image need {count} sample counts, got {}",
                self.width,
                self.height,
                c.len()
            );
        }
        Ok(())
    }

    /// Pixel `i`'s sample count.
    pub fn count(&self, i: usize) -> u64 {
        self.counts.as_ref().map_or(self.n, |c| c[i])
    }

    /// Gives pixel `i` `add[i]` more samples (the sums must already hold them), keeping `n` the
    /// mean count. Counts that stay equal stay `None`.
    pub fn add_counts(&mut self, add: &[u64]) {
        let n = self.n;
        if self.counts.is_none() && add.iter().all(|&a| a == add[0]) {
            self.n += add.first().copied().unwrap_or(0);
            return;
        }
        let counts = self.counts.get_or_insert_with(|| vec![n; add.len()]);
        for (c, &a) in counts.iter_mut().zip(add) {
            *c += a;
        }
        self.n = mean_count(counts);
    }

    /// Adds the sums of another, independent pass over the same image (n adds up).
    ///
    /// Merging short GPU passes (whose f32 sums cover few samples) into f64 host sums is what
    /// keeps the variance of bright pixels precise over long renders.
    pub fn merge(&mut self, other: &PixelSums) -> anyhow::Result<()> {
        self.check_shape()?;
        other.check_shape()?;
        anyhow::ensure!(
            self.width == other.width && self.height == other.height,
            "cannot merge pixel sums of a {}x{} image into a {}x{} image",
            other.width,
            other.height,
            self.width,
            self.height
        );
        for (acc, add) in self.sum.iter_mut().zip(&other.sum) {
            for c in 0..4 {
                acc[c] += add[c];
            }
        }
        for (acc, add) in self.sum_sq.iter_mut().zip(&other.sum_sq) {
            for c in 0..4 {
                acc[c] += add[c];
            }
        }
        if self.counts.is_none() && other.counts.is_none() {
            self.n += other.n;
        } else {
            let add: Vec<u64> = (0..self.sum.len()).map(|i| other.count(i)).collect();
            self.add_counts(&add);
        }
        Ok(())
    }

    /// Per-pixel mean, variance and standard error (see [`PixelStats`] for n < 2).
    ///
    /// # Panics
    /// If `sum` or `sum_sq` does not have `width × height` entries (a programming error; build
    /// with [`PixelSums::new`] to get an error instead).
    pub fn stats(&self) -> PixelStats {
        if let Err(error) = self.check_shape() {
            panic!("{error}");
        }
        let count = self.sum.len();
        let mut stats = PixelStats {
            width: self.width,
            height: self.height,
            n: self.n,
            counts: self.counts.clone(),
            mean: Vec::with_capacity(count),
            variance: Vec::with_capacity(count),
            std_error: Vec::with_capacity(count),
            luminance_mean: Vec::with_capacity(count),
            luminance_variance: Vec::with_capacity(count),
        };
        for (i, (sum, sum_sq)) in self.sum.iter().zip(&self.sum_sq).enumerate() {
            let count = self.count(i);
            let n = count as f64;
            let mut mean = [0.0f64; 4];
            let mut variance = [0.0f64; 4];
            for c in 0..4 {
                (mean[c], variance[c]) = moments(count, sum[c], sum_sq[c]);
            }
            let std_error = |v: f64| {
                if count < 2 {
                    f64::INFINITY
                } else {
                    (v / n).sqrt()
                }
            };
            stats
                .mean
                .push([mean[0] as f32, mean[1] as f32, mean[2] as f32]);
            stats
                .variance
                .push([variance[0] as f32, variance[1] as f32, variance[2] as f32]);
            stats.std_error.push([
                std_error(variance[0]) as f32,
                std_error(variance[1]) as f32,
                std_error(variance[2]) as f32,
            ]);
            stats.luminance_mean.push(mean[3] as f32);
            stats.luminance_variance.push(variance[3] as f32);
        }
        stats
    }
}

/// The mean of `counts`, rounded down (0 for none).
fn mean_count(counts: &[u64]) -> u64 {
    if counts.is_empty() {
        return 0;
    }
    (counts.iter().map(|&c| c as u128).sum::<u128>() / counts.len() as u128) as u64
}

/// Mean and unbiased variance of one channel from its sums, in f64.
///
/// The variance is (Σx² − Σx·x̄)/(n − 1), clamped at 0; it is 0 for n < 2 (no estimate).
fn moments(n: u64, sum: f64, sum_sq: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 0.0);
    }
    let mean = sum / n as f64;
    if n < 2 {
        return (mean, 0.0);
    }
    let variance = (sum_sq - sum * mean) / (n - 1) as f64;
    // Clamp round-off below zero. A NaN from non-finite sums stays NaN (NaN < 0 is false) so
    // that the writers see and count it instead of it turning silently into a clean 0.
    (mean, if variance < 0.0 { 0.0 } else { variance })
}

// Image-wide figures

impl PixelStats {
    /// An all-zero image of `n` samples per pixel, to paste tiles into.
    pub fn zeros(width: u32, height: u32, n: u64) -> Self {
        let pixels = width as usize * height as usize;
        PixelStats {
            width,
            height,
            n,
            counts: None,
            mean: vec![[0.0; 3]; pixels],
            variance: vec![[0.0; 3]; pixels],
            std_error: vec![[0.0; 3]; pixels],
            luminance_mean: vec![0.0; pixels],
            luminance_variance: vec![0.0; pixels],
        }
    }

    /// Copies `tile` into this image with its top-left pixel at (`x`, `y`); the tile must fit.
    pub fn paste(&mut self, x: u32, y: u32, tile: &PixelStats) {
        let at = (self.width, x, y, tile.width, tile.height);
        paste_rows(&mut self.mean, &tile.mean, at);
        paste_rows(&mut self.variance, &tile.variance, at);
        paste_rows(&mut self.std_error, &tile.std_error, at);
        paste_rows(&mut self.luminance_mean, &tile.luminance_mean, at);
        paste_rows(&mut self.luminance_variance, &tile.luminance_variance, at);
    }

    /// Pixel `i`'s sample count.
    pub fn count(&self, i: usize) -> u64 {
        self.counts.as_ref().map_or(self.n, |c| c[i])
    }

    /// The variance of pixel `i`'s mean luminance: its per-sample variance over its count.
    pub fn luminance_variance_of_mean(&self, i: usize) -> f64 {
        self.luminance_variance[i] as f64 / self.count(i).max(1) as f64
    }

    /// Mean over pixels of channel `c` (0–2 = R, G, B; 3 = luminance) and the standard error of
    /// that mean. Pixels are independent estimates, so the variance of the image mean is
    /// Σ_i var_i / (n_i P²) with var_i the per-sample variance of pixel i and n_i its count.
    pub fn image_mean(&self, c: usize) -> (f64, f64) {
        let p = self.mean.len() as f64;
        let n = |i: usize| self.count(i).max(1) as f64;
        let (mean, var_sum): (f64, f64) = if c == 3 {
            (
                self.luminance_mean.iter().map(|&m| m as f64).sum(),
                (0..self.mean.len())
                    .map(|i| self.luminance_variance[i] as f64 / n(i))
                    .sum(),
            )
        } else {
            (
                self.mean.iter().map(|m| m[c] as f64).sum(),
                (0..self.mean.len())
                    .map(|i| self.variance[i][c] as f64 / n(i))
                    .sum(),
            )
        };
        (mean / p, var_sum.sqrt() / p)
    }

    /// Whether the variance and standard-error fields are estimates (every pixel has n ≥ 2).
    pub fn has_error_estimate(&self) -> bool {
        match &self.counts {
            None => self.n >= 2,
            Some(c) => c.iter().all(|&n| n >= 2),
        }
    }

    /// Mean over pixels of the per-pixel mean luminance, accumulated in f64.
    pub fn mean_luminance(&self) -> f64 {
        if self.luminance_mean.is_empty() {
            return 0.0;
        }
        self.luminance_mean.iter().map(|&l| l as f64).sum::<f64>()
            / self.luminance_mean.len() as f64
    }

    /// Image-wide relative standard error of the luminance.
    ///
    /// Defined as the RMS over pixels of the standard error of each pixel's mean luminance,
    /// divided by the image's mean luminance:
    ///
    /// ```text
    ///     sqrt( (1/P) Σ_p s²_p / n ) / ( (1/P) Σ_p L̄_p )
    /// ```
    ///
    /// where s²_p is the unbiased sample variance of the per-sample luminance of pixel p (channel 3
    /// of the sums, so cross-channel covariance is included exactly), L̄_p its mean and P the
    /// pixel count. It is the expected relative RMS error of the image against the converged one,
    /// and it falls as 1/sqrt(n). Returns +∞ when n < 2 (no estimate) or when the mean luminance
    /// is not positive while the error is not zero, and 0 when every pixel has zero variance.
    pub fn relative_std_error(&self) -> f64 {
        if !self.has_error_estimate() || self.luminance_variance.is_empty() {
            return f64::INFINITY;
        }
        let pixels = self.luminance_variance.len() as f64;
        let mean_var_of_mean = (0..self.luminance_variance.len())
            .map(|i| self.luminance_variance_of_mean(i))
            .sum::<f64>()
            / pixels;
        let rms_error = mean_var_of_mean.sqrt();
        if rms_error == 0.0 {
            return 0.0;
        }
        let mean = self.mean_luminance();
        if mean > 0.0 {
            rms_error / mean
        } else {
            f64::INFINITY
        }
    }
}

/// ε of the per-pixel relative error, as a fraction of the image's mean luminance: pixel i's
/// relative error is s_i / (L̄_i + ε) with ε = `RELATIVE_ERROR_EPSILON` × (1/P) Σ_p L̄_p.
///
/// The ε keeps black and nearly black pixels (whose relative error is 0/0 or huge while nobody
/// can see their noise) from dominating, as Cycles' adaptive-sampling noise threshold does with
/// its own small constant. Tying it to the image's mean luminance, not to an absolute radiance,
/// makes the figure independent of exposure and of the light's units.
pub const RELATIVE_ERROR_EPSILON: f64 = 1e-3;

/// The image error figures a user reads (all relative, of the luminance; see
/// [`PixelStats::error_summary`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorSummary {
    /// RMS over pixels of the standard errors over the mean luminance
    /// ([`PixelStats::relative_std_error`]).
    pub rms: f64,
    /// Median over pixels of the per-pixel relative error.
    pub median: f64,
    /// 95th percentile over pixels of the per-pixel relative error.
    pub p95: f64,
}

impl ErrorSummary {
    /// `rel. error rms 12.3%, per pixel median 4.5%, p95 9.8%`, the line the summaries print.
    pub fn describe(&self) -> String {
        let pct = |v: f64| {
            if v.is_finite() {
                format!("{:.3}%", 100.0 * v)
            } else {
                "unknown".to_string()
            }
        };
        format!(
            "relative standard error {} (rms), per-pixel relative error median {}, p95 {}",
            pct(self.rms),
            pct(self.median),
            pct(self.p95)
        )
    }
}

/// The `q`-quantile (0 < q ≤ 1) of `values` by the nearest-rank rule: the ⌈q·N⌉-th smallest
/// (the smallest for ⌈q·N⌉ = 0). NaN for an empty slice. Reorders `values` (a selection in
/// linear time, not a sort, so that the preview can afford it on every error update).
pub fn nearest_rank_quantile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let rank = (q * values.len() as f64).ceil() as usize;
    let index = rank.clamp(1, values.len()) - 1;
    *values.select_nth_unstable_by(index, f64::total_cmp).1
}

impl PixelStats {
    /// Each pixel's relative error of its mean luminance, s_i / (L̄_i + ε), with
    /// s_i = sqrt(luminance variance / n_i) the standard error and ε from
    /// [`RELATIVE_ERROR_EPSILON`]; +∞ everywhere when n < 2. A pixel with zero error has 0.
    pub fn pixel_relative_errors(&self) -> Vec<f64> {
        if !self.has_error_estimate() {
            return vec![f64::INFINITY; self.luminance_variance.len()];
        }
        let eps = RELATIVE_ERROR_EPSILON * self.mean_luminance().max(0.0);
        self.luminance_mean
            .iter()
            .enumerate()
            .map(|(i, &m)| {
                let se = self.luminance_variance_of_mean(i).sqrt();
                if se == 0.0 {
                    0.0
                } else {
                    let denominator = m as f64 + eps;
                    if denominator > 0.0 {
                        se / denominator
                    } else {
                        f64::INFINITY
                    }
                }
            })
            .collect()
    }

    /// The `q`-quantile over pixels (nearest rank, [`nearest_rank_quantile`]) of the per-pixel
    /// relative error ([`PixelStats::pixel_relative_errors`]): `q` = 0.5 is the median.
    pub fn relative_error_quantile(&self, q: f64) -> f64 {
        nearest_rank_quantile(&mut self.pixel_relative_errors(), q)
    }

    /// The RMS figure beside the median and 95th percentile of the per-pixel relative error.
    pub fn error_summary(&self) -> ErrorSummary {
        let mut errors = self.pixel_relative_errors();
        let median = nearest_rank_quantile(&mut errors, 0.5);
        let p95 = nearest_rank_quantile(&mut errors, 0.95);
        ErrorSummary {
            rms: self.relative_std_error(),
            median,
            p95,
        }
    }
}

/// Copies a `tile_width × tile_height` tile's per-pixel values into an image `width` wide with
/// the tile's top-left pixel at (`x`, `y`): `at` = (width, x, y, tile_width, tile_height).
fn paste_rows<T: Copy>(image: &mut [T], tile: &[T], at: (u32, u32, u32, u32, u32)) {
    let (width, x, y, tw, th) = (
        at.0 as usize,
        at.1 as usize,
        at.2 as usize,
        at.3 as usize,
        at.4,
    );
    for row in 0..th as usize {
        let dst = (y + row) * width + x;
        image[dst..dst + tw].copy_from_slice(&tile[row * tw..(row + 1) * tw]);
    }
}
