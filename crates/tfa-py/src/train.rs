//! PPO for a distributed engine ([`ppo::distributed`]): a [`Worker`] owns its share of the
//! environments and the current policy (act, collect a rollout); the [`Learner`] runs tfa's own
//! update on the gathered rollouts and writes the run folder `tfa train` writes (`config.toml`,
//! `metrics.csv`, `checkpoint.bin`, `learning_curve.png`), so `tfa eval --run` reads it.
//! Hyper-parameters are `tfa train`'s ([`ppo_config`]: `configs/thesis.toml`'s `[ppo]` plus
//! overrides).

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use serde::Serialize;

use gait_env::ppo_env::PpoVecEnv;
use ppo::distributed::RolloutPart;
use ppo::{ActionSpace, IterationMetrics, PpoConfig, Trainer, VecEnvironment};

use crate::error;
use crate::spec::Spec;

/// `configs/thesis.toml`'s `[ppo]` with `overrides` (field → value) applied, validated, as TOML.
/// Errors name the field as `tfa train` does (`invalid training configuration: config field
/// 'categories': 30 not in 2..=21`).
#[pyfunction]
#[pyo3(signature = (overrides=None))]
pub fn ppo_config(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<String> {
    let config = resolve_ppo(overrides)?;
    toml::to_string(&config).map_err(error)
}

fn resolve_ppo(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<PpoConfig> {
    let mut table = toml::Table::try_from(PpoConfig::thesis()).map_err(error)?;
    if let Some(overrides) = overrides {
        for (key, value) in overrides.iter() {
            let key: String = key.extract()?;
            let value = if let Ok(b) = value.extract::<bool>() {
                toml::Value::Boolean(b)
            } else if let Ok(i) = value.extract::<i64>() {
                toml::Value::Integer(i)
            } else if let Ok(f) = value.extract::<f64>() {
                toml::Value::Float(f)
            } else if let Ok(s) = value.extract::<String>() {
                toml::Value::String(s)
            } else {
                return Err(error(format!(
                    "ppo.{key}: expected a number, boolean or string"
                )));
            };
            // One field at a time on the thesis values, so a type error names its field.
            let mut single = toml::Table::try_from(PpoConfig::thesis()).map_err(error)?;
            single.insert(key.clone(), value.clone());
            single
                .try_into::<PpoConfig>()
                .map_err(|e: toml::de::Error| {
                    error(format!("ppo.{key}: {}", e.message().trim()))
                })?;
            table.insert(key, value);
        }
    }
    let config: PpoConfig = table
        .try_into()
        .map_err(|e: toml::de::Error| error(format!("ppo: {}", e.message().trim())))?;
    config
        .validate()
        .map_err(|e| error(format!("invalid training configuration: {e}")))?;
    Ok(config)
}

fn parse_ppo(text: &str) -> PyResult<PpoConfig> {
    let config: PpoConfig =
        toml::from_str(text).map_err(|e| error(format!("ppo config: {}", e.message().trim())))?;
    config
        .validate()
        .map_err(|e| error(format!("invalid training configuration: {e}")))?;
    Ok(config)
}

/// `(first environment, number of environments)` of worker `worker` of `workers` sharing
/// `num_envs` environments ([`ppo::distributed::share`]).
#[pyfunction]
pub fn share(num_envs: usize, workers: usize, worker: usize) -> PyResult<(usize, usize)> {
    ppo::distributed::share(num_envs, workers, worker).ok_or_else(|| {
        error(format!(
            "worker {worker} of {workers}: {num_envs} environments cannot give every worker one \
             (expected 1 ≤ workers ≤ num_envs and worker < workers)"
        ))
    })
}

fn action_space(spec: &Spec) -> PyResult<ActionSpace> {
    ActionSpace::new(spec.inner.control_ranges())
        .map_err(|e| error(format!("gait control ranges: {e}")))
}

/// A rollout worker: its share of the `num_envs` environments (a `gait_env::VecEnv` on its own
/// threads) and a copy of the policy, value network and observation normaliser.
#[pyclass(module = "tfa._native")]
pub struct Worker {
    trainer: Trainer,
    env: PpoVecEnv,
}

#[pymethods]
impl Worker {
    /// Worker `worker` of `workers` for the PPO configuration `ppo` (TOML, [`ppo_config`]): its
    /// share of `num_envs`, reset with `tfa train`'s seeds for those environments.
    #[new]
    #[pyo3(signature = (spec, ppo, worker, workers, threads=None))]
    fn new(
        py: Python<'_>,
        spec: &Spec,
        ppo: &str,
        worker: usize,
        workers: usize,
        threads: Option<usize>,
    ) -> PyResult<Worker> {
        let mut config = parse_ppo(ppo)?;
        let (first, n) = share(config.num_envs, workers, worker)?;
        config.num_envs = n;
        let mut env = PpoVecEnv::share(spec.inner.clone(), n, first, threads)
            .map_err(|e| error(format!("starting the gait environments: {e}")))?;
        let trainer = py
            .detach(|| Trainer::worker(config, &mut env, worker as u64))
            .map_err(error)?;
        Ok(Worker { trainer, env })
    }

    /// `(first environment, number of environments)` of this worker.
    #[getter]
    fn share(&self) -> (usize, usize) {
        (self.env.first(), self.env.num_envs())
    }

    /// Collects this iteration's rollout (and its GAE) with the current policy, the GIL released.
    /// Returns the part as bytes for [`Learner::learn`].
    fn collect<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let (trainer, env) = (&mut self.trainer, &mut self.env);
        let bytes = py
            .detach(|| trainer.collect(env).map(|p| p.to_bytes()))
            .map_err(error)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Loads the learner's weights ([`Learner::weights`]).
    fn set_weights(&mut self, py: Python<'_>, weights: Vec<u8>) -> PyResult<()> {
        let trainer = &mut self.trainer;
        py.detach(|| trainer.set_weights(&weights)).map_err(error)
    }

    /// This worker's weights (policy, value network, normaliser, counters).
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.trainer.weights())
    }

    /// The policy's deterministic controls (argmax category, or the Gaussian mean) for raw
    /// observations `obs` (rows of `obs_len`, any count): a list of 17 controls per row.
    fn act(&self, py: Python<'_>, obs: Vec<f64>) -> PyResult<Vec<Vec<f64>>> {
        let d = self.trainer.obs_dim();
        if obs.is_empty() || !obs.len().is_multiple_of(d) {
            return Err(error(format!(
                "observations: expected rows of {d} values, got {} values",
                obs.len()
            )));
        }
        let a = self.env.action_space().dim();
        let mut out = vec![0.0; obs.len() / d * a];
        let trainer = &self.trainer;
        py.detach(|| trainer.act_deterministic(&obs, &mut out));
        Ok(out.chunks(a).map(<[f64]>::to_vec).collect())
    }
}

