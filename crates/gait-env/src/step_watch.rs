//! Lever 8, early termination on a repeated step: the episode ends when one foot strikes the ground
//! twice without a strike of the other foot between them.
//!
//! Steps are detected online, as `gait_analysis`'s GRF event detector finds them offline
//! ([`gait_analysis::events::ContactThresholds`], defaults): each foot's vertical ground reaction
//! force (the sum of its spheres') starts a contact when it rises to `on_n` (20 N) and ends it when it
//! falls below `off_n` (10 N), each at the sample interval of the crossing (start: its first instant,
//! end: its last); a contact that starts less than `min_flight_s` (0.05 s) after the foot's last one
//! ended is the same stance (a bounce); a contact becomes a *step* (a heel strike) once it has lasted
//! `min_stance_s` (0.1 s), so a toe scuff is not one. On seeded random force records the steps are
//! the offline detector's observed heel strikes (tested). A stance under way when the
//! episode starts is no step (as the detector marks a stance under way at a record's first sample).
//!
//! Why: the committed walking policy's prosthetic foot strikes 12 % more often than the intact one
//! (docs/walking.md); step alternation 0.93. Steps per side, their balance and alternation are issue
//! 13's measures, and none of the reward terms sees them.

use gait_analysis::events::ContactThresholds;

/// Slack on the duration comparisons, s: times are sums of 10-ms steps, so 0.6 − 0.5 may read
/// 0.0999…
const TIME_SLACK_S: f64 = 1e-9;

/// The step detector's state for both feet (serialisable: part of [`crate::EnvSnapshot`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepWatch {
    /// Per foot (plan order): whether it is in contact (with the hysteresis).
    in_contact: Vec<bool>,
    /// Per foot: time the current (or last) contact started, s.
    contact_start: Vec<f64>,
    /// Per foot: time the last contact ended, s ([`f64::MIN`] before any: finite, so the snapshot's
    /// JSON holds it).
    contact_end: Vec<f64>,
    /// Per foot: whether the current (or last) contact has been counted as a step (or was under way
    /// at the start, and so never counts).
    counted: Vec<bool>,
    /// The foot of the last step.
    last_step: Option<usize>,
    /// Time of the last sample, s.
    last_time: f64,
    /// Per foot: steps counted so far.
    steps: Vec<u64>,
}

impl Default for StepWatch {
    fn default() -> Self {
        StepWatch::new(&[], 0.0)
    }
}

impl StepWatch {
    /// The detector at an episode's start at `time` (s) with the feet's vertical forces `forces` (N):
    /// a loaded foot is in a stance under way, never counted as a step.
    pub fn new(forces: &[f64], time: f64) -> StepWatch {
        let on = ContactThresholds::default().on_n;
        let loaded: Vec<bool> = forces.iter().map(|&f| f >= on).collect();
        StepWatch {
            counted: loaded.clone(),
            in_contact: loaded,
            contact_start: vec![time; forces.len()],
            contact_end: vec![f64::MIN; forces.len()],
            last_step: None,
            last_time: time,
            steps: vec![0; forces.len()],
        }
    }

    /// Steps counted per foot since the episode's start.
    pub fn steps(&self) -> &[u64] {
        &self.steps
    }

