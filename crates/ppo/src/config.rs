//! PPO hyper-parameters. The defaults have one source of truth: the `[ppo]` table of
//! `configs/thesis.toml` (thesis Table 3.3, one comment per value), embedded at compile time and
//! parsed by [`PpoConfig::thesis`] (= [`PpoConfig::default`]).

use serde::{Deserialize, Serialize};

/// The action distribution of the policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyKind {
    /// One categorical over `categories` equally spaced values per actuator (thesis §3.2).
    Categorical,
    /// Diagonal Gaussian on normalised actions in [−1, 1] with a state-independent log σ
    /// (the thesis's future work; CleanRL `ppo_continuous_action.py`).
    Gaussian,
}

/// An optimiser and its hyper-parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum OptimizerConfig {
    /// Adam.
    Adam {
        /// Learning rate.
        lr: f64,
        /// β1.
        beta1: f64,
        /// β2.
        beta2: f64,
        /// ε.
        eps: f64,
        /// Global gradient-norm clip (absent: none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_grad_norm: Option<f64>,
    },
    /// Stochastic gradient descent.
    Sgd {
        /// Learning rate.
        lr: f64,
        /// Momentum (0: plain SGD).
        momentum: f64,
        /// Global gradient-norm clip (absent: none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        max_grad_norm: Option<f64>,
    },
}

impl OptimizerConfig {
    /// The learning rate.
    pub fn lr(&self) -> f64 {
        match *self {
            OptimizerConfig::Adam { lr, .. } | OptimizerConfig::Sgd { lr, .. } => lr,
        }
    }

    /// What is wrong with the settings other than the learning rate, if anything: a clip norm
    /// ≤ 0 (0 zeroes every step, a negative one climbs the loss), β outside [0, 1) (β1 = 1 divides
    /// by a zero bias correction), ε ≤ 0, momentum outside [0, 1).
    fn problem(&self) -> Option<String> {
        let clip = match *self {
            OptimizerConfig::Adam {
                beta1,
                beta2,
                eps,
                max_grad_norm,
                ..
            } => {
                for (name, b) in [("beta1", beta1), ("beta2", beta2)] {
                    if !(0.0..1.0).contains(&b) {
                        return Some(format!("{name} {b} not in [0, 1)"));
                    }
                }
                if eps.is_nan() || eps <= 0.0 {
                    return Some(format!("eps {eps} must be > 0"));
                }
                max_grad_norm
            }
            OptimizerConfig::Sgd {
                momentum,
                max_grad_norm,
                ..
            } => {
                if !(0.0..1.0).contains(&momentum) {
                    return Some(format!("momentum {momentum} not in [0, 1)"));
                }
                max_grad_norm
            }
        };
        match clip {
            Some(c) if c.is_nan() || c <= 0.0 => Some(format!("max_grad_norm {c} must be > 0")),
            _ => None,
        }
    }

    /// The same optimiser with learning rate `lr`.
    pub fn with_lr(mut self, new_lr: f64) -> OptimizerConfig {
        match &mut self {
            OptimizerConfig::Adam { lr, .. } | OptimizerConfig::Sgd { lr, .. } => *lr = new_lr,
        }
        self
    }
}

/// All PPO hyper-parameters (CleanRL `ppo.py` names where they exist).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoConfig {
    /// Base seed of every random stream (initialisation, environment resets, sampling, shuffles).
    pub seed: u64,
    /// Parallel environments ("workers") N.
    pub num_envs: usize,
    /// Steps per environment per iteration T.
    pub num_steps: usize,
    /// PPO iterations (rollout + update).
    pub iterations: usize,
    /// Hidden layers of the policy and of the value network.
    pub hidden_layers: usize,
    /// Units per hidden layer (tanh).
    pub hidden_width: usize,
    /// Action distribution.
    pub policy: PolicyKind,
    /// Values per actuator K of the categorical policy, 2..=21.
    pub categories: usize,
    /// Initial log σ of the Gaussian policy (normalised action units).
    pub init_log_std: f64,
    /// Discount γ.
    pub gamma: f64,
    /// GAE λ.
    pub gae_lambda: f64,
    /// Surrogate clipping ε.
    pub clip_coef: f64,
    /// Entropy bonus coefficient.
    pub ent_coef: f64,
    /// Update epochs per iteration.
    pub update_epochs: usize,
    /// Mini-batch size.
    pub minibatch_size: usize,
    /// Normalise advantages per mini-batch.
    pub norm_adv: bool,
    /// Running observation normalisation (saved with the model).
    pub normalize_obs: bool,
    /// Clip normalised observations to ±this.
    pub obs_clip: f64,
    /// Optimiser of the policy.
    pub policy_optimizer: OptimizerConfig,
    /// Optimiser of the value network.
    pub value_optimizer: OptimizerConfig,
}

