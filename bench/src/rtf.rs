//! `bench rtf`: real-time factors of the Rapier loops, beside the analytic
//! pendulum in the same loop, the Rapier floor and the BEAR chain in MuJoCo.

use std::ffi::OsStr;
use std::path::Path;
use std::time::Instant;

use controllers::BalanceController;
use cosim::experiments::balance::{BalanceExperiment, BalanceTrial, Truth, Variant, run_trial};
use cosim::experiments::rig::RigExperiment;
use cosim::{Experiment, InProcessUnit, Trial};
use models::balance::{BalancePlant, BearPlant};
use serde::Serialize;
use testbed::commands::CommandError;
use testbed::output::Report;

use crate::peer::{PeerError, run_python_peer};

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

/// The runs as a table: name, simulated and wall time, real-time factor,
/// µs per physics step.
pub(crate) fn runs_table(runs: &[RealTime]) -> String {
    let mut out = format!("{:<58} {:>10} {:>9} {:>8} {:>10}\n", "run", "sim_s", "wall_s", "RTF", "us/step");
    for r in runs {
        out.push_str(&format!(
            "{:<58} {:>10.1} {:>9.4} {:>8.0} {:>10.2}\n",
            r.name, r.simulated_s, r.wall_s, r.real_time_factor, r.us_per_physics_step
        ));
    }
    out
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
        let mut out = runs_table(&self.runs);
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
    let Truth::Rapier(bear) = &variant.truth else {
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
    let Truth::Rapier(bear) = &variant.truth else {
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

/// The loops' names, in the order of each round's times.
const BALANCE: &str = "bear_balance rapier_kf (Rapier BEAR, 1 ms)";
const BALANCE_FLOOR: &str = "floor: bear_balance's plant alone, constant command";
const ANALYTIC: &str = "peer: the same loop on the analytic pendulum (1 ms)";
const IMPACT: &str = "bear_impact imu_kf (Rapier BEAR + body IMU, 1 ms)";
const IMPACT_FLOOR: &str = "floor: bear_impact's plant alone (strike), constant command";
const RIG: &str = "impact_at_0deg (Rapier rig, 1 ms)";
const MUJOCO: &str = "peer: the BEAR chain in MuJoCo, constant command";
const NAMES: [&str; 7] = [BALANCE, BALANCE_FLOOR, ANALYTIC, IMPACT, IMPACT_FLOOR, RIG, MUJOCO];
/// MuJoCo's place in a round.
const MUJOCO_AT: usize = 6;

/// What `bench rtf` times, read from its three scenarios.
struct Loops {
    /// bear_balance: its seed, experiment, `rapier_kf`, and `rapier_kf` on
    /// the analytic pendulum.
    seed: u64,
    bear: BalanceExperiment,
    v: Variant,
    analytic: Variant,
    /// bear_impact: its seed, experiment and `imu_kf`.
    struck_seed: u64,
    struck: BalanceExperiment,
    imu_kf: Variant,
    /// impact_at_0deg: its seed and experiment.
    rig_seed: u64,
    rig: RigExperiment,
}

impl Loops {
    fn load(dir: &Path) -> Result<Self, CommandError> {
        let (seed, bear, v) = balance_variant(dir, "bear_balance.toml", "rapier_kf")?;
        let mut analytic = v.clone();
        analytic.truth = Truth::Nonlinear(*v.truth.pendulum());
        let (struck_seed, struck, imu_kf) = balance_variant(dir, "bear_impact.toml", "imu_kf")?;
        let impact = testbed::scenario::load(&dir.join("impact_at_0deg.toml"))?;
        let Experiment::PendulumRig(rig) = impact.experiment else {
            return Err(CommandError::Usage("impact_at_0deg.toml is not a pendulum_rig scenario".into()));
        };
        Ok(Self { seed, bear, v, analytic, struck_seed, struck, imu_kf, rig_seed: impact.seed, rig })
    }

    /// One round: the wall time of every loop but MuJoCo's (NaN), in the
    /// order of [`NAMES`].
    fn round(&self) -> Result<[f64; 7], CommandError> {
        Ok([
            balance_once(BALANCE, self.seed, &self.bear, &self.v)?,
            rapier_floor_once(BALANCE_FLOOR, self.bear.duration_s, &self.v)?,
            balance_once(ANALYTIC, self.seed, &self.bear, &self.analytic)?,
            balance_once(IMPACT, self.struck_seed, &self.struck, &self.imu_kf)?,
            rapier_floor_once(IMPACT_FLOOR, self.struck.duration_s, &self.imu_kf)?,
            {
                let t0 = Instant::now();
                cosim::experiments::rig::run(&self.rig, Trial::new(self.rig_seed, 0), None)
                    .map_err(|e| CommandError::because("impact_at_0deg", e))?;
                t0.elapsed().as_secs_f64()
            },
            f64::NAN,
        ])
    }

    /// Physics steps of each loop, in the order of [`NAMES`] (MuJoCo runs
    /// bear_balance's).
    fn steps(&self) -> [f64; 7] {
        let (balance, struck) =
            ((self.bear.duration_s / self.v.dt_s()).round(), (self.struck.duration_s / self.imu_kf.dt_s()).round());
        [balance, balance, balance, struck, struck, (self.rig.duration_s / self.rig.params.dt_s).round(), balance]
    }

    /// The real-time factor of every loop but MuJoCo's, from its best time.
    fn runs(&self, best: impl Fn(usize) -> f64) -> Vec<RealTime> {
        let (dt, struck_dt) = (self.v.dt_s(), self.imu_kf.dt_s());
        vec![
            RealTime::new(BALANCE, self.bear.duration_s, dt, best(0)),
            RealTime::new(BALANCE_FLOOR, self.bear.duration_s, dt, best(1)),
            RealTime::new(ANALYTIC, self.bear.duration_s, dt, best(2)),
            RealTime::new(IMPACT, self.struck.duration_s, struck_dt, best(3)),
            RealTime::new(IMPACT_FLOOR, self.struck.duration_s, struck_dt, best(4)),
            RealTime::new(RIG, self.rig.duration_s, self.rig.params.dt_s, best(5)),
        ]
    }
}

/// Loop `a`'s time per physics step over loop `b`'s, best over best and
/// within each round.
fn step_ratio(rounds: &[[f64; 7]], steps: &[f64; 7], a: usize, b: usize, target: Option<f64>) -> StepRatio {
    let best = |i: usize| rounds.iter().map(|r| r[i]).fold(f64::INFINITY, f64::min);
    let mut per_round: Vec<f64> = rounds.iter().map(|r| (r[a] / steps[a]) / (r[b] / steps[b])).collect();
    per_round.sort_by(f64::total_cmp);
    let n = per_round.len();
    StepRatio {
        loop_name: NAMES[a].into(),
        peer: NAMES[b].into(),
        ratio: (best(a) / steps[a]) / (best(b) / steps[b]),
        median_of_rounds: (per_round[(n - 1) / 2] + per_round[n / 2]) / 2.0,
        range_of_rounds: [per_round[0], per_round[n - 1]],
        target,
    }
}

/// Real-time factors of one `bear_balance` trial (100 s at 1 ms, the KF
/// variant, no recording), one `bear_impact` trial (the body IMU), and
/// `impact_at_0deg`, beside their peers: the same balance loop on the
/// analytic nonlinear pendulum (everything but the physics engine), the
/// Rapier floor under each BEAR loop (its plant alone), and the BEAR chain
/// in MuJoCo. Every loop runs once per round, the rounds interleaved, so
/// that load on a shared machine hits all alike; each keeps its fastest.
pub fn rtf(args: &RtfBenchArgs) -> Result<RtfBench, CommandError> {
    let loops = Loops::load(&args.scenarios)?;
    // Each round's wall time of every loop, in the order of the names.
    let mut rounds: Vec<[f64; 7]> = Vec::with_capacity(args.rounds);
    let mut mujoco_peer: Option<Result<String, String>> = None;
    for _ in 0..args.rounds {
        let mut times = loops.round()?;
        if !matches!(mujoco_peer, Some(Err(_))) {
            match mujoco_once(&args.python, loops.bear.duration_s, &loops.v) {
                Ok((t, name)) => {
                    times[MUJOCO_AT] = t;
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
    let mut runs = loops.runs(best);
    let steps = loops.steps();
    let ratio = |a: usize, b: usize, target: Option<f64>| step_ratio(&rounds, &steps, a, b, target);
    let mut ratios = vec![ratio(0, 1, Some(FLOOR_TARGET)), ratio(3, 4, Some(FLOOR_TARGET))];
    let mujoco_peer = match mujoco_peer {
        Some(Ok(name)) => {
            runs.push(RealTime::new(MUJOCO, loops.bear.duration_s, loops.v.dt_s(), best(MUJOCO_AT)));
            ratios.push(ratio(0, MUJOCO_AT, None));
            ratios.push(ratio(1, MUJOCO_AT, None));
            name
        }
        Some(Err(why)) => why,
        None => "not run".into(),
    };
    Ok(RtfBench { rounds: args.rounds, runs, ratios, mujoco_peer })
}
