//! Checkpoints and resumes (`render --checkpoint FILE --resume FILE`): a render interrupted by
//! SIGINT or killed with SIGKILL at any moment leaves a whole state on disk, the previous or
//! the new checkpoint, and resuming it gives the uninterrupted render bit for bit; a corrupt,
//! truncated or foreign state, or a checkpoint that cannot be written, is refused before
//! anything is rendered, with an error naming the file.

mod common;

use common::{pathlab, pathlab_err, pathlab_ok, temp_dir};
use pathlab::render::state::RenderState;
use std::path::Path;
use std::process::{Child, Stdio};
use std::sync::OnceLock;
use std::time::Duration;

/// 32 × 32, max depth 3, passes of 64 spp, a checkpoint after every pass: about 64 passes
/// (a few seconds on lavapipe), each one a possible moment to stop.
const RENDER: [&str; 12] = [
    "render",
    "-q",
    "--width",
    "32",
    "--height",
    "32",
    "--max-depth",
    "3",
    "--spp",
    "4096",
    "--pass-spp",
    "64",
];

fn args<'a>(state: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = RENDER.to_vec();
    a.extend(["--checkpoint-every", "0", "--checkpoint", state]);
    a.extend(extra);
    a
}

/// The uninterrupted render's final state file (rendered once per test binary).
fn reference() -> &'static [u8] {
    static REF: OnceLock<Vec<u8>> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = temp_dir("checkpoint-reference");
        pathlab_ok(&dir, &args("whole.state", &["-o", "whole.exr"]));
        std::fs::read(dir.join("whole.state")).unwrap()
    })
}

