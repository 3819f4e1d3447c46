//! glTF 2.0 loading: `.gltf` files (external or base64-embedded buffers) and `.glb` containers,
//! flattened into the world-space triangle arrays of [`Scene`].
//!
//! The `gltf` crate deserialises and validates the JSON (references between elements, enum
//! values, required fields). Everything that touches binary data is done here instead: the GLB
//! container is split by hand, buffers are resolved and decoded here, and every accessor and
//! buffer view range is checked against its buffer before a single byte is read. That keeps
//! malformed files from reaching the crate's own readers, which index without checking, and it
//! lets each error name the element at fault (`accessors[3]`, `bufferViews[1]`, `nodes[7]`).
//! A `catch_unwind` around the whole load is only a last guard.
//!
//! ## What is loaded
//! * The node hierarchy of the default scene (else scene 0, else every parentless node), with
//!   matrix and TRS transforms. Positions go through the world matrix, normals through its
//!   inverse transpose, and triangles whose world matrix mirrors (negative determinant) get two
//!   vertices swapped so that the counter-clockwise front face stays the front.
//! * Every TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN primitive, indexed (u8/u16/u32) or not.
//!   POINTS and LINES primitives are skipped with a warning. Missing normals become flat ones;
//!   TEXCOORD_0 is kept (zero where absent). TEXCOORD_1, COLOR_0 (VEC3/VEC4; float or
//!   normalized u8/u16) and TANGENT (VEC4 float, w = handedness) go to per-corner arrays of the
//!   scene that stay empty when no primitive has them (defaults elsewhere: zero UVs, white,
//!   zero tangents). Tangents go through the world matrix as directions, and a mirroring matrix
//!   flips their handedness. A primitive whose material has a normal texture and that has no
//!   TANGENT gets MikkTSpace tangents (`crate::texture::tangents`, in local space from the UV set
//!   the normal texture reads).
//! * pbrMetallicRoughness factors, emission (`emissiveFactor ×
//!   KHR_materials_emissive_strength`), `doubleSided`, `alphaMode` and `alphaCutoff`; the
//!   baseColor, metallicRoughness, normal (with its `scale`) and emissive texture references,
//!   each with its TEXCOORD set (0 or 1; more is an error) and `KHR_texture_transform` (typed by
//!   the gltf crate on textureInfo; read from the extension JSON on normalTextureInfo), which may
//!   override the set. Occlusion textures are ignored, with one warning per scene: occlusion maps
//!   are for rasterizers. Textures keep their sampler (wrap modes, filters) and image; the
//!   images a material uses are resolved to their encoded bytes (bufferView or `data:` URI) or
//!   file path, and decoded later, by `crate::texture`, only when a renderer needs them.
//! * Perspective cameras and KHR_lights_punctual lights, placed by their nodes.
//!
//! ## Cameras and their indices
//! [`Scene::cameras`] lists the perspective cameras in node traversal order (depth first, roots
//! in scene order, children in file order), one entry per camera node; for the usual file with
//! one node per camera this is the order of the file's `cameras` array. Orthographic cameras
//! cannot be rendered by a pinhole camera: they are left out, and a warning in
//! [`Scene::warnings`] names the skipped `cameras[i]` and says which index the perspective
//! cameras after it moved to. So `Scene::camera(Some(i))` always means "the i-th perspective
//! camera", and asking past the end gives [`LoadError::NoSuchCamera`].
//!
//! ## Limits
//! The loader refuses scenes of more than [`MAX_TRIANGLES`] triangles (counted from the
//! accessors before anything is allocated), and accessors without a buffer view (all zeros,
//! optionally sparse) of more than [`MAX_UNBACKED_ELEMENTS`] elements, alone or all together
//! (each instance of a mesh counting again). Accessors backed by data are bounded by the data
//! itself.
//!
//! The node hierarchy must be a forest, as the glTF specification requires: a node with two
//! parents, a node listed twice as a scene root, or a cycle is an error naming the node. (This
//! also rules out exponential instancing through shared subtrees.)

use super::{
    AlphaMode, Camera, Filter, Image, ImageSource, LoadError, Material, PunctualKind,
    PunctualLight, Sampler, Scene, Texture, TextureRef, TextureTransform, Wrap,
};
use crate::geometry::triangle_normal;
use glam::{DMat4, DVec3, Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use gltf::json;
use gltf::json::accessor::{ComponentType, Type as AccessorType};
use gltf::json::mesh::{Mode, Semantic};
use gltf::json::validation::Checked;
use std::borrow::Cow;
use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};

/// The most triangles a loaded scene may have (after instancing): 2^25 ≈ 33.5 M, about 3.4 GB
/// of host arrays.
pub const MAX_TRIANGLES: usize = 1 << 25;

/// The most elements that accessors without a buffer view (zeros, optionally sparse) may supply
/// to a scene: per accessor, and in all, counting each instance of their mesh. Nothing in the
/// file bounds their size, so the limit is what keeps a few hundred bytes from declaring
/// gigabytes of geometry. Exporters do not write such accessors for geometry; 2^20 elements
/// is about 350 k triangles.
pub const MAX_UNBACKED_ELEMENTS: u64 = 1 << 20;

// ---------------------------------------------------------------------------------------------
// Entry points
// ---------------------------------------------------------------------------------------------

/// Loads a `.gltf` or `.glb` file. External buffer URIs resolve relative to the file's folder.
/// [`Scene::name`] is the path as given.
pub fn load(path: &Path) -> Result<Scene, LoadError> {
    let bytes = std::fs::read(path).map_err(|error| LoadError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    let base = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    load_slice(&bytes, &path.display().to_string(), Some(base))
}

/// Loads glTF or GLB bytes already in memory. `name` becomes [`Scene::name`] and is the file name
/// used in error messages. External buffer URIs resolve relative to `base_dir`; with `None`, a
/// file that refers to external buffers is an error.
pub fn load_slice(bytes: &[u8], name: &str, base_dir: Option<&Path>) -> Result<Scene, LoadError> {
    let file = PathBuf::from(name);
    // Last guard only: every range is validated before it is read, so nothing below is
    // expected to panic. If something does, the caller still gets an error naming the file.
    match std::panic::catch_unwind(AssertUnwindSafe(|| load_impl(bytes, &file, base_dir))) {
        Ok(result) => result,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(LoadError::Format {
                path: file,
                message: format!("internal error while reading the file ({what})"),
            })
        }
    }
}

fn load_impl(bytes: &[u8], file: &Path, base_dir: Option<&Path>) -> Result<Scene, LoadError> {
    let ctx = Ctx { file };
    let container = split_container(&ctx, bytes)?;
    let root = parse_json(&ctx, container.json)?;
    validate(&ctx, &root)?;
    let buffers = load_buffers(&ctx, &root, container.bin, base_dir)?;
    let mut loader = Loader {
        ctx,
        root: &root,
        buffers: &buffers,
        scene: Scene {
            name: file.display().to_string(),
            ..Default::default()
        },
        default_material: None,
        base_dir,
    };
    loader.materials()?;
    let instances = loader.traverse()?;
    loader.meshes(&instances)?;
    let mut scene = loader.scene;
    if scene.positions.is_empty() {
        return Err(LoadError::NoTriangles {
            path: file.to_path_buf(),
        });
    }
    scene.collect_area_lights();
    scene.bsdf = asset_bsdf(&Ctx { file }, &root)?;
    Ok(scene)
}

