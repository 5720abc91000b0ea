//! File helpers shared by the subcommands: model loading and atomic writes.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context as _;
use gait_env::{EnvConfig, EnvSpec, MusclePredictor};
use musculo::Model;

/// [`Model::open`] (an `.osim` file or a model stem), the error naming the path.
pub fn load_model(path: &Path) -> anyhow::Result<Model> {
    Model::open(path).with_context(|| format!("loading model {}", path.display()))
}

/// The muscle predictor file an `augmented` environment reads, checked against gait-env's columns.
pub fn load_predictor(path: &Path) -> anyhow::Result<Arc<dyn MusclePredictor>> {
    muscle_predictor::Predictor::load_for_env(path)
        .with_context(|| format!("loading the muscle predictor {}", path.display()))
}

/// Builds the environment spec of `config`, loading the muscle predictor file when given.
pub fn env_spec(config: EnvConfig, predictor: Option<&Path>) -> anyhow::Result<Arc<EnvSpec>> {
    // Without a predictor file, `augmented` fails here with how to make one.
    let predictor = predictor.map(load_predictor).transpose()?;
    Ok(EnvSpec::load(config, predictor)?)
}

/// Writes `text` to `path` with [`atomic_io::write_atomic`] (same-folder temporary file, fsync,
/// rename, folder fsync): a crash or error never leaves a half-written file or a temporary one.
pub fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    Ok(atomic_io::write_atomic(path, text)?)
}

/// The path of the resolved configuration written next to an output file: `<out>.config.toml`.
pub fn config_path_for(out: &Path) -> PathBuf {
    PathBuf::from(format!("{}.config.toml", out.display()))
}

/// Parses `--contact`: `per-sphere` or `simbody`.
pub fn parse_contact(text: &str) -> Result<musculo::sim::ContactModel, String> {
    match text {
        "per-sphere" => Ok(musculo::sim::ContactModel::PerSphere),
        "simbody" => Ok(musculo::sim::ContactModel::Simbody),
        other => Err(format!(
            "unknown contact model `{other}` (expected `per-sphere` or `simbody`)"
        )),
    }
}

/// Parses `--dynamics`: `tfa` or `rapier`.
pub fn parse_dynamics(text: &str) -> Result<musculo::sim::DynamicsBackend, String> {
    match text {
        "tfa" => Ok(musculo::sim::DynamicsBackend::Tfa),
        "rapier" => Ok(musculo::sim::DynamicsBackend::Rapier),
        other => Err(format!(
            "unknown dynamics backend `{other}` (expected `tfa` or `rapier`)"
        )),
    }
}

/// The files a training run folder holds (`ppo::run`, and `config.toml` written by `tfa train`).
const RUN_FILES: [&str; 4] = [
    ppo::run::CONFIG_FILE,
    ppo::run::METRICS_FILE,
    ppo::run::CHECKPOINT_FILE,
    ppo::run::CURVE_FILE,
];

/// The training-run files `dir` holds: `checkpoint.bin`, `metrics.csv`, `learning_curve.png`, and
/// `config.toml` when it is a training configuration (an evaluation folder's `config.toml` is not).
pub fn run_files_in(dir: &Path) -> Vec<&'static str> {
    RUN_FILES
        .into_iter()
        .filter(|name| {
            let path = dir.join(name);
            if *name == ppo::run::CONFIG_FILE {
                path.is_file() && crate::commands::train::TrainConfig::load(&path).is_ok()
            } else {
                path.exists()
            }
        })
        .collect()
}

/// Refuses an output folder (`flag`, e.g. `--out`) that holds a training run: its config,
/// metrics and checkpoint are written only by that run's own `tfa train --resume`.
pub fn refuse_run_folder(dir: &Path, flag: &str) -> anyhow::Result<()> {
    let found = run_files_in(dir);
    if found.is_empty() {
        return Ok(());
    }
    anyhow::bail!(
        "{flag} {}: holds a training run ({}); its files are written only by `tfa train --resume {}`: choose another folder",
        dir.display(),
        found.join(", "),
        dir.display()
    )
}

/// Refuses an output file (`flag`) that would replace one of a training run's own files
/// (`runs/X/config.toml`, `metrics.csv`, ...). Side files (`<out>.config.toml`) never do.
pub fn refuse_run_file(path: &Path, flag: &str) -> anyhow::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if run_files_in(dir).contains(&name) {
        anyhow::bail!(
            "{flag} {}: is a training run's own file; write the output elsewhere",
            path.display()
        );
    }
    Ok(())
}

/// Memory the system can give a new allocation now (`MemAvailable` of `/proc/meminfo`, bytes);
/// `None` where that is not known (non-Linux), and then no check is made.
pub fn available_memory() -> Option<u128> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u128 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// `bytes` in GB (10⁹ B), one decimal; scientific beyond a million GB.
pub fn format_bytes(bytes: u128) -> String {
    let gb = bytes as f64 / 1e9;
    if gb >= 1e6 {
        format!("{gb:.1e} GB")
    } else if gb >= 0.1 {
        format!("{gb:.1} GB")
    } else {
        format!("{:.1} MB", bytes as f64 / 1e6)
    }
}

/// Refuses to start work estimated to need `bytes` when less memory is available (an allocation
/// failure would abort the process mid-way, leaving half-made outputs). `what` says what needs
/// it, `advice` which settings to reduce.
pub fn check_memory(bytes: u128, what: &str, advice: &str) -> anyhow::Result<()> {
    match available_memory() {
        Some(available) if bytes > available => anyhow::bail!(
            "{what} needs about {} of memory, {} is available: {advice}",
            format_bytes(bytes),
            format_bytes(available)
        ),
        _ => Ok(()),
    }
}

/// Parses a count flag that must lie in `MIN..=MAX` (clap `value_parser = count::<1, 10000>`):
/// every count a user gives is bounded, so none can exhaust memory or run for ever unnoticed.
pub fn count<const MIN: usize, const MAX: usize>(text: &str) -> Result<usize, String> {
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| format!("'{text}': expected a whole number in {MIN}..={MAX}"))?;
    if (MIN..=MAX).contains(&n) {
        Ok(n)
    } else {
        Err(format!("{n} not in {MIN}..={MAX}"))
    }
}
