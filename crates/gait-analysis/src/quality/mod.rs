//! Gait-quality measures: what separates walking from skating or hopping.
//!
//! **Why these exist.** The thesis's symmetry measures (RMSE, symmetry angle, trend symmetry) cannot
//! tell walking from skating. Trend symmetry (TS) compares the *trends* of two waveforms after
//! removing their means, not their scales, and it rewards a small waveform: TS ≤ (σ_small/σ_large)²
//! whatever the shapes ([`crate::symmetry::TrendSymmetry`]). In our runs a policy that dragged its
//! stiff intact leg along on its toes scored a right-knee TS of 0.015 ("excellent") while that knee
//! moved through 0.12 of the imitation's range (0.12² ≈ 0.014). TS alone does not separate walking
//! from skating; read it together with the range ratios and the foot slip below.
//!
//! [`gait_quality`] computes, over one or several records (pooled: sums of counts and durations, all
//! samples together), per side where it applies:
//!
//! | measure | formula | walking | skating / hopping |
//! |---|---|---|---|
//! | foot slip ([`slip`]) | median of \|v_P,horizontal\| over the loaded samples of the foot's spheres (normal force > `sphere_load_n`), v_P the velocity of the foot's material point at the sphere's contact point | < 0.1 m/s | ≈ drag speed |
//! | slip share | share of those samples with \|v_P\| > v_trans (the contact's friction transition velocity, 0.1 m/s in the thesis model) | ≈ 0 | → 1 |
//! | steps ([`steps`]) | observed heel strikes per foot | equal per side | 0 on a dragged foot |
//! | step imbalance | \|R − L\| / max(R, L) of the pooled steps; *beyond parity*: Σ_k max(\|R_k − L_k\| − 1, 0) / Σ_k max(R_k, L_k) over the records k (a walk that starts and ends on one foot has one step more on it in every record) | 0 | → 1 |
//! | alternation | alternating / all consecutive landing pairs (two feet within `bilateral_window_s` = one landing) | 1 | 0 |
//! | cadence | 60 (n − 1)/(t_n − t_1) steps/min over all steps | 100–120 | — |
//! | stride length ([`travel`]) | pelvis forward travel between successive heel strikes of a foot, mean | ≈ 1.2–1.5 m | — |
//! | stance share | time loaded / record time per foot: vertical GRF ≥ the heel-strike threshold (GRF detection) or Σ heel strike → toe-off (kinematic detection) | ≈ 0.6 | 1 on a dragged foot |
//! | range ([`ranges`]) | P95 − P5 of hip flexion, knee and ankle angle, ° | — | — |
//! | range ratio | range(model) / range(reference) | ≈ 1 | ≪ 1 for a stiff leg |
//! | pelvis speed | (x(t_last) − x(t_first)) / (t_last − t_first) of `pelvis_tx`, m/s | ≈ 1.2–1.4 | — |
//!
//! Events come from [`QualitySettings::detection`]: the vertical GRF for simulated episodes, and for
//! imitation data either the same GRF events on the force its kinematic playback holds
//! ([`EpisodeRecord::grf_from_contacts`], as `tfa eval` counts it, so that both records treat a stance
//! under way at the first sample alike) or the kinematic (Zeni 2008) detector. Foot slip needs [`EpisodeRecord::contacts`],
//! which a simulation records; for a reference motion it needs a kinematic playback on the model
//! (penetration and Hertz force per sphere without dynamics) that fills the same field, after which
//! [`gait_quality`] reports it unchanged. [`table`] lays the measures out as model / reference / ratio
//! rows. [`compare`] puts two rollouts of one policy side by side.

pub mod compare;
pub mod ranges;
pub mod slip;
pub mod steps;
pub mod table;
pub mod travel;

pub use compare::{ComparisonRow, compare_quality, relative_difference, rms_difference};
pub use ranges::{percentile, percentile_span};
pub use slip::{ContactSeries, SlipSummary, loaded_slip, slip_summary};
pub use steps::{StepStats, loaded_time};
pub use table::{
    QualityMeasure, QualityRow, REFERENCE_SLIP_NOTE, quality_csv, quality_episodes_csv,
    quality_episodes_markdown, quality_markdown, quality_rows,
};
pub use travel::{Travel, stride_lengths};

