//! Which build wrote an output: `build.txt` in every training run folder (a line per `tfa train`
//! invocation, so a run resumed by another build lists both) and in every evaluation folder.

use std::path::Path;

use crate::io::write_atomic;

pub use ppo::run::BUILD_FILE;

/// `tfa <version>, commit <hash>` (`unknown` outside a git checkout, `-modified` for a checkout
/// with uncommitted changes; `build.rs`).
pub fn description() -> String {
    format!(
        "tfa {}, commit {}",
        env!("CARGO_PKG_VERSION"),
        env!("TFA_BUILD_COMMIT")
    )
}

/// Appends `<what>: <description>` to `dir/build.txt` (rewritten atomically with the new line).
pub fn record(dir: &Path, what: &str) -> anyhow::Result<()> {
    let path = dir.join(BUILD_FILE);
    let mut text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(anyhow::anyhow!("{}: {e}", path.display())),
    };
    text.push_str(&format!("{what}: {}\n", description()));
    write_atomic(&path, &text)
}

/// Writes `dir/build.txt` as the single line `<what>: <description>`.
pub fn write(dir: &Path, what: &str) -> anyhow::Result<()> {
    write_atomic(
        &dir.join(BUILD_FILE),
        &format!("{what}: {}\n", description()),
    )
}
