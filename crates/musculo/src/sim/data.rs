//! Everything that changes during a simulation, preallocated once per environment and overwritten
//! by every reset and step (MuJoCo's mjData).

use nalgebra::Vector3;

use super::plan::SimPlan;
use crate::dynamics::DynamicsScratch;
use crate::forces::contact::ContactForce;
use crate::geometry::GeometryData;
use crate::kinematics::{KinematicsState, SpatialVelocity};
use crate::muscle::MuscleOutputs;

/// State and outputs of one coordinate actuator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ActuatorState {
    /// Control u after clamping to [min_control, max_control].
    pub control: f64,
    /// Activation a (ActivationCoordinateActuator's state; equals the control for a plain
    /// CoordinateActuator).
    pub activation: f64,
    /// Generalized force a·optimal_force (N·m) — OpenSim's `actuation`.
    pub force: f64,
    /// Speed of the coordinate it drives (rad/s).
    pub speed: f64,
    /// Power force·speed (W).
    pub power: f64,
}

/// Total Hunt–Crossley force of one HuntCrossleyForce set (one foot): the force the ground exerts on
/// the foot (ground frame, N, friction included, +Y up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FootForce {
    /// Force (N).
    pub force: [f64; 3],
}

/// Mutable simulation data.
#[derive(Debug, Clone)]
pub struct SimData {
    /// Simulated time since reset (s).
    pub time: f64,
    /// Coordinate values (model order; rad, m).
    pub q: Vec<f64>,
    /// Coordinate speeds at `time` (model order; rad/s, m/s): the half-step speed plus half a step of
    /// the acceleration estimate (see [`super`], "Half-step speeds").
    pub qdot: Vec<f64>,
    /// Speeds of the middle of the last substep (t − h/2): rapier's own speeds with the rapier backend,
    /// the leapfrog half-step speeds with the tfa backend.
    pub qdot_half: Vec<f64>,
    /// Acceleration at `time`: tfa backend, `M⁻¹ f` of the last implicit half kick (what the next
    /// substep starts from); rapier backend, the change of the half-step speeds over the last substep / h.
    pub qddot: Vec<f64>,
    /// Muscle excitations (clamped controls), model order.
    pub excitations: Vec<f64>,
    /// Muscle activation states.
    pub activations: Vec<f64>,
    /// Muscle fibre-length states (m).
    pub fibre_lengths: Vec<f64>,
    /// Every muscle quantity at the current state.
    pub muscles: Vec<MuscleOutputs>,
    /// Coordinate actuators, model order.
    pub actuators: Vec<ActuatorState>,
    /// Per foot (HuntCrossleyForce), the ground reaction force at the current state.
    pub feet: Vec<FootForce>,
    /// Body poses and Jacobians at the current state (OpenSim kinematics).
    pub kinematics: KinematicsState,
    /// Body spatial velocities at the current state.
    pub body_velocities: Vec<SpatialVelocity>,
    /// Muscle path geometry at the current state.
    pub geometry: GeometryData,
    /// Generalized forces of muscles and actuators (per coordinate, N·m or N), held over a substep.
    pub tau: Vec<f64>,
    /// Per limit force: (stiffness, rest, damping) handed to rapier as an implicit spring-damper.
    pub limit_springs: Vec<(f64, f64, f64)>,
    /// Per coordinate, the diagonal of the contact damping `Jᵀ D J` (N·m·s/rad) handed to rapier as
    /// implicit damping, with an explicit compensation (see `contact_stage`).
    pub contact_damping: Vec<f64>,
    /// Per contact sphere: force on the sphere's body (ground, N) and its point of application (m).
    pub sphere_forces: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Per contact sphere, over the last control step: the mean force on the sphere's body (ground, N)
    /// and the mean of its moment about the ground origin (N·m) — the trapezoidal rule over the
    /// accepted pieces (tfa backend; the forces held over each substep with rapier). Impulse-true where
    /// the instantaneous `sphere_forces` of the step's end are one sample of a force that changes
    /// within the step (a foot's impact). After a reset or restore: the forces at that state. (Under
    /// [`super::StepScheme::Multirate`] the body pieces are sampled, not the prosthesis's sub-pieces:
    /// those refine the prosthesis one way and the body moves by its pieces' forces; the means carry
    /// the body's impulse there too, `multirate_step_means_carry_the_impulse`.)
    pub sphere_step_means: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// The running sums of `sphere_step_means` and the last sample they were taken from.
    pub(crate) step_means_sum: Vec<(Vector3<f64>, Vector3<f64>)>,
    pub(crate) step_means_last: Vec<(Vector3<f64>, Vector3<f64>)>,
    /// Per contact sphere: normal stiffness k_n = ∂f/∂δ (N/m) of its Hunt–Crossley force at this state
    /// (see `contact_stage`); zero when not touching.
    pub sphere_stiffness: Vec<f64>,
    /// Per contact sphere: damping coefficients (d_n, d_t) (N·s/m) of its force's velocity law at this
    /// state (see `contact_stage`); zero when not touching.
    pub sphere_damping: Vec<(f64, f64)>,
    /// Whether, at the current state, Simbody's contact loop ([`super::ContactModel::Simbody`]) takes
    /// the force of at least one loaded sphere (a foot has a penetrating sphere separating fast ahead of
    /// a loaded one in its geometry order): the two contact models differ exactly then, whichever runs.
    pub simbody_contact_differs: bool,
    /// Force evaluations (substeps included) since the simulator was built in which
    /// `simbody_contact_differs` held.
    pub simbody_contact_differences: u64,
    /// Per contact sphere: its whole Hunt–Crossley evaluation at this state (penetration, normal force,
    /// slip speed of the foot's material point at the contact point), for gait-quality measures.
    pub sphere_contacts: Vec<ContactForce>,
    /// Joint-space dynamics at the current state (tfa backend).
    pub joint_space: JointSpaceData,
    /// Substeps (pieces included, rejected tries included) evaluated since the simulator was built:
    /// the cost of the adaptive step (tfa backend).
    pub substeps_evaluated: u64,
    /// Of `substeps_evaluated`, the tries rejected by the error estimate and redone shorter.
    pub substeps_rejected: u64,
    /// Prosthesis sub-pieces ([`super::StepScheme::Multirate`]; rejected tries included) evaluated
    /// since the simulator was built. Each is a partial evaluation: kinematics, limit, actuator and
    /// contact forces and the joint-space dynamics, no muscles and no paths.
    pub fast_pieces_evaluated: u64,
    /// Of `fast_pieces_evaluated`, the tries rejected by the error estimate and redone shorter.
    pub fast_pieces_rejected: u64,
    /// Halvings of the substep length the next piece of the adaptive step wants (tfa backend; the
    /// last piece's depth, one less where its error estimate allows).
    pub halving_hint: usize,
    /// The integration state before the current piece of the adaptive step (tfa backend).
    pub(crate) checkpoint: IntegrationCheckpoint,
    /// Scratch of the multirate step (tfa backend; no state between pieces).
    pub(crate) multirate: MultirateScratch,
}

