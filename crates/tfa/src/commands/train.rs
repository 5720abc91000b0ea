//! `tfa train`: PPO on the gait environment (default, the thesis configuration) or on a
//! classic-control environment (`--env cartpole|pendulum`) for smoke runs. Every environment is a
//! `Box<dyn ppo::VecEnvironment>` built in `make_env` and handed to [`train_env`].
//!
//! Resolution of the configuration: `--config FILE` (default: the built-in `configs/thesis.toml`),
//! or with `--resume DIR` the run's own `DIR/config.toml`, then the flags on top. The resolved
//! configuration is written to `<out>/config.toml`, the build (version, git commit) to a line of
//! `<out>/build.txt` per invocation (a run resumed by another build names both); `ppo::run` writes `metrics.csv`,
//! `checkpoint.bin` and `learning_curve.png` next to it.
//!
//! The gait environment (format of `configs/env.toml`) is, first found: `--env-config FILE`; the
//! training config's `env_config = "FILE"`; its `[environment]` table (every field, as a run's
//! `config.toml` stores it, so a run's config can start a new run); the built-in `configs/env.toml`.
//! The run stores the resolved `[environment]` (its `obs` is the training config's) and
//! `[environment_inputs]` (source file, checksums of the model and imitation files,
//! [`crate::run_env`]); `--resume` uses the stored one and refuses changed files unless
//! `--allow-changed-inputs`. A run from before this (no `[environment]`) resumes with the built-in
//! one, with a note.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, bail};
use ppo::{
    PolicyKind, PpoConfig, VecEnvironment,
    envs::{CartPole, Pendulum, SerialVecEnv},
    run::{CHECKPOINT_FILE, CONFIG_FILE, RunOptions, train_in_dir},
};
use serde::{Deserialize, Serialize};

use crate::run_env::{EnvInputs, check_unchanged};

/// Which environment to train on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum EnvKind {
    /// The thesis gait environment (gait-env).
    Gait,
    /// CartPole-v1 (episodes truncated at 500 steps).
    Cartpole,
    /// Pendulum-v1 (episodes truncated at 200 steps).
    Pendulum,
}

/// Observation layout of the gait environment (gait-env's; `complete`, `reduced`, `augmented`).
pub use gait_env::ObsLayout;

/// How the policy starts (`--init`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum InitKind {
    /// Fresh random weights (CleanRL's initialisation).
    Random,
    /// Behaviour cloning on the imitation motion's static-optimization controls, then PPO
    /// (gait environment, new runs only; docs/warm_start.md).
    StaticOpt,
}

/// The CartPole smoke-run configuration (CleanRL's CartPole budget).
const CARTPOLE_TOML: &str = include_str!("../../../../configs/cartpole.toml");
/// The Pendulum smoke-run configuration.
const PENDULUM_TOML: &str = include_str!("../../../../configs/pendulum.toml");

/// Time limit of CartPole-v1 episodes (Gymnasium's registration).
const CARTPOLE_MAX_STEPS: u64 = 500;
/// Time limit of Pendulum-v1 episodes (Gymnasium's registration).
const PENDULUM_MAX_STEPS: u64 = 200;

/// The resolved training configuration, as stored in `<out>/config.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Environment.
    pub env: EnvKind,
    /// Gait observation layout.
    pub obs: ObsLayout,
    /// Checkpoint (and learning-curve) interval in iterations.
    pub checkpoint_every: u64,
    /// Muscle-predictor file for `obs = "augmented"` (`tfa predict-muscles train` writes
    /// `<out>/predictor.bin`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predictor: Option<PathBuf>,
    /// Gait environment file (format of `configs/env.toml`), read into `environment` when a run
    /// starts; give this or `[environment]`, not both. Never stored in a run (see
    /// `environment_inputs.source`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env_config: Option<PathBuf>,
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
    /// The gait environment, every field (`tfa train` stores the resolved one; its `obs` is
    /// replaced by the training config's). Absent: the built-in `configs/env.toml`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<gait_env::EnvConfig>,
    /// Where the stored `environment` came from and the checksums of its files (written by
    /// `tfa train`; ignored when a run's config starts a new run).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment_inputs: Option<EnvInputs>,
    /// A fine-tuning stage trained after this run's iterations, in `<out>/fine-tune`
    /// ([`FINE_TUNE_DIR`]): it starts from this run's final learner (as `--init-from`), in its own
    /// environment, with its own policy learning rate and iteration count.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fine_tune: Option<FineTune>,
}

/// Folder of a run's fine-tuning stage, inside the run's folder.
pub const FINE_TUNE_DIR: &str = "fine-tune";

/// The folder holding the final policy of a run in `dir` with configuration `config`: its last
/// fine-tuning stage's when it has any, else `dir`.
pub fn final_stage_dir(config: &TrainConfig, dir: &Path) -> PathBuf {
    fine_tune_stages(config, dir)
        .last()
        .map_or_else(|| dir.to_path_buf(), |(stage_dir, _)| stage_dir.clone())
}

/// The fine-tuning stages of a run in `dir` with configuration `config`, in training order: each
/// stage's folder (`dir/fine-tune`, then `dir/fine-tune/fine-tune`, …) and its settings.
pub fn fine_tune_stages<'a>(config: &'a TrainConfig, dir: &Path) -> Vec<(PathBuf, &'a FineTune)> {
    let mut stages = Vec::new();
    let mut stage_dir = dir.join(FINE_TUNE_DIR);
    let mut stage = config.fine_tune.as_ref();
    while let Some(s) = stage {
        stages.push((stage_dir.clone(), s));
        stage_dir = stage_dir.join(FINE_TUNE_DIR);
        stage = s.then.as_deref();
    }
    stages
}

/// Every stage of a run in `dir` with configuration `config`, in training order: the first
/// stage's folder (`dir`) and iteration count, then each fine-tuning stage's.
pub fn all_stages(config: &TrainConfig, dir: &Path) -> Vec<(PathBuf, u64)> {
    std::iter::once((dir.to_path_buf(), config.ppo.iterations as u64))
        .chain(
            fine_tune_stages(config, dir)
                .into_iter()
                .map(|(stage_dir, stage)| (stage_dir, stage.iterations as u64)),
        )
        .collect()
}

