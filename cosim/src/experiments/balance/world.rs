//! The world of a balance trial: the plant and the sensors it carries, each
//! a part on the bus. The testbed runs them beside the controller; the
//! `BearPlant` FMU holds the very same parts in a [`Stepper`], so a master
//! that closes the loop around it gets the testbed's numbers by
//! construction.
//!
//! Parts, in the order they run each step: plant → IMUs → odometry →
//! direct-state sensor.

use controllers::{ControllerOutputs, ImuArrayMeasurement, ImuOdometryMeasurement, Measurement, StateMeasurement};
use models::BalanceState;
use models::balance::{BalancePlant, BearBody, BearChain, BearPlant, LinearPlant, NonlinearPendulum, PitchReadout};
use models::sensors::{DirectStateMeasurement, DirectStateSensor, OdometryReading, TreadOdometry};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Sensing, Truth, Variant};
use crate::RunError;
use crate::engine::{Flow, Now, Part, Rate, Stepper};
use crate::parts::imu::{CarriesImus, ImuPart, Mounts};
use crate::trial::{Stream, Trial};

/// The signals the parts exchange.
#[derive(Clone, Serialize, Deserialize)]
pub struct BalanceBus {
    pub(super) now: Now,
    pub truth: BalanceState,
    pub zmp_speed_m_per_s: f64,
    pub theta_rad: f64,
    /// Force of a striking object on the body during the last step, N.
    pub contact_force_n: f64,
    /// Where the striking ball launched last is (x, y, z in the
    /// simulation's frame), m: a Rapier BEAR's, once it has launched one.
    pub striker_m: Option<[f64; 3]>,
    /// The body's and the base's motion, and each IMU's latest reading.
    pub mounts: Mounts<BearBody>,
    /// How the body IMU's tilt reads as the body's pitch (`imu_odometry`).
    pub(super) pitch_readout: Option<PitchReadout>,
    pub odometry: OdometryReading,
    /// The direct-state sensor's latest sample (held between samples).
    pub direct: Option<DirectStateMeasurement>,
    /// The controller's outputs, its command the plant's input.
    pub outputs: ControllerOutputs,
    /// A force along x on the body's centre of mass over each step, N: a
    /// plant FMU's input (0 in the testbed, whose pushes are scheduled in
    /// the plant).
    pub external_force_n: f64,
}

impl BalanceBus {
    /// The body IMU's latest pitch and pitch rate, rad and rad/s.
    pub fn imu_pitch(&self) -> Option<(f64, f64)> {
        // The readout first: without a body IMU there is no reading 0.
        let r = self.pitch_readout?;
        let s = self.mounts.reading(0).sample?;
        Some((r.pitch_rad(s.tilt_rad), r.pitch_rate_rad_per_s(s.gyro_rad_per_s[2])))
    }

    /// Where the clock was at the last events.
    pub fn now(&self) -> Now {
        self.now
    }
}

impl CarriesImus for BalanceBus {
    type Body = BearBody;
    fn mounts(&mut self) -> &mut Mounts<BearBody> {
        &mut self.mounts
    }
}

impl Sensing {
    /// The controller's measurement from the sensors' latest samples on
    /// `bus`.
    pub fn measure(&self, bus: &BalanceBus, now: &Now) -> Result<Measurement, RunError> {
        let missing = |what| RunError::NoMeasurement { time_s: now.t_s, what };
        Ok(match self {
            Sensing::DirectStates => {
                let y = bus.direct.ok_or(missing("direct-state"))?;
                // An unmeasured velocity reaches the controller as 0; its
                // channel set (measure_velocity) ignores it.
                Measurement::DirectStates(StateMeasurement::new(y.x_cm_m, y.x_cm_dot_m_per_s.unwrap_or(0.0), y.x_zmp_m))
            }
            Sensing::ImuOdometry { .. } => {
                let (pitch_rad, pitch_rate_rad_per_s) = bus.imu_pitch().ok_or(missing("body IMU"))?;
                Measurement::ImuOdometry(ImuOdometryMeasurement {
                    pitch_rad,
                    pitch_rate_rad_per_s,
                    tread_position_m: bus.odometry.position_m,
                    tread_speed_m_per_s: bus.odometry.speed_m_per_s,
                })
            }
            Sensing::ImuArray { slots } => {
                let mut m = ImuArrayMeasurement {
                    tread_position_m: bus.odometry.position_m,
                    tread_speed_m_per_s: bus.odometry.speed_m_per_s,
                    ..Default::default()
                };
                for (k, &i) in slots.iter().enumerate() {
                    let s = bus.mounts.reading(i).sample.ok_or(missing("array IMU"))?;
                    m.gyro_rad_per_s[k] = s.gyro_rad_per_s;
                    m.accel_m_per_s2[k] = s.accel_m_per_s2;
                }
                Measurement::ImuArray(m)
            }
        })
    }
}

