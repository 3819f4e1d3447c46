//! The directional albedos of the GGX specular layer that [`super::metal_rough`] needs for its
//! energy-conserving layering and its multiple-scattering compensation, tabulated: the Rust twin
//! of `shaders/bsdf/albedo_table.wgsl` (import path `pathlab::bsdf::albedo_table`), which this
//! file also writes.
//!
//! # What is tabulated
//! With specular_brdf = V_GGX·D_GGX (height-correlated Smith, see `metal_rough`) and
//! F_s(c) = 0.04 + 0.96 (1 − c)⁵ (Schlick, ior 1.5), at viewing cosine μ and microfacet α:
//!
//! ```text
//! E(μ, α)   = ∫ specular_brdf(V, L) N·L dωL              (the white metal, F = 1)
//! E_s(μ, α) = ∫ F_s(|V·H|) specular_brdf(V, L) N·L dωL   (the dielectric's specular layer)
//! Ē(α) = 2 ∫₀¹ E(μ, α) μ dμ,   Ē_s(α) = 2 ∫₀¹ E_s(μ, α) μ dμ   (cosine-weighted averages)
//! ```
//!
//! The table stores the complements (1 − E, 1 − E_s), which is what the BRDF uses, so that the
//! small escaped energies of smooth surfaces keep their relative precision, on 32 × 32 nodes:
//! x = √μ = i/31 (grazing angles get the resolution: the first nodes are μ = 0.00104, 0.0042,
//! 0.0094) and y = (√α − √α_min)/(1 − √α_min) = j/31 (√α is the perceptual roughness, so small
//! α is resolved; the first node is α_min = 10⁻³, the last α = 1). Between nodes both twins
//! interpolate bilinearly in (x, y) in f32, by the same operations ([`complement`]); outside
//! [0, 1] the coordinates are clamped. Entry `j·32 + i` is the node (i, j).
//!
//! The averages are stored as (1 − Ē, 1 − Ē_s) per α node, computed (in f64) as the exact
//! integral 4 ∫₀¹ C(x) x³ dx of the table's own piecewise-linear interpolant C in x (3-point
//! Gauss–Legendre per segment, exact for its degree-4 integrand). Bilinear interpolation is
//! linear in the α weights, so the interpolated average at any α is exactly the average of the
//! interpolated table: 2 ∫ (1 − E_tab(μ, α)) μ dμ = 1 − Ē_tab(α). That identity is what makes the
//! layering conserve energy exactly, whatever the table's interpolation error (see
//! `metal_rough`'s header).
//!
//! # Generation, and the table as a lower envelope
//! [`generate`] computes E and E_s by [`super::hemisphere_quadrature`] (f64, `n` nodes per side)
//! on the nodes and on the 2× finer grid of cell midpoints (63 × 63 points), then lowers each
//! node's complement by the largest amount by which the bilinear interpolant of the cells
//! around it exceeds the true complement at those midpoints (clamping at 0, and repeating until
//! no cell exceeds it, since a node clamped at 0 leaves the rest to its neighbours), so that the table's
//! complement is at most the true one at every node and midpoint: 1 − E_tab ≤ 1 − E. The
//! albedo of the compensated BRDF is 1 + (E − E_tab)(μo) for a white surface, so this envelope is
//! what keeps it ≤ 1 between the nodes; it costs at most the interpolation error in energy (an
//! albedo just under 1). For a locally quadratic function the linear interpolant's error is
//! largest at the midpoint, so the midpoints are where the envelope must hold. The values are
//! written with 6 significant digits; the Rust twin reads them back from the WGSL file
//! ([`TABLE`]), so both twins hold the same f32 numbers by construction.
//!
//! # Where the WGSL lookups read it
//! The WGSL file holds the numbers as two `const` arrays, but its lookups read the same numbers
//! from a storage buffer (group 0, [`BINDING`], contents [`AlbedoTable::buffer_data`]): on
//! lavapipe a dynamically indexed `const` (or `var<private>`) array of 1024 vec2 is lowered
//! into code whose JIT at the first dispatch took minutes (89 s for a kernel with three
//! lookups; the bsdf twin kernel did not finish in 8 minutes), while the storage buffer costs
//! nothing. A kernel that binds `metal_rough` must therefore bind this buffer.
//!
//! tests/bsdf.rs `albedo_table_is_current` regenerates the table and fails if the committed
//! file differs from it (run with `PATHLAB_REGENERATE=1` to rewrite it), and
//! `albedo_table_matches_quadrature_off_grid` bounds the interpolation error.

