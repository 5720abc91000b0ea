//! The simulator: `Sim::reset` and `Sim::step` (one 10-ms control step, controls held constant, as
//! osim-rl integrates an OpenSim model). Two integrators of the skeleton ([`DynamicsBackend`]):
//! tfa's own joint-space dynamics in OpenSim's generalized coordinates (the default) and rapier3d-f64's
//! reduced-coordinate multibody.
//!
//! # Stage order of one substep (each stage its own file)
//!
//! tfa backend (default; trapezoidal rule with implicit damping and stiffness, substeps halved where
//! needed, see [`integrate_stage`]):
//!
//! 1. [`integrate_stage`] — half kick and drift of (q, q̇) with the last acceleration.
//! 2. [`kinematics_stage`] — OpenSim body poses, Jacobians and velocities (exact OpenSim joint
//!    semantics), muscle path geometry (MTU lengths, lengthening speeds, moment arms).
//! 3. [`state_stage`] — muscle activation and fibre length by backward Euler to the new
//!    configuration (solved to convergence), actuator activation exactly.
//! 4. [`force_stage`] — muscle tendon forces, τ = r·T; actuator forces a·F_opt; limit forces.
//! 5. [`contact_stage`] — Hunt–Crossley forces of the foot spheres on the ground half-space.
//! 6. [`dynamics_stage`] — mass matrix, bias forces, damping and stiffness matrices
//!    ([`crate::dynamics`]).
//! 7. [`integrate_stage`] — the implicit second half kick (one 14 × 14 Cholesky solve) and the
//!    trapezoidal position correction; the local error estimate decides whether the substep is
//!    redone as two halves.
//!
//! rapier backend ([`rapier_stage`]): forces into rapier (torque pairs, point forces, implicit per-DOF
//! spring + damping), one rapier step, then stages 2–5 at the new configuration.
//!
//! After every control step every reported quantity (muscle, actuator, GRF) is evaluated at the
//! reported state (as OpenSim realizes a state to Dynamics).
//!
//! # Accuracy and cost
//!
//! Against OpenSim 4.6, the tfa backend at its defaults (5 × 2-ms substeps, adaptive pieces at
//! [`DEFAULT_STEP_TOLERANCE`]):
//!
//! - the 26 seeded 300-ms cases of `tests/sim_cases_opensim.rs` (imitation frames of every gait phase
//!   and trained-policy states, random excitations; tolerances 1° / 5 mm / 5 % of m·g·T): with
//!   [`ContactModel::Simbody`] every case, worst 0.48° / 1.52 mm / 2.09 %; with the default
//!   [`ContactModel::PerSphere`] every case in which Simbody's early return never fires (9 of 26);
//! - `tests/sim_opensim.rs` (airborne and contact from frame 0): 0.27° airborne, vertical GRF impulse
//!   0.10 % / 0.03 % (right / left), pelvis height 0.29 mm.
//!
//! [`StepScheme::Multirate`] (not the default) sub-cycles the prosthetic knee and ankle inside the
//! body's pieces; it meets the same family only with the body's tolerance tightened
//! ([`MULTIRATE_BODY_TOLERANCE_SCALE`]) and is then no cheaper (`docs/simulator_fidelity.md`,
//! session 9).
//!
//! Cost: ≈ 12 piece evaluations per control step under smooth excitations, ≈ 26 under random
//! per-step excitations (the prosthesis slamming into its limits; `examples/step_cost.rs`); `tfa
//! bench` measures it. The rapier backend is first order (symplectic Euler with implicit Coriolis terms): at
//! 40 × 0.25 ms it gives 0.32° / 2.2 % / 1.0 % / 0.14 mm on `tests/sim_opensim.rs`, ≈ 800 steps/s.
//! Per-case figures and the history of the step: `docs/simulator_fidelity.md`.
//!
//! # Muscle forces: generalized forces, not point forces
//!
//! The tendon tension is applied as the generalized forces τ_j = r_j·T (moment arms from OpenSim's exact
//! kinematics, including knee_r's moving points and spline translation) — with rapier as torque
//! pairs on its hinges. Applying the same tension as point forces along the path gives the same τ
//! (`geometry::path` tests Jᵀf = r·T); generalized forces are used because rapier's knee_r hinge has a
//! fixed centre (see [`crate::multibody::layout`]), so point forces on rapier's links would see slightly
//! different lever arms than OpenSim.
//!
//! # Deviations from OpenSim (each documented where it is made)
//!
//! - Trapezoidal integration with locally halved substeps (or rapier's first order) instead of
//!   adaptive Runge–Kutta–Merson (above).
//! - tfa backend: limit and contact damping and stiffness implicit (linearised trapezoidal;
//!   `integrate_stage`).
//! - Contact per sphere by default; OpenSim's early return only with [`ContactModel::Simbody`].
//! - rapier backend only: knee_r's spline translation is applied as a moving hinge frame
//!   (`multibody::layout`); zero principal moments of inertia (the pylons' Iyy) are raised to
//!   10⁻⁶ kg·m² (`multibody::world`); contact damping partly implicit (`contact_stage`); limit forces
//!   implicit spring-dampers (`forces::limit_force`).
//! - Controls and excitations are clamped to their ranges (OpenSim does not clamp; osim-rl clips).

