//! The walking levers (issue 13 part 3; DeepMimic, Peng et al. 2018): reference-state initialisation,
//! early termination on the pose, the gait-phase input and the foot-slip penalty. Each test fails
//! without the lever it checks.

mod common;

use std::sync::Arc;

use gait_env::{
    EnvSpec, EpisodeStatus, GaitEnv, N_COMPLETE, N_PHASE, N_REDUCED, ObsLayout, TerminationReason,
};

/// Reference-state initialisation: the drawn frame sets every coordinate *and* speed, the first step
/// is compared with the next frame, and the phase input starts at the drawn frame.
#[test]
fn random_start_sets_state_targets_and_phase_from_the_drawn_frame() {
    let spec = common::spec_with(|c| {
        c.episode.random_start = true;
        c.phase_input = true;
    });
    let motion = common::motion();
    let mut env = GaitEnv::new(spec.clone(), 11);
    let obs = env.reset().unwrap().to_vec();
    let f = env.frame();
    assert!(f > 0, "seed 11 should not draw frame 0");
    let data = env.sim().data();
    for (c, coordinate) in spec.model().coordinates.iter().enumerate() {
        if coordinate.locked {
            continue;
        }
        let name = &coordinate.name;
        assert!((data.q[c] - motion.frame(f)[c]).abs() < 1e-9, "{name}");
        let speed = motion.frame_speeds(f).unwrap()[c];
        assert!((data.qdot[c] - speed).abs() < 1e-9, "{name}_speed");
    }
    let angle = std::f64::consts::TAU * spec.phase().unwrap().at(f);
    assert_eq!(obs[N_COMPLETE], angle.sin() as f32);
    assert_eq!(obs[N_COMPLETE + 1], angle.cos() as f32);

    let o = env.step(&[0.1; 17]).unwrap();
    assert_eq!((o.info.step, o.info.frame), (1, f + 1));
    let data = env.sim().data();
    let im = spec.imitation();
    let (tp, ts) = im.tracked_targets(f + 1);
    let t = gait_env::reward_terms(
        &spec.config().reward,
        &gait_env::RewardInput {
            pelvis: im.pelvis_indices().map(|c| data.q[c]),
            pelvis_target: im.pelvis_target(f + 1, [0.0, 0.0]),
            positions: &im.tracked_indices().map(|c| data.q[c]),
            target_positions: &tp,
            speeds: &im.tracked_indices().map(|c| data.qdot[c]),
            target_speeds: &ts,
            controls: &[f64::from(0.1f32); 17],
            slip_speed: 0.0,
            end_effector_error: 0.0,
            contact_mismatch: 0.0,
        },
    );
    assert_eq!(
        (o.info.terms.goal, o.info.terms.position),
        (t.goal, t.position)
    );
    assert_eq!(o.info.terms.velocity, t.velocity);
    let angle = std::f64::consts::TAU * spec.phase().unwrap().at(f + 1);
    assert_eq!(env.observation()[N_COMPLETE], angle.sin() as f32);
    assert_eq!(spec.episode_limit(f), 1050.min(1056 - f - 1));
}

/// Runs the passive model (zero controls) from frame 0 until the episode ends; returns every step's
/// status and pose deviation from the step's imitation frame.
fn passive_episode(spec: &Arc<EnvSpec>) -> Vec<(EpisodeStatus, (f64, f64, f64))> {
    let mut env = GaitEnv::new(spec.clone(), 0);
    env.reset().unwrap();
    let mut steps = Vec::new();
    loop {
        let o = env.step(&[0.0; 17]).unwrap();
        let error = spec.pose_error(&env.sim().data().q, o.info.frame);
        steps.push((o.status, error));
        if o.status.is_done() {
            return steps;
        }
    }
}

