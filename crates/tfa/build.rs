//! Records the git commit the `tfa` binary (and, through `crates/tfa-py/Cargo.toml`'s `build`, the
//! Python module) is built from (`TFA_BUILD_COMMIT`), so that every run and evaluation folder can
//! name the build that wrote it (`build.txt`; `crate::build`, `tfa_py::train::Learner::save`). Outside a
//! git checkout (a source archive) the commit is `unknown`; a checkout with uncommitted changes to
//! tracked files gets `-modified`.

use std::path::Path;
use std::process::Command;

/// `git <args>` in this package's folder: its trimmed stdout, or `None` if git fails.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let commit = match git(&["rev-parse", "HEAD"]) {
        Some(hash) if !hash.is_empty() => {
            let modified = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if modified {
                format!("{hash}-modified")
            } else {
                hash
            }
        }
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=TFA_BUILD_COMMIT={commit}");
    // Re-run when HEAD moves, the index changes, or any crate's sources change (the modified flag).
    for what in ["HEAD", "index"] {
        if let Some(path) = git(&["rev-parse", "--path-format=absolute", "--git-path", what]) {
            println!("cargo:rerun-if-changed={path}");
        }
    }
    if let Some(reference) = git(&["symbolic-ref", "-q", "HEAD"])
        && let Some(path) = git(&[
            "rev-parse",
            "--path-format=absolute",
            "--git-path",
            &reference,
        ])
    {
        println!("cargo:rerun-if-changed={path}");
    }
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    println!("cargo:rerun-if-changed={}", crates.display());
}