use super::hemisphere_quadrature;
use super::metal_rough::F0_DIELECTRIC;
use anyhow::{anyhow, bail, Result};
use glam::{DVec3, Vec2};
use std::fmt::Write;
use std::sync::LazyLock;

/// The WGSL twin's path under `shaders/`.
pub const WGSL: &str = "bsdf/albedo_table.wgsl";

/// The binding (group 0) of the table's storage buffer in a kernel that uses `metal_rough`.
pub const BINDING: u32 = 15;

/// Nodes per axis.
pub const SIZE: usize = 32;

/// √α_min in f32 (the WGSL `ALBEDO_SQRT_ALPHA_MIN`; a test checks it is the f32
/// square root of [`super::metal_rough::ALPHA_MIN`]).
pub const SQRT_ALPHA_MIN: f32 = 0.031_622_78;

/// The μ at which the first column's limit μ → 0⁺ is computed.
pub const MU_LIMIT: f64 = 1e-7;

/// The table: (1 − E, 1 − E_s) per node (`j·SIZE + i`) and (1 − Ē, 1 − Ē_s) per α node.
#[derive(Clone, Debug, PartialEq)]
pub struct AlbedoTable {
    pub complement: Vec<[f32; 2]>,
    pub average: Vec<[f32; 2]>,
}

/// The table the WGSL file holds, read from it.
pub static TABLE: LazyLock<AlbedoTable> = LazyLock::new(|| {
    let src = crate::shader::source(WGSL).expect("the albedo table's WGSL file is embedded");
    AlbedoTable::parse(src).expect("shaders/bsdf/albedo_table.wgsl parses")
});

/// μ of node column `i` (x = i/31, μ = x²).
pub fn node_mu(i: f64) -> f64 {
    let x = i / (SIZE - 1) as f64;
    x * x
}

/// α of node row `j` (√α = √α_min + (1 − √α_min)·j/31).
pub fn node_alpha(j: f64) -> f64 {
    let s0 = SQRT_ALPHA_MIN as f64;
    let s = s0 + (1.0 - s0) * j / (SIZE - 1) as f64;
    s * s
}

/// The table coordinates of (μ, α), scaled to node units and clamped: (x·31, y·31).
fn coords(mu: f32, alpha: f32) -> (f32, f32) {
    let x = mu.clamp(0.0, 1.0).sqrt() * (SIZE - 1) as f32;
    let y = ((alpha.sqrt() - SQRT_ALPHA_MIN) / (1.0 - SQRT_ALPHA_MIN)).clamp(0.0, 1.0)
        * (SIZE - 1) as f32;
    (x, y)
}

/// The cell index (at most 30) and the fraction within it.
fn split(x: f32) -> (usize, f32) {
    let i = (x as usize).min(SIZE - 2);
    (i, x - i as f32)
}

fn lerp(a: Vec2, b: Vec2, t: f32) -> Vec2 {
    a + (b - a) * t
}

impl AlbedoTable {
    /// (1 − E(μ, α), 1 − E_s(μ, α)), bilinear in (√μ, y), the twin of WGSL `albedo_complement`.
    pub fn complement(&self, mu: f32, alpha: f32) -> Vec2 {
        let (x, y) = coords(mu, alpha);
        let (i, fx) = split(x);
        let (j, fy) = split(y);
        let at = |i: usize, j: usize| Vec2::from_array(self.complement[j * SIZE + i]);
        let lo = lerp(at(i, j), at(i + 1, j), fx);
        let hi = lerp(at(i, j + 1), at(i + 1, j + 1), fx);
        lerp(lo, hi, fy)
    }

    /// (1 − Ē(α), 1 − Ē_s(α)), linear in y, the twin of WGSL `albedo_average_complement`.
    pub fn average_complement(&self, alpha: f32) -> Vec2 {
        let (_, y) = coords(0.0, alpha);
        let (j, fy) = split(y);
        let at = |j: usize| Vec2::from_array(self.average[j]);
        lerp(at(j), at(j + 1), fy)
    }

