//! Same seed → bit-identical training; checkpoint + resume → identical to an uninterrupted run.

use ppo::{
    PolicyKind, PpoConfig,
    envs::{CartPole, SerialVecEnv},
    run::{RunOptions, train_in_dir},
};

fn config(policy: PolicyKind) -> PpoConfig {
    PpoConfig {
        seed: 7,
        num_envs: 4,
        num_steps: 128,
        iterations: 4,
        hidden_width: 32,
        categories: 3,
        minibatch_size: 128,
        policy,
        ..PpoConfig::default()
    }
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("ppo-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn same_seed_gives_bit_identical_training() {
    for policy in [PolicyKind::Categorical, PolicyKind::Gaussian] {
        let run = || {
            let c = config(policy);
            let mut env = SerialVecEnv::<CartPole>::new(c.num_envs, 500);
            let mut metrics = Vec::new();
            let t = ppo::train(&c, &mut env, &mut |_, m| {
                metrics.push(m.without_timing());
                Ok(())
            })
            .unwrap();
            (t.policy().clone(), t.value().clone(), metrics)
        };
        let (a, b) = (run(), run());
        assert_eq!(a.2, b.2, "{policy:?}: metrics differ");
        assert!(a.0 == b.0 && a.1 == b.1, "{policy:?}: weights differ");
        // A different seed gives a different run (the test can fail).
        let c = PpoConfig {
            seed: 8,
            ..config(policy)
        };
        let mut env = SerialVecEnv::<CartPole>::new(c.num_envs, 500);
        let other = ppo::train(&c, &mut env, &mut |_, _| Ok(())).unwrap();
        assert!(other.policy() != &a.0);
    }
}

#[test]
fn resume_continues_exactly() {
    for policy in [PolicyKind::Categorical, PolicyKind::Gaussian] {
        let full = config(policy);
        let straight_dir = temp_dir(&format!("straight-{policy:?}"));
        let options = |dir: &std::path::Path, resume| RunOptions {
            dir: dir.to_path_buf(),
            resume,
            checkpoint_every: 1,
            title: "test".into(),
            stop: None,
        };
        let mut env = SerialVecEnv::<CartPole>::new(full.num_envs, 500);
        let (straight, straight_metrics) =
            train_in_dir(&full, &mut env, &options(&straight_dir, false), &mut |_| {}).unwrap();

        let split_dir = temp_dir(&format!("split-{policy:?}"));
        let half = PpoConfig {
            iterations: 2,
            ..full.clone()
        };
        let mut env = SerialVecEnv::<CartPole>::new(full.num_envs, 500);
        train_in_dir(&half, &mut env, &options(&split_dir, false), &mut |_| {}).unwrap();
        // A fresh process would build a fresh environment: do the same.
        let mut env = SerialVecEnv::<CartPole>::new(full.num_envs, 500);
        let (resumed, resumed_metrics) =
            train_in_dir(&full, &mut env, &options(&split_dir, true), &mut |_| {}).unwrap();

        assert_eq!(resumed.iteration, 4);
        assert!(
            resumed.policy() == straight.policy() && resumed.value() == straight.value(),
            "{policy:?}"
        );
        assert_eq!(resumed.obs_norm, straight.obs_norm);
        let strip =
            |m: &[ppo::IterationMetrics]| m.iter().map(|x| x.without_timing()).collect::<Vec<_>>();
        assert_eq!(strip(&resumed_metrics), strip(&straight_metrics));
        // The CSVs agree too, except for the wall-time columns.
        let csv = |dir: &std::path::Path| {
            ppo::run::read_metrics(&dir.join(ppo::run::METRICS_FILE), 4)
                .unwrap()
                .iter()
                .map(|m| m.without_timing())
                .collect::<Vec<_>>()
        };
        assert_eq!(csv(&split_dir), csv(&straight_dir));
        assert!(split_dir.join(ppo::run::CURVE_FILE).exists());

        // Starting fresh over an existing run, or resuming with another config, is refused.
        let mut env = SerialVecEnv::<CartPole>::new(full.num_envs, 500);
        let err = train_in_dir(&full, &mut env, &options(&split_dir, false), &mut |_| {})
            .unwrap_err()
            .to_string();
        assert!(err.contains("already holds a run"), "{err}");
        let other = PpoConfig {
            gamma: 0.9,
            iterations: 6,
            ..full.clone()
        };
        let err = train_in_dir(&other, &mut env, &options(&split_dir, true), &mut |_| {})
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("field 'gamma' differs") && err.contains("checkpoint.bin"),
            "{err}"
        );
        // A corrupt checkpoint gives a one-line error naming the file.
        let ckpt = split_dir.join(ppo::run::CHECKPOINT_FILE);
        let mut bytes = std::fs::read(&ckpt).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0xff;
        std::fs::write(&ckpt, bytes).unwrap();
        let err = train_in_dir(&full, &mut env, &options(&split_dir, true), &mut |_| {})
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("checksum mismatch") && !err.contains('\n'),
            "{err}"
        );
        for d in [straight_dir, split_dir] {
            std::fs::remove_dir_all(d).unwrap();
        }
    }
}

