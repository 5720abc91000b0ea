//! Dataset collection (thesis §3.5.1): random controls through the vectorised environment from
//! seeded random initial states, storing per step the 46 reduced observation values and the 45
//! normalised muscle values of the same state (force / F₀, length / l₀ᴹ, velocity / (v_max·l₀ᴹ) — see
//! the note below) in a [`crate::dataset`] file.
//!
//! - Initial states: gait-env resets each episode to a seeded, uniformly drawn imitation frame
//!   (`random_start = true` is forced), perturbed by seeded Gaussian noise on the joint angles and
//!   speeds (`[collect] start_noise_angle`, `start_noise_speed` of `configs/predictor.toml`).
//! - Controls: independent uniform values in each control's range ([`gait_env::RandomPolicy`]),
//!   redrawn every step.
//! - Chunks: chunk `k` resets the VecEnv with seed `derive(seed, [COLLECT, k])` and draws controls
//!   from `derive(seed, [COLLECT, k, 1])`, steps `chunk_steps` times and appends its
//!   `num_envs · chunk_steps` rows (the last chunk only as many as `--steps` still needs). A resumed
//!   collection continues at the first uncommitted chunk, so it yields the same rows as an
//!   uninterrupted one.
//! - A row whose muscle values are not representable (a diverged state), or with a value the dataset
//!   refuses ([`crate::dataset::value_in_range`]), is skipped.
//! - A simulator failure (e.g. a reset frame where a muscle has no fibre equilibrium) ends its chunk
//!   early: the rows before it are kept and the next chunk starts afresh (still seeded by its index,
//!   so resumption stays exact). 20 empty chunks in a row end the collection with the error.
//!
//! **Velocity units.** The thesis (§3.5.1) keeps fibre velocity in m/s; gait-env's `augmented`
//! observation (the predictor's consumer) defines it as velocity / (v_max·l₀ᴹ). The dataset stores
//! gait-env's definition and the per-muscle scale v_max·l₀ᴹ (m/s) in its metadata, so the test MAE
//! is also reported in m/s for comparison with the thesis.

use std::path::Path;
use std::sync::Arc;

use gait_env::{
    EnvConfig, EnvSpec, MuscleUnits, N_MUSCLE_VALUES, N_REDUCED, OBS_MUSCLES, ObsLayout, Policy,
    RandomPolicy, VecEnv, muscle_names, obs_names,
};
use serde::{Deserialize, Serialize};

use crate::config::PredictorConfig;
use crate::dataset::{DatasetHeader, DatasetWriter, value_in_range};
use crate::error::PredictorError;

/// Seed stream label of collection.
const COLLECT: u64 = 20;
/// Consecutive chunks without a single row after which collection gives up.
const MAX_EMPTY_CHUNKS: usize = 20;

/// How a dataset was collected (the dataset header's metadata, TOML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollectMeta {
    /// Base seed.
    pub seed: u64,
    /// Parallel environments.
    pub num_envs: usize,
    /// VecEnv steps per chunk.
    pub chunk_steps: usize,
    /// The resolved environment config (TOML).
    pub env_config: String,
    /// Per muscle (gait-env `OBS_MUSCLES` order): v_max·l₀ᴹ (m/s), the unit of the normalised velocity.
    pub velocity_scale_m_per_s: Vec<f64>,
}

impl CollectMeta {
    /// Parses the metadata of a dataset (`file` names it in errors).
    pub fn parse(text: &str, file: &Path) -> Result<CollectMeta, PredictorError> {
        toml::from_str(text).map_err(|e| {
            PredictorError::file(
                file,
                format!("header metadata: {} (expected the metadata `tfa predict-muscles collect` writes)", e.message().trim().replace('\n', " ")),
            )
        })
    }
}

/// What [`collect`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CollectSummary {
    /// Rows in the file before this call.
    pub rows_before: u64,
    /// Rows in the file now.
    pub rows: u64,
    /// Rows skipped as not representable.
    pub skipped: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Chunks cut short because the simulator failed (their rows up to the failure are kept).
    pub sim_failures: u64,
    /// The first such failure's message.
    pub first_failure: Option<String>,
}

/// The environment config used for collection: `config.collect.env_config` with `obs = reduced`,
/// no gait-phase input (the predictor's inputs are exactly the reduced 46) and `random_start = true`.
pub fn collection_env_config(config: &PredictorConfig) -> Result<EnvConfig, PredictorError> {
    let mut env = EnvConfig::from_file(&config.collect.env_config)?;
    env.obs = ObsLayout::Reduced;
    env.phase_input = false;
    env.episode.random_start = true;
    env.episode.start_noise_angle = config.collect.start_noise_angle;
    env.episode.start_noise_speed = config.collect.start_noise_speed;
    Ok(env)
}

