//! Virtual IMUs: mounted on Rapier bodies (lever arm and orientation), the
//! ideal readings by inverse strapdown (redundant-IMU seed §5.2), the MEMS
//! error model (§5.3) and its presets, and an on-board attitude output.

pub mod attitude;
mod error_model;
pub mod mount;
mod presets;
pub mod strapdown;
mod virtual_imu;

pub use attitude::{TiltEstimate, TiltFilter};
pub use error_model::{AxisErrors, BiasInstability, GaussMarkov, TriadErrors, TriadState};
pub use mount::{ImuMount, MountOrientation};
pub use presets::{ImuErrors, Preset};
pub use strapdown::{BodyMotion, IdealReading};
pub use virtual_imu::{ImuConfig, ImuSample, ShockModel, VirtualImu};

/// When a sensor with its own sample period samples on a physics clock of
/// step `dt_s`: sample `n` falls on the first physics step at or after
/// `n·period_s`, so the rate is the sensor's on average and each instant
/// is late by less than one step. A period that is a whole multiple of
/// `dt_s` samples exactly every that many steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleClock {
    steps_per_sample: f64,
    /// The next sample's index and its physics step.
    next: u64,
    next_step: u64,
}

impl SampleClock {
    pub fn new(period_s: f64, dt_s: f64) -> Self {
        Self { steps_per_sample: period_s / dt_s, next: 0, next_step: 0 }
    }

    fn step_of(&self, n: u64) -> u64 {
        // The tolerance keeps a whole-multiple period on its exact steps
        // through the rounding of period/dt.
        (n as f64 * self.steps_per_sample - 1e-9).ceil().max(0.0) as u64
    }

    /// Whether physics step `k` (called for k = 0, 1, 2, … in order)
    /// takes a sample.
    pub fn due(&mut self, k: u64) -> bool {
        if k < self.next_step {
            return false;
        }
        self.next += 1;
        self.next_step = self.step_of(self.next).max(k + 1);
        true
    }
}

#[cfg(test)]
mod clock_tests {
    use super::SampleClock;

    #[test]
    fn a_whole_multiple_samples_on_its_steps_and_any_period_keeps_its_rate() {
        let mut c = SampleClock::new(0.01, 0.001);
        let steps: Vec<u64> = (0..35).filter(|&k| c.due(k)).collect();
        assert_eq!(steps, vec![0, 10, 20, 30]);
        // 76 Hz on a 1-ms clock: 13.16 ms apart on average, each at most
        // one step late.
        let mut c = SampleClock::new(1.0 / 76.0, 0.001);
        let steps: Vec<u64> = (0..10_000).filter(|&k| c.due(k)).collect();
        assert_eq!(steps.len(), 760);
        for (n, &k) in steps.iter().enumerate() {
            let ideal = n as f64 / 76.0 / 0.001;
            assert!(k as f64 >= ideal - 1e-9 && (k as f64) < ideal + 1.0, "sample {n} at step {k}");
        }
    }
}
