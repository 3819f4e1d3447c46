//! The few special functions `pathlab diff` needs, in f64: ln Γ (Lanczos), the regularized
//! upper incomplete gamma function Q(a, x) (series below x = a + 1, Lentz's continued fraction
//! above), and from it the normal and χ² tail probabilities, plus a normal quantile by bisection.
//! Accuracy: about 1e-13 relative for the tails in the ranges the tests use (checked against
//! tabulated quantiles in the unit tests below); tails down to ~1e-300 do not underflow early.

/// ln Γ(x) for x > 0 (Lanczos approximation, g = 7, nine terms; relative error ~1e-15).
pub fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut sum = C[0];
    for (i, &c) in C.iter().enumerate().skip(1) {
        sum += c / (x + i as f64);
    }
    let t = x + G + 0.5;
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + sum.ln()
}

/// The regularized upper incomplete gamma function Q(a, x) = Γ(a, x) / Γ(a), a > 0, x ≥ 0.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if x.is_nan() || a.is_nan() {
        return f64::NAN;
    }
    if x <= 0.0 {
        return 1.0;
    }
    if x == f64::INFINITY {
        return 0.0;
    }
    // ln of x^a e^−x / Γ(a), the common prefactor.
    let log_prefactor = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // P(a, x) = x^a e^−x / Γ(a + 1) · Σ_n x^n / ((a + 1)…(a + n)).
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut ap = a;
        for _ in 0..1_000_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        let p = (log_prefactor + sum.ln()).exp();
        (1.0 - p).max(0.0)
    } else {
        // Q(a, x) = x^a e^−x / Γ(a) · 1 / (x + 1 − a − 1·(1 − a) / (x + 3 − a − …)), modified
        // Lentz evaluation.
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..1_000_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        (log_prefactor + h.ln()).exp()
    }
}

/// P(|Z| ≥ |z|) for a standard normal Z: erfc(|z|/√2) = Q(1/2, z²/2). 0 for infinite z.
pub fn normal_two_sided_p(z: f64) -> f64 {
    gamma_q(0.5, 0.5 * z * z)
}

/// P(X ≥ x) for X ~ χ²(k).
pub fn chi2_sf(x: f64, k: f64) -> f64 {
    gamma_q(0.5 * k, 0.5 * x)
}

/// The z ≥ 0 with P(|Z| ≥ z) = p, 0 < p ≤ 1 (bisection on [`normal_two_sided_p`], to ~1e-12).
pub fn normal_two_sided_quantile(p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 40.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if normal_two_sided_p(mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-13 {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn ln_gamma_matches_factorials_and_sqrt_pi() {
        assert!(close(
            ln_gamma(0.5),
            std::f64::consts::PI.sqrt().ln(),
            1e-13
        ));
        assert!(close(ln_gamma(10.0), 362_880f64.ln(), 1e-13));
        assert!(close(
            ln_gamma(101.0),
            (1..=100).map(|k| (k as f64).ln()).sum(),
            1e-13
        ));
    }

    #[test]
    fn tails_match_tabulated_quantiles() {
        // Normal: z_{0.975} = 1.959963984540054, z_{0.995} = 2.5758293035489004.
        assert!(close(
            normal_two_sided_p(1.959_963_984_540_054),
            0.05,
            1e-12
        ));
        assert!(close(
            normal_two_sided_p(2.575_829_303_548_900_4),
            0.01,
            1e-12
        ));
        // P(|Z| ≥ 10) = 2 Φ(−10) = 2 × 7.6198530241604696e-24.
        assert!(close(
            normal_two_sided_p(10.0),
            1.523_970_604_832_094e-23,
            1e-10
        ));
        // χ² quantiles: χ²_{0.95}(1) = 3.841458820694124, χ²_{0.99}(10) = 23.20925115895436.
        assert!(close(chi2_sf(3.841_458_820_694_124, 1.0), 0.05, 1e-12));
        assert!(close(chi2_sf(23.209_251_158_954_36, 10.0), 0.01, 1e-11));
        // For integer a, Q(a, x) = e^−x Σ_{j<a} x^j / j! exactly (a Poisson tail): both
        // branches, at a large a as the χ² of a 16×16 image uses.
        for (a, x) in [(128u32, 100.0f64), (128, 150.0), (128, 200.0), (3, 0.5)] {
            let mut term = (-x).exp();
            let mut sum = 0.0;
            for j in 0..a {
                if j > 0 {
                    term *= x / j as f64;
                }
                sum += term;
            }
            assert!(close(gamma_q(a as f64, x), sum, 1e-11), "Q({a}, {x})");
        }
        assert!(close(chi2_sf(7.0, 2.0), (-3.5f64).exp(), 1e-13));
        // The series branch (x < a + 1) and the fraction branch agree at the seam.
        let (a, x) = (50.0, 51.0);
        assert!(close(gamma_q(a, x - 1e-9), gamma_q(a, x + 1e-9), 1e-8));
        assert_eq!(gamma_q(3.0, 0.0), 1.0);
        assert_eq!(normal_two_sided_p(f64::INFINITY), 0.0);
    }

    #[test]
    fn quantile_inverts_the_tail() {
        for p in [0.5, 0.05, 0.01, 1e-5, 1e-12] {
            let z = normal_two_sided_quantile(p);
            assert!(close(normal_two_sided_p(z), p, 1e-9), "p = {p}");
        }
    }
}
