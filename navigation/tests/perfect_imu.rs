//! The mechanization fed the emulated perfect IMU reproduces the reference
//! trajectory (issue #15's first test): 10 minutes at 100 Hz, static and
//! dynamic.

use nalgebra::{UnitQuaternion, Vector3};
use navigation::earth::{ecef_from_ned, ned_offset_m};
use navigation::{
    ImuPlacement, InitialDefinition, Mechanization, MotionDefinition, NavState, SegmentDefinition, TrajectorySample,
};

const RATE_HZ: f64 = 100.0;

fn start(velocity_ned_m_per_s: [f64; 3]) -> InitialDefinition {
    InitialDefinition {
        latitude_deg: 46.52,
        longitude_deg: 6.57,
        height_m: 410.0,
        velocity_ned_m_per_s,
        attitude_wxyz: [1.0, 0.0, 0.0, 0.0],
    }
}

fn seg(duration_s: f64, rate_deg_per_s: [f64; 3], body_accel: [f64; 3]) -> SegmentDefinition {
    SegmentDefinition {
        duration_s,
        angular_rate_deg_per_s: rate_deg_per_s,
        body_acceleration_m_per_s2: Some(body_accel),
        ned_acceleration_m_per_s2: None,
    }
}

fn ned(duration_s: f64, rate_deg_per_s: [f64; 3], accel: [f64; 3]) -> SegmentDefinition {
    SegmentDefinition {
        duration_s,
        angular_rate_deg_per_s: rate_deg_per_s,
        body_acceleration_m_per_s2: None,
        ned_acceleration_m_per_s2: Some(accel),
    }
}

/// A 10-minute drive: alignment, acceleration, coordinated turns both ways,
/// a climb and descent in NED, rolling and pitching, a tumble about all
/// three axes at once, braking to a stop. Segment ends fall off the 100 Hz
/// grid on purpose (0.005 s offsets).
fn dynamic() -> MotionDefinition {
    let v = 20.0;
    let turn = |rate_deg: f64| v * rate_deg.to_radians();
    MotionDefinition {
        initial: start([0.0; 3]),
        segments: vec![
            seg(30.0, [0.0; 3], [0.0; 3]),
            seg(20.0, [0.0; 3], [1.0, 0.0, 0.0]),
            seg(40.005, [0.0; 3], [0.0; 3]),
            // 90° right at 3°/s, centripetal v·ψ̇ along body y.
            seg(30.0, [0.0, 0.0, 3.0], [0.0, turn(3.0), 0.0]),
            seg(20.0, [0.0; 3], [0.0; 3]),
            // 180° left at 6°/s.
            seg(30.0, [0.0, 0.0, -6.0], [0.0, turn(-6.0), 0.0]),
            // Climb at 0.5 m/s² up for 8 s, then level off.
            ned(8.0, [0.0; 3], [0.0, 0.0, -0.5]),
            ned(40.0, [0.0; 3], [0.0; 3]),
            ned(8.0, [0.0; 3], [0.0, 0.0, 0.5]),
            // Roll 10° each way and back while flying straight.
            seg(2.0, [5.0, 0.0, 0.0], [0.0; 3]),
            seg(4.0, [-5.0, 0.0, 0.0], [0.0; 3]),
            seg(2.0, [5.0, 0.0, 0.0], [0.0; 3]),
            // Pitch up and back.
            seg(3.0, [0.0, 4.0, 0.0], [0.0; 3]),
            seg(3.0, [0.0, -4.0, 0.0], [0.0; 3]),
            // A tumble about all three axes with a wandering acceleration.
            seg(10.003, [7.0, -5.0, 9.0], [0.3, -0.4, 0.2]),
            seg(10.0, [-7.0, 5.0, -9.0], [-0.3, 0.4, -0.2]),
            seg(60.0, [0.0; 3], [0.0; 3]),
            // Speed up and slow down through an S-bend.
            seg(10.0, [0.0; 3], [0.5, 0.0, 0.0]),
            seg(40.0, [0.0, 0.0, 2.0], [0.0, 25.0 * 2f64.to_radians(), 0.0]),
            seg(40.0, [0.0, 0.0, -2.0], [0.0, -25.0 * 2f64.to_radians(), 0.0]),
            seg(100.0, [0.0; 3], [0.0; 3]),
            seg(25.0, [0.0; 3], [-1.0, 0.0, 0.0]),
            seg(64.992, [0.0; 3], [0.0; 3]),
        ],
    }
}

struct Errors {
    position_m: f64,
    max_position_m: f64,
    velocity_m_per_s: f64,
    attitude_rad: f64,
}