mod contact_stage;
mod data;
mod dynamics_stage;
mod force_stage;
mod integrate_stage;
mod kinematics_stage;
mod plan;
mod rapier_stage;
mod snapshot;
mod state_stage;

use std::fmt;
use std::sync::Arc;

pub use data::{ActuatorState, FootForce, JointSpaceData, SimData};
pub use integrate_stage::MULTIRATE_BODY_TOLERANCE_SCALE;
pub(crate) use plan::contact_spheres;
pub use plan::{BackendPlan, ContactSphere, CoordinateLimit, MultiratePlan, RapierPlan, SimPlan};
pub use snapshot::{RapierSnapshot, SimSnapshot};

use crate::model::Model;
use crate::multibody::MultibodyWorld;

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimConfig {
    /// Control step (s); controls are held constant over it. Default 0.01 (osim-rl).
    #[serde(default = "default_control_dt")]
    pub control_dt: f64,
    /// Substeps per control step. Default 5 (2-ms substeps), each halved where its local error
    /// estimate exceeds [`SimConfig::step_tolerance`] (tfa backend). The rapier backend is first order
    /// and needs 40 substeps (0.25 ms) for the tolerances of `tests/sim_opensim.rs`.
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// Who integrates the skeleton. Default [`DynamicsBackend::Tfa`].
    #[serde(default)]
    pub dynamics: DynamicsBackend,
    /// How the spheres of one HuntCrossleyForce are evaluated. Default [`ContactModel::PerSphere`].
    #[serde(default)]
    pub contact: ContactModel,
    /// Local error (rad, m) above which a substep of the tfa backend is redone as two halves; `inf`
    /// turns the adaptive halving off. Default [`DEFAULT_STEP_TOLERANCE`].
    #[serde(default = "default_step_tolerance")]
    pub step_tolerance: f64,
    /// How the tfa backend cuts a substep into pieces. Default [`StepScheme::Dyadic`] (left out of
    /// stored configurations, which older builds then still read).
    #[serde(default, skip_serializing_if = "StepScheme::is_dyadic")]
    pub step: StepScheme,
}

/// How the tfa backend's substeps are refined (`integrate_stage`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepScheme {
    /// Every coordinate, muscle and path takes the same adaptive dyadic pieces, refined until every
    /// free coordinate's local error estimate is within [`SimConfig::step_tolerance`].
    #[default]
    Dyadic,
    /// The body's pieces are refined on the error of the body's coordinates only; the prosthesis
    /// coordinates ([`MultiratePlan`]: actuated, crossed by no muscle) are sub-cycled inside each body
    /// piece on their own dyadic pieces, with their limit, actuator and contact forces re-evaluated
    /// and the body's coordinates interpolated along its piece (`integrate_stage`, "Multirate").
    Multirate,
}