/// The BSDF the file asks for: `asset.extras.pathlab.bsdf` names one (pathlab's laboratory
/// scenes say `"lambert"`), else the metallic-roughness BSDF of glTF's materials.
fn asset_bsdf(ctx: &Ctx, root: &json::Root) -> Result<crate::bsdf::BsdfKind, LoadError> {
    let Some(raw) = root.asset.extras.as_ref() else {
        return Ok(crate::bsdf::BsdfKind::MetalRough);
    };
    let value: serde_json::Value = serde_json::from_str(raw.get())
        .map_err(|e| ctx.err("asset.extras".to_string(), format!("is not JSON: {e}")))?;
    match value.get("pathlab").and_then(|p| p.get("bsdf")) {
        None => Ok(crate::bsdf::BsdfKind::MetalRough),
        Some(serde_json::Value::String(name)) => name.parse().map_err(|_| {
            ctx.err(
                "asset.extras.pathlab.bsdf".to_string(),
                format!(
                    "names the BSDF '{name}'; pathlab has {}",
                    crate::bsdf::BsdfKind::names()
                ),
            )
        }),
        Some(other) => Err(ctx.err(
            "asset.extras.pathlab.bsdf".to_string(),
            format!("must be a BSDF's name, not {other}"),
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// Error context
// ---------------------------------------------------------------------------------------------

struct Ctx<'a> {
    file: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, element: impl Into<String>, message: impl Into<String>) -> LoadError {
        LoadError::element(self.file, element, message)
    }

    fn format(&self, message: impl Into<String>) -> LoadError {
        LoadError::Format {
            path: self.file.to_path_buf(),
            message: message.into(),
        }
    }
}

fn warn(scene: &mut Scene, message: String) {
    log::warn!("{}: {}", scene.name, message);
    scene.warnings.push(message);
}

// ---------------------------------------------------------------------------------------------
// The GLB container
// ---------------------------------------------------------------------------------------------

struct Container<'a> {
    json: &'a [u8],
    bin: Option<&'a [u8]>,
}

fn read_u32(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
}

/// Splits a GLB file into its JSON and BIN chunks; anything else is taken to be JSON text.
fn split_container<'a>(ctx: &Ctx, bytes: &'a [u8]) -> Result<Container<'a>, LoadError> {
    if !bytes.starts_with(b"glTF") {
        return Ok(Container {
            json: bytes,
            bin: None,
        });
    }
    if bytes.len() < 12 {
        return Err(ctx.err(
            "GLB header",
            format!(
                "the file is {} bytes, shorter than the 12-byte header (truncated?)",
                bytes.len()
            ),
        ));
    }
    let version = read_u32(bytes, 4);
    if version != 2 {
        return Err(ctx.err(
            "GLB header",
            format!("container version {version}; only version 2 is supported"),
        ));
    }
    let length = read_u32(bytes, 8) as usize;
    if length > bytes.len() {
        return Err(ctx.err(
            "GLB header",
            format!(
                "declares {length} bytes but the file has only {} (truncated?)",
                bytes.len()
            ),
        ));
    }
    if length < 12 {
        return Err(ctx.err(
            "GLB header",
            format!("declares a total length of {length} bytes, less than the header itself"),
        ));
    }
    let data = &bytes[..length];
    let mut offset = 12;
    let mut json = None;
    let mut bin = None;
    let mut chunk = 0;
    while offset < data.len() {
        let remaining = data.len() - offset;
        if remaining < 8 {
            return Err(ctx.err(
                format!("GLB chunk {chunk}"),
                format!("only {remaining} bytes left for an 8-byte chunk header (truncated?)"),
            ));
        }
        let chunk_len = read_u32(data, offset) as usize;
        let kind = &data[offset + 4..offset + 8];
        let start = offset + 8;
        let label = match kind {
            b"JSON" => format!("GLB chunk {chunk} (JSON)"),
            b"BIN\0" => format!("GLB chunk {chunk} (BIN)"),
            _ => format!("GLB chunk {chunk}"),
        };
        if chunk_len > data.len() - start {
            return Err(ctx.err(
                label,
                format!(
                    "declares {chunk_len} bytes but only {} remain in the file (truncated?)",
                    data.len() - start
                ),
            ));
        }
        let body = &data[start..start + chunk_len];
        match (chunk, kind) {
            (0, b"JSON") => json = Some(body),
            (0, _) => {
                return Err(ctx.err(label, "the first chunk must be the JSON chunk"));
            }
            (1, b"BIN\0") => bin = Some(body),
            // Chunks of unknown type are to be ignored (glTF 2.0 §4.4.3.3).
            _ => {}
        }
        // Chunks are 4-byte aligned; a missing final pad is tolerated.
        offset = (start + chunk_len + 3) & !3;
        chunk += 1;
    }
    let json = json.ok_or_else(|| ctx.err("GLB chunk 0 (JSON)", "the container has no chunks"))?;
    Ok(Container { json, bin })
}

// ---------------------------------------------------------------------------------------------
// JSON and validation
// ---------------------------------------------------------------------------------------------

fn parse_json(ctx: &Ctx, text: &[u8]) -> Result<json::Root, LoadError> {
    // A UTF-8 byte order mark is not allowed by the specification but harmless; skip it.
    let text = text.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(text);
    let first = text.iter().find(|b| !b.is_ascii_whitespace()).copied();
    if first != Some(b'{') {
        return Err(ctx.format(
            "neither a GLB container (no 'glTF' magic) nor a JSON document (does not start with '{')",
        ));
    }
    let root: json::Root = json::deserialize::from_slice(text)
        .map_err(|e| ctx.format(format!("the JSON does not describe a glTF asset: {e}")))?;
    let version = &root.asset.version;
    if !version.starts_with("2.") {
        return Err(ctx.err(
            "asset.version",
            format!("\"{version}\"; only glTF 2.x is supported"),
        ));
    }
    Ok(root)
}

fn describe(error: json::validation::Error) -> &'static str {
    use json::validation::Error as E;
    match error {
        E::IndexOutOfBounds => "refers to an element that does not exist",
        E::Invalid => "has an invalid value",
        E::Missing => "is required but missing",
        E::Oversize => "is too large",
        E::Unsupported => "is not supported by this loader",
    }
}

fn validate(ctx: &Ctx, root: &json::Root) -> Result<(), LoadError> {
    use json::validation::Validate;
    // The crate's primitive check indexes `accessors` with the POSITION reference unchecked, so
    // every attribute and index reference is checked here first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let refs = prim
                .attributes
                .iter()
                .map(|(semantic, index)| (semantic_name(semantic), index.value()))
                .chain(
                    prim.indices
                        .iter()
                        .map(|i| ("indices".to_string(), i.value())),
                );
            for (what, index) in refs {
                if index >= root.accessors.len() {
                    return Err(ctx.err(
                        format!("meshes[{m}].primitives[{p}]"),
                        format!(
                            "{what} refers to accessors[{index}], but the file has {} accessors",
                            root.accessors.len()
                        ),
                    ));
                }
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(root, json::Path::new, &mut |path, error| {
        errors.push((path().to_string(), error))
    });
    if let Some((element, error)) = errors.first() {
        let mut message = describe(*error).to_string();
        if errors.len() > 1 {
            let others: Vec<String> = errors[1..]
                .iter()
                .take(4)
                .map(|(path, e)| format!("{path} {}", describe(*e)))
                .collect();
            message += &format!(
                " (and {} more problem(s): {}{})",
                errors.len() - 1,
                others.join("; "),
                if errors.len() > 5 { "; …" } else { "" }
            );
        }
        return Err(ctx.err(element.clone(), message));
    }
    Ok(())
}

fn semantic_name(semantic: &Checked<Semantic>) -> String {
    match semantic {
        Checked::Valid(s) => match s {
            Semantic::Positions => "POSITION".into(),
            Semantic::Normals => "NORMAL".into(),
            Semantic::Tangents => "TANGENT".into(),
            Semantic::Colors(n) => format!("COLOR_{n}"),
            Semantic::TexCoords(n) => format!("TEXCOORD_{n}"),
            Semantic::Joints(n) => format!("JOINTS_{n}"),
            Semantic::Weights(n) => format!("WEIGHTS_{n}"),
            Semantic::Extras(name) => format!("_{name}"),
        },
        Checked::Invalid => "an attribute".into(),
    }
}

// ---------------------------------------------------------------------------------------------
// Buffers
// ---------------------------------------------------------------------------------------------

fn load_buffers<'a>(
    ctx: &Ctx,
    root: &json::Root,
    bin: Option<&'a [u8]>,
    base_dir: Option<&Path>,
) -> Result<Vec<Cow<'a, [u8]>>, LoadError> {
    let mut out = Vec::with_capacity(root.buffers.len());
    for (i, buffer) in root.buffers.iter().enumerate() {
        let element = format!("buffers[{i}]");
        let data: Cow<[u8]> = match &buffer.uri {
            None => match bin {
                Some(bin) if i == 0 => Cow::Borrowed(bin),
                _ => {
                    return Err(ctx.err(
                        element,
                        if i == 0 {
                            "has no uri and the file has no GLB BIN chunk"
                        } else {
                            "has no uri; only buffers[0] may refer to the GLB BIN chunk"
                        },
                    ))
                }
            },
            Some(uri) => Cow::Owned(read_uri(ctx, &element, uri, base_dir)?),
        };
        let declared = buffer.byte_length.0;
        if (data.len() as u64) < declared {
            return Err(ctx.err(
                element,
                format!(
                    "holds {} bytes but its byteLength is {declared}",
                    data.len()
                ),
            ));
        }
        out.push(data);
    }
    Ok(out)
}

fn read_uri(
    ctx: &Ctx,
    element: &str,
    uri: &str,
    base_dir: Option<&Path>,
) -> Result<Vec<u8>, LoadError> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let comma = rest
            .find(',')
            .ok_or_else(|| ctx.err(element, "malformed data: URI (no ',')"))?;
        let (header, payload) = (&rest[..comma], &rest[comma + 1..]);
        return if header.ends_with(";base64") {
            base64_decode(payload)
                .map_err(|e| ctx.err(element, format!("bad base64 in its data: URI: {e}")))
        } else {
            percent_decode(payload).map_err(|e| ctx.err(element, format!("bad data: URI: {e}")))
        };
    }
    let path = if let Some(rest) = uri.strip_prefix("file://") {
        PathBuf::from(percent_decode_str(ctx, element, rest)?)
    } else if let Some(rest) = uri.strip_prefix("file:") {
        PathBuf::from(percent_decode_str(ctx, element, rest)?)
    } else if has_scheme(uri) {
        return Err(ctx.err(
            element,
            format!("URI '{uri}' uses a scheme this loader cannot read"),
        ));
    } else {
        let relative = percent_decode_str(ctx, element, uri)?;
        match base_dir {
            Some(base) => base.join(relative),
            None => {
                return Err(ctx.err(
                    element,
                    format!(
                        "refers to the external file '{uri}', but the scene was loaded from memory \
                         without a base directory"
                    ),
                ))
            }
        }
    };
    std::fs::read(&path).map_err(|e| {
        ctx.err(
            element,
            format!("cannot read '{uri}' (looked for {}): {e}", path.display()),
        )
    })
}

/// RFC 3986: a scheme is letters, digits, '+', '-', '.' before the first ':' and starts with a
/// letter. (Windows drive letters would look like one-letter schemes; they are not valid URIs.)
fn has_scheme(uri: &str) -> bool {
    match uri.find(':') {
        Some(colon) => {
            let scheme = &uri[..colon];
            scheme.len() > 1
                && scheme.starts_with(|c: char| c.is_ascii_alphabetic())
                && scheme
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
        }
        None => false,
    }
}

