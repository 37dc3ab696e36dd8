//! The `PendulumRig` FMU: the testbed's Rapier pendulum test bed (the link
//! on its revolute joint, the pins at the 10° holes, holds and releases), its
//! angle encoder and the IMU on the link's shelf, behind FMI 2.0.
//!
//! As for `BearPlant`, nothing is a second copy: the FMU holds the rig
//! experiment's own world (`cosim::experiments::rig::world`: schedule, rig,
//! encoder and IMU parts on their bus and clocks) in the engine's
//! [`Stepper`], and the IMU draws from the testbed's stream. The schedule is
//! a parameter: [`N_EVENTS`] slots of time, action and angle, which
//! `testbed fmu start-values` fills from a scenario's `[[events]]`.

mod table;

use cosim::Trial;
use cosim::engine::Stepper;
use cosim::experiments::MountedImu;
use cosim::experiments::rig::{RigAction, RigBus, RigEvent, RigExperiment, RigWorldPart, world_stepper};
use models::rig::{Encoder, RigBody, RigParams};
use models::sensors::imu::{ImuChoice, ImuConfig, ImuMount, MountOrientation, TiltFilter};
use serde::{Deserialize, Serialize};

pub use table::{ACTIONS, ENUM_TYPES, N_EVENTS, OUTPUTS};

use crate::fmi2::{Fmi2Model, ModelInfo, Variable};
use crate::plant::PlantError;

/// One instance: the testbed's own parameter types, the schedule's slots,
/// and once initialized the running world.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PendulumRigModel {
    /// `[rig]`.
    pub rig: RigParams,
    /// `[encoder]`.
    pub encoder: Encoder,
    /// `[imu] preset` and `sample_period_s` of the IMU on the link's shelf,
    /// mounted as a default `[imu]`: at the shelf's IMU centre, aligned.
    pub imu: ImuChoice,
    /// The schedule's slots: time, action (a code of [`ACTIONS`]; 1, none,
    /// for an empty slot) and the hold angle or pin hole, °.
    pub event_t_s: [f64; N_EVENTS],
    pub event_action: [i32; N_EVENTS],
    pub event_angle_deg: [f64; N_EVENTS],
    pub seed: i32,
    pub trial: i32,
    /// A parameter value its row refused after the FMI layer's checks.
    #[serde(skip)]
    rejected: Option<paramtable::Invalid>,
    running: Option<Box<Stepper<RigWorldPart, RigBus>>>,
    /// In [`OUTPUTS`]' order.
    outputs: Vec<f64>,
}

/// Why a testbed rig experiment is not a `PendulumRig`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NotAPendulumRig {
    #[error("the schedule has {0} events; PendulumRig holds {N_EVENTS} (a sweep expands into one per hold)")]
    TooManyEvents(usize),
    #[error("seed {seed} and trial {trial} must fit an FMI Integer (at most {})", i32::MAX)]
    TooLarge { seed: u64, trial: u64 },
    #[error("PendulumRig's IMU takes [imu] preset and sample_period_s only (on the link's shelf, aligned, no faults)")]
    Imu,
}

static INFO: ModelInfo = ModelInfo {
    model_name: "PendulumRig",
    model_identifier: "PendulumRig",
    description: "The IMU pendulum test bed on Rapier (a link on a revolute joint, pins at 10-degree holes, holds and releases on a schedule), its angle encoder and the IMU on the link's shelf, seeded as the testbed seeds them.",
    version: env!("CARGO_PKG_VERSION"),
    author: "imu-balance-testbed",
    default_experiment: (0.0, 12.0, 0.001),
    enum_types: &[&ENUM_TYPES[0], &ENUM_TYPES[1]],
};

impl PendulumRigModel {
    /// The model of a testbed rig experiment, trial `trial` of `seed`.
    /// Refused when the FMU cannot hold it: more events than slots, or an
    /// IMU with more than a preset and a period, or with faults.
    pub fn from_experiment(e: &RigExperiment, seed: u64, trial: u64) -> Result<Self, NotAPendulumRig> {
        if e.events.len() > N_EVENTS {
            return Err(NotAPendulumRig::TooManyEvents(e.events.len()));
        }
        let (seed, trial) = match (i32::try_from(seed), i32::try_from(trial)) {
            (Ok(s), Ok(t)) => (s, t),
            _ => return Err(NotAPendulumRig::TooLarge { seed, trial }),
        };
        let mut m = Self { rig: e.params, encoder: e.encoder, seed, trial, ..Self::new() };
        for (k, ev) in e.events.iter().enumerate() {
            m.event_t_s[k] = ev.t_s;
            (m.event_action[k], m.event_angle_deg[k]) = table::code_of(ev.action);
        }
        if let Some(imu) = &e.imu {
            m.imu = ImuChoice { preset: imu.preset, sample_period_s: imu.config.sample_period_s };
            if imu.body != RigBody::Link || !imu.faults.is_empty() || imu.config != m.imu_config() {
                return Err(NotAPendulumRig::Imu);
            }
        }
        Ok(m)
    }

    /// The IMU's configuration: a default `[imu]` on the rig with this
    /// preset and period.
    pub fn imu_config(&self) -> ImuConfig {
        ImuConfig {
            errors: self.imu.preset.errors(),
            mount: ImuMount { lever_arm_m: self.rig.shelf_imu_center_m(), orientation: MountOrientation::Aligned },
            sample_period_s: self.imu.sample_period_s,
            filter: TiltFilter::default(),
            shock: None,
        }
    }

    /// The outputs at the current communication point, in [`OUTPUTS`]' order.
    pub fn outputs(&self) -> &[f64] {
        &self.outputs
    }

