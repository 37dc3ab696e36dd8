//! Pendulum-rig scenarios: the test bed, its encoder, and a schedule of
//! holds, releases and pins.

use std::ops::Range;

use controllers::config::samples_per_control;
use cosim::experiments::rig::{RigAction, RigEvent, RigExperiment};
use models::rig::{Encoder, RigBody, RigParams, is_hole};
use models::table::{ENCODER, RIG};
use toml::Spanned;

use super::common::{check_steps, span};
use super::file::{ActionName, EventLayer, ParamTable, ScenarioFile};
use super::source::{ScenarioError, Source};
use super::table::{Section, keys};

/// An optional table as a section (`empty` when the scenario has none).
fn section<'a>(
    src: &'a Source,
    name: &'static str,
    table: Option<&'a Spanned<ParamTable>>,
    empty: &'a ParamTable,
) -> Section<'a> {
    Section { src, name, table: table.map_or(empty, |t| t.get_ref()), fallback: table.map(|t| t.span()) }
}

fn err_at(src: &Source, span: Option<Range<usize>>, field: &str, message: String) -> ScenarioError {
    src.field_error(span, field, message)
}

pub fn resolve(src: &Source, f: &ScenarioFile, duration_s: f64) -> Result<RigExperiment, ScenarioError> {
    let (imu, events, faults) = (f.imu.as_ref(), &f.events, &f.faults);
    let empty = ParamTable::default();
    let rig = section(src, "rig", f.rig.as_ref(), &empty);
    rig.check_keys(&keys(RIG).collect::<Vec<_>>())?;
    let mut params = RigParams::default();
    rig.apply(RIG, &mut params)?;
    params.validate().map_err(|e| rig.refused(e))?;
    check_steps(duration_s, params.dt_s, "dt_s").map_err(|m| rig.at("dt_s", m))?;

    let en = section(src, "encoder", f.encoder.as_ref(), &empty);
    en.check_keys(&keys(ENCODER).collect::<Vec<_>>())?;
    let mut encoder = Encoder::default();
    en.apply(ENCODER, &mut encoder)?;
    if samples_per_control(encoder.sample_period_s, params.dt_s).is_none() {
        return Err(en.at(
            "sample_period_s",
            format!(
                "{} is out of range; allowed: a whole multiple (>= 1) of rig.dt_s ({})",
                encoder.sample_period_s, params.dt_s
            ),
        ));
    }

    let mut imu = match imu {
        Some(layer) => Some(super::imu::resolve::<RigBody>(
            src,
            layer,
            super::imu::ImuSlot::Lone,
            params.dt_s,
            params.shelf_imu_center_m(),
        )?),
        None => None,
    };
    super::fault::resolve(src, faults, imu.as_mut().map(std::slice::from_mut).unwrap_or_default(), duration_s)?;
    let events = schedule(src, events, &params, duration_s)?;
    Ok(RigExperiment { duration_s, params, encoder, imu, events })
}

fn need(src: &Source, e: &EventLayer, f: &Option<Spanned<f64>>, field: &str) -> Result<f64, ScenarioError> {
    let v = f.as_ref().ok_or_else(|| {
        err_at(src, Some(e.action.span()), "action", format!("`{}` needs `{field}`", e.action.get_ref().name()))
    })?;
    if !v.get_ref().is_finite() {
        return Err(err_at(
            src,
            Some(v.span()),
            field,
            format!("{} is out of range; allowed: a finite number", v.get_ref()),
        ));
    }
    Ok(*v.get_ref())
}

fn hole(src: &Source, e: &EventLayer) -> Result<f64, ScenarioError> {
    let h = need(src, e, &e.hole_deg, "hole_deg")?;
    if !is_hole(h) {
        return Err(err_at(
            src,
            span(&e.hole_deg),
            "hole_deg",
            format!("{h}° is not a hole; allowed: multiples of 10° from -90° to 90°"),
        ));
    }
    Ok(h)
}

/// The holds one sweep may expand into.
const MAX_SWEEP_HOLDS: f64 = 10_000.0;

