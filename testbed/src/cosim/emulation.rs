//! The IMU-emulation master: the platform's motion at each sample, the
//! virtual IMU sampled on it, every sample recorded.

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use models::sensors::imu::{BodyMotion, VirtualImu};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use rapier3d_f64::math::{Pose, Vector};

use super::RunError;
use crate::scenario::EmulationScenario;

/// The CSV header of an emulated recording: the IMU's own axes.
pub const IMU_COLUMNS: [&str; 7] = [
    "t_s",
    "gyro_x_deg_per_s",
    "gyro_y_deg_per_s",
    "gyro_z_deg_per_s",
    "accel_x_m_per_s2",
    "accel_y_m_per_s2",
    "accel_z_m_per_s2",
];

/// Standard gravity, m/s²: the platform's world is z up.
pub const GRAVITY_M_PER_S2: f64 = 9.80665;

pub struct ImuRecorder {
    csv: csv::Writer<BufWriter<File>>,
    fields: Vec<String>,
}

impl ImuRecorder {
    pub fn create(path: &Path) -> Result<Self, csv::Error> {
        let file = File::options().write(true).create_new(true).open(path)?;
        let mut csv = csv::Writer::from_writer(BufWriter::with_capacity(1 << 20, file));
        csv.write_record(IMU_COLUMNS)?;
        Ok(Self { csv, fields: Vec::with_capacity(IMU_COLUMNS.len()) })
    }
}

/// What an emulation produced.
#[derive(Debug, Clone, Copy)]
pub struct EmulationOutcome {
    pub samples: u64,
    pub sample_rate_hz: f64,
}

/// Emulates `duration_s` of recording; samples at t = 0, h, 2h, ….
pub fn run_emulation(
    s: &EmulationScenario,
    duration_s: f64,
    seed: u64,
    mut recorder: Option<&mut ImuRecorder>,
) -> Result<EmulationOutcome, RunError> {
    let h = s.imu.config.sample_period_s;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut imu = VirtualImu::new(s.imu.config, [0.0, 0.0, -GRAVITY_M_PER_S2], &mut rng)?;
    let attitude = s.attitude.body_from_sensor()?;
    let still = BodyMotion {
        pose: Pose::from_rotation(attitude),
        linvel_m_per_s: Vector::ZERO,
        angvel_rad_per_s: Vector::ZERO,
        center_of_mass_m: Vector::ZERO,
    };
    let n = (duration_s / h).round() as u64;
    for k in 0..=n {
        if k > 0 {
            imu.advance(&still, h);
        }
        let out = imu.sample(&still, k as f64 * h, &mut rng);
        if let Some(r) = recorder.as_deref_mut() {
            r.fields.clear();
            r.fields.push((k as f64 * h).to_string());
            r.fields.extend(out.gyro_rad_per_s.iter().map(|w| w.to_degrees().to_string()));
            r.fields.extend(out.accel_m_per_s2.iter().map(|f| f.to_string()));
            r.csv.write_record(&r.fields)?;
        }
    }
    if let Some(r) = recorder {
        r.csv.flush()?;
    }
    Ok(EmulationOutcome { samples: n + 1, sample_rate_hz: 1.0 / h })
}
