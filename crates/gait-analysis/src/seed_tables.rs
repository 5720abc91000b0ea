//! Tables 4.6 and 4.7 over seeds (the study's reproduction with uncertainty): for each
//! configuration, each row's symmetry measures (RMSE, symmetry angle, trend symmetry, range ratio,
//! phase offset) as the mean ± sample standard deviation over the configuration's seeds whose
//! evaluation had complete gait cycles on both feet. Rows are matched across seeds by joint (and leg).

use std::fmt::Write as _;

use crate::Result;
use crate::record::{Joint, Side};
use crate::stats::{circular_mean_sd, group_in_order, mean_sd};
use crate::tables::{
    CSV_MEASURE_HEADER, LeftRightRow, MD_MEASURE_HEADER as MD_HEADER, MD_MEASURE_RULE as MD_RULE,
    ModelImitationRow, SymmetryMeasures, csv_err, finish_csv, md_escape,
};

/// One configuration of an over-seeds table: its label and the rows of each of its seeds' runs.
#[derive(Debug, Clone)]
pub struct SeedRuns<'a, R> {
    /// The configuration (a grid point without its seed).
    pub label: &'a str,
    /// Per seed with complete cycles, that run's rows (Table 4.6 or 4.7); empty where no seed has
    /// any (the configuration is listed with 0 seeds).
    pub runs: Vec<&'a [R]>,
}

/// Decimals of the markdown measure columns (those of Tables 4.6/4.7; the first six CSV measure
/// names, without the shifted TS, are the measures averaged).
const MD_DIGITS: [usize; 6] = [2, 2, 2, 3, 2, 0];

fn values(m: &SymmetryMeasures) -> [f64; 6] {
    [
        m.rmse_deg,
        m.symmetry_angle.mean_pct,
        m.symmetry_angle.mean_abs_pct,
        m.trend.trend_symmetry,
        m.trend.range_amplitude_ratio,
        m.trend.phase_offset_pct,
    ]
}

/// Index of the phase offset in [`values`]: it wraps at ±50 %, so it is averaged on the circle.
const PHASE_OFFSET: usize = 5;

/// One measure over the seeds: mean, sd and the number of seeds with a finite value.
type SeedStat = (f64, f64, usize);

/// One aggregated row: its key, the number of seeds that have it, and the statistics per measure.
type Aggregated<K> = (K, usize, [SeedStat; 6]);

/// The rows of `runs` matched by `key` (in the first run's order; a key a seed lacks is averaged
/// over the seeds that have it), aggregated over the seeds.
fn aggregate<R, K: PartialEq>(
    runs: &[&[R]],
    key: impl Fn(&R) -> K,
    measures: impl Fn(&R) -> &SymmetryMeasures,
) -> Vec<Aggregated<K>> {
    // A key appears at most once in a run (one row per joint), so grouping all rows by key keeps
    // one row per seed.
    let rows = runs
        .iter()
        .flat_map(|run| run.iter().map(|r| (key(r), values(measures(r)))));
    group_in_order(rows)
        .into_iter()
        .map(|(k, rows)| {
            let stats = std::array::from_fn(|i| {
                // A ratio over a flat reference is infinite: not a value to average.
                let finite: Vec<f64> = rows
                    .iter()
                    .map(|v| v[i])
                    .filter(|x| x.is_finite())
                    .collect();
                let (mean, sd) = match finite.len() {
                    0 => (f64::NAN, f64::NAN),
                    1 => (finite[0], f64::NAN),
                    _ if i == PHASE_OFFSET => circular_mean_sd(&finite, 100.0),
                    _ => mean_sd(&finite),
                };
                (mean, sd, finite.len())
            });
            (k, rows.len(), stats)
        })
        .collect()
}

