//! Stage 1 of a frame — reads a muscle's MTU length and lengthening speed; writes its rigid-tendon
//! force capacity (the force per unit activation along the tendon) and its passive force along the
//! tendon.
//!
//! Rigid tendon (OpenSim SO's `use_muscle_physiology`): the tendon is at slack length lₛᵀ, so the
//! fibre's projection on the tendon is l^MT − lₛᵀ, the fibre length lᴹ = √(h² + (l^MT − lₛᵀ)²)
//! (constant-height pennation, clamped at lᴹ_min; [`crate::muscle::pennation::Pennation::fiber_length`]),
//! cos α = (l^MT − lₛᵀ)/lᴹ, and the fibre velocity vᴹ = cos α · l̇^MT. Then
//!
//! ```text
//! capacity = F₀ · f_L(lᴹ/l₀ᴹ) · f_V(vᴹ/(v_max l₀ᴹ)) · cos α        (N per unit activation)
//! passive  = F₀ · f_PE(lᴹ/l₀ᴹ) · cos α                              (N)
//! ```
//!
//! with Thelen 2003's curves (doi:10.1115/1.1531112, Eqs. 1–7: [`crate::muscle::curves`]); f_V is the
//! forward force–velocity multiplier at full activation, found as OpenSim's `calcfvInv` finds it
//! ([`crate::muscle::curves::force_velocity_multiplier_newton`]). This is OpenSim's
//! `Muscle::calcInextensibleTendonActiveFiberForce(s, 1.0)` (opensim-core
//! `OpenSim/Simulation/Model/Muscle.cpp`) evaluated on a rigid tendon.
//!
//! Note: OpenSim's base implementation reads the fibre length and velocity from the muscle's cached
//! length/velocity info; tfa always computes them on the rigid tendon, from the path alone. On the
//! imitation data this reproduces OpenSim 4.6's SO activations to < 1e-4 RMS per muscle
//! (`tests/static_opt_opensim.rs`). Also OpenSim's SO ignores the passive fibre force (the actuator's force is overridden
//! by a·capacity); tfa leaves it out too unless [`super::StaticOptConfig::passive_fibre_force`] is
//! set (the issue asked for it, but with a rigid tendon it is overstated: on the imitation data it
//! raises tib_ant_r from 0.03 to 0.23 at the first frame, against OpenSim's 0.03).

use crate::muscle::ThelenMuscle;
use crate::muscle::curves::{
    active_force_length, force_velocity_multiplier_newton, passive_force_length,
};

/// |ṽ(F) − ṽ| tolerance of the force–velocity inversion (normalised velocity units).
const FV_TOLERANCE: f64 = 1e-12;
/// Newton steps allowed in the force–velocity inversion.
const FV_MAX_ITERATIONS: usize = 100;

/// A muscle's rigid-tendon force capacity and passive force at one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MuscleCapacity {
    /// Force along the tendon per unit activation (N).
    pub capacity: f64,
    /// Passive fibre force along the tendon (N).
    pub passive: f64,
    /// Normalised fibre length lᴹ/l₀ᴹ.
    pub fibre_length_norm: f64,
    /// Normalised fibre velocity vᴹ/(v_max l₀ᴹ).
    pub fibre_velocity_norm: f64,
}

/// Capacity of `muscle` on a path of length `mtu_length` (m) lengthening at `mtu_speed` (m/s).
/// Pure; a force–velocity inversion that does not converge falls back to f_V from the last Newton
/// iterate's bracket end (f_V = 0 for fast shortening, the curve's asymptote).
pub fn muscle_capacity(muscle: &ThelenMuscle, mtu_length: f64, mtu_speed: f64) -> MuscleCapacity {
    let p = &muscle.params;
    let pen = &muscle.derived.pennation;
    let lce = pen.fiber_length(mtu_length, p.tendon_slack_length);
    let along = (mtu_length - p.tendon_slack_length).max(pen.minimum_fiber_length_along_tendon);
    let cos_alpha = if pen.is_pennated() {
        (along / lce).min(1.0)
    } else {
        1.0
    };
    let l_norm = lce / p.optimal_fiber_length;
    let v_norm = cos_alpha * mtu_speed / muscle.derived.max_fiber_velocity;
    let fal = active_force_length(l_norm, p.kshape_active);
    let fpe = passive_force_length(l_norm, &muscle.derived.passive);
    let fv = force_velocity_multiplier_newton(
        1.0,
        fal,
        v_norm,
        &muscle.derived.force_velocity,
        FV_TOLERANCE,
        FV_MAX_ITERATIONS,
    )
    .unwrap_or(if v_norm < 0.0 { 0.0 } else { p.flen });
    MuscleCapacity {
        capacity: p.max_isometric_force * fal * fv * cos_alpha,
        passive: p.max_isometric_force * fpe * cos_alpha,
        fibre_length_norm: l_norm,
        fibre_velocity_norm: v_norm,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vasti() -> ThelenMuscle {
        let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let model = crate::Model::load(repo.join("models/tfa_amputee")).unwrap();
        let mut params = model.muscles[model.muscle_index("vasti_r").unwrap()].params;
        params.max_isometric_force = 5000.0;
        params.optimal_fiber_length = 0.107;
        params.tendon_slack_length = 0.116;
        params.pennation_angle_at_optimal = 0.0523599;
        ThelenMuscle::new(params).unwrap()
    }

    /// At l^MT = lₛᵀ + l₀ᴹ cos α₀ and zero speed the fibre is at optimal length: capacity = F₀ cos α₀.
    #[test]
    fn isometric_at_optimal_length_gives_f0_cos_alpha0() {
        let m = vasti();
        let a0: f64 = 0.0523599;
        let c = muscle_capacity(&m, 0.116 + 0.107 * a0.cos(), 0.0);
        assert!((c.fibre_length_norm - 1.0).abs() < 1e-12);
        assert!(
            (c.capacity - 5000.0 * a0.cos()).abs() < 1e-6,
            "{}",
            c.capacity
        );
    }

    /// Shortening lowers and lengthening raises the capacity (Thelen Eq. 6–7), monotonically.
    #[test]
    fn force_velocity_orders_capacity() {
        let m = vasti();
        let l = 0.116 + 0.1;
        let slow = muscle_capacity(&m, l, -0.1).capacity;
        let fast = muscle_capacity(&m, l, -0.5).capacity;
        let iso = muscle_capacity(&m, l, 0.0).capacity;
        let ecc = muscle_capacity(&m, l, 0.3).capacity;
        assert!(
            fast < slow && slow < iso && iso < ecc,
            "{fast} {slow} {iso} {ecc}"
        );
    }
}
