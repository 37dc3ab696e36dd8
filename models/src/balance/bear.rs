//! The BEAR robot in Rapier: a tracked base on a prismatic joint along x,
//! driven by a velocity motor, and a 100 kg body 1 m up a link on a revolute
//! joint (robot-balance paper §3.3's geometry).

use rapier3d_f64::prelude::*;

use super::{BalancePlant, BalanceState, PendulumParams, check_initial_state};
use crate::contact::ContactForces;
use crate::motion::BodyMotion;
use crate::multibody::{PRISMATIC, REVOLUTE, dof_index, joint_coord, joint_rate, place_links, resolve_root};
use crate::params::ParamError;

/// Something that happens to the body during a run.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Disturbance {
    /// An impulse along x on the body's centre of mass at `time_s`, N·s.
    Impulse { time_s: f64, impulse_n_s: f64 },
    /// A force along x on the body's centre of mass from `time_s` for
    /// `duration_s`, N.
    Force { time_s: f64, duration_s: f64, force_n: f64 },
    /// A ball of `mass_kg` launched along x at `speed_m_per_s` (negative
    /// comes from +x) so that it reaches the body at `time_s`, striking it at
    /// the centre of mass with restitution `restitution`.
    Strike { time_s: f64, mass_kg: f64, speed_m_per_s: f64, restitution: f64 },
}

impl Disturbance {
    pub(crate) fn time_s(&self) -> f64 {
        match *self {
            Disturbance::Impulse { time_s, .. }
            | Disturbance::Force { time_s, .. }
            | Disturbance::Strike { time_s, .. } => time_s,
        }
    }
}

/// The BEAR beyond the paper's point mass: its base and treads.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BearParams {
    /// Mass, link length, gravity and dt of the point-mass pendulum.
    pub pendulum: PendulumParams,
    /// The tracked base, kg. The motor moves it whatever its mass.
    pub base_mass_kg: f64,
    /// Tread speed limit, m/s: commands beyond it are clipped.
    pub tread_speed_limit_m_per_s: f64,
    /// Tread acceleration limit, m/s²: the motor's target speed ramps
    /// toward the command no faster.
    pub tread_accel_limit_m_per_s2: f64,
    /// Velocity-motor gain (Rapier's `factor`); large for tight tracking.
    pub motor_factor: f64,
    /// Rapier's solver substeps per step (`num_solver_iterations`).
    pub solver_substeps: usize,
    pub disturbances: Vec<Disturbance>,
}

impl BearParams {
    /// The step the BEAR is simulated at unless told otherwise, s: one
    /// Rapier step per millisecond keeps its closed loop on the paper's
    /// nonlinear model to 1e-6 m (docs/src/rig-and-bear.md).
    pub const DEFAULT_DT_S: f64 = 0.001;

    /// The paper's robot with 3 m/s and 200 m/s² treads, the latter enough to
    /// pass the 180 m/s² kicks of the paper's first commands.
    pub fn paper(pendulum: PendulumParams) -> Self {
        Self {
            pendulum,
            base_mass_kg: 50.0,
            tread_speed_limit_m_per_s: 3.0,
            tread_accel_limit_m_per_s2: 200.0,
            motor_factor: 1e6,
            solver_substeps: 1,
            disturbances: Vec::new(),
        }
    }
}

/// The BEAR's bodies a sensor can ride on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum BearBody {
    /// The 100 kg body; its frame has the origin at the hinge, y up the
    /// link (the point mass at `(0, l, 0)`), z along the hinge axis.
    Body,
    /// The tracked base on its prismatic joint.
    Base,
}

impl BearBody {
    pub const ALL: [BearBody; 2] = [BearBody::Body, BearBody::Base];

    pub fn name(self) -> &'static str {
        match self {
            BearBody::Body => "body",
            BearBody::Base => "base",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|b| b.name() == name)
    }
}