/// Runs the mechanization of an IMU at `placement` from the reference
/// (the IMU's own initial attitude), returns the errors at the end and the
/// largest position error on the way.
fn navigate(samples: &[TrajectorySample], placement: &ImuPlacement) -> Errors {
    let first = samples[0].state;
    let mut nav = Mechanization::new(NavState { attitude: first.attitude * placement.body_from_sensor, ..first });
    let mut max_position_m: f64 = 0.0;
    for (w, reading) in samples.windows(2).zip(placement.emulate(samples)) {
        nav.step(reading.gyro_rad_per_s, reading.accel_m_per_s2, reading.dt_s);
        let e = ned_offset_m(&w[1].state.position, &nav.state().position).norm();
        max_position_m = max_position_m.max(e);
    }
    let truth = samples.last().unwrap().state;
    let s = nav.state();
    Errors {
        position_m: ned_offset_m(&truth.position, &s.position).norm(),
        max_position_m,
        velocity_m_per_s: (s.velocity_ned_m_per_s - truth.velocity_ned_m_per_s).norm(),
        attitude_rad: (truth.attitude * placement.body_from_sensor).angle_to(&s.attitude),
    }
}

#[test]
fn ten_minutes_static_stay_within_a_millimetre() {
    let def = MotionDefinition { initial: start([0.0; 3]), segments: vec![seg(600.0, [0.0; 3], [0.0; 3])] };
    let samples = def.validate().unwrap().sample(RATE_HZ).unwrap();
    assert_eq!(samples.len(), 60_001);
    let e = navigate(&samples, &ImuPlacement::default());
    eprintln!(
        "static 600 s: position {:.3e} m (max {:.3e}), velocity {:.3e} m/s, attitude {:.3e} rad",
        e.position_m, e.max_position_m, e.velocity_m_per_s, e.attitude_rad
    );
    assert!(e.max_position_m < 1e-3, "{}", e.max_position_m);
    assert!(e.attitude_rad < 1e-9, "{}", e.attitude_rad);
}

#[test]
fn ten_minutes_of_turns_and_accelerations_stay_within_a_metre() {
    let trajectory = dynamic().validate().unwrap();
    assert!((trajectory.duration_s() - 600.0).abs() < 1e-9, "{}", trajectory.duration_s());
    let samples = trajectory.sample(RATE_HZ).unwrap();
    assert_eq!(samples.len(), 60_001);
    // The drive goes somewhere: the test would be empty otherwise.
    let travelled = ned_offset_m(&samples[0].state.position, &samples.last().unwrap().state.position);
    assert!(travelled.norm() > 1000.0, "{travelled:?}");
    let e = navigate(&samples, &ImuPlacement::default());
    eprintln!(
        "dynamic 600 s ({:.0} m from the start): position {:.3e} m (max {:.3e}), velocity {:.3e} m/s, attitude {:.3e} rad",
        travelled.norm(),
        e.position_m,
        e.max_position_m,
        e.velocity_m_per_s,
        e.attitude_rad
    );
    assert!(e.max_position_m < 1.0, "{}", e.max_position_m);
}

#[test]
fn a_turned_imu_navigates_the_same_trajectory() {
    // Emulation and mechanization in the sensor's own axes: the IMU
    // mounted on a skew axis (as one of a redundant array) does as well.
    let samples = dynamic().validate().unwrap().sample(RATE_HZ).unwrap();
    let placement = ImuPlacement {
        lever_arm_b_m: Vector3::zeros(),
        body_from_sensor: UnitQuaternion::from_euler_angles(0.3, -0.9, 2.0),
    };
    let e = navigate(&samples, &placement);
    eprintln!("dynamic 600 s, turned IMU: position {:.3e} m (max {:.3e})", e.position_m, e.max_position_m);
    assert!(e.max_position_m < 1.0, "{}", e.max_position_m);
}

#[test]
fn the_error_is_second_order_in_the_sample_interval() {
    // Halving the interval quarters what is left: the mechanization's
    // midpoint terms, not the reference (whose RK4 substeps are the same at
    // both rates), make the error.
    let trajectory = dynamic().validate().unwrap();
    let error_at = |rate_hz: f64| navigate(&trajectory.sample(rate_hz).unwrap(), &ImuPlacement::default()).position_m;
    let (e100, e200) = (error_at(100.0), error_at(200.0));
    eprintln!(
        "dynamic 600 s: position error {e100:.3e} m at 100 Hz, {e200:.3e} m at 200 Hz (ratio {:.2})",
        e100 / e200
    );
    assert!(e100 / e200 > 3.0 && e100 / e200 < 5.0, "{e100} {e200}");
}

