//! The reference's foot-contact schedule, for the contact-timing penalty (a walking lever).
//!
//! ```text
//! F_ref(f, foot)        = Σ_{s ∈ foot} F_s(q̂(f))            (Hertz force at zero rate, N)
//! stance_ref(f, foot)   = f lies in a stance that the force-plate event detector finds in F_ref(·, foot)
//! loaded(t, foot)       = Σ_{s ∈ foot} F_y,s(t) > F_on        (the simulated vertical force, N)
//! m(t)                  = (1/n_feet) · #{foot : loaded(t, foot) ≠ stance_ref(f(t), foot)}
//! p_contact             = w_contact · m(t)
//! ```
//!
//! q̂(f) is the reference's pose at imitation frame f and F_s the elastic (zero penetration rate)
//! Hunt–Crossley force of sphere s at that pose, so a planted reference foot is loaded where it sinks
//! to carry weight. The reference's stances are those of `tfa eval`'s step counts
//! ([`gait_analysis::detect_heel_strikes`] with [`gait_analysis::ContactThresholds::default`]:
//! on at 20 N, off at 10 N, flights under 50 ms merged, contacts under 100 ms dropped), so the brief
//! swing-toe touches that the recorded walk shows on this model (its subject's legs are not the
//! model's) are not stances to copy. F_on is the same 20 N.
//!
//! Why: the pose, velocity and foot-placement terms reward being *near* the reference, and a foot put
//! down a second time in the same swing (a double step on the prosthesis) is near it. The reference's
//! feet alternate (whole gait cycles of one recorded walk), so its schedule says when each foot bears
//! weight. Matching the contact schedule is the periodic foot-force reward of Siekmann et al. 2021
//! (ICRA, "Sim-to-real learning of all common bipedal gaits via periodic reward composition",
//! doi:10.1109/ICRA48506.2021.9561814) taken from the reference instead of a clock.

use std::path::Path;

use gait_analysis::{ContactThresholds, detect_heel_strikes};
use musculo::forces::contact::{SphereState, sphere_half_space_force};
use musculo::kinematics::Pose;
use musculo::sim::SimPlan;

use crate::error::EnvError;
use crate::feet::sphere_centres;
use crate::imitation::Imitation;

/// Per imitation frame, whether each foot of the reference is in stance.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSchedule {
    /// `n_frames × n_feet`, frame-major.
    loaded: Vec<bool>,
    n_feet: usize,
    /// F_on (N): the simulated foot is loaded above it.
    load_threshold: f64,
}

impl ContactSchedule {
    /// The schedule of every frame of `imitation` (frames `dt` s apart) on `plan`'s model (see the
    /// module doc). `file` names the data in errors.
    pub fn of_imitation(
        imitation: &Imitation,
        plan: &SimPlan,
        dt: f64,
        file: &Path,
    ) -> Result<Self, EnvError> {
        let thresholds = ContactThresholds::default();
        let n_frames = imitation.n_frames();
        let n_feet = plan.feet.len();
        let mut poses = vec![Pose::IDENTITY; plan.model.bodies.len()];
        let mut forces = vec![Vec::with_capacity(n_frames); n_feet];
        let mut frame_forces = vec![0.0; n_feet];
        for f in 0..n_frames {
            frame_forces.fill(0.0);
            let centres = sphere_centres(plan, imitation.coordinates(f), &mut poses);
            for (sphere, centre) in plan.spheres.iter().zip(centres) {
                let state = SphereState {
                    centre: centre.into(),
                    velocity: [0.0; 3],
                    angular_velocity: [0.0; 3],
                    radius: sphere.radius,
                };
                frame_forces[sphere.foot] +=
                    sphere_half_space_force(&sphere.contact, &state, &sphere.half_space)
                        .normal_force;
            }
            for (series, &force) in forces.iter_mut().zip(&frame_forces) {
                series.push(force);
            }
        }
        let time: Vec<f64> = (0..n_frames).map(|f| f as f64 * dt).collect();
        let mut loaded = vec![false; n_frames * n_feet];
        for (foot, force) in forces.iter().enumerate() {
            let stances = detect_heel_strikes(&time, force, &thresholds).map_err(|e| {
                EnvError::Imitation {
                    file: file.to_path_buf(),
                    problem: format!(
                        "reward.contact_weight: the reference's contacts of {}: {e}",
                        plan.feet[foot]
                    ),
                }
            })?;
            for stance in stances {
                let end = stance.toe_off_s.unwrap_or(f64::INFINITY);
                for (f, &t) in time.iter().enumerate() {
                    if stance.heel_strike_s <= t && t < end {
                        loaded[f * n_feet + foot] = true;
                    }
                }
            }
        }
        Ok(ContactSchedule {
            loaded,
            n_feet,
            load_threshold: thresholds.on_n,
        })
    }

