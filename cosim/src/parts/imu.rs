//! A virtual IMU as a part: its strapdown integrates every physics step on
//! the motion of the body it rides, and it samples at its own period.

use models::sensors::imu::{BodyMotion, ImuConfig, ImuSample, VirtualImu};
use rand_chacha::ChaCha8Rng;

use crate::RunError;
use crate::engine::{Flow, Now, Part, Rate};

/// An IMU's latest sample, held until the next.
#[derive(Debug, Clone, Copy, Default)]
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

/// A bus that carries the motion of the bodies IMUs ride, and their samples.
pub trait CarriesImus {
    type Body: Copy;
    /// The body's motion now, as the plant last published it.
    fn motion(&self, body: Self::Body) -> &BodyMotion;
    /// The `n`-th IMU's reading.
    fn imu_mut(&mut self, n: usize) -> &mut ImuReading;
}

pub struct ImuPart<Body> {
    /// Which of the bus's IMUs this is.
    pub index: usize,
    pub body: Body,
    imu: VirtualImu,
    rng: ChaCha8Rng,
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
        Ok(Self { index, body, imu, rng })
    }
}

impl<B: CarriesImus> Part<B> for ImuPart<B::Body>
where
    B::Body: Copy,
{
    fn rates(&self) -> Vec<Rate> {
        vec![Rate::every(self.imu.config().sample_period_s)]
    }

    fn on_event(&mut self, _: usize, bus: &mut B, now: &Now) -> Result<Flow, RunError> {
        let sample = self.imu.sample(bus.motion(self.body), now.t_s, &mut self.rng);
        *bus.imu_mut(self.index) = ImuReading { sample: Some(sample), step: now.step };
        Ok(Flow::Continue)
    }

    fn advance(&mut self, bus: &mut B, now: &Now) -> Result<(), RunError> {
        // Runs after the plant's advance: the motion is the step's end.
        self.imu.advance(bus.motion(self.body), now.dt_s);
        Ok(())
    }
}
