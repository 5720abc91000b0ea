//! Gait events: heel strikes and toe-offs per foot.
//!
//! Two detectors:
//! - [`detect_heel_strikes`] — from the vertical ground reaction force, threshold with hysteresis
//!   (the way force-plate events are found). Used for simulated episodes.
//! - [`detect_events_kinematic`] — from landmark positions relative to the pelvis (Zeni, Richards &
//!   Higginson 2008, "Two simple methods for determining gait events during treadmill and overground
//!   walking using kinematic data", Gait & Posture 27(4):710–714, doi:10.1016/j.gaitpost.2007.07.007):
//!   heel strike at the maxima of heel x − pelvis x, toe-off at the minima of toe x − pelvis x. Used for
//!   imitation data, which has no forces.
//!
//! Event times are interpolated between samples (linear threshold crossing, parabolic extremum), so
//! a cycle's duration is not quantised to the step size.

use crate::error::{AnalysisError, Result};
use crate::record::check_channel;

/// One stance phase of one foot: it begins at a heel strike and ends at a toe-off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stance {
    /// Heel-strike (initial contact) time, s; the first sample's time when not observed.
    pub heel_strike_s: f64,
    /// False for a stance already under way at the first sample: its toe-off is a real event (used
    /// for the contralateral foot's phases) but it starts no gait cycle.
    pub heel_strike_observed: bool,
    /// Toe-off time, s; `None` when the record ends during this stance.
    pub toe_off_s: Option<f64>,
}

/// Thresholds of the GRF event detector. All defaults are for the thesis model (67.39 kg, body
/// weight ≈ 661 N) simulated at 100 Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactThresholds {
    /// Contact begins when the vertical GRF rises to at least this value, N. Default 20 N (≈ 3 % of
    /// body weight): above the force a foot resting on a contact sphere's soft boundary produces, far
    /// below the ≈ 1 body-weight loading peak, so the heel-strike time is within one step of the true
    /// first contact.
    pub on_n: f64,
    /// Contact ends when the vertical GRF falls below this value, N. Default 10 N. The 10 N band
    /// between `off_n` and `on_n` is the hysteresis: chatter of a Hunt–Crossley contact around a single
    /// threshold cannot split one stance into several.
    pub off_n: f64,
    /// Contacts shorter than this are bounces or toe scuffs, not stances, and are discarded, s.
    /// Default 0.1 s: a walking stance lasts 0.5–0.8 s, impact bounces last a few tens of ms.
    pub min_stance_s: f64,
    /// Two contacts separated by a flight shorter than this are one stance (the foot bounced at
    /// impact), s. Default 0.05 s: far shorter than any swing phase (≥ 0.3 s).
    pub min_flight_s: f64,
}

impl Default for ContactThresholds {
    fn default() -> Self {
        ContactThresholds {
            on_n: 20.0,
            off_n: 10.0,
            min_stance_s: 0.1,
            min_flight_s: 0.05,
        }
    }
}

impl ContactThresholds {
    fn validate(&self) -> Result<()> {
        let ok = self.on_n.is_finite()
            && self.off_n.is_finite()
            && self.off_n <= self.on_n
            && self.min_stance_s.is_finite()
            && self.min_stance_s >= 0.0
            && self.min_flight_s.is_finite()
            && self.min_flight_s >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(AnalysisError::input(
                "ContactThresholds",
                format!(
                    "expected finite values with off_n <= on_n and non-negative durations, found {self:?}"
                ),
            ))
        }
    }
}

