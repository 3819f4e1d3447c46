//! The glTF loader and the built-in scenes, checked against known values.
//!
//! Sample models are copies in tests/data/ (licences in tests/data/LICENSES.md); the hand-made
//! fixtures in tests/data/fixtures/ are written by tests/data/make_fixtures.py. Where a value is
//! hard to state by hand (transformed vertices of real models), it is compared against an
//! independent reading with the `gltf` crate's own accessor reader and transforms.

use glam::{Mat4, Vec2, Vec3, Vec4};
use pathlab::geometry::{triangle_area, triangle_normal};
use pathlab::scene::builtin::{
    cornell_box, furnace_expected, furnace_sphere, plane_under_rect_light, polygon_irradiance,
    rect_light_irradiance, RectLightSetup,
};
use pathlab::scene::gltf::{load, load_slice};
use pathlab::scene::{LoadError, Material, PunctualKind, Scene, TextureRef};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(rel)
}

fn load_data(rel: &str) -> Scene {
    let path = data(rel);
    load(&path).unwrap_or_else(|e| panic!("{}: {e:#}", path.display()))
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// The triangles of `rel` read independently with the `gltf` crate: every TRIANGLES primitive of
/// every mesh node of the default scene, positions transformed by the node's world matrix.
fn reference_triangles(rel: &str) -> Vec<[Vec3; 3]> {
    let (doc, buffers, _) = gltf::import(data(rel)).expect("gltf crate import");
    let mut out = Vec::new();
    fn walk(
        node: gltf::Node,
        parent: Mat4,
        buffers: &[gltf::buffer::Data],
        out: &mut Vec<[Vec3; 3]>,
    ) {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        let flip = Mat4::determinant(&world) < 0.0;
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
                let r = prim.reader(|b| Some(&buffers[b.index()]));
                let pos: Vec<Vec3> = r
                    .read_positions()
                    .unwrap()
                    .map(|p| world.transform_point3(Vec3::from_array(p)))
                    .collect();
                let idx: Vec<u32> = match r.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..pos.len() as u32).collect(),
                };
                for t in idx.chunks_exact(3) {
                    let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
                    out.push(if flip {
                        [pos[a], pos[c], pos[b]]
                    } else {
                        [pos[a], pos[b], pos[c]]
                    });
                }
            }
        }
        for c in node.children() {
            walk(c, world, buffers, out);
        }
    }
    let scene = doc.default_scene().or_else(|| doc.scenes().next()).unwrap();
    for n in scene.nodes() {
        walk(n, Mat4::IDENTITY, &buffers, &mut out);
    }
    out
}

/// Both triangle lists hold the same triangles (same vertex order) up to `tol`, as multisets.
fn assert_same_triangles(ours: &[[Vec3; 3]], reference: &[[Vec3; 3]], tol: f32) {
    assert_eq!(ours.len(), reference.len(), "triangle count");
    let key = |t: &[Vec3; 3]| {
        let q = |v: Vec3| (v / tol / 4.0).round().as_ivec3().to_array();
        [q(t[0]), q(t[1]), q(t[2])]
    };
    let mut counts: HashMap<[[i32; 3]; 3], i64> = HashMap::new();
    for t in reference {
        *counts.entry(key(t)).or_default() += 1;
    }
    let mut unmatched = Vec::new();
    for t in ours {
        match counts.get_mut(&key(t)) {
            Some(c) if *c > 0 => *c -= 1,
            _ => unmatched.push(*t),
        }
    }
    // Quantisation can split a vertex that sits on a cell boundary; fall back to a direct search.
    let mut rest: Vec<[Vec3; 3]> = reference
        .iter()
        .filter(|t| counts.get(&key(t)).copied().unwrap_or(0) > 0)
        .copied()
        .collect();
    for t in unmatched {
        let i = rest
            .iter()
            .position(|r| (0..3).all(|k| close(r[k], t[k], tol)))
            .unwrap_or_else(|| panic!("triangle {t:?} has no match in the reference"));
        rest.swap_remove(i);
    }
}

// ---------------------------------------------------------------------------------------------
// Sample models
// ---------------------------------------------------------------------------------------------

