//! The noise of n redundant triads estimated while they run, from how far
//! each triad's norm strays from the others' (redundant-IMU paper §2.3,
//! Eq. 14–16; assessed in §4.4.2 with windows T of 0.01 to 10 s).
//!
//! Eq. 14: the norm of each triad's vector (rate or specific force), which
//! does not depend on how the triad is oriented. Eq. 15: the squared
//! difference of each norm to the mean of the n norms, d_i(k) = (‖r_i(k)‖ −
//! (1/n)Σ_j‖r_j(k)‖)². Eq. 16: d averaged over the window T.
//!
//! Where the paper's text leaves room, this module decides, and says so:
//! - Eq. 16 is printed with a window from k − T to k + T about the sample
//!   (Fig. 5). On the robot the future is not known: the window here is the
//!   last `window_s` seconds, so the estimate at k is the paper's centred
//!   one at k − T/2 when `window_s` = T.
//! - Eq. 16 averages d and calls the result σ; d is a squared rate, and the
//!   paper plots σ in the rate's unit (Fig. 23–24). The estimate here is the
//!   square root of the window's mean of d_i, one per triad.
//! - Eq. 16 also sums over the triads, for sensors "uncorrelated and
//!   identical": that pooled value is [`RedundancyNoiseEstimator::pooled_sigma`].
//!
//! What the paper's estimate measures (our reading, checked by the tests):
//! when the vector is large against the noise, ‖r_i‖ − ‖r‖ is the noise
//! along r, so for n identical triads of per-axis σ the mean of d_i is
//! σ²(n − 1)/n: Eq. 16's σ is √((n − 1)/n)·σ, 13 % low for four triads. With
//! unequal σ_i, E[d_i] = σ_i²(1 − 2/n) + Σ_jσ_j²/n², a linear system this
//! module solves for each σ_i when n ≥ 3 ([`RedundancyNoiseEstimator::separated_sigmas`],
//! ours, not the paper's). Near rest the norm of the noise itself dominates
//! (a χ law with three degrees of freedom) and both read low: the method
//! needs motion.

use nalgebra::Vector3;

use super::RedundancyError;

/// Running Eq. 14–16 over a trailing window.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RedundancyNoiseEstimator {
    triads: usize,
    window: usize,
    /// Ring of the last `window` d vectors, triad-major within a sample.
    ring: Vec<f64>,
    next: usize,
    filled: usize,
    sums: Vec<f64>,
    since_resum: usize,
    paper: Vec<f64>,
    separated: Vec<f64>,
    norms: Vec<f64>,
}

impl RedundancyNoiseEstimator {
    /// `triads` ≥ 2 redundant triads sampled every `dt_s` seconds, averaged
    /// over the last `window_s` seconds (the paper's T; it tries 0.01 to
    /// 10 s): round(window_s / dt_s) samples, at least one.
    pub fn new(triads: usize, window_s: f64, dt_s: f64) -> Result<RedundancyNoiseEstimator, RedundancyError> {
        if triads < 2 {
            return Err(RedundancyError::BadWindow(format!(
                "noise from redundancy needs at least 2 triads to compare, got {triads}"
            )));
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(RedundancyError::BadWindow(format!("dt_s {dt_s}: it must be finite and > 0")));
        }
        if !(window_s.is_finite() && window_s > 0.0) {
            return Err(RedundancyError::BadWindow(format!("window_s {window_s}: it must be finite and > 0")));
        }
        let window = (window_s / dt_s).round();
        if window < 1.0 {
            return Err(RedundancyError::BadWindow(format!(
                "a window of {window_s} s is shorter than one sample of {dt_s} s"
            )));
        }
        if window > 1e8 {
            return Err(RedundancyError::BadWindow(format!(
                "a window of {window_s} s holds {window:.0} samples of {dt_s} s; at most 1e8"
            )));
        }
        let window = window as usize;
        Ok(RedundancyNoiseEstimator {
            triads,
            window,
            ring: vec![0.0; window * triads],
            next: 0,
            filled: 0,
            sums: vec![0.0; triads],
            since_resum: 0,
            paper: vec![0.0; triads],
            separated: vec![0.0; triads],
            norms: vec![0.0; triads],
        })
    }

