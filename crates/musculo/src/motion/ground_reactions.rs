//! Ground reactions for OpenSim: each foot's contact force as the force, centre of pressure and free
//! torque of an OpenSim `ExternalForce`, written as an external-loads motion file (`.mot`) with its
//! `ExternalLoads` XML — what OpenSim's Inverse Dynamics, Static Optimization and CMC tools read
//! next to a coordinates `.mot`.
//!
//! One external force per foot (`HuntCrossleyForce`) and rigid body group: a foot's spheres on bodies
//! joined by `WeldJoint`s (the thesis model's right foot: `calcn_r` and `toes_r`) are one force applied
//! to the group's body nearest the root that carries a sphere (`calcn_r`), which is exact for a weld;
//! spheres on bodies that move against each other get one force each (`<foot>_<body>`).
//!
//! For the spheres' forces F_i at their contact points p_i (ground frame, from the simulator), with
//! F = Σ F_i and M = Σ (p_i − r₀) × F_i about the ground plane's point r₀ (normal n), the centre of
//! pressure on the plane and the free torque about n are
//!
//! ```text
//! F_n = n·F,   s = n × M / F_n,   CoP = r₀ + s,   τ = n·M − n·(s × F),   torque = τ n
//! ```
//!
//! so that F at the CoP plus the torque has the spheres' resultant moment (Winter, *Biomechanics and
//! Motor Control of Human Movement*, 4th ed., §5.3; OpenSim's `ExternalForce` reads the point and the
//! torque in ground). Where the foot carries no normal load (F_n ≤ 0, in swing) force and torque are
//! zero and a recording's point stays under the foot (its spheres' centres projected onto the plane):
//! OpenSim splines the point between rows, and a point at the origin in swing would move part of a
//! touchdown's force metres away from the foot.
//!
//! A recording ([`GroundReactionRecorder`]) writes, after the initial instant, each control step's
//! *mean* force and moment (`SimData::sphere_step_means`, the trapezoidal rule over the integrator's
//! pieces) at the step's middle: one sample per 10 ms of a foot's impact is no measure of its
//! impulse (the instantaneous samples of a walking episode overstate the mean vertical force by
//! ≈ 6 % of the body weight), a force plate's signal averaged to the motion's rate is. The last row is
//! the instantaneous reactions at the last control step's end, so the loads span the coordinates'
//! whole time range (OpenSim's tools read the loads at every time of the motion).

use std::fmt::Write as _;

use nalgebra::Vector3;

use crate::model::{BodyIndex, JointKind, Model};
use crate::sim::{SimData, SimPlan};

/// One OpenSim `ExternalForce`: a group of a foot's contact spheres on rigidly joined bodies.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalForceGroup {
    /// The `ExternalForce` name and the prefix of its columns: the foot's force name (`foot_r`), or
    /// `<foot>_<body>` where the foot has several groups.
    pub name: String,
    /// The body it is applied to (OpenSim name).
    pub body: String,
    /// Its spheres (indices in [`SimPlan::spheres`]).
    pub spheres: Vec<usize>,
    /// Its spheres' bodies and centres in their body frames.
    centres: Vec<(BodyIndex, Vector3<f64>)>,
}

/// The external forces of a model's feet and the ground plane they act in.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundReactionPlan {
    /// One per foot and rigid group, in the plan's foot order.
    pub groups: Vec<ExternalForceGroup>,
    plane_point: Vector3<f64>,
    normal: Vector3<f64>,
}

/// Force (N), centre of pressure (m) and free torque (N·m) of one external force, ground frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GroundReaction {
    /// Resultant force on the foot.
    pub force: [f64; 3],
    /// Centre of pressure on the ground plane.
    pub point: [f64; 3],
    /// Free torque (along the plane's normal).
    pub torque: [f64; 3],
}

