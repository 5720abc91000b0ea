//! Steps: heel strikes of both feet, their alternation, cadence and the stance share of each foot.
//!
//! Input: the stance phases of each foot ([`Stance`], from the GRF or the kinematic event detector)
//! over a record of duration T = t_last − t_first. A *step* is an observed heel strike.
//!
//! - steps per side: the number of observed heel strikes of that foot;
//! - *landings*: the steps of both feet in time order, where a step of one foot less than
//!   `bilateral_window_s` after a step of the other foot joins that step's landing (a two-footed
//!   landing); alternation = (consecutive landing pairs that are both one-footed and by different
//!   feet) / (consecutive landing pairs). Walking: 1; hopping on one leg or on both legs together: 0.
//!   Undefined (`None`) with fewer than two landings;
//! - step imbalance = |R − L| / max(R, L) of the pooled step counts; *beyond parity* =
//!   Σ_records max(|R_k − L_k| − 1, 0) / Σ_records max(R_k, L_k): a perfectly alternating walk
//!   that starts and ends with the same foot has one step more on that foot in every record (19
//!   steps in a 10.5-s episode at 109 steps/min: 10 / 9, an imbalance of 10 %), so the raw figure
//!   over short records cannot tell that parity from extra steps; beyond parity it is 0, and a
//!   hopping or dragging record keeps all but one of its excess;
//! - cadence = 60 · (n − 1) / (t_n − t_1) steps/min over the n steps of both feet (60 / mean step
//!   time; every foot's heel strike counts). Undefined with fewer than two steps;
//! - stance share of a foot = Σ (toe-off − heel strike) / T over its stances, each clipped to the
//!   record (a stance under way at the first sample starts there, one under way at the last sample
//!   ends there): the share of the time the foot is on the ground. With a force record,
//!   [`loaded_time`] gives the stance time directly (also for a foot that never leaves the ground).
//!
//! Several records pool their counts and durations ([`StepStats::merge`]): cadence and shares are then
//! ratios of sums, not means of per-record ratios.

use crate::events::Stance;
use crate::record::Side;

/// Step counts and durations of one or several records (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepStats {
    /// Observed heel strikes `[right, left]`.
    pub steps: [usize; 2],
    /// Consecutive landing pairs.
    pub landing_pairs: usize,
    /// Consecutive landing pairs that alternate feet (both one-footed, different feet).
    pub alternating_pairs: usize,
    /// Σ (n − 1) over records: step intervals.
    pub step_intervals: usize,
    /// Σ (t_n − t_1) over records: time from the first to the last step, s.
    pub step_span_s: f64,
    /// Time on the ground `[right, left]`, s.
    pub stance_s: [f64; 2],
    /// Σ over records of max(|R − L| − 1, 0): steps beyond the one a record's parity explains.
    pub excess_steps: usize,
    /// Σ over records of max(R, L).
    pub larger_side_steps: usize,
    /// Recorded time T, s.
    pub duration_s: f64,
}

fn index(side: Side) -> usize {
    match side {
        Side::Right => 0,
        Side::Left => 1,
    }
}

impl StepStats {
    /// Counts of one record spanning `[t_first, t_last]` (s) with the stances of each foot.
    /// `bilateral_window_s` (s): steps of the two feet closer than this are one two-footed landing.
    pub fn of_record(
        t_first: f64,
        t_last: f64,
        right: &[Stance],
        left: &[Stance],
        bilateral_window_s: f64,
    ) -> StepStats {
        let mut stats = StepStats {
            duration_s: t_last - t_first,
            ..StepStats::default()
        };
        let mut steps: Vec<(f64, Side)> = Vec::new();
        for (side, stances) in [(Side::Right, right), (Side::Left, left)] {
            for (i, s) in stances.iter().enumerate() {
                let start = s.heel_strike_s.max(t_first);
                // A stance without a detected toe-off lasts until the foot's next heel strike (or
                // the record's end), so stances never overlap and the share stays ≤ 1.
                let next = stances.get(i + 1).map_or(t_last, |n| n.heel_strike_s);
                let end = s.toe_off_s.unwrap_or(next).min(next).min(t_last);
                stats.stance_s[index(side)] += (end - start).max(0.0);
                if s.heel_strike_observed {
                    stats.steps[index(side)] += 1;
                    steps.push((s.heel_strike_s, side));
                }
            }
        }
        stats.excess_steps = stats.steps[0].abs_diff(stats.steps[1]).saturating_sub(1);
        stats.larger_side_steps = stats.steps[0].max(stats.steps[1]);
        steps.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let (Some(first), Some(last)) = (steps.first(), steps.last())
            && steps.len() >= 2
        {
            stats.step_intervals = steps.len() - 1;
            stats.step_span_s = last.0 - first.0;
        }
        // Landings: (time of the first step, side, two-footed).
        let mut landings: Vec<(f64, Side, bool)> = Vec::new();
        for &(t, side) in &steps {
            match landings.last_mut() {
                Some(last) if !last.2 && last.1 != side && t - last.0 < bilateral_window_s => {
                    last.2 = true;
                }
                _ => landings.push((t, side, false)),
            }
        }
        for pair in landings.windows(2) {
            stats.landing_pairs += 1;
            if !pair[0].2 && !pair[1].2 && pair[0].1 != pair[1].1 {
                stats.alternating_pairs += 1;
            }
        }
        stats
    }

