//! The design matrix of l sensing axes and the paper's two figures of merit
//! for it: the information volume (redundant-IMU paper §2.2.1) and the
//! partial redundancies (§2.2.2).

use nalgebra::{DMatrix, DVector, Matrix3, SymmetricEigen, Vector3};

use super::RedundancyError;

/// Singular values of H below this fraction of the largest count as zero:
/// far above rounding (≈1e-16) and far below any layout a person would
/// build (a 1e-6 rad tilt still counts as independent).
const RANK_TOLERANCE: f64 = 1e-9;

/// A diagonal element of S (a partial redundancy) below this is an axis
/// nothing else checks.
const CONTROL_TOLERANCE: f64 = 1e-9;

/// l sensing axes, unit vectors in the body frame, spanning all three
/// dimensions: the rows of the design matrix H (Eq. 17).
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    h: DMatrix<f64>,
}

impl Geometry {
    /// The axes in the order given, each normalised to unit length (a
    /// sensor measures along a line; its gain is the error model's
    /// business). Refuses a zero or non-finite direction, and directions
    /// that span fewer than three independent axes, saying how many they
    /// span.
    pub fn new(directions: &[Vector3<f64>]) -> Result<Geometry, RedundancyError> {
        let mut h = DMatrix::zeros(directions.len(), 3);
        for (axis, d) in directions.iter().enumerate() {
            let norm = d.norm();
            if !(norm.is_finite() && norm > 0.0) {
                return Err(RedundancyError::BadDirection { axis, x: d.x, y: d.y, z: d.z });
            }
            h.set_row(axis, &(d / norm).transpose());
        }
        let independent = independent_directions(&h);
        if independent < 3 {
            return Err(RedundancyError::TooFewIndependentAxes { given: directions.len(), independent });
        }
        Ok(Geometry { h })
    }

    /// H, l×3: row i is axis i's unit direction in the body frame.
    pub fn h(&self) -> &DMatrix<f64> {
        &self.h
    }

    /// The number of sensing axes l.
    pub fn len(&self) -> usize {
        self.h.nrows()
    }

    /// Never true: a geometry has at least three axes.
    pub fn is_empty(&self) -> bool {
        self.h.nrows() == 0
    }

    /// Axis i's unit direction in the body frame.
    pub fn direction(&self, axis: usize) -> Vector3<f64> {
        self.h.row(axis).transpose().fixed_rows::<3>(0).into_owned()
    }

    /// All directions, in order.
    pub fn directions(&self) -> Vec<Vector3<f64>> {
        (0..self.len()).map(|i| self.direction(i)).collect()
    }

    /// The system redundancy r = l − 3 (Eq. 11 with u = 3 parameters): the
    /// degrees of freedom of the parity space.
    pub fn redundancy(&self) -> usize {
        self.len() - 3
    }

    /// HᵀH: the information matrix of equal, uncorrelated unit-variance
    /// sensors (Eq. 5 with σ = 1).
    pub fn information_matrix(&self) -> Matrix3<f64> {
        let hth = self.h.transpose() * &self.h;
        Matrix3::from_fn(|r, c| hth[(r, c)])
    }

    /// J = det(HᵀH), the volume of the information ellipsoid (Eq. 6): larger
    /// is better; at most [`Geometry::optimal_information_volume`].
    pub fn information_volume(&self) -> f64 {
        self.information_matrix().determinant()
    }

    /// The largest J that l unit axes can reach, (l/3)³ (Eq. 8 with D = 3):
    /// every eigenvalue of HᵀH equal to l/3 (Eq. 7).
    pub fn optimal_information_volume(l: usize) -> f64 {
        (l as f64 / 3.0).powi(3)
    }

    /// J / J_opt: 1 for an optimal layout.
    pub fn information_ratio(&self) -> f64 {
        self.information_volume() / Self::optimal_information_volume(self.len())
    }