impl StepScheme {
    /// Whether this is the default [`StepScheme::Dyadic`].
    pub fn is_dyadic(&self) -> bool {
        *self == StepScheme::Dyadic
    }
}

/// Largest [`SimConfig::substeps`] accepted (10-µs substeps at the default control step; more only
/// burns time).
pub const MAX_SUBSTEPS: usize = 1000;

/// Largest [`SimConfig::control_dt`] accepted (s).
pub const MAX_CONTROL_DT: f64 = 1.0;

impl SimConfig {
    /// Refuses settings outside their ranges: `control_dt` in (0, [`MAX_CONTROL_DT`]] s, `substeps` in
    /// 1..=[`MAX_SUBSTEPS`], `step_tolerance` > 0 (`inf` turns the halving off).
    pub fn validate(&self) -> Result<(), SimError> {
        let problem = if !(self.control_dt > 0.0 && self.control_dt <= MAX_CONTROL_DT) {
            format!(
                "control_dt = {} s (expected > 0 and ≤ {MAX_CONTROL_DT} s)",
                self.control_dt
            )
        } else if !(1..=MAX_SUBSTEPS).contains(&self.substeps) {
            format!(
                "substeps = {} (expected 1 to {MAX_SUBSTEPS})",
                self.substeps
            )
        } else if self.step_tolerance.is_nan() || self.step_tolerance <= 0.0 {
            format!(
                "step_tolerance = {} (expected > 0; inf turns the halving off)",
                self.step_tolerance
            )
        } else {
            return Ok(());
        };
        Err(SimError::Settings(problem))
    }
}

/// Default [`SimConfig::step_tolerance`].
pub const DEFAULT_STEP_TOLERANCE: f64 = 1e-4;

fn default_step_tolerance() -> f64 {
    DEFAULT_STEP_TOLERANCE
}

// Every field defaults on its own, so a `[sim]` table may set only what it changes.
fn default_control_dt() -> f64 {
    SimConfig::default().control_dt
}

fn default_substeps() -> usize {
    SimConfig::default().substeps
}

/// How the contact spheres of one `HuntCrossleyForce` (one foot) are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactModel {
    /// Each sphere on its own: a sphere separating fast (Hunt–Crossley force f ≤ 0) gets no force, the
    /// others keep theirs (the physically sound law; the default).
    #[default]
    PerSphere,
    /// Simbody 4.x exactly (`HuntCrossleyForceImpl::calcForce`, which OpenSim 4.6 runs): the loop over
    /// a force element's penetrating spheres *returns* at the first one with f ≤ 0, so that sphere and
    /// every later one of the same element (geometry order) get no force in that evaluation. This
    /// reproduces OpenSim (and the thesis's training) where a foot with one sphere separating fast
    /// sinks through the ground.
    Simbody,
}

/// The integrator of the skeleton's equations of motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DynamicsBackend {
    /// tfa's joint-space dynamics in OpenSim's generalized coordinates ([`crate::dynamics`]),
    /// the trapezoidal rule with implicit damping and stiffness and adaptive halving
    /// (`integrate_stage`): second order.
    #[default]
    Tfa,
    /// rapier3d-f64's reduced-coordinate multibody ([`crate::multibody`]): symplectic Euler with
    /// implicit Coriolis terms and implicit joint springs/dampers (`rapier_stage`): first order.
    Rapier,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            control_dt: 0.01,
            substeps: 5,
            dynamics: DynamicsBackend::Tfa,
            contact: ContactModel::PerSphere,
            step_tolerance: DEFAULT_STEP_TOLERANCE,
            step: StepScheme::Dyadic,
        }
    }
}

/// A state to reset to: every model coordinate's value and speed (model coordinate order; rad, m,
/// rad/s, m/s). Locked coordinates are taken from the model whatever is given here. Muscle and
/// actuator activations start at their model defaults and fibre lengths at equilibrium
/// (OpenSim `initSystem` + `equilibrateMuscles`).
#[derive(Debug, Clone, PartialEq)]
pub struct InitialState {
    /// Coordinate values.
    pub coordinates: Vec<f64>,
    /// Coordinate speeds.
    pub speeds: Vec<f64>,
}

