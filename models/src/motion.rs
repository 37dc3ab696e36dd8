//! The motion of a rigid body at one instant: what a plant publishes and a
//! sensor riding the body reads (a virtual IMU differences it). Below both
//! the plants and the sensors.

use rapier3d_f64::prelude::*;

/// A rigid body's motion at one instant, as Rapier holds it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyMotion {
    /// The body frame in the world.
    pub pose: Pose,
    /// Velocity of the centre of mass, world frame, m/s.
    pub linvel_m_per_s: Vector,
    /// Angular velocity, world frame, rad/s.
    pub angvel_rad_per_s: Vector,
    /// The centre of mass, world frame, m.
    pub center_of_mass_m: Vector,
}

impl Default for BodyMotion {
    /// At rest at the world's origin, unturned.
    fn default() -> Self {
        Self::at_rest(Pose::IDENTITY)
    }
}

impl BodyMotion {
    /// A body at rest in `pose`, its centre of mass at the frame's origin.
    pub fn at_rest(pose: Pose) -> Self {
        Self { pose, linvel_m_per_s: Vector::ZERO, angvel_rad_per_s: Vector::ZERO, center_of_mass_m: pose.translation }
    }

    pub fn of(body: &RigidBody) -> Self {
        Self {
            pose: *body.position(),
            linvel_m_per_s: body.linvel(),
            angvel_rad_per_s: body.angvel(),
            center_of_mass_m: body.center_of_mass(),
        }
    }

    /// The world velocity of a point fixed to the body at `local` (body
    /// frame), m/s.
    pub fn point_velocity(&self, local: Vector) -> Vector {
        let p = self.pose.transform_point(local);
        self.linvel_m_per_s + self.angvel_rad_per_s.cross(p - self.center_of_mass_m)
    }
}
