//! The MPC-ZMP balance law's core: at every control tick, a quadratic
//! program over a horizon of `N` control periods on the paper's linear model
//! (robot-balance paper §3.3, Eq. 8–12), solved by clarabel's interior point
//! method; its first input is the tread-speed command.
//!
//! # The QP
//!
//! Positions are taken relative to the desired CM position `x_des`: with
//! `x̃ = [x_cm − x_des, ẋ_cm, x_zmp − x_des]` the dynamics are unchanged
//! (Eq. 8 depends on `x_cm − x_zmp` only), the cost has no linear term, and
//! everything that changes from tick to tick lands in the constraint
//! vector `b`.
//!
//! Variables (`n = 4N + 4`), in this order:
//! `z = [x̃_0, x̃_1, …, x̃_N, u_−1, u_0, …, u_{N−1}]`, states as variables
//! (the sparse form: condensing the unstable pendulum over the horizon
//! multiplies by `e^{ω·N·Δt}` and is ill-conditioned). `u_−1` is the command
//! currently held, pinned by an equality, so that the first rate term and
//! the first rate limit are written like all the others.
//!
//! Cost (clarabel minimises `½ zᵀPz + qᵀz`; here `q = 0`):
//! ```text
//! J = Σ_{k=1..N} w_x·(x̃_cm,k)²
//!   + Σ_{k=0..N−1} [ w_u·u_k² + w_du·(u_k − u_{k−1})² ]
//!   + w_ξ·(ξ_N − x_zmp,N)²,      ξ − x_zmp = (x_cm − x_zmp) + ẋ_cm/ω
//! ```
//! Equalities (zero cone, `3N + 4` rows): `x̃_0 = x̂ − [x_des, 0, x_des]`,
//! `u_−1 = u_held`, and `x̃_{k+1} = A_d·x̃_k + B_d·u_k` for `k = 0..N−1`.
//!
//! Inequalities (non-negative cone, `4N` rows, `6N` with the support limit):
//! `±u_k ≤ u_max`, `±(u_k − u_{k−1}) ≤ a_max·Δt` for `k = 0..N−1`, and, when
//! `support_m` is set, `±(x_zmp,k − x_cm,k) ≤ support_m` for `k = 1..N`.
//!
//! The matrices `P` and `A` and the cones are built once; each tick writes
//! the four entries of `b` that change (the initial state and the held
//! command) with clarabel's partial `update_b` and solves again. Nothing
//! else needs updating: `q` is identically zero by construction, which also
//! keeps clarabel's cost scaling (it is computed from `q` when the solver is
//! set up) the same for every tick.

use std::fmt;
use std::iter::zip;
use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};
use clarabel::timers::Timers;
use nalgebra::{Matrix3, Matrix4, Vector3};
use thiserror::Error;

/// The longest horizon [`MpcConfig::validate`] accepts: 50 s at the paper's
/// 10 Hz. A solve grows about linearly with `N` (N = 200 takes ~7 ms here),
/// so anything longer cannot run at a control tick anyway.
pub const MAX_HORIZON: usize = 500;

/// The largest `ω·Δt` accepted. Over one period the unstable mode grows by
/// `e^{ω·Δt}`; at 10 (×22 000) no sampled controller balances the pendulum,
/// and beyond ~700 the matrix exponential overflows.
pub const MAX_OMEGA_DT: f64 = 10.0;

/// Everything an [`MpcZmpLaw`] is built from. The defaults are the paper's
/// robot (§3.3: m = 100 kg, F_z = 1000 N, z_cm = 1 m) at its 10 Hz control
/// rate, with a 2 s horizon.
///
/// # Weights
///
/// The defaults follow Bryson's rule, each weight `1/(acceptable size)²`,
/// per control period:
/// - `tracking_weight_per_m2 = 100`: a 0.1 m CM offset (the paper's initial
///   condition) costs 1 per period.
/// - `effort_weight_s2_per_m2 = 0.1`: about `1/u_max²`, so full tread speed
///   costs about as much as that offset; it keeps the law from spending the
///   speed margin a push will need.
/// - `rate_weight_s2_per_m2 = 0.01`: a change of 10 m/s per period (half
///   the default rate limit) costs 1; it damps chatter between ticks
///   without slowing the response.
/// - `terminal_dcm_weight_per_m2 = 1e4`: a capture point 1 cm off the ZMP
///   at the end of the horizon costs 1, so it dominates the stage costs
///   unless the limits make it unreachable.
///
/// What they give, closed loop on the exact linear model at 10 Hz (measured
/// while choosing them): from x_cm = 0.1 m a peak of 2.4 m/s and the CM
/// within 1 mm after 1.5 s (7.5 mm undershoot), where the paper's PD law
/// (Kp = 8, Kv = 5, K1 = 10, sampled the same way) peaks at 1.8 m/s and
/// takes 1.8 s; from rest with ẋ_cm = 2 m/s (a 200 N·s push on 100 kg) a
/// recovery at the speed limit. Halving or tripling any one stage weight
/// changes these by less than a third. At N = 20 (ω·N·Δt = 6.3) the
/// terminal term barely matters; at short horizons it is what keeps the
/// loop stable (without it the CM diverged from x_cm = 0.1 m at N = 2–3,
/// and after a 1.2 m/s push at N = 3). The integrator retunes them; every
/// weight is a plain field.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MpcConfig {
    /// Horizon `N` in control periods, `2..=MAX_HORIZON`.
    pub horizon: usize,
    /// Control period Δt, s (the paper's 0.1 s): the QP's step and the
    /// period each command is held.
    pub control_period_s: f64,
    /// Robot mass m, kg.
    pub mass_kg: f64,
    /// Vertical force on the CM F_z, N (Eq. 8).
    pub vertical_force_n: f64,
    /// CM height z_cm, m (Eq. 8).
    pub z_cm_m: f64,
    /// Where the CM should stand, m.
    pub x_cm_des_m: f64,
    /// `w_x`, per m², on `(x_cm,k − x_des)²`, k = 1..N.
    pub tracking_weight_per_m2: f64,
    /// `w_u`, s²/m², on `u_k²`.
    pub effort_weight_s2_per_m2: f64,
    /// `w_du`, s²/m², on `(u_k − u_{k−1})²`, `u_−1` the held command.
    pub rate_weight_s2_per_m2: f64,
    /// `w_ξ`, per m², on `(ξ_N − x_zmp,N)²` (the terminal capture point).
    pub terminal_dcm_weight_per_m2: f64,
    /// Tread speed limit, m/s: `|u_k| ≤ u_max`.
    pub u_max_m_per_s: f64,
    /// Tread acceleration limit, m/s²: `|u_k − u_{k−1}| ≤ a_max·Δt`.
    pub a_max_m_per_s2: f64,
    /// If set, `|x_zmp,k − x_cm,k| ≤ support_m` for k = 1..N, m: keeps the
    /// lean inside the linear model's range. Off by default; it can make
    /// the QP infeasible after a push.
    pub support_m: Option<f64>,
    /// clarabel's `max_iter`.
    pub max_iterations: u32,
    /// clarabel's `time_limit`, s, for this solve alone (may be infinite).
    /// When it fires, the outcome depends on the wall clock: set it to
    /// `f64::INFINITY` where runs must be reproducible bit for bit.
    pub time_limit_s: f64,
}

