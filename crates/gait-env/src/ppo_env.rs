//! The gait environment behind ppo's [`VecEnvironment`] interface (feature `ppo`): f32 ↔ f64
//! observations and actions, gait-env's episode status mapped onto ppo's (termination and
//! truncation kept apart), and the environments' snapshot (every simulator and episode state,
//! JSON) stored in ppo's checkpoint so a resumed run continues exactly.

use std::sync::Arc;

use ppo::{ActionSpace, StepBatch, VecEnvironment};

use crate::env::{EnvSnapshot, EnvSpec, EpisodeStatus};
use crate::error::EnvError;
use crate::vec_env::VecEnv;

/// `num_envs` gait environments of one spec, as a [`VecEnvironment`]: the whole set (`tfa train`)
/// or environments `first..first + num_envs` of a larger one (a rollout worker's share,
/// `ppo::distributed`, seeded as the whole set would seed them).
pub struct PpoVecEnv {
    inner: VecEnv,
    first: usize,
    space: ActionSpace,
    actions: Vec<f32>,
}

impl PpoVecEnv {
    /// `num_envs` environments of `spec` on rayon's global pool; the action space is the model's
    /// control ranges.
    pub fn new(spec: Arc<EnvSpec>, num_envs: usize) -> Result<PpoVecEnv, EnvError> {
        PpoVecEnv::share(spec, num_envs, 0, None)
    }

    /// Environments `first..first + num_envs` of a larger set, on `threads` threads of their own
    /// (`None`: rayon's global pool).
    pub fn share(
        spec: Arc<EnvSpec>,
        num_envs: usize,
        first: usize,
        threads: Option<usize>,
    ) -> Result<PpoVecEnv, EnvError> {
        let space = ActionSpace::new(spec.control_ranges())
            .map_err(|e| EnvError::Invalid(format!("gait control ranges: {e}")))?;
        let inner = VecEnv::new(spec, num_envs, threads)?;
        Ok(PpoVecEnv {
            inner,
            first,
            space,
            actions: Vec::new(),
        })
    }

    /// The index of the first environment in the whole set.
    pub fn first(&self) -> usize {
        self.first
    }
}

fn ppo_error(e: EnvError) -> ppo::EnvError {
    ppo::EnvError(e.to_string())
}

impl VecEnvironment for PpoVecEnv {
    fn name(&self) -> &str {
        "gait"
    }

    fn num_envs(&self) -> usize {
        self.inner.num_envs()
    }

    fn obs_dim(&self) -> usize {
        self.inner.obs_len()
    }

    fn action_space(&self) -> &ActionSpace {
        &self.space
    }

    fn reset(&mut self, seed: u64, obs: &mut [f64]) -> Result<(), ppo::EnvError> {
        let first = self.inner.reset_from(seed, self.first).map_err(ppo_error)?;
        obs.iter_mut().zip(first).for_each(|(o, &x)| *o = x as f64);
        Ok(())
    }

    fn step(&mut self, actions: &[f64], out: &mut StepBatch) -> Result<(), ppo::EnvError> {
        self.actions.clear();
        self.actions.extend(actions.iter().map(|&a| a as f32));
        let d = self.inner.obs_len();
        let step = self.inner.step(&self.actions).map_err(ppo_error)?;
        out.obs
            .iter_mut()
            .zip(step.observations)
            .for_each(|(o, &x)| *o = x as f64);
        for (i, status) in step.statuses.iter().enumerate() {
            out.reward[i] = step.rewards[i] as f64;
            out.status[i] = match status {
                EpisodeStatus::Running => ppo::EpisodeStatus::Running,
                EpisodeStatus::Terminated(_) => ppo::EpisodeStatus::Terminated,
                EpisodeStatus::Truncated => ppo::EpisodeStatus::Truncated,
            };
            if let Some(last) = step.final_observation(i) {
                out.final_obs[i * d..(i + 1) * d]
                    .iter_mut()
                    .zip(last)
                    .for_each(|(o, &x)| *o = x as f64);
            }
        }
        Ok(())
    }

    fn snapshot(&self) -> Option<Vec<u8>> {
        serde_json::to_vec(&self.inner.snapshot()).ok()
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), ppo::EnvError> {
        let snapshots: Vec<EnvSnapshot> = serde_json::from_slice(state).map_err(|e| {
            ppo::EnvError(format!("gait environment snapshot in the checkpoint: {e}"))
        })?;
        self.inner.restore(&snapshots).map_err(ppo_error)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::EnvConfig;

    /// A step through the adapter equals a step of gait-env's own `VecEnv` (f32 → f64), and the
    /// snapshot restores exactly.
    #[test]
    fn adapter_matches_the_vec_env_and_restores() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut config = EnvConfig::thesis();
        config.model = root.join(&config.model);
        config.imitation = root.join(&config.imitation);
        let spec = EnvSpec::load(config, None).unwrap();
        let mut adapter = PpoVecEnv::new(spec.clone(), 2).unwrap();
        let mut plain = VecEnv::new(spec, 2, None).unwrap();
        let d = adapter.obs_dim();
        let mut obs = vec![0.0; 2 * d];
        adapter.reset(7, &mut obs).unwrap();
        let first: Vec<f64> = plain.reset(7).unwrap().iter().map(|&x| x as f64).collect();
        assert_eq!(obs, first);
        let n = adapter.action_space().dim();
        let actions = vec![0.1; 2 * n];
        let saved = adapter.snapshot().unwrap();
        let mut out = StepBatch::new(2, d);
        adapter.step(&actions, &mut out).unwrap();
        let step = plain.step(&vec![0.1f32; 2 * n]).unwrap();
        let expected: Vec<f64> = step.observations.iter().map(|&x| x as f64).collect();
        assert_eq!(out.obs, expected);
        adapter.restore(&saved).unwrap();
        let mut again = StepBatch::new(2, d);
        adapter.step(&actions, &mut again).unwrap();
        assert_eq!(again.obs, out.obs);
        assert_eq!(again.reward, out.reward);
    }
}
