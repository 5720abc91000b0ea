//! Stages 1 and 7 (tfa backend, the default) — advances the state one substep of h by the trapezoidal rule
//! in OpenSim's generalized coordinates, linearised once about an explicit (velocity-Verlet)
//! prediction, with the substep halved where its local error estimate is too large:
//!
//! ```text
//! v½      = v + (h/2) a                       explicit half kick (a = M⁻¹ f of the last solve)
//! q_pred  = q + h v½                          drift (OpenSim's q̇ = u for every joint here)
//! states  → t + h at q_pred                   muscle and actuator states (`state_stage`)
//! v_pred  = v½ + (h/2) a                      forces, M, c, D and K evaluated at (q_pred, v_pred)
//! (M + (h/2) D + (h²/4) K) δ = (h/2) (f(q_pred, v_pred) − M a)
//! v'      = v_pred + δ,   q' = q_pred + (h/2) δ,   a' = 2 (v' − v½) / h
//! ```
//!
//! This is the trapezoidal rule q' = q + h/2 (v + v'), M (v' − v) = h/2 (f(q, v) + f(q', v')) with
//! f(q', v') linearised about the prediction: D = −∂f/∂q̇ of the stiff dampers (limit damping,
//! Hunt–Crossley normal dissipation and friction slope) and K = −∂f/∂q of the stiff springs (the
//! coordinate-limit springs, the Hertz normal stiffness of each touching sphere). It is second order
//! and A-stable for those stiff linear parts, so the light prosthetic foot's limit damping and contact
//! are stable at any substep. Muscle and actuator activation and fibre length keep their
//! backward-Euler / exact update (`state_stage`), first order but on slow states.
//!
//! # Adaptive dyadic pieces ([`dyadic_substep`])
//!
//! δ is the difference between the explicit prediction and the implicit solution, so h |δ| estimates
//! the substep's local position error. A substep is cut into pieces of h/2ᵈ (d ≤ 5, down to 62.5 µs)
//! such that every accepted piece's estimate is within [`super::SimConfig::step_tolerance`]; a
//! rejected piece is redone by as many halvings as its estimate's excess predicts for an error ∝ h³,
//! and the piece length is carried on (doubled where the last estimate allows), so the step neither
//! re-tries lengths known to fail nor stays short after a violent phase. This resolves what a fixed
//! step cannot: the prosthetic ankle and knee slamming into their limits at 100–200 rad/s under full
//! actuator torque (the linearised limit stiffness inside the 10° transition reaches 2.6·10⁴ N·m/rad
//! on a foot of ≈ 5·10⁻³ kg·m², ω ≈ 2 000 rad/s), fast touchdowns of the light prosthetic foot, and
//! the force drop of [`super::ContactModel::Simbody`]. Measured (`examples/step_error.rs`, 16 seeded
//! 300-ms cases with random excitations per control step, against the same simulator at 80 substeps
//! and tolerance 10⁻⁶): fixed 5 × 2 ms worst 12°; tolerance 10⁻⁴ worst 0.7° (per-sphere contact).
//! Cost (`examples/step_cost.rs`): ≈ 26 piece evaluations per control step under i.i.d. random
//! controls (7 % of them rejected tries), ≈ 12 under smooth ones; the recursive halving this
//! replaced needed 35.5 (29 % rejected) and 13.5 for the same tolerance on every piece.
//!
//! # Multirate ([`multirate_substep`], [`StepScheme::Multirate`]; not the default)
//!
//! The free coordinates are split ([`super::MultiratePlan`]) into the prosthesis f (actuated, moved by
//! no muscle's path: `knee_angle_l`, `ankle_angle_l`) and the body b (the other 12). A body piece of
//! length H is the trapezoidal piece above over all 14 coordinates, muscles and paths included, but it
//! is accepted, redone shorter or lengthened on the body's estimate max_b H|δ_b| alone, against
//! [`MULTIRATE_BODY_TOLERANCE_SCALE`] × tolerance. Where its prosthesis estimate max_f H|δ_f| exceeds
//! the tolerance, the prosthesis is redone over [0, H] ([`subcycle_fast`]) in dyadic sub-pieces of
//! H/2ᵏ (total depth ≤ [`MAX_DEPTH`]) under the same controller and the tolerance itself. This is the
//! multirate refinement of Savcenco, Hundsdorfer & Verwer (BIT 47, 2007, 137–155): a global step,
//! then only the components whose error is too large are re-integrated on the finer level, the
//! others given by interpolation of the coarse step. In a sub-piece [s, s + h] of the piece:
//!
//! ```text
//! body:  q_b(τ), q̇_b(τ)  the cubic Hermite interpolant of the piece's (q_b, q̇_b) at 0 and H, τ = (s+h)/H
//!        a_b(τ) = (1 − τ) a_b(0) + τ a_b(H)
//! fast:  v½ = v_f + (h/2) a_f,  q_f,pred = q_f + h v½,  v_f,pred = v½ + (h/2) a_f
//!        kinematics, actuator activations, limit, actuator and contact forces, M, c, D, K at
//!        (q_b(τ), q_f,pred; q̇_b(τ), v_f,pred)
//!        (M_ff + (h/2) D_ff + (h²/4) K_ff) δ_f = (h/2) (f_f − M_fb a_b(τ) − M_ff a_f)
//!        v_f' = v_f,pred + δ_f,  q_f' = q_f,pred + (h/2) δ_f,  a_f' = 2 (v_f' − v½) / h
//! ```
//!
//! i.e. the fast rows of M q̈ = f with the body's accelerations given (the body is prescribed, as in
//! the "slowest first" multirate schemes of Gear & Wells, BIT 24, 1984), the same trapezoidal rule
//! with the same implicit stiffness and damping on the fast block. For trapezoidal data the Hermite
//! interpolant is exactly the quadratic of constant acceleration (q₁ − q₀ = H (q̇₀ + q̇₁)/2). At the
//! end the body is put back to its piece's end state: the body sees the prosthesis through the body
//! piece only (one-way refinement, as in Savcenco et al.). No muscle, path or muscle state is
//! evaluated in a sub-piece (none depends on f), and no new state is carried between pieces: the
//! first sub-piece's depth follows from the body piece's prosthesis estimate, so snapshots are
//! unchanged. A sub-piece assembles only the fast rows (`dynamics_stage::compute_fast`) and costs
//! ≈ 35 k instructions against ≈ 105 k for a full piece (measured, `examples/step_cost.rs` under
//! callgrind). `docs/simulator_fidelity.md` ("Session 9", "Session 20") has the measurements: it
//! meets the OpenSim family only with the body's tolerance tightened to 0.25 × the tolerance; then
//! it is ≈ 12 % cheaper than the dyadic step under i.i.d. or categorical controls and ≈ 8 % dearer
//! under smooth ones.
//!
//! Every force is a function of the state, so the a' of one substep is the a of the next (one force
//! and mass-matrix evaluation per substep); a control change only changes the activation rates.
//! At the end of each control step the reported quantities are evaluated at the final (q', v')
//! ([`report`]); the integration never reads them, so a restored snapshot continues bit-identically.