impl GroundReactionPlan {
    /// The external forces of `plan`'s feet. Fails where the model has no contact sphere or where the
    /// spheres do not share one ground plane (a point on it and its normal).
    pub fn new(plan: &SimPlan) -> Result<GroundReactionPlan, String> {
        let model = &plan.model;
        let first = plan.spheres.first().ok_or_else(|| {
            format!(
                "model `{}`: no contact sphere, so no ground reactions",
                model.name
            )
        })?;
        let (plane_point, normal) = (
            Vector3::from(first.half_space.point),
            Vector3::from(first.half_space.normal),
        );
        for sphere in &plan.spheres {
            let n = Vector3::from(sphere.half_space.normal);
            let p = Vector3::from(sphere.half_space.point);
            if (n - normal).norm() > 1e-12 || (p - plane_point).dot(&normal).abs() > 1e-12 {
                return Err(format!(
                    "model `{}`: contact sphere `{}` touches another plane than `{}` (ground reactions \
                     are written for one ground plane)",
                    model.name, sphere.name, first.name
                ));
            }
        }
        let mut groups = Vec::new();
        for (foot_index, foot) in plan.feet.iter().enumerate() {
            // (rigid root, spheres) in first-appearance order.
            let mut by_root: Vec<(BodyIndex, Vec<usize>)> = Vec::new();
            for (i, sphere) in plan.spheres.iter().enumerate() {
                if sphere.foot != foot_index {
                    continue;
                }
                let root = rigid_root(model, sphere.body);
                match by_root.iter_mut().find(|(r, _)| *r == root) {
                    Some((_, spheres)) => spheres.push(i),
                    None => by_root.push((root, vec![i])),
                }
            }
            let several = by_root.len() > 1;
            for (_, spheres) in by_root {
                let bodies: Vec<BodyIndex> =
                    spheres.iter().map(|&i| plan.spheres[i].body).collect();
                // The sphere body every other one of the group hangs from (a weld chain has one).
                let body = *bodies
                    .iter()
                    .find(|&&b| bodies.iter().all(|&o| is_ancestor_or_self(model, b, o)))
                    .unwrap_or(&bodies[0]);
                let body = model.bodies[body].name.clone();
                let name = if several {
                    format!("{foot}_{body}")
                } else {
                    foot.clone()
                };
                let centres = spheres
                    .iter()
                    .map(|&i| (plan.spheres[i].body, plan.spheres[i].centre_in_body))
                    .collect();
                groups.push(ExternalForceGroup {
                    name,
                    body,
                    spheres,
                    centres,
                });
            }
        }
        Ok(GroundReactionPlan {
            groups,
            plane_point,
            normal,
        })
    }

    /// Each group's reaction from the spheres' forces and contact points at one instant
    /// (`SimData::sphere_forces`).
    pub fn reactions(&self, sphere_forces: &[(Vector3<f64>, Vector3<f64>)]) -> Vec<GroundReaction> {
        let moments: Vec<(Vector3<f64>, Vector3<f64>)> = sphere_forces
            .iter()
            .map(|(f, p)| (*f, p.cross(f)))
            .collect();
        self.mean_reactions(&moments)
    }

    /// Each group's reaction from the spheres' forces and moments about the ground origin, e.g. their
    /// means over a control step (`SimData::sphere_step_means`): the mean force at the CoP of the
    /// mean moment, so that the file's force has the step's impulse and angular impulse.
    pub fn mean_reactions(
        &self,
        forces_and_moments: &[(Vector3<f64>, Vector3<f64>)],
    ) -> Vec<GroundReaction> {
        self.groups
            .iter()
            .map(|g| {
                let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
                for &i in &g.spheres {
                    let (f, m) = &forces_and_moments[i];
                    force += f;
                    moment += m;
                }
                // about the plane's point r₀: M − r₀ × F
                let moment = moment - self.plane_point.cross(&force);
                self.reaction(&force, &moment)
            })
            .collect()
    }

    /// [`Self::reactions`] at the simulator's current state, the point of an unloaded foot under it
    /// ([`Self::set_unloaded_points`]): what a recording writes at an instant.
    pub fn reactions_at(&self, data: &SimData) -> Vec<GroundReaction> {
        let mut reactions = self.reactions(&data.sphere_forces);
        self.set_unloaded_points(data, &mut reactions);
        reactions
    }