/// Early termination: the first step whose joint RMS exceeds `max_pose_error` terminates the episode
/// with its own reason (not a truncation, not a fall), reporting the deviations; without the bound
/// the same step runs on.
#[test]
fn pose_error_terminates_at_the_first_step_beyond_the_bound() {
    let bound = 0.1;
    let free = passive_episode(&common::spec_with(|_| {}));
    let first_beyond = free
        .iter()
        .position(|(_, (rms, _, _))| *rms > bound)
        .expect("the passive model strays 0.1 rad RMS before it falls");
    assert_eq!(free[first_beyond].0, EpisodeStatus::Running);

    let spec = common::spec_with(|c| c.episode.max_pose_error = Some(bound));
    let bounded = passive_episode(&spec);
    assert_eq!(bounded.len(), first_beyond + 1);
    let (status, (rms, dy, dtilt)) = bounded[first_beyond];
    let EpisodeStatus::Terminated(TerminationReason::PoseError {
        joint_rms,
        pelvis_height_error,
        pelvis_tilt_error,
        ..
    }) = status
    else {
        panic!("expected a pose-error termination, got {status:?}");
    };
    assert_eq!(
        (joint_rms, pelvis_height_error, pelvis_tilt_error),
        (rms, dy, dtilt)
    );
    assert!(joint_rms > bound);
    assert_eq!(status.label(), "terminated:pose_error");
    // Bit-identical up to the termination: the bound changes nothing else.
    assert_eq!(&bounded[..first_beyond], &free[..first_beyond]);
}

/// Early termination on the pelvis height alone.
#[test]
fn pelvis_height_error_terminates() {
    let bound = 0.02;
    let free = passive_episode(&common::spec_with(|_| {}));
    let first_beyond = free
        .iter()
        .position(|(_, (_, dy, _))| *dy > bound)
        .expect("the passive model sinks 2 cm below the reference before it falls");
    let spec = common::spec_with(|c| c.episode.max_pelvis_height_error = Some(bound));
    let bounded = passive_episode(&spec);
    assert_eq!(bounded.len(), first_beyond + 1);
    assert!(matches!(
        bounded[first_beyond].0,
        EpisodeStatus::Terminated(TerminationReason::PoseError { pelvis_height_error, .. })
            if pelvis_height_error > bound
    ));
}

/// The phase input: 2 values after everything else (complete 93, reduced 48, augmented 46 + 45 + 2
/// with the predictor still reading the 46), the rest of the observation unchanged; the phase of the
/// thesis data advances by one stride per right heel strike.
#[test]
fn phase_input_appends_sin_cos_after_every_layout() {
    let plain = common::spec_with(|_| {});
    let phased = common::spec_with(|c| c.phase_input = true);
    assert_eq!((plain.obs_len(), phased.obs_len()), (91, 91 + N_PHASE));
    let names = phased.obs_names();
    assert_eq!(names.len(), 93);
    assert_eq!(names[91].0, "gait_phase_sin");
    assert_eq!(names[92].0, "gait_phase_cos");
    assert_eq!(
        phased.obs_description(),
        "complete observation + gait phase"
    );
    let mut a = GaitEnv::new(plain, 0);
    let mut b = GaitEnv::new(phased.clone(), 0);
    assert_eq!(a.reset().unwrap(), &b.reset().unwrap()[..91]);
    for _ in 0..5 {
        a.step(&[0.2; 17]).unwrap();
        b.step(&[0.2; 17]).unwrap();
    }
    assert_eq!(a.observation(), &b.observation()[..91]);
    let p = phased.phase().unwrap();
    let angle = std::f64::consts::TAU * p.at(5);
    assert_eq!(
        b.observation()[91..],
        [angle.sin() as f32, angle.cos() as f32]
    );
    // 175-FIX holds ≈ 10.5 s of walking: strides of a walk (0.8–1.6 s), the phase 0 at each strike.
    let strikes = p.heel_strikes();
    assert!(strikes.len() >= 5, "{strikes:?}");
    assert!(
        strikes
            .windows(2)
            .all(|w| (0.8..1.6).contains(&(w[1] - w[0]))),
        "{strikes:?}"
    );

    let reduced = common::spec_with(|c| {
        c.obs = ObsLayout::Reduced;
        c.phase_input = true;
    });
    assert_eq!(reduced.obs_len(), N_REDUCED + N_PHASE);
    let mut r = GaitEnv::new(reduced.clone(), 0);
    let obs = r.reset().unwrap();
    assert_eq!(obs.len(), 48);
    let angle = std::f64::consts::TAU * reduced.phase().unwrap().at(0);
    assert_eq!(obs[46..], [angle.sin() as f32, angle.cos() as f32]);

    let mut config = common::thesis_config();
    config.obs = ObsLayout::Augmented;
    config.phase_input = true;
    let file = config.imitation.clone();
    let augmented = EnvSpec::new(
        common::model(),
        common::motion(),
        &file,
        config,
        Some(Arc::new(common::FixedPredictor)),
    )
    .unwrap();
    let mut g = GaitEnv::new(augmented.clone(), 0);
    let obs = g.reset().unwrap().to_vec();
    assert_eq!(obs.len(), 93);
    assert_eq!(obs[N_REDUCED], 0.5);
    assert_eq!(obs[90], 0.5 + 44.0 / 100.0);
    let angle = std::f64::consts::TAU * augmented.phase().unwrap().at(0);
    assert_eq!(obs[91..], [angle.sin() as f32, angle.cos() as f32]);
}

