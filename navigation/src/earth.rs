//! The Earth as the navigation equations see it (redundant-IMU seed Eq. 35,
//! §2.5.1, and Eq. 47, §5.2): the WGS-84 ellipsoid, its normal gravity, the
//! Earth rate and the transport rate in the local-level NED frame, and the
//! frames' orientations.
//!
//! The seed names the terms (`g^n`, `ω_ie^n`, `ω_en^n`) but gives no model
//! for them; we use the WGS-84 defining constants and Somigliana's closed
//! form, the model a GPS/INS of the seed's kind works with.

use nalgebra::{UnitQuaternion, Vector3};

/// WGS-84 semi-major axis a (equatorial radius), m.
pub const SEMI_MAJOR_AXIS_M: f64 = 6_378_137.0;
/// WGS-84 flattening f = (a − b)/a.
pub const FLATTENING: f64 = 1.0 / 298.257_223_563;
/// WGS-84 rotation rate of the Earth against the inertial frame, rad/s.
pub const EARTH_RATE_RAD_PER_S: f64 = 7.292_115e-5;
/// WGS-84 gravitational constant GM (atmosphere included), m³/s².
pub const GM_M3_PER_S2: f64 = 3.986_004_418e14;
/// WGS-84 normal gravity on the ellipsoid at the equator, m/s².
pub const EQUATORIAL_GRAVITY_M_PER_S2: f64 = 9.780_325_335_9;
/// WGS-84 normal gravity on the ellipsoid at the poles, m/s².
pub const POLAR_GRAVITY_M_PER_S2: f64 = 9.832_184_937_8;

/// First eccentricity squared, e² = f(2 − f).
pub const ECCENTRICITY_SQUARED: f64 = FLATTENING * (2.0 - FLATTENING);
/// Semi-minor axis b = a(1 − f) (polar radius), m.
pub const SEMI_MINOR_AXIS_M: f64 = SEMI_MAJOR_AXIS_M * (1.0 - FLATTENING);

/// A point on or above the ellipsoid, in geodetic coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Position {
    /// Geodetic latitude, rad, north positive (the angle of the ellipsoid's
    /// normal with the equatorial plane).
    pub latitude_rad: f64,
    /// Longitude, rad, east positive.
    pub longitude_rad: f64,
    /// Height above the ellipsoid along its normal, m.
    pub height_m: f64,
}

/// Radius of curvature in the meridian (north–south), M, m: how far the
/// point moves north per radian of latitude, at zero height.
pub fn meridian_radius_m(latitude_rad: f64) -> f64 {
    let s = latitude_rad.sin();
    let w2 = 1.0 - ECCENTRICITY_SQUARED * s * s;
    SEMI_MAJOR_AXIS_M * (1.0 - ECCENTRICITY_SQUARED) / (w2 * w2.sqrt())
}

/// Radius of curvature in the prime vertical (east–west), N, m: the
/// distance along the normal from the surface to the polar axis; a point
/// moves east (N + h)·cos φ per radian of longitude.
pub fn prime_vertical_radius_m(latitude_rad: f64) -> f64 {
    let s = latitude_rad.sin();
    SEMI_MAJOR_AXIS_M / (1.0 - ECCENTRICITY_SQUARED * s * s).sqrt()
}

