//! Checkpoints: one `nn` archive (versioned, checksummed, written atomically) holding the policy,
//! the value network, both optimiser states, the observation normaliser, the iteration and step
//! counters, the per-environment episode accumulators, the current observations and — when the
//! environment supports it — an environment snapshot.
//!
//! The RNG state is `(seed, iteration)` (see [`crate::Trainer`]): every random stream is derived
//! from them, so no generator state needs saving. Resuming from a checkpoint therefore continues
//! bit-identically to an uninterrupted run on a CPU with the same vector instructions
//! (matrixmultiply picks its AVX/FMA kernels at run time, and they sum in different orders),
//! provided the environment can snapshot itself. If it
//! cannot ([`VecEnvironment::snapshot`] returns `None`), resume resets the environments with a
//! seed derived from `(seed, iteration)` and starts fresh episodes (documented deviation).

use std::path::Path;

use nn::{Archive, ArchiveWriter, Mlp};

use crate::{
    PpoConfig, PpoError, Trainer, env::VecEnvironment, normalizer::RunningMeanStd,
    policy::ActionHead, train::stream,
};

/// Version of the checkpoint layout (inside the `nn` archive format).
pub const CHECKPOINT_VERSION: u64 = 1;

fn config_toml(config: &PpoConfig) -> String {
    toml::to_string(config).expect("PpoConfig serialises to TOML")
}

/// The first setting in which two PPO configurations differ (`iterations` aside: a run can be
/// extended), with its value in each.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ConfigDifference {
    /// The top-level field of [`PpoConfig`].
    pub field: String,
    /// Its value in the first configuration (TOML).
    pub first: String,
    /// Its value in the second.
    pub second: String,
}

/// The first top-level field whose value differs between `a` and `b`, ignoring `iterations`.
pub fn config_difference(a: &PpoConfig, b: &PpoConfig) -> Option<ConfigDifference> {
    let table = |c: &PpoConfig| {
        toml::Value::try_from(PpoConfig {
            iterations: 0,
            ..c.clone()
        })
        .ok()
        .and_then(|v| v.as_table().cloned())
    };
    let (ta, tb) = (table(a)?, table(b)?);
    let shown = |v: Option<&toml::Value>| v.map_or_else(|| "absent".to_string(), |v| v.to_string());
    ta.iter()
        .find(|(k, v)| tb.get(*k) != Some(v))
        .map(|(k, v)| ConfigDifference {
            field: k.clone(),
            first: shown(Some(v)),
            second: shown(tb.get(k)),
        })
}

/// The widths of a network's linear layers, input first: `91→228→228→85`.
fn widths(m: &Mlp) -> String {
    let mut out = m.inputs().to_string();
    for layer in m.layers() {
        if let nn::Layer::Linear(l) = layer {
            out.push_str(&format!("→{}", l.weight.rows()));
        }
    }
    out
}

fn same_shapes(a: &Mlp, b: &Mlp) -> bool {
    let shapes = |m: &Mlp| {
        m.params()
            .iter()
            .map(|p| (p.rows(), p.cols()))
            .collect::<Vec<_>>()
    };
    shapes(a) == shapes(b)
}

impl Trainer {
    /// Writes a checkpoint of the current state to `path` (atomically).
    pub fn save_checkpoint(&self, env: &dyn VecEnvironment, path: &Path) -> Result<(), PpoError> {
        self.write_checkpoint(env.snapshot(), path)
    }

    /// Writes a checkpoint without an environment snapshot (a [`Trainer::learner`], whose
    /// environments live in the workers): resuming it resets the environments (see the module
    /// docs).
    pub fn save_checkpoint_without_env(&self, path: &Path) -> Result<(), PpoError> {
        self.write_checkpoint(None, path)
    }

    /// The first part of the learner holding a NaN or infinity (policy or value weights, the
    /// Gaussian log-std, the observation statistics), if any.
    pub fn non_finite_part(&self) -> Option<&'static str> {
        let finite = |values: &[f32]| values.iter().all(|v| v.is_finite());
        let net_finite = |net: &nn::Mlp| net.params().iter().all(|m| finite(m.as_slice()));
        if !net_finite(&self.policy.policy.net) {
            return Some("policy network's weights");
        }
        if let ActionHead::Gaussian { log_std } = &self.policy.policy.head
            && !finite(log_std.as_slice())
        {
            return Some("policy's log-std");
        }
        if !net_finite(&self.value.net) {
            return Some("value network's weights");
        }
        let norm = &self.obs_norm;
        if !norm.mean.iter().chain(&norm.var).all(|v| v.is_finite()) {
            return Some("observation statistics");
        }
        None
    }

    fn write_checkpoint(&self, snapshot: Option<Vec<u8>>, path: &Path) -> Result<(), PpoError> {
        let mut w = ArchiveWriter::new();
        w.put_u64s("ppo.version", &[CHECKPOINT_VERSION]);
        w.put_bytes("ppo.config", config_toml(&self.config).as_bytes());
        w.put_u64s("ppo.progress", &[self.iteration, self.global_step]);
        self.policy.policy.net.save_into(&mut w, "policy");
        if let ActionHead::Gaussian { log_std } = &self.policy.policy.head {
            w.put_matrix("policy.log_std", log_std);
        }
        self.policy.opt.save_into(&mut w, "policy_opt");
        self.value.net.save_into(&mut w, "value");
        self.value.opt.save_into(&mut w, "value_opt");
        self.obs_norm.save_into(&mut w, "obs_norm");
        w.put_f64s("env.next_obs", &self.next_obs);
        w.put_f64s("env.episode_return", &self.episode_return);
        w.put_u64s("env.episode_length", &self.episode_length);
        if let Some(snapshot) = snapshot {
            w.put_bytes("env.snapshot", &snapshot);
        }
        Ok(w.save(path)?)
    }

    /// Rebuilds a trainer from the checkpoint at `path`. `config` must equal the one the
    /// checkpoint was written with except for `iterations` (so a run can be extended).
    pub fn load_checkpoint(
        config: PpoConfig,
        env: &mut dyn VecEnvironment,
        path: &Path,
    ) -> Result<Self, PpoError> {
        let (a, stored) = open_checkpoint(path)?;
        if let Some(d) = config_difference(&stored, &config) {
            return Err(a
                .error(format!(
                    "written with a different configuration (field '{}' differs: {} in the checkpoint, {} in the configuration)",
                    d.field, d.first, d.second
                ))
                .into());
        }
        let mut t = Trainer::build(config, env)?;
        let progress = a.u64s("ppo.progress", Some(2))?;
        (t.iteration, t.global_step) = (progress[0], progress[1]);

        let d = env.obs_dim();
        t.load_learner(
            &a,
            "network shapes do not match the configuration and environment".into(),
        )?;

        let n = env.num_envs();
        match a.contains("env.snapshot") {
            true => {
                env.restore(a.bytes("env.snapshot")?)
                    .map_err(|e| a.error(format!("record 'env.snapshot': {e}")))?;
                t.next_obs = a.f64s("env.next_obs", Some(n * d))?;
                t.episode_return = a.f64s("env.episode_return", Some(n))?;
                t.episode_length = a.u64s("env.episode_length", Some(n))?;
            }
            false => {
                let seed = nn::seed::derive(t.config.seed, &[stream::ENV, t.iteration]);
                env.reset(seed, &mut t.next_obs)?;
                t.observe_reset();
            }
        }
        Ok(t)
    }
}

