//! The mapping from simulator state to gait-analysis records: [`RecordPlan`] resolves the model
//! names the analysis needs (thesis model: `hip_r`…`ankle_l`, `foot_r`/`foot_l`, `r_heel`/`r_toe*`,
//! `knee_actuator`/`ankle_actuator`, `head`), [`RecordBuilder`] turns each simulator state (or each
//! imitation frame's kinematics) into an [`EpisodeRecord`] sample, [`imitation_record`] plays the
//! imitation data through it.
//!
//! `gait-analysis` takes plain records, never the simulator; this module is the one place that reads
//! `SimData` for it (used by `tfa eval`, `tfa experiment` and the ablation tables).

use gait_analysis::{
    ContactSeries, EpisodeRecord, EventDetection, GaitSummary, Joint, KinematicEvents,
    ProsthesisTorques, SagittalPoint, Side, StickPoints, VerticalGrf, imitation_summary,
};
use musculo::kinematics::Pose;
use musculo::motion::Motion;
use musculo::motion::playback::ContactPlayback;
use musculo::sim::SimPlan;
use nalgebra::Vector3;

use crate::env::EnvSpec;
use crate::error::EnvError;

/// The imitation data as a record: joint angles, `pelvis_tx` and, from the model's kinematics at every
/// frame, the landmarks and the contact series of the kinematic playback ([`motion_record`]).
pub fn imitation_record(spec: &EnvSpec, plan: &RecordPlan) -> EpisodeRecord {
    motion_record(spec, plan, spec.imitation().motion())
}

/// Any motion of the spec's model as a record, kinematically: joint angles, `pelvis_tx`, landmarks
/// from the model's kinematics at every frame, and per contact sphere the kinematic playback of
/// `tfa reference` (penetration, the Hertz force it holds, the foot's slip), so the gait-quality
/// measures — events from the kinematics — apply to a motion whatever simulated it (a `tfa record`
/// episode, an OpenSim rollout, the imitation data). No GRF, torques or muscle forces.
pub fn motion_record(spec: &EnvSpec, plan: &RecordPlan, motion: &Motion) -> EpisodeRecord {
    let kinematics = &spec.plan().kinematics;
    let mut poses = vec![Pose::IDENTITY; spec.model().bodies.len()];
    let mut builder = RecordBuilder::new(plan, spec.config().sim.control_dt);
    for f in 0..motion.n_frames() {
        let q = motion.frame(f);
        kinematics.body_poses(q, &mut poses);
        builder.push_kinematics(motion.time[f], q, &poses, spec.plan());
    }
    let mut record = builder.finish();
    let series = musculo::motion::playback::play_contacts(spec.model(), motion)
        .map_err(|e| EnvError::Invalid(e.to_string()))
        .and_then(|playback| contact_series(&playback));
    if let Ok(series) = series
        && series.iter().all(|s| s.slip_speed.len() == record.len())
    {
        record.contacts = Some(series);
    }
    record
}

/// The imitation data as gait cycles (kinematic events), or why not.
pub fn imitation_cycles(
    spec: &EnvSpec,
    plan: &RecordPlan,
    cycles: usize,
) -> Result<GaitSummary, String> {
    imitation_summary(
        &[imitation_record(spec, plan)],
        &EventDetection::Kinematic(KinematicEvents::default()),
        cycles,
    )
    .map_err(|e| format!("{}: {e}", spec.config().imitation.display()))
}

/// Model indices of everything an [`EpisodeRecord`] holds.
#[derive(Debug, Clone)]
pub struct RecordPlan {
    /// `[side][joint]` coordinate indices (hip flexion, knee angle, ankle angle), right then left.
    angles: [[usize; 3]; 2],
    /// Index in `SimData::feet` of the right and left foot.
    feet: [usize; 2],
    /// `knee_actuator`, `ankle_actuator` in `SimData::actuators`.
    actuators: Option<[usize; 2]>,
    /// Right-leg muscles: (name, index).
    muscles: Vec<(String, usize)>,
    /// Pelvis body.
    pelvis: usize,
    /// Head body and its centre of mass in the body frame.
    head: (usize, Vector3<f64>),
    /// `[side][hip, knee, ankle]`: (child body, joint centre in that body).
    joints: [[(usize, Vector3<f64>); 3]; 2],
    /// `[side]`: heel sphere, toe spheres (indices in `SimPlan::spheres`).
    heel: [usize; 2],
    toes: [Vec<usize>; 2],
    /// `pelvis_tx` coordinate.
    pelvis_tx: usize,
    /// Every sphere of the two feet: (index in `SimPlan::spheres`, name, foot).
    spheres: Vec<(usize, String, Side)>,
    /// The feet's Hunt–Crossley friction transition velocity v_trans (m/s), shared by every sphere.
    pub transition_velocity: f64,
}

