//! Inverse dynamics (`musculo::inverse_dynamics`) against OpenSim 4.6 and against a forward simulation.
//!
//! Fixtures: `tests/fixtures/static_opt/` from `tools/opensim_static_opt.py` (OpenSim's
//! InverseDynamicsTool and StaticOptimization on `data/175-FIX.csv`).

// Frame indices address several parallel arrays (fixture rows, tfa frames, times).
#![allow(clippy::needless_range_loop)]

mod common;

use std::sync::Arc;

use common::{Table, repo};

use musculo::Model;
use musculo::inverse_dynamics::{
    AccelerationSource, InverseDynamics, MotionKinematics, inverse_dynamics, inverse_dynamics_of,
};
use musculo::kinematics::Kinematics;
use musculo::motion::Motion;
use musculo::static_opt::{StaticOptConfig, static_optimization};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

fn model() -> Arc<Model> {
    Arc::new(Model::load(repo().join("models/tfa_amputee")).expect("model"))
}

fn motion(model: &Model) -> Motion {
    let mut m = Motion::read(&repo().join("data/175-FIX.csv"), model).expect("motion");
    m.hold_locked_coordinates(model);
    m
}

/// (header, rows) of a `tests/fixtures/static_opt/` CSV.
fn read_fixture(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let table = Table::read(&format!("tests/fixtures/static_opt/{name}"));
    (table.header, table.rows)
}

/// Every unlocked coordinate's generalized force against OpenSim's InverseDynamicsTool (muscles
/// excluded; contact and limit forces kept; accelerations = second derivative of the coordinates'
/// GCV quintic spline, as the tool computes them). OpenSim's ID keeps the two
/// ActivationCoordinateActuators in the force set at their default activation (0.01 × 300 N·m), so
/// those are added to tfa's τ before comparing.
#[test]
fn generalized_forces_match_opensim_inverse_dynamics_tool() {
    let model = model();
    let motion = motion(&model);
    let kinematics =
        MotionKinematics::from_motion_with(&model, &motion, AccelerationSource::SecondDerivative)
            .unwrap();
    let id = inverse_dynamics_of(model.clone(), kinematics).unwrap();
    let (header, rows) = read_fixture("inverse_dynamics.csv");
    assert_eq!(rows.len(), id.frames.len());
    let mut actuator_default = vec![0.0; model.coordinates.len()];
    for a in &model.actuators {
        let activation = a
            .params
            .activation
            .as_ref()
            .map_or(0.0, |x| x.default_activation);
        actuator_default[a.coordinate] += activation * a.params.optimal_force;
    }
    // GCVSPL's smoothing-parameter search is not exact interpolation: at a few frames with sharp
    // features the accelerations differ; so compare RMS over the motion (skipping 3 end frames).
    for (col, name) in header.iter().enumerate().skip(1) {
        let c = model.coordinate_index(name).expect("coordinate");
        let (mut err2, mut ref2) = (0.0, 0.0);
        for f in 3..rows.len() - 3 {
            err2 += (id.frames[f].tau[c] - actuator_default[c] - rows[f][col]).powi(2);
            ref2 += rows[f][col].powi(2);
        }
        let relative = (err2 / ref2).sqrt();
        println!("{name}: RMS(tfa - OpenSim ID) / RMS(OpenSim ID) = {relative:.2e}");
        assert!(
            relative < 5e-3,
            "{name}: ID differs from OpenSim by {relative:.3e} (relative RMS)"
        );
    }
}