/// Normal gravity γ (gravitation plus the centrifugal pull of the Earth's
/// rotation, along the ellipsoid normal), m/s², at `latitude_rad` and
/// `height_m` above the ellipsoid.
///
/// On the ellipsoid, Somigliana's formula; above it, the second-order
/// series in h/a of the WGS-84 definition. The series is good to a few
/// 1e-6 m/s² up to tens of kilometres, far beyond any trajectory here.
pub fn normal_gravity_m_per_s2(latitude_rad: f64, height_m: f64) -> f64 {
    let a = SEMI_MAJOR_AXIS_M;
    let b = SEMI_MINOR_AXIS_M;
    let s2 = latitude_rad.sin().powi(2);
    // Somigliana's constant k = bγ_p/(aγ_e) − 1.
    let k = b * POLAR_GRAVITY_M_PER_S2 / (a * EQUATORIAL_GRAVITY_M_PER_S2) - 1.0;
    let on_ellipsoid = EQUATORIAL_GRAVITY_M_PER_S2 * (1.0 + k * s2) / (1.0 - ECCENTRICITY_SQUARED * s2).sqrt();
    // m = ω²a²b/GM, the ratio of centrifugal to gravitational pull at the
    // equator, which sets how fast γ falls with height.
    let m = EARTH_RATE_RAD_PER_S.powi(2) * a * a * b / GM_M3_PER_S2;
    let h = height_m;
    on_ellipsoid * (1.0 - 2.0 / a * (1.0 + FLATTENING + m - 2.0 * FLATTENING * s2) * h + 3.0 * h * h / (a * a))
}

/// The gravity vector g^n in NED, m/s²: normal gravity points down the
/// ellipsoid normal, so it has no horizontal part.
pub fn gravity_ned_m_per_s2(position: &Position) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, normal_gravity_m_per_s2(position.latitude_rad, position.height_m))
}

/// The Earth rate ω_ie^n in NED, rad/s: the Earth's spin axis seen from the
/// local level, north and up (so −down) components.
pub fn earth_rate_ned_rad_per_s(latitude_rad: f64) -> Vector3<f64> {
    Vector3::new(EARTH_RATE_RAD_PER_S * latitude_rad.cos(), 0.0, -EARTH_RATE_RAD_PER_S * latitude_rad.sin())
}

/// The transport rate ω_en^n in NED, rad/s: how fast the local-level frame
/// turns against the Earth because the point moves over the curved
/// ellipsoid at `velocity_ned_m_per_s`.
pub fn transport_rate_ned_rad_per_s(position: &Position, velocity_ned_m_per_s: &Vector3<f64>) -> Vector3<f64> {
    let n_h = prime_vertical_radius_m(position.latitude_rad) + position.height_m;
    let m_h = meridian_radius_m(position.latitude_rad) + position.height_m;
    let (v_n, v_e) = (velocity_ned_m_per_s.x, velocity_ned_m_per_s.y);
    Vector3::new(v_e / n_h, -v_n / m_h, -v_e * position.latitude_rad.tan() / n_h)
}

/// The rates of latitude, longitude and height, rad/s, rad/s, m/s: the
/// position row of Eq. 35 (ṙ = D⁻¹v) for a NED velocity.
pub fn position_rates(position: &Position, velocity_ned_m_per_s: &Vector3<f64>) -> [f64; 3] {
    let n_h = prime_vertical_radius_m(position.latitude_rad) + position.height_m;
    let m_h = meridian_radius_m(position.latitude_rad) + position.height_m;
    let v = velocity_ned_m_per_s;
    [v.x / m_h, v.y / (n_h * position.latitude_rad.cos()), -v.z]
}

/// The orientation of the NED frame in the Earth-fixed frame (ECEF: x at
/// latitude and longitude 0, z the spin axis), C_n^e as a quaternion: turn
/// about east by −(φ + 90°), which points north at the pole, then about the
/// spin axis by the longitude.
pub fn ecef_from_ned(latitude_rad: f64, longitude_rad: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), longitude_rad)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -latitude_rad - std::f64::consts::FRAC_PI_2)
}

/// The orientation of the Earth-fixed frame in the inertial frame at
/// `time_s`, C_e^i: the inertial frame is the Earth-fixed one at t = 0, and
/// the Earth has since turned ω_ie·t about its axis.
pub fn inertial_from_ecef(time_s: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), EARTH_RATE_RAD_PER_S * time_s)
}

