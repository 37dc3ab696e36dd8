//! The synthetic IMU (redundant-IMU paper §2.5.2, used in §4.3): the
//! redundant axes projected onto one body-frame vector by weighted least
//! squares, x̂ = (HᵀWH)⁻¹HᵀW·z with W = diag(1/σ_i²) (Eq. 19 with the
//! weights of Eq. 3–4).

use nalgebra::{DVector, Dyn, Matrix3, OMatrix, U3, Vector3};

use super::{Geometry, RedundancyError, Sigmas};

/// One fused measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fused {
    /// The body-frame vector, in the axes' unit (rad/s or m/s²).
    pub value: Vector3<f64>,
    /// Its covariance (HᵀWH)⁻¹, unit²: the noise of the estimate when the
    /// σ given are the sensors' (σ²/n on each axis for n equal triads,
    /// Eq. 13).
    pub covariance: Matrix3<f64>,
}

/// Fuses l redundant axes into one body-frame vector at the robot's rate:
/// the 3×l gain is computed when the weights or the healthy axes change,
/// and a fusion is one 3×l product, with no allocation.
#[derive(Debug, Clone)]
pub struct SyntheticImu {
    geometry: Geometry,
    sigmas: Vec<f64>,
    healthy: Vec<bool>,
    excluded: Vec<usize>,
    /// (HᵀWH)⁻¹HᵀW over every axis, zero columns for the excluded ones, so
    /// that a fusion reads the full measurement vector.
    gain: OMatrix<f64, U3, Dyn>,
    covariance: Matrix3<f64>,
}

impl SyntheticImu {
    /// A synthetic IMU over every axis of `geometry`, each with the noise
    /// standard deviation `sigmas` gives (common or per axis, the axes'
    /// unit).
    pub fn new(geometry: Geometry, sigmas: impl Into<Sigmas>) -> Result<SyntheticImu, RedundancyError> {
        let sigmas = sigmas.into().per_axis(geometry.len())?;
        let l = geometry.len();
        let mut imu = SyntheticImu {
            geometry,
            sigmas,
            healthy: vec![true; l],
            excluded: Vec::new(),
            gain: OMatrix::<f64, U3, Dyn>::zeros(l),
            covariance: Matrix3::zeros(),
        };
        imu.rebuild().expect("a geometry spans three axes");
        Ok(imu)
    }

    /// The least-squares body-frame vector of the measurements `z`, one per
    /// axis of the geometry in its order (excluded axes are read and
    /// ignored, so a failed sensor's value may be anything, NaN included).
    ///
    /// # Panics
    /// If `z` has not one entry per axis of the geometry.
    pub fn fuse(&self, z: &DVector<f64>) -> Fused {
        self.fuse_slice(z.as_slice())
    }

    /// [`SyntheticImu::fuse`] on a slice.
    pub fn fuse_slice(&self, z: &[f64]) -> Fused {
        assert_eq!(z.len(), self.geometry.len(), "one measurement per axis");
        let mut value = Vector3::zeros();
        for (i, &zi) in z.iter().enumerate() {
            if self.healthy[i] {
                value += self.gain.column(i) * zi;
            }
        }
        Fused { value, covariance: self.covariance }
    }

    /// New noise levels (one per axis of the geometry, the axes' unit), e.g.
    /// from [`super::RedundancyNoiseEstimator`]; the weights follow at once.
    /// Allocates nothing. On error nothing changes.
    pub fn set_sigmas(&mut self, sigmas: &[f64]) -> Result<(), RedundancyError> {
        if sigmas.len() != self.sigmas.len() {
            return Err(RedundancyError::Length { what: "sigmas", expected: self.sigmas.len(), got: sigmas.len() });
        }
        if let Some((axis, &value)) = sigmas.iter().enumerate().find(|(_, s)| !(s.is_finite() && **s > 0.0)) {
            return Err(RedundancyError::BadSigma { axis, value });
        }
        self.sigmas.copy_from_slice(sigmas);
        self.rebuild().expect("the healthy axes already span three dimensions");
        Ok(())
    }

