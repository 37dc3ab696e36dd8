//! The `BearPlant` FMU: the testbed's Rapier BEAR, its direct-state sensor,
//! tread odometry and body IMU behind FMI 2.0, so that any master can close
//! a loop around it.
//!
//! Nothing here is a second copy of the testbed: the plant is
//! [`models::balance::BearPlant`], the sensors are the models' own, the IMU
//! is cosim's [`ImuPart`], the sample instants are cosim's engine
//! [`Clock`]s, and every random number comes from cosim's one recipe
//! ([`Trial::rng`]) with the streams the testbed gives each part. So a
//! master that steps this FMU with `h = plant.dt_s` in the engine's order
//! reproduces `testbed run` to the last bit (docs/src/fmus.md, "Two FMUs in fmpy").
//!
//! Within one physics step the order is the engine's: the plant steps with
//! the held command, the IMU's strapdown integrates over the step's motion,
//! then at the new instant each sensor due samples (IMU, odometry, direct
//! states). Outputs after `fmi2DoStep(t, h)` are the truth and the latest
//! samples at `t + h`; after initialization, those at the start.

mod table;

use cosim::engine::{Clock, Now, Part, Rate};
use cosim::experiments::balance::{Truth, Variant};
use cosim::parts::imu::{CarriesImus, ImuPart, Mounts};
use cosim::{Stream, Trial};
use models::balance::{BalancePlant, BearBody, BearParams, BearPlant, PitchReadout};
use models::sensors::imu::{ImuConfig, ImuMount, MountOrientation, Preset, TiltFilter};
use models::sensors::{DirectStateMeasurement, DirectStateSensor, OdometryReading, TreadOdometry};
use models::{BalanceState, PendulumParams};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use table::{ENUM_TYPES, OUTPUTS};

use crate::fmi2::{Fmi2Model, ModelInfo, Variable};

/// One instance: the parameters (the testbed's own types, so their defaults
/// are the testbed's), the inputs, and once initialized the running plant.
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
    pub odometry_sample_period_s: f64,
    /// `[imu] preset` and `sample_period_s` of the body IMU, mounted as the
    /// testbed mounts an `[imu]` by default: on the body at its centre of
    /// mass, aligned.
    pub imu_preset: Preset,
    pub imu_sample_period_s: f64,
    /// The scenario's `seed` and the trial's index: which random numbers.
    pub seed: i32,
    pub trial: i32,
    pub u_m_per_s: f64,
    pub disturbance_force_n: f64,
    running: Option<Box<Running>>,
    /// In [`OUTPUTS`]' order (a Vec: serde stops at arrays of 32).
    outputs: Vec<f64>,
}

/// The one body the IMU rides, as cosim's IMU part reads it.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Bus {
    mounts: Mounts<BearBody>,
}

impl CarriesImus for Bus {
    type Body = BearBody;
    fn mounts(&mut self) -> &mut Mounts<BearBody> {
        &mut self.mounts
    }
}

/// Everything that moves once initialized, and so everything an FMU state
/// saves: Rapier's world, each random stream's place, each clock's.
#[derive(Clone, Serialize, Deserialize)]
struct Running {
    plant: BearPlant,
    bus: Bus,
    imu: ImuPart<BearBody>,
    readout: PitchReadout,
    odometry_rng: ChaCha8Rng,
    sensor_rng: ChaCha8Rng,
    imu_clock: Clock,
    odometry_clock: Clock,
    sensor_clock: Clock,
    /// Physics steps taken since the start.
    step: u64,
    dt_s: f64,
    truth: BalanceState,
    direct: Option<DirectStateMeasurement>,
    odometry: OdometryReading,
}

impl std::fmt::Debug for Running {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Running").field("step", &self.step).field("truth", &self.truth).finish_non_exhaustive()
    }
}

impl Running {
    fn now(&self) -> Now {
        Now { step: self.step, t_s: self.step as f64 * self.dt_s, dt_s: self.dt_s }
    }

    fn publish_motion(&mut self) {
        self.bus.mounts.set_motion(BearBody::Body, self.plant.motion(BearBody::Body));
    }

