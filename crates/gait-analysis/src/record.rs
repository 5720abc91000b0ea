//! The input of the analysis: one episode (or one imitation trajectory) as plain per-step vectors.
//!
//! An episode recorder fills an [`EpisodeRecord`] without knowing anything else of this crate:
//! every fixed quantity is a named `Vec<f64>` field (OpenSim coordinate / actuator names, SI units),
//! the variable list of muscles is a `Vec<(String, Vec<f64>)>`. Optional groups (ground reaction
//! forces, prosthesis torques, stick-figure points, per-sphere contact series, the pelvis's forward
//! position) are `Option`s so that imitation data, which has kinematics only, fits the same type. [`EpisodeRecord::validate`] checks lengths and finiteness once.

use crate::error::{AnalysisError, Result};
use crate::quality::ContactSeries;

/// Body side. In the thesis model the left leg carries the prosthesis, the right leg is intact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// Right (intact) leg, OpenSim suffix `_r`.
    Right,
    /// Left (prosthetic) leg, OpenSim suffix `_l`.
    Left,
}

impl Side {
    /// Both sides, right first (the thesis tables list the intact leg first).
    pub const BOTH: [Side; 2] = [Side::Right, Side::Left];

    /// OpenSim name suffix: `"r"` or `"l"`.
    pub fn suffix(self) -> &'static str {
        match self {
            Side::Right => "r",
            Side::Left => "l",
        }
    }

    /// The other side.
    pub fn other(self) -> Side {
        match self {
            Side::Right => Side::Left,
            Side::Left => Side::Right,
        }
    }

    /// Human-readable name for tables and figure titles.
    pub fn label(self) -> &'static str {
        match self {
            Side::Right => "right",
            Side::Left => "left",
        }
    }
}

/// Sagittal-plane joint analysed in the thesis (hip flexion, knee angle, ankle angle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Joint {
    /// `hip_flexion_{r,l}` (flexion positive).
    Hip,
    /// `knee_angle_{r,l}` (OpenSim sign: flexion is negative, range −120°…10°).
    Knee,
    /// `ankle_angle_{r,l}` (dorsiflexion positive).
    Ankle,
}

impl Joint {
    /// The three joints in table order.
    pub const ALL: [Joint; 3] = [Joint::Hip, Joint::Knee, Joint::Ankle];

    /// OpenSim coordinate name on `side`, e.g. `knee_angle_l`.
    pub fn coordinate(self, side: Side) -> String {
        let stem = match self {
            Joint::Hip => "hip_flexion",
            Joint::Knee => "knee_angle",
            Joint::Ankle => "ankle_angle",
        };
        format!("{stem}_{}", side.suffix())
    }

    /// Human-readable name for tables and figure titles.
    pub fn label(self) -> &'static str {
        match self {
            Joint::Hip => "hip",
            Joint::Knee => "knee",
            Joint::Ankle => "ankle",
        }
    }
}

/// Sagittal joint angles of one leg, radians, one value per step (or per normalised cycle point).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LegAngles {
    /// `hip_flexion_{r,l}` (rad).
    pub hip_flexion: Vec<f64>,
    /// `knee_angle_{r,l}` (rad, OpenSim sign: flexion negative).
    pub knee_angle: Vec<f64>,
    /// `ankle_angle_{r,l}` (rad).
    pub ankle_angle: Vec<f64>,
}

impl LegAngles {
    /// The series of `joint`.
    pub fn get(&self, joint: Joint) -> &[f64] {
        match joint {
            Joint::Hip => &self.hip_flexion,
            Joint::Knee => &self.knee_angle,
            Joint::Ankle => &self.ankle_angle,
        }
    }
}

/// Vertical ground reaction force under each foot (N, positive = pushing the body up).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VerticalGrf {
    /// Right foot (sum of its contact spheres), N.
    pub right: Vec<f64>,
    /// Left (prosthetic) foot, N.
    pub left: Vec<f64>,
}

