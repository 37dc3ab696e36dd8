//! Noise identification: a maximum-likelihood fit of the whole Allan
//! variance model to the measured curve (redundant-IMU paper §5.5.1–5.5.6),
//! its tests and intervals weighed by the overlapping estimator's own
//! statistics (see [`identify`]).
//!
//! Why a fit rather than reading slopes: with the Xsens MT-i's Table 3
//! values the bias-instability bump of the Eq. 54 process (a new `N(0, σ²)`
//! value held for `T`) peaks at only ≈0.70·σ and lies under the white noise
//! on every axis, so the minimum of the curve reads σ 6–8× too low for the
//! accelerometers. The process leaves its mark instead as a step of `σ²·T/τ`
//! in the white-noise level around `τ ≈ T`, which only a model of its exact
//! Allan variance can weigh.
//!
//! The model (Eq. 64, 66, 70, 72, and the held process below):
//!
//! `AVAR(τ) = 3Q²/τ² + N²·w(τ) + σ²·g_T(τ) + K²·τ/3 + R²·τ²/2`
//!
//! with `w(τ) = 1/τ` (or the exact value for white noise through a
//! first-order filter, when the bandwidth is given), all coefficients ≥ 0,
//! each tau weighted by its degrees of freedom (Eq. 74's, or the
//! overlapping estimator's from [`super::avar_covariance`]), `T` scanned
//! on a log grid.

use nalgebra::DMatrix;

use super::AllanCurve;
use super::covariance::{NoiseModel, avar_covariance};
pub use super::terms::Term;
use super::terms::held_sum_variance;

/// How to fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifyOptions {
    /// Taus shorter than this many samples are left out.
    pub min_m: usize,
    /// The sensor's first-order bandwidth, Hz, when its filter colours the
    /// white noise: the white-noise term then carries the filter exactly
    /// (a discrete first-order low-pass, `α = 1 − e^(−2π·f·dt)`), so the
    /// short taus, where the filter bends the −½ slope, still count. `None`
    /// for white noise added after the filter (as the testbed's IMU model
    /// does) or a bandwidth far above the rate.
    pub bandwidth_hz: Option<f64>,
    /// A term (or the hold time with the bias instability) is kept only if
    /// it lowers the deviance by more than the square of this: a
    /// likelihood-ratio test at this many sigma.
    pub significance_sigmas: f64,
    /// The width of the reported intervals, in sigma (deviance within its
    /// square of the best fit): 2 ≈ 95 %, 3 ≈ 99.7 %.
    pub interval_sigmas: f64,
    /// Weigh the taus by the overlapping estimator's own statistics (its
    /// degrees of freedom and the covariance between taus, see
    /// [`identify`]); `false` treats them as independent with Eq. 74's
    /// bars, the earlier fit, whose intervals are too narrow.
    pub correlated_taus: bool,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self { min_m: 1, bandwidth_hz: None, significance_sigmas: 2.0, interval_sigmas: 2.0, correlated_taus: true }
    }
}

/// One identified term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TermFit {
    /// The Allan-variance coefficient (`Q²`, `N²`, `σ²`, `K²`, `R²`).
    pub coefficient: f64,
    pub coefficient_std_err: f64,
    /// Its parameter in the slope-reading convention (`Q`, `N`, `σ_BI`,
    /// `K`, `R`), the column's unit (per √s, per s … as the term has it).
    pub value: f64,
    /// `std_err(c) / (2√c)`, first order.
    pub value_std_err: f64,
}

impl TermFit {
    fn new(c: f64, se: f64) -> Self {
        let value = c.sqrt();
        Self { coefficient: c, coefficient_std_err: se, value, value_std_err: se / (2.0 * value) }
    }
}

/// What [`identify`] found. A term is `None` when the fit does not need it
/// (not significant, or its best coefficient is zero).
#[derive(Debug, Clone, PartialEq)]
pub struct Identified {
    pub quantization: Option<TermFit>,
    pub white_noise: Option<TermFit>,
    /// `value` is σ of the Eq. 54 process (as Table 3 lists it).
    pub bias_instability: Option<TermFit>,
    /// T of the Eq. 54 process, s.
    pub bias_instability_tau_s: Option<f64>,
    /// The slope-reading figure: the fitted term's flat (peak) ADEV / 0.664
    /// (Eq. 68), what reading the curve would give if nothing buried it.
    pub bias_instability_flat: Option<f64>,
    pub random_walk: Option<TermFit>,
    pub rate_ramp: Option<TermFit>,
    /// Each term's profile-likelihood interval, in `value` units: the values
    /// the data allow at `interval_sigmas` (deviance within `k²`, or with
    /// `correlated_taus` `k²·λ`, of the best fit; see [`identify`]). A term
    /// the fit leaves out gets `[0, upper limit]`: buried under the others,
    /// not shown absent.
    pub intervals: Vec<(Term, [f64; 2])>,
    /// Weighted residual sum of squares under the fit's own bars, the gamma
    /// deviance, and the degrees of freedom.
    pub chi2: f64,
    pub deviance: f64,
    pub dof: usize,
    /// The taus the fit used, s.
    pub fitted_taus_s: Vec<f64>,
    /// The degrees of freedom each of those was weighed with: Eq. 74's
    /// `N/m − 1`, or with `correlated_taus` the overlapping estimator's.
    pub edf: Vec<f64>,
    /// Whether the dependence between taus was weighed (see [`identify`]).
    pub correlated_taus: bool,
    rate_hz: f64,
    bandwidth_hz: Option<f64>,
}

impl Identified {
    /// Term `t`'s interval (see [`Identified::intervals`]).
    pub fn interval(&self, t: Term) -> Option<[f64; 2]> {
        self.intervals.iter().find(|(x, _)| *x == t).map(|(_, i)| *i)
    }

    pub fn term(&self, t: Term) -> Option<&TermFit> {
        match t {
            Term::Quantization => self.quantization.as_ref(),
            Term::WhiteNoise => self.white_noise.as_ref(),
            Term::BiasInstability => self.bias_instability.as_ref(),
            Term::RandomWalk => self.random_walk.as_ref(),
            Term::RateRamp => self.rate_ramp.as_ref(),
        }
    }

    /// One identified term's Allan deviation at `tau_s` (rounded to whole
    /// samples), for plotting; `None` when the term is not identified.
    pub fn term_adev(&self, t: Term, tau_s: f64) -> Option<f64> {
        let fit = self.term(t)?;
        let basis = Basis { rate_hz: self.rate_hz, bandwidth_hz: self.bandwidth_hz };
        let m = (tau_s * self.rate_hz).round().max(1.0);
        Some((fit.coefficient * basis.value(t, m, self.bias_instability_tau_s.unwrap_or(1.0))).sqrt())
    }