/// Stance phases of one foot from its vertical GRF (N) sampled at `time` (s).
///
/// A stance starts when the force rises through `on_n` (the heel strike) and ends when it falls
/// below `off_n` (the toe-off); both instants are linearly interpolated between samples. Contacts
/// separated by less than `min_flight_s` are merged, then contacts shorter than `min_stance_s` are
/// dropped. A contact already under way at the first sample has no observed heel strike: it is kept
/// with `heel_strike_observed: false` when it ends inside the record (its toe-off is an event), dropped
/// otherwise. A contact still under way at the last sample is kept with `toe_off_s: None` when it has
/// lasted `min_stance_s`.
pub fn detect_heel_strikes(
    time: &[f64],
    grf_vertical: &[f64],
    thresholds: &ContactThresholds,
) -> Result<Vec<Stance>> {
    thresholds.validate()?;
    check_channel("time", time, time.len())?;
    check_channel("grf_vertical", grf_vertical, time.len())?;
    let n = time.len();
    if n < 2 {
        return Ok(Vec::new());
    }
    // Raw contact intervals: (start, end, start observed).
    let mut raw: Vec<(f64, Option<f64>, bool)> = Vec::new();
    let mut in_contact = grf_vertical[0] >= thresholds.on_n;
    let mut start = time[0];
    let mut start_observed = false;
    for i in 1..n {
        let (f0, f1) = (grf_vertical[i - 1], grf_vertical[i]);
        if !in_contact && f1 >= thresholds.on_n {
            in_contact = true;
            start = crossing_time(time[i - 1], time[i], f0, f1, thresholds.on_n);
            start_observed = true;
        } else if in_contact && f1 < thresholds.off_n {
            in_contact = false;
            let end = crossing_time(time[i - 1], time[i], f0, f1, thresholds.off_n);
            raw.push((start, Some(end), start_observed));
        }
    }
    if in_contact {
        raw.push((start, None, start_observed));
    }
    // Merge contacts separated by a short flight (impact bounce).
    let mut merged: Vec<(f64, Option<f64>, bool)> = Vec::new();
    for c in raw {
        if let Some(last) = merged.last_mut()
            && let Some(end) = last.1
            && c.0 - end < thresholds.min_flight_s
        {
            last.1 = c.1;
            continue;
        }
        merged.push(c);
    }
    let t_end = time[n - 1];
    Ok(merged
        .into_iter()
        .filter(|&(s, e, observed)| {
            if observed {
                e.unwrap_or(t_end) - s >= thresholds.min_stance_s
            } else {
                e.is_some()
            }
        })
        .map(|(s, e, observed)| Stance {
            heel_strike_s: s,
            heel_strike_observed: observed,
            toe_off_s: e,
        })
        .collect())
}

/// Time at which the linear interpolant between `(t0, f0)` and `(t1, f1)` reaches `level`.
fn crossing_time(t0: f64, t1: f64, f0: f64, f1: f64, level: f64) -> f64 {
    let df = f1 - f0;
    if df.abs() < f64::EPSILON {
        return t1;
    }
    (t0 + (level - f0) / df * (t1 - t0)).clamp(t0, t1)
}

/// Settings of the kinematic (Zeni 2008) event detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicEvents {
    /// Successive heel strikes (and successive toe-offs) of one foot are at least this far apart, s;
    /// smaller extrema are ripples, not events. Default 0.6 s (a stride lasts 0.9–1.4 s).
    pub min_stride_s: f64,
}

impl Default for KinematicEvents {
    fn default() -> Self {
        KinematicEvents { min_stride_s: 0.6 }
    }
}

