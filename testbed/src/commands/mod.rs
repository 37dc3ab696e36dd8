//! The subcommands, as library functions the CLI and the tests share. Each
//! matches the scenario's experiment once, and runs it or refuses it.

pub mod allan;
pub mod characterize;
pub mod check;
pub mod compare;
pub mod fdi;
pub mod fmu;
pub mod geometry;
pub mod navigation;
pub mod params;
pub mod push_limit;
pub mod run;
pub mod view;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use controllers::BalanceController;
use cosim::experiments::balance::{BalanceExperiment, Variant};
use cosim::unit::fmu::ControllerFmu;
use cosim::unit::hosting::{FmuHost, Hosting};
use cosim::{ControllerUnit, InProcessUnit};

pub use crate::error::CommandError;

/// How `testbed run` runs a scenario, whatever its kind.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Parent of the run folder: the run lands in `<out>/<scenario name>/`.
    pub out: PathBuf,
    /// Replaces the scenario's seed.
    pub seed: Option<u64>,
    /// The trial whose random streams the run draws (`compare`'s trial
    /// of that index); 0 by default.
    pub trial: u64,
    /// Runs only these variants (all when empty).
    pub variants: Vec<String>,
    /// Replace an existing run folder instead of refusing.
    pub overwrite: bool,
    pub json: bool,
    /// Run every variant's controller from this FMU.
    pub controller_fmu: Option<PathBuf>,
    /// Where every variant's controller FMU runs, over the scenario's.
    pub fmu_host: Option<FmuHost>,
    /// Variants run at once; every core when `None`. The files are the same
    /// whatever the number.
    pub jobs: Option<usize>,
    /// Counts the physics steps done.
    pub ticks: crate::progress::Ticks,
    /// Every Nth sample to the recording, over the scenario's `[output]
    /// record_every`; the metrics read every sample whatever it is.
    pub record_every: Option<u32>,
    /// Also record these (`--record mcap`), beside what the scenario's
    /// `[output] record` lists.
    pub record: Vec<RecordFormat>,
    /// Leave out the CSV (`--no-csv`): the samples go to the MCAP only.
    pub no_csv: bool,
}

/// One file a run can record its samples to (`--record`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecordFormat {
    Csv,
    Mcap,
}

impl RunOptions {
    /// The files of `s`'s runs: the scenario's `[output] record`, with
    /// what `--record` adds and `--no-csv` takes away.
    pub fn formats(&self, s: &crate::scenario::Scenario) -> crate::scenario::RecordFormats {
        let asked = |f| self.record.contains(&f);
        crate::scenario::RecordFormats {
            csv: (s.record.csv || asked(RecordFormat::Csv)) && !self.no_csv,
            mcap: s.record.mcap || asked(RecordFormat::Mcap),
        }
    }

    /// Where a run's rows go: `csv` and `run.mcap` beside it, as
    /// [`RunOptions::formats`] says, decimated as asked.
    pub fn recording<'a>(
        &self,
        s: &crate::scenario::Scenario,
        csv: &'a std::path::Path,
    ) -> cosim::record::Recording<'a> {
        let formats = self.formats(s);
        cosim::record::Recording {
            csv: formats.csv.then_some(csv),
            csv_every: self.record_every.unwrap_or(s.record_every),
            mcap: formats.mcap.then(|| csv.with_file_name("run.mcap")),
            ..Default::default()
        }
    }
}

/// The files `recording` wrote, as the summary names them.
pub fn recorded(recording: &cosim::record::Recording) -> crate::report::Recorded {
    crate::report::Recorded {
        timeseries: recording.csv.map(|p| p.display().to_string()),
        mcap: recording.mcap.as_ref().map(|p| p.display().to_string()),
        record_every: recording.csv_every.max(1),
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            out: PathBuf::from("runs"),
            seed: None,
            trial: 0,
            variants: Vec::new(),
            overwrite: false,
            json: false,
            controller_fmu: None,
            fmu_host: None,
            jobs: None,
            ticks: Default::default(),
            record_every: None,
            record: Vec::new(),
            no_csv: false,
        }
    }
}

/// The variants `--variant` names, in the order given, or every variant
/// when it names none. An unknown name is refused with the allowed ones.
pub fn select_variants<'a>(
    scenario: &std::path::Path,
    b: &'a BalanceExperiment,
    names: &[String],
) -> Result<Vec<&'a Variant>, CommandError> {
    select_named(scenario, b.variants.as_slice(), names, |v| &v.name)
}

