//! Characterization of recorded sensor data, kept apart from the CLI so that
//! users can call it on recordings from the testbed or from their hardware.
//!
//! - [`series`]: a CSV's columns, checked (present, finite, long enough, not
//!   constant, on an even time base).
//! - [`allan`]: overlapping Allan deviation and noise identification
//!   (redundant-IMU paper §5.5–5.6).
//! - [`characterize`]: the robot-balance paper's static-step and impact
//!   analysis (§4.1), from the algorithms to the whole pipeline: recordings
//!   in, `testbed characterize`'s report out ([`characterize::characterize`]).
//! - [`fdi`]: Monte Carlo of the parity-space fault detector on a sensor
//!   layout (redundant-IMU paper §2.4), beside its closed form (Eq. 29–32).
//! - [`metrics`]: the figures of a simulated run from its trace: RMS balance
//!   error and falls, and a rig strike's Table 1 figures.

pub mod allan;
pub mod characterize;
pub mod fdi;
pub mod metrics;
pub mod series;
