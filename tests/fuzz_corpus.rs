//! Replays the fuzz corpora on the stable toolchain, as part of `cargo test`: every file of
//! fuzz/corpus-replay/<target>/ (libFuzzer's minimised corpora, see fuzz/README.md) goes
//! through the same function as its fuzz target, and must come back without a panic. The
//! regression inputs of tests/data/fuzz/ (what fuzzing found, minimised, and hand-made files
//! that declare huge sizes) must moreover be refused with an error that names the file and the
//! element at fault.
//!
//! A missing or empty folder fails the test: a replay that finds nothing must not pass.

use pathlab::output::read_exr_bytes;
use pathlab::scene::gltf::load_slice;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

#[derive(Clone, Copy, Debug)]
enum Target {
    /// `gltf_json` and `glb`: `pathlab::scene::gltf::load_slice`.
    Gltf,
    /// `exr`: `pathlab::output::read_exr_bytes`.
    Exr,
}

/// The message the glTF loader's last-guard `catch_unwind` puts in its error: seeing it means
/// something panicked inside the loader, which is a bug even though the caller got an error.
const CAUGHT_PANIC: &str = "internal error while reading the file";

/// Each input, and the most one may take (a generous bound: a hang is what it catches).
const SLOW: Duration = Duration::from_secs(5);

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The files of `dir` (not recursive), sorted; panics if the folder is missing or has none.
fn files(dir: &Path) -> Vec<PathBuf> {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| {
        panic!(
            "cannot read {}: {e} (is the corpus missing?)",
            dir.display()
        )
    });
    let mut files: Vec<PathBuf> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{} has no files", dir.display());
    files
}

/// Runs one input; `Ok(result)` with the loader's verdict (the error message on failure), or
/// `Err` with the panic message.
fn run(target: Target, path: &Path) -> Result<Result<(), String>, String> {
    let bytes = std::fs::read(path).unwrap();
    let name = path.display().to_string();
    let start = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| match target {
        Target::Gltf => load_slice(&bytes, &name, None)
            .map(|_| ())
            .map_err(|e| e.to_string()),
        Target::Exr => read_exr_bytes(&bytes, &name)
            .map(|_| ())
            .map_err(|e| format!("{e:#}")),
    }))
    .map_err(|payload| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into())
    });
    let took = start.elapsed();
    assert!(took < SLOW, "{name} took {took:?}");
    outcome
}

/// Replays every file of fuzz/corpus-replay/<dir>/; returns (loaded, refused) counts.
fn replay(dir: &str, target: Target) -> (usize, usize) {
    let folder = root().join("fuzz/corpus-replay").join(dir);
    let mut panics = Vec::new();
    let (mut ok, mut refused) = (0, 0);
    for path in files(&folder) {
        match run(target, &path) {
            Ok(Ok(())) => ok += 1,
            Ok(Err(message)) if message.contains(CAUGHT_PANIC) => {
                panics.push(format!("{}: {message}", path.display()))
            }
            Ok(Err(_)) => refused += 1,
            Err(panic) => panics.push(format!("{}: panicked: {panic}", path.display())),
        }
    }
    assert!(panics.is_empty(), "{}", panics.join("\n"));
    (ok, refused)
}

#[test]
fn gltf_json_corpus_replays_without_panics() {
    let (ok, refused) = replay("gltf_json", Target::Gltf);
    // The corpus must still reach past the parser: some inputs load.
    assert!(
        ok > 0,
        "no input of the gltf_json corpus loads ({refused} refused)"
    );
}

#[test]
fn glb_corpus_replays_without_panics() {
    let (ok, refused) = replay("glb", Target::Gltf);
    assert!(
        ok > 0,
        "no input of the glb corpus loads ({refused} refused)"
    );
}

#[test]
fn exr_corpus_replays_without_panics() {
    let (ok, refused) = replay("exr", Target::Exr);
    assert!(
        ok > 0,
        "no input of the exr corpus loads ({refused} refused)"
    );
}

