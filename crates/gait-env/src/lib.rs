//! gait-env — the thesis environment on the `musculo` simulator: the Table A.1 observation
//! (`complete` 91 / `reduced` 46 / `augmented` 46 + 45 predicted), the imitation reward (thesis
//! Eq. 3.4–3.8), episodes that reset to the imitation data and end by termination (fall, non-finite
//! state) or truncation (time limit), a parallel [`VecEnv`], and recording to MCAP (Foxglove) and
//! OpenSim `.mot`. The walking levers (reference-state initialisation, early termination on the
//! pose, a gait-phase input, foot-slip, foot-placement and contact-schedule terms; [`config`]) are
//! options, off in the thesis configuration.
//!
//! gait-env knows nothing of PPO: observations are flat `f32` buffers, actions `&[f32]` (the 17
//! simulator controls), and [`Policy`] / [`MusclePredictor`] are the interfaces other crates implement.
//!
//! ```no_run
//! use gait_env::{EnvConfig, EnvSpec, GaitEnv, Policy, ZeroPolicy};
//! let spec = EnvSpec::load(EnvConfig::thesis(), None)?;
//! let mut env = GaitEnv::new(spec.clone(), 7);
//! let mut obs = env.reset()?.to_vec();
//! let mut action = vec![0.0; spec.action_len()];
//! loop {
//!     ZeroPolicy.act(&obs, &mut action);
//!     let outcome = env.step(&action)?;
//!     obs.copy_from_slice(env.observation());
//!     if outcome.status.is_done() { break; }
//! }
//! # Ok::<(), gait_env::EnvError>(())
//! ```
#![forbid(unsafe_code)]

pub mod config;
pub mod contact_schedule;
pub mod env;
pub mod error;
pub mod feet;
pub mod imitation;
pub mod observation;
pub mod phase;
pub mod policy;
#[cfg(feature = "ppo")]
pub mod ppo_env;
pub mod predictor;
pub mod record;
pub mod reward;
pub mod rollout;
pub mod soak;
pub mod step_watch;
pub mod vec_env;
pub mod warm_start;

pub use config::{EnvConfig, EpisodeConfig, RewardConfig};
pub use env::{
    EnvSnapshot, EnvSpec, EpisodeStatus, EpisodeSummary, GaitEnv, StepInfo, StepOutcome,
    TerminationReason, load_model,
};
pub use error::{EnvError, PREDICTOR_HOWTO};
pub use imitation::Imitation;
pub use observation::{
    MuscleUnits, N_COMPLETE, N_MUSCLE_VALUES, N_REDUCED, OBS_MUSCLES, ObsLayout, ObsPlan,
    muscle_names, obs_names,
};
pub use phase::{GaitPhase, N_PHASE, PHASE_NAMES};
pub use policy::{Policy, RandomPolicy, ZeroPolicy};
pub use predictor::MusclePredictor;
pub use reward::{IMITATION_COORDINATES, RewardInput, RewardTerms, reward_terms};
pub use vec_env::{VecEnv, VecStep, env_seed};