/// Data too short for a stride: a clear error naming the file and the lever.
#[test]
fn phase_input_without_a_stride_is_an_error() {
    let mut config = common::thesis_config();
    config.phase_input = true;
    let file = config.imitation.clone();
    let e = EnvSpec::new(
        common::model(),
        common::truncated_motion(40),
        &file,
        config,
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("175-FIX.csv") && e.contains("phase_input"),
        "{e}"
    );
    assert!(e.contains("heel strike"), "{e}");
}

/// The slip penalty: its own reward term, w_slip · the mean slip speed of the loaded spheres the
/// simulator reports, subtracted from the total; the thesis (weight 0) reports 0.
#[test]
fn slip_penalty_is_reported_and_subtracted() {
    let weight = 0.5;
    let mut plain = GaitEnv::new(common::spec_with(|_| {}), 0);
    let mut slip = GaitEnv::new(common::spec_with(|c| c.reward.slip_weight = weight), 0);
    plain.reset().unwrap();
    slip.reset().unwrap();
    let mut penalised = 0;
    for _ in 0..30 {
        let a = plain.step(&[0.3; 17]).unwrap();
        let b = slip.step(&[0.3; 17]).unwrap();
        assert_eq!(a.info.terms.slip, 0.0);
        let contacts = &slip.sim().data().sphere_contacts;
        let loaded: Vec<f64> = contacts
            .iter()
            .filter(|c| c.normal_force > 20.0)
            .map(|c| c.slip_speed)
            .collect();
        let mean = if loaded.is_empty() {
            0.0
        } else {
            loaded.iter().sum::<f64>() / loaded.len() as f64
        };
        assert!((b.info.terms.slip - weight * mean).abs() < 1e-12);
        assert!((a.info.terms.total - b.info.terms.total - b.info.terms.slip).abs() < 1e-12);
        penalised += usize::from(b.info.terms.slip > 0.0);
        if a.status.is_done() {
            break;
        }
    }
    assert!(penalised > 0, "some loaded sphere should slip in 30 steps");
}

/// The walking reference (AB06, 2 strides of 14.44–16.83 s repeated) has a phase too: its strides last
/// ≈ 1.2 s each.
#[test]
fn walking_reference_has_a_phase() {
    let mut config = common::thesis_config();
    config.imitation = common::repo().join("data/AB06-walk.csv");
    config.phase_input = true;
    let spec = EnvSpec::load(config, None).unwrap();
    let strikes = spec.phase().unwrap().heel_strikes();
    assert!(strikes.len() >= 7, "{strikes:?}");
    assert!(
        strikes
            .windows(2)
            .all(|w| (1.0..1.4).contains(&(w[1] - w[0]))),
        "{strikes:?}"
    );
}

/// The per-step CSV of a phase environment names the two phase values after the layout's.
#[test]
fn steps_csv_names_the_phase_columns() {
    let spec = common::spec_with(|c| c.phase_input = true);
    let mut env = GaitEnv::new(spec, 0);
    env.reset().unwrap();
    let mut csv = gait_env::record::StepsCsv::new(&env);
    csv.push(&env, 0, None);
    let o = env.step(&[0.1; 17]).unwrap();
    csv.push(&env, 0, Some(&o));
    let lines: Vec<&str> = csv.text().lines().collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    assert!(header.ends_with(&["obs_gait_phase_sin", "obs_gait_phase_cos"]));
    for row in &lines[1..] {
        assert_eq!(row.split(',').count(), header.len(), "{row}");
    }
}