fn percent_decode_str(ctx: &Ctx, element: &str, s: &str) -> Result<String, LoadError> {
    let bytes = percent_decode(s).map_err(|e| ctx.err(element, format!("bad URI '{s}': {e}")))?;
    String::from_utf8(bytes)
        .map_err(|_| ctx.err(element, format!("URI '{s}' does not decode to UTF-8")))
}

fn percent_decode(s: &str) -> Result<Vec<u8>, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("invalid percent escape at byte {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Ok(out)
}

/// Standard (and URL-safe) base64 with optional padding; whitespace is skipped.
fn base64_decode(s: &str) -> Result<Vec<u8>, String> {
    fn value(c: u8) -> Option<u32> {
        match c {
            b'A'..=b'Z' => Some((c - b'A') as u32),
            b'a'..=b'z' => Some((c - b'a') as u32 + 26),
            b'0'..=b'9' => Some((c - b'0') as u32 + 52),
            b'+' | b'-' => Some(62),
            b'/' | b'_' => Some(63),
            _ => None,
        }
    }
    let mut out = Vec::with_capacity(s.len() / 4 * 3 + 3);
    let mut acc = 0u32;
    let mut bits = 0;
    let mut padding = 0;
    for (i, &c) in s.as_bytes().iter().enumerate() {
        if c.is_ascii_whitespace() {
            continue;
        }
        if c == b'=' {
            padding += 1;
            continue;
        }
        if padding > 0 {
            return Err(format!("data after '=' padding at character {i}"));
        }
        let v = value(c).ok_or_else(|| format!("invalid character {:?} at {i}", c as char))?;
        acc = (acc << 6) | v;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    if bits >= 6 {
        return Err("truncated data (a lone trailing character)".into());
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Accessors
// ---------------------------------------------------------------------------------------------

/// A validated accessor: `bytes` covers exactly its elements, so reads cannot run out of range.
struct Accessor<'a> {
    index: usize,
    bytes: &'a [u8],
    stride: usize,
    count: usize,
    component: ComponentType,
    normalized: bool,
    dims: usize,
    sparse: Option<SparseData<'a>>,
}

struct SparseData<'a> {
    count: usize,
    indices: &'a [u8],
    index_component: ComponentType,
    values: &'a [u8],
}

fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

fn type_dims(t: AccessorType) -> usize {
    match t {
        AccessorType::Scalar => 1,
        AccessorType::Vec2 => 2,
        AccessorType::Vec3 => 3,
        AccessorType::Vec4 => 4,
        AccessorType::Mat2 => 4,
        AccessorType::Mat3 => 9,
        AccessorType::Mat4 => 16,
    }
}

fn type_name(t: AccessorType) -> &'static str {
    match t {
        AccessorType::Scalar => "SCALAR",
        AccessorType::Vec2 => "VEC2",
        AccessorType::Vec3 => "VEC3",
        AccessorType::Vec4 => "VEC4",
        AccessorType::Mat2 => "MAT2",
        AccessorType::Mat3 => "MAT3",
        AccessorType::Mat4 => "MAT4",
    }
}

/// Reads one component as f32, normalising integers when asked (glTF 2.0 §3.11).
#[inline]
fn read_component(b: &[u8], c: ComponentType, normalized: bool) -> f32 {
    match c {
        ComponentType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        ComponentType::U8 => {
            let v = b[0] as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I8 => {
            let v = b[0] as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U32 => {
            let v = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32;
            if normalized {
                v / 4294967295.0
            } else {
                v
            }
        }
    }
}

#[inline]
fn read_index(b: &[u8], c: ComponentType) -> u32 {
    match c {
        ComponentType::U8 => b[0] as u32,
        ComponentType::U16 => u16::from_le_bytes([b[0], b[1]]) as u32,
        _ => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
    }
}

impl<'a> Loader<'a> {
    /// The bytes `offset .. offset + length` of buffer view `view`, checked against its buffer.
    fn view_range(&self, view: usize, offset: u64, length: u64) -> Result<&'a [u8], LoadError> {
        let v = &self.root.buffer_views[view];
        let b = v.buffer.value();
        let buffer_len = self.root.buffers[b].byte_length.0;
        let v_off = v.byte_offset.map_or(0, |o| o.0);
        let v_len = v.byte_length.0;
        let v_end = v_off.checked_add(v_len);
        if v_end.is_none_or(|end| end > buffer_len) {
            return Err(self.ctx.err(
                format!("bufferViews[{view}]"),
                format!(
                    "bytes {v_off}..{} lie outside buffers[{b}] ({buffer_len} bytes)",
                    v_off.saturating_add(v_len)
                ),
            ));
        }
        let end = offset.checked_add(length);
        if end.is_none_or(|end| end > v_len) {
            return Err(self.ctx.err(
                format!("bufferViews[{view}]"),
                format!(
                    "a read of {length} bytes at offset {offset} runs past its byteLength {v_len}"
                ),
            ));
        }
        let start = (v_off + offset) as usize;
        Ok(&self.buffers[b][start..start + length as usize])
    }

    /// Validates accessor `index` for use as `usage` with one of the `allowed` types.
    fn accessor(
        &self,
        index: usize,
        usage: &str,
        allowed: &[AccessorType],
    ) -> Result<Accessor<'a>, LoadError> {
        let a = &self.root.accessors[index];
        let element = format!("accessors[{index}]");
        let (Checked::Valid(ty), Checked::Valid(component)) = (a.type_, a.component_type) else {
            return Err(self
                .ctx
                .err(element, "has an invalid type or componentType"));
        };
        let component = component.0;
        if usage == "indices"
            && (!matches!(
                component,
                ComponentType::U8 | ComponentType::U16 | ComponentType::U32
            ) || a.normalized)
        {
            return Err(self.ctx.err(
                element,
                "is used as indices but its components are not unsigned bytes, shorts or ints",
            ));
        }
        if !allowed.contains(&ty) {
            let names: Vec<&str> = allowed.iter().map(|&t| type_name(t)).collect();
            return Err(self.ctx.err(
                element,
                format!(
                    "is used as {usage} but has type {} (expected {})",
                    type_name(ty),
                    names.join(" or ")
                ),
            ));
        }
        let dims = type_dims(ty);
        let elem_size = (dims * component_size(component)) as u64;
        let count = a.count.0;
        let (bytes, stride) = match a.buffer_view {
            Some(view) => {
                let v = &self.root.buffer_views[view.value()];
                let stride = v.byte_stride.map_or(elem_size, |s| s.0 as u64);
                if stride < elem_size {
                    return Err(self.ctx.err(
                        format!("bufferViews[{}]", view.value()),
                        format!(
                            "byteStride {stride} is smaller than the {elem_size}-byte elements \
                             of accessors[{index}]"
                        ),
                    ));
                }
                let offset = a.byte_offset.map_or(0, |o| o.0);
                let needed = if count == 0 {
                    Some(0)
                } else {
                    (count - 1)
                        .checked_mul(stride)
                        .and_then(|n| n.checked_add(elem_size))
                };
                let v_len = v.byte_length.0;
                match needed.and_then(|n| offset.checked_add(n).map(|end| (n, end))) {
                    Some((n, end)) if end <= v_len => {
                        (self.view_range(view.value(), offset, n)?, stride as usize)
                    }
                    _ => {
                        return Err(self.ctx.err(
                            element,
                            format!(
                                "{count} elements of {elem_size} bytes (stride {stride}) from \
                                 byte {offset} do not fit in bufferViews[{}] ({v_len} bytes)",
                                view.value()
                            ),
                        ))
                    }
                }
            }
            None => {
                if count > MAX_UNBACKED_ELEMENTS {
                    return Err(self.ctx.err(
                        element,
                        format!(
                            "count {count} without a bufferView would be {count} zero elements; \
                             the limit is {MAX_UNBACKED_ELEMENTS}"
                        ),
                    ));
                }
                (&[][..], 0)
            }
        };
        let sparse = match &a.sparse {
            None => None,
            Some(s) => {
                let s_count = s.count.0;
                if s_count > count {
                    return Err(self.ctx.err(
                        format!("{element}.sparse"),
                        format!("count {s_count} exceeds the accessor's count {count}"),
                    ));
                }
                let Checked::Valid(ic) = s.indices.component_type else {
                    return Err(self
                        .ctx
                        .err(format!("{element}.sparse.indices"), "invalid componentType"));
                };
                let index_component = ic.0;
                let isize = component_size(index_component) as u64;
                // s_count ≤ count, which the data (or MAX_UNBACKED_ELEMENTS) bounds, so these
                // products cannot overflow.
                let indices = self.view_range(
                    s.indices.buffer_view.value(),
                    s.indices.byte_offset.0,
                    s_count * isize,
                )?;
                let values = self.view_range(
                    s.values.buffer_view.value(),
                    s.values.byte_offset.0,
                    s_count * elem_size,
                )?;
                Some(SparseData {
                    count: s_count as usize,
                    indices,
                    index_component,
                    values,
                })
            }
        };
        Ok(Accessor {
            index,
            bytes,
            stride,
            count: count as usize,
            component,
            normalized: a.normalized,
            dims,
            sparse,
        })
    }

    /// Sparse substitution: the element index of each sparse entry, checked against `count`.
    fn sparse_targets(&self, acc: &Accessor) -> Result<Vec<usize>, LoadError> {
        let Some(s) = &acc.sparse else {
            return Ok(Vec::new());
        };
        let isize = component_size(s.index_component);
        let mut out = Vec::with_capacity(s.count);
        for j in 0..s.count {
            let i = read_index(&s.indices[j * isize..], s.index_component) as usize;
            if i >= acc.count {
                return Err(self.ctx.err(
                    format!("accessors[{}].sparse.indices", acc.index),
                    format!("entry {j} is {i}, past the accessor's count {}", acc.count),
                ));
            }
            out.push(i);
        }
        Ok(out)
    }

    /// Reads a float vector accessor of `N` components into `out` (cleared first).
    fn read_vectors<const N: usize>(
        &self,
        acc: &Accessor,
        out: &mut Vec<[f32; N]>,
    ) -> Result<(), LoadError> {
        debug_assert_eq!(acc.dims, N);
        out.clear();
        out.reserve(acc.count);
        let c = acc.component;
        let csize = component_size(c);
        if acc.bytes.is_empty() {
            out.resize(acc.count, [0.0; N]);
        } else if c == ComponentType::F32 {
            // The common case, kept tight: one bounds check per element.
            for e in acc.bytes.chunks(acc.stride) {
                let e = &e[..4 * N];
                let mut v = [0.0; N];
                for (k, x) in v.iter_mut().enumerate() {
                    *x = f32::from_le_bytes([e[4 * k], e[4 * k + 1], e[4 * k + 2], e[4 * k + 3]]);
                }
                out.push(v);
            }
        } else {
            for e in acc.bytes.chunks(acc.stride) {
                let mut v = [0.0; N];
                for (k, x) in v.iter_mut().enumerate() {
                    *x = read_component(&e[k * csize..], c, acc.normalized);
                }
                out.push(v);
            }
        }
        if let Some(s) = &acc.sparse {
            for (j, i) in self.sparse_targets(acc)?.into_iter().enumerate() {
                let e = &s.values[j * N * csize..];
                for k in 0..N {
                    out[i][k] = read_component(&e[k * csize..], c, acc.normalized);
                }
            }
        }
        Ok(())
    }

    /// Reads an index accessor into `out` (cleared first).
    fn read_indices(&self, acc: &Accessor, out: &mut Vec<u32>) -> Result<(), LoadError> {
        let c = acc.component;
        if !matches!(
            c,
            ComponentType::U8 | ComponentType::U16 | ComponentType::U32
        ) || acc.normalized
        {
            return Err(self.ctx.err(
                format!("accessors[{}]", acc.index),
                "is used as indices but its components are not unsigned bytes, shorts or ints",
            ));
        }
        out.clear();
        out.reserve(acc.count);
        if acc.bytes.is_empty() {
            out.resize(acc.count, 0);
        } else {
            match c {
                ComponentType::U8 => out.extend(acc.bytes.chunks(acc.stride).map(|e| e[0] as u32)),
                ComponentType::U16 => out.extend(
                    acc.bytes
                        .chunks(acc.stride)
                        .map(|e| u16::from_le_bytes([e[0], e[1]]) as u32),
                ),
                _ => out.extend(
                    acc.bytes
                        .chunks(acc.stride)
                        .map(|e| u32::from_le_bytes([e[0], e[1], e[2], e[3]])),
                ),
            }
        }
        if let Some(s) = &acc.sparse {
            let size = component_size(c);
            for (j, i) in self.sparse_targets(acc)?.into_iter().enumerate() {
                out[i] = read_index(&s.values[j * size..], c);
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// The loader proper
// ---------------------------------------------------------------------------------------------

struct Loader<'a> {
    ctx: Ctx<'a>,
    root: &'a json::Root,
    buffers: &'a [Cow<'a, [u8]>],
    scene: Scene,
    /// Index of the appended glTF default material, once a primitive has needed it.
    default_material: Option<u32>,
    /// The folder external files resolve against (None: loaded from memory).
    base_dir: Option<&'a Path>,
}

/// The meshes to draw, each with the nodes (and world matrices) that instance it, in order of
/// first use.
struct MeshInstances {
    mesh: usize,
    nodes: Vec<(usize, Mat4)>,
}

/// The scene's origin (`Scene::origin`) is a multiple of this many units: f32 coordinates up to
/// half of it have an ulp of at most 3e-5.
const REBASE_GRID: f64 = 512.0;

/// A camera or punctual light carried by a node, placed once the scene's origin is known.
enum Attached {
    Camera(usize),
    Light(usize),
}

/// A triangle primitive whose accessors have been validated, ready to be read.
struct PrimitivePlan<'a> {
    element: String,
    mode: Mode,
    positions: Accessor<'a>,
    normals: Option<Accessor<'a>>,
    texcoords: Option<Accessor<'a>>,
    texcoords1: Option<Accessor<'a>>,
    colors: Option<Accessor<'a>>,
    tangents: Option<Accessor<'a>>,
    indices: Option<Accessor<'a>>,
    material: Option<usize>,
    triangles: usize,
}

fn triangle_count(mode: Mode, n: usize) -> usize {
    match mode {
        Mode::Triangles => n / 3,
        Mode::TriangleStrip | Mode::TriangleFan => n.saturating_sub(2),
        _ => 0,
    }
}

fn mode_name(mode: Mode) -> &'static str {
    match mode {
        Mode::Points => "POINTS",
        Mode::Lines => "LINES",
        Mode::LineLoop => "LINE_LOOP",
        Mode::LineStrip => "LINE_STRIP",
        Mode::Triangles => "TRIANGLES",
        Mode::TriangleStrip => "TRIANGLE_STRIP",
        Mode::TriangleFan => "TRIANGLE_FAN",
    }
}

