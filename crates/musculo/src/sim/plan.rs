//! The static part of a simulation, built once per model and shared (`Arc`) by every environment:
//! OpenSim kinematics, joint-space dynamics and path geometry, compiled muscles, the contact pairs,
//! and with the rapier backend the rapier layout.

use std::sync::Arc;

use nalgebra::Vector3;

use super::{DynamicsBackend, SimConfig, SimError};
use crate::dynamics::{JointSpaceDynamics, PartialRows};
use crate::forces::CoordinateLimitParams;
use crate::forces::contact::{HalfSpace, HuntCrossleyContact};
use crate::geometry::PathGeometry;
use crate::kinematics::{Kinematics, Pose};
use crate::model::{BodyIndex, ContactShape, CoordinateIndex, Model};
use crate::multibody::layout::LinkIndex;
use crate::multibody::{CoordinateDof, MultibodyLayout};
use crate::muscle::ThelenMuscle;

/// A contact sphere paired with a ground half-space.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSphere {
    /// OpenSim geometry name (`r_heel`, …).
    pub name: String,
    /// OpenSim body carrying the sphere.
    pub body: BodyIndex,
    /// Sphere centre in the body frame (m).
    pub centre_in_body: Vector3<f64>,
    /// Radius (m).
    pub radius: f64,
    /// The ground half-space (ground frame).
    pub half_space: HalfSpace,
    /// Combined Hunt–Crossley parameters of the pair (both surfaces carry the same parameters, as
    /// OpenSim assigns one `ContactParameters` to all the geometry it lists).
    pub contact: HuntCrossleyContact,
    /// Index of the foot (HuntCrossleyForce) in [`SimPlan::feet`].
    pub foot: usize,
}

/// A coordinate limit force.
#[derive(Debug, Clone, PartialEq)]
pub struct CoordinateLimit {
    /// Coordinate.
    pub coordinate: CoordinateIndex,
    /// Parameters (SI).
    pub params: CoordinateLimitParams,
}

/// What each dynamics backend needs beyond the shared plan.
#[derive(Debug, Clone)]
pub enum BackendPlan {
    /// tfa's joint-space dynamics: everything it needs is [`SimPlan::dynamics`] (always built).
    JointSpace,
    /// rapier3d-f64's multibody: how the model maps onto it (boxed: the default backend's plan
    /// should not carry its size).
    Rapier(Box<RapierPlan>),
}

/// The rapier backend's static data: how the model maps onto rapier's multibody.
#[derive(Debug, Clone)]
pub struct RapierPlan {
    /// OpenSim joints → rapier links.
    pub layout: MultibodyLayout,
    /// Hinge link of every actuator's coordinate (model actuator order).
    pub actuator_links: Vec<LinkIndex>,
    /// rapier link carrying each contact sphere (order of [`SimPlan::spheres`]).
    pub sphere_links: Vec<LinkIndex>,
    /// Hinge link of each coordinate that is a hinge DOF (`None` otherwise).
    pub hinge_of: Vec<Option<LinkIndex>>,
    /// Index into [`SimPlan::limits`] of the limit force on each coordinate (`None` if none).
    pub limit_of: Vec<Option<usize>>,
}

/// Everything static about a simulation.
#[derive(Debug, Clone)]
pub struct SimPlan {
    /// The model.
    pub model: Arc<Model>,
    /// Settings.
    pub config: SimConfig,
    /// OpenSim-exact forward kinematics.
    pub kinematics: Kinematics,
    /// Muscle path geometry.
    pub paths: PathGeometry,
    /// Joint-space dynamics (tfa backend; always built).
    pub dynamics: JointSpaceDynamics,
    /// Compiled muscles (model order).
    pub muscles: Vec<ThelenMuscle>,
    /// Coordinate limit forces (model order).
    pub limits: Vec<CoordinateLimit>,
    /// Contact spheres.
    pub spheres: Vec<ContactSphere>,
    /// HuntCrossleyForce names (one "foot" each, model order).
    pub feet: Vec<String>,
    /// The dynamics backend's own static data (the variant follows [`SimConfig::dynamics`]).
    pub backend: BackendPlan,
    /// The split of the free coordinates into body and prosthesis for
    /// [`super::StepScheme::Multirate`] (always built).
    pub multirate: MultiratePlan,
    control_names: Vec<String>,
}