impl InitialState {
    /// The model's default pose and speeds.
    pub fn default_for(model: &Model) -> InitialState {
        InitialState {
            coordinates: model.coordinates.iter().map(|c| c.default_value).collect(),
            speeds: model.coordinates.iter().map(|c| c.default_speed).collect(),
        }
    }
}

/// Outcome of one control step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepStatus {
    /// The state is finite.
    Ok,
    /// The state became non-finite (diverged); the simulator must be reset before stepping again.
    NonFinite,
}

/// Errors of construction, reset and bad input (never a panic).
#[derive(Debug, Clone, PartialEq)]
pub enum SimError {
    /// The model cannot be simulated (a joint rapier cannot represent, bad muscle parameters, …).
    Model(String),
    /// A [`SimConfig`] value is out of range.
    Settings(String),
    /// A vector has the wrong length.
    Dimension {
        /// What was given.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        actual: usize,
    },
    /// A control is NaN or infinite.
    NonFiniteControl {
        /// Actuator name.
        actuator: String,
    },
    /// An initial coordinate or speed is not finite.
    NonFiniteInitialState {
        /// Coordinate name.
        coordinate: String,
    },
    /// Muscle equilibrium failed at reset.
    Equilibrium {
        /// Muscle name.
        muscle: String,
        /// Why.
        reason: String,
    },
    /// `step` was called after a non-finite state without a reset.
    NeedsReset,
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Model(reason) => write!(f, "model cannot be simulated: {reason}"),
            SimError::Settings(problem) => write!(f, "simulator settings: {problem}"),
            SimError::Dimension {
                what,
                expected,
                actual,
            } => write!(f, "{what}: expected {expected} values, got {actual}"),
            SimError::NonFiniteControl { actuator } => {
                write!(
                    f,
                    "control of `{actuator}` is not finite (expected a number)"
                )
            }
            SimError::NonFiniteInitialState { coordinate } => {
                write!(f, "initial value or speed of `{coordinate}` is not finite")
            }
            SimError::Equilibrium { muscle, reason } => {
                write!(f, "muscle `{muscle}`: fibre equilibrium failed: {reason}")
            }
            SimError::NeedsReset => write!(f, "the state diverged; call reset before stepping"),
        }
    }
}

impl std::error::Error for SimError {}

/// One simulated model: static plan (shared), rapier world (rapier backend) and mutable data.
pub struct Sim {
    plan: Arc<SimPlan>,
    world: Option<MultibodyWorld>,
    data: SimData,
    diverged: bool,
}

impl Sim {
    /// Builds the simulator for `model` (validates that rapier can represent it).
    pub fn new(model: Arc<Model>, config: SimConfig) -> Result<Sim, SimError> {
        let plan = Arc::new(SimPlan::new(model, config)?);
        Ok(Sim::from_plan(plan))
    }

    /// A simulator sharing an existing plan (cheap; for vectorised environments).
    pub fn from_plan(plan: Arc<SimPlan>) -> Sim {
        // (`reset` below builds the rapier world of the rapier backend.)
        let world = None;
        let data = SimData::new(&plan);
        let mut sim = Sim {
            plan,
            world,
            data,
            diverged: false,
        };
        let init = InitialState::default_for(&sim.plan.model);
        // The model's default state always equilibrates (validated models); a failure here is reported
        // by the first explicit reset.
        let _ = sim.reset(&init);
        sim
    }

    /// The static plan (model, layout, compiled muscles).
    pub fn plan(&self) -> &Arc<SimPlan> {
        &self.plan
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.plan.model
    }