    /// Stops using `axis` (an index of the geometry): the gain is rebuilt on
    /// the healthy axes. Refuses to leave fewer than three, or three that do
    /// not span the body frame; then nothing changes.
    pub fn exclude(&mut self, axis: usize) -> Result<(), RedundancyError> {
        let l = self.geometry.len();
        if axis >= l {
            return Err(RedundancyError::AxisOutOfRange { axis, len: l });
        }
        if !self.healthy[axis] {
            return Err(RedundancyError::AlreadyExcluded { axis });
        }
        let remaining = self.healthy.iter().filter(|&&h| h).count() - 1;
        if remaining < 3 {
            return Err(RedundancyError::TooFewAxes { axis, remaining, needed: 3, purpose: "a 3-D estimate" });
        }
        self.healthy[axis] = false;
        if let Err(e) = self.rebuild() {
            self.healthy[axis] = true;
            self.rebuild().expect("the previous axes spanned three dimensions");
            return Err(e);
        }
        self.excluded.push(axis);
        Ok(())
    }

    /// The excluded axes, in the order they were excluded.
    pub fn excluded(&self) -> &[usize] {
        &self.excluded
    }

    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    pub fn sigmas(&self) -> &[f64] {
        &self.sigmas
    }

    /// The covariance of every fused value, (HᵀWH)⁻¹ on the healthy axes.
    pub fn covariance(&self) -> &Matrix3<f64> {
        &self.covariance
    }

    /// The 3×l gain: column i is what measurement i contributes per unit.
    pub fn gain(&self) -> &OMatrix<f64, U3, Dyn> {
        &self.gain
    }