use crate::cycles::{EventDetection, detect_events};
use crate::error::{AnalysisError, Result};
use crate::events::ContactThresholds;
use crate::record::{EpisodeRecord, Joint, Side};

/// Settings of [`gait_quality`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QualitySettings {
    /// How heel strikes and toe-offs are found: GRF thresholds for simulated episodes,
    /// kinematic events for imitation data.
    pub detection: EventDetection,
    /// A contact sphere is loaded (its slip counts) when its normal force exceeds this, N. Default:
    /// the heel-strike threshold [`ContactThresholds::on_n`] (20 N, ≈ 3 % of body weight), so a sphere
    /// counts when it alone would start a stance.
    pub sphere_load_n: f64,
    /// Friction transition velocity v_trans of the model's Hunt–Crossley contact, m/s (no default: take
    /// it from the model's contact parameters; the thesis model's is 0.1 m/s).
    pub transition_velocity_m_s: f64,
    /// Heel strikes of the two feet closer than this are one two-footed landing (a hop), s. Default
    /// 0.1 s: a walking step lasts ≈ 0.5 s, double support starts with one heel strike, never two.
    pub bilateral_window_s: f64,
}

impl QualitySettings {
    /// Settings with the defaults and the model's transition velocity (m/s).
    pub fn new(transition_velocity_m_s: f64, detection: EventDetection) -> QualitySettings {
        QualitySettings {
            detection,
            sphere_load_n: ContactThresholds::default().on_n,
            transition_velocity_m_s,
            bilateral_window_s: 0.1,
        }
    }

    fn validate(&self) -> Result<()> {
        let checks = [
            (
                "QualitySettings.transition_velocity_m_s",
                self.transition_velocity_m_s,
                self.transition_velocity_m_s > 0.0,
                "a positive speed in m/s",
            ),
            (
                "QualitySettings.sphere_load_n",
                self.sphere_load_n,
                self.sphere_load_n >= 0.0,
                "a non-negative force in N",
            ),
            (
                "QualitySettings.bilateral_window_s",
                self.bilateral_window_s,
                self.bilateral_window_s >= 0.0,
                "a non-negative duration in s",
            ),
        ];
        for (field, value, ok, expected) in checks {
            if !(value.is_finite() && ok) {
                return Err(AnalysisError::input(
                    field,
                    format!("expected {expected}, found {value}"),
                ));
            }
        }
        Ok(())
    }
}

/// Measures of one foot (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideQuality {
    /// Observed heel strikes.
    pub steps: usize,
    /// Share (0..1) of the recorded time the foot is on the ground.
    pub stance_share: Option<f64>,
    /// Mean pelvis travel per stride of this foot, m; `None` without `pelvis_tx` or a whole stride.
    pub stride_length_m: Option<f64>,
    /// Number of strides behind `stride_length_m`.
    pub strides: usize,
    /// Slip of the loaded samples of this foot's spheres; `None` without contact series or loaded
    /// samples.
    pub slip: Option<SlipSummary>,
    /// P95 − P5 span of hip flexion, knee angle, ankle angle ([`Joint::ALL`] order), degrees.
    pub ranges_deg: [f64; 3],
}

impl SideQuality {
    /// Range of `joint`, degrees.
    pub fn range_deg(&self, joint: Joint) -> f64 {
        let i = Joint::ALL.iter().position(|&j| j == joint).unwrap_or(0);
        self.ranges_deg[i]
    }
}

/// Gait-quality measures of one or several records (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaitQuality {
    /// Number of records pooled.
    pub records: usize,
    /// Recorded time, s (sum over records).
    pub duration_s: f64,
    /// Right (intact) foot.
    pub right: SideQuality,
    /// Left (prosthetic) foot.
    pub left: SideQuality,
    /// Slip of the loaded samples of both feet together.
    pub slip: Option<SlipSummary>,
    /// True when every record held contact series (slip is then `None` only for want of load).
    pub contacts_recorded: bool,
    /// The transition velocity the slip shares were computed with, m/s.
    pub transition_velocity_m_s: f64,
    /// Share (0..1) of consecutive landings that alternate feet.
    pub alternation: Option<f64>,
    /// Steps per minute.
    pub cadence_steps_per_min: Option<f64>,
    /// Mean forward speed of the pelvis, m/s; `None` unless every record holds `pelvis_tx`.
    pub pelvis_speed_m_s: Option<f64>,
    /// The pooled step counts behind the step measures.
    pub step_stats: StepStats,
}

