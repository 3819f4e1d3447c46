//! The shader and pipeline caches under `$PATHLAB_CACHE_DIR` (src/gpu/cache.rs): two pathlab
//! processes rendering at once into one fresh cache both succeed with the same image, leave no
//! temporary file behind, and a corrupt cache is ignored and rewritten.

mod common;

use std::path::Path;
use std::process::{Command, Output};

/// `pathlab render` of a small default scene into `png`, with its caches in `cache` only (Mesa's
/// too: the variable the test harness may have set is removed, so pathlab points it there).
fn render(cache: &Path, png: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_pathlab"))
        .args(["render", "--width", "24", "--spp", "8", "-q", "-o"])
        .arg(png)
        .env("PATHLAB_CACHE_DIR", cache)
        .env_remove("MESA_SHADER_CACHE_DIR")
        .env_remove("XDG_CACHE_HOME")
        .spawn()
        .unwrap()
}

fn succeeded(out: Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut all = Vec::new();
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                all.extend(files(&p));
            } else {
                all.push(p);
            }
        }
    }
    all
}

#[test]
fn two_processes_share_the_caches_and_a_corrupt_cache_is_rewritten() {
    let dir = common::temp_dir("cache");
    let cache = dir.join("cache");
    let (a, b) = (dir.join("a.png"), dir.join("b.png"));
    let (first, second) = (render(&cache, &a), render(&cache, &b));
    succeeded(first.wait_with_output().unwrap(), "first of two at once");
    succeeded(second.wait_with_output().unwrap(), "second of two at once");
    let image = std::fs::read(&a).unwrap();
    assert_eq!(
        image,
        std::fs::read(&b).unwrap(),
        "both processes render the same image"
    );

    let mesa = files(&cache.join("mesa"));
    assert!(
        !mesa.is_empty(),
        "Mesa's shader cache was not written under {}",
        cache.display()
    );
    let wgpu_files = files(&cache.join("wgpu"));
    let leftovers: Vec<_> = files(&cache)
        .into_iter()
        .filter(|p| p.to_string_lossy().contains(".tmp"))
        .collect();
    assert!(
        leftovers.is_empty(),
        "temporary files left behind: {leftovers:?}"
    );
    if common::ctx().pipeline_cache.is_some() {
        assert_eq!(
            wgpu_files.len(),
            1,
            "one pipeline cache file per adapter: {wgpu_files:?}"
        );
    }

    // Corrupt every cache file (garbage in the wgpu cache, Mesa's files cut in half): the next
    // run ignores them, renders the same image and writes a valid pipeline cache again.
    let garbage = vec![0xA5u8; 4096];
    for f in &wgpu_files {
        std::fs::write(f, &garbage).unwrap();
    }
    for f in &mesa {
        let bytes = std::fs::read(f).unwrap();
        std::fs::write(f, &bytes[..bytes.len() / 2]).unwrap();
    }
    let c = dir.join("c.png");
    succeeded(
        render(&cache, &c).wait_with_output().unwrap(),
        "run on a corrupt cache",
    );
    assert_eq!(
        image,
        std::fs::read(&c).unwrap(),
        "a corrupt cache changed the image"
    );
    for f in &wgpu_files {
        assert_ne!(
            std::fs::read(f).unwrap(),
            garbage,
            "{} was not rewritten",
            f.display()
        );
    }
}

/// Where the caches go without `PATHLAB_CACHE_DIR`: `$XDG_CACHE_HOME/pathlab`, else
/// `~/.cache/pathlab`, Mesa's shader cache in its `mesa` folder (filled by the run), and a
/// `MESA_SHADER_CACHE_DIR` the user set is left alone (pathlab's folder is then not made).
#[test]
fn cache_folders_follow_xdg_then_home_and_respect_mesa_shader_cache_dir() {
    let root = common::temp_dir("cache-folders");
    let run = |vars: &[(&str, &Path)], name: &str| {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_pathlab"));
        cmd.args(["render", "--width", "8", "--spp", "1", "-q", "-o"])
            .arg(root.join(name))
            .env_remove("PATHLAB_CACHE_DIR")
            .env_remove("MESA_SHADER_CACHE_DIR")
            .env_remove("XDG_CACHE_HOME");
        for (k, v) in vars {
            cmd.env(k, v);
        }
        succeeded(cmd.output().unwrap(), name);
    };
    let (xdg, home, mesa) = (root.join("xdg"), root.join("home"), root.join("mesa-own"));
    run(&[("XDG_CACHE_HOME", &xdg), ("HOME", &home)], "xdg.png");
    assert!(
        !files(&xdg.join("pathlab").join("mesa")).is_empty(),
        "Mesa's cache under $XDG_CACHE_HOME/pathlab/mesa"
    );
    assert!(!home.join(".cache").exists(), "XDG_CACHE_HOME comes first");
    run(&[("HOME", &home)], "home.png");
    assert!(
        !files(&home.join(".cache").join("pathlab").join("mesa")).is_empty(),
        "Mesa's cache under ~/.cache/pathlab/mesa"
    );
    let other = root.join("home2");
    run(
        &[("HOME", &other), ("MESA_SHADER_CACHE_DIR", &mesa)],
        "mesa.png",
    );
    assert!(
        !files(&mesa).is_empty(),
        "the user's MESA_SHADER_CACHE_DIR is used"
    );
    assert!(
        !other.join(".cache").join("pathlab").join("mesa").exists(),
        "pathlab's Mesa folder is not made when the user chose one"
    );
    let _ = std::fs::remove_dir_all(&root);
}