#[test]
fn triangle_indexed_and_not() {
    for rel in [
        "Triangle/glTF-Embedded/Triangle.gltf",
        "TriangleWithoutIndices/glTF-Embedded/TriangleWithoutIndices.gltf",
    ] {
        let s = load_data(rel);
        assert_eq!(s.triangle_count(), 1, "{rel}");
        assert_eq!(
            s.positions[0],
            [Vec3::ZERO, Vec3::X, Vec3::Y],
            "{rel}: vertices in file order"
        );
        // No NORMAL: flat normals from the CCW winding; no TEXCOORD_0: zeros.
        assert_eq!(s.normals[0], [Vec3::Z; 3], "{rel}");
        assert_eq!(s.texcoords[0], [Vec2::ZERO; 3], "{rel}");
        // No material: the default one, appended once.
        assert_eq!(s.materials, vec![Material::default()], "{rel}");
        assert_eq!(s.material_ids, vec![0], "{rel}");
        assert!(s.cameras.is_empty() && s.area_lights.is_empty(), "{rel}");
        assert!(s.name.ends_with(rel), "name {} should be the path", s.name);
        assert!(s.warnings.is_empty(), "{rel}: {:?}", s.warnings);
    }
}

#[test]
fn simple_meshes_two_instances_of_one_mesh() {
    let s = load_data("SimpleMeshes/glTF-Embedded/SimpleMeshes.gltf");
    assert_eq!(s.triangle_count(), 2);
    let base = [Vec3::ZERO, Vec3::X, Vec3::Y];
    assert_eq!(s.positions[0], base);
    // The second node translates by +1 in x.
    assert_eq!(s.positions[1], base.map(|p| p + Vec3::X));
    for n in s.normals.iter().flatten() {
        assert!(close(*n, Vec3::Z, 1e-6), "stored normal {n}");
    }
}

#[test]
fn box_matrix_transform_and_material() {
    let s = load_data("Box/glTF-Embedded/Box.gltf");
    assert_eq!(s.triangle_count(), 12);
    let b = s.bounds();
    assert!(close(b.min, Vec3::splat(-0.5), 1e-6) && close(b.max, Vec3::splat(0.5), 1e-6));
    assert_eq!(s.materials.len(), 1, "Red only; no default needed");
    let red = &s.materials[0];
    assert_eq!(red.name.as_deref(), Some("Red"));
    assert!(
        (red.base_color - Vec4::new(0.8, 0.0, 0.0, 1.0))
            .abs()
            .max_element()
            < 1e-6
    );
    assert_eq!((red.metallic, red.roughness), (0.0, 1.0));
    assert!(!red.double_sided && red.emission == Vec3::ZERO);
    // The parent's matrix maps (x, y, z) to (x, z, −y) (Z-up to Y-up).
    assert_same_triangles(
        &s.positions,
        &reference_triangles("Box/glTF-Embedded/Box.gltf"),
        1e-6,
    );
    // Outward normals agree with the CCW winding on every face, and are unit.
    for (p, n) in s.positions.iter().zip(&s.normals) {
        let g = triangle_normal(p).normalize();
        for v in n {
            assert!((v.length() - 1.0).abs() < 1e-5);
            assert!(close(*v, g, 1e-5), "normal {v} vs geometric {g}");
        }
        // Outward: the face centre lies along the normal from the box centre.
        assert!(g.dot((p[0] + p[1] + p[2]) / 3.0) > 0.0);
    }
}

#[test]
fn box_glb_and_interleaved_match_box_gltf() {
    let gltf = load_data("Box/glTF-Embedded/Box.gltf");
    let glb = load_data("Box/glTF-Binary/Box.glb");
    assert_eq!(gltf.positions, glb.positions);
    assert_eq!(gltf.normals, glb.normals);
    assert_eq!(gltf.materials, glb.materials);
    // BoxInterleaved: POSITION and NORMAL interleaved with byteStride 24.
    let inter = load_data("BoxInterleaved/glTF-Embedded/BoxInterleaved.gltf");
    assert_eq!(inter.triangle_count(), 12);
    assert_same_triangles(&inter.positions, &gltf.positions, 1e-6);
    for (p, n) in inter.positions.iter().zip(&inter.normals) {
        assert!(close(n[0], triangle_normal(p).normalize(), 1e-5));
    }
}

