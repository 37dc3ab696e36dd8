//! `[sensor]`: what the controller measures with, and the paper's
//! direct-state sensor.

use models::sensors::{DirectStateSensor, ImpactOffset, NoiseDistribution};

use super::common::Site;
use super::file::{MeasurementName, NoiseName, SensorLayer, value};
use super::source::ScenarioError;

pub struct SensorSetup {
    pub sensor: DirectStateSensor,
    pub measurement: MeasurementName,
}

pub fn resolve(site: &Site, s: &SensorLayer) -> Result<SensorSetup, ScenarioError> {
    let d = DirectStateSensor::default();
    let distribution = match value(&s.noise, NoiseName::Gaussian) {
        NoiseName::Gaussian => NoiseDistribution::Gaussian,
        NoiseName::PaperUniform => NoiseDistribution::PaperUniform,
        NoiseName::SeedUniform => {
            return Err(site.at(
                s.span_of("noise"),
                "noise",
                "`seed_uniform` is now `paper_uniform` (`seed` names the random seed only); rename the value".into(),
            ));
        }
    };
    let impact_set = s.impact_offset_m.is_some() || s.impact_time_s.is_some() || s.impact_decay_m_per_s.is_some();
    let sensor = DirectStateSensor {
        sigma_x_cm_m: value(&s.sigma_x_cm_m, d.sigma_x_cm_m),
        sigma_x_cm_dot_m_per_s: value(&s.sigma_x_cm_dot_m_per_s, d.sigma_x_cm_dot_m_per_s),
        sigma_x_zmp_m: value(&s.sigma_x_zmp_m, d.sigma_x_zmp_m),
        distribution,
        measure_velocity: value(&s.measure_velocity, d.measure_velocity),
        impact: impact_set.then(|| ImpactOffset {
            time_s: value(&s.impact_time_s, 0.0),
            offset_m: value(&s.impact_offset_m, 0.0),
            decay_m_per_s: value(&s.impact_decay_m_per_s, 0.0),
        }),
    };
    sensor.validate().map_err(|e| site.param(|f| s.span_of(f), e))?;
    Ok(SensorSetup { sensor, measurement: value(&s.measurement, MeasurementName::DirectStates) })
}