/// The foot-placement term: zero error in the reference pose wherever the pelvis is, a joint change
/// moves only that leg's spheres, and the step's r_feet is exp(−k·e_feet) of the state it reached.
#[test]
fn foot_placement_targets_follow_the_reference_relative_to_the_pelvis() {
    let spec = common::spec_with(|c| c.reward.end_effector_weight = 0.5);
    assert!(common::spec_with(|_| {}).foot_targets().is_none());
    let targets = spec.foot_targets().expect("weight > 0 builds the targets");
    let plan = spec.plan();
    let model = spec.model();
    let im = spec.imitation();
    assert_eq!(targets.n_frames(), im.n_frames());
    let mut poses = vec![musculo::kinematics::Pose::IDENTITY; model.bodies.len()];
    let f = 40;
    let mut q = im.coordinates(f).to_vec();
    assert!(targets.squared_error(plan, &q, f, &mut poses) < 1e-24);
    // The pelvis moved 0.3 m forward and 0.1 m up: the feet move with it, no error.
    q[im.pelvis_indices()[0]] += 0.3;
    q[im.pelvis_indices()[1]] += 0.1;
    assert!(targets.squared_error(plan, &q, f, &mut poses) < 1e-20);
    // Against another frame the same pose is off.
    assert!(targets.squared_error(plan, &q, f + 30, &mut poses) > 1e-3);
    // The right ankle bent by 0.2 rad: only the right foot's spheres move (right-foot spheres named
    // r_*), each on a circle about the ankle axis, so the error is positive and below
    // Σ (0.2·reach)² with reach < 0.25 m.
    let ankle = model.coordinate_index("ankle_angle_r").unwrap();
    q[ankle] += 0.2;
    let e = targets.squared_error(plan, &q, f, &mut poses);
    let right = plan
        .spheres
        .iter()
        .filter(|s| s.name.starts_with("r_"))
        .count();
    assert_eq!(right, 3);
    assert!(
        e > 1e-4 && e < right as f64 * (0.2f64 * 0.25).powi(2),
        "{e}"
    );
    plan.kinematics.body_poses(&q, &mut poses);
    let offsets: Vec<_> = plan
        .spheres
        .iter()
        .map(|s| poses[s.body].transform_point(&s.centre_in_body))
        .collect();
    let origin = nalgebra::Vector3::new(
        q[im.pelvis_indices()[0]],
        q[im.pelvis_indices()[1]],
        q[im.pelvis_indices()[2]],
    );
    let by_hand: f64 = offsets
        .iter()
        .zip(targets.frame(f))
        .zip(&plan.spheres)
        .map(|((c, t), s)| {
            let d = (c - origin - t).norm_squared();
            if !s.name.starts_with("r_") {
                assert!(d < 1e-20, "{} moved", s.name);
            }
            d
        })
        .sum();
    assert!((by_hand - e).abs() < 1e-15);

    let mut env = GaitEnv::new(spec.clone(), 3);
    env.reset().unwrap();
    let o = env.step(&[0.1; 17]).unwrap();
    let e = targets.squared_error(plan, &env.sim().data().q, o.info.frame, &mut poses);
    let k = spec.config().reward.end_effector_scale;
    assert_eq!(o.info.terms.end_effector, (-k * e).exp());
    assert!(o.info.terms.end_effector < 1.0);
}

/// Early termination on the pelvis lagging the reference: the passive model stays behind the walking
/// reference, and the first step beyond the bound terminates with the distance reported.
#[test]
fn pelvis_position_error_terminates() {
    let bound = 0.02;
    let free_spec = common::spec_with(|_| {});
    let mut env = GaitEnv::new(free_spec.clone(), 0);
    env.reset().unwrap();
    let mut distances = Vec::new();
    loop {
        let o = env.step(&[0.0; 17]).unwrap();
        distances.push(free_spec.pelvis_position_error(
            &env.sim().data().q,
            o.info.frame,
            [0.0; 2],
        ));
        if o.status.is_done() {
            break;
        }
    }
    let first_beyond = distances
        .iter()
        .position(|d| *d > bound)
        .expect("the passive model falls 10 cm behind the reference before it falls down");
    let spec = common::spec_with(|c| c.episode.max_pelvis_position_error = Some(bound));
    let mut env = GaitEnv::new(spec, 0);
    env.reset().unwrap();
    for step in 0..=first_beyond {
        let o = env.step(&[0.0; 17]).unwrap();
        if step < first_beyond {
            assert_eq!(o.status, EpisodeStatus::Running, "step {step}");
            continue;
        }
        let EpisodeStatus::Terminated(TerminationReason::PoseError {
            pelvis_position_error,
            ..
        }) = o.status
        else {
            panic!("expected a pose-error termination, got {:?}", o.status);
        };
        assert_eq!(pelvis_position_error, distances[first_beyond]);
    }
}