    /// The events of the current step: the truth, then each sensor due.
    fn events(&mut self, m: &BearPlantModel) -> Result<(), String> {
        let now = self.now();
        let truth = self.plant.state();
        if !truth.is_finite() {
            return Err(format!("the plant state became non-finite at t = {} s", now.t_s));
        }
        self.truth = truth;
        if self.imu_clock.due(now.step) {
            self.imu.on_event(0, &mut self.bus, &now).map_err(|e| e.to_string())?;
        }
        if self.odometry_clock.due(now.step) {
            self.odometry = m.odometry.sample(truth.x_zmp_m, self.plant.zmp_speed_m_per_s(), &mut self.odometry_rng);
        }
        if self.sensor_clock.due(now.step) {
            self.direct = Some(m.sensor.sample(&truth, now.t_s, &mut self.sensor_rng));
        }
        Ok(())
    }

    /// One physics step from the current instant, then the next instant's
    /// events.
    fn step(&mut self, m: &BearPlantModel) -> Result<(), String> {
        let now = self.now();
        self.plant.set_external_force_n(m.disturbance_force_n);
        self.plant.step(m.u_m_per_s);
        self.publish_motion();
        self.imu.advance(&mut self.bus, &now).map_err(|e| e.to_string())?;
        self.step += 1;
        self.events(m)
    }

    fn outputs(&self, out: &mut [f64]) {
        let (t, d) = (self.truth, self.direct);
        let imu = self.bus.mounts.reading(0).sample.unwrap_or_default();
        let values = [
            t.x_cm_m,
            t.x_cm_dot_m_per_s,
            t.x_zmp_m,
            self.plant.zmp_speed_m_per_s(),
            self.plant.theta_rad(),
            d.map_or(0.0, |d| d.x_cm_m),
            // An unmeasured velocity reads 0, as the testbed feeds it.
            d.and_then(|d| d.x_cm_dot_m_per_s).unwrap_or(0.0),
            d.map_or(0.0, |d| d.x_zmp_m),
            self.readout.pitch_rad(imu.tilt_rad),
            self.readout.pitch_rate_rad_per_s(imu.gyro_rad_per_s[2]),
            self.odometry.position_m,
            self.odometry.speed_m_per_s,
            imu.gyro_rad_per_s[0],
            imu.gyro_rad_per_s[1],
            imu.gyro_rad_per_s[2],
            imu.accel_m_per_s2[0],
            imu.accel_m_per_s2[1],
            imu.accel_m_per_s2[2],
            imu.tilt_rad,
            self.plant.contact_force_n(),
        ];
        out.copy_from_slice(&values);
    }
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
    pub fn from_variant(v: &Variant, seed: u64, trial: u64) -> Result<Self, String> {
        let Truth::Rapier { bear, imus, .. } = &v.truth else {
            return Err(format!(
                "variant `{}` runs the {} plant; BearPlant is plant.truth = \"rapier\"",
                v.name,
                v.truth.name()
            ));
        };
        if !bear.disturbances.is_empty() {
            return Err(format!(
                "variant `{}` schedules [[disturbances]]; BearPlant takes a push through its disturbance_force_n input instead",
                v.name
            ));
        }
        let (seed, trial) = match (i32::try_from(seed), i32::try_from(trial)) {
            (Ok(s), Ok(t)) => (s, t),
            _ => return Err(format!("seed {seed} and trial {trial} must fit an FMI Integer (at most {})", i32::MAX)),
        };
        let mut m = Self {
            bear: bear.clone(),
            initial: v.initial_state,
            sensor: v.sensor.clone(),
            sample_period_s: v.controller_params().sample_period_s,
            odometry: v.odometry,
            odometry_sample_period_s: v.odometry_sample_period_s,
            seed,
            trial,
            ..Self::new()
        };
        match imus.as_slice() {
            [] => {}
            [imu] => {
                m.imu_preset = imu.preset;
                m.imu_sample_period_s = imu.config.sample_period_s;
                if imu.body != BearBody::Body || !imu.faults.is_empty() || imu.config != m.imu_config() {
                    return Err(format!(
                        "variant `{}`: BearPlant's IMU takes [imu] preset and sample_period_s only (on the body, at its CM, aligned, no faults)",
                        v.name
                    ));
                }
            }
            _ => return Err(format!("variant `{}` carries {} IMUs; BearPlant has one", v.name, imus.len())),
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
            errors: self.imu_preset.errors(),
            mount: ImuMount {
                lever_arm_m: [0.0, self.bear.pendulum.link_length_m, 0.0],
                orientation: MountOrientation::Aligned,
            },
            sample_period_s: self.imu_sample_period_s,
            filter: TiltFilter::default(),
            shock: None,
        }
    }

