//! `pathlab diff A B`: whether two renders differ by more than their Monte Carlo noise.
//!
//! # With error layers (pathlab's EXR in both)
//!
//! Each pixel's luminance L = 0.2126 R + 0.7152 G + 0.0722 B is compared with the two-sample
//! statistic z_i = (L_A,i − L_B,i) / sqrt(s_A,i² + s_B,i²), s the standard error of the pixel's
//! mean luminance. That is Welch's t; with the sample counts a render has (tens to thousands per
//! pixel) its distribution is taken to be the standard normal, and the smallest Welch–
//! Satterthwaite degrees of freedom over the pixels is printed so that a reader can see when it
//! is not (below about 30 the t tails are noticeably heavier and the per-pixel test is liberal;
//! the command warns).
//!
//! The EXR holds the standard errors of R, G and B but not of the luminance (whose variance
//! needs the covariances of the channels), so s is bounded above by Cauchy–Schwarz:
//! s_L ≤ Σ_c w_c s_c, exact when the channels are perfectly correlated (a white light on one
//! surface: the usual case in a render) and larger otherwise. A larger s makes every test below
//! conservative, never liberal.
//!
//! Three image-level tests, each at α/3 (Bonferroni: they are computed from the same pixels, so
//! they are dependent and Šidák's product rule is not guaranteed):
//! 1. the global mean: D = (1/P) Σ (L_A,i − L_B,i), its standard error sqrt(Σ s_A,i² + s_B,i²)/P
//!    and z_D = D / se(D): a uniform shift far below the per-pixel noise (a light 1% brighter)
//!    is seen here;
//! 2. χ² = Σ z_i² against χ²(P): many pixels each a little off;
//! 3. the worst pixel: p_min with Šidák's correction 1 − (1 − p_min)^P (pixels are independent
//!    renders of their own samples, so the product rule holds): one wrong pixel.
//!
//! The images differ when the smallest of the three p values is at most α/3; the combined p is
//! min(1, 3 · min p). The map flags pixels by Benjamini–Hochberg at α (false-discovery rate),
//! and the printed fraction of differing pixels is that count over the pixels tested. A pixel
//! whose two standard errors are both 0 and whose values are equal is not tested (both are
//! constant: nothing to compare); with equal standard errors of 0 and different values its z
//! is infinite.
//!
//! # Without error layers (another renderer's EXR, PNGs)
//!
//! No significance test is possible: the noise is unknown. The command prints the RMSE of the
//! linear luminance, the relative MSE mean((A − B)² / (B² + ε)) of the luminance over pixels
//! (B is the reference; ε = 1e-4 keeps black pixels finite; both as `converge` computes them),
//! and
//! the Khronos glTF render-fidelity figure: per pixel, pixelmatch's YIQ colour difference
//! 0.5053 ΔY² + 0.299 ΔI² + 0.1957 ΔQ² of the 8-bit sRGB values (PNG alpha blended onto white as
//! pixelmatch does; EXR values clamped to [0, 1] and sRGB-encoded), RMS over pixels, divided by
//! the largest difference 35215 and given in dB (10 log10); the Khronos fidelity tests fail a
//! render above −22 dB. These figures are printed for images with error layers too.

pub mod cli;
pub mod special;

use crate::output::{encode_srgb8, read_exr};
use crate::stats::LUMINANCE_WEIGHTS;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// The largest YIQ colour difference pixelmatch's formula gives (black against white).
pub const YIQ_MAX_DELTA: f64 = 35215.0;

/// The Khronos fidelity tests' threshold: a render whose fidelity figure is above it fails.
pub const KHRONOS_FIDELITY_THRESHOLD_DB: f64 = -22.0;

/// ε of the relative MSE, (A − B)² / (B² + ε): `converge`'s, so that the two commands' figures
/// agree.
pub const REL_MSE_EPSILON: f64 = crate::converge::REL_MSE_EPSILON;

/// Below this Welch degrees of freedom the normal approximation of the per-pixel t is warned
/// about.
pub const MIN_NORMAL_DF: f64 = 30.0;