    /// The whole model's Allan deviation at `tau_s`.
    pub fn model_adev(&self, tau_s: f64) -> f64 {
        Term::ALL.iter().filter_map(|&t| self.term_adev(t, tau_s)).map(|a| a * a).sum::<f64>().sqrt()
    }
}

/// Allan variance, per unit σ², of the Eq. 54 process sampled at whole
/// samples: a new value every `period` samples (any real `period` ≥ 0, the
/// boundaries at a uniformly random phase), at a cluster of `m` samples.
///
/// Two samples `k` apart share a value with probability `max(0, 1 − k/L)`,
/// so the autocovariance is that triangle. With `V(m)` the variance of a
/// sum of `m` samples, the Allan variance of cluster means is
/// `(4V(m) − V(2m)) / (2m²)` (two adjacent sums `A`, `B`:
/// `E(B − A)² = 4V(m) − V(2m)`). Long taus give `≈ L/m`, white noise of
/// density `σ²·T`; short ones `(2m² + 1)/(3Lm)`, rising.
pub fn bias_instability_avar(m: f64, period: f64) -> f64 {
    // The largest lag with a non-zero autocovariance.
    let k_max = (period.ceil() - 1.0).max(0.0);
    if 2.0 * m - 1.0 <= k_max {
        // No truncation in V(m) nor V(2m): the closed form avoids the
        // cancellation of 4V(m) − V(2m) when m ≪ L.
        return (2.0 * m * m + 1.0) / (3.0 * period * m);
    }
    let v = |m: f64| held_sum_variance(m, period);
    (4.0 * v(m) - v(2.0 * m)) / (2.0 * m * m)
}

/// Term `t`'s Allan variance per unit coefficient at a cluster of `m`
/// samples: the model's column, for checks and plots.
pub fn term_avar(t: Term, m: f64, rate_hz: f64, bandwidth_hz: Option<f64>, t_bi_s: f64) -> f64 {
    Basis { rate_hz, bandwidth_hz }.value(t, m, t_bi_s)
}

/// The model's columns at one tau.
#[derive(Debug, Clone, Copy)]
struct Basis {
    rate_hz: f64,
    bandwidth_hz: Option<f64>,
}

impl Basis {
    /// Term `t`'s Allan variance per unit coefficient at `m` samples, with
    /// the bias-instability period `t_bi_s`.
    fn value(&self, t: Term, m: f64, t_bi_s: f64) -> f64 {
        let tau = m / self.rate_hz;
        match t {
            Term::Quantization => 3.0 / (tau * tau),
            Term::WhiteNoise => match self.bandwidth_hz {
                Some(f) if f > 0.0 => {
                    self.rate_hz * filtered_white_avar(m, (-2.0 * std::f64::consts::PI * f / self.rate_hz).exp())
                }
                _ => 1.0 / tau,
            },
            Term::BiasInstability => bias_instability_avar(m, t_bi_s * self.rate_hz),
            Term::RandomWalk => tau / 3.0,
            Term::RateRamp => tau * tau / 2.0,
        }
    }
}

/// Allan variance at `m` samples of unit-variance white noise through
/// `y_k = φ·y_{k−1} + (1 − φ)·x_k` (unit DC gain, so `→ 1/m`). Its
/// autocovariance is `R0·φ^k`, `R0 = (1−φ)²/(1−φ²)`, and
/// `V(m) = R0·(2(m(1−φ) − φ(1−φ^m))/(1−φ)² − m)`.
fn filtered_white_avar(m: f64, phi: f64) -> f64 {
    let r0 = (1.0 - phi) * (1.0 - phi) / (1.0 - phi * phi);
    let v = |m: f64| r0 * (2.0 * (m * (1.0 - phi) - phi * (1.0 - phi.powf(m))) / ((1.0 - phi) * (1.0 - phi)) - m);
    (4.0 * v(m) - v(2.0 * m)) / (2.0 * m * m)
}

/// A term held at a given coefficient while the others are fitted: how a
/// profile likelihood is traced.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fixed {
    term: Term,
    coef: f64,
}

/// One fit of a subset of the terms.
#[derive(Debug, Clone)]
struct Solution {
    terms: Vec<Term>,
    t_bi_s: f64,
    coef: Vec<f64>,
    std_err: Vec<f64>,
    fixed: Option<Fixed>,
    /// Weighted residual sum of squares under the bars it was fitted with.
    chi2: f64,
    /// The gamma deviance of the measured curve under this model (see
    /// [`candidate`]); 0 until computed.
    deviance: f64,
}

impl Solution {
    /// The model's Allan variance at `m` samples, the fixed term included.
    fn model(&self, basis: &Basis, m: f64) -> f64 {
        let free: f64 = self.terms.iter().zip(&self.coef).map(|(t, c)| c * basis.value(*t, m, self.t_bi_s)).sum();
        free + self.fixed.map_or(0.0, |f| f.coef * basis.value(f.term, m, self.t_bi_s))
    }
}

#[derive(Debug, Clone, Copy)]
struct Row {
    m: f64,
    /// The measured Allan variance.
    avar: f64,
    /// The Eq. 74 relative error of the deviation, `δ = 1/√(2(N/m − 1))`.
    rel: f64,
}

impl Row {
    /// The degrees of freedom behind `rel`: `δ = 1/√(2ν)`.
    fn nu(&self) -> f64 {
        1.0 / (2.0 * self.rel * self.rel)
    }
}

/// The model's columns at the fitted taus for one candidate, and the fixed
/// term's part: computed once, reused by every reweighting.
struct Design {
    /// `cols[k][i]`: term `k`'s Allan variance per unit coefficient at row `i`.
    cols: Vec<Vec<f64>>,
    offset: Vec<f64>,
}

impl Design {
    fn new(rows: &[Row], basis: &Basis, terms: &[Term], t_bi_s: f64, fixed: Option<Fixed>) -> Self {
        Design {
            cols: terms.iter().map(|&t| rows.iter().map(|r| basis.value(t, r.m, t_bi_s)).collect()).collect(),
            offset: rows.iter().map(|r| fixed.map_or(0.0, |f| f.coef * basis.value(f.term, r.m, t_bi_s))).collect(),
        }
    }

    fn model(&self, coef: &[f64], i: usize) -> f64 {
        self.offset[i] + self.cols.iter().zip(coef).map(|(c, x)| c[i] * x).sum::<f64>()
    }
}

/// The most terms a fit holds.
const MAX_TERMS: usize = 5;

/// Weighted LS of `avar − fixed ≈ Σ c_k·basis_k` on `terms`, each row with
/// the one-sigma bar `sigma[i]` in variance; `None` when the normal matrix
/// is singular. Small and called millions of times in a profile: the
/// normal equations live on the stack.
/// One weighted LS solution of `p` terms, on the stack: a reweighting makes
/// many and keeps one.
#[derive(Debug, Clone, Copy)]
struct Fit {
    p: usize,
    coef: [f64; MAX_TERMS],
    std_err: [f64; MAX_TERMS],
    chi2: f64,
}

