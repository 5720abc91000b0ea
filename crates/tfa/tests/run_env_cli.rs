//! Issue 15 part 12: a run records the environment it was trained with. `tfa train --env-config`
//! (or the training config's `env_config`) stores the resolved `[environment]` and the checksums of
//! its files; `tfa eval`, `tfa record --policy` and `tfa train --resume` use it and refuse a changed
//! imitation file unless `--allow-changed-inputs` (so does `tfa export-policy`); `--env-config` on
//! eval overrides it with a note; a run without a stored environment gets the built-in one with a note; `tfa experiment` points
//! differ by `[[grid.env]]` variants. Tiny runs (1 iteration, 2 workers × 32 steps).

use std::path::{Path, PathBuf};

mod common;
use common::{fails, repo};

fn scratch(name: &str) -> PathBuf {
    common::scratch("run-env-cli", name)
}

/// stdout and stderr of a successful run.
fn ok(args: &[&str]) -> (String, String) {
    let out = common::succeeds(args);
    (common::stdout(&out), common::stderr(&out))
}

const TINY: [&str; 10] = [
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
];

fn train(out: &Path, extra: &[&str]) {
    let mut args = vec!["train", "--out", out.to_str().unwrap()];
    args.extend(TINY);
    args.extend(extra);
    ok(&args);
}

/// An environment file like configs/env_ab06.toml whose imitation file is a copy in `dir` (so the
/// test can change it), with a non-default episode length.
fn env_file(dir: &Path) -> (PathBuf, PathBuf) {
    let imitation = dir.join("walk.csv");
    std::fs::copy(repo().join("data/AB06-walk.csv"), &imitation).unwrap();
    let text = std::fs::read_to_string(repo().join("configs/env_ab06.toml"))
        .unwrap()
        .replace(
            "imitation = \"data/AB06-walk.csv\"",
            &format!("imitation = {:?}", imitation.to_str().unwrap()),
        )
        .replace("max_episode_steps = 1050", "max_episode_steps = 321");
    let path = dir.join("env.toml");
    std::fs::write(&path, text).unwrap();
    (path, imitation)
}

fn stored(run: &Path) -> toml::Table {
    toml::from_str(&std::fs::read_to_string(run.join("config.toml")).unwrap()).unwrap()
}