/// One image to compare, as read from a file (or made from statistics).
#[derive(Clone, Debug)]
pub struct DiffImage {
    /// The file name, for messages.
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Linear RGB, row-major from the top.
    pub mean: Vec<[f32; 3]>,
    /// 8-bit sRGB as the file holds it (PNG only; EXR values are encoded when needed).
    pub srgb8: Option<Vec<[u8; 3]>>,
    /// Standard error of each channel's mean, if the file has it (or variance and spp).
    pub std_error: Option<Vec<[f32; 3]>>,
    /// Samples per pixel, from the `spp` channel or else the `spp` attribute.
    pub spp: Option<Vec<u32>>,
}

impl DiffImage {
    /// The image of `stats` (what `write_exr` would store), named `name`.
    pub fn from_stats(name: &str, stats: &crate::stats::PixelStats) -> Self {
        let spp = (0..stats.mean.len())
            .map(|i| u32::try_from(stats.count(i)).unwrap_or(u32::MAX))
            .collect();
        DiffImage {
            name: name.to_string(),
            width: stats.width,
            height: stats.height,
            mean: stats.mean.clone(),
            srgb8: None,
            std_error: stats.has_error_estimate().then(|| stats.std_error.clone()),
            spp: Some(spp),
        }
    }

    /// Reads a pathlab (or any) EXR, or a PNG; every error names the file.
    pub fn load(path: &Path) -> Result<Self> {
        let name = path.display().to_string();
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let image = match extension.as_deref() {
            Some("exr") => Self::load_exr(path, &name)?,
            Some("png") => Self::load_png(path, &name)?,
            _ => bail!("{name}: not an .exr or .png file"),
        };
        image.check()?;
        Ok(image)
    }

    fn load_exr(path: &Path, name: &str) -> Result<Self> {
        let exr = read_exr(path)?;
        let count = exr.mean.len();
        let attribute_spp = exr
            .attributes
            .get("spp")
            .and_then(|s| s.parse::<u64>().ok());
        let spp = exr
            .spp
            .clone()
            .or_else(|| attribute_spp.map(|n| vec![u32::try_from(n).unwrap_or(u32::MAX); count]));
        let std_error = match (&exr.std_error, &exr.variance, &spp) {
            (Some(se), _, _) => Some(se.clone()),
            (None, Some(var), Some(spp)) => Some(
                var.iter()
                    .zip(spp)
                    .map(|(v, &n)| v.map(|v| (v / n.max(1) as f32).sqrt()))
                    .collect(),
            ),
            _ => None,
        };
        Ok(DiffImage {
            name: name.to_string(),
            width: exr.width,
            height: exr.height,
            mean: exr.mean,
            srgb8: None,
            std_error,
            spp,
        })
    }

    fn load_png(path: &Path, name: &str) -> Result<Self> {
        let decoded = image::open(path)
            .with_context(|| format!("cannot read PNG image {name}"))?
            .to_rgba8();
        let (width, height) = decoded.dimensions();
        // pixelmatch blends a translucent colour onto white: 255 + (c − 255) · a.
        let srgb8: Vec<[u8; 3]> = decoded
            .pixels()
            .map(|p| {
                let a = p[3] as f64 / 255.0;
                [0, 1, 2].map(|c| (255.0 + (p[c] as f64 - 255.0) * a).round() as u8)
            })
            .collect();
        let mean = srgb8
            .iter()
            .map(|p| p.map(|c| crate::texture::sample::srgb_to_linear(c as f32 / 255.0)))
            .collect();
        Ok(DiffImage {
            name: name.to_string(),
            width,
            height,
            mean,
            srgb8: Some(srgb8),
            std_error: None,
            spp: None,
        })
    }