#[test]
fn external_buffer_and_texture_reference() {
    // Cube.gltf reads Cube.bin beside it; its textures are only referenced (not decoded).
    let s = load_data("Cube/glTF/Cube.gltf");
    assert_eq!(s.triangle_count(), 12);
    let b = s.bounds();
    assert!(close(b.min, Vec3::splat(-1.0), 1e-5) && close(b.max, Vec3::splat(1.0), 1e-5));
    assert_eq!(s.textures.len(), 2);
    assert_eq!(s.textures[0].uri.as_deref(), Some("Cube_BaseColor.png"));
    assert_eq!(s.materials[0].base_color_texture, Some(TextureRef::new(0)));
    // TEXCOORD_0 kept: the accessor's min/max say the cube's UVs span [-1, 1]².
    let uvs: Vec<Vec2> = s.texcoords.iter().flatten().copied().collect();
    let lo = uvs.iter().fold(Vec2::INFINITY, |a, &b| a.min(b));
    let hi = uvs.iter().fold(Vec2::NEG_INFINITY, |a, &b| a.max(b));
    assert!((lo - Vec2::splat(-1.0)).abs().max_element() < 1e-6, "{lo}");
    assert!((hi - Vec2::splat(1.0)).abs().max_element() < 1e-6, "{hi}");
}

#[test]
fn texture_coordinate_test_u8_indices() {
    let s = load_data("TextureCoordinateTest/glTF-Embedded/TextureCoordinateTest.gltf");
    assert_eq!(s.triangle_count(), 10);
    assert_eq!(s.materials.len(), 5);
    let back = &s.materials[0];
    assert_eq!(back.name.as_deref(), Some("BackPlaneMat"));
    assert!(back.double_sided && back.base_color_texture.is_none());
    for m in &s.materials[1..] {
        assert_eq!(m.base_color_texture.map(|t| t.texture), Some(0));
    }
    // The four textured quads carry TEXCOORD_0 in [0, 1]; the back plane (no TEXCOORD_0) zeros.
    let textured: Vec<Vec2> = s
        .texcoords
        .iter()
        .zip(&s.material_ids)
        .filter(|(_, &m)| m != 0)
        .flat_map(|(t, _)| t.iter().copied())
        .collect();
    assert_eq!(textured.len(), 8 * 3);
    // The four quads tile the texture's corners: UVs span [0, 1]² (accessor min/max).
    let lo = textured.iter().fold(Vec2::INFINITY, |a, &b| a.min(b));
    let hi = textured.iter().fold(Vec2::NEG_INFINITY, |a, &b| a.max(b));
    assert!(lo.abs().max_element() < 1e-6 && (hi - Vec2::ONE).abs().max_element() < 1e-6);
    assert!(textured
        .iter()
        .any(|t| (*t - Vec2::new(0.6, 0.4)).length() < 1e-6));
    for (t, &m) in s.texcoords.iter().zip(&s.material_ids) {
        if m == 0 {
            assert_eq!(*t, [Vec2::ZERO; 3]);
        }
    }
}

#[test]
fn cameras_perspective_kept_orthographic_skipped() {
    let s = load_data("Cameras/glTF-Embedded/Cameras.gltf");
    assert_eq!(s.triangle_count(), 2);
    assert_eq!(
        s.cameras.len(),
        1,
        "only the perspective camera is renderable"
    );
    let c = &s.cameras[0];
    assert!((c.yfov - 0.7).abs() < 1e-6);
    assert_eq!(c.aspect_ratio, Some(1.0));
    assert!((c.znear - 0.01).abs() < 1e-7);
    assert!(close(c.position, Vec3::new(0.5, 0.5, 3.0), 1e-6));
    assert!(close(c.forward, Vec3::NEG_Z, 1e-6) && close(c.up, Vec3::Y, 1e-6));
    assert!(close(c.right(), Vec3::X, 1e-6));
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("cameras[1]") && w.contains("orthographic")),
        "{:?}",
        s.warnings
    );
    assert_eq!(s.camera(Some(0)).unwrap(), *c);
    assert_eq!(s.camera(None).unwrap(), *c);
    match s.camera(Some(1)) {
        Err(LoadError::NoSuchCamera {
            index: 1, count: 1, ..
        }) => {}
        other => panic!("expected NoSuchCamera, got {other:?}"),
    }
    // The mesh node's quaternion (−45° about X) is applied, against the gltf crate's matrix.
    assert_same_triangles(
        &s.positions,
        &reference_triangles("Cameras/glTF-Embedded/Cameras.gltf"),
        1e-6,
    );
}

