//! The bodies as a viewer draws them: each Rapier collider's primitive at
//! its size and pose in its body's frame, for a recording's 3-D scene
//! (`foxglove.SceneUpdate`). Read off the colliders the simulation steps,
//! so that what is drawn is what collides.

use rapier3d_f64::prelude::*;

/// One of Rapier's primitive shapes, at its size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    /// A box of these full edge lengths along its frame's x, y, z, m.
    Box {
        size_m: [f64; 3],
    },
    Ball {
        radius_m: f64,
    },
    /// A cylinder along its frame's y (Rapier's axis).
    Cylinder {
        radius_m: f64,
        height_m: f64,
    },
}

/// A shape in the frame of the body that carries it.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyShape {
    /// The body's frame, as the recording names it (`link`, `body`, `sim`
    /// for the fixed world).
    pub frame: &'static str,
    /// Unique in a scene: `link`, `pin_40`, ….
    pub name: String,
    pub primitive: Primitive,
    pub translation_m: [f64; 3],
    /// A unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
    /// False for a part the simulation does not collide (drawn so that the
    /// robot looks like one; its mass is in the body's).
    pub simulated: bool,
}

impl BodyShape {
    /// A shape drawn only (not a collider of the simulation), unturned, at
    /// `translation_m` in `frame`.
    pub fn drawn(frame: &'static str, name: &str, primitive: Primitive, translation_m: [f64; 3]) -> Self {
        Self { frame, name: name.into(), primitive, translation_m, rotation: [0.0, 0.0, 0.0, 1.0], simulated: false }
    }
}

/// The colliders of `world` on the bodies `frames` names, in the collider
/// set's order; `name` names each from its body's frame, its rank on that
/// body and its handle.
pub(crate) fn collider_shapes(
    world: &PhysicsWorld,
    frames: &[(RigidBodyHandle, &'static str)],
    name: impl Fn(&'static str, usize, ColliderHandle) -> String,
) -> Vec<BodyShape> {
    let mut on_body = vec![0usize; frames.len()];
    let mut out = Vec::new();
    for (handle, c) in world.colliders.iter() {
        let Some(k) = c.parent().and_then(|p| frames.iter().position(|(h, _)| *h == p)) else { continue };
        let primitive = if let Some(b) = c.shape().as_cuboid() {
            let h = b.half_extents;
            Primitive::Box { size_m: [2.0 * h.x, 2.0 * h.y, 2.0 * h.z] }
        } else if let Some(b) = c.shape().as_ball() {
            Primitive::Ball { radius_m: b.radius }
        } else if let Some(cy) = c.shape().as_cylinder() {
            Primitive::Cylinder { radius_m: cy.radius, height_m: 2.0 * cy.half_height }
        } else {
            // The rig and the BEAR build only these three.
            continue;
        };
        let pose = c.position_wrt_parent().copied().unwrap_or_default();
        let (t, r) = (pose.translation, pose.rotation);
        out.push(BodyShape {
            frame: frames[k].1,
            name: name(frames[k].1, on_body[k], handle),
            primitive,
            translation_m: [t.x, t.y, t.z],
            rotation: [r.x, r.y, r.z, r.w],
            simulated: true,
        });
        on_body[k] += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::balance::{BalanceState, BearParams, BearPlant, Disturbance, PendulumParams};
    use crate::rig::{PendulumRig, RigParams};

    #[test]
    fn the_rig_is_drawn_from_its_colliders_and_its_pins_as_they_stand() {
        let p = RigParams::default();
        let mut rig = PendulumRig::new(p).unwrap();
        let names = |rig: &PendulumRig| rig.shapes().into_iter().map(|s| s.name).collect::<Vec<_>>();
        assert_eq!(names(&rig), ["link", "shelf", "imu_case"]);
        let link = &rig.shapes()[0];
        assert_eq!(link.primitive, Primitive::Box { size_m: [p.link_width_m, p.link_length_m, p.link_thickness_m] });
        assert_eq!((link.frame, link.translation_m[1], link.simulated), ("link", -p.link_length_m / 2.0, true));
        rig.insert_pin(40.0);
        let pin = rig.shapes().into_iter().find(|s| s.name == "pin_40").expect("the pin drawn");
        let h = 40f64.to_radians();
        assert_eq!(pin.frame, "sim");
        assert_eq!(pin.primitive, Primitive::Cylinder { radius_m: p.pin_radius_m, height_m: p.link_thickness_m * 2.0 });
        assert!((pin.translation_m[0] - p.hole_radius_m * h.sin()).abs() < 1e-12);
        assert!((pin.translation_m[1] + p.hole_radius_m * h.cos()).abs() < 1e-12);
        rig.remove_pin(40.0);
        assert_eq!(names(&rig), ["link", "shelf", "imu_case"]);
    }

    #[test]
    fn the_bears_body_is_its_collider_when_a_strike_can_reach_it() {
        let params = |disturbances| BearParams {
            disturbances,
            ..BearParams::paper(PendulumParams { dt_s: BearParams::DEFAULT_DT_S, ..Default::default() })
        };
        let x0 = BalanceState::new(0.0, 0.0, 0.0);
        let strike = Disturbance::Strike { time_s: 1.0, mass_kg: 5.0, speed_m_per_s: -8.0, restitution: 0.5 };
        let quiet = BearPlant::new(params(Vec::new()), x0).unwrap().shapes();
        let struck = BearPlant::new(params(vec![strike]), x0).unwrap().shapes();
        let body = |s: &[BodyShape]| s.iter().find(|s| s.name == "body").cloned().unwrap();
        assert!(body(&struck).simulated && !body(&quiet).simulated);
        assert_eq!(body(&struck).primitive, Primitive::Ball { radius_m: crate::balance::BODY_RADIUS_M });
        let l = PendulumParams::default().link_length_m;
        assert!((body(&struck).translation_m[1] - l).abs() < 1e-12, "at the top of the link");
        let drawn: Vec<_> = struck.iter().filter(|s| !s.simulated).map(|s| (s.frame, s.name.as_str())).collect();
        assert_eq!(drawn, [("body", "link"), ("base", "base")]);
    }
}
