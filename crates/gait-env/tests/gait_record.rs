//! The state → gait-record mapping (`gait_env::record::gait`) on the thesis model: the imitation
//! data's record walks, and a simulated episode's record holds forces, torques and contacts.

mod common;

use gait_analysis::{
    EventDetection, Joint, KinematicEvents, QualitySettings, ReportConfig, Side, gait_quality,
    write_run_report,
};
use gait_env::GaitEnv;
use gait_env::record::{RecordBuilder, RecordPlan, imitation_cycles, imitation_record};
use gait_env::rollout::run_episodes;

/// The imitation data's landmarks give complete kinematic cycles on both feet, with stride
/// durations of a walking gait (about 1 s, thesis data at ≈ 1.3 m/s).
#[test]
fn imitation_data_has_walking_cycles() {
    let spec = common::spec_with(|_| {});
    let plan = RecordPlan::new(spec.plan()).unwrap();
    let summary = imitation_cycles(&spec, &plan, 50).unwrap();
    for leg in [&summary.right, &summary.left] {
        assert!(leg.n_cycles() >= 5, "{} cycles", leg.n_cycles());
        assert!(
            (0.8..1.4).contains(&leg.mean_duration_s),
            "{}",
            leg.mean_duration_s
        );
    }
}

/// The report path with cycles, wired as eval wires it: the imitation data's own record taken as
/// the "model" (kinematic events) gives Table 4.7 RMSEs of exactly 0 against the imitation
/// summary, a Table 4.6 with small but non-zero left–right differences, and the cycle figure and
/// stick figure.
#[test]
fn report_of_the_imitation_data_against_itself() {
    let spec = common::spec_with(|_| {});
    let plan = RecordPlan::new(spec.plan()).unwrap();
    let imitation = imitation_cycles(&spec, &plan, 50).unwrap();
    let record = imitation_record(&spec, &plan);
    // Landmarks: the heel of a standing foot is near the ground, the head about 1.6 m up.
    let p = record.points.as_ref().unwrap();
    let lowest = p
        .right
        .heel
        .iter()
        .map(|h| h[1])
        .fold(f64::INFINITY, f64::min);
    assert!((-0.05..0.1).contains(&lowest), "{lowest}");
    assert!((1.4..1.9).contains(&p.head[0][1]), "{:?}", p.head[0]);
    let out = std::env::temp_dir().join(format!("tfa-eval-report-{}", std::process::id()));
    let config = ReportConfig {
        detection: EventDetection::Kinematic(KinematicEvents::default()),
        ..ReportConfig::default()
    };
    let report = write_run_report(
        "imitation",
        &[record],
        Some(&imitation),
        spec.model().total_mass(),
        &config,
        &out,
    )
    .unwrap();
    assert_eq!(report.model_imitation.len(), 6);
    for row in &report.model_imitation {
        assert_eq!(row.measures.rmse_deg, 0.0);
    }
    // The imitation data is a near-symmetric gait: left and right mean cycles within a few
    // degrees of each other at every joint, though not identical.
    for row in &report.left_right {
        let r = row.measures.rmse_deg;
        assert!(r > 0.0 && r < 5.0, "{:?}: {r}", row.joint);
    }
    for f in [
        "gait_cycles.png",
        "stick_figure.png",
        "symmetry_model_imitation.md",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// The imitation data's gait quality (kinematic events): a walking gait — alternating steps,
/// one to two per foot per metre-and-a-half, and a forward speed equal to pelvis_tx's mean slope.
#[test]
fn imitation_data_walks() {
    let spec = common::spec_with(|_| {});
    let plan = RecordPlan::new(spec.plan()).unwrap();
    let record = imitation_record(&spec, &plan);
    let settings = QualitySettings::new(
        plan.transition_velocity,
        EventDetection::Kinematic(KinematicEvents::default()),
    );
    let q = gait_quality(std::slice::from_ref(&record), &settings).unwrap();
    assert_eq!(q.alternation, Some(1.0));
    assert!(q.right.steps.abs_diff(q.left.steps) <= 1 && q.right.steps >= 5);
    let x = record.pelvis_tx.as_ref().unwrap();
    let n = record.len();
    let speed = (x[n - 1] - x[0]) / (record.time[n - 1] - record.time[0]);
    assert!((q.pelvis_speed_m_s.unwrap() - speed).abs() < 1e-12 && speed > 0.8);
    for side in Side::BOTH {
        let stride = q.side(side).stride_length_m.unwrap();
        assert!((0.9..1.8).contains(&stride), "{side:?}: {stride}");
        for joint in Joint::ALL {
            assert_eq!(q.range_ratio(&q, side, joint), Some(1.0));
        }
    }
}

/// What the recorder takes from the simulator: the right foot is loaded at the reset state
/// (imitation frame 0), the feet carry a body-weight-sized vertical load soon after, the right-leg
/// muscles and both prosthesis torques are recorded, and the record of a whole (falling) episode
/// validates.
#[test]
fn simulated_records_hold_forces_and_torques() {
    let spec = common::spec_with(|_| {});
    let plan = RecordPlan::new(spec.plan()).unwrap();
    let mut env = GaitEnv::new(spec.clone(), 0);
    let mut builder = RecordBuilder::new(&plan, spec.config().sim.control_dt);
    let stats = run_episodes(&mut env, &mut gait_env::ZeroPolicy, 1, |env, _, _| {
        builder.push(env.sim().plan(), env.sim().data());
        Ok(())
    })
    .unwrap();
    let record = builder.finish();
    record.validate().unwrap();
    assert_eq!(record.len(), stats.episodes[0].length + 1);
    let weight = spec.model().total_mass() * 9.80665;
    let grf = record.grf.as_ref().unwrap();
    let load: Vec<f64> = grf
        .right
        .iter()
        .zip(&grf.left)
        .map(|(r, l)| r + l)
        .collect();
    // The unactuated body sinks onto its feet: the load peaks near body weight within 0.4 s.
    let peak = load[..load.len().min(40)]
        .iter()
        .fold(0.0f64, |a, &b| a.max(b));
    assert!(peak > 0.5 * weight && peak < 3.0 * weight, "{peak} N");
    assert!(grf.right[0] > 20.0, "{}", grf.right[0]);
    // Per-sphere contacts: three spheres per foot whose normal forces add up to the foot's
    // vertical GRF (flat ground: the normal is vertical), slip speeds ≥ 0; pelvis_tx recorded.
    let contacts = record.contacts.as_ref().unwrap();
    for (side, foot) in [(Side::Right, &grf.right), (Side::Left, &grf.left)] {
        let spheres: Vec<_> = contacts.iter().filter(|c| c.side == side).collect();
        assert_eq!(spheres.len(), 3, "{side:?}");
        for (i, &f) in foot.iter().enumerate() {
            let sum: f64 = spheres.iter().map(|c| c.normal_force[i]).sum();
            assert!(
                (sum - f).abs() <= 1e-9 * (1.0 + f.abs()),
                "{side:?} {i}: {sum} vs {f}"
            );
        }
        assert!(
            spheres
                .iter()
                .all(|c| c.slip_speed.iter().all(|&v| v >= 0.0))
        );
    }
    assert_eq!(record.pelvis_tx.as_ref().map(Vec::len), Some(record.len()));
    assert_eq!(plan.transition_velocity, 0.1); // the thesis model's v_trans
    // As `tfa eval` pools them: the model's events from the GRF, the reference's from kinematics.
    let settings = QualitySettings::new(plan.transition_velocity, EventDetection::default());
    let model = gait_quality(std::slice::from_ref(&record), &settings).unwrap();
    let reference_settings = QualitySettings {
        detection: EventDetection::Kinematic(KinematicEvents::default()),
        ..settings
    };
    let reference = gait_quality(&[imitation_record(&spec, &plan)], &reference_settings).unwrap();
    assert!(model.contacts_recorded && model.right.slip.is_some());
    let reference = &reference;
    assert!(reference.contacts_recorded);
    let rows = gait_analysis::quality_rows(&model, Some(reference));
    // 175-FIX played on the model: its right foot slides in its own stance (issue 13).
    let slip = |side| {
        rows.iter()
            .find(|r| r.measure == gait_analysis::QualityMeasure::SlipMedian && r.side == side)
            .and_then(|r| r.reference)
            .unwrap()
    };
    assert!(slip(Some(Side::Right)) > 0.3, "{}", slip(Some(Side::Right)));
    assert!(slip(Some(Side::Left)) < 0.1, "{}", slip(Some(Side::Left)));
    assert!(record.prosthesis.is_some());
    let names: Vec<&str> = record
        .muscle_forces
        .iter()
        .map(|(n, _)| n.as_str())
        .collect();
    assert!(
        names.len() >= 5 && names.iter().all(|n| n.ends_with("_r")),
        "{names:?}"
    );
    assert!(
        record
            .muscle_forces
            .iter()
            // (round-off of a slack muscle's zero force may be −1e-15 N)
            .all(|(_, f)| f.iter().all(|&x| x >= -1e-9))
    );
}
