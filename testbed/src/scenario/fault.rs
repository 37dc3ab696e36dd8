//! `[[faults]]`: a fault on one axis of one IMU, from a time on
//! (`models::sensors::imu::fault`).

use models::sensors::imu::{DeadOutput, FaultKind, ImuChannel, ImuFault};
use toml::Spanned;

use cosim::MountedImu;

use super::common::span;
use super::file::FaultLayer;
use super::source::{ScenarioError, Source, show};

/// `"x"`, `"y"`, `"z"` as 0, 1, 2.
pub fn axis_index(name: &str) -> Option<usize> {
    ["x", "y", "z"].iter().position(|a| *a == name)
}

/// The keys each kind takes, besides `imu`, `channel`, `axis`, `time_s`
/// and `kind`.
fn sizes_of(kind: &str) -> &'static [&'static str] {
    match kind {
        "bias_step" => &["bias_rad_per_s", "bias_m_per_s2", "bias_sigmas"],
        "drift" => &["rate_rad_per_s2", "rate_m_per_s3"],
        "noise" => &["factor"],
        "dead" => &["output"],
        "scale_factor_step" => &["step"],
        _ => &[],
    }
}

const SIZE_KEYS: [&str; 8] =
    ["bias_rad_per_s", "bias_m_per_s2", "bias_sigmas", "rate_rad_per_s2", "rate_m_per_s3", "factor", "output", "step"];

/// Adds each fault of `layers` to the IMU it names in `imus`. A fault must
/// name an IMU that exists, an axis it measures, a time inside the run,
/// and the sizes of its kind in the unit of its channel.
pub fn resolve<B>(
    src: &Source,
    layers: &[Spanned<FaultLayer>],
    imus: &mut [MountedImu<B>],
    duration_s: f64,
) -> Result<(), ScenarioError> {
    for layer in layers {
        let (n, fault) = one(src, layer, imus, duration_s)?;
        imus[n].faults.push(fault);
    }
    Ok(())
}

