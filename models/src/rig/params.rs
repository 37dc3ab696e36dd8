//! The test bed's dimensions, with the paper's hardware as defaults (§3.1).

use crate::PAPER_GRAVITY_M_PER_S2;

/// Geometry and materials of the pendulum rig. Lengths in metres.
///
/// The link hangs from the encoder shaft (the pivot) along −y at 0°, swings
/// in the x–y plane, and carries at its lower end a shelf with the IMU on
/// it. Pins stand in holes on an arc of `hole_radius_m` every 10° from −90°
/// to 90°; a pin stops the link by its side face, so a link falling onto a
/// pin at hole angle h comes to rest at h ± [`RigParams::pin_contact_offset_rad`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RigParams {
    /// Integration step, s.
    pub dt_s: f64,
    pub gravity_m_per_s2: f64,
    /// The 6-inch link: 0.1524 × 0.0254 × 0.00635 m (1/4-inch sheet).
    pub link_length_m: f64,
    pub link_width_m: f64,
    pub link_thickness_m: f64,
    /// Aluminium, 2700 kg/m³.
    pub density_kg_per_m3: f64,
    /// The right-angle shelf at the link's lower end, a plate of the link's
    /// thickness standing out of the swing plane: `shelf_length_m` along the
    /// link's width (x), `shelf_depth_m` out of the plane (z).
    pub shelf_length_m: f64,
    pub shelf_depth_m: f64,
    /// The IMU sitting on the shelf: the 3DM-GX1's 75 g and its
    /// 65 × 25 × 90 mm case as [x, y (height), z].
    pub imu_mass_kg: f64,
    pub imu_size_m: [f64; 3],
    /// Coulomb friction torque of the bearing, N·m; 0 for none.
    pub bearing_friction_n_m: f64,
    /// How fast a hold carries the link to its new angle, °/s (by hand, in
    /// the paper's static tests).
    pub hold_move_rate_deg_per_s: f64,
    /// Radius of the arc of pin holes, m.
    pub hole_radius_m: f64,
    /// Pin radius: a 1/4-inch pin, m.
    pub pin_radius_m: f64,
    /// Coefficient of restitution of a link–pin strike, [0, 1].
    pub restitution: f64,
    /// Coulomb friction coefficient of a link–pin contact.
    pub friction: f64,
}

impl Default for RigParams {
    fn default() -> Self {
        Self {
            dt_s: 0.001,
            gravity_m_per_s2: PAPER_GRAVITY_M_PER_S2,
            link_length_m: 0.1524,
            link_width_m: 0.0254,
            link_thickness_m: 0.00635,
            density_kg_per_m3: 2700.0,
            shelf_length_m: 0.065,
            shelf_depth_m: 0.09,
            imu_mass_kg: 0.075,
            imu_size_m: [0.065, 0.025, 0.090],
            bearing_friction_n_m: 0.0,
            hold_move_rate_deg_per_s: 60.0,
            hole_radius_m: 0.1524,
            pin_radius_m: 0.003175,
            restitution: 0.3,
            friction: 0.0,
        }
    }
}

/// The pin holes: every 10° from −90° to 90°.
pub fn is_hole(angle_deg: f64) -> bool {
    let n = (angle_deg / 10.0).round();
    (angle_deg - 10.0 * n).abs() < 1e-9 && (-9.0..=9.0).contains(&n)
}

impl RigParams {
    /// The centre of the IMU box on the shelf, in the link's frame (origin at
    /// the pivot, hanging along −y), m: where the paper's IMU sat.
    pub fn shelf_imu_center_m(&self) -> [f64; 3] {
        let z_shelf = self.link_thickness_m / 2.0 + self.shelf_depth_m / 2.0;
        let y_shelf = -self.link_length_m + self.link_thickness_m / 2.0;
        [0.0, y_shelf + self.link_thickness_m / 2.0 + self.imu_size_m[1] / 2.0, z_shelf]
    }

    /// How far from its hole a pin stops the link: the link's side face
    /// touches the pin when `sin δ = (w/2 + r_pin)/R_holes`. For the paper's
    /// rig δ = 5.98°, and Table 1's link rested at 5.8–6.2°.
    pub fn pin_contact_offset_rad(&self) -> f64 {
        ((self.link_width_m / 2.0 + self.pin_radius_m) / self.hole_radius_m).asin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holes_are_every_ten_degrees_over_half_a_turn() {
        assert!(is_hole(0.0) && is_hole(50.0) && is_hole(-90.0) && is_hole(90.0));
        assert!(!is_hole(45.0) && !is_hole(100.0) && !is_hole(-100.0) && !is_hole(f64::NAN));
    }

    #[test]
    fn the_papers_rig_stops_six_degrees_from_the_hole() {
        let d = RigParams::default().pin_contact_offset_rad().to_degrees();
        assert!((d - 5.98).abs() < 0.01, "{d}");
    }

    #[test]
    fn restitution_outside_0_1_is_refused() {
        let p = RigParams { restitution: 1.2, ..Default::default() };
        assert_eq!(p.validate().unwrap_err().field, "restitution");
    }
}
