//! The `BearPlant` FMU: the testbed's Rapier BEAR, its direct-state sensor,
//! tread odometry and body IMU behind FMI 2.0, so that any master can close
//! a loop around it.
//!
//! Nothing here is a second copy of the testbed: the FMU holds the balance
//! experiment's own world (`cosim::experiments::balance::world`: the plant,
//! IMU, odometry and direct-state parts on their bus and clocks) in the
//! engine's [`Stepper`], and every random number comes from cosim's one
//! recipe with the streams the testbed gives each part. `fmi2DoStep(t, h)`
//! is `advance_to(t + h)`. So a master that steps this FMU with
//! `h = plant.dt_s` in the engine's order reproduces `testbed run` to the
//! last bit (docs/src/fmus.md, "Two FMUs in fmpy"): in process and through the FMU
//! are one code.
//!
//! Outputs after `fmi2DoStep(t, h)` are the truth and the latest samples at
//! `t + h`; after initialization, those at the start.

mod table;

use controllers::ControllerParams;
use cosim::Trial;
use cosim::engine::Stepper;
use cosim::experiments::MountedImu;
use cosim::experiments::balance::{BalanceBus, Sensing, Truth, Variant, WorldPart, world_stepper};
use models::balance::{BearBody, BearParams, PitchReadout};
use models::sensors::imu::{ImuChoice, ImuConfig, ImuMount, MountOrientation, TiltFilter};
use models::sensors::{DirectStateSensor, TreadOdometry};
use models::{BalanceState, PendulumParams};
use serde::{Deserialize, Serialize};

pub use table::{ENUM_TYPES, OUTPUTS};

use crate::fmi2::{Fmi2Model, ModelInfo, Variable};
use crate::plant::PlantError;

/// One instance: the parameters (the testbed's own types, so their defaults
/// are the testbed's), the inputs, and once initialized the running world.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BearPlantModel {
    /// `[plant]`: the pendulum, base and treads.
    pub bear: BearParams,
    /// `[plant] x_cm_0_m`, `x_cm_dot_0_m_per_s`, `x_zmp_0_m`.
    pub initial: BalanceState,
    /// `[sensor]`: the paper's direct-state sensor.
    pub sensor: DirectStateSensor,
    /// The direct-state sensor's period: the controller's `sample_period_s`
    /// in the testbed, which samples it at the controller's rate.
    pub sample_period_s: f64,
    /// `[odometry]`.
    pub odometry: TreadOdometry,
    /// `[imu] preset` and `sample_period_s` of the body IMU, mounted as the
    /// testbed mounts an `[imu]` by default: on the body at its centre of
    /// mass, aligned.
    pub imu: ImuChoice,
    /// The scenario's `seed` and the trial's index: which random numbers.
    pub seed: i32,
    pub trial: i32,
    pub u_m_per_s: f64,
    pub disturbance_force_n: f64,
    /// A parameter value its row refused after the FMI layer's checks.
    #[serde(skip)]
    rejected: Option<paramtable::Invalid>,
    running: Option<Box<Running>>,
    /// In [`OUTPUTS`]' order (a Vec: serde stops at arrays of 32).
    outputs: Vec<f64>,
}

/// The running world, and how its body IMU reads as the measurement the
/// testbed's controller would take.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Running {
    world: Stepper<WorldPart, BalanceBus>,
    sensing: Sensing,
}

/// Why a testbed variant is not a `BearPlant`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NotABearPlant {
    #[error("variant `{variant}` runs the {truth} plant; BearPlant is plant.truth = \"rapier\"")]
    Truth { variant: String, truth: &'static str },
    #[error(
        "variant `{0}` schedules [[disturbances]]; BearPlant takes a push through its disturbance_force_n input instead"
    )]
    Disturbances(String),
    #[error("seed {seed} and trial {trial} must fit an FMI Integer (at most {})", i32::MAX)]
    TooLarge { seed: u64, trial: u64 },
    #[error(
        "variant `{0}`: BearPlant's IMU takes [imu] preset and sample_period_s only (on the body, at its CM, aligned, no faults)"
    )]
    Imu(String),
    #[error("variant `{variant}` carries {imus} IMUs; BearPlant has one")]
    Imus { variant: String, imus: usize },
}

static INFO: ModelInfo = ModelInfo {
    model_name: "BearPlant",
    model_identifier: "BearPlant",
    description: "The BEAR robot on Rapier (a 100 kg body on a 1 m link over a tracked base driven by a velocity motor), its direct-state sensor, tread odometry and body IMU, seeded as the testbed seeds them.",
    version: env!("CARGO_PKG_VERSION"),
    author: "imu-balance-testbed",
    default_experiment: (0.0, 10.0, 0.001),
    enum_types: &[&ENUM_TYPES[0], &ENUM_TYPES[1]],
};