    /// Advances to `time` (s) with the feet's vertical forces `forces` (N). Returns the foot that
    /// has just stepped again without a step of another foot since its last one (feet counted at
    /// one sample are taken in plan order).
    pub fn update(&mut self, forces: &[f64], time: f64) -> Option<usize> {
        let t = ContactThresholds::default();
        let mut repeated = None;
        // A threshold crossing lies between the last sample and this one; like the offline
        // detector's interpolated crossings, a contact starts at the earlier end of that interval
        // and ends at the later, so durations agree with it to within the interpolation.
        let previous = std::mem::replace(&mut self.last_time, time);
        for (foot, &force) in forces.iter().enumerate().take(self.in_contact.len()) {
            if !self.in_contact[foot] && force >= t.on_n {
                self.in_contact[foot] = true;
                if previous - self.contact_end[foot] >= t.min_flight_s - TIME_SLACK_S {
                    self.contact_start[foot] = previous;
                    self.counted[foot] = false;
                }
            } else if self.in_contact[foot] && force < t.off_n {
                self.in_contact[foot] = false;
                self.contact_end[foot] = time;
            }
            if self.in_contact[foot]
                && !self.counted[foot]
                && time - self.contact_start[foot] >= t.min_stance_s - TIME_SLACK_S
            {
                self.counted[foot] = true;
                self.steps[foot] += 1;
                if self.last_step == Some(foot) {
                    repeated = repeated.or(Some(foot));
                }
                self.last_step = Some(foot);
            }
        }
        repeated
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Vertical forces of two feet sampled every 10 ms from `(right, left)` per sample; per sample
    /// after the first, the foot of a repeated step.
    fn run(samples: &[(f64, f64)]) -> Vec<Option<usize>> {
        let (r0, l0) = samples[0];
        let mut watch = StepWatch::new(&[r0, l0], 0.0);
        samples[1..]
            .iter()
            .enumerate()
            .map(|(i, &(r, l))| watch.update(&[r, l], (i + 1) as f64 * 0.01))
            .collect()
    }

    /// `n` samples of the two forces.
    fn hold(n: usize, r: f64, l: f64) -> Vec<(f64, f64)> {
        vec![(r, l); n]
    }

    #[test]
    fn alternating_steps_never_repeat() {
        // Right loaded at the start; left strikes, right lifts and strikes, left lifts and strikes.
        let mut s = hold(20, 600.0, 0.0);
        s.extend(hold(20, 300.0, 300.0));
        s.extend(hold(30, 0.0, 600.0));
        s.extend(hold(20, 300.0, 300.0));
        s.extend(hold(30, 600.0, 0.0));
        s.extend(hold(20, 300.0, 300.0));
        assert!(run(&s).iter().all(Option::is_none));
    }

    #[test]
    fn a_second_step_of_one_foot_is_reported() {
        // Left strikes, lifts for 0.2 s and strikes again while the right stays loaded.
        let mut s = hold(10, 600.0, 0.0);
        s.extend(hold(20, 300.0, 300.0));
        s.extend(hold(20, 600.0, 0.0));
        s.extend(hold(20, 300.0, 300.0));
        let events = run(&s);
        let reported: Vec<usize> = events.iter().flatten().copied().collect();
        assert_eq!(reported, vec![1]);
        // Reported once the second contact has lasted 0.1 s: its force crossed 20 N between samples
        // 49 and 50, so at sample 59 (index 58 of the samples after the first).
        assert_eq!(events.iter().position(Option::is_some), Some(58));
    }

    #[test]
    fn bounces_scuffs_and_the_starting_stance_are_not_steps() {
        // Left strikes; a 30-ms bounce (flight < 50 ms) is the same stance; a 50-ms scuff
        // (< 0.1 s loaded) after a real swing is no step; the right foot, loaded from the start,
        // never counts, so the left's next real step is its second: reported.
        let mut s = hold(10, 600.0, 0.0);
        s.extend(hold(15, 300.0, 300.0));
        s.extend(hold(3, 600.0, 0.0));
        s.extend(hold(15, 300.0, 300.0));
        s.extend(hold(20, 600.0, 0.0));
        s.extend(hold(5, 550.0, 50.0));
        s.extend(hold(20, 600.0, 0.0));
        let quiet = run(&s);
        assert!(quiet.iter().all(Option::is_none), "{quiet:?}");
        s.extend(hold(15, 300.0, 300.0));
        assert_eq!(run(&s).iter().flatten().count(), 1);
    }

    /// The online steps are the observed heel strikes of `gait_analysis::events::detect_heel_strikes`
    /// (the offline detector `tfa eval` counts steps with), in the same order, on seeded random
    /// force records: loaded and unloaded phases of 20 ms to 0.6 s per foot, durations kept a sample
    /// away from the thresholds' 50-ms flight and 100-ms stance (where interpolated crossings and
    /// samples may disagree by one sample).
    #[test]
    fn online_steps_are_the_offline_detectors_heel_strikes() {
        use rand::{RngExt, SeedableRng};
        let durations = [2usize, 3, 8, 12, 15, 20, 30, 45, 60];
        for seed in 0..20u64 {
            let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
            let n = 600;
            let mut feet = [vec![0.0; n], vec![0.0; n]];
            for trace in &mut feet {
                let mut i = 0;
                let mut loaded = rng.random::<bool>();
                while i < n {
                    let d = durations[rng.random_range(0..durations.len())];
                    let force = if loaded {
                        rng.random_range(100.0..700.0)
                    } else {
                        0.0
                    };
                    for f in trace.iter_mut().skip(i).take(d) {
                        *f = force;
                    }
                    i += d;
                    loaded = !loaded;
                }
            }
            let time: Vec<f64> = (0..n).map(|i| i as f64 * 0.01).collect();
            let mut offline = Vec::new();
            for (foot, trace) in feet.iter().enumerate() {
                let stances = gait_analysis::events::detect_heel_strikes(
                    &time,
                    trace,
                    &ContactThresholds::default(),
                )
                .unwrap();
                for s in stances.iter().filter(|s| s.heel_strike_observed) {
                    // A stance still under way at the end is kept only once it lasted 0.1 s: the
                    // online count needs the same.
                    offline.push((s.heel_strike_s, foot));
                }
            }
            offline.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut watch = StepWatch::new(&[feet[0][0], feet[1][0]], 0.0);
            let mut online = Vec::new();
            for i in 1..n {
                let before = watch.steps().to_vec();
                watch.update(&[feet[0][i], feet[1][i]], time[i]);
                for (foot, (&now, &was)) in watch.steps().iter().zip(&before).enumerate() {
                    online.extend(std::iter::repeat_n(foot, (now - was) as usize));
                }
            }
            let offline_feet: Vec<usize> = offline.iter().map(|s| s.1).collect();
            // Steps of both feet counted at one sample may come out in either order.
            let (mut a, mut b) = (online.clone(), offline_feet.clone());
            a.sort();
            b.sort();
            assert_eq!(
                a, b,
                "seed {seed}: online {online:?}, offline {offline_feet:?}"
            );
        }
    }

    #[test]
    fn forces_between_the_thresholds_keep_the_state() {
        // 15 N neither starts (< 20 N) nor ends (≥ 10 N) a contact.
        let mut s = hold(10, 600.0, 0.0);
        s.extend(hold(30, 600.0, 15.0));
        assert!(run(&s).iter().all(Option::is_none));
        let mut watch = StepWatch::new(&[600.0, 0.0], 0.0);
        for i in 1..30 {
            watch.update(&[600.0, 15.0], i as f64 * 0.01);
        }
        assert!(!watch.in_contact[1]);
    }
}
