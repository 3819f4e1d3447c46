//! The estimator laboratory's choice of integrator and sampling strategy.
//!
//! An integrator is two files at mirrored paths, `src/integrator/NAME.rs` (its descriptor
//! `INTEGRATOR`) and `shaders/integrator/NAME.wgsl` (the module implementing the interface
//! `pathlab::integrator`: `estimate(px, &sampler, &rays)`), plus one line in the registry below.
//! `path` is the full path tracer (next-event estimation and BSDF sampling combined by the power
//! heuristic). `direct` estimates direct lighting only: emission seen directly plus one bounce of
//! light arriving straight from the emitters. `irradiance` writes the irradiance
//! E(x) = ∫ L cos θ dω at the first hit instead of reflected radiance. The last two take a
//! [`Strategy`] for the integral over incident directions (`strategy/`, the same two-files-and-a-
//! line pattern).

pub mod direct;
pub mod irradiance;
pub mod path;
pub mod strategy;

pub use strategy::{Strategy, StrategyInfo};

/// What an integrator is: its descriptor, defined in its own file (`INTEGRATOR`).
pub struct IntegratorInfo {
    pub name: &'static str,
    pub help: &'static str,
    /// Its WGSL module under `shaders/`: implements the interface `pathlab::integrator`.
    pub wgsl: &'static str,
    /// `Some(why)`: it has one fixed strategy (the default, mis-power) and refuses the others
    /// with this reason; `None`: it takes any strategy that serves it.
    pub fixed_strategy: Option<&'static str>,
    /// Whether it estimates light arriving straight from emissive triangles (it samples the
    /// light table, so the scene needs area lights).
    pub needs_area_lights: bool,
    /// Whether it adds every kind of light: the environment (`--env`) and punctual lights too
    /// (shaders/light/), not only the area lights.
    pub all_lights: bool,
    /// Whether it shades with the BSDF the kernel binds (`pathlab::bsdf`), so any BSDF; the
    /// others assume Lambertian surfaces.
    pub any_bsdf: bool,
    /// Whether its module also offers a path one segment at a time (`PathState`, `path_begin`,
    /// `path_step`), through which the entry point's REFILL layout starts a lane's next
    /// sample as soon as its path ends (render/entry.wgsl, render::kernel::refill_fits).
    pub segments: bool,
}

crate::registry! {
    /// Which quantity the kernel estimates per pixel (`--integrator`): the integrator registry.
    pub enum Integrator: IntegratorInfo, "integrator" {
        #[default]
        Path => path::INTEGRATOR,
        Direct => direct::INTEGRATOR,
        Irradiance => irradiance::INTEGRATOR,
    }
}

/// Refuses combinations that make no sense, with a message saying what would (from the
/// integrator's and the strategy's descriptors).
pub fn validate(integrator: Integrator, strategy: Strategy) -> Result<(), String> {
    if let Some(why) = integrator.info().fixed_strategy {
        if strategy != Strategy::default() {
            let others: Vec<&str> = Integrator::ALL
                .iter()
                .filter(|i| i.info().fixed_strategy.is_none())
                .map(|i| i.name())
                .collect();
            return Err(format!(
                "integrator '{integrator}' {why}; strategy '{strategy}' needs --integrator {} \
                 (or leave the strategy at {})",
                others.join(" or "),
                Strategy::default()
            ));
        }
        return Ok(());
    }
    if let Some((only, why)) = strategy.info().only_for {
        if only != integrator {
            return Err(format!(
                "strategy '{strategy}' {why}: use it with --integrator {only}"
            ));
        }
    }
    Ok(())
}

/// An integrator with its strategy; the default is today's path tracer.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Estimator {
    pub integrator: Integrator,
    pub strategy: Strategy,
}

impl Estimator {
    /// A checked combination (see [`validate`]).
    pub fn new(integrator: Integrator, strategy: Strategy) -> Result<Self, String> {
        validate(integrator, strategy)?;
        Ok(Estimator {
            integrator,
            strategy,
        })
    }

    /// A short name for messages, e.g. `direct/light-area`.
    pub fn name(&self) -> String {
        format!("{}/{}", self.integrator, self.strategy)
    }

    /// Every valid combination.
    pub fn all() -> Vec<Estimator> {
        Integrator::ALL
            .iter()
            .flat_map(|&i| Strategy::ALL.iter().map(move |&s| (i, s)))
            .filter_map(|(i, s)| Estimator::new(i, s).ok())
            .collect()
    }

    /// The name [`FromStr`] reads back: `path` for the path tracer (it has one strategy),
    /// `integrator/strategy` otherwise.
    pub fn label(&self) -> String {
        match self.integrator {
            Integrator::Path => self.integrator.name().to_string(),
            _ => self.name(),
        }
    }
}

/// `path`, `direct/light-area`, `irradiance/cv`, …; a bare integrator takes the default
/// strategy (mis-power).
impl std::str::FromStr for Estimator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (i, st) = match s.split_once('/') {
            Some((i, st)) => (i.parse()?, st.parse()?),
            None => (s.parse()?, Strategy::default()),
        };
        Estimator::new(i, st)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_are_refused() {
        for &i in Integrator::ALL {
            assert_eq!(i.name().parse::<Integrator>().unwrap(), i);
        }
        for &s in Strategy::ALL {
            assert_eq!(s.name().parse::<Strategy>().unwrap(), s);
        }
        let e = "light".parse::<Strategy>().unwrap_err();
        assert!(e.contains("light-area"), "{e}");
        assert!("bidir".parse::<Integrator>().is_err());
    }

    #[test]
    fn estimator_labels_round_trip() {
        for e in Estimator::all() {
            assert_eq!(e.label().parse::<Estimator>(), Ok(e), "{}", e.label());
        }
        assert_eq!(
            "direct".parse::<Estimator>().map(|e| e.strategy),
            Ok(Strategy::default())
        );
        assert!("path/uniform".parse::<Estimator>().is_err());
        assert!("direct/nonsense".parse::<Estimator>().is_err());
        assert!("bdpt".parse::<Estimator>().is_err());
    }

    #[test]
    fn nonsense_combinations_are_refused() {
        assert!(validate(Integrator::Path, Strategy::MisPower).is_ok());
        assert!(validate(Integrator::Path, Strategy::Uniform)
            .unwrap_err()
            .contains("direct or irradiance"));
        assert!(validate(Integrator::Direct, Strategy::Cv)
            .unwrap_err()
            .contains("irradiance"));
        assert!(validate(Integrator::Irradiance, Strategy::Cv).is_ok());
        // path: 1; direct: every strategy but cv; irradiance: all ten.
        assert_eq!(Estimator::all().len(), 1 + 9 + 10);
        assert!(Strategy::LightCentre.biased() && !Strategy::LightRect.biased());
        assert_eq!(Estimator::default().name(), "path/mis-power");
    }
}
