//! The covariance, between taus, of the overlapping Allan-variance
//! estimates of a recording made by a known noise model.
//!
//! Why: the overlapping estimator (NIST SP 1065 Eq. 11) at octave taus
//! reuses every sample at every tau, so neighbouring estimates are strongly
//! correlated, and at one tau its variance is not that of Eq. 74's
//! non-overlapping clusters. A fit that treats the taus as independent
//! with Eq. 74 bars claims more than the record holds. This computes the
//! exact covariance instead, for Gaussian noise, the way Greenhall and
//! Riley compute the degrees of freedom of such estimators ("Uncertainty
//! of stability variances based on finite differences", 35th PTTI, 2003):
//! from the covariance of the second differences the estimator squares.
//!
//! With `x` the phase (the running sum of the rate, in samples), the
//! estimate at `m` is `â(m) = Σ_i D_m(i)² / (2n)`, `D_m(i) = (x[i+2m] −
//! 2x[i+m] + x[i]) / m`, `n = N + 1 − 2m`. For jointly Gaussian `D`
//! (Isserlis' theorem), `Cov(D₁², D₂²) = 2ρ₁₂² + 4μ₁μ₂ρ₁₂`, `μ` the mean of
//! `D` (a rate ramp's) and `ρ₁₂(d) = Cov(D_{m₁}(i), D_{m₂}(i + d))`, so
//!
//! `Cov(â₁, â₂) = Σ_d c(d)·(2ρ₁₂(d)² + 4μ₁μ₂ρ₁₂(d)) / (4n₁n₂)`,
//!
//! `c(d)` the number of index pairs `d` apart. The phase of a random walk
//! or of white noise is not stationary, but a second difference annihilates
//! constants and lines, so `ρ₁₂` may use a generalized covariance of the
//! phase (Matheron, "The intrinsic random functions and their
//! applications", Adv. Appl. Prob. 5, 1973), one per term of the model:
//!
//! - quantization, white phase noise: `Q²·f²·δ(k)`;
//! - white noise: `−½·N²·f·|k|` (with a filter, its exact sum variance);
//! - the Eq. 54 held process: `−½·σ²·V(|k|)`, `V` the variance of a sum of
//!   `k` samples of its triangle autocovariance (see
//!   [`super::bias_instability_avar`]);
//! - random walk: `K²·|k|³/(12f)`;
//! - rate ramp: no randomness, the mean `μ_m = R·m/f`.
//!
//! Each is a polynomial in `k` between a few breakpoints, so `ρ₁₂(d)` is a
//! polynomial of degree ≤ 3 between the breakpoints `a − b + s` (`a`, `b`
//! the nodes `0, m, 2m` of the two differences, `s` those of the terms) and
//! `c(d)` is piecewise linear. The sum over a long stretch between
//! breakpoints is then its integral (4-point Gauss–Legendre, exact for the
//! degree-7 summand) plus the Euler–Maclaurin endpoint term; short
//! stretches are summed directly. Every tau pair costs a few hundred
//! evaluations whatever the record's length.

use nalgebra::DMatrix;

use super::terms::{Term, held_sum_variance};

/// A noise model in the fit's coefficients: `coef[k]` multiplies the Allan
/// variance of `Term::ALL[k]` (`Q²`, `N²`, `σ²`, `K²`, `R²`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    pub rate_hz: f64,
    /// The first-order bandwidth the white noise passes, if any (as
    /// [`super::IdentifyOptions::bandwidth_hz`]).
    pub bandwidth_hz: Option<f64>,
    pub coef: [f64; 5],
    /// The Eq. 54 hold time, s.
    pub t_bi_s: f64,
}

impl NoiseModel {
    fn coef(&self, t: Term) -> f64 {
        self.coef[Term::ALL.iter().position(|x| *x == t).expect("every term is in ALL")].max(0.0)
    }
}

/// Lags beyond which the filtered white noise's exponential part is below
/// 1e-16 of its linear part, capped: the stretch summed term by term.
const FILTER_LAG_CAP: f64 = 20_000.0;

/// Stretches up to this many lags are summed term by term; past it, the
/// Euler–Maclaurin remainder left out is below ≈ 2e-4 of the stretch.
const DIRECT: i64 = 64;

