//! End-to-end checks on synthetic records with known events: event detection against the true
//! heel strikes, cycle collection, symmetry of a symmetric gait, and rendering of every figure and
//! table into a temporary folder (PNG signature, size, dimensions).

use std::path::PathBuf;

use gait_analysis::synthetic::SyntheticGait;
use gait_analysis::*;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-analysis-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn grf_heel_strikes_match_the_synthetic_truth() {
    let gait = SyntheticGait::default();
    let record = gait.record();
    let thresholds = ContactThresholds::default();
    for (side, left) in [(Side::Right, false), (Side::Left, true)] {
        let grf = record.grf.as_ref().unwrap().get(side);
        let stances = detect_heel_strikes(&record.time, grf, &thresholds).unwrap();
        let detected: Vec<f64> = stances
            .iter()
            .filter(|s| s.heel_strike_observed)
            .map(|s| s.heel_strike_s)
            .collect();
        // True strikes with a full minimum stance inside the record (t > 0: a contact under way at
        // t = 0 is not a heel strike).
        let truth: Vec<f64> = gait
            .heel_strikes(left)
            .into_iter()
            .filter(|&t| t > 0.0 && t + thresholds.min_stance_s <= gait.duration_s)
            .collect();
        assert_eq!(
            detected.len(),
            truth.len(),
            "{side:?}: {detected:?} vs {truth:?}"
        );
        for (d, t) in detected.iter().zip(&truth) {
            // The force needs a few ms to reach 20 N after first contact.
            assert!(*d >= *t - 1e-9 && *d - *t < 0.01, "{side:?}: {d} vs {t}");
        }
        // The right foot's toe scuffs (30 ms) were rejected: one stance per stride, and each
        // stance's duration is the stance fraction of the stride (± one step).
        let fraction = if left {
            gait.stance_fraction_l
        } else {
            gait.stance_fraction_r
        };
        for s in stances.iter().filter(|s| s.heel_strike_observed) {
            if let Some(to) = s.toe_off_s {
                let stance = to - s.heel_strike_s;
                assert!((stance - fraction * gait.period_s).abs() < 0.02, "{stance}");
            }
        }
    }
}

#[test]
fn kinematic_events_give_the_true_stride() {
    let gait = SyntheticGait::default();
    let record = gait.kinematics_only();
    let cycles = collect_cycles(
        std::slice::from_ref(&record),
        &EventDetection::Kinematic(KinematicEvents::default()),
        50,
        CYCLE_POINTS,
    )
    .unwrap();
    assert!(cycles.right.len() >= 7, "{}", cycles.right.len());
    for c in cycles.right.iter().chain(&cycles.left) {
        assert!(
            (c.duration_s - gait.period_s).abs() < 0.005,
            "{}",
            c.duration_s
        );
    }
    // Heel-forward maxima come slightly before the true heel strikes for these synthetic
    // kinematics (hip flexion peaks at 92 % of the cycle); the offset is constant, under 8 %.
    let truth = gait.heel_strikes(false);
    let offsets: Vec<f64> = cycles
        .right
        .iter()
        .map(|c| {
            let t = truth
                .iter()
                .copied()
                .min_by(|a, b| {
                    (a - c.heel_strike_s)
                        .abs()
                        .total_cmp(&(b - c.heel_strike_s).abs())
                })
                .unwrap();
            (c.heel_strike_s - t) / gait.period_s
        })
        .collect();
    let mean = offsets.iter().sum::<f64>() / offsets.len() as f64;
    assert!(mean.abs() < 0.08, "mean offset {mean}");
    assert!(
        offsets.iter().all(|o| (o - mean).abs() < 0.01),
        "{offsets:?}"
    );
}