impl GaitQuality {
    /// Measures of `side`.
    pub fn side(&self, side: Side) -> &SideQuality {
        match side {
            Side::Right => &self.right,
            Side::Left => &self.left,
        }
    }

    /// Range ratio of `joint` on `side`: this record's span / `reference`'s; `None` when the
    /// reference's span is 0.
    pub fn range_ratio(&self, reference: &GaitQuality, side: Side, joint: Joint) -> Option<f64> {
        let r = reference.side(side).range_deg(joint);
        (r > 0.0).then(|| self.side(side).range_deg(joint) / r)
    }
}

/// The measures of `records` pooled (see the module doc). Each record is validated; errors name the
/// record (`records[k]`) and its field.
pub fn gait_quality(records: &[EpisodeRecord], settings: &QualitySettings) -> Result<GaitQuality> {
    settings.validate()?;
    if records.is_empty() {
        return Err(AnalysisError::input(
            "records",
            "expected at least one record, found none",
        ));
    }
    let in_record = |k: usize| {
        move |e: AnalysisError| match e {
            AnalysisError::Input { field, expected } => AnalysisError::Input {
                field: format!("records[{k}].{field}"),
                expected,
            },
            other => other,
        }
    };
    let mut steps = StepStats::default();
    let mut travel = Travel::default();
    let every_pelvis = records.iter().all(|r| r.pelvis_tx.is_some());
    let every_contact = records.iter().all(|r| r.contacts.is_some());
    let mut contacts: Vec<ContactSeries> = Vec::new();
    let mut angles: [[Vec<f64>; 3]; 2] = Default::default();
    let mut duration = 0.0;
    for (k, record) in records.iter().enumerate() {
        record.validate().map_err(in_record(k))?;
        let right =
            detect_events(record, Side::Right, &settings.detection).map_err(in_record(k))?;
        let left = detect_events(record, Side::Left, &settings.detection).map_err(in_record(k))?;
        let (t0, t1) = (record.time[0], record.time[record.len() - 1]);
        duration += t1 - t0;
        let mut record_steps =
            StepStats::of_record(t0, t1, &right, &left, settings.bilateral_window_s);
        if let (EventDetection::Grf(thresholds), Some(grf)) = (&settings.detection, &record.grf) {
            // The force says directly when a foot is loaded, also for a foot that never leaves the
            // ground (whose contact the event detector drops: it has neither heel strike nor toe-off).
            for (s, side) in Side::BOTH.into_iter().enumerate() {
                record_steps.stance_s[s] =
                    loaded_time(&record.time, grf.get(side), thresholds.on_n);
            }
        }
        steps.merge(&record_steps);
        if let (true, Some(x)) = (every_pelvis, &record.pelvis_tx) {
            travel.merge(&Travel::of_record(&record.time, x, &right, &left));
        }
        if every_contact {
            contacts.extend(record.contacts.iter().flatten().cloned());
        }
        for (s, side) in Side::BOTH.into_iter().enumerate() {
            for (j, joint) in Joint::ALL.into_iter().enumerate() {
                angles[s][j].extend_from_slice(record.leg(side).get(joint));
            }
        }
    }
    let slip = |side: Option<Side>| {
        slip_summary(
            &contacts,
            side,
            settings.sphere_load_n,
            settings.transition_velocity_m_s,
        )
    };
    let side_quality = |s: usize, side: Side| -> Result<SideQuality> {
        let mut ranges_deg = [0.0; 3];
        for (j, range) in ranges_deg.iter_mut().enumerate() {
            *range = percentile_span(&angles[s][j]).unwrap_or(0.0).to_degrees();
        }
        Ok(SideQuality {
            steps: steps.steps(side),
            stance_share: steps.stance_share(side),
            stride_length_m: travel.stride_length(side).filter(|_| every_pelvis),
            strides: match side {
                Side::Right => travel.strides_r.len(),
                Side::Left => travel.strides_l.len(),
            },
            slip: slip(Some(side))?,
            ranges_deg,
        })
    };
    Ok(GaitQuality {
        records: records.len(),
        duration_s: duration,
        right: side_quality(0, Side::Right)?,
        left: side_quality(1, Side::Left)?,
        slip: slip(None)?,
        contacts_recorded: every_contact,
        transition_velocity_m_s: settings.transition_velocity_m_s,
        alternation: steps.alternation(),
        cadence_steps_per_min: steps.cadence_steps_per_min(),
        pelvis_speed_m_s: travel.pelvis_speed().filter(|_| every_pelvis),
        step_stats: steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::events::KinematicEvents;
    use crate::synthetic::{FootMotion, SyntheticFoot, SyntheticGait};

    const V_TRANS: f64 = 0.1;

    fn grf_settings() -> QualitySettings {
        QualitySettings::new(V_TRANS, EventDetection::default())
    }

    /// A gait with every stride the same (ranges are exact) and no toe scuffs (loaded = stance).
    fn regular(left_amplitude: f64) -> SyntheticGait {
        SyntheticGait {
            stride_variability: 0.0,
            toe_scuffs: false,
            left_amplitude,
            ..SyntheticGait::default()
        }
    }

    /// Foot records with a given foot motion under both feet (the slip primitive's input).
    fn with_feet(mut record: EpisodeRecord, right: FootMotion, left: FootMotion) -> EpisodeRecord {
        let foot = |motion| SyntheticFoot {
            motion,
            duration_s: record.time[record.len() - 1],
            dt: record.dt,
            ..SyntheticFoot::default()
        };
        record.contacts = Some(vec![
            foot(right).contact_series("r_heel", Side::Right),
            foot(left).contact_series("l_heel", Side::Left),
        ]);
        record
    }

    #[test]
    fn planted_dragged_and_rolling_feet() {
        let rolling = FootMotion::Rolling {
            angular_velocity_rad_s: 30.0,
            oscillation_rad: 0.5,
        };
        let record = with_feet(
            SyntheticGait::default().record(),
            FootMotion::Planted,
            FootMotion::Dragged { speed_m_s: 1.5 },
        );
        let q = gait_quality(std::slice::from_ref(&record), &grf_settings()).unwrap();
        assert!(q.contacts_recorded);
        let r = q.right.slip.unwrap();
        assert_eq!((r.median, r.share_above_transition), (0.0, 0.0));
        let l = q.left.slip.unwrap();
        assert!((l.median - 1.5).abs() < 1e-9, "{l:?}");
        assert_eq!(l.share_above_transition, 1.0);
        // A rolling foot: the sphere centre moves at R ω (≈ 1 m/s) but the material point touching
        // the ground does not slip.
        let rolling_record = with_feet(SyntheticGait::default().record(), rolling, rolling);
        let q = gait_quality(&[rolling_record], &grf_settings()).unwrap();
        let s = q.slip.unwrap();
        assert!(s.median < 1e-9 && s.share_above_transition == 0.0, "{s:?}");
        let centre = SyntheticFoot {
            motion: rolling,
            ..SyntheticFoot::default()
        }
        .centre_speed();
        let mut sorted = centre.clone();
        sorted.sort_by(f64::total_cmp);
        assert!(sorted[sorted.len() / 2] > 0.5, "{:?}", &sorted[..5]);
    }

    #[test]
    fn walking_gait_has_known_steps_cadence_stride_and_speed() {
        let gait = regular(0.85);
        let q = gait_quality(&[gait.record()], &grf_settings()).unwrap();
        // Heel strikes: right 0.3 + 1.1 k ≤ 10 s (9), left 0.85 + 1.1 k (9).
        assert_eq!((q.right.steps, q.left.steps), (9, 9));
        assert_eq!(q.alternation, Some(1.0));
        // 17 step intervals of 0.55 s: 60 / 0.55 steps/min (events within a sample of the truth).
        let cadence = q.cadence_steps_per_min.unwrap();
        assert!((cadence - 60.0 / 0.55).abs() < 0.3, "{cadence}");
        // Stride = speed × period = 1.43 m; speed 1.3 m/s.
        for side in Side::BOTH {
            let stride = q.side(side).stride_length_m.unwrap();
            assert!((stride - 1.43).abs() < 1e-3, "{side:?}: {stride}");
        }
        assert!((q.pelvis_speed_m_s.unwrap() - 1.3).abs() < 1e-12);
        // Stance: 62 % / 58 % of the stride, less the part of the GRF rise and fall below the
        // 20 N / 10 N thresholds.
        let (sr, sl) = (q.right.stance_share.unwrap(), q.left.stance_share.unwrap());
        assert!(
            (0.59..0.62).contains(&sr) && (0.55..0.58).contains(&sl),
            "{sr} {sl}"
        );
        // No contact series: no slip, and that is said.
        assert!(!q.contacts_recorded && q.slip.is_none());
        // The kinematic detector on the same gait (what the reference gets) agrees on the steps.
        let kin = QualitySettings::new(
            V_TRANS,
            EventDetection::Kinematic(KinematicEvents::default()),
        );
        // (Zeni's detector can take a secondary heel maximum in the last ≈ 0.6 s of a record for a
        // heel strike, as the next stride's larger maximum that would suppress it lies beyond the
        // record: at most one extra step per foot, at the end.)
        let k = gait_quality(&[gait.kinematics_only()], &kin).unwrap();
        assert!((9..=10).contains(&k.right.steps) && (9..=10).contains(&k.left.steps));
        assert!(k.alternation.unwrap() >= 16.0 / 18.0, "{:?}", k.alternation);
    }

    #[test]
    fn a_dragged_leg_takes_no_step() {
        let q = gait_quality(&[regular(0.85).dragging_right_foot()], &grf_settings()).unwrap();
        assert_eq!((q.right.steps, q.left.steps), (0, 9));
        assert_eq!(q.alternation, Some(0.0));
        assert_eq!(q.right.stance_share, Some(1.0));
        assert_eq!(q.right.stride_length_m, None);
        // Cadence counts the hopping leg's steps: one per stride.
        assert!((q.cadence_steps_per_min.unwrap() - 60.0 / 1.1).abs() < 0.2);
    }

    #[test]
    fn range_ratio_of_a_half_amplitude_leg() {
        let model = gait_quality(&[regular(0.5).record()], &grf_settings()).unwrap();
        let reference = gait_quality(&[regular(1.0).record()], &grf_settings()).unwrap();
        for joint in Joint::ALL {
            let l = model.range_ratio(&reference, Side::Left, joint).unwrap();
            let r = model.range_ratio(&reference, Side::Right, joint).unwrap();
            assert!((l - 0.5).abs() < 1e-12, "{joint:?}: {l}");
            assert!((r - 1.0).abs() < 1e-12, "{joint:?}: {r}");
        }
        // The reference's knee moves through ≈ 60° (the synthetic swing flexion).
        let knee = reference.right.range_deg(Joint::Knee);
        assert!((50.0..70.0).contains(&knee), "{knee}");
    }

    #[test]
    fn pooling_and_errors_name_the_record() {
        let a = regular(0.85).record();
        let q1 = gait_quality(std::slice::from_ref(&a), &grf_settings()).unwrap();
        let q2 = gait_quality(&[a.clone(), a.clone()], &grf_settings()).unwrap();
        assert_eq!(q2.right.steps, 2 * q1.right.steps);
        assert_eq!(q2.records, 2);
        assert!((q2.duration_s - 2.0 * q1.duration_s).abs() < 1e-12);
        assert_eq!(q2.cadence_steps_per_min, q1.cadence_steps_per_min);
        let mut bad = a.clone();
        bad.pelvis_tx.as_mut().unwrap().pop();
        let e = gait_quality(&[a.clone(), bad], &grf_settings())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("records[1].pelvis_tx: expected"), "{e}");
        assert!(gait_quality(&[], &grf_settings()).is_err());
        let e = gait_quality(&[a], &QualitySettings::new(0.0, EventDetection::default()))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("QualitySettings.transition_velocity_m_s"),
            "{e}"
        );
    }
}
