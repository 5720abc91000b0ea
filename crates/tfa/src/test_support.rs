//! Fixtures shared by the unit tests of several commands.

use std::path::Path;
use std::sync::Arc;

use gait_env::{EnvConfig, EnvSpec};

/// The thesis environment with absolute paths (tests run in the crate's folder).
pub(crate) fn thesis_spec() -> Arc<EnvSpec> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut config = EnvConfig::thesis();
    config.model = root.join(&config.model);
    config.imitation = root.join(&config.imitation);
    EnvSpec::load(config, None).unwrap()
}