impl RecordPlan {
    /// Resolves the names of the thesis model (`hip_r`…`ankle_l` joints, `foot_r`/`foot_l`
    /// contact forces, `r_heel`/`r_toe*` spheres, `knee_actuator`, `ankle_actuator`, `head`).
    pub fn new(plan: &SimPlan) -> Result<RecordPlan, EnvError> {
        let model = &plan.model;
        let missing = |kind: &str, name: &str| {
            EnvError::Invalid(format!(
                "model `{}`: no {kind} `{name}` (the gait analysis needs it)",
                model.name
            ))
        };
        let coordinate = |name: String| {
            model
                .coordinate_index(&name)
                .ok_or_else(|| missing("coordinate", &name))
        };
        let body = |name: &str| model.body_index(name).ok_or_else(|| missing("body", name));
        let mut angles = [[0; 3]; 2];
        let mut joints = [[(0, Vector3::zeros()); 3]; 2];
        let mut feet = [0; 2];
        let mut heel = [0; 2];
        let mut toes = [Vec::new(), Vec::new()];
        let mut foot_spheres = Vec::new();
        for (s, side) in Side::BOTH.into_iter().enumerate() {
            let suffix = side.suffix();
            for (j, joint) in Joint::ALL.into_iter().enumerate() {
                angles[s][j] = coordinate(joint.coordinate(side))?;
                let name = format!("{}_{suffix}", joint.label());
                let index = model
                    .joint_index(&name)
                    .ok_or_else(|| missing("joint", &name))?;
                let joint = &model.joints[index];
                joints[s][j] = (joint.child, Vector3::from(joint.child_frame.translation));
            }
            let foot = format!("foot_{suffix}");
            feet[s] = plan
                .feet
                .iter()
                .position(|f| *f == foot)
                .ok_or_else(|| missing("contact force", &foot))?;
            let prefix = format!("{suffix}_");
            let spheres = plan
                .spheres
                .iter()
                .enumerate()
                .filter(|(_, sp)| sp.foot == feet[s] && sp.name.starts_with(&prefix));
            for (i, sphere) in spheres {
                foot_spheres.push((i, sphere.name.clone(), side));
                if sphere.name.contains("heel") {
                    heel[s] = i;
                } else if sphere.name.contains("toe") {
                    toes[s].push(i);
                }
            }
            let heel_name = format!("{suffix}_heel");
            if plan
                .spheres
                .get(heel[s])
                .is_none_or(|sp| sp.name != heel_name)
            {
                return Err(missing("contact sphere", &heel_name));
            }
            if toes[s].is_empty() {
                return Err(missing("contact sphere", &format!("{suffix}_toe*")));
            }
        }
        let actuators = match (
            model.actuator_index("knee_actuator"),
            model.actuator_index("ankle_actuator"),
        ) {
            (Some(k), Some(a)) => Some([k, a]),
            _ => None,
        };
        let muscles = model
            .muscles
            .iter()
            .enumerate()
            .filter(|(_, m)| m.name.ends_with("_r"))
            .map(|(i, m)| (m.name.clone(), i))
            .collect();
        let head = body("head")?;
        // One v_trans for the slip shares: the model's own, which OpenSim sets per force element.
        let transition_velocity = plan.spheres[foot_spheres[0].0].contact.transition_velocity;
        if let Some((i, name, _)) = foot_spheres
            .iter()
            .find(|(i, _, _)| plan.spheres[*i].contact.transition_velocity != transition_velocity)
        {
            return Err(EnvError::Invalid(format!(
                "model `{}`: contact sphere `{name}` has a friction transition velocity of {} m/s, \
                 `{}` {transition_velocity} m/s (the slip measure expects one value for both feet)",
                model.name, plan.spheres[*i].contact.transition_velocity, foot_spheres[0].1
            )));
        }
        Ok(RecordPlan {
            angles,
            feet,
            actuators,
            muscles,
            pelvis: body("pelvis")?,
            head: (head, Vector3::from(model.bodies[head].mass_center)),
            joints,
            heel,
            toes,
            pelvis_tx: coordinate("pelvis_tx".to_string())?,
            spheres: foot_spheres,
            transition_velocity,
        })
    }
}

/// Accumulates the samples of one episode (or of the imitation data) into an [`EpisodeRecord`].
/// Recording stops at the first non-finite sample (a diverged final step).
pub struct RecordBuilder<'p> {
    plan: &'p RecordPlan,
    record: EpisodeRecord,
    grf: VerticalGrf,
    torques: ProsthesisTorques,
    forces: Vec<Vec<f64>>,
    points: StickPoints,
    pelvis_tx: Vec<f64>,
    contacts: Vec<ContactSeries>,
    stopped: bool,
    simulated: bool,
}

fn sagittal(p: Vector3<f64>) -> SagittalPoint {
    [p.x, p.y]
}

