//! `bench mpc`: what one MPC-ZMP tick costs, on the ticks of a real
//! closed loop.
//!
//! The BEAR of a balance scenario is pushed and balanced by the MPC law at
//! each horizon; every tick's input (the estimate and the held command) is
//! recorded. The ticks are then replayed, `rounds` times, by three solvers
//! of the same QP: ours (the law as it runs: one solver built once, `b`'s
//! four entries written, solved), the same QP rebuilt from scratch every tick
//! with clarabel's default settings (what the data update saves), and the
//! peer, Python's `clarabel` package fed the identical matrices and
//! updates (`bench/peers/mpc_clarabel.py`). Beside them, the PD law's tick
//! on the same estimates.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT, ZeroConeT,
};
use controllers::{BalanceController, MpcTick, MpcZmpLaw, ParamKey, QpData, Value};
use cosim::experiments::balance::{BalanceTrial, Variant, run_trial};
use cosim::studies::push_limit::pushed;
use cosim::{ControllerUnit, Experiment, Trial, UnitError};
use nalgebra::Vector3;
use serde::Serialize;

use testbed::commands::{CommandError, select_variants};
use testbed::output::Report;
use testbed::scenario;

/// What `bench mpc` is asked to do.
#[derive(Debug, Clone)]
pub struct MpcBenchArgs {
    /// A balance scenario on the Rapier BEAR with one impulse.
    pub scenario: PathBuf,
    /// Its MPC variant.
    pub variant: String,
    /// The push, N·s (replacing the scenario's).
    pub impulse_n_s: f64,
    pub horizons: Vec<u32>,
    /// Replays of the recorded ticks by each solver.
    pub rounds: usize,
    /// The Python with `clarabel` (bin/setup makes .venv).
    pub python: PathBuf,
}

/// Per-tick times of one solver, µs.
#[derive(Debug, Clone, Serialize)]
pub struct TickTimes {
    pub solver: String,
    pub samples: usize,
    pub median_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
}

impl TickTimes {
    fn of(solver: impl Into<String>, mut s: Vec<f64>) -> Self {
        s.sort_by(f64::total_cmp);
        let us = |v: f64| v * 1e6;
        Self {
            solver: solver.into(),
            samples: s.len(),
            median_us: us(percentile(&s, 0.5)),
            p99_us: us(percentile(&s, 0.99)),
            max_us: us(*s.last().unwrap_or(&f64::NAN)),
        }
    }
}

