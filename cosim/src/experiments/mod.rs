//! What can be simulated: one type per kind of experiment, decided once when
//! a scenario is read, and for each the parts it is wired from.

pub mod balance;
pub mod emulation;
pub mod navigation;
pub mod rig;

pub use crate::parts::imu::{MountBody, MountedImu, Platform};

pub use balance::BalanceExperiment;
pub use emulation::EmulationExperiment;
pub use navigation::NavigationExperiment;
pub use rig::RigExperiment;

/// An experiment, resolved.
#[derive(Debug, Clone)]
pub enum Experiment {
    /// A balance controller on a plant, over variants and seeded trials.
    Balance(BalanceExperiment),
    /// The IMU pendulum test bed: holds, releases, pins and strikes.
    PendulumRig(RigExperiment),
    /// A virtual IMU alone on a platform following a reference trajectory.
    ImuEmulation(EmulationExperiment),
    /// A GPS/INS on redundant IMUs along a reference trajectory, over
    /// variants and Monte Carlo trials.
    Navigation(NavigationExperiment),
}

impl Experiment {
    /// The name a scenario's `experiment` key gives it.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Experiment::Balance(_) => "balance",
            Experiment::PendulumRig(_) => "pendulum_rig",
            Experiment::ImuEmulation(_) => "imu_emulation",
            Experiment::Navigation(_) => "navigation",
        }
    }
}