impl Trainer {
    /// Replaces the learner — networks, Gaussian log-std, optimiser states, observation normaliser —
    /// with the archive's; `shapes` is the error when the networks' shapes differ from this trainer's.
    fn load_learner(&mut self, a: &Archive, shapes: String) -> Result<(), PpoError> {
        let policy = Mlp::load_from(a, "policy")?;
        let value = Mlp::load_from(a, "value")?;
        if !same_shapes(&policy, &self.policy.policy.net) || !same_shapes(&value, &self.value.net) {
            return Err(a
                .error(format!(
                    "{shapes} (policy {} and value {} in the checkpoint, {} and {} expected)",
                    widths(&policy),
                    widths(&value),
                    widths(&self.policy.policy.net),
                    widths(&self.value.net)
                ))
                .into());
        }
        self.policy.policy.net = policy;
        self.value.net = value;
        if let ActionHead::Gaussian { log_std } = &mut self.policy.policy.head {
            *log_std = a.matrix_shaped("policy.log_std", 1, log_std.cols())?;
            a.require_finite("policy.log_std", log_std.as_slice())?;
        }
        self.policy.opt.load_state_from(a, "policy_opt")?;
        self.value.opt.load_state_from(a, "value_opt")?;
        self.obs_norm = RunningMeanStd::load_from(a, "obs_norm", self.obs_dim)?;
        Ok(())
    }
}

/// What [`Trainer::from_learner_of`] took over from another run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdoptedLearner {
    /// Iterations the source run had completed.
    pub iteration: u64,
    /// Environment steps the source run had taken.
    pub global_step: u64,
}

impl Trainer {
    /// A fresh trainer for `config` and `env` (iteration 0, environments reset with `config.seed`)
    /// that continues the *learner* of the checkpoint at `source`: policy and value weights, the
    /// Gaussian log-std, both optimiser states and the observation normaliser. Fine-tuning a policy
    /// in a changed environment (other starts, bounds or reward): what it learnt carries over,
    /// counters and episodes start anew. The networks must have the same shapes (observation size,
    /// actions, categories, hidden layers) and the optimisers the same kinds; every other setting is
    /// `config`'s.
    pub fn from_learner_of(
        config: PpoConfig,
        env: &mut dyn VecEnvironment,
        source: &Path,
    ) -> Result<(Self, AdoptedLearner), PpoError> {
        let (a, stored) = open_checkpoint(source)?;
        let mut t = Trainer::new(config, env)?;
        if stored.policy != t.config.policy {
            return Err(a
                .error(format!(
                    "policy '{:?}', this run's is '{:?}'",
                    stored.policy, t.config.policy
                ))
                .into());
        }
        let shapes = format!(
            "network shapes differ from this run's ({} inputs, {} hidden layers of {}, {} categories): fine-tuning keeps the networks",
            env.obs_dim(),
            t.config.hidden_layers,
            t.config.hidden_width,
            t.config.categories
        );
        t.load_learner(&a, shapes)?;
        let progress = a.u64s("ppo.progress", Some(2))?;
        Ok((
            t,
            AdoptedLearner {
                iteration: progress[0],
                global_step: progress[1],
            },
        ))
    }
}

/// Opens the checkpoint at `path`: checks its version and parses the configuration it was written
/// with (errors name the file and the record).
pub(crate) fn open_checkpoint(path: &Path) -> Result<(Archive, PpoConfig), PpoError> {
    let a = Archive::load(path)?;
    let version = a.u64("ppo.version")?;
    if version != CHECKPOINT_VERSION {
        return Err(a
            .error(format!(
                "checkpoint version {version}, expected {CHECKPOINT_VERSION}"
            ))
            .into());
    }
    let text = std::str::from_utf8(a.bytes("ppo.config")?)
        .map_err(|_| a.error("record 'ppo.config' is not UTF-8".into()))?;
    let config: PpoConfig = toml::from_str(text)
        .map_err(|e| a.error(format!("record 'ppo.config': {}", e.message().trim())))?;
    Ok((a, config))
}