/// Stance phases of one foot from landmark positions (Zeni et al. 2008,
/// doi:10.1016/j.gaitpost.2007.07.007): heel strikes at the local maxima of `heel_x_rel_pelvis`
/// (heel x − pelvis x, m), toe-offs at the local minima of `toe_x_rel_pelvis` (toe x − pelvis x, m).
///
/// Extrema closer than `min_stride_s` to a larger one are ignored; extrema at the first or last
/// sample are not events. Each heel strike is paired with the first toe-off before the next heel
/// strike (`None` if there is none, e.g. at the end of the record). A toe-off before the first heel
/// strike becomes a stance with `heel_strike_observed: false`.
pub fn detect_events_kinematic(
    time: &[f64],
    heel_x_rel_pelvis: &[f64],
    toe_x_rel_pelvis: &[f64],
    settings: &KinematicEvents,
) -> Result<Vec<Stance>> {
    check_channel("time", time, time.len())?;
    check_channel("heel_x_rel_pelvis", heel_x_rel_pelvis, time.len())?;
    check_channel("toe_x_rel_pelvis", toe_x_rel_pelvis, time.len())?;
    if !(settings.min_stride_s.is_finite() && settings.min_stride_s >= 0.0) {
        return Err(AnalysisError::input(
            "KinematicEvents.min_stride_s",
            format!(
                "expected a non-negative duration in s, found {}",
                settings.min_stride_s
            ),
        ));
    }
    let strikes = extrema(time, heel_x_rel_pelvis, 1.0, settings.min_stride_s);
    let offs = extrema(time, toe_x_rel_pelvis, -1.0, settings.min_stride_s);
    let mut stances = Vec::with_capacity(strikes.len() + 1);
    let first_hs = strikes.first().copied().unwrap_or(f64::INFINITY);
    if let Some(&to) = offs.first().filter(|&&to| to < first_hs) {
        stances.push(Stance {
            heel_strike_s: time[0],
            heel_strike_observed: false,
            toe_off_s: Some(to),
        });
    }
    stances.extend(strikes.iter().enumerate().map(|(k, &hs)| {
        let next = strikes.get(k + 1).copied().unwrap_or(f64::INFINITY);
        Stance {
            heel_strike_s: hs,
            heel_strike_observed: true,
            toe_off_s: offs.iter().copied().find(|&to| to > hs && to < next),
        }
    }));
    Ok(stances)
}