    /// [`Self::mean_reactions`] of the control step just taken (`SimData::sphere_step_means`), the
    /// point of a foot unloaded over the whole step under it at the step's end.
    pub fn step_mean_reactions_at(&self, data: &SimData) -> Vec<GroundReaction> {
        let mut reactions = self.mean_reactions(&data.sphere_step_means);
        self.set_unloaded_points(data, &mut reactions);
        reactions
    }

    /// Gives each group without a normal load (force and torque zero) a point under the foot: the
    /// mean of its spheres' centres projected onto the ground plane. OpenSim reads the point through
    /// a spline over the rows, so a point that jumped to the origin in swing would place part of the
    /// next touchdown's force metres away from the foot; a point that follows the foot does not.
    pub fn set_unloaded_points(&self, data: &SimData, reactions: &mut [GroundReaction]) {
        for (g, r) in self.groups.iter().zip(reactions.iter_mut()) {
            if r.force != [0.0; 3] {
                continue;
            }
            let mean: Vector3<f64> = g
                .centres
                .iter()
                .map(|(body, centre)| data.kinematics.pose(*body).transform_point(centre))
                .sum::<Vector3<f64>>()
                / g.centres.len() as f64;
            let n = &self.normal;
            r.point = (mean - n.dot(&(mean - self.plane_point)) * n).into();
        }
    }

    /// The reaction of resultant `force` with `moment` about the plane's point (module doc).
    fn reaction(&self, force: &Vector3<f64>, moment: &Vector3<f64>) -> GroundReaction {
        let n = &self.normal;
        let normal_force = n.dot(force);
        if normal_force.is_nan() || normal_force <= 0.0 {
            return GroundReaction::default();
        }
        let s = n.cross(moment) / normal_force;
        let tau = n.dot(moment) - n.dot(&s.cross(force));
        GroundReaction {
            force: (*force).into(),
            point: (self.plane_point + s).into(),
            torque: (tau * n).into(),
        }
    }

    /// The column labels after `time`: per group `<name>_ground_force_v{x,y,z}`, `…_p{x,y,z}`,
    /// `<name>_ground_torque_{x,y,z}`.
    pub fn columns(&self) -> Vec<String> {
        let mut columns = Vec::new();
        for g in &self.groups {
            for kind in ["force_v", "force_p", "torque_"] {
                for axis in ["x", "y", "z"] {
                    columns.push(format!("{}_ground_{kind}{axis}", g.name));
                }
            }
        }
        columns
    }

    /// The `ExternalLoads` XML (OpenSim 4 document) for the external-loads file `datafile` (as it will
    /// be found from the XML's folder: OpenSim resolves it relative to the XML).
    pub fn external_loads_xml(&self, datafile: &str) -> String {
        let mut xml = String::from(
            "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>\n<OpenSimDocument Version=\"40000\">\n\
             \t<ExternalLoads name=\"externalloads\">\n\t\t<objects>\n",
        );
        for g in &self.groups {
            // Writing into a String cannot fail.
            let _ = write!(
                xml,
                "\t\t\t<ExternalForce name=\"{name}\">\n\
                 \t\t\t\t<applied_to_body>{body}</applied_to_body>\n\
                 \t\t\t\t<force_expressed_in_body>ground</force_expressed_in_body>\n\
                 \t\t\t\t<point_expressed_in_body>ground</point_expressed_in_body>\n\
                 \t\t\t\t<force_identifier>{name}_ground_force_v</force_identifier>\n\
                 \t\t\t\t<point_identifier>{name}_ground_force_p</point_identifier>\n\
                 \t\t\t\t<torque_identifier>{name}_ground_torque_</torque_identifier>\n\
                 \t\t\t\t<data_source_name>Unassigned</data_source_name>\n\
                 \t\t\t</ExternalForce>\n",
                name = xml_escape(&g.name),
                body = xml_escape(&g.body),
            );
        }
        let _ = write!(
            xml,
            "\t\t</objects>\n\t\t<groups />\n\t\t<datafile>{}</datafile>\n\t</ExternalLoads>\n\
             </OpenSimDocument>\n",
            xml_escape(datafile)
        );
        xml
    }
}