/// The ranges of the MPC's own parameters, the parameter table's
/// (`[controller.mpc]` in `crate::params`): declared here, used there, so
/// that `validate` and a scenario's errors are one.
pub mod range {
    use paramtable::Range;

    pub const HORIZON: Range = Range::Between(2.0, super::MAX_HORIZON as f64);
    /// Every weight of the cost.
    pub const WEIGHT: Range = Range::NonNegative;
    /// The tread speed and acceleration limits and the support bound.
    pub const LIMIT: Range = Range::Positive;
    pub const MAX_ITERATIONS: Range = Range::Between(1.0, 10000.0);
    /// The wall-clock cap, when there is one.
    pub const TIME_LIMIT_S: Range = Range::Positive;
}

/// A configuration value out of range, by field; or a solver that would not
/// set up.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MpcError {
    #[error("MPC {field} = {value} is out of range; allowed: {allowed}")]
    OutOfRange { field: &'static str, value: f64, allowed: String },
    #[error("the MPC's QP solver did not set up: {0}")]
    Setup(String),
}

fn check(ok: bool, field: &'static str, value: f64, allowed: &str) -> Result<(), MpcError> {
    if ok { Ok(()) } else { Err(MpcError::OutOfRange { field, value, allowed: allowed.into() }) }
}

fn within(field: &'static str, value: f64, range: paramtable::Range) -> Result<(), MpcError> {
    check(range.admits(value), field, value, &range.describe())
}

fn positive(field: &'static str, value: f64) -> Result<(), MpcError> {
    within(field, value, paramtable::Range::Positive)
}

impl MpcConfig {
    /// `ω² = F_z/(m·z_cm)`, 1/s² (Eq. 8).
    pub fn omega_squared(&self) -> f64 {
        self.vertical_force_n / (self.mass_kg * self.z_cm_m)
    }

    /// Checks every field; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), MpcError> {
        within("horizon", self.horizon as f64, range::HORIZON)?;
        positive("control_period_s", self.control_period_s)?;
        positive("mass_kg", self.mass_kg)?;
        positive("vertical_force_n", self.vertical_force_n)?;
        positive("z_cm_m", self.z_cm_m)?;
        let omega_dt = self.omega_squared().sqrt() * self.control_period_s;
        check(
            omega_dt.is_finite() && omega_dt <= MAX_OMEGA_DT,
            "control_period_s",
            self.control_period_s,
            "ω·Δt ≤ 10, ω² = vertical_force_n/(mass_kg·z_cm_m)",
        )?;
        check(self.x_cm_des_m.is_finite(), "x_cm_des_m", self.x_cm_des_m, "finite")?;
        within("tracking_weight_per_m2", self.tracking_weight_per_m2, range::WEIGHT)?;
        within("effort_weight_s2_per_m2", self.effort_weight_s2_per_m2, range::WEIGHT)?;
        within("rate_weight_s2_per_m2", self.rate_weight_s2_per_m2, range::WEIGHT)?;
        within("terminal_dcm_weight_per_m2", self.terminal_dcm_weight_per_m2, range::WEIGHT)?;
        within("u_max_m_per_s", self.u_max_m_per_s, range::LIMIT)?;
        within("a_max_m_per_s2", self.a_max_m_per_s2, range::LIMIT)?;
        check(
            (self.a_max_m_per_s2 * self.control_period_s).is_finite(),
            "a_max_m_per_s2",
            self.a_max_m_per_s2,
            "a_max·Δt finite",
        )?;
        if let Some(s) = self.support_m {
            within("support_m", s, range::LIMIT)?;
        }
        within("max_iterations", f64::from(self.max_iterations), range::MAX_ITERATIONS)?;
        check(self.time_limit_s > 0.0, "time_limit_s", self.time_limit_s, "> 0 (may be infinite)")?;
        Ok(())
    }
}

/// The exact zero-order-hold discretisation of the continuous model behind
/// Eq. 12 (robot-balance paper §3.3): `ẍ_cm = ω²(x_cm − x_zmp)` (Eq. 8),
/// `ẋ_zmp = u`, with `u` held over `dt_s`. Returns `(A_d, B_d)` of
/// `x[k+1] = A_d·x[k] + B_d·u[k]` over `[x_cm, ẋ_cm, x_zmp]`.
///
/// The paper discretises by forward Euler at the simulation step (0.01 s,
/// [`crate::LipModel`]); at the MPC's 0.1 s step Euler's error in the
/// unstable mode is ~4 % per period and compounds over the horizon, so the
/// MPC uses the exact map: the top rows of `exp([[A_c, B_c], [0, 0]]·Δt)`
/// (Van Loan's augmented-matrix form of the ZOH integral).
///
/// Errors when `ω² ≤ 0`, `dt_s ≤ 0`, either is not finite, or
/// `ω·dt_s > MAX_OMEGA_DT`.
pub fn discretize(omega_squared_per_s2: f64, dt_s: f64) -> Result<(Matrix3<f64>, Vector3<f64>), MpcError> {
    positive("omega_squared", omega_squared_per_s2)?;
    positive("dt_s", dt_s)?;
    let omega_dt = omega_squared_per_s2.sqrt() * dt_s;
    check(omega_dt <= MAX_OMEGA_DT, "dt_s", dt_s, "ω·dt ≤ 10")?;
    let w2 = omega_squared_per_s2;
    #[rustfmt::skip]
    let m = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        w2,  0.0, -w2, 0.0,
        0.0, 0.0, 0.0, 1.0,
        0.0, 0.0, 0.0, 0.0,
    ) * dt_s;
    let e = m.exp();
    let a = e.fixed_view::<3, 3>(0, 0).into_owned();
    let b = e.fixed_view::<3, 1>(0, 3).into_owned();
    Ok((a, b))
}

/// Why a tick has, or has not, a command. [`MpcStatus::code`] is what a
/// recording stores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MpcStatus {
    /// Solved to clarabel's full tolerances (1e-8).
    #[default]
    Solved,
    /// Stopped by a cap or a numerical difficulty, but within clarabel's
    /// reduced tolerances (~5e-5): the command is given. Falling back to
    /// another law mid-push is a bigger disturbance than that error.
    AlmostSolved,
    /// `max_iterations` reached.
    MaxIterations,
    /// `time_limit_s` reached.
    TimeLimit,
    /// Primal or dual infeasible: with `support_m` set, or numerically for
    /// absurd states far outside the model's range.
    Infeasible,
    /// clarabel failed numerically, made no progress, or gave a non-finite
    /// input; or the solver could not be set up.
    NumericalError,
    /// The estimate or the held command was not finite: nothing was solved.
    NonFiniteInput,
}

