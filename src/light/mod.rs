//! Lights that are not triangles of the scene. The emissive triangles (area lights) are part of
//! the scene model (`scene::AreaLight`) and sampled by `shaders/render/lights.wgsl`; the
//! environment (`environment.rs`, WGSL twin `shaders/light/environment.wgsl`) surrounds the
//! scene and is chosen on the command line (`--env`, `--env-color`); the punctual lights
//! (`punctual.rs`, `shaders/light/punctual.wgsl`) come from the file's `KHR_lights_punctual`.
//!
//! Next-event estimation shares its samples among the kinds of light a scene has by their power
//! ([`light_choice`]): one uniform picks the environment map, the punctual lights or the area
//! lights, then the kind's own table picks within it.

pub mod environment;
pub mod punctual;

pub use environment::{EnvMap, EnvSource, Environment};

/// The least share of light samples a kind of light present in the scene gets, however weak:
/// a light that the power estimate undervalues (a bright map texel behind a small opening, say)
/// still gets samples.
pub const MIN_SHARE: f64 = 0.05;

/// Probabilities that a light sample goes to the environment map and to the punctual lights;
/// the area lights take the rest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightChoice {
    pub env: f32,
    pub punctual: f32,
}

impl LightChoice {
    pub fn area(&self) -> f32 {
        1.0 - self.env - self.punctual
    }
}

/// Shares by power among the kinds present (`None`: absent), each at least [`MIN_SHARE`] when
/// more than one kind is present; equal shares when every present kind has zero power.
pub fn light_choice(area: Option<f64>, env: Option<f64>, punctual: Option<f64>) -> LightChoice {
    let kinds = [area, env, punctual];
    let present = kinds.iter().filter(|k| k.is_some()).count();
    if present == 0 {
        return LightChoice::default();
    }
    let total: f64 = kinds.iter().flatten().map(|p| p.max(0.0)).sum();
    let mut shares: Vec<f64> = kinds
        .iter()
        .map(|k| match k {
            None => 0.0,
            Some(_) if total <= 0.0 => 1.0 / present as f64,
            Some(p) => (p.max(0.0) / total).max(MIN_SHARE),
        })
        .collect();
    let sum: f64 = shares.iter().sum();
    shares.iter_mut().for_each(|s| *s /= sum);
    LightChoice {
        env: shares[1] as f32,
        punctual: if area.is_none() {
            // Nothing after them: what is left is theirs, exactly.
            (1.0 - shares[1] as f32).max(0.0) * (punctual.is_some() as u32 as f32)
        } else {
            shares[2] as f32
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_follow_power_with_a_floor() {
        let c = light_choice(Some(1.0), Some(3.0), None);
        assert!((c.env - 0.75).abs() < 1e-6 && c.punctual == 0.0);
        assert!((c.area() - 0.25).abs() < 1e-6);
        let c = light_choice(Some(1000.0), Some(1.0), Some(1.0));
        assert!(c.env >= 0.045 && c.punctual >= 0.045, "{c:?}");
        let c = light_choice(None, None, Some(5.0));
        assert_eq!((c.env, c.punctual, c.area()), (0.0, 1.0, 0.0));
        let c = light_choice(None, Some(1.0), Some(1.0));
        assert_eq!(c.area(), 0.0);
        assert_eq!(light_choice(Some(2.0), None, None).area(), 1.0);
        assert_eq!(light_choice(None, None, None), LightChoice::default());
    }
}
