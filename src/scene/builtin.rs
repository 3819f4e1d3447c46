//! Built-in scenes: the Cornell box, and analytic scenes whose exact answers are known in closed
//! form, for testing integrators against.
//!
//! All follow the emission convention of the scene module: a triangle's front face is the side
//! its vertices run counter-clockwise from, and single-sided emitters emit from it only.

use super::{Camera, Material, Scene};
use crate::geometry::triangle_normal;
use glam::{DVec3, Vec2, Vec3};
use std::collections::HashMap;

// ---------------------------------------------------------------------------------------------
// The Cornell box
// ---------------------------------------------------------------------------------------------

const CORNELL_BOX_GLTF: &[u8] = include_bytes!("../../scenes/cornell-box.gltf");

/// The classic Cornell box (scenes/cornell-box.gltf, written by scenes/make_cornell_box.py),
/// embedded in the binary: 32 triangles, one scene unit per 100 mm (x 0..5.56, y 0..5.488 up,
/// z 0..5.592, open side at z = 0), a 1.30 × 1.05 light of radiance (17, 12, 4) just under the
/// ceiling facing down, and a perspective camera at (2.78, 2.73, −8) looking along +Z.
pub fn cornell_box() -> Scene {
    // The file is part of the source tree and tests/scene_load.rs loads it, so failing here
    // would be a build defect, not bad input.
    super::gltf::load_slice(CORNELL_BOX_GLTF, "cornell-box (built-in)", None)
        .expect("the embedded scenes/cornell-box.gltf must load")
}

const CORNELL_BOX_MATERIALS_GLTF: &[u8] = include_bytes!("../../scenes/cornell-box-materials.gltf");

/// The Cornell box with glTF materials (scenes/cornell-box-materials.gltf, written by the same
/// script): glossy GGX walls (roughness 0.35), a gold tall block (metallic, roughness 0.25), a
/// glossy white short block (roughness 0.1) and a floor with a checkerboard base-colour texture
/// (an embedded PNG, repeated 4 × 4). Shaded with the metallic-roughness BSDF; `pathlab bench`
/// measures it beside the Lambertian box.
pub fn cornell_box_materials() -> Scene {
    super::gltf::load_slice(
        CORNELL_BOX_MATERIALS_GLTF,
        "cornell-box-materials (built-in)",
        None,
    )
    .expect("the embedded scenes/cornell-box-materials.gltf must load")
}

// ---------------------------------------------------------------------------------------------
// The furnace sphere
// ---------------------------------------------------------------------------------------------

/// A closed sphere, uniformly emitting and reflecting, seen from its centre: the furnace test.
///
/// The sphere is a subdivided icosahedron (radius 1 at the vertices, centre at the origin,
/// `20 · 4^subdivisions` triangles; `subdivisions` is clamped to 8, 1.3 M triangles) whose faces
/// all point inward, so the one-sided emission faces the inside. Its material is diffuse
/// (Lambertian, metallic 0) with albedo `albedo` = ρ and emitted radiance `emission` = L_e on
/// every face (grey). The single camera sits at the centre looking along −Z with a 90° vertical
/// field of view.
///
/// Inside a closed enclosure whose every surface emits L_e and reflects diffusely with albedo ρ,
/// the radiance along every ray is the same, whatever the enclosure's shape (so the flat facets
/// do not matter): each bounce adds ρ times the last term. With maximum path depth d (path
/// segments, Mitsuba's convention: d = 1 sees the emitters directly and nothing else), every
/// pixel's expected value is
///
/// ```text
///     L_e (1 − ρ^d) / (1 − ρ)          (L_e · d when ρ = 1; L_e / (1 − ρ) as d → ∞)
/// ```
///
/// which [`furnace_expected`] evaluates. Any unbiased estimator must match it in every pixel.
pub fn furnace_sphere(albedo: f32, emission: f32, subdivisions: u32) -> Scene {
    let (vertices, faces) = icosphere(subdivisions.min(8));
    let mut scene = Scene {
        name: "furnace-sphere (built-in)".to_string(),
        ..Default::default()
    };
    scene.materials.push(Material {
        name: Some("furnace".to_string()),
        ..Material::emitter(Vec3::splat(albedo), Vec3::splat(emission), false)
    });
    scene.positions.reserve(faces.len());
    for [a, b, c] in faces {
        let mut p = [
            vertices[a as usize],
            vertices[b as usize],
            vertices[c as usize],
        ];
        // Face inward: the front normal must point toward the centre.
        let centroid = (p[0] + p[1] + p[2]) / 3.0;
        if triangle_normal(&p).dot(centroid) > 0.0 {
            p.swap(1, 2);
        }
        scene.push_triangle(p, 0);
    }
    let mut camera = Camera::look_at(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y, 90f32.to_radians());
    camera.name = Some("centre".to_string());
    scene.cameras.push(camera);
    scene.collect_area_lights();
    scene
}

