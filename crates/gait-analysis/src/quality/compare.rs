//! Two simulations of one policy side by side (tfa against OpenSim, `tfa compare-rollouts`): the
//! gait-quality measures of both, their relative difference, and the RMS difference of two
//! trajectories over a common window.
//!
//! For measure m with values a (first rollout) and b (second):
//! - **relative difference** d = (b − a) / |a|, defined when both exist, a ≠ 0, and the measure has a
//!   ratio ([`QualityMeasure::has_ratio`]: not the step count or the recorded time, which grow with
//!   the episode's length — cadence is their comparable form);
//! - **within a tolerance** τ: |d| ≤ τ;
//! - **RMS difference** of two sampled trajectories x, y over their first n common samples:
//!   √(Σ (x_i − y_i)² / n).
//!
//! The relative difference of a measure near zero (a pelvis that barely moves, a planted foot's
//! slip) is large for small absolute changes; the table shows the values beside it so a reader can
//! tell.

use super::GaitQuality;
use super::table::{LAYOUT, QualityMeasure};
use crate::record::Side;

/// One measure × side of two rollouts (and of the reference, when given).
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonRow {
    /// The measure.
    pub measure: QualityMeasure,
    /// Foot; `None` for both feet / the whole body.
    pub side: Option<Side>,
    /// The first rollout's value.
    pub a: Option<f64>,
    /// The second rollout's value.
    pub b: Option<f64>,
    /// (b − a) / |a| (see the module doc).
    pub relative_difference: Option<f64>,
    /// The reference's value (the imitation data), when given.
    pub reference: Option<f64>,
}

impl ComparisonRow {
    /// Whether |relative difference| ≤ `tolerance`; `None` when the difference is undefined.
    pub fn within(&self, tolerance: f64) -> Option<bool> {
        self.relative_difference.map(|d| d.abs() <= tolerance)
    }
}

/// (b − a) / |a| when both exist and a ≠ 0.
pub fn relative_difference(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if a != 0.0 => Some((b - a) / a.abs()),
        _ => None,
    }
}

/// The gait-quality rows of rollouts `a` and `b` (and `reference`), in the table order of
/// [`super::quality_rows`].
pub fn compare_quality(
    a: &GaitQuality,
    b: &GaitQuality,
    reference: Option<&GaitQuality>,
) -> Vec<ComparisonRow> {
    LAYOUT
        .iter()
        .map(|&(measure, side)| {
            let va = measure.value(a, side);
            let vb = measure.value(b, side);
            ComparisonRow {
                measure,
                side,
                a: va,
                b: vb,
                relative_difference: if measure.has_ratio() {
                    relative_difference(va, vb)
                } else {
                    None
                },
                reference: reference.and_then(|r| measure.value(r, side)),
            }
        })
        .collect()
}

/// √(Σ (x_i − y_i)² / n) over the first `n` samples of both; `None` when `n` is 0 or either is
/// shorter than `n`.
pub fn rms_difference(x: &[f64], y: &[f64], n: usize) -> Option<f64> {
    if n == 0 || x.len() < n || y.len() < n {
        return None;
    }
    let sum: f64 = x[..n]
        .iter()
        .zip(&y[..n])
        .map(|(a, b)| (a - b) * (a - b))
        .sum();
    Some((sum / n as f64).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_of_a_constant_offset_is_the_offset() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [0.5, 1.5, 2.5, 10.0];
        assert_eq!(rms_difference(&x, &y, 3), Some(0.5));
        assert_eq!(rms_difference(&x, &y, 5), None);
        assert_eq!(rms_difference(&x, &y, 0), None);
    }

    #[test]
    fn relative_difference_is_signed_and_scaled_by_the_first() {
        assert_eq!(relative_difference(Some(2.0), Some(2.5)), Some(0.25));
        assert_eq!(relative_difference(Some(-2.0), Some(-2.5)), Some(-0.25));
        assert_eq!(relative_difference(Some(0.0), Some(1.0)), None);
        assert_eq!(relative_difference(None, Some(1.0)), None);
        let row = ComparisonRow {
            measure: QualityMeasure::Cadence,
            side: None,
            a: Some(2.0),
            b: Some(2.5),
            relative_difference: Some(0.25),
            reference: None,
        };
        assert_eq!(row.within(0.2), Some(false));
        assert_eq!(row.within(0.3), Some(true));
    }
}
