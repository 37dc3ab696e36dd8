//! The simulated world: what the robot stands on, and what its sensors report.
//!
//! This crate plays the truth. It never depends on `controllers`: a
//! controller only ever sees what a sensor in here emits.
//!
//! - [`balance`]: the robot-balance paper's plants: the linear 3-state model
//!   (Eq. 12), the nonlinear pendulum of its appendix `pendsim` (Eq. 16–23),
//!   and the BEAR in Rapier (a tracked base under a body on a hinge).
//! - [`rig`]: the same paper's IMU pendulum test bed in Rapier (link, pins,
//!   holds, strikes), its Hall-effect encoder, and the analytic compound
//!   pendulum that cross-checks the Rapier link.
//! - [`sensors`]: the robot-balance paper's direct-state measurement, tread
//!   odometry, and virtual IMUs on Rapier bodies with the redundant-IMU
//!   paper's MEMS error model.
//! - [`shapes`]: the colliders as a viewer draws them.
//! - [`table`]: every plant and sensor parameter declared once, from which
//!   the scenario sections and the plant FMUs' variables are read.
//! - [`params`]: the parameter-range error every constructor returns, so a
//!   scenario loader can point at the offending field.
//! - [`PAPER_GRAVITY_M_PER_S2`], [`STANDARD_GRAVITY_M_PER_S2`]: the two
//!   values of g, named for where each comes from.

pub mod balance;
mod contact;
mod gravity;
pub mod motion;
mod multibody;
pub mod params;
pub mod rig;
pub mod sensors;
pub mod shapes;
pub mod table;

pub use balance::{
    BalancePlant, BalanceState, BearParams, BearPlant, Disturbance, LinearPlant, NonlinearPendulum, PendulumParams,
};
pub use gravity::{PAPER_GRAVITY_M_PER_S2, STANDARD_GRAVITY_M_PER_S2};
pub use params::ParamError;
