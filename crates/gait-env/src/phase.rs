//! The reference's gait-cycle phase, for the phase input ([`crate::EnvConfig::phase_input`]).
//!
//! DeepMimic (Peng et al. 2018, ACM TOG 37(4):143, doi:10.1145/3197517.3201311, §5) gives the policy
//! the phase φ ∈ [0, 1) of the reference motion so that it knows where in the cycle the next targets
//! lie. Here the cycle is the right foot's stride of the imitation data:
//!
//! ```text
//! φ(t) = (t − HS_k) / (HS_{k+1} − HS_k)          for HS_k ≤ t < HS_{k+1}
//! ```
//!
//! with HS_k the right heel strikes of the reference, found by the kinematic event detector that
//! `tfa eval` uses for the reference (Zeni et al. 2008, doi:10.1016/j.gaitpost.2007.07.007:
//! maxima of heel x − pelvis x; [`gait_analysis::detect_events_kinematic`]) on the `r_heel` sphere
//! centre and the mean of the right toe spheres, computed from the data's coordinates with the
//! model's kinematics. A stride at an end of the data shorter than 3/4 of the median is a ripple cut
//! short by the data's end, not a stride, and is dropped. Before the first and after the last heel
//! strike the phase runs on at the rate of the nearest stride, modulo 1.
//!
//! The observation gets (sin 2πφ, cos 2πφ) of the state's imitation frame — two values appended after
//! every other value of the layout, so the reduced 46 that a muscle predictor reads keep their places
//! (augmented: 46 sensed, 45 predicted, then the 2 phase values). The pair is continuous across the
//! heel strike, where φ jumps from 1 to 0.

use std::path::Path;

use gait_analysis::{KinematicEvents, detect_events_kinematic};
use musculo::kinematics::Pose;
use musculo::sim::SimPlan;
use nalgebra::Vector3;

use crate::error::EnvError;
use crate::imitation::Imitation;

/// Number of phase values appended to the observation.
pub const N_PHASE: usize = 2;

/// Names and units of the appended phase values, in observation order.
pub const PHASE_NAMES: [(&str, &str); N_PHASE] = [("gait_phase_sin", "1"), ("gait_phase_cos", "1")];

/// The phase φ ∈ [0, 1) of every imitation frame.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitPhase {
    phase: Vec<f64>,
    heel_strikes: Vec<f64>,
}

impl GaitPhase {
    /// The phase at sample times `time` (s) from the heel-strike times `heel_strikes` (s, ascending,
    /// at least two; see the module doc). Errors say what is wrong with the strikes.
    pub fn from_heel_strikes(time: &[f64], heel_strikes: &[f64]) -> Result<GaitPhase, String> {
        if heel_strikes.len() < 2 {
            return Err(format!(
                "{} right heel strike(s) found (the phase needs at least two, i.e. one whole stride)",
                heel_strikes.len()
            ));
        }
        if !heel_strikes.iter().all(|t| t.is_finite())
            || heel_strikes.windows(2).any(|w| w[1] <= w[0])
        {
            return Err("heel strikes are not finite and strictly increasing".into());
        }
        let last = heel_strikes.len() - 1;
        let phase = time
            .iter()
            .map(|&t| {
                // From the last strike at or before t (the first one before them all), at the rate
                // of the stride it starts (the last stride after the last strike).
                let k = heel_strikes
                    .partition_point(|&hs| hs <= t)
                    .saturating_sub(1);
                let stride = k.min(last - 1);
                let length = heel_strikes[stride + 1] - heel_strikes[stride];
                let phase = ((t - heel_strikes[k]) / length).rem_euclid(1.0);
                // rem_euclid of a tiny negative rounds to 1.0.
                if phase >= 1.0 { 0.0 } else { phase }
            })
            .collect();
        Ok(GaitPhase {
            phase,
            heel_strikes: heel_strikes.to_vec(),
        })
    }

