//! Parity-space fault detection and isolation (redundant-IMU paper §2.4.2,
//! after its reference [20]).
//!
//! z = Hx + n + b (Eq. 17). P spans the left null space of H: PH = 0 and
//! PPᵀ = I (§2.4.2.2), so the parity vector p = Pz = P(n + b) does not
//! depend on x (Eq. 20). Back in the measurement space, f = Pᵀp = Sz with
//! S = PᵀP = I − H(HᵀH)⁻¹Hᵀ (Eq. 21, 23). The test statistic is D = fᵀf
//! (Eq. 25); without a fault D/σ² is χ² with r = l − 3 degrees of freedom,
//! so the threshold for a false-alarm probability P_FA is
//! T = σ²·χ²⁻¹(1 − P_FA; r) (Eq. 26–28). A detected fault is isolated on
//! the axis with the largest f_i²/S_ii (§2.4.2.4).
//!
//! Unequal noise: the measurements are first divided by their own σ_i and
//! multiplied by a reference σ₀, the quadratic mean of the σ_i (equal to the
//! common σ when all are equal, so that D and T keep Eq. 25 and 28's units,
//! unit²). Then every axis has the variance σ₀², and Eq. 23–28 hold on the
//! scaled H (rows h_i·σ₀/σ_i), whose S is the one used. This is the
//! weighted form of the same test; the paper assumes equal σ.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use statrs::distribution::{ChiSquared, ContinuousCDF};

use super::geometry::indistinguishable_pairs;
use super::{Geometry, RedundancyError, Sigmas};

/// Healthy axes up to which a test keeps f in a stack buffer.
const STACK_AXES: usize = 64;

/// The outcome of one test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParityTest {
    /// D = fᵀf (Eq. 25), unit² (rad²/s² for gyros) of the reference σ₀.
    pub statistic: f64,
    /// T = σ₀²·χ²⁻¹(1 − P_FA; r) (Eq. 28), same unit.
    pub threshold: f64,
    /// D > T: a fault is declared.
    pub fault: bool,
    /// On a fault, the axis (an index of the geometry the detector was
    /// built from) with the largest f_i²/S_ii; `None` without a fault, and
    /// always `None` when the healthy axes cannot isolate (four axes, or two
    /// with the same fault signature: see [`ParityDetector::can_isolate`]).
    pub isolated: Option<usize>,
}

/// The parity test on a fixed set of healthy axes, ready to run at the
/// robot's rate: the scaled S, its diagonal and the threshold are computed
/// when the axes change; a test is l² multiply-adds and allocates nothing.
#[derive(Debug, Clone)]
pub struct ParityDetector {
    geometry: Geometry,
    sigmas: Vec<f64>,
    pfa: f64,
    sigma_ref: f64,
    excluded: Vec<usize>,
    /// The healthy axes, indices of `geometry`, in order.
    active: Vec<usize>,
    /// S of the scaled healthy axes with the scaling of z folded into its
    /// columns, column-major, la×la: f = Σ_j s_z[.., j]·z[active[j]].
    s_z: Vec<f64>,
    /// S_ii of the scaled healthy axes.
    s_diag: Vec<f64>,
    /// 1/S_ii, for the isolation ratio f_i²/S_ii without a division.
    inv_s_diag: Vec<f64>,
    /// P of the scaled healthy axes, r×la.
    p: DMatrix<f64>,
    threshold: f64,
    can_isolate: bool,
}

