//! A trained run as a [`gait_env::Policy`]: locate a run's checkpoint and configuration, build the
//! gait environment it was trained on, and act with its policy ([`ppo::inference::InferencePolicy`]:
//! observation normaliser + policy MLP) — argmax per actuator when deterministic, a sample from a
//! seeded RNG otherwise. Used by `tfa eval` and `tfa record --policy <run>`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, bail};
use gait_env::{EnvConfig, EnvSpec, MusclePredictor};
use ppo::inference::InferencePolicy;
use ppo::run::{CHECKPOINT_FILE, CONFIG_FILE};
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::commands::train::{EnvKind, TrainConfig};
use crate::run_env::check_unchanged;

/// A run folder's checkpoint and the training configuration next to it.
#[derive(Debug, Clone)]
pub struct TrainedRun {
    /// The run folder.
    pub dir: PathBuf,
    /// Its `checkpoint.bin`.
    pub checkpoint: PathBuf,
    /// Its `config.toml`.
    pub config: TrainConfig,
}

impl TrainedRun {
    /// Refuses a checkpoint written with other PPO settings than the run's `config.toml` (a
    /// checkpoint copied from another run): the outputs would describe one network and hold another.
    pub fn check_checkpoint_config(&self, stored: &ppo::PpoConfig) -> anyhow::Result<()> {
        match ppo::checkpoint::config_difference(stored, &self.config.ppo) {
            None => Ok(()),
            Some(d) => bail!(
                "{}: written with other settings than {} (ppo.{}: {} in the checkpoint, {} in config.toml)",
                self.checkpoint.display(),
                self.dir.join(ppo::run::CONFIG_FILE).display(),
                d.field,
                d.first,
                d.second
            ),
        }
    }

    /// `path` is a run folder (holding `checkpoint.bin` and `config.toml`) or a checkpoint file
    /// (with `config.toml` in the same folder). Only gait runs can be evaluated or recorded.
    pub fn locate(path: &Path) -> anyhow::Result<TrainedRun> {
        let (dir, checkpoint) = if path.is_dir() {
            (path.to_path_buf(), path.join(CHECKPOINT_FILE))
        } else {
            let dir = path
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."))
                .to_path_buf();
            (dir, path.to_path_buf())
        };
        if !checkpoint.is_file() {
            bail!(
                "{}: no checkpoint (expected a run folder holding {CHECKPOINT_FILE}, or a checkpoint file)",
                checkpoint.display()
            );
        }
        let config = TrainConfig::load(&dir.join(CONFIG_FILE))
            .context("the run's training configuration")?;
        if config.env != EnvKind::Gait {
            bail!(
                "{}: env = {:?}; only gait runs can drive the gait environment",
                dir.join(CONFIG_FILE).display(),
                config.env
            );
        }
        Ok(TrainedRun {
            dir,
            checkpoint,
            config,
        })
    }

    /// A short label: the folder name.
    pub fn label(&self) -> String {
        self.dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.dir.display().to_string())
    }
}

/// The environment a run was trained on: the one its `config.toml` stores (refused when its model
/// or imitation file changed since training, unless `allow_changed_inputs`; the built-in
/// `configs/env.toml` for a run from before environments were stored, with a note), or
/// `env_config` when given (with a note that it overrides the run's). Its `obs` is the run's. An
/// `augmented` run needs its muscle predictor (`predictor`). Unless `as_trained`, under the
/// evaluation protocol ([`evaluation_environment`]).
pub fn run_env_spec(
    run: &TrainedRun,
    env_config: Option<&Path>,
    predictor: Option<Arc<dyn MusclePredictor>>,
    allow_changed_inputs: bool,
    as_trained: bool,
) -> anyhow::Result<Arc<EnvSpec>> {
    let config = run_environment(run, env_config, allow_changed_inputs)?;
    let config = if as_trained {
        config
    } else {
        evaluation_environment(config)
    };
    EnvSpec::load(config, predictor).context("loading the gait environment")
}

/// `config` under the evaluation protocol ([`EnvConfig::evaluation`]: frame-0 starts, no early
/// termination, no slip penalty), with a note on stderr when that changes it (a run trained with
/// the walking levers).
pub fn evaluation_environment(config: EnvConfig) -> EnvConfig {
    let evaluation = config.evaluation();
    if evaluation != config {
        eprintln!(
            "tfa: note: evaluating under the common protocol (episodes from frame 0, no early \
             termination, no slip penalty; --as-trained for the training environment)"
        );
    }
    evaluation
}