    /// The storage buffer the WGSL lookups read (binding [`BINDING`] of group 0): the
    /// complements, then the averages.
    pub fn buffer_data(&self) -> Vec<[f32; 2]> {
        self.complement
            .iter()
            .chain(&self.average)
            .copied()
            .collect()
    }

    /// Reads the numbers back from the WGSL file's two arrays.
    pub fn parse(src: &str) -> Result<AlbedoTable> {
        let section = |name: &str, len: usize| -> Result<Vec<[f32; 2]>> {
            let start = src
                .find(&format!("const {name}:"))
                .ok_or_else(|| anyhow!("no const {name}"))?;
            let body = &src[start..];
            let end = body
                .find(");")
                .ok_or_else(|| anyhow!("{name} is not closed"))?;
            let mut out = Vec::new();
            for item in body[..end].split("vec2f(").skip(1) {
                let inner = item.split(')').next().unwrap_or("");
                let mut v = inner.split(',').map(|s| s.trim().parse::<f32>());
                match (v.next(), v.next(), v.next()) {
                    (Some(Ok(a)), Some(Ok(b)), None) => out.push([a, b]),
                    _ => bail!("{name}: bad entry vec2f({inner})"),
                }
            }
            if out.len() != len {
                bail!("{name}: {} entries, not {len}", out.len());
            }
            Ok(out)
        };
        Ok(AlbedoTable {
            complement: section("ALBEDO_COMPLEMENT", SIZE * SIZE)?,
            average: section("ALBEDO_AVERAGE_COMPLEMENT", SIZE)?,
        })
    }

    /// The WGSL file: the two arrays and the lookup functions.
    pub fn wgsl(&self) -> String {
        let mut s = String::from(WGSL_HEADER);
        let _ = writeln!(
            s,
            "const ALBEDO_SQRT_ALPHA_MIN: f32 = {};\n",
            SQRT_ALPHA_MIN
        );
        let _ = writeln!(
            s,
            "// (1 − E, 1 − E_s) at node (i, j) = (√μ·31, (√α − √α_min)/(1 − √α_min)·31), entry \
             j·32 + i;\n// one line per α node j.\nconst ALBEDO_COMPLEMENT: array<vec2<f32>, {}> = \
             array<vec2<f32>, {}>(",
            SIZE * SIZE,
            SIZE * SIZE
        );
        for row in self.complement.chunks(SIZE) {
            let items: Vec<String> = row
                .iter()
                .map(|[a, b]| format!("vec2f({a:.5e},{b:.5e})"))
                .collect();
            let _ = writeln!(s, "{},", items.join(","));
        }
        s.push_str(");\n\n");
        let _ = writeln!(
            s,
            "// (1 − Ē, 1 − Ē_s) per α node: 4 ∫ C(x) x³ dx of the rows above, exactly.\n\
             const ALBEDO_AVERAGE_COMPLEMENT: array<vec2<f32>, {SIZE}> = array<vec2<f32>, {SIZE}>("
        );
        for [a, b] in &self.average {
            let _ = writeln!(s, "    vec2f({a:e},{b:e}),");
        }
        s.push_str(");\n");
        s.push_str(WGSL_FUNCTIONS);
        s
    }
}

const WGSL_HEADER: &str = "\
// ---------------------------------------------------------------------------------------------
// GENERATED by src/bsdf/albedo_table.rs (tests/bsdf.rs albedo_table_is_current; rewrite with
// PATHLAB_REGENERATE=1): do not edit. The directional albedos of the GGX specular layer, as
// complements: 1 − E(μ, α) of the white metal (F = 1) and 1 − E_s(μ, α) of the dielectric's layer
// (Schlick F0 = 0.04), on 32 × 32 nodes in (√μ, (√α − √α_min)/(1 − √α_min)), a lower envelope of
// the true complements; and their cosine-weighted averages. Bilinear lookup, twin of the Rust
// AlbedoTable::complement (same operations, f32). See that file's header for the details.
// ---------------------------------------------------------------------------------------------
#define_import_path pathlab::bsdf::albedo_table

";

const WGSL_FUNCTIONS: &str = "
// The same numbers in a storage buffer (AlbedoTable::buffer_data: the 1024 complements, then
// the 32 averages): lavapipe lowers a dynamically indexed const or private array of this size
// into code whose JIT takes minutes, so the lookups read the buffer; the arrays above are the
// numbers' one source (the Rust twin reads them from this file and uploads them).
@group(0) @binding(15) var<storage, read> albedo_table: array<vec2<f32>>;

