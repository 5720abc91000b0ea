//! A soak run: many episodes under uniformly random controls (the harshest input: the prosthesis
//! slams into its limits, muscles switch fully on and off every step), counting what must never
//! happen — a non-finite observation or reward, a non-finite simulated state, an environment error,
//! a panic. Memory is the caller's to measure (it is an OS matter) from [`soak`]'s per-episode
//! callback; `tfa soak` compares the resident set after the first 100 episodes with the end.
//!
//! Deterministic: the environment is seeded with `seed` and the random controls with `seed` mixed
//! with a constant; after a panic or an error the environment is rebuilt with the episode number
//! mixed into the seed (the episodes before a failure are those of a clean run).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;

use crate::env::{EnvSpec, EpisodeStatus, GaitEnv, TerminationReason};
use crate::policy::{Policy, RandomPolicy};

/// Mixed into the seed of the random controls, so they differ from the environment's own stream.
const CONTROLS: u64 = 0x5eed_c0de_0000_0001;

/// Counts of a soak run so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SoakReport {
    /// Episodes finished (terminated, truncated, or cut by an error or panic).
    pub episodes: u64,
    /// Environment steps taken.
    pub steps: u64,
    /// Episodes ended by a fall (pelvis too low) or, with early termination configured, by the pose
    /// straying from the reference or a repeated step.
    pub falls: u64,
    /// Episodes ended by the time limit.
    pub truncations: u64,
    /// Episodes ended because the simulated state became non-finite (a named termination, but a
    /// divergence of the simulator all the same).
    pub non_finite_states: u64,
    /// Episodes in which an observation or a reward held a NaN or an infinity.
    pub non_finite_values: u64,
    /// Episodes ended by an environment error (reset or step returned `Err`).
    pub errors: u64,
    /// Episodes ended by a panic.
    pub panics: u64,
    /// The first error or panic message, with its episode.
    pub first_failure: Option<String>,
}

impl SoakReport {
    /// Whether nothing that must never happen happened (no non-finite value or state, no error, no
    /// panic).
    pub fn clean(&self) -> bool {
        self.non_finite_states == 0
            && self.non_finite_values == 0
            && self.errors == 0
            && self.panics == 0
    }
}

/// How one episode ended.
enum Ending {
    Done(EpisodeStatus, u64, bool),
    Error(String, u64),
}

/// Runs `episodes` episodes of `spec` under random controls; `after_episode(episode, report)` is
/// called after each (0-based episode index, counts so far).
pub fn soak(
    spec: Arc<EnvSpec>,
    episodes: u64,
    seed: u64,
    mut after_episode: impl FnMut(u64, &SoakReport),
) -> SoakReport {
    let mut report = SoakReport::default();
    let mut env = GaitEnv::new(spec.clone(), seed);
    let mut policy = RandomPolicy::new(spec.control_ranges_f32(), seed ^ CONTROLS);
    let mut obs = vec![0.0f32; spec.obs_len()];
    let mut action = vec![0.0f32; spec.action_len()];
    for episode in 0..episodes {
        let ending = catch_unwind(AssertUnwindSafe(|| {
            run_episode(&mut env, &mut policy, &mut obs, &mut action)
        }));
        report.episodes += 1;
        let failure = match ending {
            Ok(Ending::Done(status, steps, non_finite_values)) => {
                report.steps += steps;
                report.non_finite_values += u64::from(non_finite_values);
                match status {
                    EpisodeStatus::Terminated(TerminationReason::NonFinite) => {
                        report.non_finite_states += 1
                    }
                    EpisodeStatus::Terminated(
                        TerminationReason::PelvisTooLow { .. }
                        | TerminationReason::PoseError { .. }
                        | TerminationReason::RepeatedStep { .. },
                    ) => report.falls += 1,
                    EpisodeStatus::Truncated => report.truncations += 1,
                    EpisodeStatus::Running => {}
                }
                None
            }
            Ok(Ending::Error(message, steps)) => {
                report.steps += steps;
                report.errors += 1;
                Some(format!("episode {episode}: error: {message}"))
            }
            Err(payload) => {
                report.panics += 1;
                let message = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "(no message)".into());
                Some(format!("episode {episode}: panic: {message}"))
            }
        };
        if let Some(failure) = failure {
            report.first_failure.get_or_insert(failure);
            // The environment may be mid-step: start from a fresh one.
            env = GaitEnv::new(spec.clone(), seed ^ episode.wrapping_add(1).rotate_left(32));
        }
        after_episode(episode, &report);
    }
    report
}

/// One episode from reset to its end: (status, steps, whether a non-finite value was observed).
fn run_episode(
    env: &mut GaitEnv,
    policy: &mut dyn Policy,
    obs: &mut [f32],
    action: &mut [f32],
) -> Ending {
    let mut steps = 0u64;
    let mut non_finite = false;
    match env.reset() {
        Ok(o) => obs.copy_from_slice(o),
        Err(e) => return Ending::Error(e.to_string(), steps),
    }
    non_finite |= obs.iter().any(|v| !v.is_finite());
    loop {
        policy.act(obs, action);
        let outcome = match env.step(action) {
            Ok(outcome) => outcome,
            Err(e) => return Ending::Error(e.to_string(), steps),
        };
        steps += 1;
        obs.copy_from_slice(env.observation());
        non_finite |= !outcome.reward.is_finite() || obs.iter().any(|v| !v.is_finite());
        if outcome.status.is_done() {
            return Ending::Done(outcome.status, steps, non_finite);
        }
    }
}
