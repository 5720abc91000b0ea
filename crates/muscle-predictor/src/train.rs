//! Final training of the chosen architecture (thesis §3.5.3): fit on the training part (the same
//! seeded 90 % as in cross-validation, of which `fit.validation_fraction` is held out for early
//! stopping and the training/validation curve), then test MAE overall and per muscle on the held-out
//! test part (thesis Table 4.4), next to a predict-the-training-mean baseline.

use std::path::Path;

use crate::arch::Arch;
use crate::config::PredictorConfig;
use crate::cv::SPLIT;
use crate::dataset::Dataset;
use crate::error::PredictorError;
use crate::fit::{AbsErrorSums, EpochStats, FitOutcome, Problem, column_mae, fit_reporting};
use crate::predictor::Predictor;
use crate::split::{Standardizer, train_test_split};

/// Seed stream label of the final fit.
const FINAL: u64 = 12;

/// The result of [`train_final`].
#[derive(Debug)]
pub struct TrainReport {
    /// The trained predictor.
    pub predictor: Predictor,
    /// Curves, best epoch.
    pub outcome: FitOutcome,
    /// Test MAE per output column (the trained f32 network).
    pub test_mae: Vec<f64>,
    /// Test MAE per output column of the served predictor (bfloat16 weights, see
    /// [`crate::infer::FoldedMlp`]): what `--obs augmented` sees.
    pub served_test_mae: Vec<f64>,
    /// Test MAE per output column of predicting the training mean of each column.
    pub baseline_mae: Vec<f64>,
    /// Rows used for fitting, validation and test.
    pub rows: (usize, usize, usize),
}

/// Trains `arch` on the training part of `data` and evaluates it on the test part; `on_epoch` sees
/// every finished epoch. With `checkpoint` the fit saves its state there after every epoch and
/// resumes from it (see [`fit_reporting`]).
pub fn train_final(
    data: &Dataset,
    config: &PredictorConfig,
    arch: Arch,
    max_epochs: usize,
    checkpoint: Option<&Path>,
    on_epoch: &mut dyn FnMut(&EpochStats),
) -> Result<TrainReport, PredictorError> {
    let split = train_test_split(
        data.len(),
        config.split.test_fraction,
        nn::seed::derive(config.seed, &[SPLIT]),
    );
    let n_val = ((config.fit.validation_fraction * split.train.len() as f64).ceil() as usize)
        .min(split.train.len().saturating_sub(2));
    let (fit_rows, val_rows) = split.train.split_at(split.train.len() - n_val);
    if fit_rows.len() < 2 || val_rows.is_empty() || split.test.is_empty() {
        return Err(PredictorError::Invalid(format!(
            "{} rows are too few to train and test a predictor (collect more with --steps)",
            data.len()
        )));
    }
    let standardizer = Standardizer::fit(&data.inputs, fit_rows);
    let problem = Problem {
        inputs: &data.inputs,
        targets: &data.outputs,
        standardizer: &standardizer,
    };
    let spec = arch.mlp_spec(
        data.inputs.cols(),
        data.outputs.cols(),
        config.fit.dropout_p,
    );
    let outcome = fit_reporting(
        &spec,
        problem,
        (fit_rows, val_rows),
        &config.fit,
        max_epochs,
        nn::seed::derive(config.seed, &[FINAL]),
        checkpoint,
        on_epoch,
    )?;
    let test_mae = column_mae(&outcome.mlp, problem, &split.test);
    let baseline_mae = mean_baseline_mae(data, fit_rows, &split.test);
    let predictor = Predictor::new(
        arch,
        outcome.mlp.clone(),
        standardizer.clone(),
        data.header.input_names.clone(),
        data.header.output_names.clone(),
    )?;
    let served_test_mae = served_column_mae(&predictor, data, &split.test);
    Ok(TrainReport {
        predictor,
        outcome,
        test_mae,
        served_test_mae,
        baseline_mae,
        rows: (fit_rows.len(), val_rows.len(), split.test.len()),
    })
}

/// Per-column MAE on `rows` of the served single-row predictor.
pub fn served_column_mae(predictor: &Predictor, data: &Dataset, rows: &[usize]) -> Vec<f64> {
    let mut sums = AbsErrorSums::new(data.outputs.cols());
    let mut out = vec![0.0f32; data.outputs.cols()];
    for &r in rows {
        predictor.predict_one(data.inputs.row(r), &mut out);
        sums.add_row(&out, data.outputs.row(r));
    }
    sums.mae()
}

