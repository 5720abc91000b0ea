//! `tfa eval` and `tfa record --policy <run>` end to end on a tiny trained run (1 PPO iteration of
//! 64 steps): the files are written, the per-episode CSV is reproducible from the seed, an untrained
//! policy's short episodes are reported as "0 complete cycles" instead of failing, and bad input is a
//! one-line error.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

mod common;
use common::{ok, repo, tfa};

fn scratch() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("tfa-eval-cli-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    })
}

/// The error line of a failing command whose other stderr lines are notes (`tfa: note: …`), e.g.
/// about an `--env-config` overriding the run's stored environment.
fn error_after_notes(args: &[&str]) -> String {
    let out = tfa(args);
    assert_eq!(out.status.code(), Some(1), "tfa {args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr).trim_end().to_string();
    let (notes, last) = err.rsplit_once('\n').unwrap_or(("", err.as_str()));
    assert!(notes.lines().all(|l| l.starts_with("tfa: note: ")), "{err}");
    assert!(
        last.starts_with("tfa: ") && !last.starts_with("tfa: note:"),
        "{err}"
    );
    last.to_string()
}

fn one_line_error(args: &[&str]) -> String {
    let out = tfa(args);
    assert_eq!(out.status.code(), Some(1), "tfa {args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr).trim_end().to_string();
    assert!(
        err.starts_with("tfa: ") && !err.contains('\n'),
        "not one line: {err}"
    );
    err
}

/// A gait run trained for one tiny iteration (shared by the tests of this file).
fn trained_run() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = scratch().join("run");
        ok(&[
            "train",
            "--out",
            dir.to_str().unwrap(),
            "--workers",
            "1",
            "--steps",
            "64",
            "--minibatch",
            "64",
            "--iterations",
            "1",
            "--hidden",
            "16",
            "--checkpoint-every",
            "0",
        ]);
        dir
    })
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn eval(out: &Path, extra: &[&str]) -> String {
    let run = trained_run().to_str().unwrap().to_string();
    let out_s = out.to_str().unwrap().to_string();
    let mut args = vec!["eval", "--run", &run, "--episodes", "3", "--out", &out_s];
    args.extend_from_slice(extra);
    ok(&args)
}

#[test]
fn eval_writes_its_files_reproducibly() {
    let a = scratch().join("eval-a");
    let b = scratch().join("eval-b");
    let c = scratch().join("eval-c");
    eval(&a, &["--seed", "5"]);
    eval(&b, &["--seed", "5"]);
    eval(&c, &["--seed", "6"]);
    let csv = read(&a.join("episodes.csv"));
    assert_eq!(
        csv,
        read(&b.join("episodes.csv")),
        "same seed, same episodes"
    );
    assert_ne!(
        csv,
        read(&c.join("episodes.csv")),
        "another seed samples differently"
    );
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "episode,seed,start_frame,return,length,status");
    assert_eq!(lines.len(), 4);
    for line in &lines[1..] {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 6, "{line}");
        let ret: f64 = fields[3].parse().unwrap();
        let len: usize = fields[4].parse().unwrap();
        assert!(ret.is_finite() && (1..=1050).contains(&len), "{line}");
        assert!(
            fields[5] == "truncated" || fields[5].starts_with("terminated:"),
            "{line}"
        );
    }

    // An untrained policy falls within a second: no complete cycle on both feet. The summary says
    // so, the cycle tables are absent, and what can be drawn is drawn.
    let summary = read(&a.join("summary.md"));
    for part in [
        "| return |",
        "| length (steps) |",
        "3 episodes",
        "complete cycles on the right",
        "were not written",
        "Imitation data: 11 right and 12 left cycles",
    ] {
        assert!(summary.contains(part), "missing {part:?}:\n{summary}");
    }
    assert!(!a.join("symmetry_left_right.md").exists());
    // Gait quality: one row per measure × side, reproducible from the seed; in the summary too.
    let quality = read(&a.join("gait_quality.csv"));
    assert_eq!(quality, read(&b.join("gait_quality.csv")));
    let rows: Vec<&str> = quality.lines().collect();
    assert_eq!(rows[0], "measure,side,unit,model,reference,ratio,note");
    assert!(rows.len() > 20, "{quality}");
    assert!(
        rows.iter().any(|r| r.starts_with("knee_range,right,deg,")),
        "{quality}"
    );
    assert!(summary.contains("## Gait quality of `run`"), "{summary}");
    // The reference's slip comes from the kinematic playback of the imitation motion.
    assert!(!summary.contains("n/a (kinematic playback: see tfa reference)"));
    let slip_right = rows
        .iter()
        .find(|r| r.starts_with("slip_median,right,"))
        .expect("slip row");
    let reference: f64 = slip_right
        .split(',')
        .nth(4)
        .unwrap()
        .parse()
        .expect("reference slip");
    assert!(reference > 0.3, "{slip_right}"); // 175-FIX's right foot slides in its own stance
    for f in ["gait_quality.md", "gait_quality_episodes.csv"] {
        assert!(a.join(f).is_file(), "{f}");
    }
    for f in [
        "stick_figure.png",
        "imitation_gait_cycles.png",
        "config.toml",
    ] {
        assert!(a.join(f).is_file(), "{f}");
    }
    let config = read(&a.join("config.toml"));
    for part in [
        "episodes = 3",
        "seed = 5",
        "[train.ppo]",
        "[env.episode]",
        "checkpoint_iteration = 1",
    ] {
        assert!(config.contains(part), "missing {part:?}:\n{config}");
    }
}

