//! Thelen-2003 force curves as pure functions, each with its derivative beside it.
//!
//! Reference: D. G. Thelen, "Adjustment of muscle mechanics model parameters to simulate dynamic
//! contractions in older adults", J Biomech Eng 125:70–77 (2003), doi:10.1115/1.1531112, and its
//! OpenSim 4.6 implementation `OpenSim/Actuators/Thelen2003Muscle.cpp` (`calcfal`, `calcfpe`,
//! `calcfse`, `calcdlceN`, `calcDdlceDaFalFv`, `calcfvInv`), whose numbers these functions reproduce.
//!
//! All forces are normalised by the maximum isometric force F₀, fibre lengths by the optimal fibre
//! length l₀ᴹ, tendon lengths by the tendon slack length lₛᵀ, fibre velocities by v_max·l₀ᴹ (so
//! `fibre_velocity_norm` is OpenSim's `normFiberVelocity`, negative when shortening).
//!
//! Where these functions depart from OpenSim:
//! - **Force–velocity with a vanishing active force** (`a·f_L` below [`MIN_ACTIVE_FORCE_NORM`]): OpenSim
//!   divides by `a·f_L` unguarded (its `f_L` is a Gaussian that underflows to 0 only for
//!   |l̃ − 1| > 18, i.e. a fibre 19 optimal lengths long). We clamp `a·f_L` to that epsilon so the
//!   result stays finite; no state reachable in the thesis model comes near it.
//! - Nothing else: branch conditions (`>`/`<=`), the exact toe constants and the linear
//!   extrapolation of the force–velocity curve are OpenSim's.

/// Smallest value of the activation × active-force-length product `a·f_L` used as a divisor in the
/// force–velocity curve (dimensionless). See the module doc.
pub const MIN_ACTIVE_FORCE_NORM: f64 = 1e-12;

// ---------------------------------------------------------------------------------------------
// Active force–length (Thelen 2003, Eq. 5)
// ---------------------------------------------------------------------------------------------

/// Active force–length multiplier f_L(l̃) = exp(−(l̃ − 1)²/γ) (Thelen 2003 Eq. 5; OpenSim `calcfal`).
///
/// `l_fibre_norm` = l̃ = lᴹ/l₀ᴹ (dimensionless); `kshape_active` = γ (`KshapeActive`, default 0.45).
/// Returns a dimensionless multiplier in (0, 1], equal to 1 at l̃ = 1.
pub fn active_force_length(l_fibre_norm: f64, kshape_active: f64) -> f64 {
    let x = l_fibre_norm - 1.0;
    // One division, shared with the derivative (x/γ).
    let x_over_gamma = x / kshape_active;
    (-x * x_over_gamma).exp()
}

/// d f_L / d l̃ = −2 (l̃ − 1)/γ · f_L(l̃) (OpenSim `calcDfalDlceN`), per unit normalised length.
pub fn active_force_length_derivative(l_fibre_norm: f64, kshape_active: f64) -> f64 {
    let x = l_fibre_norm - 1.0;
    let x_over_gamma = x / kshape_active;
    -2.0 * x_over_gamma * (-x * x_over_gamma).exp()
}

/// (f_L, d f_L / d l̃) together, from one exponential: bit-identical to [`active_force_length`] and
/// [`active_force_length_derivative`] (what the muscle stages call at every substep).
pub fn active_force_length_with_derivative(l_fibre_norm: f64, kshape_active: f64) -> (f64, f64) {
    let x = l_fibre_norm - 1.0;
    let x_over_gamma = x / kshape_active;
    let f = (-x * x_over_gamma).exp();
    (f, -2.0 * x_over_gamma * f)
}

// ---------------------------------------------------------------------------------------------
// Passive force–length (Thelen 2003, Eq. 4, OpenSim 4 variant)
// ---------------------------------------------------------------------------------------------

