//! Constant-thickness ("fixed width") pennation, as OpenSim 4.6
//! `OpenSim/Actuators/MuscleFixedWidthPennationModel.cpp`.
//!
//! The fibre and its projection on the tendon form a parallelogram of constant height
//! h = l₀ᴹ sin α₀, so sin α = h/lᴹ. The pennation angle is capped at `maximum_pennation_angle`
//! α_max (default acos 0.1 = 84.26°), which sets the minimum fibre length
//! lᴹ_min = h / sin α_max. Muscles with α₀ ≤ ε (OpenSim: `SimTK::Eps`) have α ≡ 0; for them
//! lᴹ_min = h/sin α_max = 0 (OpenSim's `m_minimumFiberLength` with α_max > 0).
//!
//! Departures from OpenSim: none. (OpenSim's degenerate α_max = 0 case, lᴹ_min = 0.01 l₀ᴹ, is kept.)

/// `SimTK::Eps` (f64 machine epsilon): α₀ at or below it means an unpennated muscle.
pub const PENNATION_EPS: f64 = f64::EPSILON;

/// The pennation model's constants, computed once per muscle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pennation {
    /// Optimal fibre length l₀ᴹ (m).
    pub optimal_fiber_length: f64,
    /// Pennation angle at optimal fibre length α₀ (rad).
    pub pennation_angle_at_optimal: f64,
    /// Maximum pennation angle α_max (rad).
    pub maximum_pennation_angle: f64,
    /// Parallelogram height h = l₀ᴹ sin α₀ (m).
    pub parallelogram_height: f64,
    /// sin α_max.
    pub maximum_sin_pennation: f64,
    /// Minimum fibre length lᴹ_min = h / sin α_max (m); 0.01 l₀ᴹ if α_max = 0.
    pub minimum_fiber_length: f64,
    /// Minimum fibre length along the tendon lᴹ_min cos α_max (m).
    pub minimum_fiber_length_along_tendon: f64,
}

impl Pennation {
    /// Constants for a muscle with these properties (validated by the caller:
    /// l₀ᴹ > 0, 0 ≤ α₀ < π/2, 0 ≤ α_max ≤ π/2).
    pub fn new(
        optimal_fiber_length: f64,
        pennation_angle_at_optimal: f64,
        maximum_pennation_angle: f64,
    ) -> Self {
        let parallelogram_height = optimal_fiber_length * pennation_angle_at_optimal.sin();
        let maximum_sin_pennation = maximum_pennation_angle.sin();
        let minimum_fiber_length = if maximum_pennation_angle > crate::muscle::SIGNIFICANT_REAL {
            parallelogram_height / maximum_sin_pennation
        } else {
            optimal_fiber_length * 0.01
        };
        Pennation {
            optimal_fiber_length,
            pennation_angle_at_optimal,
            maximum_pennation_angle,
            parallelogram_height,
            maximum_sin_pennation,
            minimum_fiber_length,
            minimum_fiber_length_along_tendon: minimum_fiber_length * maximum_pennation_angle.cos(),
        }
    }

    /// Whether the muscle is pennated at all (α₀ > [`PENNATION_EPS`]).
    pub fn is_pennated(&self) -> bool {
        self.pennation_angle_at_optimal > PENNATION_EPS
    }

    /// max(lᴹ_min, lᴹ) (m) — OpenSim `clampFiberLength`.
    pub fn clamp_fiber_length(&self, fiber_length: f64) -> f64 {
        self.minimum_fiber_length.max(fiber_length)
    }

    /// Pennation angle α(lᴹ) = asin(h/lᴹ), α_max at or below lᴹ_min or when h/lᴹ ≥ sin α_max,
    /// 0 for an unpennated muscle (rad) — OpenSim `calcPennationAngle`.
    pub fn pennation_angle(&self, fiber_length: f64) -> f64 {
        if !self.is_pennated() {
            return 0.0;
        }
        if fiber_length > self.minimum_fiber_length {
            let sin_phi = self.parallelogram_height / fiber_length;
            if sin_phi < self.maximum_sin_pennation {
                sin_phi.asin()
            } else {
                self.maximum_pennation_angle
            }
        } else {
            self.maximum_pennation_angle
        }
    }

