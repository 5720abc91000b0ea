//! Smoothing filters for the prosthesis-torque figure (thesis Fig. 4.9): a centred moving average
//! followed by a Savitzky–Golay filter.
//!
//! Savitzky & Golay (1964), "Smoothing and differentiation of data by simplified least squares
//! procedures", Analytical Chemistry 36(8):1627–1639, doi:10.1021/ac60214a047. The coefficients are
//! computed here by least squares (not taken from the paper's tables, which contain misprints; see
//! Steinier, Termonia & Deltour 1972, doi:10.1021/ac60319a045), and tested against known values.
//!
//! Edges: the moving average shrinks its window symmetrically near the ends (so a linear signal
//! passes unchanged); the Savitzky–Golay filter evaluates the polynomial fitted to the first / last
//! full window at the edge samples (SciPy's `savgol_filter(mode="interp")` behaves the same way).

use crate::error::{AnalysisError, Result};
use crate::record::{EpisodeRecord, check_finite};

/// Smoothing of the prosthesis torques before they are cut into cycles (thesis Fig. 4.9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorqueSmoothing {
    /// Moving-average window, s. Default 0.11 s (thesis).
    pub moving_average_s: f64,
    /// Savitzky–Golay window, s, converted to an odd number of samples (at least the smallest odd
    /// number above the order).
    /// Default 0.11 s (11 samples at the environment's 0.01 s step; the thesis gives the order only).
    pub savgol_window_s: f64,
    /// Savitzky–Golay polynomial order. Default 3 (thesis).
    pub savgol_order: usize,
}

impl Default for TorqueSmoothing {
    fn default() -> Self {
        TorqueSmoothing {
            moving_average_s: 0.11,
            savgol_window_s: 0.11,
            savgol_order: 3,
        }
    }
}

impl TorqueSmoothing {
    /// `signal` (sampled every `dt` s) smoothed by the moving average, then Savitzky–Golay.
    /// Signals shorter than the Savitzky–Golay window get the moving average only.
    pub fn apply(&self, signal: &[f64], dt: f64) -> Result<Vec<f64>> {
        let averaged = moving_average(signal, dt, self.moving_average_s)?;
        // Smallest odd window longer than the order.
        let min_window = if self.savgol_order.is_multiple_of(2) {
            self.savgol_order + 1
        } else {
            self.savgol_order + 2
        };
        let window = odd_window(self.savgol_window_s, dt, "TorqueSmoothing.savgol_window_s")?
            .max(min_window);
        if averaged.len() < window {
            return Ok(averaged);
        }
        savitzky_golay(&averaged, window, self.savgol_order)
    }

    /// A copy of `record` with both prosthesis torque series smoothed (no-op without torques).
    pub fn smooth_record(&self, record: &EpisodeRecord) -> Result<EpisodeRecord> {
        record.validate()?;
        let mut out = record.clone();
        if let Some(p) = &mut out.prosthesis {
            p.knee = self.apply(&p.knee, record.dt)?;
            p.ankle = self.apply(&p.ankle, record.dt)?;
        }
        Ok(out)
    }
}

/// Window of `window_s` seconds at step `dt` as an odd number of samples ≥ 1:
/// `round(window_s / dt)`, plus one if even.
fn odd_window(window_s: f64, dt: f64, field: &str) -> Result<usize> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(AnalysisError::input(
            "dt",
            format!("expected a positive step size in s, found {dt}"),
        ));
    }
    if !(window_s.is_finite() && window_s >= 0.0) {
        return Err(AnalysisError::input(
            field,
            format!("expected a non-negative window in s, found {window_s}"),
        ));
    }
    let n = ((window_s / dt).round() as usize).max(1);
    Ok(if n.is_multiple_of(2) { n + 1 } else { n })
}

