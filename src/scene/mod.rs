//! The scene model: plain data that the BVH builder and the GPU upload read.
//!
//! Everything here is in world space and free of glTF types: the loader (`gltf.rs`) flattens the
//! node hierarchy into triangle arrays, and the built-in scenes (`builtin.rs`) write the same
//! arrays directly. Triangles are stored as flat parallel arrays indexed by triangle number.
//!
//! ## Emission convention
//! A triangle's front face is the side its geometric normal `(p1 − p0) × (p2 − p0)` points to,
//! i.e. the side from which its vertices appear counter-clockwise. The loader keeps this true
//! under mirroring transforms (it swaps two vertices when the world matrix has a negative
//! determinant). An emissive triangle emits from its front face only, unless its material is
//! double-sided, in which case it emits from both faces. Every surface occludes and reflects from
//! both sides regardless.

pub mod builtin;
pub mod error;
pub mod features;
pub mod gltf;
pub mod info;
pub mod rect_light;

pub use error::LoadError;
pub use features::SceneFeatures;
pub use rect_light::RectLight;

use crate::geometry::{triangle_area, triangle_normal, Aabb};
use glam::{DVec3, Vec2, Vec3, Vec4};

// ---------------------------------------------------------------------------------------------
// Materials
// ---------------------------------------------------------------------------------------------

/// `KHR_texture_transform` on a texture reference: the texture coordinates a material reads are
/// `offset + R(rotation) · (scale ⊙ uv)` with `R = [[cos r, sin r], [−sin r, cos r]]` (rows):
/// the extension's `T · R · S`, with the rotation in the sense its example fixes (offset (0, 1),
/// rotation π/2, scale 0.5 shows "the lower left quadrant of the source image, rotated
/// clockwise 90°"; `tests/texture.rs` checks that example), as three.js and the Khronos sample
/// viewer apply it. The identity when the file has no extension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureTransform {
    pub offset: Vec2,
    /// Radians, counter-clockwise rotation of the UVs.
    pub rotation: f32,
    pub scale: Vec2,
    /// The extension's `texCoord` override, as written in the file (already applied to
    /// [`TextureRef::texcoord`]).
    pub texcoord: Option<u32>,
}

impl Default for TextureTransform {
    fn default() -> Self {
        TextureTransform {
            offset: Vec2::ZERO,
            rotation: 0.0,
            scale: Vec2::ONE,
            texcoord: None,
        }
    }
}

impl TextureTransform {
    /// The 2×3 affine matrix as its three columns: `uv' = cols[0] · u + cols[1] · v + cols[2]`.
    pub fn columns(&self) -> [Vec2; 3] {
        let (s, c) = self.rotation.sin_cos();
        [
            Vec2::new(c * self.scale.x, -s * self.scale.x),
            Vec2::new(s * self.scale.y, c * self.scale.y),
            self.offset,
        ]
    }

    pub fn is_identity(&self) -> bool {
        self.offset == Vec2::ZERO && self.rotation == 0.0 && self.scale == Vec2::ONE
    }
}

/// A reference from a material to one of the scene's textures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`Scene::textures`].
    pub texture: u32,
    /// Which TEXCOORD_n set the texture reads: 0 ([`Scene::texcoords`]) or 1
    /// ([`Scene::texcoords1`]); `KHR_texture_transform`'s override is already applied.
    pub texcoord: u32,
    pub transform: TextureTransform,
}

impl TextureRef {
    /// A reference to `texture` through TEXCOORD_0 without a transform.
    pub fn new(texture: u32) -> Self {
        TextureRef {
            texture,
            texcoord: 0,
            transform: TextureTransform::default(),
        }
    }
}

/// glTF sampler wrap modes (per axis).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

/// glTF sampler filters. Minification has no mip maps in pathlab (see `src/texture/mod.rs`), so
/// only [`Sampler::mag_filter`] decides between nearest and bilinear.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

/// A texture's sampler; glTF's defaults (no sampler) are repeat and linear.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sampler {
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
    pub mag_filter: Filter,
    /// As in the file (`None`: unspecified). Informational: without mip maps and ray
    /// differentials the magnification filter is used everywhere.
    pub min_filter: Option<Filter>,
}

