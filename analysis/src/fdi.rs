//! Monte Carlo of the parity-space detector (`controllers::redundancy`,
//! redundant-IMU paper §2.4.2): how often it raises a false alarm, detects a
//! bias of a given size, and isolates the axis that carries it; beside the
//! detection probability the paper's Eq. 29–32 give in closed form.
//!
//! One trial: white noise of σ on every axis, plus, for a bias b > 0, b·σ
//! with a random sign on one axis drawn uniformly (the paper's equally
//! likely faults, Eq. 29). The true vector x is left at 0: the parity test
//! does not see it (PH = 0, Eq. 20), so it would only add rounding.

use controllers::redundancy::{Geometry, ParityDetector, RedundancyError};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;
use statrs::distribution::{Beta, ChiSquared, ContinuousCDF};
use statrs::function::gamma::ln_gamma;

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarloOptions {
    /// Noise standard deviation of every axis (the unit is immaterial: the
    /// biases are in units of it).
    pub sigma: f64,
    /// The detector's false-alarm probability.
    pub pfa: f64,
    /// Bias sizes to simulate, in σ; 0 is the fault-free case.
    pub bias_sigmas: Vec<f64>,
    /// Trials per bias size.
    pub trials: u64,
    /// Seed of the ChaCha streams: bias row k draws from stream k, so a row
    /// does not depend on the others.
    pub seed: u64,
}

/// A rate with its binomial 95 % confidence interval (Clopper–Pearson).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rate {
    pub count: u64,
    pub of: u64,
    pub value: f64,
    pub ci_low: f64,
    pub ci_high: f64,
}

impl Rate {
    pub fn new(count: u64, of: u64) -> Rate {
        let (ci_low, ci_high) = clopper_pearson(count, of, 0.95);
        Rate { count, of, value: if of == 0 { f64::NAN } else { count as f64 / of as f64 }, ci_low, ci_high }
    }

    /// Whether `p` lies inside the interval.
    pub fn holds(&self, p: f64) -> bool {
        (self.ci_low..=self.ci_high).contains(&p)
    }
}

/// The outcome for one bias size. The fault-free row (bias 0) has
/// `correct_no_fault` and `false_alarm`; a faulty row has `detection`,
/// `missed_detection` and, when the layout can isolate and something was
/// detected, `correct_isolation` (given detection).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BiasRow {
    pub bias_sigmas: f64,
    pub trials: u64,
    pub correct_no_fault: Option<Rate>,
    pub false_alarm: Option<Rate>,
    pub detection: Option<Rate>,
    pub missed_detection: Option<Rate>,
    pub correct_isolation: Option<Rate>,
    /// P(D > T) from Eq. 29–32: P_FA for bias 0, 1 − P_MD otherwise.
    pub analytic_alarm: f64,
}