    /// Adds the counts of another record.
    pub fn merge(&mut self, other: &StepStats) {
        for i in 0..2 {
            self.steps[i] += other.steps[i];
            self.stance_s[i] += other.stance_s[i];
        }
        self.excess_steps += other.excess_steps;
        self.larger_side_steps += other.larger_side_steps;
        self.landing_pairs += other.landing_pairs;
        self.alternating_pairs += other.alternating_pairs;
        self.step_intervals += other.step_intervals;
        self.step_span_s += other.step_span_s;
        self.duration_s += other.duration_s;
    }

    /// Observed heel strikes of `side`.
    pub fn steps(&self, side: Side) -> usize {
        self.steps[index(side)]
    }

    /// |R − L| / max(R, L) of the pooled counts; `None` without a step.
    pub fn imbalance(&self) -> Option<f64> {
        let most = self.steps[0].max(self.steps[1]);
        (most > 0).then(|| self.steps[0].abs_diff(self.steps[1]) as f64 / most as f64)
    }

    /// Σ max(|R_k − L_k| − 1, 0) / Σ max(R_k, L_k) over the records (see the module doc); `None`
    /// without a step.
    pub fn imbalance_beyond_parity(&self) -> Option<f64> {
        (self.larger_side_steps > 0)
            .then(|| self.excess_steps as f64 / self.larger_side_steps as f64)
    }

    /// Share (0..1) of consecutive landings that alternate feet; `None` without a landing pair.
    pub fn alternation(&self) -> Option<f64> {
        (self.landing_pairs > 0).then(|| self.alternating_pairs as f64 / self.landing_pairs as f64)
    }

    /// Steps per minute; `None` with fewer than two steps in every record.
    pub fn cadence_steps_per_min(&self) -> Option<f64> {
        (self.step_intervals > 0 && self.step_span_s > 0.0)
            .then(|| 60.0 * self.step_intervals as f64 / self.step_span_s)
    }

    /// Share (0..1) of the recorded time `side`'s foot is on the ground; `None` for no recorded time.
    pub fn stance_share(&self, side: Side) -> Option<f64> {
        (self.duration_s > 0.0).then(|| self.stance_s[index(side)] / self.duration_s)
    }
}