/// How an IMU on the BEAR body reads the body's pitch: its attitude output is
/// the tilt about the sensor's z axis, so that axis must lie along the hinge
/// (the body's z, either way round).
///
/// Upright, the body frame is the world's (gravity −y); a lean toward +x
/// turns the body by −pitch about z, and the sensor's tilt by `−s·pitch`
/// with `s = ±1` the sensor z's direction along body z. So
/// `pitch = −s·(tilt − tilt_upright)` and `pitch rate = −s·ω_z`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PitchReadout {
    sign: f64,
    tilt_upright_rad: f64,
}

impl PitchReadout {
    /// `body_from_sensor`: the mount's rotation (see
    /// [`crate::sensors::imu::MountOrientation::body_from_sensor`]).
    pub fn new(body_from_sensor: Rotation) -> Result<Self, ParamError> {
        let z = body_from_sensor * Vector::Z;
        if z.z.abs() < 1.0 - 1e-9 {
            return Err(ParamError {
                field: "orientation",
                value: z.z,
                allowed: "a mount whose sensor z axis lies along the BEAR's hinge (the body's z, ±)".into(),
            });
        }
        // The specific force upright, +g along world (= body) y, in the
        // sensor frame.
        let f = body_from_sensor.inverse() * Vector::Y;
        Ok(Self { sign: z.z.signum(), tilt_upright_rad: f.x.atan2(f.y) })
    }

    pub fn pitch_rad(&self, tilt_rad: f64) -> f64 {
        let d = tilt_rad - self.tilt_upright_rad;
        // Wrapped to (−π, π]: the readout of a body that cannot turn over.
        let wrapped = (d + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        -self.sign * wrapped
    }

    pub fn pitch_rate_rad_per_s(&self, gyro_z_rad_per_s: f64) -> f64 {
        -self.sign * gyro_z_rad_per_s
    }
}

/// The BEAR chain's coordinates at one instant, and what they read out as.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BearChain {
    pub base_x_m: f64,
    pub base_speed_m_per_s: f64,
    /// The link's angle from vertical, positive with the body toward +x.
    pub lean_rad: f64,
    pub lean_rate_rad_per_s: f64,
    pub link_length_m: f64,
}

impl BearChain {
    /// The paper's states: the ZMP is the base's position.
    pub fn state(&self) -> BalanceState {
        let (x, x_dot, lean, lean_rate, l) =
            (self.base_x_m, self.base_speed_m_per_s, self.lean_rad, self.lean_rate_rad_per_s, self.link_length_m);
        BalanceState { x_cm_m: x + l * lean.sin(), x_cm_dot_m_per_s: x_dot + l * lean.cos() * lean_rate, x_zmp_m: x }
    }

    /// The paper's θ: the link's angle from the ground.
    pub fn theta_rad(&self) -> f64 {
        std::f64::consts::FRAC_PI_2 - self.lean_rad
    }

    /// The motion of one of the BEAR's bodies, for a sensor riding it.
    ///
    /// Why from the joint coordinates and not the link bodies: a multibody
    /// link's rigid-body velocity can trail its joint rates by a step (see
    /// `tests/imu_rig.rs`), and an IMU differences velocities; the chain's
    /// own coordinates are current and consistent with the pose. A body IMU
    /// does see real spikes along the link when the treads jerk: the rigid
    /// link passes on the part of the base's acceleration along it
    /// (`a·sin(lean)`, 20 m/s² for a 200 m/s² kick at 0.1 rad).
    pub fn motion(&self, which: BearBody) -> BodyMotion {
        let (x, x_dot, lean, lean_rate) =
            (self.base_x_m, self.base_speed_m_per_s, self.lean_rad, self.lean_rate_rad_per_s);
        match which {
            BearBody::Base => BodyMotion {
                pose: Pose::from_translation(Vector::new(x, 0.0, 0.0)),
                linvel_m_per_s: Vector::new(x_dot, 0.0, 0.0),
                angvel_rad_per_s: Vector::ZERO,
                center_of_mass_m: Vector::new(x, 0.0, 0.0),
            },
            BearBody::Body => {
                let l = self.link_length_m;
                let (s, c) = lean.sin_cos();
                // A lean toward +x is a rotation by −lean about z.
                BodyMotion {
                    pose: Pose::from_parts(Vector::new(x, 0.0, 0.0), Rotation::from_rotation_z(-lean)),
                    linvel_m_per_s: Vector::new(x_dot + l * c * lean_rate, -l * s * lean_rate, 0.0),
                    angvel_rad_per_s: Vector::new(0.0, 0.0, -lean_rate),
                    center_of_mass_m: Vector::new(x + l * s, l * c, 0.0),
                }
            }
        }
    }
}

