//! Measurement models: what a controller gets to see of the truth.

mod direct_state;
mod odometry;

pub use direct_state::{DirectStateMeasurement, DirectStateSensor, ImpactOffset, NoiseDistribution};
pub use odometry::{OdometryReading, TreadOdometry};
