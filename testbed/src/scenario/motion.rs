//! `[motion]` and `[gps]` of a navigation scenario: a
//! `navigation::MotionDefinition` and a `navigation::GpsConfig`, each
//! validated by its own crate, the field it names turned back into the line
//! it was written on.

use std::ops::Range;

use nalgebra::Vector3;
use navigation::gps::{CorrelatedError, GpsError};
use navigation::{GpsConfig, InitialDefinition, MotionDefinition, MotionError, Outage, SegmentDefinition, Trajectory};
use toml::Spanned;

use super::common::span;
use super::file::value;
use super::navigation_file::{GpsLayer, InitialLayer, MotionLayer, NavigationFile, SegmentLayer};
use super::source::{ScenarioError, Source, show};

/// The most times one segment may repeat.
const MAX_REPEAT: i64 = 10_000;

fn required<T: Clone>(src: &Source, f: &Option<Spanned<T>>, at: Range<usize>, field: &str) -> Result<T, ScenarioError> {
    f.as_ref()
        .map(|s| s.get_ref().clone())
        .ok_or_else(|| src.error(Some(at), field.to_string(), format!("`{field}` is missing; it is required")))
}

/// `[motion]`, validated into the reference trajectory.
pub fn trajectory(src: &Source, f: &NavigationFile) -> Result<Trajectory, ScenarioError> {
    let Some(m) = &f.motion else {
        return Err(src.error(
            Some(f.name.span()),
            "motion",
            "a navigation scenario needs a [motion]: [motion.initial] and [[motion.segments]]",
        ));
    };
    let Some(init) = &m.get_ref().initial else {
        return Err(src.error(
            Some(m.span()),
            "motion.initial",
            "[motion] needs [motion.initial] with latitude_deg, longitude_deg and height_m",
        ));
    };
    let i = init.get_ref();
    let at = init.span();
    let initial = InitialDefinition {
        latitude_deg: required(src, &i.latitude_deg, at.clone(), "motion.initial.latitude_deg")?,
        longitude_deg: required(src, &i.longitude_deg, at.clone(), "motion.initial.longitude_deg")?,
        height_m: required(src, &i.height_m, at.clone(), "motion.initial.height_m")?,
        velocity_ned_m_per_s: value(&i.velocity_ned_m_per_s, [0.0; 3]),
        attitude_wxyz: value(&i.attitude_wxyz, [1.0, 0.0, 0.0, 0.0]),
    };
    // Each definition segment, and the written entry it came from.
    let mut segments = Vec::new();
    let mut origin = Vec::new();
    for (k, s) in m.get_ref().segments.iter().enumerate() {
        let l = s.get_ref();
        let field = format!("motion.segments[{k}].duration_s");
        let repeat = value(&l.repeat, 1);
        if !(1..=MAX_REPEAT).contains(&repeat) {
            return Err(src.field_error(
                span(&l.repeat),
                "repeat",
                format!("{repeat} is out of range; allowed: 1 ..= {MAX_REPEAT}"),
            ));
        }
        let d = SegmentDefinition {
            duration_s: required(src, &l.duration_s, s.span(), &field)?,
            angular_rate_deg_per_s: value(&l.angular_rate_deg_per_s, [0.0; 3]),
            body_acceleration_m_per_s2: l.body_acceleration_m_per_s2.as_ref().map(|a| *a.get_ref()),
            ned_acceleration_m_per_s2: l.ned_acceleration_m_per_s2.as_ref().map(|a| *a.get_ref()),
        };
        for _ in 0..repeat {
            segments.push(d);
            origin.push(k);
        }
    }
    let def = MotionDefinition { initial, segments };
    def.validate().map_err(|e| motion_error(src, m, &origin, e))
}

/// A motion error at the line of the field it names.
fn motion_error(src: &Source, m: &Spanned<MotionLayer>, origin: &[usize], e: MotionError) -> ScenarioError {
    let (field, message) = match &e {
        MotionError::OutOfRange { field, .. } | MotionError::Invalid { field, .. } => (field.clone(), e.to_string()),
        MotionError::LeavesLatitudeRange { .. } => (String::new(), e.to_string()),
    };
    let layer = m.get_ref();
    let initial = layer.initial.as_ref();
    if let Some(key) = field.strip_prefix("initial.") {
        let key = key.split('[').next().unwrap_or(key);
        let at = initial.and_then(|i| initial_span(i.get_ref(), key)).or(initial.map(|i| i.span()));
        return src.field_error(at, key, message);
    }
    if let Some(rest) = field.strip_prefix("segments[") {
        let (index, tail) = rest.split_once(']').unwrap_or((rest, ""));
        let expanded: usize = index.parse().unwrap_or(0);
        let k = origin.get(expanded).copied().unwrap_or(0);
        // Name the entry as written, not the repeat it was found in.
        let message = message.replacen(&format!("segments[{expanded}]"), &format!("segments[{k}]"), 1);
        let segment = &layer.segments[k];
        let key = tail.trim_start_matches('.').split('[').next().unwrap_or("");
        let at = segment_span(segment.get_ref(), key).unwrap_or(segment.span());
        let key = if key.is_empty() { format!("motion.segments[{k}]") } else { key.to_string() };
        return src.field_error(Some(at), &key, message);
    }
    src.error(Some(m.span()), format!("motion.{field}"), message)
}