/// The run configuration `tfa train` stores (`config.toml`, its `TrainConfig` fields), so `tfa
/// eval --run` and `tfa record --policy` read a Ray run as one of theirs.
#[derive(Serialize)]
struct RunConfig<'a> {
    env: &'static str,
    obs: gait_env::ObsLayout,
    checkpoint_every: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    predictor: Option<&'a Path>,
    ppo: &'a PpoConfig,
    environment: &'a gait_env::EnvConfig,
}

/// The learner: tfa's PPO update on the workers' rollouts, and the run folder.
#[pyclass(module = "tfa._native")]
pub struct Learner {
    trainer: Trainer,
    history: Vec<IterationMetrics>,
    config_toml: String,
}

#[pymethods]
impl Learner {
    /// A learner for `spec` and the PPO configuration `ppo` (TOML, [`ppo_config`]);
    /// `checkpoint_every` is recorded in `config.toml` as `tfa train` records it.
    #[new]
    #[pyo3(signature = (spec, ppo, checkpoint_every=10))]
    fn new(spec: &Spec, ppo: &str, checkpoint_every: u64) -> PyResult<Learner> {
        let config = parse_ppo(ppo)?;
        let run = RunConfig {
            env: "gait",
            obs: spec.config.obs,
            checkpoint_every,
            predictor: spec.predictor.as_deref(),
            ppo: &config,
            environment: &spec.config,
        };
        let config_toml = toml::to_string(&run).map_err(error)?;
        let trainer =
            Trainer::learner(config, spec.inner.obs_len(), action_space(spec)?).map_err(error)?;
        Ok(Learner {
            trainer,
            history: Vec::new(),
            config_toml,
        })
    }

