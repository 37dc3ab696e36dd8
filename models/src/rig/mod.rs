//! The IMU pendulum test bed of the robot-balance paper (§3.1–3.2): a link on
//! an encoder shaft, pins at 10° holes, holds, releases and impacts.

pub mod analytic;
pub mod encoder;

pub use analytic::CompoundPendulum;
pub use encoder::{Encoder, SineError};
pub mod params;

pub use params::{RigParams, is_hole};
pub mod rapier_rig;

pub use rapier_rig::{PendulumRig, RigBody, RigStep};