#[test]
fn emissive_strength_multiplied_in() {
    let s = load_data("EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb");
    assert_eq!(s.triangle_count(), 90);
    let factor = Vec3::new(0.1, 0.5, 0.9);
    for (name, strength) in [
        ("Emit1", 1.0),
        ("Emit2", 2.0),
        ("Emit4", 4.0),
        ("Emit8", 8.0),
        ("Emit16", 16.0),
    ] {
        let m = s
            .materials
            .iter()
            .find(|m| m.name.as_deref() == Some(name))
            .unwrap();
        assert!(
            close(m.emission, factor * strength, 1e-5),
            "{name}: {}",
            m.emission
        );
    }
    let backdrop = s
        .materials
        .iter()
        .find(|m| m.name.as_deref() == Some("FlatBackdrop"))
        .unwrap();
    assert_eq!(backdrop.emission, Vec3::ZERO);
    // Five emissive cubes of 12 triangles become area lights; the 2×2 m backdrop does not.
    assert_eq!(s.area_lights.len(), 5 * 12);
    let cube_power: Vec<f32> = ["Emit1", "Emit16"]
        .iter()
        .map(|n| {
            let id = s
                .materials
                .iter()
                .position(|m| m.name.as_deref() == Some(*n))
                .unwrap() as u32;
            s.area_lights
                .iter()
                .filter(|l| s.material_ids[l.triangle as usize] == id)
                .map(|l| l.power)
                .sum()
        })
        .collect();
    assert!((cube_power[1] / cube_power[0] - 16.0).abs() < 1e-3);
}

#[test]
fn negative_scale_keeps_front_faces() {
    let s = load_data("NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb");
    // Table of the samples README: 7,724 triangles drawn.
    assert_eq!(s.triangle_count(), 7724);
    // Under a mirroring world matrix the loader swaps two vertices, so the CCW geometric normal
    // still agrees with the (inverse-transpose transformed) stored normals.
    let mut checked = 0;
    for (p, n) in s.positions.iter().zip(&s.normals) {
        let g = triangle_normal(p);
        if g.length() < 1e-9 {
            continue;
        }
        let mean = n[0] + n[1] + n[2];
        assert!(
            g.dot(mean) > 0.0,
            "triangle {p:?}: geometric {g} disagrees with stored {n:?}"
        );
        checked += 1;
    }
    assert!(checked > 7000, "{checked}");
    assert_same_triangles(
        &s.positions,
        &reference_triangles("NegativeScaleTest/glTF-Binary/NegativeScaleTest.glb"),
        1e-5,
    );
}

#[test]
fn orientation_test_trs_and_matrix_nodes() {
    let rel = "OrientationTest/glTF-Embedded/OrientationTest.gltf";
    let s = load_data(rel);
    assert_eq!(s.triangle_count(), 524);
    assert_eq!(s.materials.len(), 7);
    assert_same_triangles(&s.positions, &reference_triangles(rel), 1e-5);
    for (p, n) in s.positions.iter().zip(&s.normals) {
        let g = triangle_normal(p);
        if g.length() > 1e-9 {
            assert!(g.dot(n[0] + n[1] + n[2]) > 0.0);
        }
    }
}

/// The Khronos sample with a million triangles (a copy in tests/data, CC0): every triangle, normal
/// and material id loads (the load time is printed, not asserted: timing is `bench`'s business).
#[test]
fn big_sample_loads_every_triangle() {
    let path = data("MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb");
    let start = std::time::Instant::now();
    let s = load(&path).unwrap();
    let seconds = start.elapsed().as_secs_f64();
    eprintln!(
        "MetalRoughSpheresNoTextures: {} triangles in {:.3} s",
        s.triangle_count(),
        seconds
    );
    assert_eq!(s.triangle_count(), 1_040_409);
    assert_eq!(s.normals.len(), s.triangle_count());
    assert_eq!(s.material_ids.len(), s.triangle_count());
}

