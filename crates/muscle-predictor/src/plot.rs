//! The training/validation MAE curve per epoch (like thesis Fig. 4.3), drawn with plotters.

use std::path::Path;

use plotters::prelude::*;

use crate::error::PredictorError;

/// Draws the training and validation MAE per epoch into a PNG at `path` (drawn into an
/// [`atomic_io::PendingFile`], committed once complete); the best epoch is marked.
pub fn loss_curve(
    path: &Path,
    train: &[f64],
    validation: &[f64],
    best_epoch: usize,
    title: &str,
) -> Result<(), PredictorError> {
    let fail = |e: String| PredictorError::file(path, format!("cannot draw the loss curve: {e}"));
    let pending = atomic_io::PendingFile::create(path)?;
    {
        let root = BitMapBackend::new(pending.temp_path(), (900, 560)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let epochs = train.len().max(validation.len()).max(2) as f64;
        let finite = train.iter().chain(validation).filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let pad = ((hi - lo) * 0.05).max(1e-6);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(1.0..epochs, (lo - pad).max(0.0)..(hi + pad))
            .map_err(|e| fail(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("epoch")
            .y_desc("MAE (normalised units)")
            .draw()
            .map_err(|e| fail(e.to_string()))?;
        for (values, colour, label) in [(train, BLUE, "training"), (validation, RED, "validation")]
        {
            chart
                .draw_series(LineSeries::new(
                    values.iter().enumerate().map(|(i, &v)| (i as f64 + 1.0, v)),
                    colour.stroke_width(2),
                ))
                .map_err(|e| fail(e.to_string()))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        if let Some(&v) = validation.get(best_epoch) {
            chart
                .draw_series(std::iter::once(Circle::new(
                    (best_epoch as f64 + 1.0, v),
                    5,
                    BLACK.filled(),
                )))
                .map_err(|e| fail(e.to_string()))?
                .label(format!("best epoch {}", best_epoch + 1))
                .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| fail(e.to_string()))?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    Ok(pending.commit()?)
}
