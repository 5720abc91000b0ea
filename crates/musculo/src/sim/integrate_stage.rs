//! Stage 4b (tfa backend, the default) — advances the state one substep of h by velocity Verlet in
//! OpenSim's generalized coordinates, with the stiff damping implicit:
//!
//! ```text
//! v½      = v + (h/2) a                       explicit half kick (a = M⁻¹ f of the last solve)
//! q'      = q + h v½                          drift (OpenSim's q̇ = u for every joint here)
//! states  → t + h at q'                       muscle and actuator states (`state_stage`)
//! v_pred  = v½ + (h/2) a                      forces, M, c and D evaluated at (q', v_pred)
//! (M + (h/2) D) δ = (h/2) (f(q', v_pred) − M a)
//! v'      = v_pred + δ,   a' = 2 (v' − v½) / h
//! ```
//!
//! The second half kick solves `v' = v½ + (h/2) M⁻¹ f(q', v')` with f linearised about the prediction:
//! for a pure damper it is the trapezoidal rule (A-stable, so the contact friction and the limit
//! damping on the light prosthetic foot are stable at any substep), for position-dependent forces it is
//! Störmer–Verlet (second order, symplectic). The prediction error is O(h²), so the scheme is second
//! order overall; muscle and actuator activation and fibre length keep their backward-Euler /
//! exact update (`state_stage`), which is first order but on slow states.
//!
//! Every force is a function of the state, so the a' of one substep is the a of the next (one force
//! and mass-matrix evaluation per substep); a control change only changes the activation rates.
//! At the end of each control step the reported quantities are evaluated at the final (q', v')
//! ([`report`]); the integration never reads them, so a restored snapshot continues bit-identically.

use super::data::SimData;
use super::plan::SimPlan;
use super::state_stage::{
    advance_muscle_and_actuator_states, restore_states, set_default_activations,
    set_initial_coordinates,
};
use super::{
    InitialState, SimError, SimSnapshot, contact_stage, dynamics_stage, force_stage,
    kinematics_stage,
};
use crate::dynamics::dense::{cholesky_in_place, cholesky_solve_in_place};

/// Local error measure (rad) a piece of a substep may reach in a coordinate moving into a stiff limit
/// (see [`pieces`]). Chosen on the OpenSim fixtures (`tests/sim_opensim.rs`) at the default 2-ms
/// substeps: 10⁻³ → 0.27° airborne / 1.1 % left impulse, 3·10⁻³ → 0.27° / 1.9 %, 10⁻² → 0.36° / 3.3 %,
/// no splitting → 2.3° / 2.8 %; `tfa bench` (random controls) 6 500, 7 900, 9 900 and 11 800 steps/s
/// (measured before the fibre-step and bias speed-ups; 3·10⁻³ is ≈ 9 000 now).
const LIMIT_IMPACT_TOLERANCE: f64 = 3e-3;

/// Most pieces a substep is split into.
const MAX_PIECES: usize = 16;

/// Into how many equal pieces the next substep is split so that Verlet resolves a fast motion into a
/// stiff coordinate limit (the prosthesis slamming into its stops under full actuator torque).
///
/// Verlet's local error on an oscillation of frequency ω and speed amplitude v is ≈ v·h·(ωh)²/24; with
/// ω² = k / M_cc from each engaged limit's linearised stiffness k and the coordinate's own inertia
/// M_cc, the substep is split into m pieces with v·(h/m)³·ω² ≤ [`LIMIT_IMPACT_TOLERANCE`]. A coordinate
/// resting against its limit (small v) keeps the plain substep. The decision reads only state and the
/// forces evaluated at it, so it is deterministic and survives snapshot/restore.
pub(super) fn pieces(plan: &SimPlan, data: &SimData) -> usize {
    let h = plan.substep();
    let mut worst: f64 = 0.0;
    for (limit, &(stiffness, _, _)) in plan.limits.iter().zip(&data.limit_springs) {
        if stiffness <= 0.0 {
            continue;
        }
        let c = limit.coordinate;
        let inertia = plan
            .dynamics
            .diagonal_inertia(&plan.kinematics, &data.kinematics, c);
        if inertia > 0.0 {
            worst = worst.max(data.qdot[c].abs() * h * h * h * stiffness / inertia);
        }
    }
    let pieces = (worst / LIMIT_IMPACT_TOLERANCE).cbrt().ceil();
    if pieces.is_finite() {
        (pieces as usize).clamp(1, MAX_PIECES)
    } else {
        1
    }
}

/// One substep (or piece of one) of length `h`.
pub(super) fn substep(plan: &SimPlan, data: &mut SimData, h: f64) {
    for &c in plan.dynamics.free_coordinates() {
        let v_half = data.qdot[c] + 0.5 * h * data.qddot[c];
        data.qdot_half[c] = v_half;
        data.q[c] += h * v_half;
        data.qdot[c] = v_half + 0.5 * h * data.qddot[c];
    }
    kinematics_stage::update_from_coordinates(plan, data);
    advance_muscle_and_actuator_states(plan, data, h);
    evaluate_forces(plan, data);
    // (M + (h/2) D) δ = (h/2) (f − M a)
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
    for ((s, m), d) in js.system.iter_mut().zip(&js.mass).zip(&js.damping) {
        *s = m + 0.5 * h * d;
    }
    if cholesky_in_place(&mut js.system, n).is_err() {
        // Singular or non-finite (e.g. the pelvis at its Euler-angle singularity): the state is
        // reported non-finite by `Sim::step`.
        data.q[free[0]] = f64::NAN;
        return;
    }
    cholesky_solve_in_place(&js.system, n, &mut js.solution);
    for (i, &c) in free.iter().enumerate() {
        data.qdot[c] += js.solution[i];
        data.qddot[c] = 2.0 * (data.qdot[c] - data.qdot_half[c]) / h;
    }
}

/// Force, contact and joint-space dynamics stages at the current (q, q̇).
fn evaluate_forces(plan: &SimPlan, data: &mut SimData) {
    force_stage::compute(plan, data);
    contact_stage::compute(plan, data);
    dynamics_stage::compute(plan, data);
}

/// Evaluates every reported quantity (poses, path geometry, muscle, actuator, limit and contact
/// forces) at the current (q, q̇) and muscle and actuator states.
pub(super) fn report(plan: &SimPlan, data: &mut SimData) {
    kinematics_stage::update_from_coordinates(plan, data);
    force_stage::compute(plan, data);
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
    evaluate_forces(plan, data);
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
    Ok(())
}

/// Rebuilds `data` from a snapshot of a tfa-backend simulator (see [`super::SimSnapshot`]).
pub(super) fn restore(plan: &SimPlan, data: &mut SimData, snapshot: &SimSnapshot) {
    data.time = snapshot.time;
    data.q.copy_from_slice(&snapshot.coordinates);
    data.qdot.copy_from_slice(&snapshot.speeds);
    data.qddot.copy_from_slice(&snapshot.qddot);
    data.qdot_half.copy_from_slice(&snapshot.qdot_half);
    restore_states(data, snapshot);
    report(plan, data);
}
