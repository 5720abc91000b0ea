//! Behaviour cloning: pre-training the PPO policy on (observation, action) pairs of a reference
//! controller before PPO starts (tfa's `--init static-opt` warm start, where the actions are the
//! static-optimization controls of the imitation motion).
//!
//! The policy's parameters θ minimise the negative log-likelihood of the reference actions,
//! `NLL(θ) = −(1/N) Σ_i log π_θ(a_i | s_i)` (maximum-likelihood behaviour cloning; Pomerleau 1991,
//! doi:10.1162/neco.1991.3.1.88), over mini-batches with Adam. For the categorical policy a continuous
//! reference control is first mapped to the **nearest category** of its actuator
//! (`round((u − low)/(high − low)·(K − 1))`, clamped to 0..K−1); the gradient with respect to the
//! logits is `(1/N)(p − onehot)` ([`crate::policy`]). For the Gaussian policy the target is the
//! normalised action `2(u − low)/(high − low) − 1`; only the mean network is trained (log σ stays at
//! its initial value so PPO keeps its exploration).
//!
//! The observations also update the trainer's running observation normaliser first, so the
//! cloned policy sees the same normalised inputs PPO will feed it. The value network is not touched.

use std::path::Path;

use nn::{Adam, AdamConfig, ForwardCache, Matrix, Mode};
use rand::{RngExt, SeedableRng, rngs::StdRng};

use crate::config::PpoConfig;
use crate::env::VecEnvironment;
use crate::policy::{ActionHead, DistCache, Policy};
use crate::{PpoError, Trainer};

/// Behaviour-cloning settings.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BcConfig {
    /// Passes over the data set (default 30).
    pub epochs: usize,
    /// Samples per Adam step (default 256).
    pub minibatch_size: usize,
    /// Adam learning rate (default 1e-3).
    pub learning_rate: f64,
    /// Seed of the mini-batch shuffling (default 0).
    pub seed: u64,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self {
            epochs: 30,
            minibatch_size: 256,
            learning_rate: 1e-3,
            seed: 0,
        }
    }
}

/// What behaviour cloning achieved.
#[derive(Clone, Debug, PartialEq)]
pub struct BcReport {
    /// Number of (observation, action) pairs.
    pub samples: usize,
    /// Epochs run.
    pub epochs: usize,
    /// Mean NLL per sample before the first step.
    pub initial_nll: f64,
    /// Mean NLL per sample after the last epoch.
    pub final_nll: f64,
    /// Fraction of actuator actions where the policy's most probable category is the target one
    /// (categorical policy; for the Gaussian, the fraction within 0.1 of the target).
    pub accuracy: f64,
}

