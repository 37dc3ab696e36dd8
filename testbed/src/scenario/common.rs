//! Small helpers every section's resolver shares.

use std::ops::Range;

use toml::Spanned;

use super::file::value;
use super::source::{ScenarioError, Source, show};

pub fn span<T>(f: &Option<Spanned<T>>) -> Option<Range<usize>> {
    f.as_ref().map(|s| s.span())
}

/// A run records every step; keep it to a size a machine can hold.
pub const MAX_STEPS: f64 = 1e8;

/// Refuses a run of more than [`MAX_STEPS`] steps of `step_s` (named
/// `step` in the message: `dt_s`, `sample_period_s`).
pub fn check_steps(duration_s: f64, step_s: f64, step: &str) -> Result<(), String> {
    let steps = duration_s / step_s;
    if !(0.0..=MAX_STEPS).contains(&steps) {
        return Err(format!(
            "{duration_s:e} s at {step} = {step_s:e} s is {steps:.3e} steps; allowed: at most {MAX_STEPS:e} steps (raise {step} or shorten duration_s)"
        ));
    }
    Ok(())
}

/// Names become folder names: keep them to letters, digits, `_` and `-`.
pub fn check_name(src: &Source, name: &Spanned<String>, field: &str) -> Result<(), ScenarioError> {
    let n = name.get_ref();
    if n.is_empty() || !n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
        return Err(src.field_error(
            Some(name.span()),
            field,
            format!("`{n}` is not allowed; allowed: letters, digits, `_` and `-`"),
        ));
    }
    Ok(())
}

/// The random seed: an integer ≥ 0, 0 unless given.
pub fn seed(src: &Source, f: &Option<Spanned<i64>>) -> Result<u64, ScenarioError> {
    let seed = value(f, 0);
    if seed < 0 {
        return Err(src.field_error(span(f), "seed", format!("{seed} is out of range; allowed: an integer >= 0")));
    }
    Ok(seed as u64)
}

/// Monte Carlo trials a scenario may ask for.
pub const MAX_TRIALS: i64 = 100_000;

/// The number of Monte Carlo trials: 1 ..= [`MAX_TRIALS`], `default`
/// unless given.
pub fn trials(src: &Source, f: &Option<Spanned<i64>>, default: i64) -> Result<u32, ScenarioError> {
    let trials = value(f, default);
    if !(1..=MAX_TRIALS).contains(&trials) {
        return Err(src.field_error(
            span(f),
            "trials",
            format!("{trials} is out of range; allowed: 1 ..= {MAX_TRIALS}"),
        ));
    }
    Ok(trials as u32)
}

/// The most `[output] record_every` (or `--record-every`) may skip: a
/// million samples, 1000 s of a 1-kHz plant in one row.
pub const MAX_RECORD_EVERY: i64 = 1_000_000;

/// `[output] record_every`: every Nth sample to the recording, 1 unless
/// given.
pub fn record_every(src: &Source, output: &Option<super::file::OutputLayer>) -> Result<u32, ScenarioError> {
    let f = output.as_ref().and_then(|o| o.record_every.as_ref());
    let every = f.map_or(1, |v| *v.get_ref());
    if !(1..=MAX_RECORD_EVERY).contains(&every) {
        return Err(src.field_error(
            f.map(|v| v.span()),
            "output.record_every",
            format!("{every} is out of range; allowed: 1 ..= {MAX_RECORD_EVERY} (every Nth sample recorded)"),
        ));
    }
    Ok(every as u32)
}

/// `[output] record`: the files a run writes, CSV only unless given.
pub fn record_formats(
    src: &Source,
    output: &Option<super::file::OutputLayer>,
) -> Result<super::RecordFormats, ScenarioError> {
    let Some(list) = output.as_ref().and_then(|o| o.record.as_ref()) else {
        return Ok(super::RecordFormats::default());
    };
    let mut formats = super::RecordFormats { csv: false, mcap: false };
    for kind in list.get_ref() {
        let slot = match kind.get_ref().as_str() {
            "csv" => &mut formats.csv,
            "mcap" => &mut formats.mcap,
            other => {
                return Err(src.field_error(
                    Some(kind.span()),
                    "output.record",
                    format!("`{other}` is not a recording; allowed: \"csv\", \"mcap\""),
                ));
            }
        };
        if std::mem::replace(slot, true) {
            return Err(src.field_error(
                Some(kind.span()),
                "output.record",
                format!("`{}` is listed twice; allowed: each of \"csv\", \"mcap\" once", kind.get_ref()),
            ));
        }
    }
    if !(formats.csv || formats.mcap) {
        return Err(src.field_error(
            Some(list.span()),
            "output.record",
            "records nothing; allowed: one or both of \"csv\", \"mcap\"".into(),
        ));
    }
    Ok(formats)
}

/// How much of a run its plot shows, s: finite and > 0, `default` unless
/// given.
pub fn plot_window_s(src: &Source, f: &Option<Spanned<f64>>, default: f64) -> Result<f64, ScenarioError> {
    let plot_window_s = value(f, default);
    if !(plot_window_s.is_finite() && plot_window_s > 0.0) {
        return Err(src.field_error(
            span(f),
            "plot_window_s",
            format!("{} is out of range; allowed: a finite number > 0", show(plot_window_s)),
        ));
    }
    Ok(plot_window_s)
}

/// An optional angle in degrees, as radians (0 when absent): at most a
/// turn either way (more is a slip, and 1e16° has lost the precision of a
/// degree).
pub fn degrees(src: &Source, f: &Option<Spanned<f64>>, field: &str) -> Result<f64, ScenarioError> {
    let v = value(f, 0.0);
    if v.is_finite() && v.abs() <= 360.0 {
        Ok(v.to_radians())
    } else {
        Err(src.field_error(span(f), field, format!("{} is out of range; allowed: -360 ..= 360 degrees", show(v))))
    }
}

/// A key that was renamed: refused, saying what it is called now.
pub fn renamed<T>(
    src: &Source,
    old: &Option<Spanned<T>>,
    old_name: &str,
    new_name: &str,
    why: &str,
) -> Result<(), ScenarioError> {
    match old {
        Some(s) => Err(src.field_error(
            Some(s.span()),
            old_name,
            format!("`{old_name}` is now `{new_name}` ({why}); rename the key"),
        )),
        None => Ok(()),
    }
}