    /// (sin α, cos α) of [`Pennation::pennation_angle`] without the angle: (h/lᴹ, √(1 − (h/lᴹ)²))
    /// where α is not capped — the same values to round-off, without the asin and the sin/cos of it
    /// (the fibre solve evaluates them several times per muscle and substep).
    pub fn pennation_sin_cos(&self, fiber_length: f64) -> (f64, f64) {
        if !self.is_pennated() {
            return (0.0, 1.0);
        }
        if fiber_length > self.minimum_fiber_length {
            let sin_phi = self.parallelogram_height / fiber_length;
            if sin_phi < self.maximum_sin_pennation {
                return (sin_phi, (1.0 - sin_phi * sin_phi).sqrt());
            }
        }
        self.maximum_pennation_angle.sin_cos()
    }

    /// ([`Pennation::pennation_sin_cos`], [`Pennation::pennation_angle_derivative`]) together,
    /// sharing h/lᴹ and the square root: (sin α, cos α, dα/dlᴹ) with dα/dlᴹ = −sin α/(lᴹ cos α)
    /// where α is not capped, 0 where it is. Equal to the two to round-off (the fibre step needs
    /// all three at every residual).
    pub fn pennation_sin_cos_slope(&self, fiber_length: f64) -> (f64, f64, f64) {
        if !self.is_pennated() {
            return (0.0, 1.0, 0.0);
        }
        if fiber_length > self.minimum_fiber_length {
            let inverse_length = 1.0 / fiber_length;
            let sin_phi = self.parallelogram_height * inverse_length;
            if sin_phi < self.maximum_sin_pennation {
                let cos_phi = (1.0 - sin_phi * sin_phi).sqrt();
                return (sin_phi, cos_phi, -sin_phi * inverse_length / cos_phi);
            }
        }
        let (sin_phi, cos_phi) = self.maximum_pennation_angle.sin_cos();
        (sin_phi, cos_phi, 0.0)
    }

    /// dα/dlᴹ = −(h/lᴹ)/(lᴹ √(1 − (h/lᴹ)²)) (rad/m) where α = asin(h/lᴹ) is not capped, 0 where it
    /// is (at α_max or for an unpennated muscle). OpenSim's `calc_DPennationAngle_DfiberLength`
    /// errors below h; this returns 0 there.
    pub fn pennation_angle_derivative(&self, fiber_length: f64) -> f64 {
        if !self.is_pennated() || fiber_length <= self.minimum_fiber_length {
            return 0.0;
        }
        let s = self.parallelogram_height / fiber_length;
        if s >= self.maximum_sin_pennation {
            return 0.0;
        }
        -(s / fiber_length) / (1.0 - s * s).sqrt()
    }

    /// Tendon length lᵀ = l^MT − lᴹ cos α (m) — OpenSim `calcTendonLength`.
    pub fn tendon_length(&self, cos_pennation: f64, fiber_length: f64, mtu_length: f64) -> f64 {
        mtu_length - fiber_length * cos_pennation
    }

    /// Fibre length whose projection on the tendon is l^MT − lᵀ: √(h² + (l^MT − lᵀ)²), or lᴹ_min if
    /// the projection is shorter than its minimum (m) — OpenSim `calcFiberLength`.
    pub fn fiber_length(&self, mtu_length: f64, tendon_length: f64) -> f64 {
        let along = mtu_length - tendon_length;
        if along >= self.minimum_fiber_length_along_tendon {
            (self.parallelogram_height * self.parallelogram_height + along * along).sqrt()
        } else {
            self.minimum_fiber_length
        }
    }

    /// Pennation angular velocity dα/dt = −(v^M/lᴹ) tan α (rad/s), 0 for an unpennated muscle —
    /// OpenSim `calcPennationAngularVelocity`. `fiber_length` must be > 0.
    pub fn pennation_angular_velocity(
        &self,
        tan_pennation: f64,
        fiber_length: f64,
        fiber_velocity: f64,
    ) -> f64 {
        if !self.is_pennated() {
            return 0.0;
        }
        -(fiber_velocity / fiber_length) * tan_pennation
    }

    /// Fibre velocity along the tendon v^M cos α − lᴹ sin α α̇ (m/s) —
    /// OpenSim `calcFiberVelocityAlongTendon`.
    pub fn fiber_velocity_along_tendon(
        &self,
        fiber_length: f64,
        fiber_velocity: f64,
        sin_pennation: f64,
        cos_pennation: f64,
        pennation_angular_velocity: f64,
    ) -> f64 {
        fiber_velocity * cos_pennation - fiber_length * sin_pennation * pennation_angular_velocity
    }

