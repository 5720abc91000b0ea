//! Stage 5 — reads body poses, Jacobians and velocities; writes each contact sphere's Hunt–Crossley
//! force (on the sphere's body, with its point of application), each foot's total ground reaction
//! force, each sphere's damping coefficients (the tfa integrator makes them implicit) and, with the
//! rapier backend, the diagonal contact damping handed to rapier.
//!
//! # Implicit contact damping (why 2-ms substeps do not chatter)
//!
//! Hunt–Crossley friction below the transition velocity is a stiff viscous law, |f_t| ≈ μ f / v_trans
//! · v_slip (≈ 8·f N·s/m here, 5·10³ N·s/m at body weight), and its normal dissipation is 1.5·c·f_H;
//! on the light feet both are explicit-unstable above ≈ 1 ms (measured: at 2-ms substeps the right
//! foot's vertical GRF alternated between 0 and 2900 N). Each contact's force is written as the
//! velocity-proportional law `F = −D v_P` it equals at this state (D = d_n nnᵀ + d_t (I − nnᵀ), with
//! d_n = 1.5 c f_H and the secant friction slope d_t = |f_t|/v_slip), and the diagonal of its
//! generalized form `Jᵀ D J` is given to rapier as implicit per-DOF damping while the same amount is
//! added back explicitly (`d_j·q̇_j`). At the current speeds the applied force is exactly
//! Hunt–Crossley's; the implicit part only removes the substep-scale oscillation.

use super::ContactModel;
use super::data::{FootForce, SimData};
use super::plan::{BackendPlan, RapierPlan, SimPlan};
use nalgebra::Vector3;

use crate::forces::contact::{
    ContactForce, HalfSpace, HuntCrossleyContact, SphereState, sphere_half_space_force,
};

/// Evaluates every sphere–ground contact at the current state.
pub(super) fn compute(plan: &SimPlan, data: &mut SimData) {
    for foot in data.feet.iter_mut() {
        *foot = FootForce::default();
    }
    data.contact_damping.fill(0.0);
    let mut touching = false;
    // Feet whose remaining spheres Simbody's early return skips (bit per foot), and whether that skip
    // took force from a sphere the per-sphere law would load (the two models differ then).
    let mut returned: u64 = 0;
    let mut differs = false;
    for (k, sphere) in plan.spheres.iter().enumerate() {
        let pose = data.kinematics.pose(sphere.body);
        let centre = pose.transform_point(&sphere.centre_in_body);
        let body_velocity = &data.body_velocities[sphere.body];
        let velocity = body_velocity.point_velocity(&pose.translation, &centre);
        let state = SphereState {
            centre: centre.into(),
            velocity: velocity.into(),
            angular_velocity: body_velocity.angular.into(),
            radius: sphere.radius,
        };
        let mut contact = sphere_half_space_force(&sphere.contact, &state, &sphere.half_space);
        let foot_bit = 1u64 << sphere.foot;
        if returned & foot_bit != 0 {
            differs |= contact.normal_force > 0.0;
            if plan.config.contact == ContactModel::Simbody {
                contact = ContactForce {
                    force: [0.0; 3],
                    point: state.centre,
                    torque_about_centre: [0.0; 3],
                    normal_force: 0.0,
                    ..contact
                };
            }
        } else if contact.penetration > 0.0 && contact.normal_force <= 0.0 {
            returned |= foot_bit;
        }
        data.sphere_forces[k] = (Vector3::from(contact.force), Vector3::from(contact.point));
        data.sphere_contacts[k] = contact;
        data.sphere_damping[k] = (0.0, 0.0);
        data.sphere_stiffness[k] = 0.0;
        if contact.normal_force > 0.0 {
            // f = f_H(δ)(1 + 1.5 c δ̇) with f_H ∝ δ^{3/2}: ∂f/∂δ = 1.5 f / δ.
            data.sphere_stiffness[k] = 1.5 * contact.normal_force / contact.penetration;
            touching = true;
            let damping =
                contact_damping_coefficients(&contact, &sphere.contact, &sphere.half_space);
            data.sphere_damping[k] = damping;
            if let BackendPlan::Rapier(rapier) = &plan.backend {
                add_contact_damping(
                    plan,
                    rapier,
                    data,
                    sphere.body,
                    &contact,
                    damping,
                    &sphere.half_space,
                );
            }
        }
        let total = &mut data.feet[sphere.foot].force;
        for (t, f) in total.iter_mut().zip(contact.force.iter()) {
            *t += f;
        }
    }
    data.simbody_contact_differs = differs;
    data.simbody_contact_differences += u64::from(differs);
    if touching && matches!(plan.backend, BackendPlan::Rapier(_)) {
        keep_only_the_unstable_part(plan, data);
    }
}

