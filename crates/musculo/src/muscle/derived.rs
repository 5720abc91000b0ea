//! Constants derived once per muscle from [`ThelenParams`], after validating them as OpenSim 4.6's
//! `Thelen2003Muscle::extendFinalizeFromProperties` (and its activation and pennation
//! sub-models) do.

use super::curves::{ForceVelocity, PassiveCurve, TendonCurve};
use super::params::ThelenParams;
use super::pennation::Pennation;

/// A [`ThelenParams`] field outside the range OpenSim accepts.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("Thelen2003Muscle property `{field}` = {value}: expected {expected}")]
pub struct ThelenParamError {
    /// Field (OpenSim property) name in snake case.
    pub field: &'static str,
    /// The offending value.
    pub value: f64,
    /// What OpenSim requires.
    pub expected: &'static str,
}

/// Everything the muscle equations need beyond the raw properties, computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenDerived {
    /// Tendon curve constants (exact ε_toe, k_lin).
    pub tendon: TendonCurve,
    /// Passive force–length constants.
    pub passive: PassiveCurve,
    /// Force–velocity shape.
    pub force_velocity: ForceVelocity,
    /// Pennation model constants (parallelogram height, minimum fibre length, …).
    pub pennation: Pennation,
    /// v_max · l₀ᴹ (m/s): converts normalised to SI fibre velocity.
    pub max_fiber_velocity: f64,
    /// 1 / l₀ᴹ (1/m): the fibre step normalises by multiplication (a division per use is the
    /// slowest arithmetic of its residual).
    pub inverse_optimal_fiber_length: f64,
    /// 1 / lₛᵀ (1/m), for the same reason.
    pub inverse_tendon_slack_length: f64,
}

/// A validated Thelen-2003 muscle: its properties and the constants derived from them.
///
/// Build once per muscle (static model); every muscle function takes `&ThelenMuscle`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThelenMuscle {
    /// The OpenSim properties.
    pub params: ThelenParams,
    /// Derived constants.
    pub derived: ThelenDerived,
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), ThelenParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ThelenParamError {
            field,
            value,
            expected,
        })
    }
}