/// The variant `name` names, or the one variant when it names none (a
/// scenario of several must be told which).
pub fn one_variant<'a>(
    scenario: &std::path::Path,
    b: &'a BalanceExperiment,
    name: Option<&str>,
) -> Result<&'a Variant, CommandError> {
    let names: Vec<String> = name.map(|v| vec![v.to_string()]).unwrap_or_default();
    the_one(scenario, select_variants(scenario, b, &names)?, |v| &v.name)
}

/// The one item of `chosen`, or an error naming them all.
pub(crate) fn the_one<'a, T>(
    scenario: &std::path::Path,
    chosen: Vec<&'a T>,
    name_of: impl Fn(&T) -> &str,
) -> Result<&'a T, CommandError> {
    match chosen.as_slice() {
        [one] => Ok(one),
        all => {
            let all: Vec<&str> = all.iter().map(|v| name_of(v)).collect();
            Err(CommandError::Usage(format!(
                "{}: {} variants ({}); name the one to run",
                scenario.display(),
                all.len(),
                all.join(", ")
            )))
        }
    }
}

/// The items of `all` that `names` names (by `name_of`), in that order, or
/// all of them when it names none; an unknown or repeated name is refused,
/// the unknown with the names `scenario` allows.
pub(crate) fn select_named<'a, T>(
    scenario: &std::path::Path,
    all: &'a [T],
    names: &[String],
    name_of: impl Fn(&T) -> &str,
) -> Result<Vec<&'a T>, CommandError> {
    if names.is_empty() {
        return Ok(all.iter().collect());
    }
    let mut chosen: Vec<&T> = Vec::with_capacity(names.len());
    for name in names {
        let v = all.iter().find(|v| name_of(v) == name).ok_or_else(|| {
            let allowed: Vec<&str> = all.iter().map(&name_of).collect();
            CommandError::Usage(format!(
                "{}: no variant named `{name}`; allowed: {}",
                scenario.display(),
                allowed.join(", ")
            ))
        })?;
        if chosen.iter().any(|c| name_of(c) == name) {
            return Err(CommandError::Usage(format!("--variant {name} is given twice")));
        }
        chosen.push(v);
    }
    Ok(chosen)
}

/// Writes `value` as pretty JSON with a final newline.
pub(crate) fn write_json(path: &std::path::Path, value: &impl serde::Serialize) -> Result<(), CommandError> {
    std::fs::write(path, serde_json::to_string_pretty(value).expect("reports serialise") + "\n")
        .map_err(|e| CommandError::because(format!("cannot write {}", path.display()), e))
}

/// How an analysis (`allan`, `characterize`) reads time and writes its
/// report.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct ReportArgs {
    /// Time column, seconds (default: the first of t_s, time_s, time, t).
    #[arg(long)]
    pub time_column: Option<String>,
    /// Folder for the report (JSON) and the plots (default: a folder beside
    /// the CSV, named after the tool).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an earlier report there instead of refusing.
    #[arg(long)]
    pub overwrite: bool,
    /// Print the report as JSON on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Makes `dir` an empty output folder. An existing non-empty folder is never
/// mixed with new output: it is refused, or, when `ours` says this tool
/// wrote it (`what` names that output) and `overwrite` is given, removed
/// first. A folder that is not ours is never removed.
pub(crate) fn fresh_dir(
    dir: &Path,
    overwrite: bool,
    ours: impl Fn(&Path) -> bool,
    what: &str,
) -> Result<(), CommandError> {
    let occupied = dir.exists() && (!dir.is_dir() || std::fs::read_dir(dir).map_or(true, |mut d| d.next().is_some()));
    if occupied {
        if !dir.is_dir() || !ours(dir) {
            return Err(CommandError::Usage(format!(
                "{} exists and holds no {what} of this tool; choose another --out DIR (nothing was removed)",
                dir.display()
            )));
        }
        if !overwrite {
            return Err(CommandError::Usage(format!(
                "{} already holds a {what}; pass --overwrite to replace it, or --out DIR to write elsewhere",
                dir.display()
            )));
        }
        std::fs::remove_dir_all(dir)
            .map_err(|e| CommandError::because(format!("cannot clear {}", dir.display()), e))?;
    }
    std::fs::create_dir_all(dir).map_err(|e| CommandError::because(format!("cannot create {}", dir.display()), e))
}

/// Makes the controller each variant runs with: in process, or from an FMU
/// (the variant's `[controller] fmu`, or `--controller-fmu` for all).
/// Each FMU file is unpacked once and instantiated per trial.
pub struct Controllers {
    override_fmu: Option<PathBuf>,
    /// `--fmu-host`, over every variant's `fmu_host`.
    override_host: Option<FmuHost>,
    loaded: HashMap<PathBuf, ControllerFmu>,
}