use super::data::SimData;
use super::force_stage::MuscleOutputs;
use super::plan::SimPlan;
use super::state_stage::{
    advance_muscle_and_actuator_states, restore_states, set_default_activations,
    set_initial_coordinates,
};
use super::{
    InitialState, SimError, SimSnapshot, StepScheme, contact_stage, dynamics_stage, force_stage,
    kinematics_stage,
};
use crate::dynamics::dense::{cholesky_in_place, cholesky_solve_in_place};
use crate::forces::actuator::actuator_activation_step;

/// Deepest halving of a substep: a substep is redone in at most 2⁵ = 32 pieces (62.5 µs at the
/// default 2-ms substep).
pub(super) const MAX_DEPTH: usize = 5;

/// Assumed order of the local error estimate in the piece length (h |δ| ∝ hᵖ; 3 for the trapezoidal
/// rule on smooth motion), used to predict how many halvings a rejected piece needs and whether the
/// next piece may be twice as long.
const ERROR_ORDER: f64 = 3.0;

/// The substeps of one control step, each cut into dyadic pieces by [`dyadic_substep`]. The piece
/// depth is carried from piece to piece, substep to substep and control step to control step
/// ([`SimData::halving_hint`]), so a violent phase does not pay for rejected long tries again and
/// again.
pub(super) fn control_step(plan: &SimPlan, data: &mut SimData) {
    let h = plan.substep();
    let tolerance = plan.config.step_tolerance;
    data.begin_step_means();
    for _ in 0..plan.config.substeps {
        match plan.config.step {
            StepScheme::Dyadic => dyadic_substep(plan, data, h, tolerance),
            StepScheme::Multirate => multirate_substep(plan, data, h, tolerance),
        }
    }
    data.finish_step_means(h * plan.config.substeps as f64);
}

