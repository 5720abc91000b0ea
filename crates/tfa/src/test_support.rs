//! Fixtures shared by the unit tests of several commands.

use std::path::Path;
use std::sync::Arc;

use gait_env::{EnvConfig, EnvSpec};

/// The thesis environment with absolute paths (tests run in the crate's folder).
pub(crate) fn thesis_spec() -> Arc<EnvSpec> {
    thesis_spec_imitating(&EnvConfig::thesis().imitation)
}

/// The thesis environment on another imitation file (`imitation` relative to the repository root).
pub(crate) fn thesis_spec_imitating(imitation: &Path) -> Arc<EnvSpec> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut config = EnvConfig::thesis();
    config.model = root.join(&config.model);
    config.imitation = root.join(imitation);
    EnvSpec::load(config, None).unwrap()
}
