//! `pathlab diff A B`: its options, what it prints and its exit status (0: no detectable
//! difference, 1: different, 2: an error). The tests and figures are in [`super`].

use super::{plain_metrics, significance, write_map, DiffImage, PlainMetrics, Significance};
use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Clone)]
pub struct DiffArgs {
    /// The first image: .exr (pathlab's, with error layers, for the significance tests) or .png.
    pub a: PathBuf,
    /// The second image (the reference for the relative MSE).
    pub b: PathBuf,
    /// Significance level of the image-level verdict (the chance that two renders of one scene
    /// are called different).
    #[arg(long, default_value_t = 0.01)]
    pub alpha: f64,
    /// Write the signed per-pixel z map here (PNG): red where A is brighter, blue where B is;
    /// fully saturated where Benjamini–Hochberg flags the pixel at --alpha.
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// Without error layers: exit 1 when the Khronos fidelity figure is above this many dB
    /// (the Khronos fidelity tests use -22).
    #[arg(long, value_name = "DB", allow_hyphen_values = true)]
    pub max_db: Option<f64>,
    /// Print nothing; only the exit status tells.
    #[arg(short, long)]
    pub quiet: bool,
}

/// What a diff decided.
#[derive(Clone, Debug)]
pub enum Outcome {
    /// Both had error layers: the tests' result.
    Tested(Box<Significance>, PlainMetrics),
    /// No significance test was possible; `over_threshold` is whether `--max-db` was exceeded.
    Untested(PlainMetrics, bool),
}

impl Outcome {
    /// The exit status: 1 for different (or over `--max-db`), else 0.
    pub fn exit_code(&self) -> i32 {
        match self {
            Outcome::Tested(s, _) if s.different => 1,
            Outcome::Untested(_, true) => 1,
            _ => 0,
        }
    }
}

/// Prints `pathlab diff`'s report and returns the outcome; errors are exit status 2.
pub fn run(args: &DiffArgs) -> Result<Outcome> {
    if !(args.alpha > 0.0 && args.alpha < 1.0) {
        bail!("--alpha {}: must be above 0 and below 1", args.alpha);
    }
    if let Some(db) = args.max_db {
        if !db.is_finite() {
            bail!("--max-db {db}: must be a finite number of dB");
        }
    }
    let a = DiffImage::load(&args.a)?;
    let b = DiffImage::load(&args.b)?;
    super::check_sizes(&a, &b)?;
    let plain = plain_metrics(&a, &b)?;
    if a.srgb8.is_some() != b.srgb8.is_some() && !args.quiet {
        eprintln!(
            "warning: comparing a PNG (display values: tone mapped, clamped, 8-bit) with an EXR \
             (linear radiance); RMSE and relative MSE compare unlike quantities"
        );
    }
    let say = |line: String| {
        if !args.quiet {
            println!("{line}");
        }
    };
    for image in [&a, &b] {
        let spp = match &image.spp {
            Some(s) if s.iter().all(|&n| n == s[0]) => format!("{} spp", s[0]),
            Some(s) => format!(
                "{}–{} spp",
                s.iter().min().unwrap_or(&0),
                s.iter().max().unwrap_or(&0)
            ),
            None => "spp unknown".to_string(),
        };
        let layers = if image.std_error.is_some() {
            "standard errors"
        } else {
            "no error layers"
        };
        say(format!(
            "{}: {}×{}, {spp}, {layers}",
            image.name, image.width, image.height
        ));
    }
    let plain_line = format!(
        "RMSE {:.6}, relative MSE {:.6} (ε {}), Khronos fidelity {:.2} dB (fails above {} dB)",
        plain.rmse,
        plain.rel_mse,
        super::REL_MSE_EPSILON,
        plain.fidelity_db,
        super::KHRONOS_FIDELITY_THRESHOLD_DB
    );
    if a.std_error.is_none() || b.std_error.is_none() {
        let which: Vec<&str> = [&a, &b]
            .into_iter()
            .filter(|i| i.std_error.is_none())
            .map(|i| i.name.as_str())
            .collect();
        say(format!(
            "no significance test is possible: {} {} no standard errors (only pathlab's EXR \
             with error layers does), so the noise is unknown and any difference may be noise",
            which.join(" and "),
            if which.len() == 1 { "has" } else { "have" }
        ));
        say(plain_line);
        if args.map.is_some() {
            bail!("--map needs error layers in both images (a z map needs standard errors)");
        }
        let over = args.max_db.is_some_and(|t| plain.fidelity_db > t);
        if let Some(t) = args.max_db {
            say(format!(
                "verdict: fidelity {:.2} dB is {} --max-db {t}",
                plain.fidelity_db,
                if over { "above" } else { "at or below" }
            ));
        }
        return Ok(Outcome::Untested(plain, over));
    }
    let s = significance(&a, &b, args.alpha)?;
    let pixels = s.z.len();
    let df = match s.min_welch_df {
        Some(df) => format!("smallest Welch df {df:.0}"),
        None => "Welch df unknown (no spp)".to_string(),
    };
    say(format!(
        "per-pixel test of the luminance: z = (A − B) / √(se_A² + se_B²), normal approximation \
         to Welch's t ({df}); se bounded by Σ w_c se_c (conservative); {} of {pixels} pixels \
         tested",
        s.tested
    ));
    if s.min_welch_df.is_some_and(|df| df < super::MIN_NORMAL_DF) {
        eprintln!(
            "warning: Welch df below {}: the per-pixel t has heavier tails than the normal, so \
             the worst-pixel and χ² tests are liberal; render more samples",
            super::MIN_NORMAL_DF
        );
    }
    let rel = if s.mean_b != 0.0 {
        format!(" ({:+.3}% of B)", 100.0 * s.mean_diff / s.mean_b)
    } else {
        String::new()
    };
    say(format!(
        "global mean: A {:.6}, B {:.6}; A − B = {:.6} ± {:.6}{rel}, z = {:.2}, p = {:.3e}",
        s.mean_a, s.mean_b, s.mean_diff, s.mean_diff_se, s.z_mean, s.p_mean
    ));
    say(format!(
        "χ² of the per-pixel z²: {:.1} on {} degrees of freedom, p = {:.3e}",
        s.chi2, s.tested, s.p_chi2
    ));
    say(format!(
        "worst pixel ({}, {}): z = {:.2}, p = {:.3e}; Šidák over {} pixels: p = {:.3e} \
         (one pixel alone is significant at |z| ≥ {:.2})",
        s.worst.0, s.worst.1, s.worst_z, s.min_p, s.tested, s.p_any, s.z_critical
    ));
    say(format!(
        "pixels that differ (Benjamini–Hochberg at α = {}): {} of {} ({:.2}%)",
        s.alpha,
        s.flagged_count,
        s.tested,
        100.0 * s.flagged_count as f64 / s.tested.max(1) as f64
    ));
    say(plain_line);
    let verdict = if s.different {
        format!("DIFFERENT (by {})", s.reasons().join(", "))
    } else {
        "no detectable difference".to_string()
    };
    say(format!(
        "verdict at α = {} (each of the three tests at α/3 = {:.5}): {verdict}; combined p = \
         {:.3e}",
        s.alpha,
        s.alpha / 3.0,
        s.p_combined
    ));
    if let Some(path) = &args.map {
        write_map(path, &s)?;
        say(format!(
            "wrote {} (red: A brighter, blue: B brighter, brightness |z| up to {:.2}; saturated: \
             flagged)",
            path.display(),
            s.z_critical
        ));
    }
    Ok(Outcome::Tested(Box::new(s), plain))
}
