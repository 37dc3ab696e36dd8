//! Noise identification: a weighted least-squares fit of the whole Allan
//! variance model to the measured curve (redundant-IMU seed §5.5.1–5.5.6).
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
//! weighted by the Eq. 74 error bars, `T` scanned on a log grid.

use nalgebra::{DMatrix, DVector};

use super::AllanCurve;

/// One term of the Allan-variance model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Term {
    /// Slope −1, `ADEV = √3·Q/τ` (Eq. 64).
    Quantization,
    /// Slope −½, `ADEV = N/√τ` (Eq. 66).
    WhiteNoise,
    /// The Eq. 54 held-value process, σ and T.
    BiasInstability,
    /// Slope +½, `ADEV = K·√(τ/3)` (Eq. 70).
    RandomWalk,
    /// Slope +1, `ADEV = R·τ/√2` (Eq. 72).
    RateRamp,
}

impl Term {
    pub const ALL: [Term; 5] =
        [Term::Quantization, Term::WhiteNoise, Term::BiasInstability, Term::RandomWalk, Term::RateRamp];

    pub fn name(self) -> &'static str {
        match self {
            Term::Quantization => "quantization",
            Term::WhiteNoise => "white_noise",
            Term::BiasInstability => "bias_instability",
            Term::RandomWalk => "random_walk",
            Term::RateRamp => "rate_ramp",
        }
    }
}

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
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self { min_m: 1, bandwidth_hz: None, significance_sigmas: 2.0, interval_sigmas: 2.0 }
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
    /// the data allow at `significance_sigmas` (deviance within `k²` of the
    /// best fit). A term the fit leaves out gets `[0, upper limit]`: buried
    /// under the others, not shown absent.
    pub intervals: Vec<(Term, [f64; 2])>,
    /// Weighted residual sum of squares under the fit's own bars, the gamma
    /// deviance, and the degrees of freedom.
    pub chi2: f64,
    pub deviance: f64,
    pub dof: usize,
    /// The taus the fit used, s.
    pub fitted_taus_s: Vec<f64>,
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
    let v = |m: f64| {
        let big_m = (m - 1.0).min(k_max);
        let s1 = big_m * (big_m + 1.0) / 2.0;
        let s2 = big_m * (big_m + 1.0) * (2.0 * big_m + 1.0) / 6.0;
        m + 2.0 * (m * big_m - s1 - (m * s1 - s2) / period)
    };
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