// ---------------------------------------------------------------------------------------------
// Hand-made fixtures
// ---------------------------------------------------------------------------------------------

#[test]
fn punctual_lights_in_world_space() {
    let s = load_data("fixtures/lights.gltf");
    assert_eq!(s.punctual_lights.len(), 3);
    let by_name = |n: &str| {
        s.punctual_lights
            .iter()
            .find(|l| l.name.as_deref() == Some(n))
            .unwrap()
    };
    // Parent: translate (10, 0, 0) · rotate 90° about +Y · scale 2.
    let point = by_name("bulb");
    assert_eq!(point.kind, PunctualKind::Point);
    assert!(close(point.position, Vec3::new(10.0, 4.0, 0.0), 1e-5));
    assert!(close(point.intensity, Vec3::new(100.0, 50.0, 25.0), 1e-5));
    assert_eq!(point.range, None);

    let spot = by_name("spot");
    assert_eq!(
        spot.kind,
        PunctualKind::Spot {
            inner_cone_angle: 0.1,
            outer_cone_angle: 0.5
        }
    );
    assert!(
        close(spot.position, Vec3::new(10.0, 0.0, -2.0), 1e-5),
        "{}",
        spot.position
    );
    assert!(
        close(spot.direction, Vec3::NEG_Y, 1e-5),
        "{}",
        spot.direction
    );
    assert!(close(spot.intensity, Vec3::splat(20.0), 1e-5));
    assert_eq!(spot.range, Some(5.0));

    let sun = by_name("sun");
    assert_eq!(sun.kind, PunctualKind::Directional);
    assert!(close(sun.direction, Vec3::NEG_X, 1e-5), "{}", sun.direction);
    assert!(
        (sun.direction.length() - 1.0).abs() < 1e-6,
        "unit despite the scale of 2"
    );
    assert!(close(sun.intensity, Vec3::splat(3.0), 1e-6));
}

#[test]
fn strips_and_fans_converted() {
    let s = load_data("fixtures/strips-fans.gltf");
    assert_eq!(s.triangle_count(), 8, "4 strip + 4 fan triangles");
    // Strip triangle i is (v_i, v_{i+1+i%2}, v_{i+2-i%2}).
    let v = |x: f32, y: f32| Vec3::new(x, y, 0.0);
    assert_eq!(s.positions[0], [v(0.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)]);
    assert_eq!(s.positions[1], [v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)]);
    assert_eq!(s.positions[2], [v(0.0, 1.0), v(1.0, 1.0), v(0.0, 2.0)]);
    assert_eq!(s.positions[3], [v(1.0, 1.0), v(1.0, 2.0), v(0.0, 2.0)]);
    // Fan triangle i is (v_{i+1}, v_{i+2}, v_0), centre v_0 = (3, 0).
    assert_eq!(s.positions[4], [v(4.0, 0.0), v(3.7, 0.7), v(3.0, 0.0)]);
    assert_eq!(s.positions[7], [v(2.3, 0.7), v(2.0, 0.0), v(3.0, 0.0)]);
    for p in &s.positions {
        let g = triangle_normal(p);
        assert!(g.z > 0.0, "all face +Z: {p:?}");
    }
    let warned = |needle: &str| s.warnings.iter().any(|w| w.contains(needle));
    assert!(
        warned("meshes[0].primitives[2]: mode POINTS"),
        "{:?}",
        s.warnings
    );
    assert!(
        warned("meshes[0].primitives[3]: mode LINES"),
        "{:?}",
        s.warnings
    );
    assert!(
        warned("meshes[1] (\"just points\") has no triangles"),
        "{:?}",
        s.warnings
    );
}

#[test]
fn sparse_accessors() {
    let s = load_data("fixtures/sparse.gltf");
    assert_eq!(s.triangle_count(), 2);
    let tri = [Vec3::ZERO, Vec3::X, Vec3::Y];
    assert_eq!(s.positions[0], tri, "vertex 2 replaced by the sparse entry");
    assert_eq!(
        s.positions[1],
        tri.map(|p| p + Vec3::new(0.0, 0.0, 5.0)),
        "zeros plus sparse entries, moved by the node"
    );
}