/// The pelvis generalized forces are OpenSim StaticOptimization's residual actuator forces (its
/// acceleration constraints force residual = τ exactly; the fixture holds controls with 8 significant
/// digits, optimal force 1000). Compared on the frames where the optimization is feasible without
/// reserves (elsewhere OpenSim's IPOPT fails and its row is its last iterate).
#[test]
fn pelvis_residuals_match_opensim_static_optimization() {
    let model = model();
    let motion = motion(&model);
    let id = inverse_dynamics(model.clone(), &motion).unwrap();
    let config = StaticOptConfig {
        reserve_optimal_force: 0.0,
        ..StaticOptConfig::default()
    };
    let so = static_optimization(model.clone(), &motion, &config).unwrap();
    let (header, rows) = read_fixture("activations.csv");
    // As for the ID tool, a few frames with sharp features (334, 418, 760, 931) differ by a few N
    // (GCVSPL is not exact interpolation there), so the comparison is a relative RMS.
    for c in &id.pelvis_coordinates {
        let name = format!("residual_{}", model.coordinates[*c].name);
        let col = header
            .iter()
            .position(|h| *h == name)
            .expect("residual column");
        let (mut err2, mut ref2) = (0.0, 0.0);
        for f in (0..rows.len()).filter(|&f| so.status[f].is_solved()) {
            let opensim = rows[f][col] * 1000.0;
            err2 += (id.frames[f].tau[*c] - opensim).powi(2);
            ref2 += opensim.powi(2);
        }
        let relative = (err2 / ref2).sqrt();
        println!("{name}: RMS(tfa tau - OpenSim SO residual) / RMS = {relative:.2e}");
        assert!(
            relative < 5e-3,
            "{name}: relative RMS difference {relative:.2e}"
        );
    }
}

/// Joint-space inertia from the body Jacobians alone (a different path from the ID's accelerations):
/// M = Σ_b m J_vᵀ J_v + J_ωᵀ I J_ω over the unlocked coordinates.
fn mass_matrix(
    model: &Model,
    kinematics: &Kinematics,
    q: &[f64],
    unlocked: &[usize],
) -> DMatrix<f64> {
    let mut state = kinematics.new_state();
    kinematics.update(q, &mut state);
    let n = unlocked.len();
    let mut m = DMatrix::zeros(n, n);
    let index = |c: usize| unlocked.iter().position(|&u| u == c);
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let pose = state.pose(b);
        let com = pose.rotation * Vector3::from(body.mass_center);
        let [xx, yy, zz, xy, xz, yz] = body.inertia;
        let inertia = pose.rotation
            * Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
            * pose.rotation.transpose();
        let jac = state.jacobian(kinematics, b);
        for (i, &ci) in jac.coordinates.iter().enumerate() {
            let Some(r) = index(ci) else { continue };
            let vi = jac.linear[i] + jac.angular[i].cross(&com);
            for (k, &ck) in jac.coordinates.iter().enumerate() {
                let Some(s) = index(ck) else { continue };
                let vk = jac.linear[k] + jac.angular[k].cross(&com);
                m[(r, s)] +=
                    body.mass * vi.dot(&vk) + jac.angular[i].dot(&(inertia * jac.angular[k]));
            }
        }
    }
    m
}