/// Centred moving average over `window_s` seconds of a signal sampled every `dt` seconds.
///
/// The window is `round(window_s / dt)` samples, made odd by adding one (0.11 s at 0.01 s → 11
/// samples, at 0.005 s → 23). Near the ends the half-width shrinks to the available samples on both
/// sides, so the first and last samples are unchanged and linear trends are preserved.
pub fn moving_average(signal: &[f64], dt: f64, window_s: f64) -> Result<Vec<f64>> {
    check_finite("moving_average signal", signal)?;
    let half_max = odd_window(window_s, dt, "moving_average window_s")? / 2;
    let n = signal.len();
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for v in signal {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + v);
    }
    Ok((0..n)
        .map(|i| {
            let half = half_max.min(i).min(n - 1 - i);
            let (lo, hi) = (i - half, i + half + 1);
            (prefix[hi] - prefix[lo]) / (hi - lo) as f64
        })
        .collect())
}

/// Least-squares Savitzky–Golay weights: the value at offset `x0` (samples from the window centre,
/// `−h ≤ x0 ≤ h`) of the degree-`order` polynomial fitted to a window of `window = 2h + 1` samples.
///
/// With the design matrix `A[j][k] = u_jᵏ` (`u_j = (j − h)/h`, scaled for conditioning) the fitted
/// value is `p(u0)ᵀ (AᵀA)⁻¹ Aᵀ y`, so the weights are `A (AᵀA)⁻¹ p(u0)` with `p(u0)_k = u0ᵏ`.
/// `x0 = 0` gives the classic smoothing coefficients, e.g. 5 points, order 2 or 3:
/// `[−3, 12, 17, 12, −3] / 35`.
pub fn savgol_coefficients(window: usize, order: usize, x0: f64) -> Result<Vec<f64>> {
    if window.is_multiple_of(2) || window <= order {
        return Err(AnalysisError::input(
            "savitzky_golay window",
            format!("expected an odd window longer than the order {order}, found {window}"),
        ));
    }
    let h = (window / 2) as f64;
    if !(x0.is_finite() && x0.abs() <= h) {
        return Err(AnalysisError::input(
            "savitzky_golay evaluation offset",
            format!("expected an offset within ±{h} samples, found {x0}"),
        ));
    }
    if window == 1 {
        return Ok(vec![1.0]);
    }
    let m = order + 1;
    let u: Vec<f64> = (0..window).map(|j| (j as f64 - h) / h).collect();
    let powers = |x: f64| -> Vec<f64> { (0..m).map(|k| x.powi(k as i32)).collect() };
    let rows: Vec<Vec<f64>> = u.iter().map(|&x| powers(x)).collect();
    // Gram matrix AᵀA.
    let mut gram = vec![vec![0.0; m]; m];
    for row in &rows {
        for a in 0..m {
            for b in 0..m {
                gram[a][b] += row[a] * row[b];
            }
        }
    }
    let y = solve(gram, powers(x0 / h)).ok_or_else(|| {
        AnalysisError::input(
            "savitzky_golay",
            format!("least-squares system singular for window {window}, order {order}"),
        )
    })?;
    Ok(rows
        .iter()
        .map(|row| row.iter().zip(&y).map(|(a, b)| a * b).sum())
        .collect())
}

/// Solves `a x = b` by Gaussian elimination with partial pivoting; `None` if singular.
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (upper, lower) = a.split_at_mut(col + 1);
        let pivot_row = &upper[col];
        for (i, row) in lower.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[col + 1 + i] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}