/// Passive fibre force multiplier f_PE(l̃) (Thelen 2003 Eq. 4 as OpenSim 4 `calcfpe` writes it):
///
/// f_PE = (exp(k_PE (l̃ − 1)/ε₀ᴹ) − 1) / (exp(k_PE) − 1) for l̃ > 1, and exactly 0 for l̃ ≤ 1.
///
/// The constants of ε₀ᴹ (`FmaxMuscleStrain`) and k_PE (`KshapePassive`) come in a [`PassiveCurve`].
/// f_PE(1 + ε₀ᴹ) = 1. There is no linear extension: the exponential continues for all l̃ > 1.
/// (The paper's form exp(k_PE(l̃ − 1)/ε₀ᴹ)/exp(k_PE) is shifted in OpenSim 4 so f_PE(1) = 0.)
pub fn passive_force_length(l_fibre_norm: f64, curve: &PassiveCurve) -> f64 {
    if l_fibre_norm > 1.0 {
        ((curve.rate * (l_fibre_norm - 1.0)).exp() - 1.0) * curve.inverse_denominator
    } else {
        0.0
    }
}

/// The passive curve's constants for `FmaxMuscleStrain` ε₀ᴹ and `KshapePassive` k_PE, derived once
/// (exp(k_PE) is a constant of the muscle, not of the evaluation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassiveCurve {
    /// k_PE / ε₀ᴹ: the exponential's rate per unit normalised stretch.
    pub rate: f64,
    /// 1 / (exp(k_PE) − 1).
    pub inverse_denominator: f64,
}

impl PassiveCurve {
    /// The curve of `fmax_muscle_strain` ε₀ᴹ (> 0) and `kshape_passive` k_PE (> 0).
    pub fn new(fmax_muscle_strain: f64, kshape_passive: f64) -> PassiveCurve {
        PassiveCurve {
            rate: kshape_passive / fmax_muscle_strain,
            inverse_denominator: 1.0 / (kshape_passive.exp() - 1.0),
        }
    }
}

/// d f_PE / d l̃ = (k_PE/ε₀ᴹ) exp(k_PE (l̃ − 1)/ε₀ᴹ)/(exp(k_PE) − 1) for l̃ > 1, else 0
/// (OpenSim `calcDfpeDlceN`). The derivative jumps at l̃ = 1 from 0 to (k_PE/ε₀ᴹ)/(exp(k_PE) − 1),
/// as in OpenSim; the force itself is continuous.
pub fn passive_force_length_derivative(l_fibre_norm: f64, curve: &PassiveCurve) -> f64 {
    if l_fibre_norm > 1.0 {
        let e = (curve.rate * (l_fibre_norm - 1.0)).exp();
        curve.rate * e * curve.inverse_denominator
    } else {
        0.0
    }
}

/// (f_PE, d f_PE / d l̃) together, from one exponential: bit-identical to
/// [`passive_force_length`] and [`passive_force_length_derivative`].
pub fn passive_force_length_with_derivative(l_fibre_norm: f64, curve: &PassiveCurve) -> (f64, f64) {
    if l_fibre_norm > 1.0 {
        let e = (curve.rate * (l_fibre_norm - 1.0)).exp();
        (
            (e - 1.0) * curve.inverse_denominator,
            curve.rate * e * curve.inverse_denominator,
        )
    } else {
        (0.0, 0.0)
    }
}

// ---------------------------------------------------------------------------------------------
// Tendon force–strain (Thelen 2003, Eq. 2–3, exact OpenSim toe constants)
// ---------------------------------------------------------------------------------------------

/// The tendon curve's constants, derived once from `FmaxTendonStrain` ε₀ᵀ.
///
/// Thelen (2003) Eq. 2–3 rounds the toe strain to 0.609·ε₀ᵀ; OpenSim's `calcfse` uses the exact
/// values that make the toe and linear pieces meet with continuous slope:
///
/// ε_toe = 99 ε₀ᵀ e³ / (166 e³ − 67),  k_lin = 67 / (100 (ε₀ᵀ − ε_toe)),
///
/// with k_toe = 3 and F_toe = 0.33, so f_T(ε₀ᵀ) = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TendonCurve {
    /// Toe-region exponential shape k_toe (dimensionless), 3.
    pub k_toe: f64,
    /// Normalised force at the end of the toe region F_toe, 0.33.
    pub f_toe: f64,
    /// Strain at the end of the toe region ε_toe (dimensionless).
    pub e_toe: f64,
    /// Slope of the linear region k_lin (normalised force per unit strain).
    pub k_lin: f64,
    /// F_toe / (exp(k_toe) − 1): the toe region's scale, a constant of the curve (not an
    /// exponential per evaluation).
    pub toe_scale: f64,
    /// k_toe / ε_toe: the toe region's exponential rate per unit strain.
    pub toe_rate: f64,
}

