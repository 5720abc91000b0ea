//! `tfa predict-muscles collect|cv|train`: the muscle-state predictor of the `augmented` observation
//! (thesis §3.5). Thin: flags and config resolution here, everything else in `muscle-predictor`.
//!
//! - `collect --steps N --out FILE [--resume]`: random controls through the VecEnv into a chunked,
//!   resumable dataset (progress bar; `FILE.config.toml` gets the resolved config).
//! - `cv --data FILE [--folds K] [--quick] [--rows N] [--max-epochs E] [--out DIR]`: k-fold CV over
//!   the Table 3.4 grid (on all training rows or a seeded subset of N), resumable;
//!   `DIR/cv_table.{md,csv}` ranked like Table 4.3.
//! - `train --data FILE [--arch best|SPEC] [--cv-dir DIR] [--out DIR]`: final fit, `DIR/predictor.bin`
//!   (the file `--obs augmented` loads), `DIR/test_mae.{md,csv}` (Table 4.4), `DIR/loss_curve.png`
//!   (Fig. 4.3), `DIR/curves.csv`; `DIR/fit_checkpoint.bin` after every epoch, so a rerun resumes.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use muscle_predictor::collect::{CollectMeta, collect, collection_env_config};
use muscle_predictor::cv::{check_data, cross_validate, ranked_tables, read_results, result_path};
use muscle_predictor::train::{
    mean_baseline_mae, overall, per_muscle, served_column_mae, test_tables, train_final,
};
use muscle_predictor::{Arch, Dataset, Predictor, PredictorConfig};

/// Flags of `tfa predict-muscles`.
#[derive(clap::Args)]
pub struct PredictMusclesArgs {
    #[command(subcommand)]
    command: PredictCommand,
}

#[derive(clap::Subcommand)]
enum PredictCommand {
    /// Collect (reduced observation, normalised muscle values) pairs under random controls.
    Collect(CollectArgs),
    /// k-fold cross-validation over the architecture grid (thesis Table 3.4).
    Cv(CvArgs),
    /// Train the chosen architecture, report test MAEs and save the predictor file.
    Train(TrainArgs),
    /// Test MAEs of a saved predictor on another dataset (e.g. a fresh `collect` with a new seed:
    /// episodes the predictor never saw).
    Test(TestArgs),
}

/// Flags of `test`.
#[derive(clap::Args)]
struct TestArgs {
    /// Predictor file (`train`'s predictor.bin).
    #[arg(long, default_value = "models/predictor/tfa_amputee_3x512_tanh.bin")]
    predictor: PathBuf,
    /// Dataset file from `collect`; every row is a test row.
    #[arg(long)]
    data: PathBuf,
    /// Output folder (test_mae.md/.csv, config.toml).
    #[arg(long, default_value = "runs/predictor-test")]
    out: PathBuf,
}

/// Flags shared by the subcommands.
#[derive(clap::Args)]
struct Common {
    /// Predictor config (TOML, every field given).
    #[arg(long, default_value = "configs/predictor.toml")]
    config: PathBuf,
    /// Override the config's base seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_parser = crate::io::count::<1, 1024>)]
    threads: Option<usize>,
}

/// Flags of `collect`.
#[derive(clap::Args)]
struct CollectArgs {
    /// Rows to collect (one per environment step), 1 to 100 000 000.
    #[arg(long, default_value_t = 2_000_000, value_parser = clap::value_parser!(u64).range(1..=100_000_000))]
    steps: u64,
    /// Output dataset file.
    #[arg(long)]
    out: PathBuf,
    /// Continue an interrupted collection in --out (same settings required).
    #[arg(long)]
    resume: bool,
    /// Override collect.num_envs (1 to 4096).
    #[arg(long, value_parser = crate::io::count::<1, 4096>)]
    num_envs: Option<usize>,
    #[command(flatten)]
    common: Common,
}

