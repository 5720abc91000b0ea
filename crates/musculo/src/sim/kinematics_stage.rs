//! Stage 2 — reads rapier's generalized coordinates and speeds; writes `q`, `q̇` (at the step time,
//! from rapier's mid-substep speeds), the OpenSim body
//! poses, Jacobians and velocities, and every muscle's path geometry (MTU length, lengthening speed,
//! moment arms).

use super::data::SimData;
use super::plan::{RapierPlan, SimPlan};
use crate::multibody::MultibodyWorld;

/// Refreshes the kinematic part of `data` from the rapier state after a substep of `h`: rapier's
/// speeds are the mid-substep speeds `v(t − h/2)`; the speed at `t` is estimated as
/// `v(t − h/2) + (h/2)·a` with `a` the change of the mid-substep speeds over the substep.
pub(super) fn update(
    plan: &SimPlan,
    rapier: &RapierPlan,
    world: &MultibodyWorld,
    data: &mut SimData,
    h: f64,
) {
    // `qdot` holds the previous half-step speeds until they are replaced below.
    data.qdot.copy_from_slice(&data.qdot_half);
    world.read_state(&rapier.layout, &mut data.q, &mut data.qdot_half);
    for ((v, a), v_half) in data
        .qdot
        .iter_mut()
        .zip(data.qddot.iter_mut())
        .zip(&data.qdot_half)
    {
        *a = (v_half - *v) / h;
        *v = v_half + 0.5 * h * *a;
    }
    update_from_coordinates(plan, data);
}

/// Refreshes poses, velocities and path geometry from `data.q` and `data.qdot`.
pub(super) fn update_from_coordinates(plan: &SimPlan, data: &mut SimData) {
    plan.kinematics.update(&data.q, &mut data.kinematics);
    plan.kinematics
        .body_velocities(&data.kinematics, &data.qdot, &mut data.body_velocities);
    plan.paths.compute(
        &plan.kinematics,
        &data.kinematics,
        &data.q,
        &data.qdot,
        &mut data.geometry,
    );
}