#[test]
fn deterministic_eval_repeats_every_episode() {
    let d = scratch().join("eval-det");
    eval(&d, &["--deterministic", "--seed", "1"]);
    let csv = read(&d.join("episodes.csv"));
    // Every episode starts at imitation frame 0 and the argmax policy does not sample: the three
    // episodes are the same episode (only the seed column differs).
    let rest: Vec<String> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').skip(2).collect::<Vec<_>>().join(","))
        .collect();
    assert_eq!(rest.len(), 3);
    assert!(rest.iter().all(|r| *r == rest[0]), "{csv}");
    assert!(read(&d.join("summary.md")).contains("deterministic"));
}

#[test]
fn record_with_a_trained_run_writes_mcap() {
    let out = scratch().join("rec").join("episode.mcap");
    let stdout = ok(&[
        "record",
        "--policy",
        trained_run().to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--seed",
        "2",
    ]);
    assert!(stdout.contains("recorded 1 episode(s)"), "{stdout}");
    let bytes = std::fs::read(&out).unwrap();
    assert!(bytes.starts_with(b"\x89MCAP0\r\n"), "not an MCAP file");
    assert!(PathBuf::from(format!("{}.config.toml", out.display())).is_file());
    // The checkpoint file itself works too.
    let ckpt = trained_run().join("checkpoint.bin");
    ok(&[
        "record",
        "--policy",
        ckpt.to_str().unwrap(),
        "--deterministic",
        "--out",
        out.to_str().unwrap(),
    ]);
}