fn spawn(dir: &Path, args: &[&str]) -> Child {
    pathlab()
        .current_dir(dir)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits (polling) until `path` exists: the first checkpoint has been written.
fn wait_for(path: &Path, child: &mut Child) {
    for _ in 0..6000 {
        if path.exists() {
            return;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the render ended ({status}) before its first checkpoint");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("no checkpoint {} after 30 s", path.display());
}

/// Resumes `state` in `dir` to the end and returns the final state file.
fn resume(dir: &Path, state: &str) -> Vec<u8> {
    pathlab_ok(dir, &args(state, &["--resume", state, "-o", "resumed.exr"]));
    std::fs::read(dir.join(state)).unwrap()
}

/// SIGINT after the first checkpoint of a render with `extra` options, then `--resume`: the
/// final state file is `reference`'s byte for byte.
fn sigint_then_resume(name: &str, extra: &[&str], reference: &[u8]) {
    let dir = temp_dir(name);
    let mut child = spawn(
        &dir,
        &args("int.state", &[extra, &["-o", "int.exr"]].concat()),
    );
    wait_for(&dir.join("int.state"), &mut child);
    // No unsafe signal code in the test: the system's kill(1) sends SIGINT.
    let sent = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "an interrupted render exits non-zero"
    );
    assert!(
        err.contains("interrupted") && err.contains("--resume int.state"),
        "{err}"
    );
    assert!(
        dir.join("int.exr").exists(),
        "the interrupted render wrote its outputs"
    );
    let state = RenderState::read(&dir.join("int.state")).unwrap();
    assert!(
        state.header.end < 4096,
        "stopped early: {}",
        state.header.end
    );
    let resumed = args(
        "int.state",
        &[extra, &["--resume", "int.state", "-o", "r.exr"]].concat(),
    );
    pathlab_ok(&dir, &resumed);
    let got = std::fs::read(dir.join("int.state")).unwrap();
    assert!(got == reference, "{name}: the resumed render differs");
}

#[test]
fn resume_after_sigint_equals_the_uninterrupted_render() {
    sigint_then_resume("checkpoint-sigint", &[], reference());
}

/// The same for a `--target-error` render (chunks of doubling spp, the error read between them).
#[test]
fn resume_of_a_target_error_render_after_sigint_is_bit_for_bit() {
    let target = ["--target-error", "p95:0.5%"];
    let dir = temp_dir("checkpoint-target-reference");
    pathlab_ok(
        &dir,
        &args("whole.state", &[&target[..], &["-o", "w.exr"]].concat()),
    );
    let reference = std::fs::read(dir.join("whole.state")).unwrap();
    sigint_then_resume("checkpoint-target", &target, &reference);
}

/// SIGKILL at three moments (fixed pseudo-random delays after the first checkpoint): each time
/// the file on disk reads as a whole state, and the render resumed from it (and killed again)
/// finally equals the uninterrupted one bit for bit.
#[test]
fn kill_9_leaves_a_whole_state_and_resume_completes() {
    let dir = temp_dir("checkpoint-kill");
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut ends = vec![];
    for round in 0..3 {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let delay = Duration::from_millis(50 + (seed >> 33) % 400);
        let extra: Vec<&str> = if round == 0 {
            vec!["-o", "k.exr"]
        } else {
            vec!["--resume", "k.state", "-o", "k.exr"]
        };
        let mut child = spawn(&dir, &args("k.state", &extra));
        if round == 0 {
            wait_for(&dir.join("k.state"), &mut child);
        }
        std::thread::sleep(delay);
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        let state = RenderState::read(&dir.join("k.state")).unwrap_or_else(|e| {
            panic!("round {round}: the state after kill -9 is not whole: {e:#}")
        });
        ends.push(state.header.end);
    }
    assert!(ends.windows(2).all(|w| w[0] <= w[1]), "{ends:?}");
    assert!(
        resume(&dir, "k.state") == reference(),
        "the resumed render differs"
    );
}

#[test]
fn corrupt_truncated_and_foreign_states_are_refused() {
    let dir = temp_dir("checkpoint-corrupt");
    let good = reference();
    let mut flipped = good.to_vec();
    flipped[good.len() / 2] ^= 0x10;
    let mut header = good.to_vec();
    header[40] ^= 0x01;
    let mut version = good.to_vec();
    version[8] = 9;
    let cases: [(&str, Vec<u8>, &str); 6] = [
        (
            "truncated.state",
            good[..good.len() / 3].to_vec(),
            "truncated",
        ),
        ("flipped.state", flipped, "checksum"),
        ("header.state", header, "corrupt"),
        ("version.state", version, "version 9"),
        (
            "foreign.state",
            b"\x89PNG\r\n\x1a\n0000000000000000000000".to_vec(),
            "not a pathlab render state",
        ),
        ("empty.state", vec![], "not a pathlab render state"),
    ];
    for (name, bytes, what) in &cases {
        std::fs::write(dir.join(name), bytes).unwrap();
        let err = pathlab_err(&dir, &args(name, &["--resume", name, "-o", "out.exr"]));
        assert!(err.contains(name) && err.contains(what), "{name}: {err}");
        assert!(
            !dir.join("out.exr").exists(),
            "{name}: an output was written"
        );
        let err = pathlab_err(&dir, &["merge", name, "-o", "out.exr"]);
        assert!(
            err.contains(name) && err.contains(what),
            "merge {name}: {err}"
        );
        assert!(
            !dir.join("out.exr").exists(),
            "merge {name}: an output was written"
        );
    }
    // Another render's state: the field that differs is named.
    std::fs::write(dir.join("good.state"), good).unwrap();
    let mut other = args("good.state", &["--resume", "good.state", "-o", "out.exr"]);
    other.extend(["--seed", "5"]);
    let err = pathlab_err(&dir, &other);
    assert!(err.contains("good.state") && err.contains("seed"), "{err}");
    assert!(!dir.join("out.exr").exists());
}

#[test]
fn unwritable_checkpoint_folder_is_refused_before_rendering() {
    let dir = temp_dir("checkpoint-unwritable");
    for (path, what) in [
        ("missing/x.state", "does not exist"),
        // Not writable even for root.
        ("/proc/pathlab-x.state", "cannot write in /proc"),
    ] {
        let err = pathlab_err(&dir, &args(path, &["-o", "out.exr"]));
        assert!(
            err.contains("--checkpoint") && err.contains(what),
            "{path}: {err}"
        );
        assert!(!dir.join("out.exr").exists());
    }
}

/// A checkpoint that fails mid-render (its folder removed after the first one, as a full disk
/// would fail it) ends the render with the error, unless `--checkpoint-keep-going` asked to
/// render on: then it warns and the render completes and writes its output.
#[test]
fn failing_checkpoint_ends_the_render_unless_asked_to_keep_going() {
    for keep in [false, true] {
        let dir = temp_dir(&format!("checkpoint-failing-{keep}"));
        std::fs::create_dir(dir.join("states")).unwrap();
        let mut extra = vec!["-o", "out.exr"];
        if keep {
            extra.push("--checkpoint-keep-going");
        }
        let mut child = spawn(&dir, &args("states/x.state", &extra));
        wait_for(&dir.join("states/x.state"), &mut child);
        std::fs::remove_dir_all(dir.join("states")).unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("cannot write the render state states/x.state"),
            "{err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        if keep {
            assert!(out.status.success(), "{err}");
            assert!(err.contains("the render goes on"), "{err}");
            assert!(dir.join("out.exr").exists());
        } else {
            assert!(!out.status.success());
            assert!(err.contains("--checkpoint-keep-going"), "{err}");
        }
    }
}
