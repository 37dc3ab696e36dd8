//! `testbed bench`: speed figures measured side by side in one invocation,
//! so that the ratios hold on a shared, noisy machine.

use std::path::Path;
use std::time::Instant;

use controllers::interface::{DIRECT_STATE_INPUTS, OUTPUTS};
use controllers::{BalanceController, ControllerParams, StateMeasurement};
use cosim::experiments::balance::{BalanceExperiment, BalanceTrial, Truth, Variant, run_trial};
use cosim::{Experiment, InProcessUnit, Trial};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use serde::Serialize;

use super::CommandError;
use crate::output::Report;

mod mpc;
pub use mpc::{HorizonBench, MpcBench, MpcBenchArgs, TickTimes, mpc};

/// One timed loop.
#[derive(Debug, Clone, Serialize)]
pub struct Timing {
    pub name: String,
    pub steps: u64,
    /// Whole step: set the 3 inputs, doStep, get the 10 outputs.
    pub ns_per_step: f64,
    /// `fmi2DoStep` (or `do_step`) alone.
    pub ns_per_do_step: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct FmuStepBench {
    pub timings: Vec<Timing>,
    /// BalanceController's whole step over PassThrough's.
    pub ratio_to_pass_through: f64,
}

fn measurement(k: u64) -> [f64; 3] {
    let t = k as f64 * 0.01;
    [0.1 * (-(t % 10.0)).exp(), -0.01, 1e-3 * (t % 6.0)]
}

fn time_fmu(path: &Path, name: &str, steps: u64) -> Result<Timing, CommandError> {
    let fail = |e: String| CommandError::run(format!("{}: {e}", path.display()));
    let import: Fmi2Import = fmi::import::from_path(path).map_err(|e| fail(e.to_string()))?;
    let md = import.model_description();
    let vr = |n: &str| md.model_variable_by_name(n).map(|v| v.value_reference).map_err(|e| fail(e.to_string()));
    let ins: Vec<u32> = DIRECT_STATE_INPUTS.iter().map(|s| vr(s.name)).collect::<Result<_, _>>()?;
    let outs: Vec<u32> = OUTPUTS.iter().map(|s| vr(s.name)).collect::<Result<_, _>>()?;
    let mut inst: InstanceCS = import.instantiate_cs("bench", false, false).map_err(|e| fail(e.to_string()))?;
    Common::setup_experiment(&mut inst, None, 0.0, None).map_err(|e| fail(e.to_string()))?;
    Common::enter_initialization_mode(&mut inst).map_err(|e| fail(e.to_string()))?;
    Common::exit_initialization_mode(&mut inst).map_err(|e| fail(e.to_string()))?;
    let mut y = [0.0; OUTPUTS.len()];
    let mut in_do_step = 0.0;
    let start = Instant::now();
    for k in 0..steps {
        inst.set_real(&ins, &measurement(k)).map_err(|e| fail(e.to_string()))?;
        let t0 = Instant::now();
        inst.do_step(k as f64 * 0.01, 0.01, true).map_err(|e| fail(e.to_string()))?;
        in_do_step += t0.elapsed().as_secs_f64();
        inst.get_real(&outs, &mut y).map_err(|e| fail(e.to_string()))?;
    }
    let total = start.elapsed().as_secs_f64();
    std::hint::black_box(y);
    Ok(Timing {
        name: name.into(),
        steps,
        ns_per_step: total / steps as f64 * 1e9,
        ns_per_do_step: in_do_step / steps as f64 * 1e9,
    })
}

fn time_in_process(steps: u64) -> Timing {
    let mut c = BalanceController::new(&ControllerParams::default()).expect("the paper's configuration builds");
    let mut in_do_step = 0.0;
    let start = Instant::now();
    for k in 0..steps {
        let [a, b, z] = measurement(k);
        c.set_measurement(StateMeasurement::new(a, b, z)).expect("finite");
        let t0 = Instant::now();
        c.do_step(k as f64 * 0.01, 0.01).expect("valid step");
        in_do_step += t0.elapsed().as_secs_f64();
        std::hint::black_box(c.outputs());
    }
    let total = start.elapsed().as_secs_f64();
    Timing {
        name: "in-process BalanceController".into(),
        steps,
        ns_per_step: total / steps as f64 * 1e9,
        ns_per_do_step: in_do_step / steps as f64 * 1e9,
    }
}

/// The cost of one communication step of the BalanceController FMU in
/// steady-state-KF mode, from a Rust master (the `fmi` crate), beside the
/// PassThrough FMU and the in-process controller.
pub fn fmu_step(controller: &Path, pass_through: &Path, steps: u64) -> Result<FmuStepBench, CommandError> {
    // Interleave two rounds so that load on a shared machine hits all alike;
    // keep each loop's faster round.
    let mut best: Vec<Timing> = Vec::new();
    for _ in 0..2 {
        let round = [
            time_fmu(controller, "BalanceController FMU (steady-state KF)", steps)?,
            time_fmu(pass_through, "PassThrough FMU (peer)", steps)?,
            time_in_process(steps),
        ];
        if best.is_empty() {
            best = round.to_vec();
        } else {
            for (b, r) in best.iter_mut().zip(round) {
                if r.ns_per_step < b.ns_per_step {
                    *b = r;
                }
            }
        }
    }
    let ratio = best[0].ns_per_step / best[1].ns_per_step;
    Ok(FmuStepBench { timings: best, ratio_to_pass_through: ratio })
}

impl Report for FmuStepBench {
    fn table(&self) -> String {
        let mut out = format!("{:<42} {:>10} {:>14} {:>16}\n", "loop", "steps", "ns/step", "ns/doStep");
        for t in &self.timings {
            out.push_str(&format!(
                "{:<42} {:>10} {:>14.0} {:>16.0}\n",
                t.name, t.steps, t.ns_per_step, t.ns_per_do_step
            ));
        }
        out.push_str(&format!("BalanceController / PassThrough, whole step: {:.2}x\n", self.ratio_to_pass_through));
        out
    }
}

/// One real-time-factor measurement.
#[derive(Debug, Clone, Serialize)]
pub struct RealTime {
    pub name: String,
    pub simulated_s: f64,
    pub wall_s: f64,
    pub real_time_factor: f64,
    pub us_per_physics_step: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct RtfBench {
    pub runs: Vec<RealTime>,
}

impl Report for RtfBench {
    fn table(&self) -> String {
        let mut out = format!("{:<58} {:>10} {:>9} {:>8} {:>10}\n", "run", "sim_s", "wall_s", "RTF", "us/step");
        for r in &self.runs {
            out.push_str(&format!(
                "{:<58} {:>10.1} {:>9.4} {:>8.0} {:>10.2}\n",
                r.name, r.simulated_s, r.wall_s, r.real_time_factor, r.us_per_physics_step
            ));
        }
        out
    }
}

fn best_of<F: FnMut() -> Result<(), CommandError>>(rounds: usize, mut f: F) -> Result<f64, CommandError> {
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let t0 = Instant::now();
        f()?;
        best = best.min(t0.elapsed().as_secs_f64());
    }
    Ok(best)
}

/// One trial of a balance variant in process, no recording, best of
/// `rounds`.
fn balance_rtf(
    name: &str,
    seed: u64,
    experiment: &BalanceExperiment,
    variant: &Variant,
    rounds: usize,
) -> Result<RealTime, CommandError> {
    let trial = BalanceTrial { experiment, variant, trial: Trial::new(seed, 0) };
    let wall = best_of(rounds, || {
        let c = BalanceController::new(&variant.controller_params()).map_err(|e| CommandError::because(name, e))?;
        run_trial(&trial, &mut InProcessUnit(c), None).map_err(|e| CommandError::because(name, e))?;
        Ok(())
    })?;
    let duration = experiment.duration_s;
    Ok(RealTime {
        name: name.into(),
        simulated_s: duration,
        wall_s: wall,
        real_time_factor: duration / wall,
        us_per_physics_step: wall / (duration / variant.dt_s()) * 1e6,
    })
}

/// The balance experiment of the scenario `file` and its variant `name`.
fn balance_variant(dir: &Path, file: &str, name: &str) -> Result<(u64, BalanceExperiment, Variant), CommandError> {
    let s = crate::scenario::load(&dir.join(file))?;
    let Experiment::Balance(b) = s.experiment else {
        return Err(CommandError::Usage(format!("{file} is not a balance scenario")));
    };
    let v = b.variants.get(name).ok_or_else(|| CommandError::Usage(format!("{file} has no variant `{name}`")))?.clone();
    Ok((s.seed, b, v))
}

/// Real-time factors of one `bear_balance` trial (100 s at 1 ms, the KF
/// variant, no recording) and of `impact_at_0deg`, beside the same balance
/// loop on the analytic nonlinear plant at the same 1 ms step (the peer:
/// everything but the physics engine).
pub fn rtf(scenarios_dir: &Path, rounds: usize) -> Result<RtfBench, CommandError> {
    let (seed, bear, v) = balance_variant(scenarios_dir, "bear_balance.toml", "rapier_kf")?;
    let mut analytic = v.clone();
    analytic.truth = Truth::Nonlinear(*v.truth.pendulum());
    let (struck_seed, struck, imu_kf) = balance_variant(scenarios_dir, "bear_impact.toml", "imu_kf")?;
    let mut runs = vec![
        balance_rtf("bear_balance rapier_kf (Rapier BEAR, 1 ms)", seed, &bear, &v, rounds)?,
        balance_rtf("peer: the same loop on the analytic pendulum (1 ms)", seed, &bear, &analytic, rounds)?,
        // The BEAR measuring itself with its body IMU: the strapdown and the
        // error model every step on top of the physics.
        balance_rtf("bear_impact imu_kf (Rapier BEAR + body IMU, 1 ms)", struck_seed, &struck, &imu_kf, rounds)?,
    ];
    let impact = crate::scenario::load(&scenarios_dir.join("impact_at_0deg.toml"))?;
    let Experiment::PendulumRig(rig) = &impact.experiment else {
        return Err(CommandError::Usage("impact_at_0deg.toml is not a pendulum_rig scenario".into()));
    };
    let wall = best_of(rounds, || {
        cosim::experiments::rig::run(rig, Trial::new(impact.seed, 0), None)
            .map_err(|e| CommandError::because("impact_at_0deg", e))?;
        Ok(())
    })?;
    runs.push(RealTime {
        name: "impact_at_0deg (Rapier rig, 1 ms)".into(),
        simulated_s: rig.duration_s,
        wall_s: wall,
        real_time_factor: rig.duration_s / wall,
        us_per_physics_step: wall / (rig.duration_s / rig.params.dt_s) * 1e6,
    });
    Ok(RtfBench { runs })
}

/// Emulating a static IMU recording: `hours` at `rate_hz`, gyros and
/// accelerometers, with a preset's full error model, against the same loop
/// with the ideal preset (the peer: the loop's own cost).
pub fn imu(hours: f64, rate_hz: f64) -> Result<RtfBench, CommandError> {
    use models::sensors::imu::Preset;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    let n = (hours * 3600.0 * rate_hz).round() as u64;
    let dt = 1.0 / rate_hz;
    let mut runs = Vec::new();
    for preset in [Preset::XsensMti, Preset::Ideal] {
        let e = preset.errors();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (mut g, mut a) = (e.gyro.start(&mut rng), e.accel.start(&mut rng));
        let gravity = [0.0, 0.0, models::STANDARD_GRAVITY_M_PER_S2];
        let t0 = Instant::now();
        let mut sum = 0.0;
        for k in 0..n {
            let t = k as f64 * dt;
            let w = e.gyro.sample(&mut g, [0.0; 3], gravity, t, dt, &mut rng);
            let f = e.accel.sample(&mut a, gravity, gravity, t, dt, &mut rng);
            sum += w[0] + f[2];
        }
        let wall = t0.elapsed().as_secs_f64();
        std::hint::black_box(sum);
        runs.push(RealTime {
            name: format!("{} IMU, {hours} h static at {rate_hz} Hz ({n} samples × 6 axes)", preset.name()),
            simulated_s: hours * 3600.0,
            wall_s: wall,
            real_time_factor: hours * 3600.0 / wall,
            us_per_physics_step: wall / n as f64 * 1e6,
        });
    }
    Ok(RtfBench { runs })
}

/// `testbed bench allan`: our overlapping Allan deviation against
/// allantools' on the same series, in one invocation.
#[derive(Debug, Clone, Serialize)]
pub struct AllanBench {
    pub samples: usize,
    pub rate_hz: f64,
    pub rounds: usize,
    pub ours_best_s: f64,
    pub ours_median_s: f64,
    /// `analysis::allan::identify` on the curve (no peer; for the record).
    pub identify_best_s: f64,
    pub peer: String,
    pub peer_best_s: f64,
    pub peer_median_s: f64,
    /// Peer's best over ours.
    pub speedup: f64,
    /// The largest relative difference between the two deviations, and
    /// whether the taus are the same.
    pub max_relative_difference: f64,
    pub same_taus: bool,
}

impl Report for AllanBench {
    fn table(&self) -> String {
        format!(
            "overlapping ADEV at octave taus, {} samples at {} Hz, {} rounds\n\
             {:<44} {:>10} {:>10}\n{:<44} {:>10.4} {:>10.4}\n{:<44} {:>10.4} {:>10.4}\n\
             speed-up (peer best / ours best): {:.1}×\n\
             values: max relative difference {:.2e}, taus {}\n\
             identify (the fit, no peer): {:.3} s\n",
            self.samples,
            self.rate_hz,
            self.rounds,
            "",
            "best_s",
            "median_s",
            "ours: analysis::allan::oadev",
            self.ours_best_s,
            self.ours_median_s,
            format!("peer: {}", self.peer),
            self.peer_best_s,
            self.peer_median_s,
            self.speedup,
            self.max_relative_difference,
            if self.same_taus { "identical" } else { "DIFFER" },
            self.identify_best_s
        )
    }
}

/// Times `analysis::allan::oadev` on `samples` of an emulated xsens-mti gyro
/// (white noise, bias instability, random walk: the shape the tool meets),
/// then runs `bench/peers/allantools_oadev.py` with `python` on the same
/// series and compares times and values.
pub fn allan(samples: usize, rounds: usize, python: &Path) -> Result<AllanBench, CommandError> {
    use analysis::allan::{self, IdentifyOptions};
    use models::sensors::imu::Preset;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;
    let rate_hz = 100.0;
    let dt = 1.0 / rate_hz;
    let e = Preset::XsensMti.errors();
    let mut rng = ChaCha8Rng::seed_from_u64(2008);
    let mut g = e.gyro.start(&mut rng);
    let y: Vec<f64> = (0..samples)
        .map(|k| {
            e.gyro.sample(&mut g, [0.0; 3], [0.0, 0.0, models::STANDARD_GRAVITY_M_PER_S2], k as f64 * dt, dt, &mut rng)
                [0]
            .to_degrees()
        })
        .collect();
    let mut times = Vec::with_capacity(rounds);
    let mut curve = allan::oadev(&y, rate_hz);
    for _ in 0..rounds {
        let t0 = Instant::now();
        curve = std::hint::black_box(allan::oadev(std::hint::black_box(&y), rate_hz));
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let identify_best_s = best_of(3, || {
        std::hint::black_box(allan::identify(&curve, &IdentifyOptions::default()));
        Ok(())
    })?;
    let series = std::env::temp_dir().join(format!("testbed-bench-allan-{}.f64", std::process::id()));
    let bytes: Vec<u8> = y.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(&series, bytes).map_err(|e| CommandError::run(format!("cannot write {}: {e}", series.display())))?;
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../bench/peers/allantools_oadev.py");
    let out = std::process::Command::new(python)
        .arg(&script)
        .arg(&series)
        .arg(rate_hz.to_string())
        .arg(rounds.to_string())
        .output();
    let _ = std::fs::remove_file(&series);
    let out = out.map_err(|e| {
        CommandError::run(format!("cannot run the peer with {}: {e}; run bin/setup to create .venv", python.display()))
    })?;
    if !out.status.success() {
        return Err(CommandError::run(format!(
            "the peer {} failed: {}; run bin/setup to install allantools",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    let peer: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| CommandError::run(format!("the peer printed no JSON ({e})")))?;
    let list = |k: &str| -> Vec<f64> {
        peer[k].as_array().map(|a| a.iter().filter_map(|v| v.as_f64()).collect()).unwrap_or_default()
    };
    let (peer_taus, peer_adev) = (list("taus_s"), list("adev"));
    let same_taus = peer_taus.len() == curve.taus_s.len()
        && peer_taus.iter().zip(&curve.taus_s).all(|(a, b)| (a - b).abs() <= 1e-12 * b.abs());
    let max_relative_difference = if peer_adev.len() == curve.adev.len() {
        peer_adev.iter().zip(&curve.adev).map(|(p, o)| (p - o).abs() / p.abs()).fold(0.0, f64::max)
    } else {
        f64::INFINITY
    };
    let peer_best_s = peer["best_s"].as_f64().unwrap_or(f64::NAN);
    let ours_best_s = times[0];
    Ok(AllanBench {
        samples,
        rate_hz,
        rounds,
        ours_best_s,
        ours_median_s: times[times.len() / 2],
        identify_best_s,
        peer: format!(
            "allantools {} oadev (numpy {})",
            peer["allantools"].as_str().unwrap_or("?"),
            peer["numpy"].as_str().unwrap_or("?")
        ),
        peer_best_s,
        peer_median_s: peer["median_s"].as_f64().unwrap_or(f64::NAN),
        speedup: peer_best_s / ours_best_s,
        max_relative_difference,
        same_taus,
    })
}
