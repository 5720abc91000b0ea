//! Joint-space rigid-body dynamics in OpenSim's own generalized coordinates:
//! `M(q) q̈ + c(q, q̇) = τ`, with `c` the velocity-product (Coriolis, centripetal, gyroscopic) and
//! gravity forces.
//!
//! Both are assembled from the body Jacobians of [`crate::kinematics`] (OpenSim-exact joint
//! semantics, coupled translations included):
//!
//! - `M = Σ_b m_b J_v,bᵀ J_v,b + J_ω,bᵀ I_b J_ω,b` (J_v,b the Jacobian of the body's centre of mass,
//!   I_b its inertia about it in ground), the composite form of Featherstone (2008), *Rigid Body
//!   Dynamics Algorithms*, §6.1;
//! - `c = Σ_b J_v,bᵀ m_b (a_b − g) + J_ω,bᵀ (I_b α_b + ω_b × I_b ω_b)` with the body accelerations
//!   `a_b = J̇_v,b q̇ (+ J_v,b q̈)` taken by a difference of the body velocities along the trajectory
//!   `q + ε q̇`: central (ε = 10⁻⁶ s: truncation O(ε²) ≈ 10⁻¹⁰ relative, round-off ≈ 10⁻¹⁰) for the
//!   inverse dynamics, forward (ε = 10⁻⁷ s: truncation ≈ ε/2·|d²V/dt²| ≈ 10⁻⁶ relative, round-off
//!   ≈ 10⁻⁹; one forward-kinematics evaluation instead of two) for the simulator's bias forces.
//!
//! The same evaluation with `q̈` gives the inverse dynamics ([`crate::inverse_dynamics`]), so forward
//! simulation and inverse dynamics share one definition of the model's inertia.

pub mod dense;

use nalgebra::{Matrix3, Vector3};

use crate::kinematics::{Kinematics, KinematicsState, SpatialVelocity};
use crate::model::{BodyIndex, CoordinateIndex, Model};

/// Time step (s) of the central difference along the trajectory that gives the body accelerations.
const CENTRAL_STEP: f64 = 1e-6;

/// Time step (s) of the forward difference along the trajectory (see the module documentation).
const FORWARD_STEP: f64 = 1e-7;

/// How [`JointSpaceDynamics::inertial_forces`] differentiates the body velocities along the
/// trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryDifference {
    /// Central difference: two extra kinematics evaluations, ≈ 10⁻¹⁰ relative error.
    Central,
    /// Forward difference from the given state: one extra evaluation, ≈ 10⁻⁶ relative error.
    Forward,
}

/// A body with mass: its index, mass, centre of mass (body frame) and inertia about it (body frame).
#[derive(Debug, Clone)]
struct BodyInertia {
    body: BodyIndex,
    mass: f64,
    mass_center: Vector3<f64>,
    inertia: Matrix3<f64>,
}

/// Per-model joint-space dynamics data, built once. Evaluations do not allocate.
#[derive(Debug, Clone)]
pub struct JointSpaceDynamics {
    n_coordinates: usize,
    free: Vec<CoordinateIndex>,
    free_of: Vec<Option<usize>>,
    bodies: Vec<BodyInertia>,
    gravity: Vector3<f64>,
}

/// Scratch space of [`JointSpaceDynamics`] evaluations (one per simulator).
#[derive(Debug, Clone)]
pub struct DynamicsScratch {
    shifted: KinematicsState,
    shifted_velocities: Vec<SpatialVelocity>,
    q_shift: Vec<f64>,
    qdot_shift: Vec<f64>,
    /// Per massive body: (centre-of-mass velocity, angular velocity) at `q + ε q̇` and at `q − ε q̇`
    /// (central) or `q` (forward).
    forward: Vec<(Vector3<f64>, Vector3<f64>)>,
    backward: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Centre-of-mass Jacobian columns of one body.
    columns: Vec<Vector3<f64>>,
}