impl ThelenMuscle {
    /// Validate `params` (every check OpenSim makes, plus finiteness and positive F₀, lₛᵀ, v_max)
    /// and derive the constants.
    pub fn new(params: ThelenParams) -> Result<Self, ThelenParamError> {
        let p = &params;
        let sig = super::SIGNIFICANT_REAL;
        check(
            "max_isometric_force",
            p.max_isometric_force,
            p.max_isometric_force > 0.0,
            "> 0 N",
        )?;
        check(
            "optimal_fiber_length",
            p.optimal_fiber_length,
            p.optimal_fiber_length > 0.0,
            "> 0 m",
        )?;
        check(
            "tendon_slack_length",
            p.tendon_slack_length,
            p.tendon_slack_length > 0.0,
            "> 0 m",
        )?;
        check(
            "pennation_angle_at_optimal",
            p.pennation_angle_at_optimal,
            p.pennation_angle_at_optimal >= 0.0
                && p.pennation_angle_at_optimal <= std::f64::consts::FRAC_PI_2 - sig,
            "in [0, pi/2) rad",
        )?;
        check(
            "max_contraction_velocity",
            p.max_contraction_velocity,
            p.max_contraction_velocity > 0.0,
            "> 0 optimal fibre lengths/s",
        )?;
        check(
            "activation_time_constant",
            p.activation_time_constant,
            p.activation_time_constant >= sig,
            "> 0 s",
        )?;
        check(
            "deactivation_time_constant",
            p.deactivation_time_constant,
            p.deactivation_time_constant >= sig,
            "> 0 s",
        )?;
        check(
            "fmax_tendon_strain",
            p.fmax_tendon_strain,
            p.fmax_tendon_strain > 0.0,
            "> 0",
        )?;
        check(
            "fmax_muscle_strain",
            p.fmax_muscle_strain,
            p.fmax_muscle_strain > 0.0,
            "> 0",
        )?;
        check(
            "kshape_active",
            p.kshape_active,
            p.kshape_active > 0.0,
            "> 0",
        )?;
        check(
            "kshape_passive",
            p.kshape_passive,
            p.kshape_passive > 0.0,
            "> 0",
        )?;
        check("af", p.af, p.af > 0.0, "> 0")?;
        check("flen", p.flen, p.flen > 1.0, "> 1")?;
        check(
            "fv_linear_extrap_threshold",
            p.fv_linear_extrap_threshold,
            p.fv_linear_extrap_threshold > 1.0 / p.flen,
            "> 1/flen",
        )?;
        check(
            "maximum_pennation_angle",
            p.maximum_pennation_angle,
            p.maximum_pennation_angle >= 0.0
                && p.maximum_pennation_angle <= std::f64::consts::FRAC_PI_2,
            "in [0, pi/2] rad",
        )?;
        check(
            "minimum_activation",
            p.minimum_activation,
            p.minimum_activation >= 0.01 && p.minimum_activation <= 1.0 - sig,
            "in [0.01, 1) (Thelen2003Muscle requires >= 0.01)",
        )?;
        check(
            "default_activation",
            p.default_activation,
            true,
            "a finite number",
        )?;
        let derived = ThelenDerived {
            tendon: TendonCurve::new(p.fmax_tendon_strain),
            passive: PassiveCurve::new(p.fmax_muscle_strain, p.kshape_passive),
            force_velocity: ForceVelocity::new(p.af, p.flen, p.fv_linear_extrap_threshold),
            pennation: Pennation::new(
                p.optimal_fiber_length,
                p.pennation_angle_at_optimal,
                p.maximum_pennation_angle,
            ),
            max_fiber_velocity: p.max_contraction_velocity * p.optimal_fiber_length,
            inverse_optimal_fiber_length: 1.0 / p.optimal_fiber_length,
            inverse_tendon_slack_length: 1.0 / p.tendon_slack_length,
        };
        Ok(ThelenMuscle { params, derived })
    }

    /// Minimum fibre length lᴹ_min (m).
    pub fn minimum_fiber_length(&self) -> f64 {
        self.derived.pennation.minimum_fiber_length
    }

    /// Activation clamped to [minimum_activation, 1] (OpenSim `clampActivation`).
    pub fn clamp_activation(&self, activation: f64) -> f64 {
        activation.clamp(self.params.minimum_activation, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glut_max() -> ThelenParams {
        ThelenParams {
            max_isometric_force: 3337.583607,
            optimal_fiber_length: 0.157,
            tendon_slack_length: 0.048,
            ..ThelenParams::OPENSIM_DEFAULTS
        }
    }

    #[test]
    fn validates_like_opensim() {
        assert!(ThelenMuscle::new(glut_max()).is_ok());
        let e = ThelenMuscle::new(ThelenParams {
            flen: 1.0,
            ..glut_max()
        })
        .unwrap_err();
        assert_eq!(e.field, "flen");
        assert_eq!(
            e.to_string(),
            "Thelen2003Muscle property `flen` = 1: expected > 1"
        );
        let e = ThelenMuscle::new(ThelenParams {
            minimum_activation: 0.001,
            ..glut_max()
        })
        .unwrap_err();
        assert_eq!(e.field, "minimum_activation");
        let e = ThelenMuscle::new(ThelenParams {
            optimal_fiber_length: f64::NAN,
            ..glut_max()
        })
        .unwrap_err();
        assert_eq!(e.field, "optimal_fiber_length");
        let e = ThelenMuscle::new(ThelenParams {
            fv_linear_extrap_threshold: 0.7,
            ..glut_max()
        })
        .unwrap_err();
        assert_eq!(e.field, "fv_linear_extrap_threshold");
    }
}