    fn schedule(&self) -> Result<Vec<RigEvent>, PlantError> {
        let mut events = Vec::new();
        for k in 0..N_EVENTS {
            let Some(action) = table::action_of(self.event_action[k], self.event_angle_deg[k]) else { continue };
            let t_s = self.event_t_s[k];
            let slot = k + 1;
            if !(t_s.is_finite() && t_s >= 0.0) {
                return Err(PlantError::EventTime { slot, t_s });
            }
            if events.last().is_some_and(|e: &RigEvent| e.t_s > t_s) {
                return Err(PlantError::EventOrder { slot, t_s });
            }
            match action {
                RigAction::InsertPin { hole_deg } | RigAction::RemovePin { hole_deg }
                    if !models::rig::is_hole(hole_deg) =>
                {
                    return Err(PlantError::NotAHole { slot, hole_deg });
                }
                RigAction::Hold { angle_deg } if !angle_deg.is_finite() => {
                    return Err(PlantError::HoldAngle { slot, angle_deg });
                }
                _ => {}
            }
            events.push(RigEvent { t_s, action });
        }
        Ok(events)
    }

    /// The testbed experiment these parameters are.
    fn experiment(&self) -> Result<RigExperiment, PlantError> {
        if let Some(e) = &self.rejected {
            return Err(e.clone().into());
        }
        let dt = self.rig.dt_s;
        self.rig.validate().map_err(PlantError::parameter("rig"))?;
        let n = self.encoder.sample_period_s / dt;
        if !(n.is_finite() && n.round() >= 1.0 && (n - n.round()).abs() <= 1e-9 * n.round()) {
            return Err(PlantError::NotWholeSteps {
                what: "encoder.sample_period_s",
                model: "rig",
                period_s: self.encoder.sample_period_s,
                dt_s: dt,
            });
        }
        let period_s = self.imu.sample_period_s;
        if !(period_s.is_finite() && period_s >= dt * (1.0 - 1e-9)) {
            return Err(PlantError::ImuFasterThanModel { model: "rig", period_s, dt_s: dt });
        }
        Ok(RigExperiment {
            // The FMU's master decides how long it runs.
            duration_s: f64::INFINITY,
            params: self.rig,
            encoder: self.encoder,
            imu: Some(MountedImu {
                name: "imu".into(),
                preset: self.imu.preset,
                body: RigBody::Link,
                config: self.imu_config(),
                axes: [true; 3],
                faults: Vec::new(),
            }),
            events: self.schedule()?,
        })
    }

    fn start(&self) -> Result<Stepper<RigWorldPart, RigBus>, PlantError> {
        let e = self.experiment()?;
        let (seed, index) = match (u64::try_from(self.seed), u64::try_from(self.trial)) {
            (Ok(s), Ok(i)) => (s, i),
            _ => return Err(PlantError::NegativeSeed { seed: self.seed, trial: self.trial }),
        };
        world_stepper(&e, Trial::new(seed, index)).map_err(|e| PlantError::run("rig", e))
    }

    fn write_outputs(&mut self, world: &Stepper<RigWorldPart, RigBus>) {
        let bus = world.bus();
        let imu = bus.mounts().reading(0).sample.unwrap_or_default();
        let values = [
            bus.theta_rad(),
            bus.omega_rad_per_s(),
            bus.encoder_deg().to_radians(),
            imu.tilt_rad,
            imu.gyro_rad_per_s[0],
            imu.gyro_rad_per_s[1],
            imu.gyro_rad_per_s[2],
            imu.accel_m_per_s2[0],
            imu.accel_m_per_s2[1],
            imu.accel_m_per_s2[2],
            bus.contact_force_n(),
            bus.energy_j(),
            f64::from(u8::from(bus.held())),
            bus.pins() as f64,
        ];
        self.outputs.copy_from_slice(&values);
    }
}

impl Fmi2Model for PendulumRigModel {
    type Error = PlantError;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn variables() -> &'static [Variable<Self>] {
        table::variables()
    }

    /// The testbed's defaults: the paper's rig and encoder, a default
    /// `[imu]`, an empty schedule.
    fn new() -> Self {
        Self {
            rig: RigParams::default(),
            encoder: Encoder::default(),
            imu: ImuChoice::default(),
            event_t_s: [0.0; N_EVENTS],
            event_action: [table::NONE; N_EVENTS],
            event_angle_deg: [0.0; N_EVENTS],
            seed: 0,
            trial: 0,
            rejected: None,
            running: None,
            outputs: vec![0.0; OUTPUTS.len()],
        }
    }

    fn exit_initialization(&mut self, _start_time_s: f64) -> Result<(), PlantError> {
        let world = self.start()?;
        self.write_outputs(&world);
        self.running = Some(Box::new(world));
        Ok(())
    }

    fn update_calculated(&mut self) -> Result<(), PlantError> {
        let world = self.start()?;
        self.write_outputs(&world);
        Ok(())
    }

    fn do_step(&mut self, _t_s: f64, h_s: f64) -> Result<(), PlantError> {
        let mut world = self.running.take().ok_or(PlantError::NotInitialized { model: "rig" })?;
        let result = (|| {
            let n = crate::fmi2::whole_steps(h_s, world.dt_s(), "rig")?;
            let to = (world.now().step + n) as f64 * world.dt_s();
            world.advance_to(to).map_err(|e| PlantError::run("rig", e))?;
            Ok(())
        })();
        self.write_outputs(&world);
        self.running = Some(world);
        result
    }
}

#[cfg(test)]
mod tests;