/// The first-frame share: with RSI, about that share of episodes starts at frame 0 (the evaluation
/// protocol's start), the others at the frames uniform starts draw; a share without RSI is refused.
#[test]
fn first_frame_share_starts_that_share_of_episodes_at_frame_zero() {
    let starts = |share: f64| {
        let spec = common::spec_with(|c| {
            c.episode.random_start = true;
            c.episode.first_frame_share = share;
        });
        let mut env = GaitEnv::new(spec, 3);
        (0..200)
            .map(|_| {
                env.reset().unwrap();
                env.frame()
            })
            .collect::<Vec<_>>()
    };
    let uniform = starts(0.0);
    let shared = starts(0.3);
    let at_zero = shared.iter().filter(|&&f| f == 0).count();
    assert!((40..=80).contains(&at_zero), "{at_zero} of 200 at frame 0");
    assert!(uniform.iter().filter(|&&f| f == 0).count() <= 2);
    // Every other episode starts where uniform starts put it.
    for (u, s) in uniform.iter().zip(&shared) {
        assert!(*s == 0 || s == u, "uniform {u}, with the share {s}");
    }
    assert_eq!(starts(1.0).iter().filter(|&&f| f != 0).count(), 0);

    let mut config = gait_env::EnvConfig::thesis();
    config.episode.first_frame_share = 0.3;
    let e = config
        .validate(std::path::Path::new("walk.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("walk.toml") && e.contains("needs episode.random_start"),
        "{e}"
    );
    config.episode.random_start = true;
    config.episode.first_frame_share = 1.5;
    let e = config
        .validate(std::path::Path::new("walk.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("first_frame_share = 1.5") && e.contains("[0, 1]"),
        "{e}"
    );
}

/// Lever 8 (early termination on a repeated step): `configs/walk_finetune_steps_env.toml` is the
/// fine-tuning environment with the lever on and nothing else changed; the evaluation protocol turns
/// it off; and a snapshot taken mid-episode carries the step detector, so a restored environment
/// continues bit-identically (observations, rewards, statuses).
#[test]
fn repeated_step_lever_is_one_field_off_in_evaluation_and_snapshotted() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let read =
        |name: &str| gait_env::EnvConfig::from_file(&root.join("configs").join(name)).unwrap();
    let steps = read("walk_finetune_steps_env.toml");
    let mut plain = read("walk_finetune_env.toml");
    assert!(steps.episode.terminate_on_repeated_step);
    assert!(!plain.episode.terminate_on_repeated_step);
    plain.episode.terminate_on_repeated_step = true;
    assert_eq!(plain, steps);
    assert!(!steps.evaluation().episode.terminate_on_repeated_step);
    assert!(!steps.to_toml().is_empty() && !plain.evaluation().to_toml().contains("repeated"));

    let mut config = steps.clone();
    config.model = root.join(&config.model);
    config.imitation = root.join(&config.imitation);
    config.episode.random_start = false;
    config.episode.first_frame_share = 0.0;
    let spec = EnvSpec::load(config, None).unwrap();
    let mut env = GaitEnv::new(spec.clone(), 3);
    env.reset().unwrap();
    let action = vec![0.3f32; spec.action_len()];
    for _ in 0..20 {
        env.step(&action).unwrap();
    }
    let snapshot = env.snapshot();
    // Checkpoints hold snapshots as JSON (`ppo_env`): the detector survives it exactly.
    let json = serde_json::to_string(&snapshot).unwrap();
    assert_eq!(
        serde_json::from_str::<gait_env::EnvSnapshot>(&json).unwrap(),
        snapshot
    );
    let mut fresh = GaitEnv::new(env.spec().clone(), 4);
    fresh.reset().unwrap();
    let json = serde_json::to_string(&fresh.snapshot()).unwrap();
    assert_eq!(
        serde_json::from_str::<gait_env::EnvSnapshot>(&json).unwrap(),
        fresh.snapshot()
    );
    let run = |env: &mut GaitEnv| {
        (0..30)
            .map_while(|_| {
                let o = env.step(&action).ok()?;
                let done = o.status.is_done();
                let r = (
                    o.reward.to_bits(),
                    o.status.label(),
                    env.observation().to_vec(),
                );
                (!done).then_some(r)
            })
            .collect::<Vec<_>>()
    };
    let first = run(&mut env);
    let mut restored = GaitEnv::new(spec, 99);
    restored.restore(&snapshot).unwrap();
    assert_eq!(run(&mut restored), first);
    // The snapshot's JSON without the detector (an older checkpoint) still reads.
    let mut json: serde_json::Value = serde_json::to_value(&snapshot).unwrap();
    json.as_object_mut().unwrap().remove("step_watch");
    let old: gait_env::EnvSnapshot = serde_json::from_value(json).unwrap();
    assert_eq!(old.step_watch, gait_env::step_watch::StepWatch::default());
}

/// The contact-timing lever on the walking reference: its feet alternate (each foot's touchdowns
/// ≈ one stride apart, stance shares near 60 %, never both feet unloaded for long); the step's penalty
/// is w · the share of feet whose simulated vertical force disagrees with the schedule; the thesis
/// (weight 0) has no schedule and reports 0.
#[test]
fn contact_timing_penalty_follows_the_reference_schedule() {
    let weight = 0.4;
    let mut config = common::thesis_config();
    config.imitation = common::repo().join("data/AB06-walk.csv");
    config.reward.contact_weight = weight;
    let spec = EnvSpec::load(config.clone(), None).unwrap();
    let schedule = spec.contact_schedule().unwrap();
    let feet = &spec.plan().feet;
    for (foot, name) in feet.iter().enumerate() {
        let share = schedule.loaded_share(foot);
        assert!(
            (0.5..0.75).contains(&share),
            "{}: stance share {share}",
            name
        );
        let touchdowns = schedule.touchdowns(foot);
        assert!(touchdowns.len() >= 7, "{}: {touchdowns:?}", name);
        // strides of 1.0–1.4 s at 10 ms per frame
        assert!(
            touchdowns
                .windows(2)
                .all(|w| (100..140).contains(&(w[1] - w[0]))),
            "{}: {touchdowns:?}",
            name
        );
    }
    // Alternation: between two touchdowns of one foot lies exactly one of the other's.
    let (right, left) = (schedule.touchdowns(0), schedule.touchdowns(1));
    for w in right.windows(2) {
        let between = left.iter().filter(|&&t| w[0] < t && t < w[1]).count();
        assert_eq!(between, 1, "right {w:?}, left {left:?}");
    }
    let mut env = GaitEnv::new(spec.clone(), 0);
    env.reset().unwrap();
    let mut thesis = common::thesis_config();
    thesis.imitation = config.imitation.clone();
    let mut plain = GaitEnv::new(EnvSpec::load(thesis, None).unwrap(), 0);
    plain.reset().unwrap();
    assert!(plain.spec().contact_schedule().is_none());
    let mut penalised = 0;
    for step in 0..40 {
        let o = env.step(&[0.05; 17]).unwrap();
        let p = plain.step(&[0.05; 17]).unwrap();
        assert_eq!(p.info.terms.contact, 0.0);
        let mut forces = vec![0.0; feet.len()];
        for (sphere, c) in spec
            .plan()
            .spheres
            .iter()
            .zip(&env.sim().data().sphere_contacts)
        {
            forces[sphere.foot] += c.force[1];
        }
        let wrong = schedule
            .frame(step + 1)
            .iter()
            .zip(&forces)
            .filter(|&(&r, &f)| r != (f > 20.0))
            .count();
        let expected = weight * wrong as f64 / feet.len() as f64;
        assert!(
            (o.info.terms.contact - expected).abs() < 1e-15,
            "step {step}"
        );
        assert!((p.info.terms.total - o.info.terms.total - o.info.terms.contact).abs() < 1e-12);
        penalised += usize::from(o.info.terms.contact > 0.0);
        if o.status.is_done() {
            break;
        }
    }
    assert!(
        penalised > 0,
        "a passive model should miss the schedule somewhere in 40 steps"
    );
}
