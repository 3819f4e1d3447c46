//! The estimator laboratory's choice of integrator and sampling strategy.
//!
//! `path` is the full path tracer (shaders/render/path.wgsl, next-event estimation and BSDF
//! sampling combined by the power heuristic). `direct` estimates direct lighting only: emission
//! seen directly plus one bounce of light arriving straight from the emitters. `irradiance`
//! writes the irradiance E(x) = ∫ L cos θ dω at the first hit instead of reflected radiance.
//! The last two take a [`Strategy`] for the integral over incident directions; their kernels
//! are in `shaders/integrators/`.

use std::fmt;
use std::str::FromStr;

/// Which quantity the kernel estimates per pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Integrator {
    /// The unidirectional path tracer (today's kernel).
    #[default]
    Path,
    /// Emission seen directly plus direct lighting at the first hit.
    Direct,
    /// Irradiance at the first hit.
    Irradiance,
}

impl Integrator {
    pub const ALL: &'static [Integrator] =
        &[Integrator::Path, Integrator::Direct, Integrator::Irradiance];

    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Path => "path",
            Integrator::Direct => "direct",
            Integrator::Irradiance => "irradiance",
        }
    }
}

impl FromStr for Integrator {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Integrator::ALL
            .iter()
            .copied()
            .find(|i| i.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown integrator '{s}': expected one of {}",
                    names(Integrator::ALL.iter().map(|i| i.name()))
                )
            })
    }
}

impl fmt::Display for Integrator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How the integral over incident directions is sampled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Strategy {
    /// Uniform directions on the hemisphere, pdf 1 / 2π.
    Uniform,
    /// Cosine-weighted directions, pdf cos θ / π.
    Cosine,
    /// Directions from the BSDF's own sampling routine (cosine for Lambertian surfaces).
    Bsdf,
    /// A light triangle chosen by power, then a point uniform by its area.
    LightArea,
    /// A light triangle chosen by power, then a direction uniform by its solid angle (Arvo).
    LightSolidAngle,
    /// Light-area and BSDF sampling combined by the balance heuristic.
    MisBalance,
    /// Light-area and BSDF sampling combined by the power heuristic (β = 2).
    #[default]
    MisPower,
    /// Control variate: the closed-form unoccluded irradiance of every light triangle (Lambert's
    /// formula) plus a light-area estimate of the visible minus the unoccluded part.
    Cv,
    /// A point uniform by area on the scene's one rectangular light (a parallelogram of two
    /// emissive triangles), from a single 2D sample: stratifying that sample stratifies the
    /// rectangle itself (light-area picks a triangle first, so its strata are not the
    /// rectangle's).
    LightRect,
    /// Biased: one shadow ray to the centre of the scene's rectangular light, as if all its
    /// power came from that point (L_e A cos θ_x cos θ_y / d²). Deterministic; exact only as the
    /// light shrinks.
    LightCentre,
}

impl Strategy {
    pub const ALL: &'static [Strategy] = &[
        Strategy::Uniform,
        Strategy::Cosine,
        Strategy::Bsdf,
        Strategy::LightArea,
        Strategy::LightSolidAngle,
        Strategy::MisBalance,
        Strategy::MisPower,
        Strategy::Cv,
        Strategy::LightRect,
        Strategy::LightCentre,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            Strategy::Uniform => "uniform",
            Strategy::Cosine => "cosine",
            Strategy::Bsdf => "bsdf",
            Strategy::LightArea => "light-area",
            Strategy::LightSolidAngle => "light-solid-angle",
            Strategy::MisBalance => "mis-balance",
            Strategy::MisPower => "mis-power",
            Strategy::Cv => "cv",
            Strategy::LightRect => "light-rect",
            Strategy::LightCentre => "light-centre",
        }
    }

    /// Whether the strategy samples the scene's one rectangular light (see
    /// [`crate::scene::RectLight`]) rather than the light table.
    pub fn needs_rect_light(&self) -> bool {
        matches!(self, Strategy::LightRect | Strategy::LightCentre)
    }

    /// Whether the strategy's expectation differs from the integral it estimates.
    pub fn biased(&self) -> bool {
        matches!(self, Strategy::LightCentre)
    }

    /// The value of the kernels' `STRATEGY` constant (shaders/integrators/incident.wgsl).
    pub fn wgsl_id(&self) -> u32 {
        Strategy::ALL.iter().position(|s| s == self).unwrap_or(0) as u32
    }

    /// Whether the strategy samples the light table (and so needs emissive triangles).
    pub fn samples_lights(&self) -> bool {
        !matches!(self, Strategy::Uniform | Strategy::Cosine | Strategy::Bsdf)
    }
}

impl FromStr for Strategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Strategy::ALL
            .iter()
            .copied()
            .find(|x| x.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown strategy '{s}': expected one of {}",
                    names(Strategy::ALL.iter().map(|x| x.name()))
                )
            })
    }
}

impl fmt::Display for Strategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

fn names<'a>(it: impl Iterator<Item = &'a str>) -> String {
    it.collect::<Vec<_>>().join(", ")
}

/// Most light triangles the control-variate strategy sums Lambert's formula over per sample.
pub const CV_MAX_LIGHTS: usize = 64;

/// Refuses combinations that make no sense, with a message saying what would.
pub fn validate(integrator: Integrator, strategy: Strategy) -> Result<(), String> {
    match (integrator, strategy) {
        (Integrator::Path, Strategy::MisPower) => Ok(()),
        (Integrator::Path, s) => Err(format!(
            "integrator 'path' always combines light and BSDF sampling with the power heuristic; \
             strategy '{s}' needs --integrator direct or irradiance (or leave the strategy at \
             mis-power)"
        )),
        (Integrator::Direct, Strategy::Cv) => Err(
            "strategy 'cv' (control variate by Lambert's formula) estimates irradiance: use it \
             with --integrator irradiance"
                .to_string(),
        ),
        _ => Ok(()),
    }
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
impl FromStr for Estimator {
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
