//! The `PendulumRig` FMU: the testbed's Rapier pendulum test bed (the link
//! on its revolute joint, the pins at the 10° holes, holds and releases), its
//! angle encoder and the IMU on the link's shelf, behind FMI 2.0.
//!
//! As for `BearPlant`, nothing is a second copy: the rig, encoder and IMU
//! are the testbed's types (`models::rig`, cosim's [`ImuPart`]), the
//! schedule is cosim's [`RigEvent`]s applied as its rig experiment applies
//! them, the samples fall on cosim's engine [`Clock`]s, and the IMU draws
//! from the testbed's stream. The schedule is a parameter: [`N_EVENTS`]
//! slots of time, action and angle, which `testbed fmu start-values` fills
//! from a scenario's `[[events]]`.
//!
//! Within a physics step the order is the engine's (`cosim::experiments::rig`):
//! at each instant the due actions, the truth, the encoder, the IMU; then
//! the rig steps and the IMU's strapdown integrates over the step.

mod table;

use cosim::engine::{Clock, Now, Part, Rate};
use cosim::experiments::rig::{RigAction, RigEvent, RigExperiment};
use cosim::parts::imu::{CarriesImus, ImuPart, Mounts};
use cosim::{Stream, Trial};
use models::rig::{Encoder, PendulumRig, RigBody, RigParams};
use models::sensors::imu::{ImuConfig, ImuMount, MountOrientation, Preset, TiltFilter};
use serde::{Deserialize, Serialize};

pub use table::{ACTIONS, ENUM_TYPES, N_EVENTS, OUTPUTS};

use crate::fmi2::{Fmi2Model, ModelInfo, Variable};

/// One instance: the testbed's own parameter types, the schedule's slots,
/// and once initialized the running rig.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PendulumRigModel {
    /// `[rig]`.
    pub rig: RigParams,
    /// `[encoder]`.
    pub encoder: Encoder,
    pub encoder_sample_period_s: f64,
    /// `[imu] preset` and `sample_period_s` of the IMU on the link's shelf,
    /// mounted as a default `[imu]`: at the shelf's IMU centre, aligned.
    pub imu_preset: Preset,
    pub imu_sample_period_s: f64,
    /// The schedule's slots: time, action (a code of [`ACTIONS`]; 1, none,
    /// for an empty slot) and the hold angle or pin hole, °.
    pub event_t_s: [f64; N_EVENTS],
    pub event_action: [i32; N_EVENTS],
    pub event_angle_deg: [f64; N_EVENTS],
    pub seed: i32,
    pub trial: i32,
    running: Option<Box<Running>>,
    /// In [`OUTPUTS`]' order.
    outputs: Vec<f64>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct Bus {
    mounts: Mounts<RigBody>,
}

impl CarriesImus for Bus {
    type Body = RigBody;
    fn mounts(&mut self) -> &mut Mounts<RigBody> {
        &mut self.mounts
    }
}

#[derive(Clone, Serialize, Deserialize)]
struct Running {
    rig: PendulumRig,
    bus: Bus,
    imu: ImuPart<RigBody>,
    encoder_clock: Clock,
    imu_clock: Clock,
    /// The schedule in time order, and the next event's place in it.
    events: Vec<RigEvent>,
    next_event: usize,
    /// The energy a free swing may not exceed: the last release's.
    energy_ceiling_j: f64,
    step: u64,
    dt_s: f64,
    contact_force_n: f64,
    encoder_deg: f64,
}

impl std::fmt::Debug for Running {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Running").field("step", &self.step).finish_non_exhaustive()
    }
}

impl Running {
    fn now(&self) -> Now {
        Now { step: self.step, t_s: self.step as f64 * self.dt_s, dt_s: self.dt_s }
    }

    fn publish_motion(&mut self) {
        self.bus.mounts.set_motion(RigBody::Link, self.rig.motion(RigBody::Link));
    }