#[test]
fn load_slice_names_and_base_dir() {
    let path = data("Cube/glTF/Cube.gltf");
    let bytes = std::fs::read(&path).unwrap();
    let s = load_slice(&bytes, "my cube", Some(path.parent().unwrap())).unwrap();
    assert_eq!(s.name, "my cube");
    assert_eq!(s.triangle_count(), 12);
    // A UTF-8 byte order mark before the JSON is tolerated.
    let triangle = std::fs::read(data("Triangle/glTF-Embedded/Triangle.gltf")).unwrap();
    let with_bom = [&b"\xEF\xBB\xBF"[..], &triangle].concat();
    assert_eq!(
        load_slice(&with_bom, "bom", None).unwrap().triangle_count(),
        1
    );
    // Without a base directory an external buffer cannot be resolved.
    let err = load_slice(&bytes, "my cube", None).unwrap_err().to_string();
    assert!(err.contains("my cube") && err.contains("buffers[0]") && err.contains("Cube.bin"));
}

// ---------------------------------------------------------------------------------------------
// Built-in scenes
// ---------------------------------------------------------------------------------------------

#[test]
fn cornell_box_builtin() {
    let s = cornell_box();
    assert_eq!(s.name, "cornell-box (built-in)");
    assert_eq!(s.triangle_count(), 32);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let b = s.bounds();
    assert!(close(b.min, Vec3::ZERO, 1e-6));
    assert!(close(b.max, Vec3::new(5.56, 5.488, 5.592), 1e-5));

    // The light: two triangles facing down, 1.30 × 1.05, radiance (17, 12, 4), single-sided.
    assert_eq!(s.area_lights.len(), 2);
    let area: f32 = s.area_lights.iter().map(|l| l.area).sum();
    assert!((area - 1.30 * 1.05).abs() < 1e-4, "light area {area}");
    for l in &s.area_lights {
        let p = &s.positions[l.triangle as usize];
        let n = triangle_normal(p).normalize();
        assert!(close(n, Vec3::NEG_Y, 1e-6), "light faces down: {n}");
        assert!(
            close(l.emission, Vec3::new(17.0, 12.0, 4.0), 1e-4),
            "{}",
            l.emission
        );
        assert!(!l.two_sided);
        assert!(p.iter().all(|v| (v.y - 5.487).abs() < 1e-5));
    }

    // Every wall faces the inside: its front normal points toward the box centre; block faces
    // point away from their block. Materials by name.
    let centre = Vec3::new(2.78, 2.744, 2.796);
    let mat = |name: &str| {
        s.materials
            .iter()
            .position(|m| m.name.as_deref() == Some(name))
            .unwrap() as u32
    };
    let (white, red, green) = (mat("white"), mat("red"), mat("green"));
    assert!(close(
        s.materials[red as usize].base_color.truncate(),
        Vec3::new(0.63, 0.065, 0.05),
        1e-6
    ));
    assert!(close(
        s.materials[green as usize].base_color.truncate(),
        Vec3::new(0.14, 0.45, 0.091),
        1e-6
    ));
    assert!(close(
        s.materials[white as usize].base_color.truncate(),
        Vec3::new(0.725, 0.71, 0.68),
        1e-6
    ));
    let mut wall_area = 0.0;
    let mut per_material: HashMap<u32, usize> = HashMap::new();
    for (p, &m) in s.positions.iter().zip(&s.material_ids) {
        *per_material.entry(m).or_default() += 1;
        let n = triangle_normal(p).normalize();
        let c = (p[0] + p[1] + p[2]) / 3.0;
        let on_wall = [c.x, c.y, c.z]
            .iter()
            .zip([5.56, 5.488, 5.592])
            .any(|(&v, hi)| v.abs() < 1e-5 || (v - hi).abs() < 1e-5);
        if on_wall {
            assert!(n.dot(centre - c) > 0.0, "wall triangle {p:?} faces outward");
            wall_area += triangle_area(p);
        }
    }
    assert_eq!(per_material[&red], 2);
    assert_eq!(per_material[&green], 2);
    assert_eq!(
        per_material[&white],
        6 + 10 + 10,
        "floor/ceiling/back + two blocks"
    );
    let expected_walls = 2.0 * (5.56 * 5.592) + 5.56 * 5.488 + 2.0 * (5.488 * 5.592);
    assert!((wall_area - expected_walls).abs() < 1e-3, "{wall_area}");

    // The camera looks into the open side (z = 0) along +Z, upright.
    let cam = s.camera(None).unwrap();
    assert!(close(cam.position, Vec3::new(2.78, 2.73, -8.0), 1e-5));
    assert!(close(cam.forward, Vec3::Z, 1e-5) && close(cam.up, Vec3::Y, 1e-5));
    // Seen from the camera the red wall (x = 5.56) is on the left: right = −X.
    assert!(close(cam.right(), Vec3::NEG_X, 1e-5));
    assert!((cam.yfov - 2.0 * (12.5f32 / 35.0).atan()).abs() < 1e-5);
}

