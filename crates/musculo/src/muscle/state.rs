//! Every muscle quantity OpenSim reports, from the muscle's state (activation, fibre length) and the
//! path's (MTU length, lengthening speed): OpenSim 4.6 `Thelen2003Muscle::calcMuscleLengthInfo`,
//! `calcFiberVelocityInfo` and `calcMuscleDynamicsInfo` in one pure function.
//!
//! The fibre velocity is not a state: with an elastic tendon in equilibrium with the fibre,
//! F₀ (a f_L f_V + f_PE) cos α = F₀ f_T, so the active force a f_L f_V = f_T/cos α − f_PE is known
//! and Thelen's force–velocity curve is inverted for the velocity ([`fibre_velocity_norm`]).
//!
//! As in OpenSim:
//! - the fibre length is clamped to lᴹ_min before anything is computed;
//! - at the minimum length while shortening (ṽ ≤ 0) the fibre state is *clamped*: fibre velocity 0,
//!   f_V = 1, tendon velocity = MTU speed, and active/total fibre force 0 (passive force and tendon
//!   force are still reported);
//! - f_V is reported as (f_T/cos α − f_PE)/(a f_L), not through the inverse curve, so it can be
//!   negative or exceed F_len when the curve is extrapolated.
//!
//! Departure: `a·f_L` in that last division is guarded by [`MIN_ACTIVE_FORCE_NORM`] (see
//! [`super::curves`]).

use super::curves::{
    MIN_ACTIVE_FORCE_NORM, active_force_length_with_derivative, fibre_velocity_norm,
    passive_force_length_with_derivative, tendon_force_with_derivative,
};
use super::derived::ThelenMuscle;

/// Everything OpenSim reports for a Thelen2003Muscle at one state (SI unless `_norm`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MuscleOutputs {
    /// Activation used (clamped to [a_min, 1]).
    pub activation: f64,
    /// Fibre length lᴹ after clamping to lᴹ_min (m).
    pub fibre_length: f64,
    /// lᴹ/l₀ᴹ.
    pub fibre_length_norm: f64,
    /// Fibre length along the tendon lᴹ cos α (m).
    pub fibre_length_along_tendon: f64,
    /// Pennation angle α (rad).
    pub pennation_angle: f64,
    /// cos α.
    pub cos_pennation: f64,
    /// MTU length l^MT (m), as given.
    pub mtu_length: f64,
    /// MTU lengthening speed v^MT (m/s), as given.
    pub mtu_speed: f64,
    /// Tendon length lᵀ (m).
    pub tendon_length: f64,
    /// Tendon strain lᵀ/lₛᵀ − 1.
    pub tendon_strain: f64,
    /// Active force–length multiplier f_L.
    pub active_force_length_multiplier: f64,
    /// Passive force multiplier f_PE.
    pub passive_force_multiplier: f64,
    /// Force–velocity multiplier f_V (OpenSim's equilibrium value, see module doc).
    pub force_velocity_multiplier: f64,
    /// Fibre velocity dlᴹ/dt (m/s; negative when shortening).
    pub fibre_velocity: f64,
    /// Fibre velocity / (v_max l₀ᴹ).
    pub fibre_velocity_norm: f64,
    /// Fibre velocity along the tendon (m/s).
    pub fibre_velocity_along_tendon: f64,
    /// Pennation angular velocity (rad/s).
    pub pennation_angular_velocity: f64,
    /// Tendon velocity (m/s).
    pub tendon_velocity: f64,
    /// Active fibre force F₀ a f_L f_V (N).
    pub active_fibre_force: f64,
    /// Passive fibre force F₀ f_PE (N).
    pub passive_fibre_force: f64,
    /// Fibre force F₀ (a f_L f_V + f_PE) (N).
    pub fibre_force: f64,
    /// Fibre force along the tendon (N).
    pub fibre_force_along_tendon: f64,
    /// Tendon force F₀ f_T (N) — the force the MTU applies to the skeleton.
    pub tendon_force: f64,
    /// Normalised tendon force f_T.
    pub tendon_force_norm: f64,
    /// ∂(fibre force)/∂lᴹ at fixed f_V (N/m; OpenSim `fiberStiffness`).
    pub fibre_stiffness: f64,
    /// ∂(tendon force)/∂lᵀ (N/m; OpenSim `tendonStiffness`).
    pub tendon_stiffness: f64,
    /// Whether the fibre is at lᴹ_min and would shorten (OpenSim's clamped fibre state).
    pub fibre_state_clamped: bool,
}

