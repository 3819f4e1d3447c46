//! Sample placement. Each sampler here has its WGSL twin under `shaders/sampler/` that computes
//! the same bits; the tests compare the two on a grid of (pixel, sample index, dimension).
//!
//! A sampler is two files at mirrored paths, `src/sampler/NAME.rs` (its descriptor `SAMPLER` and
//! its Rust twin) and `shaders/sampler/NAME.wgsl` (the module that implements the interface
//! `pathlab::sampler`: `sampler_start(pixel, index, seed, total)`, `sampler_next_1d(&s)`,
//! `sampler_next_2d(&s)`), plus one line in the registry below. The kernel binds exactly one
//! sampler's module (see `render::kernel`).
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

use crate::integrator::Integrator;

/// What a sampler is: its descriptor, defined in the sampler's own file (`SAMPLER`), beside the
/// functions that twin its WGSL module.
pub struct SamplerInfo {
    /// Its name on the command line and in files.
    pub name: &'static str,
    /// One line for `--help`.
    pub help: &'static str,
    /// Its WGSL module, under `shaders/`: implements the interface `pathlab::sampler`.
    pub wgsl: &'static str,
    /// The Rust twin: the 1D value and the 2D point of call `dim` of sample `index` in `pixel`
    /// (arguments: pixel, index, dim, seed, total).
    pub sample_1d: fn(u32, u32, u32, u32, u32) -> f32,
    pub sample_2d: fn(u32, u32, u32, u32, u32) -> [f32; 2],
    /// Whether its samples are independent, so that the per-sample variance predicts the error
    /// of the mean (stratified and quasi-random samplers need independent replicas instead).
    pub independent_samples: bool,
    /// Whether it ignores the seed where it is active: replicas with different seeds would be
    /// identical, so it cannot be measured by replica spread.
    pub deterministic: bool,
    /// Whether it places a planned number of samples (`total_spp`): with `total_spp = 0` (a
    /// time-limited render) it falls back to independent samples, so a render must fix `--spp`.
    pub needs_total: bool,
    /// Integrators it cannot serve, each with the reason given when it is asked to.
    pub refuses: &'static [(Integrator, &'static str)],
}

crate::registry! {
    /// Which sample placement a render uses (`--sampler`): the sampler registry, one line per
    /// sampler.
    pub enum SamplerKind: SamplerInfo, "sampler" {
        #[default]
        Independent => independent::SAMPLER,
        Stratified => stratified::SAMPLER,
        Lhs => lhs::SAMPLER,
        Sobol => sobol::SAMPLER,
        Fixed => fixed::SAMPLER,
        Grid => grid::SAMPLER,
    }
}

impl SamplerKind {
    /// The path of its WGSL module under `shaders/`.
    pub fn wgsl(self) -> &'static str {
        self.info().wgsl
    }

    /// See [`SamplerInfo::independent_samples`].
    pub fn independent_samples(self) -> bool {
        self.info().independent_samples
    }

    /// See [`SamplerInfo::deterministic`].
    pub fn deterministic(self) -> bool {
        self.info().deterministic
    }

    /// See [`SamplerInfo::needs_total`].
    pub fn needs_total(self) -> bool {
        self.info().needs_total
    }

    /// Refuses an integrator this sampler cannot serve, saying why.
    pub fn check_integrator(self, integrator: Integrator) -> Result<(), String> {
        match self.info().refuses.iter().find(|(i, _)| *i == integrator) {
            Some((_, why)) => Err(format!(
                "--sampler {} cannot serve --integrator {integrator}: {why}",
                self.name()
            )),
            None => Ok(()),
        }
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
    (kind.info().sample_2d)(pixel, index, dim, seed, total)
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
    (kind.info().sample_1d)(pixel, index, dim, seed, total)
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
