//! What runs on the robot: state estimators and the balance law.
//!
//! This crate sees only measurements. It never depends on `models` or on a
//! physics engine, so the same code runs in the testbed, inside the FMU and
//! on hardware.
//!
//! - [`model`]: the discrete linear model the estimators and the law assume
//!   (robot-balance seed Eq. 12).
//! - [`estimators`]: raw pass-through, steady-state Kalman filter (the gain
//!   MATLAB's `kalman` computes), time-varying Kalman filter.
//! - [`balance_law`]: PD → ZMP → P (Eq. 13–15).
//! - [`unit`]: [`BalanceController`], the sampled controller a master steps:
//!   set a measurement, `do_step(t, h)`, read the outputs.

pub mod balance_law;
pub mod config;
pub mod estimators;
pub mod model;
pub mod unit;

pub use balance_law::{PdZmpGains, PdZmpLaw, ZmpCommand};
pub use config::{BalanceControllerConfig, ConfigError, EstimatorConfig, EstimatorKind, NisTrigger, RaisedR};
pub use estimators::{Estimator, Innovation, StateEstimator};
pub use model::{ImuOdometryMeasurement, LipModel, MeasuredChannels, StateMeasurement};
pub use unit::{BalanceController, ControllerOutputs, StepError};