impl VerticalGrf {
    /// The series of `side`.
    pub fn get(&self, side: Side) -> &[f64] {
        match side {
            Side::Right => &self.right,
            Side::Left => &self.left,
        }
    }
}

/// Generalised forces of the two prosthesis actuators (`ActivationCoordinateActuator`s), N·m.
/// Their angles are `knee_angle_l` / `ankle_angle_l` in [`EpisodeRecord::left`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProsthesisTorques {
    /// `knee_actuator` torque about `knee_angle_l`, N·m.
    pub knee: Vec<f64>,
    /// `ankle_actuator` torque about `ankle_angle_l`, N·m.
    pub ankle: Vec<f64>,
}

/// A point in the sagittal plane: `[x forward, y up]`, metres, ground frame.
pub type SagittalPoint = [f64; 2];

/// Joint-centre and landmark positions for the stick figure (ground frame, sagittal plane).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StickPoints {
    /// Top of the trunk (head centre), m.
    pub head: Vec<SagittalPoint>,
    /// Pelvis origin, m.
    pub pelvis: Vec<SagittalPoint>,
    /// Right leg landmarks.
    pub right: LegPoints,
    /// Left (prosthetic) leg landmarks.
    pub left: LegPoints,
}

impl StickPoints {
    /// Landmarks of `side`.
    pub fn leg(&self, side: Side) -> &LegPoints {
        match side {
            Side::Right => &self.right,
            Side::Left => &self.left,
        }
    }
}

/// Landmarks of one leg, from hip to toe (ground frame, sagittal plane, m).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LegPoints {
    /// Hip joint centre.
    pub hip: Vec<SagittalPoint>,
    /// Knee joint centre.
    pub knee: Vec<SagittalPoint>,
    /// Ankle joint centre.
    pub ankle: Vec<SagittalPoint>,
    /// Heel (rear contact sphere).
    pub heel: Vec<SagittalPoint>,
    /// Toe (front contact sphere).
    pub toe: Vec<SagittalPoint>,
}

/// One recorded episode. All per-step vectors have `time.len()` entries.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EpisodeRecord {
    /// Step size, s (informative; `time` is what the analysis uses, `dt` sizes smoothing windows).
    pub dt: f64,
    /// Simulation time at each step, s, strictly increasing.
    pub time: Vec<f64>,
    /// Right-leg joint angles (rad).
    pub right: LegAngles,
    /// Left-leg joint angles (rad).
    pub left: LegAngles,
    /// Vertical GRF per foot; `None` for imitation data (use kinematic event detection then).
    pub grf: Option<VerticalGrf>,
    /// Prosthesis actuator torques; `None` when not available (imitation data).
    pub prosthesis: Option<ProsthesisTorques>,
    /// Right-leg muscle fibre forces (N) by OpenSim muscle name, e.g. `("soleus_r", forces)`.
    /// Empty when not recorded.
    pub muscle_forces: Vec<(String, Vec<f64>)>,
    /// Landmark positions for the stick figure and for kinematic event detection.
    pub points: Option<StickPoints>,
    /// Per contact sphere, its normal force and the slip of the foot's material point at its contact
    /// point (foot slip, [`crate::quality::slip`]); `None` when not recorded (imitation data without
    /// a kinematic playback).
    pub contacts: Option<Vec<ContactSeries>>,
    /// Forward position of the pelvis, `pelvis_tx` (m, ground frame), for stride length and walking
    /// speed; `None` when not recorded.
    pub pelvis_tx: Option<Vec<f64>>,
}

impl EpisodeRecord {
    /// Joint angles of `side`.
    pub fn leg(&self, side: Side) -> &LegAngles {
        match side {
            Side::Right => &self.right,
            Side::Left => &self.left,
        }
    }