/// The body `body` is welded to that is nearest the root (itself if its joint moves).
fn rigid_root(model: &Model, mut body: BodyIndex) -> BodyIndex {
    while let Some(joint) = model.joints.iter().find(|j| j.child == body) {
        let rigid = joint.kind == JointKind::Weld
            || (!joint.coordinates.is_empty()
                && joint
                    .coordinates
                    .iter()
                    .all(|&c| model.coordinates[c].locked));
        if !rigid {
            break;
        }
        body = joint.parent;
    }
    body
}

/// Whether `ancestor` is `body` or on its path to the root.
fn is_ancestor_or_self(model: &Model, ancestor: BodyIndex, mut body: BodyIndex) -> bool {
    loop {
        if body == ancestor {
            return true;
        }
        match model.joints.iter().find(|j| j.child == body) {
            Some(joint) => body = joint.parent,
            None => return false,
        }
    }
}

/// A recording row's values: each group's force, point and torque.
#[cfg(test)]
fn row_values(reactions: &[GroundReaction]) -> Vec<f64> {
    let mut row = Vec::new();
    extend_row(&mut row, reactions);
    row
}

/// Appends a recording row's values (each group's force, point and torque) to `row`.
fn extend_row(row: &mut Vec<f64>, reactions: &[GroundReaction]) {
    row.extend(
        reactions
            .iter()
            .flat_map(|r| r.force.iter().chain(&r.point).chain(&r.torque).copied()),
    );
}

fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Collects the ground reactions of one continuous motion and writes them as an OpenSim
/// external-loads `.mot` (time + [`GroundReactionPlan::columns`]).
#[derive(Debug, Clone, Default)]
pub struct GroundReactionRecorder {
    time: Vec<f64>,
    values: Vec<f64>,
    /// The time of the closing row: the end of the last step ([`Self::push_step`]).
    closing_time: Option<f64>,
    /// The instantaneous reactions at that time, overwritten in place by each further step.
    closing_values: Vec<f64>,
}

impl GroundReactionRecorder {
    /// Appends the reactions at the simulator's current state, at `time`.
    pub fn push(&mut self, plan: &GroundReactionPlan, time: f64, data: &SimData) {
        self.push_reactions(time, &plan.reactions_at(data));
    }

    /// Appends the reactions of the control step of length `dt` just taken, which ended at `end`:
    /// the spheres' means over it (`SimData::sphere_step_means`) at its middle, `end − dt/2` (where
    /// a mean belongs), and the reactions at the current state as the closing row at `end`.
    pub fn push_step(&mut self, plan: &GroundReactionPlan, end: f64, dt: f64, data: &SimData) {
        self.push_reactions(end - 0.5 * dt, &plan.step_mean_reactions_at(data));
        self.closing_time = Some(end);
        self.closing_values.clear();
        extend_row(&mut self.closing_values, &plan.reactions_at(data));
    }

    fn push_reactions(&mut self, time: f64, reactions: &[GroundReaction]) {
        self.time.push(time);
        extend_row(&mut self.values, reactions);
    }