/// A key of an event that its action does not take, if any.
fn foreign_key(e: &EventLayer) -> Option<(&'static str, &Spanned<f64>)> {
    let keys = [
        ("angle_deg", &e.angle_deg),
        ("hole_deg", &e.hole_deg),
        ("from_deg", &e.from_deg),
        ("to_deg", &e.to_deg),
        ("step_deg", &e.step_deg),
        ("dwell_s", &e.dwell_s),
    ];
    let takes = e.action.get_ref().keys();
    keys.into_iter().find_map(|(k, v)| v.as_ref().filter(|_| !takes.contains(&k)).map(|v| (k, v)))
}

/// Expands sweeps, checks order, that every event falls within the run and
/// says only what its action takes, and that no release leaves the link
/// inside a pin.
fn schedule(
    src: &Source,
    layers: &[EventLayer],
    p: &RigParams,
    duration_s: f64,
) -> Result<Vec<RigEvent>, ScenarioError> {
    let mut out: Vec<RigEvent> = Vec::new();
    let mut last_t = f64::NEG_INFINITY;
    for e in layers {
        let t = *e.t_s.get_ref();
        if !(t.is_finite() && t >= 0.0) {
            return Err(err_at(
                src,
                Some(e.t_s.span()),
                "t_s",
                format!("{t} is out of range; allowed: a finite time >= 0"),
            ));
        }
        if t > duration_s {
            return Err(err_at(
                src,
                Some(e.t_s.span()),
                "t_s",
                format!("{t} s is after the run ends; allowed: 0 ..= duration_s ({duration_s})"),
            ));
        }
        if let Some((key, v)) = foreign_key(e) {
            let action = e.action.get_ref();
            let takes = match action.keys() {
                [] => "no other key".to_string(),
                keys => keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", "),
            };
            return Err(err_at(
                src,
                Some(v.span()),
                key,
                format!("`{key}` does not belong to a `{}` event; it takes {takes}", action.name()),
            ));
        }
        if t < last_t {
            return Err(err_at(
                src,
                Some(e.t_s.span()),
                "t_s",
                format!("{t} s comes before the previous event ({last_t} s); allowed: events in time order"),
            ));
        }
        match e.action.get_ref() {
            ActionName::Hold => {
                let a = need(src, e, &e.angle_deg, "angle_deg")?;
                if !(-180.0..=180.0).contains(&a) {
                    return Err(err_at(
                        src,
                        span(&e.angle_deg),
                        "angle_deg",
                        format!("{a} is out of range; allowed: -180 ..= 180"),
                    ));
                }
                out.push(RigEvent { t_s: t, action: RigAction::Hold { angle_deg: a } });
                last_t = t;
            }
            ActionName::Release => {
                out.push(RigEvent { t_s: t, action: RigAction::Release });
                last_t = t;
            }
            ActionName::InsertPin => {
                out.push(RigEvent { t_s: t, action: RigAction::InsertPin { hole_deg: hole(src, e)? } });
                last_t = t;
            }
            ActionName::RemovePin => {
                out.push(RigEvent { t_s: t, action: RigAction::RemovePin { hole_deg: hole(src, e)? } });
                last_t = t;
            }
            ActionName::Sweep => {
                let from = need(src, e, &e.from_deg, "from_deg")?;
                let to = need(src, e, &e.to_deg, "to_deg")?;
                let step = need(src, e, &e.step_deg, "step_deg")?;
                let dwell = need(src, e, &e.dwell_s, "dwell_s")?;
                if step <= 0.0 {
                    return Err(err_at(
                        src,
                        span(&e.step_deg),
                        "step_deg",
                        format!("{step} is out of range; allowed: > 0"),
                    ));
                }
                if dwell <= 0.0 {
                    return Err(err_at(
                        src,
                        span(&e.dwell_s),
                        "dwell_s",
                        format!("{dwell} is out of range; allowed: > 0"),
                    ));
                }
                for (a, bound, key) in [(from, &e.from_deg, "from_deg"), (to, &e.to_deg, "to_deg")] {
                    if !(-180.0..=180.0).contains(&a) {
                        return Err(err_at(
                            src,
                            span(bound),
                            key,
                            format!("{a} is out of range; allowed: -180 ..= 180"),
                        ));
                    }
                }
                if to == from {
                    return Err(err_at(
                        src,
                        span(&e.to_deg),
                        "to_deg",
                        format!(
                            "a sweep from {from}° to {to}° is one hold; allowed: to_deg != from_deg (or action = \"hold\")"
                        ),
                    ));
                }
                let holds = ((to - from).abs() / step).round() + 1.0;
                if holds > MAX_SWEEP_HOLDS {
                    return Err(err_at(
                        src,
                        span(&e.step_deg),
                        "step_deg",
                        format!(
                            "{step}° from {from}° to {to}° is {holds:.3e} holds; allowed: at most {MAX_SWEEP_HOLDS} holds (a larger step_deg)"
                        ),
                    ));
                }
                let n = holds as usize - 1;
                let last = t + dwell * n as f64;
                if last > duration_s {
                    return Err(err_at(
                        src,
                        span(&e.dwell_s),
                        "dwell_s",
                        format!(
                            "the sweep's last hold starts at {last} s, after the run ends; allowed: {} holds of dwell_s within duration_s ({duration_s})",
                            n + 1
                        ),
                    ));
                }
                let dir = if to >= from { 1.0 } else { -1.0 };
                for i in 0..=n {
                    let angle_deg = from + dir * step * i as f64;
                    out.push(RigEvent { t_s: t + dwell * i as f64, action: RigAction::Hold { angle_deg } });
                }
                last_t = last;
            }
        }
    }
    // Walk the schedule: pins in and out, and what each release lets go of.
    let delta = p.pin_contact_offset_rad().to_degrees();
    let mut pins: Vec<f64> = Vec::new();
    let mut held: Option<f64> = None;
    for (e, layer) in out.iter().zip(event_layers(layers)) {
        match e.action {
            RigAction::Hold { angle_deg } => held = Some(angle_deg),
            RigAction::InsertPin { hole_deg } => {
                if pins.contains(&hole_deg) {
                    return Err(err_at(
                        src,
                        span(&layer.hole_deg),
                        "hole_deg",
                        format!("a pin already stands at {hole_deg}°"),
                    ));
                }
                pins.push(hole_deg);
            }
            RigAction::RemovePin { hole_deg } => {
                let Some(i) = pins.iter().position(|h| *h == hole_deg) else {
                    return Err(err_at(
                        src,
                        span(&layer.hole_deg),
                        "hole_deg",
                        format!("no pin stands at {hole_deg}° to remove"),
                    ));
                };
                pins.remove(i);
            }
            RigAction::Release => {
                let Some(a) = held.take() else {
                    return Err(err_at(
                        src,
                        Some(layer.action.span()),
                        "action",
                        "release: the link is not held; hold it first".into(),
                    ));
                };
                if let Some(h) = pins.iter().find(|h| (a - **h).abs() < delta) {
                    return Err(err_at(
                        src,
                        Some(layer.action.span()),
                        "action",
                        format!(
                            "releasing at {a}° puts the link inside the pin at {h}° (the link's side touches a pin {delta:.2}° from its hole); hold the link at least that far from every pin"
                        ),
                    ));
                }
            }
        }
    }
    Ok(out)
}

/// The layer each expanded event came from (a sweep's holds share one).
fn event_layers(layers: &[EventLayer]) -> impl Iterator<Item = &EventLayer> {
    layers.iter().flat_map(|l| {
        let n = match l.action.get_ref() {
            ActionName::Sweep => {
                let get = |f: &Option<Spanned<f64>>| f.as_ref().map_or(0.0, |s| *s.get_ref());
                ((get(&l.to_deg) - get(&l.from_deg)).abs() / get(&l.step_deg)).round() as usize + 1
            }
            _ => 1,
        };
        std::iter::repeat_n(l, n)
    })
}
