//! Scenarios: the TOML a user writes, validated into what a run needs.
//!
//! A scenario has a base (`[plant]`, `[sensor]`, `[estimator]`,
//! `[controller]`) and optionally `[[variants]]`, each a name plus any of
//! those tables, whose fields override the base's. See README, "Scenario
//! format".

mod emulation;
mod error;
mod imu;
mod layers;
mod load;
mod rig;

pub use emulation::{EmulationScenario, PLATFORM};
pub use error::{ScenarioError, Source};
pub use imu::MountedImu;
pub use layers::{NoiseName, Truth};
pub use load::{load, parse};
pub use rig::{RigAction, RigEvent, RigScenario};

use std::path::PathBuf;

use controllers::BalanceControllerConfig;
use models::sensors::{DirectStateSensor, TreadOdometry};
use models::{BalanceState, BearParams, PendulumParams};

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub path: PathBuf,
    /// Folder name under the output directory.
    pub name: String,
    pub description: Option<String>,
    /// Base seed of every trial's random stream.
    pub seed: u64,
    /// Trials per variant for `compare`.
    pub trials: u32,
    pub duration_s: f64,
    /// The RMS metric's window `[start, end]`, s (the seed's [5, 100] s).
    pub rms_window_s: [f64; 2],
    /// Length of the plotted stretch from t = 0, s.
    pub plot_window_s: f64,
    /// Whether the file declares `[[variants]]`; without them `variants`
    /// holds one variant named `default` and a run writes straight into
    /// `runs/<name>/`.
    pub has_variants: bool,
    /// The balance configurations (empty for a pendulum-rig scenario).
    pub variants: Vec<Variant>,
    /// `experiment = "pendulum_rig"`: the test bed and its schedule.
    pub rig: Option<RigScenario>,
    /// `experiment = "imu_emulation"`: an IMU on a reference trajectory.
    pub emulation: Option<EmulationScenario>,
}

impl Scenario {
    pub fn variant(&self, name: &str) -> Option<&Variant> {
        self.variants.iter().find(|v| v.name == name)
    }

    pub fn variant_names(&self) -> Vec<&str> {
        self.variants.iter().map(|v| v.name.as_str()).collect()
    }
}

/// One fully resolved configuration: a plant, its sensor, a controller.
#[derive(Debug, Clone)]
pub struct Variant {
    pub name: String,
    pub description: Option<String>,
    /// The source document's figure for this configuration, m.
    pub seed_rms_m: Option<f64>,
    pub truth: Truth,
    pub plant: PendulumParams,
    pub initial_state: BalanceState,
    pub sensor: DirectStateSensor,
    pub controller: BalanceControllerConfig,
    /// Run `controller` from this FMU, through FMI import, instead of in
    /// process (`[controller] fmu = "..."`, relative to the working
    /// directory).
    pub controller_fmu: Option<PathBuf>,
    /// `truth = "rapier"`: the BEAR's base, treads and disturbances.
    pub bear: Option<BearParams>,
    /// Tread odometry, sampled every `odometry_sample_period_s`.
    pub odometry: TreadOdometry,
    pub odometry_sample_period_s: f64,
    /// What the controller measures its states with (`[sensor]
    /// measurement`).
    pub measurement: Measurement,
}

/// The controller's measurement.
#[derive(Debug, Clone, Copy)]
pub enum Measurement {
    /// The seed's direct-state sensor (`sensor`).
    DirectStates,
    /// The `[imu]` on a BEAR body (pitch and pitch rate from its attitude
    /// output and gyro) with the tread odometry, converted to the states
    /// inside the controller.
    ImuOdometry(MountedImu),
}

impl Measurement {
    pub fn name(&self) -> &'static str {
        match self {
            Measurement::DirectStates => "direct_states",
            Measurement::ImuOdometry(_) => "imu_odometry",
        }
    }

    pub fn imu(&self) -> Option<&MountedImu> {
        match self {
            Measurement::ImuOdometry(m) => Some(m),
            Measurement::DirectStates => None,
        }
    }
}
