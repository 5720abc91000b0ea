//! File helpers shared by the subcommands: model loading and atomic writes.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use musculo::Model;

/// `Model::load(stem)` for a stem (`<stem>.urdf` + `<stem>.toml`), `Model::from_osim_file` for an
/// `.osim` path.
pub fn load_model(path: &Path) -> anyhow::Result<Model> {
    let is_osim = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("osim"));
    let model = if is_osim {
        Model::from_osim_file(path)
    } else {
        Model::load(path)
    };
    model.with_context(|| format!("loading model {}", path.display()))
}

/// Writes `<path>.tmp`, then renames it to `path` (a crash never leaves a half-written file).
pub fn write_atomic(path: &Path, text: &str) -> anyhow::Result<()> {
    let tmp = PathBuf::from(format!("{}.tmp", path.display()));
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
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

/// A TOML parse error as one line: `<file>:<line>: <table.key>: <message>`, the key taken from the
/// offending line and the table header above it (toml's own message names neither, e.g.
/// "invalid type: string \"wide\", expected usize").
pub fn toml_error(path: &Path, text: &str, error: &toml::de::Error) -> anyhow::Error {
    let message = error.message().trim().replace('\n', " ");
    let Some(span) = error.span() else {
        return anyhow::anyhow!("{}: {message}", path.display());
    };
    let start = span.start.min(text.len());
    let line_no = text[..start].matches('\n').count() + 1;
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next().unwrap_or("");
    let key = line
        .split_once('=')
        .map(|(k, _)| k.trim().trim_matches('"'))
        .filter(|k| !k.is_empty() && !k.starts_with('['));
    let table = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim());
    // An error about a whole table (e.g. a tagged optimiser table) points at its header line.
    let header = Some(line.trim())
        .filter(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim());
    let field = match (header, table, key) {
        (Some(h), _, _) => format!("[{h}]: "),
        (None, Some(t), Some(k)) => format!("{t}.{k}: "),
        (None, None, Some(k)) => format!("{k}: "),
        _ => String::new(),
    };
    anyhow::anyhow!("{}:{line_no}: {field}{message}", path.display())
}