/// The truth, analytic or Rapier.
#[derive(Clone, Serialize, Deserialize)]
enum Plant {
    Linear(LinearPlant),
    Nonlinear(NonlinearPendulum),
    /// With the chain's coordinates since the last step: read from the
    /// multibody once per step, however many readouts take them.
    Rapier(Box<BearPlant>, BearChain),
}

/// The plant: publishes its state at each step, steps with the controller's
/// command.
#[derive(Clone, Serialize, Deserialize)]
pub struct PlantPart {
    plant: Plant,
    /// The bodies whose motion an IMU needs.
    carries: Vec<BearBody>,
}

impl PlantPart {
    fn new(v: &Variant) -> Result<Self, RunError> {
        let x0 = v.initial_state;
        let analytic = |plant| Self { plant, carries: Vec::new() };
        Ok(match &v.truth {
            Truth::Linear(p) => analytic(Plant::Linear(LinearPlant::new(*p, x0)?)),
            Truth::Nonlinear(p) => analytic(Plant::Nonlinear(NonlinearPendulum::new(*p, x0)?)),
            Truth::Rapier(bear) => {
                let mut carries: Vec<BearBody> = Vec::new();
                for m in &v.imus {
                    if !carries.contains(&m.body) {
                        carries.push(m.body);
                    }
                }
                let plant = Box::new(BearPlant::new(bear.clone(), x0)?);
                let chain = plant.chain();
                Self { plant: Plant::Rapier(plant, chain), carries }
            }
        })
    }

    fn publish_motion(&self, bus: &mut BalanceBus) {
        if let Plant::Rapier(_, chain) = &self.plant {
            for &body in &self.carries {
                bus.mounts.set_motion(body, chain.motion(body));
            }
        }
    }
}

impl Part<BalanceBus> for PlantPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::EveryStep]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, now: &Now) -> Result<Flow, RunError> {
        let (truth, zmp_speed_m_per_s, theta_rad, contact_force_n) = match &self.plant {
            Plant::Linear(p) => (p.state(), p.zmp_speed_m_per_s(), p.theta_rad(), 0.0),
            Plant::Nonlinear(p) => (p.state(), p.zmp_speed_m_per_s(), p.theta_rad(), 0.0),
            Plant::Rapier(p, c) => (c.state(), c.base_speed_m_per_s, c.theta_rad(), p.contact_force_n()),
        };
        if !truth.is_finite() {
            return Err(RunError::Unstable { time_s: now.t_s });
        }
        bus.now = *now;
        bus.truth = truth;
        bus.zmp_speed_m_per_s = zmp_speed_m_per_s;
        bus.theta_rad = theta_rad;
        bus.contact_force_n = contact_force_n;
        bus.striker_m = match &self.plant {
            Plant::Rapier(p, _) => p.striker_position_m(),
            _ => None,
        };
        Ok(Flow::Continue)
    }

    fn advance(&mut self, bus: &mut BalanceBus, _: &Now) -> Result<(), RunError> {
        let u = bus.outputs.u_m_per_s;
        match &mut self.plant {
            Plant::Linear(p) => p.step(u),
            Plant::Nonlinear(p) => p.step(u),
            Plant::Rapier(p, chain) => {
                p.set_external_force_n(bus.external_force_n);
                p.step(u);
                *chain = p.chain();
            }
        }
        self.publish_motion(bus);
        Ok(())
    }
}

/// Tread odometry at its own period.
#[derive(Clone, Serialize, Deserialize)]
pub struct OdometryPart {
    model: TreadOdometry,
    rng: ChaCha8Rng,
}

impl Part<BalanceBus> for OdometryPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::every(self.model.sample_period_s)]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, _: &Now) -> Result<Flow, RunError> {
        bus.odometry = self.model.sample(bus.truth.x_zmp_m, bus.zmp_speed_m_per_s, &mut self.rng);
        Ok(Flow::Continue)
    }
}

/// The paper's direct-state sensor, at the controller's sample period.
#[derive(Clone, Serialize, Deserialize)]
pub struct DirectSensorPart {
    sensor: DirectStateSensor,
    period_s: f64,
    rng: ChaCha8Rng,
}