/// Where an image's encoded bytes are. Decoding (`src/texture/decode.rs`) happens only for the
/// images materials use.
#[derive(Clone, Debug, PartialEq)]
pub enum ImageSource {
    /// Encoded bytes held in memory: a GLB/bufferView image or a decoded `data:` URI.
    Embedded(std::sync::Arc<[u8]>),
    /// A file, by its percent-decoded path: joined to the scene file's folder when the loader
    /// knew it (`gltf::load`, or `load_slice` with a base directory), else as written (relative
    /// paths then resolve against `GpuTextures::new`'s `base_dir`).
    File(std::path::PathBuf),
    /// An image no material uses: the loader did not read it.
    NotLoaded,
}

/// One glTF image.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub name: Option<String>,
    /// The `mimeType` given in the file, if any (the decoder guesses from the bytes anyway).
    pub mime_type: Option<String>,
    pub source: ImageSource,
}

/// Where a texture's image comes from, and how it is sampled.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub name: Option<String>,
    /// A URI (relative to the scene file) or `None` when the image lives in a buffer view or a
    /// `data:` URI.
    pub uri: Option<String>,
    /// Index into [`Scene::images`].
    pub image: u32,
    pub sampler: Sampler,
}

/// glTF `alphaMode`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AlphaMode {
    #[default]
    Opaque,
    Mask,
    Blend,
}

/// glTF's pbrMetallicRoughness material plus emission, in linear RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: Option<String>,
    pub base_color: Vec4,
    pub metallic: f32,
    pub roughness: f32,
    /// sRGB colour (and linear alpha), multiplies `base_color`.
    pub base_color_texture: Option<TextureRef>,
    /// Linear; B = metallic, G = roughness, multiplying the factors.
    pub metallic_roughness_texture: Option<TextureRef>,
    /// Linear tangent-space normal map, with `normalTexture.scale` in [`Material::normal_scale`].
    pub normal_texture: Option<TextureRef>,
    pub normal_scale: f32,
    /// sRGB; multiplies `emission`.
    pub emissive_texture: Option<TextureRef>,
    /// Emitted radiance: emissiveFactor × KHR_materials_emissive_strength.
    pub emission: Vec3,
    pub double_sided: bool,
    pub alpha_mode: AlphaMode,
    /// `alphaCutoff` (glTF default 0.5); used with [`AlphaMode::Mask`] only.
    pub alpha_cutoff: f32,
}

impl Default for Material {
    /// The glTF default material: white, fully metallic, fully rough. Renderers that only know
    /// diffuse surfaces treat it as a white Lambertian.
    fn default() -> Self {
        Material {
            name: None,
            base_color: Vec4::ONE,
            metallic: 1.0,
            roughness: 1.0,
            base_color_texture: None,
            metallic_roughness_texture: None,
            normal_texture: None,
            normal_scale: 1.0,
            emissive_texture: None,
            emission: Vec3::ZERO,
            double_sided: false,
            alpha_mode: AlphaMode::Opaque,
            alpha_cutoff: 0.5,
        }
    }
}

impl Material {
    /// A diffuse (non-metallic) material of the given albedo.
    pub fn diffuse(albedo: Vec3) -> Self {
        Material {
            base_color: albedo.extend(1.0),
            metallic: 0.0,
            roughness: 1.0,
            ..Default::default()
        }
    }

    /// A diffuse emitter.
    pub fn emitter(albedo: Vec3, emission: Vec3, double_sided: bool) -> Self {
        Material {
            emission,
            double_sided,
            ..Self::diffuse(albedo)
        }
    }

    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }

    /// The material's texture references as slots: base colour, metallic-roughness, normal,
    /// emissive (the order of `texture::SLOT_*`).
    pub fn texture_refs(&self) -> [Option<TextureRef>; 4] {
        [
            self.base_color_texture,
            self.metallic_roughness_texture,
            self.normal_texture,
            self.emissive_texture,
        ]
    }
}

// ---------------------------------------------------------------------------------------------
// Cameras
// ---------------------------------------------------------------------------------------------

/// A pinhole camera. glTF cameras look down their local −Z with +Y up; the loader turns the
/// node's world transform into this orthonormal frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub name: Option<String>,
    pub position: Vec3,
    /// Unit view direction.
    pub forward: Vec3,
    /// Unit up vector, orthogonal to `forward`.
    pub up: Vec3,
    /// Vertical field of view in radians.
    pub yfov: f32,
    /// Width / height, when the file gives one; otherwise the image's aspect is used.
    pub aspect_ratio: Option<f32>,
    pub znear: f32,
}