    /// Rows so far before the closing one: the initial instant and one per step.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether no row was pushed.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The `.mot` text (header `name`, `inDegrees=no`).
    pub fn mot_text(&self, plan: &GroundReactionPlan, name: &str) -> String {
        let columns = plan.columns();
        let closing = self
            .closing_time
            .as_ref()
            .map(|t| (t, self.closing_values.as_slice()));
        let rows: Vec<(&f64, &[f64])> = self
            .time
            .iter()
            .zip(self.values.chunks(columns.len().max(1)))
            .chain(closing)
            .collect();
        let mut text = String::new();
        let _ = writeln!(
            text,
            "{name}\nversion=1\nnRows={}\nnColumns={}\ninDegrees=no\nendheader",
            rows.len(),
            columns.len() + 1
        );
        text.push_str("time");
        for c in &columns {
            text.push('\t');
            text.push_str(c);
        }
        text.push('\n');
        for (t, row) in rows {
            let _ = write!(text, "{t}");
            for &v in row {
                // Shortest round-trip decimal; exponent notation for round-off-sized values
                // (Display would write 1e-16 with sixteen zeros).
                if v == 0.0 || v.abs() >= 1e-5 {
                    let _ = write!(text, "\t{v}");
                } else {
                    let _ = write!(text, "\t{v:e}");
                }
            }
            text.push('\n');
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    use crate::sim::{InitialState, Sim, SimConfig};

    fn thesis_sim() -> Sim {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let model = Model::load(root.join("models/tfa_amputee")).expect("thesis model");
        Sim::new(Arc::new(model), SimConfig::default()).expect("sim")
    }

    /// The thesis model reset to its default pose with the named coordinates set.
    fn sim_at(coordinates: &[(&str, f64)]) -> Sim {
        let mut sim = thesis_sim();
        let model = sim.plan().model.clone();
        let mut init = InitialState::default_for(&model);
        for &(name, value) in coordinates {
            init.coordinates[model.coordinate_index(name).unwrap()] = value;
        }
        sim.reset(&init).unwrap();
        sim
    }

    #[test]
    fn the_thesis_feet_are_two_external_forces_on_calcn_r_and_foot() {
        let sim = thesis_sim();
        let plan = GroundReactionPlan::new(sim.plan()).unwrap();
        let named: Vec<(&str, &str, usize)> = plan
            .groups
            .iter()
            .map(|g| (g.name.as_str(), g.body.as_str(), g.spheres.len()))
            .collect();
        assert_eq!(named, [("foot_r", "calcn_r", 3), ("foot_l", "foot", 3)]);
        let xml = plan.external_loads_xml("ep_grf.mot");
        assert!(xml.contains("<applied_to_body>calcn_r</applied_to_body>"));
        assert!(xml.contains("<force_identifier>foot_l_ground_force_v</force_identifier>"));
        assert!(xml.contains("<datafile>ep_grf.mot</datafile>"));
        assert_eq!(plan.columns().len(), 18);
        assert_eq!(plan.columns()[3], "foot_r_ground_force_px");
        assert_eq!(plan.columns()[17], "foot_l_ground_torque_z");
    }

    /// The force at the centre of pressure plus the free torque has the spheres' moment, the point
    /// lies on the plane and the torque along its normal; a foot in the air reads zeros.
    #[test]
    fn the_centre_of_pressure_reproduces_the_moment() {
        let sim = thesis_sim();
        let plan = GroundReactionPlan::new(sim.plan()).unwrap();
        let mut forces = vec![(Vector3::zeros(), Vector3::zeros()); sim.plan().spheres.len()];
        let right = &plan.groups[0].spheres;
        let loads = [
            (
                Vector3::new(30.0, 400.0, -12.0),
                Vector3::new(0.1, -0.004, 0.08),
            ),
            (
                Vector3::new(-8.0, 150.0, 5.0),
                Vector3::new(0.3, -0.002, 0.05),
            ),
            (
                Vector3::new(2.0, 90.0, 20.0),
                Vector3::new(0.31, -0.001, 0.11),
            ),
        ];
        for (&i, load) in right.iter().zip(loads) {
            forces[i] = load;
        }
        let reactions = plan.reactions(&forces);
        let r = reactions[0];
        let (force, point, torque) = (
            Vector3::from(r.force),
            Vector3::from(r.point),
            Vector3::from(r.torque),
        );
        let moment: Vector3<f64> = loads.iter().map(|(f, p)| p.cross(f)).sum();
        let rebuilt = point.cross(&force) + torque;
        assert!(
            (rebuilt - moment).norm() < 1e-9 * moment.norm(),
            "{rebuilt} vs {moment}"
        );
        // (the model's ground normal is +Y up to round-off of its half-space orientation)
        assert!(point.y.abs() < 1e-12, "{point}");
        assert!(
            torque.x.abs().max(torque.z.abs()) < 1e-12 * torque.norm().max(1.0),
            "{torque}"
        );
        assert!((0.1..0.31).contains(&point.x), "{point}");
        assert_eq!(reactions[1], GroundReaction::default());
    }

    /// In the air a foot's recorded point follows it on the ground plane (force and torque zero).
    #[test]
    fn an_unloaded_foot_keeps_its_point_under_it() {
        let sim = sim_at(&[("pelvis_ty", 1.5), ("pelvis_tx", 2.0)]);
        let plan = GroundReactionPlan::new(sim.plan()).unwrap();
        for r in plan.reactions_at(sim.data()) {
            assert_eq!((r.force, r.torque), ([0.0; 3], [0.0; 3]));
            assert!((1.8..2.3).contains(&r.point[0]), "{:?}", r.point);
            assert!(
                r.point[1].abs() < 1e-12 && r.point[2].abs() < 0.2,
                "{:?}",
                r.point
            );
        }
    }

    /// Standing at the model's default pose dropped onto the ground: after settling, the two feet
    /// carry the body weight, each centre of pressure lies under its own foot.
    #[test]
    fn a_standing_model_carries_its_weight_under_its_feet() {
        let mut sim = sim_at(&[("pelvis_ty", 0.94)]);
        let model = sim.plan().model.clone();
        let controls = vec![0.05; sim.plan().n_controls()];
        for _ in 0..30 {
            sim.step(&controls).unwrap();
        }
        let plan = GroundReactionPlan::new(sim.plan()).unwrap();
        let reactions = plan.reactions(&sim.data().sphere_forces);
        let vertical: f64 = reactions.iter().map(|r| r.force[1]).sum();
        let weight = model.total_mass() * 9.80665;
        assert!(
            (0.5..2.0).contains(&(vertical / weight)),
            "{vertical} N vs {weight} N"
        );
        for (g, r) in plan.groups.iter().zip(&reactions) {
            let spheres: Vec<f64> = g
                .spheres
                .iter()
                .map(|&i| {
                    sim.data()
                        .kinematics
                        .pose(sim.plan().spheres[i].body)
                        .translation
                        .z
                })
                .collect();
            if r.force[1] > 0.0 {
                let (lo, hi) = spheres
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &z| {
                        (a.min(z), b.max(z))
                    });
                assert!(
                    (lo - 0.1..hi + 0.1).contains(&r.point[2]),
                    "{}: {:?}",
                    g.name,
                    r.point
                );
            }
        }
    }

    /// The body's linear momentum (kg·m/s, ground) at the simulator's current state.
    fn momentum(sim: &Sim) -> Vector3<f64> {
        let data = sim.data();
        sim.plan()
            .model
            .bodies
            .iter()
            .enumerate()
            .map(|(b, body)| {
                let pose = data.kinematics.pose(b);
                let com = pose.translation + pose.rotation * Vector3::from(body.mass_center);
                body.mass * data.body_velocities[b].point_velocity(&pose.translation, &com)
            })
            .sum()
    }

    /// The step means carry the ground's impulse: over half a second of a model dropped on its feet
    /// under varying excitations, Σ mean force × dt equals the change of the body's momentum minus
    /// gravity's impulse (Newton), to 0.5 % of m·g·T on every axis (the instantaneous samples: 1.6 %).
    #[test]
    fn step_means_carry_the_impulse() {
        let sim = sim_at(&[("pelvis_ty", 0.95)]);
        assert_step_means_carry_the_impulse(sim);
    }

    /// The same under the multirate step. Its means sample the body pieces only: the prosthesis
    /// sub-pieces refine the prosthesis one way (the body keeps its piece's end state), so the body's
    /// momentum follows the body pieces' forces (sampling the sub-pieces instead: 0.044 % against
    /// 0.025 % here).
    #[test]
    fn multirate_step_means_carry_the_impulse() {
        let model = thesis_sim().plan().model.clone();
        let config = SimConfig {
            step: crate::sim::StepScheme::Multirate,
            ..SimConfig::default()
        };
        let mut sim = Sim::new(model.clone(), config).expect("sim");
        let mut init = InitialState::default_for(&model);
        init.coordinates[model.coordinate_index("pelvis_ty").unwrap()] = 0.95;
        sim.reset(&init).unwrap();
        let sim = assert_step_means_carry_the_impulse(sim);
        assert!(
            sim.data().fast_pieces_evaluated > 0,
            "no prosthesis sub-piece"
        );
    }

    fn assert_step_means_carry_the_impulse(mut sim: Sim) -> Sim {
        let model = sim.plan().model.clone();
        let plan = GroundReactionPlan::new(sim.plan()).unwrap();
        let dt = sim.plan().config.control_dt;
        let start = momentum(&sim);
        let (mut from_means, mut from_instants) = (Vector3::zeros(), Vector3::zeros());
        let total = |r: &[GroundReaction]| -> Vector3<f64> {
            r.iter().map(|g| Vector3::from(g.force)).sum()
        };
        let mut last = total(&plan.reactions(&sim.data().sphere_forces));
        let steps = 50;
        for k in 0..steps {
            // A new excitation per step and control: an additive recurrence (golden ratio) in [0, 1).
            let controls: Vec<f64> = (0..sim.plan().n_controls())
                .map(|i| ((k * 17 + i) as f64 * 0.618_033_988_749_895).fract())
                .collect();
            sim.step(&controls).unwrap();
            from_means += dt * total(&plan.mean_reactions(&sim.data().sphere_step_means));
            let now = total(&plan.reactions(&sim.data().sphere_forces));
            from_instants += 0.5 * dt * (last + now);
            last = now;
        }
        let t = steps as f64 * dt;
        let gravity = Vector3::from(model.gravity);
        let newton = momentum(&sim) - start - model.total_mass() * gravity * t;
        let scale = model.total_mass() * gravity.norm() * t;
        let error = (from_means - newton).abs().max() / scale;
        println!(
            "impulse: Newton {newton:?}, step means {from_means:?} ({:.3} %), instants {from_instants:?} ({:.3} %)",
            100.0 * error,
            100.0 * (from_instants - newton).abs().max() / scale
        );
        assert!(
            newton.y > 0.5 * scale,
            "the feet carry the body: {newton:?}"
        );
        assert!(error < 0.005, "{:.3} % of m·g·T", 100.0 * error);
        sim
    }
    /// A recording's rows: the initial instant, each step's means at its middle, and the closing
    /// instant at the last step's end, so the loads span the coordinates' time range.
    #[test]
    fn a_recording_spans_the_motion() {
        let mut sim = sim_at(&[("pelvis_ty", 0.95)]);
        let plan = GroundReactionPlan::new(sim.plan()).unwrap();
        let dt = sim.plan().config.control_dt;
        let mut recorder = GroundReactionRecorder::default();
        recorder.push(&plan, 0.0, sim.data());
        let controls = vec![0.05; sim.plan().n_controls()];
        let mut means = Vec::new();
        for k in 1..=3 {
            sim.step(&controls).unwrap();
            recorder.push_step(&plan, k as f64 * dt, dt, sim.data());
            means.push(row_values(&plan.step_mean_reactions_at(sim.data())));
        }
        assert_eq!(recorder.len(), 4);
        let text = recorder.mot_text(&plan, "test");
        assert!(text.contains("nRows=5\n"), "{text}");
        let rows: Vec<Vec<f64>> = text
            .split("endheader\n")
            .nth(1)
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split('\t').map(|v| v.parse().unwrap()).collect())
            .collect();
        let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        let expected = [0.0, 0.5 * dt, 1.5 * dt, 2.5 * dt, 3.0 * dt];
        assert!(
            times
                .iter()
                .zip(expected)
                .all(|(t, e)| (t - e).abs() < 1e-12),
            "{times:?}"
        );
        assert_eq!(rows[3][1..], means[2][..]);
        assert_eq!(rows[4][1..], row_values(&plan.reactions_at(sim.data()))[..]);
        assert!(rows[4][2] > 0.0 || rows[4][11] > 0.0, "the feet are loaded");
    }
}
