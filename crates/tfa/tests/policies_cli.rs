//! The committed policies (`models/policies/*/`, issue 13 part 4) load and are evaluated from a fresh
//! clone with `tfa eval --run models/policies/<name>`: their model and imitation files match the
//! checksums they were trained with, and the complete-observation policy still walks from frame 0
//! (a regression guard on the simulator and the environment, not the 50-episode figure of its
//! README).

mod common;
use common::{env_config_with_absolute_paths, ok, repo};

/// `length <mean> ± <sd> steps` of `tfa eval`'s summary line.
fn mean_length(stdout: &str) -> f64 {
    let after = stdout
        .split("length ")
        .nth(1)
        .unwrap_or_else(|| panic!("no length in {stdout}"));
    after.split_whitespace().next().unwrap().parse().unwrap()
}

/// Evaluates `models/policies/<name>` over 4 episodes from the clone; its mean length must be at
/// least 500 steps and its summary must name the observation `obs`.
fn walks_from_frame_zero(name: &str, obs: &str) {
    let out = std::env::temp_dir().join(format!("tfa-policies-{name}-{}", std::process::id()));
    let run = repo().join("models/policies").join(name);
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
    let length = mean_length(&stdout);
    assert!(length >= 500.0, "{name}: mean length {length}\n{stdout}");
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(
        summary.contains(&format!("observation `{obs}`")),
        "{summary}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}

/// The README's 50-episode mean is above 900 steps; 4 episodes of a policy that stopped walking (the
/// six-lever policy before fine-tuning, from the old reference's frame 0) stay far below 500.
#[test]
fn committed_complete_policy_walks_from_frame_zero() {
    walks_from_frame_zero("complete", "complete");
}

/// The reduced-observation policy (no muscle data in its observation; 50-episode figures in its
/// README).
#[test]
fn committed_reduced_policy_walks_from_frame_zero() {
    walks_from_frame_zero("reduced", "reduced");
}

/// The augmented-observation policy (the reduced 46 values + the committed muscle predictor's 45;
/// 50-episode figures in its README).
#[test]
fn committed_augmented_policy_walks_from_frame_zero() {
    walks_from_frame_zero("augmented", "augmented");
}

/// The complete policy fine-tuned in OpenSim's contact loop (evaluated in that loop by default; its
/// README gives the 50-episode figures in both contact loops).
#[test]
fn committed_opensim_contact_policy_walks_from_frame_zero() {
    walks_from_frame_zero("complete-opensim", "complete");
}

/// The complete policy fine-tuned on the reference's contact timing (lever 9; 50-episode figures in
/// its README).
#[test]
fn committed_contact_timing_policy_walks_from_frame_zero() {
    walks_from_frame_zero("complete-contact", "complete");
}

/// The reduced policy with the walking configuration's third stage (contact timing; 50-episode
/// figures in its README).
#[test]
fn committed_reduced_contact_timing_policy_walks_from_frame_zero() {
    walks_from_frame_zero("reduced-contact", "reduced");
}

/// The augmented policy with the walking configuration's third stage (contact timing; 50-episode
/// figures in its README).
#[test]
fn committed_augmented_contact_timing_policy_walks_from_frame_zero() {
    walks_from_frame_zero("augmented-contact", "augmented");
}

/// Lever 8 (`[episode] terminate_on_repeated_step`, `configs/walk_finetune_steps_env.toml`): the
/// committed policy, as trained in that environment, has episodes ended by a foot stepping twice in a
/// row (its prosthetic foot strikes 12 % more often than the intact one); under the common evaluation
/// protocol the lever is off, so no episode ends that way.
#[test]
fn repeated_steps_end_episodes_only_where_the_lever_is_on() {
    let dir = std::env::temp_dir().join(format!("tfa-policies-steps-{}", std::process::id()));
    let env = dir.join("steps_env.toml");
    std::fs::create_dir_all(&dir).unwrap();
    let text = env_config_with_absolute_paths("walk_finetune_steps_env.toml");
    std::fs::write(&env, text).unwrap();
    let run = repo().join("models/policies/complete");
    let statuses = |as_trained: bool| {
        let out = dir.join(format!("eval-{as_trained}"));
        let mut args = vec![
            "eval",
            "--run",
            run.to_str().unwrap(),
            "--episodes",
            "6",
            "--env-config",
            env.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        if as_trained {
            args.push("--as-trained");
        }
        ok(&args);
        std::fs::read_to_string(out.join("episodes.csv")).unwrap()
    };
    let trained = statuses(true);
    assert!(trained.contains("terminated:repeated_step"), "{trained}");
    let protocol = statuses(false);
    assert!(!protocol.contains("terminated:repeated_step"), "{protocol}");
    std::fs::remove_dir_all(&dir).unwrap();
}
