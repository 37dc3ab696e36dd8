//! `experiment = "imu_emulation"`: an IMU alone on a platform that follows
//! a reference trajectory, the redundant-IMU paper's emulation (§5.7) of a
//! recording. `kind = "static"` holds the platform still at an attitude: a
//! static recording for Allan-variance identification (§5.6.2: three hours).

use cosim::Platform;
use cosim::experiments::emulation::EmulationExperiment;
use models::sensors::imu::MountOrientation;

use super::common::{check_steps, degrees};
use super::file::{ScenarioFile, TrajectoryLayer, value};
use super::source::{ScenarioError, Source, show};

pub fn resolve(src: &Source, f: &ScenarioFile, duration_s: f64) -> Result<EmulationExperiment, ScenarioError> {
    let Some(imu) = &f.imu else {
        return Err(src.field_error(Some(f.name.span()), "imu", "an imu_emulation scenario needs an [imu]".into()));
    };
    let empty = TrajectoryLayer::default();
    let t = f.trajectory.as_ref().map_or(&empty, |t| t.get_ref());
    let kind = value(&t.kind, "static".to_string());
    if kind != "static" {
        return Err(src.field_error(
            t.kind.as_ref().map(|k| k.span()),
            "kind",
            format!("no trajectory kind `{kind}`; allowed: static"),
        ));
    }
    let attitude = MountOrientation::Euler {
        roll_rad: degrees(src, &t.roll_deg, "roll_deg")?,
        pitch_rad: degrees(src, &t.pitch_deg, "pitch_deg")?,
        yaw_rad: degrees(src, &t.yaw_deg, "yaw_deg")?,
    };
    // No dynamics to resolve: the platform steps at the IMU's own period.
    let (choice, period_span) = super::imu::choice(src, imu)?;
    let sample_period_s = choice.sample_period_s;
    // The IMU's own check is against the physics step, which here is the
    // period itself: 0 would pass it. At most a second, as a navigation
    // IMU's.
    if !(sample_period_s > 0.0 && sample_period_s <= 1.0) {
        return Err(src.field_error(
            period_span.clone(),
            "sample_period_s",
            format!("{} is out of range; allowed: 0 < sample_period_s <= 1 s", show(sample_period_s)),
        ));
    }
    let layer = imu;
    let mut imu = super::imu::resolve::<Platform>(src, layer, super::imu::ImuSlot::Lone, sample_period_s, [0.0; 3])?;
    // One recorded row a sample.
    check_steps(duration_s, imu.config.sample_period_s, "sample_period_s").map_err(|m| match &period_span {
        Some(p) => src.field_error(Some(p.clone()), "sample_period_s", m),
        None => src.error(Some(layer.span()), "imu.sample_period_s", m),
    })?;
    super::fault::resolve(src, &f.faults, std::slice::from_mut(&mut imu), duration_s)?;
    Ok(EmulationExperiment { duration_s, imu, attitude })
}
