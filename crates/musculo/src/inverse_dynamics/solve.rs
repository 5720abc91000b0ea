//! The per-frame inverse-dynamics evaluation (see the module doc of [`super`] for the method).

use std::sync::Arc;

use nalgebra::Vector3;

use crate::dynamics::{DynamicsScratch, JointSpaceDynamics, TrajectoryDifference};
use crate::forces::contact::{SphereState, sphere_half_space_force};
use crate::forces::limit_force::limit_force;
use crate::kinematics::{Kinematics, KinematicsState, SpatialVelocity};
use crate::model::Model;
use crate::sim::{ContactSphere, SimConfig, SimError, SimPlan};

/// Generalized forces and their parts at one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct IdFrame {
    /// Generalized force every coordinate needs from muscles and actuators (and, for the pelvis
    /// coordinates, from residual actuators): inertial + gravity − contact − limit forces − springs
    /// (N·m or N; model coordinate order; 0 for locked coordinates).
    pub tau: Vec<f64>,
    /// Generalized force of the contact spheres alone (same layout).
    pub tau_contact: Vec<f64>,
    /// Generalized force of the coordinate limit forces and generalized springs alone.
    pub tau_passive: Vec<f64>,
    /// Ground reaction force on each foot (N, ground; one per `HuntCrossleyForce`, model order).
    pub foot_forces: Vec<[f64; 3]>,
}

impl IdFrame {
    fn zeros(n_coordinates: usize, n_feet: usize) -> Self {
        Self {
            tau: vec![0.0; n_coordinates],
            tau_contact: vec![0.0; n_coordinates],
            tau_passive: vec![0.0; n_coordinates],
            foot_forces: vec![[0.0; 3]; n_feet],
        }
    }
}

/// Per-model inverse dynamics, built once; [`InverseDynamics::evaluate`] reuses its scratch space.
#[derive(Debug, Clone)]
pub struct InverseDynamics {
    model: Arc<Model>,
    kinematics: Kinematics,
    spheres: Vec<ContactSphere>,
    n_feet: usize,
    dynamics: JointSpaceDynamics,
    scratch: DynamicsScratch,
    state: KinematicsState,
    velocities: Vec<SpatialVelocity>,
}

impl InverseDynamics {
    /// Prepares the inverse dynamics of `model` (kinematics and contact spheres as the simulator
    /// builds them).
    pub fn new(model: Arc<Model>) -> Result<Self, SimError> {
        let plan = SimPlan::new(model.clone(), SimConfig::default())?;
        let kinematics = plan.kinematics.clone();
        let n_bodies = kinematics.n_bodies();
        let dynamics = JointSpaceDynamics::new(&model, &kinematics);
        Ok(Self {
            scratch: dynamics.new_scratch(&kinematics),
            dynamics,
            state: kinematics.new_state(),
            velocities: vec![SpatialVelocity::default(); n_bodies],
            spheres: plan.spheres.clone(),
            n_feet: plan.feet.len(),
            kinematics,
            model,
        })
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// A zeroed result of the right shape.
    pub fn new_frame(&self) -> IdFrame {
        IdFrame::zeros(self.model.coordinates.len(), self.n_feet)
    }

    /// Generalized forces at (q, q̇, q̈) (model coordinate order, SI) into `out`.
    ///
    /// # Panics
    /// If a slice has the wrong length (a programming error).
    pub fn evaluate(&mut self, q: &[f64], qdot: &[f64], qddot: &[f64], out: &mut IdFrame) {
        let n = self.model.coordinates.len();
        assert!(
            q.len() == n && qdot.len() == n && qddot.len() == n,
            "evaluate: wrong lengths"
        );
        self.kinematics.update(q, &mut self.state);
        self.kinematics
            .body_velocities(&self.state, qdot, &mut self.velocities);
        out.tau_contact.fill(0.0);
        out.tau_passive.fill(0.0);
        // Inertial and gravity terms M q̈ + c (shared with the forward dynamics).
        self.dynamics.inertial_forces(
            &self.kinematics,
            q,
            qdot,
            Some(qddot),
            TrajectoryDifference::Central,
            &self.state,
            &self.velocities,
            &mut self.scratch,
            &mut out.tau,
        );
        // Contact spheres on the prescribed kinematics.
        for foot in out.foot_forces.iter_mut() {
            *foot = [0.0; 3];
        }
        for sphere in &self.spheres {
            let pose = self.state.pose(sphere.body);
            let centre = pose.transform_point(&sphere.centre_in_body);
            let body_velocity = &self.velocities[sphere.body];
            let state = SphereState {
                centre: centre.into(),
                velocity: body_velocity
                    .point_velocity(&pose.translation, &centre)
                    .into(),
                angular_velocity: body_velocity.angular.into(),
                radius: sphere.radius,
            };
            let contact = sphere_half_space_force(&sphere.contact, &state, &sphere.half_space);
            let force = Vector3::from(contact.force);
            let lever = Vector3::from(contact.point) - pose.translation;
            let jacobian = self.state.jacobian(&self.kinematics, sphere.body);
            for (i, &c) in jacobian.coordinates.iter().enumerate() {
                let column = jacobian.linear[i] + jacobian.angular[i].cross(&lever);
                out.tau_contact[c] += column.dot(&force);
            }
            for (t, f) in out.foot_forces[sphere.foot].iter_mut().zip(contact.force) {
                *t += f;
            }
        }
        for limit in &self.model.limit_forces {
            let c = limit.coordinate;
            out.tau_passive[c] += limit_force(&limit.params, q[c], qdot[c]);
        }
        for spring in &self.model.spring_forces {
            let c = spring.coordinate;
            out.tau_passive[c] +=
                -spring.stiffness * (q[c] - spring.rest_length) - spring.viscosity * qdot[c];
        }
        for (c, coordinate) in self.model.coordinates.iter().enumerate() {
            out.tau[c] -= out.tau_contact[c] + out.tau_passive[c];
            if coordinate.locked {
                out.tau[c] = 0.0;
            }
        }
    }
}