/// The environment configuration [`run_env_spec`] builds the environment from.
pub fn run_environment(
    run: &TrainedRun,
    env_config: Option<&Path>,
    allow_changed_inputs: bool,
) -> anyhow::Result<EnvConfig> {
    let config_path = run.dir.join(CONFIG_FILE);
    let mut config = match env_config {
        Some(path) => {
            eprintln!(
                "tfa: note: the environment {} overrides the one {} was trained with",
                path.display(),
                run.dir.display()
            );
            EnvConfig::from_file(path)?
        }
        None => {
            let config = run.config.run_environment(&config_path);
            if let Some(inputs) = &run.config.environment_inputs {
                check_unchanged(inputs, &config, &config_path, allow_changed_inputs)?;
            }
            config
        }
    };
    config.obs = run.config.obs;
    Ok(config)
}

/// Why a checkpoint taking `policy_obs` observation values cannot act in `spec`, in one line; names
/// the gait-phase input when it is the difference (`phase_input`, 2 values after the layout's).
pub fn obs_mismatch(checkpoint: &Path, policy_obs: usize, spec: &EnvSpec) -> String {
    let hint = if policy_obs == spec.obs_len() + gait_env::N_PHASE {
        "; the policy was trained with the gait-phase input: evaluate it with an environment \
         config that sets `phase_input = true`"
    } else if policy_obs + gait_env::N_PHASE == spec.obs_len() {
        "; the policy was trained without the gait-phase input: evaluate it with an environment \
         config without `phase_input`"
    } else {
        ""
    };
    format!(
        "{}: the policy takes {policy_obs} observation values, the environment ({}) gives {}{hint}",
        checkpoint.display(),
        spec.obs_description(),
        spec.obs_len()
    )
}

/// A PPO checkpoint acting in the gait environment.
#[derive(Debug)]
pub struct CheckpointPolicy {
    inner: InferencePolicy,
    rng: Option<StdRng>,
    raw: Vec<f64>,
    actions: Vec<f64>,
}

impl CheckpointPolicy {
    /// Loads the checkpoint of `run` for `spec` (its PPO settings must be the run's, its
    /// observation length and control ranges must match the network). `deterministic`: argmax
    /// (mean); otherwise samples with an RNG seeded by `seed`.
    pub fn load(
        run: &TrainedRun,
        spec: &EnvSpec,
        deterministic: bool,
        seed: u64,
    ) -> anyhow::Result<CheckpointPolicy> {
        let checkpoint = &run.checkpoint;
        let space = ppo::ActionSpace::new(spec.control_ranges()).context("gait control ranges")?;
        let inner = InferencePolicy::load(checkpoint, space)?;
        run.check_checkpoint_config(inner.config())?;
        if inner.obs_dim() != spec.obs_len() {
            bail!("{}", obs_mismatch(checkpoint, inner.obs_dim(), spec));
        }
        Ok(CheckpointPolicy {
            raw: vec![0.0; inner.obs_dim()],
            actions: vec![0.0; inner.action_dim()],
            rng: (!deterministic).then(|| StdRng::seed_from_u64(seed)),
            inner,
        })
    }

    /// A copy of this policy whose sampling RNG is seeded with `seed` (for one episode; a
    /// deterministic policy stays deterministic).
    pub fn fork(&self, seed: u64) -> CheckpointPolicy {
        CheckpointPolicy {
            inner: self.inner.clone(),
            rng: self.rng.as_ref().map(|_| StdRng::seed_from_u64(seed)),
            raw: self.raw.clone(),
            actions: self.actions.clone(),
        }
    }

    /// The loaded policy (configuration, progress counters).
    pub fn inner(&self) -> &InferencePolicy {
        &self.inner
    }
}

impl gait_env::Policy for CheckpointPolicy {
    fn act(&mut self, observation: &[f32], controls: &mut [f32]) {
        self.raw
            .iter_mut()
            .zip(observation)
            .for_each(|(r, &o)| *r = f64::from(o));
        self.inner
            .act(&self.raw, self.rng.as_mut(), &mut self.actions);
        controls
            .iter_mut()
            .zip(&self.actions)
            .for_each(|(c, &a)| *c = a as f32);
    }
}
