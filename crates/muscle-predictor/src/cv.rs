//! k-fold cross-validation over a grid of architectures (thesis §3.5.2, Table 3.4 → Table 4.3).
//!
//! 1. Seeded train/test split of the dataset ([`crate::split::train_test_split`]); the test rows are
//!    never touched here.
//! 2. Optionally only the first `max_rows` of the (shuffled) training part are cross-validated: a
//!    seeded random subset, still disjoint from the test rows, for sweeps the full data would make
//!    too long (`tfa predict-muscles cv --rows`).
//! 3. k folds of those rows; per fold the inputs are standardised with that fold's training
//!    statistics.
//! 4. Every (architecture, fold) pair is fitted ([`crate::fit::fit`]) in parallel (rayon); each pair's
//!    seed is derived from the base seed, the architecture spec and the fold, so results do not depend
//!    on the number of threads or the grid order.
//! 5. When all folds of an architecture are done its [`CvResult`] is written to
//!    `<out>/results/<arch>.json` (atomically); a rerun skips architectures whose file exists, so an
//!    interrupted sweep resumes.
//!
//! The spread is the sample standard deviation (n − 1) of the k fold MAEs.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use gait_analysis::stats::mean_sd;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::arch::Arch;
use crate::config::PredictorConfig;
use crate::dataset::Dataset;
use crate::error::PredictorError;
use crate::fit::{Problem, fit, fnv1a};
use crate::split::{Standardizer, k_folds, train_test_split};

/// Seed stream label of the train/test split.
pub const SPLIT: u64 = 10;
/// Seed stream label of the CV fits.
const CV: u64 = 11;

/// The settings a stored result was made with (a resumed sweep must match them).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CvSettings {
    /// [`Dataset::fingerprint`] of the data (empty in results written before it was recorded).
    #[serde(default)]
    pub data_fingerprint: String,
    /// Rows of the dataset.
    pub rows: usize,
    /// Training rows cross-validated (all of the training part, or the `max_rows` subset).
    #[serde(default)]
    pub cv_rows: usize,
    /// Number of folds.
    pub folds: usize,
    /// Epoch cap.
    pub max_epochs: usize,
    /// Base seed.
    pub seed: u64,
    /// Share of the rows held out for test (`None` in results written before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_fraction: Option<f64>,
    /// Fit settings as TOML.
    pub fit: String,
}

/// The cross-validation result of one architecture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CvResult {
    /// The architecture (spec string).
    pub arch: String,
    /// Best validation MAE of each fold.
    pub fold_mae: Vec<f64>,
    /// Best epoch (0-based) of each fold.
    pub fold_best_epoch: Vec<usize>,
    /// Mean of `fold_mae`.
    pub mean_mae: f64,
    /// Sample standard deviation of `fold_mae`.
    pub sd_mae: f64,
    /// Training samples processed over all folds.
    pub samples_trained: u64,
    /// Wall time summed over the folds' single-threaded fits (s), for throughput.
    pub fit_seconds: f64,
    /// The settings it was made with.
    pub settings: CvSettings,
}

impl CvResult {
    /// The parsed architecture.
    pub fn architecture(&self) -> Result<Arch, PredictorError> {
        self.arch.parse().map_err(PredictorError::Invalid)
    }
}

/// Sets the number of worker threads of the (global) pool the sweep runs on; call before any
/// parallel work. Results do not depend on it.
pub fn init_threads(threads: usize) -> Result<(), PredictorError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global()
        .map_err(|e| PredictorError::Invalid(format!("cannot start {threads} threads: {e}")))
}

/// Worker threads of the pool the sweep runs on.
pub fn threads() -> usize {
    rayon::current_num_threads()
}

/// FNV-1a of the spec string: a stable per-architecture seed label.
fn arch_label(arch: &Arch) -> u64 {
    fnv1a(arch.to_string().bytes().map(u64::from))
}

/// The result file of `arch` under `out`.
pub fn result_path(out: &Path, arch: &Arch) -> PathBuf {
    out.join("results").join(format!("{arch}.json"))
}