/// A whole Monte Carlo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MonteCarlo {
    pub axes: usize,
    pub dof: usize,
    pub sigma: f64,
    pub pfa: f64,
    /// T = σ²·χ²⁻¹(1 − P_FA; l − 3).
    pub threshold: f64,
    pub can_isolate: bool,
    pub seed: u64,
    pub rows: Vec<BiasRow>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FdiError {
    #[error(transparent)]
    Redundancy(#[from] RedundancyError),
    #[error("{0}")]
    Options(String),
}

/// Runs every bias row of `opts` on `geometry`, serially (the workspace
/// has no thread pool; 10⁶ tests take well under a second).
pub fn monte_carlo(geometry: &Geometry, opts: &MonteCarloOptions) -> Result<MonteCarlo, FdiError> {
    if !(opts.sigma.is_finite() && opts.sigma > 0.0) {
        return Err(FdiError::Options(format!("sigma {}: it must be finite and > 0", opts.sigma)));
    }
    if opts.trials == 0 {
        return Err(FdiError::Options("at least one trial per bias is needed".into()));
    }
    if let Some(b) = opts.bias_sigmas.iter().find(|b| !(b.is_finite() && **b >= 0.0)) {
        return Err(FdiError::Options(format!("bias {b} σ: biases must be finite and ≥ 0")));
    }
    let detector = ParityDetector::new(geometry.clone(), opts.sigma, opts.pfa)?;
    let rows = opts.bias_sigmas.iter().enumerate().map(|(k, &b)| bias_row(&detector, opts, k as u64, b)).collect();
    Ok(MonteCarlo {
        axes: geometry.len(),
        dof: detector.dof(),
        sigma: opts.sigma,
        pfa: opts.pfa,
        threshold: detector.threshold(),
        can_isolate: detector.can_isolate(),
        seed: opts.seed,
        rows,
    })
}

fn bias_row(detector: &ParityDetector, opts: &MonteCarloOptions, stream: u64, bias_sigmas: f64) -> BiasRow {
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(stream);
    let l = detector.geometry().len();
    let mut z = vec![0.0; l];
    let (mut alarms, mut isolated_right) = (0u64, 0u64);
    let bias = bias_sigmas * opts.sigma;
    for _ in 0..opts.trials {
        for zi in z.iter_mut() {
            let n: f64 = StandardNormal.sample(&mut rng);
            *zi = n * opts.sigma;
        }
        let faulty = if bias > 0.0 {
            let axis = rng.random_range(0..l);
            z[axis] += if rng.random_bool(0.5) { bias } else { -bias };
            Some(axis)
        } else {
            None
        };
        let t = detector.test_slice(&z);
        if t.fault {
            alarms += 1;
            if faulty.is_some() && t.isolated == faulty {
                isolated_right += 1;
            }
        }
    }
    let n = opts.trials;
    let analytic_alarm = alarm_probability(detector, bias_sigmas);
    if bias > 0.0 {
        BiasRow {
            bias_sigmas,
            trials: n,
            correct_no_fault: None,
            false_alarm: None,
            detection: Some(Rate::new(alarms, n)),
            missed_detection: Some(Rate::new(n - alarms, n)),
            correct_isolation: (detector.can_isolate() && alarms > 0).then(|| Rate::new(isolated_right, alarms)),
            analytic_alarm,
        }
    } else {
        BiasRow {
            bias_sigmas,
            trials: n,
            correct_no_fault: Some(Rate::new(n - alarms, n)),
            false_alarm: Some(Rate::new(alarms, n)),
            detection: None,
            missed_detection: None,
            correct_isolation: None,
            analytic_alarm,
        }
    }
}

/// P(D > T) for a bias of `bias_sigmas`·σ on one axis drawn uniformly
/// (Eq. 29, 31): the mean over the healthy axes of the non-central χ²
/// survival with r degrees of freedom and non-centrality θ_i =
/// (B/σ)²·S_ii (Eq. 30), at T/σ².
pub fn alarm_probability(detector: &ParityDetector, bias_sigmas: f64) -> f64 {
    let s0 = detector.sigma_ref();
    let x = detector.threshold() / (s0 * s0);
    let r = detector.dof() as f64;
    let s = detector.s_diagonal();
    s.iter().map(|sii| noncentral_chi2_sf(x, r, bias_sigmas * bias_sigmas * sii)).sum::<f64>() / s.len() as f64
}

/// The survival function of the non-central χ² with `dof` degrees of
/// freedom and non-centrality `theta`, as Eq. 32's Poisson mixture of
/// central χ² laws, summed in log space about the Poisson mode so that
/// large θ neither underflows nor truncates early.
pub fn noncentral_chi2_sf(x: f64, dof: f64, theta: f64) -> f64 {
    let sf = |k: f64| ChiSquared::new(k).expect("dof > 0").sf(x);
    if theta <= 0.0 {
        return sf(dof);
    }
    let mu = theta / 2.0;
    let spread = 12.0 * mu.sqrt() + 30.0;
    let lo = (mu - spread).max(0.0).floor() as u64;
    let hi = (mu + spread).ceil() as u64;
    (lo..=hi)
        .map(|j| {
            let j = j as f64;
            let log_w = -mu + j * mu.ln() - ln_gamma(j + 1.0);
            log_w.exp() * sf(dof + 2.0 * j)
        })
        .sum::<f64>()
        .min(1.0)
}

/// The Clopper–Pearson interval of a binomial proportion `k` of `n` at
/// `confidence` (0.95 for 95 %): exact, never narrower than the truth.
pub fn clopper_pearson(k: u64, n: u64, confidence: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let alpha = 1.0 - confidence;
    let (k, nf) = (k as f64, n as f64);
    let low = if k == 0.0 { 0.0 } else { Beta::new(k, nf - k + 1.0).expect("k ≥ 1").inverse_cdf(alpha / 2.0) };
    let high = if k == nf { 1.0 } else { Beta::new(k + 1.0, nf - k).expect("k < n").inverse_cdf(1.0 - alpha / 2.0) };
    (low, high)
}

#[cfg(test)]
mod tests {
    use super::*;
    use controllers::redundancy::Layout;

    fn dodecahedron(bias_sigmas: Vec<f64>, trials: u64, seed: u64) -> MonteCarlo {
        let g = Layout::Dodecahedron.geometry().unwrap();
        monte_carlo(&g, &MonteCarloOptions { sigma: 1.0, pfa: 1e-3, bias_sigmas, trials, seed }).unwrap()
    }

    /// The interval against a textbook case: 0 of 10 gives [0, 0.3085]
    /// (the "rule of three" bound 1 − 0.025^(1/10)); 5 of 10 [0.187, 0.813].
    #[test]
    fn clopper_pearson_matches_its_closed_forms() {
        let (lo, hi) = clopper_pearson(0, 10, 0.95);
        assert_eq!(lo, 0.0);
        assert!((hi - (1.0 - 0.025f64.powf(0.1))).abs() < 1e-9, "{hi}");
        let (lo, hi) = clopper_pearson(5, 10, 0.95);
        assert_eq!(format!("{lo:.4} {hi:.4}"), "0.1871 0.8129");
        let (lo, hi) = clopper_pearson(10, 10, 0.95);
        assert!((lo - 0.025f64.powf(0.1)).abs() < 1e-9 && hi == 1.0);
    }

    /// Eq. 32 against the central law (θ = 0) and the values SciPy's ncx2
    /// gives for the dodecahedron at P_FA = 1e-3 (T = 16.266, r = 3, θ =
    /// b²/2): 0.05819 at 3σ, 0.40908 at 5σ, 0.99937 at 10σ.
    #[test]
    fn the_noncentral_survival_is_eq32s() {
        let t = ChiSquared::new(3.0).unwrap().inverse_cdf(1.0 - 1e-3);
        assert!((noncentral_chi2_sf(t, 3.0, 0.0) - 1e-3).abs() < 1e-12);
        for (b, want) in [(3.0, 0.058192), (5.0, 0.409078), (10.0, 0.999368)] {
            let got = noncentral_chi2_sf(t, 3.0, b * b / 2.0);
            assert!((got - want).abs() < 2e-6, "{b} σ: {got} vs {want}");
        }
        assert!((noncentral_chi2_sf(t, 3.0, 1e5) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_fault_free_run_raises_false_alarms_at_pfa() {
        let mc = dodecahedron(vec![0.0], 200_000, 1);
        let row = &mc.rows[0];
        let fa = row.false_alarm.unwrap();
        assert!(fa.holds(1e-3), "{fa:?}");
        assert_eq!(row.correct_no_fault.unwrap().count + fa.count, 200_000);
        assert!((row.analytic_alarm - 1e-3).abs() < 1e-12);
        assert!(row.detection.is_none() && row.correct_isolation.is_none());
    }

    /// The textbook curve at 3–10 σ, within the binomial interval of its own
    /// analytic value (Eq. 31), and detection and isolation ≥ 0.999 at 10 σ.
    #[test]
    fn detection_follows_eq31_and_ten_sigma_is_caught_and_isolated() {
        let mc = dodecahedron(vec![3.0, 5.0, 6.0, 8.0, 10.0], 100_000, 1);
        assert!(mc.can_isolate);
        for row in &mc.rows {
            let d = row.detection.unwrap();
            assert!(d.holds(row.analytic_alarm), "{} σ: {d:?} vs {}", row.bias_sigmas, row.analytic_alarm);
        }
        let ten = &mc.rows[4];
        assert!(ten.detection.unwrap().value >= 0.999, "{:?}", ten.detection);
        assert!(ten.correct_isolation.unwrap().value >= 0.999, "{:?}", ten.correct_isolation);
        // Isolation improves with the bias.
        let iso: Vec<f64> = mc.rows.iter().map(|r| r.correct_isolation.unwrap().value).collect();
        assert!(iso.windows(2).all(|w| w[0] < w[1]), "{iso:?}");
    }

    #[test]
    fn the_same_seed_gives_the_same_numbers() {
        let a = dodecahedron(vec![0.0, 5.0], 20_000, 7);
        let b = dodecahedron(vec![0.0, 5.0], 20_000, 7);
        assert_eq!(a, b);
        let c = dodecahedron(vec![0.0, 5.0], 20_000, 8);
        assert_ne!(a.rows[1].detection, c.rows[1].detection);
        // A row does not depend on the rows before it.
        let d = dodecahedron(vec![5.0], 20_000, 7);
        assert_ne!(d.rows[0].detection, a.rows[1].detection, "stream 0 vs stream 1");
        let e = dodecahedron(vec![1.0, 5.0], 20_000, 7);
        assert_eq!(e.rows[1].detection, a.rows[1].detection);
    }

    #[test]
    fn bad_options_are_refused() {
        let g = Layout::Dodecahedron.geometry().unwrap();
        let ok = MonteCarloOptions { sigma: 1.0, pfa: 1e-3, bias_sigmas: vec![0.0], trials: 10, seed: 1 };
        for bad in [
            MonteCarloOptions { sigma: 0.0, ..ok.clone() },
            MonteCarloOptions { pfa: 1.5, ..ok.clone() },
            MonteCarloOptions { trials: 0, ..ok.clone() },
            MonteCarloOptions { bias_sigmas: vec![-1.0], ..ok.clone() },
        ] {
            assert!(monte_carlo(&g, &bad).is_err(), "{bad:?}");
        }
        // Four axes detect but never isolate.
        let four = Layout::optimal_cone(4).geometry().unwrap();
        let mc = monte_carlo(&four, &MonteCarloOptions { bias_sigmas: vec![10.0], trials: 1000, ..ok }).unwrap();
        assert!(!mc.can_isolate && mc.rows[0].correct_isolation.is_none());
        assert!(mc.rows[0].detection.unwrap().value > 0.9);
    }
}