impl Fit {
    fn coef(&self) -> &[f64] {
        &self.coef[..self.p]
    }

    fn solution(&self, terms: &[Term], t_bi_s: f64, fixed: Option<Fixed>) -> Solution {
        Solution {
            terms: terms.to_vec(),
            t_bi_s,
            coef: self.coef().to_vec(),
            std_err: self.std_err[..self.p].to_vec(),
            fixed,
            chi2: self.chi2,
            deviance: 0.0,
        }
    }
}

#[allow(clippy::needless_range_loop)]
fn solve(rows: &[Row], sigma: &[f64], d: &Design, p: usize) -> Option<Fit> {
    let n = rows.len();
    if n <= p || p > MAX_TERMS {
        return None;
    }
    let mut s = Fit { p, coef: [0.0; MAX_TERMS], std_err: [0.0; MAX_TERMS], chi2: 0.0 };
    let b = |i: usize| (rows[i].avar - d.offset[i]) / sigma[i];
    if p == 0 {
        s.chi2 = (0..n).map(|i| b(i) * b(i)).sum();
        return Some(s);
    }
    // Columns span many decades (1/τ² against τ²): scale them to unit norm
    // before forming the normal equations.
    let mut scale = [0.0f64; MAX_TERMS];
    for k in 0..p {
        scale[k] = (0..n).map(|i| (d.cols[k][i] / sigma[i]).powi(2)).sum::<f64>().sqrt();
        if !(scale[k].is_finite() && scale[k] > 0.0) {
            return None;
        }
    }
    // One row of the scaled design: its divisions done once per row, not
    // once per entry of the normal matrix they feed.
    let row_of = |i: usize| {
        let mut ai = [0.0f64; MAX_TERMS];
        for k in 0..p {
            ai[k] = d.cols[k][i] / (sigma[i] * scale[k]);
        }
        ai
    };
    let mut g = [[0.0f64; MAX_TERMS]; MAX_TERMS];
    let mut rhs = [0.0f64; MAX_TERMS];
    for i in 0..n {
        let bi = b(i);
        let ai = row_of(i);
        for k in 0..p {
            let aik = ai[k];
            rhs[k] += aik * bi;
            for l in 0..=k {
                g[k][l] += aik * ai[l];
            }
        }
    }
    // Cholesky, G = L·Lᵀ, in place below the diagonal.
    let mut l = [[0.0f64; MAX_TERMS]; MAX_TERMS];
    for k in 0..p {
        for j in 0..=k {
            let mut v = g[k][j];
            for q in 0..j {
                v -= l[k][q] * l[j][q];
            }
            if j == k {
                if v.is_nan() || v <= 0.0 {
                    return None;
                }
                l[k][k] = v.sqrt();
            } else {
                l[k][j] = v / l[j][j];
            }
        }
    }
    let solve_l = |rhs: &[f64; MAX_TERMS]| {
        let mut y = [0.0f64; MAX_TERMS];
        for k in 0..p {
            y[k] = (rhs[k] - (0..k).map(|q| l[k][q] * y[q]).sum::<f64>()) / l[k][k];
        }
        let mut x = [0.0f64; MAX_TERMS];
        for k in (0..p).rev() {
            x[k] = (y[k] - (k + 1..p).map(|q| l[q][k] * x[q]).sum::<f64>()) / l[k][k];
        }
        x
    };
    let x = solve_l(&rhs);
    s.chi2 = (0..n)
        .map(|i| {
            let ai = row_of(i);
            let r = (0..p).map(|k| ai[k] * x[k]).sum::<f64>() - b(i);
            r * r
        })
        .sum();
    for k in 0..p {
        s.coef[k] = x[k] / scale[k];
    }
    // diag(G⁻¹) by columns of the identity.
    for k in 0..p {
        let mut e = [0.0f64; MAX_TERMS];
        e[k] = 1.0;
        s.std_err[k] = solve_l(&e)[k].max(0.0).sqrt() / scale[k];
    }
    s.coef().iter().chain(&s.std_err[..p]).all(|v| v.is_finite()).then_some(s)
}

/// The bias-instability hold times scanned: 24 per decade from 8 samples
/// (shorter holds are white noise by another name) to an eighth of the
/// longest tau fitted (beyond, the held process's rising flank is a random
/// walk's, and the two trade off).
fn period_grid(rate_hz: f64, tau_max_s: f64) -> Vec<f64> {
    let (lo, hi) = ((8.0 / rate_hz).ln(), (tau_max_s / 8.0).ln());
    if hi <= lo {
        return vec![8.0 / rate_hz];
    }
    let steps = ((hi - lo) / std::f64::consts::LN_10 * 24.0).ceil().max(1.0) as usize;
    (0..=steps).map(|i| (lo + (hi - lo) * i as f64 / steps as f64).exp()).collect()
}

