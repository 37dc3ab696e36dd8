//! What both Rapier models need of a multibody: where a joint's coordinate
//! sits, and how to place the links so the colliders follow.

use rapier3d_f64::prelude::*;

/// The index of a link's first degree of freedom in its multibody's
/// generalized coordinates: the DoFs of the links before it.
pub(crate) fn dof_index(mb: &Multibody, link_id: usize) -> usize {
    mb.links().take(link_id).map(|l| l.joint().ndofs()).sum()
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
