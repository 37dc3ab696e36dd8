//! One `[[disturbances]]` entry: an impulse, a force or a strike on the
//! BEAR's body.

use models::{BearParams, Disturbance};
use toml::Spanned;

use super::common::{renamed, span};
use super::file::{DisturbanceLayer, DisturbanceName, value};
use super::source::{ScenarioError, Source};

/// A strike's restitution unless told.
const DEFAULT_RESTITUTION: f64 = 0.5;

pub fn resolve(src: &Source, d: &DisturbanceLayer, bear: &BearParams) -> Result<Disturbance, ScenarioError> {
    renamed(src, &d.impulse_ns, "impulse_ns", "impulse_n_s", "it is N·s, not nanoseconds")?;
    let need = |f: &Option<Spanned<f64>>, name: &str| -> Result<f64, ScenarioError> {
        f.as_ref().map(|s| *s.get_ref()).ok_or_else(|| {
            src.field_error(
                Some(d.kind.span()),
                "kind",
                format!("a {:?} disturbance needs `{name}`", d.kind.get_ref()).to_lowercase(),
            )
        })
    };
    let time_s = *d.time_s.get_ref();
    let disturbance = match d.kind.get_ref() {
        DisturbanceName::Impulse => Disturbance::Impulse { time_s, impulse_n_s: need(&d.impulse_n_s, "impulse_n_s")? },
        DisturbanceName::Force => Disturbance::Force {
            time_s,
            duration_s: need(&d.duration_s, "duration_s")?,
            force_n: need(&d.force_n, "force_n")?,
        },
        DisturbanceName::Strike => Disturbance::Strike {
            time_s,
            mass_kg: need(&d.mass_kg, "mass_kg")?,
            speed_m_per_s: need(&d.speed_m_per_s, "speed_m_per_s")?,
            restitution: value(&d.restitution, DEFAULT_RESTITUTION),
        },
    };
    // Checked alone, so that the error is this entry's.
    let alone = BearParams { disturbances: vec![disturbance], ..bear.clone() };
    alone.validate().map_err(|e| {
        let at = match e.field {
            "disturbance_time_s" => Some(d.time_s.span()),
            "impulse_n_s" => span(&d.impulse_n_s),
            "duration_s" => span(&d.duration_s),
            "force_n" => span(&d.force_n),
            "mass_kg" => span(&d.mass_kg),
            "speed_m_per_s" => span(&d.speed_m_per_s),
            "restitution" => span(&d.restitution),
            _ => None,
        };
        // The model calls the entry's `time_s` by a name of its own.
        let key = if e.field == "disturbance_time_s" { "time_s" } else { e.field };
        src.field_error(at.or(Some(d.kind.span())), key, format!("{} is out of range; allowed: {}", e.value, e.allowed))
    })?;
    Ok(disturbance)
}
