//! The paper's nonlinear pendulum, integrated as its appendix `pendsim` does
//! (robot-balance paper §3.3, Eq. 16–23, appendix A.2).

use super::{BalancePlant, BalanceState, PendulumParams, check_initial_state};
use crate::params::ParamError;

/// A point mass on a massless link of length `l` whose foot, the ZMP, moves
/// along x with the tread speed `u`.
///
/// As in `pendsim`:
/// - θ is measured from the ground (π/2 is upright);
/// - the ZMP acceleration, the difference of successive commands over `dt`,
///   acts on the mass as a virtual force `m·ẍ_zmp` (Eq. 16), so a command
///   that changes at the start of a control interval kicks the link once and
///   a held command does not;
/// - `J·θ̈ = m·ẍ_zmp·l·sin θ − m·g·l·cos θ` with `J = m·l²` (Eq. 17) is
///   integrated by Euler steps, the angle taking the already-updated rate;
/// - `x_zmp` integrates `u`, `x_cm = x_zmp + l·cos θ`,
///   `ẋ_cm = u − l·θ̇·sin θ` (Eq. 22, 23).
///
/// `pendsim` re-derives θ and θ̇ from the state at the start of every control
/// interval (Eq. 20, 21). Those equations invert Eq. 22–23 exactly, so this
/// type carries θ and θ̇ across steps instead, which lets the master hold `u`
/// for any number of steps; the two agree to rounding (see the
/// `plant_steps` regression test).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct NonlinearPendulum {
    params: PendulumParams,
    theta_rad: f64,
    theta_dot_rad_per_s: f64,
    x_zmp_m: f64,
    /// The command of the previous step: `pendsim`'s `u_last`.
    u_prev_m_per_s: f64,
}

impl NonlinearPendulum {
    /// Starts from a balance state with the base moving at `ẋ_zmp = 0`, as the
    /// paper's first interval does (`u_last = 0`).
    pub fn new(params: PendulumParams, initial: BalanceState) -> Result<Self, ParamError> {
        params.validate()?;
        check_initial_state(&params, &initial)?;
        let l = params.link_length_m;
        let u_prev = 0.0;
        // Eq. 20, 21.
        let theta = ((initial.x_cm_m - initial.x_zmp_m) / l).acos();
        let theta_dot = (initial.x_cm_dot_m_per_s - u_prev) / (-l * theta.sin());
        Ok(Self {
            params,
            theta_rad: theta,
            theta_dot_rad_per_s: theta_dot,
            x_zmp_m: initial.x_zmp_m,
            u_prev_m_per_s: u_prev,
        })
    }

    pub fn params(&self) -> &PendulumParams {
        &self.params
    }

    /// θ̇, rad/s.
    pub fn theta_dot_rad_per_s(&self) -> f64 {
        self.theta_dot_rad_per_s
    }
}

impl BalancePlant for NonlinearPendulum {
    fn state(&self) -> BalanceState {
        let l = self.params.link_length_m;
        let (s, c) = self.theta_rad.sin_cos();
        BalanceState {
            x_cm_m: self.x_zmp_m + l * c,
            x_cm_dot_m_per_s: self.u_prev_m_per_s - l * self.theta_dot_rad_per_s * s,
            x_zmp_m: self.x_zmp_m,
        }
    }

    fn theta_rad(&self) -> f64 {
        self.theta_rad
    }

    fn step(&mut self, u_m_per_s: f64) {
        let PendulumParams { mass_kg: m, link_length_m: l, gravity_m_per_s2: g, dt_s: dt, .. } = self.params;
        let x_zmp_dd = (u_m_per_s - self.u_prev_m_per_s) / dt;
        let j = m * l * l;
        let (s, c) = self.theta_rad.sin_cos();
        let torque_gravity = -m * g * l * c;
        let torque_virtual = m * x_zmp_dd * l * s;
        let theta_dd = (torque_gravity + torque_virtual) / j;
        self.theta_dot_rad_per_s += theta_dd * dt;
        self.theta_rad += self.theta_dot_rad_per_s * dt;
        self.x_zmp_m += u_m_per_s * dt;
        self.u_prev_m_per_s = u_m_per_s;
    }

    fn dt_s(&self) -> f64 {
        self.params.dt_s
    }

    fn zmp_speed_m_per_s(&self) -> f64 {
        self.u_prev_m_per_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initial_state_round_trips_through_theta() {
        let x0 = BalanceState::new(0.1, -0.05, 0.02);
        let p = NonlinearPendulum::new(PendulumParams::default(), x0).unwrap();
        let s = p.state();
        assert!((s.x_cm_m - x0.x_cm_m).abs() < 1e-15);
        assert!((s.x_cm_dot_m_per_s - x0.x_cm_dot_m_per_s).abs() < 1e-15);
        assert_eq!(s.x_zmp_m, x0.x_zmp_m);
    }

    #[test]
    fn upright_at_rest_stays_put() {
        let mut p = NonlinearPendulum::new(PendulumParams::default(), BalanceState::default()).unwrap();
        for _ in 0..100 {
            p.step(0.0);
        }
        assert!(p.state().x_cm_m.abs() < 1e-12);
    }

    #[test]
    fn leaning_pendulum_falls_the_way_it_leans() {
        let mut p = NonlinearPendulum::new(PendulumParams::default(), BalanceState::new(0.01, 0.0, 0.0)).unwrap();
        // x_cm grows like cosh(√(g/l)·t): ×11.5 in 1 s.
        for _ in 0..100 {
            p.step(0.0);
        }
        assert!(p.state().x_cm_m > 0.1, "{}", p.state().x_cm_m);
    }

    #[test]
    fn rejects_a_cm_beyond_the_link() {
        let err = NonlinearPendulum::new(PendulumParams::default(), BalanceState::new(1.5, 0.0, 0.0)).unwrap_err();
        assert_eq!(err.field, "x_cm_0_m");
    }
}
