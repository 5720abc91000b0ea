//! Fitting one network: Adam on the mean absolute error, mini-batches from a seeded shuffle, early
//! stopping on the validation MAE with the best epoch's weights restored (Keras's
//! `EarlyStopping(patience, restore_best_weights=True)`, the thesis's setting).
//!
//! Inputs are standardised with a [`Standardizer`] fitted on the training rows only; targets are used
//! as they are (already normalised, thesis §3.5.1). Batches are gathered from the full matrices by
//! index, so no copy of the training set is made. A trailing batch of one sample is skipped (batch
//! normalisation needs two). Everything is seeded: the same seed gives bit-identical networks
//! whatever the number of threads elsewhere.

use std::path::Path;

use nn::{Adam, AdamConfig, Archive, ArchiveWriter, ForwardCache, Matrix, Mlp, MlpSpec, Mode};
use rand::SeedableRng;
use rand::rngs::StdRng;

use crate::config::FitConfig;
use crate::error::PredictorError;
use crate::split::{Standardizer, shuffle};

/// Seed stream label of the network initialisation.
const INIT: u64 = 1;
/// Seed stream label of the epoch shuffles.
const SHUFFLE: u64 = 2;
/// Rows per evaluation batch.
const EVAL_BATCH: usize = 2048;

/// Inputs, targets and the input standardisation of one fitting problem.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// All inputs (rows are samples).
    pub inputs: &'a Matrix,
    /// All targets.
    pub targets: &'a Matrix,
    /// Input standardisation (fitted on the training rows).
    pub standardizer: &'a Standardizer,
}

/// The result of [`fit`].
#[derive(Debug, Clone)]
pub struct FitOutcome {
    /// The network of the best epoch (restored).
    pub mlp: Mlp,
    /// 0-based epoch of the best validation MAE.
    pub best_epoch: usize,
    /// Best validation MAE (mean over all outputs).
    pub best_validation_mae: f64,
    /// Training MAE per epoch (mean of the train-mode batch losses, as Keras reports it).
    pub train_mae: Vec<f64>,
    /// Validation MAE per epoch (eval mode).
    pub validation_mae: Vec<f64>,
    /// Samples passed forward and backward (for throughput).
    pub samples_trained: u64,
}

/// The resumable part of a fit besides the network and the optimizer.
struct FitState {
    /// (validation MAE, epoch, network) of the best epoch.
    best: (f64, usize, Mlp),
    train_mae: Vec<f64>,
    validation_mae: Vec<f64>,
    samples_trained: u64,
    /// Early stopping has ended the fit.
    stopped: bool,
}

/// FNV-1a over `u64` items: a stable hash for seed labels and fingerprints.
pub(crate) use formats::fnv::fnv1a64_words as fnv1a;

/// Per-column sums of absolute errors (accumulated in f64), the one MAE accumulator of the crate.
#[derive(Debug, Clone)]
pub struct AbsErrorSums {
    sum: Vec<f64>,
    rows: usize,
}

impl AbsErrorSums {
    /// Empty sums over `cols` columns.
    pub fn new(cols: usize) -> AbsErrorSums {
        AbsErrorSums {
            sum: vec![0.0; cols],
            rows: 0,
        }
    }

    /// Adds `|prediction − target|` of one row.
    pub fn add_row(&mut self, prediction: &[f32], target: &[f32]) {
        for ((s, &p), &t) in self.sum.iter_mut().zip(prediction).zip(target) {
            *s += (p - t).abs() as f64;
        }
        self.rows += 1;
    }

    /// Mean absolute error per column (0 without rows).
    pub fn mae(&self) -> Vec<f64> {
        let n = self.rows.max(1) as f64;
        self.sum.iter().map(|s| s / n).collect()
    }
}

/// What a checkpoint must match to be resumed: the network spec, the data (shape and content), rows,
/// fit settings and seed.
fn fingerprint(
    spec: &MlpSpec,
    problem: Problem<'_>,
    (train, validation): (&[usize], &[usize]),
    config: &FitConfig,
    seed: u64,
) -> String {
    // A hash of the row indices: cheap, and any other split or subset changes it.
    let rows = fnv1a(train.iter().chain(validation).map(|&r| r as u64));
    // Same shape and rows but other values (another dataset of the same size) must not resume.
    let content = fnv1a(
        problem
            .inputs
            .as_slice()
            .iter()
            .chain(problem.targets.as_slice())
            .map(|v| u64::from(v.to_bits())),
    );
    format!(
        "spec {spec:?}; data {}x{} -> {} (content {content:016x}); rows {} + {} (hash {rows:016x}); lr {} batch {} patience {} dropout {}; seed {seed}",
        problem.inputs.rows(),
        problem.inputs.cols(),
        problem.targets.cols(),
        train.len(),
        validation.len(),
        config.learning_rate,
        config.batch_size,
        config.patience,
        config.dropout_p,
    )
}