    /// Tendon velocity v^MT − v^M cos α + lᴹ sin α α̇ (m/s) — OpenSim `calcTendonVelocity`.
    pub fn tendon_velocity(
        &self,
        cos_pennation: f64,
        sin_pennation: f64,
        pennation_angular_velocity: f64,
        fiber_length: f64,
        fiber_velocity: f64,
        mtu_velocity: f64,
    ) -> f64 {
        mtu_velocity - fiber_velocity * cos_pennation
            + fiber_length * sin_pennation * pennation_angular_velocity
    }

    /// Fibre velocity from MTU and tendon velocities, (v^MT − vᵀ) cos α (m/s) —
    /// OpenSim `calcFiberVelocity` (used by the equilibrium initialiser's velocity split).
    pub fn fiber_velocity(
        &self,
        cos_pennation: f64,
        mtu_velocity: f64,
        tendon_velocity: f64,
    ) -> f64 {
        (mtu_velocity - tendon_velocity) * cos_pennation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values() {
        // l0 = 0.1 m, α0 = 0.3 rad: h = 0.1 sin 0.3 = 0.029552020666134; lmin = h/0.994987437 = 0.0297009.
        let p = Pennation::new(0.1, 0.3, 0.1_f64.acos());
        assert!((p.parallelogram_height - 0.029_552_020_666_134).abs() < 1e-14);
        assert!((p.minimum_fiber_length - 0.029_552_020_666_134 / 0.99_f64.sqrt()).abs() < 1e-14);
        assert!((p.pennation_angle(0.1) - 0.3).abs() < 1e-14);
        assert_eq!(p.pennation_angle(0.02), p.maximum_pennation_angle);
        // lᴹ cos α = √(l² − h²): at l = 0.12, √(0.0144 − 0.000873321925) = 0.116303…
        let l = 0.12;
        let c = p.pennation_angle(l).cos();
        assert!((l * c - (l * l - p.parallelogram_height.powi(2)).sqrt()).abs() < 1e-15);
        // fibre length from the projection inverts it.
        let lt = p.tendon_length(c, l, 0.3);
        assert!((p.fiber_length(0.3, lt) - l).abs() < 1e-15);
        // below the minimum projection → lmin
        assert_eq!(p.fiber_length(0.3, 0.3), p.minimum_fiber_length);
        // derivative against finite differences
        let d = (p.pennation_angle(l + 1e-7) - p.pennation_angle(l - 1e-7)) / 2e-7;
        assert!((p.pennation_angle_derivative(l) - d).abs() < 1e-6 * d.abs());
    }

    #[test]
    fn sin_cos_slope_agree_with_the_separate_functions() {
        let pennated = Pennation::new(0.1, 0.3, 0.1_f64.acos());
        let unpennated = Pennation::new(0.157, 0.0, 0.1_f64.acos());
        // Uncapped lengths, the capped minimum and below it, for both muscles.
        for (p, l) in [
            (pennated, 0.12),
            (pennated, 0.05),
            (pennated, pennated.minimum_fiber_length),
            (pennated, 0.01),
            (unpennated, 0.1),
        ] {
            let (s, c, d) = p.pennation_sin_cos_slope(l);
            let (s0, c0) = p.pennation_sin_cos(l);
            let d0 = p.pennation_angle_derivative(l);
            assert!((s - s0).abs() <= 1e-15 && (c - c0).abs() <= 1e-15, "l {l}");
            assert!((d - d0).abs() <= 1e-13 * d0.abs(), "l {l}: {d} vs {d0}");
            assert_eq!(d == 0.0, d0 == 0.0, "capped alike at l {l}");
        }
    }

    #[test]
    fn unpennated() {
        let p = Pennation::new(0.157, 0.0, 0.1_f64.acos());
        assert_eq!(p.minimum_fiber_length, 0.0);
        assert_eq!(p.pennation_angle(0.1), 0.0);
        assert_eq!(p.pennation_angle_derivative(0.1), 0.0);
        assert_eq!(p.pennation_angular_velocity(0.0, 0.1, 1.0), 0.0);
    }
}