    /// The partial redundancies z_i = diag(I − H(HᵀR⁻¹H)⁻¹HᵀR⁻¹) (Eq. 9–10):
    /// how much each measurement is checked by the others, 0 (not at all)
    /// to 1; they sum to l − 3 (Eq. 11) whatever the layout. `r_diag` is
    /// the variance of each axis (R diagonal, sensors uncorrelated); `None`
    /// means equal variances, for which z does not depend on their value.
    ///
    /// # Panics
    /// If `r_diag` has not one finite positive entry per axis
    /// ([`Geometry::try_partial_redundancies`] returns the error instead).
    pub fn partial_redundancies(&self, r_diag: Option<&[f64]>) -> DVector<f64> {
        match self.try_partial_redundancies(r_diag) {
            Ok(z) => z,
            Err(e) => panic!("partial_redundancies: {e}"),
        }
    }

    /// [`Geometry::partial_redundancies`], refusing a bad `r_diag`.
    pub fn try_partial_redundancies(&self, r_diag: Option<&[f64]>) -> Result<DVector<f64>, RedundancyError> {
        let l = self.len();
        let r: Vec<f64> = match r_diag {
            None => vec![1.0; l],
            Some(r) if r.len() != l => {
                return Err(RedundancyError::Length { what: "r_diag", expected: l, got: r.len() });
            }
            Some(r) => {
                if let Some((axis, &value)) = r.iter().enumerate().find(|(_, v)| !(v.is_finite() && **v > 0.0)) {
                    return Err(RedundancyError::BadSigma { axis, value });
                }
                r.to_vec()
            }
        };
        // HᵀR⁻¹H, then z_i = 1 − h_iᵀ (HᵀR⁻¹H)⁻¹ h_i / r_i: the diagonal of
        // Eq. 9 without forming the l×l matrix.
        let mut info = Matrix3::zeros();
        for (i, ri) in r.iter().enumerate() {
            let h = self.direction(i);
            info += h * h.transpose() / *ri;
        }
        let cov = info.try_inverse().expect("rank 3 is checked at construction");
        Ok(DVector::from_fn(l, |i, _| {
            let h = self.direction(i);
            1.0 - (h.transpose() * cov * h)[(0, 0)] / r[i]
        }))
    }

    /// The sample standard deviation (n − 1 in the denominator) of the
    /// partial redundancies: the spread Eq. 12 minimises, in the form §3.6
    /// prints it (0.224 for the aligned pair of triads after one failure).
    pub fn partial_redundancy_std(&self, r_diag: Option<&[f64]>) -> f64 {
        sample_std(self.partial_redundancies(r_diag).as_slice())
    }

    /// S = I − H(HᵀH)⁻¹Hᵀ (Eq. 23), l×l: the projector on the parity space,
    /// S = PᵀP. Its diagonal is the partial redundancies of equal sensors.
    pub fn parity_projector(&self) -> DMatrix<f64> {
        let cov = self.information_matrix().try_inverse().expect("rank 3 is checked at construction");
        let l = self.len();
        DMatrix::from_fn(l, l, |i, j| {
            let delta = if i == j { 1.0 } else { 0.0 };
            delta - (self.direction(i).transpose() * cov * self.direction(j))[(0, 0)]
        })
    }

    /// The geometry without `axis`, the others in order (axis k > `axis`
    /// becomes k − 1). Refuses what would span fewer than three axes.
    pub fn without(&self, axis: usize) -> Result<Geometry, RedundancyError> {
        if axis >= self.len() {
            return Err(RedundancyError::AxisOutOfRange { axis, len: self.len() });
        }
        let rest: Vec<Vector3<f64>> = (0..self.len()).filter(|&i| i != axis).map(|i| self.direction(i)).collect();
        Geometry::new(&rest)
    }

    /// Whether a single fault on any axis can be detected: at least four
    /// axes (r = l − 3 ≥ 1, the paper's §2.4.2.1 condition l ≥ n + 1), and
    /// every axis checked by the others (z_i > 0; an axis no other one sees,
    /// like the lone z of a triad beside an x, can fail unnoticed).
    pub fn can_detect(&self) -> bool {
        self.len() >= 4 && self.uncontrolled_axes().is_empty()
    }