#[test]
fn a_symmetric_gait_is_symmetric_and_an_asymmetric_one_is_not() {
    let symmetric = SyntheticGait {
        left_amplitude: 1.0,
        stance_fraction_l: 0.62,
        stride_variability: 0.0,
        noise: 0.0,
        toe_scuffs: false,
        ..Default::default()
    };
    let set = collect_cycles(
        &[symmetric.record()],
        &EventDetection::default(),
        50,
        CYCLE_POINTS,
    )
    .unwrap();
    let rows = left_vs_right(&summarise(&set).unwrap()).unwrap();
    for r in &rows {
        assert!(r.measures.rmse_deg < 0.3, "{r:?}");
        assert!(r.measures.trend.trend_symmetry < 1e-3, "{r:?}");
        assert!(
            (r.measures.trend.range_amplitude_ratio - 1.0).abs() < 0.02,
            "{r:?}"
        );
        assert_eq!(r.measures.trend.phase_offset_pct, 0.0);
    }
    // 85 % excursions on the left: same trend (TS ≈ 0), range ratio ≈ 0.85, positive SA
    // (|X_left| < |X_right|) for the knee, which does not cross zero.
    let asym = SyntheticGait {
        stride_variability: 0.0,
        noise: 0.0,
        ..Default::default()
    };
    let set = collect_cycles(
        &[asym.record()],
        &EventDetection::default(),
        50,
        CYCLE_POINTS,
    )
    .unwrap();
    let rows = left_vs_right(&summarise(&set).unwrap()).unwrap();
    let knee = rows.iter().find(|r| r.joint == Joint::Knee).unwrap();
    assert!(knee.measures.rmse_deg > 2.0, "{knee:?}");
    assert!((knee.measures.trend.range_amplitude_ratio - 0.85).abs() < 0.02);
    // SA of X_a = 0.85 X_u: (45° − arctan 0.85)/90° = 5.08 %.
    assert!(
        (knee.measures.symmetry_angle.mean_pct - 5.08).abs() < 0.3,
        "{knee:?}"
    );
}

/// PNG signature, then IHDR width and height (big-endian u32 at bytes 16 and 20).
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

