//! Stage 6 (tfa backend) — reads body poses, Jacobians and velocities, `tau`, the sphere forces and
//! the limit and contact damping; writes the joint-space equations of motion at the current state:
//! mass matrix M (composite rigid bodies), bias c(q, q̇) (recursive Newton–Euler), generalized force f = τ + Σ J_Pᵀ F_P − c and damping matrix
//! D = diag(limit damping) + Σ J_Pᵀ D_P J_P (free coordinates; see [`crate::dynamics`]).

use super::data::SimData;
use super::plan::SimPlan;
use nalgebra::Vector3;

/// Assembles M, c, f, D and K at the current state.
pub(super) fn compute(plan: &SimPlan, data: &mut SimData) {
    let dynamics = &plan.dynamics;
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
    add_limits_and_contact(plan, data, |_| true);
}

/// The multirate step's prosthesis sub-piece ([`super::MultiratePlan`]): [`compute`]'s rows of M and
/// entries of f at the fast coordinates, and D and K among them — bit for bit what [`compute`]
/// gives there, from the fast subtrees only. The other entries are stale (the sub-piece reads only
/// these). [`compute`] itself where the model has no composite layout.
pub(super) fn compute_fast(plan: &SimPlan, data: &mut SimData) {
    let fast = &plan.multirate;
    let Some(rows) = &fast.fast_rows else {
        return compute(plan, data);
    };
    let dynamics = &plan.dynamics;
    let n = dynamics.n_free();
    let js = &mut data.joint_space;
    for &i in &fast.fast_free {
        js.mass[i * n..(i + 1) * n].fill(0.0);
        for &j in &fast.fast_free {
            js.damping[i * n + j] = 0.0;
            js.stiffness[i * n + j] = 0.0;
        }
    }
    dynamics.add_rows_of_mass_matrix_and_bias_forces(
        rows,
        &plan.kinematics,
        &data.qdot,
        &data.kinematics,
        &mut js.scratch,
        &mut js.mass,
        &mut js.bias,
    );
    for &i in &fast.fast_free {
        let c = dynamics.free_coordinates()[i];
        js.force[i] = data.tau[c] - js.bias[c];
    }
    add_limits_and_contact(plan, data, |i| fast.is_fast[i]);
}

/// Adds the limit springs and dampers and every touching sphere's force, damping and stiffness to f,
/// D and K in the rows (and, for D and K, columns) of the free coordinates `keep` accepts.
fn add_limits_and_contact(plan: &SimPlan, data: &mut SimData, keep: impl Fn(usize) -> bool) {
    let dynamics = &plan.dynamics;
    let n = dynamics.n_free();
    let js = &mut data.joint_space;
    for (limit, &(stiffness, _, damping)) in plan.limits.iter().zip(&data.limit_springs) {
        if let Some(i) = dynamics.free_index(limit.coordinate)
            && keep(i)
        {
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
        let jacobian = data.kinematics.jacobian(&plan.kinematics, sphere.body);
        if !jacobian
            .coordinates
            .iter()
            .any(|&c| dynamics.free_index(c).is_some_and(&keep))
        {
            continue;
        }
        let normal = Vector3::from(sphere.half_space.normal);
        let origin = data.kinematics.pose(sphere.body).translation;
        let count = jacobian.coordinates.len();
        let columns = &mut js.columns[..count];
        let along = &mut js.columns_along_normal[..count];
        for (i, (column, along)) in columns.iter_mut().zip(along.iter_mut()).enumerate() {
            *column = jacobian.linear[i] + jacobian.angular[i].cross(&(point - origin));
            *along = column.dot(&normal);
        }
        for (i, &ci) in jacobian.coordinates.iter().enumerate() {
            let Some(fi) = dynamics.free_index(ci).filter(|&fi| keep(fi)) else {
                continue;
            };
            js.force[fi] += columns[i].dot(force);
            let along_i = along[i];
            for (j, &cj) in jacobian.coordinates.iter().enumerate() {
                let Some(fj) = dynamics.free_index(cj).filter(|&fj| keep(fj)) else {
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

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use nalgebra::Vector3;

    use crate::Model;
    use crate::sim::{InitialState, Sim, SimConfig, StepScheme};

    /// Along a multirate run that lands on the prosthetic foot, [`super::compute_fast`] gives the
    /// fast rows of M and f and the fast block of D and K bit for bit as [`super::compute`], starting
    /// from garbage in every entry.
    #[test]
    fn fast_rows_equal_the_whole_assembly_bit_for_bit() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../models/osim/OS4_gait14dof15musc_2act_LTFP_VR_DynAct.osim");
        let model = Arc::new(Model::from_osim_file(&path).expect("thesis model"));
        let config = SimConfig {
            step: StepScheme::Multirate,
            ..SimConfig::default()
        };
        let mut sim = Sim::new(model.clone(), config).expect("sim");
        sim.reset(&InitialState::default_for(&model))
            .expect("reset");
        let plan = sim.plan().clone();
        let fast = &plan.multirate;
        assert!(fast.fast_rows.is_some(), "the prosthesis has fast rows");
        let n = plan.dynamics.n_free();
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut controls = vec![0.0; plan.n_controls()];
        let mut loaded_fast_foot = 0;
        for _ in 0..60 {
            for u in controls.iter_mut() {
                seed = seed
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                *u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            }
            sim.step(&controls).expect("step");
            let mut whole = sim.data().clone();
            super::compute(&plan, &mut whole);
            let mut partial = sim.data().clone();
            let js = &mut partial.joint_space;
            for v in [&mut js.mass, &mut js.damping, &mut js.stiffness] {
                v.fill(f64::NAN);
            }
            js.force.fill(f64::NAN);
            js.bias.fill(f64::NAN);
            super::compute_fast(&plan, &mut partial);
            let (a, b) = (&whole.joint_space, &partial.joint_space);
            for &i in &fast.fast_free {
                for j in 0..n {
                    assert_eq!(a.mass[i * n + j].to_bits(), b.mass[i * n + j].to_bits());
                }
                for &j in &fast.fast_free {
                    let k = i * n + j;
                    assert_eq!(a.damping[k].to_bits(), b.damping[k].to_bits());
                    assert_eq!(a.stiffness[k].to_bits(), b.stiffness[k].to_bits());
                }
                assert_eq!(a.force[i].to_bits(), b.force[i].to_bits());
            }
            let moves_fast = |body| {
                plan.kinematics
                    .body_coordinates(body)
                    .iter()
                    .any(|&c| plan.dynamics.free_index(c).is_some_and(|i| fast.is_fast[i]))
            };
            if plan
                .spheres
                .iter()
                .zip(&whole.sphere_forces)
                .any(|(sphere, (force, _))| *force != Vector3::zeros() && moves_fast(sphere.body))
            {
                loaded_fast_foot += 1;
            }
        }
        assert!(
            loaded_fast_foot > 0,
            "the prosthetic foot never touched the ground"
        );
    }
}
