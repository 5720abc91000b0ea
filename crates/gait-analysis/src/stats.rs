//! Summaries over seeds, folds and episodes: the sample mean and standard deviation every table of
//! the project reports (mean ± sd), and grouping of runs by configuration in the order they first
//! appear (the order of a grid's points).

/// Mean and sample standard deviation (divisor n − 1) of `values`; the sd is 0 for one value, and
/// both are NaN for none.
///
/// ```
/// let (mean, sd) = gait_analysis::stats::mean_sd(&[1.0, 2.0, 3.0, 4.0]);
/// assert_eq!(mean, 2.5);
/// assert!((sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-12);
/// assert_eq!(gait_analysis::stats::mean_sd(&[7.0]), (7.0, 0.0));
/// ```
pub fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = match values.len() {
        0 => f64::NAN,
        1 => 0.0,
        _ => (values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
    };
    (mean, sd)
}

/// Circular mean and circular sd of values on a circle of circumference `period` (e.g. phase
/// offsets in % of a cycle, period 100): θ̄ = atan2(mean sin θ, mean cos θ), sd = √(−2 ln R̄) with
/// R̄ the mean resultant length (Mardia & Jupp 2000, §2.3), both back in the values' units; the
/// mean lies in (−period/2, period/2]. Offsets of +48 % and −45 % average to ≈ −48.5 %, not +1.5 %.
/// NaN for no values, or when the directions cancel (R̄ ≈ 0: no mean direction).
pub fn circular_mean_sd(values: &[f64], period: f64) -> (f64, f64) {
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let to_angle = std::f64::consts::TAU / period;
    let n = values.len() as f64;
    let (sin, cos) = values.iter().fold((0.0, 0.0), |(s, c), &v| {
        let (vs, vc) = (v * to_angle).sin_cos();
        (s + vs, c + vc)
    });
    let resultant = (sin * sin + cos * cos).sqrt() / n;
    if resultant < 1e-12 {
        return (f64::NAN, f64::NAN);
    }
    let mean = sin.atan2(cos) / to_angle;
    // (−2 ln R is −0.0 for R = 1, and `max` may keep the sign of a zero: it would print as "-0".)
    let variance = -2.0 * resultant.min(1.0).ln();
    let sd = if variance > 0.0 {
        variance.sqrt() / to_angle
    } else {
        0.0
    };
    (mean, sd)
}

/// `items` grouped by key, groups and their members in first-appearance order.
///
/// ```
/// let groups = gait_analysis::stats::group_in_order([("b", 1), ("a", 2), ("b", 3)]);
/// assert_eq!(groups, vec![("b", vec![1, 3]), ("a", vec![2])]);
/// ```
pub fn group_in_order<K: PartialEq, V>(
    items: impl IntoIterator<Item = (K, V)>,
) -> Vec<(K, Vec<V>)> {
    let mut groups: Vec<(K, Vec<V>)> = Vec::new();
    for (key, value) in items {
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, members)) => members.push(value),
            None => groups.push((key, vec![value])),
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_mean_of_phase_offsets_wraps() {
        let (m, sd) = circular_mean_sd(&[48.0, -45.0], 100.0);
        assert!((m - -48.5).abs() < 1e-9, "{m}");
        assert!(sd > 0.0 && sd < 5.0, "{sd}");
        let (m, sd) = circular_mean_sd(&[10.0, 10.0, 10.0], 100.0);
        assert!((m - 10.0).abs() < 1e-12 && sd.abs() < 1e-6, "{m} {sd}");
        // Small spreads: the circular sd tends to the linear population sd.
        let (m, sd) = circular_mean_sd(&[-1.0, 1.0], 100.0);
        assert!(m.abs() < 1e-12 && (sd - 1.0).abs() < 1e-3, "{m} {sd}");
        assert!(circular_mean_sd(&[0.0, 50.0], 100.0).0.is_nan());
    }

    #[test]
    fn empty_input_gives_nan_and_no_groups() {
        let (m, s) = mean_sd(&[]);
        assert!(m.is_nan() && s.is_nan());
        assert!(group_in_order(Vec::<(u8, u8)>::new()).is_empty());
    }

    #[test]
    fn sd_is_the_sample_sd_not_the_population_sd() {
        // Population sd of [0, 2] is 1; the sample sd √2.
        assert!((mean_sd(&[0.0, 2.0]).1 - 2f64.sqrt()).abs() < 1e-15);
    }
}
