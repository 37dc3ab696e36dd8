//! The configurations the redundant-IMU paper compares (§2.2, §3), as sensor
//! mounts in the body frame.
//!
//! A *triad* layout mounts whole three-axis IMUs; a *single-axis* layout
//! mounts one sensing axis per sensor (a single gyro or accelerometer, or a
//! triad of which only x is used).

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::{Geometry, RedundancyError};

/// The paper's sensor configurations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Layout {
    /// `triads` three-axis IMUs, all aligned with the body axes (H = [I; I;
    /// …], the "orthogonal configuration" of §5.8 and H₁ of §3.6).
    Orthogonal { triads: usize },
    /// Four triads on the faces of a regular tetrahedron (Fig. 19, the
    /// experiment of §4): each triad's frame is Eq. 39's R(λ, φ) at the
    /// longitude λ and latitude φ of one axis of Pejsa's tetrad (Fig. 15,
    /// α = β = 35.26°), so that its z axis lies on that tetrad axis.
    Tetrahedron,
    /// `n` single-axis sensors on a cone about the body z axis of half-angle
    /// `half_angle_rad`, equally spaced in azimuth starting at the body x
    /// axis (Fig. 1); with `one_on_axis`, the first sensor lies on the cone's
    /// axis and the other n − 1 on the cone.
    Cone { n: usize, half_angle_rad: f64, one_on_axis: bool },
    /// Six single-axis sensors normal to the faces of half a regular
    /// dodecahedron (one face on top, the five around it): the classic
    /// skewed six, every pair of axes 63.43° apart. It is also the optimal
    /// cone with one sensor on the axis for n = 6 (Eq. 1: arccos √(1/5)).
    Dodecahedron,
}

/// One sensor on the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayoutMount {
    /// The sensor frame's axes expressed in the body frame: `orientation *
    /// v_sensor = v_body`, so the sensor's x axis in the body frame is
    /// `orientation * Vector3::x()`.
    pub orientation: UnitQuaternion<f64>,
    /// Which of the sensor's x, y and z it measures; a single-axis sensor
    /// measures x only, along its sensing direction.
    pub axes: [bool; 3],
}

impl LayoutMount {
    /// The measured axes in the body frame, in x, y, z order.
    pub fn directions(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        let m = self.orientation.to_rotation_matrix().into_inner();
        (0..3).filter(|&k| self.axes[k]).map(move |k| m.column(k).into_owned())
    }
}

/// Eq. 1, first case: the half-angle of the optimal cone with every sensor
/// on it, arccos √(1/3) = 54.74° for any n (the axes of a cube's diagonal).
pub fn optimal_cone_half_angle_rad() -> f64 {
    (1.0f64 / 3.0).sqrt().acos()
}

/// Eq. 1, second case: the half-angle of the optimal cone with one sensor
/// on its axis and n − 1 on the cone, arccos √((n − 3)/(3(n − 1))); 65.91°
/// for n = 5, 70.53° for n = 4, 63.43° for n = 6. `None` below n = 4,
/// where no such cone spans three dimensions.
pub fn optimal_cone_with_axis_half_angle_rad(n: usize) -> Option<f64> {
    if n < 4 {
        return None;
    }
    let n = n as f64;
    Some(((n - 3.0) / (3.0 * (n - 1.0))).sqrt().acos())
}

/// The elevation α = β of the optimal tetrad (Fig. 15, §3.4): arcsin √(1/3)
/// = 35.26°, which maximises J(α, β) = 8(sin²α + sin²β)cos²α cos²β.
pub fn tetrad_elevation_rad() -> f64 {
    (1.0f64 / 3.0).sqrt().asin()
}

/// Eq. 39: the rotation from the body frame to the frame whose axes are
/// north, east and down at longitude `lambda` and latitude `phi` on a sphere
/// about the body origin (its rows are those axes in body coordinates).
pub fn eq39_rotation(lambda: f64, phi: f64) -> Matrix3<f64> {
    let (sl, cl) = lambda.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Matrix3::new(-sp * cl, -sp * sl, cp, -sl, cl, 0.0, -cp * cl, -cp * sl, -sp)
}

impl Layout {
    /// Eq. 1's first optimum: n sensors, all on a cone at 54.74°.
    pub fn optimal_cone(n: usize) -> Layout {
        Layout::Cone { n, half_angle_rad: optimal_cone_half_angle_rad(), one_on_axis: false }
    }

    /// Eq. 1's second optimum: one sensor on the axis, n − 1 on the cone;
    /// `None` below n = 4.
    pub fn optimal_cone_with_axis(n: usize) -> Option<Layout> {
        optimal_cone_with_axis_half_angle_rad(n).map(|a| Layout::Cone { n, half_angle_rad: a, one_on_axis: true })
    }

