//! Characterization of recorded sensor data, kept apart from the CLI so that
//! users can call it on recordings from the testbed or from their hardware.
//!
//! - [`series`]: a CSV's columns, checked (present, finite, long enough, not
//!   constant, on an even time base).
//! - [`allan`]: overlapping Allan deviation and noise identification
//!   (redundant-IMU seed §5.5–5.6).
//! - [`characterize`]: the robot-balance seed's static-step and impact
//!   analysis (§4.1).

pub mod allan;
pub mod characterize;
pub mod series;