impl BearPlantModel {
    /// The model a testbed variant runs, trial `trial` of `seed`: its
    /// `[plant]`, `[sensor]`, `[odometry]` and `[imu]` as the scenario
    /// resolved them. Refused when the FMU cannot hold the variant: another
    /// plant, scheduled disturbances (drive `disturbance_force_n` instead),
    /// more than one IMU, or an IMU with more than a preset and a period.
    pub fn from_variant(v: &Variant, seed: u64, trial: u64) -> Result<Self, NotABearPlant> {
        let Truth::Rapier(bear) = &v.truth else {
            return Err(NotABearPlant::Truth { variant: v.name.clone(), truth: v.truth.name() });
        };
        if !bear.disturbances.is_empty() {
            return Err(NotABearPlant::Disturbances(v.name.clone()));
        }
        let (seed, trial) = match (i32::try_from(seed), i32::try_from(trial)) {
            (Ok(s), Ok(t)) => (s, t),
            _ => return Err(NotABearPlant::TooLarge { seed, trial }),
        };
        let mut m = Self {
            bear: bear.clone(),
            initial: v.initial_state,
            sensor: v.sensor.clone(),
            sample_period_s: v.controller_params().sample_period_s,
            odometry: v.odometry,
            seed,
            trial,
            ..Self::new()
        };
        match v.imus.as_slice() {
            [] => {}
            [imu] => {
                m.imu = ImuChoice { preset: imu.preset, sample_period_s: imu.config.sample_period_s };
                if imu.body != BearBody::Body || !imu.faults.is_empty() || imu.config != m.imu_config() {
                    return Err(NotABearPlant::Imu(v.name.clone()));
                }
            }
            imus => return Err(NotABearPlant::Imus { variant: v.name.clone(), imus: imus.len() }),
        }
        Ok(m)
    }

    /// The outputs at the current communication point, in [`OUTPUTS`]' order.
    pub fn outputs(&self) -> &[f64] {
        &self.outputs
    }

    /// The body IMU's configuration: the preset, mounted at the body's
    /// centre of mass with its axes along the body's, the preset's
    /// on-board filter; the testbed's `[imu]` with only `preset` and
    /// `sample_period_s` written.
    pub fn imu_config(&self) -> ImuConfig {
        ImuConfig {
            errors: self.imu.preset.errors(),
            mount: ImuMount {
                lever_arm_m: [0.0, self.bear.pendulum.link_length_m, 0.0],
                orientation: MountOrientation::Aligned,
            },
            sample_period_s: self.imu.sample_period_s,
            filter: TiltFilter::default(),
            shock: None,
        }
    }

    /// The testbed variant these parameters are: the BEAR with its body
    /// IMU, read as the pitch, and every sensor.
    fn variant(&self) -> Result<Variant, PlantError> {
        let dt = self.bear.pendulum.dt_s;
        let refused = PlantError::parameter;
        self.bear.validate().map_err(refused("plant"))?;
        self.sensor.validate().map_err(refused("sensor"))?;
        self.odometry.validate().map_err(refused("odometry"))?;
        let whole = |what, period_s: f64| {
            let n = period_s / dt;
            if n.is_finite() && n.round() >= 1.0 && (n - n.round()).abs() <= 1e-9 * n.round() {
                Ok(())
            } else {
                Err(PlantError::NotWholeSteps { what, model: "plant", period_s, dt_s: dt })
            }
        };
        whole("sensor.sample_period_s", self.sample_period_s)?;
        whole("odometry.sample_period_s", self.odometry.sample_period_s)?;
        let period_s = self.imu.sample_period_s;
        if !(period_s.is_finite() && period_s >= dt * (1.0 - 1e-9)) {
            return Err(PlantError::ImuFasterThanModel { model: "plant", period_s, dt_s: dt });
        }
        let config = self.imu_config();
        // Aligned: the identity, which every readout takes.
        let readout = PitchReadout::new(config.mount.orientation.body_from_sensor().map_err(refused("imu"))?)
            .map_err(refused("imu"))?;
        Ok(Variant {
            name: INFO.model_name.into(),
            description: None,
            paper_rms_m: None,
            truth: Truth::Rapier(self.bear.clone()),
            // The testbed's first IMU: stream 0, its faults' stream 0.
            imus: vec![MountedImu {
                name: "imu".into(),
                preset: self.imu.preset,
                body: BearBody::Body,
                config,
                axes: [true; 3],
                faults: Vec::new(),
            }],
            sensing: Sensing::ImuOdometry { readout },
            initial_state: self.initial,
            sensor: self.sensor.clone(),
            odometry: self.odometry,
            controller: ControllerParams { sample_period_s: self.sample_period_s, ..ControllerParams::default() },
            controller_fmu: None,
            fmu_parameters: Vec::new(),
            fmu_hosting: cosim::unit::hosting::Hosting::default(),
        })
    }