impl JointSpaceDynamics {
    /// Prepares the dynamics of `model`; locked coordinates are not degrees of freedom.
    pub fn new(model: &Model, kinematics: &Kinematics) -> Self {
        let free: Vec<CoordinateIndex> = (0..model.coordinates.len())
            .filter(|&c| !model.coordinates[c].locked)
            .collect();
        let mut free_of = vec![None; model.coordinates.len()];
        for (i, &c) in free.iter().enumerate() {
            free_of[c] = Some(i);
        }
        let bodies = model
            .bodies
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, b)| b.mass != 0.0 || b.inertia.iter().any(|&x| x != 0.0))
            .map(|(index, b)| {
                let [xx, yy, zz, xy, xz, yz] = b.inertia;
                BodyInertia {
                    body: index,
                    mass: b.mass,
                    mass_center: Vector3::from(b.mass_center),
                    inertia: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
                }
            })
            .collect();
        debug_assert_eq!(kinematics.n_coordinates(), model.coordinates.len());
        JointSpaceDynamics {
            n_coordinates: model.coordinates.len(),
            free,
            free_of,
            bodies,
            gravity: Vector3::from(model.gravity),
        }
    }

    /// The degrees of freedom: unlocked coordinates, model order.
    pub fn free_coordinates(&self) -> &[CoordinateIndex] {
        &self.free
    }

    /// Position of coordinate `c` among [`Self::free_coordinates`], `None` if it is locked.
    pub fn free_index(&self, c: CoordinateIndex) -> Option<usize> {
        self.free_of[c]
    }

    /// Number of degrees of freedom.
    pub fn n_free(&self) -> usize {
        self.free.len()
    }

    /// Preallocated scratch space.
    pub fn new_scratch(&self, kinematics: &Kinematics) -> DynamicsScratch {
        let n = self.bodies.len();
        DynamicsScratch {
            shifted: kinematics.new_state(),
            shifted_velocities: vec![SpatialVelocity::default(); kinematics.n_bodies()],
            q_shift: vec![0.0; self.n_coordinates],
            qdot_shift: vec![0.0; self.n_coordinates],
            forward: vec![(Vector3::zeros(), Vector3::zeros()); n],
            backward: vec![(Vector3::zeros(), Vector3::zeros()); n],
            columns: vec![Vector3::zeros(); self.n_coordinates],
        }
    }

    /// Adds the joint-space mass matrix at the configuration of `state` to `out` (row-major,
    /// `n_free × n_free`, free-coordinate order).
    ///
    /// # Panics
    /// If `out` has the wrong length.
    pub fn add_mass_matrix(
        &self,
        kinematics: &Kinematics,
        state: &KinematicsState,
        scratch: &mut DynamicsScratch,
        out: &mut [f64],
    ) {
        let n = self.free.len();
        assert_eq!(out.len(), n * n, "add_mass_matrix: wrong matrix size");
        for body in &self.bodies {
            let pose = state.pose(body.body);
            let com = pose.rotation * body.mass_center;
            let inertia = pose.rotation * body.inertia * pose.rotation.transpose();
            let jacobian = state.jacobian(kinematics, body.body);
            for (i, column) in scratch.columns[..jacobian.coordinates.len()]
                .iter_mut()
                .enumerate()
            {
                *column = jacobian.linear[i] + jacobian.angular[i].cross(&com);
            }
            for (i, &ci) in jacobian.coordinates.iter().enumerate() {
                let Some(fi) = self.free_of[ci] else { continue };
                let (vi, wi) = (scratch.columns[i], jacobian.angular[i]);
                let iwi = inertia * wi;
                for (j, &cj) in jacobian.coordinates.iter().enumerate().take(i + 1) {
                    let Some(fj) = self.free_of[cj] else { continue };
                    let m = body.mass * vi.dot(&scratch.columns[j]) + iwi.dot(&jacobian.angular[j]);
                    out[fi * n + fj] += m;
                    if fi != fj {
                        out[fj * n + fi] += m;
                    }
                }
            }
        }
    }

    /// The diagonal entry `M_cc` of the joint-space mass matrix at the configuration of `state`: the
    /// inertia coordinate `c` sees with every other coordinate held (kg·m² or kg).
    pub fn diagonal_inertia(
        &self,
        kinematics: &Kinematics,
        state: &KinematicsState,
        c: CoordinateIndex,
    ) -> f64 {
        let mut total = 0.0;
        for body in &self.bodies {
            let jacobian = state.jacobian(kinematics, body.body);
            let Some(i) = jacobian.coordinates.iter().position(|&x| x == c) else {
                continue;
            };
            let pose = state.pose(body.body);
            let w_body = pose.rotation.transpose() * jacobian.angular[i];
            let v =
                jacobian.linear[i] + jacobian.angular[i].cross(&(pose.rotation * body.mass_center));
            total += body.mass * v.norm_squared() + w_body.dot(&(body.inertia * w_body));
        }
        total
    }

    /// Writes the generalized inertial and gravity forces `M(q) q̈ + c(q, q̇)` (model coordinate
    /// order; `q̈ = None` for zero, which gives the bias `c`) into `out`. `state` and `velocities`
    /// must be the kinematics and body velocities at (`q`, `qdot`).
    ///
    /// # Panics
    /// If a slice has the wrong length.
    #[allow(clippy::too_many_arguments)]
    pub fn inertial_forces(
        &self,
        kinematics: &Kinematics,
        q: &[f64],
        qdot: &[f64],
        qddot: Option<&[f64]>,
        difference: TrajectoryDifference,
        state: &KinematicsState,
        velocities: &[SpatialVelocity],
        scratch: &mut DynamicsScratch,
        out: &mut [f64],
    ) {
        let nc = self.n_coordinates;
        assert!(
            q.len() == nc && qdot.len() == nc && out.len() == nc,
            "inertial_forces: wrong lengths"
        );
        let (steps, epsilon, divisor): (&[f64], f64, f64) = match difference {
            TrajectoryDifference::Central => (&[1.0, -1.0], CENTRAL_STEP, 2.0 * CENTRAL_STEP),
            TrajectoryDifference::Forward => (&[1.0], FORWARD_STEP, FORWARD_STEP),
        };
        if difference == TrajectoryDifference::Forward {
            for (k, body) in self.bodies.iter().enumerate() {
                let pose = state.pose(body.body);
                let com = pose.rotation * body.mass_center;
                let v = &velocities[body.body];
                scratch.backward[k] = (v.linear + v.angular.cross(&com), v.angular);
            }
        }
        for &sign in steps {
            let forward = sign > 0.0;
            for c in 0..nc {
                scratch.q_shift[c] = q[c] + sign * epsilon * qdot[c];
                scratch.qdot_shift[c] = match qddot {
                    Some(a) => qdot[c] + sign * epsilon * a[c],
                    None => qdot[c],
                };
            }
            kinematics.update(&scratch.q_shift, &mut scratch.shifted);
            kinematics.body_velocities(
                &scratch.shifted,
                &scratch.qdot_shift,
                &mut scratch.shifted_velocities,
            );
            let target = if forward {
                &mut scratch.forward
            } else {
                &mut scratch.backward
            };
            for (k, body) in self.bodies.iter().enumerate() {
                let pose = scratch.shifted.pose(body.body);
                let com = pose.rotation * body.mass_center;
                let v = &scratch.shifted_velocities[body.body];
                target[k] = (v.linear + v.angular.cross(&com), v.angular);
            }
        }
        out.fill(0.0);
        for (k, body) in self.bodies.iter().enumerate() {
            let pose = state.pose(body.body);
            let com = pose.rotation * body.mass_center;
            let inertia = pose.rotation * body.inertia * pose.rotation.transpose();
            let a = (scratch.forward[k].0 - scratch.backward[k].0) / divisor;
            let alpha = (scratch.forward[k].1 - scratch.backward[k].1) / divisor;
            let w = velocities[body.body].angular;
            let force = body.mass * (a - self.gravity);
            let moment = inertia * alpha + w.cross(&(inertia * w));
            let jacobian = state.jacobian(kinematics, body.body);
            for (i, &c) in jacobian.coordinates.iter().enumerate() {
                let jw = jacobian.angular[i];
                let jv = jacobian.linear[i] + jw.cross(&com);
                out[c] += jv.dot(&force) + jw.dot(&moment);
            }
        }
    }
}
