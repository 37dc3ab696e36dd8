//! The strapdown mechanization in the local-level NED frame (redundant-IMU
//! seed Eq. 35, §2.5.1): integrates a gyro and accelerometer triad's
//! readings into position (latitude, longitude, height), NED velocity and
//! the body-to-NED attitude quaternion.
//!
//! A reading is what an integrating IMU delivers and what
//! [`crate::emulation`] emulates: the rotation vector turned over the
//! interval and the mean specific force in the turning body axes, each over
//! dt. Every term of Eq. 35 is taken at the interval's midpoint, so the
//! update is second order in dt:
//! - attitude: `Ṙ = R(Ω_ib − Ω_in)`: the body's increment on the right, the
//!   NED frame's own turn (Earth rate plus transport rate) on the left;
//! - velocity: `v̇ = R f − (2ω_ie + ω_en) × v + g`, the specific force
//!   rotated by the mid-interval attitude (the first-order rotation
//!   correction of the velocity increment), Coriolis and gravity at the
//!   predicted midpoint;
//! - position: `ṙ = D⁻¹v`, trapezoidal in the velocity, with the radii at
//!   the midpoint.

use nalgebra::{UnitQuaternion, Vector3};

use crate::earth::{self, Position};
use crate::trajectory::NavState;

/// The strapdown navigator.
#[derive(Debug, Clone, PartialEq)]
pub struct Mechanization {
    state: NavState,
    time_s: f64,
}

/// Moves a position by a NED velocity over dt, with the radii of
/// curvature at the midpoint of the move.
fn advance_position(p: &Position, v0: &Vector3<f64>, v1: &Vector3<f64>, dt_s: f64) -> Position {
    let v = (v0 + v1) * 0.5;
    let height_m = p.height_m - v.z * dt_s;
    let h_mid = 0.5 * (p.height_m + height_m);
    let lat_dot = v.x / (earth::meridian_radius_m(p.latitude_rad) + h_mid);
    // The meridian radius changes by ppm per km: one refinement at the
    // midpoint latitude makes it second order.
    let lat_mid = p.latitude_rad + 0.5 * lat_dot * dt_s;
    let lat_dot = v.x / (earth::meridian_radius_m(lat_mid) + h_mid);
    let latitude_rad = p.latitude_rad + lat_dot * dt_s;
    let lat_mid = 0.5 * (p.latitude_rad + latitude_rad);
    let lon_dot = v.y / ((earth::prime_vertical_radius_m(lat_mid) + h_mid) * lat_mid.cos());
    Position { latitude_rad, longitude_rad: p.longitude_rad + lon_dot * dt_s, height_m }
}

/// ω_in^n = ω_ie^n + ω_en^n, rad/s: how the NED frame turns against the
/// inertial frame.
fn frame_rate(p: &Position, v: &Vector3<f64>) -> Vector3<f64> {
    earth::earth_rate_ned_rad_per_s(p.latitude_rad) + earth::transport_rate_ned_rad_per_s(p, v)
}

impl Mechanization {
    /// Starts from a known state (an alignment's or the reference's) at t = 0.
    pub fn new(initial: NavState) -> Self {
        Self { state: initial, time_s: 0.0 }
    }

    pub fn state(&self) -> &NavState {
        &self.state
    }

    /// Time integrated so far, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Replaces the state (a filter's correction), keeping the time.
    pub fn set_state(&mut self, state: NavState) {
        self.state = state;
    }

