//! What runs on the robot: state estimators and the balance law.
//!
//! This crate sees only measurements. It never depends on `models` or on a
//! physics engine, so the same code runs in the testbed, inside the FMU and
//! on hardware.
//!
//! - [`model`]: the discrete linear model the estimators and the law assume
//!   (robot-balance paper Eq. 12).
//! - [`estimators`]: raw pass-through, steady-state Kalman filter (the gain
//!   MATLAB's `kalman` computes), time-varying Kalman filter.
//! - [`balance_law`]: PD → ZMP → P (Eq. 13–15).
//! - [`mpc`]: the MPC-ZMP law's core, a QP per control tick on the same
//!   model (clarabel), with the limits of the treads.
//! - [`array`]: the front end of a redundant IMU array on the robot: the
//!   synthetic IMU, parity-space FDI and the tilt filter on the fused triad.
//! - [`params`]: every parameter declared once ([`PARAMS`]); a
//!   [`ControllerParams`] is what a controller is built from.
//! - [`interface`]: the inputs and outputs a master sees.
//! - [`measurement`]: [`Measurement`], what the controller is handed at a
//!   sample, one kind per measurement mode.
//! - [`redundancy`]: redundant IMUs (redundant-IMU paper §2.2–2.4): sensor
//!   geometry and layouts, the synthetic IMU, noise from redundancy, and
//!   parity-space fault detection and isolation.
//! - [`unit`]: [`BalanceController`], the sampled controller a master steps:
//!   set a measurement, `do_step(t, h)`, read the outputs.

pub mod array;
pub mod balance_law;
pub mod config;
pub mod estimators;
pub mod interface;
pub mod measurement;
pub mod model;
pub mod mpc;
pub mod params;
pub mod redundancy;
pub mod unit;

pub use array::{ArrayConfig, ArrayReport, ArraySlot, FdiMode, ImuArrayMeasurement, MAX_TRIADS};
pub use balance_law::{PdZmpGains, PdZmpLaw, ZmpCommand};
pub use config::{
    BalanceControllerConfig, BalanceLaw, EstimatorConfig, EstimatorKind, NisTrigger, RaisedR, RaisedWindow,
};
pub use estimators::{Estimator, Innovation, StateEstimator};
pub use interface::ControllerOutputs;
pub use measurement::Measurement;
pub use model::{ImuOdometryMeasurement, LipModel, MeasuredChannels, MeasurementMode, StateMeasurement};
pub use mpc::{MpcConfig, MpcError, MpcPrediction, MpcStatus, MpcTick, MpcZmpLaw, QpData, QpSize};
pub use params::{ConfigError, ControllerParams, PARAMS, ParamEnum, ParamKey, ParamSpec, Value};
pub use unit::{BalanceController, StepError};