/// The rows model selection sees: the training part of the seeded train/test split (the same split
/// [`crate::train::train_final`] tests on), cut to its first `max_rows` (a seeded random subset, the
/// part being shuffled).
pub fn cross_validated_rows(
    rows: usize,
    config: &PredictorConfig,
    max_rows: Option<usize>,
) -> Vec<usize> {
    let mut split = train_test_split(
        rows,
        config.split.test_fraction,
        nn::seed::derive(config.seed, &[SPLIT]),
    );
    split.train.truncate(max_rows.unwrap_or(usize::MAX));
    split.train
}

/// Cross-validates `archs` on `data` with at most `max_epochs` per fit, on at most `max_rows` training
/// rows (`None`: all), storing results under `out`; `on_done(result, resumed)` is called as each
/// architecture finishes (or is found finished). Returns the results ranked by mean MAE (best first).
pub fn cross_validate(
    data: &Dataset,
    config: &PredictorConfig,
    archs: &[Arch],
    max_epochs: usize,
    max_rows: Option<usize>,
    out: &Path,
    on_done: impl Fn(&CvResult, bool) + Sync,
) -> Result<Vec<CvResult>, PredictorError> {
    let k = config.cv.folds;
    let cv_rows = &cross_validated_rows(data.len(), config, max_rows);
    if cv_rows.len() < 2 * k {
        return Err(PredictorError::Invalid(format!(
            "{} training rows are too few for {k}-fold cross-validation (collect more with --steps, or raise --rows)",
            cv_rows.len()
        )));
    }
    let folds = k_folds(cv_rows, k);
    let standardizers: Vec<Standardizer> = folds
        .iter()
        .map(|f| Standardizer::fit(&data.inputs, &f.train))
        .collect();
    let settings = CvSettings {
        data_fingerprint: data.fingerprint(),
        rows: data.len(),
        cv_rows: cv_rows.len(),
        folds: k,
        max_epochs,
        seed: config.seed,
        test_fraction: Some(config.split.test_fraction),
        fit: toml::to_string(&config.fit).unwrap_or_default(),
    };
    let dir = out.join("results");
    std::fs::create_dir_all(&dir).map_err(PredictorError::io(&dir))?;

    let mut results = Vec::new();
    let mut pending = Vec::new();
    for arch in archs {
        let path = result_path(out, arch);
        if path.exists() {
            let r = read_result(&path)?;
            check_data(&r, &path, &settings.data_fingerprint)?;
            // A result from before the test share was recorded compares on the rest.
            let stored = CvSettings {
                test_fraction: r.settings.test_fraction.or(settings.test_fraction),
                ..r.settings.clone()
            };
            if stored != settings {
                return Err(PredictorError::file(
                    &path,
                    "was made with other data or settings (rows, CV rows, folds, epochs, seed, fit); use another --out",
                ));
            }
            on_done(&r, true);
            results.push(r);
        } else {
            pending.push(*arch);
        }
    }

    let fresh = Mutex::new(Vec::new());
    pending
        .par_iter()
        .try_for_each(|arch| -> Result<(), PredictorError> {
            let spec = arch.mlp_spec(
                data.inputs.cols(),
                data.outputs.cols(),
                config.fit.dropout_p,
            );
            let fold_results: Vec<(f64, usize, u64, f64)> = folds
                .par_iter()
                .zip(&standardizers)
                .enumerate()
                .map(|(i, (fold, standardizer))| {
                    let started = std::time::Instant::now();
                    let problem = Problem {
                        inputs: &data.inputs,
                        targets: &data.outputs,
                        standardizer,
                    };
                    let seed = nn::seed::derive(config.seed, &[CV, arch_label(arch), i as u64]);
                    let o = fit(
                        &spec,
                        problem,
                        &fold.train,
                        &fold.validation,
                        &config.fit,
                        max_epochs,
                        seed,
                    )?;
                    Ok((
                        o.best_validation_mae,
                        o.best_epoch,
                        o.samples_trained,
                        started.elapsed().as_secs_f64(),
                    ))
                })
                .collect::<Result<_, PredictorError>>()?;
            let fold_mae: Vec<f64> = fold_results.iter().map(|r| r.0).collect();
            let (mean_mae, sd_mae) = mean_sd(&fold_mae);
            let result = CvResult {
                arch: arch.to_string(),
                fold_best_epoch: fold_results.iter().map(|r| r.1).collect(),
                samples_trained: fold_results.iter().map(|r| r.2).sum(),
                fit_seconds: fold_results.iter().map(|r| r.3).sum(),
                fold_mae,
                mean_mae,
                sd_mae,
                settings: settings.clone(),
            };
            let path = result_path(out, arch);
            let json = serde_json::to_string_pretty(&result).unwrap_or_default();
            nn::write_atomic(&path, json.as_bytes())?;
            on_done(&result, false);
            fresh.lock().unwrap_or_else(|p| p.into_inner()).push(result);
            Ok(())
        })?;
    results.extend(fresh.into_inner().unwrap_or_else(|p| p.into_inner()));
    rank(&mut results);
    Ok(results)
}