    /// The world at the start, each sensor's first sample taken.
    fn start(&self) -> Result<Running, PlantError> {
        if let Some(e) = &self.rejected {
            return Err(e.clone().into());
        }
        let v = self.variant()?;
        let (seed, index) = match (u64::try_from(self.seed), u64::try_from(self.trial)) {
            (Ok(s), Ok(i)) => (s, i),
            _ => return Err(PlantError::NegativeSeed { seed: self.seed, trial: self.trial }),
        };
        let world = world_stepper(&v, Trial::new(seed, index)).map_err(|e| PlantError::run("plant", e))?;
        Ok(Running { world, sensing: v.sensing })
    }

    fn write_outputs(&mut self, running: &Running) {
        let bus = running.world.bus();
        let t = bus.truth;
        let truth = [t.x_cm_m, t.x_cm_dot_m_per_s, t.x_zmp_m, bus.zmp_speed_m_per_s, bus.theta_rad];
        self.outputs[..truth.len()].copy_from_slice(&truth);
        // The measurements as the testbed hands them to its controller:
        // the sensing's own measure, so a channel added there is an output
        // here (an unmeasured velocity reads 0, as the testbed feeds it).
        // Every sensor has sampled since t = 0.
        let now = bus.now();
        for (at, sensing) in [(table::DIRECT_AT, &Sensing::DirectStates), (table::IMU_AT, &running.sensing)] {
            if let Ok(m) = sensing.measure(bus, &now) {
                let v = m.values();
                self.outputs[at..at + v.len()].copy_from_slice(&v);
            }
        }
        let imu = bus.mounts.reading(0).sample.unwrap_or_default();
        let raw = [
            imu.gyro_rad_per_s[0],
            imu.gyro_rad_per_s[1],
            imu.gyro_rad_per_s[2],
            imu.accel_m_per_s2[0],
            imu.accel_m_per_s2[1],
            imu.accel_m_per_s2[2],
            imu.tilt_rad,
            bus.contact_force_n,
        ];
        let at = self.outputs.len() - raw.len();
        self.outputs[at..].copy_from_slice(&raw);
    }
}

impl Fmi2Model for BearPlantModel {
    type Error = PlantError;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        table::variables()
    }

    /// The testbed's defaults, from the same types and constants its
    /// scenario resolver takes them from.
    fn new() -> Self {
        let pendulum = PendulumParams { dt_s: BearParams::DEFAULT_DT_S, ..PendulumParams::default() };
        let controller = ControllerParams::default();
        Self {
            bear: BearParams::paper(pendulum),
            initial: BalanceState::PAPER_INITIAL,
            sensor: DirectStateSensor::default(),
            sample_period_s: controller.sample_period_s,
            odometry: TreadOdometry { sample_period_s: controller.sample_period_s, ..TreadOdometry::default() },
            imu: ImuChoice::default(),
            seed: 0,
            trial: 0,
            u_m_per_s: 0.0,
            disturbance_force_n: 0.0,
            rejected: None,
            running: None,
            outputs: vec![0.0; OUTPUTS.len()],
        }
    }

    fn exit_initialization(&mut self, _start_time_s: f64) -> Result<(), PlantError> {
        let running = self.start()?;
        self.write_outputs(&running);
        self.running = Some(Box::new(running));
        Ok(())
    }

    fn update_calculated(&mut self) -> Result<(), PlantError> {
        let running = self.start()?;
        self.write_outputs(&running);
        Ok(())
    }

    fn do_step(&mut self, _t_s: f64, h_s: f64) -> Result<(), PlantError> {
        let mut running = self.running.take().ok_or(PlantError::NotInitialized { model: "plant" })?;
        let world = &mut running.world;
        let result = (|| {
            let n = crate::fmi2::whole_steps(h_s, world.dt_s(), "plant")?;
            let bus = world.bus_mut();
            bus.outputs.u_m_per_s = self.u_m_per_s;
            bus.external_force_n = self.disturbance_force_n;
            let to = (world.now().step + n) as f64 * world.dt_s();
            world.advance_to(to).map_err(|e| PlantError::run("plant", e))?;
            Ok(())
        })();
        self.write_outputs(&running);
        self.running = Some(running);
        result
    }
}

#[cfg(test)]
mod tests;
