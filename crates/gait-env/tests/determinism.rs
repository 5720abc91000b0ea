//! The same seed gives bit-identical VecEnv rollouts with 1 and with 2 threads (auto-reset, random
//! starts and the other walking levers — phase input, early termination, slip penalty — included).

mod common;

use gait_env::{EpisodeStatus, Policy, RandomPolicy, VecEnv};

/// Observations, rewards and statuses of `steps` steps of 3 environments.
fn rollout(
    threads: usize,
    seed: u64,
    steps: usize,
) -> (Vec<f32>, Vec<f32>, Vec<EpisodeStatus>, Vec<f32>) {
    let spec = common::spec_with(|c| {
        c.episode.random_start = true;
        c.episode.max_episode_steps = 12;
        c.phase_input = true;
        c.episode.max_pose_error = Some(0.3);
        c.reward.slip_weight = 0.2;
    });
    let mut venv = VecEnv::new(spec.clone(), 3, Some(threads)).unwrap();
    let mut obs_log = venv.reset(seed).unwrap().to_vec();
    let mut policy = RandomPolicy::new(spec.control_ranges_f32(), seed);
    let (a_len, o_len) = (venv.action_len(), venv.obs_len());
    let mut actions = vec![0.0; 3 * a_len];
    let (mut rewards, mut statuses, mut finals) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..steps {
        for i in 0..3 {
            let obs = venv.observations()[i * o_len..(i + 1) * o_len].to_vec();
            policy.act(&obs, &mut actions[i * a_len..(i + 1) * a_len]);
        }
        let step = venv.step(&actions).unwrap();
        obs_log.extend_from_slice(step.observations);
        rewards.extend_from_slice(step.rewards);
        statuses.extend_from_slice(step.statuses);
        for i in 0..3 {
            if let Some(f) = step.final_observation(i) {
                finals.extend_from_slice(f);
            }
        }
    }
    (obs_log, rewards, statuses, finals)
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn same_seed_same_rollout_for_any_thread_count() {
    let one = rollout(1, 42, 30);
    let two = rollout(2, 42, 30);
    assert_eq!(bits(&one.0), bits(&two.0), "observations");
    assert_eq!(bits(&one.1), bits(&two.1), "rewards");
    assert_eq!(one.2, two.2, "statuses");
    assert_eq!(bits(&one.3), bits(&two.3), "final observations");
    // 30 steps with 12-step episodes: every environment auto-reset at least twice.
    assert!(one.2.iter().filter(|s| s.is_done()).count() >= 6);
    assert!(!one.3.is_empty());
    // A different seed gives a different rollout.
    assert_ne!(bits(&rollout(1, 43, 30).1), bits(&one.1));
}

#[test]
fn vec_env_auto_reset_matches_a_single_env() {
    // One VecEnv environment against a GaitEnv seeded the way the VecEnv seeds environment 0: the
    // final observation is the finished episode's last one and the returned observation is the next
    // episode's first.
    let spec = common::spec_with(|c| {
        c.episode.random_start = true;
        c.episode.max_episode_steps = 5;
    });
    let mut venv = VecEnv::new(spec.clone(), 1, Some(1)).unwrap();
    let mut env = gait_env::GaitEnv::new(spec.clone(), gait_env::env_seed(9, 0));
    assert_eq!(bits(venv.reset(9).unwrap()), bits(env.reset().unwrap()));
    let action = vec![0.05f32; spec.action_len()];
    let mut finished = 0;
    for _ in 0..12 {
        let single = env.step(&action).unwrap();
        let step = venv.step(&action).unwrap();
        assert_eq!(step.statuses[0], single.status);
        assert_eq!(step.rewards[0], single.reward as f32);
        assert_eq!(step.infos[0], single.info);
        if single.status.is_done() {
            finished += 1;
            assert_eq!(
                bits(step.final_observation(0).unwrap()),
                bits(env.observation())
            );
            assert_eq!(bits(step.observations), bits(env.reset().unwrap()));
        } else {
            assert!(step.final_observation(0).is_none());
            assert_eq!(bits(step.observations), bits(env.observation()));
        }
    }
    assert_eq!(finished, 2);
}
