//! `Scenario`: a validated scenario and the text it was read from, and the
//! calls that run it.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use cosim::Experiment;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use testbed::commands::{self, compare, push_limit, run};
use testbed::scenario::{self, Override};

use crate::errors::{command_error, scenario_error};
use crate::{Ticks, detached};

/// A scenario the testbed accepted. Immutable: `with_overrides` makes a new
/// one.
#[pyclass(module = "imu_balance_testbed._native", frozen)]
pub struct Scenario {
    inner: Arc<scenario::Scenario>,
    /// The TOML it was read from (with any overrides set): what a sweep
    /// ships to its workers.
    text: String,
}

/// A run's columns, in `timeseries.csv`'s order, as arrays that own the
/// engine's vectors.
type Columns<'py> = Vec<(String, Bound<'py, PyArray1<f64>>)>;

impl Scenario {
    fn parse(py: Python<'_>, path: &Path, text: String) -> PyResult<Self> {
        let inner = scenario::parse(path, &text).map_err(|e| scenario_error(py, &e))?;
        Ok(Self { inner: Arc::new(inner), text })
    }
}

/// A Python value as TOML, for an override.
fn toml_value(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    // bool before int: Python's True is an int too.
    if let Ok(b) = v.cast::<pyo3::types::PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(i) = v.cast::<pyo3::types::PyInt>() {
        return Ok(toml::Value::Integer(i.extract()?));
    }
    if let Ok(f) = v.extract::<f64>()
        && !v.is_instance_of::<pyo3::types::PyString>()
    {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            t.insert(k.clone(), toml_value(&v, &format!("{key}.{k}"))?);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(items) = v.try_iter() {
        return Ok(toml::Value::Array(items.map(|i| toml_value(&i?, key)).collect::<PyResult<_>>()?));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "override `{key}`: a {} is no TOML value; give a bool, int, float, str, list or dict",
        v.get_type().name()?
    )))
}

