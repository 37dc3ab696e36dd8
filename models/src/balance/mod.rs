//! The robot-balance paper's inverted pendulum on a moving zero-moment point.
//!
//! Both plants share the state of paper §3.3, `[x_cm, ẋ_cm, x_zmp]`, and the
//! input `u = ẋ_zmp`, the tread speed of the BEAR base. Each advances by one
//! step of `dt_s` with `u` held over the step.

mod bear;
mod linear;
mod pendsim;

pub use bear::{
    BALL_RADIUS_M, BODY_RADIUS_M, BearBody, BearChain, BearParams, BearPlant, Disturbance, PitchReadout,
    pendulum_shapes,
};
pub use linear::LinearPlant;
pub use pendsim::NonlinearPendulum;

use crate::PAPER_GRAVITY_M_PER_S2;
use crate::params::{self, ParamError};

/// The balance state of paper §3.3.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct BalanceState {
    /// Horizontal position of the centre of mass, m.
    pub x_cm_m: f64,
    /// Horizontal velocity of the centre of mass, m/s.
    pub x_cm_dot_m_per_s: f64,
    /// Horizontal position of the zero-moment point (the base), m.
    pub x_zmp_m: f64,
}

impl BalanceState {
    /// Where a balance run starts unless told: the paper's 10-cm lean at
    /// rest (appendix A). The testbed's `[plant]` and the plant FMUs both
    /// default to it.
    pub const PAPER_INITIAL: BalanceState = BalanceState { x_cm_m: 0.1, x_cm_dot_m_per_s: 0.0, x_zmp_m: 0.0 };

    pub fn new(x_cm_m: f64, x_cm_dot_m_per_s: f64, x_zmp_m: f64) -> Self {
        Self { x_cm_m, x_cm_dot_m_per_s, x_zmp_m }
    }

    pub fn to_array(self) -> [f64; 3] {
        [self.x_cm_m, self.x_cm_dot_m_per_s, self.x_zmp_m]
    }

    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

/// Physical constants of the point-mass pendulum, with the paper's values
/// (§3.3, appendix A) as defaults.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PendulumParams {
    /// Point mass at the centre of mass, kg.
    pub mass_kg: f64,
    /// Massless link from the ZMP to the centre of mass, m.
    pub link_length_m: f64,
    /// Height of the centre of mass assumed by the linear model (Eq. 8), m.
    pub z_cm_m: f64,
    /// Vertical force on the centre of mass assumed by the linear model
    /// (Eq. 8), N. The paper takes 1000 N for a 100 kg robot.
    pub vertical_force_n: f64,
    /// Gravity acting on the nonlinear pendulum (Eq. 17), m/s².
    pub gravity_m_per_s2: f64,
    /// Integration step, s.
    pub dt_s: f64,
}

impl Default for PendulumParams {
    fn default() -> Self {
        Self {
            mass_kg: 100.0,
            link_length_m: 1.0,
            z_cm_m: 1.0,
            vertical_force_n: 1000.0,
            gravity_m_per_s2: PAPER_GRAVITY_M_PER_S2,
            dt_s: 0.01,
        }
    }
}

impl PendulumParams {
    /// The horizontal CM–ZMP distance at which the robot counts as fallen:
    /// the link 30° from vertical, `l·sin 30°`.
    pub fn fall_distance_m(&self) -> f64 {
        self.link_length_m * 30f64.to_radians().sin()
    }
}

/// A plant that balances on a moving ZMP: the truth a scenario picks.
pub trait BalancePlant {
    /// The true state at the current time.
    fn state(&self) -> BalanceState;
    /// The link angle from the ground, θ of paper Fig. 3.2, rad (π/2 upright).
    fn theta_rad(&self) -> f64;
    /// Advances one step of [`BalancePlant::dt_s`] with the tread speed `u`
    /// (m/s) held over the step.
    fn step(&mut self, u_m_per_s: f64);
    /// The integration step, s.
    fn dt_s(&self) -> f64;
    /// The ZMP's (the base's) speed, m/s: the tread speed actually achieved.
    fn zmp_speed_m_per_s(&self) -> f64;
}

/// Checks that an initial state puts the CM within one link length of the
/// ZMP, the domain on which θ = arccos((x_cm − x_zmp)/l) exists.
pub(crate) fn check_initial_state(p: &PendulumParams, x0: &BalanceState) -> Result<(), ParamError> {
    params::finite("x_cm_0_m", x0.x_cm_m)?;
    params::finite("x_cm_dot_0_m_per_s", x0.x_cm_dot_m_per_s)?;
    params::finite("x_zmp_0_m", x0.x_zmp_m)?;
    if (x0.x_cm_m - x0.x_zmp_m).abs() >= p.link_length_m {
        return Err(ParamError {
            field: "x_cm_0_m",
            value: x0.x_cm_m,
            allowed: "|x_cm_0_m - x_zmp_0_m| < link_length_m".into(),
        });
    }
    Ok(())
}