/// Refuses `result` (read from `path`) unless it was made from the data of `fingerprint`
/// ([`Dataset::fingerprint`]).
pub fn check_data(result: &CvResult, path: &Path, fingerprint: &str) -> Result<(), PredictorError> {
    let made_from = &result.settings.data_fingerprint;
    if made_from == fingerprint {
        return Ok(());
    }
    let made_from = if made_from.is_empty() {
        "data of unrecorded fingerprint".to_string()
    } else {
        format!("data of fingerprint {made_from}")
    };
    Err(PredictorError::file(
        path,
        format!(
            "was made from {made_from}, not from this dataset ({fingerprint}); use another --out, or rerun cv on this dataset"
        ),
    ))
}

/// Sorts by mean MAE (ties: by spec string, for a stable order).
pub fn rank(results: &mut [CvResult]) {
    results.sort_by(|a, b| {
        a.mean_mae
            .total_cmp(&b.mean_mae)
            .then_with(|| a.arch.cmp(&b.arch))
    });
}

/// Reads one stored result.
pub fn read_result(path: &Path) -> Result<CvResult, PredictorError> {
    let text = std::fs::read_to_string(path).map_err(PredictorError::io(path))?;
    let r: CvResult = serde_json::from_str(&text).map_err(|e| {
        PredictorError::file(
            path,
            format!(
                "line {}: {e} (expected a CV result written by `tfa predict-muscles cv`)",
                e.line()
            ),
        )
    })?;
    r.architecture()
        .map_err(|e| PredictorError::file(path, e.to_string()))?;
    Ok(r)
}

/// Every stored result under `out`, ranked (for `train --arch best`).
pub fn read_results(out: &Path) -> Result<Vec<CvResult>, PredictorError> {
    let dir = out.join("results");
    let entries = std::fs::read_dir(&dir).map_err(PredictorError::io(&dir))?;
    let mut results = Vec::new();
    for e in entries {
        let path = e.map_err(PredictorError::io(&dir))?.path();
        if path.extension().is_some_and(|x| x == "json") {
            results.push(read_result(&path)?);
        }
    }
    if results.is_empty() {
        return Err(PredictorError::file(
            &dir,
            "no CV results (run `tfa predict-muscles cv` first)",
        ));
    }
    rank(&mut results);
    Ok(results)
}

/// The ranked table (like thesis Table 4.3) as markdown and CSV.
pub fn ranked_tables(results: &[CvResult]) -> Result<(String, String), PredictorError> {
    let mut md = String::from(
        "| rank | hidden layers | units | batch norm | dropout | activation | CV MAE (mean ± sd) |\n|---:|---:|---:|:---:|:---:|:---:|---:|\n",
    );
    let mut csv =
        String::from("rank,hidden_layers,units,batch_norm,dropout,activation,mean_mae,sd_mae\n");
    let yes = |b: bool| if b { "with" } else { "without" };
    for (i, r) in results.iter().enumerate() {
        let a = r.architecture()?;
        let act = match a.activation {
            crate::arch::HiddenActivation::Relu => "relu",
            crate::arch::HiddenActivation::Tanh => "tanh",
        };
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.4} ± {:.4} |\n",
            i + 1,
            a.hidden_layers,
            a.units,
            yes(a.batch_norm),
            yes(a.dropout),
            act,
            r.mean_mae,
            r.sd_mae
        ));
        csv.push_str(&format!(
            "{},{},{},{},{},{},{:.6},{:.6}\n",
            i + 1,
            a.hidden_layers,
            a.units,
            a.batch_norm,
            a.dropout,
            act,
            r.mean_mae,
            r.sd_mae
        ));
    }
    Ok((md, csv))
}
