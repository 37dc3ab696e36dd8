//! Scenarios: the TOML a user writes, resolved once into the
//! [`cosim::Experiment`] it describes.
//!
//! A scenario's `experiment` key picks the kind; each kind's resolver takes
//! its own sections and refuses the others'. Errors point at file, line,
//! column and field, and say what is allowed. See docs/src/scenarios.md.

mod balance;
mod common;
mod controller;
mod disturbance;
mod emulation;
mod fault;
mod file;
mod imu;
mod keys;
mod motion;
mod navigation;
mod navigation_file;
mod odometry;
mod overrides;
mod plant;
mod rig;
mod sensor;
mod source;
mod table;

pub use overrides::{Override, with_overrides};
pub use source::{ScenarioError, Source, show};

use std::path::{Path, PathBuf};

use cosim::Experiment;
use serde::Deserialize;
use toml::Spanned;

use common::check_name;
use file::{ExperimentName, ScenarioFile, value};

/// A validated scenario: what it is called, how it is seeded, and the
/// experiment it runs.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub path: PathBuf,
    /// Folder name under the output directory.
    pub name: String,
    pub description: Option<String>,
    /// Base seed of every random stream.
    pub seed: u64,
    /// Length of the plotted stretch from t = 0, s.
    pub plot_window_s: f64,
    /// `[output] record_every`: every Nth sample goes to the recording (the
    /// metrics read every sample).
    pub record_every: u32,
    /// `[output] record`: the files the samples go to.
    pub record: RecordFormats,
    pub experiment: Experiment,
}

/// The files a run writes its samples to (`[output] record`, `--record`):
/// `timeseries.csv`, `run.mcap`, or both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordFormats {
    pub csv: bool,
    pub mcap: bool,
}

impl Default for RecordFormats {
    /// The CSV only.
    fn default() -> Self {
        Self { csv: true, mcap: false }
    }
}

impl Scenario {
    pub fn duration_s(&self) -> f64 {
        match &self.experiment {
            Experiment::Balance(b) => b.duration_s,
            Experiment::PendulumRig(r) => r.duration_s,
            Experiment::ImuEmulation(e) => e.duration_s,
            Experiment::Navigation(n) => n.duration_s(),
        }
    }
}

/// Reads and validates the scenario at `path`.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let bytes = std::fs::read(path).map_err(|e| ScenarioError {
        file: path.to_path_buf(),
        line: 0,
        column: 0,
        field: String::new(),
        message: format!("cannot read the scenario: {e}"),
    })?;
    let text = String::from_utf8(bytes).map_err(|e| Source::not_utf8(path, e))?;
    parse(path, &text)
}

/// Validates scenario text; `path` is only used in messages and results.
pub fn parse(path: &Path, text: &str) -> Result<Scenario, ScenarioError> {
    let src = Source::new(path, text.to_string());
    // Parsed once (a huge document costs one pass), then read into the
    // shape its kind has: a navigation scenario's is its own.
    let doc = toml::de::DeTable::parse(text).map_err(|e| src.toml_error(&e))?;
    let kind = doc.get_ref().get("experiment").map(|v| v.get_ref());
    if matches!(kind, Some(toml::de::DeValue::String(k)) if k == ExperimentName::Navigation.name()) {
        return navigation::parse(&src, doc);
    }
    let file = ScenarioFile::deserialize(toml::de::Deserializer::from(doc)).map_err(|e| src.toml_error(&e))?;
    resolve(&src, &file)
}

