//! Cost of the environment on top of the simulator (issue: env step ≤ 1.1 × bare sim step).
//!
//! - `sim_step`: `Sim::step` alone, the thesis model from imitation frame 0, constant controls, reset
//!   to frame 0 every 30 steps;
//! - `env_step_complete` / `env_step_reduced`: `GaitEnv::step` (the same sim step + the observation +
//!   the reward terms + status), same controls, episodes truncated at 30 steps and reset the same way.
//!
//! - `observation_and_reward`: only what the environment adds, on a fixed simulator state: the
//!   complete observation (`ObsPlan::write_complete`) and the reward terms (`reward_terms` against an
//!   imitation frame) — the overhead measured directly, free of the sim step's noise.
//!
//! - `env_episode_paired`: one 30-step episode (reset + 30 steps) of the environment, each measured
//!   right after the same episode of the bare simulator; prints the paired ratio env/sim, which is
//!   robust to load drifting between criterion's separate benchmarks on a shared machine.
//!
//! Both loops reset with identical frequency and state, so the difference is observation + reward +
//! bookkeeping. Run: `cargo bench -p gait-env --bench env_step`.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use gait_env::{EnvConfig, EnvSpec, EpisodeStatus, GaitEnv, ObsLayout};
use musculo::motion::Motion;
use musculo::sim::Sim;

/// Steps per episode in both loops (shorter than the ≈ 47 steps the weakly activated model takes to
/// fall below 0.6 m, so no episode terminates early and both loops reset equally often).
const EPISODE: usize = 30;
/// Constant control of every actuator (muscle excitation 0.05, actuator control 0.05).
const CONTROL: f64 = 0.05;

fn config(obs: ObsLayout) -> EnvConfig {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut c = EnvConfig::thesis();
    c.model = root.join(&c.model);
    c.imitation = root.join(&c.imitation);
    c.obs = obs;
    c.episode.max_episode_steps = EPISODE;
    c
}

fn spec(obs: ObsLayout) -> Arc<EnvSpec> {
    let c = config(obs);
    let model = Arc::new(gait_env::load_model(&c.model).expect("thesis model"));
    let motion = Motion::read(&c.imitation, &model).expect("imitation data");
    let file = c.imitation.clone();
    EnvSpec::new(model, motion, &file, c, None).expect("env spec")
}

fn bench(c: &mut Criterion) {
    let complete = spec(ObsLayout::Complete);
    let reduced = spec(ObsLayout::Reduced);

    let mut sim = Sim::from_plan(complete.plan().clone());
    let init = complete.imitation().initial_state(0, [0.0, 0.0]);
    let controls = vec![CONTROL; complete.action_len()];
    sim.reset(&init).expect("reset");
    let mut k = 0;
    c.bench_function("sim_step", |b| {
        b.iter(|| {
            if k == EPISODE {
                sim.reset(&init).expect("reset");
                k = 0;
            }
            k += 1;
            sim.step(&controls).expect("step")
        })
    });

    let action = vec![CONTROL as f32; complete.action_len()];
    for (name, spec) in [
        ("env_step_complete", complete),
        ("env_step_reduced", reduced),
    ] {
        let mut env = GaitEnv::new(spec, 0);
        env.reset().expect("reset");
        c.bench_function(name, |b| {
            b.iter(|| {
                let outcome = env.step(&action).expect("step");
                assert!(
                    !matches!(outcome.status, EpisodeStatus::Terminated(_)),
                    "bench episode terminated early"
                );
                if outcome.status.is_done() {
                    env.reset().expect("reset");
                }
                outcome.reward
            })
        });
    }
}

fn bench_overhead(c: &mut Criterion) {
    let spec = spec(ObsLayout::Complete);
    let mut sim = Sim::from_plan(spec.plan().clone());
    sim.reset(&spec.imitation().initial_state(0, [0.0, 0.0]))
        .expect("reset");
    for _ in 0..10 {
        sim.step(&vec![CONTROL; spec.action_len()]).expect("step");
    }
    let data = sim.data();
    let im = spec.imitation();
    let mut obs = vec![0.0f32; spec.obs_len()];
    let mut applied = vec![0.0; spec.action_len()];
    c.bench_function("observation_and_reward", |b| {
        b.iter(|| {
            spec.obs_plan().write_complete(data, &mut obs);
            let n = data.excitations.len();
            applied[..n].copy_from_slice(&data.excitations);
            for (u, a) in applied[n..].iter_mut().zip(&data.actuators) {
                *u = a.control;
            }
            let tracked = im.tracked_indices();
            let (tp, ts) = im.tracked_targets(10);
            let terms = gait_env::reward_terms(
                &spec.config().reward,
                &gait_env::RewardInput {
                    pelvis: im.pelvis_indices().map(|c| data.q[c]),
                    pelvis_target: im.pelvis_target(10, [0.0, 0.0]),
                    positions: &tracked.map(|c| data.q[c]),
                    target_positions: &tp,
                    speeds: &tracked.map(|c| data.qdot[c]),
                    target_speeds: &ts,
                    controls: &applied,
                    // The thesis reward (no slip penalty, no foot placement) reads no contact.
                    slip_speed: 0.0,
                    end_effector_error: 0.0,
                    contact_mismatch: 0.0,
                },
            );
            (obs[0], terms.total)
        })
    });
}

fn bench_paired(c: &mut Criterion) {
    let spec = spec(ObsLayout::Complete);
    let mut sim = Sim::from_plan(spec.plan().clone());
    let init = spec.imitation().initial_state(0, [0.0, 0.0]);
    let controls = vec![CONTROL; spec.action_len()];
    let action = vec![CONTROL as f32; spec.action_len()];
    let mut env = GaitEnv::new(spec, 0);
    let (mut sim_total, mut env_total) = (Duration::ZERO, Duration::ZERO);
    c.bench_function("env_episode_paired", |b| {
        b.iter_custom(|iters| {
            let mut env_time = Duration::ZERO;
            for _ in 0..iters {
                let t = Instant::now();
                sim.reset(&init).expect("reset");
                for _ in 0..EPISODE {
                    black_box(sim.step(&controls).expect("step"));
                }
                sim_total += t.elapsed();
                let t = Instant::now();
                env.reset().expect("reset");
                for _ in 0..EPISODE {
                    black_box(env.step(&action).expect("step"));
                }
                env_time += t.elapsed();
            }
            env_total += env_time;
            env_time
        })
    });
    eprintln!(
        "env_episode_paired: env / bare sim = {:.4} (over {:.1} s of simulator time)",
        env_total.as_secs_f64() / sim_total.as_secs_f64(),
        sim_total.as_secs_f64()
    );
}

criterion_group!(benches, bench, bench_overhead, bench_paired);
criterion_main!(benches);