/// The length-dependent terms shared by [`muscle_outputs`] and [`fibre_velocity_and_slope`] at one
/// (a, lᴹ, l^MT), so that the fibre integrator's last residual can give the muscle's outputs
/// without evaluating the curves again (`crate::sim`'s state stage).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct FibreLengthTerms {
    /// (activation, fibre length, MTU length) as given, before any clamping.
    pub(crate) inputs: [f64; 3],
    a: f64,
    lce: f64,
    lce_norm: f64,
    sin_phi: f64,
    cos_phi: f64,
    /// 1 / cos α (one division shared by the force balance and its slope).
    inv_cos_phi: f64,
    /// dα/dlᴹ (0 where α is capped).
    dphi_dl: f64,
    tl: f64,
    strain: f64,
    fal: f64,
    dfal: f64,
    fpe: f64,
    dfpe: f64,
    fse: f64,
    dfse: f64,
    /// a f_L f_V = f_T / cos α − f_PE.
    a_fal_fv: f64,
    v_norm: f64,
    /// OpenSim's clamped fibre state: at lᴹ_min and shortening.
    clamped: bool,
}

/// The terms of [`FibreLengthTerms`] at (`activation`, `fibre_length`, `mtu_length`).
pub(crate) fn fibre_length_terms(
    muscle: &ThelenMuscle,
    activation: f64,
    fibre_length: f64,
    mtu_length: f64,
) -> FibreLengthTerms {
    let mut terms = FibreLengthTerms::default();
    set_fibre_length_terms(muscle, activation, fibre_length, mtu_length, &mut terms);
    terms
}

/// [`fibre_length_terms`] written into `terms` (the fibre step's residual fills its last terms in
/// place: returned by value they were built elsewhere and copied, a `memcpy` per residual).
pub(crate) fn set_fibre_length_terms(
    muscle: &ThelenMuscle,
    activation: f64,
    fibre_length: f64,
    mtu_length: f64,
    terms: &mut FibreLengthTerms,
) {
    let p = &muscle.params;
    let d = &muscle.derived;
    let pen = &d.pennation;
    let a = muscle.clamp_activation(activation);
    let lce = pen.clamp_fiber_length(fibre_length);
    let lce_norm = lce * d.inverse_optimal_fiber_length;
    let (sin_phi, cos_phi, dphi_dl) = pen.pennation_sin_cos_slope(lce);
    let inv_cos_phi = 1.0 / cos_phi;
    let tl = pen.tendon_length(cos_phi, lce, mtu_length);
    let strain = tl * d.inverse_tendon_slack_length - 1.0;
    let (fal, dfal) = active_force_length_with_derivative(lce_norm, p.kshape_active);
    let (fpe, dfpe) = passive_force_length_with_derivative(lce_norm, &d.passive);
    // Velocity: invert force–velocity at fibre/tendon equilibrium.
    let (fse, dfse) = tendon_force_with_derivative(strain, &d.tendon);
    let a_fal_fv = fse * inv_cos_phi - fpe;
    let v_norm = fibre_velocity_norm(a, fal, a_fal_fv, &d.force_velocity);
    *terms = FibreLengthTerms {
        inputs: [activation, fibre_length, mtu_length],
        a,
        lce,
        lce_norm,
        sin_phi,
        cos_phi,
        inv_cos_phi,
        dphi_dl,
        tl,
        strain,
        fal,
        dfal,
        fpe,
        dfpe,
        fse,
        dfse,
        a_fal_fv,
        v_norm,
        clamped: fibre_length <= pen.minimum_fiber_length && v_norm <= 0.0,
    };
}

/// Evaluate the muscle at (`activation`, `fibre_length`) on a path of length `mtu_length` (m)
/// lengthening at `mtu_speed` (m/s). Pure; never panics; finite for finite inputs with
/// `fibre_length` > 0 or a pennated muscle.
pub fn muscle_outputs(
    muscle: &ThelenMuscle,
    activation: f64,
    fibre_length: f64,
    mtu_length: f64,
    mtu_speed: f64,
) -> MuscleOutputs {
    let terms = fibre_length_terms(muscle, activation, fibre_length, mtu_length);
    muscle_outputs_from_terms(muscle, &terms, mtu_speed)
}

/// [`muscle_outputs`] from the terms at its (activation, fibre length, MTU length).
pub(crate) fn muscle_outputs_from_terms(
    muscle: &ThelenMuscle,
    t: &FibreLengthTerms,
    mtu_speed: f64,
) -> MuscleOutputs {
    let mut outputs = MuscleOutputs::default();
    set_muscle_outputs_from_terms(muscle, t, mtu_speed, &mut outputs);
    outputs
}