fn one<B>(
    src: &Source,
    layer: &Spanned<FaultLayer>,
    imus: &[MountedImu<B>],
    duration_s: f64,
) -> Result<(usize, ImuFault), ScenarioError> {
    let l = layer.get_ref();
    let whole = Some(layer.span());
    // A key missing from the entry is named in it: `faults[1].channel`.
    let missing = |field: &str, allowed: &str| {
        let path = format!("{}.{field}", src.key_path_at(layer.span().start));
        src.error(whole.clone(), path, format!("a fault needs `{field}`; allowed: {allowed}"))
    };
    if imus.is_empty() {
        return Err(src.field_error(whole, "faults", "there is no IMU to fault; add [imu] or [[imus]]".into()));
    }
    let names: Vec<&str> = imus.iter().map(|m| m.name.as_str()).collect();
    let allowed_imus = format!("0 ..= {} or a name: {}", imus.len() - 1, names.join(", "));
    let n = match &l.imu {
        None if imus.len() == 1 => 0,
        None => return Err(missing("imu", &allowed_imus)),
        Some(v) => match v.get_ref() {
            toml::Value::Integer(i) if (0..imus.len() as i64).contains(i) => *i as usize,
            toml::Value::String(s) if names.contains(&s.as_str()) => names.iter().position(|n| n == s).unwrap_or(0),
            other => {
                return Err(src.field_error(
                    Some(v.span()),
                    "imu",
                    format!("{other} names no IMU; allowed: {allowed_imus}"),
                ));
            }
        },
    };
    let channel = match l.channel.as_ref() {
        None => return Err(missing("channel", "\"gyro\", \"accel\"")),
        Some(c) => ImuChannel::ALL.into_iter().find(|ch| ch.name() == c.get_ref()).ok_or_else(|| {
            src.field_error(
                Some(c.span()),
                "channel",
                format!("no channel `{}`; allowed: \"gyro\", \"accel\"", c.get_ref()),
            )
        })?,
    };
    let imu = &imus[n];
    let axis = match l.axis.as_ref() {
        None => return Err(missing("axis", "\"x\", \"y\", \"z\"")),
        Some(a) => {
            let k = axis_index(a.get_ref()).ok_or_else(|| {
                src.field_error(
                    Some(a.span()),
                    "axis",
                    format!("no axis `{}`; allowed: \"x\", \"y\", \"z\"", a.get_ref()),
                )
            })?;
            if !imu.axes[k] {
                return Err(src.field_error(
                    Some(a.span()),
                    "axis",
                    format!("IMU `{}` does not measure its {} axis (see its `axes`)", imu.name, a.get_ref()),
                ));
            }
            k
        }
    };
    let from_s = match &l.time_s {
        None => return Err(missing("time_s", &format!("0 ..= duration_s ({duration_s})"))),
        Some(t) if !(t.get_ref().is_finite() && (0.0..=duration_s).contains(t.get_ref())) => {
            return Err(src.field_error(
                Some(t.span()),
                "time_s",
                format!("{} is out of range; allowed: 0 ..= duration_s ({duration_s})", show(*t.get_ref())),
            ));
        }
        Some(t) => *t.get_ref(),
    };
    let kinds = FaultKind::NAMES.map(|k| format!("\"{k}\"")).join(", ");
    let kind_name = match &l.kind {
        None => return Err(missing("kind", &kinds)),
        Some(k) if !FaultKind::NAMES.contains(&k.get_ref().as_str()) => {
            return Err(src.field_error(
                Some(k.span()),
                "kind",
                format!("no fault kind `{}`; allowed: {kinds}", k.get_ref()),
            ));
        }
        Some(k) => k.get_ref().as_str(),
    };
    let own = sizes_of(kind_name);
    if let Some(key) = SIZE_KEYS.iter().find(|k| !own.contains(k) && l.span_of(k).is_some()) {
        return Err(src.field_error(
            l.span_of(key),
            key,
            format!("`{key}` does not belong to a `{kind_name}` fault; it takes {}", list(own)),
        ));
    }
    let number = |key: &str| -> Option<(f64, std::ops::Range<usize>)> {
        let f = match key {
            "bias_rad_per_s" => &l.bias_rad_per_s,
            "bias_m_per_s2" => &l.bias_m_per_s2,
            "bias_sigmas" => &l.bias_sigmas,
            "rate_rad_per_s2" => &l.rate_rad_per_s2,
            "rate_m_per_s3" => &l.rate_m_per_s3,
            "factor" => &l.factor,
            _ => &l.step,
        };
        f.as_ref().map(|v| (*v.get_ref(), v.span()))
    };
    // The size in the channel's unit: the key of the other channel's unit
    // is refused, so that a gyro bias is never read as m/s².
    let in_unit = |gyro_key: &str, accel_key: &str| -> Result<Option<f64>, ScenarioError> {
        let (own_key, other_key) = match channel {
            ImuChannel::Gyro => (gyro_key, accel_key),
            ImuChannel::Accel => (accel_key, gyro_key),
        };
        if let Some((_, at)) = number(other_key) {
            return Err(src.field_error(
                Some(at),
                other_key,
                format!(
                    "a {} fault's size is in {}: use `{own_key}`",
                    channel.name(),
                    channel.unit().replace('_', " ")
                ),
            ));
        }
        Ok(number(own_key).map(|(v, _)| v))
    };
    let kind = match kind_name {
        "bias_step" => {
            let si = in_unit("bias_rad_per_s", "bias_m_per_s2")?;
            let sigmas = number("bias_sigmas");
            let bias = match (si, sigmas) {
                (Some(_), Some((_, at))) => {
                    return Err(src.field_error(Some(at), "bias_sigmas", "give the bias once: in SI or in σ".into()));
                }
                (Some(b), None) => b,
                (None, Some((k, _))) => {
                    // σ of one sample of the axis' white noise, the unit the
                    // parity test's threshold is in (redundant-IMU paper §4.5).
                    let triad = match channel {
                        ImuChannel::Gyro => &imu.config.errors.gyro,
                        ImuChannel::Accel => &imu.config.errors.accel,
                    };
                    k * triad.axes[axis].white_noise_density / imu.config.sample_period_s.sqrt()
                }
                (None, None) => {
                    return Err(missing(
                        &format!("bias_{}", channel.unit()),
                        &format!("the bias in {} or `bias_sigmas`", channel.unit().replace('_', " ")),
                    ));
                }
            };
            FaultKind::BiasStep { bias }
        }
        "drift" => {
            let (g, a) = ("rate_rad_per_s2", "rate_m_per_s3");
            let rate = in_unit(g, a)?.ok_or_else(|| {
                missing(if channel == ImuChannel::Gyro { g } else { a }, "the ramp's slope, unit per second")
            })?;
            FaultKind::Drift { rate_per_s: rate }
        }
        "stuck" => FaultKind::Stuck,
        "noise" => FaultKind::Noise {
            factor: number("factor").map(|(v, _)| v).ok_or_else(|| missing("factor", "a number >= 1"))?,
        },
        "dead" => {
            let output = match &l.output {
                None => DeadOutput::Zero,
                Some(o) if o.get_ref() == "zero" => DeadOutput::Zero,
                Some(o) if o.get_ref() == "nan" => DeadOutput::NaN,
                Some(o) => {
                    return Err(src.field_error(
                        Some(o.span()),
                        "output",
                        format!("no output `{}`; allowed: \"zero\", \"nan\"", o.get_ref()),
                    ));
                }
            };
            FaultKind::Dead { output }
        }
        _ => FaultKind::ScaleFactorStep {
            step: number("step")
                .map(|(v, _)| v)
                .ok_or_else(|| missing("step", "the scale factor's change, 0.05 = 5 %"))?,
        },
    };
    let fault = ImuFault { channel, axis, from_s, kind };
    fault.validate().map_err(|e| {
        let key = match e.field {
            "bias" => SIZE_KEYS
                .iter()
                .copied()
                .find(|k| k.starts_with("bias") && l.span_of(k).is_some())
                .unwrap_or("bias_sigmas"),
            "rate" => {
                if channel == ImuChannel::Gyro {
                    "rate_rad_per_s2"
                } else {
                    "rate_m_per_s3"
                }
            }
            f => f,
        };
        src.field_error(
            l.span_of(key).or(span(&l.kind)),
            key,
            format!("{} is out of range; allowed: {}", show(e.value), e.allowed),
        )
    })?;
    Ok((n, fault))
}

fn list(keys: &[&str]) -> String {
    if keys.is_empty() {
        "no size".into()
    } else {
        keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ")
    }
}
