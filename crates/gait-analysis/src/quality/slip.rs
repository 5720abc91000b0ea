//! Foot slip at the loaded contact spheres.
//!
//! For every contact sphere and sample the recorder gives the horizontal speed of the foot's
//! *material point* at the sphere's contact point (not of the sphere centre: a foot rolling over its
//! heel sphere moves its centre but not the point touching the ground) and the sphere's normal force.
//! A sample is *loaded* when the normal force exceeds a threshold. Over all loaded samples of the
//! given spheres (pooled, so a sphere that carries the body longer counts more):
//!
//! - `median` — the median slip speed (m/s);
//! - `share_above_transition` — the share of loaded samples whose slip speed exceeds the contact
//!   model's friction transition velocity v_trans (Hunt–Crossley/Hollars friction: below v_trans the
//!   friction force is proportional to slip, so a foot slipping faster than v_trans is sliding, not
//!   stuck).

use crate::error::{AnalysisError, Result};
use crate::record::Side;

/// One contact sphere over an episode.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactSeries {
    /// OpenSim contact geometry name, e.g. `heel_r`.
    pub name: String,
    /// Foot it belongs to.
    pub side: Side,
    /// Horizontal speed (m/s) of the foot's material point at the sphere's contact point, per sample.
    pub slip_speed: Vec<f64>,
    /// Normal force of the sphere on the foot (N, ≥ 0), per sample.
    pub normal_force: Vec<f64>,
}

/// Slip over the loaded samples of a set of spheres (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipSummary {
    /// Median slip speed of the loaded samples (m/s).
    pub median: f64,
    /// Share (0..1) of loaded samples slipping faster than the transition velocity.
    pub share_above_transition: f64,
    /// Number of loaded samples.
    pub loaded_samples: usize,
}

/// The slip one contact sample contributes: its slip speed |v| (m/s) when the sphere is loaded (normal
/// force above `load_threshold`, N), else `None`. The single definition of a loaded sample, shared by
/// [`slip_summary`] and the environment's slip penalty (`gait_env::reward`).
pub fn loaded_slip(slip_speed: f64, normal_force: f64, load_threshold: f64) -> Option<f64> {
    (normal_force > load_threshold).then_some(slip_speed.abs())
}

/// Slip of the loaded samples of `series` (all of them, or only `side`'s when given): a sample is
/// loaded when its normal force exceeds `load_threshold` (N). `None` when no sample is loaded.
/// Errors name the sphere whose series lengths differ or hold a non-finite value.
pub fn slip_summary(
    series: &[ContactSeries],
    side: Option<Side>,
    load_threshold: f64,
    transition_velocity: f64,
) -> Result<Option<SlipSummary>> {
    let mut speeds = Vec::new();
    for s in series
        .iter()
        .filter(|s| side.is_none_or(|side| s.side == side))
    {
        if s.slip_speed.len() != s.normal_force.len() {
            return Err(AnalysisError::input(
                format!("contact {}", s.name),
                format!(
                    "expected as many slip speeds as normal forces, found {} and {}",
                    s.slip_speed.len(),
                    s.normal_force.len()
                ),
            ));
        }
        for (&v, &f) in s.slip_speed.iter().zip(&s.normal_force) {
            if !(v.is_finite() && f.is_finite()) {
                return Err(AnalysisError::input(
                    format!("contact {}", s.name),
                    format!("expected finite slip speed and normal force, found {v} and {f}"),
                ));
            }
            speeds.extend(loaded_slip(v, f, load_threshold));
        }
    }
    if speeds.is_empty() {
        return Ok(None);
    }
    let above = speeds.iter().filter(|&&v| v > transition_velocity).count();
    speeds.sort_by(f64::total_cmp);
    let n = speeds.len();
    let median = if n % 2 == 1 {
        speeds[n / 2]
    } else {
        0.5 * (speeds[n / 2 - 1] + speeds[n / 2])
    };
    Ok(Some(SlipSummary {
        median,
        share_above_transition: above as f64 / n as f64,
        loaded_samples: n,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(side: Side, slip: &[f64], force: &[f64]) -> ContactSeries {
        ContactSeries {
            name: format!("s_{}", side.suffix()),
            side,
            slip_speed: slip.to_vec(),
            normal_force: force.to_vec(),
        }
    }

    #[test]
    fn only_loaded_samples_count() {
        // A planted right foot (slip 0.01 under load, fast swing unloaded) and a dragged left foot.
        let right = sphere(
            Side::Right,
            &[0.01, 0.02, 0.0, 3.0, 4.0],
            &[300.0, 500.0, 400.0, 0.0, 5.0],
        );
        let left = sphere(Side::Left, &[1.5, 1.6, 1.4], &[200.0, 250.0, 100.0]);
        let all = [right, left];
        let r = slip_summary(&all, Some(Side::Right), 20.0, 0.1)
            .unwrap()
            .unwrap();
        assert_eq!(r.loaded_samples, 3);
        assert_eq!(r.median, 0.01);
        assert_eq!(r.share_above_transition, 0.0);
        let l = slip_summary(&all, Some(Side::Left), 20.0, 0.1)
            .unwrap()
            .unwrap();
        assert_eq!(l.median, 1.5);
        assert_eq!(l.share_above_transition, 1.0);
        let both = slip_summary(&all, None, 20.0, 0.1).unwrap().unwrap();
        assert_eq!(both.loaded_samples, 6);
        assert_eq!(both.median, 0.5 * (0.02 + 1.4));
        assert_eq!(both.share_above_transition, 0.5);
    }

    #[test]
    fn nothing_loaded_and_bad_input() {
        let airborne = [sphere(Side::Right, &[1.0, 2.0], &[0.0, 0.0])];
        assert_eq!(slip_summary(&airborne, None, 20.0, 0.1).unwrap(), None);
        let ragged = [sphere(Side::Left, &[1.0], &[0.0, 0.0])];
        let e = slip_summary(&ragged, None, 20.0, 0.1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("contact s_l"), "{e}");
        let nan = [sphere(Side::Left, &[f64::NAN], &[30.0])];
        assert!(slip_summary(&nan, None, 20.0, 0.1).is_err());
    }
}
