//! Inverse strapdown (redundant-IMU seed §5.2, Eq. 47): the outputs of a
//! perfect IMU that rides the reference trajectory, Earth rate, transport
//! rate and gravity included, for an IMU at any lever arm and orientation
//! on the body, so that an array of them can be emulated from one
//! trajectory.
//!
//! Eq. 47 differences the reference between samples: the gyros read the
//! rotation turned over the interval against the inertial frame
//! (`ω = 2u/Δt`, u the vector part of the attitude increment), the
//! accelerometers the mean specific force `f^b = C_n^b(a^n − g^n +
//! (2ω_ie^n + ω_en^n) × v^n)`. We take both over each sample interval, the
//! way an IMU's integrating front end does, from the exact attitudes and the
//! integrals the trajectory carries; then the readings of a sampled IMU are
//! the reference's to rounding, and a mechanization fed them can only err
//! by its own approximations.
//!
//! Errors are not added here: the caller passes these readings through the
//! sensor error model (`models::sensors::imu`, seed §5.3) per IMU.

use nalgebra::{UnitQuaternion, Vector3};

use crate::earth;
use crate::trajectory::TrajectorySample;

/// Where an IMU sits on the body, and how it is turned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuPlacement {
    /// The sensor's origin in body axes from the body's origin (the point
    /// the trajectory describes), m.
    pub lever_arm_b_m: Vector3<f64>,
    /// Sensor axes to body axes, C_s^b.
    pub body_from_sensor: UnitQuaternion<f64>,
}

impl Default for ImuPlacement {
    /// At the body's origin, along its axes.
    fn default() -> Self {
        Self { lever_arm_b_m: Vector3::zeros(), body_from_sensor: UnitQuaternion::identity() }
    }
}

/// One perfect reading, in the sensor's axes: the means over the interval
/// that ends at `time_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerfectReading {
    /// The end of the interval, s.
    pub time_s: f64,
    /// The interval, s.
    pub dt_s: f64,
    /// The rotation turned against the inertial frame over the interval,
    /// as a rotation vector over dt, rad/s.
    pub gyro_rad_per_s: Vector3<f64>,
    /// The mean specific force in the sensor's turning axes, m/s².
    pub accel_m_per_s2: Vector3<f64>,
}

impl ImuPlacement {
    /// The perfect reading over the interval from `previous` to `current`,
    /// two consecutive samples of one trajectory (`current` carries the
    /// interval's integrals).
    pub fn reading(&self, previous: &TrajectorySample, current: &TrajectorySample) -> PerfectReading {
        let dt = current.time_s - previous.time_s;
        let sensor_from_body = self.body_from_sensor.inverse();
        // Eq. 47's gyro row: the attitude increment against the inertial
        // frame, in the body axes at the start of the interval.
        let turned_b = (previous.attitude_inertial.inverse() * current.attitude_inertial).scaled_axis();
        let l = self.lever_arm_b_m;
        // A point at l accelerates by ω̇×l + ω×(ω×l) more than the origin.
        // ∫ω̇ dt is the change of ω_ib^b, a segment's jump included (each
        // sample holds the rate from its instant on), and ∫[ω×]² dt the
        // trajectory integrated.
        let rate_change = current.angular_rate_ib_b_rad_per_s - previous.angular_rate_ib_b_rad_per_s;
        let kinematic = rate_change.cross(&l) + current.centripetal_integral_per_s * l;
        // And it feels its own gravitation: the normal gravity there, less
        // the Earth's centripetal pull at l, which ω×(ω×l) already holds
        // (ω_ib contains ω_ie). It changes slowly: the mean of the two ends.
        let gravitation_change_b = |s: &TrajectorySample| {
            let l_n = s.state.attitude * l;
            let w_ie = earth::earth_rate_ned_rad_per_s(s.state.position.latitude_rad);
            let dg = earth::gravity_difference_ned_m_per_s2(&s.state.position, &l_n) + w_ie.cross(&w_ie.cross(&l_n));
            s.state.attitude.inverse() * dg
        };
        let gravitation = (gravitation_change_b(previous) + gravitation_change_b(current)) * (0.5 * dt);
        let dv_b = current.specific_force_integral_b_m_per_s + kinematic - gravitation;
        PerfectReading {
            time_s: current.time_s,
            dt_s: dt,
            gyro_rad_per_s: sensor_from_body * turned_b / dt,
            accel_m_per_s2: sensor_from_body * dv_b / dt,
        }
    }