/// The `[fine_tune]` table of a training configuration: a second stage, trained in
/// `<out>/fine-tune` from the first stage's final learner (networks, optimiser states,
/// normaliser). Everything not named here (PPO settings, seed, observation) is the first stage's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FineTune {
    /// The stage's gait environment file (format of `configs/env.toml`); the stage's run stores the
    /// resolved environment with the checksums of its files.
    pub env_config: PathBuf,
    /// Learning rate of the policy optimiser in the stage (the value optimiser keeps its own).
    pub lr: f64,
    /// PPO iterations of the stage, 1 to 10 000 000.
    pub iterations: usize,
    /// A further stage trained after this one (`[fine_tune.then]`), in `<stage>/fine-tune`, from
    /// this stage's final learner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub then: Option<Box<FineTune>>,
}

impl FineTune {
    /// Checks the stage's values and reads its environment file (so a bad one fails before the
    /// first stage trains); errors name `file`, the field and what was expected.
    pub fn validate(&self, file: &Path) -> anyhow::Result<()> {
        let mut table = String::from("fine_tune");
        let mut stage = Some(self);
        while let Some(s) = stage {
            s.validate_one(file, &table)?;
            table += ".then";
            stage = s.then.as_deref();
        }
        Ok(())
    }

    /// Checks this stage alone (not the ones after it); `table` names it in errors.
    fn validate_one(&self, file: &Path, table: &str) -> anyhow::Result<()> {
        if !(self.lr.is_finite() && self.lr > 0.0 && self.lr <= 1.0) {
            bail!(
                "{}: [{table}] 'lr': {} not in (0, 1]",
                file.display(),
                self.lr
            );
        }
        if !(1..=10_000_000).contains(&self.iterations) {
            bail!(
                "{}: [{table}] 'iterations': {} not in 1..=10000000",
                file.display(),
                self.iterations
            );
        }
        gait_env::EnvConfig::from_file(&self.env_config).with_context(|| {
            format!(
                "{}: [{table}] 'env_config' {}",
                file.display(),
                self.env_config.display()
            )
        })?;
        Ok(())
    }

    /// The chain of stages starting at `first`, as a list in training order.
    fn unchain(first: Option<FineTune>) -> Vec<FineTune> {
        let mut stages = Vec::new();
        let mut next = first;
        while let Some(mut stage) = next {
            next = stage.then.take().map(|b| *b);
            stages.push(stage);
        }
        stages
    }

    /// The chain of the stages `stages` (training order): the first, with the rest as its `then`.
    fn chain(stages: Vec<FineTune>) -> Option<FineTune> {
        stages.into_iter().rev().fold(None, |then, mut stage| {
            stage.then = then.map(Box::new);
            Some(stage)
        })
    }

    /// The stage's training configuration: `first`'s with this environment, learning rate and
    /// iteration count, and the stages after this one (if any) as its `[fine_tune]`.
    pub fn stage_config(&self, first: &TrainConfig) -> TrainConfig {
        let mut c = first.clone();
        c.fine_tune = self.then.as_deref().cloned();
        (c.env_config, c.environment, c.environment_inputs) =
            (Some(self.env_config.clone()), None, None);
        c.ppo.iterations = self.iterations;
        c.ppo.policy_optimizer = c.ppo.policy_optimizer.with_lr(self.lr);
        c
    }
}

impl TrainConfig {
    /// The thesis configuration (`configs/thesis.toml`, embedded).
    pub fn thesis() -> Self {
        toml::from_str(ppo::config::THESIS_TOML).expect("configs/thesis.toml parses (tested)")
    }

    /// The smoke-run defaults of a classic-control environment (`configs/cartpole.toml`,
    /// `configs/pendulum.toml`, embedded), or the thesis configuration for the gait environment:
    /// the base of `tfa train --env E` without `--config`.
    pub fn defaults_for(env: EnvKind) -> Self {
        let text = match env {
            EnvKind::Gait => return Self::thesis(),
            EnvKind::Cartpole => CARTPOLE_TOML,
            EnvKind::Pendulum => PENDULUM_TOML,
        };
        toml::from_str(text).expect("configs/{cartpole,pendulum}.toml parse (tested)")
    }

    /// Reads a configuration file; errors name the file and the offending field.
    pub fn load(path: &Path) -> anyhow::Result<Self> {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let config: TrainConfig = formats::toml::parse(&text, path)?;
        if config.env_config.is_some() && config.environment.is_some() {
            bail!(
                "{}: both env_config and [environment]: give one (a file, or every field inline)",
                path.display()
            );
        }
        if let Some(env) = &config.environment {
            env.validate(path)?;
        }
        if let Some(stage) = &config.fine_tune {
            if config.env != EnvKind::Gait {
                bail!(
                    "{}: [fine_tune] needs the gait environment (env = {:?})",
                    path.display(),
                    config.env
                );
            }
            stage.validate(path)?;
        }
        Ok(config)
    }

    /// The gait environment of a stored run: its `[environment]` with `obs` = the run's, or for a
    /// run from before environments were stored, the built-in one (with a note on stderr).
    /// `config_path` is the run's `config.toml`.
    pub fn run_environment(&self, config_path: &Path) -> gait_env::EnvConfig {
        let mut env = match &self.environment {
            Some(env) => env.clone(),
            None => {
                eprintln!(
                    "tfa: note: {} records no environment (a run from before tfa stored it); using the built-in thesis environment (configs/env.toml)",
                    config_path.display()
                );
                gait_env::EnvConfig::thesis()
            }
        };
        env.obs = self.obs;
        env
    }
}