/// Forward-simulate 0.6 s of the airborne model (pelvis raised 3 m: no contact during the fall) driven by smooth
/// generalized forces on every unlocked coordinate (pelvis included), with RK4 at 1 ms on
/// M(q) q̈ = τ − h(q, q̇) (M from the Jacobians, h = ID at q̈ = 0, limit forces included); sample at
/// 100 Hz like the imitation data; inverse dynamics of the samples (quintic-spline differentiation)
/// returns the driving forces.
#[test]
fn inverse_dynamics_of_a_simulated_trajectory_returns_its_driving_forces() {
    // Without the stiff coordinate-limit forces, so the 100-Hz samples resolve the motion (the limit
    // forces are checked against OpenSim above).
    let mut bare = (*model()).clone();
    bare.limit_forces.clear();
    let model = Arc::new(bare);
    let kinematics = Kinematics::new(&model).unwrap();
    let mut id = InverseDynamics::new(model.clone()).unwrap();
    let unlocked: Vec<usize> = model.unlocked_coordinates().map(|(c, _)| c).collect();
    let n = model.coordinates.len();
    let data = motion(&model);
    let mut q = data.frame(0).to_vec();
    q[model.coordinate_index("pelvis_ty").unwrap()] += 3.0; // free fall over 0.6 s: 1.8 m
    let mut qdot = vec![0.0; n];
    // Amplitudes (N or N·m) per unlocked coordinate: pelvis, right hip ×2, knee, ankle, left ….
    const AMPLITUDE: [f64; 14] = [
        20.0, 20.0, 20.0, 20.0, 20.0, 20.0, 5.0, 5.0, 2.0, 0.5, 5.0, 5.0, 2.0, 0.5,
    ];
    assert_eq!(unlocked.len(), AMPLITUDE.len());
    let drive = |t: f64, k: usize| -> f64 {
        let amplitude = AMPLITUDE[k];
        amplitude
            * (2.0 * std::f64::consts::PI * (0.7 + 0.13 * k as f64) * t + 0.4 * k as f64).sin()
    };
    let mut frame = id.new_frame();
    let zeros = vec![0.0; n];
    let mut accel = |id: &mut InverseDynamics, q: &[f64], qdot: &[f64], t: f64| -> Vec<f64> {
        id.evaluate(q, qdot, &zeros, &mut frame);
        let m = mass_matrix(&model, &kinematics, q, &unlocked);
        let rhs = DVector::from_iterator(
            unlocked.len(),
            unlocked
                .iter()
                .enumerate()
                .map(|(k, &c)| drive(t, k) - frame.tau[c]),
        );
        let qdd = m.lu().solve(&rhs).expect("M invertible");
        let mut out = vec![0.0; n];
        for (k, &c) in unlocked.iter().enumerate() {
            out[c] = qdd[k];
        }
        out
    };
    let h = 1e-3;
    let mut times = Vec::new();
    let mut values = Vec::new();
    for step in 0..=600 {
        let t = step as f64 * h;
        if step % 10 == 0 {
            times.push(t);
            values.extend_from_slice(&q);
        }
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| x + s * y).collect()
        };
        let k1v = accel(&mut id, &q, &qdot, t);
        let k1q = qdot.clone();
        let (q2, v2) = (add(&q, &k1q, h / 2.0), add(&qdot, &k1v, h / 2.0));
        let k2v = accel(&mut id, &q2, &v2, t + h / 2.0);
        let (q3, v3) = (add(&q, &v2, h / 2.0), add(&qdot, &k2v, h / 2.0));
        let k3v = accel(&mut id, &q3, &v3, t + h / 2.0);
        let (q4, v4) = (add(&q, &v3, h), add(&qdot, &k3v, h));
        let k4v = accel(&mut id, &q4, &v4, t + h);
        for c in 0..n {
            q[c] += h / 6.0 * (k1q[c] + 2.0 * v2[c] + 2.0 * v3[c] + v4[c]);
            qdot[c] += h / 6.0 * (k1v[c] + 2.0 * k2v[c] + 2.0 * k3v[c] + k4v[c]);
        }
    }
    let simulated = Motion {
        time: times.clone(),
        coordinates: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        values,
        speeds: None,
        defaulted: Vec::new(),
        ignored_columns: Vec::new(),
    };
    let result = inverse_dynamics(model.clone(), &simulated).unwrap();
    let mut worst = 0.0_f64;
    // The natural end conditions (f‴ = f⁗ = 0) bias the first and last ~8 samples.
    for f in 10..times.len() - 10 {
        assert!(
            result.frames[f].foot_forces.iter().all(|g| g == &[0.0; 3]),
            "airborne: no contact"
        );
        for (k, &c) in unlocked.iter().enumerate() {
            let expected = drive(times[f], k);
            let e = (result.frames[f].tau[c] - expected).abs() / AMPLITUDE[k];
            worst = worst.max(e);
        }
    }
    println!("worst ID error / drive amplitude on the simulated trajectory: {worst:.3e}");
    assert!(
        worst < 1e-2,
        "ID does not return the driving forces: {worst:.3e}"
    );
}
