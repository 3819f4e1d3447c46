//! Sample placement: the WGSL samplers and their Rust twins agree bit for bit on the Vulkan
//! adapter (lavapipe in CI), and each sampler has the structure it claims (strata, Latin
//! hypercube intervals, (0,2)-nets, a shared sequence, uniform and decorrelated hashes).
//!
//! Statistical tests use fixed seeds and state their significance; with fixed seeds each run is
//! the same computation, so a pass is reproducible.

mod common;

use pathlab::gpu::util::{
    compute_pipeline, read_pod, run_once, storage_buffer, storage_buffer_zeroed,
};
use pathlab::sampler::independent::pcg4d;
use pathlab::sampler::strata::{bound, isqrt, mask, permute, unit_in};
use pathlab::sampler::{sample_1d, sample_2d, sobol, SamplerKind, SamplerState};
use pathlab::shader::{Composition, Def};
use std::collections::HashSet;

// ---------------------------------------------------------------------------------------------
// Shared helpers
// ---------------------------------------------------------------------------------------------

/// The kernel's call pattern in the twin test: bit c set = call c is 1D. It mixes 1D and 2D calls
/// the way the path tracer does (camera pair, then light pairs, BSDF pair, roulette per bounce).
const CALLS: u32 = 10;
const PATTERN_1D: u32 = 0b10_1101_0000;

/// Upper critical value of χ² with `k` degrees of freedom at significance `alpha` given by its
/// normal quantile `z` (Wilson–Hilferty: within 1.5% of the exact value for k ≥ 4, slightly
/// above it, so the tests err on the lenient side only that much).
fn chi2_critical(k: f64, z: f64) -> f64 {
    let c = 2.0 / (9.0 * k);
    k * (1.0 - c + z * c.sqrt()).powi(3)
}

/// z for α = 10⁻⁴ (one-sided): 43 χ² tests at this α fail by chance with probability 0.43%
/// together (tests/README.md, family-wise rate).
const Z_1E4: f64 = 3.719_016;