/// [`muscle_outputs_from_terms`] written into `outputs` (the state stage's slot for the muscle: no
/// copy of the whole struct per muscle and piece).
pub(crate) fn set_muscle_outputs_from_terms(
    muscle: &ThelenMuscle,
    t: &FibreLengthTerms,
    mtu_speed: f64,
    outputs: &mut MuscleOutputs,
) {
    let p = &muscle.params;
    let d = &muscle.derived;
    let pen = &d.pennation;
    let fiso = p.max_isometric_force;
    let (a, lce, sin_phi, cos_phi) = (t.a, t.lce, t.sin_phi, t.cos_phi);
    let a_fl = (a * t.fal).max(MIN_ACTIVE_FORCE_NORM);
    let mut fv = t.a_fal_fv / a_fl;
    let mut v_norm = t.v_norm;
    let mut v = v_norm * d.max_fiber_velocity;
    let mut dphi = pen.pennation_angular_velocity(sin_phi * t.inv_cos_phi, lce, v);
    let mut v_along = pen.fiber_velocity_along_tendon(lce, v, sin_phi, cos_phi, dphi);
    let mut v_tendon = pen.tendon_velocity(cos_phi, sin_phi, dphi, lce, v, mtu_speed);
    if t.clamped {
        v = 0.0;
        v_along = 0.0;
        v_norm = 0.0;
        dphi = 0.0;
        v_tendon = mtu_speed;
        fv = 1.0;
    }

    // Dynamics info.
    let (active, total, fibre_stiffness, tendon_stiffness) = if t.clamped {
        (0.0, 0.0, 0.0, 0.0)
    } else {
        let active = a * t.fal * fv * fiso;
        let total = (a * t.fal * fv + t.fpe) * fiso;
        let k_fibre = (a * fv * t.dfal + t.dfpe) * fiso * d.inverse_optimal_fiber_length;
        let k_tendon = t.dfse * fiso * d.inverse_tendon_slack_length;
        (active, total, k_fibre, k_tendon)
    };

    *outputs = MuscleOutputs {
        activation: a,
        fibre_length: lce,
        fibre_length_norm: t.lce_norm,
        fibre_length_along_tendon: lce * cos_phi,
        pennation_angle: pen.pennation_angle(lce),
        cos_pennation: cos_phi,
        mtu_length: t.inputs[2],
        mtu_speed,
        tendon_length: t.tl,
        tendon_strain: t.strain,
        active_force_length_multiplier: t.fal,
        passive_force_multiplier: t.fpe,
        force_velocity_multiplier: fv,
        fibre_velocity: v,
        fibre_velocity_norm: v_norm,
        fibre_velocity_along_tendon: v_along,
        pennation_angular_velocity: dphi,
        tendon_velocity: v_tendon,
        active_fibre_force: active,
        passive_fibre_force: t.fpe * fiso,
        fibre_force: total,
        fibre_force_along_tendon: total * cos_phi,
        tendon_force: t.fse * fiso,
        tendon_force_norm: t.fse,
        fibre_stiffness,
        tendon_stiffness,
        fibre_state_clamped: t.clamped,
    };
}

/// Fibre velocity dlᴹ/dt (m/s) alone, with its derivative ∂(dlᴹ/dt)/∂lᴹ (1/s) at fixed
/// (a, l^MT) — what the implicit fibre integrator needs. Same value as
/// [`muscle_outputs`]`.fibre_velocity` (0 in the clamped state, where the derivative is 0 too).
pub fn fibre_velocity_and_slope(
    muscle: &ThelenMuscle,
    activation: f64,
    fibre_length: f64,
    mtu_length: f64,
) -> (f64, f64) {
    let terms = fibre_length_terms(muscle, activation, fibre_length, mtu_length);
    fibre_velocity_and_slope_from_terms(muscle, &terms)
}