#[test]
fn every_figure_and_table_is_written() {
    let dir = temp_dir("report");
    let gait = SyntheticGait::default();
    let records: Vec<EpisodeRecord> = (0..7)
        .map(|k| {
            SyntheticGait {
                seed: 100 + k,
                ..gait
            }
            .record()
        })
        .collect();
    let imitation = SyntheticGait {
        left_amplitude: 1.0,
        noise: 0.0,
        ..gait
    }
    .kinematics_only();
    let imitation = imitation_summary(
        std::slice::from_ref(&imitation),
        &EventDetection::Kinematic(KinematicEvents::default()),
        50,
    )
    .unwrap();
    let report = write_run_report(
        "synthetic",
        &records,
        Some(&imitation),
        gait.body_mass_kg,
        &ReportConfig::default(),
        &dir.join("run"),
    )
    .unwrap();
    assert_eq!(report.summary.right.n_cycles(), 50);
    assert_eq!(report.summary.left.n_cycles(), 50);
    let comparison = write_comparison(
        &[("a", &report), ("b", &report)],
        report.imitation.as_ref(),
        &dir,
    )
    .unwrap();
    let files: Vec<PathBuf> = report.files.iter().chain(&comparison).cloned().collect();
    let pngs: Vec<&PathBuf> = files
        .iter()
        .filter(|f| f.extension().unwrap() == "png")
        .collect();
    let names: Vec<String> = pngs
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for expected in [
        "gait_cycles.png",
        "prosthesis_torques.png",
        "torque_angle_loops.png",
        "muscle_forces_by_phase.png",
        "stick_figure.png",
        "overlay.png",
    ] {
        assert!(
            names.iter().any(|n| n == expected),
            "{expected} missing from {names:?}"
        );
    }
    for p in pngs {
        let bytes = std::fs::read(p).unwrap();
        let (w, h) = png_size(&bytes);
        assert!(w >= 700 && h >= 600, "{}: {w}×{h}", p.display());
        // A blank or text-free canvas compresses to a few kB; real plots are far larger.
        assert!(
            bytes.len() > 40_000,
            "{}: only {} bytes",
            p.display(),
            bytes.len()
        );
    }
    for t in files.iter().filter(|f| f.extension().unwrap() != "png") {
        let text = std::fs::read_to_string(t).unwrap();
        let lines = text.lines().count();
        assert!(lines >= 4, "{}: {lines} lines", t.display());
    }
    let csv = std::fs::read_to_string(dir.join("run/symmetry_model_imitation.csv")).unwrap();
    assert!(csv.starts_with("run,leg,joint,coordinate,"));
    assert_eq!(csv.lines().count(), 7); // header + 2 legs × 3 joints
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_inputs_are_one_line_errors() {
    let record = SyntheticGait::default().kinematics_only();
    let e = collect_cycles(&[record], &EventDetection::default(), 50, CYCLE_POINTS).unwrap_err();
    assert_eq!(
        e.to_string(),
        "record 0: grf: GRF event detection needs vertical ground reaction forces, found none"
    );
    let mut bad = SyntheticGait::default().record();
    bad.right.hip_flexion.truncate(10);
    let e = collect_cycles(&[bad], &EventDetection::default(), 50, CYCLE_POINTS).unwrap_err();
    assert_eq!(
        e.to_string(),
        "record 0: hip_flexion_r: expected 1001 samples (same as `time`), found 10"
    );
}

/// Table 4.7 compares the model's cycles found by the imitation's own (kinematic) event detection:
/// a record whose forces lag its kinematics by 60 ms (≈ 5 % of the stride, as a GRF heel strike can
/// lag the kinematic one) matches its own kinematics exactly in Table 4.7 by default, while cycles
/// cut at its GRF heel strikes would read the lag as a phase error of several degrees.
#[test]
fn table_4_7_cuts_the_model_like_the_imitation() {
    let dir = temp_dir("table47");
    let gait = SyntheticGait {
        noise: 0.0,
        toe_scuffs: false,
        ..SyntheticGait::default()
    };
    let mut record = gait.record();
    let lag = 6; // samples of 10 ms
    let grf = record.grf.as_mut().unwrap();
    for series in [&mut grf.right, &mut grf.left] {
        series.rotate_right(lag);
    }
    let imitation = imitation_summary(
        &[gait.kinematics_only()],
        &EventDetection::Kinematic(KinematicEvents::default()),
        50,
    )
    .unwrap();
    let report = |record: &EpisodeRecord, config: &ReportConfig, name: &str| {
        write_run_report(
            "lagging forces",
            std::slice::from_ref(record),
            Some(&imitation),
            gait.body_mass_kg,
            config,
            &dir.join(name),
        )
        .unwrap()
    };
    let default = report(&record, &ReportConfig::default(), "default");
    assert_eq!(default.model_imitation.len(), 6);
    assert_eq!(
        default.model_imitation_cycles,
        [imitation.right.n_cycles(), imitation.left.n_cycles()]
    );
    for row in &default.model_imitation {
        assert!(row.measures.rmse_deg < 1e-9, "{row:?}");
    }
    let by_grf = ReportConfig {
        model_imitation_detection: ReportConfig::default().detection,
        ..ReportConfig::default()
    };
    let lagged = report(&record, &by_grf, "grf");
    let worst = lagged
        .model_imitation
        .iter()
        .map(|r| r.measures.rmse_deg)
        .fold(0.0, f64::max);
    assert!(worst > 3.0, "worst RMSE {worst}°");
    // Without landmark points there are GRF cycles but no kinematic ones: Table 4.7 alone is
    // missing, with its reason; Table 4.6 and the figures are written.
    record.points = None;
    let without = report(&record, &ReportConfig::default(), "no-points");
    assert!(without.model_imitation.is_empty());
    let reason = without.model_imitation_error.as_deref().unwrap();
    assert!(
        reason.contains("Table 4.7") && reason.contains("points"),
        "{reason}"
    );
    assert_eq!(without.left_right.len(), 3);
    assert!(!dir.join("no-points/symmetry_model_imitation.csv").exists());
    assert!(dir.join("no-points/gait_cycles.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