    /// The current instant's events: the due actions, the checks, then each
    /// sensor due.
    fn events(&mut self, encoder: &Encoder) -> Result<(), String> {
        let now = self.now();
        let tol = 1e-9 * now.dt_s;
        while self.next_event < self.events.len() && self.events[self.next_event].t_s <= now.t_s + tol {
            match self.events[self.next_event].action {
                RigAction::Hold { angle_deg } => self.rig.hold(angle_deg.to_radians()),
                RigAction::Release => {
                    self.rig.release();
                    self.energy_ceiling_j = self.rig.energy_j() * 1.01 + 1e-6;
                }
                RigAction::InsertPin { hole_deg } => self.rig.insert_pin(hole_deg),
                RigAction::RemovePin { hole_deg } => {
                    self.rig.remove_pin(hole_deg);
                }
            }
            self.next_event += 1;
        }
        let (theta, omega, energy) = (self.rig.angle_rad(), self.rig.rate_rad_per_s(), self.rig.energy_j());
        if !(theta.is_finite() && omega.is_finite()) {
            return Err(format!("the rig's state became non-finite at t = {} s", now.t_s));
        }
        if !self.rig.is_held() && energy > self.energy_ceiling_j {
            return Err(format!(
                "the energy grew from {:.6} J to {energy:.6} J at t = {} s without any input: the integration is unstable",
                self.energy_ceiling_j, now.t_s
            ));
        }
        // A hold may have moved the link just now.
        self.publish_motion();
        if self.encoder_clock.due(now.step) {
            self.encoder_deg = encoder.read_deg(theta.to_degrees());
        }
        if self.imu_clock.due(now.step) {
            self.imu.on_event(0, &mut self.bus, &now).map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    fn step(&mut self, encoder: &Encoder) -> Result<(), String> {
        let now = self.now();
        self.contact_force_n = self.rig.step().contact_force_n;
        self.publish_motion();
        self.imu.advance(&mut self.bus, &now).map_err(|e| e.to_string())?;
        self.step += 1;
        self.events(encoder)
    }

    fn outputs(&self, out: &mut [f64]) {
        let imu = self.bus.mounts.reading(0).sample.unwrap_or_default();
        let values = [
            self.rig.angle_rad(),
            self.rig.rate_rad_per_s(),
            self.encoder_deg.to_radians(),
            imu.tilt_rad,
            imu.gyro_rad_per_s[0],
            imu.gyro_rad_per_s[1],
            imu.gyro_rad_per_s[2],
            imu.accel_m_per_s2[0],
            imu.accel_m_per_s2[1],
            imu.accel_m_per_s2[2],
            self.contact_force_n,
            self.rig.energy_j(),
            f64::from(u8::from(self.rig.is_held())),
            self.rig.pin_count() as f64,
        ];
        out.copy_from_slice(&values);
    }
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
    pub fn from_experiment(e: &RigExperiment, seed: u64, trial: u64) -> Result<Self, String> {
        if e.events.len() > N_EVENTS {
            return Err(format!(
                "the schedule has {} events; PendulumRig holds {N_EVENTS} (a sweep expands into one per hold)",
                e.events.len()
            ));
        }
        let (seed, trial) = match (i32::try_from(seed), i32::try_from(trial)) {
            (Ok(s), Ok(t)) => (s, t),
            _ => return Err(format!("seed {seed} and trial {trial} must fit an FMI Integer (at most {})", i32::MAX)),
        };
        let mut m = Self {
            rig: e.params,
            encoder: e.encoder,
            encoder_sample_period_s: e.encoder_sample_period_s,
            seed,
            trial,
            ..Self::new()
        };
        for (k, ev) in e.events.iter().enumerate() {
            m.event_t_s[k] = ev.t_s;
            (m.event_action[k], m.event_angle_deg[k]) = table::code_of(ev.action);
        }
        if let Some(imu) = &e.imu {
            m.imu_preset = imu.preset;
            m.imu_sample_period_s = imu.config.sample_period_s;
            if imu.body != RigBody::Link || !imu.faults.is_empty() || imu.config != m.imu_config() {
                return Err(
                    "PendulumRig's IMU takes [imu] preset and sample_period_s only (on the link's shelf, aligned, no faults)"
                        .into(),
                );
            }
        }
        Ok(m)
    }

    /// The IMU's configuration: a default `[imu]` on the rig with this
    /// preset and period.
    pub fn imu_config(&self) -> ImuConfig {
        ImuConfig {
            errors: self.imu_preset.errors(),
            mount: ImuMount { lever_arm_m: self.rig.shelf_imu_center_m(), orientation: MountOrientation::Aligned },
            sample_period_s: self.imu_sample_period_s,
            filter: TiltFilter::default(),
            shock: None,
        }
    }

    /// The outputs at the current communication point, in [`OUTPUTS`]' order.
    pub fn outputs(&self) -> &[f64] {
        &self.outputs
    }

    fn schedule(&self) -> Result<Vec<RigEvent>, String> {
        let mut events = Vec::new();
        for k in 0..N_EVENTS {
            let Some(action) = table::action_of(self.event_action[k], self.event_angle_deg[k]) else { continue };
            let t_s = self.event_t_s[k];
            let n = k + 1;
            if !(t_s.is_finite() && t_s >= 0.0) {
                return Err(format!("event{n}.t_s = {t_s} is out of range; allowed: a finite time >= 0"));
            }
            if events.last().is_some_and(|e: &RigEvent| e.t_s > t_s) {
                return Err(format!(
                    "event{n}.t_s = {t_s} s is before the event it follows; give events in time order"
                ));
            }
            match action {
                RigAction::InsertPin { hole_deg } | RigAction::RemovePin { hole_deg }
                    if !models::rig::is_hole(hole_deg) =>
                {
                    return Err(format!(
                        "event{n}.angle_deg = {hole_deg}° is not a hole; allowed: multiples of 10° from -90° to 90°"
                    ));
                }
                RigAction::Hold { angle_deg } if !angle_deg.is_finite() => {
                    return Err(format!("event{n}.angle_deg = {angle_deg} is not finite"));
                }
                _ => {}
            }
            events.push(RigEvent { t_s, action });
        }
        Ok(events)
    }

    fn start(&self) -> Result<Running, String> {
        let dt = self.rig.dt_s;
        let rig = PendulumRig::new(self.rig).map_err(|e| format!("rig.{e}"))?;
        let n = self.encoder_sample_period_s / dt;
        if !(n.is_finite() && n.round() >= 1.0 && (n - n.round()).abs() <= 1e-9 * n.round()) {
            return Err(format!(
                "encoder.sample_period_s = {} s is not a whole multiple (>= 1) of rig.dt_s = {dt} s",
                self.encoder_sample_period_s
            ));
        }
        if !(self.imu_sample_period_s.is_finite() && self.imu_sample_period_s >= dt * (1.0 - 1e-9)) {
            return Err(format!(
                "imu.sample_period_s = {} s is out of range; allowed: at least rig.dt_s ({dt} s)",
                self.imu_sample_period_s
            ));
        }
        let (seed, index) = match (u64::try_from(self.seed), u64::try_from(self.trial)) {
            (Ok(s), Ok(i)) => (s, i),
            _ => return Err(format!("seed = {} and trial = {} must be >= 0", self.seed, self.trial)),
        };
        let events = self.schedule()?;
        let gravity = [0.0, -self.rig.gravity_m_per_s2, 0.0];
        let imu =
            ImuPart::new(0, RigBody::Link, self.imu_config(), gravity, Trial::new(seed, index).rng(Stream::Imu(0)))
                .map_err(|e| format!("imu: {e}"))?;
        let imu_clock = Clock::new(Part::<Bus>::rates(&imu)[0], dt);
        let mut r = Running {
            rig,
            bus: Bus { mounts: Mounts::new(1) },
            imu,
            encoder_clock: Clock::new(Rate::every(self.encoder_sample_period_s), dt),
            imu_clock,
            events,
            next_event: 0,
            energy_ceiling_j: f64::INFINITY,
            step: 0,
            dt_s: dt,
            contact_force_n: 0.0,
            encoder_deg: f64::NAN,
        };
        r.events(&self.encoder)?;
        Ok(r)
    }
}

impl Fmi2Model for PendulumRigModel {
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
            encoder_sample_period_s: Encoder::PAPER_SAMPLE_PERIOD_S,
            imu_preset: Preset::DEFAULT,
            imu_sample_period_s: ImuConfig::DEFAULT_SAMPLE_PERIOD_S,
            event_t_s: [0.0; N_EVENTS],
            event_action: [table::NONE; N_EVENTS],
            event_angle_deg: [0.0; N_EVENTS],
            seed: 0,
            trial: 0,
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
        let dt = self.running.as_ref().ok_or("the rig is not initialized")?.dt_s;
        let n = crate::fmi2::whole_steps(h_s, dt, "rig")?;
        let mut r = self.running.take().ok_or("the rig is not initialized")?;
        let encoder = self.encoder;
        let result = (0..n).try_for_each(|_| r.step(&encoder));
        r.outputs(&mut self.outputs);
        self.running = Some(r);
        result
    }
}

#[cfg(test)]
mod tests;
