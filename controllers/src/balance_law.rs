//! The paper's balance law, PD → ZMP → P (robot-balance paper §3.3,
//! Eq. 13–15, appendix A.3 `ComputeU`).

use nalgebra::Vector3;

/// Gains of the three stages.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PdZmpGains {
    /// Proportional gain on the CM position error, 1/s² (the paper's 8).
    pub kp_per_s2: f64,
    /// Derivative gain on the CM velocity, 1/s (the paper's 5).
    pub kv_per_s: f64,
    /// Proportional gain from ZMP error to tread speed, 1/s (the paper's 10).
    pub k1_per_s: f64,
}

impl Default for PdZmpGains {
    fn default() -> Self {
        Self { kp_per_s2: 8.0, kv_per_s: 5.0, k1_per_s: 10.0 }
    }
}

/// One evaluation of the law.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ZmpCommand {
    /// Desired CM acceleration, m/s² (Eq. 13).
    pub x_cm_dd_des_m_per_s2: f64,
    /// Desired ZMP position, m (Eq. 14).
    pub x_zmp_des_m: f64,
    /// Tread speed command `u = ẋ_zmp`, m/s (Eq. 15).
    pub u_m_per_s: f64,
}

/// PD on the CM gives a desired acceleration; the linear pendulum (Eq. 8)
/// turns it into the ZMP that would produce it; a P loop drives the ZMP
/// there with the tread speed.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PdZmpLaw {
    pub gains: PdZmpGains,
    /// Robot mass, kg.
    pub mass_kg: f64,
    /// Vertical force on the CM, N.
    pub vertical_force_n: f64,
    /// CM height, m.
    pub z_cm_m: f64,
    /// Where the CM should stand, m (the paper's `x_dcm = 0`).
    pub x_cm_des_m: f64,
    /// How fast it should move, m/s (the paper's 0).
    pub x_cm_dot_des_m_per_s: f64,
}

impl Default for PdZmpLaw {
    fn default() -> Self {
        Self {
            gains: PdZmpGains::default(),
            mass_kg: 100.0,
            vertical_force_n: 1000.0,
            z_cm_m: 1.0,
            x_cm_des_m: 0.0,
            x_cm_dot_des_m_per_s: 0.0,
        }
    }
}

impl PdZmpLaw {
    /// Evaluates the law on an estimate `[x̂_cm, x̂̇_cm, x̂_zmp]`.
    pub fn command(&self, x_hat: &Vector3<f64>) -> ZmpCommand {
        let g = &self.gains;
        // Eq. 13.
        let x_cm_dd_des =
            g.kp_per_s2 * (self.x_cm_des_m - x_hat[0]) + g.kv_per_s * (self.x_cm_dot_des_m_per_s - x_hat[1]);
        // Eq. 14: Eq. 8 solved for the ZMP, x_zmp = x_cm − (m·z_cm/Fz)·ẍ_cm.
        let x_zmp_des = -(self.mass_kg * self.z_cm_m / self.vertical_force_n) * x_cm_dd_des + x_hat[0];
        // Eq. 15.
        let u = g.k1_per_s * (x_zmp_des - x_hat[2]);
        ZmpCommand { x_cm_dd_des_m_per_s2: x_cm_dd_des, x_zmp_des_m: x_zmp_des, u_m_per_s: u }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_compute_u_by_hand() {
        // ComputeU([0.1, 0, 0]): ẍ = 8·(0 − 0.1) − 5·0 = −0.8;
        // x_zmp,des = −(100/1000)·(−0.8) + 0.1 = 0.18; u = 10·(0.18 − 0) = 1.8.
        let c = PdZmpLaw::default().command(&Vector3::new(0.1, 0.0, 0.0));
        assert!((c.x_cm_dd_des_m_per_s2 + 0.8).abs() < 1e-15);
        assert!((c.x_zmp_des_m - 0.18).abs() < 1e-15);
        assert!((c.u_m_per_s - 1.8).abs() < 1e-14);
    }

    #[test]
    fn a_desired_velocity_enters_the_derivative_term() {
        // ẍ = 8·(0 − 0) + 5·(0.2 − 0.1) = 0.5; x_zmp,des = −0.1·0.5 = −0.05;
        // u = 10·(−0.05 − 0) = −0.5.
        let law = PdZmpLaw { x_cm_dot_des_m_per_s: 0.2, ..PdZmpLaw::default() };
        let c = law.command(&Vector3::new(0.0, 0.1, 0.0));
        assert!((c.x_cm_dd_des_m_per_s2 - 0.5).abs() < 1e-15);
        assert!((c.u_m_per_s + 0.5).abs() < 1e-14);
    }
}