/// Mean ± sd per measure; the mean alone from one finite value, `-` from none; "(k)" after a
/// cell that only k of the row's `seeds` have a finite value for.
fn md_stats(stats: &[SeedStat; 6], seeds: usize) -> String {
    stats
        .iter()
        .zip(MD_DIGITS)
        .map(|(&(m, s, k), d)| {
            let of = if k < seeds && k > 0 {
                format!(" ({k})")
            } else {
                String::new()
            };
            match (m.is_nan(), s.is_nan()) {
                (true, _) => "- |".to_string(),
                (false, true) => format!("{m:.d$}{of} |"),
                (false, false) => format!("{m:.d$} ± {s:.d$}{of} |"),
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Mean, sd and finite-seed count per measure, empty where undefined.
fn csv_stats(stats: &[SeedStat; 6]) -> Vec<String> {
    let cell = |x: f64| match x.is_nan() {
        true => String::new(),
        false => x.to_string(),
    };
    stats
        .iter()
        .flat_map(|&(m, s, k)| [cell(m), cell(s), k.to_string()])
        .collect()
}

/// The measure cells of a configuration none of whose seeds has complete gait cycles.
const MD_NONE: &str = "- | - | - | - | - | - |";

/// The CSV record of a configuration none of whose seeds has complete gait cycles: its label,
/// `keys` empty key cells (joint, or leg and joint), 0 seeds, empty measures.
fn csv_none(label: &str, keys: usize) -> Vec<String> {
    let mut rec = vec![label.to_string()];
    rec.extend(std::iter::repeat_n(String::new(), keys));
    rec.push("0".to_string());
    rec.extend(csv_stats(&[(f64::NAN, f64::NAN, 0); 6]));
    rec
}

fn csv_measure_header() -> Vec<String> {
    CSV_MEASURE_HEADER[..6]
        .iter()
        .flat_map(|m| [format!("{m}_mean"), format!("{m}_sd"), format!("{m}_seeds")])
        .collect()
}

/// Table 4.6 over seeds, markdown: per configuration, hip/knee/ankle left against right.
pub fn left_right_seeds_markdown(configs: &[SeedRuns<'_, LeftRightRow>]) -> String {
    let mut s = String::from(
        "Table 4.6 over seeds — symmetry of the left leg against the right (X_u = right) per joint: \
         each measure as mean ± sample sd over the configuration's seeds with complete gait cycles \
         (`seeds`; the value alone where one seed has a finite one, `-` where none has, \
         \"(k)\" where only k of them have one); RMSE (Eq. 3.9), symmetry angle (Eq. 3.10, mean and \
         mean absolute), trend symmetry TS, range-amplitude ratio (left/right), phase offset (a \
         circular mean and sd: it wraps at ±50 %).\n\n",
    );
    let _ = writeln!(s, "| Configuration | Joint | seeds | {MD_HEADER}");
    let _ = writeln!(s, "|---|---|---:|{MD_RULE}");
    for c in configs {
        let rows = aggregate(&c.runs, |r| r.joint, |r| &r.measures);
        if rows.is_empty() {
            let _ = writeln!(s, "| {} | - | 0 | {}", md_escape(c.label), MD_NONE);
        }
        for (joint, n, stats) in rows {
            let _ = writeln!(
                s,
                "| {} | {} | {n} | {}",
                md_escape(c.label),
                joint.label(),
                md_stats(&stats, n)
            );
        }
    }
    s
}

/// Table 4.6 over seeds, CSV (mean and sd columns per measure; full precision).
pub fn left_right_seeds_csv(configs: &[SeedRuns<'_, LeftRightRow>]) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = ["configuration", "joint", "seeds"]
        .map(String::from)
        .to_vec();
    header.extend(csv_measure_header());
    w.write_record(&header).map_err(csv_err)?;
    for c in configs {
        let rows = aggregate(&c.runs, |r| r.joint, |r| &r.measures);
        if rows.is_empty() {
            w.write_record(csv_none(c.label, 1)).map_err(csv_err)?;
        }
        for (joint, n, stats) in rows {
            let mut rec = vec![
                c.label.to_string(),
                joint.label().to_string(),
                n.to_string(),
            ];
            rec.extend(csv_stats(&stats));
            w.write_record(&rec).map_err(csv_err)?;
        }
    }
    finish_csv(w)
}

/// Table 4.7 over seeds, markdown: per configuration, each leg's joints against the imitation data.
pub fn model_imitation_seeds_markdown(configs: &[SeedRuns<'_, ModelImitationRow>]) -> String {
    let mut s = String::from(
        "Table 4.7 over seeds — symmetry of the model against the imitation data per leg and joint \
         (X_u = imitation): each measure as mean ± sample sd over the configuration's seeds with \
         complete gait cycles (`seeds`; the value alone where one seed has a finite one, `-` where none \
         has, \"(k)\" where only k of them have one); range ratio = model/imitation; phase offset as a \
         circular mean and sd (it wraps at ±50 %).\n\n",
    );
    let _ = writeln!(s, "| Configuration | Leg | Joint | seeds | {MD_HEADER}");
    let _ = writeln!(s, "|---|---|---|---:|{MD_RULE}");
    for c in configs {
        let rows = aggregate(&c.runs, side_joint, |r| &r.measures);
        if rows.is_empty() {
            let _ = writeln!(s, "| {} | - | - | 0 | {}", md_escape(c.label), MD_NONE);
        }
        for ((side, joint), n, stats) in rows {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {n} | {}",
                md_escape(c.label),
                side.label(),
                joint.label(),
                md_stats(&stats, n)
            );
        }
    }
    s
}

/// Table 4.7 over seeds, CSV (mean and sd columns per measure; full precision).
pub fn model_imitation_seeds_csv(configs: &[SeedRuns<'_, ModelImitationRow>]) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = ["configuration", "leg", "joint", "seeds"]
        .map(String::from)
        .to_vec();
    header.extend(csv_measure_header());
    w.write_record(&header).map_err(csv_err)?;
    for c in configs {
        let rows = aggregate(&c.runs, side_joint, |r| &r.measures);
        if rows.is_empty() {
            w.write_record(csv_none(c.label, 2)).map_err(csv_err)?;
        }
        for ((side, joint), n, stats) in rows {
            let mut rec = vec![
                c.label.to_string(),
                side.label().to_string(),
                joint.label().to_string(),
                n.to_string(),
            ];
            rec.extend(csv_stats(&stats));
            w.write_record(&rec).map_err(csv_err)?;
        }
    }
    finish_csv(w)
}

fn side_joint(r: &ModelImitationRow) -> (Side, Joint) {
    (r.side, r.joint)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::symmetry::{SymmetryAngleSummary, TrendSymmetry};

    fn measures(rmse: f64, ts: f64) -> SymmetryMeasures {
        SymmetryMeasures {
            rmse_deg: rmse,
            symmetry_angle: SymmetryAngleSummary {
                mean_pct: 1.0,
                mean_abs_pct: 2.0,
            },
            trend: TrendSymmetry {
                trend_symmetry: ts,
                range_amplitude_ratio: 0.5,
                phase_offset_pct: 3.0,
                trend_symmetry_shifted: ts,
            },
        }
    }

    fn row(joint: Joint, rmse: f64, ts: f64) -> LeftRightRow {
        LeftRightRow {
            joint,
            measures: measures(rmse, ts),
            n_cycles: [10, 10],
        }
    }

    /// A configuration none of whose seeds has complete cycles is listed with 0 seeds, not left out.
    #[test]
    fn a_configuration_without_cycles_is_listed() {
        let config = SeedRuns::<LeftRightRow> {
            label: "hops",
            runs: Vec::new(),
        };
        let md = left_right_seeds_markdown(std::slice::from_ref(&config));
        assert!(
            md.contains("| hops | - | 0 | - | - | - | - | - | - |"),
            "{md}"
        );
        let csv = left_right_seeds_csv(&[config]).unwrap();
        let line = csv.lines().nth(1).unwrap();
        assert_eq!(line.split(',').count(), 3 + 18, "{line}");
        assert!(line.starts_with("hops,,0,,,0,"), "{line}");
        let config = SeedRuns::<ModelImitationRow> {
            label: "hops",
            runs: Vec::new(),
        };
        let md = model_imitation_seeds_markdown(std::slice::from_ref(&config));
        assert!(md.contains("| hops | - | - | 0 | - |"), "{md}");
        let csv = model_imitation_seeds_csv(&[config]).unwrap();
        assert!(csv.lines().nth(1).unwrap().starts_with("hops,,,0,,,0,"));
    }

    #[test]
    fn rows_are_matched_by_joint_and_averaged_over_the_seeds() {
        // Seed order of the rows differs; a seed without the ankle row counts only where present.
        let a = [
            row(Joint::Hip, 2.0, 0.1),
            row(Joint::Knee, 4.0, 0.2),
            row(Joint::Ankle, 6.0, 0.3),
        ];
        let b = [row(Joint::Knee, 8.0, 0.4), row(Joint::Hip, 4.0, 0.3)];
        let c = [row(Joint::Hip, 6.0, 0.5)];
        let config = SeedRuns {
            label: "thesis-complete-k5-h228",
            runs: vec![&a[..], &b[..], &c[..]],
        };
        let agg = aggregate(&config.runs, |r| r.joint, |r| &r.measures);
        assert_eq!(agg.len(), 3);
        let (joint, n, stats) = agg[0];
        assert_eq!((joint, n), (Joint::Hip, 3));
        assert_eq!(stats[0], (4.0, 2.0, 3)); // RMSE 2, 4, 6
        assert!((stats[3].0 - 0.3).abs() < 1e-12 && (stats[3].1 - 0.2).abs() < 1e-12);
        assert_eq!(stats[4], (0.5, 0.0, 3));
        assert_eq!(
            (agg[1].0, agg[1].1, agg[1].2[0]),
            (Joint::Knee, 2, (6.0, 8f64.sqrt(), 2))
        );
        let (joint, n, ankle) = agg[2];
        assert_eq!((joint, n, ankle[0].0), (Joint::Ankle, 1, 6.0));
        assert!(ankle[0].1.is_nan(), "one seed: no sd");
        let one = md_stats(&ankle, 1);
        assert!(one.starts_with("6.00 | ") && !one.contains('±'), "{one}");
        // An infinite ratio (flat reference) is left out; none finite reads "-".
        let mut flat = a;
        flat[0].measures.trend.range_amplitude_ratio = f64::INFINITY;
        let agg = aggregate(&[&flat[..], &c[..]], |r| r.joint, |r| &r.measures);
        assert_eq!((agg[0].2[4].0, agg[0].2[4].1.is_nan()), (0.5, true));
        // Averaged over 1 of the row's 2 seeds: marked.
        assert!(
            md_stats(&agg[0].2, agg[0].1).contains("| 0.50 (1) |"),
            "{:?}",
            agg[0]
        );
        let agg = aggregate(&[&flat[..1]], |r| r.joint, |r| &r.measures);
        assert!(md_stats(&agg[0].2, 1).contains("| - |"));
        assert!(csv_stats(&agg[0].2)[12..14].iter().all(String::is_empty));
        // Phase offsets wrap at ±50 %: +48 and −45 average to ≈ −48.5, not +1.5.
        let (mut p, mut q) = (a, b);
        p[0].measures.trend.phase_offset_pct = 48.0;
        q[1].measures.trend.phase_offset_pct = -45.0;
        let agg = aggregate(&[&p[..], &q[..]], |r| r.joint, |r| &r.measures);
        assert!(
            (agg[0].2[PHASE_OFFSET].0 + 48.5).abs() < 1e-9,
            "{:?}",
            agg[0]
        );

        let md = left_right_seeds_markdown(std::slice::from_ref(&config));
        assert!(
            md.contains("| thesis-complete-k5-h228 | hip | 3 | 4.00 ± 2.00 | 1.00 ± 0.00 | 2.00 ± 0.00 | 0.300 ± 0.200 | 0.50 ± 0.00 | 3 ± 0 |"),
            "{md}"
        );
        let csv = left_right_seeds_csv(&[config]).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 4, "{csv}");
        assert!(
            lines[0]
                .starts_with("configuration,joint,seeds,rmse_deg_mean,rmse_deg_sd,rmse_deg_seeds,")
        );
        assert!(
            lines[1].starts_with("thesis-complete-k5-h228,hip,3,4,2,3,"),
            "{csv}"
        );
    }
}