    /// Whether a single fault can also be told apart from a fault on any
    /// other axis: at least five axes, every one checked, and no two with
    /// the same fault signature (parallel columns of S, as two collinear
    /// axes in a pair of aligned triads have: then f_i²/S_ii ties and the
    /// isolation is a coin toss).
    ///
    /// The paper's §2.2 quotes [12] that four sensors can isolate a fault;
    /// in the parity space they cannot: with r = 1 every column of S lies on
    /// the one parity direction, so every f_i²/S_ii is the same number. Four
    /// detect, five isolate (the count this function asks for).
    pub fn can_isolate(&self) -> bool {
        self.len() >= 5 && self.uncontrolled_axes().is_empty() && self.indistinguishable_pairs().is_empty()
    }

    /// Axes whose partial redundancy is zero: no other axis checks them.
    pub fn uncontrolled_axes(&self) -> Vec<usize> {
        let s = self.parity_projector();
        (0..self.len()).filter(|&i| s[(i, i)] < CONTROL_TOLERANCE).collect()
    }

    /// Pairs of axes (i < j) whose faults look alike in the parity space
    /// (parallel columns of S), so that isolation cannot tell which failed.
    pub fn indistinguishable_pairs(&self) -> Vec<(usize, usize)> {
        indistinguishable_pairs(&self.parity_projector())
    }
}

/// The number of independent directions among the rows of `h`.
fn independent_directions(h: &DMatrix<f64>) -> usize {
    if h.nrows() == 0 {
        return 0;
    }
    let hth = h.transpose() * h;
    let eig = SymmetricEigen::new(hth);
    // Eigenvalues of HᵀH are the squared singular values of H.
    let max = eig.eigenvalues.iter().cloned().fold(0.0, f64::max);
    eig.eigenvalues.iter().filter(|&&e| e > max * RANK_TOLERANCE * RANK_TOLERANCE).count()
}

/// Pairs (i < j) of controlled axes whose columns of `s` are parallel:
/// |S_ij| = √(S_ii S_jj), the Cauchy–Schwarz bound for the projector S = PᵀP.
pub(crate) fn indistinguishable_pairs(s: &DMatrix<f64>) -> Vec<(usize, usize)> {
    let l = s.nrows();
    let mut pairs = Vec::new();
    for i in 0..l {
        for j in i + 1..l {
            let (sii, sjj) = (s[(i, i)], s[(j, j)]);
            if sii < CONTROL_TOLERANCE || sjj < CONTROL_TOLERANCE {
                continue;
            }
            if s[(i, j)].abs() >= (1.0 - 1e-9) * (sii * sjj).sqrt() {
                pairs.push((i, j));
            }
        }
    }
    pairs
}