impl ParityDetector {
    /// A detector over every axis of `geometry`, whose axes have the noise
    /// `sigmas` (one common σ or one per axis, the axes' unit: rad/s for
    /// gyros, m/s² for accelerometers), declaring a fault in a fault-free
    /// sample with probability `pfa` (0 < pfa < 1). Needs four axes (r ≥ 1).
    pub fn new(geometry: Geometry, sigmas: impl Into<Sigmas>, pfa: f64) -> Result<ParityDetector, RedundancyError> {
        let sigmas = sigmas.into().per_axis(geometry.len())?;
        if !(pfa > 0.0 && pfa < 1.0) {
            return Err(RedundancyError::BadFalseAlarmProbability(pfa));
        }
        if geometry.len() < 4 {
            return Err(RedundancyError::NoRedundancy { axes: geometry.len() });
        }
        let sigma_ref = (sigmas.iter().map(|s| s * s).sum::<f64>() / sigmas.len() as f64).sqrt();
        let active: Vec<usize> = (0..geometry.len()).collect();
        let mut d = ParityDetector {
            geometry,
            sigmas,
            pfa,
            sigma_ref,
            excluded: Vec::new(),
            active,
            s_z: Vec::new(),
            s_diag: Vec::new(),
            inv_s_diag: Vec::new(),
            p: DMatrix::zeros(0, 0),
            threshold: 0.0,
            can_isolate: false,
        };
        d.rebuild()?;
        Ok(d)
    }

    /// Tests one sample `z`, one measurement per axis of the geometry in its
    /// order (excluded axes are ignored, whatever they hold).
    ///
    /// # Panics
    /// If `z` has not one entry per axis of the geometry.
    pub fn test(&self, z: &DVector<f64>) -> ParityTest {
        self.test_slice(z.as_slice())
    }

    /// [`ParityDetector::test`] on a slice: the hot path, no allocation.
    pub fn test_slice(&self, z: &[f64]) -> ParityTest {
        assert_eq!(z.len(), self.geometry.len(), "one measurement per axis");
        let la = self.active.len();
        if la > STACK_AXES {
            return self.test_rows(z);
        }
        // f = Σ_j column_j·z_j: independent lanes the compiler vectorises,
        // where a row-times-vector sum would be one serial chain.
        let mut f = [0.0; STACK_AXES];
        let f = &mut f[..la];
        for (col, &k) in self.s_z.chunks_exact(la).zip(&self.active) {
            let zk = z[k];
            for (fi, s) in f.iter_mut().zip(col) {
                *fi += s * zk;
            }
        }
        let statistic: f64 = f.iter().map(|v| v * v).sum();
        self.decide(statistic, f)
    }

    /// The same test for more axes than the stack buffer holds: f_i one at a
    /// time (S is symmetric, so a column is also a row).
    fn test_rows(&self, z: &[f64]) -> ParityTest {
        let la = self.active.len();
        let mut statistic = 0.0;
        let mut best = (f64::NEG_INFINITY, 0);
        for i in 0..la {
            let mut fi = 0.0;
            for (j, &k) in self.active.iter().enumerate() {
                fi += self.s_z[j * la + i] * z[k];
            }
            statistic += fi * fi;
            let ratio = fi * fi * self.inv_s_diag[i];
            if ratio > best.0 {
                best = (ratio, i);
            }
        }
        let fault = statistic > self.threshold;
        let isolated = (fault && self.can_isolate).then(|| self.active[best.1]);
        ParityTest { statistic, threshold: self.threshold, fault, isolated }
    }

    fn decide(&self, statistic: f64, f: &[f64]) -> ParityTest {
        let fault = statistic > self.threshold;
        let isolated = (fault && self.can_isolate).then(|| {
            let mut best = (f64::NEG_INFINITY, 0);
            for (i, (fi, inv)) in f.iter().zip(&self.inv_s_diag).enumerate() {
                let ratio = fi * fi * inv;
                if ratio > best.0 {
                    best = (ratio, i);
                }
            }
            self.active[best.1]
        });
        ParityTest { statistic, threshold: self.threshold, fault, isolated }
    }

    /// The parity vector p = P·z̃ (Eq. 20) of the scaled healthy
    /// measurements, r entries: for inspection (it allocates).
    pub fn parity_vector(&self, z: &DVector<f64>) -> DVector<f64> {
        assert_eq!(z.len(), self.geometry.len(), "one measurement per axis");
        let zs = DVector::from_iterator(
            self.active.len(),
            self.active.iter().map(|&k| z[k] * self.sigma_ref / self.sigmas[k]),
        );
        &self.p * zs
    }

