//! Inverse strapdown (redundant-IMU seed §5.2, Eq. 47, in a local frame
//! without Earth rate): the ideal angular rate and specific force at an
//! IMU's mount, in the sensor frame.

/// A point on a body turning about a fixed z axis through the origin, the
/// pendulum rig's link: `lever_xy` is the point in the body frame (m), the
/// body at `angle` (rad) turning at `rate` (rad/s) and accelerating at
/// `accel` (rad/s²), gravity `g` (m/s²) along −y. The sensor axes are the
/// body's. Returns (gyro, specific force).
pub fn planar_reading(angle: f64, rate: f64, accel: f64, lever_xy: [f64; 2], g: f64) -> ([f64; 3], [f64; 3]) {
    let (s, c) = angle.sin_cos();
    // The point in the world frame.
    let p = [c * lever_xy[0] - s * lever_xy[1], s * lever_xy[0] + c * lever_xy[1]];
    // a = α × p + ω × (ω × p), in the plane.
    let a = [-accel * p[1] - rate * rate * p[0], accel * p[0] - rate * rate * p[1]];
    // Specific force f = a − g, with g = (0, −g).
    let f_world = [a[0], a[1] + g];
    // Into the body frame: Rᵀ·f.
    let f_body = [c * f_world[0] + s * f_world[1], -s * f_world[0] + c * f_world[1]];
    ([0.0, 0.0, rate], [f_body[0], f_body[1], 0.0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::imu::attitude::accel_tilt_rad;

    #[test]
    fn at_rest_the_accelerometers_read_gravity_in_the_body_frame() {
        let (w, f) = planar_reading(0.4, 0.0, 0.0, [0.0, -0.14], 9.806);
        assert_eq!(w, [0.0, 0.0, 0.0]);
        assert!(((f[0] * f[0] + f[1] * f[1]).sqrt() - 9.806).abs() < 1e-12);
        assert!((accel_tilt_rad(f) - 0.4).abs() < 1e-12);
    }

    #[test]
    fn a_spinning_point_feels_the_centripetal_acceleration() {
        // Hanging at 0 turning at 2 rad/s, 0.1 m below the pivot: the point
        // accelerates 0.4 m/s² toward the pivot, on top of gravity.
        let (_, f) = planar_reading(0.0, 2.0, 0.0, [0.0, -0.1], 9.806);
        assert!((f[1] - (9.806 + 0.4)).abs() < 1e-12, "{f:?}");
    }
}