impl MpcStatus {
    /// Small integers for recording: 0 solved, 1 almost solved, 2 max
    /// iterations, 3 time limit, 4 infeasible, 5 numerical error, 6
    /// non-finite input.
    pub fn code(self) -> i32 {
        match self {
            MpcStatus::Solved => 0,
            MpcStatus::AlmostSolved => 1,
            MpcStatus::MaxIterations => 2,
            MpcStatus::TimeLimit => 3,
            MpcStatus::Infeasible => 4,
            MpcStatus::NumericalError => 5,
            MpcStatus::NonFiniteInput => 6,
        }
    }

    /// Whether the tick carries a command.
    pub fn is_solved(self) -> bool {
        matches!(self, MpcStatus::Solved | MpcStatus::AlmostSolved)
    }

    pub fn name(self) -> &'static str {
        match self {
            MpcStatus::Solved => "solved",
            MpcStatus::AlmostSolved => "almost_solved",
            MpcStatus::MaxIterations => "max_iterations",
            MpcStatus::TimeLimit => "time_limit",
            MpcStatus::Infeasible => "infeasible",
            MpcStatus::NumericalError => "numerical_error",
            MpcStatus::NonFiniteInput => "non_finite_input",
        }
    }

    fn from_clarabel(s: SolverStatus) -> Self {
        match s {
            SolverStatus::Solved => MpcStatus::Solved,
            SolverStatus::AlmostSolved => MpcStatus::AlmostSolved,
            SolverStatus::MaxIterations => MpcStatus::MaxIterations,
            SolverStatus::MaxTime => MpcStatus::TimeLimit,
            SolverStatus::PrimalInfeasible
            | SolverStatus::DualInfeasible
            | SolverStatus::AlmostPrimalInfeasible
            | SolverStatus::AlmostDualInfeasible => MpcStatus::Infeasible,
            SolverStatus::Unsolved
            | SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::CallbackTerminated => MpcStatus::NumericalError,
        }
    }
}

impl fmt::Display for MpcStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One control tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MpcTick {
    /// The first input `u_0`, m/s, exactly when `status.is_solved()`;
    /// within `±u_max` and `u_held ± a_max·Δt`.
    pub u_m_per_s: Option<f64>,
    pub status: MpcStatus,
    /// Interior point iterations of this solve (0 when nothing was solved).
    pub iterations: u32,
    /// Wall-clock time of the data update and the solve, s. Not
    /// deterministic: keep it out of anything compared bit for bit.
    pub solve_time_s: f64,
}

/// The horizon's plan from the last solved tick, in absolute coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct MpcPrediction {
    /// `[x_cm, ẋ_cm, x_zmp]` at k = 0..N (k = 0 is the estimate).
    pub states: Vec<Vector3<f64>>,
    /// `u_k`, m/s, k = 0..N−1.
    pub inputs: Vec<f64>,
}

/// The dimensions of the QP, for benchmarks and reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QpSize {
    pub variables: usize,
    pub equality_rows: usize,
    pub inequality_rows: usize,
    /// Non-zeros in the upper triangle of P.
    pub p_nonzeros: usize,
    pub a_nonzeros: usize,
}

/// The QP exactly as the law hands it to clarabel, before a tick writes
/// its entries of `b` ([`MpcZmpLaw::tick_entries`]): for a peer solver fed
/// the identical problem (`bin/bench mpc`).
#[derive(Debug, Clone)]
pub struct QpData {
    /// Upper triangle of P, CSC.
    pub p: CscMatrix<f64>,
    pub q: Vec<f64>,
    /// Equality rows first, then the inequality rows, CSC.
    pub a: CscMatrix<f64>,
    pub b: Vec<f64>,
    /// Rows of the zero cone (equalities), then of the non-negative cone.
    pub zero_rows: usize,
    pub nonnegative_rows: usize,
    /// Index of the first input `u_0` in the solution vector.
    pub u0_index: usize,
    /// The settings that differ from clarabel's defaults.
    pub max_iterations: u32,
    pub time_limit_s: f64,
    pub presolve: bool,
}

/// Where each variable and row lives.
#[derive(Debug, Clone, Copy)]
struct Layout {
    n_h: usize,
    support: bool,
}

impl Layout {
    fn x(self, k: usize, i: usize) -> usize {
        3 * k + i
    }

    /// `u_k` for k = −1..N−1, as `k + 1`.
    fn u(self, k_plus_1: usize) -> usize {
        3 * (self.n_h + 1) + k_plus_1
    }

    fn variables(self) -> usize {
        3 * (self.n_h + 1) + 1 + self.n_h
    }

    fn equality_rows(self) -> usize {
        3 * self.n_h + 4
    }

    fn inequality_rows(self) -> usize {
        if self.support { 6 * self.n_h } else { 4 * self.n_h }
    }
}

/// The rows of `b` that change every tick: `x̃_0` (3) and `u_−1` (1).
const TICK_ROWS: [usize; 4] = [0, 1, 2, 3];