/// Radius of the body's collider and of a striking ball, m.
pub const BODY_RADIUS_M: f64 = 0.15;
/// Radius of a striking ball, m.
pub const BALL_RADIUS_M: f64 = 0.05;

/// An inverted pendulum on a base as drawn ([`BearPlant::shapes`]): the
/// body's `colliders`, or a drawn ball of [`BODY_RADIUS_M`] at the top of
/// the link where it has none (an analytic plant, or a BEAR no strike can
/// reach), the link, and the base.
pub fn pendulum_shapes(
    link_length_m: f64,
    mut colliders: Vec<crate::shapes::BodyShape>,
) -> Vec<crate::shapes::BodyShape> {
    use crate::shapes::{BodyShape, Primitive};
    let l = link_length_m;
    let drawn = |frame, name, primitive, y| BodyShape::drawn(frame, name, primitive, [0.0, y, 0.0]);
    if colliders.is_empty() {
        colliders.push(drawn("body", "body", Primitive::Ball { radius_m: BODY_RADIUS_M }, l));
    }
    colliders.push(drawn("body", "link", Primitive::Cylinder { radius_m: DRAWN_LINK_RADIUS_M, height_m: l }, l / 2.0));
    let [_, base_height_m, _] = DRAWN_BASE_SIZE_M;
    colliders.push(drawn("base", "base", Primitive::Box { size_m: DRAWN_BASE_SIZE_M }, -base_height_m / 2.0));
    colliders
}

/// The massless link as [`BearPlant::shapes`] draws it, m.
pub const DRAWN_LINK_RADIUS_M: f64 = 0.03;
/// The tracked base as drawn (length along the track, height, width), m:
/// an illustration, not the BEAR's measured size (the paper gives none; the
/// base is a point mass on the slide).
pub const DRAWN_BASE_SIZE_M: [f64; 3] = [0.8, 0.2, 0.5];

/// The BEAR on Rapier, behind [`BalancePlant`]. The ZMP is the base's
/// position; the lean is the link's angle from vertical.
///
/// Serializable whole: Rapier's `serde-serialize` saves the world (bodies,
/// joints with their coordinates and velocities, contacts and their warm
/// starts, islands, broad phase) and leaves out only its pipelines' scratch
/// buffers, so a deserialized plant steps on exactly as the original would
/// (`a_deserialized_plant_steps_on_bit_for_bit`). It is cloned through
/// that same round trip: Rapier's world is not `Clone`.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct BearPlant {
    params: BearParams,
    world: PhysicsWorld,
    body: RigidBodyHandle,
    slide: MultibodyJointHandle,
    hinge: MultibodyJointHandle,
    /// The motor's ramped target speed.
    target_m_per_s: f64,
    time_s: f64,
    /// Balls not launched yet: (launch time, disturbance).
    pending: Vec<(f64, Disturbance)>,
    /// Every reported contact: only the body's collider asks for force
    /// events, and only a ball can reach it.
    /// Rebuilt, not saved: it only sums one step's events.
    #[serde(skip, default = "ContactForces::all")]
    strikes: ContactForces,
    last_contact_force_n: f64,
    /// The striking balls launched so far, in launch order.
    #[serde(default)]
    strikers: Vec<RigidBodyHandle>,
    /// A force along x on the body's centre of mass, held step after step
    /// until changed, N: a master's input, beside the scheduled
    /// disturbances.
    external_force_n: f64,
}