impl<'p> RecordBuilder<'p> {
    /// An empty record sampled every `dt` seconds.
    pub fn new(plan: &'p RecordPlan, dt: f64) -> Self {
        RecordBuilder {
            plan,
            record: EpisodeRecord {
                dt,
                ..EpisodeRecord::default()
            },
            grf: VerticalGrf::default(),
            torques: ProsthesisTorques::default(),
            forces: vec![Vec::new(); plan.muscles.len()],
            points: StickPoints::default(),
            pelvis_tx: Vec::new(),
            contacts: plan
                .spheres
                .iter()
                .map(|(_, name, side)| ContactSeries {
                    name: name.clone(),
                    side: *side,
                    slip_speed: Vec::new(),
                    normal_force: Vec::new(),
                })
                .collect(),
            stopped: false,
            simulated: false,
        }
    }

    /// Adds the simulator's current state.
    pub fn push(&mut self, sim_plan: &SimPlan, data: &musculo::sim::SimData) {
        if self.stopped || !data.is_finite() {
            self.stopped = true;
            return;
        }
        if self.record.time.last().is_some_and(|&t| data.time <= t) {
            return;
        }
        self.simulated = true;
        let plan = self.plan;
        self.push_kinematics(data.time, &data.q, data.kinematics.poses(), sim_plan);
        self.grf.right.push(data.feet[plan.feet[0]].force[1]);
        self.grf.left.push(data.feet[plan.feet[1]].force[1]);
        if let Some([k, a]) = plan.actuators {
            self.torques.knee.push(data.actuators[k].force);
            self.torques.ankle.push(data.actuators[a].force);
        }
        for (forces, &(_, i)) in self.forces.iter_mut().zip(&plan.muscles) {
            forces.push(data.muscles[i].fibre_force);
        }
        for (series, (k, _, _)) in self.contacts.iter_mut().zip(&plan.spheres) {
            let contact = &data.sphere_contacts[*k];
            series.normal_force.push(contact.normal_force);
            series.slip_speed.push(contact.slip_speed);
        }
    }

    /// Adds time, joint angles and landmarks of coordinates `q` with body `poses`.
    pub fn push_kinematics(&mut self, time: f64, q: &[f64], poses: &[Pose], sim_plan: &SimPlan) {
        let plan = self.plan;
        self.record.time.push(time);
        self.pelvis_tx.push(q[plan.pelvis_tx]);
        for (s, leg) in [&mut self.record.right, &mut self.record.left]
            .into_iter()
            .enumerate()
        {
            let [h, k, a] = plan.angles[s];
            leg.hip_flexion.push(q[h]);
            leg.knee_angle.push(q[k]);
            leg.ankle_angle.push(q[a]);
        }
        let at = |(body, p): (usize, Vector3<f64>)| sagittal(poses[body].transform_point(&p));
        let sphere = |i: usize| {
            let s = &sim_plan.spheres[i];
            poses[s.body].transform_point(&s.centre_in_body)
        };
        self.points
            .pelvis
            .push(sagittal(poses[plan.pelvis].translation));
        self.points.head.push(at(plan.head));
        for (s, leg) in [&mut self.points.right, &mut self.points.left]
            .into_iter()
            .enumerate()
        {
            let [hip, knee, ankle] = plan.joints[s];
            leg.hip.push(at(hip));
            leg.knee.push(at(knee));
            leg.ankle.push(at(ankle));
            leg.heel.push(sagittal(sphere(plan.heel[s])));
            let toes = &plan.toes[s];
            let toe = toes.iter().map(|&i| sphere(i)).sum::<Vector3<f64>>() / toes.len() as f64;
            leg.toe.push(sagittal(toe));
        }
    }

    /// The finished record (forces, torques and contacts only when simulator states were pushed).
    pub fn finish(self) -> EpisodeRecord {
        let mut record = self.record;
        record.points = Some(self.points);
        record.pelvis_tx = Some(self.pelvis_tx);
        if self.simulated {
            record.contacts = Some(self.contacts);
            record.grf = Some(self.grf);
            if self.plan.actuators.is_some() {
                record.prosthesis = Some(self.torques);
            }
            record.muscle_forces = self
                .plan
                .muscles
                .iter()
                .map(|(n, _)| n.clone())
                .zip(self.forces)
                .collect();
        }
        record
    }
}

/// The playback's sphere series as `gait_analysis` contact series (side from the foot name's
/// `_r` / `_l` suffix).
pub fn contact_series(playback: &ContactPlayback) -> Result<Vec<ContactSeries>, EnvError> {
    playback
        .spheres
        .iter()
        .map(|s| {
            let side = if s.foot.ends_with("_r") {
                Side::Right
            } else if s.foot.ends_with("_l") {
                Side::Left
            } else {
                return Err(EnvError::Invalid(format!(
                    "contact `{}`: foot `{}` ends in neither _r nor _l",
                    s.name, s.foot
                )));
            };
            Ok(ContactSeries {
                name: s.name.clone(),
                side,
                slip_speed: s.slip_speed.clone(),
                normal_force: s.normal_force.clone(),
            })
        })
        .collect()
}