/// The expected pixel value of [`furnace_sphere`] at maximum path depth `max_depth`
/// ([`crate::closed_form::furnace`]).
pub fn furnace_expected(albedo: f32, emission: f32, max_depth: u32) -> f32 {
    crate::closed_form::furnace(albedo as f64, emission as f64, max_depth) as f32
}

/// An icosahedron subdivided `n` times, its vertices pushed onto the unit sphere. Shared edges
/// share their midpoint vertex, so the mesh is watertight.
fn icosphere(n: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut vertices: Vec<Vec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|&v| Vec3::from_array(v).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..n {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut midpoint = |a: u32, b: u32, vertices: &mut Vec<Vec3>| -> u32 {
            let key = (a.min(b), a.max(b));
            *midpoints.entry(key).or_insert_with(|| {
                let m = (vertices[a as usize] + vertices[b as usize]).normalize();
                vertices.push(m);
                (vertices.len() - 1) as u32
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut vertices);
            let bc = midpoint(b, c, &mut vertices);
            let ca = midpoint(c, a, &mut vertices);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    (vertices, faces)
}

// ---------------------------------------------------------------------------------------------
// A plane under a rectangular light
// ---------------------------------------------------------------------------------------------

/// The layout of [`plane_under_rect_light`]: a diffuse square plane in y = 0 (+Y up, its front
/// face up) and a horizontal rectangular light above it, emitting downward only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectLightSetup {
    /// Centre of the light rectangle; `light_center.y` > 0 is its height above the plane.
    pub light_center: Vec3,
    /// Side lengths of the light along x and z.
    pub light_size: Vec2,
    /// Emitted radiance of the light (grey), from its downward face.
    pub radiance: f32,
    /// The plane spans `[-h, h]` in x and z.
    pub plane_half_size: f32,
    /// Diffuse albedo of the plane (grey).
    pub albedo: f32,
}

impl Default for RectLightSetup {
    /// A 1 × 1 light of radiance 10 at height 1 over the origin, above a 20 × 20 plane of albedo
    /// 0.5.
    fn default() -> Self {
        RectLightSetup {
            light_center: Vec3::new(0.0, 1.0, 0.0),
            light_size: Vec2::new(1.0, 1.0),
            radiance: 10.0,
            plane_half_size: 10.0,
            albedo: 0.5,
        }
    }
}

impl RectLightSetup {
    /// The light's corners, counter-clockwise seen from below (so its front face points −Y).
    pub fn light_corners(&self) -> [Vec3; 4] {
        let c = self.light_center;
        let (hx, hz) = (0.5 * self.light_size.x, 0.5 * self.light_size.y);
        [
            Vec3::new(c.x - hx, c.y, c.z - hz),
            Vec3::new(c.x + hx, c.y, c.z - hz),
            Vec3::new(c.x + hx, c.y, c.z + hz),
            Vec3::new(c.x - hx, c.y, c.z + hz),
        ]
    }
}

/// A large diffuse plane under a one-sided rectangular area light, with a camera looking
/// straight down at the plane from half the light's height, below the light's centre.
///
/// The light's material is black (it reflects nothing) and the plane is flat, so no light
/// travels by any path but light → plane → camera: at every maximum path depth ≥ 2 the exact
/// radiance leaving a plane point x toward the camera is `albedo · E(x) / π`, with the irradiance
/// E(x) from [`rect_light_irradiance`]. At depth 1 the plane is black (the camera cannot see the
/// light, which is above and behind it).
///
/// Triangles 0–1 are the plane (material 0), triangles 2–3 the light (material 1).
pub fn plane_under_rect_light(setup: &RectLightSetup) -> Scene {
    let mut scene = Scene {
        name: "plane-under-rect-light (built-in)".to_string(),
        ..Default::default()
    };
    scene.materials.push(Material {
        name: Some("plane".to_string()),
        ..Material::diffuse(Vec3::splat(setup.albedo))
    });
    scene.materials.push(Material {
        name: Some("light".to_string()),
        ..Material::emitter(Vec3::ZERO, Vec3::splat(setup.radiance), false)
    });
    let h = setup.plane_half_size;
    // Counter-clockwise seen from above: the plane's front face is +Y.
    scene.push_quad(
        Vec3::new(-h, 0.0, -h),
        Vec3::new(-h, 0.0, h),
        Vec3::new(h, 0.0, h),
        Vec3::new(h, 0.0, -h),
        0,
    );
    let [a, b, c, d] = setup.light_corners();
    scene.push_quad(a, b, c, d, 1);
    let eye = Vec3::new(
        setup.light_center.x,
        0.5 * setup.light_center.y,
        setup.light_center.z,
    );
    let target = Vec3::new(eye.x, 0.0, eye.z);
    let mut camera = Camera::look_at(eye, target, Vec3::NEG_Z, 90f32.to_radians());
    camera.name = Some("down".to_string());
    scene.cameras.push(camera);
    scene.collect_area_lights();
    scene
}

/// Closed-form irradiance at `point` (on the plane, normal +Y) from the light of `setup`,
/// unoccluded. See [`polygon_irradiance`].
pub fn rect_light_irradiance(setup: &RectLightSetup, point: Vec3) -> f32 {
    polygon_irradiance(point, Vec3::Y, &setup.light_corners(), setup.radiance)
}

/// [`crate::closed_form::polygon_irradiance`] in f32 coordinates.
pub fn polygon_irradiance(x: Vec3, n: Vec3, verts: &[Vec3], radiance: f32) -> f32 {
    let verts: Vec<DVec3> = verts.iter().map(|v| v.as_dvec3()).collect();
    crate::closed_form::polygon_irradiance(x.as_dvec3(), n.as_dvec3(), &verts, radiance as f64)
        as f32
}

// ---------------------------------------------------------------------------------------------
// A soft shadow: an occluder between a rectangular light and a floor
// ---------------------------------------------------------------------------------------------

/// The soft-shadow scene's light: a 1 × 1 square of radiance 10 at height 2, centred over the
/// origin, emitting downward (triangles 4–5, one parallelogram: see `Scene::rect_light`).
pub const SOFT_SHADOW_LIGHT_HEIGHT: f32 = 2.0;
/// Half the side of the soft-shadow scene's square occluder, floating at height 1.
pub const SOFT_SHADOW_OCCLUDER_HALF: f32 = 0.4;

/// The lecture's area-light shadow figures (slide 13): a diffuse floor (y = 0, 8 × 8, albedo
/// 0.6), a one-sided square light (1 × 1, radiance 10, at height 2, facing down) and, halfway
/// between them, a square occluder (0.8 × 0.8 at height 1, albedo 0.5). With the light's half
/// side b = 0.5 and the occluder's a = 0.4 at half the light's height, a floor point (x, z) is in
/// full shadow where |x|, |z| ≤ 2a − b = 0.3 and in the penumbra out to 2a + b = 1.3, so the
/// penumbra is wide and shows every estimator's noise. The camera looks down at the shadow from
/// the front, below the light and with the light out of the frame: a light seen directly would
/// add the same large camera-jitter noise at its edges to every estimator (radiance 10 against
/// about 0.5 for the lit floor) and swamp the comparison of how each samples the light.
///
/// Triangles 0–1 are the floor, 2–3 the occluder, 4–5 the light.
pub fn soft_shadow() -> Scene {
    let mut scene = Scene {
        name: "soft-shadow (built-in)".to_string(),
        ..Default::default()
    };
    scene.materials.push(Material {
        name: Some("floor".to_string()),
        ..Material::diffuse(Vec3::splat(0.6))
    });
    scene.materials.push(Material {
        name: Some("occluder".to_string()),
        ..Material::diffuse(Vec3::splat(0.5))
    });
    scene.materials.push(Material {
        name: Some("light".to_string()),
        ..Material::emitter(Vec3::ZERO, Vec3::splat(10.0), false)
    });
    // Counter-clockwise seen from above: front faces +Y.
    let quad_up = |scene: &mut Scene, h: f32, y: f32, m: u32| {
        scene.push_quad(
            Vec3::new(-h, y, -h),
            Vec3::new(-h, y, h),
            Vec3::new(h, y, h),
            Vec3::new(h, y, -h),
            m,
        );
    };
    quad_up(&mut scene, 4.0, 0.0, 0);
    quad_up(&mut scene, SOFT_SHADOW_OCCLUDER_HALF, 1.0, 1);
    // Counter-clockwise seen from below: the light's front face is −Y.
    let (h, y) = (0.5, SOFT_SHADOW_LIGHT_HEIGHT);
    scene.push_quad(
        Vec3::new(-h, y, -h),
        Vec3::new(h, y, -h),
        Vec3::new(h, y, h),
        Vec3::new(-h, y, h),
        2,
    );
    let mut camera = Camera::look_at(
        Vec3::new(0.0, 1.5, -3.0),
        Vec3::new(0.0, 0.0, 0.3),
        Vec3::Y,
        50f32.to_radians(),
    );
    camera.name = Some("front".to_string());
    scene.cameras.push(camera);
    scene.collect_area_lights();
    scene
}