    /// Samples in the window.
    pub fn window_samples(&self) -> usize {
        self.window
    }

    /// Takes one sample of every triad (rates or specific forces, any
    /// frame: only norms are used) and returns each triad's σ estimate
    /// (Eq. 16, the paper's) once the window is full, `None` before.
    /// Allocates nothing.
    ///
    /// # Panics
    /// If `triads` does not hold one vector per triad.
    pub fn update(&mut self, triads: &[Vector3<f64>]) -> Option<&[f64]> {
        assert_eq!(triads.len(), self.triads, "one vector per triad");
        let n = self.triads as f64;
        // Eq. 14 and 15.
        for (norm, v) in self.norms.iter_mut().zip(triads) {
            *norm = v.norm();
        }
        let mean = self.norms.iter().sum::<f64>() / n;
        let slot = self.next * self.triads;
        let full = self.filled == self.window;
        for i in 0..self.triads {
            let d = (self.norms[i] - mean).powi(2);
            if full {
                self.sums[i] -= self.ring[slot + i];
            }
            self.ring[slot + i] = d;
            self.sums[i] += d;
        }
        self.next = (self.next + 1) % self.window;
        self.filled = (self.filled + 1).min(self.window);
        // A running sum drifts by rounding: add the window up afresh once
        // per window, which keeps the cost O(1) per sample on average.
        self.since_resum += 1;
        if self.since_resum >= self.window {
            self.since_resum = 0;
            for i in 0..self.triads {
                self.sums[i] = (0..self.filled).map(|k| self.ring[k * self.triads + i]).sum();
            }
        }
        if self.filled < self.window {
            return None;
        }
        // Eq. 16, per triad.
        let w = self.window as f64;
        let mut total = 0.0;
        for i in 0..self.triads {
            let mean_d = (self.sums[i] / w).max(0.0);
            self.paper[i] = mean_d.sqrt();
            total += mean_d;
        }
        if self.triads >= 3 {
            // E[d_i] = σ_i²(1 − 2/n) + S/n², Σ E[d_i] = S(n − 1)/n.
            let s = total * n / (n - 1.0);
            for i in 0..self.triads {
                let var = (self.sums[i] / w - s / (n * n)) / (1.0 - 2.0 / n);
                self.separated[i] = var.max(0.0).sqrt();
            }
        }
        Some(&self.paper)
    }

    /// The last estimates of Eq. 16 per triad, once the window has filled.
    pub fn sigmas(&self) -> Option<&[f64]> {
        (self.filled == self.window).then_some(&self.paper[..])
    }

    /// Eq. 16 as printed for identical triads: the window's mean of d over
    /// every triad, its square root.
    pub fn pooled_sigma(&self) -> Option<f64> {
        self.sigmas().map(|s| (s.iter().map(|x| x * x).sum::<f64>() / self.triads as f64).sqrt())
    }