#[test]
fn bad_input_is_a_one_line_error() {
    let missing = scratch().join("no-such-run");
    let err = one_line_error(&["eval", "--run", missing.to_str().unwrap()]);
    assert!(
        err.contains("no-such-run") && err.contains("no checkpoint"),
        "{err}"
    );
    // `--episodes 0` is refused by the argument parser (a usage error, exit code 2).
    let out = tfa(&[
        "eval",
        "--run",
        trained_run().to_str().unwrap(),
        "--episodes",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("'--episodes <EPISODES>'"));
    // A policy trained on the complete observation cannot act on the reduced one.
    let mcap = scratch().join("mismatch.mcap");
    let err = one_line_error(&[
        "record",
        "--policy",
        trained_run().to_str().unwrap(),
        "--obs",
        "reduced",
        "--out",
        mcap.to_str().unwrap(),
    ]);
    assert!(
        err.contains("checkpoint.bin") && err.contains("takes 91") && err.contains("gives 46"),
        "{err}"
    );
    // A policy trained without the gait-phase input refuses an environment with it, and says so.
    let phased = scratch().join("env_phase.toml");
    let thesis = read(&repo().join("configs/env.toml"));
    std::fs::write(
        &phased,
        thesis.replace(
            "obs = \"complete\"",
            "obs = \"complete\"\nphase_input = true",
        ),
    )
    .unwrap();
    let err = error_after_notes(&[
        "eval",
        "--run",
        trained_run().to_str().unwrap(),
        "--env-config",
        phased.to_str().unwrap(),
    ]);
    assert!(
        err.contains("takes 91")
            && err.contains("(complete observation + gait phase) gives 93")
            && err.contains("without the gait-phase input"),
        "{err}"
    );
    // The walking configuration's policy (gait-phase input, early termination): trains, evaluates
    // in its stored environment (episodes can end by the pose bound), and refuses the thesis one.
    let walk = scratch().join("walk");
    ok(&[
        "train",
        "--config",
        "configs/walk.toml",
        "--fine-tune-iterations",
        "0",
        "--out",
        walk.to_str().unwrap(),
        "--workers",
        "2",
        "--steps",
        "64",
        "--minibatch",
        "64",
        "--iterations",
        "2",
        "--hidden",
        "16",
    ]);
    let stored = read(&walk.join("config.toml"));
    assert!(stored.contains("phase_input = true"), "{stored}");
    let out = walk.join("eval-walk");
    ok(&[
        "eval",
        "--run",
        walk.to_str().unwrap(),
        "--episodes",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    // Under the common protocol every episode starts at frame 0 and no pose bound ends it; as
    // trained, the pose bound ends episodes and starts are drawn.
    let episodes = read(&out.join("episodes.csv"));
    assert!(!episodes.contains("terminated:pose_error"), "{episodes}");
    assert!(
        episodes
            .lines()
            .skip(1)
            .all(|l| l.split(',').nth(2) == Some("0")),
        "{episodes}"
    );
    // The evaluated environment ([env], after the run's training config) is the protocol's.
    let evaluated = read(&out.join("config.toml"));
    let (_, env) = evaluated.split_once("\n[env]").expect("[env] table");
    assert!(
        env.contains("random_start = false") && !env.contains("max_pose_error"),
        "{env}"
    );
    assert!(env.contains("phase_input = true"), "{env}");
    let out = walk.join("eval-as-trained");
    ok(&[
        "eval",
        "--run",
        walk.to_str().unwrap(),
        "--episodes",
        "3",
        "--as-trained",
        "--out",
        out.to_str().unwrap(),
    ]);
    let episodes = read(&out.join("episodes.csv"));
    assert!(episodes.contains("terminated:pose_error"), "{episodes}");
    let evaluated = read(&out.join("config.toml"));
    let (_, env) = evaluated.split_once("\n[env]").expect("[env] table");
    assert!(env.contains("max_pose_error = 0.5"), "{env}");
    let err = error_after_notes(&[
        "eval",
        "--run",
        walk.to_str().unwrap(),
        "--env-config",
        "configs/env.toml",
    ]);
    assert!(
        err.contains("takes 93")
            && err.contains("(complete observation) gives 91")
            && err.contains("trained with the gait-phase input"),
        "{err}"
    );
    // A classic-control run cannot drive the gait environment.
    let cart = scratch().join("cartpole");
    ok(&[
        "train",
        "--env",
        "cartpole",
        "--out",
        cart.to_str().unwrap(),
        "--workers",
        "1",
        "--steps",
        "32",
        "--minibatch",
        "32",
        "--iterations",
        "1",
        "--hidden",
        "8",
        "--categories",
        "2",
    ]);
    let err = one_line_error(&["eval", "--run", cart.to_str().unwrap()]);
    assert!(
        err.contains("config.toml") && err.contains("only gait runs"),
        "{err}"
    );
}

/// An evaluation replaces its folder whole: a file of an earlier evaluation that this one does not
/// write is gone, no staging folder is left, and a folder of other files is refused untouched.
#[test]
fn evaluation_replaces_its_folder_and_refuses_a_foreign_one() {
    let out = scratch().join("replaced");
    eval(&out, &[]);
    let stale = out.join("symmetry_left_right.md");
    std::fs::write(&stale, "an earlier evaluation's table").unwrap();
    eval(&out, &[]);
    assert!(out.join("summary.md").is_file() && !stale.exists());
    let leftovers: Vec<String> = std::fs::read_dir(scratch())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".replaced."))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    let foreign = scratch().join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let run = trained_run().to_str().unwrap().to_string();
    let err = one_line_error(&[
        "eval",
        "--run",
        &run,
        "--episodes",
        "1",
        "--out",
        foreign.to_str().unwrap(),
    ]);
    assert!(err.contains("holds files but no evaluation"), "{err}");
    assert_eq!(read(&foreign.join("notes.txt")), "mine");
}

/// A checkpoint written with other PPO settings than its folder's config.toml (copied from another
/// run) is refused by every command that acts with it, naming the setting and both values.
#[test]
fn a_checkpoint_of_other_settings_is_refused() {
    let copy = scratch().join("foreign-checkpoint");
    std::fs::create_dir_all(&copy).unwrap();
    for file in ["checkpoint.bin", "config.toml"] {
        std::fs::copy(trained_run().join(file), copy.join(file)).unwrap();
    }
    let config = read(&copy.join("config.toml"));
    assert!(config.contains("\ncategories = 5\n"), "{config}");
    std::fs::write(
        copy.join("config.toml"),
        config.replace("\ncategories = 5\n", "\ncategories = 7\n"),
    )
    .unwrap();
    let expected = "written with other settings than";
    let values = "(ppo.categories: 5 in the checkpoint, 7 in config.toml)";
    let run = copy.to_str().unwrap();
    let mcap = scratch().join("foreign.mcap");
    let json = scratch().join("foreign.json");
    for args in [
        vec!["eval", "--run", run, "--episodes", "1"],
        vec!["record", "--policy", run, "--out", mcap.to_str().unwrap()],
        vec![
            "export-policy",
            "--run",
            run,
            "--out",
            json.to_str().unwrap(),
        ],
    ] {
        let err = one_line_error(&args);
        assert!(
            err.contains("checkpoint.bin") && err.contains(expected) && err.contains(values),
            "{args:?}: {err}"
        );
    }
    assert!(!copy.join("eval").exists() && !mcap.exists() && !json.exists());
}