#[test]
fn furnace_sphere_closed_and_inward() {
    for n in [0, 2, 3] {
        let s = furnace_sphere(0.5, 2.0, n);
        assert_eq!(s.triangle_count(), 20 * 4usize.pow(n));
        assert_eq!(s.area_lights.len(), s.triangle_count());
        assert!(s
            .area_lights
            .iter()
            .all(|l| !l.two_sided && l.emission == Vec3::splat(2.0)));
        assert_eq!(s.materials[0].base_color.truncate(), Vec3::splat(0.5));
        assert_eq!(s.materials[0].metallic, 0.0);
        // Every face points inward.
        for p in &s.positions {
            let c = (p[0] + p[1] + p[2]) / 3.0;
            assert!(triangle_normal(p).dot(c) < 0.0);
            for v in p {
                assert!((v.length() - 1.0).abs() < 1e-6);
            }
        }
        // Closed and consistently oriented: each directed edge appears exactly once and its
        // reverse exactly once.
        let key = |v: Vec3| (v * 1e5).round().as_ivec3().to_array();
        let mut edges: HashMap<([i32; 3], [i32; 3]), u32> = HashMap::new();
        for p in &s.positions {
            for k in 0..3 {
                *edges.entry((key(p[k]), key(p[(k + 1) % 3]))).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1);
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge without its twin");
        }
        let cam = s.camera(None).unwrap();
        assert_eq!(cam.position, Vec3::ZERO);
    }
    assert!((furnace_expected(0.5, 2.0, 1) - 2.0).abs() < 1e-6);
    assert!((furnace_expected(0.5, 2.0, 3) - 2.0 * 1.75).abs() < 1e-6);
    assert!((furnace_expected(1.0, 2.0, 4) - 8.0).abs() < 1e-6);
}

/// Brute-force irradiance from a planar polygon by stratified area sampling: `side × side`
/// jittered samples over the polygon's bounding parallelogram `origin + u e1 + v e2` (u, v in
/// [0, 1]), keeping those inside `inside`. The integrand is L cosθ cosθ' / r², with the
/// polygon emitting from its front (normal `front`) only.
fn brute_force_irradiance(
    x: Vec3,
    n: Vec3,
    (origin, e1, e2): (Vec3, Vec3, Vec3),
    inside: impl Fn(f64, f64) -> bool,
    radiance: f64,
    side: usize,
) -> f64 {
    let (x, n) = (x.as_dvec3(), n.as_dvec3().normalize());
    let (o, e1, e2) = (origin.as_dvec3(), e1.as_dvec3(), e2.as_dvec3());
    let normal = e1.cross(e2);
    let d_area = normal.length() / (side * side) as f64;
    let front = normal.normalize();
    // A fixed-seed xorshift for the jitter.
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut rand = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut sum = 0.0;
    for i in 0..side {
        for j in 0..side {
            let u = (i as f64 + rand()) / side as f64;
            let v = (j as f64 + rand()) / side as f64;
            if !inside(u, v) {
                continue;
            }
            let y = o + e1 * u + e2 * v;
            let d = y - x;
            let r2 = d.length_squared();
            let w = d / r2.sqrt();
            let cos_x = n.dot(w).max(0.0);
            let cos_y = (-front.dot(w)).max(0.0);
            sum += cos_x * cos_y / r2;
        }
    }
    radiance * sum * d_area
}