// The table coordinates of (μ, α) in node units, clamped.
fn albedo_coords(mu: f32, alpha: f32) -> vec2<f32> {
    let x = sqrt(clamp(mu, 0.0, 1.0)) * 31.0;
    let y = clamp((sqrt(alpha) - ALBEDO_SQRT_ALPHA_MIN) / (1.0 - ALBEDO_SQRT_ALPHA_MIN), 0.0, 1.0)
        * 31.0;
    return vec2<f32>(x, y);
}

// (1 − E(μ, α), 1 − E_s(μ, α)), bilinear.
fn albedo_complement(mu: f32, alpha: f32) -> vec2<f32> {
    let c = albedo_coords(mu, alpha);
    let i = min(u32(c.x), 30u);
    let j = min(u32(c.y), 30u);
    let fx = c.x - f32(i);
    let fy = c.y - f32(j);
    let k = j * 32u + i;
    let t00 = albedo_table[k];
    let t10 = albedo_table[k + 1u];
    let t01 = albedo_table[k + 32u];
    let t11 = albedo_table[k + 33u];
    let lo = t00 + (t10 - t00) * fx;
    let hi = t01 + (t11 - t01) * fx;
    return lo + (hi - lo) * fy;
}

// (1 − Ē(α), 1 − Ē_s(α)), linear.
fn albedo_average_complement(alpha: f32) -> vec2<f32> {
    let c = albedo_coords(0.0, alpha);
    let j = min(u32(c.y), 30u);
    let fy = c.y - f32(j);
    let a = albedo_table[1024u + j];
    let b = albedo_table[1024u + j + 1u];
    return a + (b - a) * fy;
}
";

/// (E(μ, α), E_s(μ, α)) by [`hemisphere_quadrature`] with `n` nodes per side, in f64 (the
/// formulas of `metal_rough`'s specular layer; 0 at μ ≤ 0).
pub fn specular_albedos(mu: f64, alpha: f64, n: usize) -> [f64; 2] {
    if mu <= 0.0 {
        return [0.0, 0.0];
    }
    let wo = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    let a_sq = alpha * alpha;
    let root = |c: f64| (c * c * (1.0 - a_sq) + a_sq).sqrt();
    let root_v = root(mu);
    let f0 = F0_DIELECTRIC as f64;
    let mut e = [0.0; 2];
    hemisphere_quadrature(alpha, wo, n, |wi, w| {
        let nl = wi.z;
        if nl <= 0.0 {
            return;
        }
        let h = (wo + wi).normalize();
        let spec = super::ggx_d_f64(alpha, h) * 0.5 / (nl * root_v + mu * root(nl));
        let t = (1.0 - wo.dot(h).abs()).clamp(0.0, 1.0);
        let t_sq = t * t;
        let f = f0 + (1.0 - f0) * (t_sq * t_sq * t);
        let v = spec * nl * w;
        e[0] += v;
        e[1] += f * v;
    });
    e
}

/// The generated table and what generating it measured.
pub struct Generated {
    pub table: AlbedoTable,
    /// The largest amount by which the envelope lowered a node's complement.
    pub largest_lowering: f64,
}

