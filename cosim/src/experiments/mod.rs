//! What can be simulated: one type per kind of experiment, decided once when
//! a scenario is read, and for each the parts it is wired from.

pub mod balance;
pub mod emulation;
pub mod navigation;
pub mod rig;

use models::balance::BearBody;
use models::rig::RigBody;
use models::sensors::imu::{ImuConfig, ImuFault, Preset};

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

/// The bodies of an experiment a sensor can ride, by the names scenarios
/// use.
pub trait MountBody: Copy + PartialEq + std::fmt::Debug + 'static {
    /// Every body; the first is where an IMU goes unless told.
    const ALL: &'static [Self];
    fn name(self) -> &'static str;

    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|b| b.name() == name)
    }
}

impl MountBody for BearBody {
    const ALL: &'static [Self] = &[BearBody::Body, BearBody::Base];
    fn name(self) -> &'static str {
        BearBody::name(self)
    }
}

impl MountBody for RigBody {
    const ALL: &'static [Self] = &[RigBody::Link, RigBody::Arc];
    fn name(self) -> &'static str {
        RigBody::name(self)
    }
}

/// The emulated platform: the one body of an IMU emulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Platform;

impl MountBody for Platform {
    const ALL: &'static [Self] = &[Platform];
    fn name(self) -> &'static str {
        "platform"
    }
}

/// A virtual IMU mounted on one of an experiment's bodies.
#[derive(Debug, Clone)]
pub struct MountedImu<B> {
    /// How columns and reports call it (`imu0`, … unless named).
    pub name: String,
    pub preset: Preset,
    pub body: B,
    pub config: ImuConfig,
    /// Which of the sensor's x, y, z axes it measures (a single-axis
    /// sensor measures one); the others are neither recorded nor used.
    pub axes: [bool; 3],
    /// Its faults, in the order declared.
    pub faults: Vec<ImuFault>,
}
