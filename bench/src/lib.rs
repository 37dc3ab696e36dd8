//! `bench`: the benchmark harness. Speed figures measured side by side in
//! one invocation, so that the ratios hold on a shared, noisy machine; the
//! Python peers it runs live beside it, in `bench/peers/`.
//!
//! It uses the `testbed` library only for what users' commands also use:
//! scenarios, reports, the FMU build, `testbed run` and `testbed allan`.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::time::Instant;

use controllers::{BalanceController, ControllerParams, StateMeasurement};
use cosim::experiments::balance::{BalanceExperiment, BalanceTrial, Truth, Variant, run_trial};
use cosim::unit::fmu::ControllerFmu;
use cosim::{ControllerUnit, Experiment, InProcessUnit, Trial};
use models::balance::{BalancePlant, BearPlant};
use serde::Serialize;

use testbed::commands::CommandError;
use testbed::output::Report;

mod fdi;
mod mpc;
mod nav;
pub use fdi::{FdiBench, FdiBenchArgs, FdiTiming, fdi};
pub use mpc::{HorizonBench, MpcBench, MpcBenchArgs, TickTimes, mpc};
pub use nav::{NavBench, NavTiming, nav};

/// Why a Python peer gave no result.
#[derive(Debug)]
pub(crate) enum PeerError {
    /// The interpreter could not be started (no .venv, a wrong --python).
    NotStarted(String),
    /// It ran and failed, or printed no JSON.
    Failed(String),
}

impl From<PeerError> for CommandError {
    fn from(e: PeerError) -> Self {
        match e {
            PeerError::NotStarted(m) | PeerError::Failed(m) => CommandError::run(m),
        }
    }
}

