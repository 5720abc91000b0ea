//! muscle-predictor — the thesis's central idea (§3.5): predict the 45 muscle values (fibre force,
//! length and velocity of 15 muscles, normalised) from the 46 values a real prosthesis can sense (the
//! `reduced` observation), and feed the prediction to the policy (gait-env's `augmented`
//! observation).
//!
//! - [`collect`]: random controls through gait-env's [`gait_env::VecEnv`] into a chunked, resumable
//!   [`dataset`] file.
//! - [`split`]: seeded 90/10 train/test split, k folds, input standardisation.
//! - [`fit`]: Adam on the MAE with early stopping (best weights restored), using `nn`'s MLP.
//! - [`cv`]: k-fold cross-validation over the thesis Table 3.4 grid ([`arch`]), parallel and
//!   resumable, ranked like Table 4.3.
//! - [`train`]: the final fit and the per-muscle test MAE (Table 4.4); [`plot`] draws Fig. 4.3.
//! - [`Predictor`]: the saved network, implementing [`gait_env::MusclePredictor`].
//!
//! ```
//! use muscle_predictor::{Arch, Predictor, split::Standardizer};
//! let arch: Arch = "1x8-relu".parse().unwrap();
//! let mlp = nn::Mlp::new(&arch.mlp_spec(3, 2, 0.0), 1).unwrap();
//! let std = Standardizer { mean: vec![0.0; 3], std: vec![1.0; 3] };
//! let names = |p: &str, n: usize| (0..n).map(|i| format!("{p}{i}")).collect::<Vec<_>>();
//! let p = Predictor::new(arch, mlp, std, names("x", 3), names("y", 2)).unwrap();
//! let mut out = [0.0f32; 2];
//! p.predict_one(&[0.1, 0.2, 0.3], &mut out);
//! assert!(out.iter().all(|v| v.is_finite()));
//! ```
#![deny(clippy::undocumented_unsafe_blocks)]
#![warn(missing_docs)]

pub mod arch;
pub mod collect;
pub mod config;
pub mod cv;
pub mod dataset;
pub mod error;
pub mod fit;
pub mod infer;
pub mod plot;
pub mod predictor;
pub mod split;
pub mod train;

pub use arch::{Arch, HiddenActivation};
pub use config::PredictorConfig;
pub use dataset::{Dataset, DatasetHeader, DatasetWriter};
pub use error::PredictorError;
/// Atomic file writes (`<file>.tmp` then rename), re-exported for the CLI.
pub use nn::write_atomic;
pub use predictor::Predictor;
