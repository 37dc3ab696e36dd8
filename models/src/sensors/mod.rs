//! Measurement models: what a controller gets to see of the truth.

mod direct_state;

pub use direct_state::{DirectStateMeasurement, DirectStateSensor, ImpactOffset, NoiseDistribution};