/// One substep of `h` as a sequence of pieces of h/2ᵈ, d ≤ [`MAX_DEPTH`], each starting on a
/// multiple of its own length (so pieces tile the substep exactly). A piece whose local error
/// estimate exceeds `tolerance` (or is NaN: a singular solve) is redone shorter: by as many halvings
/// as the estimate's excess predicts for an error ∝ hᵖ ([`ERROR_ORDER`]), at least one. An accepted
/// piece is followed by one of the same length, or of twice its length where its estimate times 2ᵖ
/// is within the tolerance and that piece would start on a multiple of its length. Every
/// accepted piece meets the tolerance (or is at the deepest depth), as with recursive halving.
///
/// Every decision reads only the state and the forces at it, so the step is deterministic and a
/// restored snapshot continues bit-identically.
pub(super) fn dyadic_substep(plan: &SimPlan, data: &mut SimData, h: f64, tolerance: f64) {
    controlled_pieces(
        plan,
        data,
        h,
        tolerance,
        |body_error, fast_error| body_error.max(fast_error),
        |_, _, _, _| {},
    );
}

/// The piece controller of [`dyadic_substep`] and [`multirate_substep`]: pieces of h/2ᵈ tiling the
/// substep, each accepted, redone shorter or followed by a longer one on `controlled(body_error,
/// fast_error)` against `tolerance` (see [`dyadic_substep`]); `after_accepting(data, piece, depth,
/// fast_error)` runs after each accepted piece that could have been halved — the multirate step's
/// sub-cycling of the fast coordinates.
fn controlled_pieces(
    plan: &SimPlan,
    data: &mut SimData,
    h: f64,
    tolerance: f64,
    controlled: impl Fn(f64, f64) -> f64,
    mut after_accepting: impl FnMut(&mut SimData, f64, usize, f64),
) {
    // Position in the substep and piece lengths in units of the shortest piece, h / 2^MAX_DEPTH.
    let end = 1usize << MAX_DEPTH;
    let mut position = 0;
    let mut wanted = data.halving_hint.min(MAX_DEPTH);
    while position < end {
        // The longest piece allowed here: no longer than wanted, starting on a multiple of itself.
        let mut depth = wanted;
        while position % (1usize << (MAX_DEPTH - depth)) != 0 {
            depth += 1;
        }
        let can_halve = depth < MAX_DEPTH;
        if can_halve {
            let mut checkpoint = std::mem::take(&mut data.checkpoint);
            checkpoint.save(data);
            data.checkpoint = checkpoint;
        }
        let piece = h / (1usize << depth) as f64;
        let (body_error, fast_error) = substep(plan, data, piece);
        let error = controlled(body_error, fast_error);
        if can_halve && (error > tolerance || error.is_nan()) {
            data.substeps_rejected += 1;
            let checkpoint = std::mem::take(&mut data.checkpoint);
            checkpoint.restore(data);
            data.checkpoint = checkpoint;
            wanted = depth + halvings_needed(error, tolerance).clamp(1, MAX_DEPTH - depth);
            continue;
        }
        if can_halve {
            after_accepting(data, piece, depth, fast_error);
        }
        // (the forces of the piece's evaluation, at its predicted end state: the trapezoidal rule's
        // own f(q_pred, v_pred), before the implicit correction)
        data.add_piece_to_step_means(piece);
        position += 1usize << (MAX_DEPTH - depth);
        wanted = depth;
        let longer_passes = error * 2f64.powf(ERROR_ORDER) <= tolerance;
        if depth > 0 && longer_passes {
            wanted = depth - 1;
        }
    }
    data.halving_hint = wanted;
}