    /// Stops testing `axis` (an index of the geometry), typically the one a
    /// test isolated: H, P, S and the threshold are rebuilt on the others.
    /// Refuses, changing nothing, when fewer than four axes would remain
    /// (detection needs four; isolation five, which [`ParityTest::isolated`]
    /// reflects), or when the rest no longer spans three dimensions.
    pub fn exclude(&mut self, axis: usize) -> Result<(), RedundancyError> {
        let l = self.geometry.len();
        if axis >= l {
            return Err(RedundancyError::AxisOutOfRange { axis, len: l });
        }
        let Some(pos) = self.active.iter().position(|&a| a == axis) else {
            return Err(RedundancyError::AlreadyExcluded { axis });
        };
        let remaining = self.active.len() - 1;
        if remaining < 4 {
            return Err(RedundancyError::TooFewAxes { axis, remaining, needed: 4, purpose: "fault detection" });
        }
        let saved = self.clone();
        self.active.remove(pos);
        if let Err(e) = self.rebuild() {
            *self = saved;
            return Err(e);
        }
        self.excluded.push(axis);
        Ok(())
    }

    /// The excluded axes (indices of the geometry), in the order excluded.
    pub fn excluded(&self) -> &[usize] {
        &self.excluded
    }

    /// The healthy axes, in order.
    pub fn active(&self) -> &[usize] {
        &self.active
    }

    /// T (Eq. 28), unit².
    pub fn threshold(&self) -> f64 {
        self.threshold
    }

    /// The degrees of freedom r = (healthy axes) − 3.
    pub fn dof(&self) -> usize {
        self.active.len() - 3
    }

    pub fn pfa(&self) -> f64 {
        self.pfa
    }

    /// σ₀, the reference the statistic and threshold are scaled to.
    pub fn sigma_ref(&self) -> f64 {
        self.sigma_ref
    }

    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// P (r × healthy axes) of the scaled healthy axes: PH̃ = 0, PPᵀ = I.
    pub fn parity_matrix(&self) -> &DMatrix<f64> {
        &self.p
    }

    /// S_ii of each healthy axis (scaled), in [`ParityDetector::active`]'s
    /// order: the non-centrality per unit bias², B²S_ii/σ₀² (Eq. 30).
    pub fn s_diagonal(&self) -> &[f64] {
        &self.s_diag
    }

    /// Whether a detected fault is isolated: five healthy axes or more,
    /// every one checked by the others, and no two with parallel fault
    /// signatures (with four, r = 1 and every f_i²/S_ii is equal; see
    /// [`Geometry::can_isolate`]). When false, [`ParityTest::isolated`] is
    /// always `None`: the detector still detects.
    pub fn can_isolate(&self) -> bool {
        self.can_isolate
    }