/// Times of the interior local maxima of `sign * x`, at least `min_gap` apart (larger extrema win),
/// refined by a parabola through the extremum and its neighbours. Sorted ascending.
fn extrema(time: &[f64], x: &[f64], sign: f64, min_gap: f64) -> Vec<f64> {
    let n = x.len();
    if n < 3 {
        return Vec::new();
    }
    let mut candidates: Vec<usize> = (1..n - 1)
        .filter(|&i| sign * x[i] > sign * x[i - 1] && sign * x[i] >= sign * x[i + 1])
        .collect();
    candidates.sort_by(|&a, &b| (sign * x[b]).total_cmp(&(sign * x[a])));
    let mut accepted: Vec<usize> = Vec::new();
    for c in candidates {
        if accepted
            .iter()
            .all(|&a| (time[a] - time[c]).abs() >= min_gap)
        {
            accepted.push(c);
        }
    }
    accepted.sort_unstable();
    accepted
        .into_iter()
        .map(|i| {
            // Vertex of the parabola through the three samples (non-uniform spacing allowed).
            let (t0, t1, t2) = (time[i - 1], time[i], time[i + 1]);
            let (y0, y1, y2) = (x[i - 1], x[i], x[i + 1]);
            let d01 = (y1 - y0) / (t1 - t0);
            let d12 = (y2 - y1) / (t2 - t1);
            let curvature = (d12 - d01) / (t2 - t0);
            if curvature.abs() < f64::EPSILON {
                t1
            } else {
                // Newton form p(t) = y0 + d01 (t − t0) + c (t − t0)(t − t1); p'(t) = 0 at the vertex.
                let tv = 0.5 * (t0 + t1) - d01 / (2.0 * curvature);
                tv.clamp(t0, t2)
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|i| i as f64 * dt).collect()
    }

    #[test]
    fn threshold_crossings_are_interpolated_with_hysteresis() {
        let t = grid(8, 0.1);
        // Rises through 20 N between 0.1 and 0.2 s, chatters between 12 and 25 N (stays in contact
        // thanks to the 10 N off threshold), falls below 10 N between 0.6 and 0.7 s.
        let f = [0.0, 10.0, 30.0, 12.0, 25.0, 15.0, 14.0, 6.0];
        let s = detect_heel_strikes(&t, &f, &ContactThresholds::default()).unwrap();
        assert_eq!(s.len(), 1);
        assert!((s[0].heel_strike_s - 0.15).abs() < 1e-12); // 10 → 30 N crosses 20 N halfway
        assert!((s[0].toe_off_s.unwrap() - 0.65).abs() < 1e-12); // 14 → 6 N crosses 10 N halfway
    }

    #[test]
    fn bounces_are_merged_or_rejected_and_edge_contacts_handled() {
        let dt = 0.01;
        let t = grid(200, dt);
        let mut f = vec![0.0; 200];
        // In contact at the start (no observed heel strike) until 0.2 s.
        f[..20].fill(300.0);
        // A 30 ms scuff at 0.5 s: too short to be a stance.
        f[50..53].fill(60.0);
        // Impact bounce: 20 ms contact at 1.0 s, 20 ms flight, then a 0.5 s stance.
        f[100..102].fill(80.0);
        f[104..154].fill(500.0);
        // A stance still under way at the end (started at 1.8 s, lasts ≥ 0.1 s).
        f[180..].fill(400.0);
        let s = detect_heel_strikes(&t, &f, &ContactThresholds::default()).unwrap();
        assert_eq!(s.len(), 3, "{s:?}");
        // The initial contact keeps only its toe-off (300 → 0 N crosses 10 N at 0.19967 s).
        assert!(!s[0].heel_strike_observed);
        assert!((s[0].toe_off_s.unwrap() - 0.199_667).abs() < 1e-5);
        let s = &s[1..];
        assert!(s.iter().all(|st| st.heel_strike_observed));
        assert!((s[0].heel_strike_s - 0.9925).abs() < 1e-9, "{s:?}"); // 0 → 80 N crosses 20 N
        assert!((s[0].toe_off_s.unwrap() - 1.5398).abs() < 1e-3);
        assert!((s[1].heel_strike_s - 1.7905).abs() < 1e-3);
        assert_eq!(s[1].toe_off_s, None);
    }

    #[test]
    fn bad_thresholds_and_lengths_are_errors() {
        let t = grid(3, 0.1);
        let bad = ContactThresholds {
            on_n: 5.0,
            off_n: 10.0,
            ..Default::default()
        };
        assert!(detect_heel_strikes(&t, &[0.0; 3], &bad).is_err());
        let e = detect_heel_strikes(&t, &[0.0; 2], &ContactThresholds::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "grf_vertical: expected 3 samples (same as `time`), found 2"
        );
    }

    #[test]
    fn kinematic_events_find_extrema_between_samples() {
        // heel x − pelvis x = 0.3 cos(2π (t − 0.123) / 1.0): maxima at 0.123 + k s.
        let dt = 0.01;
        let t = grid(350, dt);
        let heel: Vec<f64> = t
            .iter()
            .map(|&t| 0.3 * (2.0 * std::f64::consts::PI * (t - 0.123)).cos())
            .collect();
        // toe minima half a cycle later.
        let toe: Vec<f64> = heel.iter().map(|h| h + 0.1).collect();
        let s = detect_events_kinematic(&t, &heel, &toe, &KinematicEvents::default()).unwrap();
        assert_eq!(s.len(), 4);
        assert!(s.iter().all(|st| st.heel_strike_observed));
        for (k, st) in s.iter().enumerate() {
            assert!(
                (st.heel_strike_s - (0.123 + k as f64)).abs() < 2e-4,
                "{st:?}"
            );
        }
        for st in &s[..3] {
            assert!((st.toe_off_s.unwrap() - st.heel_strike_s - 0.5).abs() < 4e-4);
        }
        assert_eq!(s[3].toe_off_s, None); // its toe-off (3.623 s) is after the last sample (3.49 s)
    }
}