    /// Refuses empty images and non-finite or negative-error pixels, naming the file and pixel.
    pub fn check(&self) -> Result<()> {
        let name = &self.name;
        if self.width == 0 || self.height == 0 {
            bail!(
                "{name}: the image is empty ({}×{})",
                self.width,
                self.height
            );
        }
        let at = |i: usize| (i % self.width as usize, i / self.width as usize);
        if let Some(i) = self
            .mean
            .iter()
            .position(|p| !p.iter().all(|c| c.is_finite()))
        {
            let (x, y) = at(i);
            bail!(
                "{name}: pixel ({x}, {y}) is not finite ({:?}); no comparison is possible",
                self.mean[i]
            );
        }
        if let Some(se) = &self.std_error {
            if let Some(i) = se
                .iter()
                .position(|p| !p.iter().all(|c| c.is_finite() && *c >= 0.0))
            {
                let (x, y) = at(i);
                bail!(
                    "{name}: the standard error of pixel ({x}, {y}) is not a finite number ≥ 0 \
                     ({:?})",
                    se[i]
                );
            }
        }
        Ok(())
    }

    /// The 8-bit sRGB values the fidelity metric compares.
    fn srgb8(&self) -> Vec<[u8; 3]> {
        match &self.srgb8 {
            Some(v) => v.clone(),
            None => self.mean.iter().map(|p| p.map(encode_srgb8)).collect(),
        }
    }
}

/// Refuses images of different sizes, naming both files.
pub fn check_sizes(a: &DiffImage, b: &DiffImage) -> Result<()> {
    if (a.width, a.height) != (b.width, b.height) {
        bail!(
            "the images differ in size: {} is {}×{} but {} is {}×{}",
            a.name,
            a.width,
            a.height,
            b.name,
            b.width,
            b.height
        );
    }
    Ok(())
}

/// Figures that need no error estimate (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlainMetrics {
    /// RMS over pixels of A − B, of the luminance (linear).
    pub rmse: f64,
    /// Mean over pixels of (A − B)² / (B² + [`REL_MSE_EPSILON`]), of the luminance.
    pub rel_mse: f64,
    /// RMS over pixels of pixelmatch's YIQ difference, over [`YIQ_MAX_DELTA`].
    pub fidelity: f64,
    /// `fidelity` in dB, 10 log10 (−∞ for identical 8-bit images).
    pub fidelity_db: f64,
}

/// pixelmatch's YIQ colour difference of two 8-bit sRGB colours (0 to 35215).
pub fn yiq_delta(a: [u8; 3], b: [u8; 3]) -> f64 {
    let yiq = |p: [u8; 3]| {
        let [r, g, b] = p.map(|c| c as f64);
        [
            0.298_895_31 * r + 0.586_622_47 * g + 0.114_482_23 * b,
            0.595_977_99 * r - 0.274_176_10 * g - 0.321_801_89 * b,
            0.211_470_17 * r - 0.522_617_11 * g + 0.311_146_94 * b,
        ]
    };
    let (p, q) = (yiq(a), yiq(b));
    let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    0.5053 * d[0] * d[0] + 0.299 * d[1] * d[1] + 0.1957 * d[2] * d[2]
}

/// [`PlainMetrics`] of A against B (the reference); the sizes must match.
pub fn plain_metrics(a: &DiffImage, b: &DiffImage) -> Result<PlainMetrics> {
    check_sizes(a, b)?;
    let (mut se, mut rel) = (0.0f64, 0.0f64);
    for (pa, pb) in a.mean.iter().zip(&b.mean) {
        let (la, lb) = (luminance(pa), luminance(pb));
        let d = la - lb;
        se += d * d;
        rel += d * d / (lb * lb + REL_MSE_EPSILON);
    }
    let values = a.mean.len() as f64;
    let square_sum: f64 = a
        .srgb8()
        .iter()
        .zip(&b.srgb8())
        .map(|(&p, &q)| yiq_delta(p, q).powi(2))
        .sum();
    let fidelity = (square_sum / a.mean.len() as f64).sqrt() / YIQ_MAX_DELTA;
    Ok(PlainMetrics {
        rmse: (se / values).sqrt(),
        rel_mse: rel / values,
        fidelity,
        fidelity_db: 10.0 * fidelity.log10(),
    })
}

