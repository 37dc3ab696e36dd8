//! The pendulum test bed in Rapier: a link with its shelf and IMU on a
//! revolute multibody joint, pins as colliders, impacts from contact forces.

use rapier3d_f64::prelude::*;

use super::analytic::CompoundPendulum;
use super::params::RigParams;
use crate::contact::ContactForces;
use crate::motion::BodyMotion;
use crate::multibody::{REVOLUTE, dof_index, joint_coord, joint_rate, place_links, resolve_root};
use crate::params::ParamError;

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RigStep {
    /// Total normal force of the link on the pins, N. Rapier reports it as
    /// impulse over dt, so `contact_force_n · dt` is the step's impulse.
    pub contact_force_n: f64,
}

/// The rig's bodies, by the names scenarios use to mount an IMU on one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum RigBody {
    /// The swinging link with its shelf; its frame has the origin at the
    /// pivot, x along the swing, y up the link (hanging: −y is down).
    Link,
    /// The fixed arc plate holding the pins (an IMU there never moves).
    Arc,
}

impl RigBody {
    pub const ALL: [RigBody; 2] = [RigBody::Link, RigBody::Arc];

    pub fn name(self) -> &'static str {
        match self {
            RigBody::Link => "link",
            RigBody::Arc => "arc",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }
}

/// The rig. Angles are the paper's: 0 hanging straight down, positive
/// toward +x, 90° horizontal.
///
/// Serializable whole (Rapier's `serde-serialize`, as [`crate::balance::BearPlant`]),
/// and cloned through that round trip.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct PendulumRig {
    params: RigParams,
    world: PhysicsWorld,
    link_body: RigidBodyHandle,
    /// The arc plate holding the pins: a fixed body of its own, because the
    /// joint disables contacts between the two bodies it connects.
    arc_body: RigidBodyHandle,
    joint: MultibodyJointHandle,
    pins: Vec<(f64, ColliderHandle)>,
    /// Where a hold keeps the link, and where it is on its way there.
    held: Option<f64>,
    held_at: f64,
    /// The link's contacts, which are its strikes on the pins (the shelf and
    /// the IMU collide with nothing).
    forces: ContactForces,
    time_s: f64,
}

impl Clone for PendulumRig {
    fn clone(&self) -> Self {
        // Our own types into our own buffer: the encoding cannot fail.
        let bytes = postcard::to_stdvec(self).expect("a PendulumRig serializes");
        postcard::from_bytes(&bytes).expect("a serialized PendulumRig deserializes")
    }
}

impl PendulumRig {
    pub fn new(params: RigParams) -> Result<Self, ParamError> {
        params.validate()?;
        let p = &params;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -p.gravity_m_per_s2, 0.0);
        world.integration_parameters.dt = p.dt_s;
        // One solver substep per 1-ms step: the period, the fall time and the
        // rebound stay exact (tests/rapier_crosscheck.rs) at a third of the
        // cost of Rapier's default four.
        world.integration_parameters.num_solver_iterations = 1;
        // Rapier freezes a contact's normal when it first predicts it; at the
        // default 0.02 that is 4–11 ms before the strike, tilting the reported
        // impulse 1–3 % high. 2 mm of prediction still exceeds the link's
        // travel per step (≈1.9 mm at the strike) and keeps it within 0.1 %.
        world.integration_parameters.normalized_prediction_distance = 0.002;
        // No CCD pass: at 1 ms the link's side moves at most ≈2.6 mm a step
        // (released upside down), less than a pin's 6.35-mm width, so it
        // cannot pass a pin between two steps; Rapier would sweep it anyway
        // whenever it moves fast, 1.6 % of a step (BENCHMARKS.md, "The rig
        // against its own MuJoCo model").
        world.integration_parameters.max_ccd_substeps = 0;

