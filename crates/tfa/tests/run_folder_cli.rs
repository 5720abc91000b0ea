//! Issue 15 parts 1 and 2: no command writes over a run's own files (config, metrics, checkpoint)
//! except that run's `tfa train --resume`; a new run refuses a folder holding another run's files
//! before writing anything; a run stopped by SIGTERM checkpoints the iteration it was in and
//! resumes; a run stopped before its first checkpoint resumes from iteration 0.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{fails, repo};

fn scratch(name: &str) -> PathBuf {
    common::scratch("run-folder", name)
}

/// stderr of a successful run.
fn ok(args: &[&str]) -> String {
    common::stderr(&common::succeeds(args))
}

const TINY: [&str; 12] = [
    "--iterations",
    "1",
    "--steps",
    "32",
    "--workers",
    "2",
    "--minibatch",
    "32",
    "--hidden",
    "16",
    "--checkpoint-every",
    "1",
];

fn train(out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["train", "--out", out.to_str().unwrap()];
    args.extend(TINY);
    args.extend(extra);
    ok(&args)
}

/// The bytes of every file directly in `dir`, by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

fn metrics_rows(dir: &Path) -> usize {
    std::fs::read_to_string(dir.join("metrics.csv"))
        .map(|t| t.lines().count().saturating_sub(1))
        .unwrap_or(0)
}

#[test]
fn other_commands_never_write_over_a_run() {
    let dir = scratch("others");
    let run = dir.join("run");
    train(&run, &[]);
    let before = files(&run);
    let r = run.to_str().unwrap();

    // record into the run folder: the side file is `<out>.config.toml`, the run is untouched.
    let mcap = run.join("ep.mcap");
    ok(&["record", "--policy", r, "--out", mcap.to_str().unwrap()]);
    assert!(run.join("ep.mcap.config.toml").is_file());
    for (name, bytes) in &before {
        assert_eq!(
            &std::fs::read(run.join(name)).unwrap(),
            bytes,
            "{name} changed"
        );
    }
    // eval into the run folder, an output file named like the run's files, a new run there:
    // refused, nothing written.
    let metrics = run.join("metrics.csv");
    for args in [
        vec!["eval", "--run", r, "--episodes", "1", "--out", r],
        vec![
            "muscles",
            "--model",
            "models/tfa_amputee",
            "--motion",
            "data/175-FIX.csv",
            "--out",
            metrics.to_str().unwrap(),
        ],
        vec!["train", "--out", r, "--iterations", "1"],
    ] {
        let e = fails(&args);
        assert!(
            (e.contains("holds a training run")
                || e.contains("a training run's own file")
                || e.contains("already holds a run"))
                && e.lines().count() == 1,
            "{args:?}: {e}"
        );
    }
    let mut after = files(&run);
    after.retain(|(n, _)| !n.starts_with("ep.mcap"));
    assert_eq!(after, before, "the run's files are unchanged");
    // ... and the run still evaluates and resumes.
    ok(&["eval", "--run", r, "--episodes", "1", "--cycles", "1"]);
    ok(&["train", "--resume", r, "--iterations", "2"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn new_run_refuses_a_folder_with_metrics_and_resume_explains() {
    let dir = scratch("metrics");
    // A folder holding metrics but no checkpoint (a run killed before its first checkpoint, or
    // copied results): training into it is refused and the metrics survive.
    let run = dir.join("run");
    train(&run, &["--env", "cartpole"]);
    std::fs::remove_file(run.join("checkpoint.bin")).unwrap();
    let metrics = std::fs::read(run.join("metrics.csv")).unwrap();
    let e = fails(&["train", "--out", run.to_str().unwrap(), "--env", "cartpole"]);
    assert!(
        e.contains("already holds a run")
            && e.contains("metrics.csv")
            && e.contains("--resume")
            && e.lines().count() == 1,
        "{e}"
    );
    assert_eq!(std::fs::read(run.join("metrics.csv")).unwrap(), metrics);
    // Resuming it starts over from iteration 0 with its own configuration, saying so.
    let note = ok(&["train", "--resume", run.to_str().unwrap()]);
    assert!(note.contains("no checkpoint.bin yet"), "{note}");
    assert!(run.join("checkpoint.bin").is_file());
    assert_eq!(metrics_rows(&run), 1);
    // Resuming a folder that is no run: one clear line.
    let e = fails(&["train", "--resume", dir.join("nothing").to_str().unwrap()]);
    assert!(
        e.contains("not a training run") && e.lines().count() == 1,
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sigterm_checkpoints_the_current_iteration() {
    let dir = scratch("sigterm");
    let run = dir.join("run");
    let child = Command::new(env!("CARGO_BIN_EXE_tfa"))
        .current_dir(repo())
        .args(["train", "--env", "cartpole", "--out", run.to_str().unwrap()])
        .args(["--iterations", "100000", "--steps", "64", "--workers", "2"])
        .args([
            "--minibatch",
            "64",
            "--hidden",
            "8",
            "--checkpoint-every",
            "0",
        ])
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while metrics_rows(&run) < 3 {
        assert!(started.elapsed() < Duration::from_secs(120), "no progress");
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("stopped by a signal"), "{stderr}");
    let rows = metrics_rows(&run) as u64;
    let (done, _) = ppo::inference::checkpoint_progress(&run.join("checkpoint.bin")).unwrap();
    assert!(
        rows >= 3 && done == rows,
        "checkpoint {done}, metrics {rows}"
    );
    let more = (done + 2).to_string();
    ok(&[
        "train",
        "--resume",
        run.to_str().unwrap(),
        "--iterations",
        &more,
    ]);
    assert_eq!(metrics_rows(&run) as u64, done + 2);
    std::fs::remove_dir_all(&dir).unwrap();
}