/// What the significance tests found (see the module documentation).
#[derive(Clone, Debug)]
pub struct Significance {
    pub width: u32,
    pub height: u32,
    pub alpha: f64,
    /// Signed per-pixel z (A − B), 0 for pixels not tested.
    pub z: Vec<f64>,
    /// Two-sided per-pixel p (1 for pixels not tested).
    pub p: Vec<f64>,
    /// Pixels tested (not both constant and equal).
    pub tested: usize,
    /// Mean luminance of A and of B.
    pub mean_a: f64,
    pub mean_b: f64,
    /// D = mean of L_A − L_B, its standard error, z and two-sided p.
    pub mean_diff: f64,
    pub mean_diff_se: f64,
    pub z_mean: f64,
    pub p_mean: f64,
    /// Σ z², its degrees of freedom (= tested) and upper-tail p.
    pub chi2: f64,
    pub p_chi2: f64,
    /// The pixel with the smallest p, its z, p and Šidák-corrected p over the tested pixels.
    pub worst: (u32, u32),
    pub worst_z: f64,
    pub min_p: f64,
    pub p_any: f64,
    /// |z| at which one pixel alone is significant (Šidák at α/3 over the tested pixels).
    pub z_critical: f64,
    /// Pixels flagged by Benjamini–Hochberg at α.
    pub flagged: Vec<bool>,
    pub flagged_count: usize,
    /// The smallest Welch–Satterthwaite degrees of freedom (when both files give spp).
    pub min_welch_df: Option<f64>,
    /// min(1, 3 · min(p_mean, p_chi2, p_any)).
    pub p_combined: f64,
    /// Whether the images differ at α.
    pub different: bool,
}

impl Significance {
    /// Which of the three tests are significant at α/3, in words.
    pub fn reasons(&self) -> Vec<&'static str> {
        let level = self.alpha / 3.0;
        let mut r = Vec::new();
        if self.p_mean <= level {
            r.push("global mean");
        }
        if self.p_chi2 <= level {
            r.push("χ² of all pixels");
        }
        if self.p_any <= level {
            r.push("worst pixel");
        }
        r
    }
}

/// The Rec. 709 luminance of linear RGB, in f64.
fn luminance(p: &[f32; 3]) -> f64 {
    (0..3)
        .map(|c| LUMINANCE_WEIGHTS[c] as f64 * p[c] as f64)
        .sum()
}

/// Luminance mean and (upper bound of its) standard error of each pixel.
fn luminance_with_error(image: &DiffImage) -> Option<(Vec<f64>, Vec<f64>)> {
    let se = image.std_error.as_ref()?;
    Some((
        image.mean.iter().map(luminance).collect(),
        se.iter().map(luminance).collect(),
    ))
}