/// One candidate, `terms` with the hold time `t_bi_s` (and `fixed`, if
/// any), fitted by maximum likelihood.
///
/// Why: an Allan-variance estimate from `ν` degrees of freedom is
/// `AVAR·χ²_ν/ν`, skewed where few clusters fit, and its bar is the true
/// AVAR's, not the measured one's. Taking `ν = N/m − 1`, the count behind
/// the Eq. 74 bar, the likelihood's stationary point is the weighted LS fit
/// whose bars `2·M·δ` come from its own model `M`: the reweighting below,
/// iterated to convergence from bars of the measured curve (a gamma GLM
/// with identity link). Candidates are then compared by their deviance
/// `Σ ν (a/M − 1 − ln(a/M))`, −2·log-likelihood up to a constant, which
/// weighs a long-tau point that falls low as the χ² distribution does.
fn candidate(rows: &[Row], basis: &Basis, terms: &[Term], t_bi_s: f64, fixed: Option<Fixed>) -> Option<Solution> {
    let design = Design::new(rows, basis, terms, t_bi_s, fixed);
    let measured: Vec<f64> = rows.iter().map(|r| 2.0 * r.avar * r.rel).collect();
    let p = terms.len();
    let mut s = solve(rows, &measured, &design, p)?;
    let mut own = measured;
    // A model that goes negative somewhere has no likelihood, but its
    // coefficients still say which term to drop (see
    // [`Memo::positive`]): returned with an infinite deviance.
    let unusable = |s: Fit| {
        let mut s = s.solution(terms, t_bi_s, fixed);
        s.deviance = f64::INFINITY;
        Some(s)
    };
    for _ in 0..50 {
        for (i, r) in rows.iter().enumerate() {
            let m = design.model(s.coef(), i);
            if m.is_nan() || m <= 0.0 {
                return unusable(s);
            }
            own[i] = 2.0 * m * r.rel;
        }
        let next = solve(rows, &own, &design, p)?;
        let change = next
            .coef()
            .iter()
            .zip(s.coef())
            .map(|(a, b)| (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        s = next;
        if change < 1e-9 {
            break;
        }
    }
    let mut deviance = 0.0;
    for (i, r) in rows.iter().enumerate() {
        let m = design.model(s.coef(), i);
        if m.is_nan() || m <= 0.0 {
            return unusable(s);
        }
        let q = r.avar / m;
        deviance += r.nu() * (q - 1.0 - q.ln());
    }
    let mut s = s.solution(terms, t_bi_s, fixed);
    s.deviance = if deviance.is_nan() { f64::INFINITY } else { deviance };
    Some(s)
}

/// Candidate fits already made at one held coefficient, by their ordered
/// terms and, when the bias instability is among them or held, the hold
/// time: a profile tries every hold, and once the bias instability is
/// dropped the fits left do not depend on the hold, so they are the same
/// fit over and over.
#[derive(Default)]
struct Memo(std::sync::Mutex<std::collections::HashMap<(u32, u64), Option<Solution>>>);

impl Memo {
    /// [`candidate`], made once per key (the same numbers as a fresh one;
    /// only the hold it is reported at differs).
    fn candidate(&self, rows: &[Row], basis: &Basis, terms: &[Term], t_bi_s: f64, fixed: Fixed) -> Option<Solution> {
        let with_bi = fixed.term == Term::BiasInstability || terms.contains(&Term::BiasInstability);
        let order = terms.iter().fold(0u32, |code, t| code * 8 + term_index(*t) as u32 + 1);
        let key = (order, if with_bi { t_bi_s.to_bits() } else { 0 });
        if let Some(s) = self.0.lock().expect("no panic holds it").get(&key) {
            return s.clone().map(|mut s| {
                s.t_bi_s = t_bi_s;
                s
            });
        }
        let s = candidate(rows, basis, terms, t_bi_s, Some(fixed));
        self.0.lock().expect("no panic holds it").insert(key, s.clone());
        s
    }

    /// [`candidate`] with every free coefficient positive: a term that
    /// comes out negative is dropped (the most negative first) and the
    /// rest refitted.
    fn positive(&self, rows: &[Row], basis: &Basis, terms: &[Term], t_bi_s: f64, fixed: Fixed) -> Option<Solution> {
        let mut terms = terms.to_vec();
        loop {
            let s = self.candidate(rows, basis, &terms, t_bi_s, fixed)?;
            let worst = s.coef.iter().enumerate().filter(|(_, c)| **c <= 0.0).min_by(|a, b| a.1.total_cmp(b.1));
            match worst {
                None => return Some(s),
                Some((k, _)) => {
                    terms.remove(k);
                }
            }
        }
    }
}

/// Free parameters of a solution: its coefficients, and T when it holds
/// the bias instability.
fn parameters(s: &Solution) -> usize {
    s.terms.len() + usize::from(s.terms.contains(&Term::BiasInstability))
}

/// What the overlapping estimator's dependence between taus makes of the
/// likelihood the fit maximises.
///
/// Why a composite likelihood: the joint law of correlated Allan-variance
/// estimates has no closed form, but each alone is close to a gamma law
/// with the degrees of freedom its exact variance gives. The sum of those
/// marginal log-likelihoods, an independence likelihood, still peaks at a
/// consistent estimate (its score is unbiased); only its curvature `H`
/// overstates the information. With `J` the variance of its score under
/// the exact covariance `C` of the estimates ([`super::avar_covariance`]),
/// the estimate's covariance is the sandwich `H⁻¹·J·H⁻¹` (the inverse
/// Godambe information), and the profile deviance of one parameter `ψ` is
/// distributed as `λ·χ²₁`, `λ = (H⁻¹JH⁻¹)_ψψ / (H⁻¹)_ψψ` (Kent, "Robust
/// properties of likelihood ratio tests", Biometrika 69, 1982; Chandler &
/// Bate, Biometrika 94, 2007; Varin, Reid & Firth, "An overview of
/// composite likelihood methods", Statistica Sinica 21, 2011). So an
/// interval holds the values within `k²·λ` of the best deviance, and a
/// model is scored by its deviance plus `k²·Σλ` over its parameters, the
/// per-parameter form of the effective number of parameters `tr(H⁻¹J)` of
/// Varin & Vidoni's composite-likelihood information criterion (Biometrika
/// 92, 2005); for independent taus every `λ` is 1, the earlier score.
///
/// Every `λ` is taken at one reference fit, the closest (every term the
/// data allow): a sandwich at a model that misfits the curve measures its
/// misfit, not the estimates' spread.
struct Dependence {
    /// `C`, over the fitted rows.
    cov: DMatrix<f64>,
    /// The fit the sandwich is taken at, and the intervals profiled from.
    reference: Solution,
    /// `λ` of each term the reference holds, and of its hold time.
    own: [Option<f64>; 5],
    hold: Option<f64>,
    /// `λ` of the terms the reference leaves out, by term and hold time
    /// (the hold matters to the bias instability only): the model search
    /// and every interval ask for the same few again and again, and each
    /// is a sandwich of the whole covariance. The rows never change under
    /// one `Dependence`.
    extra: std::sync::Mutex<std::collections::HashMap<(usize, u64), f64>>,
}

/// The sandwich of one fit: `H⁻¹` and `H⁻¹JH⁻¹`, in the parameters'
/// own units (coefficients, then `ln T` if free, then an extra term).
struct Sandwich {
    h_inv: DMatrix<f64>,
    v: DMatrix<f64>,
}

impl Sandwich {
    /// `λ` of parameter `k`: how much wider than the independence
    /// likelihood says its profile must be taken.
    fn lambda(&self, k: usize) -> f64 {
        let l = self.v[(k, k)] / self.h_inv[(k, k)];
        if l.is_finite() && l > 0.0 { l } else { 1.0 }
    }
}

impl Dependence {
    fn new(cov: DMatrix<f64>, rows: &[Row], basis: &Basis, reference: Solution) -> Self {
        let mut d =
            Dependence { cov, reference: reference.clone(), own: [None; 5], hold: None, extra: Default::default() };
        if let Some(w) = d.sandwich(rows, basis, &reference, None) {
            for (k, t) in reference.terms.iter().enumerate() {
                d.own[term_index(*t)] = Some(w.lambda(k));
            }
            if reference.terms.contains(&Term::BiasInstability) {
                d.hold = Some(w.lambda(reference.terms.len()));
            }
        }
        d
    }

    /// `λ` of term `t` (with hold time `hold`, if it is the bias
    /// instability the reference leaves out).
    fn lambda(&self, rows: &[Row], basis: &Basis, t: Term, hold: f64) -> f64 {
        if let Some(l) = self.own[term_index(t)] {
            return l;
        }
        let key = (term_index(t), if t == Term::BiasInstability { hold.to_bits() } else { 0 });
        if let Some(l) = self.extra.lock().expect("no panic holds it").get(&key) {
            return *l;
        }
        let l =
            self.sandwich(rows, basis, &self.reference, Some((t, hold))).map_or(1.0, |w| w.lambda(w.h_inv.nrows() - 1));
        self.extra.lock().expect("no panic holds it").insert(key, l);
        l
    }

    /// The effective number of parameters of `s`: its terms' `λ`, and its
    /// hold time's.
    fn effective(&self, rows: &[Row], basis: &Basis, s: &Solution) -> f64 {
        let terms: f64 = s.terms.iter().map(|t| self.lambda(rows, basis, *t, s.t_bi_s)).sum();
        terms + if s.terms.contains(&Term::BiasInstability) { self.hold.unwrap_or(1.0) } else { 0.0 }
    }

    /// The sandwich at `s`: its free coefficients, then `ln T` when `s`
    /// holds the bias instability, then `extra` (a term `s` leaves out, at
    /// coefficient 0, with its hold time). `None` when `H` is singular.
    fn sandwich(&self, rows: &[Row], basis: &Basis, s: &Solution, extra: Option<(Term, f64)>) -> Option<Sandwich> {
        let mut cols: Vec<Vec<f64>> =
            s.terms.iter().map(|t| rows.iter().map(|r| basis.value(*t, r.m, s.t_bi_s)).collect()).collect();
        if let Some(k) = s.terms.iter().position(|t| *t == Term::BiasInstability) {
            let (c, h) = (s.coef[k], 0.01f64);
            let (up, down) = (s.t_bi_s * h.exp(), s.t_bi_s * (-h).exp());
            cols.push(
                rows.iter()
                    .map(|r| {
                        c * (basis.value(Term::BiasInstability, r.m, up)
                            - basis.value(Term::BiasInstability, r.m, down))
                            / (2.0 * h)
                    })
                    .collect(),
            );
        }
        if let Some((t, hold)) = extra {
            cols.push(rows.iter().map(|r| basis.value(t, r.m, hold)).collect());
        }
        let (n, p) = (rows.len(), cols.len());
        if p == 0 || n <= p {
            return None;
        }
        // Score weights of the gamma likelihood, ν/(2M²), and columns
        // scaled to unit norm (they span many decades; λ does not depend
        // on the scale).
        let w: Vec<f64> = rows.iter().map(|r| r.nu() / (2.0 * s.model(basis, r.m).powi(2))).collect();
        let scale: Vec<f64> = cols.iter().map(|c| c.iter().map(|v| v * v).sum::<f64>().sqrt()).collect();
        if scale.iter().any(|v| !(v.is_finite() && *v > 0.0)) || w.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return None;
        }
        let x = DMatrix::from_fn(n, p, |i, k| cols[k][i] / scale[k]);
        let wx = DMatrix::from_fn(n, p, |i, k| w[i] * x[(i, k)]);
        let h = x.transpose() * &wx;
        let j = wx.transpose() * &self.cov * &wx;
        let h_inv = h.cholesky()?.inverse();
        let v = &h_inv * &j * &h_inv;
        let unscale = |m: DMatrix<f64>| DMatrix::from_fn(p, p, |a, b| m[(a, b)] / (scale[a] * scale[b]));
        v.iter().all(|x| x.is_finite()).then(|| Sandwich { h_inv: unscale(h_inv), v: unscale(v) })
    }
}

/// The candidates, every one with its coefficients positive.
///
/// Why enumerate subsets: with five terms, trying all 31 active sets and
/// keeping the best one whose coefficients are all positive is exactly
/// non-negative fitting (the optimum is the unconstrained optimum on its
/// active set), simpler to trust than an active-set iteration or a QP
/// solver. Scoring each by its deviance plus `k²` per effective parameter
/// (`k` = `significance_sigmas`, see [`Dependence`]) makes the same search
/// the model selection: a term (or the hold time with it) is kept only if
/// it lowers the deviance by more than `k²·λ`, a likelihood-ratio test at
/// `k` sigma. Every candidate is fitted once ([`positive_candidates`]) and
/// scored by [`select`].
///
/// Every candidate (term subset, hold time) whose coefficients all come
/// out positive.
fn positive_candidates(rows: &[Row], basis: &Basis, periods: &[f64]) -> Vec<Solution> {
    use rayon::prelude::*;
    let mut tasks: Vec<(Vec<Term>, f64)> = Vec::new();
    for mask in 1u32..32 {
        let terms: Vec<Term> =
            Term::ALL.iter().enumerate().filter(|(i, _)| mask & (1 << i) != 0).map(|(_, t)| *t).collect();
        let with_bi = terms.contains(&Term::BiasInstability);
        let holds: &[f64] = if with_bi { periods } else { &[1.0] };
        for &t_bi in holds {
            tasks.push((terms.clone(), t_bi));
        }
    }
    // Every candidate is fitted on its own: on every core, collected in the
    // order above, so the selection sees the same list whatever the threads.
    tasks
        .par_iter()
        .filter_map(|(terms, t_bi)| {
            candidate(rows, basis, terms, *t_bi, None)
                .filter(|s| s.deviance.is_finite() && s.coef.iter().all(|c| *c > 0.0))
        })
        .collect()
}

/// The candidate of the best score, deviance + `k²`·(effective)
/// parameters; `k = 0` gives the closest fit.
fn select(
    rows: &[Row],
    basis: &Basis,
    candidates: &[Solution],
    sigmas: f64,
    dep: Option<&Dependence>,
) -> Option<Solution> {
    let penalty = sigmas * sigmas;
    let mut best: Option<(f64, &Solution)> = None;
    for s in candidates {
        // Cheap test first: a candidate whose deviance alone loses needs
        // no sandwich.
        if best.is_some_and(|(b, _)| s.deviance >= b) {
            continue;
        }
        let effective = match dep {
            Some(d) if penalty > 0.0 => d.effective(rows, basis, s),
            _ => parameters(s) as f64,
        };
        let score = s.deviance + penalty * effective;
        if best.is_none_or(|(b, _)| score < b) {
            best = Some((score, s));
        }
    }
    best.map(|(_, s)| s.clone())
}

/// The profile-likelihood interval of term `t`'s coefficient: every value
/// at which, with the terms of `others` refitted (and, for the bias
/// instability, its hold time rescanned), the deviance stays within
/// `excess(hold)` of `chosen`'s (`k²`, or `k²·λ`, see [`Dependence`]). For
/// a term `chosen` leaves out this is `[0, upper limit]`: buried under the
/// others, not absent. With `upper_from`, only the upper end, searched
/// from there up (the lower is NaN).
#[allow(clippy::too_many_arguments)]
fn interval(
    rows: &[Row],
    basis: &Basis,
    periods: &[f64],
    chosen: &Solution,
    others: &[Term],
    t: Term,
    excess: &dyn Fn(f64) -> f64,
    upper_from: Option<f64>,
) -> Option<[f64; 2]> {
    let others: Vec<Term> = others.iter().copied().filter(|x| *x != t).collect();
    // The hold time is a parameter too: rescan it wherever the bias
    // instability is in play, or its trade with the random walk would make
    // the interval of either look tighter than the data allow.
    let with_bi = t == Term::BiasInstability || others.contains(&Term::BiasInstability);
    let holds: Vec<f64> = if with_bi { periods.to_vec() } else { vec![chosen.t_bi_s] };
    let limits: Vec<f64> = holds.iter().map(|&h| chosen.deviance + excess(h)).collect();
    // Dropping negative coefficients one by one from all of `others` may
    // miss the best subset: start also from the terms `chosen` holds.
    let own: Vec<Term> = chosen.terms.iter().copied().filter(|x| *x != t).collect();
    let starts: Vec<&[Term]> = if own == others { vec![&others] } else { vec![&own, &others] };
    let margin = |c: f64, k: usize, memo: &Memo| {
        let mut best = f64::INFINITY;
        for terms in &starts {
            if let Some(s) = memo.positive(rows, basis, terms, holds[k], Fixed { term: t, coef: c }) {
                best = best.min(s.deviance - limits[k]);
                if best <= 0.0 {
                    break;
                }
            }
        }
        best
    };
    // Inside when some hold time brings the deviance under its limit. The
    // deviance is smooth in ln T: every third hold first, then the
    // neighbours of the best of those.
    let inside = |c: f64| {
        let memo = Memo::default();
        if holds.len() <= 6 {
            return (0..holds.len()).any(|k| margin(c, k, &memo) <= 0.0);
        }
        // The coarse holds on every core. One inside ends the search (the
        // others then need no value); else every value is the serial one.
        use rayon::prelude::*;
        use std::sync::atomic::{AtomicBool, Ordering};
        let found = AtomicBool::new(false);
        let ks: Vec<usize> = (0..holds.len()).step_by(3).collect();
        let coarse: Vec<(usize, f64)> = ks
            .par_iter()
            .map(|&k| {
                if found.load(Ordering::Relaxed) {
                    return (k, f64::INFINITY);
                }
                let v = margin(c, k, &memo);
                if v <= 0.0 {
                    found.store(true, Ordering::Relaxed);
                }
                (k, v)
            })
            .collect();
        if found.load(Ordering::Relaxed) {
            return true;
        }
        let (k_best, _) = coarse.iter().copied().min_by(|a, b| a.1.total_cmp(&b.1)).expect("holds");
        (k_best.saturating_sub(2)..(k_best + 3).min(holds.len()))
            .filter(|k| k % 3 != 0)
            .any(|k| margin(c, k, &memo) <= 0.0)
    };
    let c_hat = chosen.terms.iter().position(|x| *x == t).map_or(0.0, |k| chosen.coef[k]);
    // A coefficient at which the term alone reaches some measured point:
    // far outside any interval, the scale the search starts from.
    let reach = rows
        .iter()
        .map(|r| {
            r.avar / basis.value(t, r.m, if t == Term::BiasInstability { r.m / basis.rate_hz } else { chosen.t_bi_s })
        })
        .filter(|c| c.is_finite() && *c > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !reach.is_finite() {
        return None;
    }
    // Each end bracketed by steps of 4, then bisected in log to 1e-5 of
    // the coefficient (5e-6 of the value: the report's four digits).
    let bisect = |mut ok: f64, mut bad: f64| {
        while (bad / ok).ln().abs() > 1e-5 {
            let mid = (ok * bad).sqrt();
            if inside(mid) { ok = mid } else { bad = mid }
        }
        ok
    };
    let mut ok = upper_from.unwrap_or(if c_hat > 0.0 { c_hat } else { reach * 1e-12 });
    let mut bad = ok * 4.0;
    let mut steps = 0;
    while inside(bad) {
        ok = bad;
        bad *= 4.0;
        steps += 1;
        if steps > 60 {
            return None;
        }
    }
    let upper = bisect(ok, bad);
    // Lower end: 0 when the term may vanish, else below c_hat.
    let lower = if upper_from.is_some() {
        f64::NAN
    } else if c_hat == 0.0 || inside(0.0) {
        0.0
    } else {
        let (mut inn, mut out) = (c_hat, c_hat / 4.0);
        while inside(out) {
            inn = out;
            out /= 4.0;
        }
        bisect(inn, out)
    };
    Some([lower, upper])
}

/// The best fit with term `t` held at `c`, the others of `others` refitted
/// and the hold time rescanned (what [`interval`] tests).
fn profile_at(
    rows: &[Row],
    basis: &Basis,
    periods: &[f64],
    chosen: &Solution,
    others: &[Term],
    t: Term,
    c: f64,
) -> Option<Solution> {
    let others: Vec<Term> = others.iter().copied().filter(|x| *x != t).collect();
    let own: Vec<Term> = chosen.terms.iter().copied().filter(|x| *x != t).collect();
    let with_bi = t == Term::BiasInstability || others.contains(&Term::BiasInstability);
    let holds: Vec<f64> = if with_bi { periods.to_vec() } else { vec![chosen.t_bi_s] };
    let mut best: Option<Solution> = None;
    let memo = Memo::default();
    for &h in &holds {
        for terms in [&own, &others] {
            if let Some(s) = memo.positive(rows, basis, terms, h, Fixed { term: t, coef: c })
                && best.as_ref().is_none_or(|b| s.deviance < b.deviance)
            {
                best = Some(s);
            }
        }
    }
    // The held term as one of the model's.
    best.map(|mut s| {
        if let Some(f) = s.fixed.take() {
            s.terms.push(f.term);
            s.coef.push(f.coef);
        }
        s
    })
}

fn term_index(t: Term) -> usize {
    Term::ALL.iter().position(|x| *x == t).expect("a term of ALL")
}

/// A solution as the covariance's noise model.
fn noise_model(s: &Solution, basis: &Basis) -> NoiseModel {
    let mut coef = [0.0; 5];
    for (t, c) in s.terms.iter().zip(&s.coef) {
        coef[Term::ALL.iter().position(|x| x == t).expect("a term of ALL")] = *c;
    }
    NoiseModel { rate_hz: basis.rate_hz, bandwidth_hz: basis.bandwidth_hz, coef, t_bi_s: s.t_bi_s }
}

/// Identifies the noise terms of `curve` (see the module docs). Returns
/// every term `None` when fewer taus than terms remain.
///
/// The weights are the bars in variance, `2·AVAR·δ`: first from the
/// measured curve, then from each candidate's own first fit, because
/// weighting by the measured value favours the points that happen to fall
/// low (see `candidate`).
///
/// With `correlated_taus` (the default), a pilot fit with Eq. 74's bars
/// and every term the data allow gives a noise model. Under it the exact
/// covariance of the overlapping estimates ([`super::avar_covariance`])
/// gives each tau its degrees of freedom `ν = 2·AVAR²/Var` (Eq. 74's
/// `N/m − 1` count non-overlapping clusters: at short taus the overlapping
/// estimator has up to 1.5× more) and the sandwich that widens every test
/// and interval by the dependence between taus (`Dependence` in the source); the
/// candidates are refitted with those `ν`, the model selected with the
/// sandwich's penalty, and each interval profiled over every term (a term
/// the selection dropped, a random walk for a ramp say, may stand in for
/// the one tested), its upper end widened again under the model that end
/// stands for. Without it the taus are independent with Eq. 74's bars, the
/// earlier fit, whose intervals measured over emulated recordings cover too
/// seldom (BENCHMARKS.md, "Allan intervals that cover").
pub fn identify(curve: &AllanCurve, opts: &IdentifyOptions) -> Identified {
    let basis = Basis { rate_hz: curve.rate_hz, bandwidth_hz: opts.bandwidth_hz };
    let mut rows: Vec<Row> = (0..curve.m.len())
        .filter(|&j| curve.m[j] >= opts.min_m && curve.adev[j] > 0.0 && curve.adev_err[j].is_finite())
        .map(|j| {
            let avar = curve.adev[j] * curve.adev[j];
            Row { m: curve.m[j] as f64, avar, rel: curve.adev_err[j] / curve.adev[j] }
        })
        .collect();
    let mut out = Identified {
        quantization: None,
        white_noise: None,
        bias_instability: None,
        bias_instability_tau_s: None,
        bias_instability_flat: None,
        random_walk: None,
        rate_ramp: None,
        intervals: Vec::new(),
        deviance: 0.0,
        chi2: 0.0,
        dof: 0,
        fitted_taus_s: rows.iter().map(|r| r.m / curve.rate_hz).collect(),
        edf: Vec::new(),
        correlated_taus: false,
        rate_hz: curve.rate_hz,
        bandwidth_hz: opts.bandwidth_hz,
    };
    let Some(tau_max_s) = out.fitted_taus_s.last().copied() else { return out };
    let periods = period_grid(curve.rate_hz, tau_max_s);
    let candidates = positive_candidates(&rows, &basis, &periods);
    let Some(mut s) = select(&rows, &basis, &candidates, opts.significance_sigmas, None) else { return out };
    let dep = if opts.correlated_taus { dependence(curve, &mut rows, &basis, &periods, &candidates) } else { None };
    if let Some((d, refit)) = &dep
        && let Some(chosen) = select(&rows, &basis, refit, opts.significance_sigmas, Some(d))
    {
        s = chosen;
    }
    let dep = dep.map(|(d, _)| d);
    out.correlated_taus = dep.is_some();
    out.edf = rows.iter().map(Row::nu).collect();
    let k2 = opts.interval_sigmas * opts.interval_sigmas;
    // Each term's interval is a search of its own: on every core, in term
    // order.
    use rayon::prelude::*;
    out.intervals = Term::ALL
        .par_iter()
        .filter_map(|&t| {
            let [lo, hi] = match &dep {
                None => interval(&rows, &basis, &periods, &s, &s.terms, t, &|_| k2, None)?,
                Some(d) => correlated_interval(curve, &rows, &basis, &periods, d, t, k2)?,
            };
            // A term the selection leaves out is reported as bounded, not
            // found: the reference's profile of one parameter may exclude
            // 0 where the selection, weighing the hold time too, did not.
            // A kept term's interval holds its estimate.
            let (lo, hi) = match s.terms.iter().position(|x| *x == t) {
                Some(k) => (lo.min(s.coef[k]), hi.max(s.coef[k])),
                None => (0.0, hi),
            };
            Some((t, [lo.sqrt(), hi.sqrt()]))
        })
        .collect();
    out.chi2 = s.chi2;
    out.deviance = s.deviance;
    out.dof = rows.len() - s.terms.len() - usize::from(s.terms.contains(&Term::BiasInstability));
    let own = dep.as_ref().and_then(|d| d.sandwich(&rows, &basis, &s, None));
    for (k, t) in s.terms.iter().enumerate() {
        // The sandwich's standard error where the dependence is known.
        let se = own.as_ref().map_or(s.std_err[k], |w| w.v[(k, k)].max(0.0).sqrt());
        let mut fit = TermFit::new(s.coef[k], se);
        if *t == Term::WhiteNoise {
            // No estimate of a white level beats the sample variance's
            // relative error 1/√(2N) (the Cramér–Rao bound): neither error
            // nor interval is let below it (the independent fit, counting
            // shared samples twice, would claim more).
            let floor = fit.value / (2.0 * curve.n_samples as f64).sqrt();
            fit.value_std_err = fit.value_std_err.max(floor);
            let w = opts.interval_sigmas * floor;
            for (term, [lo, hi]) in out.intervals.iter_mut() {
                if *term == Term::WhiteNoise {
                    *lo = lo.min(fit.value - w).max(0.0);
                    *hi = hi.max(fit.value + w);
                }
            }
        }
        let fit = Some(fit);
        match t {
            Term::Quantization => out.quantization = fit,
            Term::WhiteNoise => out.white_noise = fit,
            Term::BiasInstability => out.bias_instability = fit,
            Term::RandomWalk => out.random_walk = fit,
            Term::RateRamp => out.rate_ramp = fit,
        }
    }
    if let Some(bi) = out.bias_instability {
        out.bias_instability_tau_s = Some(s.t_bi_s);
        // The held process's own peak, scanned finely around τ ≈ T.
        let l = s.t_bi_s * curve.rate_hz;
        let peak = (0..=400)
            .map(|i| (l * 10f64.powf(-1.0 + 2.0 * i as f64 / 400.0)).round().max(1.0))
            .map(|m| bias_instability_avar(m, l))
            .fold(0.0, f64::max);
        out.bias_instability_flat =
            Some(bi.value * peak.sqrt() / (2.0 * std::f64::consts::LN_2 / std::f64::consts::PI).sqrt());
    }
    out
}

/// The dependence between the taus of `curve`, from the closest fit
/// among `candidates` (every term the data allow, no penalty: the
/// covariance is the data's, whatever model is selected). Sets each row's
/// degrees of freedom from it and returns, with the sandwich, the
/// candidates refitted under those.
fn dependence(
    curve: &AllanCurve,
    rows: &mut [Row],
    basis: &Basis,
    periods: &[f64],
    candidates: &[Solution],
) -> Option<(Dependence, Vec<Solution>)> {
    let pilot = select(rows, basis, candidates, 0.0, None)?;
    let m: Vec<usize> = rows.iter().map(|r| r.m as usize).collect();
    let cov = avar_covariance(&noise_model(&pilot, basis), curve.n_samples, &m);
    if !(0..rows.len()).all(|j| cov[(j, j)].is_finite() && cov[(j, j)] > 0.0) {
        return None;
    }
    for (j, r) in rows.iter_mut().enumerate() {
        let a = pilot.model(basis, r.m);
        // δ = 1/√(2ν), ν = 2a²/Var.
        r.rel = (cov[(j, j)] / (4.0 * a * a)).sqrt();
    }
    let refit = positive_candidates(rows, basis, periods);
    let reference = select(rows, basis, &refit, 0.0, None)?;
    Some((Dependence::new(cov, rows, basis, reference), refit))
}

/// Term `t`'s interval under the dependence `d`: profiled at the reference
/// (every term free), within `k²·λ`. Its upper end is where the data say
/// least (a random walk's long taus carry a few degrees of freedom, and
/// the more walk, the more they move together), so `λ` is taken again
/// under the model that end stands for, until it stops growing: the test
/// inverted is then each value's own.
fn correlated_interval(
    curve: &AllanCurve,
    rows: &[Row],
    basis: &Basis,
    periods: &[f64],
    d: &Dependence,
    t: Term,
    k2: f64,
) -> Option<[f64; 2]> {
    let at = &d.reference;
    let all = Term::ALL;
    let [lo, mut hi] = interval(rows, basis, periods, at, &all, t, &|hold| k2 * d.lambda(rows, basis, t, hold), None)?;
    let m: Vec<usize> = rows.iter().map(|r| r.m as usize).collect();
    let mut used = d.lambda(rows, basis, t, at.t_bi_s);
    for _ in 0..3 {
        let Some(u) = profile_at(rows, basis, periods, at, &all, t, hi) else { break };
        let cov = avar_covariance(&noise_model(&u, basis), curve.n_samples, &m);
        let hold = u.t_bi_s;
        let l_u = Dependence::new(cov, rows, basis, u).lambda(rows, basis, t, hold);
        if l_u <= used * 1.05 {
            break;
        }
        used = l_u;
        let widened = |hold: f64| k2 * l_u.max(d.lambda(rows, basis, t, hold));
        let Some([_, up]) = interval(rows, basis, periods, at, &all, t, &widened, Some(hi)) else { break };
        hi = hi.max(up);
    }
    Some([lo, hi])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// V(m) by brute force over the triangle autocovariance.
    fn avar_direct(m: usize, period: f64) -> f64 {
        let r = |k: usize| (1.0 - k as f64 / period).max(0.0);
        let v = |m: usize| m as f64 + 2.0 * (1..m).map(|k| (m - k) as f64 * r(k)).sum::<f64>();
        (4.0 * v(m) - v(2 * m)) / (2.0 * (m * m) as f64)
    }

    #[test]
    fn held_process_avar_matches_its_autocovariance() {
        for period in [0.5, 1.0, 7.0, 60.0, 60.4, 900.0] {
            for m in [1usize, 2, 3, 8, 30, 31, 59, 60, 61, 200, 1000, 5000] {
                let (a, b) = (bias_instability_avar(m as f64, period), avar_direct(m, period));
                assert!((a - b).abs() <= 1e-9 * b.abs(), "L={period} m={m}: {a} vs {b}");
            }
        }
        // Held for one sample or less it is white; long taus see σ²·L/m.
        assert!((bias_instability_avar(16.0, 1.0) - 1.0 / 16.0).abs() < 1e-15);
        assert!((bias_instability_avar(1e6, 100.0) * 1e6 / 100.0 - 1.0).abs() < 1e-3);
        // Its ADEV peaks near 0.7σ (the figure the finding rests on).
        let peak = (1..2000).map(|m| bias_instability_avar(m as f64, 100.0)).fold(0.0, f64::max).sqrt();
        assert!((0.66..0.72).contains(&peak), "{peak}");
    }

    #[test]
    fn filtered_white_tends_to_white() {
        let phi = (-2.0 * std::f64::consts::PI * 30.0 / 100.0f64).exp();
        assert!((filtered_white_avar(1e5, phi) * 1e5 - 1.0).abs() < 1e-4);
        assert!(filtered_white_avar(1.0, phi) < 1.0);
        assert!((filtered_white_avar(4.0, 0.0) - 0.25).abs() < 1e-12);
    }

    /// An exact model curve (no noise) is recovered exactly. With the
    /// overlapping estimator's statistics the random walk, whose evidence
    /// in three hours is a few correlated long taus, cannot be told from a
    /// rate ramp: whichever the selection keeps, both intervals hold the
    /// truth.
    #[test]
    fn recovers_an_exact_model_curve() {
        let (rate, n) = (100.0, 1_080_000usize);
        let (wn, bi, t_bi, rw) = (7.2e-3, 2.2e-3, 0.6, 7.5e-6);
        let m = super::super::octave_m(n);
        let basis = Basis { rate_hz: rate, bandwidth_hz: None };
        let adev: Vec<f64> = m
            .iter()
            .map(|&m| {
                let m = m as f64;
                (wn * wn * basis.value(Term::WhiteNoise, m, 0.0)
                    + bi * bi * basis.value(Term::BiasInstability, m, t_bi)
                    + rw * rw * basis.value(Term::RandomWalk, m, 0.0))
                .sqrt()
            })
            .collect();
        let adev_err = m.iter().zip(&adev).map(|(&m, a)| a * super::super::relative_error(n, m)).collect();
        let curve = AllanCurve {
            rate_hz: rate,
            n_samples: n,
            taus_s: m.iter().map(|&m| m as f64 / rate).collect(),
            m,
            adev,
            adev_err,
        };
        let rel = |a: f64, b: f64| (a - b).abs() / b;
        for correlated_taus in [false, true] {
            let id = identify(&curve, &IdentifyOptions { correlated_taus, ..IdentifyOptions::default() });
            assert!(rel(id.white_noise.unwrap().value, wn) < 1e-3, "{id:?}");
            assert!(rel(id.bias_instability.unwrap().value, bi) < 0.05, "{id:?}");
            assert!(rel(id.bias_instability_tau_s.unwrap(), t_bi) < 0.06, "{id:?}");
            assert!(id.quantization.is_none(), "{id:?}");
            if correlated_taus {
                let [lo, hi] = id.interval(Term::RandomWalk).unwrap();
                assert!(lo <= rw && rw <= hi, "{id:?}");
                assert_eq!(id.interval(Term::RateRamp).unwrap()[0], 0.0, "{id:?}");
            } else {
                assert!(rel(id.random_walk.unwrap().value, rw) < 1e-2, "{id:?}");
                assert!(id.rate_ramp.is_none(), "{id:?}");
            }
        }
    }
}
