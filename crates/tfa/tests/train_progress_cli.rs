//! Issue 15 parts 8 and 9: `tfa train` prints one plain progress line per iteration when stderr is
//! not a terminal (nohup, cluster jobs: the progress bar hides itself there), and `--env cartpole`
//! is a quick smoke run with its own defaults.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tfa-train-progress-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn plain_progress_lines_without_a_terminal() {
    let dir = scratch("plain");
    // `output()` pipes stderr: not a terminal.
    let out = Command::new(env!("CARGO_BIN_EXE_tfa"))
        .current_dir(repo())
        .args(["train", "--env", "cartpole", "--out", dir.to_str().unwrap()])
        .args(["--iterations", "3", "--steps", "32", "--workers", "2"])
        .args(["--minibatch", "32", "--hidden", "8"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("iteration "))
        .collect();
    assert_eq!(lines.len(), 3, "{stderr}");
    for (i, line) in lines.iter().enumerate() {
        assert!(
            line.starts_with(&format!("iteration {}/3 | ", i + 1))
                && line.contains(" steps/s | return ")
                && line.contains("| length ")
                && line.contains(", eta "),
            "{line}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--env cartpole` without `--config` takes configs/cartpole.toml (CleanRL's CartPole sizes and
/// 500 k-step budget), not the thesis's 700 × 15 360 steps; with seed 1 the mean episodic return
/// reaches CartPole's 500 within 20 iterations (10 240 steps; measured: iteration 14).
#[test]
fn cartpole_smoke_run_has_small_defaults_and_solves() {
    let dir = scratch("cartpole");
    let out = Command::new(env!("CARGO_BIN_EXE_tfa"))
        .current_dir(repo())
        .args(["train", "--env", "cartpole", "--out", dir.to_str().unwrap()])
        .args(["--iterations", "20"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let config: toml::Table =
        toml::from_str(&std::fs::read_to_string(dir.join("config.toml")).unwrap()).unwrap();
    let ppo = config["ppo"].as_table().unwrap();
    let get = |k: &str| ppo[k].as_integer().unwrap();
    assert_eq!(
        (
            get("num_envs"),
            get("num_steps"),
            get("hidden_width"),
            get("categories")
        ),
        (4, 128, 64, 2)
    );
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let mut lines = metrics.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "charts/episodic_return")
        .unwrap();
    let best = lines
        .filter_map(|l| l.split(',').nth(col).and_then(|v| v.parse::<f64>().ok()))
        .fold(f64::MIN, f64::max);
    assert!(best >= 500.0, "best mean return {best}");
    std::fs::remove_dir_all(&dir).unwrap();
}
