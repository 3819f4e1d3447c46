//! What a scene contains that kernels may need code for. The render kernel is assembled from
//! this set (see `render::kernel`), so a scene without, say, area lights compiles no light
//! sampling; `pathlab info` prints it.

use super::Scene;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneFeatures {
    /// Emissive triangles: next-event estimation and the light table.
    pub area_lights: bool,
    /// KHR_lights_punctual lights.
    pub punctual_lights: bool,
    /// Materials that reference a texture (base colour, metallic-roughness, normal, emissive).
    pub textures: bool,
    /// Materials that are not plain diffuse (metallic > 0) in a scene shaded as Lambertian
    /// (`Scene::bsdf`), which loses their metal.
    pub non_diffuse: bool,
    /// Two-sided emitters.
    pub two_sided_emitters: bool,
    /// MASK or BLEND materials (the ray casters then test alpha).
    pub alpha: bool,
}

impl SceneFeatures {
    pub fn of(scene: &Scene) -> Self {
        let used = |pred: &dyn Fn(&super::Material) -> bool| {
            scene
                .material_ids
                .iter()
                .any(|&m| scene.materials.get(m as usize).is_some_and(pred))
        };
        SceneFeatures {
            area_lights: !scene.area_lights.is_empty(),
            punctual_lights: !scene.punctual_lights.is_empty(),
            textures: used(&|m| m.texture_refs().iter().any(Option::is_some)),
            non_diffuse: scene.bsdf == crate::bsdf::BsdfKind::Lambert
                && used(&|m| m.metallic > 0.0),
            two_sided_emitters: scene.area_lights.iter().any(|l| l.two_sided),
            alpha: used(&|m| m.alpha_mode != super::AlphaMode::Opaque),
        }
    }

    /// The features present, by name (`none` when the scene has none of them).
    pub fn names(&self) -> Vec<&'static str> {
        let all = [
            (self.area_lights, "area_lights"),
            (self.punctual_lights, "punctual_lights"),
            (self.textures, "textures"),
            (self.non_diffuse, "non_diffuse"),
            (self.two_sided_emitters, "two_sided_emitters"),
            (self.alpha, "alpha"),
        ];
        all.iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect()
    }

    /// What the scene has that the kernels do not render yet, for a warning.
    pub fn unsupported(&self) -> Vec<&'static str> {
        let all = [(
            self.non_diffuse,
            "metallic materials are shaded as Lambertian (the Lambert BSDF)",
        )];
        all.iter().filter(|(on, _)| *on).map(|(_, n)| *n).collect()
    }
}
