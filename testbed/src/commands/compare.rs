//! `testbed compare`: every variant × seeded trials, with the seed's figure
//! beside each row.

use super::{CommandError, Controllers};
use crate::cosim::run_trial;
use crate::progress;
use crate::report::{CompareReport, CompareRow};
use crate::scenario::Scenario;

#[derive(Debug, Clone, Default)]
pub struct CompareOptions {
    /// Replaces the scenario's trial count.
    pub trials: Option<u32>,
    /// Replaces the scenario's seed.
    pub seed: Option<u64>,
    pub json: bool,
    /// Run every variant's controller from this FMU.
    pub controller_fmu: Option<std::path::PathBuf>,
}

pub fn compare(scenario: &Scenario, opts: &CompareOptions) -> Result<CompareReport, CommandError> {
    if scenario.rig.is_some() {
        return Err(CommandError::Usage(format!(
            "{}: compare runs balance scenarios over seeded trials; run a pendulum_rig scenario with `testbed run`",
            scenario.path.display()
        )));
    }
    let trials = opts.trials.unwrap_or(scenario.trials);
    if !(1..=100_000).contains(&trials) {
        return Err(CommandError::Usage(format!("--trials {trials} is out of range; allowed: 1 ..= 100000")));
    }
    let seed = opts.seed.unwrap_or(scenario.seed);
    let mut controllers = Controllers::new(opts.controller_fmu.clone());
    let bar = progress::bar(scenario.variants.len() as u64 * trials as u64, "compare", opts.json);
    let mut rows = Vec::new();
    for v in &scenario.variants {
        let mut per_trial = Vec::with_capacity(trials as usize);
        for trial in 0..trials as u64 {
            let mut controller = controllers.make(v, trial)?;
            let r = run_trial(scenario, v, seed, trial, controller.as_mut(), None)
                .map_err(|e| CommandError::Run(format!("variant `{}`, trial {trial}: {e}", v.name)))?;
            per_trial.push(r.rms_m);
            bar.inc(1);
        }
        let ok: Vec<f64> = per_trial.iter().flatten().copied().collect();
        rows.push(CompareRow {
            variant: v.name.clone(),
            truth: v.truth.name(),
            estimator: v.controller.estimator.kind.name(),
            measure_velocity: v.sensor.measure_velocity,
            rms_m: (!ok.is_empty()).then(|| ok.iter().sum::<f64>() / ok.len() as f64),
            fell_trials: (per_trial.len() - ok.len()) as u32,
            rms_m_per_trial: per_trial,
            seed_rms_m: v.seed_rms_m,
            controller_fmu: controllers.fmu_of(v).map(|p| p.display().to_string()),
        });
    }
    bar.finish_and_clear();
    Ok(CompareReport { scenario: scenario.name.clone(), seed, trials, rms_window_s: scenario.rms_window_s, rows })
}