/// Working storage of [`super::StepScheme::Multirate`]: the body piece's end state (model order) and
/// the fast coordinates' state before the current sub-piece.
#[derive(Debug, Clone, Default)]
pub(crate) struct MultirateScratch {
    pub(crate) end_q: Vec<f64>,
    pub(crate) end_qdot: Vec<f64>,
    pub(crate) end_qdot_half: Vec<f64>,
    pub(crate) end_qddot: Vec<f64>,
    /// Per fast coordinate: q, q̇, q̇½, q̈ before the current sub-piece.
    pub(crate) fast_saved: Vec<[f64; 4]>,
    /// Per fast actuator: its activation before the current sub-piece.
    pub(crate) fast_activations: Vec<f64>,
    /// The fast block's system matrix and right-hand side.
    pub(crate) system: Vec<f64>,
    pub(crate) solution: Vec<f64>,
}

/// Everything a tfa-backend substep reads and changes, saved so a rejected substep can be redone.
#[derive(Debug, Clone, Default)]
pub(crate) struct IntegrationCheckpoint {
    pub(crate) q: Vec<f64>,
    pub(crate) qdot: Vec<f64>,
    pub(crate) qdot_half: Vec<f64>,
    pub(crate) qddot: Vec<f64>,
    pub(crate) actuator_activations: Vec<f64>,
    activations: Vec<f64>,
    fibre_lengths: Vec<f64>,
    fibre_velocities: Vec<f64>,
}

