//! Thelen-2003 Hill-type muscle (OpenSim 4.6 `Thelen2003Muscle`) as pure functions.
//!
//! One concern per file:
//! - [`curves`] — force–length, passive, tendon and force–velocity curves with derivatives;
//! - [`pennation`] — constant-thickness pennation and the minimum fibre length;
//! - [`activation`] — first-order activation dynamics and its implicit step;
//! - [`state`] — every quantity OpenSim reports for (a, lᴹ, l^MT, v^MT) → [`MuscleOutputs`];
//! - [`equilibrium`] — OpenSim's initial fibre equilibrium and the implicit fibre-length step.
//!
//! A muscle is a validated [`ThelenMuscle`] (properties + [`ThelenDerived`] constants) built once.
//!
//! Reference: D. G. Thelen, J Biomech Eng 125:70–77 (2003), doi:10.1115/1.1531112; OpenSim 4.6
//! sources `OpenSim/Actuators/Thelen2003Muscle.cpp`, `MuscleFirstOrderActivationDynamicModel.cpp`,
//! `MuscleFixedWidthPennationModel.cpp`. Values are checked against OpenSim 4.6 itself in
//! `crates/musculo/tests/muscle_opensim.rs` (fixture from `tools/opensim_muscle_reference.py`).
//!
//! Departures from OpenSim, each documented in its module: excitation clamped to [a_min, 1]
//! ([`activation`]); the `a·f_L` divisor guarded by [`curves::MIN_ACTIVE_FORCE_NORM`]; backward-Euler
//! fibre integration instead of OpenSim's explicit integrators ([`equilibrium`]).

pub mod activation;
pub mod curves;
mod derived;
pub mod equilibrium;
mod params;
pub mod pennation;
pub mod state;

pub use activation::{activation_derivative, activation_step_implicit, clamp_excitation};
pub use derived::{ThelenDerived, ThelenMuscle, ThelenParamError};
pub use equilibrium::{
    EquilibriumError, EquilibriumStatus, FibreEquilibrium, FibreStepError,
    initial_fibre_equilibrium, integrate_fibre_implicit, integrate_fibre_implicit_from,
};
pub use params::ThelenParams;
pub use state::{MuscleOutputs, fibre_velocity_and_slope, muscle_outputs};

/// `SimTK::SignificantReal` = ε^(7/8) for f64 (≈ 2.0·10⁻¹⁴): OpenSim's "effectively zero".
pub const SIGNIFICANT_REAL: f64 = 2.009_718_347_115_232_2e-14;

/// `SimTK::SqrtEps` = √ε for f64 (≈ 1.49·10⁻⁸).
pub const SQRT_EPS: f64 = 1.490_116_119_384_765_6e-8;

#[cfg(test)]
mod tests {
    #[test]
    fn simtk_constants() {
        assert_eq!(super::SIGNIFICANT_REAL, f64::EPSILON.powf(7.0 / 8.0));
        assert_eq!(super::SQRT_EPS, f64::EPSILON.sqrt());
    }
}
