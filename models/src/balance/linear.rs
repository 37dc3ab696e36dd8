//! The paper's linear 3-state plant, Eq. 12 (robot-balance paper §3.3).

use super::{BalancePlant, BalanceState, PendulumParams, check_initial_state};
use crate::params::ParamError;

/// `x[k+1] = A·x[k] + B·u[k]` with
///
/// ```text
///     | 1                dt   0                 |        | 0  |
/// A = | dt·Fz/(m·z_cm)   1    −dt·Fz/(m·z_cm)   |,   B = | 0  |
///     | 0                0    1                 |        | dt |
/// ```
///
/// The CM accelerates away from the ZMP in proportion to their distance
/// (Eq. 8, 9); the ZMP integrates the tread speed (Eq. 11).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct LinearPlant {
    params: PendulumParams,
    state: BalanceState,
    last_u_m_per_s: f64,
}

impl LinearPlant {
    pub fn new(params: PendulumParams, initial: BalanceState) -> Result<Self, ParamError> {
        params.validate()?;
        check_initial_state(&params, &initial)?;
        Ok(Self { params, state: initial, last_u_m_per_s: 0.0 })
    }

    pub fn params(&self) -> &PendulumParams {
        &self.params
    }
}

impl BalancePlant for LinearPlant {
    fn state(&self) -> BalanceState {
        self.state
    }

    fn theta_rad(&self) -> f64 {
        // The linear model has no angle; report the geometric one of the
        // same CM–ZMP offset so recordings of both plants compare.
        let c = (self.state.x_cm_m - self.state.x_zmp_m) / self.params.link_length_m;
        c.clamp(-1.0, 1.0).acos()
    }

    fn step(&mut self, u_m_per_s: f64) {
        let p = &self.params;
        let s = self.state;
        let omega2 = p.vertical_force_n / (p.mass_kg * p.z_cm_m);
        self.state = BalanceState {
            x_cm_m: s.x_cm_m + p.dt_s * s.x_cm_dot_m_per_s,
            x_cm_dot_m_per_s: s.x_cm_dot_m_per_s + p.dt_s * omega2 * (s.x_cm_m - s.x_zmp_m),
            x_zmp_m: s.x_zmp_m + p.dt_s * u_m_per_s,
        };
        self.last_u_m_per_s = u_m_per_s;
    }

    fn zmp_speed_m_per_s(&self) -> f64 {
        self.last_u_m_per_s
    }

    fn dt_s(&self) -> f64 {
        self.params.dt_s
    }
}