/// [`fibre_velocity_and_slope`] from the terms at its (activation, fibre length, MTU length).
pub(crate) fn fibre_velocity_and_slope_from_terms(
    muscle: &ThelenMuscle,
    t: &FibreLengthTerms,
) -> (f64, f64) {
    let d = &muscle.derived;
    if t.clamped {
        return (0.0, 0.0);
    }
    let (a, lce, sin_phi, cos_phi, inv_cos) = (t.a, t.lce, t.sin_phi, t.cos_phi, t.inv_cos_phi);
    let inv_lopt = d.inverse_optimal_fiber_length;
    let fvc = &d.force_velocity;
    // d/dlᴹ of the pieces, written through dα/dlᴹ so the capped case (dα/dlᴹ = 0) falls out:
    // dlᵀ/dlᴹ = −cos α + lᴹ sin α dα/dlᴹ (= −1/cos α uncapped), d(1/cos α)/dlᴹ = sin α/cos²α · dα/dlᴹ.
    let dphi_dl = t.dphi_dl;
    let dtl_dl = -cos_phi + lce * sin_phi * dphi_dl;
    let dinvcos_dl = sin_phi * inv_cos * inv_cos * dphi_dl;
    let dfse_dl = t.dfse * dtl_dl * d.inverse_tendon_slack_length;
    let dfpe_dl = t.dfpe * inv_lopt;
    let df_dl = dfse_dl * inv_cos + t.fse * dinvcos_dl - dfpe_dl;
    let dfal_dl = t.dfal * inv_lopt;
    let f = t.a_fal_fv;
    let (dv_df, dv_dafl) = super::curves::fibre_velocity_norm_derivatives(a, t.fal, f, fvc);
    // a·f_L below the guard is constant, so its derivative is 0 there.
    let dafl_dl = if a * t.fal > MIN_ACTIVE_FORCE_NORM {
        a * dfal_dl
    } else {
        0.0
    };
    let slope = (dv_df * df_dl + dv_dafl * dafl_dl) * d.max_fiber_velocity;
    (t.v_norm * d.max_fiber_velocity, slope)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::muscle::ThelenParams;
    use crate::muscle::curves::tendon_force;

    fn soleus() -> ThelenMuscle {
        ThelenMuscle::new(ThelenParams {
            max_isometric_force: 7924.996721,
            optimal_fiber_length: 0.044,
            tendon_slack_length: 0.244,
            pennation_angle_at_optimal: 0.43633231,
            max_contraction_velocity: 15.0,
            fmax_tendon_strain: 0.1,
            ..ThelenParams::OPENSIM_DEFAULTS
        })
        .unwrap()
    }

    #[test]
    fn isometric_equilibrium_point_has_zero_velocity() {
        // Choose lᴹ = l₀ᴹ and the tendon strain that carries exactly a·F₀·cos α₀: then
        // f_T/cos α − f_PE = a f_L, so the fibre velocity is 0 and f_V = 1.
        let m = soleus();
        let a = 0.5;
        let lce = 0.044;
        let cos0 = m.params.pennation_angle_at_optimal.cos();
        let target = a * cos0;
        // invert the tendon curve by bisection on the strain
        let (mut lo, mut hi) = (0.0, 0.2);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if tendon_force(mid, &m.derived.tendon) < target {
                lo = mid
            } else {
                hi = mid
            }
        }
        let lmt = m.params.tendon_slack_length * (1.0 + lo) + lce * cos0;
        let o = muscle_outputs(&m, a, lce, lmt, 0.3);
        assert!(o.fibre_velocity.abs() < 1e-9, "{}", o.fibre_velocity);
        assert!((o.force_velocity_multiplier - 1.0).abs() < 1e-9);
        assert!((o.fibre_force_along_tendon - o.tendon_force).abs() < 1e-6);
        assert!((o.tendon_force - a * cos0 * m.params.max_isometric_force).abs() < 1e-6);
        // all of the MTU speed goes to the tendon when the fibre is still
        assert!((o.tendon_velocity - 0.3).abs() < 1e-9);
    }

    #[test]
    fn clamped_fibre_state() {
        let m = soleus();
        let lmin = m.minimum_fiber_length();
        // slack MTU, fibre at its minimum: it would shorten, so it is clamped.
        let o = muscle_outputs(&m, 0.5, lmin * 0.5, 0.2, -0.1);
        assert!(o.fibre_state_clamped);
        assert_eq!(o.fibre_length, lmin);
        assert_eq!(o.fibre_velocity, 0.0);
        assert_eq!(o.tendon_velocity, -0.1);
        assert_eq!(o.fibre_force, 0.0);
        assert_eq!(
            fibre_velocity_and_slope(&m, 0.5, lmin * 0.5, 0.2),
            (0.0, 0.0)
        );
    }

    #[test]
    fn slope_matches_finite_differences() {
        let m = soleus();
        for &a in &[0.01, 0.3, 1.0] {
            for &lce_norm in &[0.6, 0.9, 1.1, 1.4] {
                for &strain in &[0.01, 0.05, 0.12] {
                    let lce = lce_norm * 0.044;
                    let cos = m.derived.pennation.pennation_angle(lce).cos();
                    let lmt = 0.244 * (1.0 + strain) + lce * cos;
                    let (v, s) = fibre_velocity_and_slope(&m, a, lce, lmt);
                    let o = muscle_outputs(&m, a, lce, lmt, 0.0);
                    assert!((v - o.fibre_velocity).abs() <= 1e-15 * v.abs().max(1.0));
                    let h = 1e-8;
                    let vp = fibre_velocity_and_slope(&m, a, lce + h, lmt).0;
                    let vm = fibre_velocity_and_slope(&m, a, lce - h, lmt).0;
                    let fd = (vp - vm) / (2.0 * h);
                    assert!(
                        (s - fd).abs() < 1e-4 * s.abs().max(1.0),
                        "a {a} l {lce_norm} e {strain}: {s} vs {fd}"
                    );
                }
            }
        }
    }
}