/// The model's phase generalized covariance, per-sample units, without the
/// quantization's δ (kept apart: it is no polynomial).
struct Phase {
    /// `−½N²f`, `−½σ²`, `K²/(12f)`.
    white: f64,
    held: f64,
    walk: f64,
    /// `Q²f²`, the δ's weight.
    quant: f64,
    /// `R/f`: the ramp's mean second difference per unit `m`.
    ramp: f64,
    /// The held process's period, samples, and the first lag at which its
    /// sum variance turns linear.
    period: f64,
    held_knot: f64,
    /// The filter's pole, when the white noise is filtered, and the lag
    /// beyond which its exponential part is negligible.
    phi: Option<f64>,
    filter_lag: f64,
}

impl Phase {
    fn new(model: &NoiseModel) -> Self {
        let f = model.rate_hz;
        let phi = model.bandwidth_hz.filter(|b| *b > 0.0).map(|b| (-2.0 * std::f64::consts::PI * b / f).exp());
        let period = model.t_bi_s * f;
        let held = model.coef(Term::BiasInstability);
        Phase {
            white: -0.5 * model.coef(Term::WhiteNoise) * f,
            held: -0.5 * held,
            walk: model.coef(Term::RandomWalk) / (12.0 * f),
            quant: model.coef(Term::Quantization) * f * f,
            ramp: model.coef(Term::RateRamp).sqrt() / f,
            period,
            held_knot: if held > 0.0 { period.ceil().max(1.0) } else { 0.0 },
            phi,
            filter_lag: phi.map_or(0.0, |p| if p > 0.0 { (37.0 / -p.ln()).ceil().min(FILTER_LAG_CAP) } else { 1.0 }),
        }
    }

    /// The generalized covariance at lag `k` (any real `k`: each piece is
    /// continued as its polynomial).
    fn g(&self, k: f64) -> f64 {
        let k = k.abs();
        let white = match self.phi {
            Some(phi) => filtered_sum_variance(k, phi),
            None => k,
        };
        let mut g = self.white * white + self.walk * k * k * k;
        if self.held != 0.0 {
            g += self.held * held_sum_variance(k, self.period);
        }
        g
    }

    /// `ρ₁₂(d)`, the δ left out.
    fn rho(&self, d: f64, m1: f64, m2: f64) -> f64 {
        const W: [f64; 3] = [1.0, -2.0, 1.0];
        let mut s = 0.0;
        for (i, wa) in W.iter().enumerate() {
            for (j, wb) in W.iter().enumerate() {
                s += wa * wb * self.g(d + j as f64 * m2 - i as f64 * m1);
            }
        }
        s / (m1 * m2)
    }

    /// The δ's part of `ρ₁₂(d)`, at whole `d`.
    fn rho_quant(&self, d: i64, m1: i64, m2: i64) -> f64 {
        const W: [f64; 3] = [1.0, -2.0, 1.0];
        let mut s = 0.0;
        for (i, wa) in W.iter().enumerate() {
            for (j, wb) in W.iter().enumerate() {
                if d + j as i64 * m2 - i as i64 * m1 == 0 {
                    s += wa * wb;
                }
            }
        }
        self.quant * s / (m1 * m2) as f64
    }
}

/// Variance of a sum of `k` samples of unit white noise through the
/// first-order filter of pole `φ` (see the fit's filtered white noise).
fn filtered_sum_variance(k: f64, phi: f64) -> f64 {
    let r0 = (1.0 - phi) * (1.0 - phi) / (1.0 - phi * phi);
    r0 * (2.0 * (k * (1.0 - phi) - phi * (1.0 - phi.powf(k))) / ((1.0 - phi) * (1.0 - phi)) - k)
}

/// Index pairs `(i, j)`, `0 ≤ i < n1`, `0 ≤ j < n2`, with `j − i = d`.
fn pairs(d: f64, n1: f64, n2: f64) -> f64 {
    ((n1).min(n2 - d) - (-d).max(0.0)).max(0.0)
}

