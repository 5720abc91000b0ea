//! A run directory: `metrics.csv` (one row per iteration, rewritten atomically), `checkpoint.bin`
//! after the first iteration, every `checkpoint_every` iterations, when asked to stop and at the
//! end (atomically), and `learning_curve.png` (redrawn with each checkpoint). The caller writes the
//! resolved `config.toml`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::{
    PpoConfig, PpoError, Trainer,
    env::VecEnvironment,
    metrics::{CSV_HEADER, IterationMetrics},
    plot,
};

/// Name of the checkpoint file inside a run directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";
/// Name of the metrics file.
pub const METRICS_FILE: &str = "metrics.csv";
/// Name of the learning-curve image.
pub const CURVE_FILE: &str = "learning_curve.png";
/// Name of the resolved configuration (written by the caller).
pub const CONFIG_FILE: &str = "config.toml";
/// The build that wrote a run folder: a line per training invocation (`tfa train`, `tfa.Learner`).
pub const BUILD_FILE: &str = "build.txt";

/// Options of a run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Directory of the run.
    pub dir: PathBuf,
    /// Continue from `dir/checkpoint.bin` instead of starting fresh.
    pub resume: bool,
    /// Write a checkpoint (and redraw the curve) every this many iterations (0: only at the end).
    pub checkpoint_every: u64,
    /// Title of the learning-curve figure.
    pub title: String,
    /// When set (e.g. by a SIGINT/SIGTERM handler), training stops after the current iteration
    /// with a checkpoint; [`train_in_dir`] then returns before `iterations`.
    pub stop: Option<&'static AtomicBool>,
}

fn run_err(path: &Path, e: impl std::fmt::Display) -> PpoError {
    PpoError::Run(format!("{}: {e}", path.display()))
}

/// Reads `metrics.csv`, keeping rows up to iteration `upto`; errors name file and line.
pub fn read_metrics(path: &Path, upto: u64) -> Result<Vec<IterationMetrics>, PpoError> {
    let text = std::fs::read_to_string(path).map_err(|e| run_err(path, e))?;
    let table = formats::csv::parse(&text).map_err(|e| run_err(path, e))?;
    let Some(table) = table.filter(|t| t.header_line == 1 && t.header == CSV_HEADER) else {
        return Err(run_err(path, "line 1: not a tfa metrics header"));
    };
    let mut rows = Vec::new();
    for row in &table.rows {
        let m = IterationMetrics::from_csv_cells(&row.cells)
            .map_err(|e| run_err(path, format!("line {}: {e}", row.line)))?;
        if m.iteration <= upto {
            rows.push(m);
        }
    }
    if rows.len() as u64 != upto
        || rows
            .iter()
            .enumerate()
            .any(|(i, m)| m.iteration != i as u64 + 1)
    {
        return Err(run_err(
            path,
            format!("expected rows for iterations 1..={upto} (the checkpoint's)"),
        ));
    }
    Ok(rows)
}

/// Writes `metrics.csv` (header and one row per iteration of `history`) atomically.
pub fn write_metrics(path: &Path, history: &[IterationMetrics]) -> Result<(), PpoError> {
    let mut text = CSV_HEADER.join(",");
    text.push('\n');
    for m in history {
        text.push_str(&m.csv_row());
        text.push('\n');
    }
    Ok(nn::write_atomic(path, text.as_bytes())?)
}

/// Starts a run in `dir` from the learner of another run's checkpoint
/// ([`Trainer::from_learner_of`]): writes its iteration-0 checkpoint and an empty `metrics.csv`, so
/// [`train_in_dir`] with `resume` goes on from there. `dir` must not hold a run yet.
pub fn fine_tune_in_dir(
    config: &PpoConfig,
    env: &mut dyn VecEnvironment,
    dir: &Path,
    source: &Path,
) -> Result<crate::checkpoint::AdoptedLearner, PpoError> {
    let checkpoint = dir.join(CHECKPOINT_FILE);
    if checkpoint.exists() {
        return Err(run_err(
            dir,
            "already holds a run (checkpoint.bin); choose another directory",
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| run_err(dir, e))?;
    let (trainer, adopted) = Trainer::from_learner_of(config.clone(), env, source)?;
    trainer.save_checkpoint(env, &checkpoint)?;
    let mut header = CSV_HEADER.join(",");
    header.push('\n');
    nn::write_atomic(&dir.join(METRICS_FILE), header.as_bytes())?;
    Ok(adopted)
}

/// Trains in a run directory (fresh or resumed), calling `progress` after every iteration.
/// Returns the trainer and the full metrics history; `trainer.iteration` is below
/// `config.iterations` when `options.stop` ended it early (with a checkpoint of that iteration).
pub fn train_in_dir(
    config: &PpoConfig,
    env: &mut dyn VecEnvironment,
    options: &RunOptions,
    progress: &mut dyn FnMut(&IterationMetrics),
) -> Result<(Trainer, Vec<IterationMetrics>), PpoError> {
    let dir = &options.dir;
    std::fs::create_dir_all(dir).map_err(|e| run_err(dir, e))?;
    let (ckpt, metrics_path, curve) = (
        dir.join(CHECKPOINT_FILE),
        dir.join(METRICS_FILE),
        dir.join(CURVE_FILE),
    );
    let (mut trainer, mut history) = if options.resume {
        let trainer = Trainer::load_checkpoint(config.clone(), env, &ckpt)?;
        let history = read_metrics(&metrics_path, trainer.iteration)?;
        (trainer, history)
    } else {
        if ckpt.exists() {
            return Err(run_err(
                dir,
                "already holds a run (checkpoint.bin); resume it or choose another directory",
            ));
        }
        (Trainer::new(config.clone(), env)?, Vec::new())
    };
    let every = options.checkpoint_every;
    let total = config.iterations as u64;
    while trainer.iteration < total {
        let m = trainer.iteration(env)?;
        history.push(m.clone());
        write_metrics(&metrics_path, &history)?;
        // A diverged update is not checkpointed: the last checkpoint stays the run's.
        if let Some(what) = trainer.non_finite_part() {
            return Err(run_err(
                dir,
                format!(
                    "iteration {}: the update made the {what} non-finite (training diverged; a \
                     lower learning rate or gradient-norm clip may help); {CHECKPOINT_FILE} \
                     keeps the last checkpointed iteration",
                    m.iteration
                ),
            ));
        }
        let stop = options.stop.is_some_and(|s| s.load(Ordering::SeqCst));
        // The first iteration is checkpointed too, so a run stopped before `checkpoint_every`
        // iterations still resumes.
        if (every > 0 && m.iteration % every == 0)
            || m.iteration == total
            || m.iteration == 1
            || stop
        {
            trainer.save_checkpoint(env, &ckpt)?;
            plot::learning_curve(&curve, &history, &options.title)?;
        }
        progress(&m);
        if stop {
            break;
        }
    }
    Ok((trainer, history))
}