impl IntegrationCheckpoint {
    /// Copies the integration state of `data` (no allocation after the first save).
    pub(crate) fn save(&mut self, data: &SimData) {
        fn copy(into: &mut Vec<f64>, from: impl Iterator<Item = f64>) {
            into.clear();
            into.extend(from);
        }
        copy(&mut self.q, data.q.iter().copied());
        copy(&mut self.qdot, data.qdot.iter().copied());
        copy(&mut self.qdot_half, data.qdot_half.iter().copied());
        copy(&mut self.qddot, data.qddot.iter().copied());
        copy(&mut self.activations, data.activations.iter().copied());
        copy(&mut self.fibre_lengths, data.fibre_lengths.iter().copied());
        copy(
            &mut self.fibre_velocities,
            data.muscles.iter().map(|m| m.fibre_velocity),
        );
        copy(
            &mut self.actuator_activations,
            data.actuators.iter().map(|a| a.activation),
        );
    }

    /// Puts the saved state back into `data`.
    pub(crate) fn restore(&self, data: &mut SimData) {
        data.q.copy_from_slice(&self.q);
        data.qdot.copy_from_slice(&self.qdot);
        data.qdot_half.copy_from_slice(&self.qdot_half);
        data.qddot.copy_from_slice(&self.qddot);
        data.activations.copy_from_slice(&self.activations);
        data.fibre_lengths.copy_from_slice(&self.fibre_lengths);
        for (m, &v) in data.muscles.iter_mut().zip(&self.fibre_velocities) {
            m.fibre_velocity = v;
        }
        for (a, &x) in data.actuators.iter_mut().zip(&self.actuator_activations) {
            a.activation = x;
        }
    }
}

/// The joint-space equations of motion at the current state, over the free (unlocked) coordinates:
/// `M q̈ = f`, with `D = −∂f/∂q̇` of the stiff velocity-dependent forces (limit and contact damping).
#[derive(Debug, Clone)]
pub struct JointSpaceData {
    /// Mass matrix M (row-major, n_free × n_free).
    pub mass: Vec<f64>,
    /// Damping matrix D (row-major, n_free × n_free).
    pub damping: Vec<f64>,
    /// Stiffness matrix K = −∂f/∂q of the stiff position-dependent forces (limit springs, contact
    /// normal stiffness; row-major, n_free × n_free).
    pub stiffness: Vec<f64>,
    /// Generalized force f: muscles, actuators, limits and contact minus the bias (free order).
    pub force: Vec<f64>,
    /// Bias forces c(q, q̇) (Coriolis, centripetal, gyroscopic, gravity; model coordinate order).
    pub bias: Vec<f64>,
    /// Factorised system matrix of the last solve (row-major).
    pub system: Vec<f64>,
    /// Right-hand side / solution of the last solve.
    pub solution: Vec<f64>,
    /// Contact point Jacobian columns of one sphere (scratch).
    pub columns: Vec<Vector3<f64>>,
    /// Those columns projected on the contact normal (scratch).
    pub columns_along_normal: Vec<f64>,
    /// Scratch of the bias evaluation.
    pub scratch: DynamicsScratch,
}

impl SimData {
    /// Starts a control step's means: zero sums, the current forces as the last sample.
    pub(crate) fn begin_step_means(&mut self) {
        for (sum, (last, now)) in self.step_means_sum.iter_mut().zip(
            self.step_means_last
                .iter_mut()
                .zip(self.sphere_forces.iter()),
        ) {
            *sum = (Vector3::zeros(), Vector3::zeros());
            *last = (now.0, now.1.cross(&now.0));
        }
    }

    /// Adds a piece of length `h` from the last sample to the current forces (trapezoidal rule).
    pub(crate) fn add_piece_to_step_means(&mut self, h: f64) {
        for ((sum, last), (f, p)) in self
            .step_means_sum
            .iter_mut()
            .zip(self.step_means_last.iter_mut())
            .zip(&self.sphere_forces)
        {
            let now = (*f, p.cross(f));
            sum.0 += 0.5 * h * (last.0 + now.0);
            sum.1 += 0.5 * h * (last.1 + now.1);
            *last = now;
        }
    }

    /// Adds a piece of length `h` over which the current forces are held (rapier backend).
    pub(crate) fn add_held_piece_to_step_means(&mut self, h: f64) {
        for (sum, (f, p)) in self.step_means_sum.iter_mut().zip(&self.sphere_forces) {
            sum.0 += h * f;
            sum.1 += h * p.cross(f);
        }
    }

    /// The means of a control step of length `dt` from the sums.
    pub(crate) fn finish_step_means(&mut self, dt: f64) {
        for (mean, sum) in self.sphere_step_means.iter_mut().zip(&self.step_means_sum) {
            *mean = (sum.0 / dt, sum.1 / dt);
        }
    }