/// The covariance matrix of the overlapping Allan-variance estimates at
/// cluster sizes `m` of `n_samples` from `model` (the estimates
/// [`super::oadev_at`] squares). A cluster size leaving fewer than two
/// second differences gets a zero row.
pub fn avar_covariance(model: &NoiseModel, n_samples: usize, m: &[usize]) -> DMatrix<f64> {
    let phase = Phase::new(model);
    let k = m.len();
    // Every pair is a sum of its own: on every core.
    use rayon::prelude::*;
    let pairs: Vec<(usize, usize)> = (0..k).flat_map(|i| (i..k).map(move |j| (i, j))).collect();
    let values: Vec<f64> = pairs.par_iter().map(|&(i, j)| pair_covariance(&phase, n_samples, m[i], m[j])).collect();
    let mut c = DMatrix::zeros(k, k);
    for (&(i, j), &v) in pairs.iter().zip(&values) {
        c[(i, j)] = v;
        c[(j, i)] = v;
    }
    c
}

/// Gauss–Legendre, 4 nodes on [−1, 1].
const GL_X: [f64; 4] =
    [-0.861_136_311_594_052_6, -0.339_981_043_584_856_3, 0.339_981_043_584_856_3, 0.861_136_311_594_052_6];
const GL_W: [f64; 4] =
    [0.347_854_845_137_453_8, 0.652_145_154_862_546_1, 0.652_145_154_862_546_1, 0.347_854_845_137_453_8];

fn pair_covariance(phase: &Phase, n_samples: usize, m1: usize, m2: usize) -> f64 {
    let n1 = (n_samples + 1) as i64 - 2 * m1 as i64;
    let n2 = (n_samples + 1) as i64 - 2 * m2 as i64;
    if n1 < 2 || n2 < 2 || m1 == 0 || m2 == 0 {
        return 0.0;
    }
    let (m1i, m2i) = (m1 as i64, m2 as i64);
    let (m1f, m2f, n1f, n2f) = (m1 as f64, m2 as f64, n1 as f64, n2 as f64);
    let (mu1, mu2) = (phase.ramp * m1f, phase.ramp * m2f);
    let reach = phase.held_knot.max(phase.filter_lag) as i64;
    let lo = (-(n1 - 1)).max(-(2 * m2i + reach));
    let hi = (n2 - 1).min(2 * m1i + reach);
    if lo > hi {
        return 0.0;
    }
    // The differences' nodes meet at d = a − b.
    let mut meets = Vec::with_capacity(9);
    for a in [0, m1i, 2 * m1i] {
        for b in [0, m2i, 2 * m2i] {
            meets.push(a - b);
        }
    }
    let shifts: Vec<i64> = {
        let mut s = vec![0];
        for r in [phase.held_knot as i64, phase.filter_lag as i64] {
            if r > 0 {
                s.extend([r, -r]);
            }
        }
        s
    };
    let mut knots: Vec<i64> = meets.iter().flat_map(|p| shifts.iter().map(move |s| p + s)).collect();
    knots.extend([0, n2 - n1, lo, hi + 1]);
    knots.retain(|k| (lo..=hi + 1).contains(k));
    knots.sort_unstable();
    knots.dedup();
    let summand = |d: f64| {
        let r = phase.rho(d, m1f, m2f);
        pairs(d, n1f, n2f) * (2.0 * r * r + 4.0 * mu1 * mu2 * r)
    };
    // Near a meeting point the filter's exponential is no polynomial: sum
    // those stretches term by term.
    let filtered_near = |a: i64, b: i64| {
        phase.phi.is_some() && meets.iter().any(|p| a < p + phase.filter_lag as i64 && b > p - phase.filter_lag as i64)
    };
    let mut total = 0.0;
    for w in knots.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b - a <= DIRECT || filtered_near(a, b) {
            total += (a..b).map(|d| summand(d as f64)).sum::<f64>();
        } else {
            // Σ_{d=a}^{b−1} F(d) = ∫_a^b F + (F(a) − F(b))/2 + …
            let (af, bf) = (a as f64, b as f64);
            let (mid, half) = (0.5 * (af + bf), 0.5 * (bf - af));
            let integral: f64 = GL_X.iter().zip(&GL_W).map(|(x, w)| w * summand(mid + half * x)).sum::<f64>() * half;
            total += integral + 0.5 * (summand(af) - summand(bf));
        }
    }
    if phase.quant > 0.0 {
        let mut seen = meets.clone();
        seen.sort_unstable();
        seen.dedup();
        for d in seen.into_iter().filter(|d| (lo..=hi).contains(d)) {
            let (r, q) = (phase.rho(d as f64, m1f, m2f), phase.rho_quant(d, m1i, m2i));
            let with = r + q;
            let c = pairs(d as f64, n1f, n2f);
            total += c * (2.0 * (with * with - r * r) + 4.0 * mu1 * mu2 * q);
        }
    }
    total / (4.0 * n1f * n2f)
}