/// Regression inputs (tests/data/fuzz/<folder>/<file>) and the substrings their error must
/// contain besides the file name. Every file of those folders must be listed here, so that none
/// is replayed without its expectation.
const EXPECTED: &[(&str, Target, &[&str])] = &[
    // Found by `cargo fuzz run exr` (minimised): a 264-byte file whose data window made the
    // `exr` crate allocate 44 GB for its channels before reading any pixel data.
    (
        "exr/oom-data-window.exr",
        Target::Exr,
        &["layer 0", "data window", "264-byte file"],
    ),
    // Hand-made: huge declared counts and lengths (tests/data/fuzz/make_huge.py).
    (
        "huge/accessor-count-2p31.gltf",
        Target::Gltf,
        &["accessors[0]", "2147483648 elements", "bufferViews[0]"],
    ),
    (
        "huge/accessor-count-u64-max.gltf",
        Target::Gltf,
        &["accessors[0]", "18446744073709551615 elements"],
    ),
    (
        "huge/accessor-stride-overflow.gltf",
        Target::Gltf,
        &["accessors[0]", "4611686018427387905 elements", "stride 252"],
    ),
    (
        "huge/indices-count-2p31.gltf",
        Target::Gltf,
        &["accessors[1]", "2147483648 elements", "bufferViews[1]"],
    ),
    (
        "huge/unbacked-count-2p32.gltf",
        Target::Gltf,
        &["accessors[0].bufferView", "missing"],
    ),
    (
        "huge/unbacked-count-2p24.gltf",
        Target::Gltf,
        &["accessors[0]", "16777216 zero elements", "limit"],
    ),
    (
        "huge/unbacked-instanced-5x2p20.gltf",
        Target::Gltf,
        &["accessors[0]", "POSITION", "instance", "limit is 1048576"],
    ),
    (
        "huge/sparse-count-2p31.gltf",
        Target::Gltf,
        &["accessors[0].sparse", "2147483648"],
    ),
    (
        "huge/sparse-unbacked-2p31.gltf",
        Target::Gltf,
        &["accessors[0]", "2147483648", "limit"],
    ),
    (
        "huge/buffer-length-2p62.gltf",
        Target::Gltf,
        &["buffers[0]", "byteLength is 4611686018427387904"],
    ),
    (
        "huge/view-offset-overflow.gltf",
        Target::Gltf,
        &["bufferViews[0]", "outside buffers[0]"],
    ),
    (
        "huge/glb-total-length-4gib.glb",
        Target::Gltf,
        &["GLB header", "4294967295"],
    ),
    (
        "huge/glb-json-chunk-4gib.glb",
        Target::Gltf,
        &["GLB chunk 0 (JSON)", "4294967295"],
    ),
    (
        "huge/glb-bin-chunk-4gib.glb",
        Target::Gltf,
        &["GLB chunk 1 (BIN)", "4294967295"],
    ),
];

/// The regression folders and the target their files go to.
const FOLDERS: &[(&str, Target)] = &[("huge", Target::Gltf), ("exr", Target::Exr)];

#[test]
fn regression_inputs_are_refused_with_clear_errors() {
    let base = root().join("tests/data/fuzz");
    // Every file is listed, and every listed file exists.
    let mut on_disk = Vec::new();
    for (folder, _) in FOLDERS {
        for path in files(&base.join(folder)) {
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if name.ends_with(".py") || name.ends_with(".md") {
                continue;
            }
            on_disk.push(format!("{folder}/{name}"));
        }
    }
    let listed: Vec<String> = EXPECTED.iter().map(|(f, _, _)| f.to_string()).collect();
    for file in &on_disk {
        assert!(
            listed.contains(file),
            "tests/data/fuzz/{file} has no entry in EXPECTED"
        );
    }
    let mut problems = Vec::new();
    for (file, target, needles) in EXPECTED {
        let path = base.join(file);
        assert!(path.is_file(), "{} is missing", path.display());
        let message = match run(*target, &path) {
            Ok(Err(message)) => message,
            Ok(Ok(())) => {
                problems.push(format!("{file}: loaded, but must be refused"));
                continue;
            }
            Err(panic) => {
                problems.push(format!("{file}: panicked: {panic}"));
                continue;
            }
        };
        let name = path.display().to_string();
        let missing: Vec<&str> = std::iter::once(name.as_str())
            .chain(needles.iter().copied())
            .filter(|n| !message.contains(n))
            .collect();
        if !missing.is_empty() || message.contains(CAUGHT_PANIC) {
            problems.push(format!("{file}: {message:?} lacks {missing:?}"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
