//! [`VecEnv`]: N environments stepped in parallel (rayon), with auto-reset.
//!
//! Determinism: every environment owns its simulator and RNG (seeded by [`env_seed`] from one seed)
//! and environments never share mutable state, so results are bit-identical whatever the number of
//! threads; the outputs are gathered in environment order.
//!
//! Auto-reset: when an episode ends, its last observation is kept in the final-observation buffer
//! (for bootstrapping on truncation), the environment is reset at once, and the returned observation is
//! the first one of the next episode.

use std::sync::Arc;

use rayon::prelude::*;

use crate::env::{EnvSnapshot, EnvSpec, EpisodeStatus, GaitEnv, StepInfo, StepOutcome};
use crate::error::EnvError;

/// The seed of environment `index` derived from `seed` (SplitMix64 of seed and index, so nearby seeds
/// and indices give unrelated streams).
pub fn env_seed(seed: u64, index: usize) -> u64 {
    let mut z = seed
        ^ (index as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One environment and its last result.
struct Slot {
    env: GaitEnv,
    final_obs: Vec<f32>,
    outcome: Option<StepOutcome>,
}

/// The result of [`VecEnv::step`], borrowed from the VecEnv's buffers (environment-major).
#[derive(Debug, Clone, Copy)]
pub struct VecStep<'a> {
    /// Observations after the step (the reset observation for environments whose episode ended),
    /// `num_envs × obs_len`.
    pub observations: &'a [f32],
    /// Rewards.
    pub rewards: &'a [f32],
    /// Statuses.
    pub statuses: &'a [EpisodeStatus],
    /// Reward terms, counters and episode summaries.
    pub infos: &'a [StepInfo],
    final_observations: &'a [f32],
    obs_len: usize,
}

impl VecStep<'_> {
    /// The last observation of environment `i`'s finished episode (`None` while running).
    pub fn final_observation(&self, i: usize) -> Option<&[f32]> {
        self.statuses[i]
            .is_done()
            .then(|| &self.final_observations[i * self.obs_len..(i + 1) * self.obs_len])
    }
}

/// N environments.
pub struct VecEnv {
    spec: Arc<EnvSpec>,
    slots: Vec<Slot>,
    pool: Option<rayon::ThreadPool>,
    observations: Vec<f32>,
    rewards: Vec<f32>,
    statuses: Vec<EpisodeStatus>,
    infos: Vec<StepInfo>,
    final_observations: Vec<f32>,
}