impl Controllers {
    pub fn new(override_fmu: Option<PathBuf>, override_host: Option<FmuHost>) -> Self {
        Self { override_fmu, override_host, loaded: HashMap::new() }
    }

    /// How the FMU of `v` is hosted.
    pub fn hosting_of(&self, v: &Variant) -> Hosting {
        Hosting { host: self.override_host.unwrap_or(v.fmu_hosting.host), ..v.fmu_hosting }
    }

    /// The FMU a variant runs with, if any.
    pub fn fmu_of<'a>(&'a self, v: &'a Variant) -> Option<&'a Path> {
        self.override_fmu.as_deref().or(v.controller_fmu.as_deref())
    }

    /// The estimator's and the law's names for a report: the scenario's,
    /// unless the variant runs an FMU that does not take them as parameters
    /// (a controller of its own, whose insides the testbed cannot name).
    pub fn labels(&self, v: &Variant) -> (&'static str, &'static str) {
        let fmu = self.fmu_of(v).and_then(|p| self.loaded.get(p));
        let named = |param: &str| fmu.is_none_or(|f| f.declares_parameter(param));
        (
            if named("estimator") { controllers::ParamEnum::name(v.controller.estimator) } else { "fmu" },
            if named("law") { controllers::ParamEnum::name(v.controller.law) } else { "fmu" },
        )
    }

    /// Unpacks the FMU `v` runs with, once, so that [`Controllers::make_loaded`]
    /// can instantiate it from any thread.
    pub fn load(&mut self, v: &Variant) -> Result<(), CommandError> {
        if let Some(path) = self.override_fmu.clone().or_else(|| v.controller_fmu.clone())
            && !self.loaded.contains_key(&path)
        {
            let fmu = ControllerFmu::load(&path).map_err(|e| CommandError::Usage(e.to_string()))?;
            self.loaded.insert(path, fmu);
        }
        match self.fmu_of(v) {
            // Every error an FMU can be found to have before it steps is
            // found here, before any trial runs.
            Some(path) => {
                let fmu = &self.loaded[path];
                fmu.check(&v.controller_params(), &v.fmu_parameters)
                    .map_err(|e| CommandError::Usage(format!("variant `{}`: {e}", v.name)))?;
            }
            None => {
                if let Some(p) = v.fmu_parameters.first() {
                    return Err(CommandError::Usage(format!(
                        "{}: variant `{}` sets fmu_parameters but runs the controller in process; give it `[controller] fmu = \"FILE\"` or run with --controller-fmu FILE",
                        p.origin, v.name
                    )));
                }
            }
        }
        Ok(())
    }

    pub fn make(&mut self, v: &Variant, trial: u64) -> Result<Box<dyn ControllerUnit>, CommandError> {
        self.load(v)?;
        self.make_loaded(v, trial)
    }

    /// The controller of one trial of `v`, whose FMU (if any) was loaded.
    pub fn make_loaded(&self, v: &Variant, trial: u64) -> Result<Box<dyn ControllerUnit>, CommandError> {
        let params = v.controller_params();
        let Some(path) = self.fmu_of(v) else {
            let unit = BalanceController::new(&params)
                .map_err(|e| CommandError::because(format!("variant `{}`", v.name), e))?;
            return Ok(Box::new(InProcessUnit(unit)));
        };
        let fmu = self.loaded.get(path).ok_or_else(|| {
            CommandError::Usage(format!("{}: the FMU was not loaded before its trials", path.display()))
        })?;
        let name = format!("{}_{trial}", v.name);
        let unit = fmu
            .instantiate(&name, &params, &v.fmu_parameters, &self.hosting_of(v))
            .map_err(|e| CommandError::because(format!("variant `{}`", v.name), e))?;
        Ok(Box::new(unit))
    }
}

/// `f` on every item, on `jobs` threads, the results in the items' order.
/// Each trial draws from its own random streams (`cosim::Trial`), so the
/// results do not depend on `jobs` nor on which thread ran what.
pub fn parallel_map<I: Sync, T: Send>(jobs: usize, items: &[I], f: impl Fn(&I) -> T + Sync + Send) -> Vec<T> {
    use rayon::prelude::*;
    if jobs <= 1 {
        return items.iter().map(f).collect();
    }
    match rayon::ThreadPoolBuilder::new().num_threads(jobs).build() {
        Ok(pool) => pool.install(|| items.par_iter().map(&f).collect()),
        // No threads to be had: the same results, one at a time.
        Err(_) => items.iter().map(f).collect(),
    }
}

/// `--jobs`, or every core.
pub fn jobs_or_all(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1)
}
