//! Malformed scene files: each must give a clear error naming the file and the glTF element at
//! fault, never a panic, both from the library and from `pathlab info`.
//!
//! The files live in tests/data/bad/, written by tests/data/make_fixtures.py; each is broken in
//! exactly one way.

use pathlab::scene::gltf::{load, load_slice};
use pathlab::scene::LoadError;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bad(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/bad")
        .join(name)
}

/// Each bad file and the substrings its error message must contain (besides the file name).
const CASES: &[(&str, &[&str])] = &[
    ("does-not-exist.gltf", &["cannot read the file"]),
    (
        "random-bytes.glb",
        &["not a valid glTF", "neither a GLB container"],
    ),
    (
        "not-gltf.json",
        &["does not describe a glTF asset", "asset"],
    ),
    ("gltf-version-1.gltf", &["asset.version", "1.0"]),
    ("truncated.glb", &["GLB header", "1664", "1000"]),
    ("truncated-chunk.glb", &["GLB chunk 1 (BIN)", "truncated"]),
    ("glb-version-1.glb", &["GLB header", "version 1"]),
    ("tiny.glb", &["GLB header"]),
    ("missing-buffer.gltf", &["buffers[0]", "no-such-buffer.bin"]),
    ("bad-uri-escape.gltf", &["buffers[0]", "buffer%ZZ.bin"]),
    ("bad-base64.gltf", &["buffers[0]", "base64"]),
    ("short-buffer.gltf", &["buffers[0]", "byteLength"]),
    (
        "view-out-of-buffer.gltf",
        &["bufferViews[0]", "outside buffers[0]"],
    ),
    (
        "accessor-out-of-bounds.gltf",
        &["accessors[0]", "bufferViews[0]"],
    ),
    ("huge-count.gltf", &["accessors[0]", "2147483648"]),
    ("huge-unbacked.gltf", &["accessors[2]", "2147483648"]),
    (
        "index-out-of-range.gltf",
        &[
            "meshes[0].primitives[0]",
            "accessors[1]",
            "is 7",
            "vertex count 3",
        ],
    ),
    (
        "nan-position.gltf",
        &["meshes[0].primitives[0]", "accessors[0]", "NaN"],
    ),
    (
        "inf-position.gltf",
        &["meshes[0].primitives[0]", "accessors[0]", "inf"],
    ),
    ("node-cycle.gltf", &["nodes[0]", "nodes[1]", "cycle"]),
    ("node-own-child.gltf", &["nodes[0]", "cycle"]),
    (
        "node-two-parents.gltf",
        &["nodes[1]", "nodes[2]", "nodes[3]"],
    ),
    ("no-triangles.gltf", &["no triangles"]),
    (
        "position-reference.gltf",
        &["meshes[0].primitives[0]", "accessors[5]"],
    ),
    ("position-type.gltf", &["accessors[0]", "VEC2"]),
    ("index-type.gltf", &["accessors[1]", "indices"]),
    (
        "camera-without-perspective.gltf",
        &["cameras[0]", "perspective"],
    ),
];

#[test]
fn every_bad_file_is_a_clear_error() {
    for &(name, needles) in CASES {
        let path = bad(name);
        if name != "does-not-exist.gltf" {
            assert!(
                path.exists(),
                "fixture {name} missing: run tests/data/make_fixtures.py"
            );
        }
        // Absurd declared sizes are refused from the counts, before any allocation of that size
        // (which would abort this test binary, not return).
        let result = load(&path);
        let err = match result {
            Ok(s) => panic!(
                "{name}: loaded ({} triangles) instead of failing",
                s.triangle_count()
            ),
            Err(e) => e,
        };
        let message = format!("{err:#}");
        assert!(
            message.contains(name),
            "{name}: message does not name the file: {message}"
        );
        for needle in needles {
            assert!(
                message.contains(needle),
                "{name}: message lacks {needle:?}: {message}"
            );
        }
        assert!(
            !message.contains("internal error"),
            "{name} reached the panic guard: {message}"
        );
    }
}

#[test]
fn error_variants() {
    assert!(matches!(
        load(&bad("does-not-exist.gltf")),
        Err(LoadError::Io { .. })
    ));
    assert!(matches!(
        load(&bad("not-gltf.json")),
        Err(LoadError::Format { .. })
    ));
    assert!(matches!(
        load(&bad("no-triangles.gltf")),
        Err(LoadError::NoTriangles { .. })
    ));
    match load(&bad("node-cycle.gltf")) {
        Err(LoadError::Element { element, .. }) => assert!(element.starts_with("nodes[")),
        other => panic!("{other:?}"),
    }
    match load(&bad("nan-position.gltf")) {
        Err(LoadError::Element {
            element, message, ..
        }) => {
            assert_eq!(element, "meshes[0].primitives[0]");
            assert!(message.contains("accessors[0]") && message.contains("element 2"));
        }
        other => panic!("{other:?}"),
    }
}

/// Cuts and corrupts real files at many places: every result must be `Ok` or an ordinary
/// error, never a panic caught by the loader's last guard.
#[test]
fn truncated_and_corrupted_samples_never_panic() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for rel in [
        "Box/glTF-Binary/Box.glb",
        "Triangle/glTF-Embedded/Triangle.gltf",
        "fixtures/sparse.gltf",
    ] {
        let bytes = std::fs::read(data.join(rel)).unwrap();
        let check = |variant: &[u8], what: &str| {
            if let Err(e) = load_slice(variant, rel, None) {
                let m = format!("{e:#}");
                assert!(!m.contains("internal error"), "{rel} {what}: {m}");
                assert!(m.contains(rel), "{rel} {what}: {m}");
            }
        };
        for cut in (0..bytes.len()).step_by(3) {
            check(&bytes[..cut], &format!("cut at {cut}"));
        }
        // Overwrite each byte in turn with a digit, then with 0xFF (GLB length fields, JSON
        // numbers, base64 payloads all get hit).
        for at in (0..bytes.len()).step_by(5) {
            for value in [b'9', 0xFF] {
                let mut v = bytes.clone();
                v[at] = value;
                check(&v, &format!("byte {at} set to {value}"));
            }
        }
    }
}

#[test]
fn cli_info_reports_bad_input() {
    let exe = env!("CARGO_BIN_EXE_pathlab");
    for &(name, _) in CASES {
        let path = bad(name);
        let out = Command::new(exe)
            .args(["info", path.to_str().unwrap()])
            .env("RUST_BACKTRACE", "0")
            .output()
            .expect("run pathlab");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success(),
            "pathlab info {name} exited successfully"
        );
        assert!(
            stderr.contains(name),
            "pathlab info {name}: stderr does not name the file: {stderr}"
        );
        assert!(
            !stderr.contains("panicked"),
            "pathlab info {name} panicked: {stderr}"
        );
    }
}