/// Flags of `cv`.
#[derive(clap::Args)]
struct CvArgs {
    /// Dataset file from `collect`.
    #[arg(long)]
    data: PathBuf,
    /// Override cv.folds.
    #[arg(long)]
    folds: Option<usize>,
    /// Reduced grid and epoch cap (cv.quick) for smoke tests.
    #[arg(long)]
    quick: bool,
    /// Cross-validate only this many training rows (a seeded random subset of the training part; the
    /// test rows stay unseen). Default: all.
    #[arg(long)]
    rows: Option<usize>,
    /// Override the epoch cap (fit.max_epochs, or cv.quick.max_epochs with --quick).
    #[arg(long)]
    max_epochs: Option<usize>,
    /// Output folder (results/, cv_table.md, cv_table.csv, config.toml); rerun to resume.
    #[arg(long, default_value = "runs/predictor-cv")]
    out: PathBuf,
    #[command(flatten)]
    common: Common,
}

/// Flags of `train`.
#[derive(clap::Args)]
struct TrainArgs {
    /// Dataset file from `collect`.
    #[arg(long)]
    data: PathBuf,
    /// `best` (top of the CV table in --cv-dir) or a spec like `2x256-relu-bn-dropout`.
    #[arg(long, default_value = "best")]
    arch: String,
    /// CV output folder read by `--arch best`.
    #[arg(long, default_value = "runs/predictor-cv")]
    cv_dir: PathBuf,
    /// Override fit.max_epochs.
    #[arg(long)]
    max_epochs: Option<usize>,
    /// Output folder (predictor.bin, test_mae.md/.csv, loss_curve.png, curves.csv, config.toml,
    /// fit_checkpoint.bin); rerun to resume an interrupted fit.
    #[arg(long, default_value = "runs/predictor")]
    out: PathBuf,
    #[command(flatten)]
    common: Common,
}

/// Runs `tfa predict-muscles`.
pub fn run(args: PredictMusclesArgs) -> anyhow::Result<()> {
    match args.command {
        PredictCommand::Collect(a) => run_collect(a),
        PredictCommand::Cv(a) => run_cv(a),
        PredictCommand::Train(a) => run_train(a),
        PredictCommand::Test(a) => run_test(a),
    }
}

/// Loads the config and applies the shared overrides; sets up the thread pool.
fn resolve(common: &Common) -> anyhow::Result<PredictorConfig> {
    let mut config = PredictorConfig::from_file(&common.config)?;
    if let Some(seed) = common.seed {
        config.seed = seed;
    }
    if let Some(n) = common.threads {
        anyhow::ensure!(n > 0, "--threads 0: expected at least one thread");
        muscle_predictor::cv::init_threads(n)?;
    }
    Ok(config)
}

/// The `# data_fingerprint = …` line the cv and train folders' `config.toml` start with.
const FINGERPRINT_LINE: &str = "# data_fingerprint = ";

/// Refuses an `out` folder whose `config.toml` records another dataset's fingerprint, before
/// anything in it is replaced (its results would otherwise be reused or mixed with new ones).
fn refuse_other_data(out: &Path, data: &Path, fingerprint: &str) -> anyhow::Result<()> {
    let config = out.join("config.toml");
    let Ok(text) = std::fs::read_to_string(&config) else {
        return Ok(());
    };
    match text.lines().find_map(|l| l.strip_prefix(FINGERPRINT_LINE)) {
        Some(recorded) if recorded.trim() != fingerprint => anyhow::bail!(
            "{}: the results in {} were made from a dataset of fingerprint {}, but --data {} has {fingerprint}; \
             use another --out",
            config.display(),
            out.display(),
            recorded.trim(),
            data.display()
        ),
        _ => Ok(()),
    }
}