    /// Number of steps.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// The vertical GRF per foot that the contact series hold: at each sample, the sum of the normal
    /// forces of the foot's spheres (on a horizontal ground plane the normal force is the vertical
    /// one). For imitation data played on the model kinematically (the Hertz force each sphere's
    /// penetration holds) this lets its steps be found by the same force events as a simulated
    /// episode's. `None` without contact series, when a foot has no sphere, or when a series does
    /// not have one sample per `time` entry.
    pub fn grf_from_contacts(&self) -> Option<VerticalGrf> {
        let contacts = self.contacts.as_ref()?;
        let n = self.time.len();
        let foot = |side: Side| -> Option<Vec<f64>> {
            let mut total = vec![0.0; n];
            let mut spheres = 0;
            for c in contacts.iter().filter(|c| c.side == side) {
                if c.normal_force.len() != n {
                    return None;
                }
                for (t, f) in total.iter_mut().zip(&c.normal_force) {
                    *t += f;
                }
                spheres += 1;
            }
            (spheres > 0).then_some(total)
        };
        Some(VerticalGrf {
            right: foot(Side::Right)?,
            left: foot(Side::Left)?,
        })
    }

    /// True when the record holds no step.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// Checks that `dt` is positive, `time` is finite and strictly increasing with at least two
    /// samples, and every present channel has `time.len()` finite samples. The error names the field.
    pub fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(AnalysisError::input(
                "dt",
                format!(
                    "expected a positive finite step size in s, found {}",
                    self.dt
                ),
            ));
        }
        let n = self.time.len();
        if n < 2 {
            return Err(AnalysisError::input(
                "time",
                format!("expected at least 2 samples, found {n}"),
            ));
        }
        check_finite("time", &self.time)?;
        if let Some(i) = (1..n).find(|&i| self.time[i] <= self.time[i - 1]) {
            return Err(AnalysisError::input(
                "time",
                format!(
                    "expected strictly increasing values, found {} at index {} after {}",
                    self.time[i],
                    i,
                    self.time[i - 1]
                ),
            ));
        }
        for side in Side::BOTH {
            let leg = self.leg(side);
            for joint in Joint::ALL {
                check_channel(&joint.coordinate(side), leg.get(joint), n)?;
            }
        }
        if let Some(grf) = &self.grf {
            check_channel("grf.right", &grf.right, n)?;
            check_channel("grf.left", &grf.left, n)?;
        }
        if let Some(p) = &self.prosthesis {
            check_channel("prosthesis.knee (knee_actuator)", &p.knee, n)?;
            check_channel("prosthesis.ankle (ankle_actuator)", &p.ankle, n)?;
        }
        for (name, forces) in &self.muscle_forces {
            check_channel(&format!("muscle_forces.{name}"), forces, n)?;
        }
        if let Some(x) = &self.pelvis_tx {
            check_channel("pelvis_tx", x, n)?;
        }
        for c in self.contacts.iter().flatten() {
            check_channel(&format!("contacts.{}.slip_speed", c.name), &c.slip_speed, n)?;
            check_channel(
                &format!("contacts.{}.normal_force", c.name),
                &c.normal_force,
                n,
            )?;
        }
        if let Some(points) = &self.points {
            check_points("points.head", &points.head, n)?;
            check_points("points.pelvis", &points.pelvis, n)?;
            for side in Side::BOTH {
                let leg = points.leg(side);
                let s = side.suffix();
                check_points(&format!("points.hip_{s}"), &leg.hip, n)?;
                check_points(&format!("points.knee_{s}"), &leg.knee, n)?;
                check_points(&format!("points.ankle_{s}"), &leg.ankle, n)?;
                check_points(&format!("points.heel_{s}"), &leg.heel, n)?;
                check_points(&format!("points.toe_{s}"), &leg.toe, n)?;
            }
        }
        Ok(())
    }
}

/// Error unless every value of `values` is finite.
pub(crate) fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(AnalysisError::input(
            field,
            format!("expected finite values, found {} at index {i}", values[i]),
        )),
        None => Ok(()),
    }
}

