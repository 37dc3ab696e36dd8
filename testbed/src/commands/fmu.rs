//! `testbed fmu build` and `testbed fmu check`.

use std::path::Path;

use controllers::{ControllerParams, StateMeasurement};
use cosim::experiments::balance::{BalanceTrial, run_trial};
use cosim::unit::fmu::{ControllerFmu, FmuUnit};
use cosim::{ControllerUnit, Experiment, Trial};
use serde::Serialize;

use super::{CommandError, Controllers};
use crate::output::Report;
use crate::packaging::{self, FmuKind};
use crate::scenario;

pub fn build(kind: FmuKind, release: bool) -> Result<std::path::PathBuf, CommandError> {
    let path = packaging::build(kind, release).map_err(CommandError::run)?;
    if kind == FmuKind::BalanceController {
        // The XML came from this binary, the library from the fresh build: a
        // stale testbed would pack a GUID the library refuses.
        let fmu = ControllerFmu::load(&path).map_err(|e| CommandError::because("the packed FMU does not load", e))?;
        fmu.instantiate("build_check", &ControllerParams::default(), &[]).map_err(|e| {
            CommandError::because(
                "the packed FMU does not instantiate; rebuild the testbed (bin/testbed rebuilds it) and retry",
                e,
            )
        })?;
    }
    Ok(path)
}

/// One line of `testbed fmu check`.
#[derive(Debug, Clone, Serialize)]
pub struct CheckLine {
    pub check: &'static str,
    pub passed: bool,
    pub detail: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct FmuCheck {
    pub fmu: String,
    pub passed: bool,
    pub checks: Vec<CheckLine>,
}

impl Report for FmuCheck {
    fn table(&self) -> String {
        let mut out = format!("{}\n", self.fmu);
        for c in &self.checks {
            out.push_str(&format!("  {} {:<24} {}\n", if c.passed { "pass" } else { "FAIL" }, c.check, c.detail));
        }
        out.push_str(if self.passed { "FMU check passed\n" } else { "FMU check FAILED\n" });
        out
    }
}

/// A short closed loop: the paper's nonlinear pendulum with the KF, 20 s.
const LOOP: &str = "name = \"fmu_check\"\nduration_s = 20.0\ntrials = 1\nseed = 1\n";

/// Loads `path` through FMI import and exercises it: a closed loop against
/// the in-process controller, the FMU-state round trips, a refused call.
pub fn check(path: &Path) -> Result<FmuCheck, CommandError> {
    let mut checks = Vec::new();
    let mut line = |check, result: Result<String, String>| {
        let passed = result.is_ok();
        checks.push(CheckLine { check, passed, detail: result.unwrap_or_else(|e| e) });
        passed
    };
    let loaded = ControllerFmu::load(path).map_err(|e| e.to_string());
    let fmu = match loaded {
        Ok(f) => {
            line(
                "load",
                Ok(format!(
                    "co-simulation FMU with {} of the controller interface's outputs",
                    f.declared_outputs().count()
                )),
            );
            f
        }
        Err(e) => {
            line("load", Err(e));
            return Ok(FmuCheck { fmu: path.display().to_string(), passed: false, checks });
        }
    };

    let s = scenario::parse(Path::new("<fmu check>"), LOOP).map_err(CommandError::Scenario)?;
    let Experiment::Balance(b) = &s.experiment else { unreachable!("LOOP is a balance scenario") };
    let v = &b.variants.as_slice()[0];
    let trial = BalanceTrial { experiment: b, variant: v, trial: Trial::new(s.seed, 0) };
    let closed_loop = (|| -> Result<String, String> {
        let mut in_process = Controllers::new(None).make(v, 0).map_err(|e| e.chain())?;
        let mut via_fmu = Controllers::new(Some(path.to_path_buf())).make(v, 0).map_err(|e| e.chain())?;
        let a = run_trial(&trial, in_process.as_mut(), None).map_err(|e| e.to_string())?;
        let b = run_trial(&trial, via_fmu.as_mut(), None).map_err(|e| format!("through the FMU: {e}"))?;
        match (a.rms_m, b.rms_m) {
            (Some(x), Some(y)) if x == y => {
                Ok(format!("20 s nonlinear KF loop balanced, RMS {y:.4e} m, identical to in process"))
            }
            (x, y) => Err(format!("RMS in process {x:?} vs through the FMU {y:?}")),
        }
    })();
    line("closed loop", closed_loop);

    let round_trip = (|| -> Result<String, String> {
        let cfg = ControllerParams::default();
        let mut unit = fmu.instantiate("check_state", &cfg, &[]).map_err(|e| e.to_string())?;
        let run = |u: &mut FmuUnit, from: usize, n: usize| -> Result<Vec<f64>, String> {
            let mut trace = Vec::new();
            for k in from..from + n {
                let t = k as f64 * 0.01;
                let y = StateMeasurement::new(0.1 * (-(t)).exp(), -0.05, 0.01 * (t).sin());
                u.set_measurement(&y).map_err(|e| e.to_string())?;
                u.do_step(t, 0.01).map_err(|e| e.to_string())?;
                let o = u.outputs().map_err(|e| e.to_string())?;
                trace.extend([o.u_m_per_s, o.x_hat[0], o.x_hat[1], o.x_hat[2], o.nis]);
            }
            Ok(trace)
        };
        run(&mut unit, 0, 250)?;
        let state = unit.save_state().map_err(|e| e.to_string())?;
        let first = run(&mut unit, 250, 100)?;
        unit.restore_state(&state).map_err(|e| e.to_string())?;
        let again = run(&mut unit, 250, 100)?;
        if first != again {
            return Err("get/set FMU state: stepping again from a restored state gave other outputs".into());
        }
        let bytes = unit.serialize_state(&state).map_err(|e| e.to_string())?;
        let mut fresh = fmu.instantiate("check_restore", &cfg, &[]).map_err(|e| e.to_string())?;
        let restored = fresh.deserialize_state(&bytes).map_err(|e| e.to_string())?;
        fresh.restore_state(&restored).map_err(|e| e.to_string())?;
        let third = run(&mut fresh, 250, 100)?;
        if first != third {
            return Err("serialize/deserialize: a new instance restored from the bytes stepped differently".into());
        }
        Ok(format!("get/set and a {}-byte serialized state into a new instance continue identically", bytes.len()))
    })();
    line("FMU state", round_trip);

    let refusal = (|| -> Result<String, String> {
        let mut unit =
            fmu.instantiate("check_refusal", &ControllerParams::default(), &[]).map_err(|e| e.to_string())?;
        match unit.do_step(0.0, 0.0) {
            Err(e) => Ok(format!("doStep with h = 0 refused: {e}")),
            Ok(()) => Err("doStep with h = 0 was accepted".into()),
        }
    })();
    line("bad call refused", refusal);

    let passed = checks.iter().all(|c| c.passed);
    Ok(FmuCheck { fmu: path.display().to_string(), passed, checks })
}
