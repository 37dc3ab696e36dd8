//! `[odometry]`: the tread odometry recorded beside the states.

use controllers::config::samples_per_control;
use models::sensors::TreadOdometry;
use toml::Spanned;

use super::file::{OdometryLayer, value};
use super::source::{ScenarioError, Source, show};

/// The odometry and its sample period (the controller's unless told).
pub fn resolve(
    src: &Source,
    layer: Option<&Spanned<OdometryLayer>>,
    dt_s: f64,
    default_period_s: f64,
) -> Result<(TreadOdometry, f64), ScenarioError> {
    let empty = OdometryLayer::default();
    let o = layer.map_or(&empty, |l| l.get_ref());
    let d = TreadOdometry::default();
    let odo = TreadOdometry {
        sigma_position_m: value(&o.sigma_position_m, d.sigma_position_m),
        sigma_speed_m_per_s: value(&o.sigma_speed_m_per_s, d.sigma_speed_m_per_s),
        position_lsb_m: value(&o.position_lsb_m, d.position_lsb_m),
        speed_lsb_m_per_s: value(&o.speed_lsb_m_per_s, d.speed_lsb_m_per_s),
    };
    odo.validate().map_err(|e| {
        let field = e.field.trim_start_matches("odometry_");
        src.field_error(
            o.span_of(field).or(layer.map(|l| l.span())),
            field,
            format!("{} is out of range; allowed: {}", show(e.value), e.allowed),
        )
    })?;
    let period = value(&o.sample_period_s, default_period_s);
    if samples_per_control(period, dt_s).is_none() {
        return Err(src.field_error(
            o.span_of("sample_period_s").or(layer.map(|l| l.span())),
            "sample_period_s",
            format!("{} is out of range; allowed: a whole multiple (>= 1) of plant.dt_s ({dt_s})", show(period)),
        ));
    }
    Ok((odo, period))
}
