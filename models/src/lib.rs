//! The simulated world: what the robot stands on, and what its sensors report.
//!
//! This crate plays the truth. It never depends on `controllers`: a
//! controller only ever sees what a sensor in here emits.
//!
//! - [`balance`]: the robot-balance seed's analytic plants, the linear
//!   3-state model (Eq. 12) and the nonlinear pendulum of its appendix
//!   `pendsim` (Eq. 16–23).
//! - [`sensors`]: measurement models; for now the seed's direct-state
//!   measurement with per-state noise and an impact offset.
//! - [`params`]: the parameter-range error every constructor returns, so a
//!   scenario loader can point at the offending field.

pub mod balance;
mod multibody;
pub mod params;
pub mod rig;
pub mod sensors;

pub use balance::{
    BalancePlant, BalanceState, BearParams, BearPlant, Disturbance, LinearPlant, NonlinearPendulum, PendulumParams,
};
pub use params::ParamError;