    fn whole_steps(what: &str, period_s: f64, dt_s: f64) -> Result<(), String> {
        let n = period_s / dt_s;
        if !(n.is_finite() && n.round() >= 1.0 && (n - n.round()).abs() <= 1e-9 * n.round()) {
            return Err(format!("{what} = {period_s} s is not a whole multiple (>= 1) of plant.dt_s = {dt_s} s"));
        }
        Ok(())
    }

    /// The plant and its sensors at the start, each sensor's first sample
    /// taken.
    fn start(&self) -> Result<Running, String> {
        let dt = self.bear.pendulum.dt_s;
        let plant = BearPlant::new(self.bear.clone(), self.initial).map_err(|e| format!("plant.{e}"))?;
        self.sensor.validate().map_err(|e| format!("sensor.{e}"))?;
        self.odometry.validate().map_err(|e| format!("odometry.{e}"))?;
        Self::whole_steps("sensor.sample_period_s", self.sample_period_s, dt)?;
        Self::whole_steps("odometry.sample_period_s", self.odometry_sample_period_s, dt)?;
        if !(self.imu_sample_period_s.is_finite() && self.imu_sample_period_s >= dt * (1.0 - 1e-9)) {
            return Err(format!(
                "imu.sample_period_s = {} s is out of range; allowed: at least plant.dt_s ({dt} s)",
                self.imu_sample_period_s
            ));
        }
        let (seed, index) = match (u64::try_from(self.seed), u64::try_from(self.trial)) {
            (Ok(s), Ok(i)) => (s, i),
            _ => return Err(format!("seed = {} and trial = {} must be >= 0", self.seed, self.trial)),
        };
        let trial = Trial::new(seed, index);
        let config = self.imu_config();
        let readout = PitchReadout::new(config.mount.orientation.body_from_sensor().map_err(|e| format!("imu.{e}"))?)
            .map_err(|e| format!("imu.{e}"))?;
        let gravity = [0.0, -self.bear.pendulum.gravity_m_per_s2, 0.0];
        // The testbed's first IMU is stream 0, its faults' stream 0 (none here).
        let imu = ImuPart::new(0, BearBody::Body, config, gravity, trial.rng(Stream::Imu(0)))
            .map_err(|e| format!("imu: {e}"))?;
        let clock = |period_s| Clock::new(Rate::every(period_s), dt);
        let imu_clock = Clock::new(Part::<Bus>::rates(&imu)[0], dt);
        let mut r = Running {
            plant,
            bus: Bus { mounts: Mounts::new(1) },
            imu,
            readout,
            odometry_rng: trial.rng(Stream::Odometry),
            sensor_rng: trial.rng(Stream::StateSensor),
            imu_clock,
            odometry_clock: clock(self.odometry_sample_period_s),
            sensor_clock: clock(self.sample_period_s),
            step: 0,
            dt_s: dt,
            truth: self.initial,
            direct: None,
            odometry: OdometryReading::default(),
        };
        r.publish_motion();
        r.events(self)?;
        Ok(r)
    }
}

impl Fmi2Model for BearPlantModel {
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
        let controller = controllers::ControllerParams::default();
        Self {
            bear: BearParams::paper(pendulum),
            initial: BalanceState::PAPER_INITIAL,
            sensor: DirectStateSensor::default(),
            sample_period_s: controller.sample_period_s,
            odometry: TreadOdometry::default(),
            odometry_sample_period_s: controller.sample_period_s,
            imu_preset: Preset::DEFAULT,
            imu_sample_period_s: ImuConfig::DEFAULT_SAMPLE_PERIOD_S,
            seed: 0,
            trial: 0,
            u_m_per_s: 0.0,
            disturbance_force_n: 0.0,
            running: None,
            outputs: vec![0.0; OUTPUTS.len()],
        }
    }

    fn exit_initialization(&mut self, _start_time_s: f64) -> Result<(), String> {
        let r = self.start()?;
        r.outputs(&mut self.outputs);
        self.running = Some(Box::new(r));
        Ok(())
    }

    fn update_calculated(&mut self) -> Result<(), String> {
        let r = self.start()?;
        r.outputs(&mut self.outputs);
        Ok(())
    }

    fn do_step(&mut self, _t_s: f64, h_s: f64) -> Result<(), String> {
        let dt = self.running.as_ref().ok_or("the plant is not initialized")?.dt_s;
        let n = crate::fmi2::whole_steps(h_s, dt, "plant")?;
        let mut r = self.running.take().ok_or("the plant is not initialized")?;
        let result = (0..n).try_for_each(|_| r.step(self));
        r.outputs(&mut self.outputs);
        self.running = Some(r);
        result
    }
}

#[cfg(test)]
mod tests;
