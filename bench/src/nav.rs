//! `bench nav`: an hour of GPS/INS at the IMU rate, per
//! mechanization and IMU count, through the same trial `testbed compare`
//! runs (the IMUs' full error model emulated from the reference, the
//! navigator, the receiver, the scoring). The peer, in the same process and
//! loop: the single-IMU filter, so that a redundant mechanization's cost is
//! a ratio to it; and the hour itself (the real-time factor).

use std::path::Path;
use std::time::Instant;

use cosim::Trial;
use cosim::experiments::navigation::{NavTrial, run_trial};
use serde::Serialize;

use testbed::commands::CommandError;
use testbed::output::Report;
use testbed::scenario::{self, Scenario};

/// One configuration's timing.
#[derive(Debug, Clone, Serialize)]
pub struct NavTiming {
    pub variant: String,
    pub imus: usize,
    pub simulated_s: f64,
    pub imu_samples: u64,
    /// Fastest of the rounds, s.
    pub best_s: f64,
    pub real_time_factor: f64,
    /// Over the single-IMU peer's best.
    pub ratio_to_single: f64,
    /// The budget for this configuration, s, where it sets one.
    pub budget_s: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct NavBench {
    pub scenario: String,
    pub rounds: usize,
    /// Sampling the reference at the IMU rate, once per experiment, s.
    pub reference_s: f64,
    pub runs: Vec<NavTiming>,
}

impl Report for NavBench {
    fn table(&self) -> String {
        let mut out = format!(
            "{}: one trial per variant, best of {} round(s); the reference sampled once in {:.3} s\n",
            self.scenario, self.rounds, self.reference_s
        );
        out.push_str(&format!(
            "{:<16} {:>5} {:>9} {:>11} {:>9} {:>9} {:>9} {:>8}\n",
            "variant", "imus", "sim_s", "samples", "best_s", "RTF", "×single", "budget"
        ));
        for r in &self.runs {
            out.push_str(&format!(
                "{:<16} {:>5} {:>9.0} {:>11} {:>9.3} {:>9.0} {:>9.2} {:>8}\n",
                r.variant,
                r.imus,
                r.simulated_s,
                r.imu_samples,
                r.best_s,
                r.real_time_factor,
                r.ratio_to_single,
                r.budget_s.map_or("—".to_string(), |b| format!("< {b} s"))
            ));
        }
        out
    }
}

/// The budgets: an hour at 100 Hz in under 1 s (single) and 10 s
/// (ten IMUs, extended).
fn budget(variant: &str) -> Option<f64> {
    match variant {
        "single_1" => Some(1.0),
        "extended_10" => Some(10.0),
        _ => None,
    }
}

pub fn nav(path: &Path, rounds: usize) -> Result<NavBench, CommandError> {
    let s: Scenario = scenario::load(path)?;
    let cosim::Experiment::Navigation(n) = &s.experiment else {
        return Err(CommandError::Usage(format!(
            "{}: a {} scenario; bench nav times a navigation one (scenarios/nav_bench_1h.toml)",
            path.display(),
            s.experiment.kind_name()
        )));
    };
    let t0 = Instant::now();
    n.samples().map_err(|e| CommandError::because("the reference trajectory".to_string(), e))?;
    let reference_s = t0.elapsed().as_secs_f64();
    let mut best = vec![f64::INFINITY; n.variants.len()];
    let mut samples = vec![0u64; n.variants.len()];
    // Interleaved rounds: a noisy neighbour slows every variant alike.
    for _ in 0..rounds.max(1) {
        for (i, v) in n.variants.iter().enumerate() {
            let t = NavTrial { experiment: n, variant: v, trial: Trial::new(s.seed, 0) };
            let start = Instant::now();
            let out = run_trial(&t, None).map_err(|e| CommandError::because(format!("variant `{}`", v.name), e))?;
            best[i] = best[i].min(start.elapsed().as_secs_f64());
            samples[i] = out.imu_samples;
            std::hint::black_box(out.metrics);
        }
    }
    let single = n.variants.iter().position(|v| v.name == "single_1").map_or(f64::NAN, |i| best[i]);
    let runs = n
        .variants
        .iter()
        .enumerate()
        .map(|(i, v)| NavTiming {
            variant: v.name.clone(),
            imus: v.imus,
            simulated_s: n.duration_s(),
            imu_samples: samples[i],
            best_s: best[i],
            real_time_factor: n.duration_s() / best[i],
            ratio_to_single: best[i] / single,
            budget_s: budget(&v.name),
        })
        .collect();
    Ok(NavBench { scenario: s.name.clone(), rounds: rounds.max(1), reference_s, runs })
}