/// Which experiment kinds each top-level key or table belongs to.
fn owners(f: &ScenarioFile) -> [(&'static str, bool, &'static [ExperimentName]); 16] {
    use ExperimentName::{Balance, ImuEmulation, PendulumRig};
    [
        ("plant", f.plant.is_set(), &[Balance]),
        ("sensor", f.sensor.is_set(), &[Balance]),
        ("estimator", f.estimator.is_set(), &[Balance]),
        ("controller", f.controller.is_set(), &[Balance]),
        ("variants", !f.variants.is_empty(), &[Balance]),
        ("odometry", f.odometry.is_some(), &[Balance]),
        ("disturbances", !f.disturbances.is_empty(), &[Balance]),
        ("imus", !f.imus.is_empty(), &[Balance]),
        ("trials", f.trials.is_some(), &[Balance]),
        ("rms_start_s", f.rms_start_s.is_some(), &[Balance]),
        ("rms_end_s", f.rms_end_s.is_some(), &[Balance]),
        ("paper_rms_m", f.paper_rms_m.is_some(), &[Balance]),
        ("rig", f.rig.is_some(), &[PendulumRig]),
        ("encoder", f.encoder.is_some(), &[PendulumRig]),
        ("events", !f.events.is_empty(), &[PendulumRig]),
        ("trajectory", f.trajectory.is_some(), &[ImuEmulation]),
    ]
}

/// Refuses a key or table that belongs to another kind of experiment,
/// saying which kind it belongs to and what this kind takes.
fn refuse_foreign(src: &Source, f: &ScenarioFile, kind: ExperimentName) -> Result<(), ScenarioError> {
    let foreign = owners(f).into_iter().find(|(_, set, kinds)| *set && !kinds.contains(&kind));
    let Some((table, _, kinds)) = foreign else { return Ok(()) };
    let own: Vec<String> =
        owners(f).iter().filter(|(_, _, k)| k.contains(&kind)).map(|(t, _, _)| format!("`{t}`")).collect();
    let hint = if kind == ExperimentName::Balance {
        format!("add `experiment = \"{}\"`", kinds[0].name())
    } else {
        format!("a {} scenario takes {} and [imu]", kind.name(), own.join(", "))
    };
    let at = f.experiment.as_ref().map(|e| e.span()).unwrap_or_else(|| f.name.span());
    Err(src.field_error(Some(at), table, format!("`{table}` belongs to {} experiments; {hint}", kinds[0].name())))
}

fn resolve(src: &Source, f: &ScenarioFile) -> Result<Scenario, ScenarioError> {
    check_name(src, &f.name, "name")?;
    common::renamed(src, &f.seed_rms_m, "seed_rms_m", "paper_rms_m", "`seed` names the random seed only")?;
    let seed = common::seed(src, &f.seed)?;
    let duration_s = value(&f.duration_s, DEFAULT_DURATION_S);
    if !(duration_s.is_finite() && duration_s > 0.0) {
        return Err(src.field_error(
            span(&f.duration_s),
            "duration_s",
            format!("{} is out of range; allowed: a finite number > 0", show(duration_s)),
        ));
    }
    let kind = value(&f.experiment, ExperimentName::Balance);
    refuse_foreign(src, f, kind)?;
    let experiment = match kind {
        ExperimentName::Balance => Experiment::Balance(balance::resolve(src, f, duration_s)?),
        ExperimentName::PendulumRig => Experiment::PendulumRig(rig::resolve(src, f, duration_s)?),
        ExperimentName::ImuEmulation => Experiment::ImuEmulation(emulation::resolve(src, f, duration_s)?),
        ExperimentName::Navigation => {
            return Err(src.field_error(
                f.experiment.as_ref().map(|e| e.span()),
                "experiment",
                "a navigation scenario is read by its own reader".into(),
            ));
        }
    };
    // A rig run is plotted whole unless told otherwise; a balance run's
    // first 10 s (the paper's Figs. 4.10–4.15).
    let default_plot = match kind {
        ExperimentName::Balance => DEFAULT_PLOT_WINDOW_S.min(duration_s),
        _ => duration_s,
    };
    let plot_window_s = common::plot_window_s(src, &f.plot_window_s, default_plot)?;
    Ok(Scenario {
        path: src.path.clone(),
        name: f.name.get_ref().clone(),
        description: f.description.clone(),
        seed,
        plot_window_s,
        record_every: common::record_every(src, &f.output)?,
        record: common::record_formats(src, &f.output)?,
        experiment,
    })
}

/// The paper's 100 s.
const DEFAULT_DURATION_S: f64 = 100.0;
const DEFAULT_PLOT_WINDOW_S: f64 = 10.0;

fn span<T>(f: &Option<Spanned<T>>) -> Option<std::ops::Range<usize>> {
    common::span(f)
}