/// Weighted LS of `avar − fixed ≈ Σ c_k·basis_k` on `terms`, each row with
/// the one-sigma bar `sigma[i]` in variance; `None` when the normal matrix
/// is singular.
fn solve(
    rows: &[Row],
    sigma: &[f64],
    basis: &Basis,
    terms: &[Term],
    t_bi_s: f64,
    fixed: Option<Fixed>,
) -> Option<Solution> {
    let (n, p) = (rows.len(), terms.len());
    if n <= p {
        return None;
    }
    let mut a = DMatrix::<f64>::zeros(n, p);
    let mut b = DVector::<f64>::zeros(n);
    for (i, r) in rows.iter().enumerate() {
        for (k, &t) in terms.iter().enumerate() {
            a[(i, k)] = basis.value(t, r.m, t_bi_s) / sigma[i];
        }
        let offset = fixed.map_or(0.0, |f| f.coef * basis.value(f.term, r.m, t_bi_s));
        b[i] = (r.avar - offset) / sigma[i];
    }
    let mut s = Solution {
        terms: terms.to_vec(),
        t_bi_s,
        coef: Vec::new(),
        std_err: Vec::new(),
        fixed,
        chi2: 0.0,
        deviance: 0.0,
    };
    if p == 0 {
        s.chi2 = b.norm_squared();
        return Some(s);
    }
    // Columns span many decades (1/τ² against τ²): scale them to unit norm
    // before forming the normal equations.
    let scale: Vec<f64> = (0..p).map(|k| a.column(k).norm()).collect();
    if scale.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
        return None;
    }
    for (k, s) in scale.iter().enumerate() {
        a.column_mut(k).scale_mut(1.0 / s);
    }
    let chol = (a.transpose() * &a).cholesky()?;
    let x = chol.solve(&(a.transpose() * &b));
    let cov = chol.inverse();
    s.chi2 = (&a * &x - &b).norm_squared();
    s.coef = (0..p).map(|k| x[k] / scale[k]).collect();
    s.std_err = (0..p).map(|k| cov[(k, k)].max(0.0).sqrt() / scale[k]).collect();
    s.coef.iter().chain(&s.std_err).all(|v| v.is_finite()).then_some(s)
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
    let measured: Vec<f64> = rows.iter().map(|r| 2.0 * r.avar * r.rel).collect();
    let mut s = solve(rows, &measured, basis, terms, t_bi_s, fixed)?;
    for _ in 0..50 {
        let own: Option<Vec<f64>> = rows
            .iter()
            .map(|r| {
                let m = s.model(basis, r.m);
                (m > 0.0).then_some(2.0 * m * r.rel)
            })
            .collect();
        let next = solve(rows, &own?, basis, terms, t_bi_s, fixed)?;
        let change = next
            .coef
            .iter()
            .zip(&s.coef)
            .map(|(a, b)| (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        s = next;
        if change < 1e-9 {
            break;
        }
    }
    let mut deviance = 0.0;
    for r in rows {
        let m = s.model(basis, r.m);
        if !(m > 0.0) {
            return None;
        }
        let q = r.avar / m;
        deviance += r.nu() * (q - 1.0 - q.ln());
    }
    s.deviance = deviance;
    s.deviance.is_finite().then_some(s)
}

/// [`candidate`] with every free coefficient positive: a term that comes
/// out negative is dropped (the most negative first) and the rest refitted.
fn positive_candidate(
    rows: &[Row],
    basis: &Basis,
    terms: &[Term],
    t_bi_s: f64,
    fixed: Option<Fixed>,
) -> Option<Solution> {
    let mut terms = terms.to_vec();
    loop {
        let s = candidate(rows, basis, &terms, t_bi_s, fixed)?;
        let worst = s.coef.iter().enumerate().filter(|(_, c)| **c <= 0.0).min_by(|a, b| a.1.total_cmp(b.1));
        match worst {
            None => return Some(s),
            Some((k, _)) => {
                terms.remove(k);
            }
        }
    }
}

/// Free parameters of a solution: its coefficients, and T when it holds
/// the bias instability.
fn parameters(s: &Solution) -> usize {
    s.terms.len() + usize::from(s.terms.contains(&Term::BiasInstability))
}

/// The best candidate with every coefficient positive.
///
/// Why enumerate subsets: with five terms, trying all 31 active sets and
/// keeping the best one whose coefficients are all positive is exactly
/// non-negative fitting (the optimum is the unconstrained optimum on its
/// active set), simpler to trust than an active-set iteration or a QP
/// solver. Scoring each by its deviance plus `k²` per free parameter (`k` =
/// `significance_sigmas`) makes the same search the model selection: a term
/// (or the hold time with it) is kept only if it lowers the deviance by more
/// than `k²`, a likelihood-ratio test at `k` sigma.
fn best(rows: &[Row], basis: &Basis, opts: &IdentifyOptions, periods: &[f64]) -> Option<Solution> {
    let penalty = opts.significance_sigmas * opts.significance_sigmas;
    let score = |s: &Solution| s.deviance + penalty * parameters(s) as f64;
    let mut best: Option<Solution> = None;
    for mask in 1u32..32 {
        let terms: Vec<Term> =
            Term::ALL.iter().enumerate().filter(|(i, _)| mask & (1 << i) != 0).map(|(_, t)| *t).collect();
        let with_bi = terms.contains(&Term::BiasInstability);
        let candidates: &[f64] = if with_bi { periods } else { &[1.0] };
        for &t_bi in candidates {
            let Some(s) = candidate(rows, basis, &terms, t_bi, None) else { continue };
            if s.coef.iter().all(|c| *c > 0.0) && best.as_ref().is_none_or(|b| score(&s) < score(b)) {
                best = Some(s);
            }
        }
    }
    best
}

/// The profile-likelihood interval of term `t`'s coefficient: every value
/// at which, with the other terms of `chosen` refitted (and, for the bias
/// instability, its hold time rescanned), the deviance stays within `k²` of
/// `chosen`'s, `k` = `interval_sigmas`. For a term `chosen` leaves out
/// this is `[0, upper limit]`: buried under the others, not absent.
fn interval(
    rows: &[Row],
    basis: &Basis,
    opts: &IdentifyOptions,
    periods: &[f64],
    chosen: &Solution,
    t: Term,
) -> Option<[f64; 2]> {
    let others: Vec<Term> = chosen.terms.iter().copied().filter(|x| *x != t).collect();
    // The hold time is a parameter too: rescan it wherever the bias
    // instability is in play, or its trade with the random walk would make
    // the interval of either look tighter than the data allow.
    let with_bi = t == Term::BiasInstability || chosen.terms.contains(&Term::BiasInstability);
    let holds: Vec<f64> = if with_bi { periods.to_vec() } else { vec![chosen.t_bi_s] };
    let limit = chosen.deviance + opts.interval_sigmas * opts.interval_sigmas;
    let inside = |c: f64| {
        holds
            .iter()
            .filter_map(|&h| positive_candidate(rows, basis, &others, h, Some(Fixed { term: t, coef: c })))
            .any(|s| s.deviance <= limit)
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
    // Upper end: grow geometrically past it, then bisect (in log).
    let mut ok = if c_hat > 0.0 { c_hat } else { reach * 1e-12 };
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
    for _ in 0..30 {
        let mid = (ok * bad).sqrt();
        if inside(mid) { ok = mid } else { bad = mid }
    }
    let upper = ok;
    // Lower end: 0 when the term may vanish, else bisect below c_hat.
    let lower = if c_hat == 0.0 || inside(0.0) {
        0.0
    } else {
        let (mut out, mut inn) = (0.0, c_hat);
        for _ in 0..40 {
            let mid = 0.5 * (out + inn);
            if inside(mid) { inn = mid } else { out = mid }
        }
        inn
    };
    Some([lower, upper])
}

/// Identifies the noise terms of `curve` (see the module docs). Returns
/// every term `None` when fewer taus than terms remain.
///
/// The weights are the Eq. 74 bars in variance, `2·AVAR·δ`: first from the
/// measured curve, then from each candidate's own first fit, because
/// weighting by the measured value favours the points that happen to fall
/// low (see [`candidate`]). The
/// standard errors treat the taus as independent, which they are not quite
/// (overlapping clusters share samples), and the Eq. 74 bars are those of
/// non-overlapping clusters, larger than the overlapping estimator's: the
/// two roughly offset, and the figures are stated as such.
pub fn identify(curve: &AllanCurve, opts: &IdentifyOptions) -> Identified {
    let basis = Basis { rate_hz: curve.rate_hz, bandwidth_hz: opts.bandwidth_hz };
    let rows: Vec<Row> = (0..curve.m.len())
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
        rate_hz: curve.rate_hz,
        bandwidth_hz: opts.bandwidth_hz,
    };
    let Some(tau_max_s) = out.fitted_taus_s.last().copied() else { return out };
    let periods = period_grid(curve.rate_hz, tau_max_s);
    let Some(s) = best(&rows, &basis, opts, &periods) else { return out };
    out.intervals = Term::ALL
        .iter()
        .filter_map(|&t| interval(&rows, &basis, opts, &periods, &s, t).map(|[lo, hi]| (t, [lo.sqrt(), hi.sqrt()])))
        .collect();
    out.chi2 = s.chi2;
    out.deviance = s.deviance;
    out.dof = rows.len() - s.terms.len() - usize::from(s.terms.contains(&Term::BiasInstability));
    for (k, t) in s.terms.iter().enumerate() {
        let mut fit = TermFit::new(s.coef[k], s.std_err[k]);
        if *t == Term::WhiteNoise {
            // The fit treats the taus as independent, but the short ones
            // share their samples, so it can claim more than N samples hold:
            // no estimate of a white level beats the sample variance's
            // relative error 1/√(2N) (the Cramér–Rao bound), and neither
            // error nor interval is let below it.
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

    /// An exact model curve (no noise) is recovered exactly.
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
        let id = identify(&curve, &IdentifyOptions::default());
        let rel = |a: f64, b: f64| (a - b).abs() / b;
        assert!(rel(id.white_noise.unwrap().value, wn) < 1e-3, "{id:?}");
        assert!(rel(id.random_walk.unwrap().value, rw) < 1e-2, "{id:?}");
        assert!(rel(id.bias_instability.unwrap().value, bi) < 0.05, "{id:?}");
        assert!(rel(id.bias_instability_tau_s.unwrap(), t_bi) < 0.06, "{id:?}");
        assert!(id.quantization.is_none() && id.rate_ramp.is_none(), "{id:?}");
    }
}