    /// Integrates one reading: `gyro_rad_per_s` the rotation turned against
    /// the inertial frame over the interval divided by it, `accel_m_per_s2`
    /// the mean specific force, both in body axes, over `dt_s` seconds.
    ///
    /// # Panics
    /// If `dt_s` is not finite and > 0.
    pub fn step(&mut self, gyro_rad_per_s: Vector3<f64>, accel_m_per_s2: Vector3<f64>, dt_s: f64) {
        assert!(dt_s.is_finite() && dt_s > 0.0, "dt_s = {dt_s} must be finite and > 0");
        let NavState { position: p0, velocity_ned_m_per_s: v0, attitude: q0 } = self.state;
        let turned_b = gyro_rad_per_s * dt_s;
        let dv_b = accel_m_per_s2 * dt_s;

        // The attitude at mid-interval, from the frame's turn at the start:
        // ω_in changes by parts per million over an interval.
        let w_in0 = frame_rate(&p0, &v0);
        let q_mid = UnitQuaternion::from_scaled_axis(-w_in0 * (0.5 * dt_s))
            * q0
            * UnitQuaternion::from_scaled_axis(turned_b * 0.5);
        let dv_specific = q_mid * dv_b;

        // Velocity (Eq. 35, second row): predict with Coriolis and gravity at
        // the start, then correct them at the predicted midpoint.
        let coriolis_gravity = |p: &Position, v: &Vector3<f64>| {
            let w_ie = earth::earth_rate_ned_rad_per_s(p.latitude_rad);
            let w_en = earth::transport_rate_ned_rad_per_s(p, v);
            earth::gravity_ned_m_per_s2(p) - (2.0 * w_ie + w_en).cross(v)
        };
        let v_pred = v0 + dv_specific + coriolis_gravity(&p0, &v0) * dt_s;
        let v_mid = (v0 + v_pred) * 0.5;
        let p_mid = advance_position(&p0, &v0, &v_mid, 0.5 * dt_s);
        let v1 = v0 + dv_specific + coriolis_gravity(&p_mid, &v_mid) * dt_s;

        // Position (Eq. 35, first row).
        let p1 = advance_position(&p0, &v0, &v1, dt_s);

        // Attitude (Eq. 35, third row): the frame's turn at the midpoint of
        // the new position and velocity.
        let p_mid = advance_position(&p0, &v0, &v1, 0.5 * dt_s);
        let w_in = frame_rate(&p_mid, &((v0 + v1) * 0.5));
        let mut q1 = UnitQuaternion::from_scaled_axis(-w_in * dt_s) * q0 * UnitQuaternion::from_scaled_axis(turned_b);
        q1.renormalize();

        self.state = NavState { position: p1, velocity_ned_m_per_s: v1, attitude: q1 };
        self.time_s += dt_s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(lat_deg: f64) -> NavState {
        NavState {
            position: Position { latitude_rad: lat_deg.to_radians(), longitude_rad: 0.1, height_m: 0.0 },
            velocity_ned_m_per_s: Vector3::zeros(),
            attitude: UnitQuaternion::identity(),
        }
    }

    #[test]
    fn with_no_specific_force_the_navigator_falls_at_g() {
        // Closed form: in free fall the accelerometers read zero and, over a
        // second, the fall is ½gt² to first order in the Coriolis terms.
        let mut m = Mechanization::new(at(0.0));
        let w = earth::earth_rate_ned_rad_per_s(0.0);
        for _ in 0..100 {
            m.step(w, Vector3::zeros(), 0.01);
        }
        let g = earth::normal_gravity_m_per_s2(0.0, 0.0);
        let s = m.state();
        assert!((s.velocity_ned_m_per_s.z - g).abs() < 1e-5, "{:?}", s.velocity_ned_m_per_s);
        assert!((s.position.height_m + 0.5 * g).abs() < 1e-5, "{}", s.position.height_m);
        // Falling at the equator, Coriolis −2ω_ie × v pushes east: over 1 s
        // the east velocity grows to ω_ie·g·t² ≈ 7.2e-4 m/s.
        assert!(
            (s.velocity_ned_m_per_s.y - earth::EARTH_RATE_RAD_PER_S * g).abs() < 1e-6,
            "{:?}",
            s.velocity_ned_m_per_s
        );
    }

    #[test]
    fn a_body_turning_with_the_earth_keeps_its_attitude_in_ned() {
        let mut m = Mechanization::new(at(45.0));
        let w_b = earth::earth_rate_ned_rad_per_s(45f64.to_radians());
        let g = earth::normal_gravity_m_per_s2(45f64.to_radians(), 0.0);
        for _ in 0..1000 {
            m.step(w_b, Vector3::new(0.0, 0.0, -g), 0.01);
        }
        assert!(m.state().attitude.angle() < 1e-15, "{}", m.state().attitude.angle());
        assert!(m.state().velocity_ned_m_per_s.norm() < 1e-12);
        assert!((m.time_s() - 10.0).abs() < 1e-9);
    }

    #[test]
    #[should_panic(expected = "dt_s")]
    fn a_non_positive_step_panics() {
        Mechanization::new(at(0.0)).step(Vector3::zeros(), Vector3::zeros(), 0.0);
    }
}