    fn rebuild(&mut self) -> Result<(), RedundancyError> {
        let mut info = Matrix3::zeros();
        for i in 0..self.geometry.len() {
            if self.healthy[i] {
                let h = self.geometry.direction(i);
                info += h * h.transpose() / (self.sigmas[i] * self.sigmas[i]);
            }
        }
        // Conditioning relative to the weights: a near-singular information
        // matrix means the healthy axes no longer span three dimensions.
        let eig = info.symmetric_eigenvalues();
        let (min, max) = (eig.min(), eig.max());
        if min.partial_cmp(&(max * 1e-18)) != Some(std::cmp::Ordering::Greater) {
            let independent = eig.iter().filter(|&&e| e > max * 1e-18).count();
            let given = self.healthy.iter().filter(|&&h| h).count();
            return Err(RedundancyError::TooFewIndependentAxes { given, independent });
        }
        let cov = info.try_inverse().expect("positive definite");
        for i in 0..self.geometry.len() {
            let col = if self.healthy[i] {
                cov * self.geometry.direction(i) / (self.sigmas[i] * self.sigmas[i])
            } else {
                Vector3::zeros()
            };
            self.gain.set_column(i, &col);
        }
        self.covariance = cov;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::redundancy::Layout;

    fn z_of(g: &Geometry, x: Vector3<f64>) -> DVector<f64> {
        g.h() * DVector::from_column_slice(x.as_slice())
    }

    #[test]
    fn noiseless_measurements_give_back_the_vector() {
        for layout in [Layout::Tetrahedron, Layout::Dodecahedron, Layout::optimal_cone(5)] {
            let g = layout.geometry().unwrap();
            let imu = SyntheticImu::new(g.clone(), 0.01).unwrap();
            let x = Vector3::new(0.3, -1.2, 2.5);
            assert!((imu.fuse(&z_of(&g, x)).value - x).norm() < 1e-12, "{}", layout.name());
        }
    }

    /// Eq. 13: n equal triads fuse to σ/√n on every axis; 4 optimal
    /// single-axis sensors to σ²·3/4.
    #[test]
    fn the_covariance_is_eq13s() {
        let imu = SyntheticImu::new(Layout::Tetrahedron.geometry().unwrap(), 0.0194).unwrap();
        let expected = 0.0194f64.powi(2) / 4.0;
        assert!((imu.covariance() - Matrix3::identity() * expected).abs().max() < 1e-15);
        // The paper's four MT-i gyros averaged 0.0194 rad/s: their best
        // estimate 0.0097 (measured: 0.0101, §4.4.1).
        assert_eq!(format!("{:.4}", imu.covariance()[(0, 0)].sqrt()), "0.0097");
        let imu = SyntheticImu::new(Layout::optimal_cone(4).geometry().unwrap(), 2.0).unwrap();
        assert!((imu.covariance() - Matrix3::identity() * 3.0).abs().max() < 1e-12);
    }

    /// The covariance is the spread of the fused values: checked on 20,000
    /// noisy samples with unequal σ (a deterministic generator; the
    /// tolerance is 5 standard errors of a variance from 20,000 samples).
    #[test]
    fn unequal_sigmas_weigh_the_quieter_axes_more_and_the_covariance_holds() {
        let g = Layout::Tetrahedron.geometry().unwrap();
        let sigmas: Vec<f64> = [0.017, 0.018, 0.018, 0.025].iter().flat_map(|&s| [s, s, s]).collect();
        let imu = SyntheticImu::new(g.clone(), sigmas.clone()).unwrap();
        // Box–Muller on a xorshift: enough for a variance check.
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut u = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let n = 20_000;
        let mut sum = Matrix3::zeros();
        let x = Vector3::new(0.1, 0.2, -0.3);
        for _ in 0..n {
            let mut z = z_of(&g, x);
            for (i, s) in sigmas.iter().enumerate() {
                let g = (-2.0 * u().ln()).sqrt() * (std::f64::consts::TAU * u()).cos();
                z[i] += s * g;
            }
            let e = imu.fuse(&z).value - x;
            sum += e * e.transpose();
        }
        let empirical = sum / n as f64;
        for k in 0..3 {
            let want = imu.covariance()[(k, k)];
            let tol = 5.0 * want * (2.0 / n as f64).sqrt();
            assert!((empirical[(k, k)] - want).abs() < tol, "axis {k}: {} vs {want}", empirical[(k, k)]);
        }
        // Better than the equal-weight average of the same sensors.
        let equal = SyntheticImu::new(g, 0.02).unwrap();
        let equal_cov = equal.gain()
            * nalgebra::DMatrix::from_diagonal(&DVector::from_iterator(12, sigmas.iter().map(|s| s * s)))
            * equal.gain().transpose();
        assert!(imu.covariance().trace() < equal_cov.trace());
    }

    #[test]
    fn an_excluded_axis_no_longer_counts_and_three_must_remain() {
        let g = Layout::optimal_cone(5).geometry().unwrap();
        let mut imu = SyntheticImu::new(g.clone(), 0.01).unwrap();
        let x = Vector3::new(1.0, 2.0, 3.0);
        let mut z = z_of(&g, x);
        z[2] = f64::NAN;
        imu.exclude(2).unwrap();
        assert!((imu.fuse(&z).value - x).norm() < 1e-12);
        assert_eq!(imu.exclude(2), Err(RedundancyError::AlreadyExcluded { axis: 2 }));
        assert_eq!(imu.exclude(7), Err(RedundancyError::AxisOutOfRange { axis: 7, len: 5 }));
        imu.exclude(0).unwrap();
        assert_eq!(
            imu.exclude(1),
            Err(RedundancyError::TooFewAxes { axis: 1, remaining: 2, needed: 3, purpose: "a 3-D estimate" })
        );
        assert_eq!(imu.excluded(), &[2, 0]);
        assert!((imu.fuse(&z).value - x).norm() < 1e-12);
        // Three axes in a plane are refused, and nothing changes.
        let planar = Geometry::new(&[Vector3::x(), Vector3::y(), Vector3::new(1.0, 1.0, 0.0), Vector3::z()]).unwrap();
        let mut imu = SyntheticImu::new(planar, 1.0).unwrap();
        let before = *imu.covariance();
        assert!(matches!(imu.exclude(3), Err(RedundancyError::TooFewIndependentAxes { .. })));
        assert_eq!(*imu.covariance(), before);
        assert!(imu.excluded().is_empty());
    }

    #[test]
    fn sigmas_are_checked_and_set_live() {
        let g = Layout::Dodecahedron.geometry().unwrap();
        assert!(matches!(SyntheticImu::new(g.clone(), 0.0), Err(RedundancyError::BadSigma { axis: 0, .. })));
        assert!(matches!(
            SyntheticImu::new(g.clone(), vec![1.0; 5]),
            Err(RedundancyError::Length { expected: 6, got: 5, .. })
        ));
        let mut imu = SyntheticImu::new(g, 1.0).unwrap();
        let c1 = *imu.covariance();
        imu.set_sigmas(&[2.0; 6]).unwrap();
        assert!((imu.covariance() - c1 * 4.0).abs().max() < 1e-12);
        assert!(imu.set_sigmas(&[1.0, 1.0, f64::NAN, 1.0, 1.0, 1.0]).is_err());
        assert!((imu.covariance() - c1 * 4.0).abs().max() < 1e-12, "unchanged on error");
    }
}