/// The QP's fixed data, all of it a function of the configuration.
struct Qp {
    layout: Layout,
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

fn build_qp(c: &MpcConfig, ad: &Matrix3<f64>, bd: &Vector3<f64>) -> Qp {
    let n_h = c.horizon;
    let l = Layout { n_h, support: c.support_m.is_some() };
    let n = l.variables();

    // P = 2·Σ w·a·aᵀ for every squared term w·(aᵀz)², so that ½zᵀPz = J.
    // Entries are kept even when a weight is zero: the pattern then depends
    // only on N, so P could be retuned with `update_P`.
    let (mut pi, mut pj, mut pv) = (Vec::new(), Vec::new(), Vec::new());
    let mut add_p = |terms: &[(usize, f64)], w: f64| {
        for &(r, ar) in terms {
            for &(s, as_) in terms {
                if r <= s {
                    pi.push(r);
                    pj.push(s);
                    pv.push(2.0 * w * ar * as_);
                }
            }
        }
    };
    for k in 1..=n_h {
        add_p(&[(l.x(k, 0), 1.0)], c.tracking_weight_per_m2);
    }
    for k in 0..n_h {
        add_p(&[(l.u(k + 1), 1.0)], c.effort_weight_s2_per_m2);
        add_p(&[(l.u(k + 1), 1.0), (l.u(k), -1.0)], c.rate_weight_s2_per_m2);
    }
    // The divergent component of motion ξ = x_cm + ẋ_cm/ω, the "capture
    // point" of Pratt, Carff, Drakunov & Goswami (Humanoids 2006) and the
    // "extrapolated centre of mass" of Hof, Gazendam & Sinke (J. Biomech.
    // 2005); the DCM of Takenaka et al. (IROS 2009) and Englsberger, Ott &
    // Albu-Schäffer (T-RO 2015). Eq. 8 splits into ξ̇ = ω(ξ − x_zmp), the
    // unstable half, and a stable half: with ξ = x_zmp and the ZMP then
    // held, the CM comes to rest over it. Ending the horizon there makes
    // the plan recoverable beyond its end.
    //
    // A cost, not a hard equality: with |u| ≤ u_max and the rate limit,
    // ξ_N = x_zmp,N is reachable only from a bounded set of states (the
    // capture region). As an equality the QP would be infeasible outside
    // it, i.e. right after a hard push, when a command is needed most and
    // the PD fallback would saturate as well. As a heavy cost the QP stays
    // feasible for every state (without the support limit: u_k = u_−1 for
    // all k always satisfies the limits, the held command being clamped
    // into them) and still drives ξ to the ZMP as hard as the limits allow.
    // (clarabel may still declare it infeasible numerically for absurd
    // states: seen at |x_cm| ~ 1e7 m after a diverged loop.)
    let inv_omega = 1.0 / c.omega_squared().sqrt();
    add_p(&[(l.x(n_h, 0), 1.0), (l.x(n_h, 1), inv_omega), (l.x(n_h, 2), -1.0)], c.terminal_dcm_weight_per_m2);
    let p = CscMatrix::new_from_triplets(n, n, pi, pj, pv);

    let (mut ai, mut aj, mut av) = (Vec::new(), Vec::new(), Vec::new());
    let mut add_a = |row: usize, col: usize, v: f64| {
        if v != 0.0 {
            ai.push(row);
            aj.push(col);
            av.push(v);
        }
    };
    for i in 0..3 {
        add_a(i, l.x(0, i), 1.0);
    }
    add_a(3, l.u(0), 1.0);
    // Eq. 12's structure with the exact A_d, B_d: x̃_{k+1} − A_d·x̃_k − B_d·u_k = 0.
    for k in 0..n_h {
        for i in 0..3 {
            let row = 4 + 3 * k + i;
            add_a(row, l.x(k + 1, i), 1.0);
            for j in 0..3 {
                add_a(row, l.x(k, j), -ad[(i, j)]);
            }
            add_a(row, l.u(k + 1), -bd[i]);
        }
    }
    let mut b = vec![0.0; l.equality_rows()];
    let mut row = l.equality_rows();
    let du_max = c.a_max_m_per_s2 * c.control_period_s;
    for k in 0..n_h {
        for sign in [1.0, -1.0] {
            add_a(row, l.u(k + 1), sign);
            b.push(c.u_max_m_per_s);
            row += 1;
            add_a(row, l.u(k + 1), sign);
            add_a(row, l.u(k), -sign);
            b.push(du_max);
            row += 1;
        }
    }
    if let Some(s) = c.support_m {
        for k in 1..=n_h {
            for sign in [1.0, -1.0] {
                add_a(row, l.x(k, 2), sign);
                add_a(row, l.x(k, 0), -sign);
                b.push(s);
                row += 1;
            }
        }
    }
    debug_assert_eq!(row, l.equality_rows() + l.inequality_rows());
    let a = CscMatrix::new_from_triplets(row, n, ai, aj, av);
    let cones = vec![ZeroConeT(l.equality_rows()), NonnegativeConeT(l.inequality_rows())];
    Qp { layout: l, p, a, b, cones }
}

fn settings(c: &MpcConfig) -> DefaultSettings<f64> {
    // Data updates need the problem as given: no presolve (it would drop
    // rows) and no dropped structural zeros.
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .input_sparse_dropzeros(false)
        .max_iter(c.max_iterations)
        .time_limit(c.time_limit_s)
        .build()
        .expect("every setting given is valid")
}

/// What is rebuilt from the configuration: never serialised.
struct Prepared {
    layout: Layout,
    size: QpSize,
    solver: DefaultSolver<f64>,
    /// Whether the solver's current solution belongs to a solved tick.
    has_solution: bool,
}

/// The MPC-ZMP law: one QP solve per control tick.
///
/// The law keeps no state between ticks other than its configuration: the
/// held command comes in with each call, and every solve starts cold (an
/// interior point method has no warm start). The clarabel solver is built
/// by [`MpcZmpLaw::new`] and kept for the data updates. It cannot be
/// serialised or cloned, so serialisation stores the configuration only,
/// and a deserialised or cloned law builds its solver on the first
/// [`MpcZmpLaw::command`] (or on [`MpcZmpLaw::prepare`], to keep the setup
/// out of a real-time tick). The rebuilt solver gives bit-identical
/// commands: the setup depends on the configuration alone, because the
/// solver is always set up with the same nominal `b` and each tick then
/// writes its own entries.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(into = "MpcConfig", try_from = "MpcConfig"))]
pub struct MpcZmpLaw {
    config: MpcConfig,
    ad: Matrix3<f64>,
    bd: Vector3<f64>,
    prepared: Option<Box<Prepared>>,
}

impl fmt::Debug for MpcZmpLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MpcZmpLaw")
            .field("config", &self.config)
            .field("ad", &self.ad)
            .field("bd", &self.bd)
            .field("prepared", &self.prepared.is_some())
            .finish()
    }
}

impl Clone for MpcZmpLaw {
    /// The clone builds its own solver on first use.
    fn clone(&self) -> Self {
        Self { config: self.config, ad: self.ad, bd: self.bd, prepared: None }
    }
}

impl From<MpcZmpLaw> for MpcConfig {
    fn from(law: MpcZmpLaw) -> Self {
        law.config
    }
}

impl TryFrom<MpcConfig> for MpcZmpLaw {
    type Error = MpcError;

    /// Validates, but leaves the solver to the first use.
    fn try_from(config: MpcConfig) -> Result<Self, MpcError> {
        Self::unprepared(config)
    }
}

impl MpcZmpLaw {
    /// Validates `config` and builds the QP and its solver.
    pub fn new(config: MpcConfig) -> Result<Self, MpcError> {
        let mut law = Self::unprepared(config)?;
        law.prepare()?;
        Ok(law)
    }

    fn unprepared(config: MpcConfig) -> Result<Self, MpcError> {
        config.validate()?;
        let (ad, bd) = discretize(config.omega_squared(), config.control_period_s)?;
        Ok(Self { config, ad, bd, prepared: None })
    }

    /// Builds the solver if this law has none (after deserialisation or a
    /// clone). Idempotent.
    pub fn prepare(&mut self) -> Result<(), MpcError> {
        if self.prepared.is_none() {
            let qp = build_qp(&self.config, &self.ad, &self.bd);
            let size = QpSize {
                variables: qp.layout.variables(),
                equality_rows: qp.layout.equality_rows(),
                inequality_rows: qp.layout.inequality_rows(),
                p_nonzeros: qp.p.nnz(),
                a_nonzeros: qp.a.nnz(),
            };
            let q = vec![0.0; size.variables];
            let solver = DefaultSolver::new(&qp.p, &q, &qp.a, &qp.b, &qp.cones, settings(&self.config))
                .map_err(|e| MpcError::Setup(e.to_string()))?;
            self.prepared = Some(Box::new(Prepared { layout: qp.layout, size, solver, has_solution: false }));
        }
        Ok(())
    }