    /// Resets to `init`: coordinates and speeds as given (locked ones at their values), muscle and
    /// actuator activations at the model defaults, fibre lengths at equilibrium, time 0.
    pub fn reset(&mut self, init: &InitialState) -> Result<(), SimError> {
        let n = self.plan.model.coordinates.len();
        for (what, v) in [
            ("initial coordinates", &init.coordinates),
            ("initial speeds", &init.speeds),
        ] {
            if v.len() != n {
                return Err(SimError::Dimension {
                    what,
                    expected: n,
                    actual: v.len(),
                });
            }
        }
        for (c, coordinate) in self.plan.model.coordinates.iter().enumerate() {
            if !(init.coordinates[c].is_finite() && init.speeds[c].is_finite()) {
                return Err(SimError::NonFiniteInitialState {
                    coordinate: coordinate.name.clone(),
                });
            }
        }
        match &self.plan.backend {
            BackendPlan::JointSpace => integrate_stage::reset(&self.plan, &mut self.data, init)?,
            BackendPlan::Rapier(rapier) => {
                // A fresh rapier world: rapier's joint coordinates are set by displacements from their
                // current values, so reusing the world would make a reset depend (by round-off) on the
                // episode before.
                let world = self.world.insert(MultibodyWorld::new(
                    &self.plan.model,
                    &rapier.layout,
                    self.plan.substep(),
                ));
                rapier_stage::reset(&self.plan, rapier, world, &mut self.data, init)?;
            }
        }
        self.data.hold_step_means();
        self.diverged = false;
        Ok(())
    }

    /// Advances one control step with `controls` (one per entry of [`SimPlan::control_names`]: the
    /// muscles' excitations, then the coordinate actuators' controls) held constant.
    ///
    /// Controls outside `[min_control, max_control]` are clamped to it (OpenSim's actuators clamp
    /// their controls the same way); a NaN or infinite control is an error and nothing is stepped.
    pub fn step(&mut self, controls: &[f64]) -> Result<StepStatus, SimError> {
        if self.diverged {
            return Err(SimError::NeedsReset);
        }
        self.set_controls(controls)?;
        let plan = &self.plan;
        match (&plan.backend, &mut self.world) {
            (BackendPlan::JointSpace, _) => {
                integrate_stage::control_step(plan, &mut self.data);
                integrate_stage::report(plan, &mut self.data);
            }
            (BackendPlan::Rapier(rapier), Some(world)) => {
                self.data.begin_step_means();
                for _ in 0..plan.config.substeps {
                    rapier_stage::substep(plan, rapier, world, &mut self.data);
                }
                self.data.finish_step_means(plan.config.control_dt);
            }
            // The world is built by the first reset (`from_plan` tries one): none yet, none to step.
            (BackendPlan::Rapier(_), None) => return Err(SimError::NeedsReset),
        }
        self.data.time += plan.config.control_dt;
        if self.data.is_finite() {
            Ok(StepStatus::Ok)
        } else {
            self.diverged = true;
            Ok(StepStatus::NonFinite)
        }
    }

    fn set_controls(&mut self, controls: &[f64]) -> Result<(), SimError> {
        let plan = &self.plan;
        let n = plan.n_controls();
        if controls.len() != n {
            return Err(SimError::Dimension {
                what: "controls",
                expected: n,
                actual: controls.len(),
            });
        }
        for (k, &u) in controls.iter().enumerate() {
            if !u.is_finite() {
                return Err(SimError::NonFiniteControl {
                    actuator: plan.control_names()[k].clone(),
                });
            }
        }
        let n_muscles = plan.model.muscles.len();
        for (m, muscle) in plan.model.muscles.iter().enumerate() {
            self.data.excitations[m] = controls[m].clamp(muscle.min_control, muscle.max_control);
        }
        for (a, actuator) in plan.model.actuators.iter().enumerate() {
            let p = &actuator.params;
            self.data.actuators[a].control =
                controls[n_muscles + a].clamp(p.min_control, p.max_control);
        }
        Ok(())
    }

    /// Everything that changes (time, coordinates, muscles, actuators, contact).
    pub fn data(&self) -> &SimData {
        &self.data
    }

