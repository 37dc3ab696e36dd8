//! What both Rapier models need of a multibody: where a joint's coordinate
//! sits, and how to place the links so the colliders follow.
//!
//! Rapier keeps two layouts. A joint's `coords()` holds all six spatial
//! axes, indexed by [`JointAxis`] (`LinX..LinZ` then `AngX..AngZ`), locked or
//! not. Its velocities (`joint_velocity`, and the multibody's
//! `generalized_velocity`) and the vector `apply_displacements` takes hold
//! only the free axes, packed in that same order.

use rapier3d_f64::prelude::*;

/// The one free axis of a `RevoluteJointBuilder::new(axis)`: a revolute joint
/// frees the rotation about its frame's x, and the builder turns that x onto
/// `axis`. So the hinges here, about z, keep their angle on `AngX`
/// (`coords()[3]`, its other five coordinates locked at 0), positive by the
/// right hand about z.
pub(crate) const REVOLUTE: JointAxis = JointAxis::AngX;

/// The one free axis of a `PrismaticJointBuilder::new(axis)`, by the same
/// turn of the joint frame's x onto `axis`.
pub(crate) const PRISMATIC: JointAxis = JointAxis::LinX;

/// Where `axis` sits among a joint's free axes: the free axes before it.
fn packed_index(joint: &MultibodyJoint, axis: JointAxis) -> usize {
    let locked = joint.data.locked_axes.bits();
    let a = axis as usize;
    assert!(locked & (1 << a) == 0, "{axis:?} is locked in this joint");
    (0..a).filter(|i| locked & (1 << i) == 0).count()
}

/// The index of a link's free `axis` in its multibody's generalized
/// coordinates: the DoFs of the links before it, then the free axes before
/// `axis` in its own joint.
pub(crate) fn dof_index(mb: &Multibody, link_id: usize, axis: JointAxis) -> usize {
    let before: usize = mb.links().take(link_id).map(|l| l.joint().ndofs()).sum();
    before + packed_index(mb.link(link_id).expect("link").joint(), axis)
}

/// A link's joint coordinate on `axis` (for a revolute joint, its angle).
pub(crate) fn joint_coord(link: &MultibodyLink, axis: JointAxis) -> f64 {
    link.joint().coords()[axis as usize]
}

/// A link's joint velocity on its free `axis`.
pub(crate) fn joint_rate(mb: &Multibody, link: &MultibodyLink, axis: JointAxis) -> f64 {
    mb.joint_velocity(link)[packed_index(link.joint(), axis)]
}

/// Resolves a new multibody's root. Until its first step the root is a free
/// joint, and the link coordinates are not yet the joints' alone.
pub(crate) fn resolve_root(mb: &mut Multibody, bodies: &RigidBodySet) {
    mb.forward_kinematics(bodies, true);
}

/// Moves the rigid bodies to the multibody's new coordinates after
/// `apply_displacements`. `set_position` flags each pose as changed, so the
/// colliders move before the next collision detection (`update_rigid_bodies`
/// alone leaves them at the old pose: phantom contacts after a teleport); it
/// is a no-op for an unchanged pose, so it goes first.
pub(crate) fn place_links(mb: &mut Multibody, bodies: &mut RigidBodySet) {
    mb.forward_kinematics(bodies, false);
    for l in mb.links() {
        bodies[l.rigid_body_handle()].set_position(*l.local_to_world(), true);
    }
    mb.update_rigid_bodies(bodies, true);
}
