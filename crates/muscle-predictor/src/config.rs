//! [`PredictorConfig`]: every setting of collection, split, cross-validation and fitting, read from
//! `configs/predictor.toml`.
//!
//! One source of truth: the defaults live only in `configs/predictor.toml`, which
//! [`PredictorConfig::thesis`] embeds at compile time. A config file must give every field.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::arch::{Arch, HiddenActivation};
use crate::error::PredictorError;

/// The embedded `configs/predictor.toml`.
const THESIS_TOML: &str = include_str!("../../../configs/predictor.toml");

/// All predictor settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredictorConfig {
    /// Base seed of every random stream.
    pub seed: u64,
    /// Data collection.
    pub collect: CollectConfig,
    /// Train/test split.
    pub split: SplitConfig,
    /// Cross-validation grid.
    pub cv: CvConfig,
    /// Optimisation and early stopping.
    pub fit: FitConfig,
}

/// Data collection settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollectConfig {
    /// Environment config file (TOML); `obs` is forced to `reduced`, `random_start` to `true`.
    pub env_config: PathBuf,
    /// Parallel environments.
    pub num_envs: usize,
    /// VecEnv steps per chunk (rows per chunk = `num_envs · chunk_steps`).
    pub chunk_steps: usize,
    /// Noise on the start joint angles (rad), see `gait_env::EpisodeConfig::start_noise_angle`.
    pub start_noise_angle: f64,
    /// Noise on the start joint speeds (rad/s).
    pub start_noise_speed: f64,
}

/// Train/test split settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplitConfig {
    /// Fraction of the rows held out for the final test (thesis 0.1).
    pub test_fraction: f64,
}

/// One grid of architectures (every combination of the lists).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridConfig {
    /// Numbers of hidden layers.
    pub hidden_layers: Vec<usize>,
    /// Units per hidden layer.
    pub units: Vec<usize>,
    /// Hidden activations.
    pub activations: Vec<HiddenActivation>,
    /// With / without batch normalisation.
    pub batch_norm: Vec<bool>,
    /// With / without dropout.
    pub dropout: Vec<bool>,
}

impl GridConfig {
    /// Every architecture of the grid, in a fixed order (layers, units, activation, BN, dropout).
    pub fn architectures(&self) -> Vec<Arch> {
        let mut out = Vec::new();
        for &hidden_layers in &self.hidden_layers {
            for &units in &self.units {
                for &activation in &self.activations {
                    for &batch_norm in &self.batch_norm {
                        for &dropout in &self.dropout {
                            out.push(Arch {
                                hidden_layers,
                                units,
                                activation,
                                batch_norm,
                                dropout,
                            });
                        }
                    }
                }
            }
        }
        out
    }
}

/// The reduced grid of `--quick`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickConfig {
    /// The grid.
    pub grid: GridConfig,
    /// Epoch cap replacing `fit.max_epochs`.
    pub max_epochs: usize,
}

/// Cross-validation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CvConfig {
    /// Number of folds k (thesis 5).
    pub folds: usize,
    /// The full grid (thesis Table 3.4).
    pub grid: GridConfig,
    /// The `--quick` grid.
    pub quick: QuickConfig,
}

/// Optimisation and early-stopping settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitConfig {
    /// Adam learning rate.
    pub learning_rate: f32,
    /// Mini-batch size.
    pub batch_size: usize,
    /// Maximum epochs.
    pub max_epochs: usize,
    /// Epochs without validation improvement before stopping (best weights restored).
    pub patience: usize,
    /// Drop probability of dropout layers.
    pub dropout_p: f32,
    /// `train`: validation fraction of the training part.
    pub validation_fraction: f64,
}

impl PredictorConfig {
    /// The thesis configuration (`configs/predictor.toml`, embedded at compile time).
    pub fn thesis() -> PredictorConfig {
        // The embedded file is tested to parse (`tests::embedded_config_parses`).
        parse(THESIS_TOML, Path::new("configs/predictor.toml"))
            .expect("configs/predictor.toml (embedded) is valid")
    }

    /// Reads a config file (every field required).
    pub fn from_file(path: &Path) -> Result<PredictorConfig, PredictorError> {
        let config: PredictorConfig = formats::toml::read(path)?;
        config.validate(path)?;
        Ok(config)
    }

