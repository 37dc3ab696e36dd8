//! Inverse strapdown (redundant-IMU paper §5.2, Eq. 47, in a local frame
//! without Earth rate): the ideal angular rate and specific force at an
//! IMU's mount, in the sensor frame, from a body's motion.
//!
//! Eq. 47 differences the reference attitude and velocity between samples:
//! `ω = Δθ/Δt`, `f = R·(Δv/Δt) − g`. We do the same over each sample
//! interval, the way an IMU's integrating front end does: the gyro reads
//! the rotation turned since the last sample over the interval, and the
//! accelerometers the mean specific force, each physics step's in the
//! sensor's own orientation at that step. A strike shorter than a sample
//! interval is therefore not missed.

use rapier3d_f64::math::{Rotation, Vector};

use super::mount::ImuMount;
pub use crate::motion::BodyMotion;

/// The ideal reading of a triad pair, sensor frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct IdealReading {
    pub gyro_rad_per_s: [f64; 3],
    pub specific_force_m_per_s2: [f64; 3],
}

/// Inverse strapdown for one mounted IMU.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Strapdown {
    lever: Vector,
    body_from_sensor: Rotation,
    gravity: Vector,
    /// The sensor's orientation in the world at the last sample.
    at_sample: Option<Rotation>,
    /// The mount point's velocity after the last physics step.
    last_velocity: Vector,
    /// ∫ f dt in the sensor frame since the last sample, and its span.
    force_integral: Vector,
    elapsed_s: f64,
}

impl Strapdown {
    /// `gravity_m_per_s2`: the world's gravity vector (Rapier's).
    pub fn new(mount: &ImuMount, gravity_m_per_s2: Vector) -> Self {
        Self {
            lever: mount.lever(),
            body_from_sensor: mount.orientation.body_from_sensor().unwrap_or(Rotation::IDENTITY),
            gravity: gravity_m_per_s2,
            at_sample: None,
            last_velocity: Vector::ZERO,
            force_integral: Vector::ZERO,
            elapsed_s: 0.0,
        }
    }

    fn world_from_sensor(&self, m: &BodyMotion) -> Rotation {
        m.pose.rotation * self.body_from_sensor
    }

    /// The first sample, from the instant alone: the body's rate, and
    /// gravity's reaction plus the mount's centripetal acceleration (the
    /// angular acceleration is not known yet).
    pub fn start(&mut self, m: &BodyMotion) -> IdealReading {
        let r = self.world_from_sensor(m);
        let p = m.pose.transform_point(self.lever) - m.center_of_mass_m;
        let w = m.angvel_rad_per_s;
        let centripetal = w.cross(w.cross(p));
        self.at_sample = Some(r);
        self.last_velocity = m.point_velocity(self.lever);
        self.force_integral = Vector::ZERO;
        self.elapsed_s = 0.0;
        IdealReading {
            gyro_rad_per_s: r.inverse().mul_vec3(w).to_array(),
            specific_force_m_per_s2: r.inverse().mul_vec3(centripetal - self.gravity).to_array(),
        }
    }

    /// After each physics step of `dt_s`, with the body's new motion.
    pub fn advance(&mut self, m: &BodyMotion, dt_s: f64) {
        let v = m.point_velocity(self.lever);
        let a = (v - self.last_velocity) / dt_s;
        self.last_velocity = v;
        let f_sensor = self.world_from_sensor(m).inverse().mul_vec3(a - self.gravity);
        self.force_integral += f_sensor * dt_s;
        self.elapsed_s += dt_s;
    }

