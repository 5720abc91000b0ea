//! Errors of the environment: every one a single line naming the file, field or index and what was
//! expected.

use std::path::PathBuf;

use musculo::ModelError;
use musculo::motion::MotionError;
use musculo::sim::SimError;

/// How to make the muscle predictor `--obs augmented` needs (one source for every message).
pub const PREDICTOR_HOWTO: &str = "the augmented observation needs a trained muscle predictor: collect a \
     dataset with `tfa predict-muscles collect`, then run `tfa predict-muscles cv` / `tfa predict-muscles \
     train` and pass the predictor file it writes";

/// Everything that can go wrong building or stepping an environment.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The environment config file is unreadable or malformed.
    #[error("{}{}: {problem}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    Config {
        /// The file.
        file: PathBuf,
        /// 1-based line, when known.
        line: Option<usize>,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// The model file could not be loaded (the error names the file).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The imitation data could not be read.
    #[error(transparent)]
    Motion(#[from] MotionError),
    /// The imitation data does not fit the environment (missing columns, wrong time step, …).
    #[error("imitation data {}: {problem}", file.display())]
    Imitation {
        /// The file (or `<memory>`).
        file: PathBuf,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// The model lacks a coordinate, muscle, actuator or foot the observation or reward needs.
    #[error("model `{model}` has no {kind} `{name}` (the thesis observation/reward needs it)")]
    MissingModelPart {
        /// Model name.
        model: String,
        /// `coordinate`, `muscle`, `actuator` or `contact force`.
        kind: &'static str,
        /// The missing name.
        name: String,
    },
    /// The simulator failed (construction, reset or bad control). The reason is part of the message,
    /// not also a `source` (error chains would print it twice).
    #[error("simulator: {0}")]
    Sim(SimError),
    /// An action has the wrong length.
    #[error("actions: expected {expected} values, got {actual}")]
    ActionDimension {
        /// Expected length.
        expected: usize,
        /// Given length.
        actual: usize,
    },
    /// An action entry is NaN or infinite.
    #[error("action {index} (`{name}`) is {value} (expected a finite number)")]
    NonFiniteAction {
        /// Index into the action vector.
        index: usize,
        /// Control name.
        name: String,
        /// The value.
        value: f32,
    },
    /// `--obs augmented` without a predictor.
    #[error("{PREDICTOR_HOWTO}")]
    PredictorMissing,
    /// A predictor was given with the wrong input or output size.
    #[error("muscle predictor maps {input} → {output} values (expected 46 → 45)")]
    PredictorShape {
        /// Its input size.
        input: usize,
        /// Its output size.
        output: usize,
    },
    /// A recording file could not be written.
    #[error("{}: {problem}", file.display())]
    Record {
        /// The output file.
        file: PathBuf,
        /// What failed.
        problem: String,
    },
    /// A bad argument (zero environments, …).
    #[error("{0}")]
    Invalid(String),
}

impl From<atomic_io::WriteError> for EnvError {
    fn from(e: atomic_io::WriteError) -> EnvError {
        EnvError::Record {
            problem: e.reason(),
            file: e.path,
        }
    }
}

impl From<SimError> for EnvError {
    fn from(error: SimError) -> Self {
        EnvError::Sim(error)
    }
}

/// A config file's TOML error: the file, the line and `table.key: message`.
impl From<formats::toml::TomlError> for EnvError {
    fn from(e: formats::toml::TomlError) -> Self {
        EnvError::Config {
            problem: e.problem(),
            file: e.file,
            line: e.line,
        }
    }
}