/// Runs the peer `bench/peers/<script>` with `python` and `args`, and
/// returns the JSON value it prints. `needs` names what bin/setup installs
/// for it, for the message when it fails.
pub(crate) fn run_python_peer(
    python: &Path,
    script: &str,
    args: &[&OsStr],
    needs: &str,
) -> Result<serde_json::Value, PeerError> {
    let script = peers_dir().join(script);
    let out = std::process::Command::new(python).arg(&script).args(args).output().map_err(|e| {
        PeerError::NotStarted(format!(
            "cannot run the peer with {}: {e}; run bin/setup to create .venv",
            python.display()
        ))
    })?;
    if !out.status.success() {
        return Err(PeerError::Failed(format!(
            "the peer {} failed: {}; run bin/setup to install {needs}",
            script.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    serde_json::from_slice(&out.stdout).map_err(|e| PeerError::Failed(format!("the peer printed no JSON ({e})")))
}

/// `bench/peers/`, where the Python peers live.
fn peers_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("peers")
}

/// The `testbed` binary beside this one (bin/bench builds both), whose
/// commands some benchmarks time as a user runs them.
fn testbed_exe() -> Result<PathBuf, CommandError> {
    let bench = std::env::current_exe().map_err(|e| CommandError::run(format!("cannot find the bench binary: {e}")))?;
    let exe = bench.with_file_name(format!("testbed{}", std::env::consts::EXE_SUFFIX));
    if !exe.is_file() {
        return Err(CommandError::run(format!(
            "{}: no testbed binary beside bench to time; build it with `cargo build --release -p testbed` (bin/bench does)",
            exe.display()
        )));
    }
    Ok(exe)
}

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
fn time_fmu(path: &Path, name: &str, steps: u64) -> Result<Timing, CommandError> {
    let fail = |e: cosim::UnitError| CommandError::run(format!("{}: {e}", path.display()));
    let fmu = ControllerFmu::load(path).map_err(fail)?;
    let params = ControllerParams::default();
    let (mut total, mut in_do_step, mut done) = (0.0, 0.0, 0);
    while done < steps {
        let n = STEPS_PER_INSTANCE.min(steps - done);
        let mut unit = fmu.instantiate("bench", &params, &[]).map_err(fail)?;
        let start = Instant::now();
        for k in 0..n {
            let [a, b, z] = measurement(k);
            unit.set_measurement(&StateMeasurement::new(a, b, z)).map_err(fail)?;
            let t0 = Instant::now();
            unit.do_step(k as f64 * 0.01, 0.01).map_err(fail)?;
            in_do_step += t0.elapsed().as_secs_f64();
            std::hint::black_box(unit.outputs().map_err(fail)?);
        }
        total += start.elapsed().as_secs_f64();
        done += n;
    }
    Ok(Timing {
        name: name.into(),
        steps,
        ns_per_step: total / steps as f64 * 1e9,
        ns_per_do_step: in_do_step / steps as f64 * 1e9,
    })
}

fn time_in_process(steps: u64) -> Timing {
    let (mut total, mut in_do_step, mut done) = (0.0, 0.0, 0);
    while done < steps {
        let n = STEPS_PER_INSTANCE.min(steps - done);
        let mut c = BalanceController::new(&ControllerParams::default()).expect("the paper's configuration builds");
        let start = Instant::now();
        for k in 0..n {
            let [a, b, z] = measurement(k);
            c.set_measurement(StateMeasurement::new(a, b, z)).expect("finite");
            let t0 = Instant::now();
            c.do_step(k as f64 * 0.01, 0.01).expect("valid step");
            in_do_step += t0.elapsed().as_secs_f64();
            std::hint::black_box(c.outputs());
        }
        total += start.elapsed().as_secs_f64();
        done += n;
    }
    Timing {
        name: "in-process BalanceController".into(),
        steps,
        ns_per_step: total / steps as f64 * 1e9,
        ns_per_do_step: in_do_step / steps as f64 * 1e9,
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
            time_fmu(controller, "BalanceController FMU (steady-state KF)", steps)?,
            time_fmu(pass_through, "PassThrough FMU (peer)", steps)?,
            time_in_process(steps),
        ];
        if let Some(path) = foreign {
            let name =
                path.file_name().map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
            round.push(time_fmu(path, &format!("{name} (--foreign)"), steps)?);
        }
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

impl RealTime {
    fn new(name: &str, simulated_s: f64, dt_s: f64, wall_s: f64) -> Self {
        Self {
            name: name.into(),
            simulated_s,
            wall_s,
            real_time_factor: simulated_s / wall_s,
            us_per_physics_step: wall_s / (simulated_s / dt_s).round() * 1e6,
        }
    }
}

/// One loop's time per physics step over another's, both from the same
/// invocation.
#[derive(Debug, Clone, Serialize)]
pub struct StepRatio {
    pub loop_name: String,
    pub peer: String,
    /// Best over best.
    pub ratio: f64,
    /// The two loops' ratio within each round (run one after the other, so
    /// under the same load): its median, smallest and largest.
    pub median_of_rounds: f64,
    pub range_of_rounds: [f64; 2],
    /// The figure the ratio must stay under, where there is one.
    pub target: Option<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct RtfBench {
    /// Interleaved rounds; each loop's fastest counts.
    pub rounds: usize,
    pub runs: Vec<RealTime>,
    pub ratios: Vec<StepRatio>,
    /// The MuJoCo peer: its version, or why it did not run.
    pub mujoco_peer: String,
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
        out.push_str(&format!("\nper-step ratios, best over best of {} interleaved rounds:\n", self.rounds));
        for r in &self.ratios {
            let target = match r.target {
                Some(t) => format!("  (target ≤ {t}: {})", if r.ratio <= t { "met" } else { "NOT met" }),
                None => String::new(),
            };
            out.push_str(&format!(
                "  {} / {}: {:.3}, per round median {:.3} (range {:.3}–{:.3}){target}\n",
                r.loop_name, r.peer, r.ratio, r.median_of_rounds, r.range_of_rounds[0], r.range_of_rounds[1]
            ));
        }
        out.push_str(&format!("MuJoCo peer: {}\n", self.mujoco_peer));
        out
    }
}

/// `bench imu`: emulated recordings' real-time factors.
#[derive(Debug, Clone, Serialize)]
pub struct ImuBench {
    pub runs: Vec<RealTime>,
}

impl Report for ImuBench {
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

/// One trial of a balance variant in process, no recording; wall time.
fn balance_once(name: &str, seed: u64, experiment: &BalanceExperiment, variant: &Variant) -> Result<f64, CommandError> {
    let trial = BalanceTrial { experiment, variant, trial: Trial::new(seed, 0) };
    let t0 = Instant::now();
    let c = BalanceController::new(&variant.controller_params()).map_err(|e| CommandError::because(name, e))?;
    run_trial(&trial, &mut InProcessUnit(c), None).map_err(|e| CommandError::because(name, e))?;
    Ok(t0.elapsed().as_secs_f64())
}

/// The floor under a Rapier balance variant: its plant, from the same
/// constructor (the same chain, colliders and strikes, the same integration
/// parameters), stepped as many times with a constant command and nothing
/// else: no sensor, estimator, controller, engine or recorder.
fn rapier_floor_once(name: &str, duration_s: f64, variant: &Variant) -> Result<f64, CommandError> {
    let Truth::Rapier { bear, .. } = &variant.truth else {
        return Err(CommandError::Usage(format!("{name}: the floor needs a Rapier variant")));
    };
    let steps = (duration_s / variant.dt_s()).round() as u64;
    let t0 = Instant::now();
    let mut plant = BearPlant::new(bear.clone(), variant.initial_state).map_err(|e| CommandError::because(name, e))?;
    for _ in 0..steps {
        plant.step(0.0);
    }
    std::hint::black_box(plant.state());
    Ok(t0.elapsed().as_secs_f64())
}

/// One run of `bench/peers/bear_mujoco.py`: the BEAR chain of `variant` in
/// MuJoCo for `duration_s`: the best of its two inner rounds, and its
/// version.
fn mujoco_once(python: &Path, duration_s: f64, variant: &Variant) -> Result<(f64, String), PeerError> {
    let Truth::Rapier { bear, .. } = &variant.truth else {
        return Err(PeerError::Failed("the MuJoCo peer needs a Rapier variant".into()));
    };
    let p = &bear.pendulum;
    let flags = [
        ("--duration-s", duration_s),
        ("--rounds", 2.0),
        ("--dt-s", p.dt_s),
        ("--u-m-per-s", 0.0),
        ("--x-cm-0-m", variant.initial_state.x_cm_m - variant.initial_state.x_zmp_m),
        ("--mass-kg", p.mass_kg),
        ("--base-mass-kg", bear.base_mass_kg),
        ("--link-length-m", p.link_length_m),
        ("--gravity-m-per-s2", p.gravity_m_per_s2),
    ];
    let args: Vec<std::ffi::OsString> =
        flags.iter().flat_map(|(k, v)| [OsStr::new(k).to_os_string(), v.to_string().into()]).collect();
    let args: Vec<&OsStr> = args.iter().map(|a| a.as_os_str()).collect();
    let out = run_python_peer(python, "bear_mujoco.py", &args, "mujoco")?;
    let best = out["best_s"].as_f64().ok_or_else(|| PeerError::Failed("the MuJoCo peer printed no best_s".into()))?;
    Ok((
        best,
        format!("mujoco {} ({})", out["mujoco"].as_str().unwrap_or("?"), out["integrator"].as_str().unwrap_or("?")),
    ))
}

/// The balance experiment of the scenario `file` and its variant `name`.
fn balance_variant(dir: &Path, file: &str, name: &str) -> Result<(u64, BalanceExperiment, Variant), CommandError> {
    let s = testbed::scenario::load(&dir.join(file))?;
    let Experiment::Balance(b) = s.experiment else {
        return Err(CommandError::Usage(format!("{file} is not a balance scenario")));
    };
    let v = b.variants.get(name).ok_or_else(|| CommandError::Usage(format!("{file} has no variant `{name}`")))?.clone();
    Ok((s.seed, b, v))
}

/// What `bench rtf` is told.
#[derive(Debug, Clone)]
pub struct RtfBenchArgs {
    /// Folder holding bear_balance.toml, bear_impact.toml and impact_at_0deg.toml.
    pub scenarios: std::path::PathBuf,
    pub rounds: usize,
    /// The Python with mujoco that runs `bench/peers/bear_mujoco.py`.
    pub python: std::path::PathBuf,
    /// Fail when the MuJoCo peer cannot be started; else it is left out.
    pub require_peer: bool,
}

/// How much our loop on a Rapier balance variant costs over its floor.
const FLOOR_TARGET: f64 = 1.2;

/// Real-time factors of one `bear_balance` trial (100 s at 1 ms, the KF
/// variant, no recording), one `bear_impact` trial (the body IMU), and
/// `impact_at_0deg`, beside their peers: the same balance loop on the
/// analytic nonlinear pendulum (everything but the physics engine), the
/// Rapier floor under each BEAR loop (its plant alone), and the BEAR chain
/// in MuJoCo. Every loop runs once per round, the rounds interleaved, so
/// that load on a shared machine hits all alike; each keeps its fastest.
pub fn rtf(args: &RtfBenchArgs) -> Result<RtfBench, CommandError> {
    let dir = args.scenarios.as_path();
    let (seed, bear, v) = balance_variant(dir, "bear_balance.toml", "rapier_kf")?;
    let mut analytic = v.clone();
    analytic.truth = Truth::Nonlinear(*v.truth.pendulum());
    let (struck_seed, struck, imu_kf) = balance_variant(dir, "bear_impact.toml", "imu_kf")?;
    let impact = testbed::scenario::load(&dir.join("impact_at_0deg.toml"))?;
    let Experiment::PendulumRig(rig) = &impact.experiment else {
        return Err(CommandError::Usage("impact_at_0deg.toml is not a pendulum_rig scenario".into()));
    };
    const BALANCE: &str = "bear_balance rapier_kf (Rapier BEAR, 1 ms)";
    const BALANCE_FLOOR: &str = "floor: bear_balance's plant alone, constant command";
    const ANALYTIC: &str = "peer: the same loop on the analytic pendulum (1 ms)";
    const IMPACT: &str = "bear_impact imu_kf (Rapier BEAR + body IMU, 1 ms)";
    const IMPACT_FLOOR: &str = "floor: bear_impact's plant alone (strike), constant command";
    const MUJOCO: &str = "peer: the BEAR chain in MuJoCo, constant command";
    const RIG: &str = "impact_at_0deg (Rapier rig, 1 ms)";
    // Each round's wall time of every loop, in the order of the names.
    let names = [BALANCE, BALANCE_FLOOR, ANALYTIC, IMPACT, IMPACT_FLOOR, RIG, MUJOCO];
    let mut rounds: Vec<[f64; 7]> = Vec::with_capacity(args.rounds);
    let mut mujoco_peer: Option<Result<String, String>> = None;
    for _ in 0..args.rounds {
        let mut times = [
            balance_once(BALANCE, seed, &bear, &v)?,
            rapier_floor_once(BALANCE_FLOOR, bear.duration_s, &v)?,
            balance_once(ANALYTIC, seed, &bear, &analytic)?,
            balance_once(IMPACT, struck_seed, &struck, &imu_kf)?,
            rapier_floor_once(IMPACT_FLOOR, struck.duration_s, &imu_kf)?,
            {
                let t0 = Instant::now();
                cosim::experiments::rig::run(rig, Trial::new(impact.seed, 0), None)
                    .map_err(|e| CommandError::because("impact_at_0deg", e))?;
                t0.elapsed().as_secs_f64()
            },
            f64::NAN,
        ];
        if !matches!(mujoco_peer, Some(Err(_))) {
            match mujoco_once(&args.python, bear.duration_s, &v) {
                Ok((t, name)) => {
                    times[6] = t;
                    mujoco_peer = Some(Ok(name));
                }
                Err(PeerError::NotStarted(why)) if !args.require_peer => {
                    mujoco_peer = Some(Err(format!("not run: {why} (with --peer this is an error)")));
                }
                Err(e) => return Err(e.into()),
            }
        }
        rounds.push(times);
    }
    let best = |i: usize| rounds.iter().map(|r| r[i]).fold(f64::INFINITY, f64::min);
    let dt = v.dt_s();
    let mut runs = vec![
        RealTime::new(BALANCE, bear.duration_s, dt, best(0)),
        RealTime::new(BALANCE_FLOOR, bear.duration_s, dt, best(1)),
        RealTime::new(ANALYTIC, bear.duration_s, dt, best(2)),
        RealTime::new(IMPACT, struck.duration_s, imu_kf.dt_s(), best(3)),
        RealTime::new(IMPACT_FLOOR, struck.duration_s, imu_kf.dt_s(), best(4)),
        RealTime::new(RIG, rig.duration_s, rig.params.dt_s, best(5)),
    ];
    // Physics steps of each loop, in the order of the names (MuJoCo runs
    // bear_balance's).
    let (balance_steps, struck_steps) = ((bear.duration_s / dt).round(), (struck.duration_s / imu_kf.dt_s()).round());
    let steps = [
        balance_steps,
        balance_steps,
        balance_steps,
        struck_steps,
        struck_steps,
        (rig.duration_s / rig.params.dt_s).round(),
        balance_steps,
    ];
    let ratio = |a: usize, b: usize, target: Option<f64>| {
        let mut per_round: Vec<f64> = rounds.iter().map(|r| (r[a] / steps[a]) / (r[b] / steps[b])).collect();
        per_round.sort_by(f64::total_cmp);
        StepRatio {
            loop_name: names[a].into(),
            peer: names[b].into(),
            ratio: (best(a) / steps[a]) / (best(b) / steps[b]),
            median_of_rounds: {
                let n = per_round.len();
                (per_round[(n - 1) / 2] + per_round[n / 2]) / 2.0
            },
            range_of_rounds: [per_round[0], per_round[per_round.len() - 1]],
            target,
        }
    };
    let mut ratios = vec![ratio(0, 1, Some(FLOOR_TARGET)), ratio(3, 4, Some(FLOOR_TARGET))];
    let mujoco_peer = match mujoco_peer {
        Some(Ok(name)) => {
            runs.push(RealTime::new(MUJOCO, bear.duration_s, dt, best(6)));
            ratios.push(ratio(0, 6, None));
            ratios.push(ratio(1, 6, None));
            name
        }
        Some(Err(why)) => why,
        None => "not run".into(),
    };
    Ok(RtfBench { rounds: args.rounds, runs, ratios, mujoco_peer })
}

/// Emulating a static IMU recording: `hours` at `rate_hz`, gyros and
/// accelerometers, with a preset's full error model, against the same loop
/// with the ideal preset (the peer: the loop's own cost).
pub fn imu(hours: f64, rate_hz: f64) -> Result<ImuBench, CommandError> {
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
    Ok(ImuBench { runs })
}

/// `bench allan`: our overlapping Allan deviation against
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
    /// The whole `testbed allan` process on a written CSV, against the
    /// warm Python peer; `None` with `--csv-rows 0`.
    pub end_to_end: Option<AllanEndToEnd>,
}

/// `testbed allan FILE --column C --rate R --json` as a whole process (read,
/// oadev, the identification fit with its intervals, the plot and
/// allan.json written) against `pandas.read_csv` + `allantools.oadev` in a
/// warm Python session (`bench/peers/allantools_csv.py`), on the same file,
/// in interleaved rounds.
#[derive(Debug, Clone, Serialize)]
pub struct AllanEndToEnd {
    pub rows: usize,
    pub csv_bytes: u64,
    /// Our command, as timed.
    pub command: String,
    pub rounds: usize,
    pub ours_best_s: f64,
    pub ours_median_s: f64,
    pub peer: String,
    pub peer_best_s: f64,
    pub peer_median_s: f64,
    /// Peer's best over ours', and peer's median over ours'.
    pub ratio_best: f64,
    pub ratio_median: f64,
    /// Our allan.json's deviations against the peer's last round.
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
        ) + &self.end_to_end.as_ref().map_or(String::new(), |e| {
            format!(
                "\nend to end, {} rows ({} bytes), {} interleaved rounds\n\
                 {:<44} {:>10} {:>10}\n{:<44} {:>10.4} {:>10.4}\n{:<44} {:>10.4} {:>10.4}\n\
                 peer: {}\n\
                 peer / ours: {:.2}× (best), {:.2}× (median)\n\
                 values: max relative difference {:.2e}, taus {}\n",
                e.rows,
                e.csv_bytes,
                e.rounds,
                "",
                "best_s",
                "median_s",
                "ours: testbed allan, whole process",
                e.ours_best_s,
                e.ours_median_s,
                "peer: pandas + allantools, warm session",
                e.peer_best_s,
                e.peer_median_s,
                e.peer,
                e.ratio_best,
                e.ratio_median,
                e.max_relative_difference,
                if e.same_taus { "identical" } else { "DIFFER" },
            )
        })
    }
}

/// The middle value, or the middle two's mean for an even count.
fn median_s(times: &[f64]) -> f64 {
    let mut t = times.to_vec();
    t.sort_by(f64::total_cmp);
    let n = t.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        t[n / 2]
    } else {
        0.5 * (t[n / 2 - 1] + t[n / 2])
    }
}

/// Ours and the peer's deviations compared: largest relative difference,
/// and whether the taus agree.
fn compare_adev(ours_taus: &[f64], ours: &[f64], peer_taus: &[f64], peer: &[f64]) -> (f64, bool) {
    let same_taus = peer_taus.len() == ours_taus.len()
        && peer_taus.iter().zip(ours_taus).all(|(a, b)| (a - b).abs() <= 1e-12 * b.abs());
    let max = if peer.len() == ours.len() {
        peer.iter().zip(ours).map(|(p, o)| (p - o).abs() / p.abs()).fold(0.0, f64::max)
    } else {
        f64::INFINITY
    };
    (max, same_taus)
}

/// See [`AllanEndToEnd`]. The peer writes the CSV (numpy's `%.17g`, the
/// file BENCHMARKS.md's command makes) and stays up between rounds; each
/// round runs our process once, then asks the peer for one of its own.
fn allan_end_to_end(rows: usize, rounds: usize, python: &Path) -> Result<AllanEndToEnd, CommandError> {
    use std::io::{BufRead, BufReader, Write};
    use std::process::{Command, Stdio};
    let dir = std::env::temp_dir().join(format!("testbed-bench-allan-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| CommandError::run(format!("cannot create {}: {e}", dir.display())))?;
    let (csv, out) = (dir.join("allan.csv"), dir.join("allan"));
    let (column, rate) = ("gyro_x_deg_per_s", "100");
    let script = peers_dir().join("allantools_csv.py");
    let result = (|| {
        let exe = testbed_exe()?;
        let mut peer = Command::new(python)
            .arg(&script)
            .args([csv.as_os_str(), OsStr::new(column), OsStr::new(rate), OsStr::new(&rows.to_string())])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| {
                PeerError::NotStarted(format!(
                    "cannot run the peer with {}: {e}; run bin/setup to create .venv",
                    python.display()
                ))
            })?;
        let mut stdin = peer.stdin.take().expect("piped");
        let mut lines = BufReader::new(peer.stdout.take().expect("piped")).lines();
        let mut stderr = peer.stderr.take().expect("piped");
        let mut answer = |what: &str| -> Result<serde_json::Value, PeerError> {
            let line = lines.next().and_then(Result::ok).unwrap_or_default();
            serde_json::from_str(&line).map_err(|_| {
                let mut text = String::new();
                let _ = std::io::Read::read_to_string(&mut stderr, &mut text);
                PeerError::Failed(format!(
                    "the peer {} gave no {what}: {}; run bin/setup to install pandas and allantools",
                    script.display(),
                    text.trim()
                ))
            })
        };
        let hello = answer("start-up line")?;
        let args: Vec<&OsStr> = vec![
            OsStr::new("allan"),
            csv.as_os_str(),
            OsStr::new("--column"),
            OsStr::new(column),
            OsStr::new("--rate"),
            OsStr::new(rate),
            OsStr::new("--json"),
            OsStr::new("--out"),
            out.as_os_str(),
            OsStr::new("--overwrite"),
        ];
        let ours_once = || -> Result<f64, CommandError> {
            let t0 = Instant::now();
            let o = Command::new(&exe).args(&args).stdout(Stdio::null()).stderr(Stdio::piped()).output();
            let elapsed = t0.elapsed().as_secs_f64();
            match o {
                Ok(o) if o.status.success() => Ok(elapsed),
                Ok(o) => {
                    Err(CommandError::run(format!("testbed allan failed: {}", String::from_utf8_lossy(&o.stderr))))
                }
                Err(e) => Err(CommandError::run(format!("cannot run {}: {e}", exe.display()))),
            }
        };
        // Both read the file once before timing, so each round finds it cached.
        ours_once()?;
        let (mut ours, mut theirs, mut last) = (Vec::new(), Vec::new(), serde_json::Value::Null);
        for _ in 0..rounds {
            ours.push(ours_once()?);
            writeln!(stdin, "go").map_err(|e| PeerError::Failed(format!("the peer stopped: {e}")))?;
            last = answer("round")?;
            theirs.push(last["s"].as_f64().unwrap_or(f64::NAN));
        }
        drop(stdin);
        let _ = peer.wait();
        let report: serde_json::Value = std::fs::read_to_string(out.join("allan.json"))
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        let list = |v: &serde_json::Value, k: &str| -> Vec<f64> {
            v[k].as_array().map(|a| a.iter().filter_map(|x| x.as_f64()).collect()).unwrap_or_default()
        };
        let (max_relative_difference, same_taus) = compare_adev(
            &list(&report, "taus_s"),
            &list(&report, "adev"),
            &list(&last, "taus_s"),
            &list(&last, "adev"),
        );
        let best = |t: &[f64]| t.iter().copied().fold(f64::INFINITY, f64::min);
        let (ours_best_s, peer_best_s) = (best(&ours), best(&theirs));
        let (ours_median_s, peer_median_s) = (median_s(&ours), median_s(&theirs));
        let shown: Vec<String> = args.iter().map(|a| a.to_string_lossy().into_owned()).collect();
        Ok::<_, CommandError>(AllanEndToEnd {
            rows,
            csv_bytes: std::fs::metadata(&csv).map_or(0, |m| m.len()),
            command: format!("testbed {}", shown.join(" ")),
            rounds,
            ours_best_s,
            ours_median_s,
            peer: format!(
                "pandas {} read_csv + allantools {} oadev (numpy {}), warm",
                hello["pandas"].as_str().unwrap_or("?"),
                hello["allantools"].as_str().unwrap_or("?"),
                hello["numpy"].as_str().unwrap_or("?")
            ),
            peer_best_s,
            peer_median_s,
            ratio_best: peer_best_s / ours_best_s,
            ratio_median: peer_median_s / ours_median_s,
            max_relative_difference,
            same_taus,
        })
    })();
    let _ = std::fs::remove_dir_all(&dir);
    result
}

/// Times `analysis::allan::oadev` on `samples` of an emulated xsens-mti gyro
/// (white noise, bias instability, random walk: the shape the tool meets),
/// then runs `bench/peers/allantools_oadev.py` with `python` on the same
/// series and compares times and values.
///
/// With `csv_rows > 0` it also times `testbed allan` end to end on a CSV of
/// that many rows against the warm pandas + allantools peer (see
/// [`AllanEndToEnd`]).
pub fn allan(samples: usize, rounds: usize, csv_rows: usize, python: &Path) -> Result<AllanBench, CommandError> {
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
    let (rate, rounds_arg) = (rate_hz.to_string(), rounds.to_string());
    let peer = run_python_peer(
        python,
        "allantools_oadev.py",
        &[series.as_os_str(), OsStr::new(&rate), OsStr::new(&rounds_arg)],
        "allantools",
    );
    let _ = std::fs::remove_file(&series);
    let peer = peer?;
    let list = |k: &str| -> Vec<f64> {
        peer[k].as_array().map(|a| a.iter().filter_map(|v| v.as_f64()).collect()).unwrap_or_default()
    };
    let (peer_taus, peer_adev) = (list("taus_s"), list("adev"));
    let (max_relative_difference, same_taus) = compare_adev(&curve.taus_s, &curve.adev, &peer_taus, &peer_adev);
    let end_to_end = if csv_rows > 0 { Some(allan_end_to_end(csv_rows, rounds, python)?) } else { None };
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
        end_to_end,
    })
}

