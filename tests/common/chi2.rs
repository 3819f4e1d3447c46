//! Pearson's χ² goodness-of-fit test at significance 10⁻⁴, shared by the tests of sampling
//! routines (warps, BSDFs, the environment map).

/// Upper critical value of χ² with `k` degrees of freedom at the significance whose one-sided
/// normal quantile is `z` (Wilson–Hilferty, within 1.5% for k ≥ 4).
pub fn chi2_critical(k: f64, z: f64) -> f64 {
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + z * c.sqrt()).powi(3)
}

/// z for α = 10⁻⁴ (one-sided): 43 χ² tests at this α fail by chance with probability 0.43%
/// together (tests/README.md, family-wise rate).
pub const Z_1E4: f64 = 3.719_016;

/// Pearson's statistic over bins with `observed` and `expected` counts (the expectations summing
/// to `n` samples), after pooling bins whose expectation is below 5 (smallest first, into one
/// bin at a time until it reaches 5). Asserts it is below the 10⁻⁴ critical value for the
/// degrees of freedom left, and that no sample fell where the expectation is zero.
pub fn chi2_test(name: &str, n: usize, observed: &[u64], expected: &[f64]) {
    let total: f64 = expected.iter().sum();
    assert!(
        (total - n as f64).abs() < 1e-3 * n as f64,
        "{name}: expected counts sum to {total}, not {n}"
    );
    let mut order: Vec<usize> = (0..observed.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let mut bins: Vec<(f64, f64)> = Vec::new();
    let (mut po, mut pe) = (0.0, 0.0);
    for &i in &order {
        if expected[i] < 5.0 || pe > 0.0 && pe < 5.0 {
            po += observed[i] as f64;
            pe += expected[i];
            if pe >= 5.0 {
                bins.push((po, pe));
                po = 0.0;
                pe = 0.0;
            }
        } else {
            bins.push((observed[i] as f64, expected[i]));
        }
    }
    if pe > 0.0 {
        // Left-over small mass joins the last bin.
        let last = bins.last_mut().expect("at least one bin");
        last.0 += po;
        last.1 += pe;
    } else if po > 0.0 {
        panic!("{name}: {po} samples fell where the density is zero");
    }
    let stat: f64 = bins.iter().map(|&(o, e)| (o - e).powi(2) / e).sum();
    let dof = (bins.len() - 1) as f64;
    let crit = chi2_critical(dof, Z_1E4);
    println!(
        "{name}: χ² = {stat:.1} over {} bins (10⁻⁴ critical value {crit:.1})",
        bins.len()
    );
    assert!(
        stat < crit,
        "{name}: χ² = {stat:.1} over {} bins exceeds the 10⁻⁴ critical value {crit:.1}",
        bins.len()
    );
}