/// How normal gravity at a point a small `offset_ned_m` away differs from
/// gravity at `position`, both in `position`'s NED axes, m/s², to first
/// order in offset/R: the vertical part falls with height (the free-air
/// gradient) and grows toward the poles, and the horizontal part points back toward `position`
/// because the normal there is turned by offset/R. An IMU on a lever arm
/// feels this, and a mechanization at its own position assumes it.
pub fn gravity_difference_ned_m_per_s2(position: &Position, offset_ned_m: &Vector3<f64>) -> Vector3<f64> {
    let (lat, h) = (position.latitude_rad, position.height_m);
    let g = normal_gravity_m_per_s2(lat, h);
    let m_h = meridian_radius_m(lat) + h;
    let n_h = prime_vertical_radius_m(lat) + h;
    Vector3::new(
        -g * offset_ned_m.x / m_h,
        -g * offset_ned_m.y / n_h,
        normal_gravity_m_per_s2(lat + offset_ned_m.x / m_h, h - offset_ned_m.z) - g,
    )
}

/// The metres between two nearby positions, north, east and down: the
/// differences of latitude and longitude scaled by the radii at `a`. For
/// the errors of a navigation solution against its reference.
pub fn ned_offset_m(a: &Position, b: &Position) -> Vector3<f64> {
    let m_h = meridian_radius_m(a.latitude_rad) + a.height_m;
    let n_h = prime_vertical_radius_m(a.latitude_rad) + a.height_m;
    Vector3::new(
        (b.latitude_rad - a.latitude_rad) * m_h,
        (b.longitude_rad - a.longitude_rad) * n_h * a.latitude_rad.cos(),
        -(b.height_m - a.height_m),
    )
}

