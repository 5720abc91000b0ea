//! The thesis reward (Eq. 3.4–3.8), as pure functions of plain numbers.
//!
//! ```text
//! r_t         = w_goal·r_goal + w_imitation·r_imitation − p_t − p_slip − p_contact  (3.4, + levers)
//! r_goal      = exp(−(p_x + p_y + p_z)),  p_axis = (pelvis_axis − pelvis_axis,imitation(t))²   (3.5)
//! r_imitation = w_position·r_position + w_velocity·r_velocity (+ w_feet·r_feet)      (3.6)
//! r_position  = exp(−Σ_j (q_j − q_j,imitation(t))²)                                  (3.7)
//! r_velocity  = exp(−Σ_j (q̇_j − q̇_j,imitation(t))²)                                 (3.7)
//! p_t         = w_effort·Σ_k u_k²                                                     (3.8)
//! p_slip      = w_slip·(1/|L|)·Σ_{s∈L} |v_s|    (0 when L is empty; w_slip = 0 in the thesis)
//! r_feet      = exp(−k·e_feet)                  (w_feet = 0 in the thesis; crate::feet)
//! p_contact   = w_contact·m(t)                  (w_contact = 0 in the thesis; crate::contact_schedule)
//! ```
//!
//! - The pelvis "coordinate" of r_goal is (`pelvis_tx`, `pelvis_ty`, `pelvis_tz`) in m, compared with
//!   the imitation frame of the same step, aligned to the episode start (see [`crate::Imitation`]), so
//!   the imitation data sets the walking pace.
//! - j runs over [`IMITATION_COORDINATES`]: hip flexion, hip adduction, knee and ankle of both legs (rad,
//!   rad/s); errors are in SI units, unweighted.
//! - u are the 17 controls *as applied* (clamped to their ranges by the simulator: excitations in
//!   [0.01, 1], actuator controls in [−1, 1]), so an out-of-range policy output is not penalised beyond
//!   the control it produces. The effort weight is a choice (the thesis gives only the form); see
//!   `configs/env.toml`.
//! - p_slip (a walking lever, not the thesis's): L is the set of loaded contact spheres of the step and
//!   v_s the horizontal speed of the foot's material point at sphere s's contact point, both as the
//!   gait-quality foot-slip measure defines them ([`gait_analysis::quality::slip::loaded_slip`]: loaded
//!   = normal force above the heel-strike threshold, 20 N), so the penalty and the measure reported by
//!   `tfa eval` are the same quantity. The mean (not the sum) keeps the penalty per m/s whether a foot
//!   stands on one sphere or three; a planted foot costs ≈ 0, a foot dragged at 1.6 m/s costs
//!   1.6·w_slip per step.
//! - Weights are [`RewardConfig`] (thesis values in `configs/env.toml`).

use crate::config::RewardConfig;

/// Coordinates of r_position / r_velocity (OpenSim names).
pub const IMITATION_COORDINATES: [&str; 8] = [
    "hip_flexion_r",
    "hip_adduction_r",
    "knee_angle_r",
    "ankle_angle_r",
    "hip_flexion_l",
    "hip_adduction_l",
    "knee_angle_l",
    "ankle_angle_l",
];

/// The reward terms of one step (all dimensionless).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct RewardTerms {
    /// r_goal ∈ (0, 1].
    pub goal: f64,
    /// r_position ∈ (0, 1].
    pub position: f64,
    /// r_velocity ∈ (0, 1].
    pub velocity: f64,
    /// r_feet ∈ (0, 1] (foot placement; 1 when its weight is 0 and it is not computed).
    pub end_effector: f64,
    /// r_imitation = w_position·r_position + w_velocity·r_velocity + w_feet·r_feet.
    pub imitation: f64,
    /// Effort penalty p_t = w_effort·Σu² (≥ 0; subtracted).
    pub effort: f64,
    /// Foot-slip penalty p_slip = w_slip·mean loaded-sphere slip speed (≥ 0; subtracted).
    pub slip: f64,
    /// Contact-timing penalty p_contact = w_contact·m(t), m the share of feet loaded where the
    /// reference's are not or the reverse (≥ 0; subtracted).
    pub contact: f64,
    /// r_t = w_goal·r_goal + w_imitation·r_imitation − p_t − p_slip − p_contact.
    pub total: f64,
}

/// What the reward compares (plain slices so it can be tested by hand).
#[derive(Debug, Clone, Copy)]
pub struct RewardInput<'a> {
    /// Pelvis position (`pelvis_tx`, `pelvis_ty`, `pelvis_tz`), m.
    pub pelvis: [f64; 3],
    /// The imitation's pelvis position at this step (aligned), m.
    pub pelvis_target: [f64; 3],
    /// Model values of [`IMITATION_COORDINATES`], rad.
    pub positions: &'a [f64],
    /// Imitation values of the same coordinates, rad.
    pub target_positions: &'a [f64],
    /// Model speeds, rad/s.
    pub speeds: &'a [f64],
    /// Imitation speeds, rad/s.
    pub target_speeds: &'a [f64],
    /// Applied controls (17).
    pub controls: &'a [f64],
    /// Mean slip speed of the loaded contact spheres, m/s ([`mean_loaded_slip`]; 0 when none is
    /// loaded).
    pub slip_speed: f64,
    /// e_feet, m² ([`crate::feet::FootTargets::squared_error`]); 0 when the term is off.
    pub end_effector_error: f64,
    /// m(t) ∈ [0, 1] ([`crate::contact_schedule::ContactSchedule::mismatch`]); 0 when the term is off.
    pub contact_mismatch: f64,
}

/// Normal force (N) above which a contact sphere is loaded, for the slip penalty: the gait-quality
/// measure's default (`gait_analysis::QualitySettings::sphere_load_n`, the heel-strike threshold).
pub fn slip_load_threshold() -> f64 {
    gait_analysis::ContactThresholds::default().on_n
}

/// Mean slip speed (m/s) over the loaded spheres of `(slip speed, normal force)` pairs, loaded and
/// slip as [`gait_analysis::quality::slip::loaded_slip`] defines them; 0 when none is loaded.
pub fn mean_loaded_slip(
    contacts: impl IntoIterator<Item = (f64, f64)>,
    load_threshold: f64,
) -> f64 {
    let (sum, n) = contacts
        .into_iter()
        .filter_map(|(v, f)| gait_analysis::loaded_slip(v, f, load_threshold))
        .fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 { 0.0 } else { sum / n as f64 }
}

/// Σ (a − b)² over paired entries.
fn squared_error(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Computes every term of Eq. 3.4–3.8.
pub fn reward_terms(weights: &RewardConfig, input: &RewardInput<'_>) -> RewardTerms {
    let goal = (-squared_error(&input.pelvis, &input.pelvis_target)).exp();
    let position = (-squared_error(input.positions, input.target_positions)).exp();
    let velocity = (-squared_error(input.speeds, input.target_speeds)).exp();
    let end_effector = (-weights.end_effector_scale * input.end_effector_error).exp();
    let imitation = weights.position_weight * position
        + weights.velocity_weight * velocity
        + weights.end_effector_weight * end_effector;
    let effort = weights.effort_weight * input.controls.iter().map(|u| u * u).sum::<f64>();
    let slip = weights.slip_weight * input.slip_speed;
    let contact = weights.contact_weight * input.contact_mismatch;
    let total =
        weights.goal_weight * goal + weights.imitation_weight * imitation - effort - slip - contact;
    RewardTerms {
        goal,
        position,
        velocity,
        end_effector,
        imitation,
        effort,
        slip,
        contact,
        total,
    }
}