#[test]
fn polygon_irradiance_matches_brute_force() {
    let setup = RectLightSetup::default();
    let corners = setup.light_corners();
    let (e1, e2) = (corners[1] - corners[0], corners[3] - corners[0]);
    assert!(e1.cross(e2).y < 0.0, "corners CCW seen from below");
    let rect = |_: f64, _: f64| true;
    let cases: Vec<(&str, Vec3, Vec3)> = vec![
        ("under the centre", Vec3::ZERO, Vec3::Y),
        ("off to the side", Vec3::new(1.3, 0.0, -0.4), Vec3::Y),
        (
            "tilted receiver",
            Vec3::new(0.2, 0.0, 0.1),
            Vec3::new(0.3, 1.0, -0.2),
        ),
        // Half the light below this receiver's horizon: the polygon must be clipped.
        ("clipped by the horizon", Vec3::new(0.0, 0.5, 0.0), Vec3::X),
    ];
    for (what, x, n) in cases {
        let closed = polygon_irradiance(x, n, &corners, setup.radiance) as f64;
        let brute = brute_force_irradiance(
            x,
            n,
            (corners[0], e1, e2),
            rect,
            setup.radiance as f64,
            1000,
        );
        let rel = (closed - brute).abs() / brute;
        eprintln!("{what}: closed form {closed:.6}, brute force {brute:.6}, rel {rel:.1e}");
        assert!(
            rel < 1e-3,
            "{what}: closed form {closed}, brute force {brute}, rel {rel:.2e}"
        );
    }
    // A triangle (the half u + v ≤ 1 of a tilted parallelogram), front facing the receiver.
    let (a, b, c) = (
        Vec3::new(-0.5, 1.0, -0.5),
        Vec3::new(0.7, 1.4, -0.3),
        Vec3::new(-0.2, 0.8, 0.9),
    );
    let tri = if triangle_normal(&[a, b, c]).dot(Vec3::ZERO - a) > 0.0 {
        [a, b, c]
    } else {
        [a, c, b]
    };
    let closed = polygon_irradiance(Vec3::ZERO, Vec3::Y, &tri, 3.0) as f64;
    let brute = brute_force_irradiance(
        Vec3::ZERO,
        Vec3::Y,
        (tri[0], tri[1] - tri[0], tri[2] - tri[0]),
        |u, v| u + v <= 1.0,
        3.0,
        1400,
    );
    assert!(
        (closed - brute).abs() / brute < 1e-3,
        "triangle: {closed} vs {brute}"
    );
    // One-sided: seen from behind, nothing.
    let reversed = [corners[0], corners[3], corners[2], corners[1]];
    assert_eq!(
        polygon_irradiance(Vec3::ZERO, Vec3::Y, &reversed, 10.0),
        0.0
    );
    // A receiver facing away sees nothing either.
    assert_eq!(
        polygon_irradiance(Vec3::ZERO, Vec3::NEG_Y, &corners, 10.0),
        0.0
    );
}

#[test]
fn rect_light_scene_and_known_irradiance() {
    let setup = RectLightSetup::default();
    let s = plane_under_rect_light(&setup);
    assert_eq!(s.triangle_count(), 4);
    assert_eq!(s.area_lights.len(), 2);
    for l in &s.area_lights {
        let n = triangle_normal(&s.positions[l.triangle as usize]).normalize();
        assert!(close(n, Vec3::NEG_Y, 1e-6), "light faces the plane");
        assert_eq!(l.emission, Vec3::splat(10.0));
    }
    let plane_n = triangle_normal(&s.positions[0]).normalize();
    assert!(close(plane_n, Vec3::Y, 1e-6));
    let cam = s.camera(None).unwrap();
    assert!(close(cam.position, Vec3::new(0.0, 0.5, 0.0), 1e-6));
    assert!(close(cam.forward, Vec3::NEG_Y, 1e-6));
    // Directly under the centre of a square of side a at height h, each of the four edges
    // subtends Θ = 2 atan t with n · γ̂ = t, t = a/√(a² + 4h²), so E = 4 L t atan t
    // (a unit square at h = 1: t = 1/√5, E ≈ 0.752 L).
    let t = 1.0f64 / 5f64.sqrt();
    let expected = 4.0 * 10.0 * t * t.atan();
    let got = rect_light_irradiance(&setup, Vec3::ZERO) as f64;
    assert!(
        (got - expected).abs() / expected < 1e-5,
        "{got} vs {expected}"
    );
}