/// The significance tests of A against B at `alpha` (0 < α < 1); both need error layers.
pub fn significance(a: &DiffImage, b: &DiffImage, alpha: f64) -> Result<Significance> {
    use special::{chi2_sf, normal_two_sided_p, normal_two_sided_quantile};
    if !(alpha > 0.0 && alpha < 1.0) {
        bail!("--alpha {alpha}: must be above 0 and below 1");
    }
    check_sizes(a, b)?;
    let missing = |i: &DiffImage| {
        anyhow::anyhow!(
            "{}: no standard-error layer (stderr.R/G/B, or variance.R/G/B with spp): no \
             significance test is possible",
            i.name
        )
    };
    let (la, sa) = luminance_with_error(a).ok_or_else(|| missing(a))?;
    let (lb, sb) = luminance_with_error(b).ok_or_else(|| missing(b))?;
    let count = la.len();
    let mut z = vec![0.0; count];
    let mut p = vec![1.0; count];
    let mut tested = 0usize;
    let mut is_tested = vec![false; count];
    let (mut diff_sum, mut var_sum, mut chi2) = (0.0, 0.0, 0.0);
    let mut min_df = f64::INFINITY;
    for i in 0..count {
        let d = la[i] - lb[i];
        let var = sa[i] * sa[i] + sb[i] * sb[i];
        diff_sum += d;
        var_sum += var;
        if var == 0.0 && d == 0.0 {
            continue;
        }
        tested += 1;
        is_tested[i] = true;
        let zi = if var > 0.0 {
            d / var.sqrt()
        } else {
            d.signum() * f64::INFINITY
        };
        z[i] = zi;
        p[i] = normal_two_sided_p(zi);
        chi2 += zi * zi;
        if let (Some(na), Some(nb)) = (&a.spp, &b.spp) {
            let (va, vb) = (sa[i] * sa[i], sb[i] * sb[i]);
            let (na, nb) = (na[i] as f64, nb[i] as f64);
            let denominator = va * va / (na - 1.0) + vb * vb / (nb - 1.0);
            if var > 0.0 && denominator > 0.0 {
                min_df = min_df.min(var * var / denominator);
            }
        }
    }
    let pixels = count as f64;
    let mean_diff = diff_sum / pixels;
    let mean_diff_se = var_sum.sqrt() / pixels;
    let z_mean = if mean_diff_se > 0.0 {
        mean_diff / mean_diff_se
    } else if mean_diff == 0.0 {
        0.0
    } else {
        mean_diff.signum() * f64::INFINITY
    };
    let p_mean = normal_two_sided_p(z_mean);
    let p_chi2 = if tested == 0 {
        1.0
    } else {
        chi2_sf(chi2, tested as f64)
    };
    let (worst_index, min_p) =
        p.iter().enumerate().fold(
            (0, 1.0),
            |(bi, bp), (i, &pi)| if pi < bp { (i, pi) } else { (bi, bp) },
        );
    // Šidák: 1 − (1 − p)^m, computed without cancellation for small p.
    let m = tested.max(1) as f64;
    let p_any = (-(m * (-min_p).ln_1p()).exp_m1()).clamp(0.0, 1.0);
    let per_pixel_level = -(((1.0 - alpha / 3.0).ln()) / m).exp_m1();
    let z_critical = normal_two_sided_quantile(per_pixel_level);

    // Benjamini–Hochberg over the tested pixels.
    let mut order: Vec<usize> = (0..count).filter(|&i| is_tested[i]).collect();
    order.sort_by(|&i, &j| p[i].total_cmp(&p[j]));
    let mut cut = None;
    for (rank, &i) in order.iter().enumerate() {
        if p[i] <= (rank + 1) as f64 * alpha / m {
            cut = Some(rank);
        }
    }
    let mut flagged = vec![false; count];
    if let Some(cut) = cut {
        for &i in &order[..=cut] {
            flagged[i] = true;
        }
    }
    let flagged_count = flagged.iter().filter(|&&f| f).count();

    let p_min3 = p_mean.min(p_chi2).min(p_any);
    let width = a.width;
    Ok(Significance {
        width,
        height: a.height,
        alpha,
        tested,
        mean_a: la.iter().sum::<f64>() / pixels,
        mean_b: lb.iter().sum::<f64>() / pixels,
        mean_diff,
        mean_diff_se,
        z_mean,
        p_mean,
        chi2,
        p_chi2,
        worst: (worst_index as u32 % width, worst_index as u32 / width),
        worst_z: z[worst_index],
        min_p,
        p_any,
        z_critical,
        flagged,
        flagged_count,
        min_welch_df: min_df.is_finite().then_some(min_df),
        p_combined: (3.0 * p_min3).min(1.0),
        different: p_min3 <= alpha / 3.0,
        z,
        p,
    })
}

/// The colour of one pixel of the z map: red for A brighter, blue for B brighter; pixels
/// flagged by Benjamini–Hochberg fully saturated (255), the others at most 200, in proportion
/// to |z| / `z_critical`; black for z = 0.
pub fn map_color(z: f64, flagged: bool, z_critical: f64) -> [u8; 3] {
    let level = if flagged {
        255
    } else {
        (200.0 * (z.abs() / z_critical).min(1.0)).round() as u8
    };
    if z > 0.0 {
        [level, 0, 0]
    } else if z < 0.0 {
        [0, 0, level]
    } else {
        [0, 0, 0]
    }
}

/// Writes the signed z map of `s` as an 8-bit PNG ([`map_color`]).
pub fn write_map(path: &Path, s: &Significance) -> Result<()> {
    let rgb: Vec<u8> =
        s.z.iter()
            .zip(&s.flagged)
            .flat_map(|(&z, &f)| map_color(z, f, s.z_critical))
            .collect();
    crate::output::write_rgb8_png(path, s.width, s.height, &rgb)
        .with_context(|| format!("--map {}", path.display()))
}
