//! Virtual IMUs: mounted on Rapier bodies (lever arm and orientation), the
//! ideal readings by inverse strapdown (redundant-IMU paper §5.2), the MEMS
//! error model (§5.3) and its presets, and an on-board attitude output.

/// The sensor's on-board attitude output: the tilt filter the robot's
/// controller also runs (the `attitude` crate), as the sensor's firmware.
pub use attitude;
mod error_model;
pub mod fault;
pub mod mount;
mod presets;
pub mod strapdown;
mod virtual_imu;

pub use attitude::{TiltEstimate, TiltFilter};
pub use error_model::{AxisErrors, BiasInstability, GaussMarkov, TriadErrors, TriadState};
pub use fault::{DeadOutput, FaultKind, FaultSchedule, ImuChannel, ImuFault};
pub use mount::{ImuMount, MountOrientation};
pub use presets::{ImuErrors, Preset};
pub use strapdown::{BodyMotion, IdealReading};
pub use virtual_imu::{ImuChoice, ImuConfig, ImuSample, ShockModel, VirtualImu};