/// Halvings that bring an error estimate `error` to `tolerance` if it scales as hᵖ
/// ([`ERROR_ORDER`]); [`MAX_DEPTH`] for a NaN or infinite estimate.
fn halvings_needed(error: f64, tolerance: f64) -> usize {
    let ratio = error / tolerance;
    if !ratio.is_finite() {
        return MAX_DEPTH;
    }
    // (ratio > 1 here; the cast saturates and the caller clamps)
    (ratio.log2() / ERROR_ORDER).ceil().max(1.0) as usize
}

/// One substep of length `h` (see the module doc); returns its local error estimates, the largest
/// position correction `h |δ|` of the implicit kick (rad or m) over the body's free coordinates and
/// over the fast ones ([`super::MultiratePlan`]); their maximum is the estimate over all free
/// coordinates.
pub(super) fn substep(plan: &SimPlan, data: &mut SimData, h: f64) -> (f64, f64) {
    data.substeps_evaluated += 1;
    for &c in plan.dynamics.free_coordinates() {
        let v_half = data.qdot[c] + 0.5 * h * data.qddot[c];
        data.qdot_half[c] = v_half;
        data.q[c] += h * v_half;
        data.qdot[c] = v_half + 0.5 * h * data.qddot[c];
    }
    kinematics_stage::update_from_coordinates(plan, data);
    advance_muscle_and_actuator_states(plan, data, h);
    evaluate_forces(plan, data, MuscleOutputs::Current);
    // (M + (h/2) D + (h²/4) K) δ = (h/2) (f − M a)
    let n = plan.dynamics.n_free();
    let free = plan.dynamics.free_coordinates();
    let js = &mut data.joint_space;
    for i in 0..n {
        let mut ma = 0.0;
        for (j, &c) in free.iter().enumerate() {
            ma += js.mass[i * n + j] * data.qddot[c];
        }
        js.solution[i] = 0.5 * h * (js.force[i] - ma);
    }
    for (((s, m), d), k) in js
        .system
        .iter_mut()
        .zip(&js.mass)
        .zip(&js.damping)
        .zip(&js.stiffness)
    {
        *s = m + 0.5 * h * d + 0.25 * h * h * k;
    }
    if cholesky_in_place(&mut js.system, n).is_err() {
        // Singular or non-finite (e.g. the pelvis at its Euler-angle singularity): the state is
        // reported non-finite by `Sim::step`.
        data.q[free[0]] = f64::NAN;
        return (f64::NAN, f64::NAN);
    }
    cholesky_solve_in_place(&js.system, n, &mut js.solution);
    let (mut body_error, mut fast_error): (f64, f64) = (0.0, 0.0);
    for (i, &c) in free.iter().enumerate() {
        let delta = js.solution[i];
        data.qdot[c] += delta;
        data.qddot[c] = 2.0 * (data.qdot[c] - data.qdot_half[c]) / h;
        data.q[c] += 0.5 * h * delta;
        let error = if plan.multirate.is_fast[i] {
            &mut fast_error
        } else {
            &mut body_error
        };
        *error = error.max(h * delta.abs());
    }
    (body_error, fast_error)
}

/// The body's tolerance in [`StepScheme::Multirate`], relative to [`super::SimConfig::step_tolerance`]
/// (the prosthesis sub-pieces keep the tolerance itself). At 1 the OpenSim family fails
/// (`imit_f0327_l_push_off` 1.72° on `ankle_angle_r`, `imit_f0624_r_push_off` 1.01° on `ankle_angle_l`,
/// `simbody` contact): under [`StepScheme::Dyadic`] the body is refined wherever the prosthesis is, and
/// those cases need that accuracy; 0.3 still fails the first (1.67°), 0.25 passes every case.
pub const MULTIRATE_BODY_TOLERANCE_SCALE: f64 = 0.25;