/// Issue 15 part 2: the first iteration is checkpointed whatever `checkpoint_every`, and a stop
/// request ends training after the current iteration with a checkpoint of it (so a run interrupted
/// by SIGINT/SIGTERM resumes from there).
#[test]
fn first_iteration_and_stop_request_are_checkpointed() {
    static STOP: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
    let config = PpoConfig {
        iterations: 50,
        ..config(PolicyKind::Categorical)
    };
    let dir = temp_dir("stop");
    let options = RunOptions {
        dir: dir.clone(),
        resume: false,
        checkpoint_every: 0,
        title: "test".into(),
        stop: Some(&STOP),
    };
    let checkpoint = dir.join(ppo::run::CHECKPOINT_FILE);
    let mut env = SerialVecEnv::<CartPole>::new(config.num_envs, 500);
    let mut seen = Vec::new();
    let (trainer, history) = train_in_dir(&config, &mut env, &options, &mut |m| {
        seen.push((
            m.iteration,
            ppo::inference::checkpoint_progress(&checkpoint).ok(),
        ));
        if m.iteration == 3 {
            STOP.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    })
    .unwrap();
    assert_eq!(seen[0].1.map(|p| p.0), Some(1), "{seen:?}");
    assert_eq!(
        seen[1].1.map(|p| p.0),
        Some(1),
        "no checkpoint at 2: {seen:?}"
    );
    assert_eq!((trainer.iteration, history.len()), (4, 4));
    let (done, _) = ppo::inference::checkpoint_progress(&checkpoint).unwrap();
    assert_eq!(done, 4, "the stopped iteration is checkpointed");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Fine-tuning (`run::fine_tune_in_dir`): the new run starts at iteration 0 with the source run's
/// networks, optimiser states and normaliser, under its own seed and settings, deterministically;
/// networks of another shape are refused with the file named.
#[test]
fn fine_tuning_continues_the_learner_in_a_new_run() {
    let source = config(PolicyKind::Categorical);
    let source_dir = temp_dir("fine-source");
    let options = |dir: &std::path::Path, resume| RunOptions {
        dir: dir.to_path_buf(),
        resume,
        checkpoint_every: 0,
        title: "fine-tune".into(),
        stop: None,
    };
    let mut env = SerialVecEnv::<CartPole>::new(source.num_envs, 500);
    let (trained, _) =
        train_in_dir(&source, &mut env, &options(&source_dir, false), &mut |_| {}).unwrap();
    let checkpoint = source_dir.join(ppo::run::CHECKPOINT_FILE);

    let tuned = PpoConfig {
        seed: 8,
        iterations: 2,
        ent_coef: 0.0,
        ..source.clone()
    };
    let run = |name: &str| {
        let dir = temp_dir(name);
        let mut env = SerialVecEnv::<CartPole>::new(tuned.num_envs, 500);
        let adopted = ppo::run::fine_tune_in_dir(&tuned, &mut env, &dir, &checkpoint).unwrap();
        assert_eq!((adopted.iteration, adopted.global_step), (4, 4 * 4 * 128));
        let mut env = SerialVecEnv::<CartPole>::new(tuned.num_envs, 500);
        let start = ppo::Trainer::load_checkpoint(
            tuned.clone(),
            &mut env,
            &dir.join(ppo::run::CHECKPOINT_FILE),
        )
        .unwrap();
        assert_eq!(start.iteration, 0);
        assert!(start.policy() == trained.policy() && start.value() == trained.value());
        assert_eq!(start.obs_norm, trained.obs_norm);
        let mut env = SerialVecEnv::<CartPole>::new(tuned.num_envs, 500);
        train_in_dir(&tuned, &mut env, &options(&dir, true), &mut |_| {})
            .unwrap()
            .0
    };
    let (a, b) = (run("fine-a"), run("fine-b"));
    assert_eq!(a.iteration, 2);
    assert!(a.policy() == b.policy() && a.obs_norm == b.obs_norm);
    assert!(a.policy() != trained.policy(), "fine-tuning trains");

    let wider = PpoConfig {
        hidden_width: 16,
        ..tuned.clone()
    };
    let mut env = SerialVecEnv::<CartPole>::new(wider.num_envs, 500);
    let e = ppo::run::fine_tune_in_dir(&wider, &mut env, &temp_dir("fine-wide"), &checkpoint)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("checkpoint.bin") && e.contains("network shapes differ"),
        "{e}"
    );
    // Both networks' widths, as found and as expected.
    assert!(
        e.contains("in the checkpoint,") && e.contains("→16→16→") && e.contains(" expected)"),
        "{e}"
    );
}
