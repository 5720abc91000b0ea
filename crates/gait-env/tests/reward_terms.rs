//! Each reward term (thesis Eq. 3.4–3.8) against hand-computed values.

use gait_env::{EnvConfig, RewardInput, reward_terms};

/// Thesis weights (goal 0.1, imitation 0.9, position 0.9, velocity 0.1) and w_effort 0.001.
fn weights() -> gait_env::RewardConfig {
    EnvConfig::thesis().reward
}

#[test]
fn every_term_matches_hand_computation() {
    // Pelvis (1.0, 0.9, 0.1) m vs target (1.1, 0.95, 0.0) m: p = 0.01 + 0.0025 + 0.01 = 0.0225,
    // r_goal = exp(−0.0225) = 0.9777512371933363.
    // Positions: errors 0.1 (hip_flexion_r) and −0.2 (hip_flexion_l): Σ = 0.05, r_position = exp(−0.05)
    // = 0.951229424500714. Speeds: errors 1.0 and 0.5: Σ = 1.25, r_velocity = exp(−1.25) =
    // 0.2865047968601901. r_imitation = 0.9·0.951229… + 0.1·0.286504… = 0.8847569617366616.
    // Controls: 17 × 0.5: Σu² = 4.25, p_t = 0.001·4.25 = 0.00425.
    // r = 0.1·0.977751… + 0.9·0.884756… − 0.00425 = 0.8898063892823291.
    let target_positions = [0.3, 0.05, -0.4, 0.1, -0.1, 0.02, -0.6, 0.0];
    let mut positions = target_positions;
    positions[0] += 0.1;
    positions[4] -= 0.2;
    let target_speeds = [1.0, -0.5, 2.0, 0.0, -1.0, 0.3, 0.0, 4.0];
    let mut speeds = target_speeds;
    speeds[0] += 1.0;
    speeds[7] -= 0.5;
    let controls = [0.5; 17];
    let t = reward_terms(
        &weights(),
        &RewardInput {
            pelvis: [1.0, 0.9, 0.1],
            pelvis_target: [1.1, 0.95, 0.0],
            positions: &positions,
            target_positions: &target_positions,
            speeds: &speeds,
            target_speeds: &target_speeds,
            controls: &controls,
            slip_speed: 0.0,
            end_effector_error: 0.0,
            contact_mismatch: 0.0,
        },
    );
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(t.goal, 0.9777512371933363), "goal {}", t.goal);
    assert!(
        close(t.position, 0.951229424500714),
        "position {}",
        t.position
    );
    assert!(
        close(t.velocity, 0.2865047968601901),
        "velocity {}",
        t.velocity
    );
    assert!(
        close(t.imitation, 0.8847569617366616),
        "imitation {}",
        t.imitation
    );
    assert!(close(t.effort, 0.00425), "effort {}", t.effort);
    assert!(close(t.total, 0.8898063892823291), "total {}", t.total);
}

#[test]
fn perfect_imitation_without_effort_gives_one() {
    let z = [0.0; 8];
    let t = reward_terms(
        &weights(),
        &RewardInput {
            pelvis: [2.0, 0.93, -0.1],
            pelvis_target: [2.0, 0.93, -0.1],
            positions: &z,
            target_positions: &z,
            speeds: &z,
            target_speeds: &z,
            controls: &[0.0; 17],
            slip_speed: 0.0,
            end_effector_error: 0.0,
            contact_mismatch: 0.0,
        },
    );
    // 0.1·1 + 0.9·(0.9·1 + 0.1·1) − 0 = 1.
    assert_eq!(
        (t.goal, t.position, t.velocity, t.effort),
        (1.0, 1.0, 1.0, 0.0)
    );
    assert!((t.total - 1.0).abs() < 1e-15);
}