/// `tfa train`: train a PPO policy.
#[derive(clap::Args, Debug, Default)]
pub struct TrainArgs {
    /// Base configuration file (default: the built-in thesis configuration, configs/thesis.toml).
    #[arg(long, conflicts_with = "resume")]
    pub config: Option<PathBuf>,
    /// Environment: gait (the thesis model), cartpole or pendulum.
    #[arg(long, value_enum)]
    pub env: Option<EnvKind>,
    /// Gait observation layout: complete (91), reduced (46) or augmented (46 + 45 predicted).
    #[arg(long)]
    pub obs: Option<ObsLayout>,
    /// Muscle-predictor file for --obs augmented (from `tfa predict-muscles train`).
    #[arg(long)]
    pub predictor: Option<PathBuf>,
    /// Policy distribution: categorical (thesis) or gaussian.
    #[arg(long, value_parser = parse_policy)]
    pub policy: Option<PolicyKind>,
    /// Values per actuator of the categorical policy (2..=21; thesis 5).
    #[arg(long)]
    pub categories: Option<usize>,
    /// Units per hidden layer (thesis 228).
    #[arg(long)]
    pub hidden: Option<usize>,
    /// Hidden layers, 1 to 64 (thesis 2).
    #[arg(long, value_parser = crate::io::count::<1, 64>)]
    pub layers: Option<usize>,
    /// PPO iterations, 1 to 10 000 000 (thesis 700); with --resume, extends the run to this many.
    #[arg(long, value_parser = crate::io::count::<1, 10_000_000>)]
    pub iterations: Option<usize>,
    /// Parallel environments (thesis 10).
    #[arg(long)]
    pub workers: Option<usize>,
    /// Steps per environment per iteration (thesis 1536).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Mini-batch size (thesis 512).
    #[arg(long)]
    pub minibatch: Option<usize>,
    /// Learning rate of the policy optimiser (thesis 1e-3).
    #[arg(long)]
    pub lr: Option<f64>,
    /// Base seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Checkpoint every this many iterations (0: only at the end).
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Output directory of a new run, e.g. runs/<name>.
    #[arg(long, required_unless_present = "resume", conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the run in this directory from its checkpoint.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Policy initialisation: random (default) or static-opt (behaviour-cloning warm start).
    #[arg(long, value_enum, conflicts_with_all = ["resume", "init_from"])]
    pub init: Option<InitKind>,
    /// Fine-tune: start this new run from the learner of another run (its directory or its
    /// checkpoint.bin) — networks, optimiser states, observation normaliser — in this run's
    /// environment and settings, from iteration 0. The networks must have the same shapes.
    #[arg(long, conflicts_with = "resume")]
    pub init_from: Option<PathBuf>,
    /// Gait environment file (format of configs/env.toml; default: the training config's
    /// env_config or [environment], else the built-in configs/env.toml). Not with --resume: a run
    /// resumes in the environment it stored.
    #[arg(long, conflicts_with = "resume")]
    pub env_config: Option<PathBuf>,
    /// Iterations of the configuration's fine-tuning stages in training order, comma-separated
    /// (`400,300`): stages not named keep theirs; a 0 drops that stage and those after it (`0`:
    /// the first stage alone). New runs only; extend a stage with `tfa train --resume
    /// <out>/fine-tune --iterations N`.
    #[arg(long, conflicts_with = "resume", value_delimiter = ',', value_parser = crate::io::count::<0, 10_000_000>)]
    pub fine_tune_iterations: Option<Vec<usize>>,
    /// With --resume: go on although the model or imitation file changed since training.
    #[arg(long)]
    pub allow_changed_inputs: bool,
}

fn parse_policy(s: &str) -> Result<PolicyKind, String> {
    match s {
        "categorical" => Ok(PolicyKind::Categorical),
        "gaussian" => Ok(PolicyKind::Gaussian),
        other => Err(format!("'{other}': expected categorical or gaussian")),
    }
}

/// The base configuration with the flags applied.
fn resolve(args: &TrainArgs) -> anyhow::Result<(TrainConfig, PathBuf, bool)> {
    let (mut config, dir, resume) = match (&args.resume, &args.out) {
        (Some(dir), _) => {
            if !dir.join(CONFIG_FILE).is_file() {
                bail!(
                    "--resume {}: not a training run (no {CONFIG_FILE}); start one with `tfa train --out {}`",
                    dir.display(),
                    dir.display()
                );
            }
            (
                TrainConfig::load(&dir.join(CONFIG_FILE))?,
                dir.clone(),
                true,
            )
        }
        (None, Some(out)) => {
            let mut base = match &args.config {
                Some(path) => TrainConfig::load(path)?,
                None => TrainConfig::defaults_for(args.env.unwrap_or(EnvKind::Gait)),
            };
            if let Some(path) = &args.env_config {
                (base.env_config, base.environment) = (Some(path.clone()), None);
            }
            (base, out.clone(), false)
        }
        (None, None) => bail!("either --out or --resume is required"),
    };
    let stored = config.clone();
    let p = &mut config.ppo;
    macro_rules! set {
        ($flag:expr, $field:expr) => {
            if let Some(v) = $flag {
                $field = v;
            }
        };
    }
    set!(args.env, config.env);
    set!(args.obs, config.obs);
    if let Some(path) = &args.predictor {
        config.predictor = Some(path.clone());
    }
    set!(args.checkpoint_every, config.checkpoint_every);
    set!(args.policy, p.policy);
    set!(args.categories, p.categories);
    set!(args.hidden, p.hidden_width);
    set!(args.layers, p.hidden_layers);
    set!(args.iterations, p.iterations);
    set!(args.workers, p.num_envs);
    set!(args.steps, p.num_steps);
    set!(args.minibatch, p.minibatch_size);
    set!(args.seed, p.seed);
    if let Some(lr) = args.lr {
        p.policy_optimizer = p.policy_optimizer.with_lr(lr);
    }
    if let Some(counts) = &args.fine_tune_iterations {
        let mut stages = FineTune::unchain(config.fine_tune.take());
        for (i, &n) in counts.iter().enumerate() {
            if n == 0 {
                stages.truncate(i);
                break;
            }
            let Some(stage) = stages.get_mut(i) else {
                bail!(
                    "--fine-tune-iterations: {} counts given, but the configuration has {} fine-tuning stage(s) ([fine_tune] and its [fine_tune.then] chain)",
                    counts.len(),
                    stages.len()
                );
            };
            stage.iterations = n;
        }
        config.fine_tune = FineTune::chain(stages);
    }
    let source = match (&args.config, resume) {
        (_, true) => dir.join(CONFIG_FILE).display().to_string(),
        (Some(path), false) => path.display().to_string(),
        (None, false) => "the training flags".to_string(),
    };
    if let Err(e) = config.ppo.validate() {
        // A value given by a flag is named by that flag, not by the file it overrides.
        let flag = match e.field {
            "categories" => args.categories.map(|_| "--categories"),
            "hidden_width" => args.hidden.map(|_| "--hidden"),
            "hidden_layers" => args.layers.map(|_| "--layers"),
            "num_envs" => args.workers.map(|_| "--workers"),
            "num_steps" => args.steps.map(|_| "--steps"),
            "minibatch_size" => args.minibatch.map(|_| "--minibatch"),
            "policy_optimizer" => args.lr.map(|_| "--lr"),
            "iterations" => args.iterations.map(|_| "--iterations"),
            _ => None,
        };
        match flag {
            Some(flag) => bail!("{flag}: {} (config field '{}')", e.message, e.field),
            None => {
                return Err(anyhow::Error::new(e)
                    .context(format!("{source}: invalid training configuration")));
            }
        }
    }
    if resume {
        // Checked before anything is written: a refused resume must leave the run as it was.
        let (s, c) = (&stored.ppo, &config.ppo);
        let changed: Vec<&str> = [
            ("--env", config.env != stored.env),
            ("--obs", config.obs != stored.obs),
            ("--predictor", config.predictor != stored.predictor),
            ("--policy", c.policy != s.policy),
            ("--categories", c.categories != s.categories),
            ("--hidden", c.hidden_width != s.hidden_width),
            ("--layers", c.hidden_layers != s.hidden_layers),
            ("--workers", c.num_envs != s.num_envs),
            ("--steps", c.num_steps != s.num_steps),
            ("--minibatch", c.minibatch_size != s.minibatch_size),
            ("--seed", c.seed != s.seed),
            ("--lr", c.policy_optimizer != s.policy_optimizer),
        ]
        .into_iter()
        .filter_map(|(flag, differs)| differs.then_some(flag))
        .collect();
        if !changed.is_empty() {
            bail!(
                "{source}: {} {} from the run being resumed (a resumed run keeps its configuration; only --iterations, --fine-tune-iterations and --checkpoint-every may change)",
                changed.join(", "),
                if changed.len() == 1 {
                    "differs"
                } else {
                    "differ"
                }
            );
        }
        let checkpoint = dir.join(CHECKPOINT_FILE);
        if checkpoint.is_file() {
            let (done, _) = ppo::inference::checkpoint_progress(&checkpoint)?;
            if (c.iterations as u64) < done {
                bail!(
                    "--iterations {}: {} has trained {done} iterations already (expected at least {done})",
                    c.iterations,
                    checkpoint.display()
                );
            }
        }
    }
    if resume {
        resume_environment(
            &mut config,
            &dir.join(CONFIG_FILE),
            args.allow_changed_inputs,
        )?;
    } else {
        resolve_environment(&mut config, args.config.as_deref())?;
    }
    Ok((config, dir, resume))
}