/// Collects into `out` until it holds `steps` rows. With `resume`, `out` must exist and have been
/// made with the same settings; without, it must not exist. `progress(rows)` is called after every
/// committed chunk.
pub fn collect(
    config: &PredictorConfig,
    env_config: EnvConfig,
    out: &Path,
    steps: u64,
    resume: bool,
    threads: Option<usize>,
    mut progress: impl FnMut(u64),
) -> Result<CollectSummary, PredictorError> {
    let c = &config.collect;
    let spec: Arc<EnvSpec> = EnvSpec::load(env_config.clone(), None)?;
    let model = spec.model();
    let velocity_scale_m_per_s = OBS_MUSCLES
        .iter()
        .map(|name| {
            let m = model.muscle_index(name).ok_or_else(|| {
                PredictorError::Invalid(format!("model `{}` has no muscle `{name}`", model.name))
            })?;
            let p = &model.muscles[m].params;
            Ok(p.max_contraction_velocity * p.optimal_fiber_length)
        })
        .collect::<Result<Vec<f64>, PredictorError>>()?;
    let meta = CollectMeta {
        seed: config.seed,
        num_envs: c.num_envs,
        chunk_steps: c.chunk_steps,
        env_config: env_config.to_toml(),
        velocity_scale_m_per_s,
    };
    let header = DatasetHeader {
        input_names: obs_names()
            .into_iter()
            .take(N_REDUCED)
            .map(|(n, _)| n)
            .collect(),
        output_names: muscle_names(MuscleUnits::Normalised)
            .into_iter()
            .map(|(n, _)| n)
            .collect(),
        meta: toml::to_string(&meta).unwrap_or_default(),
    };
    let mut writer = if resume {
        let (writer, found) = DatasetWriter::open_append(out)?;
        let found_meta = CollectMeta::parse(&found.meta, out)?;
        if found.input_names != header.input_names || found.output_names != header.output_names {
            return Err(PredictorError::file(
                out,
                "has other columns than this collection writes",
            ));
        }
        for (field, same) in [
            ("seed", found_meta.seed == meta.seed),
            ("collect.num_envs", found_meta.num_envs == meta.num_envs),
            (
                "collect.chunk_steps",
                found_meta.chunk_steps == meta.chunk_steps,
            ),
            (
                "the environment config",
                found_meta.env_config == meta.env_config,
            ),
            (
                "the model's muscle parameters",
                found_meta.velocity_scale_m_per_s == meta.velocity_scale_m_per_s,
            ),
        ] {
            if !same {
                return Err(PredictorError::file(
                    out,
                    format!(
                        "was collected with another {field}; resume with the same settings or collect anew"
                    ),
                ));
            }
        }
        writer
    } else {
        DatasetWriter::create(out, &header)?
    };
    let rows_before = writer.rows();
    let (n, a_len) = (c.num_envs, spec.action_len());
    let mut actions = vec![0.0f32; n * a_len];
    let mut muscles = [0.0f32; N_MUSCLE_VALUES];
    let cols = N_REDUCED + N_MUSCLE_VALUES;
    let mut rows: Vec<f32> = Vec::with_capacity(n * c.chunk_steps * cols);
    let (mut skipped, mut episodes, mut sim_failures) = (0u64, 0u64, 0u64);
    let (mut first_failure, mut empty_chunks) = (None::<String>, 0usize);
    while writer.rows() < steps {
        let k = writer.chunks();
        let want = ((steps - writer.rows()) as usize).min(n * c.chunk_steps);
        // A fresh VecEnv per chunk: a chunk's rows then depend on (seed, k) alone, not on the
        // simulator state left by earlier chunks (which a reset need not clear bit for bit).
        rows.clear();
        let result = (|| -> Result<(), gait_env::EnvError> {
            let mut vec_env = VecEnv::new(spec.clone(), c.num_envs, threads)?;
            vec_env.reset(nn::seed::derive(config.seed, &[COLLECT, k]))?;
            let mut policy = RandomPolicy::new(
                spec.control_ranges_f32(),
                nn::seed::derive(config.seed, &[COLLECT, k, 1]),
            );
            for _ in 0..c.chunk_steps {
                for (i, a) in actions.chunks_mut(a_len).enumerate() {
                    let obs = &vec_env.observations()[i * N_REDUCED..(i + 1) * N_REDUCED];
                    policy.act(obs, a);
                }
                let step = vec_env.step(&actions)?;
                episodes += step.statuses.iter().filter(|s| s.is_done()).count() as u64;
                for i in 0..n {
                    if rows.len() / cols >= want {
                        return Ok(());
                    }
                    let obs = &vec_env.observations()[i * N_REDUCED..(i + 1) * N_REDUCED];
                    if !vec_env.env(i).normalised_muscles(&mut muscles)
                        || !obs.iter().chain(&muscles).all(|&v| value_in_range(v))
                    {
                        skipped += 1;
                        continue;
                    }
                    rows.extend_from_slice(obs);
                    rows.extend_from_slice(&muscles);
                }
            }
            Ok(())
        })();
        match result {
            Ok(()) => {}
            // The simulator refused a state (e.g. no fibre equilibrium at a reset frame): the chunk
            // ends there, keeping its rows; the next chunk starts afresh.
            Err(gait_env::EnvError::Sim(e)) => {
                sim_failures += 1;
                first_failure.get_or_insert_with(|| e.to_string());
            }
            Err(e) => return Err(e.into()),
        }
        empty_chunks = if rows.is_empty() { empty_chunks + 1 } else { 0 };
        if empty_chunks >= MAX_EMPTY_CHUNKS {
            return Err(PredictorError::Invalid(format!(
                "{MAX_EMPTY_CHUNKS} chunks in a row produced no rows (last simulator failure: {})",
                first_failure.as_deref().unwrap_or("none")
            )));
        }
        writer.append_chunk(&rows)?;
        progress(writer.rows());
    }
    Ok(CollectSummary {
        rows_before,
        rows: writer.rows(),
        skipped,
        episodes,
        sim_failures,
        first_failure,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walking environment file (with the gait-phase input) still collects the reduced 46 inputs.
    #[test]
    fn collection_drops_the_phase_input() {
        let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut config = PredictorConfig::thesis();
        config.collect.env_config = repo.join("configs/walk_env.toml");
        let env = collection_env_config(&config).unwrap();
        assert!(!env.phase_input);
        assert_eq!(env.obs, ObsLayout::Reduced);
        assert!(env.episode.random_start);
        assert_eq!(env.imitation, Path::new("data/AB06-walk.csv"));
    }
}