/// Nearest-rank percentile of sorted samples.
fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = (p * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// One horizon.
#[derive(Debug, Clone, Serialize)]
pub struct HorizonBench {
    pub horizon: u32,
    pub variables: usize,
    pub constraints: usize,
    /// Ticks of the closed loop, each replayed `rounds` times.
    pub ticks: usize,
    /// Whether the pushed BEAR stayed up, and how many ticks PD stood in.
    pub stood: bool,
    pub fallbacks: u32,
    pub iterations_median: u32,
    pub iterations_max: u32,
    /// Ours, as the law runs; then rebuilt every tick; then the peer.
    pub ours: TickTimes,
    pub rebuilt: TickTimes,
    pub peer: TickTimes,
    /// Peer's median over ours.
    pub peer_over_ours: f64,
    /// Rebuilt's median over ours.
    pub rebuilt_over_ours: f64,
    /// The replay gives the closed loop's commands bit for bit.
    pub replay_identical: bool,
    /// The largest difference of the first input, peer or rebuilt against
    /// ours, m/s, and whether every solver took the same iterations.
    pub max_u_difference_m_per_s: f64,
    pub same_iterations: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct MpcBench {
    pub scenario: String,
    pub variant: String,
    pub impulse_n_s: f64,
    pub rounds: usize,
    pub peer: String,
    /// The PD law on the first horizon's estimates: mean per tick, ns.
    pub pd_tick_ns: f64,
    pub horizons: Vec<HorizonBench>,
}

impl Report for MpcBench {
    fn table(&self) -> String {
        let mut out = format!(
            "MPC-ZMP per-tick solve time: {} `{}`, pushed {} N·s at its impulse's time, ticks replayed {}×\n\
             {:>3} {:>5} {:>6} {:<34} {:>10} {:>10} {:>10} {:>8}\n",
            self.scenario,
            self.variant,
            self.impulse_n_s,
            self.rounds,
            "N",
            "vars",
            "ticks",
            "solver",
            "median_us",
            "p99_us",
            "max_us",
            "vs ours"
        );
        for h in &self.horizons {
            for (t, ratio) in [(&h.ours, 1.0), (&h.rebuilt, h.rebuilt_over_ours), (&h.peer, h.peer_over_ours)] {
                out += &format!(
                    "{:>3} {:>5} {:>6} {:<34} {:>10.1} {:>10.1} {:>10.1} {:>7.2}×\n",
                    h.horizon, h.variables, h.ticks, t.solver, t.median_us, t.p99_us, t.max_us, ratio
                );
            }
            out += &format!(
                "    iterations median {} max {}; {}; fallbacks {}; replay {}; |Δu| ≤ {:.1e} m/s, iterations {}\n",
                h.iterations_median,
                h.iterations_max,
                if h.stood { "stood" } else { "FELL" },
                h.fallbacks,
                if h.replay_identical { "bit-identical" } else { "DIFFERS" },
                h.max_u_difference_m_per_s,
                if h.same_iterations { "the same" } else { "DIFFER" }
            );
        }
        out += &format!("PD → ZMP → P tick on the same estimates: {:.1} ns\npeer: {}\n", self.pd_tick_ns, self.peer);
        out
    }
}

/// One recorded tick: what the law solved from, and what it gave.
#[derive(Debug, Clone, Copy)]
struct RecordedTick {
    x_hat: Vector3<f64>,
    u_held: f64,
    tick: MpcTick,
}

/// A replay that would miss ticks: the loop stepped over more than one.
#[derive(Debug, thiserror::Error)]
#[error("{0} MPC ticks in one step: step the loop at most a control period")]
struct TooManyTicks(u64);

/// The controller in process, keeping every MPC tick's input.
struct Tap {
    controller: BalanceController,
    ticks: Vec<RecordedTick>,
    seen: u64,
}

impl Tap {
    fn keep(&mut self) -> Result<(), UnitError> {
        if let Some((n, x_hat, u_held, tick)) = self.controller.mpc_last_tick() {
            if n > self.seen + 1 {
                return Err(UnitError::Other(Box::new(TooManyTicks(n - self.seen))));
            }
            if n > self.seen {
                self.ticks.push(RecordedTick { x_hat, u_held, tick });
                self.seen = n;
            }
        }
        Ok(())
    }
}

impl ControllerUnit for Tap {
    fn set_measurement(&mut self, m: &controllers::Measurement) -> Result<(), UnitError> {
        Ok(self.controller.set_measurement(*m)?)
    }

    fn do_step(&mut self, t_s: f64, h_s: f64) -> Result<(), UnitError> {
        self.controller.do_step(t_s, h_s)?;
        self.keep()
    }

    fn outputs(&mut self) -> Result<controllers::ControllerOutputs, UnitError> {
        Ok(self.controller.outputs())
    }
}

pub fn mpc(args: &MpcBenchArgs) -> Result<MpcBench, CommandError> {
    let s = scenario::load(&args.scenario)?;
    let Experiment::Balance(b) = &s.experiment else {
        return Err(CommandError::Usage(format!(
            "{}: bench mpc needs a balance scenario; this one's experiment is `{}`",
            s.path.display(),
            s.experiment.kind_name()
        )));
    };
    let v = select_variants(&s.path, b, std::slice::from_ref(&args.variant))?[0];
    if v.controller.law != controllers::BalanceLaw::MpcZmp {
        return Err(CommandError::Usage(format!(
            "{}: variant `{}` runs the PD law; name a variant with law = \"mpc_zmp\"",
            s.path.display(),
            v.name
        )));
    }
    if !(args.impulse_n_s.is_finite() && args.impulse_n_s >= 0.0) {
        return Err(CommandError::Usage(format!("--impulse-n-s {}: must be finite and ≥ 0", args.impulse_n_s)));
    }
    let pushed = pushed(v, args.impulse_n_s);
    let rounds = args.rounds.max(1);
    let mut horizons = Vec::new();
    let mut pd_tick_ns = f64::NAN;
    let mut peer_name = String::new();
    for &n in &args.horizons {
        let mut variant = pushed.clone();
        variant
            .controller
            .set(ParamKey::MpcHorizon, Value::Integer(n as i32))
            .map_err(|e| CommandError::Usage(format!("--horizon {n}: {e}")))?;
        let (ticks, stood) = closed_loop(b, &variant, s.seed)?;
        if pd_tick_ns.is_nan() {
            pd_tick_ns = pd_tick(&variant, &ticks, rounds)?;
        }
        let (h, name) = horizon(&variant, n, &ticks, stood, rounds, &args.python)?;
        peer_name = name;
        horizons.push(h);
    }
    Ok(MpcBench {
        scenario: s.name.clone(),
        variant: v.name.clone(),
        impulse_n_s: args.impulse_n_s,
        rounds,
        peer: peer_name,
        pd_tick_ns,
        horizons,
    })
}

/// Trial 0 of `v`, every MPC tick kept; whether it stood.
fn closed_loop(
    b: &cosim::experiments::balance::BalanceExperiment,
    v: &Variant,
    seed: u64,
) -> Result<(Vec<RecordedTick>, bool), CommandError> {
    let controller = BalanceController::new(&v.controller_params())
        .map_err(|e| CommandError::because(format!("variant `{}`", v.name), e))?;
    let mut tap = Tap { controller, ticks: Vec::new(), seen: 0 };
    // The tick the constructor evaluates, on the initial estimate.
    tap.keep().map_err(|e| CommandError::run(e.to_string()))?;
    let trial = BalanceTrial { experiment: b, variant: v, trial: Trial::new(seed, 0) };
    let outcome =
        run_trial(&trial, &mut tap, None).map_err(|e| CommandError::because(format!("variant `{}`", v.name), e))?;
    Ok((tap.ticks, outcome.rms_m.is_some()))
}

fn mpc_law(v: &Variant) -> Result<MpcZmpLaw, CommandError> {
    let config =
        v.controller_params().to_config().map_err(|e| CommandError::because(format!("variant `{}`", v.name), e))?;
    let mpc = config.mpc.ok_or_else(|| CommandError::run(format!("variant `{}` has no MPC", v.name)))?;
    MpcZmpLaw::new(mpc).map_err(|e| CommandError::because(format!("variant `{}`", v.name), e))
}

/// The PD law on the recorded estimates, mean per tick over a whole pass,
/// best of `rounds` (a single PD tick is too short for the clock).
fn pd_tick(v: &Variant, ticks: &[RecordedTick], rounds: usize) -> Result<f64, CommandError> {
    let config =
        v.controller_params().to_config().map_err(|e| CommandError::because(format!("variant `{}`", v.name), e))?;
    let law = config.law;
    let passes = (200_000 / ticks.len().max(1)).max(1);
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let t0 = Instant::now();
        for _ in 0..passes {
            for t in ticks {
                std::hint::black_box(law.command(std::hint::black_box(&t.x_hat)));
            }
        }
        best = best.min(t0.elapsed().as_secs_f64() / (passes * ticks.len()) as f64);
    }
    Ok(best * 1e9)
}

fn horizon(
    v: &Variant,
    n: u32,
    ticks: &[RecordedTick],
    stood: bool,
    rounds: usize,
    python: &Path,
) -> Result<(HorizonBench, String), CommandError> {
    let mut law = mpc_law(v)?;
    let qp = law.qp_data();
    let size = law.qp_size();

    // Ours, as the law runs in the loop.
    let mut ours = Vec::with_capacity(rounds * ticks.len());
    let mut ours_u = Vec::with_capacity(ticks.len());
    let mut ours_iterations = Vec::with_capacity(ticks.len());
    let mut replay_identical = true;
    for round in 0..rounds {
        for t in ticks {
            let r = law.command(&t.x_hat, t.u_held);
            ours.push(r.solve_time_s);
            if round == 0 {
                replay_identical &= r.u_m_per_s.map(f64::to_bits) == t.tick.u_m_per_s.map(f64::to_bits)
                    && r.iterations == t.tick.iterations;
                ours_u.push(r.u_m_per_s.unwrap_or(f64::NAN));
                ours_iterations.push(r.iterations);
            }
        }
    }

    // Rebuilt every tick, with clarabel's default settings but the law's
    // caps: presolve on (it has nothing to drop here: clarabel 0.11's
    // presolve removes only rows with an infinite bound).
    let rebuild_rounds = rounds.min(3);
    let mut rebuilt = Vec::with_capacity(rebuild_rounds * ticks.len());
    let mut max_du: f64 = 0.0;
    let mut same_iterations = true;
    let cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(qp.zero_rows), NonnegativeConeT(qp.nonnegative_rows)];
    for round in 0..rebuild_rounds {
        for (k, t) in ticks.iter().enumerate() {
            let entries = law.tick_entries(&t.x_hat, t.u_held);
            let t0 = Instant::now();
            let mut b = qp.b.clone();
            for (row, value) in entries {
                b[row] = value;
            }
            let settings = DefaultSettings {
                verbose: false,
                max_iter: qp.max_iterations,
                time_limit: qp.time_limit_s,
                ..DefaultSettings::default()
            };
            let mut solver = DefaultSolver::new(&qp.p, &qp.q, &qp.a, &b, &cones, settings)
                .map_err(|e| CommandError::run(format!("clarabel refused the QP: {e}")))?;
            solver.solve();
            rebuilt.push(t0.elapsed().as_secs_f64());
            if round == 0 {
                let solved = matches!(solver.solution.status, SolverStatus::Solved | SolverStatus::AlmostSolved);
                if solved && ours_u[k].is_finite() {
                    max_du = max_du.max((clamped_u(&law, t, solver.solution.x[qp.u0_index]) - ours_u[k]).abs());
                }
                same_iterations &= solver.solution.iterations == ours_iterations[k];
            }
        }
    }

    let (peer, peer_name) = run_peer(&qp, &law, ticks, rounds, python)?;
    for (k, (u, it)) in peer.u0.iter().zip(&peer.iterations).enumerate() {
        if u.is_finite() && ours_u[k].is_finite() {
            max_du = max_du.max((clamped_u(&law, &ticks[k], *u) - ours_u[k]).abs());
        }
        same_iterations &= *it == ours_iterations[k];
    }
    same_iterations &= peer.iterations.len() == ticks.len();

    let mut iterations = ours_iterations.clone();
    iterations.sort_unstable();
    let ours = TickTimes::of("ours: update b, solve (Rust)", ours);
    let rebuilt = TickTimes::of("rebuilt every tick (Rust)", rebuilt);
    let peer = TickTimes::of("peer: update b, solve (Python)", peer.times_s);
    Ok((
        HorizonBench {
            horizon: n,
            variables: size.variables,
            constraints: size.equality_rows + size.inequality_rows,
            ticks: ticks.len(),
            stood,
            fallbacks: ticks.iter().filter(|t| t.tick.u_m_per_s.is_none()).count() as u32,
            iterations_median: iterations.get(iterations.len() / 2).copied().unwrap_or(0),
            iterations_max: iterations.last().copied().unwrap_or(0),
            peer_over_ours: peer.median_us / ours.median_us,
            rebuilt_over_ours: rebuilt.median_us / ours.median_us,
            ours,
            rebuilt,
            peer,
            replay_identical,
            max_u_difference_m_per_s: max_du,
            same_iterations,
        },
        peer_name,
    ))
}