/// Writes `text` to `path` atomically.
fn write(path: &Path, text: &str) -> anyhow::Result<()> {
    muscle_predictor::write_atomic(path, text.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

fn run_collect(args: CollectArgs) -> anyhow::Result<()> {
    let mut config = resolve(&args.common)?;
    if let Some(n) = args.num_envs {
        config.collect.num_envs = n;
    }
    config.validate(&args.common.config)?;
    let env_config = collection_env_config(&config)?;
    crate::io::refuse_run_file(&args.out, "--out")?;
    let mut config_path = args.out.as_os_str().to_owned();
    config_path.push(".config.toml");
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let bar = indicatif::ProgressBar::new(args.steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} rows  {per_sec}  eta {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    let summary = collect(
        &config,
        env_config.clone(),
        &args.out,
        args.steps,
        args.resume,
        args.common.threads,
        |rows| bar.set_position(rows),
    )
    .with_context(|| format!("collecting into {}", args.out.display()))?;
    bar.finish_and_clear();
    write(
        Path::new(&config_path),
        &format!(
            "{}\n# environment used for collection\n[env]\n{}",
            config.to_toml(),
            env_config.to_toml()
        ),
    )?;
    let new_rows = summary.rows - summary.rows_before;
    if let Some(first) = &summary.first_failure {
        eprintln!(
            "collect: warning: {} chunks ended early on a simulator failure (rows before it kept); first: {first}",
            summary.sim_failures
        );
    }
    println!(
        "collect: {} rows in {} ({} new, {} skipped as non-finite, {} episodes) in {:.1} s ({:.0} rows/s)",
        summary.rows,
        args.out.display(),
        new_rows,
        summary.skipped,
        summary.episodes,
        started.elapsed().as_secs_f64(),
        new_rows as f64 / started.elapsed().as_secs_f64().max(1e-9)
    );
    Ok(())
}

fn run_cv(args: CvArgs) -> anyhow::Result<()> {
    let mut config = resolve(&args.common)?;
    if let Some(k) = args.folds {
        config.cv.folds = k;
    }
    config.validate(&args.common.config)?;
    let data = Dataset::load(&args.data)?;
    let fingerprint = data.fingerprint();
    refuse_other_data(&args.out, &args.data, &fingerprint)?;
    let (archs, mut max_epochs) = if args.quick {
        (
            config.cv.quick.grid.architectures(),
            config.cv.quick.max_epochs,
        )
    } else {
        (config.cv.grid.architectures(), config.fit.max_epochs)
    };
    if let Some(e) = args.max_epochs {
        anyhow::ensure!(e > 0, "--max-epochs 0: expected at least one epoch");
        max_epochs = e;
    }
    anyhow::ensure!(
        args.rows.is_none_or(|r| r > 0),
        "--rows 0: expected a positive number of training rows"
    );
    crate::io::refuse_run_folder(&args.out, "--out")?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    write(
        &args.out.join("config.toml"),
        &format!(
            "# data = {}\n{FINGERPRINT_LINE}{fingerprint}\n# quick = {}\n# max_epochs = {max_epochs}\n# rows = {}\n{}",
            args.data.display(),
            args.quick,
            args.rows
                .map_or_else(|| "all".to_string(), |r| r.to_string()),
            config.to_toml()
        ),
    )?;
    let total = archs.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let started = Instant::now();
    println!(
        "cv: {} rows ({} training rows cross-validated), {} architectures × {} folds, ≤ {max_epochs} epochs, {} threads",
        data.len(),
        args.rows
            .map_or_else(|| "all".to_string(), |r| format!("≤ {r}")),
        total,
        config.cv.folds,
        muscle_predictor::cv::threads()
    );
    let results = cross_validate(
        &data,
        &config,
        &archs,
        max_epochs,
        args.rows,
        &args.out,
        |r, resumed| {
            let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            println!(
                "[{k}/{total}] {:<24} MAE {:.4} ± {:.4}{}",
                r.arch,
                r.mean_mae,
                r.sd_mae,
                if resumed { " (stored)" } else { "" }
            );
        },
    )
    .with_context(|| format!("cross-validating {}", args.data.display()))?;
    let (md, csv) = ranked_tables(&results)?;
    write(&args.out.join("cv_table.md"), &md)?;
    write(&args.out.join("cv_table.csv"), &csv)?;
    let (samples, seconds) = results.iter().fold((0u64, 0.0f64), |(s, t), r| {
        (s + r.samples_trained, t + r.fit_seconds)
    });
    println!("{md}");
    println!(
        "cv: {:.1} s wall; throughput {:.0} training samples/s per core (forward + backward, summed over fits); tables in {}",
        started.elapsed().as_secs_f64(),
        samples as f64 / seconds.max(1e-9),
        args.out.display()
    );
    Ok(())
}

fn run_train(args: TrainArgs) -> anyhow::Result<()> {
    let config = resolve(&args.common)?;
    config.validate(&args.common.config)?;
    let data = Dataset::load(&args.data)?;
    let fingerprint = data.fingerprint();
    refuse_other_data(&args.out, &args.data, &fingerprint)?;
    let arch: Arch = if args.arch == "best" {
        let results = read_results(&args.cv_dir)
            .with_context(|| format!("--arch best reads {}", args.cv_dir.display()))?;
        // The ranking is only meaningful for the data it was made from.
        for r in &results {
            let path = result_path(&args.cv_dir, &r.architecture()?);
            check_data(r, &path, &fingerprint)
                .with_context(|| format!("--arch best reads {}", args.cv_dir.display()))?;
            // Another seed or test share draws another test set, which the CV has partly seen.
            let s = &r.settings;
            if s.seed != config.seed
                || s.test_fraction
                    .is_some_and(|f| f != config.split.test_fraction)
            {
                anyhow::bail!(
                    "{}: cross-validated with seed {} and test share {}, but this run has seed {} and \
                     test share {} (its test rows would have been seen by the CV); use the CV's \
                     seed and split, or rerun cv",
                    path.display(),
                    s.seed,
                    s.test_fraction
                        .map_or("unrecorded".to_string(), |f| f.to_string()),
                    config.seed,
                    config.split.test_fraction
                );
            }
        }
        results[0].architecture()?
    } else {
        args.arch
            .parse()
            .map_err(|e: String| anyhow::anyhow!("--arch: {e}"))?
    };
    let max_epochs = args.max_epochs.unwrap_or(config.fit.max_epochs);
    anyhow::ensure!(
        max_epochs > 0,
        "--max-epochs 0: expected at least one epoch"
    );
    crate::io::refuse_run_folder(&args.out, "--out")?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    write(
        &args.out.join("config.toml"),
        &format!(
            "# data = {}\n{FINGERPRINT_LINE}{fingerprint}\n# arch = {arch}\n# max_epochs = {max_epochs}\n{}",
            args.data.display(),
            config.to_toml()
        ),
    )?;
    println!(
        "train: {arch} on {} rows, ≤ {max_epochs} epochs",
        data.len()
    );
    let started = Instant::now();
    let (mut last, mut epochs_run) = (Instant::now(), 0usize);
    let checkpoint = args.out.join("fit_checkpoint.bin");
    if checkpoint.exists() {
        println!(
            "train: resuming from {} (delete it to start over)",
            checkpoint.display()
        );
    }
    let report = train_final(&data, &config, arch, max_epochs, Some(&checkpoint), &mut |e| {
        println!(
            "epoch {:>3}/{max_epochs}: train MAE {:.5}, validation MAE {:.5} (best epoch {}) in {:.1} s",
            e.epoch + 1,
            e.train_mae,
            e.validation_mae,
            e.best_epoch + 1,
            last.elapsed().as_secs_f64()
        );
        last = Instant::now();
        epochs_run += 1;
    })
        .with_context(|| format!("training on {}", args.data.display()))?;
    let seconds = started.elapsed().as_secs_f64();
    let scales = if data.header.meta.is_empty() {
        None
    } else {
        Some(CollectMeta::parse(&data.header.meta, &args.data)?.velocity_scale_m_per_s)
    };
    let names = &data.header.output_names;
    let model = per_muscle(names, &report.test_mae, scales.as_deref())?;
    let baseline = per_muscle(names, &report.baseline_mae, scales.as_deref())?;
    let (md, csv) = test_tables(&model, &baseline, "baseline (training mean)");
    let served = per_muscle(names, &report.served_test_mae, scales.as_deref())?;
    let (sf, sl, sv, _) = overall(&served);
    write(
        &args.out.join("test_mae.md"),
        &format!(
            "{md}\nServed predictor (bfloat16 weights, what `--obs augmented` uses): test MAE force {sf:.4}, length {sl:.4}, velocity {sv:.4} (normalised).\n"
        ),
    )?;
    write(&args.out.join("test_mae.csv"), &csv)?;
    let o = &report.outcome;
    let mut curves = String::from("epoch,train_mae,validation_mae\n");
    for (i, (t, v)) in o.train_mae.iter().zip(&o.validation_mae).enumerate() {
        curves.push_str(&format!("{},{t:.6},{v:.6}\n", i + 1));
    }
    write(&args.out.join("curves.csv"), &curves)?;
    muscle_predictor::plot::loss_curve(
        &args.out.join("loss_curve.png"),
        &o.train_mae,
        &o.validation_mae,
        o.best_epoch,
        &format!("muscle predictor {arch}: MAE per epoch"),
    )?;
    let predictor_path = args.out.join("predictor.bin");
    report.predictor.save(&predictor_path)?;
    let (f, l, v, vs) = overall(&model);
    println!("{md}");
    println!(
        "train: {} fit / {} validation / {} test rows; best epoch {} of {} ({:.1} s, {:.0} samples/s)",
        report.rows.0,
        report.rows.1,
        report.rows.2,
        o.best_epoch + 1,
        o.validation_mae.len(),
        seconds,
        // Samples of the epochs run now (a resumed fit's earlier epochs took no time here).
        o.samples_trained as f64 * epochs_run as f64
            / o.train_mae.len().max(1) as f64
            / seconds.max(1e-9)
    );
    println!(
        "test MAE: force {f:.4} (thesis 0.082), length {l:.4} (thesis 0.018), velocity {v:.4} normalised{} (thesis 0.228 m/s)",
        vs.map_or(String::new(), |vs| format!(" = {vs:.4} m/s"))
    );
    println!(
        "served predictor (bfloat16 weights, as --obs augmented uses it): test MAE force {sf:.4}, length {sl:.4}, velocity {sv:.4} normalised"
    );
    println!("predictor: {}", predictor_path.display());
    Ok(())
}

/// `predict-muscles test`: the served predictor's MAE on every row of `--data`, beside predicting
/// those rows' own mean (a baseline that has seen the test data, so stricter than `train`'s).
fn run_test(args: TestArgs) -> anyhow::Result<()> {
    let predictor = Predictor::load(&args.predictor)?;
    let data = Dataset::load(&args.data)?;
    for (what, theirs, ours) in [
        ("input", predictor.input_names(), &data.header.input_names),
        (
            "output",
            predictor.output_names(),
            &data.header.output_names,
        ),
    ] {
        if let Some(i) = (0..theirs.len().max(ours.len())).find(|&i| theirs.get(i) != ours.get(i)) {
            anyhow::bail!(
                "{}: {what} column {} is {:?}, but {} has {:?} there (expected the predictor's {} {what}s)",
                args.data.display(),
                i + 1,
                ours.get(i).map_or("nothing", String::as_str),
                args.predictor.display(),
                theirs.get(i).map_or("nothing", String::as_str),
                theirs.len()
            );
        }
    }
    anyhow::ensure!(
        !data.is_empty(),
        "{}: no rows (expected a dataset from `collect`)",
        args.data.display()
    );
    crate::io::refuse_run_folder(&args.out, "--out")?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let rows: Vec<usize> = (0..data.len()).collect();
    let scales = if data.header.meta.is_empty() {
        None
    } else {
        Some(CollectMeta::parse(&data.header.meta, &args.data)?.velocity_scale_m_per_s)
    };
    let names = &data.header.output_names;
    let model = per_muscle(
        names,
        &served_column_mae(&predictor, &data, &rows),
        scales.as_deref(),
    )?;
    let baseline = per_muscle(
        names,
        &mean_baseline_mae(&data, &rows, &rows),
        scales.as_deref(),
    )?;
    let (md, csv) = test_tables(&model, &baseline, "baseline (mean of these rows)");
    write(
        &args.out.join("config.toml"),
        &format!(
            "# tfa predict-muscles test\npredictor = {:?}\ndata = {:?}\n{FINGERPRINT_LINE}{}\nrows = {}\n",
            args.predictor.display().to_string(),
            args.data.display().to_string(),
            data.fingerprint(),
            data.len()
        ),
    )?;
    write(
        &args.out.join("test_mae.md"),
        &format!(
            "Served predictor {} (bfloat16 weights, what `--obs augmented` uses) on all {} rows of {}.\n\n{md}",
            args.predictor.display(),
            data.len(),
            args.data.display()
        ),
    )?;
    write(&args.out.join("test_mae.csv"), &csv)?;
    let (f, l, v, vs) = overall(&model);
    println!("{md}");
    println!(
        "test MAE on {} rows: force {f:.4}, length {l:.4}, velocity {v:.4} normalised{}",
        data.len(),
        vs.map_or(String::new(), |vs| format!(" = {vs:.4} m/s"))
    );
    println!("tables: {}", args.out.join("test_mae.md").display());
    Ok(())
}
