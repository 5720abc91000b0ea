//! Stage 6 (tfa backend) — reads body poses, Jacobians and velocities, `tau`, the sphere forces and
//! the limit and contact damping; writes the joint-space equations of motion at the current state:
//! mass matrix M (composite rigid bodies), bias c(q, q̇) (recursive Newton–Euler), generalized force f = τ + Σ J_Pᵀ F_P − c and damping matrix
//! D = diag(limit damping) + Σ J_Pᵀ D_P J_P (free coordinates; see [`crate::dynamics`]).

use super::data::SimData;
use super::plan::SimPlan;
use nalgebra::Vector3;

/// Assembles M, c, f and D at the current state.
pub(super) fn compute(plan: &SimPlan, data: &mut SimData) {
    let dynamics = &plan.dynamics;
    let n = dynamics.n_free();
    let js = &mut data.joint_space;
    js.mass.fill(0.0);
    dynamics.add_mass_matrix_and_bias_forces(
        &plan.kinematics,
        &data.q,
        &data.qdot,
        &data.kinematics,
        &data.body_velocities,
        &mut js.scratch,
        &mut js.mass,
        &mut js.bias,
    );
    for (i, &c) in dynamics.free_coordinates().iter().enumerate() {
        js.force[i] = data.tau[c] - js.bias[c];
    }
    js.damping.fill(0.0);
    js.stiffness.fill(0.0);
    for (limit, &(stiffness, _, damping)) in plan.limits.iter().zip(&data.limit_springs) {
        if let Some(i) = dynamics.free_index(limit.coordinate) {
            js.damping[i * n + i] += damping;
            js.stiffness[i * n + i] += stiffness;
        }
    }
    for (((sphere, (force, point)), &(d_normal, d_tangent)), &k_normal) in plan
        .spheres
        .iter()
        .zip(&data.sphere_forces)
        .zip(&data.sphere_damping)
        .zip(&data.sphere_stiffness)
    {
        if *force == Vector3::zeros() {
            continue;
        }
        let normal = Vector3::from(sphere.half_space.normal);
        let origin = data.kinematics.pose(sphere.body).translation;
        let jacobian = data.kinematics.jacobian(&plan.kinematics, sphere.body);
        let count = jacobian.coordinates.len();
        let columns = &mut js.columns[..count];
        let along = &mut js.columns_along_normal[..count];
        for (i, (column, along)) in columns.iter_mut().zip(along.iter_mut()).enumerate() {
            *column = jacobian.linear[i] + jacobian.angular[i].cross(&(point - origin));
            *along = column.dot(&normal);
        }
        for (i, &ci) in jacobian.coordinates.iter().enumerate() {
            let Some(fi) = dynamics.free_index(ci) else {
                continue;
            };
            js.force[fi] += columns[i].dot(force);
            let along_i = along[i];
            for (j, &cj) in jacobian.coordinates.iter().enumerate() {
                let Some(fj) = dynamics.free_index(cj) else {
                    continue;
                };
                let along_j = along[j];
                js.damping[fi * n + fj] += d_tangent * columns[i].dot(&columns[j])
                    + (d_normal - d_tangent) * along_i * along_j;
                js.stiffness[fi * n + fj] += k_normal * along_i * along_j;
            }
        }
    }
}