    /// Whether the solver is built.
    pub fn is_prepared(&self) -> bool {
        self.prepared.is_some()
    }

    pub fn config(&self) -> &MpcConfig {
        &self.config
    }

    /// `(A_d, B_d)`, the exact discretisation at the control period
    /// ([`discretize`]).
    pub fn discrete_model(&self) -> (Matrix3<f64>, Vector3<f64>) {
        (self.ad, self.bd)
    }

    /// The QP's dimensions (they depend on the configuration only).
    pub fn qp_size(&self) -> QpSize {
        let l = Layout { n_h: self.config.horizon, support: self.config.support_m.is_some() };
        match &self.prepared {
            Some(p) => p.size,
            None => {
                let qp = build_qp(&self.config, &self.ad, &self.bd);
                QpSize {
                    variables: l.variables(),
                    equality_rows: l.equality_rows(),
                    inequality_rows: l.inequality_rows(),
                    p_nonzeros: qp.p.nnz(),
                    a_nonzeros: qp.a.nnz(),
                }
            }
        }
    }

    /// Solves the QP from the estimate `x_hat = [x̂_cm, x̂̇_cm, x̂_zmp]` and the
    /// command currently held, `u_held` (`u_−1`). A held command beyond
    /// `±u_max` enters as `±u_max`: the treads cannot run faster, and the
    /// QP would otherwise be infeasible through no fault of the state.
    ///
    /// Never panics and never returns a non-finite command: a non-finite
    /// input gives [`MpcStatus::NonFiniteInput`] without solving.
    pub fn command(&mut self, x_hat: &Vector3<f64>, u_held: f64) -> MpcTick {
        let not_solved = |status| MpcTick { u_m_per_s: None, status, iterations: 0, solve_time_s: 0.0 };
        if !(x_hat.iter().all(|v| v.is_finite()) && u_held.is_finite()) {
            if let Some(p) = &mut self.prepared {
                p.has_solution = false;
            }
            return not_solved(MpcStatus::NonFiniteInput);
        }
        if self.prepare().is_err() {
            return not_solved(MpcStatus::NumericalError);
        }
        let entries = self.tick_entries(x_hat, u_held);
        let c = &self.config;
        let p = self.prepared.as_mut().expect("prepared above");
        p.has_solution = false;
        let u_max = c.u_max_m_per_s;
        let u_held = entries[3].1;

        let start = Instant::now();
        let (rows, values): (Vec<usize>, Vec<f64>) = entries.into_iter().unzip();
        if p.solver.update_b(&zip(rows.iter(), values.iter())).is_err() {
            return not_solved(MpcStatus::NumericalError);
        }
        // clarabel 0.11.1 checks `time_limit` against the sum of all its
        // timers, and a kept solver's "setup" and "post-process" timers are
        // never reset: the limit would include the setup and creep by every
        // earlier solve's post-processing, until (after ~2000 ticks at a
        // 1 ms cap, here) every solve stops at iteration 0. Fresh timers
        // make it the limit of this solve alone.
        p.solver.timers = Some(Timers::default());
        p.solver.solve();
        let solve_time_s = start.elapsed().as_secs_f64();

        let sol = &p.solver.solution;
        let mut status = MpcStatus::from_clarabel(sol.status);
        let mut u = None;
        if status.is_solved() {
            let u0 = sol.x[p.layout.u(1)];
            if u0.is_finite() {
                // Interior point iterates meet the bounds only to the
                // feasibility tolerance; the treads get them exactly.
                let du = c.a_max_m_per_s2 * c.control_period_s;
                let lo = (-u_max).max(u_held - du);
                let hi = u_max.min(u_held + du);
                u = Some(u0.clamp(lo, hi));
                p.has_solution = true;
            } else {
                status = MpcStatus::NumericalError;
            }
        }
        MpcTick { u_m_per_s: u, status, iterations: sol.iterations, solve_time_s }
    }

    /// The entries of `b` a tick from `x_hat` and `u_held` writes, as
    /// `(row, value)`: the estimate relative to the target and the held
    /// command, clamped into `±u_max` (see [`MpcZmpLaw::command`]).
    pub fn tick_entries(&self, x_hat: &Vector3<f64>, u_held: f64) -> [(usize, f64); 4] {
        let c = &self.config;
        let u_max = c.u_max_m_per_s;
        let x_des = c.x_cm_des_m;
        let values = [x_hat[0] - x_des, x_hat[1], x_hat[2] - x_des, u_held.clamp(-u_max, u_max)];
        [0, 1, 2, 3].map(|i| (TICK_ROWS[i], values[i]))
    }

    /// The QP and the settings this law solves it with, for a peer solver.
    pub fn qp_data(&self) -> QpData {
        let qp = build_qp(&self.config, &self.ad, &self.bd);
        let s = settings(&self.config);
        QpData {
            q: vec![0.0; qp.layout.variables()],
            zero_rows: qp.layout.equality_rows(),
            nonnegative_rows: qp.layout.inequality_rows(),
            u0_index: qp.layout.u(1),
            p: qp.p,
            a: qp.a,
            b: qp.b,
            max_iterations: s.max_iter,
            time_limit_s: s.time_limit,
            presolve: s.presolve_enable,
        }
    }

    /// The plan of the last tick, if it was solved (allocates; not for the
    /// real-time path). `None` before the first solve after a rebuild.
    pub fn prediction(&self) -> Option<MpcPrediction> {
        let p = self.prepared.as_ref().filter(|p| p.has_solution)?;
        let x = &p.solver.solution.x;
        let l = p.layout;
        let d = self.config.x_cm_des_m;
        let states = (0..=l.n_h).map(|k| Vector3::new(x[l.x(k, 0)] + d, x[l.x(k, 1)], x[l.x(k, 2)] + d)).collect();
        let inputs = (0..l.n_h).map(|k| x[l.u(k + 1)]).collect();
        Some(MpcPrediction { states, inputs })
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector, RowDVector};

    use super::*;
    use crate::LipModel;

    /// The parameter table's law without its support bound, capped at
    /// 1 ms a solve: the configuration these tests were written against.
    fn config() -> MpcConfig {
        MpcConfig { support_m: None, time_limit_s: 1e-3, ..MpcConfig::default() }
    }

    /// No time cap: a test machine running tests in parallel can stall a
    /// solve past 1 ms, and the tests compare results bit for bit.
    fn uncapped(c: MpcConfig) -> MpcConfig {
        MpcConfig { time_limit_s: f64::INFINITY, max_iterations: 100, ..c }
    }

    fn law(c: MpcConfig) -> MpcZmpLaw {
        MpcZmpLaw::new(uncapped(c)).expect("valid config")
    }