#[test]
fn run_stores_its_environment_and_refuses_changed_inputs() {
    let dir = scratch("stores");
    let (env, imitation) = env_file(&dir);
    let run = dir.join("run");
    train(&run, &["--env-config", env.to_str().unwrap()]);
    let config = stored(&run);
    let e = config["environment"].as_table().expect("[environment]");
    assert_eq!(e["imitation"].as_str(), imitation.to_str());
    assert_eq!(e["episode"]["max_episode_steps"].as_integer(), Some(321));
    assert_eq!(e["sim"]["substeps"].as_integer(), Some(5), "every field");
    let inputs = config["environment_inputs"].as_table().unwrap();
    assert_eq!(inputs["source"].as_str(), env.to_str());
    let sums = inputs["checksums"].as_table().unwrap();
    assert_eq!(sums.len(), 3, "{sums:?}");
    assert!(
        sums[imitation.to_str().unwrap()]
            .as_str()
            .unwrap()
            .starts_with("sha256:")
    );

    // Eval uses the stored environment: its episodes are cut at 321 steps at most.
    let eval = [
        "eval",
        "--run",
        run.to_str().unwrap(),
        "--episodes",
        "1",
        "--cycles",
        "1",
    ];
    ok(&eval);
    let eval_config = std::fs::read_to_string(run.join("eval/config.toml")).unwrap();
    assert!(
        eval_config.contains("max_episode_steps = 321"),
        "{eval_config}"
    );

    // An explicit --env-config overrides it, with a note.
    let mut over = eval.to_vec();
    over.extend(["--env-config", "configs/env.toml", "--out"]);
    let out_over = dir.join("eval-thesis");
    over.push(out_over.to_str().unwrap());
    let (_, note) = ok(&over);
    assert!(note.contains("overrides the one"), "{note}");
    let text = std::fs::read_to_string(out_over.join("config.toml")).unwrap();
    assert!(text.contains("max_episode_steps = 1050"), "{text}");

    // export-policy records the stored environment too (its imitation file and episode length).
    let json = dir.join("policy.json");
    ok(&[
        "export-policy",
        "--run",
        run.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
    ]);
    let export: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(
        export["environment"]["imitation"]["path"].as_str(),
        imitation.to_str()
    );
    assert_eq!(
        export["environment"]["max_episode_steps"].as_u64(),
        Some(321)
    );

    // The imitation file changes: eval, record, export and resume refuse, naming the file.
    let mut data = std::fs::read_to_string(&imitation).unwrap();
    data = data.replacen('0', "1", 1);
    std::fs::write(&imitation, data).unwrap();
    let mcap = dir.join("ep.mcap");
    let record = [
        "record",
        "--policy",
        run.to_str().unwrap(),
        "--out",
        mcap.to_str().unwrap(),
    ];
    let resume = [
        "train",
        "--resume",
        run.to_str().unwrap(),
        "--iterations",
        "2",
    ];
    let export = [
        "export-policy",
        "--run",
        run.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
    ];
    for args in [&eval[..], &record[..], &resume[..], &export[..]] {
        let e = fails(args);
        assert!(
            e.contains("changed since training")
                && e.contains("walk.csv")
                && e.contains("--allow-changed-inputs")
                && e.lines().count() == 1,
            "{args:?}: {e}"
        );
    }
    // ... unless told to go on (with a warning).
    let mut allowed = eval.to_vec();
    allowed.push("--allow-changed-inputs");
    let (_, warning) = ok(&allowed);
    assert!(
        warning.contains("warning") && warning.contains("walk.csv"),
        "{warning}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn training_config_names_the_environment() {
    let dir = scratch("config");
    let (env, _) = env_file(&dir);
    let thesis = std::fs::read_to_string(repo().join("configs/thesis.toml")).unwrap();
    let with_file = dir.join("with_file.toml");
    std::fs::write(
        &with_file,
        thesis.replace(
            "checkpoint_every = 10",
            &format!(
                "checkpoint_every = 10\nenv_config = {:?}",
                env.to_str().unwrap()
            ),
        ),
    )
    .unwrap();
    let run = dir.join("run");
    train(&run, &["--config", with_file.to_str().unwrap()]);
    let config = stored(&run);
    assert!(
        !config.contains_key("env_config"),
        "resolved into [environment]"
    );
    assert_eq!(
        config["environment"]["episode"]["max_episode_steps"].as_integer(),
        Some(321)
    );
    // A run's own config.toml (inline [environment]) starts a new run with the same environment.
    let again = dir.join("again");
    train(
        &again,
        &["--config", run.join("config.toml").to_str().unwrap()],
    );
    assert_eq!(stored(&again)["environment"], config["environment"]);
    assert_eq!(
        stored(&again)["environment_inputs"]["source"].as_str(),
        env.to_str()
    );
    // Both a file and an inline table: refused.
    let both = dir.join("both.toml");
    let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
    std::fs::write(
        &both,
        text.replacen(
            "env = \"gait\"",
            "env = \"gait\"\nenv_config = \"configs/env.toml\"",
            1,
        ),
    )
    .unwrap();
    let e = fails(&[
        "train",
        "--config",
        both.to_str().unwrap(),
        "--out",
        dir.join("x").to_str().unwrap(),
    ]);
    assert!(e.contains("both env_config and [environment]"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn run_without_a_stored_environment_uses_the_thesis_one() {
    let dir = scratch("old");
    let run = dir.join("run");
    train(&run, &[]);
    // A run folder from before environments were stored: drop the tables.
    let text = std::fs::read_to_string(run.join("config.toml")).unwrap();
    let cut = text.find("[environment]").expect("[environment]");
    std::fs::write(run.join("config.toml"), &text[..cut]).unwrap();
    let (_, note) = ok(&[
        "eval",
        "--run",
        run.to_str().unwrap(),
        "--episodes",
        "1",
        "--cycles",
        "1",
    ]);
    assert!(
        note.contains("records no environment") && note.contains("configs/env.toml"),
        "{note}"
    );
    let (_, note) = ok(&[
        "train",
        "--resume",
        run.to_str().unwrap(),
        "--iterations",
        "2",
    ]);
    assert!(note.contains("records no environment"), "{note}");
    // The resumed run now records the environment it continued with.
    let config = stored(&run);
    assert_eq!(
        config["environment"]["imitation"].as_str(),
        Some("data/175-FIX.csv")
    );
    assert!(config.contains_key("environment_inputs"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn experiment_points_differ_by_environment_variant() {
    let dir = scratch("experiment");
    let (env, _) = env_file(&dir);
    let grid = dir.join("grid.toml");
    std::fs::write(
        &grid,
        format!(
            "name = \"envs\"\nroot = {root:?}\n\n[train]\niterations = 1\nworkers = 1\nsteps = 32\n\
             minibatch = 32\n\n[grid]\nobs = [\"complete\"]\ncategories = [3]\nhidden = [16]\nseeds = [1]\n\n\
             [[grid.env]]\nname = \"thesis\"\n\n[[grid.env]]\nname = \"short\"\nconfig = {env:?}\n\
             set.episode.random_start = true\nset.reward.effort_weight = 0.01\n\n\
             [eval]\nepisodes = 1\ncycles = 1\n",
            root = dir.to_str().unwrap(),
            env = env.to_str().unwrap()
        ),
    )
    .unwrap();
    ok(&["experiment", grid.to_str().unwrap()]);
    let thesis = stored(&dir.join("envs/thesis-complete-k3-h16-s1"));
    let short = stored(&dir.join("envs/short-complete-k3-h16-s1"));
    assert_eq!(thesis["ppo"], short["ppo"], "only the environment differs");
    let (t, s) = (&thesis["environment"], &short["environment"]);
    assert_eq!(t["imitation"].as_str(), Some("data/175-FIX.csv"));
    assert_eq!(s["episode"]["max_episode_steps"].as_integer(), Some(321));
    assert_eq!(s["episode"]["random_start"].as_bool(), Some(true));
    assert_eq!(s["reward"]["effort_weight"].as_float(), Some(0.01));
    assert_eq!(t["reward"]["effort_weight"].as_float(), Some(0.001));
    let eval = std::fs::read_to_string(dir.join("envs/short-complete-k3-h16-s1/eval/config.toml"))
        .unwrap();
    assert!(eval.contains("max_episode_steps = 321"), "{eval}");
    // Re-running skips both points (the stored environments match the grid's).
    let (out, _) = ok(&["experiment", grid.to_str().unwrap()]);
    assert_eq!(out.matches("already trained").count(), 2, "{out}");
    // A typo in a variant's field is refused, naming it.
    let text = std::fs::read_to_string(&grid)
        .unwrap()
        .replace("random_start", "random_strat");
    std::fs::write(&grid, text).unwrap();
    let e = fails(&["experiment", grid.to_str().unwrap()]);
    assert!(
        e.contains("random_strat") && e.contains("short") && e.lines().count() == 1,
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