/// Scratch arrays reused across primitives, so the per-triangle loop allocates nothing.
#[derive(Default)]
struct Scratch {
    positions: Vec<[f32; 3]>,
    normals: Vec<[f32; 3]>,
    texcoords: Vec<[f32; 2]>,
    texcoords1: Vec<[f32; 2]>,
    /// COLOR_0 as RGBA (alpha 1 for VEC3).
    colors: Vec<[f32; 4]>,
    /// TANGENT per vertex (local space), when the primitive has it.
    tangents: Vec<[f32; 4]>,
    /// Generated (MikkTSpace) tangents per triangle corner, local space, in `triangles` order,
    /// when the primitive is normal-mapped and has no TANGENT.
    corner_tangents: Vec<[[f32; 4]; 3]>,
    indices: Vec<u32>,
    triangles: Vec<[u32; 3]>,
    world_positions: Vec<Vec3>,
    world_normals: Vec<Vec3>,
    world_tangents: Vec<Vec4>,
}

fn finite3(v: [f32; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl<'a> Loader<'a> {
    // -----------------------------------------------------------------------------------------
    // Materials and textures
    // -----------------------------------------------------------------------------------------

    fn materials(&mut self) -> Result<(), LoadError> {
        for (i, t) in self.root.textures.iter().enumerate() {
            let source = t.source.value();
            let image = &self.root.images[source];
            let uri = image.uri.clone().filter(|u| !u.starts_with("data:"));
            let sampler = match t.sampler {
                Some(s) => self.sampler(s.value(), i)?,
                None => Sampler::default(),
            };
            self.scene.textures.push(Texture {
                name: t.name.clone().or_else(|| image.name.clone()),
                uri,
                image: source as u32,
                sampler,
            });
        }
        let mut occlusion = Vec::new();
        for (i, m) in self.root.materials.iter().enumerate() {
            let pbr = &m.pbr_metallic_roughness;
            let strength = m
                .extensions
                .as_ref()
                .and_then(|e| e.emissive_strength.as_ref())
                .map_or(1.0, |s| s.emissive_strength.0);
            let base_color = Vec4::from_array(pbr.base_color_factor.0);
            let emission = Vec3::from_array(m.emissive_factor.0) * strength;
            let (metallic, roughness) = (pbr.metallic_factor.0, pbr.roughness_factor.0);
            let ok = base_color.is_finite()
                && emission.is_finite()
                && emission.min_element() >= 0.0
                && metallic.is_finite()
                && roughness.is_finite();
            if !ok {
                return Err(self.ctx.err(
                    format!("materials[{i}]"),
                    "has a non-finite or negative colour, emission, metallic or roughness factor",
                ));
            }
            let info = |what: &str, info: &Option<json::texture::Info>| match info {
                Some(t) => self
                    .texture_ref(
                        &format!("materials[{i}].{what}"),
                        t.index.value(),
                        t.tex_coord,
                        t.extensions
                            .as_ref()
                            .and_then(|e| e.texture_transform.as_ref())
                            .map(Cow::Borrowed),
                    )
                    .map(Some),
                None => Ok(None),
            };
            let base_color_texture = info(
                "pbrMetallicRoughness.baseColorTexture",
                &pbr.base_color_texture,
            )?;
            let metallic_roughness_texture = info(
                "pbrMetallicRoughness.metallicRoughnessTexture",
                &pbr.metallic_roughness_texture,
            )?;
            let emissive_texture = info("emissiveTexture", &m.emissive_texture)?;
            let (normal_texture, normal_scale) = match &m.normal_texture {
                Some(n) => {
                    let element = format!("materials[{i}].normalTexture");
                    // The crate types KHR_texture_transform on textureInfo only; on a
                    // normalTextureInfo it is read from the extension JSON here.
                    let transform = match n
                        .extensions
                        .as_ref()
                        .and_then(|e| e.others.get("KHR_texture_transform"))
                    {
                        Some(v) => Some(Cow::Owned(
                            serde_json::from_value::<json::extensions::texture::TextureTransform>(
                                v.clone(),
                            )
                            .map_err(|e| {
                                self.ctx.err(
                                    format!("{element}.extensions.KHR_texture_transform"),
                                    format!("is malformed: {e}"),
                                )
                            })?,
                        )),
                        None => None,
                    };
                    if !n.scale.is_finite() {
                        return Err(self.ctx.err(
                            format!("{element}.scale"),
                            format!("{} is not finite", n.scale),
                        ));
                    }
                    (
                        Some(self.texture_ref(
                            &element,
                            n.index.value(),
                            n.tex_coord,
                            transform,
                        )?),
                        n.scale,
                    )
                }
                None => (None, 1.0),
            };
            if m.occlusion_texture.is_some() {
                occlusion.push(format!("materials[{i}]"));
            }
            let alpha_mode = match m.alpha_mode {
                Checked::Valid(json::material::AlphaMode::Opaque) => AlphaMode::Opaque,
                Checked::Valid(json::material::AlphaMode::Mask) => AlphaMode::Mask,
                Checked::Valid(json::material::AlphaMode::Blend) => AlphaMode::Blend,
                Checked::Invalid => {
                    return Err(self
                        .ctx
                        .err(format!("materials[{i}].alphaMode"), "has an invalid value"))
                }
            };
            let alpha_cutoff = m.alpha_cutoff.map_or(0.5, |c| c.0);
            if !(alpha_cutoff.is_finite() && alpha_cutoff >= 0.0) {
                return Err(self.ctx.err(
                    format!("materials[{i}].alphaCutoff"),
                    format!("{alpha_cutoff} is not a finite number ≥ 0"),
                ));
            }
            self.scene.materials.push(Material {
                name: m.name.clone(),
                base_color,
                metallic,
                roughness,
                base_color_texture,
                metallic_roughness_texture,
                normal_texture,
                normal_scale,
                emissive_texture,
                emission,
                double_sided: m.double_sided,
                alpha_mode,
                alpha_cutoff,
            });
        }
        if !occlusion.is_empty() {
            warn(
                &mut self.scene,
                format!(
                    "occlusion maps are for rasterizers (a path tracer computes occlusion); ignored in {}",
                    occlusion.join(", ")
                ),
            );
        }
        self.images()
    }

    /// `samplers[s]`, used by `textures[t]`.
    fn sampler(&self, s: usize, t: usize) -> Result<Sampler, LoadError> {
        let js = &self.root.samplers[s];
        let element = format!("samplers[{s}] (of textures[{t}])");
        let wrap = |w: &Checked<json::texture::WrappingMode>, what: &str| match w {
            Checked::Valid(json::texture::WrappingMode::Repeat) => Ok(Wrap::Repeat),
            Checked::Valid(json::texture::WrappingMode::MirroredRepeat) => Ok(Wrap::MirroredRepeat),
            Checked::Valid(json::texture::WrappingMode::ClampToEdge) => Ok(Wrap::ClampToEdge),
            Checked::Invalid => Err(self.ctx.err(&element, format!("{what} is invalid"))),
        };
        use json::texture::{MagFilter, MinFilter};
        let mag_filter = match js.mag_filter {
            None | Some(Checked::Valid(MagFilter::Linear)) => Filter::Linear,
            Some(Checked::Valid(MagFilter::Nearest)) => Filter::Nearest,
            Some(Checked::Invalid) => return Err(self.ctx.err(&element, "magFilter is invalid")),
        };
        let min_filter = match js.min_filter {
            None => None,
            Some(Checked::Valid(
                MinFilter::Nearest
                | MinFilter::NearestMipmapNearest
                | MinFilter::NearestMipmapLinear,
            )) => Some(Filter::Nearest),
            Some(Checked::Valid(_)) => Some(Filter::Linear),
            Some(Checked::Invalid) => return Err(self.ctx.err(&element, "minFilter is invalid")),
        };
        Ok(Sampler {
            wrap_s: wrap(&js.wrap_s, "wrapS")?,
            wrap_t: wrap(&js.wrap_t, "wrapT")?,
            mag_filter,
            min_filter,
        })
    }

    /// A material's reference to `textures[texture]` (`element` names it, e.g.
    /// `materials[2].normalTexture`), with its KHR_texture_transform.
    fn texture_ref(
        &self,
        element: &str,
        texture: usize,
        texcoord: u32,
        transform: Option<Cow<json::extensions::texture::TextureTransform>>,
    ) -> Result<TextureRef, LoadError> {
        if texture >= self.root.textures.len() {
            return Err(self.ctx.err(
                element,
                format!(
                    "refers to textures[{texture}], but the file has {} textures",
                    self.root.textures.len()
                ),
            ));
        }
        let transform = match transform {
            None => TextureTransform::default(),
            Some(t) => {
                let tt = TextureTransform {
                    offset: Vec2::from_array(t.offset.0),
                    rotation: t.rotation.0,
                    scale: Vec2::from_array(t.scale.0),
                    texcoord: t.tex_coord,
                };
                if !(tt.offset.is_finite() && tt.rotation.is_finite() && tt.scale.is_finite()) {
                    return Err(self.ctx.err(
                        format!("{element}.extensions.KHR_texture_transform"),
                        format!(
                            "offset {:?}, rotation {}, scale {:?}: every value must be finite",
                            t.offset.0, t.rotation.0, t.scale.0
                        ),
                    ));
                }
                tt
            }
        };
        let texcoord = transform.texcoord.unwrap_or(texcoord);
        if texcoord > 1 {
            return Err(self.ctx.err(
                element,
                format!("reads TEXCOORD_{texcoord}; only TEXCOORD_0 and TEXCOORD_1 are supported"),
            ));
        }
        Ok(TextureRef {
            texture: texture as u32,
            texcoord,
            transform,
        })
    }

    /// Resolves the images that a material's texture uses to their encoded bytes (buffer view or
    /// `data:` URI) or file path; the others are not read. Nothing is decoded here.
    fn images(&mut self) -> Result<(), LoadError> {
        let mut used = vec![false; self.root.images.len()];
        for m in &self.scene.materials {
            for r in m.texture_refs().into_iter().flatten() {
                used[self.scene.textures[r.texture as usize].image as usize] = true;
            }
        }
        for (i, image) in self.root.images.iter().enumerate() {
            let element = format!("images[{i}]");
            let source = if !used[i] {
                ImageSource::NotLoaded
            } else {
                match (&image.uri, image.buffer_view) {
                    (Some(uri), None) if uri.starts_with("data:") => {
                        ImageSource::Embedded(read_uri(&self.ctx, &element, uri, None)?.into())
                    }
                    (Some(uri), None) => {
                        if has_scheme(uri) && !uri.starts_with("file:") {
                            return Err(self.ctx.err(
                                element,
                                format!("URI '{uri}' uses a scheme this loader cannot read"),
                            ));
                        }
                        let rest = uri
                            .strip_prefix("file://")
                            .or_else(|| uri.strip_prefix("file:"))
                            .unwrap_or(uri);
                        let path = PathBuf::from(percent_decode_str(&self.ctx, &element, rest)?);
                        ImageSource::File(match self.base_dir {
                            Some(base) if path.is_relative() => base.join(path),
                            _ => path,
                        })
                    }
                    (None, Some(view)) => {
                        let len = self.root.buffer_views[view.value()].byte_length.0;
                        ImageSource::Embedded(self.view_range(view.value(), 0, len)?.into())
                    }
                    (Some(_), Some(_)) => {
                        return Err(self
                            .ctx
                            .err(element, "has both a uri and a bufferView; it must have one"))
                    }
                    (None, None) => {
                        return Err(self.ctx.err(
                            element,
                            "has neither a uri nor a bufferView (missing image)",
                        ))
                    }
                }
            };
            self.scene.images.push(Image {
                name: image.name.clone(),
                mime_type: image.mime_type.as_ref().map(|m| m.0.clone()),
                source,
            });
        }
        Ok(())
    }

    fn default_material(&mut self) -> u32 {
        *self.default_material.get_or_insert_with(|| {
            self.scene.materials.push(Material::default());
            (self.scene.materials.len() - 1) as u32
        })
    }

    // -----------------------------------------------------------------------------------------
    // The node hierarchy
    // -----------------------------------------------------------------------------------------

    /// Checks that the nodes form a forest and returns each node's parent.
    fn parents(&self) -> Result<Vec<Option<usize>>, LoadError> {
        let nodes = &self.root.nodes;
        let mut parent: Vec<Option<usize>> = vec![None; nodes.len()];
        for (p, node) in nodes.iter().enumerate() {
            for c in node.children.iter().flatten().map(|c| c.value()) {
                if c == p {
                    return Err(self.ctx.err(
                        format!("nodes[{p}]"),
                        format!("the node hierarchy has a cycle: nodes[{p}] is its own child"),
                    ));
                }
                if parent[c] == Some(p) {
                    return Err(self.ctx.err(
                        format!("nodes[{c}]"),
                        format!("is listed twice among the children of nodes[{p}]"),
                    ));
                }
                if let Some(q) = parent[c] {
                    return Err(self.ctx.err(
                        format!("nodes[{c}]"),
                        format!(
                            "is a child of both nodes[{q}] and nodes[{p}]; the node hierarchy \
                             must be a set of trees"
                        ),
                    ));
                }
                parent[c] = Some(p);
            }
        }
        // With at most one parent each, a cycle is a parent chain that comes back on itself.
        const UNSEEN: u8 = 0;
        const ON_CHAIN: u8 = 1;
        const DONE: u8 = 2;
        let mut state = vec![UNSEEN; nodes.len()];
        let mut chain = Vec::new();
        for start in 0..nodes.len() {
            chain.clear();
            let mut n = Some(start);
            while let Some(i) = n {
                match state[i] {
                    DONE => break,
                    ON_CHAIN => {
                        let at = chain.iter().position(|&x| x == i).unwrap_or(0);
                        // The chain runs child → parent; print it parent → child.
                        let mut cycle: Vec<String> = chain[at..]
                            .iter()
                            .rev()
                            .map(|x| format!("nodes[{x}]"))
                            .collect();
                        cycle.push(format!("nodes[{}]", chain[chain.len() - 1]));
                        let first = chain[chain.len() - 1];
                        return Err(self.ctx.err(
                            format!("nodes[{first}]"),
                            format!("the node hierarchy has a cycle: {}", cycle.join(" → ")),
                        ));
                    }
                    _ => {
                        state[i] = ON_CHAIN;
                        chain.push(i);
                        n = parent[i];
                    }
                }
            }
            for &i in &chain {
                state[i] = DONE;
            }
        }
        Ok(parent)
    }

    fn local_matrix(&self, i: usize) -> Result<Mat4, LoadError> {
        let node = &self.root.nodes[i];
        let m = if let Some(m) = node.matrix {
            Mat4::from_cols_array(&m)
        } else {
            let t = Vec3::from_array(node.translation.unwrap_or([0.0; 3]));
            let s = Vec3::from_array(node.scale.unwrap_or([1.0; 3]));
            let r = node.rotation.as_ref().map_or([0.0, 0.0, 0.0, 1.0], |q| q.0);
            let q = Quat::from_array(r);
            let len = q.length();
            if !(len.is_finite() && len > 1e-6) {
                return Err(self.ctx.err(
                    format!("nodes[{i}]"),
                    format!("rotation {r:?} is not a unit quaternion"),
                ));
            }
            Mat4::from_scale_rotation_translation(s, q / len, t)
        };
        if !m.is_finite() {
            return Err(self
                .ctx
                .err(format!("nodes[{i}]"), "has a non-finite transform"));
        }
        Ok(m)
    }

    /// Walks the scene's node trees: collects mesh instances, cameras and punctual lights.
    fn traverse(&mut self) -> Result<Vec<MeshInstances>, LoadError> {
        let parent = self.parents()?;
        let root = self.root;
        let (roots, scene_label): (Vec<usize>, String) = match root
            .scene
            .map(|s| s.value())
            .or((!root.scenes.is_empty()).then_some(0))
        {
            Some(s) => (
                root.scenes[s].nodes.iter().map(|n| n.value()).collect(),
                format!("scenes[{s}]"),
            ),
            None => (
                (0..root.nodes.len())
                    .filter(|&n| parent[n].is_none())
                    .collect(),
                "the parentless nodes".to_string(),
            ),
        };
        let mut listed = vec![false; root.nodes.len()];
        for &r in &roots {
            if let Some(p) = parent[r] {
                return Err(self.ctx.err(
                    format!("nodes[{r}]"),
                    format!("is a root of {scene_label} but also a child of nodes[{p}]"),
                ));
            }
            if std::mem::replace(&mut listed[r], true) {
                return Err(self.ctx.err(
                    format!("nodes[{r}]"),
                    format!("is listed twice as a root of {scene_label}"),
                ));
            }
        }

        // World matrices are composed in f64 and the scene is rebased to a local origin before
        // anything is rounded to f32 (see `Scene::origin`): at 10⁶ units from the origin an f32
        // ulp is 0.0625, so world-space f32 positions would lose the geometry.
        let mut instances_d: Vec<(usize, Vec<(usize, DMat4)>)> = Vec::new();
        let mut deferred: Vec<(Attached, usize, DMat4)> = Vec::new();
        let mut slot_of_mesh: Vec<Option<usize>> = vec![None; root.meshes.len()];
        // Depth-first, children in file order; an explicit stack copes with deep chains.
        let mut stack: Vec<(usize, DMat4)> =
            roots.iter().rev().map(|&r| (r, DMat4::IDENTITY)).collect();
        while let Some((i, parent_world)) = stack.pop() {
            let world = parent_world * self.local_matrix(i)?.as_dmat4();
            if !world.is_finite() || !world.as_mat4().is_finite() {
                return Err(self.ctx.err(
                    format!("nodes[{i}]"),
                    "its world transform overflows to non-finite values",
                ));
            }
            let node = &root.nodes[i];
            if let Some(m) = node.mesh.map(|m| m.value()) {
                let slot = *slot_of_mesh[m].get_or_insert_with(|| {
                    instances_d.push((m, Vec::new()));
                    instances_d.len() - 1
                });
                instances_d[slot].1.push((i, world));
                if node.skin.is_some() {
                    warn(
                        &mut self.scene,
                        format!("nodes[{i}]: skinning is ignored; the mesh is drawn unposed"),
                    );
                }
            }
            if let Some(c) = node.camera.map(|c| c.value()) {
                deferred.push((Attached::Camera(c), i, world));
            }
            if let Some(l) = node
                .extensions
                .as_ref()
                .and_then(|e| e.khr_lights_punctual.as_ref())
                .map(|l| l.light.value())
            {
                deferred.push((Attached::Light(l), i, world));
            }
            for c in node.children.iter().flatten().rev() {
                stack.push((c.value(), world));
            }
        }
        // The local origin: the centre of the mesh nodes' world translations, rounded to a
        // multiple of REBASE_GRID, so that a scene within half of it from the world origin keeps
        // its world coordinates and any other one is stored within half of it of its origin.
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for (_, nodes) in &instances_d {
            for (_, w) in nodes {
                lo = lo.min(w.w_axis.truncate());
                hi = hi.max(w.w_axis.truncate());
            }
        }
        let origin = if lo.x <= hi.x {
            (0.5 * (lo + hi) / REBASE_GRID).round() * REBASE_GRID
        } else {
            DVec3::ZERO
        };
        self.scene.origin = origin;
        let rebase = DMat4::from_translation(-origin);
        for (what, i, world) in deferred {
            let local = (rebase * world).as_mat4();
            match what {
                Attached::Camera(c) => self.camera(c, i, &local)?,
                Attached::Light(l) => self.light(l, i, &local)?,
            }
        }
        Ok(instances_d
            .into_iter()
            .map(|(mesh, nodes)| MeshInstances {
                mesh,
                nodes: nodes
                    .into_iter()
                    .map(|(i, w)| (i, (rebase * w).as_mat4()))
                    .collect(),
            })
            .collect())
    }

    fn camera(&mut self, c: usize, node: usize, world: &Mat4) -> Result<(), LoadError> {
        let cam = &self.root.cameras[c];
        let element = format!("cameras[{c}]");
        let p = match cam.type_ {
            Checked::Valid(json::camera::Type::Perspective) => {
                cam.perspective.as_ref().ok_or_else(|| {
                    self.ctx.err(
                        &element,
                        "type is \"perspective\" but there is no perspective object",
                    )
                })?
            }
            Checked::Valid(json::camera::Type::Orthographic) => {
                let index = self.scene.cameras.len();
                warn(
                    &mut self.scene,
                    format!(
                        "{element} (on nodes[{node}]) is orthographic, which cannot be rendered; \
                         skipped. Later perspective cameras are numbered from {index}"
                    ),
                );
                return Ok(());
            }
            Checked::Invalid => return Err(self.ctx.err(element, "has an invalid type")),
        };
        if !(p.yfov.is_finite() && p.yfov > 0.0 && p.yfov < std::f32::consts::PI) {
            return Err(self.ctx.err(
                element,
                format!("perspective.yfov {} is not in (0, π)", p.yfov),
            ));
        }
        if !(p.znear.is_finite() && p.znear > 0.0) {
            return Err(self.ctx.err(
                element,
                format!("perspective.znear {} is not positive", p.znear),
            ));
        }
        if let Some(a) = p.aspect_ratio.filter(|a| !(a.is_finite() && *a > 0.0)) {
            return Err(self.ctx.err(
                element,
                format!("perspective.aspectRatio {a} is not positive"),
            ));
        }
        // The camera looks down its local −Z with +Y up; scale and shear are dropped by
        // orthonormalising.
        let forward = world.transform_vector3(Vec3::NEG_Z).try_normalize();
        let up = world.transform_vector3(Vec3::Y);
        let frame = forward.and_then(|f| (up - f * up.dot(f)).try_normalize().map(|u| (f, u)));
        let Some((forward, up)) = frame else {
            return Err(self.ctx.err(
                format!("nodes[{node}]"),
                format!("the transform of the node carrying {element} is degenerate"),
            ));
        };
        self.scene.cameras.push(Camera {
            name: cam.name.clone(),
            position: world.transform_point3(Vec3::ZERO),
            forward,
            up,
            yfov: p.yfov,
            aspect_ratio: p.aspect_ratio,
            znear: p.znear,
        });
        Ok(())
    }

    fn light(&mut self, l: usize, node: usize, world: &Mat4) -> Result<(), LoadError> {
        use json::extensions::scene::khr_lights_punctual::Type;
        let element = format!("KHR_lights_punctual.lights[{l}]");
        let light = self
            .root
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref())
            .and_then(|e| e.lights.get(l))
            .ok_or_else(|| {
                self.ctx.err(
                    format!("nodes[{node}]"),
                    format!("refers to missing {element}"),
                )
            })?;
        let kind = match light.type_ {
            Checked::Valid(Type::Point) => PunctualKind::Point,
            Checked::Valid(Type::Directional) => PunctualKind::Directional,
            Checked::Valid(Type::Spot) => {
                let s = light
                    .spot
                    .as_ref()
                    .ok_or_else(|| self.ctx.err(&element, "a spot light without \"spot\""))?;
                PunctualKind::Spot {
                    inner_cone_angle: s.inner_cone_angle,
                    outer_cone_angle: s.outer_cone_angle,
                }
            }
            Checked::Invalid => return Err(self.ctx.err(element, "has an invalid type")),
        };
        let intensity = Vec3::from_array(light.color) * light.intensity;
        if !(intensity.is_finite() && intensity.min_element() >= 0.0) {
            return Err(self
                .ctx
                .err(element, "colour × intensity is negative or not finite"));
        }
        if let Some(r) = light.range.filter(|r| !(r.is_finite() && *r > 0.0)) {
            return Err(self.ctx.err(element, format!("range {r} is not positive")));
        }
        let direction = match world.transform_vector3(Vec3::NEG_Z).try_normalize() {
            Some(d) => d,
            None if kind == PunctualKind::Point => Vec3::NEG_Z,
            None => {
                return Err(self.ctx.err(
                    format!("nodes[{node}]"),
                    format!("the transform of the node carrying {element} is degenerate"),
                ))
            }
        };
        self.scene.punctual_lights.push(PunctualLight {
            name: light.name.clone(),
            kind,
            intensity,
            position: world.transform_point3(Vec3::ZERO),
            direction,
            range: light.range,
        });
        Ok(())
    }

    // -----------------------------------------------------------------------------------------
    // Meshes
    // -----------------------------------------------------------------------------------------

    /// Validates the accessors of every triangle primitive of mesh `m` (warning about the rest).
    fn plan_mesh(&mut self, m: usize) -> Result<Vec<PrimitivePlan<'a>>, LoadError> {
        let mesh = &self.root.meshes[m];
        let mut plans = Vec::new();
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let element = format!("meshes[{m}].primitives[{p}]");
            let Checked::Valid(mode) = prim.mode else {
                return Err(self.ctx.err(element, "has an invalid mode"));
            };
            if triangle_count(mode, usize::MAX) == 0 {
                warn(
                    &mut self.scene,
                    format!(
                        "{element}: mode {} is not rendered; skipped",
                        mode_name(mode)
                    ),
                );
                continue;
            }
            let attribute =
                |s: Semantic| prim.attributes.get(&Checked::Valid(s)).map(|a| a.value());
            let Some(pos) = attribute(Semantic::Positions) else {
                return Err(self.ctx.err(element, "has no POSITION attribute"));
            };
            let positions = self.accessor(pos, "POSITION", &[AccessorType::Vec3])?;
            let same_count = |acc: Accessor<'a>, what: &str| {
                if acc.count == positions.count {
                    Ok(acc)
                } else {
                    Err(self.ctx.err(
                        &element,
                        format!(
                            "{what} accessors[{}] has {} elements but POSITION accessors[{pos}] \
                             has {}",
                            acc.index, acc.count, positions.count
                        ),
                    ))
                }
            };
            let normals = match attribute(Semantic::Normals) {
                Some(n) => Some(same_count(
                    self.accessor(n, "NORMAL", &[AccessorType::Vec3])?,
                    "NORMAL",
                )?),
                None => None,
            };
            let texcoords = match attribute(Semantic::TexCoords(0)) {
                Some(t) => Some(same_count(
                    self.accessor(t, "TEXCOORD_0", &[AccessorType::Vec2])?,
                    "TEXCOORD_0",
                )?),
                None => None,
            };
            let texcoords1 = match attribute(Semantic::TexCoords(1)) {
                Some(t) => Some(same_count(
                    self.accessor(t, "TEXCOORD_1", &[AccessorType::Vec2])?,
                    "TEXCOORD_1",
                )?),
                None => None,
            };
            let colors = match attribute(Semantic::Colors(0)) {
                Some(c) => {
                    let acc =
                        self.accessor(c, "COLOR_0", &[AccessorType::Vec3, AccessorType::Vec4])?;
                    let ok = match acc.component {
                        ComponentType::F32 => true,
                        ComponentType::U8 | ComponentType::U16 => acc.normalized,
                        _ => false,
                    };
                    if !ok {
                        return Err(self.ctx.err(
                            format!("accessors[{c}]"),
                            "is used as COLOR_0 but its components are neither floats nor \
                             normalized unsigned bytes or shorts",
                        ));
                    }
                    Some(same_count(acc, "COLOR_0")?)
                }
                None => None,
            };
            let tangents = match attribute(Semantic::Tangents) {
                Some(t) => {
                    let acc = self.accessor(t, "TANGENT", &[AccessorType::Vec4])?;
                    if acc.component != ComponentType::F32 {
                        return Err(self.ctx.err(
                            format!("accessors[{t}]"),
                            "is used as TANGENT but its components are not floats",
                        ));
                    }
                    Some(same_count(acc, "TANGENT")?)
                }
                None => None,
            };
            let indices = match prim.indices.map(|i| i.value()) {
                Some(i) => Some(self.accessor(i, "indices", &[AccessorType::Scalar])?),
                None => None,
            };
            let n = indices.as_ref().map_or(positions.count, |a| a.count);
            let triangles = triangle_count(mode, n);
            if mode == Mode::Triangles && n % 3 != 0 {
                warn(
                    &mut self.scene,
                    format!(
                        "{element}: {n} vertices is not a multiple of 3; the last {} are ignored",
                        n % 3
                    ),
                );
            }
            if prim.targets.as_ref().is_some_and(|t| !t.is_empty()) {
                warn(
                    &mut self.scene,
                    format!("{element}: morph targets are ignored"),
                );
            }
            plans.push(PrimitivePlan {
                element,
                mode,
                positions,
                normals,
                texcoords,
                texcoords1,
                colors,
                tangents,
                indices,
                material: prim.material.map(|m| m.value()),
                triangles,
            });
        }
        if plans.iter().all(|p| p.triangles == 0) {
            let name = mesh
                .name
                .as_ref()
                .map_or(String::new(), |n| format!(" (\"{n}\")"));
            warn(
                &mut self.scene,
                format!("meshes[{m}]{name} has no triangles"),
            );
        }
        Ok(plans)
    }

    fn meshes(&mut self, instances: &[MeshInstances]) -> Result<(), LoadError> {
        let mut plans = Vec::with_capacity(instances.len());
        let mut total: usize = 0;
        // Zero-filled elements (accessors without a buffer view) the scene would be built from,
        // counting every instance: nothing in the file backs them, so they have a budget of
        // their own, far below MAX_TRIANGLES.
        let mut unbacked: u64 = 0;
        for inst in instances {
            let plan = self.plan_mesh(inst.mesh)?;
            let per_instance: usize = plan.iter().map(|p| p.triangles).sum();
            total = total.saturating_add(per_instance.saturating_mul(inst.nodes.len()));
            for prim in plan.iter().filter(|p| p.triangles > 0) {
                let used = [
                    ("POSITION", Some(&prim.positions)),
                    ("NORMAL", prim.normals.as_ref()),
                    ("TEXCOORD_0", prim.texcoords.as_ref()),
                    ("TEXCOORD_1", prim.texcoords1.as_ref()),
                    ("COLOR_0", prim.colors.as_ref()),
                    ("TANGENT", prim.tangents.as_ref()),
                    ("indices", prim.indices.as_ref()),
                ];
                for (usage, acc) in used {
                    let Some(acc) = acc.filter(|a| a.bytes.is_empty()) else {
                        continue;
                    };
                    let copies = inst.nodes.len() as u64;
                    unbacked = unbacked.saturating_add((acc.count as u64).saturating_mul(copies));
                    if unbacked > MAX_UNBACKED_ELEMENTS {
                        return Err(self.ctx.err(
                            format!("accessors[{}]", acc.index),
                            format!(
                                "{} elements without a bufferView, used as {usage} of {} in {copies} \
                                 instance(s), bring the scene's zero-filled elements to {unbacked}; \
                                 the limit is {MAX_UNBACKED_ELEMENTS}",
                                acc.count, prim.element
                            ),
                        ));
                    }
                }
            }
            plans.push(plan);
        }
        if total > MAX_TRIANGLES {
            return Err(self.ctx.format(format!(
                "the scene would have {total} triangles, more than the loader's limit of \
                 {MAX_TRIANGLES}"
            )));
        }
        let s = &mut self.scene;
        s.positions.reserve_exact(total);
        s.normals.reserve_exact(total);
        s.texcoords.reserve_exact(total);
        s.material_ids.reserve_exact(total);

        let mut scratch = Scratch::default();
        for (inst, plan) in instances.iter().zip(&plans) {
            for prim in plan {
                if prim.triangles == 0 {
                    continue;
                }
                self.read_primitive(prim, &mut scratch)?;
                let material = match prim.material {
                    Some(m) => m as u32,
                    None => self.default_material(),
                };
                for &(node, world) in &inst.nodes {
                    self.emit(prim, &mut scratch, node, &world, material)?;
                }
            }
        }
        Ok(())
    }

    /// Reads a primitive's attributes and builds its triangle list (vertex indices).
    fn read_primitive(&mut self, prim: &PrimitivePlan, s: &mut Scratch) -> Result<(), LoadError> {
        self.read_vectors(&prim.positions, &mut s.positions)?;
        if let Some(bad) = s.positions.iter().position(|&p| !finite3(p)) {
            return Err(self.ctx.err(
                &prim.element,
                format!(
                    "POSITION accessors[{}] element {bad} is {:?}, not finite",
                    prim.positions.index, s.positions[bad]
                ),
            ));
        }
        s.normals.clear();
        if let Some(acc) = &prim.normals {
            self.read_vectors(acc, &mut s.normals)?;
        }
        for (set, acc) in [(0, &prim.texcoords), (1, &prim.texcoords1)] {
            let out = if set == 0 {
                &mut s.texcoords
            } else {
                &mut s.texcoords1
            };
            out.clear();
            let Some(acc) = acc else { continue };
            self.read_vectors(acc, out)?;
            let mut fixed = 0;
            for t in out.iter_mut() {
                if !(t[0].is_finite() && t[1].is_finite()) {
                    *t = [0.0; 2];
                    fixed += 1;
                }
            }
            if fixed > 0 {
                warn(
                    &mut self.scene,
                    format!(
                        "{}: {fixed} non-finite TEXCOORD_{set} values in accessors[{}] set to zero",
                        prim.element, acc.index
                    ),
                );
            }
        }
        s.colors.clear();
        if let Some(acc) = &prim.colors {
            if acc.dims == 3 {
                let mut rgb: Vec<[f32; 3]> = Vec::new();
                self.read_vectors(acc, &mut rgb)?;
                s.colors.extend(rgb.iter().map(|c| [c[0], c[1], c[2], 1.0]));
            } else {
                self.read_vectors(acc, &mut s.colors)?;
            }
            let mut fixed = 0;
            for c in &mut s.colors {
                if !c.iter().all(|x| x.is_finite() && *x >= 0.0) {
                    *c = [1.0; 4];
                    fixed += 1;
                }
            }
            if fixed > 0 {
                warn(
                    &mut self.scene,
                    format!(
                        "{}: {fixed} non-finite or negative COLOR_0 values in accessors[{}] set \
                         to white",
                        prim.element, acc.index
                    ),
                );
            }
        }
        s.tangents.clear();
        if let Some(acc) = &prim.tangents {
            self.read_vectors(acc, &mut s.tangents)?;
        }

        let vertex_count = s.positions.len();
        let n = match &prim.indices {
            Some(acc) => {
                self.read_indices(acc, &mut s.indices)?;
                if let Some(j) = s.indices.iter().position(|&i| i as usize >= vertex_count) {
                    return Err(self.ctx.err(
                        &prim.element,
                        format!(
                            "indices accessors[{}] element {j} is {}, past the vertex count {} \
                             of POSITION accessors[{}]",
                            acc.index, s.indices[j], vertex_count, prim.positions.index
                        ),
                    ));
                }
                s.indices.len()
            }
            None => vertex_count,
        };
        let ix = |k: usize| -> u32 {
            match &prim.indices {
                Some(_) => s.indices[k],
                None => k as u32,
            }
        };
        let mut tris = std::mem::take(&mut s.triangles);
        tris.clear();
        tris.reserve(prim.triangles);
        match prim.mode {
            Mode::Triangles => {
                tris.extend((0..n / 3).map(|t| [ix(3 * t), ix(3 * t + 1), ix(3 * t + 2)]))
            }
            // glTF 2.0 §3.7.2.1: strip triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}).
            Mode::TriangleStrip => tris.extend((0..n.saturating_sub(2)).map(|i| {
                let odd = i % 2;
                [ix(i), ix(i + 1 + odd), ix(i + 2 - odd)]
            })),
            // Fan triangle i is (v_{i+1}, v_{i+2}, v_0).
            Mode::TriangleFan => {
                tris.extend((0..n.saturating_sub(2)).map(|i| [ix(i + 1), ix(i + 2), ix(0)]))
            }
            _ => {}
        }
        s.triangles = tris;

        // MikkTSpace tangents for a normal-mapped primitive without TANGENT, from the UV set
        // the normal texture reads.
        s.corner_tangents.clear();
        let normal_map = prim
            .material
            .and_then(|m| self.scene.materials.get(m))
            .and_then(|m| m.normal_texture);
        if let (Some(map), true) = (normal_map, s.tangents.is_empty()) {
            let uvs = if map.texcoord == 1 {
                &s.texcoords1
            } else {
                &s.texcoords
            };
            s.corner_tangents =
                crate::texture::tangents::generate(&s.positions, &s.normals, uvs, &s.triangles);
        }
        Ok(())
    }

    /// Appends one instance of a read primitive, transformed by `world`.
    fn emit(
        &mut self,
        prim: &PrimitivePlan,
        s: &mut Scratch,
        node: usize,
        world: &Mat4,
        material: u32,
    ) -> Result<(), LoadError> {
        let linear = Mat3::from_mat4(*world);
        let det = linear.determinant();
        // Normals go through the inverse transpose, i.e. the cofactor matrix up to the factor
        // det; the cofactor form stays defined for singular matrices, and the sign of det is
        // divided back out so normals keep pointing to the side they pointed to.
        let cofactor = Mat3::from_cols(
            linear.y_axis.cross(linear.z_axis),
            linear.z_axis.cross(linear.x_axis),
            linear.x_axis.cross(linear.y_axis),
        );
        let normal_matrix = if det < 0.0 { -cofactor } else { cofactor };
        let mirrored = det < 0.0;

        s.world_positions.clear();
        s.world_positions.extend(
            s.positions
                .iter()
                .map(|&p| world.transform_point3(Vec3::from_array(p))),
        );
        if let Some(bad) = s.world_positions.iter().position(|p| !p.is_finite()) {
            return Err(self.ctx.err(
                format!("nodes[{node}]"),
                format!(
                    "{}: vertex {bad} overflows to {:?} in world space",
                    prim.element, s.world_positions[bad]
                ),
            ));
        }
        s.world_normals.clear();
        s.world_normals.extend(s.normals.iter().map(|&n| {
            let n = Vec3::from_array(n);
            if n.is_finite() {
                (normal_matrix * n).normalize_or_zero()
            } else {
                Vec3::ZERO
            }
        }));
        let has_normals = !s.world_normals.is_empty();
        let has_uvs = !s.texcoords.is_empty();
        // Tangents: xyz as a direction through the world matrix; a mirroring matrix flips the
        // handedness (the bitangent w · (n × t) must follow the mirrored bitangent).
        let flip = if mirrored { -1.0 } else { 1.0 };
        let tangent = |t: [f32; 4]| -> Vec4 {
            let v = Vec4::from_array(t);
            if !v.is_finite() {
                return Vec4::ZERO;
            }
            let xyz = (linear * v.truncate()).normalize_or_zero();
            if xyz == Vec3::ZERO {
                Vec4::ZERO
            } else {
                xyz.extend(if v.w < 0.0 { -flip } else { flip })
            }
        };
        s.world_tangents.clear();
        s.world_tangents
            .extend(s.tangents.iter().map(|&t| tangent(t)));

        let scene = &mut self.scene;
        let first = scene.positions.len();
        let count = s.triangles.len();
        let has_uv1 = !s.texcoords1.is_empty();
        let has_colors = !s.colors.is_empty();
        let has_tangents = !s.world_tangents.is_empty() || !s.corner_tangents.is_empty();
        start_optional(&mut scene.texcoords1, has_uv1, first, [Vec2::ZERO; 3]);
        start_optional(&mut scene.colors, has_colors, first, [Vec4::ONE; 3]);
        start_optional(&mut scene.tangents, has_tangents, first, [Vec4::ZERO; 3]);
        let keep_uv1 = has_uv1 || !scene.texcoords1.is_empty();
        let keep_colors = has_colors || !scene.colors.is_empty();
        let keep_tangents = has_tangents || !scene.tangents.is_empty();
        for (k, &[a, b, c]) in s.triangles.iter().enumerate() {
            let order = if mirrored { [0, 2, 1] } else { [0, 1, 2] };
            let v = order.map(|j| [a, b, c][j] as usize);
            if keep_uv1 {
                scene.texcoords1.push(if has_uv1 {
                    v.map(|i| Vec2::from_array(s.texcoords1[i]))
                } else {
                    [Vec2::ZERO; 3]
                });
            }
            if keep_colors {
                scene.colors.push(if has_colors {
                    v.map(|i| Vec4::from_array(s.colors[i]))
                } else {
                    [Vec4::ONE; 3]
                });
            }
            if keep_tangents {
                scene.tangents.push(if !s.world_tangents.is_empty() {
                    v.map(|i| s.world_tangents[i])
                } else if !s.corner_tangents.is_empty() {
                    order.map(|j| tangent(s.corner_tangents[k][j]))
                } else {
                    [Vec4::ZERO; 3]
                });
            }
            let p = v.map(|i| s.world_positions[i]);
            let flat = triangle_normal(&p).normalize_or_zero();
            let n = if has_normals {
                v.map(|i| {
                    let n = s.world_normals[i];
                    if n == Vec3::ZERO {
                        flat
                    } else {
                        n
                    }
                })
            } else {
                [flat; 3]
            };
            let uv = if has_uvs {
                v.map(|i| Vec2::from_array(s.texcoords[i]))
            } else {
                [Vec2::ZERO; 3]
            };
            scene.positions.push(p);
            scene.normals.push(n);
            scene.texcoords.push(uv);
            scene.material_ids.push(material);
        }
        debug_assert!(scene.tangents.is_empty() || scene.tangents.len() == first + count);
        Ok(())
    }
}

/// Before appending triangles `first..`: an optional per-triangle array (empty while no
/// primitive had the attribute) that this primitive has is filled with `default` for the
/// triangles before it.
fn start_optional<T: Copy>(v: &mut Vec<T>, has: bool, first: usize, default: T) {
    if has && v.is_empty() {
        v.resize(first, default);
    }
}