    fn rebuild(&mut self) -> Result<(), RedundancyError> {
        let la = self.active.len();
        let scale: Vec<f64> = self.active.iter().map(|&k| self.sigma_ref / self.sigmas[k]).collect();
        let mut h = DMatrix::zeros(la, 3);
        for (row, &k) in self.active.iter().enumerate() {
            h.set_row(row, &(self.geometry.h().row(k) * scale[row]));
        }
        let hth = h.transpose() * &h;
        let eig = SymmetricEigen::new(hth.clone());
        let max = eig.eigenvalues.max();
        if eig.eigenvalues.min().partial_cmp(&(max * 1e-18)) != Some(std::cmp::Ordering::Greater) {
            let independent = eig.eigenvalues.iter().filter(|&&e| e > max * 1e-18).count();
            return Err(RedundancyError::TooFewIndependentAxes { given: la, independent });
        }
        let inv = hth.try_inverse().expect("positive definite");
        // Eq. 23.
        let s = DMatrix::identity(la, la) - &h * inv * h.transpose();
        // P: the eigenvectors of S with eigenvalue 1 (S = PᵀP is the
        // projector on the parity space), as rows.
        let se = SymmetricEigen::new(s.clone());
        let r = la - 3;
        let mut order: Vec<usize> = (0..la).collect();
        order.sort_by(|&a, &b| se.eigenvalues[b].total_cmp(&se.eigenvalues[a]));
        let mut p = DMatrix::zeros(r, la);
        for (row, &k) in order.iter().take(r).enumerate() {
            p.set_row(row, &se.eigenvectors.column(k).transpose());
        }
        let chi2 = ChiSquared::new(r as f64).expect("r ≥ 1");
        // Eq. 28: Q⁻¹(P_FA) = P⁻¹(1 − P_FA).
        let threshold = self.sigma_ref * self.sigma_ref * chi2.inverse_cdf(1.0 - self.pfa);
        let mut s_z = vec![0.0; la * la];
        for i in 0..la {
            for j in 0..la {
                s_z[j * la + i] = s[(i, j)] * scale[j];
            }
        }
        let s_diag: Vec<f64> = (0..la).map(|i| s[(i, i)]).collect();
        let controlled = s_diag.iter().all(|&d| d > 1e-9);
        self.can_isolate = la >= 5 && controlled && indistinguishable_pairs(&s).is_empty();
        // An axis nothing checks gets f_i = 0: keep the ratio finite.
        self.inv_s_diag = s_diag.iter().map(|&d| 1.0 / d.max(1e-300)).collect();
        self.s_diag = s_diag;
        self.s_z = s_z;
        self.p = p;
        self.threshold = threshold;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::redundancy::Layout;

    fn fmt4(x: f64) -> String {
        format!("{x:.4}")
    }

    /// The χ² quantiles statrs computes, against the printed tables
    /// (Abramowitz & Stegun Table 26.8: χ²₀.₉₅(9) = 16.919, χ²₀.₉₉(9) =
    /// 21.666, χ²₀.₉₉₉(3) = 16.266).
    #[test]
    fn thresholds_are_chi_square_quantiles() {
        let g = Layout::Tetrahedron.geometry().unwrap();
        let d = ParityDetector::new(g.clone(), 1.0, 0.05).unwrap();
        assert_eq!(d.dof(), 9);
        assert_eq!(format!("{:.3}", d.threshold()), "16.919");
        assert_eq!(format!("{:.3}", ParityDetector::new(g, 1.0, 0.01).unwrap().threshold()), "21.666");
        let d = ParityDetector::new(Layout::Dodecahedron.geometry().unwrap(), 1.0, 1e-3).unwrap();
        assert_eq!(format!("{:.3}", d.threshold()), "16.266");
    }

    /// §4.5: 12 gyro measurements of 4 triads, σ = 0.01 rad/s. Eq. 28 gives
    /// T(5 %) = 1.69e-3 and T(1 %) = 2.17e-3 rad²/s²; the paper prints
    /// 0.0155 and 0.0198, both 9.15× these. The factor is the same for both
    /// P_FA, so the paper's own threshold has r = 9 = l − 3 and scales as
    /// χ²⁻¹(1 − P_FA; 9): its ratio T(1 %)/T(5 %) = 0.0198/0.0155 = 1.277
    /// (1.270–1.285 within the printed digits) is χ²'s 1.281 at r = 9 and
    /// not at r = 8 (1.296) or r = 10 (1.268). The absolute values are those
    /// of σ² = 9.15e-4 rad²/s² (σ ≈ 0.0302 rad/s), not of the σ printed
    /// beside them.
    #[test]
    fn the_section_4_5_thresholds() {
        let g = Layout::Tetrahedron.geometry().unwrap();
        let t05 = ParityDetector::new(g.clone(), 0.01, 0.05).unwrap().threshold();
        let t01 = ParityDetector::new(g.clone(), 0.01, 0.01).unwrap().threshold();
        assert_eq!(format!("{t05:.3e}"), "1.692e-3");
        assert_eq!(format!("{t01:.3e}"), "2.167e-3");
        let (lo, hi) = (0.01975 / 0.01555, 0.01985 / 0.01545);
        assert!((lo..=hi).contains(&(t01 / t05)), "{}", t01 / t05);
        let ratio_at = |r: f64| {
            let c = ChiSquared::new(r).unwrap();
            c.inverse_cdf(0.99) / c.inverse_cdf(0.95)
        };
        assert!(!(lo..=hi).contains(&ratio_at(8.0)) && !(lo..=hi).contains(&ratio_at(10.0)));
        // The one σ that gives both printed digits.
        let sigma = (0.0155 / (t05 / 1e-4)).sqrt();
        assert_eq!(format!("{sigma:.4}"), "0.0303");
        let at = |pfa| ParityDetector::new(g.clone(), 0.03025, pfa).unwrap().threshold();
        assert_eq!(fmt4(at(0.05)), "0.0155");
        assert_eq!(fmt4(at(0.01)), "0.0198");
    }

    /// The stack-buffer path and the one for many axes give the same test,
    /// and a layout past the buffer (70 axes) runs.
    #[test]
    fn both_test_paths_agree() {
        let mut d = ParityDetector::new(Layout::Tetrahedron.geometry().unwrap(), 0.01, 0.05).unwrap();
        d.exclude(4).unwrap();
        let mut z = DVector::from_fn(12, |i, _| ((i * 7919) % 13) as f64 * 0.004 - 0.02);
        z[7] += 0.2;
        let (a, b) = (d.test(&z), d.test_rows(z.as_slice()));
        assert_eq!((a.fault, a.isolated), (b.fault, b.isolated));
        assert!((a.statistic - b.statistic).abs() < 1e-15 && a.isolated == Some(7));
        let big = Layout::Orthogonal { triads: 24 }.geometry().unwrap();
        let d = ParityDetector::new(big, 1.0, 0.01).unwrap();
        let mut z = DVector::zeros(72);
        z[40] = 20.0;
        assert_eq!(d.test(&z).isolated, Some(40));
    }

    #[test]
    fn p_spans_the_parity_space() {
        for layout in [Layout::Tetrahedron, Layout::Dodecahedron, Layout::optimal_cone(5)] {
            let g = layout.geometry().unwrap();
            let d = ParityDetector::new(g.clone(), 0.01, 0.01).unwrap();
            let p = d.parity_matrix();
            assert_eq!(p.nrows(), g.len() - 3);
            assert!((p * g.h()).abs().max() < 1e-12, "PH = 0");
            assert!((p * p.transpose() - DMatrix::identity(p.nrows(), p.nrows())).abs().max() < 1e-12, "PPᵀ = I");
            assert!((p.transpose() * p - g.parity_projector()).abs().max() < 1e-12, "PᵀP = S");
        }
    }

    /// D does not depend on x (Eq. 20), equals |p|² and |Sz|², and a bias
    /// large against T is isolated on its axis.
    #[test]
    fn a_large_bias_is_detected_and_isolated_whatever_the_motion() {
        let g = Layout::Dodecahedron.geometry().unwrap();
        let d = ParityDetector::new(g.clone(), 0.01, 1e-3).unwrap();
        let x = DVector::from_column_slice(&[3.0, -2.0, 0.5]);
        let clean = g.h() * &x;
        let t = d.test(&clean);
        assert!(t.statistic < 1e-20 && !t.fault && t.isolated.is_none());
        for axis in 0..6 {
            let mut z = clean.clone();
            z[axis] += 0.2;
            let t = d.test(&z);
            assert!(t.fault, "axis {axis}");
            assert_eq!(t.isolated, Some(axis));
            let s = g.parity_projector();
            let f = &s * &z;
            assert!((t.statistic - f.norm_squared()).abs() < 1e-12);
            assert!((t.statistic - d.parity_vector(&z).norm_squared()).abs() < 1e-12);
        }
    }

    #[test]
    fn excluding_an_isolated_axis_keeps_detecting_down_to_four() {
        let g = Layout::Dodecahedron.geometry().unwrap();
        let mut d = ParityDetector::new(g.clone(), 0.01, 1e-3).unwrap();
        let t6 = d.threshold();
        d.exclude(2).unwrap();
        assert_eq!(d.excluded(), &[2]);
        assert_eq!(d.dof(), 2);
        assert!(d.can_isolate());
        assert!(d.threshold() < t6);
        let mut z = DVector::zeros(6);
        z[2] = f64::NAN; // the failed sensor may read anything
        z[4] = 0.3;
        let t = d.test(&z);
        assert!(t.fault && t.isolated == Some(4), "{t:?}");
        d.exclude(4).unwrap();
        assert!(!d.can_isolate(), "four axes detect, they do not isolate");
        let mut z = DVector::zeros(6);
        z[0] = 0.3;
        let t = d.test(&z);
        assert!(t.fault);
        assert_eq!(t.isolated, None);
        assert_eq!(
            d.exclude(0),
            Err(RedundancyError::TooFewAxes { axis: 0, remaining: 3, needed: 4, purpose: "fault detection" })
        );
        assert_eq!(d.exclude(2), Err(RedundancyError::AlreadyExcluded { axis: 2 }));
        assert_eq!(d.exclude(6), Err(RedundancyError::AxisOutOfRange { axis: 6, len: 6 }));
        assert_eq!(d.excluded(), &[2, 4]);
        // The threshold follows the remaining r = 1.
        let chi = ChiSquared::new(1.0).unwrap().inverse_cdf(1.0 - 1e-3);
        assert!((d.threshold() - 1e-4 * chi).abs() < 1e-12);
        // The rebuilt S is that of the remaining geometry.
        let rest = g.without(4).unwrap().without(2).unwrap();
        let s = rest.parity_projector();
        for (i, sii) in d.s_diagonal().iter().enumerate() {
            assert!((sii - s[(i, i)]).abs() < 1e-12);
        }
    }

    /// With one noisier axis, the scaled test keeps the false-alarm rate
    /// and a bias on the quiet axes counts for more.
    #[test]
    fn unequal_sigmas_scale_the_measurements() {
        let g = Layout::Dodecahedron.geometry().unwrap();
        let sig = vec![0.01, 0.01, 0.01, 0.01, 0.01, 0.05];
        let d = ParityDetector::new(g.clone(), sig.clone(), 1e-3).unwrap();
        let s0 = d.sigma_ref();
        assert!((s0 - (5.0f64 * 1e-4 + 25e-4).sqrt() / 6f64.sqrt()).abs() < 1e-15);
        let common = ParityDetector::new(g.clone(), 0.01, 1e-3).unwrap();
        assert_eq!(common.sigma_ref(), 0.01);
        let mut z = DVector::zeros(6);
        z[5] = 0.08; // 1.6 σ of the noisy axis, 8 σ of the others: no fault
        assert!(!d.test(&z).fault);
        assert!(common.test(&z).fault, "the equal-σ test would cry wolf");
        assert!(matches!(ParityDetector::new(g.clone(), vec![1.0; 5], 0.1), Err(RedundancyError::Length { .. })));
        assert!(matches!(ParityDetector::new(g.clone(), 1.0, 0.0), Err(RedundancyError::BadFalseAlarmProbability(_))));
        assert!(matches!(ParityDetector::new(g, 1.0, 1.0), Err(RedundancyError::BadFalseAlarmProbability(_))));
    }

    #[test]
    fn three_axes_cannot_be_tested_and_aligned_pairs_do_not_isolate() {
        let g = Layout::Orthogonal { triads: 1 }.geometry().unwrap();
        let e = ParityDetector::new(g, 1.0, 0.01).unwrap_err();
        assert!(e.to_string().contains("at least 4"), "{e}");
        let d = ParityDetector::new(Layout::Orthogonal { triads: 2 }.geometry().unwrap(), 1.0, 0.01).unwrap();
        assert!(!d.can_isolate());
        let mut z = DVector::zeros(6);
        z[0] = 10.0;
        let t = d.test(&z);
        assert!(t.fault && t.isolated.is_none());
    }
}