impl Camera {
    /// Unit right vector (forward × up).
    pub fn right(&self) -> Vec3 {
        self.forward.cross(self.up).normalize()
    }

    /// A camera looking from `position` at `target`, with `up` as a hint.
    pub fn look_at(position: Vec3, target: Vec3, up_hint: Vec3, yfov: f32) -> Self {
        let forward = (target - position).normalize();
        let mut right = forward.cross(up_hint);
        if right.length_squared() < 1e-12 {
            right = forward.any_orthonormal_vector();
        }
        let up = right.normalize().cross(forward);
        Camera {
            name: None,
            position,
            forward,
            up,
            yfov,
            aspect_ratio: None,
            znear: 1e-3,
        }
    }

    /// The default camera when a scene has none: looks along −Z at the centre of `bounds` from
    /// far enough that the whole box fits in a 45° vertical field of view.
    pub fn framing(bounds: &Aabb) -> Self {
        let yfov = 45f32.to_radians();
        let center = bounds.center();
        let radius = (0.5 * bounds.extent().length()).max(1e-6);
        let distance = radius / (0.5 * yfov).sin();
        let mut cam = Camera::look_at(center + Vec3::Z * distance, center, Vec3::Y, yfov);
        cam.znear = (distance - radius).max(distance * 1e-4);
        cam
    }
}

// ---------------------------------------------------------------------------------------------
// Lights
// ---------------------------------------------------------------------------------------------

/// KHR_lights_punctual kinds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PunctualKind {
    Point,
    Directional,
    Spot {
        inner_cone_angle: f32,
        outer_cone_angle: f32,
    },
}

/// A KHR_lights_punctual light, placed in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct PunctualLight {
    pub name: Option<String>,
    pub kind: PunctualKind,
    /// Linear RGB colour times intensity (candela for point/spot, lux for directional).
    pub intensity: Vec3,
    pub position: Vec3,
    /// Unit direction the light points to (spot and directional); the node's −Z.
    pub direction: Vec3,
    pub range: Option<f32>,
}

/// One emissive triangle, ready for light sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaLight {
    /// Index of the triangle in the scene's arrays.
    pub triangle: u32,
    pub area: f32,
    /// Emitted radiance (RGB).
    pub emission: Vec3,
    pub two_sided: bool,
    /// Emitted power, π · area · radiance per side, using the luminance of `emission`.
    pub power: f32,
}

// ---------------------------------------------------------------------------------------------
// The scene
// ---------------------------------------------------------------------------------------------

/// A loaded scene. Triangle `i` is `positions[i]`, `normals[i]`, `texcoords[i]`,
/// `material_ids[i]` (and `texcoords1[i]`, `colors[i]`, `tangents[i]` when those are not
/// empty).
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// Where the scene came from (file path or built-in name), for messages and metadata.
    pub name: String,
    pub positions: Vec<[Vec3; 3]>,
    /// Unit shading normals at the vertices (flat ones where the file gave none).
    pub normals: Vec<[Vec3; 3]>,
    /// TEXCOORD_0 at the vertices, zero where absent.
    pub texcoords: Vec<[Vec2; 3]>,
    /// TEXCOORD_1 at the vertices: empty when no primitive has one, else one entry per
    /// triangle (zero where a primitive has none).
    pub texcoords1: Vec<[Vec2; 3]>,
    /// COLOR_0 (linear RGBA, multiplies the base colour): empty when no primitive has one, else
    /// one entry per triangle (white where a primitive has none).
    pub colors: Vec<[Vec4; 3]>,
    /// World-space tangents (xyz unit, w = ±1 handedness: bitangent = w · (n × t)), from TANGENT
    /// or generated (MikkTSpace) for normal-mapped primitives without one: empty when no
    /// triangle has one, else one entry per triangle (zero where a primitive has none).
    pub tangents: Vec<[Vec4; 3]>,
    pub material_ids: Vec<u32>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    /// The glTF images the textures read.
    pub images: Vec<Image>,
    pub cameras: Vec<Camera>,
    pub punctual_lights: Vec<PunctualLight>,
    pub area_lights: Vec<AreaLight>,
    /// Non-fatal problems met while loading (skipped primitives, empty meshes, …).
    pub warnings: Vec<String>,
    /// World-space position (f64) of the point every f32 position, camera and light here is
    /// relative to: world = `origin` + stored. The glTF loader composes node transforms in f64
    /// and picks the centre of the mesh nodes' translations rounded to a multiple of 512, so a
    /// scene far from the world origin keeps its f32 precision (one within 256 units keeps its
    /// world coordinates); built-in scenes use zero.
    pub origin: DVec3,
    /// The light from outside the scene (`--env`; a file never sets it): `None` is black.
    pub environment: Option<crate::light::Environment>,
    /// The BSDF every surface is shaded with. glTF files get the metallic-roughness BSDF their
    /// materials describe (`MetalRough`), unless the file's `asset.extras.pathlab.bsdf` says
    /// `"lambert"` (pathlab's own laboratory scenes) or `--bsdf` overrides it; built-in scenes
    /// made in code are Lambertian (the default).
    pub bsdf: crate::bsdf::BsdfKind,
}