    /// The resolved config as TOML.
    pub fn to_toml(&self) -> String {
        // Plain structs of numbers, booleans, strings and paths always serialise.
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks every value; `file` names the source in errors.
    pub fn validate(&self, file: &Path) -> Result<(), PredictorError> {
        let bad = |problem: String| PredictorError::Config {
            file: file.to_path_buf(),
            line: None,
            problem,
        };
        let positive = [
            ("collect.num_envs", self.collect.num_envs),
            ("collect.chunk_steps", self.collect.chunk_steps),
            ("fit.batch_size", self.fit.batch_size),
            ("fit.max_epochs", self.fit.max_epochs),
            ("fit.patience", self.fit.patience),
            ("cv.quick.max_epochs", self.cv.quick.max_epochs),
        ];
        for (name, v) in positive {
            if v == 0 {
                return Err(bad(format!("{name} = 0 (expected ≥ 1)")));
            }
        }
        if self.fit.batch_size < 2 {
            // A one-row batch has no mini-batch statistics: `fit` skips it, so nothing would train.
            return Err(bad(format!(
                "fit.batch_size = {} (expected ≥ 2)",
                self.fit.batch_size
            )));
        }
        if self.cv.folds < 2 {
            return Err(bad(format!("cv.folds = {} (expected ≥ 2)", self.cv.folds)));
        }
        for (name, v) in [
            ("split.test_fraction", self.split.test_fraction),
            ("fit.validation_fraction", self.fit.validation_fraction),
        ] {
            if !(v > 0.0 && v < 1.0) {
                return Err(bad(format!("{name} = {v} (expected 0 < value < 1)")));
            }
        }
        if let Some(problem) = gait_env::config::start_noise_problem(
            "collect",
            self.collect.start_noise_angle,
            self.collect.start_noise_speed,
        ) {
            return Err(bad(problem));
        }
        let lr = self.fit.learning_rate;
        if !(lr.is_finite() && lr > 0.0) {
            return Err(bad(format!("fit.learning_rate = {lr} (expected > 0)")));
        }
        let p = self.fit.dropout_p;
        if !(0.0..1.0).contains(&p) {
            return Err(bad(format!("fit.dropout_p = {p} (expected 0 ≤ p < 1)")));
        }
        for (name, grid) in [("cv", &self.cv.grid), ("cv.quick", &self.cv.quick.grid)] {
            if grid.architectures().is_empty() {
                return Err(bad(format!(
                    "{name}: the grid is empty (every list needs a value)"
                )));
            }
            if grid.hidden_layers.contains(&0) || grid.units.contains(&0) {
                return Err(bad(format!("{name}: hidden_layers and units must be ≥ 1")));
            }
        }
        Ok(())
    }
}

fn parse(text: &str, path: &Path) -> Result<PredictorConfig, PredictorError> {
    let config: PredictorConfig = formats::toml::parse(text, path)?;
    config.validate(path)?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_config_parses_with_thesis_grid() {
        let c = PredictorConfig::thesis();
        assert_eq!(c.cv.folds, 5);
        assert_eq!(c.split.test_fraction, 0.1);
        assert_eq!(c.fit.patience, 20);
        // Table 3.4: 3 × 3 × 2 × 2 × 2 = 72 configurations.
        assert_eq!(c.cv.grid.architectures().len(), 72);
        let back: PredictorConfig = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn bad_value_names_field_and_line() {
        let text = THESIS_TOML.replace("patience = 20", "patience = \"x\"");
        let e = parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.starts_with("p.toml:"), "{e}");
        assert!(!e.contains('\n'));
        let text = THESIS_TOML.replace("folds = 5", "folds = 1");
        let e = parse(&text, Path::new("p.toml")).unwrap_err().to_string();
        assert!(e.contains("cv.folds = 1"), "{e}");
        for (from, to) in [
            ("start_noise_angle = 0.05", "start_noise_angle = nan"),
            ("start_noise_speed = 0.5", "start_noise_speed = -0.5"),
        ] {
            let e = parse(&THESIS_TOML.replace(from, to), Path::new("p.toml"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("p.toml: collect.start_noise") && e.contains("≥ 0"),
                "{e}"
            );
        }
    }
}