/// A new run's environment: `env_config` (file) or `[environment]` (from `config_file`, or the
/// built-in one), with the training config's `obs`, and its source in `environment_inputs`
/// (checksums: [`record_checksums`], when training starts). Non-gait runs store none.
pub fn resolve_environment(
    config: &mut TrainConfig,
    config_file: Option<&Path>,
) -> anyhow::Result<()> {
    if config.env != EnvKind::Gait {
        if let Some(path) = &config.env_config {
            bail!(
                "env_config {}: only the gait environment reads an environment file (env = {:?})",
                path.display(),
                config.env
            );
        }
        (config.environment, config.environment_inputs) = (None, None);
        return Ok(());
    }
    let (mut env, source) = match (config.env_config.take(), config.environment.take()) {
        (Some(path), _) => (gait_env::EnvConfig::from_file(&path)?, Some(path)),
        (None, Some(env)) => {
            // Inline: its source is the training config; a run's config handed on keeps the
            // source that run recorded.
            let source = match &config.environment_inputs {
                Some(inputs) => inputs.source.clone(),
                None => config_file.map(Path::to_path_buf),
            };
            (env, source)
        }
        (None, None) => (gait_env::EnvConfig::thesis(), None),
    };
    env.obs = config.obs;
    config.environment_inputs = Some(EnvInputs {
        source,
        checksums: Default::default(),
    });
    config.environment = Some(env);
    Ok(())
}

/// Takes the checksums of a new run's environment files (just before it trains, so they are those
/// of the files it reads), and of its muscle predictor when the observation is augmented.
pub fn record_checksums(config: &mut TrainConfig) -> anyhow::Result<()> {
    if let (Some(env), Some(inputs)) = (&config.environment, &mut config.environment_inputs) {
        *inputs = EnvInputs::of(env, inputs.source.take())?;
        // The predictor makes the augmented observation: a retrained one at the same path would
        // change it under a resumed run.
        if let (ObsLayout::Augmented, Some(predictor)) = (config.obs, &config.predictor) {
            inputs.add_file(predictor).with_context(|| {
                format!("--predictor {}: the muscle predictor", predictor.display())
            })?;
        }
    }
    Ok(())
}

/// A resumed run's environment: the stored one, its files unchanged since training (or `allow`);
/// a run from before environments were stored gets the built-in one (noted) and records it now.
fn resume_environment(
    config: &mut TrainConfig,
    config_path: &Path,
    allow: bool,
) -> anyhow::Result<()> {
    if config.env != EnvKind::Gait {
        return Ok(());
    }
    let env = config.run_environment(config_path);
    match &config.environment_inputs {
        Some(inputs) => check_unchanged(inputs, &env, config_path, allow)?,
        None => config.environment_inputs = Some(EnvInputs::of(&env, None)?),
    }
    config.environment = Some(env);
    Ok(())
}

/// The environment named by the configuration, once the memory the run needs is known to be
/// available: a one-environment probe gives the observation and action sizes, and the estimate
/// ([`PpoConfig::memory_estimate`] plus [`EnvKind::bytes_per_env`] per environment) is checked
/// before the environments and networks are allocated and before anything is written.
fn make_env(config: &TrainConfig) -> anyhow::Result<Box<dyn VecEnvironment>> {
    let n = config.ppo.num_envs;
    let probe = build_env(config, 1)?;
    let p = &config.ppo;
    let trainer = p.memory_estimate(probe.obs_dim(), probe.action_space().dim());
    let envs = n as u128 * config.env.bytes_per_env();
    crate::io::check_memory(
        trainer + envs,
        &format!(
            "training (networks and buffers {}: hidden_width {} × hidden_layers {}, num_envs {} × num_steps {}; {n} environments {})",
            crate::io::format_bytes(trainer),
            p.hidden_width,
            p.hidden_layers,
            p.num_envs,
            p.num_steps,
            crate::io::format_bytes(envs)
        ),
        "reduce --hidden, --layers, --workers or --steps",
    )?;
    if n == 1 {
        return Ok(probe);
    }
    drop(probe);
    build_env(config, n)
}

