//! Sample placement. Each sampler here has its WGSL twin under `shaders/sampler/` that computes
//! the same bits; the tests compare the two on a grid of (pixel, sample index, dimension).
//!
//! The kernel is composed with exactly one sampler's WGSL (see `render::kernel`); every sampler
//! file provides the same interface: `sampler_start(pixel, index, seed, total)`,
//! `sampler_next_1d(&s)` and `sampler_next_2d(&s)`.
//!
//! # Dimensions
//! Each `next_1d` or `next_2d` call is one "dimension" `dim` = 0, 1, 2, … of the sample (a 2D
//! call is one dimension pair). Every value is a pure function of
//! (sampler, pixel, index, dim, seed, total) and of whether the call is 1D or 2D, so
//! [`sample_1d`] and [`sample_2d`] give random access and [`SamplerState`] replays a kernel's
//! sequence of calls exactly. All values are multiples of 2^-24 in `[0, 1)`.

pub mod fixed;
pub mod grid;
pub mod independent;
pub mod lhs;
pub mod sobol;
pub mod strata;
pub mod stratified;

/// Which sample placement a render uses (`--sampler`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum SamplerKind {
    /// A counter-based hash: independent uniform numbers.
    #[default]
    Independent,
    /// Jittered strata per pixel for every dimension pair, shuffled across pairs.
    Stratified,
    /// N-rooks (Latin hypercube): every dimension stratified alone.
    Lhs,
    /// Owen-scrambled Sobol (0,2)-sequence, shuffled across pairs (Burley 2020).
    Sobol,
    /// One random sequence shared by all pixels.
    Fixed,
    /// The centres of the stratified sampler's strata, shared by all pixels and dimensions: a
    /// deterministic quadrature rule (biased, no variance).
    Grid,
}

impl SamplerKind {
    pub const ALL: &'static [SamplerKind] = &[
        SamplerKind::Independent,
        SamplerKind::Stratified,
        SamplerKind::Lhs,
        SamplerKind::Sobol,
        SamplerKind::Fixed,
        SamplerKind::Grid,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Independent => "independent",
            SamplerKind::Stratified => "stratified",
            SamplerKind::Lhs => "lhs",
            SamplerKind::Sobol => "sobol",
            SamplerKind::Fixed => "fixed",
            SamplerKind::Grid => "grid",
        }
    }

    /// The WGSL fragment that implements this sampler, after what all samplers share
    /// (`shaders/sampler/hash.wgsl`: the hash, the float conversion, the stratum bounds).
    pub fn wgsl(self) -> &'static str {
        macro_rules! fragment {
            ($f:literal) => {
                concat!(
                    include_str!("../../shaders/sampler/hash.wgsl"),
                    "\n",
                    include_str!(concat!("../../shaders/sampler/", $f))
                )
            };
        }
        match self {
            SamplerKind::Independent => fragment!("independent.wgsl"),
            SamplerKind::Stratified => fragment!("stratified.wgsl"),
            SamplerKind::Lhs => fragment!("lhs.wgsl"),
            SamplerKind::Sobol => fragment!("sobol.wgsl"),
            SamplerKind::Fixed => fragment!("fixed.wgsl"),
            SamplerKind::Grid => fragment!("grid.wgsl"),
        }
    }

    /// Whether its samples are independent, so that the per-sample variance predicts the error
    /// of the mean (stratified and quasi-random samplers need independent replicas instead).
    ///
    /// `fixed` answers false although its samples are independent within a pixel: every pixel
    /// uses the same samples, so pixel errors are perfectly correlated and any estimate that
    /// pools pixels (an image mean and its standard error, an RMSE confidence interval) would be
    /// wrong if it assumed otherwise. Only independent replicas (different seeds) measure it.
    pub fn independent_samples(self) -> bool {
        matches!(self, SamplerKind::Independent)
    }

    /// Whether the sampler ignores the seed where it is active (`grid`): replicas with different
    /// seeds would be identical, so it cannot be measured by replica spread.
    pub fn deterministic(self) -> bool {
        matches!(self, SamplerKind::Grid)
    }

    /// Whether sample placement needs the planned samples per pixel (`total_spp`): stratified,
    /// grid and Latin-hypercube layouts are built for exactly that many samples. With `total_spp = 0`
    /// (a time-limited render) they fall back to independent samples, so a render that wants
    /// them must fix `--spp`.
    pub fn needs_total(self) -> bool {
        matches!(
            self,
            SamplerKind::Stratified | SamplerKind::Lhs | SamplerKind::Grid
        )
    }
}

impl std::str::FromStr for SamplerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        SamplerKind::ALL
            .iter()
            .copied()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = SamplerKind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown sampler {s:?}; choose one of: {}", names.join(", "))
            })
    }
}

/// The 2D point of call `dim` of sample `index` in `pixel` (the twin of the `dim`-th call of
/// `sampler_next_2d` after `sampler_start(pixel, index, seed, total)`).
pub fn sample_2d(
    kind: SamplerKind,
    pixel: u32,
    index: u32,
    dim: u32,
    seed: u32,
    total: u32,
) -> [f32; 2] {
    match kind {
        SamplerKind::Independent => independent::sample_2d(pixel, index, dim, seed),
        SamplerKind::Stratified => stratified::sample_2d(pixel, index, dim, seed, total),
        SamplerKind::Lhs => lhs::sample_2d(pixel, index, dim, seed, total),
        SamplerKind::Sobol => sobol::sample_2d(pixel, index, dim, seed),
        SamplerKind::Fixed => fixed::sample_2d(index, dim, seed),
        SamplerKind::Grid => grid::sample_2d(pixel, index, dim, seed, total),
    }
}

/// The 1D value of call `dim` of sample `index` in `pixel` (the twin of `sampler_next_1d`).
pub fn sample_1d(
    kind: SamplerKind,
    pixel: u32,
    index: u32,
    dim: u32,
    seed: u32,
    total: u32,
) -> f32 {
    match kind {
        SamplerKind::Independent => independent::sample_1d(pixel, index, dim, seed),
        SamplerKind::Stratified => stratified::sample_1d(pixel, index, dim, seed, total),
        SamplerKind::Lhs => lhs::sample_1d(pixel, index, dim, seed, total),
        SamplerKind::Sobol => sobol::sample_1d(pixel, index, dim, seed),
        SamplerKind::Fixed => fixed::sample_1d(index, dim, seed),
        SamplerKind::Grid => grid::sample_1d(pixel, index, dim, seed, total),
    }
}

/// The host twin of a kernel's `Sampler`: `start`, then `next_1d`/`next_2d` in the kernel's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerState {
    pub kind: SamplerKind,
    pub pixel: u32,
    pub index: u32,
    pub seed: u32,
    pub total: u32,
    /// The number of the next call.
    pub dim: u32,
}

impl SamplerState {
    /// `sampler_start(pixel, index, seed, total)`.
    pub fn start(kind: SamplerKind, pixel: u32, index: u32, seed: u32, total: u32) -> Self {
        SamplerState {
            kind,
            pixel,
            index,
            seed,
            total,
            dim: 0,
        }
    }

    /// `sampler_next_2d`.
    pub fn next_2d(&mut self) -> [f32; 2] {
        let v = sample_2d(
            self.kind, self.pixel, self.index, self.dim, self.seed, self.total,
        );
        self.dim += 1;
        v
    }

    /// `sampler_next_1d`.
    pub fn next_1d(&mut self) -> f32 {
        let v = sample_1d(
            self.kind, self.pixel, self.index, self.dim, self.seed, self.total,
        );
        self.dim += 1;
        v
    }
}
