//! The behaviour-cloning warm start's dataset (`tfa train --init static-opt`, docs/warm_start.md):
//! static optimization of the imitation motion, paired with the observation at every frame.

use std::sync::Arc;

use musculo::static_opt::{StaticOptConfig, static_optimization};

use crate::env::{EnvSnapshot, EnvSpec, GaitEnv};
use crate::error::EnvError;

fn invalid(what: &str, e: impl std::fmt::Display) -> EnvError {
    EnvError::Invalid(format!("{what}: {e}"))
}

/// The (observation, control) pairs of the `tfa train --init static-opt` warm start
/// (docs/warm_start.md): static optimization (default settings) of the environment's imitation
/// motion gives each frame's muscle activations and prosthesis controls; the environment is put
/// in that frame's state (coordinates and speeds from the data, muscles in equilibrium, exactly an
/// episode start at that frame) and its observation is read. Frames the optimizer did not solve are
/// left out.
pub struct WarmStartData {
    /// Raw observations, one row per kept frame.
    pub observations: Vec<f64>,
    /// Controls in the environment's control order, one row per kept frame.
    pub controls: Vec<f64>,
    /// Frames kept (solved) and total.
    pub frames: (usize, usize),
}

/// Builds [`WarmStartData`] for the environment `spec` (the run's: its model, imitation motion
/// and observation layout).
pub fn warm_start_dataset(spec: &Arc<EnvSpec>) -> Result<WarmStartData, EnvError> {
    let model = spec.plan().model.clone();
    let mut motion = spec.imitation().motion().clone();
    motion.hold_locked_coordinates(&model);
    let result = static_optimization(model.clone(), &motion, &StaticOptConfig::default())
        .map_err(|e| invalid("static optimization of the imitation motion", e))?;
    // Environment control order → static-optimization column.
    let columns: Vec<(bool, usize)> = spec
        .control_names()
        .iter()
        .map(|name| {
            if let Some(m) = result.muscles.iter().position(|x| x == name) {
                Ok((true, m))
            } else if let Some(a) = result.actuators.iter().position(|x| x == name) {
                Ok((false, a))
            } else {
                Err(EnvError::Invalid(format!(
                    "control '{name}' is neither a muscle nor an actuator"
                )))
            }
        })
        .collect::<Result<_, EnvError>>()?;
    let mut env = GaitEnv::new(spec.clone(), 0);
    let mut sim = musculo::sim::Sim::from_plan(spec.plan().clone());
    let imitation = spec.imitation();
    let frames = imitation.n_frames().min(result.n_frames());
    let mut data = WarmStartData {
        observations: Vec::new(),
        controls: Vec::new(),
        frames: (0, frames),
    };
    // The last frame starts no step.
    for f in 0..frames.saturating_sub(1) {
        if !result.status[f].is_solved() {
            continue;
        }
        let origin = imitation.origin(f, spec.config().episode.start_at_origin);
        sim.reset(&imitation.initial_state(f, origin))
            .map_err(|e| invalid(&format!("putting the simulator in imitation frame {f}"), e))?;
        env.restore(&EnvSnapshot {
            sim: sim.snapshot(),
            seed: 0,
            episodes: 1,
            start: f,
            origin,
            steps: 0,
            limit: spec.episode_limit(f),
            episode_return: 0.0,
            needs_reset: false,
            step_watch: Default::default(),
        })
        .map_err(|e| invalid(&format!("environment state at imitation frame {f}"), e))?;
        data.observations
            .extend(env.observation().iter().map(|&x| x as f64));
        let (activations, controls) = (result.frame_activations(f), result.frame_controls(f));
        data.controls.extend(
            columns
                .iter()
                .map(|&(muscle, i)| if muscle { activations[i] } else { controls[i] }),
        );
        data.frames.0 += 1;
    }
    Ok(data)
}