impl EnvKind {
    /// Memory of one environment (bytes), for [`make_env`]'s estimate: measured peak resident
    /// memory per added environment (`/usr/bin/time -v tfa train --workers 2` vs `202`: 63 KB
    /// for the gait environment, 1 KB for CartPole), rounded up four-fold.
    fn bytes_per_env(self) -> u128 {
        match self {
            EnvKind::Gait => 256 << 10,
            EnvKind::Cartpole | EnvKind::Pendulum => 4 << 10,
        }
    }
}

/// `n` environments of the configuration's kind.
fn build_env(config: &TrainConfig, n: usize) -> anyhow::Result<Box<dyn VecEnvironment>> {
    Ok(match config.env {
        EnvKind::Gait => Box::new(gait_vec_env(
            config.environment.clone().unwrap_or_else(|| {
                let mut env = gait_env::EnvConfig::thesis();
                env.obs = config.obs;
                env
            }),
            config.predictor.as_deref(),
            n,
        )?),
        EnvKind::Cartpole => Box::new(SerialVecEnv::<CartPole>::new(n, CARTPOLE_MAX_STEPS)),
        EnvKind::Pendulum => Box::new(SerialVecEnv::<Pendulum>::new(n, PENDULUM_MAX_STEPS)),
    })
}

/// `num_envs` gait environments of `env_config` (gait-env's [`gait_env::ppo_env::PpoVecEnv`]); the
/// predictor file is read only for `augmented` (the thesis config names one for every layout).
fn gait_vec_env(
    env_config: gait_env::EnvConfig,
    predictor: Option<&Path>,
    num_envs: usize,
) -> anyhow::Result<gait_env::ppo_env::PpoVecEnv> {
    // Without a predictor file, `augmented` fails in `EnvSpec::load` with how to make one.
    let augmented = env_config.obs == gait_env::ObsLayout::Augmented;
    let spec = crate::io::env_spec(env_config, predictor.filter(|_| augmented))
        .context("loading the gait environment")?;
    gait_env::ppo_env::PpoVecEnv::new(spec, num_envs).context("starting the gait environments")
}

/// Trains on `env` in `dir` (fresh, or resumed from `dir/checkpoint.bin`) with a progress bar.
/// Every environment goes through here: wiring a new one means building its
/// `Box<dyn VecEnvironment>` in `make_env`.
pub fn train_env(
    config: &TrainConfig,
    mut env: Box<dyn VecEnvironment>,
    dir: &Path,
    resume: bool,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let text = toml::to_string(config).context("serialising the configuration")?;
    crate::io::write_atomic(&dir.join(CONFIG_FILE), &text)?;
    let total = config.ppo.iterations as u64;
    let what = match resume {
        true => format!("resumed, to {total} iterations"),
        false => format!("trained, {total} iterations"),
    };
    crate::build::record(dir, &what)?;
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} iterations {msg} [{elapsed_precise}, eta {eta}]",
        )
        .expect("valid template"),
    );
    let options = RunOptions {
        dir: dir.to_path_buf(),
        resume,
        checkpoint_every: config.checkpoint_every,
        title: format!(
            "PPO on {} ({:?} obs, K = {})",
            env.name(),
            config.obs,
            config.ppo.categories
        ),
        stop: Some(crate::signals::stop_on_signal()),
    };
    let fmt = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |x| format!("{x:.1}"));
    // Under nohup or a cluster job the bar hides itself: print the same figures as plain lines.
    let plain = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let started = std::time::Instant::now();
    let mut first = None;
    let (trainer, history) = train_in_dir(&config.ppo, env.as_mut(), &options, &mut |m| {
        let figures = format!(
            "| {:.0} steps/s | return {} | length {}",
            m.sps,
            fmt(m.episodic_return),
            fmt(m.episodic_length)
        );
        bar.set_position(m.iteration);
        if plain {
            let done_here = m.iteration + 1 - *first.get_or_insert(m.iteration);
            eprintln!(
                "{}",
                progress_line(m.iteration, total, &figures, started.elapsed(), done_here)
            );
        }
        bar.set_message(figures);
    })
    .with_context(|| format!("training in {}", dir.display()))?;
    bar.finish();
    if trainer.iteration < total {
        bail!(
            "{}: stopped by a signal at iteration {} of {total} ({CHECKPOINT_FILE} written); continue with `tfa train --resume {}`",
            dir.display(),
            trainer.iteration,
            dir.display()
        );
    }
    let last = history.iter().rev().find_map(|m| m.episodic_return);
    println!(
        "{}: {} iterations, {} steps, last mean episodic return {} (metrics.csv, checkpoint.bin, learning_curve.png)",
        dir.display(),
        trainer.iteration,
        trainer.global_step,
        fmt(last)
    );
    Ok(())
}

/// Refuses `--out DIR` for a new run when DIR holds a run's files (nothing is written): a new
/// run would replace its metrics and configuration.
fn refuse_existing_run(dir: &Path) -> anyhow::Result<()> {
    let found = crate::io::run_files_in(dir);
    if found.is_empty() {
        return Ok(());
    }
    let what = if found.contains(&CONFIG_FILE) {
        format!(
            "continue it with `tfa train --resume {}`, or choose another --out",
            dir.display()
        )
    } else {
        "choose another --out (or remove the folder to start over)".to_string()
    };
    bail!(
        "--out {}: already holds a run ({}); {what}",
        dir.display(),
        found.join(", ")
    )
}

