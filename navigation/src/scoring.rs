//! A navigation solution against its reference: the errors per axis that
//! the seed's Figs. 50–56 plot (position and velocity north, east, down;
//! roll, pitch, heading) and the normalized estimation error squared
//! (NEES) that says whether the filter's covariance tells the truth.

use nalgebra::{SMatrix, SVector, Vector3};

use crate::earth;
use crate::trajectory::NavState;

/// The estimate less the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NavErrors {
    /// North, east, down, m.
    pub position_ned_m: Vector3<f64>,
    /// North, east, down, m/s.
    pub velocity_ned_m_per_s: Vector3<f64>,
    /// The small rotation φ about NED axes taking the estimated attitude
    /// to the true one (C_true ≈ (I + [φ×]) C_est), rad: the filter's
    /// attitude error state.
    pub attitude_ned_rad: Vector3<f64>,
    /// Roll, pitch and heading of the estimate less the truth's (wrapped to
    /// ±π), rad: what the seed plots.
    pub euler_rad: Vector3<f64>,
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    a - t * ((a + std::f64::consts::PI) / t).floor()
}

impl NavErrors {
    pub fn between(estimate: &NavState, truth: &NavState) -> NavErrors {
        let position_ned_m = earth::ned_offset_m(&truth.position, &estimate.position);
        let velocity_ned_m_per_s = estimate.velocity_ned_m_per_s - truth.velocity_ned_m_per_s;
        let attitude_ned_rad = (truth.attitude * estimate.attitude.inverse()).scaled_axis();
        let (re, pe, ye) = estimate.attitude.euler_angles();
        let (rt, pt, yt) = truth.attitude.euler_angles();
        let euler_rad = Vector3::new(wrap(re - rt), wrap(pe - pt), wrap(ye - yt));
        NavErrors { position_ned_m, velocity_ned_m_per_s, attitude_ned_rad, euler_rad }
    }

    /// The error state the filter estimates: position, velocity, attitude.
    /// The filter's error is estimate − truth for position and velocity and
    /// φ for attitude, the same signs as its correction.
    pub fn state(&self) -> SVector<f64, 9> {
        let mut x = SVector::<f64, 9>::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&self.position_ned_m);
        x.fixed_rows_mut::<3>(3).copy_from(&self.velocity_ned_m_per_s);
        x.fixed_rows_mut::<3>(6).copy_from(&self.attitude_ned_rad);
        x
    }
}

/// NEES of the three groups and of all nine: e_gᵀ P_g⁻¹ e_g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nees {
    pub position: f64,
    pub velocity: f64,
    pub attitude: f64,
    pub all: f64,
}

/// The NEES of `errors` under the filter's `covariance` (in
/// [`NavErrors::state`]'s order). A singular block gives NaN.
pub fn nees(errors: &NavErrors, covariance: &SMatrix<f64, 9, 9>) -> Nees {
    let e = errors.state();
    let block = |i: usize| {
        let p: SMatrix<f64, 3, 3> = covariance.fixed_view::<3, 3>(i, i).into_owned();
        let x: Vector3<f64> = e.fixed_rows::<3>(i).into_owned();
        p.cholesky().map_or(f64::NAN, |c| x.dot(&c.solve(&x)))
    };
    let all = covariance.cholesky().map_or(f64::NAN, |c| e.dot(&c.solve(&e)));
    Nees { position: block(0), velocity: block(3), attitude: block(6), all }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::Position;
    use nalgebra::UnitQuaternion;

    #[test]
    fn errors_have_the_filters_signs_and_nees_is_the_mahalanobis_distance() {
        let truth = NavState {
            position: Position { latitude_rad: 0.8, longitude_rad: 0.1, height_m: 500.0 },
            velocity_ned_m_per_s: Vector3::new(10.0, 0.0, 0.0),
            attitude: UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0),
        };
        let phi = Vector3::new(0.0, 0.0, 0.01);
        let estimate = NavState {
            position: earth::offset_position(&truth.position, &Vector3::new(1.0, -2.0, 0.5)),
            velocity_ned_m_per_s: Vector3::new(10.1, 0.0, 0.0),
            // C_est = exp(−φ) C_true.
            attitude: UnitQuaternion::from_scaled_axis(-phi) * truth.attitude,
        };
        let e = NavErrors::between(&estimate, &truth);
        assert!((e.position_ned_m - Vector3::new(1.0, -2.0, 0.5)).norm() < 1e-6, "{e:?}");
        assert!((e.velocity_ned_m_per_s.x - 0.1).abs() < 1e-12);
        assert!((e.attitude_ned_rad - phi).norm() < 1e-12);
        // Heading 1 rad est 0.99 rad: −0.01 in the Euler difference.
        assert!((e.euler_rad.z + 0.01).abs() < 1e-12, "{:?}", e.euler_rad);
        let p = SMatrix::<f64, 9, 9>::from_diagonal(&SVector::<f64, 9>::from_element(0.25));
        let n = nees(&e, &p);
        assert!((n.position - (1.0 + 4.0 + 0.25) / 0.25).abs() < 1e-5, "{n:?}");
        assert!((n.all - n.position - n.velocity - n.attitude).abs() < 1e-9);
    }

    #[test]
    fn heading_errors_wrap() {
        assert!((wrap(2.0 * std::f64::consts::PI - 0.1) + 0.1).abs() < 1e-12);
        assert!((wrap(-0.1) + 0.1).abs() < 1e-15);
    }
}