/// Computes the table (see the module header) with `n` quadrature nodes per side, on all
/// available threads.
pub fn generate(n: usize) -> Generated {
    let fine = 2 * (SIZE - 1) + 1;
    // The true complements on the 2× grid, (1 − E, 1 − E_s), entry jj·fine + ii.
    let points: Vec<(usize, usize)> = (0..fine)
        .flat_map(|jj| (0..fine).map(move |ii| (ii, jj)))
        .collect();
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .min(points.len());
    let mut truth = vec![[0.0f64; 2]; points.len()];
    std::thread::scope(|s| {
        for (t, chunk) in truth.chunks_mut(points.len().div_ceil(threads)).enumerate() {
            let points = &points;
            let base = t * points.len().div_ceil(threads);
            s.spawn(move || {
                for (k, out) in chunk.iter_mut().enumerate() {
                    let (ii, jj) = points[base + k];
                    // At μ = 0 the limit μ → 0⁺ (E(0⁺) > 0: V_GGX → 1 / (2 α N·L)).
                    let mu = node_mu(ii as f64 / 2.0).max(MU_LIMIT);
                    let e = specular_albedos(mu, node_alpha(jj as f64 / 2.0), n);
                    *out = [1.0 - e[0], 1.0 - e[1]];
                }
            });
        }
    });
    let truth_at = |ii: usize, jj: usize| truth[jj * fine + ii];
    // The envelope: each cell's largest excess of the interpolant over the truth at its nine
    // points (corners, edge midpoints, centre), then each node lowered by the largest excess of
    // its cells, clamped at 0; repeated until no cell exceeds the truth (a node clamped at 0
    // can lower no further, so its neighbours take the rest).
    let mut nodes: Vec<[f64; 2]> = (0..SIZE * SIZE)
        .map(|k| truth_at(2 * (k % SIZE), 2 * (k / SIZE)))
        .collect();
    for _ in 0..64 {
        let mut lower = vec![[0.0f64; 2]; SIZE * SIZE];
        let mut any = false;
        for j in 0..SIZE - 1 {
            for i in 0..SIZE - 1 {
                let corner = |a: usize, b: usize| nodes[(j + b) * SIZE + i + a];
                let mut excess = [0.0f64; 2];
                for b in 0..3 {
                    for a in 0..3 {
                        let (fx, fy) = (a as f64 / 2.0, b as f64 / 2.0);
                        let t = truth_at(2 * i + a, 2 * j + b);
                        for c in 0..2 {
                            let lo = corner(0, 0)[c] + (corner(1, 0)[c] - corner(0, 0)[c]) * fx;
                            let hi = corner(0, 1)[c] + (corner(1, 1)[c] - corner(0, 1)[c]) * fx;
                            let interp = lo + (hi - lo) * fy;
                            excess[c] = excess[c].max(interp - t[c]);
                        }
                    }
                }
                any |= excess[0] > 1e-12 || excess[1] > 1e-12;
                for (a, b) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let l = &mut lower[(j + b) * SIZE + i + a];
                    for c in 0..2 {
                        l[c] = l[c].max(excess[c]);
                    }
                }
            }
        }
        if !any {
            break;
        }
        for (n, l) in nodes.iter_mut().zip(&lower) {
            for c in 0..2 {
                n[c] = (n[c] - l[c]).max(0.0);
            }
        }
    }
    let mut largest_lowering = 0.0f64;
    let mut complement = Vec::with_capacity(SIZE * SIZE);
    for j in 0..SIZE {
        for i in 0..SIZE {
            let t = truth_at(2 * i, 2 * j);
            let n = nodes[j * SIZE + i];
            let mut v = [0.0f32; 2];
            for c in 0..2 {
                largest_lowering = largest_lowering.max(t[c] - n[c]);
                // 6 significant digits, as the file writes them.
                let x = n[c].clamp(0.0, 1.0) as f32;
                v[c] = format!("{x:.5e}").parse().expect("a float");
            }
            complement.push(v);
        }
    }
    let average = averages(&complement);
    Generated {
        table: AlbedoTable {
            complement,
            average,
        },
        largest_lowering,
    }
}

/// (1 − Ē, 1 − Ē_s) per α node: 4 ∫₀¹ C(x) x³ dx of each row's piecewise-linear interpolant,
/// by 3-point Gauss–Legendre per segment (exact).
pub fn averages(complement: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let gl = [
        (-(0.6f64.sqrt()), 5.0 / 9.0),
        (0.0, 8.0 / 9.0),
        (0.6f64.sqrt(), 5.0 / 9.0),
    ];
    let h = 1.0 / (SIZE - 1) as f64;
    (0..SIZE)
        .map(|j| {
            let row = &complement[j * SIZE..(j + 1) * SIZE];
            let mut s = [0.0f64; 2];
            for i in 0..SIZE - 1 {
                for (t, w) in gl {
                    let f = 0.5 * (t + 1.0);
                    let x = (i as f64 + f) * h;
                    for c in 0..2 {
                        let v = row[i][c] as f64 + (row[i + 1][c] as f64 - row[i][c] as f64) * f;
                        s[c] += 4.0 * v * x * x * x * w * 0.5 * h;
                    }
                }
            }
            [s[0] as f32, s[1] as f32]
        })
        .collect()
}
