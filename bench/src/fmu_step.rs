//! `bench fmu-step`: one FMU communication step from the testbed's master,
//! beside the PassThrough FMU and the controller in process.

use std::path::Path;
use std::time::Instant;

use controllers::{BalanceController, ControllerParams, StateMeasurement};
use cosim::ControllerUnit;
use cosim::unit::fmu::ControllerFmu;
use cosim::unit::hosting::{FmuHost, Hosting};
use serde::Serialize;
use testbed::commands::CommandError;
use testbed::output::Report;

/// One timed loop.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    pub name: String,
    pub steps: u64,
    /// Whole step: set the 3 inputs, doStep, get the 10 outputs.
    pub ns_per_step: f64,
    /// `fmi2DoStep` (or `do_step`) alone.
    pub ns_per_do_step: f64,
    /// The median whole step.
    pub ns_median_step: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct FmuStepBench {
    pub timings: Vec<Timing>,
    /// BalanceController's whole step over PassThrough's.
    pub ratio_to_pass_through: f64,
    /// What a host process adds to PassThrough's median whole step: the
    /// round trips of set inputs, doStep and get outputs (issue #23's
    /// budget is 20 µs).
    pub host_added_ns_median: f64,
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs.get(xs.len() / 2).copied().unwrap_or(f64::NAN)
}

fn measurement(k: u64) -> [f64; 3] {
    let t = k as f64 * 0.01;
    [0.1 * (-(t % 10.0)).exp(), -0.01, 1e-3 * (t % 6.0)]
}

/// Steps per fresh instance. The bench's measurement is open loop, and a
/// KF + PD controller fed measurements its commands do not move diverges
/// (its command grows 13-fold every 20 s): the loop restarts from a fresh
/// instance every 10 s, outside the timing, so that every timed step does
/// finite arithmetic. (Until 2026-12-15 it ran 10^6 steps on one instance,
/// whose command overflowed after 150 s.)
const STEPS_PER_INSTANCE: u64 = 1000;

/// One communication step through the master's own path: the FMU bound
/// by name to the controller interface as any controller FMU is
/// (`cosim::unit::fmu`), set the measurement, doStep, get the outputs.
fn time_fmu(path: &Path, name: &str, steps: u64, host: FmuHost) -> Result<Timing, CommandError> {
    let fail = |e: cosim::UnitError| CommandError::run(format!("{}: {e}", path.display()));
    let fmu = ControllerFmu::load(path).map_err(fail)?;
    let params = ControllerParams::default();
    let hosting = Hosting { host, ..Hosting::default() };
    let (mut total, mut in_do_step, mut done) = (0.0, 0.0, 0);
    let mut each = Vec::with_capacity(steps as usize);
    while done < steps {
        let n = STEPS_PER_INSTANCE.min(steps - done);
        let mut unit = fmu.instantiate("bench", &params, &[], &hosting).map_err(fail)?;
        for k in 0..n {
            let [a, b, z] = measurement(k);
            let start = Instant::now();
            unit.set_measurement(&StateMeasurement::new(a, b, z).into()).map_err(fail)?;
            let t0 = Instant::now();
            unit.do_step(k as f64 * 0.01, 0.01).map_err(fail)?;
            in_do_step += t0.elapsed().as_secs_f64();
            std::hint::black_box(unit.outputs().map_err(fail)?);
            let step = start.elapsed().as_secs_f64();
            total += step;
            each.push(step * 1e9);
        }
        done += n;
    }
    Ok(Timing {
        name: name.into(),
        steps,
        ns_per_step: total / steps as f64 * 1e9,
        ns_per_do_step: in_do_step / steps as f64 * 1e9,
        ns_median_step: median(each),
    })
}

fn time_in_process(steps: u64) -> Timing {
    let (mut total, mut in_do_step, mut done) = (0.0, 0.0, 0);
    let mut each = Vec::with_capacity(steps as usize);
    while done < steps {
        let n = STEPS_PER_INSTANCE.min(steps - done);
        let mut c = BalanceController::new(&ControllerParams::default()).expect("the paper's configuration builds");
        for k in 0..n {
            let [a, b, z] = measurement(k);
            let start = Instant::now();
            c.set_measurement(StateMeasurement::new(a, b, z)).expect("finite");
            let t0 = Instant::now();
            c.do_step(k as f64 * 0.01, 0.01).expect("valid step");
            in_do_step += t0.elapsed().as_secs_f64();
            std::hint::black_box(c.outputs());
            let step = start.elapsed().as_secs_f64();
            total += step;
            each.push(step * 1e9);
        }
        done += n;
    }
    Timing {
        name: "in-process BalanceController".into(),
        steps,
        ns_per_step: total / steps as f64 * 1e9,
        ns_per_do_step: in_do_step / steps as f64 * 1e9,
        ns_median_step: median(each),
    }
}

/// The cost of one communication step of the BalanceController FMU in
/// steady-state-KF mode, from the testbed's master, beside the PassThrough
/// FMU, the in-process controller, and any other controller FMU.
pub fn fmu_step(
    controller: &Path,
    pass_through: &Path,
    foreign: Option<&Path>,
    steps: u64,
) -> Result<FmuStepBench, CommandError> {
    // Interleave two rounds so that load on a shared machine hits all alike;
    // keep each loop's faster round.
    let mut best: Vec<Timing> = Vec::new();
    for _ in 0..2 {
        let mut round = vec![
            time_fmu(controller, "BalanceController FMU (steady-state KF)", steps, FmuHost::InProcess)?,
            time_fmu(pass_through, "PassThrough FMU (peer)", steps, FmuHost::InProcess)?,
            time_fmu(pass_through, "PassThrough FMU, host process", steps, FmuHost::Process)?,
            time_fmu(controller, "BalanceController FMU, host process", steps, FmuHost::Process)?,
            time_in_process(steps),
        ];
        if let Some(path) = foreign {
            let name =
                path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
            round.push(time_fmu(path, &format!("{name} (--foreign)"), steps, FmuHost::InProcess)?);
            round.push(time_fmu(path, &format!("{name} (--foreign), host process"), steps, FmuHost::Process)?);
        }
        if best.is_empty() {
            best = round.to_vec();
        } else {
            for (b, r) in best.iter_mut().zip(round) {
                if r.ns_median_step < b.ns_median_step {
                    *b = r;
                }
            }
        }
    }
    let ratio = best[0].ns_per_step / best[1].ns_per_step;
    let host_added = best[2].ns_median_step - best[1].ns_median_step;
    Ok(FmuStepBench { timings: best, ratio_to_pass_through: ratio, host_added_ns_median: host_added })
}

impl Report for FmuStepBench {
    fn table(&self) -> String {
        let mut out =
            format!("{:<46} {:>9} {:>12} {:>14} {:>12}\n", "loop", "steps", "ns/step", "median ns/step", "ns/doStep");
        for t in &self.timings {
            out.push_str(&format!(
                "{:<46} {:>9} {:>12.0} {:>14.0} {:>12.0}\n",
                t.name, t.steps, t.ns_per_step, t.ns_median_step, t.ns_per_do_step
            ));
        }
        out.push_str(&format!("BalanceController / PassThrough, whole step: {:.2}x\n", self.ratio_to_pass_through));
        out.push_str(&format!(
            "a host process adds to PassThrough's median step: {:.1} µs (budget 20 µs)\n",
            self.host_added_ns_median / 1e3
        ));
        out
    }
}