    /// A schedule from explicit per-frame flags (`loaded[f][foot]`) with the simulated foot loaded
    /// above `load_threshold` (N).
    pub fn from_flags(loaded: &[Vec<bool>], load_threshold: f64) -> Self {
        let n_feet = loaded.first().map_or(0, Vec::len);
        ContactSchedule {
            loaded: loaded.iter().flatten().copied().collect(),
            n_feet,
            load_threshold,
        }
    }

    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.loaded.len().checked_div(self.n_feet).unwrap_or(0)
    }

    /// Which feet the reference has in stance at `frame` (clamped to the last frame; plan order).
    pub fn frame(&self, frame: usize) -> &[bool] {
        let f = frame.min(self.n_frames().saturating_sub(1));
        &self.loaded[f * self.n_feet..(f + 1) * self.n_feet]
    }

    /// m(t): the share of feet whose loaded state under `foot_vertical_forces` (N, plan order) differs
    /// from the reference's at `frame`; 0 without feet.
    pub fn mismatch(&self, frame: usize, foot_vertical_forces: &[f64]) -> f64 {
        if self.n_feet == 0 {
            return 0.0;
        }
        let wrong = self
            .frame(frame)
            .iter()
            .zip(foot_vertical_forces)
            .filter(|&(&reference, &force)| reference != (force > self.load_threshold))
            .count();
        wrong as f64 / self.n_feet as f64
    }

    /// The share of frames at which `foot` is in stance.
    pub fn loaded_share(&self, foot: usize) -> f64 {
        let n = self.n_frames();
        if n == 0 || foot >= self.n_feet {
            return 0.0;
        }
        (0..n).filter(|&f| self.frame(f)[foot]).count() as f64 / n as f64
    }

    /// The frames at which `foot`'s stances begin (its heel strikes; a stance under way at frame 0 is
    /// not one).
    pub fn touchdowns(&self, foot: usize) -> Vec<usize> {
        (1..self.n_frames())
            .filter(|&f| self.frame(f)[foot] && !self.frame(f - 1)[foot])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mismatch_counts_the_feet_that_disagree() {
        // frame 0: right loaded only; frame 1: both loaded
        let s = ContactSchedule::from_flags(&[vec![true, false], vec![true, true]], 20.0);
        assert_eq!(s.n_frames(), 2);
        assert_eq!(s.mismatch(0, &[600.0, 0.0]), 0.0);
        assert_eq!(s.mismatch(0, &[600.0, 300.0]), 0.5);
        assert_eq!(s.mismatch(0, &[10.0, 300.0]), 1.0);
        // at the threshold a foot is not loaded
        assert_eq!(s.mismatch(1, &[20.0, 21.0]), 0.5);
        // frames past the end use the last one
        assert_eq!(s.mismatch(7, &[600.0, 300.0]), 0.0);
        assert_eq!(s.touchdowns(1), vec![1]);
        assert_eq!(s.loaded_share(0), 1.0);
        assert_eq!(s.loaded_share(1), 0.5);
    }
}