impl Part<BalanceBus> for DirectSensorPart {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::every(self.period_s)]
    }

    fn on_event(&mut self, _: usize, bus: &mut BalanceBus, now: &Now) -> Result<Flow, RunError> {
        bus.direct = Some(self.sensor.sample(&bus.truth, now.t_s, &mut self.rng));
        Ok(Flow::Continue)
    }
}

/// A part of the world.
// An IMU's error-model state is the large variant; a trial holds a handful
// of parts in one vector, stepped in place every physics step, where a box
// would only add an indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Serialize, Deserialize)]
pub enum WorldPart {
    Plant(PlantPart),
    Imu(ImuPart<BearBody>),
    Odometry(OdometryPart),
    DirectSensor(DirectSensorPart),
}

impl Part<BalanceBus> for WorldPart {
    fn rates(&self) -> Vec<Rate> {
        match self {
            WorldPart::Plant(p) => p.rates(),
            WorldPart::Imu(p) => Part::<BalanceBus>::rates(p),
            WorldPart::Odometry(p) => p.rates(),
            WorldPart::DirectSensor(p) => p.rates(),
        }
    }

    fn on_event(&mut self, event: usize, bus: &mut BalanceBus, now: &Now) -> Result<Flow, RunError> {
        match self {
            WorldPart::Plant(p) => p.on_event(event, bus, now),
            WorldPart::Imu(p) => p.on_event(event, bus, now),
            WorldPart::Odometry(p) => p.on_event(event, bus, now),
            WorldPart::DirectSensor(p) => p.on_event(event, bus, now),
        }
    }

    fn advance(&mut self, bus: &mut BalanceBus, now: &Now) -> Result<(), RunError> {
        match self {
            WorldPart::Plant(p) => p.advance(bus, now),
            WorldPart::Imu(p) => p.advance(bus, now),
            WorldPart::Odometry(p) => p.advance(bus, now),
            WorldPart::DirectSensor(p) => p.advance(bus, now),
        }
    }
}

/// Whether the world carries the direct-state sensor: when the controller
/// measures with it, or always (a plant FMU, which outputs every sensor).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectSensor {
    AsSensed,
    Always,
}

/// The world of trial `trial` of `v`, on a fresh bus whose clock stands
/// before t = 0: plant, every IMU, odometry and, as asked, the direct-state
/// sensor, each drawing on its own stream of the trial.
pub fn world(v: &Variant, trial: Trial, direct: DirectSensor) -> Result<(Vec<WorldPart>, BalanceBus), RunError> {
    let pendulum = v.truth.pendulum();
    let plant = PlantPart::new(v)?;
    let mut bus = BalanceBus {
        now: Now { step: 0, t_s: 0.0, dt_s: pendulum.dt_s },
        truth: v.initial_state,
        zmp_speed_m_per_s: 0.0,
        theta_rad: 0.0,
        contact_force_n: 0.0,
        striker_m: None,
        mounts: Mounts::new(v.imus.len()),
        pitch_readout: match &v.sensing {
            Sensing::ImuOdometry { readout } => Some(*readout),
            _ => None,
        },
        odometry: OdometryReading::default(),
        direct: None,
        outputs: ControllerOutputs::default(),
        external_force_n: 0.0,
    };
    plant.publish_motion(&mut bus);
    let mut parts = vec![WorldPart::Plant(plant)];
    let gravity = [0.0, -pendulum.gravity_m_per_s2, 0.0];
    for (n, m) in v.imus.iter().enumerate() {
        let k = n as u32;
        let part = ImuPart::new(n, m.body, m.config, gravity, trial.rng(Stream::Imu(k)))?
            .with_faults(&m.faults, trial.rng(Stream::ImuFault(k)))?;
        parts.push(WorldPart::Imu(part));
    }
    parts.push(WorldPart::Odometry(OdometryPart { model: v.odometry, rng: trial.rng(Stream::Odometry) }));
    if direct == DirectSensor::Always || v.sensing == Sensing::DirectStates {
        parts.push(WorldPart::DirectSensor(DirectSensorPart {
            sensor: v.sensor.clone(),
            period_s: v.controller_params().sample_period_s,
            rng: trial.rng(Stream::StateSensor),
        }));
    }
    Ok((parts, bus))
}

/// The world of a plant FMU: trial `trial` of `v`, every sensor sampled,
/// its events at t = 0 run.
pub fn world_stepper(v: &Variant, trial: Trial) -> Result<Stepper<WorldPart, BalanceBus>, RunError> {
    let (parts, bus) = world(v, trial, DirectSensor::Always)?;
    let mut s = Stepper::new(parts, bus, v.dt_s());
    s.start()?;
    Ok(s)
}