fn initial_span(i: &InitialLayer, key: &str) -> Option<Range<usize>> {
    match key {
        "latitude_deg" => span(&i.latitude_deg),
        "longitude_deg" => span(&i.longitude_deg),
        "height_m" => span(&i.height_m),
        "velocity_ned_m_per_s" => span(&i.velocity_ned_m_per_s),
        "attitude_wxyz" => span(&i.attitude_wxyz),
        _ => None,
    }
}

fn segment_span(s: &SegmentLayer, key: &str) -> Option<Range<usize>> {
    match key {
        "duration_s" => span(&s.duration_s),
        "angular_rate_deg_per_s" => span(&s.angular_rate_deg_per_s),
        "body_acceleration_m_per_s2" => span(&s.body_acceleration_m_per_s2),
        "ned_acceleration_m_per_s2" => span(&s.ned_acceleration_m_per_s2),
        _ => None,
    }
}

/// `[gps]` (every key optional, `GpsConfig::default()`'s otherwise),
/// checked against the IMU rate; `imu_at` is where that rate was set.
pub fn gps(
    src: &Source,
    f: &NavigationFile,
    imu_rate_hz: f64,
    imu_at: Option<Range<usize>>,
) -> Result<GpsConfig, ScenarioError> {
    let empty = GpsLayer::default();
    let (g, table_at) = match &f.gps {
        Some(g) => (g.get_ref(), Some(g.span())),
        None => (&empty, None),
    };
    let d = GpsConfig::default();
    let correlated = match &g.correlated {
        Some(c) => {
            let l = c.get_ref();
            Some(CorrelatedError {
                sigma_ned: required(src, &l.sigma_position_ned_m, c.span(), "gps.correlated.sigma_position_ned_m")?,
                tau_s: required(src, &l.tau_s, c.span(), "gps.correlated.tau_s")?,
            })
        }
        None => None,
    };
    let mut outages = Vec::with_capacity(g.outages.len());
    for (k, o) in g.outages.iter().enumerate() {
        let l = o.get_ref();
        outages.push(Outage {
            start_s: required(src, &l.start_s, o.span(), &format!("gps.outages[{k}].start_s"))?,
            duration_s: required(src, &l.duration_s, o.span(), &format!("gps.outages[{k}].duration_s"))?,
        });
    }
    let config = GpsConfig {
        rate_hz: value(&g.rate_hz, d.rate_hz),
        sigma_position_ned_m: value(&g.sigma_position_ned_m, d.sigma_position_ned_m),
        sigma_velocity_ned_m_per_s: value(&g.sigma_velocity_ned_m_per_s, d.sigma_velocity_ned_m_per_s),
        correlated_position: correlated,
        lever_arm_b_m: g.lever_arm_b_m.as_ref().map_or(d.lever_arm_b_m, |l| Vector3::from(*l.get_ref())),
        outages,
    };
    config.validate(imu_rate_hz).map_err(|GpsError::OutOfRange { field, value, allowed }| {
        // The receiver's own names, and the scenario's keys they are.
        let base = field.split('[').next().unwrap_or(&field).to_string();
        let (key, at) = match base.as_str() {
            "rate_hz" => ("rate_hz".to_string(), span(&g.rate_hz).or(imu_at.clone()).or(table_at.clone())),
            "sigma_position_m" => ("sigma_position_ned_m".into(), span(&g.sigma_position_ned_m)),
            "sigma_velocity_m_per_s" => ("sigma_velocity_ned_m_per_s".into(), span(&g.sigma_velocity_ned_m_per_s)),
            "correlated.sigma_position_m" | "correlated.tau_s" => {
                let c = g.correlated.as_ref().map(|c| c.get_ref());
                let at = if base.ends_with("tau_s") {
                    c.and_then(|c| span(&c.tau_s))
                } else {
                    c.and_then(|c| span(&c.sigma_position_ned_m))
                };
                (base.trim_start_matches("correlated.").replace("sigma_position_m", "sigma_position_ned_m"), at)
            }
            "lever_arm_b_m" => ("lever_arm_b_m".into(), span(&g.lever_arm_b_m)),
            _ => {
                // outages[k].start_s / duration_s
                let k: usize = field
                    .strip_prefix("outages[")
                    .and_then(|r| r.split(']').next())
                    .and_then(|n| n.parse().ok())
                    .unwrap_or(0);
                let key = field.rsplit('.').next().unwrap_or("").to_string();
                let at = g.outages.get(k).and_then(|o| {
                    let l = o.get_ref();
                    if key == "start_s" { span(&l.start_s) } else { span(&l.duration_s) }
                });
                (key, at)
            }
        };
        let index = field.find('[').filter(|_| !base.starts_with("outages")).map_or("", |i| &field[i..]);
        let at = at.or(table_at.clone()).or(Some(f.name.span()));
        src.field_error(at, &key, format!("gps.{key}{index} = {} is out of range; allowed: {allowed}", show(value)))
    })?;
    Ok(config)
}