impl TendonCurve {
    /// The curve for `FmaxTendonStrain` = `fmax_tendon_strain` (must be > 0).
    pub fn new(fmax_tendon_strain: f64) -> Self {
        let e0 = fmax_tendon_strain;
        let e3 = 3.0_f64.exp();
        let e_toe = 99.0 * e0 * e3 / (166.0 * e3 - 67.0);
        let k_lin = 67.0 / (100.0 * (e0 - e_toe));
        let (k_toe, f_toe) = (3.0, 0.33);
        TendonCurve {
            k_toe,
            f_toe,
            e_toe,
            k_lin,
            toe_scale: f_toe / (k_toe.exp() - 1.0),
            toe_rate: k_toe / e_toe,
        }
    }
}

/// Normalised tendon force f_T(ε) (Thelen 2003 Eq. 2–3; OpenSim `calcfse`), ε = lᵀ/lₛᵀ − 1:
///
/// f_T = F_toe (exp(k_toe ε/ε_toe) − 1)/(exp(k_toe) − 1) for 0 < ε ≤ ε_toe,
/// f_T = k_lin (ε − ε_toe) + F_toe for ε > ε_toe, and 0 for ε ≤ 0 (slack tendon).
pub fn tendon_force(strain: f64, curve: &TendonCurve) -> f64 {
    if strain > curve.e_toe {
        curve.k_lin * (strain - curve.e_toe) + curve.f_toe
    } else if strain > 0.0 {
        curve.toe_scale * ((curve.toe_rate * strain).exp() - 1.0)
    } else {
        0.0
    }
}

/// d f_T / d ε (OpenSim `calcDfseDtlN`; per unit strain, equal to d f_T/d(lᵀ/lₛᵀ)).
pub fn tendon_force_derivative(strain: f64, curve: &TendonCurve) -> f64 {
    if strain > curve.e_toe {
        curve.k_lin
    } else if strain > 0.0 {
        curve.toe_scale * curve.toe_rate * (curve.toe_rate * strain).exp()
    } else {
        0.0
    }
}

/// (f_T, d f_T / d ε) together, from one exponential: bit-identical to
/// [`tendon_force`] and [`tendon_force_derivative`].
pub fn tendon_force_with_derivative(strain: f64, curve: &TendonCurve) -> (f64, f64) {
    if strain > curve.e_toe {
        (
            curve.k_lin * (strain - curve.e_toe) + curve.f_toe,
            curve.k_lin,
        )
    } else if strain > 0.0 {
        let e = (curve.toe_rate * strain).exp();
        (
            curve.toe_scale * (e - 1.0),
            curve.toe_scale * curve.toe_rate * e,
        )
    } else {
        (0.0, 0.0)
    }
}

// ---------------------------------------------------------------------------------------------
// Force–velocity (Thelen 2003, Eq. 6–7), inverted for velocity
// ---------------------------------------------------------------------------------------------

/// Shape properties of Thelen's force–velocity curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceVelocity {
    /// `Af` (dimensionless), default 0.25.
    pub af: f64,
    /// `Flen`: maximum normalised lengthening force (dimensionless, > 1), default 1.4.
    pub flen: f64,
    /// `fv_linear_extrap_threshold` (dimensionless, > 1/Flen), default 0.95.
    pub fv_linear_extrap_threshold: f64,
    /// 1/Af, kept so that Eq. 7 needs no division by a property ([`ForceVelocity::new`]).
    pub inverse_af: f64,
    /// (2 + 2/Af)/(Flen − 1): minus the slope of the eccentric Eq. 7 denominator in F.
    pub eccentric_slope: f64,
}

impl ForceVelocity {
    /// The curve of the properties `af`, `flen` and `fv_linear_extrap_threshold`, with its derived
    /// constants.
    pub const fn new(af: f64, flen: f64, fv_linear_extrap_threshold: f64) -> ForceVelocity {
        ForceVelocity {
            af,
            flen,
            fv_linear_extrap_threshold,
            inverse_af: 1.0 / af,
            eccentric_slope: (2.0 + 2.0 / af) / (flen - 1.0),
        }
    }
}

/// The Eq. 7 denominator b and its derivative db/dF at the normalised active fibre force `f`
/// (`a_fl` = a·f_L), concentric branch for f ≤ a·f_L, eccentric otherwise.
fn eq7_denominator(a_fl: f64, f: f64, fv: &ForceVelocity) -> (f64, f64) {
    if f <= a_fl {
        (a_fl + f * fv.inverse_af, fv.inverse_af)
    } else {
        (
            fv.eccentric_slope * (a_fl * fv.flen - f),
            -fv.eccentric_slope,
        )
    }
}