impl VecEnv {
    /// `num_envs` environments on `threads` worker threads (`None`: rayon's global pool). Call
    /// [`VecEnv::reset`] before stepping.
    pub fn new(
        spec: Arc<EnvSpec>,
        num_envs: usize,
        threads: Option<usize>,
    ) -> Result<VecEnv, EnvError> {
        if num_envs == 0 {
            return Err(EnvError::Invalid(
                "num_envs = 0 (expected at least one environment)".into(),
            ));
        }
        let pool = match threads {
            None => None,
            Some(0) => {
                return Err(EnvError::Invalid(
                    "threads = 0 (expected at least one)".into(),
                ));
            }
            Some(n) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| EnvError::Invalid(format!("cannot start {n} threads: {e}")))?,
            ),
        };
        let obs_len = spec.obs_len();
        let slots = (0..num_envs)
            .map(|i| Slot {
                env: GaitEnv::new(spec.clone(), env_seed(0, i)),
                final_obs: vec![0.0; obs_len],
                outcome: None,
            })
            .collect();
        Ok(VecEnv {
            observations: vec![0.0; num_envs * obs_len],
            rewards: vec![0.0; num_envs],
            statuses: vec![EpisodeStatus::Running; num_envs],
            infos: Vec::with_capacity(num_envs),
            final_observations: vec![0.0; num_envs * obs_len],
            spec,
            slots,
            pool,
        })
    }

    /// Number of environments.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Observation length per environment.
    pub fn obs_len(&self) -> usize {
        self.spec.obs_len()
    }

    /// Action length per environment.
    pub fn action_len(&self) -> usize {
        self.spec.action_len()
    }

    /// The shared spec.
    pub fn spec(&self) -> &Arc<EnvSpec> {
        &self.spec
    }

    /// Environment `i`.
    pub fn env(&self, i: usize) -> &GaitEnv {
        &self.slots[i].env
    }

    /// The current observations (`num_envs × obs_len`).
    pub fn observations(&self) -> &[f32] {
        &self.observations
    }

    /// The state of every environment (for exact resumption of training).
    pub fn snapshot(&self) -> Vec<EnvSnapshot> {
        self.slots.iter().map(|slot| slot.env.snapshot()).collect()
    }

    /// Restores states taken by [`VecEnv::snapshot`] (same spec and number of environments).
    pub fn restore(&mut self, snapshots: &[EnvSnapshot]) -> Result<(), EnvError> {
        if snapshots.len() != self.slots.len() {
            return Err(EnvError::Invalid(format!(
                "snapshot of {} environments, expected {}",
                snapshots.len(),
                self.slots.len()
            )));
        }
        let obs_len = self.obs_len();
        for ((slot, snapshot), out) in self
            .slots
            .iter_mut()
            .zip(snapshots)
            .zip(self.observations.chunks_mut(obs_len))
        {
            slot.env.restore(snapshot)?;
            slot.outcome = None;
            out.copy_from_slice(slot.env.observation());
        }
        self.statuses.fill(EpisodeStatus::Running);
        Ok(())
    }

    /// Seeds environment i with `env_seed(seed, i)` and resets every environment.
    pub fn reset(&mut self, seed: u64) -> Result<&[f32], EnvError> {
        self.reset_from(seed, 0)
    }

    /// Seeds environment i with `env_seed(seed, first + i)` and resets every environment: these
    /// are environments `first..first + num_envs` of a larger set (a rollout worker's share, see
    /// `ppo::distributed`), seeded as that set's [`VecEnv::reset`] would seed them.
    pub fn reset_from(&mut self, seed: u64, first: usize) -> Result<&[f32], EnvError> {
        let obs_len = self.obs_len();
        let work = |slots: &mut [Slot]| {
            slots
                .par_iter_mut()
                .enumerate()
                .map(|(i, slot)| {
                    slot.env.seed(env_seed(seed, first + i));
                    slot.outcome = None;
                    slot.env.reset().map(|_| ())
                })
                .collect::<Result<Vec<()>, EnvError>>()
        };
        match &self.pool {
            Some(pool) => pool.install(|| work(&mut self.slots)),
            None => work(&mut self.slots),
        }?;
        for (slot, out) in self.slots.iter().zip(self.observations.chunks_mut(obs_len)) {
            out.copy_from_slice(slot.env.observation());
        }
        self.statuses.fill(EpisodeStatus::Running);
        Ok(&self.observations)
    }

    /// Steps every environment with its slice of `actions` (`num_envs × action_len`), resetting those
    /// whose episode ended.
    pub fn step(&mut self, actions: &[f32]) -> Result<VecStep<'_>, EnvError> {
        let (n, a_len, obs_len) = (self.num_envs(), self.action_len(), self.obs_len());
        if actions.len() != n * a_len {
            return Err(EnvError::ActionDimension {
                expected: n * a_len,
                actual: actions.len(),
            });
        }
        let work = |slots: &mut [Slot]| {
            slots
                .par_iter_mut()
                .zip(actions.par_chunks(a_len))
                .map(|(slot, action)| {
                    let outcome = slot.env.step(action)?;
                    if outcome.status.is_done() {
                        slot.final_obs.copy_from_slice(slot.env.observation());
                        slot.env.reset()?;
                    }
                    slot.outcome = Some(outcome);
                    Ok(())
                })
                .collect::<Result<Vec<()>, EnvError>>()
        };
        match &self.pool {
            Some(pool) => pool.install(|| work(&mut self.slots)),
            None => work(&mut self.slots),
        }?;
        self.infos.clear();
        for (i, slot) in self.slots.iter().enumerate() {
            let Some(outcome) = slot.outcome else {
                return Err(EnvError::Invalid(format!(
                    "environment {i} produced no step result"
                )));
            };
            self.observations[i * obs_len..(i + 1) * obs_len]
                .copy_from_slice(slot.env.observation());
            if outcome.status.is_done() {
                self.final_observations[i * obs_len..(i + 1) * obs_len]
                    .copy_from_slice(&slot.final_obs);
            }
            self.rewards[i] = outcome.reward as f32;
            self.statuses[i] = outcome.status;
            self.infos.push(outcome.info);
        }
        Ok(VecStep {
            observations: &self.observations,
            rewards: &self.rewards,
            statuses: &self.statuses,
            infos: &self.infos,
            final_observations: &self.final_observations,
            obs_len,
        })
    }
}