/// Time (s) during which `force` (N, sampled at `time`) is at least `threshold` (N): each sample
/// holds until the next one (the last sample adds nothing).
pub fn loaded_time(time: &[f64], force: &[f64], threshold: f64) -> f64 {
    time.windows(2)
        .zip(force)
        .filter(|(_, f)| **f >= threshold)
        .map(|(t, _)| t[1] - t[0])
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stance(hs: f64, to: f64) -> Stance {
        Stance {
            heel_strike_s: hs,
            heel_strike_observed: true,
            toe_off_s: Some(to),
        }
    }

    #[test]
    fn a_stance_without_toe_off_ends_at_the_next_heel_strike() {
        let open = Stance {
            heel_strike_s: 0.0,
            heel_strike_observed: true,
            toe_off_s: None,
        };
        let w = StepStats::of_record(0.0, 2.0, &[open, stance(1.0, 1.5)], &[], 0.05);
        // 0–1 s (until the next strike) + 1–1.5 s of 2 s; counting the open stance to the record's
        // end would give 2.5 / 2.
        assert!((w.stance_share(Side::Right).unwrap() - 0.75).abs() < 1e-12);
    }

    /// Parity: a perfectly alternating record with an odd number of steps has one more on one foot;
    /// pooled over records the raw imbalance keeps every such step, beyond parity none. A record with
    /// a double step on one foot keeps it; hopping keeps all but one.
    #[test]
    fn step_imbalance_beyond_parity_ignores_the_odd_step_of_each_record() {
        let walk = |first: f64, n: usize| {
            // Steps every 0.5 s, left first: left at first, first + 1, …; right in between.
            let (mut right, mut left) = (Vec::new(), Vec::new());
            for k in 0..n {
                let t = first + 0.5 * k as f64;
                let s = stance(t, t + 0.6);
                if k % 2 == 0 {
                    left.push(s)
                } else {
                    right.push(s)
                }
            }
            StepStats::of_record(0.0, first + 0.5 * n as f64, &right, &left, 0.1)
        };
        let mut pooled = StepStats::default();
        for _ in 0..10 {
            pooled.merge(&walk(0.2, 19));
        }
        assert_eq!(pooled.steps, [90, 100]);
        assert!((pooled.imbalance().unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(pooled.imbalance_beyond_parity(), Some(0.0));
        assert_eq!(pooled.alternation(), Some(1.0));
        // One record with an extra left step (left at 0.2, 0.7 and 1.2, right at 1.7, left 2.2):
        // 4 left against 1 right: beyond parity (4 − 1 − 1) / 4.
        let left: Vec<Stance> = [0.2, 0.7, 1.2, 2.2].map(|t| stance(t, t + 0.3)).to_vec();
        let right = [stance(1.7, 2.1)];
        let double = StepStats::of_record(0.0, 2.6, &right, &left, 0.1);
        assert_eq!(double.steps, [1, 4]);
        assert!((double.imbalance_beyond_parity().unwrap() - 2.0 / 4.0).abs() < 1e-12);
        assert_eq!(StepStats::default().imbalance(), None);
        assert_eq!(StepStats::default().imbalance_beyond_parity(), None);
    }

    #[test]
    fn walking_alternates_hopping_does_not() {
        // Walking: right at 0, 1, 2 s, left at 0.5, 1.5 s; stances 0.6 s.
        let right: Vec<Stance> = [0.0, 1.0, 2.0].map(|t| stance(t, t + 0.6)).to_vec();
        let left: Vec<Stance> = [0.5, 1.5].map(|t| stance(t, t + 0.6)).to_vec();
        let w = StepStats::of_record(0.0, 2.5, &right, &left, 0.1);
        assert_eq!(w.steps, [3, 2]);
        assert_eq!(w.alternation(), Some(1.0));
        assert_eq!(w.cadence_steps_per_min(), Some(120.0)); // 4 intervals in 2 s
        assert!((w.stance_share(Side::Right).unwrap() - 1.7 / 2.5).abs() < 1e-12); // last clipped
        assert!((w.stance_share(Side::Left).unwrap() - 1.2 / 2.5).abs() < 1e-12);
        // Hopping on the left leg, right foot dragged (one stance through the whole record).
        let dragged = [Stance {
            heel_strike_s: 0.0,
            heel_strike_observed: false,
            toe_off_s: None,
        }];
        let hops: Vec<Stance> = [0.2, 0.7, 1.2, 1.7].map(|t| stance(t, t + 0.2)).to_vec();
        let h = StepStats::of_record(0.0, 2.0, &dragged, &hops, 0.1);
        assert_eq!(h.steps, [0, 4]);
        assert_eq!(h.alternation(), Some(0.0));
        assert_eq!(h.stance_share(Side::Right), Some(1.0));
        // Two-footed hops: both feet land within 20 ms, right first then left first.
        let r: Vec<Stance> = [0.0, 0.51, 1.0].map(|t| stance(t, t + 0.2)).to_vec();
        let l: Vec<Stance> = [0.02, 0.5, 1.01].map(|t| stance(t, t + 0.2)).to_vec();
        let b = StepStats::of_record(0.0, 1.5, &r, &l, 0.1);
        assert_eq!((b.landing_pairs, b.alternation()), (2, Some(0.0)));
        // Pooling two records: ratios of sums.
        let mut pooled = w;
        pooled.merge(&h);
        assert_eq!(pooled.steps, [3, 6]);
        assert_eq!(pooled.alternation(), Some(4.0 / 7.0));
        assert_eq!(pooled.cadence_steps_per_min(), Some(60.0 * 7.0 / 3.5));
        let t = [0.0, 0.1, 0.2, 0.4];
        assert!((loaded_time(&t, &[30.0, 5.0, 20.0, 0.0], 20.0) - 0.3).abs() < 1e-12);
        // Fewer than two steps: no alternation, no cadence.
        let none = StepStats::of_record(0.0, 1.0, &[stance(0.3, 0.8)], &[], 0.1);
        assert_eq!(
            (none.alternation(), none.cadence_steps_per_min()),
            (None, None)
        );
    }
}
