//! Shared helpers of the gait-env integration tests: the thesis model and data from the repository.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::{Arc, OnceLock};

use gait_env::observation::{N_MUSCLE_VALUES, N_REDUCED};
use gait_env::{EnvConfig, EnvSpec, MusclePredictor};
use musculo::Model;
use musculo::motion::Motion;

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The thesis config with repository-absolute paths.
pub fn thesis_config() -> EnvConfig {
    let mut c = EnvConfig::thesis();
    c.model = repo().join(&c.model);
    c.imitation = repo().join(&c.imitation);
    c
}

/// The thesis model (loaded once per test binary).
pub fn model() -> Arc<Model> {
    static MODEL: OnceLock<Arc<Model>> = OnceLock::new();
    MODEL
        .get_or_init(|| {
            Arc::new(gait_env::load_model(&thesis_config().model).expect("thesis model loads"))
        })
        .clone()
}

/// The shipped imitation data.
pub fn motion() -> Motion {
    static MOTION: OnceLock<Motion> = OnceLock::new();
    MOTION
        .get_or_init(|| {
            Motion::read(&thesis_config().imitation, &model()).expect("imitation data reads")
        })
        .clone()
}

/// A spec from the thesis model and data with `edit` applied to the config.
pub fn spec_with(edit: impl FnOnce(&mut EnvConfig)) -> Arc<EnvSpec> {
    let mut config = thesis_config();
    edit(&mut config);
    let file = config.imitation.clone();
    EnvSpec::new(model(), motion(), &file, config, None).expect("spec builds")
}

/// The first `n` frames of the imitation data.
pub fn truncated_motion(n: usize) -> Motion {
    let mut m = motion();
    let c = m.n_coordinates();
    m.time.truncate(n);
    m.values.truncate(n * c);
    if let Some(s) = &mut m.speeds {
        s.truncate(n * c);
    }
    m
}

/// A stand-in predictor: the normalised-muscle slots get 0.5 + index/100 (checks the wiring only);
/// it asserts that it sees exactly the reduced 46 and writes the 45.
pub struct FixedPredictor;

impl MusclePredictor for FixedPredictor {
    fn predict(&self, reduced: &[f32], out: &mut [f32]) {
        assert_eq!((reduced.len(), out.len()), (N_REDUCED, N_MUSCLE_VALUES));
        for (k, o) in out.iter_mut().enumerate() {
            *o = 0.5 + k as f32 / 100.0;
        }
    }
}