        let base_body = world.insert_body(RigidBodyBuilder::fixed());
        let arc_body = world.insert_body(RigidBodyBuilder::fixed());
        // The link's frame has its origin at the pivot; it hangs along −y.
        let link_body = world.insert_body(RigidBodyBuilder::dynamic().can_sleep(false));
        let link = world.insert_collider(
            ColliderBuilder::cuboid(p.link_width_m / 2.0, p.link_length_m / 2.0, p.link_thickness_m / 2.0)
                .translation(Vector::new(0.0, -p.link_length_m / 2.0, 0.0))
                .density(p.density_kg_per_m3)
                .friction(p.friction)
                .restitution(p.restitution)
                .restitution_combine_rule(CoefficientCombineRule::Max)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .active_events(ActiveEvents::CONTACT_FORCE_EVENTS)
                .contact_force_event_threshold(0.0),
            Some(link_body),
        );
        // The shelf and the IMU stand out of the swing plane, clear of the
        // pins: they carry mass but never touch anything.
        let z_shelf = p.link_thickness_m / 2.0 + p.shelf_depth_m / 2.0;
        let y_shelf = -p.link_length_m + p.link_thickness_m / 2.0;
        world.insert_collider(
            ColliderBuilder::cuboid(p.shelf_length_m / 2.0, p.link_thickness_m / 2.0, p.shelf_depth_m / 2.0)
                .translation(Vector::new(0.0, y_shelf, z_shelf))
                .density(p.density_kg_per_m3)
                .collision_groups(InteractionGroups::none()),
            Some(link_body),
        );
        let [ix, iy, iz] = p.imu_size_m;
        world.insert_collider(
            ColliderBuilder::cuboid(ix / 2.0, iy / 2.0, iz / 2.0)
                .translation(Vector::new(0.0, y_shelf + p.link_thickness_m / 2.0 + iy / 2.0, z_shelf))
                .mass(p.imu_mass_kg)
                .collision_groups(InteractionGroups::none()),
            Some(link_body),
        );
        let hinge = RevoluteJointBuilder::new(Vector::Z)
            .local_anchor1(Vector::ZERO)
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false);
        let joint = world.multibody_joints.insert(base_body, link_body, hinge, true).expect("a new two-body chain");
        {
            let (mb, _) = world.multibody_joints.get_mut(joint).expect("just inserted");
            // Multibody joints add 0.1 damping per DoF by default; the real
            // bearing's loss is the friction parameter.
            mb.damping_mut().fill(0.0);
            if p.bearing_friction_n_m > 0.0 {
                mb.frictions_mut().fill(p.bearing_friction_n_m);
            }
        }
        let mut rig = Self {
            params,
            world,
            link_body,
            arc_body,
            joint,
            pins: Vec::new(),
            held: None,
            held_at: 0.0,
            forces: ContactForces::involving(link),
            time_s: 0.0,
        };
        rig.set_state(0.0, 0.0);
        Ok(rig)
    }

    pub fn params(&self) -> &RigParams {
        &self.params
    }

    /// The rig as drawn: the link, its shelf and the IMU's case in the
    /// `link` frame (origin at the pivot, hanging along −y at 0°), and the
    /// pins standing now in the fixed `sim` frame (`pin_40` for the hole
    /// at 40°).
    pub fn shapes(&self) -> Vec<crate::shapes::BodyShape> {
        const ON_LINK: [&str; 3] = ["link", "shelf", "imu_case"];
        let frames = [(self.link_body, "link"), (self.arc_body, "sim")];
        crate::shapes::collider_shapes(&self.world, &frames, |frame, k, handle| match frame {
            "link" => ON_LINK.get(k).map_or_else(|| format!("link_{k}"), |n| n.to_string()),
            _ => self
                .pins
                .iter()
                .find(|(_, h)| *h == handle)
                .map_or_else(|| format!("arc_{k}"), |(hole, _)| format!("pin_{hole}")),
        })
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Places the link at `angle_rad` turning at `rate_rad_per_s`.
    fn set_state(&mut self, angle_rad: f64, rate_rad_per_s: f64) {
        let (mb, id) = self.world.multibody_joints.get_mut(self.joint).expect("the rig's joint");
        resolve_root(mb, &self.world.bodies);
        let i = dof_index(mb, id, REVOLUTE);
        let current = joint_coord(mb.link(id).expect("link"), REVOLUTE);
        let mut displacement = vec![0.0; mb.ndofs()];
        displacement[i] = angle_rad - current;
        mb.apply_displacements(&displacement);
        mb.generalized_velocity_mut()[i] = rate_rad_per_s;
        place_links(mb, &mut self.world.bodies);
    }

    /// The link angle, rad.
    pub fn angle_rad(&self) -> f64 {
        let (mb, id) = self.world.multibody_joints.get(self.joint).expect("the rig's joint");
        joint_coord(mb.link(id).expect("link"), REVOLUTE)
    }

    /// The link rate, rad/s.
    pub fn rate_rad_per_s(&self) -> f64 {
        let (mb, id) = self.world.multibody_joints.get(self.joint).expect("the rig's joint");
        joint_rate(mb, mb.link(id).expect("link"), REVOLUTE)
    }

    /// A body's motion now, for the IMUs mounted on it.
    pub fn motion(&self, body: RigBody) -> BodyMotion {
        let handle = match body {
            RigBody::Link => self.link_body,
            RigBody::Arc => self.arc_body,
        };
        BodyMotion::of(&self.world.bodies[handle])
    }

    /// Whether a pin holds the link.
    pub fn is_held(&self) -> bool {
        self.held.is_some()
    }

    /// Pins the link at `angle_rad`: a pin through the link and the arc, so it
    /// stays there exactly, at rest. Before the first step the link is simply
    /// placed there; later it is carried there by hand, turning at
    /// `hold_move_rate_deg_per_s`, so that an IMU on it feels the move.
    pub fn hold(&mut self, angle_rad: f64) {
        if self.time_s == 0.0 {
            self.held_at = angle_rad;
            self.set_state(angle_rad, 0.0);
        } else if self.held.is_none() {
            self.held_at = self.angle_rad();
        }
        self.held = Some(angle_rad);
    }

    /// Lets the link swing from where it is held, at rest.
    pub fn release(&mut self) {
        if self.held.take().is_some() {
            let at = self.held_at;
            self.set_state(at, 0.0);
        }
    }

    /// Stands a pin in the hole at `hole_deg` (a multiple of 10°).
    pub fn insert_pin(&mut self, hole_deg: f64) {
        let p = &self.params;
        let h = hole_deg.to_radians();
        let centre = Vector::new(p.hole_radius_m * h.sin(), -p.hole_radius_m * h.cos(), 0.0);
        let pin = ColliderBuilder::cylinder(p.link_thickness_m, p.pin_radius_m)
            // A cylinder's axis is its local y; turn it onto z, the shaft's.
            .rotation(Vector::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0))
            .translation(centre)
            .friction(p.friction)
            .restitution(p.restitution)
            .restitution_combine_rule(CoefficientCombineRule::Max)
            .friction_combine_rule(CoefficientCombineRule::Min);
        let handle = self.world.insert_collider(pin, Some(self.arc_body));
        self.pins.push((hole_deg, handle));
    }

    pub fn remove_pin(&mut self, hole_deg: f64) -> bool {
        let Some(i) = self.pins.iter().position(|(h, _)| *h == hole_deg) else { return false };
        let (_, handle) = self.pins.remove(i);
        self.world.remove_collider(handle);
        true
    }

    /// The holes with a pin in them, degrees.
    pub fn pin_holes(&self) -> Vec<f64> {
        self.pins.iter().map(|(h, _)| *h).collect()
    }

    pub fn pin_count(&self) -> usize {
        self.pins.len()
    }

    /// Advances one step. A held link does not move.
    pub fn step(&mut self) -> RigStep {
        self.time_s += self.params.dt_s;
        if let Some(target) = self.held {
            let max_step = self.params.hold_move_rate_deg_per_s.to_radians() * self.params.dt_s;
            let step = (target - self.held_at).clamp(-max_step, max_step);
            self.held_at += step;
            self.set_state(self.held_at, step / self.params.dt_s);
            return RigStep::default();
        }
        // Rapier's statistics are never read here; set on every step because
        // a cloned or restored world (the pipeline is not serialized) comes
        // back with them on.
        self.world.physics_pipeline.counters.disable();
        RigStep { contact_force_n: self.forces.step(&mut self.world) }
    }

    /// The link as a compound pendulum, from the mass properties Rapier
    /// computed from the colliders' shapes and densities.
    pub fn compound(&self) -> CompoundPendulum {
        let rb = &self.world.bodies[self.link_body];
        let mp = rb.mass_properties().local_mprops;
        let m = mp.mass();
        let c = mp.local_com;
        let i_com = mp.reconstruct_inertia_matrix();
        // Parallel axes: the inertia about the pivot's z axis.
        let i_pivot = i_com.z_axis.z + m * (c.x * c.x + c.y * c.y);
        CompoundPendulum {
            mass_kg: m,
            com_distance_m: (c.x * c.x + c.y * c.y).sqrt(),
            inertia_kg_m2: i_pivot,
            gravity_m_per_s2: self.params.gravity_m_per_s2,
        }
    }

    /// The link's mechanical energy, J (zero hanging at rest).
    pub fn energy_j(&self) -> f64 {
        self.compound().energy_j(self.angle_rad(), self.rate_rad_per_s())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn free(params: RigParams, from_deg: f64) -> PendulumRig {
        let mut rig = PendulumRig::new(params).unwrap();
        rig.hold(from_deg.to_radians());
        rig.release();
        rig
    }

    /// Saved mid-fall and just before the strike on a pin, and restored
    /// from bytes, the rig steps on exactly as the one never saved.
    #[test]
    fn a_deserialized_rig_steps_on_bit_for_bit() {
        let mut rig = PendulumRig::new(RigParams::default()).unwrap();
        rig.insert_pin(0.0);
        rig.hold(90f64.to_radians());
        rig.release();
        let trace = |r: &mut PendulumRig, n: usize| -> Vec<[f64; 3]> {
            (0..n)
                .map(|_| {
                    let s = r.step();
                    [r.angle_rad(), r.rate_rad_per_s(), s.contact_force_n]
                })
                .collect()
        };
        let mut peak_force_n: f64 = 0.0;
        for lead in [100, 80] {
            trace(&mut rig, lead);
            let bytes = postcard::to_stdvec(&rig).unwrap();
            let mut restored: PendulumRig = postcard::from_bytes(&bytes).unwrap();
            let mut cloned = rig.clone();
            let a = trace(&mut rig, 200);
            assert_eq!(a, trace(&mut restored, 200));
            assert_eq!(a, trace(&mut cloned, 200));
            peak_force_n = a.iter().fold(peak_force_n, |m, r| m.max(r[2]));
        }
        assert!(peak_force_n > 0.0, "the link struck the pin inside a compared stretch");
    }

    #[test]
    fn mass_properties_come_from_the_dimensions() {
        let rig = PendulumRig::new(RigParams::default()).unwrap();
        let c = rig.compound();
        let p = RigParams::default();
        let link = p.link_length_m * p.link_width_m * p.link_thickness_m * p.density_kg_per_m3;
        let shelf = p.shelf_length_m * p.link_thickness_m * p.shelf_depth_m * p.density_kg_per_m3;
        assert!((c.mass_kg - (link + shelf + p.imu_mass_kg)).abs() < 1e-9, "{}", c.mass_kg);
        assert!(c.com_distance_m > 0.1 && c.com_distance_m < p.link_length_m, "{}", c.com_distance_m);
    }

    #[test]
    fn a_released_link_swings_down_and_a_held_one_does_not() {
        let mut rig = free(RigParams::default(), 90.0);
        for _ in 0..50 {
            rig.step();
        }
        assert!(rig.angle_rad() < 85f64.to_radians() && rig.rate_rad_per_s() < 0.0);
        rig.hold(0.5);
        for _ in 0..1000 {
            rig.step();
        }
        assert!((rig.angle_rad() - 0.5).abs() < 1e-12);
        assert_eq!(rig.rate_rad_per_s(), 0.0);
    }

    #[test]
    fn the_link_body_moves_with_the_joint() {
        // What a mounted IMU sees must be the joint's own motion, free or
        // carried by a hold. Rapier writes a multibody link's body velocity
        // before the step's last position update: it lags the joint rate by
        // at most one step's change.
        let mut rig = free(RigParams::default(), 60.0);
        for _ in 0..99 {
            rig.step();
        }
        let before = rig.rate_rad_per_s();
        rig.step();
        let m = rig.motion(RigBody::Link);
        let change = (rig.rate_rad_per_s() - before).abs();
        assert!(change > 0.0 && (m.angvel_rad_per_s.z - rig.rate_rad_per_s()).abs() <= 1.5 * change, "{m:?}");
        let (axis, angle) = m.pose.rotation.to_axis_angle();
        assert!((axis.z.signum() * angle - rig.angle_rad()).abs() < 1e-9);
        rig.hold(0.0);
        rig.step();
        let m = rig.motion(RigBody::Link);
        assert!(m.angvel_rad_per_s.z.abs() > 0.5, "a hold carries the link at its move rate: {m:?}");
        assert_eq!(rig.motion(RigBody::Arc).angvel_rad_per_s.length(), 0.0);
    }
}