/// The position a small `offset_ned_m` (north, east, down, m) away from
/// `a`: the inverse of [`ned_offset_m`], with the radii at `a`. For lever
/// arms, GPS errors and a filter's position correction.
pub fn offset_position(a: &Position, offset_ned_m: &Vector3<f64>) -> Position {
    let m_h = meridian_radius_m(a.latitude_rad) + a.height_m;
    let n_h = prime_vertical_radius_m(a.latitude_rad) + a.height_m;
    Position {
        latitude_rad: a.latitude_rad + offset_ned_m.x / m_h,
        longitude_rad: a.longitude_rad + offset_ned_m.y / (n_h * a.latitude_rad.cos()),
        height_m: a.height_m - offset_ned_m.z,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn gravity_on_the_ellipsoid_is_the_wgs84_value_at_equator_pole_and_45_degrees() {
        let g0 = normal_gravity_m_per_s2(0.0, 0.0);
        let g90 = normal_gravity_m_per_s2(90f64.to_radians(), 0.0);
        assert!(close(g0, 9.780_325_335_9, 1e-10), "{g0}");
        assert!(close(g90, 9.832_184_937_8, 1e-9), "{g90}");
        // WGS-84's 45° value, 9.8061978 (GRS80's 9.8061992 is 1.4e-6 higher
        // with its equatorial gravity): k and e² are in the right places.
        let g45 = normal_gravity_m_per_s2(45f64.to_radians(), 0.0);
        assert!(close(g45, 9.806_197_77, 1e-8), "{g45}");
    }

    #[test]
    fn gravity_falls_with_height_at_the_free_air_gradient() {
        // ≈ −3.086e-6 s⁻² per metre at mid latitudes.
        let lat = 45f64.to_radians();
        let slope = (normal_gravity_m_per_s2(lat, 1000.0) - normal_gravity_m_per_s2(lat, 0.0)) / 1000.0;
        assert!(close(slope, -3.086e-6, 5e-9), "{slope}");
        assert!(gravity_ned_m_per_s2(&Position { height_m: 100.0, ..Default::default() }).xy().norm() == 0.0);
    }

    #[test]
    fn radii_are_a_and_b_squared_over_a_at_the_equator_and_a_squared_over_b_at_the_pole() {
        let a = SEMI_MAJOR_AXIS_M;
        let b = SEMI_MINOR_AXIS_M;
        assert!(close(prime_vertical_radius_m(0.0), a, 1e-6));
        assert!(close(meridian_radius_m(0.0), b * b / a, 1e-6), "{}", meridian_radius_m(0.0));
        assert!(close(meridian_radius_m(0.0), 6_335_439.327, 1e-3));
        let pole = 90f64.to_radians();
        assert!(close(meridian_radius_m(pole), a * a / b, 1e-6));
        assert!(close(prime_vertical_radius_m(pole), 6_399_593.626, 1e-3));
        assert!(close(b, 6_356_752.314_2, 1e-4), "{b}");
    }

    #[test]
    fn earth_rate_points_along_the_spin_axis() {
        let lat = 30f64.to_radians();
        let w = earth_rate_ned_rad_per_s(lat);
        assert!(close(w.norm(), EARTH_RATE_RAD_PER_S, 1e-18));
        // In ECEF the NED vector is along +z whatever the longitude.
        let e = ecef_from_ned(lat, 1.234) * w;
        assert!(close(e.z, EARTH_RATE_RAD_PER_S, 1e-18) && e.xy().norm() < 1e-18, "{e:?}");
    }

    #[test]
    fn ned_axes_point_north_east_down_in_ecef() {
        let (lat, lon) = (0.7f64, -0.3f64);
        let c = ecef_from_ned(lat, lon);
        let up = Vector3::new(lat.cos() * lon.cos(), lat.cos() * lon.sin(), lat.sin());
        let east = Vector3::new(-lon.sin(), lon.cos(), 0.0);
        assert!((c * Vector3::z() + up).norm() < 1e-15);
        assert!((c * Vector3::y() - east).norm() < 1e-15);
        let north = Vector3::new(-lat.sin() * lon.cos(), -lat.sin() * lon.sin(), lat.cos());
        assert!((c * Vector3::x() - north).norm() < 1e-15);
    }

    #[test]
    fn gravity_a_little_away_is_the_model_there_turned_into_the_local_axes() {
        let p = Position { latitude_rad: 0.8, longitude_rad: 0.1, height_m: 300.0 };
        let offset = Vector3::new(40.0, -25.0, -60.0);
        let d = gravity_difference_ned_m_per_s2(&p, &offset);
        // The same from the full model: the point's own NED gravity, turned
        // through ECEF into p's axes.
        let m_h = meridian_radius_m(p.latitude_rad) + p.height_m;
        let n_h = prime_vertical_radius_m(p.latitude_rad) + p.height_m;
        let q = Position {
            latitude_rad: p.latitude_rad + offset.x / m_h,
            longitude_rad: p.longitude_rad + offset.y / (n_h * p.latitude_rad.cos()),
            height_m: p.height_m - offset.z,
        };
        let turn =
            ecef_from_ned(p.latitude_rad, p.longitude_rad).inverse() * ecef_from_ned(q.latitude_rad, q.longitude_rad);
        let expected = turn * gravity_ned_m_per_s2(&q) - gravity_ned_m_per_s2(&p);
        // What is left is second order, (offset/R)²·g ≈ 1e-9 m/s².
        assert!((d - expected).norm() < 5e-9, "{d:?} {expected:?}");
        assert!(d.z < 0.0 && d.x < 0.0 && d.y > 0.0, "{d:?}");
    }

    #[test]
    fn transport_rate_turns_the_frame_with_the_motion_over_the_ellipsoid() {
        let p = Position { latitude_rad: 0.5, longitude_rad: 0.0, height_m: 1000.0 };
        // Going north at v, the frame tips about west (−east) at v/(M+h).
        let w = transport_rate_ned_rad_per_s(&p, &Vector3::new(10.0, 0.0, 0.0));
        assert!(close(w.y, -10.0 / (meridian_radius_m(0.5) + 1000.0), 1e-18) && w.x == 0.0 && w.z == 0.0);
        // It is the frame's rotation from the position rates: ω_en = λ̇ cos φ
        // north, −φ̇ east, −λ̇ sin φ down.
        let v = Vector3::new(3.0, -7.0, 1.0);
        let [lat_dot, lon_dot, _] = position_rates(&p, &v);
        let w = transport_rate_ned_rad_per_s(&p, &v);
        let expected = Vector3::new(lon_dot * p.latitude_rad.cos(), -lat_dot, -lon_dot * p.latitude_rad.sin());
        assert!((w - expected).norm() < 1e-20, "{w:?} {expected:?}");
    }
}