/// Sample standard deviation, n − 1 in the denominator; 0 for fewer than
/// two values.
pub fn sample_std(values: &[f64]) -> f64 {
    let n = values.len();
    if n < 2 {
        return 0.0;
    }
    let mean = values.iter().sum::<f64>() / n as f64;
    (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Rotation3, Unit};

    fn geometry(rows: &[[f64; 3]]) -> Geometry {
        Geometry::new(&rows.iter().map(|r| Vector3::new(r[0], r[1], r[2])).collect::<Vec<_>>()).unwrap()
    }

    fn triads(rotations: &[Rotation3<f64>]) -> Geometry {
        let mut dirs = Vec::new();
        for r in rotations {
            for k in 0..3 {
                dirs.push(r.matrix().column(k).into_owned());
            }
        }
        Geometry::new(&dirs).unwrap()
    }

    #[test]
    fn fewer_than_three_independent_axes_are_refused_saying_how_many() {
        let planar = [Vector3::x(), Vector3::y(), Vector3::new(1.0, 1.0, 0.0), -Vector3::x()];
        let e = Geometry::new(&planar).unwrap_err();
        assert_eq!(e, RedundancyError::TooFewIndependentAxes { given: 4, independent: 2 });
        assert!(e.to_string().contains("only 2 independent"), "{e}");
        let e = Geometry::new(&[Vector3::z(), 2.0 * Vector3::z(), -Vector3::z()]).unwrap_err();
        assert_eq!(e, RedundancyError::TooFewIndependentAxes { given: 3, independent: 1 });
        assert!(matches!(
            Geometry::new(&[Vector3::x(), Vector3::zeros(), Vector3::z()]),
            Err(RedundancyError::BadDirection { axis: 1, .. })
        ));
        assert!(matches!(
            Geometry::new(&[Vector3::x(), Vector3::y(), Vector3::new(0.0, f64::NAN, 1.0)]),
            Err(RedundancyError::BadDirection { axis: 2, .. })
        ));
    }

    #[test]
    fn directions_are_normalised() {
        let g = geometry(&[[2.0, 0.0, 0.0], [0.0, 0.0, -5.0], [0.0, 3.0, 4.0]]);
        for i in 0..3 {
            assert!((g.direction(i).norm() - 1.0).abs() < 1e-15);
        }
        assert!((g.direction(2) - Vector3::new(0.0, 0.6, 0.8)).norm() < 1e-15);
    }

    /// §3.5: n triads give J = n³ whatever their orientations, and every
    /// z_i = (n − 1)/n; checked on random rotations.
    #[test]
    fn n_triads_reach_n_cubed_whatever_their_orientation() {
        // A fixed, simple generator: the test must not depend on a crate's
        // stream, only on the rotations being arbitrary.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in 1..=5usize {
            for _ in 0..20 {
                let rotations: Vec<Rotation3<f64>> = (0..n)
                    .map(|_| {
                        let axis = Unit::new_normalize(Vector3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5));
                        Rotation3::from_axis_angle(&axis, std::f64::consts::TAU * uniform())
                    })
                    .collect();
                let g = triads(&rotations);
                let j = g.information_volume();
                assert!((j - (n as f64).powi(3)).abs() < 1e-9 * j, "n = {n}: J = {j}");
                assert!((j - Geometry::optimal_information_volume(3 * n)).abs() < 1e-9 * j);
                let z = g.partial_redundancies(None);
                for zi in z.iter() {
                    assert!((zi - (n as f64 - 1.0) / n as f64).abs() < 1e-12, "n = {n}: z_i = {zi}");
                }
            }
        }
    }

    /// Eq. 11: Σz_i = l − 3 for any layout and any variances.
    #[test]
    fn partial_redundancies_sum_to_the_redundancy() {
        let g = geometry(&[
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 0.0],
            [0.3, -0.2, 0.9],
            [-0.5, 0.1, 0.2],
            [0.0, 0.7, -0.7],
        ]);
        let r = [1.0, 4.0, 0.25, 2.0, 9.0, 1.5, 0.7];
        for r_diag in [None, Some(&r[..])] {
            let z = g.partial_redundancies(r_diag);
            assert!((z.sum() - 4.0).abs() < 1e-12, "Σz = {}", z.sum());
            assert!(z.iter().all(|&zi| (0.0..=1.0).contains(&zi)));
        }
        // A noisier sensor is checked more by the others, and checks them less.
        let z_eq = g.partial_redundancies(None);
        let mut r2 = vec![1.0; 7];
        r2[4] = 100.0;
        let z_noisy = g.partial_redundancies(Some(&r2));
        assert!(z_noisy[4] > z_eq[4]);
        assert_eq!(
            g.try_partial_redundancies(Some(&[1.0; 3])),
            Err(RedundancyError::Length { what: "r_diag", expected: 7, got: 3 })
        );
    }

    /// §3.6, Fig. 17: two aligned triads H₁ = [I; I], J = 8 and z_i = 0.5;
    /// after the first triad's z fails, J* = 4 (not the (5/3)³ = 4.630 five
    /// optimal axes reach), z* = [½ ½ ½ ½ 0] and its standard deviation is
    /// the paper's 0.224 (the sample standard deviation, n − 1).
    #[test]
    fn the_aligned_pair_of_triads_after_one_failure_as_section_3_6_prints_it() {
        let g = triads(&[Rotation3::identity(), Rotation3::identity()]);
        assert!((g.information_volume() - 8.0).abs() < 1e-12);
        assert!(g.partial_redundancies(None).iter().all(|z| (z - 0.5).abs() < 1e-12));
        let failed = g.without(2).unwrap();
        assert!((failed.information_volume() - 4.0).abs() < 1e-12);
        assert_eq!(format!("{:.3}", Geometry::optimal_information_volume(5)), "4.630");
        let z = failed.partial_redundancies(None);
        let expected = [0.5, 0.5, 0.5, 0.5, 0.0];
        for (zi, e) in z.iter().zip(expected) {
            assert!((zi - e).abs() < 1e-12, "{z}");
        }
        assert_eq!(format!("{:.3}", failed.partial_redundancy_std(None)), "0.224");
        // The second triad's z now checks nothing: a fault there is unseen.
        assert_eq!(failed.uncontrolled_axes(), vec![4]);
        assert!(!failed.can_detect());
        // And a skewed second triad keeps every axis checked (Fig. 18).
        let skewed = triads(&[Rotation3::identity(), Rotation3::from_euler_angles(0.6, -0.4, 0.9)]).without(2).unwrap();
        assert!(skewed.uncontrolled_axes().is_empty());
        assert!(skewed.partial_redundancy_std(None) < 0.224);
    }

    #[test]
    fn four_axes_detect_five_isolate() {
        let tetra = geometry(&[[1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0], [-1.0, -1.0, 1.0]]);
        assert!(tetra.can_detect());
        assert!(!tetra.can_isolate(), "r = 1: every f_i²/S_ii is equal");
        assert_eq!(tetra.indistinguishable_pairs().len(), 6);
        let three = tetra.without(0).unwrap();
        assert!(!three.can_detect() && !three.can_isolate());
        let five = crate::redundancy::Layout::optimal_cone(5).geometry().unwrap();
        assert!(five.can_detect() && five.can_isolate());
        // Fig. 1's other optimum for five, one on the axis and four on the
        // cone 90° apart, is as good in J but cannot isolate: opposite
        // sensors on the cone (h₁ + h₃ ∥ h₀) share a fault signature.
        let axis5 = crate::redundancy::Layout::optimal_cone_with_axis(5).unwrap().geometry().unwrap();
        assert!((axis5.information_ratio() - 1.0).abs() < 1e-12);
        assert!(axis5.can_detect() && !axis5.can_isolate());
        assert_eq!(axis5.indistinguishable_pairs(), vec![(1, 3), (2, 4)]);
        // Two aligned triads: six axes, but the collinear pairs tie.
        let aligned = triads(&[Rotation3::identity(), Rotation3::identity()]);
        assert!(aligned.can_detect());
        assert!(!aligned.can_isolate());
        assert_eq!(aligned.indistinguishable_pairs(), vec![(0, 3), (1, 4), (2, 5)]);
        // Three aligned triads: a fault on one of three collinear axes is
        // told apart (f = B·(2/3, −1/3, −1/3)).
        assert!(triads(&[Rotation3::identity(); 3]).can_isolate());
    }

    #[test]
    fn without_renumbers_and_refuses_what_cannot_stand() {
        let g = geometry(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]]);
        let w = g.without(1).unwrap();
        assert_eq!(w.len(), 3);
        assert!((w.direction(1) - Vector3::z()).norm() < 1e-15);
        assert_eq!(g.without(4), Err(RedundancyError::AxisOutOfRange { axis: 4, len: 4 }));
        assert_eq!(w.without(0), Err(RedundancyError::TooFewIndependentAxes { given: 2, independent: 2 }));
    }

    #[test]
    fn the_parity_projector_is_symmetric_idempotent_and_annihilates_h() {
        let g = geometry(&[[1.0, 0.2, 0.0], [0.0, 1.0, 0.3], [0.1, 0.0, 1.0], [1.0, 1.0, 1.0], [1.0, -1.0, 0.5]]);
        let s = g.parity_projector();
        assert!((&s - s.transpose()).abs().max() < 1e-14);
        assert!((&s * &s - &s).abs().max() < 1e-14);
        assert!((&s * g.h()).abs().max() < 1e-14);
        assert!((s.trace() - 2.0).abs() < 1e-14);
        let z = g.partial_redundancies(None);
        for i in 0..5 {
            assert!((s[(i, i)] - z[i]).abs() < 1e-14);
        }
    }
}