impl Clone for BearPlant {
    fn clone(&self) -> Self {
        // Our own types into our own buffer: the encoding cannot fail.
        let bytes = postcard::to_stdvec(self).expect("a BearPlant serializes");
        postcard::from_bytes(&bytes).expect("a serialized BearPlant deserializes")
    }
}

impl BearPlant {
    /// The BEAR as drawn: in the `body` frame (origin at the hinge, the
    /// link along +y) the body's ball at the top of the link, which is its
    /// collider when a strike can reach it, and the link; in the `base`
    /// frame the tracked base. The link is massless and the base has no
    /// collider in the simulation: those two are drawn only (`simulated`
    /// false), at [`DRAWN_LINK_RADIUS_M`] and [`DRAWN_BASE_SIZE_M`].
    pub fn shapes(&self) -> Vec<crate::shapes::BodyShape> {
        let colliders = crate::shapes::collider_shapes(&self.world, &[(self.body, "body")], |_, k, _| {
            if k == 0 { "body".to_string() } else { format!("body_{k}") }
        });
        pendulum_shapes(self.params.pendulum.link_length_m, colliders)
    }

    pub fn new(params: BearParams, initial: BalanceState) -> Result<Self, ParamError> {
        params.validate()?;
        check_initial_state(&params.pendulum, &initial)?;
        let p = &params.pendulum;
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, -p.gravity_m_per_s2, 0.0);
        world.integration_parameters.dt = p.dt_s;
        world.integration_parameters.num_solver_iterations = params.solver_substeps;
        // No CCD pass until a striker is in the world (a ball launched by
        // `apply_disturbances` turns it on): nothing else moves fast enough
        // to need one, and the pass costs 1.5 % of a step (BENCHMARKS.md,
        // "Where one BEAR step goes").
        world.integration_parameters.max_ccd_substeps = 0;
        let ground = world.insert_body(RigidBodyBuilder::fixed());
        let base =
            world.insert_body(RigidBodyBuilder::dynamic().can_sleep(false).additional_mass_properties(
                MassProperties::new(Vector::ZERO, params.base_mass_kg, Vector::splat(1.0)),
            ));
        // The body: a point mass at the top of a massless link, so that its
        // inertia about the pivot is m·l², the paper's J.
        let body = world.insert_body(RigidBodyBuilder::dynamic().can_sleep(false).additional_mass_properties(
            MassProperties::new(Vector::new(0.0, p.link_length_m, 0.0), p.mass_kg, Vector::splat(1e-6)),
        ));
        let strikes = params.disturbances.iter().any(|d| matches!(d, Disturbance::Strike { .. }));
        if strikes {
            // Only a strike needs the body to collide with anything.
            world.insert_collider(
                ColliderBuilder::ball(BODY_RADIUS_M)
                    .translation(Vector::new(0.0, p.link_length_m, 0.0))
                    .density(0.0)
                    .restitution_combine_rule(CoefficientCombineRule::Max)
                    .active_events(ActiveEvents::CONTACT_FORCE_EVENTS)
                    .contact_force_event_threshold(0.0),
                Some(body),
            );
        }
        let slide_joint = PrismaticJointBuilder::new(Vector::X)
            .local_anchor1(Vector::ZERO)
            .local_anchor2(Vector::ZERO)
            .motor_velocity(0.0, params.motor_factor);
        let slide = world.multibody_joints.insert(ground, base, slide_joint, true).expect("a new chain");
        let hinge_joint = RevoluteJointBuilder::new(Vector::Z)
            .local_anchor1(Vector::ZERO)
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false);
        let hinge = world.multibody_joints.insert(base, body, hinge_joint, true).expect("a new chain");
        {
            let (mb, _) = world.multibody_joints.get_mut(hinge).expect("just inserted");
            mb.damping_mut().fill(0.0);
        }
        let mut pending: Vec<(f64, Disturbance)> = Vec::new();
        for d in &params.disturbances {
            if let Disturbance::Strike { time_s, speed_m_per_s, .. } = *d {
                // Launch the ball 0.2 s before contact, from where it will be
                // then (the body barely moves in 0.2 s).
                pending.push(((time_s - 0.2).max(0.0), *d));
                let _ = speed_m_per_s;
            }
        }
        let mut plant = Self {
            params,
            world,
            body,
            slide,
            hinge,
            target_m_per_s: 0.0,
            time_s: 0.0,
            pending,
            strikes: ContactForces::all(),
            last_contact_force_n: 0.0,
            strikers: Vec::new(),
            external_force_n: 0.0,
        };
        plant.set_initial(initial);
        Ok(plant)
    }

    fn set_initial(&mut self, x0: BalanceState) {
        let l = self.params.pendulum.link_length_m;
        let lean = ((x0.x_cm_m - x0.x_zmp_m) / l).asin();
        let lean_rate = x0.x_cm_dot_m_per_s / (l * lean.cos());
        // The hinge is a link of the slide's multibody: one chain, one
        // displacement vector.
        let (_, id_hinge) = self.world.multibody_joints.get(self.hinge).expect("hinge");
        let (mb, id_slide) = self.world.multibody_joints.get_mut(self.slide).expect("slide");
        resolve_root(mb, &self.world.bodies);
        let i_slide = dof_index(mb, id_slide, PRISMATIC);
        let i_hinge = dof_index(mb, id_hinge, REVOLUTE);
        let mut displacement = vec![0.0; mb.ndofs()];
        displacement[i_slide] = x0.x_zmp_m;
        // A positive rotation about z swings the body toward −x.
        displacement[i_hinge] = -lean;
        mb.apply_displacements(&displacement);
        mb.generalized_velocity_mut()[i_hinge] = -lean_rate;
        place_links(mb, &mut self.world.bodies);
    }

    /// The chain's coordinates now: everything the plant reads out, from
    /// one look-up of the multibody (a sensor loop reads the state, the
    /// lean and each carried body's motion every step).
    pub fn chain(&self) -> BearChain {
        let (mb, id_s) = self.world.multibody_joints.get(self.slide).expect("slide");
        let (_, id_h) = self.world.multibody_joints.get(self.hinge).expect("hinge");
        let ls = mb.link(id_s).expect("slide link");
        let lh = mb.link(id_h).expect("hinge link");
        BearChain {
            base_x_m: joint_coord(ls, PRISMATIC),
            base_speed_m_per_s: joint_rate(mb, ls, PRISMATIC),
            lean_rad: -joint_coord(lh, REVOLUTE),
            lean_rate_rad_per_s: -joint_rate(mb, lh, REVOLUTE),
            link_length_m: self.params.pendulum.link_length_m,
        }
    }

    /// The motion of one of the BEAR's bodies, for a sensor riding it
    /// ([`BearChain::motion`]).
    pub fn motion(&self, which: BearBody) -> BodyMotion {
        self.chain().motion(which)
    }

    /// The world's gravity, m/s² (for a sensor's specific force).
    pub fn gravity_m_per_s2(&self) -> [f64; 3] {
        self.world.gravity.to_array()
    }

    /// Base speed, m/s (what tread odometry reads).
    pub fn base_speed_m_per_s(&self) -> f64 {
        self.chain().base_speed_m_per_s
    }

    /// Contact force of a striking ball on the body during the last step, N.
    pub fn contact_force_n(&self) -> f64 {
        self.last_contact_force_n
    }

    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Pushes the body along x with `force_n` at every step from the next
    /// on, until set again (0 ends it).
    pub fn set_external_force_n(&mut self, force_n: f64) {
        self.external_force_n = force_n;
    }

    fn apply_disturbances(&mut self, t0: f64, t1: f64) {
        let dt = t1 - t0;
        let eps = 1e-9 * dt;
        // Runs every step: the schedule is read in place, nothing allocated.
        for d in &self.params.disturbances {
            match *d {
                // A multibody link's velocity comes from its joint coordinates,
                // so an impulse goes in as the force that delivers it in one
                // step; Rapier's multibody dynamics take the links' forces.
                Disturbance::Impulse { time_s, impulse_n_s } if time_s >= t0 - eps && time_s < t1 - eps => {
                    self.world.bodies[self.body].add_force(Vector::new(impulse_n_s / dt, 0.0, 0.0), true);
                }
                Disturbance::Force { time_s, duration_s, force_n } => {
                    // The share of the step inside the force's window.
                    let overlap = (t1.min(time_s + duration_s) - t0.max(time_s)).max(0.0);
                    if overlap > 0.0 {
                        self.world.bodies[self.body].add_force(Vector::new(force_n * overlap / dt, 0.0, 0.0), true);
                    }
                }
                _ => {}
            }
        }
        if !self.pending.iter().any(|(launch, _)| *launch < t1 - eps) {
            return;
        }
        let due: Vec<Disturbance> =
            self.pending.iter().filter(|(launch, _)| *launch < t1 - eps).map(|(_, d)| *d).collect();
        self.pending.retain(|(launch, _)| *launch >= t1 - eps);
        for d in due {
            if let Disturbance::Strike { time_s, mass_kg, speed_m_per_s, restitution } = d {
                let c = self.chain();
                let (x_base, lean, l) = (c.base_x_m, c.lean_rad, c.link_length_m);
                let (x_cm, y_cm) = (x_base + l * lean.sin(), l * lean.cos());
                let gap = BODY_RADIUS_M + BALL_RADIUS_M;
                let flight = (time_s - t0).max(0.0);
                let start_x = x_cm - speed_m_per_s.signum() * gap - speed_m_per_s * flight;
                self.world.integration_parameters.max_ccd_substeps = 1;
                let ball = self.world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .translation(Vector::new(start_x, y_cm, 0.0))
                        .linvel(Vector::new(speed_m_per_s, 0.0, 0.0))
                        .gravity_scale(0.0)
                        .ccd_enabled(true),
                );
                let volume = 4.0 / 3.0 * std::f64::consts::PI * BALL_RADIUS_M.powi(3);
                self.world.insert_collider(
                    ColliderBuilder::ball(BALL_RADIUS_M)
                        .density(mass_kg / volume)
                        .restitution(restitution)
                        .restitution_combine_rule(CoefficientCombineRule::Max),
                    Some(ball),
                );
                self.strikers.push(ball);
            }
        }
    }

    /// Where the ball launched last is, in the simulation's frame (x along
    /// the track, y up), m; `None` before the first launch.
    pub fn striker_position_m(&self) -> Option<[f64; 3]> {
        let t = self.world.bodies.get(*self.strikers.last()?)?.translation();
        Some([t.x, t.y, t.z])
    }
}