    /// Continuous solution of Eq. 8 with `u` constant: `e = x_cm − x_zmp`
    /// obeys `ë = ω²e`, `ė = ẋ_cm − u`.
    fn continuous(w2: f64, x0: Vector3<f64>, u: f64, t: f64) -> Vector3<f64> {
        let w = w2.sqrt();
        let (e0, v0, z0) = (x0[0] - x0[2], x0[1], x0[2]);
        let (ch, sh) = ((w * t).cosh(), (w * t).sinh());
        let e = e0 * ch + (v0 - u) / w * sh;
        let v = u + e0 * w * sh + (v0 - u) * ch;
        Vector3::new(z0 + u * t + e, v, z0 + u * t)
    }

    #[test]
    fn discretization_is_the_continuous_solution_at_dt() {
        for (w2, dt) in [(10.0, 0.1), (10.0, 0.01), (9.806, 0.5), (2.5, 2.0)] {
            let (ad, bd) = discretize(w2, dt).unwrap();
            for (x0, u) in [
                (Vector3::new(0.1, 0.0, 0.0), 0.0),
                (Vector3::new(0.0, 0.0, 0.0), 1.0),
                (Vector3::new(-0.3, 0.7, 0.2), -2.0),
                (Vector3::new(1.0, -1.0, 1.5), 0.4),
            ] {
                let got = ad * x0 + bd * u;
                let want = continuous(w2, x0, u, dt);
                let scale = want.norm().max(1.0);
                assert!((got - want).norm() < 1e-13 * scale, "w2={w2} dt={dt}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn discretization_agrees_with_eq12_euler_to_first_order() {
        // Eq. 12 is the first-order (Euler) form of the same model: the two
        // differ by O(Δt²), and B_d's x_zmp entry is exactly Δt.
        let m = LipModel { dt_s: 1e-4, ..LipModel::default() };
        let (ad, bd) = discretize(m.omega_squared(), m.dt_s).unwrap();
        assert!((ad - m.a()).amax() < 10.0 * m.omega_squared() * m.dt_s * m.dt_s);
        assert!((bd - m.b()).amax() < 10.0 * m.omega_squared() * m.dt_s * m.dt_s);
        assert!((bd[2] - m.dt_s).abs() < 1e-18);
    }

    #[test]
    fn validate_names_the_field() {
        let bad = |c: MpcConfig| match c.validate() {
            Err(MpcError::OutOfRange { field, .. }) => field,
            other => panic!("expected an error, got {other:?}"),
        };
        let d = config();
        assert!(d.validate().is_ok());
        assert_eq!(bad(MpcConfig { horizon: 1, ..d }), "horizon");
        assert_eq!(bad(MpcConfig { horizon: MAX_HORIZON + 1, ..d }), "horizon");
        assert_eq!(bad(MpcConfig { control_period_s: 0.0, ..d }), "control_period_s");
        assert_eq!(bad(MpcConfig { control_period_s: 5.0, ..d }), "control_period_s");
        assert_eq!(bad(MpcConfig { mass_kg: f64::NAN, ..d }), "mass_kg");
        assert_eq!(bad(MpcConfig { z_cm_m: -1.0, ..d }), "z_cm_m");
        assert_eq!(bad(MpcConfig { x_cm_des_m: f64::INFINITY, ..d }), "x_cm_des_m");
        assert_eq!(bad(MpcConfig { effort_weight_s2_per_m2: -1e-3, ..d }), "effort_weight_s2_per_m2");
        assert_eq!(bad(MpcConfig { terminal_dcm_weight_per_m2: f64::NAN, ..d }), "terminal_dcm_weight_per_m2");
        assert_eq!(bad(MpcConfig { u_max_m_per_s: 0.0, ..d }), "u_max_m_per_s");
        assert_eq!(bad(MpcConfig { a_max_m_per_s2: f64::INFINITY, ..d }), "a_max_m_per_s2");
        assert_eq!(bad(MpcConfig { support_m: Some(0.0), ..d }), "support_m");
        assert_eq!(bad(MpcConfig { max_iterations: 0, ..d }), "max_iterations");
        assert_eq!(bad(MpcConfig { time_limit_s: f64::NAN, ..d }), "time_limit_s");
        assert!(MpcConfig { time_limit_s: f64::INFINITY, ..d }.validate().is_ok());
        assert!(MpcZmpLaw::new(MpcConfig { horizon: 0, ..d }).is_err());
    }

    #[test]
    fn qp_has_the_documented_size() {
        let s = MpcZmpLaw::new(config()).unwrap().qp_size();
        assert_eq!((s.variables, s.equality_rows, s.inequality_rows), (84, 64, 80));
        let c = MpcConfig { support_m: Some(0.2), ..config() };
        let unbuilt = MpcZmpLaw::try_from(c).unwrap();
        assert!(!unbuilt.is_prepared());
        let s2 = unbuilt.qp_size();
        assert_eq!(s2.inequality_rows, 120);
        assert_eq!(s2, MpcZmpLaw::new(c).unwrap().qp_size());
    }

    /// The same problem condensed by hand (inputs only, states eliminated
    /// through A_d, B_d) and its stationarity condition `H·u = −g` solved
    /// densely: independent of the sparse matrices the law builds.
    fn condensed_optimum(c: &MpcConfig, x0: Vector3<f64>, u_held: f64) -> DVector<f64> {
        let n = c.horizon;
        let (ad, bd) = discretize(c.omega_squared(), c.control_period_s).unwrap();
        let x0 = x0 - Vector3::new(c.x_cm_des_m, 0.0, c.x_cm_des_m);
        let mut h = DMatrix::<f64>::zeros(n, n);
        let mut g = DVector::<f64>::zeros(n);
        // x_k = F·x0 + G·u, kept as running (F·x0, G).
        let mut fx = x0;
        let mut gm = DMatrix::<f64>::zeros(3, n);
        // Adds w·(row·u + r0)² to uᵀHu + 2gᵀu.
        fn add(row: RowDVector<f64>, r0: f64, w: f64, h: &mut DMatrix<f64>, g: &mut DVector<f64>) {
            *h += w * row.transpose() * &row;
            *g += w * r0 * row.transpose();
        }
        for k in 0..n {
            let mut next = &DMatrix::from_fn(3, 3, |i, j| ad[(i, j)]) * &gm;
            for i in 0..3 {
                next[(i, k)] += bd[i];
            }
            gm = next;
            fx = ad * fx;
            add(gm.row(0).into_owned(), fx[0], c.tracking_weight_per_m2, &mut h, &mut g);
            let mut e = RowDVector::zeros(n);
            e[k] = 1.0;
            add(e.clone(), 0.0, c.effort_weight_s2_per_m2, &mut h, &mut g);
            let mut d = e;
            if k > 0 {
                d[k - 1] = -1.0;
            }
            add(d, if k == 0 { -u_held } else { 0.0 }, c.rate_weight_s2_per_m2, &mut h, &mut g);
        }
        let w = c.omega_squared().sqrt();
        let row = gm.row(0) + gm.row(1) / w - gm.row(2);
        add(row.into_owned(), fx[0] + fx[1] / w - fx[2], c.terminal_dcm_weight_per_m2, &mut h, &mut g);
        h.cholesky().expect("H is positive definite").solve(&(-g))
    }

    #[test]
    fn unconstrained_optimum_matches_the_condensed_solution() {
        for (n, x0, u_held, x_des) in [
            (5, Vector3::new(0.05, 0.0, 0.0), 0.0, 0.0),
            (8, Vector3::new(0.02, -0.1, 0.01), 0.3, 0.1),
            (20, Vector3::new(0.1, 0.0, 0.0), 0.0, 0.0),
        ] {
            // Limits far away: the optimum is the unconstrained one.
            let c = MpcConfig { horizon: n, x_cm_des_m: x_des, u_max_m_per_s: 1e3, a_max_m_per_s2: 1e5, ..config() };
            let mut l = law(c);
            let tick = l.command(&x0, u_held);
            assert_eq!(tick.status, MpcStatus::Solved);
            let want = condensed_optimum(&c, x0, u_held);
            let got = l.prediction().unwrap().inputs;
            for k in 0..n {
                assert!((got[k] - want[k]).abs() < 1e-6, "N={n} k={k}: {} vs {}", got[k], want[k]);
            }
            assert_eq!(tick.u_m_per_s.unwrap(), got[0]);
            // The predicted states follow the exact model.
            let pred = l.prediction().unwrap();
            let (ad, bd) = l.discrete_model();
            assert!((pred.states[0] - x0).amax() < 1e-9);
            for k in 0..n {
                let step = ad * pred.states[k] + bd * pred.inputs[k];
                assert!((pred.states[k + 1] - step).amax() < 1e-8);
            }
        }
    }

    #[test]
    fn with_only_effort_weighted_the_optimum_is_zero() {
        // Only effort weighted: the optimum is u = 0, the held command
        // notwithstanding (within the rate limit).
        let c = MpcConfig {
            horizon: 2,
            tracking_weight_per_m2: 0.0,
            rate_weight_s2_per_m2: 0.0,
            terminal_dcm_weight_per_m2: 0.0,
            ..config()
        };
        let tick = law(c).command(&Vector3::new(0.1, 0.2, 0.0), 1.0);
        assert_eq!(tick.status, MpcStatus::Solved);
        assert!(tick.u_m_per_s.unwrap().abs() < 1e-7);
    }

    #[test]
    fn speed_limit_is_met_exactly_when_active() {
        let mut l = law(config());
        for (x0, sign) in [(Vector3::new(0.2, 1.0, 0.0), 1.0), (Vector3::new(-0.2, -1.0, 0.0), -1.0)] {
            let tick = l.command(&x0, 0.0);
            assert_eq!(tick.status, MpcStatus::Solved);
            let u = tick.u_m_per_s.unwrap();
            assert!((u - sign * 3.0).abs() < 1e-7, "u0 = {u}");
            assert!(u.abs() <= 3.0);
            let plan = l.prediction().unwrap();
            assert!(plan.inputs.iter().all(|u| u.abs() <= 3.0 + 1e-7));
        }
    }

    #[test]
    fn rate_limit_binds_the_first_input() {
        let c = MpcConfig { a_max_m_per_s2: 5.0, ..config() };
        let mut l = law(c);
        let tick = l.command(&Vector3::new(0.2, 1.0, 0.0), -1.0);
        // The plan wants full speed forward; from −1 m/s it may move 0.5.
        assert!((tick.u_m_per_s.unwrap() - (-0.5)).abs() < 1e-7, "{tick:?}");
    }

    #[test]
    fn a_held_command_beyond_the_limit_is_taken_at_the_limit() {
        let c = MpcConfig { a_max_m_per_s2: 5.0, ..config() };
        let tick = law(c).command(&Vector3::new(-0.2, -1.0, 0.0), 7.0);
        assert_eq!(tick.status, MpcStatus::Solved);
        assert!((tick.u_m_per_s.unwrap() - 2.5).abs() < 1e-7, "{tick:?}");
    }

    #[test]
    fn non_finite_inputs_are_not_solved() {
        let mut l = law(config());
        for (x, u) in [
            (Vector3::new(f64::NAN, 0.0, 0.0), 0.0),
            (Vector3::new(0.0, f64::INFINITY, 0.0), 0.0),
            (Vector3::new(0.0, 0.0, f64::NEG_INFINITY), 0.0),
            (Vector3::new(0.1, 0.0, 0.0), f64::NAN),
            (Vector3::new(0.1, 0.0, 0.0), f64::INFINITY),
        ] {
            let tick = l.command(&x, u);
            assert_eq!(tick, MpcTick { u_m_per_s: None, status: MpcStatus::NonFiniteInput, ..MpcTick::default() });
            assert_eq!(tick.status.code(), 6);
            assert!(l.prediction().is_none());
        }
        // And the law still works afterwards.
        assert_eq!(l.command(&Vector3::new(0.1, 0.0, 0.0), 0.0).status, MpcStatus::Solved);
        // Absurd but finite estimates: a status, a finite command or none.
        for x in [Vector3::new(1e300, 0.0, 0.0), Vector3::new(0.0, -1e200, 1e150)] {
            let tick = l.command(&x, 0.0);
            assert!(tick.u_m_per_s.is_none_or(|u| u.is_finite() && u.abs() <= 3.0), "{tick:?}");
        }
    }

    #[test]
    fn caps_and_infeasibility_give_their_status() {
        let x = Vector3::new(0.1, 0.0, 0.0);
        let tick = MpcZmpLaw::new(MpcConfig { max_iterations: 1, ..config() }).unwrap().command(&x, 0.0);
        assert_eq!((tick.status, tick.u_m_per_s, tick.iterations), (MpcStatus::MaxIterations, None, 1));
        let tick = MpcZmpLaw::new(MpcConfig { time_limit_s: 1e-12, ..config() }).unwrap().command(&x, 0.0);
        assert_eq!((tick.status, tick.u_m_per_s), (MpcStatus::TimeLimit, None));
        // A lean of 0.5 m cannot get inside a 5 cm support in one period.
        let c = MpcConfig { support_m: Some(0.05), ..config() };
        let tick = law(c).command(&Vector3::new(0.5, 0.0, 0.0), 0.0);
        assert_eq!((tick.status, tick.u_m_per_s), (MpcStatus::Infeasible, None));
        // Inside it, the support limit holds along the plan.
        let mut l = law(c);
        assert_eq!(l.command(&Vector3::new(0.04, 0.1, 0.0), 0.0).status, MpcStatus::Solved);
        let plan = l.prediction().unwrap();
        assert!(plan.states[1..].iter().all(|x| (x[2] - x[0]).abs() <= 0.05 + 1e-7));
        let codes: Vec<i32> = [
            MpcStatus::Solved,
            MpcStatus::AlmostSolved,
            MpcStatus::MaxIterations,
            MpcStatus::TimeLimit,
            MpcStatus::Infeasible,
            MpcStatus::NumericalError,
            MpcStatus::NonFiniteInput,
        ]
        .iter()
        .map(|s| s.code())
        .collect();
        assert_eq!(codes, [0, 1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn the_time_limit_counts_this_solve_only() {
        // clarabel's own clock for a solve lies inside ours: it must not
        // carry the setup or earlier solves (see `command`).
        let mut l = law(config());
        for (x, u) in inputs().iter().cycle().take(300) {
            let t = l.command(x, *u);
            let clarabel_s = l.prepared.as_ref().unwrap().solver.info.solve_time;
            assert!(clarabel_s <= t.solve_time_s, "{clarabel_s} > {}", t.solve_time_s);
        }
    }

    /// 100 ticks of the exact linear model (Eq. 12 discretised without
    /// error at the control period, the MPC's command held for each) from
    /// `x0`, feeding the command back as the held one.
    fn closed_loop(l: &mut MpcZmpLaw, x0: Vector3<f64>, ticks: usize) -> (Vec<Vector3<f64>>, Vec<MpcTick>) {
        let (ad, bd) = l.discrete_model();
        let (mut x, mut u) = (x0, 0.0);
        let (mut xs, mut ts) = (vec![x], Vec::new());
        for _ in 0..ticks {
            let t = l.command(&x, u);
            u = t.u_m_per_s.expect("every tick solves");
            x = ad * x + bd * u;
            xs.push(x);
            ts.push(t);
        }
        (xs, ts)
    }

    #[test]
    fn closed_loop_on_the_linear_model_returns_the_cm_to_the_target() {
        let mut l = law(config());
        let (xs, ts) = closed_loop(&mut l, Vector3::new(0.1, 0.0, 0.0), 100);
        assert!(ts.iter().all(|t| t.status == MpcStatus::Solved));
        assert!(ts.iter().all(|t| t.u_m_per_s.unwrap().abs() <= 3.0));
        let last = xs.last().unwrap();
        assert!(last[0].abs() < 1e-4 && last[1].abs() < 1e-4 && last[2].abs() < 1e-4, "{last}");
        // Settled within 3 s: 30 ticks.
        assert!(xs[30..].iter().all(|x| x[0].abs() < 2e-3), "{:?}", &xs[25..35]);
        // A desired position elsewhere: the robot drives there and stops.
        let mut l = law(MpcConfig { x_cm_des_m: 0.5, ..config() });
        let (xs, _) = closed_loop(&mut l, Vector3::zeros(), 100);
        let last = xs.last().unwrap();
        assert!((last[0] - 0.5).abs() < 1e-4 && last[1].abs() < 1e-4 && (last[2] - 0.5).abs() < 1e-4, "{last}");
    }

    #[test]
    fn a_push_at_the_speed_limit_is_recovered_within_the_limit() {
        // 1.2 m/s of CM velocity (a 120 N·s push on 100 kg) from rest.
        let mut l = law(config());
        let (xs, ts) = closed_loop(&mut l, Vector3::new(0.0, 1.2, 0.0), 100);
        let peak = ts.iter().map(|t| t.u_m_per_s.unwrap().abs()).fold(0.0, f64::max);
        assert!(peak > 3.0 - 1e-7 && peak <= 3.0, "the limit binds: {peak}");
        assert!(ts.iter().all(|t| t.status == MpcStatus::Solved));
        let last = xs.last().unwrap();
        assert!(last[0].abs() < 1e-3 && last[1].abs() < 1e-3, "{last}");
    }

    fn inputs() -> Vec<(Vector3<f64>, f64)> {
        // A fixed pseudo-random walk of estimates and held commands.
        let mut s = 0x2545_f491_4f6c_dd1d_u64;
        let mut r = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        (0..60).map(|_| (Vector3::new(0.4 * r(), 2.0 * r(), 0.4 * r()), 6.0 * r())).collect()
    }

    fn commands(l: &mut MpcZmpLaw) -> Vec<(Option<u64>, MpcStatus, u32)> {
        inputs()
            .iter()
            .map(|(x, u)| {
                let t = l.command(x, *u);
                (t.u_m_per_s.map(f64::to_bits), t.status, t.iterations)
            })
            .collect()
    }

    #[test]
    fn same_inputs_give_bit_identical_commands() {
        let c = MpcConfig { support_m: Some(0.3), ..config() };
        let first = commands(&mut law(c));
        assert_eq!(first, commands(&mut law(c)));
        // Interleaving other solves on the same solver changes nothing:
        // every solve starts cold.
        let mut l = law(c);
        let interleaved: Vec<_> = inputs()
            .iter()
            .map(|(x, u)| {
                l.command(&(-x), -u);
                let t = l.command(x, *u);
                (t.u_m_per_s.map(f64::to_bits), t.status, t.iterations)
            })
            .collect();
        assert_eq!(first, interleaved);
        assert!(first.iter().filter(|t| t.0.is_some()).count() > 40);
    }

    #[test]
    fn a_rebuilt_solver_gives_bit_identical_commands() {
        // What deserialisation does, without the serde feature: the clone
        // has no solver and builds it on first use.
        let mut original = law(config());
        let head = commands(&mut original);
        let mut copy = original.clone();
        assert!(!copy.is_prepared());
        assert_eq!(commands(&mut copy), commands(&mut original));
        assert_eq!(head, commands(&mut original));
    }

    #[cfg(feature = "serde")]
    #[test]
    fn a_deserialized_law_gives_bit_identical_commands() {
        let mut original = law(MpcConfig { support_m: Some(0.3), x_cm_des_m: 0.05, ..config() });
        let seq = inputs();
        for (x, u) in &seq[..10] {
            original.command(x, *u);
        }
        let bytes = postcard::to_stdvec(&original).unwrap();
        let mut restored: MpcZmpLaw = postcard::from_bytes(&bytes).unwrap();
        assert!(!restored.is_prepared());
        assert_eq!(restored.config(), original.config());
        for (x, u) in &seq[10..] {
            let (a, b) = (original.command(x, *u), restored.command(x, *u));
            assert_eq!(a.u_m_per_s.map(f64::to_bits), b.u_m_per_s.map(f64::to_bits));
            assert_eq!((a.status, a.iterations), (b.status, b.iterations));
        }
        // An invalid configuration does not deserialise.
        let bad = MpcConfig { horizon: 1, ..config() };
        let bytes = postcard::to_stdvec(&bad).unwrap();
        assert!(postcard::from_bytes::<MpcZmpLaw>(&bytes).is_err());
    }

    #[test]
    fn the_law_can_move_between_threads() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<MpcZmpLaw>();
    }
}
