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
