//! Virtual IMUs: the redundant-IMU seed's MEMS error model (§5.3) and its
//! presets. Mounting on Rapier bodies, inverse strapdown and the
//! orientation output follow.

pub mod attitude;
mod error_model;
mod presets;
pub mod strapdown;

pub use attitude::{TiltEstimate, TiltFilter};
pub use error_model::{AxisErrors, BiasInstability, GaussMarkov, TriadErrors, TriadState};
pub use presets::{ImuErrors, Preset};