/// One term of one axis over the runs of `bench allan-coverage`.
#[derive(Debug, Clone, Serialize)]
pub struct TermCoverage {
    pub column: String,
    pub term: &'static str,
    /// What the emulation was given (0 for a term it has not).
    pub given: f64,
    /// The value the recording holds where it differs from `given`: the
    /// white noise with the converter's rounding (`LSB²/12` per sample, a
    /// white noise by another name).
    pub recorded: Option<f64>,
    /// Runs in which the fit keeps the term.
    pub kept: usize,
    pub at: Vec<WidthCoverage>,
}

/// Coverage at one interval width.
#[derive(Debug, Clone, Serialize)]
pub struct WidthCoverage {
    pub sigmas: f64,
    /// Runs whose interval holds `given`.
    pub covered: usize,
    /// Of the `kept` runs, those whose interval holds `given`.
    pub kept_covered: usize,
    /// Of the runs that leave the term out, those whose upper bound lies at
    /// or above `given`.
    pub left_out_upper_above: usize,
    /// Runs whose interval holds `recorded`, when there is one.
    pub covered_recorded: Option<usize>,
}

/// How close the point estimates of one axis come, over the runs.
#[derive(Debug, Clone, Serialize)]
pub struct AxisSpread {
    pub column: String,
    /// `N/given − 1`: median, and the 95th percentile and largest of its
    /// magnitude.
    pub white_noise_rel_err: [f64; 3],
    /// The same against the recorded white level.
    pub white_noise_rel_err_recorded: Option<[f64; 3]>,
    /// Runs that identify the bias instability, and, over those, σ/given
    /// and T/given: smallest, 5 %, median, 95 %, largest.
    pub bias_instability_found: usize,
    pub bias_instability_ratio: Option<[f64; 5]>,
    pub hold_time_ratio: Option<[f64; 5]>,
    /// Runs that identify the random walk.
    pub random_walk_found: usize,
}

