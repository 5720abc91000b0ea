//! Quiet standing (issue part 4): the foot contact carries the body's weight.
//!
//! The model stands as a statue: every coordinate but the pelvis translations is locked at the
//! anatomical neutral pose (a statue on six compliant spheres with free joints topples — its contact
//! rotational stiffness is below m·g·h — and holding it up with muscles would test a controller, not
//! the contact). It is dropped from 2 cm above ground contact and settles on the Hunt–Crossley spheres
//! with their own dissipation; then the sum of the vertical ground reaction forces must equal m·g
//! within 1 %. (tfa backend only: the rapier layout cannot lock the free root's rotations.)

mod common;

use common::{shared, thesis_model};
use musculo::sim::{InitialState, Sim, SimConfig, StepStatus};

/// Returns (mean Σ vertical GRF over the last 0.5 s, m·g, largest |pelvis_ty speed| over it).
fn stand(config: SimConfig) -> (f64, f64, f64) {
    let mut model = thesis_model();
    let free = ["pelvis_tx", "pelvis_ty", "pelvis_tz"];
    for coordinate in model.coordinates.iter_mut() {
        if !free.contains(&coordinate.name.as_str()) {
            coordinate.locked = true;
            coordinate.default_value = 0.0;
        }
    }
    // Limits and prosthesis actuators act on (now locked) joint coordinates only.
    model.limit_forces.clear();
    model.actuators.clear();
    let weight = model.bodies.iter().map(|b| b.mass).sum::<f64>() * -model.gravity[1];
    let model = shared(model);
    let mut sim = Sim::new(model.clone(), config).expect("builds");
    let ty = model.coordinate_index("pelvis_ty").expect("pelvis_ty");
    // Height at which the lowest sphere touches the ground, from a reset far above it.
    let mut init = InitialState::default_for(&model);
    init.coordinates[ty] = 2.0;
    sim.reset(&init).expect("reset");
    let lowest = sim
        .plan()
        .spheres
        .iter()
        .map(|s| {
            let pose = sim.data().kinematics.pose(s.body);
            pose.transform_point(&s.centre_in_body).y - s.radius
        })
        .fold(f64::INFINITY, f64::min);
    init.coordinates[ty] = 2.0 - lowest + 0.02;
    sim.reset(&init).expect("reset");
    let controls = vec![0.0; sim.plan().n_controls()];
    let (mut sum, mut count, mut fastest) = (0.0, 0, 0.0_f64);
    for step in 0..300 {
        assert_eq!(sim.step(&controls).expect("step"), StepStatus::Ok);
        if step >= 250 {
            let data = sim.data();
            sum += data.feet.iter().map(|f| f.force[1]).sum::<f64>();
            count += 1;
            fastest = fastest.max(data.qdot[ty].abs());
        }
    }
    (sum / count as f64, weight, fastest)
}

fn assert_carries_weight(config: SimConfig) {
    let (grf, weight, fastest) = stand(config);
    println!(
        "{:?}: Σ vertical GRF {grf:.2} N vs m·g {weight:.2} N ({:+.3} %), max |pelvis_ty speed| {fastest:.2e} m/s",
        config.dynamics,
        100.0 * (grf - weight) / weight
    );
    assert!(
        (grf - weight).abs() < 0.01 * weight,
        "Σ vertical GRF {grf:.2} N ≠ m·g {weight:.2} N within 1 %"
    );
    assert!(fastest < 1e-3, "not standing still: {fastest} m/s");
}

/// Default configuration (tfa backend).
#[test]
fn quiet_standing_carries_body_weight() {
    assert_carries_weight(SimConfig::default());
}