/// Per-column MAE on `test` of predicting each column's mean over `train`.
pub fn mean_baseline_mae(data: &Dataset, train: &[usize], test: &[usize]) -> Vec<f64> {
    let mean = Standardizer::fit(&data.outputs, train).mean;
    let mut sums = AbsErrorSums::new(mean.len());
    for &r in test {
        sums.add_row(&mean, data.outputs.row(r));
    }
    sums.mae()
}

/// One muscle's test MAEs (normalised units; velocity also in m/s when the scales are known).
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleMae {
    /// Muscle name.
    pub muscle: String,
    /// Fibre force / F₀.
    pub force: f64,
    /// Fibre length / l₀ᴹ.
    pub length: f64,
    /// Fibre velocity / (v_max·l₀ᴹ).
    pub velocity_norm: f64,
    /// Fibre velocity (m/s).
    pub velocity_m_per_s: Option<f64>,
}

/// Groups per-column MAEs into muscles: the outputs must come as (force, length, velocity) triples
/// named `<muscle>_fiber_{force,length,velocity}…`; `velocity_scale` (m/s per normalised unit, one per
/// muscle) converts the velocity MAE to m/s.
pub fn per_muscle(
    output_names: &[String],
    column_mae: &[f64],
    velocity_scale: Option<&[f64]>,
) -> Result<Vec<MuscleMae>, PredictorError> {
    if !output_names.len().is_multiple_of(3) || column_mae.len() != output_names.len() {
        return Err(PredictorError::Invalid(format!(
            "{} outputs are not (force, length, velocity) triples",
            output_names.len()
        )));
    }
    output_names
        .chunks_exact(3)
        .zip(column_mae.chunks_exact(3))
        .enumerate()
        .map(|(i, (names, mae))| {
            let muscle = names[0]
                .split_once("_fiber_force")
                .map(|(m, _)| m.to_owned())
                .ok_or_else(|| {
                    PredictorError::Invalid(format!(
                        "output `{}` is not a `<muscle>_fiber_force…` column",
                        names[0]
                    ))
                })?;
            Ok(MuscleMae {
                muscle,
                force: mae[0],
                length: mae[1],
                velocity_norm: mae[2],
                velocity_m_per_s: velocity_scale.and_then(|s| s.get(i)).map(|s| mae[2] * s),
            })
        })
        .collect()
}

/// Means over muscles of (force, length, velocity_norm, velocity m/s).
pub fn overall(muscles: &[MuscleMae]) -> (f64, f64, f64, Option<f64>) {
    let n = muscles.len().max(1) as f64;
    let sum = |f: fn(&MuscleMae) -> f64| muscles.iter().map(f).sum::<f64>() / n;
    let v = muscles
        .iter()
        .map(|m| m.velocity_m_per_s)
        .sum::<Option<f64>>()
        .map(|s| s / n);
    (
        sum(|m| m.force),
        sum(|m| m.length),
        sum(|m| m.velocity_norm),
        v,
    )
}

/// The test-MAE table (like thesis Table 4.4) as markdown and CSV, with the mean baseline (its row
/// labelled `baseline_label`).
pub fn test_tables(
    model: &[MuscleMae],
    baseline: &[MuscleMae],
    baseline_label: &str,
) -> (String, String) {
    let opt = |v: Option<f64>| v.map_or("–".to_owned(), |v| format!("{v:.4}"));
    let mut md = String::from(
        "| muscle | force / F₀ | length / l₀ | velocity / (v_max·l₀) | velocity (m/s) |\n|---|---:|---:|---:|---:|\n",
    );
    let mut csv = String::from("muscle,force_norm,length_norm,velocity_norm,velocity_m_per_s\n");
    let mut row = |name: &str, f: f64, l: f64, v: f64, vs: Option<f64>| {
        md.push_str(&format!(
            "| {name} | {f:.4} | {l:.4} | {v:.4} | {} |\n",
            opt(vs)
        ));
        csv.push_str(&format!(
            "{name},{f:.6},{l:.6},{v:.6},{}\n",
            vs.map_or(String::new(), |v| format!("{v:.6}"))
        ));
    };
    for m in model {
        row(
            &m.muscle,
            m.force,
            m.length,
            m.velocity_norm,
            m.velocity_m_per_s,
        );
    }
    let (f, l, v, vs) = overall(model);
    row("overall", f, l, v, vs);
    let (f, l, v, vs) = overall(baseline);
    row(baseline_label, f, l, v, vs);
    (md, csv)
}