impl SimPlan {
    /// Builds the plan; fails with a named reason if the model uses something the simulator lacks.
    pub fn new(model: Arc<Model>, config: SimConfig) -> Result<SimPlan, SimError> {
        config.validate()?;
        let kinematics = Kinematics::new(&model).map_err(|e| SimError::Model(e.to_string()))?;
        let paths =
            PathGeometry::new(&model, &kinematics).map_err(|e| SimError::Model(e.to_string()))?;
        let muscles = model
            .muscles
            .iter()
            .map(|m| {
                ThelenMuscle::new(m.params)
                    .map_err(|e| SimError::Model(format!("muscle `{}`: {e}", m.name)))
            })
            .collect::<Result<Vec<_>, _>>()?;
        let limits: Vec<CoordinateLimit> = model
            .limit_forces
            .iter()
            .map(|l| CoordinateLimit {
                coordinate: l.coordinate,
                params: l.params,
            })
            .collect();
        let mut limit_of = vec![None; model.coordinates.len()];
        for (k, limit) in limits.iter().enumerate() {
            if limit_of[limit.coordinate].is_some() {
                return Err(SimError::Model(format!(
                    "two coordinate limit forces act on `{}` (one is supported)",
                    model.coordinates[limit.coordinate].name
                )));
            }
            limit_of[limit.coordinate] = Some(k);
        }
        let (spheres, feet) = contact_spheres(&model)?;
        let backend = match config.dynamics {
            DynamicsBackend::Tfa => BackendPlan::JointSpace,
            DynamicsBackend::Rapier => {
                BackendPlan::Rapier(Box::new(RapierPlan::new(&model, &spheres, limit_of)?))
            }
        };
        let control_names = model
            .muscles
            .iter()
            .map(|m| m.name.clone())
            .chain(model.actuators.iter().map(|a| a.name.clone()))
            .collect();
        let dynamics = JointSpaceDynamics::new(&model, &kinematics);
        let multirate = MultiratePlan::new(&model, &kinematics, &dynamics, &limits);
        Ok(SimPlan {
            multirate,
            dynamics,
            model,
            config,
            kinematics,
            paths,
            muscles,
            limits,
            spheres,
            feet,
            backend,
            control_names,
        })
    }

    /// Substep length h = control_dt / substeps (s).
    pub fn substep(&self) -> f64 {
        self.config.control_dt / self.config.substeps as f64
    }

    /// Names of the controls `Sim::step` takes: the muscles (model order), then the coordinate
    /// actuators (model order).
    pub fn control_names(&self) -> &[String] {
        &self.control_names
    }

    /// Number of controls.
    pub fn n_controls(&self) -> usize {
        self.control_names.len()
    }
}

/// The free coordinates [`super::StepScheme::Multirate`] sub-cycles ("fast": the prosthesis) and the
/// rest ("body").
///
/// A free coordinate is fast when a coordinate actuator drives it and no muscle's path can depend on
/// it: it moves none of the bodies any muscle's path points are on (so no path length, moment arm or
/// muscle force changes with it) and no conditional or moving path point reads it. In the thesis model
/// these are `knee_angle_l` and `ankle_angle_l`, the prosthetic knee and ankle.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiratePlan {
    /// Fast coordinates (model order).
    pub fast_coordinates: Vec<CoordinateIndex>,
    /// Per free coordinate (order of `JointSpaceDynamics::free_coordinates`), whether it is fast.
    pub is_fast: Vec<bool>,
    /// Free indices of the fast coordinates.
    pub fast_free: Vec<usize>,
    /// Body (non-fast) free coordinates (model order).
    pub body_coordinates: Vec<CoordinateIndex>,
    /// Actuators driving a fast coordinate (model actuator order).
    pub fast_actuators: Vec<usize>,
    /// Indices into [`SimPlan::limits`] of the limit forces on fast coordinates.
    pub fast_limits: Vec<usize>,
    /// The fast coordinates' rows of the joint-space equations (`None` without fast coordinates or
    /// without a composite layout): what a prosthesis sub-piece evaluates.
    pub fast_rows: Option<PartialRows>,
}

impl MultiratePlan {
    fn new(
        model: &Model,
        kinematics: &Kinematics,
        dynamics: &JointSpaceDynamics,
        limits: &[CoordinateLimit],
    ) -> MultiratePlan {
        let n = model.coordinates.len();
        let mut muscle_dependent = vec![false; n];
        for muscle in &model.muscles {
            for point in &muscle.path {
                for &c in kinematics.body_coordinates(point.body) {
                    muscle_dependent[c] = true;
                }
                match &point.kind {
                    crate::model::PathPointKind::Fixed { .. } => {}
                    crate::model::PathPointKind::Conditional { coordinate, .. } => {
                        muscle_dependent[*coordinate] = true;
                    }
                    crate::model::PathPointKind::Moving { components } => {
                        for component in components {
                            muscle_dependent[component.coordinate] = true;
                        }
                    }
                }
            }
        }
        let mut actuated = vec![false; n];
        for actuator in &model.actuators {
            actuated[actuator.coordinate] = true;
        }
        let free = dynamics.free_coordinates();
        let is_fast: Vec<bool> = free
            .iter()
            .map(|&c| actuated[c] && !muscle_dependent[c])
            .collect();
        let fast_coordinates: Vec<CoordinateIndex> = free
            .iter()
            .zip(&is_fast)
            .filter(|(_, fast)| **fast)
            .map(|(&c, _)| c)
            .collect();
        let is_fast_coordinate = |c: CoordinateIndex| fast_coordinates.contains(&c);
        let fast_free: Vec<usize> = (0..free.len()).filter(|&i| is_fast[i]).collect();
        MultiratePlan {
            fast_rows: (!fast_free.is_empty())
                .then(|| dynamics.partial_rows(kinematics, &fast_free))
                .flatten(),
            fast_free,
            body_coordinates: free
                .iter()
                .copied()
                .filter(|&c| !is_fast_coordinate(c))
                .collect(),
            fast_actuators: (0..model.actuators.len())
                .filter(|&a| is_fast_coordinate(model.actuators[a].coordinate))
                .collect(),
            fast_limits: (0..limits.len())
                .filter(|&k| is_fast_coordinate(limits[k].coordinate))
                .collect(),
            is_fast,
            fast_coordinates,
        }
    }
}