/// One column of one run, as identified at each width.
#[derive(Debug, Clone, Serialize)]
pub struct CoverageRun {
    pub seed: u64,
    pub column: String,
    pub params: testbed::report::allan::Params,
    /// Per width, as `sigmas`: the intervals.
    pub intervals: Vec<testbed::report::allan::ParamIntervals>,
}

/// `bench allan-coverage`: how often the intervals of `testbed
/// allan` hold the values an emulation was given.
#[derive(Debug, Clone, Serialize)]
pub struct AllanCoverage {
    pub scenario: String,
    pub runs: usize,
    pub first_seed: u64,
    pub jobs: usize,
    pub sigmas: Vec<f64>,
    /// The earlier fit, the taus taken as independent (for comparison).
    pub independent_taus: bool,
    pub wall_s: f64,
    /// `analysis::allan::identify` alone, mean per column (the wider
    /// widths' fits, which read no file).
    pub identify_s_per_column: f64,
    pub terms: Vec<TermCoverage>,
    pub axes: Vec<AxisSpread>,
    pub per_run: Vec<CoverageRun>,
}

/// Two-sided coverage of a normal interval at `k` sigma, percent.
fn nominal(k: f64) -> f64 {
    // erf by Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7).
    let x = k / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * x);
    let poly =
        t * (0.254_829_592 + t * (-0.284_496_736 + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    100.0 * (1.0 - poly * (-x * x).exp())
}

impl Report for AllanCoverage {
    fn table(&self) -> String {
        let pct = |a: usize, b: usize| {
            if b == 0 { "—".to_string() } else { format!("{:.0} % ({a}/{b})", 100.0 * a as f64 / b as f64) }
        };
        let mut out = format!(
            "{}{}: {} runs, seeds {}–{}, {} jobs, {:.0} s ({:.2} s per column for identify)\n\n",
            self.scenario,
            if self.independent_taus { " (--independent-taus)" } else { "" },
            self.runs,
            self.first_seed,
            self.first_seed + self.runs as u64 - 1,
            self.jobs,
            self.wall_s,
            self.identify_s_per_column
        );
        out.push_str("Coverage of the given value (kept: runs that identify the term; left out: runs whose upper bound ≥ given)\n\n");
        let mut header = "| column | term | given | kept |".to_string();
        let mut rule = "| --- | --- | --- | --- |".to_string();
        for k in &self.sigmas {
            header.push_str(&format!(" {k}σ ({:.1} %) | {k}σ kept | {k}σ left out: upper ≥ given |", nominal(*k)));
            rule.push_str(" --- | --- | --- |");
        }
        out.push_str(&format!("{header}\n{rule}\n"));
        for t in &self.terms {
            let mut line = format!("| {} | {} | {:.3e} | {} |", t.column, t.term, t.given, pct(t.kept, self.runs));
            for w in &t.at {
                line.push_str(&format!(
                    " {} | {} | {} |",
                    pct(w.covered, self.runs),
                    pct(w.kept_covered, t.kept),
                    pct(w.left_out_upper_above, self.runs - t.kept)
                ));
            }
            out.push_str(&line);
            out.push('\n');
        }
        let recorded: Vec<&TermCoverage> = self.terms.iter().filter(|t| t.recorded.is_some()).collect();
        if !recorded.is_empty() {
            out.push_str("\nWhite noise against the recorded level, √(N² + LSB²/(12·f)) (the converter's rounding is white noise too):\n\n");
            for t in recorded {
                let cells: Vec<String> = t
                    .at
                    .iter()
                    .map(|w| format!("{}σ {}", w.sigmas, w.covered_recorded.map_or("—".into(), |c| pct(c, self.runs))))
                    .collect();
                out.push_str(&format!(
                    "- {}: {:.5e} → {}\n",
                    t.column,
                    t.recorded.unwrap_or(f64::NAN),
                    cells.join(", ")
                ));
            }
        }
        out.push_str("\nPoint estimates\n\n| column | N/given − 1: median, 95 % |·|, max |·| | vs recorded | σ_BI found | σ_BI/given: min, 5 %, 50 %, 95 %, max | T/given: same | K found |\n| --- | --- | --- | --- | --- | --- | --- |\n");
        let five = |v: &Option<[f64; 5]>| {
            v.map_or("—".to_string(), |v| v.iter().map(|x| format!("{x:.2}")).collect::<Vec<_>>().join(", "))
        };
        let three = |v: &[f64; 3]| format!("{:+.1e}, {:.1e}, {:.1e}", v[0], v[1], v[2]);
        for a in &self.axes {
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} |\n",
                a.column,
                three(&a.white_noise_rel_err),
                a.white_noise_rel_err_recorded.as_ref().map_or("—".to_string(), three),
                pct(a.bias_instability_found, self.runs),
                five(&a.bias_instability_ratio),
                five(&a.hold_time_ratio),
                pct(a.random_walk_found, self.runs)
            ));
        }
        out
    }
}