    /// The phase of `imitation`'s frames on the model of `plan` (right heel strikes by kinematic
    /// events; see the module doc). `file` names the data in errors.
    pub fn of_imitation(
        imitation: &Imitation,
        plan: &SimPlan,
        file: &Path,
    ) -> Result<GaitPhase, EnvError> {
        let bad = |problem: String| EnvError::Imitation {
            file: file.to_path_buf(),
            problem: format!("phase_input: {problem}"),
        };
        let model = &plan.model;
        let foot = plan
            .feet
            .iter()
            .position(|f| f == "foot_r")
            .ok_or_else(|| EnvError::MissingModelPart {
                model: model.name.clone(),
                kind: "contact force",
                name: "foot_r".into(),
            })?;
        let spheres: Vec<_> = plan.spheres.iter().filter(|s| s.foot == foot).collect();
        let heel = spheres
            .iter()
            .find(|s| s.name.contains("heel"))
            .ok_or_else(|| EnvError::MissingModelPart {
                model: model.name.clone(),
                kind: "contact sphere",
                name: "r_heel".into(),
            })?;
        let toes: Vec<_> = spheres
            .iter()
            .filter(|s| !s.name.contains("heel"))
            .collect();
        if toes.is_empty() {
            return Err(EnvError::MissingModelPart {
                model: model.name.clone(),
                kind: "contact sphere",
                name: "r_toe*".into(),
            });
        }
        let pelvis_tx = imitation.pelvis_indices()[0];
        let motion = imitation.motion();
        let n = imitation.n_frames();
        let mut poses = vec![Pose::IDENTITY; model.bodies.len()];
        let (mut heel_x, mut toe_x) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for f in 0..n {
            let q = imitation.coordinates(f);
            plan.kinematics.body_poses(q, &mut poses);
            let x = |body: usize, p: &Vector3<f64>| poses[body].transform_point(p).x;
            heel_x.push(x(heel.body, &heel.centre_in_body) - q[pelvis_tx]);
            let toe = toes
                .iter()
                .map(|s| x(s.body, &s.centre_in_body))
                .sum::<f64>()
                / toes.len() as f64;
            toe_x.push(toe - q[pelvis_tx]);
        }
        let stances =
            detect_events_kinematic(&motion.time, &heel_x, &toe_x, &KinematicEvents::default())
                .map_err(|e| bad(e.to_string()))?;
        let mut strikes: Vec<f64> = stances
            .iter()
            .filter(|s| s.heel_strike_observed)
            .map(|s| s.heel_strike_s)
            .collect();
        drop_end_ripples(&mut strikes);
        GaitPhase::from_heel_strikes(&motion.time, &strikes).map_err(bad)
    }

    /// φ ∈ [0, 1) of `frame`.
    pub fn at(&self, frame: usize) -> f64 {
        self.phase[frame]
    }

    /// The heel strikes (s) the phase was built from.
    pub fn heel_strikes(&self) -> &[f64] {
        &self.heel_strikes
    }

    /// Writes (sin 2πφ, cos 2πφ) of `frame` into `out` (length [`N_PHASE`]).
    pub fn write(&self, frame: usize, out: &mut [f32]) {
        let angle = std::f64::consts::TAU * self.at(frame);
        out[0] = angle.sin() as f32;
        out[1] = angle.cos() as f32;
    }
}

/// A stride at either end of the data shorter than this share of the median stride is a ripple of
/// heel x − pelvis x, not a heel strike: inside the data a larger maximum within the detector's
/// minimum stride suppresses it, at the ends the data cuts that maximum off.
const END_STRIDE_MIN_SHARE: f64 = 0.75;

/// Removes first and last strikes that make an end stride shorter than [`END_STRIDE_MIN_SHARE`] of
/// the median stride (needs three strides to have a median worth trusting).
fn drop_end_ripples(strikes: &mut Vec<f64>) {
    if strikes.len() < 4 {
        return;
    }
    let mut strides: Vec<f64> = strikes.windows(2).map(|w| w[1] - w[0]).collect();
    strides.sort_by(f64::total_cmp);
    let median = strides[strides.len() / 2];
    let short = |a: f64, b: f64| b - a < END_STRIDE_MIN_SHARE * median;
    if short(strikes[strikes.len() - 2], strikes[strikes.len() - 1]) {
        strikes.pop();
    }
    if short(strikes[0], strikes[1]) {
        strikes.remove(0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_is_linear_between_strikes_and_extrapolated_outside() {
        // Strikes at 1.0 and 2.0 s, then a 0.8-s stride to 2.8 s.
        let time = [0.5, 1.0, 1.25, 1.999, 2.0, 2.4, 2.8, 3.2];
        let p = GaitPhase::from_heel_strikes(&time, &[1.0, 2.0, 2.8]).unwrap();
        let expected = [0.5, 0.0, 0.25, 0.999, 0.0, 0.5, 0.0, 0.5];
        for (f, e) in expected.iter().enumerate() {
            assert!((p.at(f) - e).abs() < 1e-12, "frame {f}: {} vs {e}", p.at(f));
        }
        let mut out = [0.0f32; 2];
        p.write(2, &mut out);
        assert!(
            (out[0] - 1.0).abs() < 1e-7 && out[1].abs() < 1e-7,
            "{out:?}"
        );
    }

    #[test]
    fn short_end_strides_are_ripples() {
        let mut strikes = vec![0.6, 1.2, 2.4, 3.5, 4.7, 5.5];
        drop_end_ripples(&mut strikes);
        assert_eq!(strikes, [1.2, 2.4, 3.5, 4.7]);
        let mut regular = vec![0.0, 1.1, 2.3, 3.4];
        drop_end_ripples(&mut regular);
        assert_eq!(regular, [0.0, 1.1, 2.3, 3.4]);
    }

    #[test]
    fn too_few_strikes_is_an_error() {
        let e = GaitPhase::from_heel_strikes(&[0.0, 1.0], &[0.5]).unwrap_err();
        assert!(e.contains("1 right heel strike(s)"), "{e}");
        assert!(GaitPhase::from_heel_strikes(&[0.0], &[1.0, 1.0]).is_err());
    }
}