/// Every sphere–half-space pair of the model's HuntCrossleyForces, and the forces' names (feet).
pub(crate) fn contact_spheres(
    model: &Model,
) -> Result<(Vec<ContactSphere>, Vec<String>), SimError> {
    let mut spheres = Vec::new();
    let mut feet = Vec::new();
    // (The contact stage keeps one bit per foot.)
    if model.contact_forces.len() > 64 {
        return Err(SimError::Model(format!(
            "{} HuntCrossleyForces: at most 64 are supported",
            model.contact_forces.len()
        )));
    }
    for force in &model.contact_forces {
        let foot = feet.len();
        feet.push(force.name.clone());
        for contact in &force.contacts {
            let planes: Vec<_> = contact
                .geometry
                .iter()
                .map(|&g| &model.contact_geometry[g])
                .filter(|g| matches!(g.shape, ContactShape::HalfSpace))
                .collect();
            for &g in &contact.geometry {
                let geometry = &model.contact_geometry[g];
                let ContactShape::Sphere { radius } = geometry.shape else {
                    continue;
                };
                for plane in &planes {
                    if plane.body != 0 {
                        return Err(SimError::Model(format!(
                            "contact `{}`: half-space `{}` must be on ground",
                            force.name, plane.name
                        )));
                    }
                    if geometry.body == 0 {
                        return Err(SimError::Model(format!(
                            "contact sphere `{}` is on ground",
                            geometry.name
                        )));
                    }
                    let frame = Pose::from_offset_frame(&plane.frame);
                    let sphere_frame = Pose::from_offset_frame(&geometry.frame);
                    let pair = HuntCrossleyContact::same_material(&contact.params)
                        .map_err(|e| SimError::Model(format!("contact `{}`: {e}", force.name)))?;
                    // Simbody's half-space occupies x > 0 of its frame: outward normal −X.
                    let normal = -(frame.rotation * Vector3::x());
                    spheres.push(ContactSphere {
                        name: geometry.name.clone(),
                        body: geometry.body,
                        centre_in_body: sphere_frame.translation,
                        radius,
                        half_space: HalfSpace {
                            point: frame.translation.into(),
                            normal: normal.into(),
                        },
                        contact: pair,
                        foot,
                    });
                }
            }
        }
    }
    Ok((spheres, feet))
}

impl RapierPlan {
    /// Maps the model onto rapier's multibody; fails with a named reason where rapier cannot represent
    /// it (actuators and limits must act on hinge degrees of freedom).
    fn new(
        model: &Model,
        spheres: &[ContactSphere],
        limit_of: Vec<Option<usize>>,
    ) -> Result<RapierPlan, SimError> {
        let layout = MultibodyLayout::new(model).map_err(|e| SimError::Model(e.to_string()))?;
        let hinge_of: Vec<Option<LinkIndex>> = layout
            .coordinates
            .iter()
            .map(|dof| match dof {
                CoordinateDof::Hinge(link) => Some(*link),
                _ => None,
            })
            .collect();
        let hinge = |c: CoordinateIndex, what: &str| {
            hinge_of[c].ok_or_else(|| {
                SimError::Model(format!(
                    "{what} acts on `{}`, which is not a hinge degree of freedom",
                    model.coordinates[c].name
                ))
            })
        };
        let actuator_links = model
            .actuators
            .iter()
            .map(|a| hinge(a.coordinate, &format!("actuator `{}`", a.name)))
            .collect::<Result<Vec<_>, _>>()?;
        for l in &model.limit_forces {
            hinge(l.coordinate, &format!("limit force `{}`", l.name))?;
        }
        let sphere_links = spheres
            .iter()
            .map(|s| {
                layout.bodies[s.body].link.ok_or_else(|| {
                    SimError::Model(format!("contact sphere `{}` is on ground", s.name))
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(RapierPlan {
            layout,
            actuator_links,
            sphere_links,
            hinge_of,
            limit_of,
        })
    }
}