/// The stored action (category index, or normalised Gaussian target) of each environment action in
/// `env_actions` (rows of A), into `out`.
pub fn stored_actions(policy: &Policy, env_actions: &[f64], out: &mut Vec<f32>) {
    let a = policy.action_dim();
    out.clear();
    for (i, &u) in env_actions.iter().enumerate() {
        let j = i % a;
        let (lo, hi) = (policy.action_space.low[j], policy.action_space.high[j]);
        let unit = if hi > lo {
            ((u - lo) / (hi - lo)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(match &policy.head {
            ActionHead::Categorical { categories } => {
                (unit * (*categories - 1) as f64).round() as f32
            }
            ActionHead::Gaussian { .. } => (2.0 * unit - 1.0) as f32,
        });
    }
}

fn bc_error(message: impl Into<String>) -> PpoError {
    PpoError::Run(format!("behaviour cloning: {}", message.into()))
}

impl Trainer {
    /// Pre-trains the policy on `observations` (raw, rows of the environment's observation size)
    /// and `env_actions` (rows of A, environment units); see the module doc.
    pub fn behaviour_clone(
        &mut self,
        observations: &[f64],
        env_actions: &[f64],
        config: &BcConfig,
    ) -> Result<BcReport, PpoError> {
        let d = self.obs_norm_dim();
        let a = self.policy.policy.action_dim();
        if d == 0 || !observations.len().is_multiple_of(d) || !env_actions.len().is_multiple_of(a) {
            return Err(bc_error(format!(
                "{} observation values and {} action values are not whole rows of {d} and {a}",
                observations.len(),
                env_actions.len()
            )));
        }
        let n = observations.len() / d;
        if n == 0 || env_actions.len() / a != n {
            return Err(bc_error(format!(
                "{n} observations but {} actions",
                env_actions.len() / a
            )));
        }
        let bad_rate = config.learning_rate.is_nan() || config.learning_rate <= 0.0;
        if config.epochs == 0 || config.minibatch_size == 0 || bad_rate {
            return Err(bc_error(
                "epochs, minibatch_size and learning_rate must be > 0",
            ));
        }
        if observations
            .iter()
            .chain(env_actions)
            .any(|v| !v.is_finite())
        {
            return Err(bc_error("non-finite observation or action"));
        }
        if self.config.normalize_obs {
            self.obs_norm.update(observations);
        }
        let mut inputs = Matrix::default();
        self.normalize(observations, &mut inputs);
        let mut stored = Vec::new();
        stored_actions(&self.policy.policy, env_actions, &mut stored);
        let targets = Matrix::from_vec(n, a, stored)?;

        let policy = &mut self.policy.policy;
        let mut opt = Adam::new(
            AdamConfig {
                lr: config.learning_rate as f32,
                ..AdamConfig::default()
            },
            &policy.net.params(),
        );
        let mut grads = policy.net.zero_grads();
        let (mut cache, mut dist) = (ForwardCache::default(), DistCache::default());
        let (mut grad_out, mut grad_log_std) = (Matrix::default(), Matrix::default());
        let (mut mb_obs, mut mb_act) = (Matrix::default(), Matrix::default());
        let (mut logp, mut entropy, mut coef) = (Vec::new(), Vec::new(), Vec::new());
        let mut rng = StdRng::seed_from_u64(config.seed);
        let initial_nll = mean_nll(policy, &inputs, &targets);
        let mut order: Vec<usize> = (0..n).collect();
        for _ in 0..config.epochs {
            // Fisher–Yates shuffle with the explicit seeded RNG.
            for i in (1..n).rev() {
                order.swap(i, rng.random_range(0..=i));
            }
            for mb in order.chunks(config.minibatch_size) {
                let m = mb.len();
                mb_obs.gather_rows(&inputs, mb);
                mb_act.gather_rows(&targets, mb);
                let out = policy.net.forward(&mb_obs, Mode::Train, &mut cache);
                logp.resize(m, 0.0);
                entropy.resize(m, 0.0);
                policy.log_prob_entropy(out, &mb_act, &mut logp, &mut entropy, &mut dist);
                // L = −(1/m) Σ log π: ∂L/∂log π = −1/m.
                coef.clear();
                coef.resize(m, -1.0 / m as f32);
                policy.backward(
                    cache.output(),
                    &mb_act,
                    &coef,
                    0.0,
                    &dist,
                    &mut grad_out,
                    &mut grad_log_std,
                );
                policy.net.backward(&mut cache, &grad_out, &mut grads);
                opt.step(&mut policy.net.params_mut(), &mut grads.tensors);
            }
        }
        let final_nll = mean_nll(policy, &inputs, &targets);
        let accuracy = accuracy(policy, &inputs, &targets);
        Ok(BcReport {
            samples: n,
            epochs: config.epochs,
            initial_nll,
            final_nll,
            accuracy,
        })
    }

    fn obs_norm_dim(&self) -> usize {
        self.next_obs.len() / self.episode_length.len().max(1)
    }
}

/// Mean −log π(target | obs) over all rows.
fn mean_nll(policy: &Policy, inputs: &Matrix, targets: &Matrix) -> f64 {
    let mut cache = ForwardCache::default();
    let out = policy.net.infer(inputs, &mut cache);
    let n = inputs.rows();
    let (mut logp, mut entropy) = (vec![0.0; n], vec![0.0; n]);
    policy.log_prob_entropy(
        out,
        targets,
        &mut logp,
        &mut entropy,
        &mut DistCache::default(),
    );
    -logp.iter().map(|&l| l as f64).sum::<f64>() / n as f64
}

/// Fraction of actuator actions whose most probable value is the target (see [`BcReport::accuracy`]).
fn accuracy(policy: &Policy, inputs: &Matrix, targets: &Matrix) -> f64 {
    let mut cache = ForwardCache::default();
    let out = policy.net.infer(inputs, &mut cache);
    let a = policy.action_dim();
    let mut hits = 0usize;
    for r in 0..out.rows() {
        let (row, target) = (out.row(r), targets.row(r));
        for j in 0..a {
            let hit = match &policy.head {
                ActionHead::Categorical { categories: k } => {
                    let z = &row[j * k..(j + 1) * k];
                    let best = (0..*k).fold(0, |b, c| if z[c] > z[b] { c } else { b });
                    best == target[j] as usize
                }
                ActionHead::Gaussian { .. } => (row[j] - target[j]).abs() < 0.1,
            };
            hits += usize::from(hit);
        }
    }
    hits as f64 / (out.rows() * a) as f64
}

/// Starts a run in `dir` from a behaviour-cloned policy: builds the trainer (seeded from `config`,
/// resetting `env`), clones, and writes `dir/checkpoint.bin` (iteration 0) and an empty
/// `dir/metrics.csv`, so that [`crate::run::train_in_dir`] with `resume = true` continues with PPO.
/// Refuses a directory that already holds a checkpoint.
pub fn warm_start_in_dir(
    config: &PpoConfig,
    env: &mut dyn VecEnvironment,
    dir: &Path,
    observations: &[f64],
    env_actions: &[f64],
    bc: &BcConfig,
) -> Result<BcReport, PpoError> {
    let checkpoint = dir.join(crate::run::CHECKPOINT_FILE);
    if checkpoint.exists() {
        return Err(PpoError::Run(format!(
            "{}: already holds a run (checkpoint.bin); choose another directory",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| PpoError::Run(format!("{}: {e}", dir.display())))?;
    let mut trainer = Trainer::new(config.clone(), env)?;
    let report = trainer.behaviour_clone(observations, env_actions, bc)?;
    trainer.save_checkpoint(env, &checkpoint)?;
    let mut header = crate::metrics::CSV_HEADER.join(",");
    header.push('\n');
    nn::write_atomic(&dir.join(crate::run::METRICS_FILE), header.as_bytes())?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::{CartPole, SerialVecEnv};

    fn small_config() -> PpoConfig {
        PpoConfig {
            num_envs: 2,
            num_steps: 16,
            minibatch_size: 16,
            hidden_width: 16,
            categories: 3,
            ..PpoConfig::default()
        }
    }

    /// A synthetic expert on CartPole's observation space (push right when the pole leans right):
    /// cloning drives the NLL down and the argmax accuracy up, deterministically for a seed.
    #[test]
    fn cloning_fits_a_reference_controller_deterministically() {
        let run = || {
            let mut env = SerialVecEnv::<CartPole>::new(2, 500);
            let mut trainer = Trainer::new(small_config(), &mut env).unwrap();
            let mut rng = StdRng::seed_from_u64(7);
            let (mut obs, mut act) = (Vec::new(), Vec::new());
            for _ in 0..400 {
                let o: [f64; 4] = std::array::from_fn(|_| rng.random_range(-0.2..0.2));
                obs.extend_from_slice(&o);
                let low = trainer.policy().action_space.low[0];
                let high = trainer.policy().action_space.high[0];
                act.push(if o[2] > 0.0 { high } else { low });
            }
            trainer
                .behaviour_clone(
                    &obs,
                    &act,
                    &BcConfig {
                        epochs: 40,
                        ..BcConfig::default()
                    },
                )
                .unwrap()
        };
        let report = run();
        assert!(report.final_nll < 0.6 * report.initial_nll, "{report:?}");
        assert!(report.accuracy > 0.9, "{report:?}");
        assert_eq!(report, run());
    }

    #[test]
    fn mismatched_rows_are_refused() {
        let mut env = SerialVecEnv::<CartPole>::new(2, 500);
        let mut trainer = Trainer::new(small_config(), &mut env).unwrap();
        let err = trainer
            .behaviour_clone(&[0.0; 8], &[0.0; 3], &BcConfig::default())
            .unwrap_err();
        assert!(
            err.to_string().contains("2 observations but 3 actions"),
            "{err}"
        );
    }
}