impl BalancePlant for BearPlant {
    fn state(&self) -> BalanceState {
        self.chain().state()
    }

    fn theta_rad(&self) -> f64 {
        self.chain().theta_rad()
    }

    fn step(&mut self, u_m_per_s: f64) {
        let p = &self.params;
        let dt = p.pendulum.dt_s;
        let command = u_m_per_s.clamp(-p.tread_speed_limit_m_per_s, p.tread_speed_limit_m_per_s);
        let max_change = p.tread_accel_limit_m_per_s2 * dt;
        self.target_m_per_s += (command - self.target_m_per_s).clamp(-max_change, max_change);
        let (factor, target) = (p.motor_factor, self.target_m_per_s);
        {
            let (mb, id) = self.world.multibody_joints.get_mut(self.slide).expect("slide");
            mb.link_mut(id).expect("slide link").joint.data.set_motor_velocity(PRISMATIC, target, factor);
        }
        let t0 = self.time_s;
        self.apply_disturbances(t0, t0 + dt);
        if self.external_force_n != 0.0 {
            self.world.bodies[self.body].add_force(Vector::new(self.external_force_n, 0.0, 0.0), true);
        }
        // Rapier's statistics are never read here, and cost 4 % of a step;
        // set on every step because a cloned or restored world (the
        // pipeline is not serialized) comes back with them on.
        self.world.physics_pipeline.counters.disable();
        self.last_contact_force_n = self.strikes.step(&mut self.world);
        // Only a body with a force on it is touched: a mutable borrow marks
        // it user-modified, and Rapier then redoes its joint grouping on the
        // next step (6.8 % of a step).
        if self.world.bodies[self.body].user_force() != Vector::ZERO {
            self.world.bodies[self.body].reset_forces(false);
        }
        self.time_s = t0 + dt;
    }

