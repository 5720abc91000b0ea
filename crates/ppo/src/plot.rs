//! The learning curve (like the thesis's Fig. 4.1): mean episodic return per iteration as a line,
//! with a band of ± one standard deviation of the returns of that iteration's episodes.

use std::path::Path;

use plotters::prelude::*;

use crate::{PpoError, metrics::IterationMetrics};

/// Draws the learning curve of `history` into a PNG at `path` (drawn into an
/// [`atomic_io::PendingFile`], committed once complete). Iterations without finished episodes are
/// skipped.
pub fn learning_curve(
    path: &Path,
    history: &[IterationMetrics],
    title: &str,
) -> Result<(), PpoError> {
    let points: Vec<(f64, f64, f64)> = history
        .iter()
        .filter_map(|m| {
            Some((
                m.iteration as f64,
                m.episodic_return?,
                m.episodic_return_std.unwrap_or(0.0),
            ))
        })
        .collect();
    let x_max = history.last().map_or(1.0, |m| m.iteration as f64);
    let series = Series {
        line_label: "mean episodic return".to_string(),
        band_label: Some("± 1 s.d. over episodes"),
        points,
    };
    draw(path, title, x_max, &[series])
}

/// One line of [`learning_curves_over_seeds`]: a configuration's runs (one per seed), each as
/// `(iteration, mean episodic return of that iteration)` pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedCurves {
    /// Legend label of the line.
    pub label: String,
    /// One curve per seed.
    pub runs: Vec<Vec<(u64, f64)>>,
}

/// The band of [`SeedCurves::runs`]: at each iteration where at least one run has a return,
/// `(iteration, mean, sample sd (0 for one run), runs)` over the runs, in iteration order.
pub fn seed_band(runs: &[Vec<(u64, f64)>]) -> Vec<(u64, f64, f64, usize)> {
    let mut at: std::collections::BTreeMap<u64, Vec<f64>> = std::collections::BTreeMap::new();
    for run in runs {
        for &(iteration, value) in run {
            at.entry(iteration).or_default().push(value);
        }
    }
    at.into_iter()
        .map(|(iteration, v)| {
            let n = v.len();
            let mean = v.iter().sum::<f64>() / n as f64;
            let sd = match n {
                1 => 0.0,
                _ => (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt(),
            };
            (iteration, mean, sd, n)
        })
        .collect()
}

/// Learning curves over seeds (the thesis's Fig. 4.1 with uncertainty): per configuration, the
/// mean over its seeds of each iteration's mean episodic return as a line, with a band of ± one
/// sample standard deviation over the seeds ([`seed_band`]). Written atomically to `path`.
pub fn learning_curves_over_seeds(
    path: &Path,
    curves: &[SeedCurves],
    title: &str,
) -> Result<(), PpoError> {
    let mut x_max: f64 = 1.0;
    let series: Vec<Series> = curves
        .iter()
        .map(|c| {
            let band = seed_band(&c.runs);
            x_max = band.iter().fold(x_max, |m, b| m.max(b.0 as f64));
            Series {
                // Seeds that have trained no iteration yet draw nothing: not counted.
                line_label: match c.runs.iter().filter(|r| !r.is_empty()).count() {
                    1 => format!("{} (1 seed)", c.label),
                    n => format!("{} ({n} seeds)", c.label),
                },
                band_label: None,
                points: band.iter().map(|&(i, m, s, _)| (i as f64, m, s)).collect(),
            }
        })
        .collect();
    draw(path, title, x_max, &series)
}

/// One line with its ± band for [`draw`].
struct Series {
    line_label: String,
    /// Legend entry of the band (`None`: the band is not in the legend).
    band_label: Option<&'static str>,
    /// `(iteration, mean, sd)`.
    points: Vec<(f64, f64, f64)>,
}

/// Draws `series` (lines with ± bands, in palette order) over iterations 0..`x_max` into a PNG at
/// `path`, atomically.
fn draw(path: &Path, title: &str, x_max: f64, series: &[Series]) -> Result<(), PpoError> {
    let fail = |e: String| {
        PpoError::Run(format!(
            "{}: cannot draw the learning curve: {e}",
            path.display()
        ))
    };
    let pending = atomic_io::PendingFile::create(path).map_err(|e| fail(e.reason()))?;
    {
        let root = BitMapBackend::new(pending.temp_path(), (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let (mut lo, mut hi) = series.iter().flat_map(|s| &s.points).fold(
            (f64::INFINITY, f64::NEG_INFINITY),
            |(lo, hi), &(_, m, s)| (lo.min(m - s), hi.max(m + s)),
        );
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.05).max(1e-6);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x_max.max(1.0), (lo - pad)..(hi + pad))
            .map_err(|e| fail(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("iteration")
            .y_desc("mean episodic return")
            .draw()
            .map_err(|e| fail(e.to_string()))?;
        for (k, s) in series.iter().enumerate() {
            let colour = if series.len() == 1 {
                BLUE.to_rgba()
            } else {
                Palette99::pick(k).to_rgba()
            };
            let band: Vec<(f64, f64)> = s
                .points
                .iter()
                .map(|&(x, m, sd)| (x, m + sd))
                .chain(s.points.iter().rev().map(|&(x, m, sd)| (x, m - sd)))
                .collect();
            if !band.is_empty() {
                let fill = colour.mix(0.2).filled();
                let drawn = chart
                    .draw_series(std::iter::once(Polygon::new(band, fill)))
                    .map_err(|e| fail(e.to_string()))?;
                if let Some(label) = s.band_label {
                    drawn
                        .label(label)
                        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 16, y + 5)], fill));
                }
            }
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().map(|&(x, m, _)| (x, m)),
                    colour.stroke_width(2),
                ))
                .map_err(|e| fail(e.to_string()))?
                .label(s.line_label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| fail(e.to_string()))?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    pending.commit().map_err(|e| fail(e.reason()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_band_is_mean_and_sample_sd_over_the_runs_at_each_iteration() {
        // Iteration 1: returns 1, 3, 5 → mean 3, sd 2; iteration 2 only in one run → sd 0.
        let runs = vec![vec![(1, 1.0), (2, 7.0)], vec![(1, 3.0)], vec![(1, 5.0)]];
        assert_eq!(seed_band(&runs), vec![(1, 3.0, 2.0, 3), (2, 7.0, 0.0, 1)]);
        assert!(seed_band(&[]).is_empty());
    }

    #[test]
    fn learning_curves_over_seeds_write_a_png() {
        let dir = std::env::temp_dir().join(format!("ppo-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("curves.png");
        let curve =
            |offset: f64| -> Vec<(u64, f64)> { (1..=20).map(|i| (i, offset + i as f64)).collect() };
        let curves = [
            SeedCurves {
                label: "complete".into(),
                runs: vec![curve(0.0), curve(2.0), curve(4.0)],
            },
            SeedCurves {
                label: "reduced".into(),
                runs: vec![curve(-5.0)],
            },
            // No finished episode yet: drawn as nothing, not an error.
            SeedCurves {
                label: "augmented".into(),
                runs: vec![Vec::new()],
            },
        ];
        learning_curves_over_seeds(&path, &curves, "test").unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1, "no temporary file left");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