/// The model's expected overlapping Allan variance at `m`: `ρ(0)/2 + μ²/2`,
/// the same as the fit's basis (a check of the generalized covariances).
pub fn expected_avar(model: &NoiseModel, m: usize) -> f64 {
    let phase = Phase::new(model);
    let mi = m as i64;
    let mf = m as f64;
    let mu = phase.ramp * mf;
    0.5 * (phase.rho(0.0, mf, mf) + phase.rho_quant(0, mi, mi)) + 0.5 * mu * mu
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::allan::{oadev_at, term_avar};
    use rand::RngExt;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;

    fn model(coef: [f64; 5], t_bi_s: f64) -> NoiseModel {
        NoiseModel { rate_hz: 100.0, bandwidth_hz: None, coef, t_bi_s }
    }

    #[test]
    fn expected_avar_is_the_fits_basis() {
        for bw in [None, Some(30.0)] {
            let coef = [1e-8, 4e-4, 2e-5, 3e-9, 1e-12];
            let mdl = NoiseModel { bandwidth_hz: bw, ..model(coef, 0.7) };
            for m in [1usize, 2, 3, 8, 64, 69, 70, 71, 500, 4096] {
                let want: f64 =
                    Term::ALL.iter().zip(coef).map(|(t, c)| c * term_avar(*t, m as f64, 100.0, bw, 0.7)).sum();
                let got = expected_avar(&mdl, m);
                assert!((got / want - 1.0).abs() < 1e-9, "m={m} {bw:?}: {got} vs {want}");
            }
        }
    }

    /// White noise alone: the overlapping estimator's degrees of freedom
    /// near the approximation of NIST SP 1065 Table 5 (white FM), itself
    /// a fit good to a few percent.
    #[test]
    fn white_noise_degrees_of_freedom() {
        let n = 100_000usize;
        let mdl = model([0.0, 1.0, 0.0, 0.0, 0.0], 1.0);
        let ms = [1usize, 4, 32, 256, 2048, 16384];
        let c = avar_covariance(&mdl, n, &ms);
        for (k, &m) in ms.iter().enumerate() {
            let a = expected_avar(&mdl, m);
            let edf = 2.0 * a * a / c[(k, k)];
            let (nf, mf) = ((n + 1) as f64, m as f64);
            let table = (3.0 * (nf - 1.0) / (2.0 * mf) - 2.0 * (nf - 2.0) / nf) * 4.0 * mf * mf / (4.0 * mf * mf + 5.0);
            assert!((edf / table - 1.0).abs() < 0.03, "m={m}: edf {edf} vs {table}");
        }
    }

    /// Against the same sums done the slow way, from the samples'
    /// covariance matrix: white, held, quantization and ramp are exact in
    /// both, so the piecewise integration must agree closely.
    #[test]
    fn matches_brute_force_sums() {
        let n = 700usize;
        let (q, wn, sigma, t_bi, r) = (3e-4, 2e-2, 5e-2, 0.073, 1e-3);
        let rate = 100.0;
        let mdl = model([q * q, wn * wn, sigma * sigma, 0.0, r * r], t_bi);
        let period = t_bi * rate;
        // Cov(y_k, y_l): white, the held triangle, and the quantization's
        // differenced white phase.
        let cov_y = |k: usize, l: usize| {
            let lag = k.abs_diff(l) as f64;
            let white = if lag == 0.0 { wn * wn * rate } else { 0.0 };
            let held = sigma * sigma * (1.0 - lag / period).max(0.0);
            let qq = q
                * q
                * rate
                * rate
                * if lag == 0.0 {
                    2.0
                } else if lag == 1.0 {
                    -1.0
                } else {
                    0.0
                };
            white + held + qq
        };
        let sy = DMatrix::from_fn(n, n, cov_y);
        // D_m = H_m·y, H_m the difference of two adjacent cluster means.
        let h = |m: usize| {
            let rows = n + 1 - 2 * m;
            DMatrix::from_fn(rows, n, |i, k| {
                if (i..i + m).contains(&k) {
                    -1.0 / m as f64
                } else if (i + m..i + 2 * m).contains(&k) {
                    1.0 / m as f64
                } else {
                    0.0
                }
            })
        };
        let ms = [1usize, 3, 8, 50, 150, 300];
        let c = avar_covariance(&mdl, n, &ms);
        for (a, &ma) in ms.iter().enumerate() {
            for (b, &mb) in ms.iter().enumerate().skip(a) {
                let (ha, hb) = (h(ma), h(mb));
                let rho = &ha * &sy * hb.transpose();
                let (mu_a, mu_b) = (r * ma as f64 / rate, r * mb as f64 / rate);
                let s: f64 = rho.iter().map(|x| 2.0 * x * x + 4.0 * mu_a * mu_b * x).sum();
                let want = s / (4.0 * ha.nrows() as f64 * hb.nrows() as f64);
                assert!((c[(a, b)] / want - 1.0).abs() < 1e-3, "m={ma},{mb}: {:e} vs {want:e}", c[(a, b)]);
            }
        }
    }

    /// Against simulation: every element of the covariance of a model with
    /// all five terms, within its Monte Carlo error.
    #[test]
    fn matches_simulated_covariance() {
        let (n, reps) = (8192usize, 3000usize);
        let rate = 100.0;
        let (q, wn, sigma, t_bi, k, r) = (2e-4, 2e-2, 4e-2, 0.37, 3e-3, 2e-4);
        let mdl = model([q * q, wn * wn, sigma * sigma, k * k, r * r], t_bi);
        let ms = [1usize, 2, 8, 32, 128, 512, 2048];
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let normal = |rng: &mut ChaCha8Rng| {
            // Box–Muller: the analysis crate has no rand_distr.
            let (u, v): (f64, f64) = (rng.random::<f64>(), rng.random::<f64>());
            (-2.0 * (1.0 - u).ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        };
        let period = t_bi * rate;
        let mut samples: Vec<Vec<f64>> = Vec::with_capacity(reps);
        for _ in 0..reps {
            let offset: f64 = rng.random::<f64>() * period;
            let (mut held, mut next, mut walk) = (0.0, 0.0, 0.0);
            let mut prev_q = q * rate * normal(&mut rng);
            let y: Vec<f64> = (0..n)
                .map(|i| {
                    let i = i as f64;
                    if i >= next {
                        held = sigma * normal(&mut rng);
                        next = ((i - offset) / period).floor() * period + period + offset;
                    }
                    walk += k * (1.0 / rate).sqrt() * normal(&mut rng);
                    let qn = q * rate * normal(&mut rng);
                    let dq = qn - prev_q;
                    prev_q = qn;
                    wn * rate.sqrt() * normal(&mut rng) + held + walk + r * i / rate + dq
                })
                .collect();
            let c = oadev_at(&y, rate, &ms);
            samples.push(c.adev.iter().map(|a| a * a).collect());
        }
        let mean: Vec<f64> = (0..ms.len()).map(|j| samples.iter().map(|s| s[j]).sum::<f64>() / reps as f64).collect();
        let cov = |a: usize, b: usize| {
            samples.iter().map(|s| (s[a] - mean[a]) * (s[b] - mean[b])).sum::<f64>() / (reps - 1) as f64
        };
        let c = avar_covariance(&mdl, n, &ms);
        for a in 0..ms.len() {
            let want = expected_avar(&mdl, ms[a]);
            let se = (c[(a, a)] / reps as f64).sqrt();
            assert!((mean[a] - want).abs() < 4.0 * se, "m={}: mean {} vs {want} ± {se}", ms[a], mean[a]);
            for b in a..ms.len() {
                let sim = cov(a, b);
                // The sample covariance's own error, for near-Gaussian
                // estimates: √((C_aa·C_bb + C_ab²)/reps).
                let se = ((c[(a, a)] * c[(b, b)] + c[(a, b)] * c[(a, b)]) / reps as f64).sqrt();
                assert!(
                    (sim - c[(a, b)]).abs() < 4.0 * se + 1e-3 * c[(a, b)].abs(),
                    "m={},{}: simulated {sim:e} vs {:e} ± {se:e}",
                    ms[a],
                    ms[b],
                    c[(a, b)]
                );
            }
        }
    }
}