fn chi2(counts: &[u64], expected: f64) -> f64 {
    counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum()
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// Every call's values of one sample, in the twin test's call pattern (1D calls give one value).
fn rust_calls(kind: SamplerKind, pixel: u32, index: u32, seed: u32, total: u32) -> Vec<u32> {
    let mut s = SamplerState::start(kind, pixel, index, seed, total);
    let mut out = Vec::with_capacity(2 * CALLS as usize);
    for c in 0..CALLS {
        if (PATTERN_1D >> c) & 1 == 1 {
            out.push(s.next_1d().to_bits());
            out.push(0);
        } else {
            let v = s.next_2d();
            out.push(v[0].to_bits());
            out.push(v[1].to_bits());
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// 1. WGSL and Rust twins agree bit for bit
// ---------------------------------------------------------------------------------------------

const TWIN_KERNEL: &str = r#"
#import pathlab::sampler::{sampler_start, sampler_next_1d, sampler_next_2d}
const CALLS: u32 = #{CALLS}u;
const PATTERN_1D: u32 = #{PATTERN_1D}u;
struct Job { pixel: u32, index: u32, seed: u32, total: u32 }
@group(0) @binding(0) var<storage, read> jobs: array<Job>;
@group(0) @binding(1) var<storage, read_write> out: array<u32>;

@compute @workgroup_size(64)
fn twin_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&jobs) {
        return;
    }
    let j = jobs[i];
    var s = sampler_start(j.pixel, j.index, j.seed, j.total);
    for (var c = 0u; c < CALLS; c++) {
        let o = (i * CALLS + c) * 2u;
        if ((PATTERN_1D >> c) & 1u) == 1u {
            out[o] = bitcast<u32>(sampler_next_1d(&s));
            out[o + 1u] = 0u;
        } else {
            let v = sampler_next_2d(&s);
            out[o] = bitcast<u32>(v.x);
            out[o + 1u] = bitcast<u32>(v.y);
        }
    }
}
"#;

/// The (pixel, index, seed, total) grid: small totals with every index, large and awkward ones
/// with their first, middle and last index, and indices at and beyond the total (the fallback).
fn twin_jobs() -> Vec<[u32; 4]> {
    let pixels = [0, 1, 2, 513, 262_143, 0x7fff_ffff, u32::MAX];
    let seeds = [0, 7, 0xdead_beef];
    let totals = [
        0,
        1,
        2,
        3,
        12,
        16,
        50,
        64,
        97,
        1024,
        4096,
        100_000,
        1 << 24,
        (1 << 24) + 1,
    ];
    let mut jobs = Vec::new();
    for &pixel in &pixels {
        for &seed in &seeds {
            for &total in &totals {
                let mut idx: Vec<u32> = if total <= 97 {
                    (0..total).collect()
                } else {
                    vec![0, 1, total / 2, total - 1]
                };
                idx.extend([total, total.wrapping_add(5), 1 << 20, u32::MAX]);
                idx.sort_unstable();
                idx.dedup();
                jobs.extend(idx.into_iter().map(|index| [pixel, index, seed, total]));
            }
        }
    }
    jobs
}

#[test]
fn wgsl_and_rust_twins_agree_bit_for_bit() {
    let ctx = common::ctx();
    let jobs = twin_jobs();
    let words = jobs.len() * 2 * CALLS as usize;
    for &kind in SamplerKind::ALL {
        let kernel = Composition::inline("sampler twin", TWIN_KERNEL)
            .bind("pathlab::sampler", kind.wgsl())
            .def("CALLS", Def::UInt(CALLS))
            .def("PATTERN_1D", Def::UInt(PATTERN_1D))
            .compose()
            .unwrap();
        let pipeline = compute_pipeline(ctx, kind.name(), &kernel, "twin_main").unwrap();
        let job_buf = storage_buffer(
            ctx,
            "twin jobs",
            bytemuck::cast_slice(&jobs),
            wgpu::BufferUsages::empty(),
        )
        .unwrap();
        let out_buf = storage_buffer_zeroed(
            ctx,
            "twin out",
            (words * 4) as u64,
            wgpu::BufferUsages::COPY_SRC,
        )
        .unwrap();
        run_once(
            ctx,
            &pipeline,
            0,
            &[(0, &job_buf), (1, &out_buf)],
            [jobs.len().div_ceil(64) as u32, 1, 1],
        )
        .unwrap();
        let gpu: Vec<u32> = read_pod(ctx, &out_buf, words).unwrap();

        let mut mismatches = 0;
        for (j, &[pixel, index, seed, total]) in jobs.iter().enumerate() {
            let want = rust_calls(kind, pixel, index, seed, total);
            let got = &gpu[j * 2 * CALLS as usize..(j + 1) * 2 * CALLS as usize];
            if want != got {
                if mismatches < 5 {
                    eprintln!(
                        "{}: pixel {pixel} index {index} seed {seed} total {total}: gpu {got:08x?} rust {want:08x?}",
                        kind.name()
                    );
                }
                mismatches += 1;
            }
        }
        assert_eq!(
            mismatches,
            0,
            "{}: {mismatches} of {} samples differ between WGSL and Rust",
            kind.name(),
            jobs.len()
        );
        eprintln!(
            "{}: {} samples × {CALLS} calls agree",
            kind.name(),
            jobs.len()
        );
    }
}

// ---------------------------------------------------------------------------------------------
// 2. Structure of each sampler
// ---------------------------------------------------------------------------------------------

#[test]
fn names_parse_and_flags_are_stated() {
    for &kind in SamplerKind::ALL {
        assert_eq!(kind.name().parse::<SamplerKind>(), Ok(kind));
        let src = pathlab::shader::source(kind.wgsl()).unwrap();
        assert!(src.contains("#define_import_path pathlab::sampler\n"));
        assert!(src.contains("fn sampler_start("));
    }
    assert!("halton"
        .parse::<SamplerKind>()
        .unwrap_err()
        .contains("sobol"));
    // `needs_total` says what the twin does: a sampler needs the planned count exactly when
    // its samples change with it (otherwise the count is unused).
    for &kind in SamplerKind::ALL {
        let uses_total = (0..16u32).any(|index| {
            (0..4).any(|dim| {
                sample_2d(kind, 5, index, dim, 3, 0) != sample_2d(kind, 5, index, dim, 3, 16)
            })
        });
        assert_eq!(uses_total, kind.needs_total(), "{}", kind.name());
    }
    // Only truly independent samples may claim it (the per-sample variance then predicts the
    // error of the mean): not strata, not nets, not one sequence shared by all pixels.
    assert!(SamplerKind::Independent.independent_samples());
    for k in [
        SamplerKind::Stratified,
        SamplerKind::Lhs,
        SamplerKind::Sobol,
        SamplerKind::Fixed,
        SamplerKind::Grid,
    ] {
        assert!(!k.independent_samples(), "{}", k.name());
    }
    assert!(SamplerKind::Grid.deterministic() && !SamplerKind::Stratified.deterministic());
}

#[test]
fn every_sampler_stays_in_the_unit_interval() {
    for &kind in SamplerKind::ALL {
        for total in [0, 1, 3, 16, 50, 4096, 1 << 24] {
            for pixel in [0, 9, u32::MAX] {
                for index in (0..total.min(300)).chain([total, u32::MAX]) {
                    let mut s = SamplerState::start(kind, pixel, index, 11, total);
                    for c in 0..8 {
                        let v = if c % 3 == 2 {
                            vec![s.next_1d()]
                        } else {
                            s.next_2d().to_vec()
                        };
                        for x in v {
                            assert!(
                                (0.0..1.0).contains(&x),
                                "{}: {x} out of [0, 1) (pixel {pixel} index {index} total {total})",
                                kind.name()
                            );
                        }
                    }
                }
            }
        }
    }
}

/// The stratum of point `(x, y)` among `n`, from the layout documented in `sampler::stratified`:
/// `m = ⌊√n⌋` columns, `n = q m + r`, the first `r` columns `q + 1` strata high, column edges at
/// `(c q + min(c, r)) / n`. Exact: values are multiples of 2^-24, so the products are exact in f64.
fn stratum_of(x: f32, y: f32, n: u32) -> (u32, u32) {
    let m = (1..=n).take_while(|k| k * k <= n).last().unwrap();
    let (q, r) = (n / m, n % m);
    let fine = (x as f64 * n as f64).floor() as u32;
    let c = (0..m)
        .rfind(|&c| c * q + c.min(r) <= fine)
        .expect("a column");
    let rows = q + (c < r) as u32;
    let row = (y as f64 * rows as f64).floor() as u32;
    assert!(row < rows);
    (c, row)
}

#[test]
fn stratified_puts_one_sample_in_each_stratum() {
    for n in [1, 2, 3, 12, 16, 50, 64, 97, 1000] {
        for (pixel, seed) in [(0, 0), (5, 1), (77_777, 0xabcd)] {
            for dim in 0..6 {
                let cells: HashSet<(u32, u32)> = (0..n)
                    .map(|i| {
                        let [x, y] = sample_2d(SamplerKind::Stratified, pixel, i, dim, seed, n);
                        stratum_of(x, y, n)
                    })
                    .collect();
                assert_eq!(cells.len(), n as usize, "2D strata, n {n} dim {dim}");
                let intervals: HashSet<u32> = (0..n)
                    .map(|i| {
                        let x = sample_1d(SamplerKind::Stratified, pixel, i, dim, seed, n);
                        (x as f64 * n as f64).floor() as u32
                    })
                    .collect();
                assert_eq!(intervals.len(), n as usize, "1D strata, n {n} dim {dim}");
            }
        }
    }
}

#[test]
fn lhs_puts_one_sample_in_each_interval_of_every_dimension() {
    for n in [1, 2, 7, 16, 50, 64, 1000, 4096] {
        for (pixel, seed) in [(0, 0), (5, 1), (77_777, 0xabcd)] {
            for dim in 0..6 {
                let mut cols = HashSet::new();
                let mut rows = HashSet::new();
                let mut ones = HashSet::new();
                for i in 0..n {
                    let [x, y] = sample_2d(SamplerKind::Lhs, pixel, i, dim, seed, n);
                    cols.insert((x as f64 * n as f64).floor() as u32);
                    rows.insert((y as f64 * n as f64).floor() as u32);
                    let z = sample_1d(SamplerKind::Lhs, pixel, i, dim, seed, n);
                    ones.insert((z as f64 * n as f64).floor() as u32);
                }
                for (what, set) in [("x", &cols), ("y", &rows), ("1D", &ones)] {
                    assert_eq!(set.len(), n as usize, "{what}: n {n} dim {dim}");
                }
            }
        }
    }
}

/// Whether `n` 2D points put exactly one point in every elementary box `2^-a × 2^-(k-a)`.
fn is_02_net(points: &[[f32; 2]], k: u32) -> bool {
    (0..=k).all(|a| {
        let boxes: HashSet<(u32, u32)> = points
            .iter()
            .map(|p| {
                (
                    (p[0] as f64 * (1u64 << a) as f64) as u32,
                    (p[1] as f64 * (1u64 << (k - a)) as f64) as u32,
                )
            })
            .collect();
        boxes.len() == points.len()
    })
}

#[test]
fn sobol_prefixes_and_blocks_are_02_nets() {
    for k in 0..=11 {
        let n = 1u32 << k;
        for (pixel, seed) in [(0, 0), (3, 1), (999_999, 0x1234_5678)] {
            for dim in 0..4 {
                for block in [0, 1, 5] {
                    let idx = block * n..(block + 1) * n;
                    let pts: Vec<[f32; 2]> = idx
                        .clone()
                        .map(|i| sample_2d(SamplerKind::Sobol, pixel, i, dim, seed, 0))
                        .collect();
                    assert!(
                        is_02_net(&pts, k),
                        "2^{k} points from {} (pixel {pixel} dim {dim}) are not a (0,{k},2)-net",
                        block * n
                    );
                    let ones: HashSet<u32> = idx
                        .map(|i| {
                            let x = sample_1d(SamplerKind::Sobol, pixel, i, dim, seed, 0);
                            (x as f64 * n as f64) as u32
                        })
                        .collect();
                    assert_eq!(ones.len(), n as usize, "1D prefix of 2^{k}");
                }
            }
        }
    }
}

#[test]
fn sobol_dimensions_match_joe_kuo_direction_numbers() {
    // Dimension 0 is the identity generator (van der Corput); dimension 1 is the first line of
    // new-joe-kuo-6.21201, d = 2, s = 1, a = 0, m_1 = 1: m = 1, 3, 5, 15, 17, 51, …
    let identity: [u32; 32] = std::array::from_fn(|k| 1 << (31 - k));
    let v1 = sobol::direction_numbers(1, 0, &[1]);
    assert_eq!(
        &v1[..6],
        &[
            0x8000_0000,
            0xc000_0000,
            0xa000_0000,
            0xf000_0000,
            0x8800_0000,
            0xcc00_0000
        ]
    );
    for i in (0..5000u32).chain([0xffff_ffff, 0x8000_0001, 0x1234_5678, 0xdead_beef]) {
        assert_eq!(sobol::sobol_by_directions(i, &identity), i.reverse_bits());
        assert_eq!(
            sobol::sobol_by_directions(i, &v1),
            sobol::sobol_dim1(i),
            "index {i}"
        );
    }
    // The recurrence with a non-trivial polynomial, by hand from the same file's next lines:
    // d = 3 (s 2, a 1, m 1 3): m_k = 2 m_{k-1} ^ 4 m_{k-2} ^ m_{k-2} gives 1 3 3 9 29;
    // d = 4 (s 3, a 1, m 1 3 1): m_k = 4 m_{k-2} ^ 8 m_{k-3} ^ m_{k-3} gives 1 3 1 5 31 29.
    let m_of =
        |v: [u32; 32], count: usize| -> Vec<u32> { (0..count).map(|k| v[k] >> (31 - k)).collect() };
    assert_eq!(
        m_of(sobol::direction_numbers(2, 1, &[1, 3]), 5),
        [1, 3, 3, 9, 29]
    );
    assert_eq!(
        m_of(sobol::direction_numbers(3, 1, &[1, 3, 1]), 6),
        [1, 3, 1, 5, 31, 29]
    );
    // Every m_k is odd and below 2^k: each generator matrix is unit upper triangular.
    for v in [v1, sobol::direction_numbers(3, 1, &[1, 3, 1])] {
        for (k, &d) in v.iter().enumerate() {
            assert_eq!((d >> (31 - k)) & 1, 1);
        }
    }
}

#[test]
fn sobol_owen_scramble_preserves_elementary_intervals() {
    for seed in [0, 1, 0x9e37_79b9, u32::MAX] {
        for bits in 1..=12 {
            let n = 1u32 << bits;
            let top: HashSet<u32> = (0..n)
                .map(|i| sobol::nested_uniform_scramble(i << (32 - bits), seed) >> (32 - bits))
                .collect();
            assert_eq!(
                top.len(),
                n as usize,
                "the scramble permutes 2^{bits} intervals"
            );
        }
    }
}

#[test]
fn fixed_is_the_same_in_every_pixel() {
    for index in 0..64 {
        for seed in [0, 3] {
            let base = SamplerState::start(SamplerKind::Fixed, 0, index, seed, 64);
            for pixel in [1, 2, 640, 1 << 20, u32::MAX] {
                let mut a = base;
                let mut b = SamplerState::start(SamplerKind::Fixed, pixel, index, seed, 64);
                for _ in 0..6 {
                    assert_eq!(a.next_2d(), b.next_2d());
                    assert_eq!(a.next_1d(), b.next_1d());
                }
            }
            // And it is the independent sampler's pixel 0.
            let mut a = base;
            let mut b = SamplerState::start(SamplerKind::Independent, 0, index, seed, 64);
            assert_eq!(a.next_2d(), b.next_2d());
        }
    }
}

#[test]
fn stratified_and_lhs_fall_back_to_independent_without_a_total() {
    for kind in [SamplerKind::Stratified, SamplerKind::Lhs] {
        for (index, total) in [(0, 0), (5, 0), (16, 16), (100, 16), (3, (1 << 24) + 1)] {
            for pixel in [0, 8] {
                let mut a = SamplerState::start(kind, pixel, index, 2, total);
                let mut b = SamplerState::start(SamplerKind::Independent, pixel, index, 2, total);
                for _ in 0..4 {
                    assert_eq!(a.next_2d(), b.next_2d());
                    assert_eq!(a.next_1d(), b.next_1d());
                }
            }
        }
    }
}

#[test]
fn stratum_bounds_are_exact() {
    // bound(a, n) = ⌈a 2^24 / n⌉ against 64-bit arithmetic, and unit_in's values stay inside
    // [a/n, (a+1)/n) for the extreme jitters 0 and 2^32 − 1.
    let ns = (1..=300u32).chain([
        1000,
        4095,
        4096,
        4097,
        65_535,
        100_000,
        999_983,
        1 << 23,
        (1 << 24) - 1,
        1 << 24,
    ]);
    for n in ns {
        let step = (n / 2000).max(1);
        for a in (0..=n).step_by(step as usize).chain([n - 1, n]) {
            let want = ((a as u64) << 24).div_ceil(n as u64) as u32;
            assert_eq!(bound(a, n), want, "bound({a}, {n})");
            if a < n {
                for j in [0, 0x8000_0000, u32::MAX] {
                    let v = unit_in(a, a + 1, n, j) as f64;
                    assert!(v >= a as f64 / n as f64 && v < (a + 1) as f64 / n as f64);
                    assert_eq!(
                        (v * n as f64).floor() as u32,
                        a,
                        "unit_in({a}, {n}, {j:#x})"
                    );
                }
            }
        }
        let m = isqrt(n);
        assert!(m * m <= n && (m + 1) * (m + 1) > n, "isqrt({n}) = {m}");
    }
}

#[test]
fn permutation_is_a_bijection_with_uniform_positions() {
    for n in 1..=300 {
        for key in [0, 1, 0xdead_beef, u32::MAX] {
            let image: HashSet<u32> = (0..n)
                .map(|i| permute(i, n, mask(n), key, key.rotate_left(7)))
                .collect();
            assert_eq!(image.len(), n as usize, "n {n}");
            assert!(image.iter().all(|&t| t < n));
        }
    }
    // The position of a fixed index over random keys is uniform: χ² at α = 10⁻⁴.
    for n in [3u32, 5, 12, 50, 64, 97] {
        let keys = 2000 * n;
        for i in [0, n / 2, n - 1] {
            let mut counts = vec![0u64; n as usize];
            for k in 0..keys {
                let h = pcg4d([k, 17, i, 0x5eed]);
                counts[permute(i, n, mask(n), h[0], h[1]) as usize] += 1;
            }
            let stat = chi2(&counts, keys as f64 / n as f64);
            let crit = chi2_critical((n - 1) as f64, Z_1E4).max(if n == 3 { 18.42 } else { 0.0 });
            assert!(stat < crit, "n {n} index {i}: χ² {stat:.1} ≥ {crit:.1}");
        }
    }
}

#[test]
fn independent_is_uniform_by_chi_square() {
    // 2^18 points in a 32 × 32 histogram (1023 degrees of freedom) and 2^18 1D values in 256 bins,
    // each at α = 10⁻⁴; then the other samplers' marginals over many pixels at the same test.
    // Each pixel has its own seed so that `fixed`, which shares one stream among pixels, is
    // tested on as many distinct streams as the others.
    // `grid` is a quadrature rule, not random: its points are tested exactly below.
    for &kind in SamplerKind::ALL.iter().filter(|k| **k != SamplerKind::Grid) {
        let mut h2 = vec![0u64; 1024];
        let mut h1 = vec![0u64; 256];
        for pixel in 0..1024u32 {
            for index in 0..64 {
                let mut s = SamplerState::start(kind, pixel, index, 42 + pixel, 64);
                for _ in 0..4 {
                    let [x, y] = s.next_2d();
                    h2[(x * 32.0) as usize * 32 + (y * 32.0) as usize] += 1;
                    h1[(s.next_1d() * 256.0) as usize] += 1;
                }
            }
        }
        let n = 1024.0 * 64.0 * 4.0;
        let (s2, s1) = (chi2(&h2, n / 1024.0), chi2(&h1, n / 256.0));
        let (c2, c1) = (chi2_critical(1023.0, Z_1E4), chi2_critical(255.0, Z_1E4));
        eprintln!(
            "{}: χ² 2D {s2:.1} (< {c2:.1}), 1D {s1:.1} (< {c1:.1})",
            kind.name()
        );
        assert!(s2 < c2 && s1 < c1, "{} fails uniformity", kind.name());
    }
}

/// The first `dims` calls (2D, both coordinates) of samples `0..n` in `pixel`.
fn stream(kind: SamplerKind, pixel: u32, n: u32, dims: u32) -> Vec<f64> {
    let mut v = Vec::new();
    for index in 0..n {
        let mut s = SamplerState::start(kind, pixel, index, 5, n);
        for _ in 0..dims {
            let [x, y] = s.next_2d();
            v.extend([x as f64, y as f64]);
        }
    }
    v
}

#[test]
fn neighbouring_pixels_are_decorrelated() {
    // Pearson r of pixel p's stream against pixel p + 1's over 64 pixel pairs × 64 samples × 8
    // pairs × 2 coordinates = 65536 value pairs: standard error 1/√65536 = 0.0039; assert
    // |r| < 4 standard errors. `fixed` shares its stream, so there r = 1.
    for &kind in SamplerKind::ALL {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for p in 0..64 {
            a.extend(stream(kind, 2 * p, 64, 8));
            b.extend(stream(kind, 2 * p + 1, 64, 8));
        }
        let r = pearson(&a, &b);
        let se = 1.0 / (a.len() as f64).sqrt();
        eprintln!(
            "{}: neighbour correlation {r:+.4} (se {se:.4})",
            kind.name()
        );
        if kind == SamplerKind::Fixed || kind == SamplerKind::Grid {
            assert_eq!(r, 1.0);
        } else {
            assert!(r.abs() < 4.0 * se, "{}: r = {r}", kind.name());
        }
    }
}

#[test]
fn consecutive_dimension_pairs_are_decorrelated() {
    // Padding: call k and call k + 1 of the same sample are independent. Pearson r between the
    // x of pair k and the x and y of pair k + 1 over 256 pixels × 64 samples × 7 pair steps
    // (114688 pairs, standard error 0.0030); |r| < 4 standard errors. A seed per pixel keeps
    // `fixed`'s streams distinct.
    // `grid` repeats one point in every dimension by design (sampler::grid).
    for &kind in SamplerKind::ALL.iter().filter(|k| **k != SamplerKind::Grid) {
        let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
        for pixel in 0..256 {
            for index in 0..64 {
                let mut s = SamplerState::start(kind, pixel, index, 9 + pixel, 64);
                let mut prev = s.next_2d();
                for _ in 0..7 {
                    let v = s.next_2d();
                    a.push(prev[0] as f64);
                    b.push(v[0] as f64);
                    c.push(v[1] as f64);
                    prev = v;
                }
            }
        }
        let se = 1.0 / (a.len() as f64).sqrt();
        for (what, r) in [("x/x", pearson(&a, &b)), ("x/y", pearson(&a, &c))] {
            eprintln!(
                "{}: consecutive pairs {what} r {r:+.4} (se {se:.4})",
                kind.name()
            );
            assert!(r.abs() < 4.0 * se, "{} {what}: r = {r}", kind.name());
        }
    }
}

#[test]
fn grid_points_are_the_stratum_centres_in_every_pixel_and_dimension() {
    // Each point is the centre of its stratum rounded up to the 2^-24 grid: within 2^-24 above
    // the exact centre (f64), and the same for every pixel, seed and dimension.
    for total in [1u32, 2, 3, 10, 16, 36, 50, 97, 4096] {
        for index in 0..total {
            let (_, x0, rows, row) = pathlab::sampler::stratified::stratum_cell(index, total);
            let cx = (x0 as f64 + 0.5 * rows as f64) / total as f64;
            let cy = (row as f64 + 0.5) / rows as f64;
            let c1 = (index as f64 + 0.5) / total as f64;
            let want = SamplerState::start(SamplerKind::Grid, 0, index, 0, total).next_2d();
            for [x, w] in [[want[0] as f64, cx], [want[1] as f64, cy]] {
                assert!(
                    x >= w && x - w < 5.97e-8,
                    "total {total} index {index}: {x} is not the centre {w}"
                );
            }
            for (pixel, seed) in [(1, 0), (513, 7), (u32::MAX, 0xdead_beef)] {
                let mut s = SamplerState::start(SamplerKind::Grid, pixel, index, seed, total);
                for _ in 0..3 {
                    assert_eq!(s.next_2d(), want, "total {total} index {index}");
                    let v = s.next_1d() as f64;
                    assert!(v >= c1 && v - c1 < 5.97e-8, "1D: {v} is not {c1}");
                }
            }
        }
    }
    // 16 samples: exactly the 4 × 4 grid of odd eighths, each point once.
    let mut pts: Vec<[f32; 2]> = (0..16)
        .map(|i| SamplerState::start(SamplerKind::Grid, 3, i, 5, 16).next_2d())
        .collect();
    pts.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let mut want = Vec::new();
    for a in 0..4 {
        for b in 0..4 {
            want.push([(2 * a + 1) as f32 / 8.0, (2 * b + 1) as f32 / 8.0]);
        }
    }
    assert_eq!(pts, want);
    // One sample per pixel: the centre.
    assert_eq!(
        SamplerState::start(SamplerKind::Grid, 9, 0, 1, 1).next_2d(),
        [0.5, 0.5]
    );
}
