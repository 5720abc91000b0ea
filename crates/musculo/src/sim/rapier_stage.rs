//! Stages 1, 6 and 7 with the rapier backend ([`super::DynamicsBackend::Rapier`]) — reads the held forces
//! (`tau`, limit spring-dampers, sphere forces) and the controls; applies them to rapier, advances
//! rapier one substep, then advances the muscle and actuator states to the new configuration and
//! re-evaluates the force stages there. Also the reset and restore of this backend.

use nalgebra::Vector3;
use rapier3d_f64::prelude::{Pose, Vector};

use super::data::SimData;
use super::plan::{RapierPlan, SimPlan};
use super::state_stage::{
    advance_muscle_and_actuator_states, restore_states, set_default_activations,
    set_initial_coordinates,
};
use super::{InitialState, SimError, SimSnapshot, contact_stage, force_stage, kinematics_stage};
use crate::forces::actuator::{actuator_force, actuator_mean_activation};
use crate::multibody::{CoordinateDof, MultibodyWorld};

fn to_rapier(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// One substep of length h.
pub(super) fn substep(
    plan: &SimPlan,
    rapier: &RapierPlan,
    world: &mut MultibodyWorld,
    data: &mut SimData,
) {
    let h = plan.substep();
    data.add_held_piece_to_step_means(h);
    apply_forces(plan, rapier, world, data);
    world.step();
    kinematics_stage::update(plan, rapier, world, data, h);
    advance_muscle_and_actuator_states(plan, data, h);
    force_stage::compute(plan, data, force_stage::MuscleOutputs::Evaluate);
    contact_stage::compute(plan, data);
}

/// Hands the held forces to rapier.
fn apply_forces(plan: &SimPlan, rapier: &RapierPlan, world: &mut MultibodyWorld, data: &SimData) {
    let layout = &rapier.layout;
    let h = plan.substep();
    world.clear_forces();
    for (c, link) in rapier.hinge_of.iter().enumerate() {
        if let Some(link) = *link
            && data.tau[c] != 0.0
        {
            world.add_hinge_torque(layout, link, data.tau[c]);
        }
    }
    // Actuators: the force held over the substep delivers the exact impulse of the activation's
    // exponential approach to the control (the control is constant over the substep).
    for ((actuator, state), &link) in plan
        .model
        .actuators
        .iter()
        .zip(&data.actuators)
        .zip(&rapier.actuator_links)
    {
        let drive = match &actuator.params.activation {
            Some(activation) => {
                actuator_mean_activation(activation, state.activation, state.control, h)
            }
            None => state.control,
        };
        world.add_hinge_torque(layout, link, actuator_force(&actuator.params, drive));
    }
    // Implicit per-DOF spring-dampers: limit forces, plus the contact damping with its explicit
    // compensation (see `contact_stage`).
    for (c, link) in rapier.hinge_of.iter().enumerate() {
        if let Some(link) = *link {
            let d = data.contact_damping[c];
            if d != 0.0 {
                world.add_hinge_torque(layout, link, d * data.qdot[c]);
            }
            let (stiffness, rest, damping) = match rapier.limit_of[c] {
                Some(k) => data.limit_springs[k],
                None => (0.0, 0.0, 0.0),
            };
            world.set_hinge_spring_damper(layout, link, stiffness, rest, damping + d);
        }
    }
    for (&link, (force, point)) in rapier.sphere_links.iter().zip(&data.sphere_forces) {
        if *force != Vector3::zeros() {
            world.add_force_at_point(link, to_rapier(force), to_rapier(point));
        }
    }
    // Coupled translations (knee_r): move the hinge's parent frame to p(q) of the current coordinate.
    for offset in &layout.coupled_offsets {
        let q = data.q[offset.coordinate];
        let p: Vector = offset.axes.iter().map(|(axis, f)| *axis * f.value(q)).sum();
        let frame = offset.base * Pose::from_translation(p) * Pose::from_rotation(offset.after);
        world.set_hinge_parent_frame(offset.link, frame);
    }
}

/// Sets the state of `init`, default activations, equilibrium fibre lengths, and evaluates forces.
pub(super) fn reset(
    plan: &SimPlan,
    rapier: &RapierPlan,
    world: &mut MultibodyWorld,
    data: &mut SimData,
    init: &InitialState,
) -> Result<(), SimError> {
    set_initial_coordinates(plan, data, init);
    // Coupled offsets must match the initial coordinates before rapier's links are placed.
    apply_forces(plan, rapier, world, data);
    world.set_state(&rapier.layout, &data.q, &data.qdot);
    kinematics_stage::update_from_coordinates(plan, data);

    set_default_activations(plan, data)?;
    force_stage::compute(plan, data, force_stage::MuscleOutputs::Evaluate);
    contact_stage::compute(plan, data);
    start_half_step(plan, rapier, world, data);
    Ok(())
}

/// Starts the leapfrog: rapier's speeds become `v(−h/2) = v₀ − (h/2)·a₀`, with the acceleration
/// `a₀` at the initial state measured by one probe substep from it (then undone).
///
/// rapier's multibody step is symplectic Euler (`v' = v + h·a(q, v)`, `q' = q + h·v'`), which is the
/// second-order leapfrog scheme when its speeds are read as mid-substep speeds. Started from `v₀`
/// itself, every position would lead by `(h/2)·a₀·t` (measured before this fix: the prosthetic knee 3°
/// ahead of OpenSim after 80 ms of actuator-driven swing at 2-ms substeps).
fn start_half_step(
    plan: &SimPlan,
    rapier: &RapierPlan,
    world: &mut MultibodyWorld,
    data: &mut SimData,
) {
    let h = plan.substep();
    apply_forces(plan, rapier, world, data);
    world.step();
    world.read_state(&rapier.layout, &mut data.qddot, &mut data.qdot_half);
    for ((a, v1), v0) in data.qddot.iter_mut().zip(&data.qdot_half).zip(&data.qdot) {
        *a = (v1 - v0) / h;
    }
    for ((v_half, v0), a) in data.qdot_half.iter_mut().zip(&data.qdot).zip(&data.qddot) {
        *v_half = v0 - 0.5 * h * a;
    }
    // Locked coordinates keep zero speed and acceleration.
    for (c, dof) in rapier.layout.coordinates.iter().enumerate() {
        if let CoordinateDof::Locked(_) = dof {
            data.qdot_half[c] = 0.0;
            data.qddot[c] = 0.0;
        }
    }
    apply_forces(plan, rapier, world, data);
    world.set_state(&rapier.layout, &data.q, &data.qdot_half);
}

/// Rebuilds `data` from a snapshot restored into `world` (see [`super::SimSnapshot`]).
pub(super) fn restore(
    plan: &SimPlan,
    rapier: &RapierPlan,
    world: &MultibodyWorld,
    data: &mut SimData,
    snapshot: &SimSnapshot,
) {
    let h = plan.substep();
    data.time = snapshot.time;
    restore_states(data, snapshot);
    world.read_state(&rapier.layout, &mut data.q, &mut data.qdot_half);
    data.qdot_half.copy_from_slice(&snapshot.qdot_half);
    data.qddot.copy_from_slice(&snapshot.qddot);
    // The same expression as `kinematics_stage::update`.
    for ((v, a), v_half) in data.qdot.iter_mut().zip(&data.qddot).zip(&data.qdot_half) {
        *v = v_half + 0.5 * h * *a;
    }
    kinematics_stage::update_from_coordinates(plan, data);
    force_stage::compute(plan, data, force_stage::MuscleOutputs::Evaluate);
    contact_stage::compute(plan, data);
}