/// One substep of `h` by [`StepScheme::Multirate`] (module doc, "Multirate"): body pieces as in
/// [`dyadic_substep`], but accepted, rejected and lengthened on the body's error estimate alone; where
/// an accepted body piece's estimate over the fast coordinates exceeds `tolerance`, the fast
/// coordinates are redone over that piece by [`subcycle_fast`].
pub(super) fn multirate_substep(plan: &SimPlan, data: &mut SimData, h: f64, tolerance: f64) {
    let has_fast = !plan.multirate.fast_coordinates.is_empty();
    controlled_pieces(
        plan,
        data,
        h,
        tolerance * MULTIRATE_BODY_TOLERANCE_SCALE,
        |body_error, _| body_error,
        |data, piece, depth, fast_error| {
            if has_fast && (fast_error > tolerance || fast_error.is_nan()) {
                let first =
                    depth + halvings_needed(fast_error, tolerance).clamp(1, MAX_DEPTH - depth);
                subcycle_fast(plan, data, piece, depth, first, tolerance);
            }
        },
    );
}

/// Redoes the fast coordinates over the body piece of length `big` (depth `body_depth`) just taken
/// (its start state is `data.checkpoint`, its end state is in `data`), in dyadic sub-pieces of depth
/// `body_depth < d ≤ MAX_DEPTH`, the first at depth `first`, each accepted where its own error
/// estimate is within `tolerance` (or at the deepest depth), lengthened and shortened as in
/// [`dyadic_substep`]. Along the sub-pieces the body's free coordinates follow the body piece (see
/// [`fast_piece`]); at the end they are put back to the body piece's end state exactly.
fn subcycle_fast(
    plan: &SimPlan,
    data: &mut SimData,
    big: f64,
    body_depth: usize,
    first: usize,
    tolerance: f64,
) {
    let mr = &plan.multirate;
    // The body piece's end state; the fast coordinates back to the piece's start.
    let scratch = &mut data.multirate;
    scratch.end_q.copy_from_slice(&data.q);
    scratch.end_qdot.copy_from_slice(&data.qdot);
    scratch.end_qdot_half.copy_from_slice(&data.qdot_half);
    scratch.end_qddot.copy_from_slice(&data.qddot);
    let start = &data.checkpoint;
    for &c in &mr.fast_coordinates {
        data.q[c] = start.q[c];
        data.qdot[c] = start.qdot[c];
        data.qdot_half[c] = start.qdot_half[c];
        data.qddot[c] = start.qddot[c];
    }
    for &a in &mr.fast_actuators {
        data.actuators[a].activation = start.actuator_activations[a];
    }
    // Positions in units of the shortest piece; the body piece is 2^(MAX_DEPTH − body_depth) of them.
    let end = 1usize << (MAX_DEPTH - body_depth);
    let mut position = 0;
    let mut wanted = first;
    while position < end {
        let mut depth = wanted;
        while position % (1usize << (MAX_DEPTH - depth)) != 0 {
            depth += 1;
        }
        let can_halve = depth < MAX_DEPTH;
        if can_halve {
            save_fast(plan, data);
        }
        let length = 1usize << (MAX_DEPTH - depth);
        let error = fast_piece(plan, data, big, position, length, end);
        if can_halve && (error > tolerance || error.is_nan()) {
            data.fast_pieces_rejected += 1;
            restore_fast(plan, data);
            wanted = depth + halvings_needed(error, tolerance).clamp(1, MAX_DEPTH - depth);
            continue;
        }
        position += length;
        wanted = depth;
        if depth > body_depth + 1 && error * 2f64.powf(ERROR_ORDER) <= tolerance {
            wanted = depth - 1;
        }
    }
    let scratch = &data.multirate;
    for &c in &mr.body_coordinates {
        data.q[c] = scratch.end_q[c];
        data.qdot[c] = scratch.end_qdot[c];
        data.qdot_half[c] = scratch.end_qdot_half[c];
        data.qddot[c] = scratch.end_qddot[c];
    }
}

/// Saves the fast coordinates' integration state before a sub-piece.
fn save_fast(plan: &SimPlan, data: &mut SimData) {
    let mr = &plan.multirate;
    for (saved, &c) in data
        .multirate
        .fast_saved
        .iter_mut()
        .zip(&mr.fast_coordinates)
    {
        *saved = [data.q[c], data.qdot[c], data.qdot_half[c], data.qddot[c]];
    }
    for (saved, &a) in data
        .multirate
        .fast_activations
        .iter_mut()
        .zip(&mr.fast_actuators)
    {
        *saved = data.actuators[a].activation;
    }
}

