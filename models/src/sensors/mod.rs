//! Measurement models: what a controller gets to see of the truth.

mod direct_state;
pub mod imu;
mod odometry;

pub use direct_state::{DirectStateMeasurement, DirectStateSensor, ImpactOffset, NoiseDistribution};
pub use odometry::{OdometryReading, TreadOdometry};
