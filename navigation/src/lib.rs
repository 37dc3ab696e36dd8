//! GPS/INS on the WGS-84 ellipsoid, the navigation side of the
//! redundant-IMU seed (§2.5, §4.3, §5.2): a reference trajectory, the
//! perfect IMU outputs it implies, the strapdown mechanization that turns
//! IMU outputs back into a trajectory, a GPS receiver, the navigator that
//! corrects the mechanization of one or several IMUs with its fixes, and the
//! scoring of its solution against the reference.
//!
//! Everything is in the local-level frame NED (x north, y east, z down) on
//! the WGS-84 ellipsoid, SI inside (rad, m, s); degrees appear only in a
//! [`MotionDefinition`], the form a scenario writes.
//!
//! - [`earth`]: the ellipsoid (radii of curvature), normal gravity
//!   (Somigliana), the Earth rate and transport rate in NED, the frames'
//!   orientations.
//! - [`trajectory`]: a [`MotionDefinition`] (initial position, velocity and
//!   attitude, then segments of constant body rate and acceleration),
//!   validated once into a [`Trajectory`] that names any bad field, and
//!   integrated at a rate into [`TrajectorySample`]s: position, velocity,
//!   attitude, the exact ω_ib^b and f^b, and the interval integrals the
//!   emulation needs.
//! - [`emulation`]: the inverse strapdown (Eq. 47): the perfect gyro and
//!   accelerometer readings of an IMU at any [`ImuPlacement`] (lever arm,
//!   orientation), Earth rate, transport rate and gravity included. Sensor
//!   errors are not added here (that is `models::sensors::imu`, §5.3).
//! - [`mechanization`]: [`Mechanization`], the strapdown navigator in NED
//!   (Eq. 35): `step(gyro_rad_per_s, accel_m_per_s2, dt_s)`.
//! - [`gps`]: the [`GpsReceiver`], position and velocity fixes of the
//!   antenna at 1–10 Hz from the reference, with white noise, an optional
//!   time-correlated part, the antenna's lever arm and [`Outage`]s.
//! - [`sensor_model`]: the [`SensorModel`], what the navigation filter
//!   assumes of its sensors (per axis a white noise and a Gauss–Markov
//!   bias, a random walk, a turn-on spread and the bandwidth), derived from
//!   the truth's error model by whoever builds the experiment.
//! - [`navigator`]: the [`Navigator`], the mechanization of one IMU or of
//!   several redundant ones (single, synthetic or extended, per
//!   [`MechanizationKind`], with parity FDI) corrected by a loosely coupled
//!   error-state EKF with GPS position and velocity.
//! - [`scoring`]: the solution against its reference, the [`NavErrors`] per
//!   axis and the [`Nees`] that says whether the filter's covariance tells
//!   the truth.
//!
//! Fed the emulated perfect IMU, the mechanization reproduces the
//! reference (`tests/perfect_imu.rs`): the two are built to agree to
//! second order in the sample interval, so what a navigation experiment
//! measures is the sensors' errors, not the emulation's.
//!
//! This crate depends on no simulator: it is what a GPS/INS runs, plus the
//! reference it is scored against.

pub mod earth;
pub mod emulation;
pub mod gps;
pub mod mechanization;
pub mod navigator;
pub mod scoring;
pub mod sensor_model;
pub mod trajectory;

pub use earth::Position;
pub use emulation::{ImuPlacement, PerfectReading};
pub use gps::{GpsConfig, GpsFix, GpsReceiver, Outage};
pub use mechanization::Mechanization;
pub use navigator::{FdiSettings, InitialUncertainty, MechanizationKind, NavImu, Navigator, NavigatorConfig};
pub use scoring::{NavErrors, Nees, nees};
pub use sensor_model::{AxisModel, AxisModelError, SensorModel};
pub use trajectory::{
    Acceleration, InitialDefinition, MotionDefinition, MotionError, NavState, Segment, SegmentDefinition, Trajectory,
    TrajectorySample,
};