    /// Each triad's own σ along the motion, the bias of Eq. 16 removed by
    /// solving E[d_i] = σ_i²(1 − 2/n) + Σσ_j²/n² (ours; needs n ≥ 3: with
    /// two triads d_1 = d_2 and only σ_1² + σ_2² is seen).
    pub fn separated_sigmas(&self) -> Option<&[f64]> {
        (self.filled == self.window && self.triads >= 3).then_some(&self.separated[..])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic Gaussian samples (xorshift + Box–Muller).
    struct Gauss(u64);
    impl Gauss {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn next(&mut self) -> f64 {
            (-2.0 * self.uniform().ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos()
        }
        fn vector(&mut self, sigma: f64) -> Vector3<f64> {
            Vector3::new(self.next(), self.next(), self.next()) * sigma
        }
    }

    /// A turning body (1 rad/s, large against the noise) seen by triads of
    /// per-axis noise `sigmas`; the last estimates after `samples`.
    fn run(sigmas: &[f64], window_s: f64, samples: usize) -> RedundancyNoiseEstimator {
        let dt = 0.01;
        let mut est = RedundancyNoiseEstimator::new(sigmas.len(), window_s, dt).unwrap();
        let mut g = Gauss(0x1234_5678_9abc_def1);
        let mut v = vec![Vector3::zeros(); sigmas.len()];
        for k in 0..samples {
            let t = k as f64 * dt;
            let w = Vector3::new((0.3 * t).cos(), (0.3 * t).sin(), 0.5);
            for (vi, s) in v.iter_mut().zip(sigmas) {
                *vi = w + g.vector(*s);
            }
            let out = est.update(&v);
            assert_eq!(out.is_some(), k + 1 >= est.window_samples(), "k = {k}");
        }
        est
    }

    #[test]
    fn identical_triads_read_sqrt_n_minus_1_over_n_of_sigma() {
        // 10-s window of 1000 samples: the estimate's relative error is
        // ≈ 1/√(2·1000) ≈ 2.2 %, the tolerance 4 of those.
        let est = run(&[0.0194; 4], 10.0, 2000);
        let expected = 0.0194 * (3.0f64 / 4.0).sqrt();
        for s in est.sigmas().unwrap() {
            assert!((s / expected - 1.0).abs() < 0.09, "{s} vs {expected}");
        }
        let pooled = est.pooled_sigma().unwrap();
        assert!((pooled / expected - 1.0).abs() < 0.05, "{pooled} vs {expected}");
        for s in est.separated_sigmas().unwrap() {
            assert!((s / 0.0194 - 1.0).abs() < 0.12, "{s}");
        }
    }

    #[test]
    fn a_noisier_triad_is_told_apart() {
        // Fig. 22's four MT-i: 0.017, 0.018, 0.018, 0.025 rad/s.
        let sigmas = [0.017, 0.018, 0.018, 0.025];
        let est = run(&sigmas, 10.0, 3000);
        let sep = est.separated_sigmas().unwrap();
        for (s, want) in sep.iter().zip(sigmas) {
            assert!((s / want - 1.0).abs() < 0.15, "{s} vs {want}");
        }
        let paper = est.sigmas().unwrap();
        let loudest = paper.iter().cloned().fold(0.0, f64::max);
        assert_eq!(paper[3], loudest, "the noisiest triad reads the largest: {paper:?}");
    }

    #[test]
    fn a_noise_step_shows_within_one_window() {
        let dt = 0.01;
        let mut est = RedundancyNoiseEstimator::new(3, 1.0, dt).unwrap();
        let mut g = Gauss(99);
        let w = Vector3::new(0.0, 0.0, 2.0);
        let mut last = 0.0;
        for k in 0..1000 {
            // Vibrations from 5 s on (Fig. 3): σ from 0.01 to 0.05.
            let s = if k < 500 { 0.01 } else { 0.05 };
            let v: Vec<Vector3<f64>> = (0..3).map(|_| w + g.vector(s)).collect();
            if let Some(out) = est.update(&v) {
                if k == 499 {
                    assert!(out[0] < 0.02, "{out:?}");
                }
                last = est.pooled_sigma().unwrap();
            }
        }
        let expected = 0.05 * (2.0f64 / 3.0).sqrt();
        assert!((last / expected - 1.0).abs() < 0.2, "{last} vs {expected}");
    }

    #[test]
    fn bad_windows_are_refused() {
        assert!(RedundancyNoiseEstimator::new(1, 1.0, 0.01).is_err());
        assert!(RedundancyNoiseEstimator::new(4, 0.001, 0.01).is_err());
        assert!(RedundancyNoiseEstimator::new(4, f64::NAN, 0.01).is_err());
        assert!(RedundancyNoiseEstimator::new(4, 1.0, 0.0).is_err());
        let e = RedundancyNoiseEstimator::new(4, 0.01, 0.01).unwrap();
        assert_eq!(e.window_samples(), 1);
        assert_eq!(RedundancyNoiseEstimator::new(2, 10.0, 0.01).unwrap().window_samples(), 1000);
        // Two triads: no separation.
        let est = run(&[0.01, 0.02], 1.0, 200);
        assert!(est.sigmas().is_some() && est.separated_sigmas().is_none());
    }
}