/// Trains a new run in `dir` from a configuration built in code (`tfa experiment`'s points): its
/// environment is resolved as for `tfa train --out` ([`resolve_environment`]: an inline
/// `environment` keeps the source its `environment_inputs` names), the checksums taken now.
pub fn train_new(mut config: TrainConfig, dir: &Path) -> anyhow::Result<()> {
    config
        .ppo
        .validate()
        .context("invalid training configuration")?;
    resolve_environment(&mut config, None)?;
    record_checksums(&mut config)?;
    let env = make_env(&config)?;
    train_env(&config, env, dir, false)?;
    match &config.fine_tune {
        Some(stage) => fine_tune_stage(&config, dir, stage, false),
        None => Ok(()),
    }
}

/// One plain progress line (stderr not a terminal): `iteration i/n`, the bar's figures, elapsed
/// time and the remaining time at the pace of the `done_here` iterations of this process.
fn progress_line(
    iteration: u64,
    total: u64,
    figures: &str,
    elapsed: std::time::Duration,
    done_here: u64,
) -> String {
    let hms = |s: f64| {
        let s = s.max(0.0).round() as u64;
        format!("{:02}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    };
    let per = elapsed.as_secs_f64() / done_here.max(1) as f64;
    format!(
        "iteration {iteration}/{total} {figures} [{}, eta {}]",
        hms(elapsed.as_secs_f64()),
        hms(per * total.saturating_sub(iteration) as f64)
    )
}

/// Runs `tfa train`.
pub fn run(args: TrainArgs) -> anyhow::Result<()> {
    let (mut config, dir, mut resume) = resolve(&args)?;
    if resume && !dir.join(CHECKPOINT_FILE).is_file() {
        // Killed during its first iteration (every later one is checkpointed or re-run from the
        // last checkpoint anyway): nothing to lose, so start it over with its own configuration.
        eprintln!(
            "tfa: note: {} has no {CHECKPOINT_FILE} yet (stopped during its first iteration): training it from iteration 0 with its {CONFIG_FILE}",
            dir.display()
        );
        resume = false;
    } else if !resume {
        refuse_existing_run(&dir)?;
    }
    if !resume {
        // A fresh first stage under the fine-tuning stage of an earlier run would be "resumed"
        // by that stage's finished (or part-trained) learner of the old run.
        let stale = dir.join(FINE_TUNE_DIR);
        if stale.exists() {
            bail!(
                "{}: holds the fine-tuning stage of an earlier run, which a new first stage would not have started; remove it (or choose another --out) to train afresh",
                stale.display()
            );
        }
    }
    if !resume {
        record_checksums(&mut config)?;
    }
    if let Some(stage) = &config.fine_tune {
        refuse_extending_a_tuned_run(&config, &dir, stage)?;
    }
    let mut env = make_env(&config)?;
    if let Some(source) = &args.init_from {
        init_from(&config, env.as_mut(), &dir, source)?;
        train_env(&config, env, &dir, true)?;
    } else if args.init == Some(InitKind::StaticOpt) {
        warm_start(&config, env.as_mut(), &dir)?;
        train_env(&config, env, &dir, true)?;
    } else {
        train_env(&config, env, &dir, resume)?;
    }
    match &config.fine_tune {
        Some(stage) => fine_tune_stage(&config, &dir, stage, args.allow_changed_inputs),
        None => Ok(()),
    }
}

/// Refuses to extend (`--resume --iterations`) the first stage of a run whose fine-tuning stage
/// has already started from the first stage's end.
fn refuse_extending_a_tuned_run(
    config: &TrainConfig,
    dir: &Path,
    stage: &FineTune,
) -> anyhow::Result<()> {
    let tuned = dir.join(FINE_TUNE_DIR).join("init_from.toml");
    let checkpoint = dir.join(CHECKPOINT_FILE);
    if !tuned.is_file() || !checkpoint.is_file() {
        return Ok(());
    }
    let (done, _) = ppo::inference::checkpoint_progress(&checkpoint)?;
    if (config.ppo.iterations as u64) > done {
        bail!(
            "{}: its fine-tuning stage ({}) started from iteration {done}; extending the first stage to {} would not change it (train a new run, or extend the stage with `tfa train --resume {} --iterations N`, N > {})",
            dir.display(),
            dir.join(FINE_TUNE_DIR).display(),
            config.ppo.iterations,
            dir.join(FINE_TUNE_DIR).display(),
            stage.iterations
        );
    }
    Ok(())
}

/// Ends a chain of stages when a signal asked training to stop after the stage in `dir` had
/// finished its last iteration: the next stage (`stage_dir`) would otherwise start and train one
/// iteration before it noticed.
fn refuse_after_stop(stop: &AtomicBool, dir: &Path, stage_dir: &Path) -> anyhow::Result<()> {
    if stop.load(Ordering::SeqCst) {
        bail!(
            "{}: stopped by a signal before its next stage ({}) started; continue with `tfa train --resume {}`",
            dir.display(),
            stage_dir.display(),
            dir.display()
        );
    }
    Ok(())
}

/// The `[fine_tune]` stage of the run in `dir` (its first stage trained): resumed when
/// `dir/fine-tune` holds its configuration and checkpoint, otherwise started from the first
/// stage's checkpoint (`--init-from dir`; the leftovers of a start stopped before its
/// configuration was written are replaced).
fn fine_tune_stage(
    first: &TrainConfig,
    dir: &Path,
    stage: &FineTune,
    allow_changed_inputs: bool,
) -> anyhow::Result<()> {
    let stage_dir = dir.join(FINE_TUNE_DIR);
    refuse_after_stop(crate::signals::stop_on_signal(), dir, &stage_dir)?;
    if stage_dir.join(CONFIG_FILE).is_file() && stage_dir.join(CHECKPOINT_FILE).is_file() {
        println!("fine-tuning stage: resuming {}", stage_dir.display());
        return run(TrainArgs {
            resume: Some(stage_dir),
            allow_changed_inputs,
            ..TrainArgs::default()
        });
    }
    for leftover in [CHECKPOINT_FILE, ppo::run::METRICS_FILE, "init_from.toml"] {
        let path = stage_dir.join(leftover);
        if path.is_file() {
            std::fs::remove_file(&path).with_context(|| format!("removing {}", path.display()))?;
        }
    }
    let mut config = stage.stage_config(first);
    config
        .ppo
        .validate()
        .context("invalid fine-tuning configuration")?;
    resolve_environment(&mut config, None)?;
    record_checksums(&mut config)?;
    println!(
        "fine-tuning stage: {} iterations at policy learning rate {} in {} ({})",
        stage.iterations,
        stage.lr,
        stage.env_config.display(),
        stage_dir.display()
    );
    let mut env = make_env(&config)?;
    init_from(&config, env.as_mut(), &stage_dir, dir)?;
    train_env(&config, env, &stage_dir, true)?;
    if let Some(next) = &config.fine_tune {
        return fine_tune_stage(&config, &stage_dir, next, allow_changed_inputs);
    }
    println!(
        "the fine-tuned policy: {} (tfa eval --run {})",
        stage_dir.display(),
        stage_dir.display()
    );
    Ok(())
}

/// `--init-from`: writes iteration 0 of `dir` from the learner of the run (or checkpoint) at
/// `source` (`ppo::run::fine_tune_in_dir`) and an `init_from.toml` report naming the source, its
/// iteration and the checkpoint's SHA-256; PPO then resumes from there.
fn init_from(
    config: &TrainConfig,
    env: &mut dyn VecEnvironment,
    dir: &Path,
    source: &Path,
) -> anyhow::Result<()> {
    let checkpoint = if source.is_dir() {
        source.join(CHECKPOINT_FILE)
    } else {
        source.to_path_buf()
    };
    let digest = crate::run_env::file_checksum(&checkpoint).with_context(|| {
        format!(
            "--init-from {}: reading {} (expected a run directory with a checkpoint.bin, or a checkpoint file)",
            source.display(),
            checkpoint.display()
        )
    })?;
    let adopted = ppo::run::fine_tune_in_dir(&config.ppo, env, dir, &checkpoint)
        .with_context(|| format!("--init-from {}", source.display()))?;
    let digest = digest.trim_start_matches("sha256:");
    let text = format!(
        "# tfa train --init-from: this run started from another run's learner (networks, optimiser states,\n# observation normaliser); its iterations count from 0 here.\nsource = {:?}\nsource_iteration = {}\nsource_global_step = {}\nsource_sha256 = \"{digest}\"\n",
        checkpoint.display().to_string(),
        adopted.iteration,
        adopted.global_step
    );
    crate::io::write_atomic(&dir.join("init_from.toml"), &text)?;
    println!(
        "fine-tuning from {} (iteration {})",
        checkpoint.display(),
        adopted.iteration
    );
    Ok(())
}

/// `--init static-opt`: behaviour-clones the fresh policy on the static-optimization dataset
/// (`gait_env::warm_start::warm_start_dataset`), writes iteration 0 to `dir` and a
/// `warm_start.toml` report; PPO then resumes from there.
fn warm_start(
    config: &TrainConfig,
    env: &mut dyn VecEnvironment,
    dir: &Path,
) -> anyhow::Result<()> {
    if config.env != EnvKind::Gait {
        bail!("--init static-opt needs --env gait");
    }
    let env_config = config
        .environment
        .clone()
        .context("the run's environment is resolved before the warm start")?;
    let spec = gait_env::EnvSpec::load(env_config, None).context("loading the gait environment")?;
    let data = gait_env::warm_start::warm_start_dataset(&spec)?;
    let bc = ppo::behaviour_cloning::BcConfig {
        seed: config.ppo.seed,
        ..Default::default()
    };
    let report = ppo::behaviour_cloning::warm_start_in_dir(
        &config.ppo,
        env,
        dir,
        &data.observations,
        &data.controls,
        &bc,
    )
    .context("behaviour-cloning warm start")?;
    let text = format!(
        "# tfa train --init static-opt: behaviour cloning before PPO\nframes_used = {}\nframes_total = {}\nepochs = {}\nminibatch_size = {}\nlearning_rate = {}\nseed = {}\ninitial_nll = {}\nfinal_nll = {}\naccuracy = {}\n",
        data.frames.0,
        data.frames.1,
        bc.epochs,
        bc.minibatch_size,
        bc.learning_rate,
        bc.seed,
        report.initial_nll,
        report.final_nll,
        report.accuracy
    );
    crate::io::write_atomic(&dir.join("warm_start.toml"), &text)?;
    println!(
        "warm start: {} frames, NLL {:.3} -> {:.3}, category accuracy {:.3}",
        data.frames.0, report.initial_nll, report.final_nll, report.accuracy
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("tfa-train-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_stop_request_ends_the_chain_before_the_next_stage() {
        let (run, stage) = (Path::new("runs/walk"), Path::new("runs/walk/fine-tune"));
        assert!(refuse_after_stop(&AtomicBool::new(false), run, stage).is_ok());
        let e = refuse_after_stop(&AtomicBool::new(true), run, stage)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("runs/walk/fine-tune") && e.contains("tfa train --resume runs/walk"),
            "{e}"
        );
    }

    #[test]
    fn thesis_file_is_the_default_and_round_trips() {
        let c = TrainConfig::thesis();
        assert_eq!((c.env, c.obs), (EnvKind::Gait, ObsLayout::Complete));
        assert_eq!(c.ppo, PpoConfig::default());
        let text = toml::to_string(&c).unwrap();
        assert_eq!(toml::from_str::<TrainConfig>(&text).unwrap(), c);
    }

    #[test]
    fn classic_control_defaults_are_small() {
        for env in [EnvKind::Cartpole, EnvKind::Pendulum] {
            let c = TrainConfig::defaults_for(env);
            assert_eq!(c.env, env);
            c.ppo.validate().unwrap();
            let steps = c.ppo.batch_size() * c.ppo.iterations;
            assert!(steps <= 500_000, "{env:?}: {steps} steps");
        }
        let c = TrainConfig::defaults_for(EnvKind::Cartpole);
        // CleanRL's CartPole budget: 4 × 128 × 976 ≈ 500 k steps.
        assert_eq!(
            (c.ppo.num_envs, c.ppo.num_steps, c.ppo.iterations),
            (4, 128, 976)
        );
        assert_eq!(
            TrainConfig::defaults_for(EnvKind::Gait),
            TrainConfig::thesis()
        );
    }

    #[test]
    fn flags_override_defaults() {
        let args = TrainArgs {
            obs: Some(ObsLayout::Reduced),
            categories: Some(7),
            lr: Some(3e-4),
            out: Some(scratch("flags")),
            ..TrainArgs::default()
        };
        let (c, _, resume) = resolve(&args).unwrap();
        assert!(!resume);
        assert_eq!(
            (c.obs, c.ppo.categories, c.ppo.hidden_width),
            (ObsLayout::Reduced, 7, 228)
        );
        // --lr sets the policy optimiser's rate only; the value optimiser keeps its own.
        assert_eq!(c.ppo.policy_optimizer.lr(), 3e-4);
        assert_eq!(
            c.ppo.value_optimizer,
            TrainConfig::thesis().ppo.value_optimizer
        );
        let bad = TrainArgs {
            categories: Some(30),
            out: Some(scratch("bad")),
            ..TrainArgs::default()
        };
        let err = format!("{:#}", resolve(&bad).unwrap_err());
        assert_eq!(
            err,
            "--categories: 30 not in 2..=21 (config field 'categories')"
        );
    }

    #[test]
    fn cartpole_smoke_run_and_resume() {
        let dir = scratch("cartpole");
        let small = |iterations| TrainArgs {
            env: Some(EnvKind::Cartpole),
            workers: Some(2),
            steps: Some(64),
            minibatch: Some(64),
            hidden: Some(16),
            categories: Some(2),
            iterations: Some(iterations),
            checkpoint_every: Some(1),
            ..TrainArgs::default()
        };
        run(TrainArgs {
            out: Some(dir.clone()),
            ..small(2)
        })
        .unwrap();
        for f in [
            "config.toml",
            "metrics.csv",
            "checkpoint.bin",
            "learning_curve.png",
        ] {
            assert!(dir.join(f).exists(), "{f}");
        }
        let header = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
        for col in [
            "charts/episodic_return",
            "charts/SPS",
            "losses/approx_kl",
            "losses/clipfrac",
        ] {
            assert!(header.lines().next().unwrap().contains(col));
        }
        run(TrainArgs {
            resume: Some(dir.clone()),
            ..small(3)
        })
        .unwrap();
        let c = TrainConfig::load(&dir.join("config.toml")).unwrap();
        assert_eq!(
            (c.env, c.ppo.iterations, c.ppo.num_envs),
            (EnvKind::Cartpole, 3, 2)
        );
        assert_eq!(
            std::fs::read_to_string(dir.join("metrics.csv"))
                .unwrap()
                .lines()
                .count(),
            4
        );
        // Resuming with a different environment is refused.
        let err = format!(
            "{:#}",
            run(TrainArgs {
                resume: Some(dir.clone()),
                env: Some(EnvKind::Pendulum),
                ..TrainArgs::default()
            })
            .unwrap_err()
        );
        assert!(
            err.contains("--env differs from the run being resumed"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn walking_config_has_a_fine_tuning_stage_and_bad_stages_are_named() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let text = std::fs::read_to_string(root.join("configs/walk.toml")).unwrap();
        let config: TrainConfig = toml::from_str(&text).unwrap();
        let stage = config.fine_tune.clone().expect("[fine_tune]");
        assert_eq!((stage.lr, stage.iterations), (3e-4, 400));
        let third = stage.then.as_deref().cloned().expect("[fine_tune.then]");
        assert_eq!((third.lr, third.iterations), (3e-4, 300));
        assert_eq!(
            third.env_config,
            PathBuf::from("configs/walk_finetune_contact1_env.toml")
        );
        let tuned = stage.stage_config(&config);
        assert_eq!(tuned.ppo.policy_optimizer.lr(), 3e-4);
        assert_eq!(tuned.ppo.value_optimizer, config.ppo.value_optimizer);
        assert_eq!(
            (tuned.ppo.iterations, tuned.ppo.seed),
            (400, config.ppo.seed)
        );
        assert!(tuned.environment.is_none());
        assert_eq!(tuned.fine_tune.as_ref(), Some(&third));
        let last = third.stage_config(&tuned);
        assert!(last.fine_tune.is_none() && last.ppo.iterations == 300);
        let run = Path::new("r");
        assert_eq!(
            final_stage_dir(&config, run),
            Path::new("r/fine-tune/fine-tune")
        );
        assert_eq!(fine_tune_stages(&config, run).len(), 2);
        // A list round-trips through its chain.
        let stages = FineTune::unchain(Some(stage.clone()));
        assert_eq!(stages.len(), 2);
        assert_eq!(FineTune::chain(stages), Some(stage.clone()));
        let file = Path::new("walk.toml");
        // The test runs in crates/tfa: the stages' files from the repository root.
        let mut bad = stage.clone();
        bad.env_config = root.join(&stage.env_config);
        let then = bad.then.as_mut().unwrap();
        (then.env_config, then.lr) = (root.join(&third.env_config), 2.0);
        let e = format!("{:#}", bad.validate(file).unwrap_err());
        assert!(
            e.contains("walk.toml: [fine_tune.then] 'lr': 2 not in (0, 1]"),
            "{e}"
        );
        let bad = FineTune {
            lr: 0.0,
            ..stage.clone()
        };
        let e = format!("{:#}", bad.validate(file).unwrap_err());
        assert!(
            e.contains("walk.toml: [fine_tune] 'lr': 0 not in (0, 1]"),
            "{e}"
        );
        let bad = FineTune {
            iterations: 0,
            ..stage.clone()
        };
        let e = format!("{:#}", bad.validate(file).unwrap_err());
        assert!(e.contains("'iterations': 0 not in"), "{e}");
        let bad = FineTune {
            env_config: PathBuf::from("missing_env.toml"),
            ..stage
        };
        let e = format!("{:#}", bad.validate(file).unwrap_err());
        assert!(
            e.contains("[fine_tune] 'env_config' missing_env.toml") && !e.contains('\n'),
            "{e}"
        );
    }

    #[test]
    fn bad_config_file_names_file_and_field() {
        let dir = scratch("badcfg");
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.toml");
        std::fs::write(
            &path,
            ppo::config::THESIS_TOML.replace("num_steps = 1536", "num_stepz = 1536"),
        )
        .unwrap();
        let err = format!("{:#}", TrainConfig::load(&path).unwrap_err());
        assert!(
            err.contains("c.toml") && err.contains("num_stepz") && !err.contains('\n'),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