/// Writes the fit state (atomically).
fn save_checkpoint(
    path: &Path,
    fingerprint: &str,
    mlp: &Mlp,
    adam: &Adam,
    state: &FitState,
) -> Result<(), PredictorError> {
    let mut w = ArchiveWriter::new();
    w.put_u64s("fit.version", &[CHECKPOINT_VERSION]);
    w.put_bytes("fit.fingerprint", fingerprint.as_bytes());
    mlp.save_into(&mut w, "mlp");
    adam.save_into(&mut w, "adam");
    state.best.2.save_into(&mut w, "best");
    w.put_f64s("fit.best_validation_mae", &[state.best.0]);
    w.put_u64s(
        "fit.best_epoch_samples_stopped",
        &[
            state.best.1 as u64,
            state.samples_trained,
            u64::from(state.stopped),
        ],
    );
    w.put_f64s("fit.train_mae", &state.train_mae);
    w.put_f64s("fit.validation_mae", &state.validation_mae);
    w.save(path)?;
    Ok(())
}

/// Reads a checkpoint of the same fit into (network, state) and `adam`.
fn load_checkpoint(
    path: &Path,
    fingerprint: &str,
    adam: &mut Adam,
) -> Result<(Mlp, FitState), PredictorError> {
    let a = Archive::load(path)?;
    let version = a.u64("fit.version")?;
    if version != CHECKPOINT_VERSION {
        return Err(PredictorError::file(
            path,
            format!("fit checkpoint version {version}, expected {CHECKPOINT_VERSION}"),
        ));
    }
    if a.bytes("fit.fingerprint")? != fingerprint.as_bytes() {
        return Err(PredictorError::file(
            path,
            "is the checkpoint of another fit (architecture, data, rows, settings or seed differ); use another --out or delete it",
        ));
    }
    let mlp = Mlp::load_from(&a, "mlp")?;
    adam.load_state_from(&a, "adam")?;
    let best_mlp = Mlp::load_from(&a, "best")?;
    let best_val = a.f64s("fit.best_validation_mae", Some(1))?[0];
    let ints = a.u64s("fit.best_epoch_samples_stopped", Some(3))?;
    let train_mae = a.f64s("fit.train_mae", None)?;
    let validation_mae = a.f64s("fit.validation_mae", Some(train_mae.len()))?;
    if ints[0] as usize >= train_mae.len().max(1) {
        return Err(PredictorError::file(
            path,
            format!(
                "best epoch {} of {} recorded epochs (expected an earlier one)",
                ints[0],
                train_mae.len()
            ),
        ));
    }
    Ok((
        mlp,
        FitState {
            best: (best_val, ints[0] as usize, best_mlp),
            train_mae,
            validation_mae,
            samples_trained: ints[1],
            stopped: ints[2] != 0,
        },
    ))
}

/// Mean absolute error per output column of `mlp` on `rows` (eval mode), accumulated in f64.
pub fn column_mae(mlp: &Mlp, problem: Problem<'_>, rows: &[usize]) -> Vec<f64> {
    let cols = problem.targets.cols();
    let mut sums = AbsErrorSums::new(cols);
    let (mut xb, mut yb, mut cache) = (
        Matrix::default(),
        Matrix::default(),
        ForwardCache::default(),
    );
    for batch in rows.chunks(EVAL_BATCH) {
        xb.gather_rows(problem.inputs, batch);
        problem.standardizer.apply(&mut xb);
        yb.gather_rows(problem.targets, batch);
        let pred = mlp.infer(&xb, &mut cache);
        for (p, t) in pred
            .as_slice()
            .chunks_exact(cols)
            .zip(yb.as_slice().chunks_exact(cols))
        {
            sums.add_row(p, t);
        }
    }
    sums.mae()
}

/// Mean of [`column_mae`] over all outputs.
pub fn mean_mae(mlp: &Mlp, problem: Problem<'_>, rows: &[usize]) -> f64 {
    let c = column_mae(mlp, problem, rows);
    c.iter().sum::<f64>() / c.len().max(1) as f64
}

/// One finished epoch, as reported to [`fit_reporting`]'s observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpochStats {
    /// 0-based epoch.
    pub epoch: usize,
    /// Training MAE (mean of the train-mode batch losses).
    pub train_mae: f64,
    /// Validation MAE (eval mode).
    pub validation_mae: f64,
    /// Best epoch so far.
    pub best_epoch: usize,
}

/// Trains `spec` on `train` rows, early-stopping on `validation` rows, for at most `max_epochs`.
pub fn fit(
    spec: &MlpSpec,
    problem: Problem<'_>,
    train: &[usize],
    validation: &[usize],
    config: &FitConfig,
    max_epochs: usize,
    seed: u64,
) -> Result<FitOutcome, PredictorError> {
    let rows = (train, validation);
    fit_reporting(
        spec,
        problem,
        rows,
        config,
        max_epochs,
        seed,
        None,
        &mut |_| {},
    )
}

/// Version of the [`fit_reporting`] checkpoint records.
const CHECKPOINT_VERSION: u64 = 1;

