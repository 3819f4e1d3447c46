//! The Slurm path for real: `deploy/slurm/local-cluster.sh` starts munge, slurmctld and slurmd
//! on this machine (Debian's slurm-wlm and munge, installed by `.ci/setup`), the test submits
//! `deploy/slurm/submit.sh`'s job array (4 shards of a 64-spp render) and its dependent merge
//! job, waits for them, and compares the merged state with a single render of the same
//! settings: bit for bit, since each shard's samples reach the host as the same f32 sums of 8
//! that the single render folds, added in f64 in the same order (README, "Long renders").
//! Where Slurm cannot start, the test fails saying why; it never skips.

mod common;

use common::{assert_success, pathlab_ok, temp_dir};
use pathlab::render::state::RenderState;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const RENDER: [&str; 6] = ["--width", "32", "--height", "32", "--max-depth", "3"];

fn deploy(script: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("deploy/slurm")
        .join(script)
}

/// The local cluster, stopped when dropped.
struct Cluster {
    dir: PathBuf,
}

impl Cluster {
    fn start(dir: PathBuf) -> Cluster {
        let out = Command::new(deploy("local-cluster.sh"))
            .arg("start")
            .env("PATHLAB_SLURM_DIR", &dir)
            .output()
            .unwrap_or_else(|e| panic!("cannot run deploy/slurm/local-cluster.sh: {e}"));
        assert!(
            out.status.success(),
            "Slurm could not start on this machine, so the Slurm path is NOT tested: {}\n\
             (it needs root and Debian's slurm-wlm and munge: run .ci/setup)",
            String::from_utf8_lossy(&out.stderr)
        );
        Cluster { dir }
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", self.conf());
        c
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new(deploy("local-cluster.sh"))
            .arg("stop")
            .env("PATHLAB_SLURM_DIR", &self.dir)
            .status();
    }
}

fn read_logs(dir: &Path) -> String {
    let mut names: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    names.retain(|p| p.extension().is_some_and(|e| e == "log"));
    names.sort();
    names
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).unwrap_or_default();
            format!("--- {}\n{text}", p.display())
        })
        .collect()
}

#[test]
fn slurm_job_array_renders_shards_and_the_merge_equals_one_render() {
    let dir = temp_dir("slurm");
    let cluster = Cluster::start(dir.join("cluster"));
    let jobs = dir.join("jobs");
    let out = cluster
        .command(deploy("submit.sh"))
        .args(["4", "64"])
        .arg(&jobs)
        .args(RENDER)
        .env("PATHLAB", env!("CARGO_BIN_EXE_pathlab"))
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_success(&out, "deploy/slurm/submit.sh");
    let ids = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let (array, merge) = ids.split_once(' ').expect("submit.sh prints two job ids");
    println!("submitted array job {array} and merge job {merge}");
    // Wait until neither job is queued or running (a guard against a hang, not a timing test).
    let start = Instant::now();
    loop {
        let q = cluster
            .command("squeue")
            .args(["-h", "-o", "%i %T", "-j", &format!("{array},{merge}")])
            .output()
            .unwrap();
        let listing = String::from_utf8_lossy(&q.stdout).trim().to_string();
        if q.status.success() && listing.is_empty() || !q.status.success() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(600),
            "the jobs did not finish in 10 minutes: {listing}\n{}",
            read_logs(&jobs)
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let logs = read_logs(&jobs);
    println!("{logs}");
    let merged = RenderState::read(&jobs.join("merged.state"))
        .unwrap_or_else(|e| panic!("no merged state ({e:#}); the jobs' logs:\n{logs}"));
    assert!(jobs.join("merged.exr").exists() && jobs.join("merged.png").exists());
    assert!(logs.contains("merged 4 states"), "{logs}");
    let mut args = vec![
        "render",
        "-q",
        "--spp",
        "64",
        "--checkpoint",
        "single.state",
    ];
    args.extend(RENDER);
    pathlab_ok(&dir, &args);
    let mut single = RenderState::read(&dir.join("single.state")).unwrap();
    single.fold_partial();
    assert_eq!((merged.header.begin, merged.header.end), (0, 64));
    assert!(
        merged.sums == single.sums,
        "the Slurm shards' merge differs from the single render"
    );
}
