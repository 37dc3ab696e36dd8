//! `experiment = "imu_emulation"`: an IMU alone on a platform that follows
//! a reference trajectory, the redundant-IMU seed's emulation (§5.7) of a
//! recording. `kind = "static"` holds the platform still at an attitude: a
//! static recording for Allan-variance identification (§5.6.2: three hours).

use models::sensors::imu::MountOrientation;
use toml::Spanned;

use super::error::{ScenarioError, Source};
use super::imu::MountedImu;
use super::layers::{ImuLayer, TrajectoryLayer, value};

/// The platform's name, for `[imu] body`.
pub const PLATFORM: &str = "platform";

/// A validated emulation.
#[derive(Debug, Clone, Copy)]
pub struct EmulationScenario {
    pub imu: MountedImu,
    /// The platform's attitude in the world (z up, gravity along −z).
    pub attitude: MountOrientation,
}

pub fn resolve(
    src: &Source,
    trajectory: Option<&Spanned<TrajectoryLayer>>,
    imu: Option<&Spanned<ImuLayer>>,
    name_span: std::ops::Range<usize>,
) -> Result<EmulationScenario, ScenarioError> {
    let Some(imu) = imu else {
        return Err(src.field_error(Some(name_span), "imu", "an imu_emulation scenario needs an [imu]".into()));
    };
    let empty = TrajectoryLayer::default();
    let t = trajectory.map_or(&empty, |t| t.get_ref());
    let kind = value(&t.kind, "static".to_string());
    if kind != "static" {
        return Err(src.field_error(
            t.kind.as_ref().map(|k| k.span()),
            "kind",
            format!("no trajectory kind `{kind}`; allowed: static"),
        ));
    }
    let angle = |f: &Option<Spanned<f64>>, field: &str| -> Result<f64, ScenarioError> {
        let v = value(f, 0.0);
        if v.is_finite() {
            Ok(v.to_radians())
        } else {
            Err(src.field_error(
                f.as_ref().map(|s| s.span()),
                field,
                format!("{v} is out of range; allowed: a finite angle in degrees"),
            ))
        }
    };
    let attitude = MountOrientation::Euler {
        roll_rad: angle(&t.roll_deg, "roll_deg")?,
        pitch_rad: angle(&t.pitch_deg, "pitch_deg")?,
        yaw_rad: angle(&t.yaw_deg, "yaw_deg")?,
    };
    // No dynamics to resolve: the platform steps at the IMU's own period.
    let sample_period_s = value(&imu.get_ref().sample_period_s, 0.01);
    let resolved = super::imu::resolve(src, imu, sample_period_s, &[PLATFORM], [0.0; 3])?;
    Ok(EmulationScenario { imu: resolved, attitude })
}