/// Luminance of linear Rec.709 RGB.
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

impl Scene {
    pub fn triangle_count(&self) -> usize {
        self.positions.len()
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for tri in &self.positions {
            for &p in tri {
                b.grow(p);
            }
        }
        b
    }

    /// Appends a triangle with flat normals and zero texcoords.
    pub fn push_triangle(&mut self, p: [Vec3; 3], material: u32) {
        let n = triangle_normal(&p).normalize_or_zero();
        self.positions.push(p);
        self.normals.push([n; 3]);
        self.texcoords.push([Vec2::ZERO; 3]);
        self.material_ids.push(material);
        if !self.texcoords1.is_empty() {
            self.texcoords1.push([Vec2::ZERO; 3]);
        }
        if !self.colors.is_empty() {
            self.colors.push([Vec4::ONE; 3]);
        }
        if !self.tangents.is_empty() {
            self.tangents.push([Vec4::ZERO; 3]);
        }
    }

    /// Appends a planar quad `a, b, c, d` (counter-clockwise seen from its front) as two
    /// triangles.
    pub fn push_quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3, material: u32) {
        self.push_triangle([a, b, c], material);
        self.push_triangle([a, c, d], material);
    }

    /// Rebuilds [`Scene::area_lights`] from the emissive materials. Degenerate (zero-area)
    /// emissive triangles are left out: they can never be hit nor sampled.
    pub fn collect_area_lights(&mut self) {
        self.area_lights.clear();
        for (i, (p, &m)) in self.positions.iter().zip(&self.material_ids).enumerate() {
            let mat = &self.materials[m as usize];
            if !mat.is_emissive() {
                continue;
            }
            let area = triangle_area(p);
            if !(area > 0.0 && area.is_finite()) {
                let w = format!(
                    "triangle {i} is emissive but has zero area; it is not a light (skipped)"
                );
                if !self.warnings.contains(&w) {
                    log::warn!("{}: {w}", self.name);
                    self.warnings.push(w);
                }
                continue;
            }
            let sides = if mat.double_sided { 2.0 } else { 1.0 };
            self.area_lights.push(AreaLight {
                triangle: i as u32,
                area,
                emission: mat.emission,
                two_sided: mat.double_sided,
                power: sides * std::f32::consts::PI * area * luminance(mat.emission),
            });
        }
    }

    pub fn total_light_power(&self) -> f32 {
        // A fold from +0: `Sum` of an empty f32 iterator is −0, which `info` printed as -0.0000.
        self.area_lights.iter().fold(0.0, |a, l| a + l.power)
    }

    /// The camera to render with: `index` when given (an error if out of range), else the
    /// file's first camera, else one that frames the scene's bounds.
    pub fn camera(&self, index: Option<usize>) -> Result<Camera, LoadError> {
        match index {
            Some(i) => self
                .cameras
                .get(i)
                .cloned()
                .ok_or_else(|| LoadError::NoSuchCamera {
                    scene: self.name.clone(),
                    index: i,
                    count: self.cameras.len(),
                }),
            None => Ok(self
                .cameras
                .first()
                .cloned()
                .unwrap_or_else(|| Camera::framing(&self.bounds()))),
        }
    }
}