/// Savitzky–Golay smoothing of `signal` with an odd `window` (samples) and polynomial `order`.
/// Interior samples use the centred weights; the first and last `window / 2` samples take the value
/// of the polynomial fitted to the first / last full window. Needs `signal.len() ≥ window`.
pub fn savitzky_golay(signal: &[f64], window: usize, order: usize) -> Result<Vec<f64>> {
    check_finite("savitzky_golay signal", signal)?;
    let centre = savgol_coefficients(window, order, 0.0)?;
    let n = signal.len();
    if n < window {
        return Err(AnalysisError::input(
            "savitzky_golay signal",
            format!("expected at least {window} samples (the window), found {n}"),
        ));
    }
    let h = window / 2;
    let dot = |w: &[f64], start: usize| -> f64 {
        w.iter()
            .zip(&signal[start..start + window])
            .map(|(a, b)| a * b)
            .sum()
    };
    let mut out = vec![0.0; n];
    for (i, o) in out.iter_mut().enumerate().take(n - h).skip(h) {
        *o = dot(&centre, i - h);
    }
    for i in 0..h {
        let w = savgol_coefficients(window, order, i as f64 - h as f64)?;
        out[i] = dot(&w, 0);
        let w_end = savgol_coefficients(window, order, h as f64 - i as f64)?;
        out[n - 1 - i] = dot(&w_end, n - window);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_coeffs(window: usize, order: usize, numerators: &[f64], denominator: f64) {
        let c = savgol_coefficients(window, order, 0.0).unwrap();
        assert_eq!(c.len(), numerators.len());
        for (a, b) in c.iter().zip(numerators) {
            assert!((a - b / denominator).abs() < 1e-12, "{c:?}");
        }
    }

    #[test]
    fn smoothing_coefficients_match_published_tables() {
        // Savitzky & Golay (1964) Table I (as corrected by Steinier et al. 1972).
        assert_coeffs(5, 2, &[-3.0, 12.0, 17.0, 12.0, -3.0], 35.0);
        assert_coeffs(5, 3, &[-3.0, 12.0, 17.0, 12.0, -3.0], 35.0);
        assert_coeffs(7, 3, &[-2.0, 3.0, 6.0, 7.0, 6.0, 3.0, -2.0], 21.0);
        assert_coeffs(
            9,
            4,
            &[15.0, -55.0, 30.0, 135.0, 179.0, 135.0, 30.0, -55.0, 15.0],
            429.0,
        );
        assert_coeffs(
            11,
            3,
            &[
                -36.0, 9.0, 44.0, 69.0, 84.0, 89.0, 84.0, 69.0, 44.0, 9.0, -36.0,
            ],
            429.0,
        );
        // Order 0 is the moving average.
        assert_coeffs(5, 0, &[1.0; 5], 5.0);
    }

    #[test]
    fn cubic_filter_reproduces_cubics_including_edges() {
        let x: Vec<f64> = (0..40)
            .map(|i| {
                let t = i as f64 * 0.1;
                1.0 - 2.0 * t + 0.5 * t * t - 0.03 * t * t * t
            })
            .collect();
        let y = savitzky_golay(&x, 11, 3).unwrap();
        for (a, b) in x.iter().zip(&y) {
            assert!((a - b).abs() < 1e-10);
        }
    }

    #[test]
    fn moving_average_window_and_edges() {
        // 0.03 s at 0.01 s = 3 samples.
        let y = moving_average(&[0.0, 3.0, 0.0, 3.0, 0.0], 0.01, 0.03).unwrap();
        assert_eq!(y, vec![0.0, 1.0, 2.0, 1.0, 0.0]);
        // Even sample count (0.04 s → 4) becomes 5; linear signals pass unchanged.
        let lin: Vec<f64> = (0..9).map(|i| 2.0 * i as f64).collect();
        let y = moving_average(&lin, 0.01, 0.04).unwrap();
        for (a, b) in lin.iter().zip(&y) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!(moving_average(&lin, 0.0, 0.1).is_err());
    }

    #[test]
    fn bad_windows_are_errors() {
        assert!(savgol_coefficients(4, 2, 0.0).is_err());
        assert!(savgol_coefficients(3, 3, 0.0).is_err());
        assert!(savitzky_golay(&[1.0, 2.0], 5, 2).is_err());
    }

    #[test]
    fn torque_smoothing_reduces_noise() {
        // Alternating ±1 noise on a slow sine: the 11-sample average removes most of it.
        let dt = 0.01;
        let clean: Vec<f64> = (0..300)
            .map(|i| (i as f64 * dt * std::f64::consts::TAU).sin())
            .collect();
        let noisy: Vec<f64> = clean
            .iter()
            .enumerate()
            .map(|(i, c)| c + if i % 2 == 0 { 0.3 } else { -0.3 })
            .collect();
        let s = TorqueSmoothing::default().apply(&noisy, dt).unwrap();
        let err: f64 = s[20..280]
            .iter()
            .zip(&clean[20..280])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 0.06, "max error {err}");
    }
}
