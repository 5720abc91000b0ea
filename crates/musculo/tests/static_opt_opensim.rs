//! Static optimization (`musculo::static_opt`) against OpenSim 4.6's StaticOptimization on the
//! shipped imitation motion `data/175-FIX.csv`.
//!
//! Fixture: `tests/fixtures/static_opt/activations.csv`, written by `tools/opensim_static_opt.py`
//! (AnalyzeTool + StaticOptimization, activation exponent 2, use_muscle_physiology, pelvis residual
//! actuators of optimal force 1000, no reserve actuators). OpenSim prints 8 significant digits.
//!
//! Without reserves the thesis model cannot produce the data's torques at about a quarter of the
//! frames: tfa reports them infeasible and OpenSim's IPOPT fails on them (its row there is its last
//! iterate), so activations are compared over the frames tfa solves. With 1 N·m reserve actuators on
//! every non-pelvis coordinate (tfa's default; fixture `tests/fixtures/static_opt/reserves_1/`, written by
//! `tools/opensim_static_opt.py --reserve-optimal-force 1`, 66 min of OpenSim) every frame is solved
//! by both and the whole gait is compared.

mod common;

use std::sync::Arc;

use common::{Table, repo};

use musculo::Model;
use musculo::motion::Motion;
use musculo::static_opt::{StaticOptConfig, StaticOptResult, static_optimization};

/// OpenSim's SO without reserves.
const NO_RESERVES: &str = "tests/fixtures/static_opt/activations.csv";

/// OpenSim's SO with 1 N·m reserves.
const RESERVES_1: &str = "tests/fixtures/static_opt/reserves_1/activations.csv";

fn run(config: &StaticOptConfig) -> StaticOptResult {
    let model = Arc::new(Model::load(repo().join("models/tfa_amputee")).expect("model"));
    let mut motion = Motion::read(&repo().join("data/175-FIX.csv"), &model).expect("motion");
    motion.hold_locked_coordinates(&model);
    static_optimization(model, &motion, config).unwrap()
}

/// Per muscle and actuator: RMS over `frames` of tfa − OpenSim; asserts < `tolerance`.
fn compare(
    result: &StaticOptResult,
    fixture: &Table,
    frames: &[usize],
    tolerance: f64,
    label: &str,
) {
    assert_eq!(
        fixture.rows.len(),
        result.n_frames(),
        "one OpenSim row per frame"
    );
    for (f, row) in fixture.rows.iter().enumerate() {
        assert!((row[0] - result.time[f]).abs() < 1e-9, "frame {f} time");
    }
    let rms = |value: &dyn Fn(usize) -> f64, col: usize| -> f64 {
        let sum: f64 = frames
            .iter()
            .map(|&f| (value(f) - fixture.rows[f][col]).powi(2))
            .sum();
        (sum / frames.len() as f64).sqrt()
    };
    for (m, name) in result.muscles.iter().enumerate() {
        let e = rms(&|f| result.frame_activations(f)[m], fixture.column(name));
        println!("{label}: {name:14} RMS(tfa - OpenSim) = {e:.2e}");
        assert!(
            e < tolerance,
            "{label}: {name}: activation RMS difference {e:.4} >= {tolerance}"
        );
    }
    for (k, name) in result.actuators.iter().enumerate() {
        let e = rms(&|f| result.frame_controls(f)[k], fixture.column(name));
        println!("{label}: {name:14} RMS(tfa - OpenSim) = {e:.2e}");
        assert!(
            e < tolerance,
            "{label}: {name}: control RMS difference {e:.4} >= {tolerance}"
        );
    }
}

/// RMS over `frames` of tfa's control `r` of `n` per frame (frame-major `controls`) − the fixture's
/// column `name`.
fn control_rms(
    controls: &[f64],
    n: usize,
    r: usize,
    name: &str,
    fixture: &Table,
    frames: &[usize],
) -> f64 {
    let col = fixture.column(name);
    let sum: f64 = frames
        .iter()
        .map(|&f| (controls[f * n + r] - fixture.rows[f][col]).powi(2))
        .sum();
    (sum / frames.len() as f64).sqrt()
}