/// The largest position error of the mechanization of an IMU at
/// `placement` against the point of the body it sits at.
fn navigate_mount_point(samples: &[TrajectorySample], placement: &ImuPlacement) -> f64 {
    let l = placement.lever_arm_b_m;
    let mount_point = |s: &TrajectorySample| {
        let p = s.state.position;
        let offset = s.state.attitude * l;
        let m_h = navigation::earth::meridian_radius_m(p.latitude_rad) + p.height_m;
        let n_h = navigation::earth::prime_vertical_radius_m(p.latitude_rad) + p.height_m;
        navigation::Position {
            latitude_rad: p.latitude_rad + offset.x / m_h,
            longitude_rad: p.longitude_rad + offset.y / (n_h * p.latitude_rad.cos()),
            height_m: p.height_m - offset.z,
        }
    };
    let first = samples[0].state;
    let w_en = navigation::earth::transport_rate_ned_rad_per_s(&first.position, &first.velocity_ned_m_per_s);
    let w_eb_b = samples[0].angular_rate_nb_b_rad_per_s + first.attitude.inverse() * w_en;
    // The mount point's own NED frame is turned by l/R against the body
    // origin's (0.3 µrad here, a 3e-6 m/s² tilt of gravity): start in it.
    let start = mount_point(&samples[0]);
    let ned_turn = (ecef_from_ned(start.latitude_rad, start.longitude_rad).inverse()
        * ecef_from_ned(first.position.latitude_rad, first.position.longitude_rad))
    .to_rotation_matrix();
    let mut nav = Mechanization::new(NavState {
        position: start,
        velocity_ned_m_per_s: ned_turn * (first.velocity_ned_m_per_s + first.attitude * w_eb_b.cross(&l)),
        attitude: UnitQuaternion::from_rotation_matrix(&ned_turn) * first.attitude * placement.body_from_sensor,
    });
    let mut max_m: f64 = 0.0;
    for (w, reading) in samples.windows(2).zip(placement.emulate(samples)) {
        nav.step(reading.gyro_rad_per_s, reading.accel_m_per_s2, reading.dt_s);
        max_m = max_m.max(ned_offset_m(&mount_point(&w[1]), &nav.state().position).norm());
    }
    max_m
}

#[test]
fn an_imu_on_a_lever_arm_navigates_its_own_mount_point() {
    // The emulation's lever-arm terms (ω̇ × l, with each segment's rate
    // step, ω × (ω × l), and the gravity of the point itself) are right if
    // the mechanization of the offset IMU follows the point the reference
    // carries at l. What it leaves (0.11 m here, against 0.01 m at the
    // origin) comes from the segments' rate steps: each moves the point by
    // Δω × l within one sample, and a reading cannot say when, so the
    // mechanization turns that step by the mid-interval attitude, off by
    // up to ω·dt/2 (≈ 4e-4 m/s at the tumble). Real motion has no such
    // steps (the next test: without them the lever arm costs nothing);
    // without the gravity of the point it was 0.39 m.
    let samples = dynamic().validate().unwrap().sample(RATE_HZ).unwrap();
    let placement = ImuPlacement {
        lever_arm_b_m: Vector3::new(1.5, -0.8, 0.6),
        body_from_sensor: UnitQuaternion::from_euler_angles(-0.4, 0.7, 1.1),
    };
    let max_m = navigate_mount_point(&samples, &placement);
    eprintln!(
        "dynamic 600 s, IMU at a {:.2} m lever arm: mount-point position error max {max_m:.3e} m",
        placement.lever_arm_b_m.norm()
    );
    assert!(max_m < 1.0, "{max_m}");
}

#[test]
fn without_rate_steps_an_imu_on_a_lever_arm_does_as_well_as_one_at_the_origin() {
    // Ten minutes of circling at 12°/s and 15 m/s from the first instant:
    // the lever arm's centripetal term acts throughout, and no segment
    // steps the rate.
    let rate = 12f64.to_radians();
    let def = MotionDefinition {
        initial: start([15.0, 0.0, 0.0]),
        segments: vec![seg(600.0, [0.0, 0.0, 12.0], [0.0, 15.0 * rate, 0.0])],
    };
    let samples = def.validate().unwrap().sample(RATE_HZ).unwrap();
    let placement = ImuPlacement {
        lever_arm_b_m: Vector3::new(1.5, -0.8, 0.6),
        body_from_sensor: UnitQuaternion::from_euler_angles(-0.4, 0.7, 1.1),
    };
    let at_origin = navigate(&samples, &ImuPlacement::default()).max_position_m;
    let on_arm = navigate_mount_point(&samples, &placement);
    eprintln!("circling 600 s: position error max {at_origin:.3e} m at the origin, {on_arm:.3e} m on the lever arm");
    assert!(on_arm < 1e-2 && on_arm < 2.0 * at_origin + 1e-3, "{on_arm} {at_origin}");
}
