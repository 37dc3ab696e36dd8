//! A virtual IMU as a part: its strapdown integrates every physics step on
//! the motion of the body it rides, and it samples at its own period.

use models::balance::BearBody;
use models::rig::RigBody;
use models::sensors::imu::{BodyMotion, FaultSchedule, ImuConfig, ImuFault, ImuSample, Preset, VirtualImu};
use rand_chacha::ChaCha8Rng;

use crate::RunError;
use crate::engine::{Flow, Now, Part, Rate};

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

/// An IMU's latest sample, held until the next.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
pub struct ImuReading {
    pub sample: Option<ImuSample>,
    /// The step it was taken on.
    pub step: u64,
}

impl ImuReading {
    /// Whether the IMU sampled on `step`.
    pub fn sampled_on(&self, step: u64) -> bool {
        self.sample.is_some() && self.step == step
    }
}

/// The motion of every body of an experiment an IMU can ride, as the plant
/// last published it, and each IMU's latest reading.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Mounts<B> {
    /// In the order of `B::ALL`.
    motions: Vec<BodyMotion>,
    readings: Vec<ImuReading>,
    _bodies: std::marker::PhantomData<B>,
}

impl<B: MountBody> Mounts<B> {
    /// Every body at rest at the origin, `imus` IMUs without a sample.
    pub fn new(imus: usize) -> Self {
        Self {
            motions: vec![BodyMotion::default(); B::ALL.len()],
            readings: vec![ImuReading::default(); imus],
            _bodies: std::marker::PhantomData,
        }
    }

    fn index(body: B) -> usize {
        B::ALL.iter().position(|b| *b == body).expect("every body is in ALL")
    }

    pub fn motion(&self, body: B) -> &BodyMotion {
        &self.motions[Self::index(body)]
    }

    pub fn set_motion(&mut self, body: B, motion: BodyMotion) {
        self.motions[Self::index(body)] = motion;
    }

    /// The `n`-th IMU's latest reading.
    pub fn reading(&self, n: usize) -> &ImuReading {
        &self.readings[n]
    }
}

/// A bus that carries [`Mounts`].
pub trait CarriesImus {
    type Body: MountBody;
    fn mounts(&mut self) -> &mut Mounts<Self::Body>;
}

/// Serializable with its random streams' places, so that a saved plant FMU
/// draws on where it left off.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct ImuPart<Body> {
    /// Which of the bus's IMUs this is.
    pub index: usize,
    pub body: Body,
    imu: VirtualImu,
    rng: ChaCha8Rng,
    /// The faults' own stream, with faults.
    fault_rng: Option<ChaCha8Rng>,
}

impl<Body> ImuPart<Body> {
    /// A new IMU drawing its random constants and noise from `rng` (its own
    /// stream), in a world of gravity `gravity_m_per_s2`.
    pub fn new(
        index: usize,
        body: Body,
        config: ImuConfig,
        gravity_m_per_s2: [f64; 3],
        mut rng: ChaCha8Rng,
    ) -> Result<Self, RunError> {
        let imu = VirtualImu::new(config, gravity_m_per_s2, &mut rng)?;
        Ok(Self { index, body, imu, rng, fault_rng: None })
    }

    /// With `faults`, drawing from `fault_rng` (their own stream).
    pub fn with_faults(mut self, faults: &[ImuFault], fault_rng: ChaCha8Rng) -> Result<Self, RunError> {
        if !faults.is_empty() {
            self.imu = self.imu.with_faults(FaultSchedule::new(faults.to_vec())?);
            self.fault_rng = Some(fault_rng);
        }
        Ok(self)
    }
}

impl<B: CarriesImus> Part<B> for ImuPart<B::Body> {
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::every(self.imu.config().sample_period_s)]
    }

    fn on_event(&mut self, _: usize, bus: &mut B, now: &Now) -> Result<Flow, RunError> {
        let mounts = bus.mounts();
        let motion = mounts.motion(self.body);
        let sample = match &mut self.fault_rng {
            Some(f) => self.imu.sample_with_faults(motion, now.t_s, &mut self.rng, f),
            None => self.imu.sample(motion, now.t_s, &mut self.rng),
        };
        mounts.readings[self.index] = ImuReading { sample: Some(sample), step: now.step };
        Ok(Flow::Continue)
    }

    fn advance(&mut self, bus: &mut B, now: &Now) -> Result<(), RunError> {
        // Runs after the plant's advance: the motion is the step's end.
        self.imu.advance(bus.mounts().motion(self.body), now.dt_s);
        Ok(())
    }
}
