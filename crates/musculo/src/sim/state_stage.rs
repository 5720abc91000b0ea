//! Stage 3 — the muscle and actuator states: advanced over a substep to the configuration just
//! reached (activation and fibre length by backward Euler solved to convergence, actuator activation
//! exactly), set to their defaults with fibres at equilibrium on reset, and restored from snapshots;
//! also the initial coordinates of a reset.

use super::data::SimData;
use super::plan::SimPlan;
use super::{InitialState, SimError, SimSnapshot};
use crate::forces::actuator::actuator_activation_step;
use crate::muscle::equilibrium::integrate_fibre_implicit_keeping_terms;
use crate::muscle::state::{FibreLengthTerms, set_muscle_outputs_from_terms};
use crate::muscle::{activation_step_implicit, initial_fibre_equilibrium, muscle_outputs};

/// Advances muscle activation and fibre length by backward Euler, and actuator activation exactly
/// (control held), over `h` to the configuration in `data` (the end of the substep), and sets every
/// muscle's outputs there (from the fibre solve's last residual where it was evaluated at the new
/// state, which it nearly always is), so the force stage need not evaluate the muscles again.
pub(super) fn advance_muscle_and_actuator_states(plan: &SimPlan, data: &mut SimData, h: f64) {
    for (m, muscle) in plan.muscles.iter().enumerate() {
        let a_next = activation_step_implicit(muscle, data.activations[m], data.excitations[m], h);
        data.activations[m] = a_next;
        let geometry = &data.geometry.muscles[m];
        // Only non-finite inputs fail; the state is then already non-finite and is reported.
        let fibre_length = data.fibre_lengths[m];
        // Newton starts from the last state's fibre velocity carried over the step.
        let guess = fibre_length + h * data.muscles[m].fibre_velocity;
        let mut last = FibreLengthTerms::default();
        let l_next = integrate_fibre_implicit_keeping_terms(
            muscle,
            a_next,
            fibre_length,
            geometry.length,
            geometry.lengthening_speed,
            h,
            guess,
            &mut last,
        )
        .unwrap_or(f64::NAN);
        data.fibre_lengths[m] = l_next;
        // (Bitwise input equality: the terms are exactly those `muscle_outputs` would compute.)
        if last.inputs == [a_next, l_next, geometry.length] {
            set_muscle_outputs_from_terms(
                muscle,
                &last,
                geometry.lengthening_speed,
                &mut data.muscles[m],
            );
        } else {
            data.muscles[m] = muscle_outputs(
                muscle,
                a_next,
                l_next,
                geometry.length,
                geometry.lengthening_speed,
            );
        }
    }
    for (a, actuator) in plan.model.actuators.iter().enumerate() {
        if let Some(activation) = &actuator.params.activation {
            let state = &mut data.actuators[a];
            state.activation =
                actuator_activation_step(activation, state.activation, state.control, h);
        }
    }
}

/// Muscle and actuator activations at their model defaults, fibre lengths at equilibrium with the
/// path geometry in `data` (OpenSim's `initSystem` + `equilibrateMuscles`).
pub(super) fn set_default_activations(plan: &SimPlan, data: &mut SimData) -> Result<(), SimError> {
    let model = &plan.model;
    for (m, muscle) in plan.muscles.iter().enumerate() {
        let a = muscle.clamp_activation(muscle.params.default_activation);
        data.activations[m] = a;
        data.excitations[m] = model.muscles[m].min_control;
        let geometry = &data.geometry.muscles[m];
        // OpenSim's velocity-aware equilibrium (what `equilibrateMuscles` does). Where OpenSim would
        // throw `MuscleCannotEquilibrate` — fast lengthening at long MTU lengths, e.g. perturbed random
        // start states — tfa falls back to the static equilibrium (MTU speed 0) instead of failing the
        // reset; only if that fails too is the reset an error.
        let equilibrium =
            initial_fibre_equilibrium(muscle, a, geometry.length, geometry.lengthening_speed)
                .or_else(|_| initial_fibre_equilibrium(muscle, a, geometry.length, 0.0))
                .map_err(|e| SimError::Equilibrium {
                    muscle: model.muscles[m].name.clone(),
                    reason: e.to_string(),
                })?;
        data.fibre_lengths[m] = equilibrium.fibre_length;
    }
    for (a, actuator) in model.actuators.iter().enumerate() {
        let state = &mut data.actuators[a];
        let default = actuator
            .params
            .activation
            .map_or(0.0, |act| act.default_activation);
        state.control = default;
        state.activation = default;
    }
    Ok(())
}

/// The muscle and actuator states of `snapshot`.
pub(super) fn restore_states(data: &mut SimData, snapshot: &SimSnapshot) {
    data.excitations.copy_from_slice(&snapshot.excitations);
    data.activations.copy_from_slice(&snapshot.activations);
    data.fibre_lengths.copy_from_slice(&snapshot.fibre_lengths);
    for ((state, &u), &a) in data
        .actuators
        .iter_mut()
        .zip(&snapshot.actuator_controls)
        .zip(&snapshot.actuator_activations)
    {
        state.control = u;
        state.activation = a;
    }
}

/// Time 0 and the coordinates and speeds of `init`, locked coordinates at their values with zero speed.
pub(super) fn set_initial_coordinates(plan: &SimPlan, data: &mut SimData, init: &InitialState) {
    data.time = 0.0;
    data.q.copy_from_slice(&init.coordinates);
    data.qdot.copy_from_slice(&init.speeds);
    for (c, coordinate) in plan.model.coordinates.iter().enumerate() {
        if coordinate.locked {
            data.q[c] = coordinate.default_value;
            data.qdot[c] = 0.0;
        }
    }
}