/// Where the curve is evaluated: the force itself inside Thelen's valid range, or the force at the
/// edge of the range (F = 0 concentrically, F = threshold·Flen·a·f_L eccentrically) from which
/// OpenSim extrapolates linearly.
fn evaluation_force(a_fl: f64, f: f64, fv: &ForceVelocity) -> (f64, bool) {
    let f_asy_e = a_fl * fv.flen;
    if f > 0.0 && f < f_asy_e * fv.fv_linear_extrap_threshold {
        (f, false)
    } else if f <= 0.0 {
        (0.0, true)
    } else {
        (fv.fv_linear_extrap_threshold * f_asy_e, true)
    }
}

/// Normalised fibre velocity from the normalised active fibre force (Thelen 2003 Eq. 6–7 solved
/// for velocity; OpenSim `calcdlceN`).
///
/// Inputs: `activation` a (already clamped to [a_min, 1]), `active_force_length` f_L, and
/// `active_force_norm` F = a·f_L·f_V (the active fibre force over F₀). Returns
/// ṽ = (0.25 + 0.75a)(F − a f_L)/b in units of v_max·l₀ᴹ, with b from Eq. 7
/// (b = a f_L + F/A_f concentric; b = (2 + 2/A_f)(a f_L F_len − F)/(F_len − 1) eccentric).
///
/// For F ≤ 0 and for F ≥ threshold·F_len·a·f_L OpenSim extrapolates the curve linearly from the
/// edge of that range with the slope there; so does this function. `a·f_L` is clamped to
/// [`MIN_ACTIVE_FORCE_NORM`].
pub fn fibre_velocity_norm(
    activation: f64,
    active_force_length: f64,
    active_force_norm: f64,
    fv: &ForceVelocity,
) -> f64 {
    let a_fl = (activation * active_force_length).max(MIN_ACTIVE_FORCE_NORM);
    let k = 0.25 + 0.75 * activation;
    let f = active_force_norm;
    let (f0, extrapolated) = evaluation_force(a_fl, f, fv);
    let (b, db) = eq7_denominator(a_fl, f0, fv);
    let inverse_b = 1.0 / b;
    let v0 = k * (f0 - a_fl) * inverse_b;
    if extrapolated {
        let slope = k * inverse_b * (1.0 - (f0 - a_fl) * inverse_b * db);
        v0 + slope * (f - f0)
    } else {
        v0
    }
}

/// ∂ṽ/∂F of [`fibre_velocity_norm`] (OpenSim `calcDdlceDaFalFv`), > 0 everywhere: the slope at F
/// inside the valid range, the constant extrapolation slope outside it.
pub fn fibre_velocity_norm_derivative(
    activation: f64,
    active_force_length: f64,
    active_force_norm: f64,
    fv: &ForceVelocity,
) -> f64 {
    let a_fl = (activation * active_force_length).max(MIN_ACTIVE_FORCE_NORM);
    let k = 0.25 + 0.75 * activation;
    let (f0, _) = evaluation_force(a_fl, active_force_norm, fv);
    let (b, db) = eq7_denominator(a_fl, f0, fv);
    let inverse_b = 1.0 / b;
    k * inverse_b * (1.0 - (f0 - a_fl) * inverse_b * db)
}

/// ∂ṽ/∂(a·f_L) of [`fibre_velocity_norm`] at fixed F and a in the (0.25 + 0.75a) factor.
///
/// Every branch of ṽ (including both extrapolations, whose edges scale with a·f_L) is homogeneous
/// of degree 0 in (F, a·f_L), so Euler's theorem gives ∂ṽ/∂(a f_L) = −(F/(a f_L)) ∂ṽ/∂F exactly.
pub fn fibre_velocity_norm_derivative_afl(
    activation: f64,
    active_force_length: f64,
    active_force_norm: f64,
    fv: &ForceVelocity,
) -> f64 {
    let a_fl = (activation * active_force_length).max(MIN_ACTIVE_FORCE_NORM);
    -(active_force_norm / a_fl)
        * fibre_velocity_norm_derivative(activation, active_force_length, active_force_norm, fv)
}