/// Puts back what [`save_fast`] saved.
fn restore_fast(plan: &SimPlan, data: &mut SimData) {
    let mr = &plan.multirate;
    for (saved, &c) in data.multirate.fast_saved.iter().zip(&mr.fast_coordinates) {
        [data.q[c], data.qdot[c], data.qdot_half[c], data.qddot[c]] = *saved;
    }
    for (saved, &a) in data
        .multirate
        .fast_activations
        .iter()
        .zip(&mr.fast_actuators)
    {
        data.actuators[a].activation = *saved;
    }
}

/// One sub-piece of the fast coordinates, from `position` to `position + length` (in units of the
/// shortest piece) of a body piece of `end` units and length `big` (s); returns its local error
/// estimate, the largest `h |δ|` over the fast coordinates.
///
/// The body's free coordinates follow the body piece: at τ = s/H their positions and speeds are the
/// cubic Hermite interpolant of the piece's start and end (q, q̇) — for a trapezoidal piece exactly the
/// quadratic of constant acceleration (q̇₀ + q̇₁ − 2 (q₁ − q₀)/H = 0) — and their accelerations are
/// interpolated linearly, a_b(τ) = (1 − τ) a_b0 + τ a_b1, the trapezoidal rule's own assumption. The fast
/// coordinates take the trapezoidal step of the module doc on their own rows of M q̈ = f with the body's
/// accelerations given, M_ff a_f = f_f − M_fb a_b, linearised in their own damping and stiffness:
///
/// ```text
/// (M_ff + (h/2) D_ff + (h²/4) K_ff) δ_f = (h/2) (f_f − M_fb a_b(τ₁) − M_ff a_f)
/// ```
///
/// with f_f (actuators, limit forces, every sphere's contact, bias) and M, D, K re-evaluated at the
/// sub-piece's end (body interpolated, fast coordinates predicted). No muscle, path or muscle state is
/// evaluated (none depends on a fast coordinate).
fn fast_piece(
    plan: &SimPlan,
    data: &mut SimData,
    big: f64,
    position: usize,
    length: usize,
    end: usize,
) -> f64 {
    data.fast_pieces_evaluated += 1;
    let mr = &plan.multirate;
    let h = big * length as f64 / end as f64;
    for &c in &mr.fast_coordinates {
        let v_half = data.qdot[c] + 0.5 * h * data.qddot[c];
        data.qdot_half[c] = v_half;
        data.q[c] += h * v_half;
        data.qdot[c] = v_half + 0.5 * h * data.qddot[c];
    }
    // The body at the sub-piece's end.
    let tau = (position + length) as f64 / end as f64;
    let (h00, h10, h01, h11) = (
        (2.0 * tau - 3.0) * tau * tau + 1.0,
        ((tau - 2.0) * tau + 1.0) * tau,
        (3.0 - 2.0 * tau) * tau * tau,
        (tau - 1.0) * tau * tau,
    );
    let (d00, d10, d11) = (
        6.0 * (tau - 1.0) * tau,
        (3.0 * tau - 4.0) * tau + 1.0,
        (3.0 * tau - 2.0) * tau,
    );
    let start = &data.checkpoint;
    let scratch = &data.multirate;
    for &c in &mr.body_coordinates {
        let (q0, v0, a0) = (start.q[c], start.qdot[c], start.qddot[c]);
        let (q1, v1, a1) = (scratch.end_q[c], scratch.end_qdot[c], scratch.end_qddot[c]);
        data.q[c] = h00 * q0 + h10 * big * v0 + h01 * q1 + h11 * big * v1;
        data.qdot[c] = d00 * (q0 - q1) / big + d10 * v0 + d11 * v1;
        data.qddot[c] = (1.0 - tau) * a0 + tau * a1;
    }
    plan.kinematics.update(&data.q, &mut data.kinematics);
    plan.kinematics
        .body_velocities(&data.kinematics, &data.qdot, &mut data.body_velocities);
    for &a in &mr.fast_actuators {
        let actuator = &plan.model.actuators[a];
        if let Some(activation) = &actuator.params.activation {
            let state = &mut data.actuators[a];
            state.activation =
                actuator_activation_step(activation, state.activation, state.control, h);
        }
    }
    force_stage::compute_fast(plan, data);
    contact_stage::compute(plan, data);
    dynamics_stage::compute_fast(plan, data);
    let n = plan.dynamics.n_free();
    let m = mr.fast_free.len();
    let free = plan.dynamics.free_coordinates();
    let js = &data.joint_space;
    let scratch = &mut data.multirate;
    for (a, &i) in mr.fast_free.iter().enumerate() {
        let mut ma = 0.0;
        for (j, &c) in free.iter().enumerate() {
            ma += js.mass[i * n + j] * data.qddot[c];
        }
        scratch.solution[a] = 0.5 * h * (js.force[i] - ma);
        for (b, &j) in mr.fast_free.iter().enumerate() {
            let k = i * n + j;
            scratch.system[a * m + b] =
                js.mass[k] + 0.5 * h * js.damping[k] + 0.25 * h * h * js.stiffness[k];
        }
    }
    if cholesky_in_place(&mut scratch.system, m).is_err() {
        data.q[mr.fast_coordinates[0]] = f64::NAN;
        return f64::NAN;
    }
    cholesky_solve_in_place(&scratch.system, m, &mut scratch.solution);
    let mut error: f64 = 0.0;
    for (a, &c) in mr.fast_coordinates.iter().enumerate() {
        let delta = scratch.solution[a];
        data.qdot[c] += delta;
        data.qddot[c] = 2.0 * (data.qdot[c] - data.qdot_half[c]) / h;
        data.q[c] += 0.5 * h * delta;
        error = error.max(h * delta.abs());
    }
    error
}