    /// A complete copy of the state (see [`SimSnapshot`]).
    pub fn snapshot(&self) -> SimSnapshot {
        let d = &self.data;
        let rapier = self.world.as_ref().map(|world| {
            let (root_translation, root_rotation, hinge_angles, generalized_velocity) =
                world.raw_state();
            RapierSnapshot {
                root_translation,
                root_rotation,
                hinge_angles,
                generalized_velocity,
                hinge_frames: world.hinge_parent_frames(),
            }
        });
        SimSnapshot {
            time: d.time,
            coordinates: d.q.clone(),
            speeds: d.qdot.clone(),
            qdot_half: d.qdot_half.clone(),
            qddot: d.qddot.clone(),
            rapier,
            excitations: d.excitations.clone(),
            activations: d.activations.clone(),
            fibre_lengths: d.fibre_lengths.clone(),
            actuator_controls: d.actuators.iter().map(|a| a.control).collect(),
            actuator_activations: d.actuators.iter().map(|a| a.activation).collect(),
            diverged: self.diverged,
            halving_hint: d.halving_hint,
        }
    }

    /// Restores a state taken by [`Sim::snapshot`] of a simulator of the same plan; the run then continues
    /// bit-identically to the one the snapshot was taken from.
    pub fn restore(&mut self, snapshot: &SimSnapshot) -> Result<(), SimError> {
        let model = &self.plan.model;
        let checks = [
            (
                "snapshot coordinates",
                snapshot.coordinates.len(),
                model.coordinates.len(),
            ),
            (
                "snapshot speeds",
                snapshot.speeds.len(),
                model.coordinates.len(),
            ),
            (
                "snapshot qdot_half",
                snapshot.qdot_half.len(),
                model.coordinates.len(),
            ),
            (
                "snapshot qddot",
                snapshot.qddot.len(),
                model.coordinates.len(),
            ),
            (
                "snapshot activations",
                snapshot.activations.len(),
                model.muscles.len(),
            ),
            (
                "snapshot excitations",
                snapshot.excitations.len(),
                model.muscles.len(),
            ),
            (
                "snapshot fibre lengths",
                snapshot.fibre_lengths.len(),
                model.muscles.len(),
            ),
            (
                "snapshot actuator controls",
                snapshot.actuator_controls.len(),
                model.actuators.len(),
            ),
            (
                "snapshot actuator activations",
                snapshot.actuator_activations.len(),
                model.actuators.len(),
            ),
        ];
        for (what, actual, expected) in checks {
            if actual != expected {
                return Err(SimError::Dimension {
                    what,
                    expected,
                    actual,
                });
            }
        }
        match (&snapshot.rapier, &self.plan.backend) {
            (None, BackendPlan::JointSpace) => {
                integrate_stage::restore(&self.plan, &mut self.data, snapshot);
            }
            (Some(rapier), BackendPlan::Rapier(rapier_plan)) => {
                let layout = &rapier_plan.layout;
                let mut world = MultibodyWorld::new(model, layout, self.plan.substep());
                for (what, actual, expected) in [
                    (
                        "snapshot generalized velocity",
                        rapier.generalized_velocity.len(),
                        world.multibody().ndofs(),
                    ),
                    (
                        "snapshot hinge angles",
                        rapier.hinge_angles.len(),
                        layout.links.len(),
                    ),
                    (
                        "snapshot hinge frames",
                        rapier.hinge_frames.len(),
                        layout.links.len(),
                    ),
                ] {
                    if actual != expected {
                        return Err(SimError::Dimension {
                            what,
                            expected,
                            actual,
                        });
                    }
                }
                world.set_hinge_parent_frames(&rapier.hinge_frames);
                world.set_raw_state(
                    rapier.root_translation,
                    rapier.root_rotation,
                    &rapier.hinge_angles,
                    &rapier.generalized_velocity,
                );
                let world = self.world.insert(world);
                rapier_stage::restore(&self.plan, rapier_plan, world, &mut self.data, snapshot);
            }
            (_, _) => {
                let backend = self.plan.config.dynamics;
                return Err(SimError::Model(format!(
                    "the snapshot was taken with another dynamics backend than this simulator's \
                     ({backend:?})"
                )));
            }
        }
        self.data.hold_step_means();
        self.diverged = snapshot.diverged;
        Ok(())
    }

    /// The rapier world (rapier backend only; for advanced inspection).
    pub fn world(&self) -> Option<&MultibodyWorld> {
        self.world.as_ref()
    }
}