/// Error unless `values` has `n` finite samples.
pub(crate) fn check_channel(field: &str, values: &[f64], n: usize) -> Result<()> {
    if values.len() != n {
        return Err(AnalysisError::input(
            field,
            format!(
                "expected {n} samples (same as `time`), found {}",
                values.len()
            ),
        ));
    }
    check_finite(field, values)
}

fn check_points(field: &str, points: &[SagittalPoint], n: usize) -> Result<()> {
    if points.len() != n {
        return Err(AnalysisError::input(
            field,
            format!(
                "expected {n} samples (same as `time`), found {}",
                points.len()
            ),
        ));
    }
    match points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        Some(i) => Err(AnalysisError::input(
            field,
            format!(
                "expected finite coordinates, found {:?} at index {i}",
                points[i]
            ),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn minimal() -> EpisodeRecord {
        let leg = LegAngles {
            hip_flexion: vec![0.0; 3],
            knee_angle: vec![0.0; 3],
            ankle_angle: vec![0.0; 3],
        };
        EpisodeRecord {
            dt: 0.01,
            time: vec![0.0, 0.01, 0.02],
            right: leg.clone(),
            left: leg,
            ..Default::default()
        }
    }

    fn sphere(name: &str, side: Side, normal_force: Vec<f64>) -> ContactSeries {
        ContactSeries {
            name: name.into(),
            side,
            slip_speed: vec![0.0; normal_force.len()],
            normal_force,
        }
    }

    #[test]
    fn contact_series_sum_to_each_foots_vertical_force() {
        let mut r = minimal();
        assert_eq!(r.grf_from_contacts(), None);
        r.contacts = Some(vec![
            sphere("heel_r", Side::Right, vec![0.0, 100.0, 300.0]),
            sphere("toe_r", Side::Right, vec![5.0, 50.0, 0.0]),
            sphere("heel_l", Side::Left, vec![0.0, 0.0, 20.0]),
        ]);
        let grf = r.grf_from_contacts().unwrap();
        assert_eq!(grf.right, vec![5.0, 150.0, 300.0]);
        assert_eq!(grf.left, vec![0.0, 0.0, 20.0]);
        // a foot without spheres, or a series of another length: no force to count steps by
        r.contacts.as_mut().unwrap().pop();
        assert_eq!(r.grf_from_contacts(), None);
        r.contacts = Some(vec![
            sphere("heel_r", Side::Right, vec![0.0, 1.0]),
            sphere("heel_l", Side::Left, vec![0.0, 1.0, 2.0]),
        ]);
        assert_eq!(r.grf_from_contacts(), None);
    }

    #[test]
    fn validate_names_the_bad_field() {
        assert!(minimal().validate().is_ok());
        let mut r = minimal();
        r.left.knee_angle.pop();
        let msg = r.validate().unwrap_err().to_string();
        assert_eq!(
            msg,
            "knee_angle_l: expected 3 samples (same as `time`), found 2"
        );
        let mut r = minimal();
        r.time[2] = 0.01;
        assert!(r.validate().unwrap_err().to_string().starts_with("time:"));
        let mut r = minimal();
        r.muscle_forces
            .push(("soleus_r".into(), vec![1.0, f64::NAN, 2.0]));
        assert_eq!(
            r.validate().unwrap_err().to_string(),
            "muscle_forces.soleus_r: expected finite values, found NaN at index 1"
        );
        let mut r = minimal();
        r.pelvis_tx = Some(vec![0.0, 0.01]);
        assert_eq!(
            r.validate().unwrap_err().to_string(),
            "pelvis_tx: expected 3 samples (same as `time`), found 2"
        );
        let mut r = minimal();
        r.contacts = Some(vec![ContactSeries {
            name: "r_heel".into(),
            side: Side::Right,
            slip_speed: vec![0.0, 0.1, f64::INFINITY],
            normal_force: vec![0.0; 3],
        }]);
        assert_eq!(
            r.validate().unwrap_err().to_string(),
            "contacts.r_heel.slip_speed: expected finite values, found inf at index 2"
        );
    }
}
