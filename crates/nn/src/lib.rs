//! `nn`: small hand-written neural networks in `f32`, shared by `ppo` and `muscle-predictor`.
//!
//! The pieces, one small file each (in the spirit of candle-nn's `linear.rs` / `optim.rs`):
//!
//! - [`Matrix`] — a row-major `(rows, cols)` `f32` matrix; a batch is `(batch, features)`.
//!   Matrix products go through `matrixmultiply::sgemm` ([`gemm`]).
//! - Layers: [`Linear`] (weights `(out, in)`), [`Tanh`], [`Relu`], [`BatchNorm`] (train/eval modes,
//!   running statistics), [`Dropout`] (seeded, reproducible masks).
//! - [`Mlp`] built from an [`MlpSpec`]; shapes are checked when the network is built, so
//!   [`Mlp::forward`] and [`Mlp::backward`] cannot fail on well-shaped batches.
//! - Losses [`mse`] and [`mae`] (value and gradient).
//! - Optimisers [`Adam`] and [`Sgd`] (configuration separate from state), gradient-norm clipping.
//! - Initialisation: [`init::orthogonal`] (Saxe et al. 2014).
//! - A versioned, checksummed binary [`Archive`] format for weights and optimiser states.
//!
//! ```
//! use nn::{Mlp, MlpSpec, Activation, Matrix, ForwardCache};
//! let spec = MlpSpec::new(3).dense(8, Activation::Tanh).dense(2, Activation::None);
//! let mlp = Mlp::new(&spec, 42).unwrap();
//! let x = Matrix::from_vec(1, 3, vec![0.1, -0.2, 0.3]).unwrap();
//! let mut cache = ForwardCache::default();
//! let y = mlp.infer(&x, &mut cache);
//! assert_eq!((y.rows(), y.cols()), (1, 2));
//! ```
#![deny(clippy::undocumented_unsafe_blocks)]
#![warn(missing_docs)]

mod activation;
mod archive;
mod batch_norm;
mod dropout;
mod error;
pub mod init;
mod linear;
mod loss;
mod matrix;
mod mlp;
mod optim;
pub mod seed;

pub use activation::{Relu, Tanh, fast_tanh};
pub use archive::{Archive, ArchiveWriter, FORMAT_VERSION, write_atomic};
pub use batch_norm::BatchNorm;
pub use dropout::Dropout;
pub use error::NnError;
pub use linear::Linear;
pub use loss::{mae, mse};
pub use matrix::{Matrix, gemm};
pub use mlp::{Activation, ForwardCache, Gradients, Init, Layer, LayerSpec, Mlp, MlpSpec, Mode};
pub use optim::{Adam, AdamConfig, Sgd, SgdConfig, clip_grad_norm, grad_norm};
