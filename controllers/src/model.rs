//! The linear inverted-pendulum model the controller believes in:
//! robot-balance seed Eq. 12, discretised at the controller's sample period.

use nalgebra::{Matrix3, Vector3};

/// Constants of the discrete model `x[k+1] = A·x[k] + B·u[k] + G·w[k]` over
/// the state `[x_cm, ẋ_cm, x_zmp]` and the input `u = ẋ_zmp`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LipModel {
    /// Robot mass, kg.
    pub mass_kg: f64,
    /// Vertical force on the CM, N (Eq. 8).
    pub vertical_force_n: f64,
    /// CM height, m (Eq. 8).
    pub z_cm_m: f64,
    /// Sample period of the discretisation, s.
    pub dt_s: f64,
}

impl Default for LipModel {
    fn default() -> Self {
        Self {
            mass_kg: 100.0,
            vertical_force_n: 1000.0,
            z_cm_m: 1.0,
            dt_s: 0.01,
        }
    }
}

impl LipModel {
    /// `Fz/(m·z_cm)`, the square of the pendulum's divergence rate, 1/s².
    pub fn omega_squared(&self) -> f64 {
        self.vertical_force_n / (self.mass_kg * self.z_cm_m)
    }

    /// State matrix A of Eq. 12.
    pub fn a(&self) -> Matrix3<f64> {
        let dt = self.dt_s;
        let w2 = self.omega_squared();
        Matrix3::new(1.0, dt, 0.0, dt * w2, 1.0, -dt * w2, 0.0, 0.0, 1.0)
    }

    /// Input vector B of Eq. 12.
    pub fn b(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.dt_s)
    }

    /// Process-noise input G: the appendix's `B2 = [B, B]` lets the noise
    /// `w` enter exactly like `u`.
    pub fn g(&self) -> Vector3<f64> {
        self.b()
    }
}

/// A direct measurement of the three states. An unmeasured channel's value is
/// ignored (see [`MeasuredChannels`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StateMeasurement {
    pub x_cm_m: f64,
    pub x_cm_dot_m_per_s: f64,
    pub x_zmp_m: f64,
}

impl StateMeasurement {
    pub fn new(x_cm_m: f64, x_cm_dot_m_per_s: f64, x_zmp_m: f64) -> Self {
        Self {
            x_cm_m,
            x_cm_dot_m_per_s,
            x_zmp_m,
        }
    }

    pub fn to_vector(self) -> Vector3<f64> {
        Vector3::new(self.x_cm_m, self.x_cm_dot_m_per_s, self.x_zmp_m)
    }
}

/// Which states the sensor measures. The CM position and the ZMP are always
/// measured; the CM velocity may not be (seed Figs. 4.14–4.15).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeasuredChannels {
    pub x_cm_dot: bool,
}

impl Default for MeasuredChannels {
    fn default() -> Self {
        Self { x_cm_dot: true }
    }
}

impl MeasuredChannels {
    /// 1.0 for a measured channel, 0.0 for one that is not.
    ///
    /// The filters keep 3×3 matrices and zero the row of C of an unmeasured
    /// channel (with a unit placeholder variance in R). That is exactly the
    /// reduced filter: the channel's innovation is zero and its gain column
    /// is zero, and it keeps every matrix fixed-size and allocation-free.
    pub fn mask(&self) -> Vector3<f64> {
        Vector3::new(1.0, if self.x_cm_dot { 1.0 } else { 0.0 }, 1.0)
    }

    /// The measurement matrix C with unmeasured rows zeroed.
    pub fn c(&self) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.mask())
    }

    pub fn count(&self) -> usize {
        if self.x_cm_dot { 3 } else { 2 }
    }
}