/// The OpenSim setting exactly (no reserves): every frame tfa solves meets the torque equalities to
/// < 1e-6 N·m and its activations agree with OpenSim's within 0.05 RMS per muscle (measured: < 1e-4
/// except iliopsoas_l, 2.4e-3); the pelvis residual controls agree too.
#[test]
fn activations_agree_with_opensim_on_every_feasible_frame() {
    let result = run(&StaticOptConfig {
        reserve_optimal_force: 0.0,
        ..StaticOptConfig::default()
    });
    let fixture = Table::read(NO_RESERVES);
    let solved: Vec<usize> = (0..result.n_frames())
        .filter(|&f| result.status[f].is_solved())
        .collect();
    println!(
        "{} of {} frames feasible without reserves",
        solved.len(),
        result.n_frames()
    );
    assert!(
        solved.len() * 10 >= result.n_frames() * 7,
        "fewer than 70 % of the frames feasible"
    );
    let n = result.coordinates.len();
    let worst = solved
        .iter()
        .flat_map(|&f| result.torque_residuals[f * n..(f + 1) * n].iter())
        .fold(0.0_f64, |m, r| m.max(r.abs()));
    println!("max |torque residual| over feasible frames = {worst:.3e} N·m");
    assert!(worst < 1e-6, "constraint residual {worst:e} N·m");
    compare(&result, &fixture, &solved, 0.05, "no reserves");
    for (r, name) in result.residuals.iter().enumerate() {
        let e = control_rms(
            &result.residual_controls,
            result.residuals.len(),
            r,
            name,
            &fixture,
            &solved,
        );
        println!("{name:24} RMS(tfa - OpenSim) = {e:.2e} (control; force = 1000 x control)");
        assert!(e < 1e-3, "{name}: residual control RMS difference {e:.2e}");
    }
}

/// tfa's defaults (1 N·m reserves on every non-pelvis coordinate, so every frame is feasible): all
/// 1056 frames solve with torque residuals < 1e-6 N·m, and on the frames where OpenSim solved without
/// reserves the activations still agree with OpenSim within 0.05 RMS (the reserves take only what the
/// muscles cannot give; measured < 2.5e-3).
#[test]
fn defaults_solve_every_frame_and_agree_where_opensim_solved() {
    let defaults = run(&StaticOptConfig::default());
    assert!(
        defaults.status.iter().all(|s| s.is_solved()),
        "unsolved frames with reserves"
    );
    let worst = defaults.max_torque_residual();
    println!(
        "defaults: max |torque residual| = {worst:.3e} N·m over {} frames",
        defaults.n_frames()
    );
    assert!(worst < 1e-6, "constraint residual {worst:e} N·m");
    let plain = run(&StaticOptConfig {
        reserve_optimal_force: 0.0,
        ..StaticOptConfig::default()
    });
    let solved: Vec<usize> = (0..plain.n_frames())
        .filter(|&f| plain.status[f].is_solved())
        .collect();
    compare(
        &defaults,
        &Table::read(NO_RESERVES),
        &solved,
        0.05,
        "defaults",
    );
}

/// tfa's defaults against OpenSim with the same 1 N·m reserves: every one of the 1056 frames, activation
/// and prosthesis-control RMS per actuator within 0.05, torque residuals < 1e-6 N·m. The reserve
/// controls are printed, not asserted: where the muscles saturate the reserves take the generalized
/// forces the muscles cannot give, so they follow the two inverse dynamics' differences, which peak at
/// contact transients (t = 1.21 s: tfa's hip_flexion_l reserve 335 N·m, OpenSim's 153 N·m); the median
/// frame's objective agrees to 5e-8 relative.
#[test]
fn defaults_agree_with_opensim_with_reserves_over_the_whole_gait() {
    let result = run(&StaticOptConfig::default());
    let fixture = Table::read(RESERVES_1);
    let worst = result.max_torque_residual();
    assert!(worst < 1e-6, "constraint residual {worst:e} N·m");
    let every: Vec<usize> = (0..result.n_frames()).collect();
    compare(&result, &fixture, &every, 0.05, "reserves, every frame");
    for (r, name) in result.reserves.iter().enumerate() {
        let e = control_rms(
            &result.reserve_controls,
            result.reserves.len(),
            r,
            name,
            &fixture,
            &every,
        );
        println!("{name:24} RMS(tfa - OpenSim) = {e:.2e} (control; torque = 1 N·m x control)");
    }
}