/// ([`fibre_velocity_norm_derivative`], [`fibre_velocity_norm_derivative_afl`]) from one
/// evaluation of the slope (bit-identical to the two; the fibre step needs both at every residual).
pub fn fibre_velocity_norm_derivatives(
    activation: f64,
    active_force_length: f64,
    active_force_norm: f64,
    fv: &ForceVelocity,
) -> (f64, f64) {
    let a_fl = (activation * active_force_length).max(MIN_ACTIVE_FORCE_NORM);
    let dv_df =
        fibre_velocity_norm_derivative(activation, active_force_length, active_force_norm, fv);
    (dv_df, -(active_force_norm / a_fl) * dv_df)
}

/// Why [`force_velocity_multiplier_newton`] gave no answer.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error(
    "force-velocity inverse did not converge: velocity residual {residual} after {iterations} Newton steps"
)]
pub struct ForceVelocityNotConverged {
    /// |ṽ(F) − ṽ_target| at the last iterate.
    pub residual: f64,
    /// Newton steps taken.
    pub iterations: usize,
}

/// Force–velocity multiplier f_V for a given normalised fibre velocity, found as OpenSim's
/// `calcfvInv` finds it: Newton's method on [`fibre_velocity_norm`] in F = a f_L f_V, starting at
/// f_V = 1, stopping when |ṽ(F) − ṽ| < `tolerance` (in normalised velocity units; OpenSim passes the
/// equilibrium force tolerance here), at most `max_iterations` steps; the result is
/// max(0, F/(a f_L)). Used only by the OpenSim-style equilibrium ([`super::equilibrium`]).
pub fn force_velocity_multiplier_newton(
    activation: f64,
    active_force_length: f64,
    fibre_velocity_norm_target: f64,
    fv: &ForceVelocity,
    tolerance: f64,
    max_iterations: usize,
) -> Result<f64, ForceVelocityNotConverged> {
    let a_fl = (activation * active_force_length).max(MIN_ACTIVE_FORCE_NORM);
    let mut f = a_fl;
    let mut err = 1.0_f64;
    let mut iterations = 0;
    while err.abs() >= tolerance && iterations < max_iterations {
        err = fibre_velocity_norm(activation, active_force_length, f, fv)
            - fibre_velocity_norm_target;
        let slope = fibre_velocity_norm_derivative(activation, active_force_length, f, fv);
        if slope.abs() > crate::muscle::SIGNIFICANT_REAL {
            f -= err / slope;
        }
        iterations += 1;
    }
    if err.abs() < tolerance {
        Ok((f / a_fl).max(0.0))
    } else {
        Err(ForceVelocityNotConverged {
            residual: err.abs(),
            iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FV: ForceVelocity = ForceVelocity::new(0.25, 1.4, 0.95);

    fn fd(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    #[test]
    fn active_force_length_hand_values() {
        // f_L(1) = 1; f_L(1.5) = exp(-0.25/0.45) = exp(-0.5555…) = 0.573753420737433.
        assert_eq!(active_force_length(1.0, 0.45), 1.0);
        assert!((active_force_length(1.5, 0.45) - 0.573_753_420_737_433).abs() < 1e-15);
        // symmetric: f_L(0.5) = f_L(1.5)
        assert!((active_force_length(0.5, 0.45) - active_force_length(1.5, 0.45)).abs() < 1e-16);
        for &l in &[0.4, 0.8, 1.0, 1.3, 1.7] {
            let d = fd(|x| active_force_length(x, 0.45), l, 1e-6);
            assert!(
                (active_force_length_derivative(l, 0.45) - d).abs() < 1e-8,
                "l = {l}"
            );
        }
    }

    #[test]
    fn fused_curves_equal_the_separate_ones_bit_for_bit() {
        let tendon = TendonCurve::new(0.033);
        for k in 0..=400 {
            let l = 0.3 + 0.004 * k as f64;
            let (f, df) = active_force_length_with_derivative(l, 0.45);
            assert_eq!(
                f.to_bits(),
                active_force_length(l, 0.45).to_bits(),
                "f_L({l})"
            );
            assert_eq!(
                df.to_bits(),
                active_force_length_derivative(l, 0.45).to_bits()
            );
            let passive = PassiveCurve::new(0.6, 4.0);
            let (f, df) = passive_force_length_with_derivative(l, &passive);
            assert_eq!(
                f.to_bits(),
                passive_force_length(l, &passive).to_bits(),
                "f_PE({l})"
            );
            assert_eq!(
                df.to_bits(),
                passive_force_length_derivative(l, &passive).to_bits()
            );
            let strain = -0.01 + 0.0002 * k as f64;
            let (f, df) = tendon_force_with_derivative(strain, &tendon);
            assert_eq!(
                f.to_bits(),
                tendon_force(strain, &tendon).to_bits(),
                "f_T({strain})"
            );
            assert_eq!(
                df.to_bits(),
                tendon_force_derivative(strain, &tendon).to_bits()
            );
        }
    }

    #[test]
    fn passive_force_length_hand_values() {
        let c = PassiveCurve::new(0.6, 5.0);
        // f_PE(1.6) with ε0 = 0.6, k = 5: (e^5 − 1)/(e^5 − 1) = 1.
        assert!((passive_force_length(1.6, &c) - 1.0).abs() < 1e-15);
        // f_PE(1.3) = (e^2.5 − 1)/(e^5 − 1) = 11.182493960703473/147.4131591025766 = 0.0758582…
        let expected = (2.5_f64.exp() - 1.0) / (5.0_f64.exp() - 1.0);
        assert!((passive_force_length(1.3, &c) - expected).abs() < 1e-16);
        assert!((expected - 0.075_858_180_021_243_54).abs() < 1e-15);
        // zero at and below l̃ = 1, continuous there.
        assert_eq!(passive_force_length(1.0, &c), 0.0);
        assert_eq!(passive_force_length(0.7, &c), 0.0);
        assert!(passive_force_length(1.0 + 1e-9, &c) < 1e-9);
        for &l in &[1.05, 1.3, 1.8] {
            let d = fd(|x| passive_force_length(x, &c), l, 1e-6);
            assert!((passive_force_length_derivative(l, &c) - d).abs() < 1e-6 * d.max(1.0));
        }
        assert_eq!(passive_force_length_derivative(0.9, &c), 0.0);
    }

    #[test]
    fn tendon_curve_constants_and_values() {
        // ε0 = 0.04: ε_toe = 99·0.04·e³/(166e³ − 67) = 79.5390…/3267.2316… = 0.024344…;
        // k_lin = 0.67/(0.04 − ε_toe) = 42.7959…  (paper: 0.609·ε0 = 0.02436, k_lin ≈ 1.712/ε0 = 42.8).
        let c = TendonCurve::new(0.04);
        let e3 = 3.0_f64.exp();
        assert!((c.e_toe - 99.0 * 0.04 * e3 / (166.0 * e3 - 67.0)).abs() < 1e-18);
        assert!((c.e_toe - 0.024_344_7).abs() < 1e-6);
        assert!((c.k_lin - 42.795_9).abs() < 1e-3);
        // f_T(ε0) = 1 exactly (up to rounding) and f_T(ε_toe) = F_toe from both sides.
        assert!((tendon_force(0.04, &c) - 1.0).abs() < 1e-14);
        let below = tendon_force(c.e_toe, &c);
        let above = c.k_lin * 0.0 + c.f_toe;
        assert!((below - above).abs() < 1e-15);
        assert!((tendon_force(c.e_toe + 1e-12, &c) - 0.33).abs() < 1e-10);
        // slope continuous at ε_toe: F_toe k_toe/(ε_toe (e³ − 1)) · e³ = k_lin.
        let toe_slope = tendon_force_derivative(c.e_toe, &c);
        assert!((toe_slope - c.k_lin).abs() < 1e-9 * c.k_lin);
        assert_eq!(tendon_force(0.0, &c), 0.0);
        assert_eq!(tendon_force(-0.01, &c), 0.0);
        for &e in &[0.005, 0.02, 0.03, 0.06] {
            let d = fd(|x| tendon_force(x, &c), e, 1e-7);
            assert!(
                (tendon_force_derivative(e, &c) - d).abs() < 1e-5 * d.max(1.0),
                "ε = {e}"
            );
        }
    }

    #[test]
    fn force_velocity_hand_values() {
        // Isometric: F = a f_L gives ṽ = 0.
        assert_eq!(fibre_velocity_norm(0.5, 1.0, 0.5, &FV), 0.0);
        // a = 1, f_L = 1, F = 0.5 (concentric): b = 1 + 0.5/0.25 = 3; ṽ = 1·(0.5 − 1)/3 = −1/6.
        assert!((fibre_velocity_norm(1.0, 1.0, 0.5, &FV) + 1.0 / 6.0).abs() < 1e-15);
        // a = 1, f_L = 1, F = 1.2 (eccentric): b = 10·(1.4 − 1.2)/0.4 = 5; ṽ = 0.2/5 = 0.04.
        assert!((fibre_velocity_norm(1.0, 1.0, 1.2, &FV) - 0.04).abs() < 1e-15);
        // F = 0 at a = 1: edge of the concentric range, ṽ = −1 (maximum shortening velocity).
        assert!((fibre_velocity_norm(1.0, 1.0, 0.0, &FV) + 1.0).abs() < 1e-15);
        // F < 0: linear extrapolation with slope k/b − k(0 − 1)/b²·(1/Af) at F0 = 0, b = 1:
        // slope = 1 + 4 = 5; ṽ(−0.1) = −1 − 0.5 = −1.5.
        assert!((fibre_velocity_norm(1.0, 1.0, -0.1, &FV) + 1.5).abs() < 1e-14);
        // Eccentric extrapolation beyond F0 = 0.95·1.4 = 1.33: b0 = 10·0.07/0.4 = 1.75,
        // ṽ0 = 0.33/1.75 = 0.188571…, slope = 1/1.75 + 0.33/1.75²·25 = 3.265306…
        let v0 = 0.33 / 1.75;
        let slope = 1.0 / 1.75 + 0.33 / (1.75 * 1.75) * 25.0;
        assert!((fibre_velocity_norm(1.0, 1.0, 1.5, &FV) - (v0 + slope * 0.17)).abs() < 1e-13);
    }

    #[test]
    fn force_velocity_continuity_and_derivatives() {
        for &a in &[0.01, 0.2, 1.0] {
            for &fl in &[0.3, 1.0] {
                let afl = a * fl;
                let edge = 0.95 * 1.4 * afl;
                // continuity at the branch points F = 0, F = a f_L, F = edge.
                for &x in &[0.0, afl, edge] {
                    let lo = fibre_velocity_norm(a, fl, x - 1e-10 * afl, &FV);
                    let hi = fibre_velocity_norm(a, fl, x + 1e-10 * afl, &FV);
                    assert!((lo - hi).abs() < 1e-7, "a {a} fl {fl} x {x}: {lo} vs {hi}");
                }
                // derivatives against central differences, away from the branch points.
                for &r in &[-0.5, 0.3, 0.8, 1.1, 1.3, 2.0] {
                    let f = r * afl;
                    let h = 1e-6 * afl;
                    let d = fd(|x| fibre_velocity_norm(a, fl, x, &FV), f, h);
                    let an = fibre_velocity_norm_derivative(a, fl, f, &FV);
                    assert!(
                        (an - d).abs() < 1e-5 * an.abs(),
                        "dF a {a} fl {fl} r {r}: {an} vs {d}"
                    );
                    let d_afl = fd(|y| fibre_velocity_norm(a, y / a, f, &FV), afl, h);
                    let an_afl = fibre_velocity_norm_derivative_afl(a, fl, f, &FV);
                    let both = fibre_velocity_norm_derivatives(a, fl, f, &FV);
                    assert_eq!(
                        (both.0.to_bits(), both.1.to_bits()),
                        (an.to_bits(), an_afl.to_bits()),
                        "a {a}, fl {fl}, F {f}"
                    );
                    assert!(
                        (an_afl - d_afl).abs() < 1e-5 * an_afl.abs().max(1e-3),
                        "dA a {a} fl {fl} r {r}: {an_afl} vs {d_afl}"
                    );
                }
            }
        }
    }

    #[test]
    fn force_velocity_newton_inverts_the_curve() {
        for &v in &[-1.2, -0.5, 0.0, 0.1, 0.3] {
            let fv = force_velocity_multiplier_newton(0.5, 0.8, v, &FV, 1e-12, 100).unwrap();
            let back = fibre_velocity_norm(0.5, 0.8, 0.5 * 0.8 * fv, &FV);
            if v >= -(0.25 + 0.75 * 0.5) {
                assert!((back - v).abs() < 1e-11, "v {v}: {back}");
            } else {
                // beyond maximum shortening the force is negative and clamped to f_V = 0
                assert_eq!(fv, 0.0);
            }
        }
        let err = force_velocity_multiplier_newton(0.5, 0.8, 0.1, &FV, 1e-12, 0).unwrap_err();
        assert_eq!(err.iterations, 0);
    }
}
