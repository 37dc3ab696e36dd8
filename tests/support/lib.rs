//! Helpers shared by the closed-loop regression tests.

use std::path::PathBuf;

use cosim::experiments::balance::BalanceExperiment;
use cosim::experiments::rig::{RigExperiment, RigOutcome};
use cosim::{Experiment, Trial};
use testbed::commands::compare::{CompareOptions, compare};
use testbed::report::{CompareReport, CompareRow};
use testbed::scenario::{self, Scenario};

/// `scenarios/<file>` at the workspace root.
pub fn scenario_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("scenarios").join(file)
}

pub fn load(file: &str) -> Scenario {
    scenario::load(&scenario_path(file)).unwrap_or_else(|e| panic!("{e}"))
}

/// The pendulum-rig experiment of a scenario.
pub fn rig_of(s: &Scenario) -> &RigExperiment {
    match &s.experiment {
        Experiment::PendulumRig(r) => r,
        other => panic!("{} is a {} scenario", s.name, other.kind_name()),
    }
}

/// The balance experiment of a scenario.
pub fn balance_of(s: &Scenario) -> &BalanceExperiment {
    match &s.experiment {
        Experiment::Balance(b) => b,
        other => panic!("{} is a {} scenario", s.name, other.kind_name()),
    }
}

/// A rig scenario run with its own seed, unrecorded.
pub fn run_rig(s: &Scenario) -> RigOutcome {
    cosim::experiments::rig::run(rig_of(s), Trial::new(s.seed, 0), None).unwrap_or_else(|e| panic!("{e}"))
}

/// The columns of a rig trace the tests read, by name.
pub struct RigTrace {
    pub t_s: Vec<f64>,
    pub theta_true_deg: Vec<f64>,
    pub theta_imu_deg: Vec<f64>,
    pub imu_sampled: Vec<bool>,
}

impl RigTrace {
    pub fn of(out: &RigOutcome) -> Self {
        let tr = &out.trace;
        Self {
            t_s: tr.col("t_s").to_vec(),
            theta_true_deg: tr.col("theta_true_deg").to_vec(),
            theta_imu_deg: tr.col("theta_imu_deg").to_vec(),
            imu_sampled: tr.col("imu_sampled").iter().map(|v| *v == 1.0).collect(),
        }
    }
}

/// `testbed compare` on a scenario with its own seed and trial count.
pub fn compare_all(s: &Scenario) -> CompareReport {
    compare(s, &CompareOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

pub fn row<'a>(report: &'a CompareReport, variant: &str) -> &'a CompareRow {
    report.rows.iter().find(|r| r.variant == variant).unwrap_or_else(|| panic!("no row `{variant}`"))
}

/// The mean RMS of a row whose trials must all have stood.
pub fn rms(report: &CompareReport, variant: &str) -> f64 {
    let r = row(report, variant);
    assert_eq!(r.fell_trials, 0, "{variant}: {} of {} trials fell", r.fell_trials, r.rms_m_per_trial.len());
    r.rms_m.expect("rms of a row that did not fall")
}

/// A fresh, empty scratch folder under the target directory.
pub fn scratch_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("target")
        .join("test-scratch")
        .join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `target/fmu/BalanceController.fmu`, built (release) once per test
/// process.
pub fn built_fmu() -> PathBuf {
    static FMU: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    FMU.get_or_init(|| {
        testbed::packaging::build(
            testbed::packaging::FmuKind::BalanceController,
            testbed::packaging::FmiVersion::V2,
            true,
        )
        .unwrap_or_else(|e| panic!("{e}"))
    })
    .clone()
}

/// `target/fmu/fmi3/BalanceController.fmu` (FMI 3.0), built (release) once
/// per test process.
pub fn built_fmu3() -> PathBuf {
    static FMU: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    FMU.get_or_init(|| {
        testbed::packaging::build(
            testbed::packaging::FmuKind::BalanceController,
            testbed::packaging::FmiVersion::V3,
            true,
        )
        .unwrap_or_else(|e| panic!("{e}"))
    })
    .clone()
}

pub mod c_api;