#[pymethods]
impl Scenario {
    /// Reads and validates the scenario file at `path`.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let s = scenario::load(&path).map_err(|e| scenario_error(py, &e))?;
        let text = std::fs::read_to_string(&path)?;
        Ok(Self { inner: Arc::new(s), text })
    }

    /// Validates scenario text; `path` names it in errors and results.
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn from_toml(py: Python<'_>, text: String, path: Option<PathBuf>) -> PyResult<Self> {
        Self::parse(py, &path.unwrap_or_else(|| PathBuf::from("<string>")), text)
    }

    /// A new scenario with `overrides` (dotted key → value) set in its
    /// TOML, read again by the same reader.
    fn with_overrides(&self, py: Python<'_>, overrides: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut list = Vec::with_capacity(overrides.len());
        for (k, v) in overrides.iter() {
            let key: String = k.extract()?;
            let value = toml_value(&v, &key)?;
            list.push(Override { key, value });
        }
        let (text, s) =
            scenario::with_overrides(&self.inner.path, &self.text, &list).map_err(|e| scenario_error(py, &e))?;
        Ok(Self { inner: Arc::new(s), text })
    }

    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    #[getter]
    fn description(&self) -> Option<&str> {
        self.inner.description.as_deref()
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.inner.path.clone()
    }

    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    #[getter]
    fn toml(&self) -> &str {
        &self.text
    }

    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }

    /// `balance`, `pendulum_rig`, `imu_emulation` or `navigation`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.experiment.kind_name()
    }

    /// The variants' names, in the file's order (none for a rig or an
    /// emulation).
    #[getter]
    fn variants(&self) -> Vec<String> {
        match &self.inner.experiment {
            Experiment::Balance(b) => b.variants.as_slice().iter().map(|v| v.name.clone()).collect(),
            Experiment::Navigation(n) => n.variants.iter().map(|v| v.name.clone()).collect(),
            _ => Vec::new(),
        }
    }

    /// Trials per variant of a comparison (the scenario's `trials`).
    #[getter]
    fn trials(&self) -> Option<u32> {
        match &self.inner.experiment {
            Experiment::Balance(b) => Some(b.trials),
            Experiment::Navigation(n) => Some(n.trials),
            _ => None,
        }
    }

    /// Physics steps of one run of `variant` (the progress bar's length).
    #[pyo3(signature = (variant = None))]
    fn steps(&self, variant: Option<&str>) -> u64 {
        let dt_s = match &self.inner.experiment {
            Experiment::Balance(b) => b
                .variants
                .as_slice()
                .iter()
                .find(|v| Some(v.name.as_str()) == variant)
                .unwrap_or(&b.variants.as_slice()[0])
                .dt_s(),
            Experiment::PendulumRig(r) => r.params.dt_s,
            Experiment::ImuEmulation(e) => e.imu.config.sample_period_s,
            Experiment::Navigation(_) => return 0,
        };
        (self.inner.duration_s() / dt_s).round() as u64
    }

    /// What `testbed check` prints.
    fn describe(&self) -> String {
        commands::check::describe(&self.inner)
    }

    /// One trial in memory: `(summary JSON, [(column, array)])`.
    #[pyo3(signature = (variant = None, trial = 0, seed = None, controller_fmu = None, ticks = None))]
    fn run<'py>(
        &self,
        py: Python<'py>,
        variant: Option<String>,
        trial: u64,
        seed: Option<u64>,
        controller_fmu: Option<PathBuf>,
        ticks: Option<&Ticks>,
    ) -> PyResult<(String, Columns<'py>)> {
        let opts = run::RunOptions {
            seed,
            trial,
            controller_fmu,
            ticks: Ticks::counter(ticks),
            jobs: Some(1),
            ..Default::default()
        };
        let s = self.inner.clone();
        let out =
            detached(py, move || run::in_memory(&s, variant.as_deref(), &opts)).map_err(|e| command_error(py, e))?;
        let summary = out.summary.to_string();
        let columns = out.trace.into_columns().map(|(name, v)| (name, PyArray1::from_vec(py, v))).collect();
        Ok((summary, columns))
    }

    /// `testbed run --out OUT` of one variant (or of the rig or emulation):
    /// the CLI's files; returns the summary JSON (the CLI's `--json`).
    /// `mcap` is `--record mcap`, `csv = false` is `--no-csv`.
    #[pyo3(signature = (out, variant = None, trial = 0, seed = None, overwrite = false, controller_fmu = None, ticks = None, mcap = false, csv = true))]
    #[allow(clippy::too_many_arguments)]
    fn save(
        &self,
        py: Python<'_>,
        out: PathBuf,
        variant: Option<String>,
        trial: u64,
        seed: Option<u64>,
        overwrite: bool,
        controller_fmu: Option<PathBuf>,
        ticks: Option<&Ticks>,
        mcap: bool,
        csv: bool,
    ) -> PyResult<String> {
        let opts = run::RunOptions {
            record: if mcap { vec![run::RecordFormat::Mcap] } else { Vec::new() },
            no_csv: !csv,
            out,
            seed,
            trial,
            variants: variant.into_iter().collect(),
            overwrite,
            json: true,
            controller_fmu,
            ticks: Ticks::counter(ticks),
            ..Default::default()
        };
        let s = self.inner.clone();
        let report = detached(py, move || run::execute(&s, &opts)).map_err(|e| command_error(py, e))?;
        Ok(serde_json::to_string(&report).expect("a report serializes"))
    }

    /// `testbed compare --json`: the report JSON. A navigation comparison
    /// writes its files under `out`.
    #[pyo3(signature = (trials = None, variants = None, seed = None, jobs = None, controller_fmu = None, out = None, overwrite = false, ticks = None))]
    #[allow(clippy::too_many_arguments)]
    fn compare(
        &self,
        py: Python<'_>,
        trials: Option<u32>,
        variants: Option<Vec<String>>,
        seed: Option<u64>,
        jobs: Option<usize>,
        controller_fmu: Option<PathBuf>,
        out: Option<PathBuf>,
        overwrite: bool,
        ticks: Option<&Ticks>,
    ) -> PyResult<String> {
        let opts = compare::CompareOptions {
            trials,
            variants: variants.unwrap_or_default(),
            seed,
            json: true,
            controller_fmu,
            fmu_host: None,
            jobs,
            ticks: Ticks::counter(ticks),
        };
        let s = self.inner.clone();
        let out = out.unwrap_or_else(|| PathBuf::from("runs"));
        let report =
            detached(py, move || compare::execute(&s, &opts, &out, overwrite)).map_err(|e| command_error(py, e))?;
        Ok(serde_json::to_string(&report).expect("a report serializes"))
    }

    /// One trial of one balance variant as `compare` runs it: its figures
    /// as JSON (what a sweep asks of each point).
    #[pyo3(signature = (variant = None, trial = 0, seed = None, controller_fmu = None))]
    fn trial(
        &self,
        py: Python<'_>,
        variant: Option<String>,
        trial: u64,
        seed: Option<u64>,
        controller_fmu: Option<PathBuf>,
    ) -> PyResult<String> {
        let opts = compare::CompareOptions { seed, controller_fmu, ..Default::default() };
        let s = self.inner.clone();
        let done = detached(py, move || compare::one_trial(&s, variant.as_deref(), &opts, trial))
            .map_err(|e| command_error(py, e))?;
        Ok(serde_json::to_string(&done).expect("a trial serializes"))
    }

    /// `testbed push-limit --json`.
    #[pyo3(signature = (variants = None, trials = None, seed = None, jobs = None, controller_fmu = None, ticks = None))]
    #[allow(clippy::too_many_arguments)]
    fn push_limit(
        &self,
        py: Python<'_>,
        variants: Option<Vec<String>>,
        trials: Option<u32>,
        seed: Option<u64>,
        jobs: Option<usize>,
        controller_fmu: Option<PathBuf>,
        ticks: Option<&Ticks>,
    ) -> PyResult<String> {
        let args = push_limit::PushLimitArgs {
            variants: variants.unwrap_or_default(),
            trials,
            seed,
            json: true,
            controller_fmu,
            fmu_host: None,
            jobs,
            ticks: Ticks::counter(ticks),
        };
        let s = self.inner.clone();
        let report = detached(py, move || push_limit::execute(&s, &args)).map_err(|e| command_error(py, e))?;
        Ok(serde_json::to_string(&report).expect("a report serializes"))
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, kind={:?}, path={:?})",
            self.inner.name,
            self.kind(),
            self.inner.path.display().to_string()
        )
    }

    /// Pickled as its text and path (a dask worker reads it again).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String, PathBuf))> {
        let this = slf.get();
        let from_toml = slf.get_type().getattr("from_toml")?;
        Ok((from_toml, (this.text.clone(), this.inner.path.clone())))
    }
}