/// The thesis configuration file (`configs/thesis.toml`), embedded.
pub const THESIS_TOML: &str = include_str!("../../../configs/thesis.toml");

impl PpoConfig {
    /// The thesis configuration: the `[ppo]` table of [`THESIS_TOML`].
    pub fn thesis() -> Self {
        #[derive(Deserialize)]
        struct File {
            ppo: PpoConfig,
        }
        let file: File = toml::from_str(THESIS_TOML).expect("configs/thesis.toml parses (tested)");
        file.ppo
    }
}

impl Default for PpoConfig {
    /// [`PpoConfig::thesis`].
    fn default() -> Self {
        Self::thesis()
    }
}

/// A configuration value out of range; the message names the field and what was expected.
#[derive(Debug, thiserror::Error)]
#[error("config field '{field}': {message}")]
pub struct ConfigError {
    /// The field (e.g. `categories`).
    pub field: &'static str,
    /// What was expected.
    pub message: String,
}

impl PpoConfig {
    /// Samples per iteration, `num_envs × num_steps`.
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.num_steps
    }

    /// Bytes a [`crate::Trainer`] of this configuration allocates for an environment of `obs_dim`
    /// observations and `action_dim` actuators, the environments themselves excluded: both
    /// networks (f32 weights, gradients and two optimiser moments), the rollout buffer, the
    /// per-environment vectors and the forward caches of a mini-batch and of the inference batch.
    /// An estimate (within a factor of about 2), computed in `u128` so absurd sizes cannot
    /// overflow: it lets a caller refuse a configuration before allocating it.
    pub fn memory_estimate(&self, obs_dim: usize, action_dim: usize) -> u128 {
        let (h, layers) = (self.hidden_width as u128, self.hidden_layers as u128);
        let (obs, actions) = (obs_dim as u128, action_dim as u128);
        let head = match self.policy {
            PolicyKind::Categorical => actions * self.categories as u128,
            PolicyKind::Gaussian => actions,
        };
        let params = |outputs: u128| {
            obs * h + h + layers.saturating_sub(1) * (h * h + h) + h * outputs + outputs
        };
        const F32: u128 = 4;
        let networks = (params(head) + params(1)) * F32 * 4;
        let rows = (self.num_envs as u128) * (self.num_steps as u128);
        // obs and stored actions (f32) plus six per-sample scalars (log-prob, reward, done, value,
        // advantage, return) at up to 8 bytes.
        let rollout = rows * ((obs + actions) * F32 + 6 * 8);
        let envs = self.num_envs as u128 * (obs * 8 * 3 + actions * 8 + head * F32);
        // Activations kept for the backward pass (pre- and post-activation of every layer) of
        // both networks.
        let batch = (self.minibatch_size as u128) + (self.num_envs as u128);
        let caches = batch * (layers * h * 2 + head + obs) * F32 * 2;
        networks + rollout + envs + caches
    }

    /// Checks every field; the first problem is reported.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let err = |field, message: String| Err(ConfigError { field, message });
        let positive = [
            ("iterations", self.iterations),
            ("num_envs", self.num_envs),
            ("num_steps", self.num_steps),
            ("hidden_layers", self.hidden_layers),
            ("hidden_width", self.hidden_width),
            ("update_epochs", self.update_epochs),
            ("minibatch_size", self.minibatch_size),
        ];
        for (field, v) in positive {
            if v == 0 {
                return err(field, "expected at least 1".into());
            }
        }
        if !(2..=21).contains(&self.categories) {
            return err("categories", format!("{} not in 2..=21", self.categories));
        }
        if self.minibatch_size > self.batch_size() {
            return err(
                "minibatch_size",
                format!(
                    "{} exceeds num_envs × num_steps = {}",
                    self.minibatch_size,
                    self.batch_size()
                ),
            );
        }
        for (field, v) in [("gamma", self.gamma), ("gae_lambda", self.gae_lambda)] {
            if !(0.0..=1.0).contains(&v) {
                return err(field, format!("{v} not in [0, 1]"));
            }
        }
        if self.clip_coef.is_nan() || self.clip_coef <= 0.0 {
            return err("clip_coef", format!("{} must be > 0", self.clip_coef));
        }
        if self.ent_coef.is_nan() || self.ent_coef < 0.0 {
            return err("ent_coef", format!("{} must be ≥ 0", self.ent_coef));
        }
        if self.obs_clip.is_nan() || self.obs_clip <= 0.0 {
            return err("obs_clip", format!("{} must be > 0", self.obs_clip));
        }
        if !self.init_log_std.is_finite() {
            return err("init_log_std", "must be finite".into());
        }
        for (field, o) in [
            ("policy_optimizer", &self.policy_optimizer),
            ("value_optimizer", &self.value_optimizer),
        ] {
            if !(o.lr().is_finite() && o.lr() > 0.0) {
                return err(field, format!("lr {} must be finite and > 0", o.lr()));
            }
            if let Some(message) = o.problem() {
                return err(field, message);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn memory_estimate_of_the_thesis_and_of_absurd_sizes() {
        let c = PpoConfig::default();
        // Thesis: 91 observations, 17 actuators × 5 categories, 2 × 228 units, 15 360 samples.
        let bytes = c.memory_estimate(91, 17);
        // Networks ≈ 2 × 80 k parameters × 16 B ≈ 2.6 MB; rollout ≈ 15 360 × (108 × 4 + 48) ≈ 7.4 MB.
        assert!((8_000_000..20_000_000).contains(&bytes), "{bytes}");
        let huge = PpoConfig {
            hidden_width: 100_000_000,
            ..c.clone()
        };
        assert!(huge.memory_estimate(91, 17) > 1u128 << 50);
        let many = PpoConfig {
            num_envs: 100_000_000,
            ..c
        };
        assert!(many.memory_estimate(91, 17) > 1u128 << 40);
    }

    /// Pins the embedded file to Table 3.3 (a hand-written second copy on purpose: it catches
    /// accidental edits of `configs/thesis.toml`).
    #[test]
    fn thesis_file_holds_table_3_3() {
        let c = PpoConfig::thesis();
        assert_eq!((c.num_envs, c.num_steps, c.iterations), (10, 1536, 700));
        assert_eq!((c.hidden_layers, c.hidden_width, c.categories), (2, 228, 5));
        assert_eq!(
            (c.gamma, c.gae_lambda, c.clip_coef, c.ent_coef),
            (0.99, 0.95, 0.2, 0.01)
        );
        assert_eq!((c.update_epochs, c.minibatch_size), (4, 512));
        assert_eq!(c.policy, PolicyKind::Categorical);
        assert!(matches!(c.policy_optimizer, OptimizerConfig::Adam { lr, .. } if lr == 1e-3));
        assert!(matches!(c.value_optimizer, OptimizerConfig::Sgd { .. }));
        c.validate().unwrap();
        let bad = PpoConfig {
            categories: 22,
            ..c
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "config field 'categories': 22 not in 2..=21"
        );
    }

    /// Optimiser settings that would silently train wrongly are refused, naming the optimiser.
    #[test]
    fn optimiser_settings_that_break_training_are_refused() {
        let c = PpoConfig::thesis();
        let with = |policy: OptimizerConfig| PpoConfig {
            policy_optimizer: policy,
            ..c.clone()
        };
        let adam = |beta1, eps, max_grad_norm| OptimizerConfig::Adam {
            lr: 1e-3,
            beta1,
            beta2: 0.999,
            eps,
            max_grad_norm,
        };
        for (optimizer, message) in [
            (adam(1.0, 1e-5, None), "beta1 1 not in [0, 1)"),
            (adam(0.9, 0.0, None), "eps 0 must be > 0"),
            (
                adam(0.9, 1e-5, Some(-0.5)),
                "max_grad_norm -0.5 must be > 0",
            ),
            (adam(0.9, 1e-5, Some(0.0)), "max_grad_norm 0 must be > 0"),
            (
                adam(0.9, 1e-5, None).with_lr(f64::INFINITY),
                "lr inf must be finite and > 0",
            ),
            (
                adam(0.9, 1e-5, None).with_lr(f64::NAN),
                "lr NaN must be finite and > 0",
            ),
            (
                OptimizerConfig::Sgd {
                    lr: 0.1,
                    momentum: -0.1,
                    max_grad_norm: None,
                },
                "momentum -0.1 not in [0, 1)",
            ),
        ] {
            assert_eq!(
                with(optimizer).validate().unwrap_err().to_string(),
                format!("config field 'policy_optimizer': {message}")
            );
        }
        with(adam(0.0, 1e-8, Some(0.5))).validate().unwrap();
    }
}