    /// Iterations completed.
    #[getter]
    fn iteration(&self) -> u64 {
        self.trainer.iteration
    }

    /// Environment steps so far.
    #[getter]
    fn global_step(&self) -> u64 {
        self.trainer.global_step
    }

    /// Environments of an iteration, over all workers (`num_envs`).
    #[getter]
    fn num_envs(&self) -> usize {
        self.trainer.config.num_envs
    }

    /// Iterations to train (`iterations`).
    #[getter]
    fn iterations(&self) -> usize {
        self.trainer.config.iterations
    }

    /// The weights to broadcast to the workers.
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.trainer.weights())
    }

    /// One iteration's update on the workers' parts (one per worker, [`Worker::collect`]), the GIL
    /// released; `rollout_seconds` is how long the caller waited for them. Returns the metrics
    /// as a dict keyed by metrics.csv's column names.
    fn learn<'py>(
        &mut self,
        py: Python<'py>,
        parts: Vec<Vec<u8>>,
        rollout_seconds: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let trainer = &mut self.trainer;
        let metrics = py
            .detach(|| {
                let parts = parts
                    .iter()
                    .enumerate()
                    .map(|(k, bytes)| RolloutPart::from_bytes(bytes, &format!("rollout part {k}")))
                    .collect::<Result<Vec<_>, _>>()?;
                trainer.learn(&parts, rollout_seconds)
            })
            .map_err(error)?;
        let d = PyDict::new(py);
        for (name, value) in ppo::metrics::CSV_HEADER
            .iter()
            .zip(metrics.csv_row().split(','))
        {
            let value: Option<f64> = value.parse().ok();
            d.set_item(name, value)?;
        }
        self.history.push(metrics);
        Ok(d)
    }

    /// Writes the run folder `dir` as `tfa train` does: `config.toml`, `metrics.csv` and
    /// `build.txt` (`trained by tfa.Learner, <N> iterations: tfa <version>, commit <hash>`) always,
    /// `checkpoint.bin` and `learning_curve.png` when `checkpoint` (every file atomically).
    fn save(&self, py: Python<'_>, dir: PathBuf, checkpoint: bool) -> PyResult<()> {
        py.detach(|| -> Result<(), String> {
            std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            atomic_io::write_atomic(&dir.join(ppo::run::CONFIG_FILE), &self.config_toml)
                .map_err(|e| e.to_string())?;
            ppo::run::write_metrics(&dir.join(ppo::run::METRICS_FILE), &self.history)
                .map_err(|e| e.to_string())?;
            let build = format!(
                "trained by tfa.Learner, {} iterations: tfa {}, commit {}\n",
                self.history.len(),
                env!("CARGO_PKG_VERSION"),
                env!("TFA_BUILD_COMMIT")
            );
            atomic_io::write_atomic(&dir.join(ppo::run::BUILD_FILE), &build)
                .map_err(|e| e.to_string())?;
            if checkpoint {
                self.trainer
                    .save_checkpoint_without_env(&dir.join(ppo::run::CHECKPOINT_FILE))
                    .map_err(|e| e.to_string())?;
                ppo::plot::learning_curve(
                    &dir.join(ppo::run::CURVE_FILE),
                    &self.history,
                    "PPO on gait (Ray)",
                )
                .map_err(|e| e.to_string())?;
            }
            Ok(())
        })
        .map_err(error)
    }
}