/// A raw solver's first input, clamped into the limits as the law clamps
/// its own (so that the comparison is of the solvers, not of the clamp).
fn clamped_u(law: &MpcZmpLaw, t: &RecordedTick, u0: f64) -> f64 {
    let c = law.config();
    let u_max = c.u_max_m_per_s;
    let held = t.u_held.clamp(-u_max, u_max);
    let du = c.a_max_m_per_s2 * c.control_period_s;
    u0.clamp((-u_max).max(held - du), u_max.min(held + du))
}

struct PeerResult {
    times_s: Vec<f64>,
    u0: Vec<f64>,
    iterations: Vec<u32>,
}

/// Writes the QP and the ticks' updates as JSON and runs the Python peer
/// on them.
fn run_peer(
    qp: &QpData,
    law: &MpcZmpLaw,
    ticks: &[RecordedTick],
    rounds: usize,
    python: &Path,
) -> Result<(PeerResult, String), CommandError> {
    let csc = |m: &clarabel::algebra::CscMatrix<f64>| serde_json::json!({"m": m.m, "n": m.n, "colptr": m.colptr, "rowval": m.rowval, "nzval": m.nzval});
    let updates: Vec<[f64; 4]> =
        ticks.iter().map(|t| law.tick_entries(&t.x_hat, t.u_held).map(|(_, value)| value)).collect();
    let rows: Vec<usize> = law.tick_entries(&Vector3::zeros(), 0.0).map(|(row, _)| row).to_vec();
    let problem = serde_json::json!({
        "P": csc(&qp.p),
        "q": qp.q,
        "A": csc(&qp.a),
        "b": qp.b,
        "zero_rows": qp.zero_rows,
        "nonnegative_rows": qp.nonnegative_rows,
        "u0_index": qp.u0_index,
        "max_iter": qp.max_iterations,
        "time_limit_s": if qp.time_limit_s.is_finite() { Some(qp.time_limit_s) } else { None },
        "presolve": qp.presolve,
        "update_rows": rows,
        "updates": updates,
        "rounds": rounds,
    });
    let file = std::env::temp_dir().join(format!("testbed-bench-mpc-{}.json", std::process::id()));
    std::fs::write(&file, problem.to_string())
        .map_err(|e| CommandError::run(format!("cannot write {}: {e}", file.display())))?;
    let peer = crate::peer::run_python_peer(python, "mpc_clarabel.py", &[file.as_os_str()], "clarabel");
    let _ = std::fs::remove_file(&file);
    let peer = peer?;
    let floats = |k: &str| -> Vec<f64> {
        peer[k].as_array().map(|a| a.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect()).unwrap_or_default()
    };
    let iterations = peer["iterations"]
        .as_array()
        .map(|a| a.iter().map(|v| v.as_u64().unwrap_or(u64::MAX) as u32).collect())
        .unwrap_or_default();
    let name = format!(
        "Python clarabel {} (numpy {}, scipy {})",
        peer["clarabel"].as_str().unwrap_or("?"),
        peer["numpy"].as_str().unwrap_or("?"),
        peer["scipy"].as_str().unwrap_or("?")
    );
    Ok((PeerResult { times_s: floats("times_s"), u0: floats("u0"), iterations }, name))
}