    /// One reading per interval of `samples` (one fewer than the samples).
    pub fn emulate(&self, samples: &[TrajectorySample]) -> Vec<PerfectReading> {
        samples.windows(2).map(|w| self.reading(&w[0], &w[1])).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{InitialDefinition, MotionDefinition, SegmentDefinition};

    const LAT_DEG: f64 = 46.5;

    fn trajectory(segments: Vec<SegmentDefinition>) -> Vec<TrajectorySample> {
        let initial = InitialDefinition {
            latitude_deg: LAT_DEG,
            longitude_deg: 6.6,
            height_m: 400.0,
            velocity_ned_m_per_s: [0.0; 3],
            attitude_wxyz: [1.0, 0.0, 0.0, 0.0],
        };
        MotionDefinition { initial, segments }.validate().unwrap().sample(100.0).unwrap()
    }

    #[test]
    fn a_stationary_imu_reads_the_earth_rate_and_gravity_reaction_in_its_axes() {
        let samples = trajectory(vec![SegmentDefinition { duration_s: 1.0, ..Default::default() }]);
        let lat = LAT_DEG.to_radians();
        let g = earth::normal_gravity_m_per_s2(lat, 400.0);
        let w = earth::EARTH_RATE_RAD_PER_S;
        // Body along NED: x north sees ω cos φ, z down sees −ω sin φ; the
        // accelerometers hold the body up, −g along down. The gyro's 1e-14
        // rad/s is rounding: a 1e-16 quaternion increment over 10 ms.
        for r in ImuPlacement::default().emulate(&samples) {
            assert!((r.gyro_rad_per_s - Vector3::new(w * lat.cos(), 0.0, -w * lat.sin())).norm() < 1e-13, "{r:?}");
            assert!((r.accel_m_per_s2 - Vector3::new(0.0, 0.0, -g)).norm() < 1e-12, "{r:?}");
        }
        // Turned 90° about body y, the sensor's x is the body's −z (up): it
        // reads +g and the Earth rate's up part; its z (north) the north part.
        let turned = ImuPlacement {
            body_from_sensor: UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 90f64.to_radians()),
            ..Default::default()
        };
        let r = turned.reading(&samples[0], &samples[1]);
        assert!((r.accel_m_per_s2 - Vector3::new(g, 0.0, 0.0)).norm() < 1e-12, "{r:?}");
        assert!((r.gyro_rad_per_s - Vector3::new(w * lat.sin(), 0.0, w * lat.cos())).norm() < 1e-13, "{r:?}");
        // At rest, an IMU on a lever arm reads the gravity of its own point:
        // 1 m higher (body z is down), 3.1e-6 m/s² less.
        let above = ImuPlacement { lever_arm_b_m: Vector3::new(0.0, 0.0, -1.0), ..Default::default() };
        let z = above.reading(&samples[0], &samples[1]).accel_m_per_s2.z;
        let expected = -earth::normal_gravity_m_per_s2(lat, 401.0);
        assert!((z - expected).abs() < 1e-12 && (z + g) > 3e-6, "{z} {expected}");
    }

    #[test]
    fn a_spinning_imu_off_the_axis_reads_its_centripetal_acceleration() {
        // Spin at 60°/s about body z (down); a sensor 0.5 m along body x is
        // pulled toward the axis by ω²·0.5 m.
        let spin =
            SegmentDefinition { duration_s: 1.0, angular_rate_deg_per_s: [0.0, 0.0, 60.0], ..Default::default() };
        let samples = trajectory(vec![spin]);
        let rate = 60f64.to_radians();
        let p = ImuPlacement { lever_arm_b_m: Vector3::new(0.5, 0.0, 0.0), ..Default::default() };
        let r = p.reading(&samples[50], &samples[51]);
        // The Earth rate adds 2ωω_ie·0.5 ≈ 5e-5 m/s² at most.
        assert!((r.accel_m_per_s2.x + rate * rate * 0.5).abs() < 1e-4, "{r:?}");
        assert!((r.gyro_rad_per_s.z - rate).abs() < 1e-4, "{r:?}");
        // At the origin no centripetal term.
        let r0 = ImuPlacement::default().reading(&samples[50], &samples[51]);
        assert!(r0.accel_m_per_s2.x.abs() < 1e-9, "{r0:?}");
    }

    #[test]
    fn spinning_up_moves_an_offset_sensor_by_the_rate_step_times_the_lever() {
        // A rate step at 0.005 s (mid-interval): the mount point's velocity
        // jumps by Δω × l inside the first interval.
        let still = SegmentDefinition { duration_s: 0.005, ..Default::default() };
        let spin =
            SegmentDefinition { duration_s: 0.995, angular_rate_deg_per_s: [0.0, 0.0, 10.0], ..Default::default() };
        let samples = trajectory(vec![still, spin]);
        let p = ImuPlacement { lever_arm_b_m: Vector3::new(1.0, 0.0, 0.0), ..Default::default() };
        let r = p.reading(&samples[0], &samples[1]);
        let expected_y = 10f64.to_radians() * 1.0 / 0.01;
        assert!((r.accel_m_per_s2.y - expected_y).abs() < 1e-6, "{r:?}");
        // The gyro reads the half interval turned at 10°/s.
        assert!(
            (r.gyro_rad_per_s.z
                - (0.5 * 10f64.to_radians() - earth::EARTH_RATE_RAD_PER_S * LAT_DEG.to_radians().sin()))
            .abs()
                < 1e-9
        );
    }
}