/// The slip penalty: w_slip · mean loaded-sphere slip speed, subtracted from r_t; absent (thesis) it is 0
/// whatever the slip.
#[test]
fn slip_penalty_is_weighted_mean_of_loaded_spheres() {
    // Spheres (slip m/s, normal N): a sliding loaded heel 1.2 m/s at 300 N, a loaded toe 0.4 m/s at
    // 25 N, a swinging toe 3.0 m/s at 5 N (below the 20-N load threshold, ignored).
    // Mean of the loaded = (1.2 + 0.4)/2 = 0.8 m/s.
    let contacts = [(1.2, 300.0), (0.4, 25.0), (3.0, 5.0)];
    let threshold = gait_env::reward::slip_load_threshold();
    assert_eq!(threshold, 20.0);
    let slip = gait_env::reward::mean_loaded_slip(contacts, threshold);
    assert!((slip - 0.8).abs() < 1e-15, "{slip}");
    assert_eq!(
        gait_env::reward::mean_loaded_slip([(2.0, 0.0), (1.0, 19.0)], threshold),
        0.0
    );
    let input = |v| exact_tracking(v, 0.0, 0.0);
    let thesis = reward_terms(&weights(), &input(slip));
    assert_eq!(thesis.slip, 0.0);
    assert!((thesis.total - 1.0).abs() < 1e-15);
    let mut w = weights();
    w.slip_weight = 0.25;
    let t = reward_terms(&w, &input(slip));
    // p_slip = 0.25 · 0.8 = 0.2; r = 1 − 0.2.
    assert!((t.slip - 0.2).abs() < 1e-15, "{}", t.slip);
    assert!((t.total - 0.8).abs() < 1e-15, "{}", t.total);
}

/// The foot-placement term: r_feet = exp(−k·e_feet) weighted inside r_imitation; absent (thesis) it does
/// not change r_t whatever the error.
#[test]
fn foot_placement_term_is_weighted_inside_imitation() {
    let input = |v| exact_tracking(0.0, v, 0.0);
    // e_feet = 0.06 m² (6 spheres, 10 cm each): with k = 20, r_feet = exp(−1.2) = 0.30119421191220214.
    let thesis = reward_terms(&weights(), &input(0.06));
    assert!((thesis.total - 1.0).abs() < 1e-15, "{}", thesis.total);
    let mut w = weights();
    w.end_effector_weight = 0.5;
    let t = reward_terms(&w, &input(0.06));
    assert!(
        (t.end_effector - 0.30119421191220214).abs() < 1e-15,
        "{}",
        t.end_effector
    );
    // r_imitation = 0.9 + 0.1 + 0.5·0.301194… ; r = 0.1 + 0.9·r_imitation.
    let imitation = 1.0 + 0.5 * 0.30119421191220214;
    assert!((t.imitation - imitation).abs() < 1e-15, "{}", t.imitation);
    assert!(
        (t.total - (0.1 + 0.9 * imitation)).abs() < 1e-15,
        "{}",
        t.total
    );
    w.end_effector_scale = 10.0;
    let t = reward_terms(&w, &input(0.06));
    assert!((t.end_effector - (-0.6f64).exp()).abs() < 1e-15);
}

/// A step that tracks the reference exactly (r_goal = r_position = r_velocity = 1, no effort) with the
/// levers' inputs: slip speed (m/s), e_feet (m²) and the contact mismatch.
fn exact_tracking(
    slip_speed: f64,
    end_effector_error: f64,
    contact_mismatch: f64,
) -> RewardInput<'static> {
    RewardInput {
        pelvis: [2.0, 0.93, -0.1],
        pelvis_target: [2.0, 0.93, -0.1],
        positions: &[0.0; 8],
        target_positions: &[0.0; 8],
        speeds: &[0.0; 8],
        target_speeds: &[0.0; 8],
        controls: &[0.0; 17],
        slip_speed,
        end_effector_error,
        contact_mismatch,
    }
}

/// The contact-timing penalty: p_contact = w_contact·m subtracted from r_t; absent (thesis) it does not
/// change r_t whatever the mismatch.
#[test]
fn contact_timing_penalty_is_weighted_share_of_wrong_feet() {
    let input = |v| exact_tracking(0.0, 0.0, v);
    let thesis = reward_terms(&weights(), &input(0.5));
    assert_eq!(thesis.contact, 0.0);
    assert!((thesis.total - 1.0).abs() < 1e-15);
    let mut w = weights();
    w.contact_weight = 0.3;
    // One of two feet wrong: p_contact = 0.3 · 0.5 = 0.15; r = 1 − 0.15.
    let t = reward_terms(&w, &input(0.5));
    assert!((t.contact - 0.15).abs() < 1e-15, "{}", t.contact);
    assert!((t.total - 0.85).abs() < 1e-15, "{}", t.total);
}
