//! `testbed fmu build` and `testbed fmu check`.

use std::path::Path;

use controllers::{ControllerParams, StateMeasurement};
use cosim::experiments::balance::{BalanceTrial, run_trial};
use cosim::unit::description::Unpacked;
use cosim::unit::fmu::{ControllerFmu, FmuUnit};
use cosim::unit::hosting::Hosting;
use cosim::unit::slave;
use cosim::{ControllerUnit, Experiment, Trial};
use serde::Serialize;

use super::{CommandError, Controllers};
use crate::output::Report;
use crate::packaging::{self, FmiVersion, FmuKind};
use crate::scenario;

pub fn build(kind: FmuKind, version: FmiVersion, release: bool) -> Result<std::path::PathBuf, CommandError> {
    let path = packaging::build(kind, version, release).map_err(CommandError::run)?;
    fn stale(e: impl std::error::Error + Send + Sync + 'static) -> CommandError {
        CommandError::because(
            "the packed FMU does not instantiate; rebuild the testbed (bin/testbed rebuilds it) and retry",
            e,
        )
    }
    if kind == FmuKind::BalanceController {
        // The XML came from this binary, the library from the fresh build: a
        // stale testbed would pack a GUID the library refuses.
        let fmu = ControllerFmu::load(&path).map_err(|e| CommandError::because("the packed FMU does not load", e))?;
        fmu.instantiate("build_check", &ControllerParams::default(), &[], &Hosting::default()).map_err(stale)?;
    }
    if matches!(kind, FmuKind::BearPlant | FmuKind::PendulumRig) {
        // The same staleness check, without a controller to configure: a
        // GUID the library refuses fails to instantiate.
        let unpacked = Unpacked::load(&path).map_err(|e| CommandError::because("the packed FMU does not load", e))?;
        let binary = unpacked.binary().map_err(stale)?;
        slave::instantiate(&binary, "build_check", false, false).map_err(stale)?;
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
        let mut in_process = Controllers::new(None, None).make(v, 0).map_err(|e| e.chain())?;
        let mut via_fmu = Controllers::new(Some(path.to_path_buf()), None).make(v, 0).map_err(|e| e.chain())?;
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
        let mut unit = fmu.instantiate("check_state", &cfg, &[], &Hosting::default()).map_err(|e| e.to_string())?;
        let run = |u: &mut FmuUnit, from: usize, n: usize| -> Result<Vec<f64>, String> {
            let mut trace = Vec::new();
            for k in from..from + n {
                let t = k as f64 * 0.01;
                let y = StateMeasurement::new(0.1 * (-(t)).exp(), -0.05, 0.01 * (t).sin());
                u.set_measurement(&y.into()).map_err(|e| e.to_string())?;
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
        let mut fresh = fmu.instantiate("check_restore", &cfg, &[], &Hosting::default()).map_err(|e| e.to_string())?;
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
        let mut unit = fmu
            .instantiate("check_refusal", &ControllerParams::default(), &[], &Hosting::default())
            .map_err(|e| e.to_string())?;
        match unit.do_step(0.0, 0.0) {
            Err(e) => Ok(format!("doStep with h = 0 refused: {e}")),
            Ok(()) => Err("doStep with h = 0 was accepted".into()),
        }
    })();
    line("bad call refused", refusal);

    let passed = checks.iter().all(|c| c.passed);
    Ok(FmuCheck { fmu: path.display().to_string(), passed, checks })
}

/// What `testbed fmu start-values` prints: the parameter values that make
/// BearPlant.fmu and BalanceController.fmu run one trial of a balance
/// scenario's variant (PendulumRig.fmu a pendulum_rig scenario), as the
/// testbed resolves it, by the FMUs' variable names.
#[derive(Debug, Clone, Serialize)]
pub struct StartValues {
    pub scenario: String,
    /// The balance variant; none for a rig.
    pub variant: Option<String>,
    pub seed: u64,
    pub trial: u64,
    /// The communication step that reproduces the testbed: its physics
    /// step, s.
    pub dt_s: f64,
    pub duration_s: f64,
    /// By model identifier: each FMU's parameters by name.
    #[serde(flatten)]
    pub fmus: serde_json::Map<String, serde_json::Value>,
}

impl Report for StartValues {
    fn table(&self) -> String {
        let variant = self.variant.as_ref().map_or(String::new(), |v| format!(" / {v}"));
        let mut out = format!(
            "{}{variant}: seed {}, trial {}, dt {} s, {} s\n",
            self.scenario, self.seed, self.trial, self.dt_s, self.duration_s
        );
        for (fmu, values) in &self.fmus {
            out.push_str(&format!("{fmu}:\n"));
            for (k, v) in values.as_object().into_iter().flatten() {
                out.push_str(&format!("  {k} = {v}\n"));
            }
        }
        out
    }
}

fn json_values<M: fmu::fmi2::Fmi2Model>(m: &M) -> serde_json::Map<String, serde_json::Value> {
    use fmu::fmi2::Start;
    fmu::fmi2::variables::parameter_values(M::variables(), m)
        .into_iter()
        .map(|(name, v)| {
            let v = match v {
                Start::Real(x) => serde_json::json!(x),
                Start::Integer(i) => serde_json::json!(i),
                Start::Boolean(b) => serde_json::json!(b),
            };
            (name.to_string(), v)
        })
        .collect()
}

/// The start values of the two FMUs for trial `trial` of `variant` (the
/// only one when the scenario declares none).
pub fn start_values(
    s: &scenario::Scenario,
    variant: Option<&str>,
    seed: Option<u64>,
    trial: u64,
) -> Result<StartValues, CommandError> {
    let seed = seed.unwrap_or(s.seed);
    let b = match &s.experiment {
        Experiment::Balance(b) => b,
        Experiment::PendulumRig(r) => {
            if let Some(name) = variant {
                return Err(CommandError::Usage(format!("no variant `{name}`: a pendulum_rig scenario has none")));
            }
            let rig = fmu::pendulum_rig::PendulumRigModel::from_experiment(r, seed, trial)
                .map_err(|e| CommandError::Usage(e.to_string()))?;
            let mut fmus = serde_json::Map::new();
            fmus.insert("PendulumRig".into(), json_values(&rig).into());
            return Ok(StartValues {
                scenario: s.name.clone(),
                variant: None,
                seed,
                trial,
                dt_s: r.params.dt_s,
                duration_s: r.duration_s,
                fmus,
            });
        }
        other => {
            return Err(CommandError::Usage(format!(
                "{}: a {} scenario; the plant FMUs run balance and pendulum_rig scenarios",
                s.path.display(),
                other.kind_name()
            )));
        }
    };
    let v = match variant {
        Some(name) => b.variants.get(name).ok_or_else(|| {
            CommandError::Usage(format!("no variant `{name}`; the scenario has {}", b.variants.names().join(", ")))
        })?,
        None => match b.variants.as_slice() {
            [only] => only,
            _ => {
                return Err(CommandError::Usage(format!(
                    "the scenario has variants; pick one with --variant ({})",
                    b.variants.names().join(", ")
                )));
            }
        },
    };
    let plant = fmu::bear_plant::BearPlantModel::from_variant(v, seed, trial)
        .map_err(|e| CommandError::Usage(e.to_string()))?;
    let mut controller = <fmu::balance::BalanceControllerModel as fmu::fmi2::Fmi2Model>::new();
    controller.params = v.controller_params();
    let mut fmus = serde_json::Map::new();
    fmus.insert("BearPlant".into(), json_values(&plant).into());
    fmus.insert("BalanceController".into(), json_values(&controller).into());
    Ok(StartValues {
        scenario: s.name.clone(),
        variant: Some(v.name.clone()),
        seed,
        trial,
        dt_s: v.dt_s(),
        duration_s: b.duration_s,
        fmus,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use controllers::BalanceController;
    use cosim::InProcessUnit;
    use fmu::bear_plant::{BearPlantModel, OUTPUTS};
    use fmu::fmi2::Fmi2Model;

    fn output(name: &str) -> usize {
        OUTPUTS.iter().position(|s| s.name == name).unwrap()
    }

    /// BearPlant's model, stepped by a master in the engine's order beside
    /// the in-process controller, gives the testbed's own run of
    /// `bear_balance` / `rapier_kf` to the last bit: the same plant, the same
    /// sensor noise from the same stream, the same instants.
    #[test]
    fn the_plant_model_in_another_master_reproduces_the_testbed_bit_for_bit() {
        let s = scenario::load(&crate::packaging::workspace_root().join("scenarios/bear_balance.toml")).unwrap();
        let Experiment::Balance(mut b) = s.experiment.clone() else { unreachable!() };
        b.duration_s = 3.0;
        let v = b.variants.get("rapier_kf").unwrap();
        let trial = BalanceTrial { experiment: &b, variant: v, trial: Trial::new(s.seed, 0) };
        let mut unit = InProcessUnit(BalanceController::new(&v.controller_params()).unwrap());
        let testbed = run_trial(&trial, &mut unit, None).unwrap();
        let expected = testbed.trace.col("x_cm_true_m");

        let mut plant = BearPlantModel::from_variant(v, s.seed, 0).unwrap();
        plant.exit_initialization(0.0).unwrap();
        let mut controller = InProcessUnit(BalanceController::new(&v.controller_params()).unwrap());
        let dt = v.dt_s();
        let steps = (b.duration_s / dt).round() as u64;
        let (x_cm, meas) = (output("x_cm_true_m"), output("x_cm_meas_m"));
        let mut got = Vec::new();
        for k in 0..=steps {
            let t = k as f64 * dt;
            let y = plant.outputs().to_vec();
            got.push(y[x_cm]);
            // The held sample every step: the controller takes it at its
            // own sample instants, which are the sensor's.
            controller.set_measurement(&StateMeasurement::new(y[meas], y[meas + 1], y[meas + 2]).into()).unwrap();
            let u = controller.outputs().unwrap().u_m_per_s;
            if k == steps {
                break;
            }
            plant.u_m_per_s = u;
            plant.do_step(t, dt).unwrap();
            controller.do_step(t, dt).unwrap();
        }
        assert_eq!(got.len(), expected.len());
        assert_eq!(got, expected);
        // And it balanced, so the equality is of a loop that did something.
        assert!(got.iter().any(|x| x.abs() < 0.02) && got[0] == 0.1);
    }

    /// PendulumRig's model gives `testbed run scenarios/impact_at_0deg.toml`'s
    /// recording to the last bit: the fall, the strike, the rest on the pin,
    /// the encoder and the IMU (its noise from the testbed's stream).
    #[test]
    fn the_rig_model_reproduces_the_testbeds_impact_run_bit_for_bit() {
        use fmu::pendulum_rig::{OUTPUTS as RIG, PendulumRigModel};
        let s = scenario::load(&crate::packaging::workspace_root().join("scenarios/impact_at_0deg.toml")).unwrap();
        let Experiment::PendulumRig(mut r) = s.experiment.clone() else { unreachable!() };
        r.duration_s = 1.6;
        let testbed = cosim::experiments::rig::run(&r, Trial::new(s.seed, 0), None).unwrap();
        let mut rig = PendulumRigModel::from_experiment(&r, s.seed, 0).unwrap();
        rig.exit_initialization(0.0).unwrap();
        let dt = r.params.dt_s;
        let steps = (r.duration_s / dt).round() as usize;
        let at = |name: &str| RIG.iter().position(|o| o.name == name).unwrap();
        let pairs = [
            ("theta_true_deg", at("theta_true_rad")),
            ("omega_true_deg_per_s", at("omega_true_rad_per_s")),
            ("theta_imu_deg", at("theta_imu_rad")),
            ("gyro_z_deg_per_s", at("imu_gyro_z_rad_per_s")),
        ];
        let mut ours: Vec<Vec<f64>> = vec![Vec::new(); pairs.len() + 2];
        for k in 0..=steps {
            let y = rig.outputs();
            for (j, (_, i)) in pairs.iter().enumerate() {
                ours[j].push(y[*i].to_degrees());
            }
            ours[pairs.len()].push(y[at("contact_force_n")]);
            ours[pairs.len() + 1].push(y[at("imu_accel_x_m_per_s2")]);
            if k < steps {
                rig.do_step(k as f64 * dt, dt).unwrap();
            }
        }
        for (j, (column, _)) in pairs.iter().enumerate() {
            assert_eq!(ours[j], testbed.trace.col(column), "{column}");
        }
        assert_eq!(ours[pairs.len()], testbed.trace.col("contact_force_n"));
        assert_eq!(ours[pairs.len() + 1], testbed.trace.col("accel_x_m_per_s2"));
        // The encoder reads whole counts in degrees; through radians and back
        // it keeps them to rounding.
        let enc = testbed.trace.col("theta_encoder_deg");
        assert!(testbed.impact.is_some(), "the link struck the pin");
        assert!(enc.iter().any(|e| *e != enc[0]));
    }

    /// PendulumRig.fmu's start values are a default rig scenario's.
    #[test]
    fn a_fresh_rig_fmu_is_the_testbeds_default_rig() {
        use fmu::pendulum_rig::PendulumRigModel;
        let text = "name = \"d\"\nexperiment = \"pendulum_rig\"\n[imu]\n";
        let s = scenario::parse(std::path::Path::new("d.toml"), text).unwrap();
        let sv = start_values(&s, None, None, 0).unwrap();
        assert_eq!(sv.fmus["PendulumRig"], serde_json::Value::from(json_values(&PendulumRigModel::new())));
        assert!(start_values(&s, Some("x"), None, 0).is_err());
    }

    /// BearPlant.fmu's start values are the testbed's defaults: a rapier
    /// scenario that writes nothing resolves to a fresh model's parameters.
    #[test]
    fn a_fresh_plant_fmu_is_the_testbeds_default_rapier_plant() {
        let text = "name = \"d\"\n[plant]\ntruth = \"rapier\"\n[sensor]\nmeasurement = \"imu_odometry\"\n[imu]\n";
        let s = scenario::parse(std::path::Path::new("d.toml"), text).unwrap();
        let plant = |sv: StartValues| sv.fmus["BearPlant"].clone();
        let fresh = serde_json::Value::from(json_values(&BearPlantModel::new()));
        assert_eq!(plant(start_values(&s, None, None, 0).unwrap()), fresh);
        // Without [imu] too (the FMU's IMU then is the default one).
        let text = "name = \"d\"\n[plant]\ntruth = \"rapier\"\n";
        let s = scenario::parse(std::path::Path::new("d.toml"), text).unwrap();
        assert_eq!(plant(start_values(&s, None, None, 0).unwrap()), fresh);
        // A written key shows.
        let text = "name = \"d\"\nseed = 5\n[plant]\ntruth = \"rapier\"\nbase_mass_kg = 70.0\n";
        let s = scenario::parse(std::path::Path::new("d.toml"), text).unwrap();
        let sv = plant(start_values(&s, None, None, 3).unwrap());
        assert_eq!(sv["plant.base_mass_kg"], serde_json::json!(70.0));
        assert_eq!((sv["seed"].clone(), sv["trial"].clone()), (serde_json::json!(5), serde_json::json!(3)));
    }
}