/// [`fit`] on `(train, validation)` rows, calling `on_epoch` after every epoch (progress of long
/// fits). With `checkpoint`, the whole state (network, Adam moments, best network, curves) is
/// written there atomically after every epoch, and a fit finding a checkpoint of the same problem
/// continues from it, bit-identically to an uninterrupted fit (`max_epochs` may differ).
#[allow(clippy::too_many_arguments)]
pub fn fit_reporting(
    spec: &MlpSpec,
    problem: Problem<'_>,
    (train, validation): (&[usize], &[usize]),
    config: &FitConfig,
    max_epochs: usize,
    seed: u64,
    checkpoint: Option<&Path>,
    on_epoch: &mut dyn FnMut(&EpochStats),
) -> Result<FitOutcome, PredictorError> {
    if train.len() < 2 || validation.is_empty() {
        return Err(PredictorError::Invalid(format!(
            "cannot fit on {} training and {} validation samples (expected ≥ 2 and ≥ 1)",
            train.len(),
            validation.len()
        )));
    }
    let mut mlp = Mlp::new(spec, nn::seed::derive(seed, &[INIT]))?;
    if mlp.inputs() != problem.inputs.cols() || mlp.outputs() != problem.targets.cols() {
        return Err(PredictorError::Invalid(format!(
            "network maps {} → {} values, the data {} → {}",
            mlp.inputs(),
            mlp.outputs(),
            problem.inputs.cols(),
            problem.targets.cols()
        )));
    }
    let mut adam = Adam::new(
        AdamConfig {
            lr: config.learning_rate,
            ..AdamConfig::default()
        },
        &mlp.params(),
    );
    let mut grads = mlp.zero_grads();
    let (mut xb, mut yb, mut grad) = (Matrix::default(), Matrix::default(), Matrix::default());
    let mut cache = ForwardCache::default();
    let mut order = train.to_vec();
    let epoch_shuffle =
        |epoch: usize| StdRng::seed_from_u64(nn::seed::derive(seed, &[SHUFFLE, epoch as u64]));
    let mut state = FitState {
        best: (f64::INFINITY, 0, mlp.clone()),
        train_mae: Vec::new(),
        validation_mae: Vec::new(),
        samples_trained: 0,
        stopped: false,
    };
    // Only a checkpointed fit needs it (it hashes the whole data).
    let fingerprint = checkpoint
        .map(|_| fingerprint(spec, problem, (train, validation), config, seed))
        .unwrap_or_default();
    if let Some(path) = checkpoint.filter(|p| p.exists()) {
        (mlp, state) = load_checkpoint(path, &fingerprint, &mut adam)?;
        // The epoch orders are cumulative shuffles: replay them.
        for epoch in 0..state.train_mae.len() {
            shuffle(&mut order, &mut epoch_shuffle(epoch));
        }
    }
    let st = &mut state;
    for epoch in st.train_mae.len()..max_epochs {
        if st.stopped {
            break;
        }
        // ---- One epoch of shuffled mini-batches. ----
        shuffle(&mut order, &mut epoch_shuffle(epoch));
        let (mut loss_sum, mut loss_n) = (0.0f64, 0usize);
        for batch in order.chunks(config.batch_size).filter(|b| b.len() >= 2) {
            xb.gather_rows(problem.inputs, batch);
            problem.standardizer.apply(&mut xb);
            yb.gather_rows(problem.targets, batch);
            let pred = mlp.forward(&xb, Mode::Train, &mut cache);
            let loss = nn::mae(pred, &yb, &mut grad);
            mlp.backward(&mut cache, &grad, &mut grads);
            adam.step(&mut mlp.params_mut(), &mut grads.tensors);
            loss_sum += loss as f64 * batch.len() as f64;
            loss_n += batch.len();
        }
        st.samples_trained += loss_n as u64;
        st.train_mae.push(loss_sum / loss_n.max(1) as f64);

        // ---- Validation and early stopping. ----
        let val = mean_mae(&mlp, problem, validation);
        st.validation_mae.push(val);
        if !val.is_finite() {
            return Err(PredictorError::Invalid(format!(
                "training diverged: validation MAE {val} at epoch {epoch} (lower fit.learning_rate)"
            )));
        }
        if val < st.best.0 {
            st.best = (val, epoch, mlp.clone());
        }
        on_epoch(&EpochStats {
            epoch,
            train_mae: st.train_mae[epoch],
            validation_mae: val,
            best_epoch: st.best.1,
        });
        st.stopped = st.best.1 != epoch && epoch - st.best.1 >= config.patience;
        if let Some(path) = checkpoint {
            save_checkpoint(path, &fingerprint, &mlp, &adam, st)?;
        }
    }
    Ok(FitOutcome {
        mlp: state.best.2,
        best_epoch: state.best.1,
        best_validation_mae: state.best.0,
        train_mae: state.train_mae,
        validation_mae: state.validation_mae,
        samples_trained: state.samples_trained,
    })
}