    /// The means at a state no step led to (a reset or restore): the forces there.
    pub(crate) fn hold_step_means(&mut self) {
        for (mean, (f, p)) in self.sphere_step_means.iter_mut().zip(&self.sphere_forces) {
            *mean = (*f, p.cross(f));
        }
    }

    /// Preallocates the data of `plan`.
    pub fn new(plan: &SimPlan) -> SimData {
        let model = &plan.model;
        let n_c = model.coordinates.len();
        let n_m = model.muscles.len();
        let n_f = plan.dynamics.n_free();
        let mut data = SimData {
            time: 0.0,
            q: vec![0.0; n_c],
            qdot: vec![0.0; n_c],
            qdot_half: vec![0.0; n_c],
            qddot: vec![0.0; n_c],
            excitations: model.muscles.iter().map(|m| m.min_control).collect(),
            activations: vec![0.0; n_m],
            fibre_lengths: vec![0.0; n_m],
            muscles: vec![MuscleOutputs::default(); n_m],
            actuators: vec![ActuatorState::default(); model.actuators.len()],
            feet: vec![FootForce::default(); plan.feet.len()],
            kinematics: plan.kinematics.new_state(),
            body_velocities: vec![SpatialVelocity::default(); model.bodies.len()],
            geometry: plan.paths.new_data(),
            tau: vec![0.0; n_c],
            limit_springs: vec![(0.0, 0.0, 0.0); plan.limits.len()],
            contact_damping: vec![0.0; n_c],
            sphere_forces: vec![(Vector3::zeros(), Vector3::zeros()); plan.spheres.len()],
            sphere_step_means: vec![(Vector3::zeros(), Vector3::zeros()); plan.spheres.len()],
            step_means_sum: vec![(Vector3::zeros(), Vector3::zeros()); plan.spheres.len()],
            step_means_last: vec![(Vector3::zeros(), Vector3::zeros()); plan.spheres.len()],
            sphere_damping: vec![(0.0, 0.0); plan.spheres.len()],
            sphere_stiffness: vec![0.0; plan.spheres.len()],
            simbody_contact_differs: false,
            simbody_contact_differences: 0,
            checkpoint: IntegrationCheckpoint::default(),
            substeps_evaluated: 0,
            substeps_rejected: 0,
            fast_pieces_evaluated: 0,
            fast_pieces_rejected: 0,
            halving_hint: 0,
            multirate: MultirateScratch {
                end_q: vec![0.0; n_c],
                end_qdot: vec![0.0; n_c],
                end_qdot_half: vec![0.0; n_c],
                end_qddot: vec![0.0; n_c],
                fast_saved: vec![[0.0; 4]; plan.multirate.fast_coordinates.len()],
                fast_activations: vec![0.0; plan.multirate.fast_actuators.len()],
                system: vec![0.0; plan.multirate.fast_coordinates.len().pow(2)],
                solution: vec![0.0; plan.multirate.fast_coordinates.len()],
            },
            sphere_contacts: vec![ContactForce::default(); plan.spheres.len()],
            joint_space: JointSpaceData {
                mass: vec![0.0; n_f * n_f],
                damping: vec![0.0; n_f * n_f],
                stiffness: vec![0.0; n_f * n_f],
                force: vec![0.0; n_f],
                bias: vec![0.0; n_c],
                system: vec![0.0; n_f * n_f],
                solution: vec![0.0; n_f],
                columns: vec![Vector3::zeros(); n_c],
                columns_along_normal: vec![0.0; n_c],
                scratch: plan.dynamics.new_scratch(&plan.kinematics),
            },
        };
        // Size the checkpoint now so that no step allocates.
        let mut checkpoint = std::mem::take(&mut data.checkpoint);
        checkpoint.save(&data);
        data.checkpoint = checkpoint;
        data
    }

    /// Whether every state variable and output is finite.
    pub fn is_finite(&self) -> bool {
        let all = |v: &[f64]| v.iter().all(|x| x.is_finite());
        all(&self.q)
            && all(&self.qdot)
            && all(&self.activations)
            && all(&self.fibre_lengths)
            && self
                .muscles
                .iter()
                .all(|m| m.tendon_force.is_finite() && m.fibre_velocity.is_finite())
            && self
                .actuators
                .iter()
                .all(|a| a.force.is_finite() && a.activation.is_finite())
            && self
                .feet
                .iter()
                .all(|f| f.force.iter().all(|x| x.is_finite()))
    }
}