/// One column of one coverage run: its report (at the first width) and
/// its intervals at every width.
type ColumnResult = (testbed::report::allan::AllanReport, Vec<testbed::report::allan::ParamIntervals>);

/// The `q`-quantile of sorted `v` (nearest rank).
fn quantile(v: &[f64], q: f64) -> f64 {
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Emulates `runs` recordings of the imu_emulation `scenario` with seeds
/// `first_seed …`, on `jobs` threads, each through `testbed run` and
/// `testbed allan` (the CSV written and read back, as a user would), and
/// counts, per axis and term, how often the interval at each of `sigmas`
/// holds the given value.
pub fn allan_coverage(
    scenario_path: &Path,
    runs: usize,
    first_seed: u64,
    jobs: usize,
    sigmas: &[f64],
    independent_taus: bool,
) -> Result<AllanCoverage, CommandError> {
    use analysis::allan::{AllanCurve, IdentifyOptions, Term, identify};
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use testbed::commands::allan::{AllanArgs, analyse};
    use testbed::commands::run::{RunOptions, run_emulation_scenario};
    use testbed::report::allan::{AllanReport, ParamIntervals, PerTerm};

    let scenario = testbed::scenario::load(scenario_path)?;
    let Experiment::ImuEmulation(e) = &scenario.experiment else {
        return Err(CommandError::Usage(format!("{}: not an imu_emulation scenario", scenario_path.display())));
    };
    let (gyro_lsb, accel_lsb) = (e.imu.config.errors.gyro.quantization_lsb, e.imu.config.errors.accel.quantization_lsb);
    let rate_hz = 1.0 / e.imu.config.sample_period_s;
    let columns: Vec<String> = cosim::experiments::emulation::COLUMNS[1..].iter().map(|c| c.to_string()).collect();
    let root = std::env::temp_dir().join(format!("testbed-allan-coverage-{}", std::process::id()));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(u64, Vec<ColumnResult>)>> = Mutex::new(Vec::new());
    let identify_time = Mutex::new((0.0f64, 0usize));
    let failure: Mutex<Option<CommandError>> = Mutex::new(None);
    let bar = testbed::progress::bar(runs as u64, "coverage", false);
    let start = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= runs || failure.lock().expect("no panics").is_some() {
                        return;
                    }
                    let seed = first_seed + k as u64;
                    let one = || -> Result<Vec<ColumnResult>, CommandError> {
                        let out = root.join(seed.to_string());
                        let opts =
                            RunOptions { out: out.clone(), seed: Some(seed), overwrite: true, ..RunOptions::default() };
                        run_emulation_scenario(&scenario, &opts)?;
                        let mut args = AllanArgs::new(out.join(&scenario.name), columns.clone());
                        args.interval_sigmas = sigmas[0];
                        args.independent_taus = independent_taus;
                        let analysed = analyse(&args);
                        let _ = std::fs::remove_dir_all(&out);
                        let mut column_results = Vec::new();
                        for (report, _) in analysed? {
                            let curve = AllanCurve {
                                rate_hz: report.rate_hz,
                                n_samples: report.n_samples,
                                m: report.taus_s.iter().map(|t| (t * report.rate_hz).round() as usize).collect(),
                                taus_s: report.taus_s.clone(),
                                adev: report.adev.clone(),
                                adev_err: report.adev_err.clone(),
                            };
                            let mut widths = vec![report.params_interval.clone()];
                            for &k in &sigmas[1..] {
                                let t0 = Instant::now();
                                let id = identify(
                                    &curve,
                                    &IdentifyOptions {
                                        interval_sigmas: k,
                                        correlated_taus: !independent_taus,
                                        ..IdentifyOptions::default()
                                    },
                                );
                                let mut time = identify_time.lock().expect("no panics");
                                time.0 += t0.elapsed().as_secs_f64();
                                time.1 += 1;
                                widths.push(ParamIntervals { sigmas: k, terms: PerTerm::of(|t| id.interval(t)) });
                            }
                            column_results.push((report, widths));
                        }
                        Ok(column_results)
                    };
                    match one() {
                        Ok(r) => results.lock().expect("no panics").push((seed, r)),
                        Err(e) => {
                            *failure.lock().expect("no panics") = Some(e);
                            return;
                        }
                    }
                    bar.inc(1);
                }
            });
        }
    });
    bar.finish_and_clear();
    let _ = std::fs::remove_dir_all(&root);
    if let Some(e) = failure.into_inner().expect("no panics") {
        return Err(e);
    }
    let mut results = results.into_inner().expect("no panics");
    results.sort_by_key(|(seed, _)| *seed);
    let (identify_total, identify_count) = identify_time.into_inner().expect("no panics");
    let pick = |p: &PerTerm<[f64; 2]>, t: Term| match t {
        Term::Quantization => p.quantization,
        Term::WhiteNoise => p.white_noise,
        Term::BiasInstability => p.bias_instability,
        Term::RandomWalk => p.random_walk,
        Term::RateRamp => p.rate_ramp,
    };
    let value = |r: &AllanReport, t: Term| match t {
        Term::Quantization => r.params.quantization,
        Term::WhiteNoise => r.params.white_noise,
        Term::BiasInstability => r.params.bias_instability,
        Term::RandomWalk => r.params.random_walk,
        Term::RateRamp => r.params.rate_ramp,
    };
    let mut terms = Vec::new();
    let mut axes = Vec::new();
    for column in &columns {
        let of_column: Vec<&ColumnResult> =
            results.iter().flat_map(|(_, r)| r.iter().filter(|(rep, _)| rep.column == *column)).collect();
        let Some(given) = of_column.first().and_then(|(r, _)| r.given.clone()) else { continue };
        let lsb = if column.starts_with("gyro_") { gyro_lsb.to_degrees() } else { accel_lsb };
        let recorded_white = (given.white_noise.powi(2) + lsb * lsb / (12.0 * rate_hz)).sqrt();
        for t in Term::ALL {
            let g = match t {
                Term::WhiteNoise => given.white_noise,
                Term::BiasInstability => given.bias_instability.unwrap_or(0.0),
                Term::RandomWalk => given.random_walk,
                Term::Quantization | Term::RateRamp => 0.0,
            };
            let recorded = (t == Term::WhiteNoise && lsb > 0.0).then_some(recorded_white);
            let kept = of_column.iter().filter(|(r, _)| value(r, t).is_some()).count();
            let at = sigmas
                .iter()
                .enumerate()
                .map(|(w, &k)| {
                    let (mut covered, mut kept_covered, mut upper_above, mut covered_recorded) = (0, 0, 0, 0);
                    for (r, widths) in &of_column {
                        let Some([lo, hi]) = pick(&widths[w].terms, t) else { continue };
                        let inside = lo <= g && g <= hi;
                        covered += usize::from(inside);
                        if value(r, t).is_some() {
                            kept_covered += usize::from(inside);
                        } else {
                            upper_above += usize::from(hi >= g);
                        }
                        if let Some(v) = recorded {
                            covered_recorded += usize::from(lo <= v && v <= hi);
                        }
                    }
                    WidthCoverage {
                        sigmas: k,
                        covered,
                        kept_covered,
                        left_out_upper_above: upper_above,
                        covered_recorded: recorded.map(|_| covered_recorded),
                    }
                })
                .collect();
            terms.push(TermCoverage { column: column.clone(), term: t.name(), given: g, recorded, kept, at });
        }
        let spread3 = |reference: f64| {
            let mut e: Vec<f64> =
                of_column.iter().filter_map(|(r, _)| r.params.white_noise.map(|n| n / reference - 1.0)).collect();
            e.sort_by(f64::total_cmp);
            let mut a: Vec<f64> = e.iter().map(|x| x.abs()).collect();
            a.sort_by(f64::total_cmp);
            (!e.is_empty()).then(|| [quantile(&e, 0.5), quantile(&a, 0.95), a[a.len() - 1]])
        };
        let spread5 = |mut v: Vec<f64>| {
            v.sort_by(f64::total_cmp);
            (!v.is_empty()).then(|| [v[0], quantile(&v, 0.05), quantile(&v, 0.5), quantile(&v, 0.95), v[v.len() - 1]])
        };
        let found: Vec<&&ColumnResult> =
            of_column.iter().filter(|(r, _)| r.params.bias_instability.is_some()).collect();
        let bi_given = given.bias_instability.unwrap_or(f64::NAN);
        let t_given = given.bias_instability_tau_s.unwrap_or(f64::NAN);
        axes.push(AxisSpread {
            column: column.clone(),
            white_noise_rel_err: spread3(given.white_noise).unwrap_or([f64::NAN; 3]),
            white_noise_rel_err_recorded: if lsb > 0.0 { spread3(recorded_white) } else { None },
            bias_instability_found: found.len(),
            bias_instability_ratio: spread5(
                found.iter().filter_map(|(r, _)| r.params.bias_instability.map(|v| v / bi_given)).collect(),
            ),
            hold_time_ratio: spread5(
                found.iter().filter_map(|(r, _)| r.params.bias_instability_tau_s.map(|v| v / t_given)).collect(),
            ),
            random_walk_found: of_column.iter().filter(|(r, _)| r.params.random_walk.is_some()).count(),
        });
    }
    let per_run = results
        .iter()
        .flat_map(|(seed, r)| {
            r.iter().map(move |(rep, widths)| CoverageRun {
                seed: *seed,
                column: rep.column.clone(),
                params: rep.params.clone(),
                intervals: widths.clone(),
            })
        })
        .collect();
    Ok(AllanCoverage {
        scenario: scenario.name.clone(),
        runs,
        first_seed,
        jobs: jobs.max(1),
        sigmas: sigmas.to_vec(),
        independent_taus,
        wall_s: start.elapsed().as_secs_f64(),
        identify_s_per_column: if identify_count > 0 { identify_total / identify_count as f64 } else { f64::NAN },
        terms,
        axes,
        per_run,
    })
}