/// Explicit damping d on a DOF of inertia M is stable for h·d/M < 2; only the part of the contact
/// damping above M/h (a margin of 2) is made implicit, so the implicit term — which acts like an added
/// inertia h·d — distorts the dynamics as little as possible (the hips keep all of it explicit, the
/// light prosthetic ankle gets most of it implicit).
fn keep_only_the_unstable_part(plan: &SimPlan, data: &mut SimData) {
    let h = plan.substep();
    for c in 0..data.contact_damping.len() {
        let d = data.contact_damping[c];
        if d > 0.0 {
            let inertia = plan
                .dynamics
                .diagonal_inertia(&plan.kinematics, &data.kinematics, c);
            data.contact_damping[c] = (d - inertia / h).max(0.0);
        }
    }
}

/// The coefficients (d_n, d_t) of the velocity-proportional law `F = −D v_P`,
/// D = d_n nnᵀ + d_t (I − nnᵀ), that one touching sphere's Hunt–Crossley force equals at this state:
/// d_n = 1.5 c f_H (exact: the normal force is linear in the penetration rate), d_t = |f_t| / v_slip
/// (the secant of the friction law; its slope at rest μ_s f / v_trans below 10⁻⁶ v_trans).
fn contact_damping_coefficients(
    contact: &ContactForce,
    material: &HuntCrossleyContact,
    plane: &HalfSpace,
) -> (f64, f64) {
    let n = Vector3::from(plane.normal);
    let elastic =
        contact.normal_force / (1.0 + 1.5 * material.dissipation * contact.penetration_rate);
    let d_normal = 1.5 * material.dissipation * elastic.max(0.0);
    let force = Vector3::from(contact.force);
    let tangential = (force - n * force.dot(&n)).norm();
    let d_tangent = if contact.slip_speed > material.transition_velocity * 1e-6 {
        tangential / contact.slip_speed
    } else {
        contact.normal_force * material.static_friction / material.transition_velocity
    };
    (d_normal, d_tangent)
}

/// Adds the diagonal of `Jᵀ D J` of one touching sphere to `data.contact_damping` (hinge coordinates).
fn add_contact_damping(
    plan: &SimPlan,
    rapier: &RapierPlan,
    data: &mut SimData,
    body: usize,
    contact: &ContactForce,
    (d_normal, d_tangent): (f64, f64),
    plane: &HalfSpace,
) {
    let n = Vector3::from(plane.normal);
    let point = Vector3::from(contact.point);
    let origin = data.kinematics.pose(body).translation;
    let jacobian = data.kinematics.jacobian(&plan.kinematics, body);
    for (i, &c) in jacobian.coordinates.iter().enumerate() {
        if rapier.hinge_of[c].is_none() {
            continue;
        }
        let column = jacobian.linear[i] + jacobian.angular[i].cross(&(point - origin));
        let along = column.dot(&n);
        data.contact_damping[c] +=
            d_normal * along * along + d_tangent * (column.norm_squared() - along * along);
    }
}