/// Force, contact and joint-space dynamics stages at the current (q, q̇).
fn evaluate_forces(plan: &SimPlan, data: &mut SimData, muscle_outputs_are: MuscleOutputs) {
    force_stage::compute(plan, data, muscle_outputs_are);
    contact_stage::compute(plan, data);
    dynamics_stage::compute(plan, data);
}

/// Evaluates every reported quantity (poses, path geometry, muscle, actuator, limit and contact
/// forces) at the current (q, q̇) and muscle and actuator states.
pub(super) fn report(plan: &SimPlan, data: &mut SimData) {
    kinematics_stage::update_from_coordinates(plan, data);
    force_stage::compute(plan, data, MuscleOutputs::Evaluate);
    contact_stage::compute(plan, data);
}

/// Sets the state of `init`, default activations, equilibrium fibre lengths, and the acceleration
/// `a = M⁻¹ f` there.
pub(super) fn reset(
    plan: &SimPlan,
    data: &mut SimData,
    init: &InitialState,
) -> Result<(), SimError> {
    set_initial_coordinates(plan, data, init);
    data.qddot.fill(0.0);
    kinematics_stage::update_from_coordinates(plan, data);
    set_default_activations(plan, data)?;
    evaluate_forces(plan, data, MuscleOutputs::Evaluate);
    let n = plan.dynamics.n_free();
    let js = &mut data.joint_space;
    js.system.copy_from_slice(&js.mass);
    js.solution.copy_from_slice(&js.force);
    cholesky_in_place(&mut js.system, n).map_err(|e| {
        SimError::Model(format!(
            "the mass matrix is singular at the initial state (coordinate `{}`)",
            plan.model.coordinates[plan.dynamics.free_coordinates()[e.row]].name
        ))
    })?;
    cholesky_solve_in_place(&js.system, n, &mut js.solution);
    for (i, &c) in plan.dynamics.free_coordinates().iter().enumerate() {
        data.qddot[c] = js.solution[i];
    }
    data.qdot_half.copy_from_slice(&data.qdot);
    data.halving_hint = 0;
    Ok(())
}

/// Rebuilds `data` from a snapshot of a tfa-backend simulator (see [`super::SimSnapshot`]).
pub(super) fn restore(plan: &SimPlan, data: &mut SimData, snapshot: &SimSnapshot) {
    data.time = snapshot.time;
    data.q.copy_from_slice(&snapshot.coordinates);
    data.qdot.copy_from_slice(&snapshot.speeds);
    data.qddot.copy_from_slice(&snapshot.qddot);
    data.qdot_half.copy_from_slice(&snapshot.qdot_half);
    data.halving_hint = snapshot.halving_hint;
    restore_states(data, snapshot);
    report(plan, data);
}