    /// Whether the layout mounts whole triads.
    pub fn is_triad_layout(&self) -> bool {
        matches!(self, Layout::Orthogonal { .. } | Layout::Tetrahedron)
    }

    /// Checks the sizes and angles before anything is built.
    pub fn validate(&self) -> Result<(), RedundancyError> {
        match *self {
            Layout::Orthogonal { triads: 0 } => {
                Err(RedundancyError::BadLayout("an orthogonal layout needs at least one triad".into()))
            }
            Layout::Cone { n, half_angle_rad, one_on_axis } => {
                let min = if one_on_axis { 4 } else { 3 };
                if n < min {
                    return Err(RedundancyError::BadLayout(format!(
                        "a cone with{} a sensor on its axis needs at least {min} sensors to span three dimensions, \
                         got {n}",
                        if one_on_axis { "" } else { "out" }
                    )));
                }
                if !(half_angle_rad.is_finite() && half_angle_rad > 0.0 && half_angle_rad < PI) {
                    return Err(RedundancyError::BadLayout(format!(
                        "a cone's half-angle must lie strictly between 0° and 180°, got {:.4}°",
                        half_angle_rad.to_degrees()
                    )));
                }
                if (half_angle_rad - FRAC_PI_2).abs() < 1e-12 && !one_on_axis {
                    return Err(RedundancyError::BadLayout(
                        "a cone of half-angle 90° is a plane: its sensors span two dimensions".into(),
                    ));
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// The sensors, in mount order.
    pub fn mounts(&self) -> Vec<LayoutMount> {
        const TRIAD: [bool; 3] = [true, true, true];
        match *self {
            Layout::Orthogonal { triads } => {
                vec![LayoutMount { orientation: UnitQuaternion::identity(), axes: TRIAD }; triads]
            }
            Layout::Tetrahedron => {
                let a = tetrad_elevation_rad();
                // Fig. 15: two axes at elevation +α in the x-z plane, two at
                // −β in the y-z plane.
                [(0.0, a), (PI, a), (FRAC_PI_2, -a), (3.0 * FRAC_PI_2, -a)]
                    .iter()
                    .map(|&(lambda, phi)| {
                        // R maps body to sensor; the mount wants sensor axes in
                        // the body: its transpose.
                        let r = Rotation3::from_matrix_unchecked(eq39_rotation(lambda, phi).transpose());
                        LayoutMount { orientation: UnitQuaternion::from_rotation_matrix(&r), axes: TRIAD }
                    })
                    .collect()
            }
            Layout::Cone { n, half_angle_rad, one_on_axis } => {
                let mut dirs = Vec::with_capacity(n);
                let on_cone = if one_on_axis {
                    dirs.push(Vector3::z());
                    n.saturating_sub(1)
                } else {
                    n
                };
                let (s, c) = half_angle_rad.sin_cos();
                for k in 0..on_cone {
                    let psi = TAU * k as f64 / on_cone as f64;
                    dirs.push(Vector3::new(s * psi.cos(), s * psi.sin(), c));
                }
                dirs.into_iter().map(single_axis_mount).collect()
            }
            Layout::Dodecahedron => {
                let half_angle_rad = optimal_cone_with_axis_half_angle_rad(6).expect("n = 6");
                Layout::Cone { n: 6, half_angle_rad, one_on_axis: true }.mounts()
            }
        }
    }

    /// Every sensing axis in the body frame, in mount order (triad i gives
    /// its x, y, z).
    pub fn directions(&self) -> Vec<Vector3<f64>> {
        self.mounts().iter().flat_map(|m| m.directions().collect::<Vec<_>>()).collect()
    }

    /// The design matrix of the layout's axes.
    pub fn geometry(&self) -> Result<Geometry, RedundancyError> {
        self.validate()?;
        Geometry::new(&self.directions())
    }

    /// A short name: `orthogonal:2`, `tetrahedron`, `cone:5:65.91:axis`,
    /// `dodecahedron` (the form the testbed's `--layout` reads).
    pub fn name(&self) -> String {
        match *self {
            Layout::Orthogonal { triads } => format!("orthogonal:{triads}"),
            Layout::Tetrahedron => "tetrahedron".into(),
            Layout::Cone { n, half_angle_rad, one_on_axis } => {
                format!("cone:{n}:{:.2}{}", half_angle_rad.to_degrees(), if one_on_axis { ":axis" } else { "" })
            }
            Layout::Dodecahedron => "dodecahedron".into(),
        }
    }
}

/// A single-axis sensor whose x axis is `d`; its y and z, not measured, are
/// some right-handed completion (the one least aligned body axis crossed
/// with d), fixed so that mounts are reproducible.
fn single_axis_mount(d: Vector3<f64>) -> LayoutMount {
    let x = d.normalize();
    let e = [Vector3::x(), Vector3::y(), Vector3::z()]
        .into_iter()
        .min_by(|a, b| a.dot(&x).abs().total_cmp(&b.dot(&x).abs()))
        .expect("three axes");
    let y = e.cross(&x).normalize();
    let z = x.cross(&y);
    let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z]));
    LayoutMount { orientation: UnitQuaternion::from_rotation_matrix(&r), axes: [true, false, false] }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deg2(x: f64) -> String {
        format!("{:.2}", x.to_degrees())
    }

    /// Eq. 1 and Fig. 1's caption to the printed digits.
    #[test]
    fn the_optimal_cone_angles_are_the_papers() {
        assert_eq!(deg2(optimal_cone_half_angle_rad()), "54.74");
        assert_eq!(deg2(optimal_cone_with_axis_half_angle_rad(5).unwrap()), "65.91");
        assert_eq!(deg2(tetrad_elevation_rad()), "35.26");
        assert_eq!(optimal_cone_with_axis_half_angle_rad(3), None);
    }

    /// §3.4 prints 70.4738° for four sensors with one on the axis, from a
    /// numerical maximisation of J = (9/4)sin⁴α(1 + 3cos²α); Eq. 1 and the
    /// exact maximum of that J are arccos(1/3) = 70.5288°. J is flat there:
    /// both reach the printed J_opt = 2.3704, and the exact one is the
    /// higher.
    #[test]
    fn four_with_one_on_the_axis_eq1_against_the_papers_70_47() {
        let exact = optimal_cone_with_axis_half_angle_rad(4).unwrap();
        assert_eq!(format!("{:.4}", exact.to_degrees()), "70.5288");
        let printed = 70.4738f64.to_radians();
        let j = |a: f64| Layout::Cone { n: 4, half_angle_rad: a, one_on_axis: true }.geometry().unwrap();
        let (je, jp) = (j(exact).information_volume(), j(printed).information_volume());
        assert_eq!(format!("{je:.4}"), "2.3704");
        assert_eq!(format!("{jp:.4}"), "2.3704");
        assert!(je > jp);
        // The paper's closed form of J agrees with det(HᵀH).
        let closed = 9.0 / 4.0 * printed.sin().powi(4) * (1.0 + 3.0 * printed.cos().powi(2));
        assert!((closed - jp).abs() < 1e-12);
        // z_i ≈ 0.25 (§3.4) at the exact optimum: all equal.
        for z in j(exact).partial_redundancies(None).iter() {
            assert!((z - 0.25).abs() < 1e-12, "{z}");
        }
    }

    /// §3.4: the three four-sensor configurations all reach J_max = 2.3704
    /// with z_i = 0.25.
    #[test]
    fn four_optimal_single_axis_sensors_reach_2_3704() {
        assert_eq!(format!("{:.4}", Geometry::optimal_information_volume(4)), "2.3704");
        let tetrad: Vec<Vector3<f64>> = {
            let a = tetrad_elevation_rad();
            [(0.0, a), (PI, a), (FRAC_PI_2, -a), (3.0 * FRAC_PI_2, -a)]
                .iter()
                .map(|&(l, p)| Vector3::new(p.cos() * f64::cos(l), p.cos() * f64::sin(l), p.sin()))
                .collect()
        };
        let configs = [
            Layout::optimal_cone(4).geometry().unwrap(),
            Layout::optimal_cone_with_axis(4).unwrap().geometry().unwrap(),
            Geometry::new(&tetrad).unwrap(),
        ];
        for g in configs {
            assert_eq!(format!("{:.4}", g.information_volume()), "2.3704");
            for z in g.partial_redundancies(None).iter() {
                assert!((z - 0.25).abs() < 1e-12, "{z}");
            }
        }
    }

    /// §3.4: the tetrad's J(α, β) = 8(sin²α + sin²β)cos²α cos²β peaks at
    /// α = β = 35.26° (the paper prints the numerical 35.323°).
    #[test]
    fn the_tetrad_peaks_at_35_26_degrees() {
        let j = |a: f64, b: f64| {
            let d = [
                Vector3::new(a.cos(), 0.0, a.sin()),
                Vector3::new(-a.cos(), 0.0, a.sin()),
                Vector3::new(0.0, b.cos(), -b.sin()),
                Vector3::new(0.0, -b.cos(), -b.sin()),
            ];
            let g = Geometry::new(&d).unwrap();
            let closed = 8.0 * (a.sin().powi(2) + b.sin().powi(2)) * a.cos().powi(2) * b.cos().powi(2);
            assert!((g.information_volume() - closed).abs() < 1e-12);
            g.information_volume()
        };
        // J is symmetric in α and β: scan the diagonal at 0.001° about the peak.
        let mut best = (0.0, f64::MIN);
        for i in 0..=2000 {
            let a = (34.5 + i as f64 * 0.001).to_radians();
            let v = j(a, a);
            if v > best.1 {
                best = (a, v);
            }
        }
        assert_eq!(deg2(best.0), "35.26");
        // Off the diagonal it only falls.
        let a = tetrad_elevation_rad();
        assert!(j(a + 0.01, a - 0.01) < j(a, a));
        assert_eq!(format!("{:.4}", j(a, a)), "2.3704");
    }

    #[test]
    fn the_tetrahedron_mounts_triads_on_the_tetrad_axes() {
        let mounts = Layout::Tetrahedron.mounts();
        assert_eq!(mounts.len(), 4);
        let zs: Vec<Vector3<f64>> = mounts.iter().map(|m| m.orientation * Vector3::z()).collect();
        // Regular tetrahedron: every pair of face normals at arccos(−1/3).
        for i in 0..4 {
            for j in i + 1..4 {
                assert!((zs[i].dot(&zs[j]) + 1.0 / 3.0).abs() < 1e-12, "{i} {j}");
            }
        }
        // Eq. 39's down axis at (λ = 0, φ = α) is −(cos α, 0, sin α).
        let a = tetrad_elevation_rad();
        assert!((zs[0] + Vector3::new(a.cos(), 0.0, a.sin())).norm() < 1e-12);
        let g = Layout::Tetrahedron.geometry().unwrap();
        assert_eq!(g.len(), 12);
        assert!((g.information_volume() - 64.0).abs() < 1e-9);
        for m in &mounts {
            let r = m.orientation.to_rotation_matrix();
            assert!((r.matrix().determinant() - 1.0).abs() < 1e-12, "right-handed");
        }
    }

    #[test]
    fn the_dodecahedron_is_the_skewed_six() {
        let g = Layout::Dodecahedron.geometry().unwrap();
        assert_eq!(g.len(), 6);
        for i in 0..6 {
            for j in i + 1..6 {
                let c = g.direction(i).dot(&g.direction(j)).abs();
                assert!((c - 1.0 / 5f64.sqrt()).abs() < 1e-12, "axes {i}, {j}: |cos| = {c}");
            }
        }
        assert!((g.information_volume() - 8.0).abs() < 1e-12);
        assert!(g.partial_redundancies(None).iter().all(|z| (z - 0.5).abs() < 1e-12));
        assert!(g.can_isolate());
        assert_eq!(deg2(optimal_cone_with_axis_half_angle_rad(6).unwrap()), "63.43");
    }

    #[test]
    fn single_axis_mounts_measure_x_along_the_direction() {
        let layout = Layout::Cone { n: 5, half_angle_rad: 0.5, one_on_axis: false };
        let mounts = layout.mounts();
        for (m, d) in mounts.iter().zip(layout.directions()) {
            assert_eq!(m.axes, [true, false, false]);
            assert!(((m.orientation * Vector3::x()) - d).norm() < 1e-12);
            assert!((d.z - 0.5f64.cos()).abs() < 1e-12);
        }
        assert_eq!(Layout::Orthogonal { triads: 2 }.directions().len(), 6);
    }

    #[test]
    fn layouts_that_cannot_span_three_dimensions_are_refused() {
        assert!(Layout::Orthogonal { triads: 0 }.geometry().is_err());
        assert!(Layout::Cone { n: 2, half_angle_rad: 1.0, one_on_axis: false }.geometry().is_err());
        assert!(Layout::Cone { n: 3, half_angle_rad: 1.0, one_on_axis: true }.geometry().is_err());
        assert!(Layout::Cone { n: 5, half_angle_rad: FRAC_PI_2, one_on_axis: false }.geometry().is_err());
        assert!(Layout::Cone { n: 5, half_angle_rad: 0.0, one_on_axis: false }.geometry().is_err());
        assert!(Layout::Cone { n: 5, half_angle_rad: f64::NAN, one_on_axis: true }.geometry().is_err());
        assert!(Layout::Cone { n: 5, half_angle_rad: FRAC_PI_2, one_on_axis: true }.geometry().is_ok());
    }
}