    /// A sample at the body's current motion, over the interval since the
    /// last one: the rotation turned (as a rotation vector in the sensor
    /// frame) over the interval, and the mean specific force.
    pub fn sample(&mut self, m: &BodyMotion) -> IdealReading {
        let now = self.world_from_sensor(m);
        let Some(before) = self.at_sample.filter(|_| self.elapsed_s > 0.0) else {
            return self.start(m);
        };
        let turned = (before.inverse() * now).to_scaled_axis();
        let h = self.elapsed_s;
        let reading = IdealReading {
            gyro_rad_per_s: (turned / h).to_array(),
            specific_force_m_per_s2: (self.force_integral / h).to_array(),
        };
        self.at_sample = Some(now);
        self.force_integral = Vector::ZERO;
        self.elapsed_s = 0.0;
        reading
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::imu::mount::MountOrientation;
    use rapier3d_f64::math::Pose;

    const G: f64 = crate::PAPER_GRAVITY_M_PER_S2;

    /// A point on a body turning about the world z axis through the origin
    /// at `angle`, `rate` (a pendulum's link): its motion.
    fn turning(angle: f64, rate: f64) -> BodyMotion {
        BodyMotion {
            pose: Pose::from_rotation(Rotation::from_rotation_z(angle)),
            linvel_m_per_s: Vector::ZERO,
            angvel_rad_per_s: Vector::new(0.0, 0.0, rate),
            center_of_mass_m: Vector::ZERO,
        }
    }

    fn mount(lever: [f64; 3], orientation: MountOrientation) -> ImuMount {
        ImuMount { lever_arm_m: lever, orientation }
    }

    #[test]
    fn at_rest_the_accelerometers_read_gravity_in_the_sensor_frame() {
        let mut s = Strapdown::new(&mount([0.0, -0.14, 0.0], MountOrientation::Aligned), Vector::new(0.0, -G, 0.0));
        let r = s.start(&turning(0.4, 0.0));
        assert_eq!(r.gyro_rad_per_s, [0.0; 3]);
        let f = r.specific_force_m_per_s2;
        assert!((f[0] - G * 0.4f64.sin()).abs() < 1e-12 && (f[1] - G * 0.4f64.cos()).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn a_steady_spin_reads_its_rate_and_the_centripetal_acceleration() {
        // Hanging at 0 turning at 2 rad/s, 0.1 m below the pivot: the point
        // accelerates 0.4 m/s² toward the pivot, on top of gravity.
        let mut s = Strapdown::new(&mount([0.0, -0.1, 0.0], MountOrientation::Aligned), Vector::new(0.0, -G, 0.0));
        let dt = 1e-4;
        s.start(&turning(-0.01, 2.0));
        for k in 1..=100 {
            s.advance(&turning(-0.01 + 2.0 * dt * k as f64, 2.0), dt);
        }
        let r = s.sample(&turning(-0.01 + 2.0 * 0.01, 2.0));
        assert!((r.gyro_rad_per_s[2] - 2.0).abs() < 1e-9, "{:?}", r.gyro_rad_per_s);
        // The mean over ±0.01 rad of swing about hanging: gravity ≈ G·cos.
        let f = r.specific_force_m_per_s2;
        assert!((f[1] - (G + 0.4)).abs() < 2e-3, "{f:?}");
        assert!(f[0].abs() < 2e-3, "{f:?}");
    }

    #[test]
    fn a_turned_mount_reads_in_its_own_axes() {
        // Sensor turned 90° about body z: the body's y is the sensor's −x.
        let o = MountOrientation::Euler { roll_rad: 0.0, pitch_rad: 0.0, yaw_rad: 90f64.to_radians() };
        let mut s = Strapdown::new(&mount([0.0; 3], o), Vector::new(0.0, -G, 0.0));
        let f = s.start(&turning(0.0, 0.0)).specific_force_m_per_s2;
        assert!((f[0] - G).abs() < 1e-12 && f[1].abs() < 1e-12, "{f:?}");
        // Turned 90° about y (sensor x along body −z): a body z rate appears
        // on the sensor's −x.
        let o = MountOrientation::Eq39 { lambda_rad: 90f64.to_radians(), phi_rad: 0.0 };
        let mut s = Strapdown::new(&mount([0.0; 3], o), Vector::new(0.0, -G, 0.0));
        let w = s.start(&turning(0.0, 1.5)).gyro_rad_per_s;
        assert!((w[0] + 1.5).abs() < 1e-12, "{w:?}");
    }

    #[test]
    fn a_linear_acceleration_adds_to_gravity() {
        let moving = |v: f64| BodyMotion {
            pose: Pose::IDENTITY,
            linvel_m_per_s: Vector::new(v, 0.0, 0.0),
            angvel_rad_per_s: Vector::ZERO,
            center_of_mass_m: Vector::ZERO,
        };
        let mut s = Strapdown::new(&mount([0.0, 1.0, 0.0], MountOrientation::Aligned), Vector::new(0.0, -G, 0.0));
        s.start(&moving(0.0));
        for k in 1..=10 {
            s.advance(&moving(0.3 * k as f64 * 0.001), 0.001);
        }
        let f = s.sample(&moving(0.003)).specific_force_m_per_s2;
        assert!((f[0] - 0.3).abs() < 1e-9 && (f[1] - G).abs() < 1e-9, "{f:?}");
    }
}
