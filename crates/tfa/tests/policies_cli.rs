//! The committed policies (`models/policies/*/`, issue 13 part 4) load and are evaluated from a fresh
//! clone with `tfa eval --run models/policies/<name>`: their model and imitation files match the
//! checksums they were trained with, and the complete-observation policy still walks from frame 0
//! (a regression guard on the simulator and the environment, not the 50-episode figure of its
//! README).

mod common;
use common::{ok, repo};

/// `length <mean> ± <sd> steps` of `tfa eval`'s summary line.
fn mean_length(stdout: &str) -> f64 {
    let after = stdout
        .split("length ")
        .nth(1)
        .unwrap_or_else(|| panic!("no length in {stdout}"));
    after.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn committed_complete_policy_walks_from_frame_zero() {
    let out = std::env::temp_dir().join(format!("tfa-policies-{}", std::process::id()));
    let run = repo().join("models/policies/complete");
    let stdout = ok(&[
        "eval",
        "--run",
        run.to_str().unwrap(),
        "--episodes",
        "4",
        "--cycles",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    // The README's 50-episode mean is above 900 steps; 4 episodes of a policy that stopped walking
    // (the six-lever policy before fine-tuning: 159 ± 8 from the old reference's frame 0) stay far
    // below 500.
    let length = mean_length(&stdout);
    assert!(length >= 500.0, "mean length {length}\n{stdout}");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("observation `complete`"), "{summary}");
    std::fs::remove_dir_all(&out).unwrap();
}