    fn dt_s(&self) -> f64 {
        self.params.pendulum.dt_s
    }

    fn zmp_speed_m_per_s(&self) -> f64 {
        self.base_speed_m_per_s()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_bear() -> BearParams {
        BearParams::paper(PendulumParams { dt_s: BearParams::DEFAULT_DT_S, ..Default::default() })
    }

    #[test]
    fn starts_where_it_is_told() {
        let b = BearPlant::new(paper_bear(), BalanceState::new(0.1, 0.05, 0.2)).unwrap();
        let s = b.state();
        assert!((s.x_cm_m - 0.1).abs() < 1e-12, "{s:?}");
        assert!((s.x_zmp_m - 0.2).abs() < 1e-12);
        assert!((s.x_cm_dot_m_per_s - 0.05).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn the_base_tracks_the_tread_speed_and_a_lean_falls() {
        let mut b = BearPlant::new(paper_bear(), BalanceState::new(0.01, 0.0, 0.0)).unwrap();
        // x_cm grows like cosh(√(g/l)·t): ×11.6 in 1 s.
        for _ in 0..1000 {
            b.step(0.0);
        }
        assert!(b.state().x_cm_m > 0.08, "it falls the way it leans: {:?}", b.state());
        let mut b = BearPlant::new(paper_bear(), BalanceState::new(0.0, 0.0, 0.0)).unwrap();
        for _ in 0..100 {
            b.step(0.5);
        }
        assert!((b.base_speed_m_per_s() - 0.5).abs() < 0.01, "{}", b.base_speed_m_per_s());
    }

    /// Saved mid-run (a ball in flight, then in contact) and restored from
    /// bytes, the plant steps on exactly as the one never saved.
    #[test]
    fn a_deserialized_plant_steps_on_bit_for_bit() {
        let mut p = paper_bear();
        p.disturbances.push(Disturbance::Strike { time_s: 0.3, mass_kg: 2.0, speed_m_per_s: 4.0, restitution: 0.8 });
        p.disturbances.push(Disturbance::Force { time_s: 0.05, duration_s: 0.1, force_n: 20.0 });
        let u = |k: usize| 0.2 * (k as f64 * 0.01).sin();
        let trace = |b: &mut BearPlant, from: usize, n: usize| -> Vec<[f64; 5]> {
            (from..from + n)
                .map(|k| {
                    b.step(u(k));
                    let s = b.state();
                    [s.x_cm_m, s.x_cm_dot_m_per_s, s.x_zmp_m, b.theta_rad(), b.contact_force_n()]
                })
                .collect()
        };
        let mut original = BearPlant::new(p, BalanceState::new(0.05, 0.0, 0.0)).unwrap();
        let mut at = 0;
        let mut peak_force_n: f64 = 0.0;
        // Once with the ball in flight, once just before it strikes.
        for save_at in [150, 298] {
            trace(&mut original, at, save_at - at);
            let bytes = postcard::to_stdvec(&original).unwrap();
            let mut restored: BearPlant = postcard::from_bytes(&bytes).unwrap();
            let mut cloned = original.clone();
            let a = trace(&mut original, save_at, 100);
            assert_eq!(a, trace(&mut restored, save_at, 100), "restored from bytes at step {save_at}");
            assert_eq!(a, trace(&mut cloned, save_at, 100), "cloned at step {save_at}");
            peak_force_n = a.iter().fold(peak_force_n, |m, r| m.max(r[4]));
            at = save_at + 100;
        }
        assert!(peak_force_n > 0.0, "the ball struck inside a compared stretch");
    }

    #[test]
    fn an_impulse_pushes_the_body() {
        let mut p = paper_bear();
        p.disturbances.push(Disturbance::Impulse { time_s: 0.05, impulse_n_s: 10.0 });
        let mut b = BearPlant::new(p, BalanceState::default()).unwrap();
        for _ in 0..60 {
            b.step(0.0);
        }
        // 10 N·s on 100 kg: about 0.1 m/s at the CM (the link shares it with
        // the base).
        let v = b.state().x_cm_dot_m_per_s;
        assert!(v > 0.05 && v < 0.15, "{v}");
    }

    /// The body's motion agrees with the balance state, and an aligned IMU's
    /// tilt (the rotation about z) reads back as the lean.
    #[test]
    fn body_motion_and_pitch_readout_agree_with_the_state() {
        let mut b = BearPlant::new(paper_bear(), BalanceState::new(0.1, 0.05, 0.02)).unwrap();
        for _ in 0..50 {
            b.step(0.3);
        }
        let s = b.state();
        let m = b.motion(BearBody::Body);
        assert!((m.center_of_mass_m.x - s.x_cm_m).abs() < 1e-12);
        assert!((m.linvel_m_per_s.x - s.x_cm_dot_m_per_s).abs() < 1e-12);
        let lean = ((s.x_cm_m - s.x_zmp_m) / 1.0).asin();
        let (axis, angle) = m.pose.rotation.to_axis_angle();
        let tilt = angle * axis.z;
        let aligned = PitchReadout::new(Rotation::IDENTITY).unwrap();
        assert!((aligned.pitch_rad(tilt) - lean).abs() < 1e-9, "{} vs {lean}", aligned.pitch_rad(tilt));
        assert!((aligned.pitch_rate_rad_per_s(m.angvel_rad_per_s.z) + m.angvel_rad_per_s.z).abs() < 1e-15);
        let base = b.motion(BearBody::Base);
        assert!((base.center_of_mass_m.x - s.x_zmp_m).abs() < 1e-12);
    }

    #[test]
    fn pitch_readout_follows_the_mount() {
        // Upside down (turned π about x: sensor z = −body z, y = −body y):
        // upright reads a tilt of π, and the tilt turns with the pitch.
        let flipped = PitchReadout::new(Rotation::from_rotation_x(std::f64::consts::PI)).unwrap();
        assert!((flipped.pitch_rad(std::f64::consts::PI + 0.1) - 0.1).abs() < 1e-12);
        assert!((flipped.pitch_rate_rad_per_s(0.2) - 0.2).abs() < 1e-12);
        // Turned 30° about the hinge: upright reads a tilt of 30° (the
        // attitude filter's convention), which is pitch 0.
        let turned = PitchReadout::new(Rotation::from_rotation_z(30f64.to_radians())).unwrap();
        assert!(turned.pitch_rad(30f64.to_radians()).abs() < 1e-12);
        assert!((turned.pitch_rad(20f64.to_radians()) - 10f64.to_radians()).abs() < 1e-12);
        // z across the hinge cannot read the pitch.
        let e = PitchReadout::new(Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2)).unwrap_err();
        assert_eq!(e.field, "orientation");
    }
}
