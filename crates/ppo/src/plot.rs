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
        let x_max = history.last().map_or(1.0, |m| m.iteration as f64).max(1.0);
        let (mut lo, mut hi) = points.iter().fold(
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
            .build_cartesian_2d(0.0..x_max, (lo - pad)..(hi + pad))
            .map_err(|e| fail(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("iteration")
            .y_desc("mean episodic return")
            .draw()
            .map_err(|e| fail(e.to_string()))?;
        let band: Vec<(f64, f64)> = points
            .iter()
            .map(|&(x, m, s)| (x, m + s))
            .chain(points.iter().rev().map(|&(x, m, s)| (x, m - s)))
            .collect();
        if !band.is_empty() {
            chart
                .draw_series(std::iter::once(Polygon::new(band, BLUE.mix(0.2).filled())))
                .map_err(|e| fail(e.to_string()))?
                .label("± 1 s.d. over episodes")
                .legend(|(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 16, y + 5)], BLUE.mix(0.2).filled())
                });
        }
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|&(x, m, _)| (x, m)),
                BLUE.stroke_width(2),
            ))
            .map_err(|e| fail(e.to_string()))?
            .label("mean episodic return")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLUE.stroke_width(2)));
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
