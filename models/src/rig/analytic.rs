//! The exact compound pendulum, for cross-checking the Rapier rig: the
//! elliptic-integral period and fall time.
//!
//! A rigid body of mass `m` swinging about a fixed axis, its centre of mass
//! `d` from the axis and its moment of inertia `I` about the axis, obeys
//! `I·φ̈ = −m·g·d·sin φ` (φ from hanging straight down). With
//! `ω0² = m·g·d/I` and `k = sin(φ0/2)` for a release from rest at φ0:
//! period `T = 4·K(k)/ω0`, and the time to fall from φ0 to φ1 (0 ≤ φ1 < φ0)
//! is `(K(k) − F(ψ1, k))/ω0` with `sin ψ1 = sin(φ1/2)/k`.

/// A compound pendulum about a fixed axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompoundPendulum {
    pub mass_kg: f64,
    /// Centre of mass to the axis, m.
    pub com_distance_m: f64,
    /// Moment of inertia about the axis, kg·m².
    pub inertia_kg_m2: f64,
    pub gravity_m_per_s2: f64,
}

impl CompoundPendulum {
    /// Small-angle angular frequency ω0, rad/s.
    pub fn omega0(&self) -> f64 {
        (self.mass_kg * self.gravity_m_per_s2 * self.com_distance_m / self.inertia_kg_m2).sqrt()
    }

    /// Period of swings of amplitude `amplitude_rad` (< π).
    pub fn period_s(&self, amplitude_rad: f64) -> f64 {
        let k = (amplitude_rad / 2.0).sin();
        let big_k = ellip::ellipk(k * k).expect("k < 1 for amplitudes below 180°");
        4.0 * big_k / self.omega0()
    }

    /// Time to swing from rest at `from_rad` down to `to_rad`, both measured
    /// from hanging straight down, `0 <= to < from < π`.
    pub fn fall_time_s(&self, from_rad: f64, to_rad: f64) -> f64 {
        let k = (from_rad / 2.0).sin();
        let m = k * k;
        let big_k = ellip::ellipk(m).expect("k < 1");
        let psi1 = ((to_rad / 2.0).sin() / k).clamp(-1.0, 1.0).asin();
        let f = ellip::ellipf(psi1, m).expect("valid amplitude");
        (big_k - f) / self.omega0()
    }

    /// Mechanical energy at angle φ and rate φ̇, zero hanging at rest, J.
    pub fn energy_j(&self, phi_rad: f64, phi_dot_rad_per_s: f64) -> f64 {
        0.5 * self.inertia_kg_m2 * phi_dot_rad_per_s.powi(2)
            + self.mass_kg * self.gravity_m_per_s2 * self.com_distance_m * (1.0 - phi_rad.cos())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn simple(l: f64) -> CompoundPendulum {
        CompoundPendulum { mass_kg: 1.0, com_distance_m: l, inertia_kg_m2: l * l, gravity_m_per_s2: 9.81 }
    }

    #[test]
    fn small_swings_have_the_textbook_period() {
        let p = simple(1.0);
        let t = p.period_s(1e-4);
        assert!((t - 2.0 * std::f64::consts::PI * (1.0 / 9.81f64).sqrt()).abs() < 1e-8);
    }

    #[test]
    fn large_swings_take_longer_by_the_known_factor() {
        // T(90°)/T0 = 2K(1/√2)/π = 1.18034.
        let p = simple(1.0);
        assert!((p.period_s(std::f64::consts::FRAC_PI_2) / p.period_s(1e-6) - 1.180340599).abs() < 1e-8);
    }

    #[test]
    fn a_full_fall_is_a_quarter_period() {
        let p = simple(0.3);
        let a = 1.2;
        assert!((p.fall_time_s(a, 0.0) - p.period_s(a) / 4.0).abs() < 1e-12);
        assert!(p.fall_time_s(a, 0.5) < p.fall_time_s(a, 0.0));
    }
}
