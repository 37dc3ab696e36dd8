//! `bench imu`: emulating a static IMU recording with a preset's full error
//! model, beside the ideal preset in the same loop.

use std::time::Instant;

use serde::Serialize;
use testbed::commands::CommandError;
use testbed::output::Report;

use crate::rtf::{RealTime, runs_table};

/// `bench imu`: emulated recordings' real-time factors.
#[derive(Debug, Clone, Serialize)]
pub struct ImuBench {
    pub runs: Vec<RealTime>,
}

impl Report for ImuBench {
    fn table(&self) -> String {
        runs_table(&self.runs)
    }
}

/// Emulating a static IMU recording: `hours` at `rate_hz`, gyros and
/// accelerometers, with a preset's full error model, against the same loop
/// with the ideal preset (the peer: the loop's own cost).
pub fn imu(hours: f64, rate_hz: f64) -> Result<ImuBench, CommandError> {
    use models::sensors::imu::Preset;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    let n = (hours * 3600.0 * rate_hz).round() as u64;
    let dt = 1.0 / rate_hz;
    let mut runs = Vec::new();
    for preset in [Preset::XsensMti, Preset::Ideal] {
        let e = preset.errors();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (mut g, mut a) = (e.gyro.start(&mut rng), e.accel.start(&mut rng));
        let gravity = [0.0, 0.0, models::STANDARD_GRAVITY_M_PER_S2];
        let t0 = Instant::now();
        let mut sum = 0.0;
        for k in 0..n {
            let t = k as f64 * dt;
            let w = e.gyro.sample(&mut g, [0.0; 3], gravity, t, dt, &mut rng);
            let f = e.accel.sample(&mut a, gravity, gravity, t, dt, &mut rng);
            sum += w[0] + f[2];
        }
        let wall = t0.elapsed().as_secs_f64();
        std::hint::black_box(sum);
        runs.push(RealTime {
            name: format!("{} IMU, {hours} h static at {rate_hz} Hz ({n} samples × 6 axes)", preset.name()),
            simulated_s: hours * 3600.0,
            wall_s: wall,
            real_time_factor: hours * 3600.0 / wall,
            us_per_physics_step: wall / n as f64 * 1e6,
        });
    }
    Ok(ImuBench { runs })
}
