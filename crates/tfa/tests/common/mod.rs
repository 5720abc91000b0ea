//! Helpers shared by the `tfa` CLI tests: run the built binary from the repository root, check
//! how it ended, and make scratch folders.
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root (the binary's default paths are relative to it).
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh, empty folder `<tmp>/tfa-<prefix>-<pid>-<name>`.
pub fn scratch(prefix: &str, name: &str) -> PathBuf {
    let d = scratch_path(prefix, name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The path of [`scratch`], removed if it exists but not created.
pub fn scratch_path(prefix: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tfa-{prefix}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs `tfa args…` in the repository root.
pub fn tfa(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tfa"))
        .args(args)
        .current_dir(repo())
        .output()
        .expect("tfa runs")
}

/// stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs `tfa args…`, which must succeed (the failure message shows its stderr).
pub fn succeeds(args: &[&str]) -> Output {
    let out = tfa(args);
    assert!(out.status.success(), "tfa {args:?}: {}", stderr(&out));
    out
}

/// [`succeeds`], its stdout.
pub fn ok(args: &[&str]) -> String {
    stdout(&succeeds(args))
}

/// Runs `tfa args…`, which must fail; its stderr.
pub fn fails(args: &[&str]) -> String {
    let out = tfa(args);
    assert!(!out.status.success(), "tfa {args:?} succeeded");
    stderr(&out)
}

/// The environment configuration `configs/<name>`, resolved (the files it `extends` laid under it)
/// and written whole as TOML, with its model and imitation paths made absolute (so a copy of it can
/// live in a scratch folder).
pub fn env_config_with_absolute_paths(name: &str) -> String {
    let root = repo();
    let mut config = gait_env::EnvConfig::from_file(&root.join("configs").join(name))
        .unwrap_or_else(|e| panic!("configs/{name}: {e}"));
    config.model = root.join(&config.model);
    config.imitation = root.join(&config.imitation);
    config.to_toml()
}
