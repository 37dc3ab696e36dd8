//! The contact forces of one Rapier step, as both models report them.

use std::sync::Mutex;

use rapier3d_f64::prelude::*;

/// Sums Rapier's contact-force events over one step.
///
/// Each event's `total_force_magnitude` is the pair's summed normal impulse
/// (the magnitudes over its contact points, not their vector sum) divided by
/// dt, so the total is a force in N and `total · dt` the step's impulse.
/// Rapier reports only pairs above a collider's `contact_force_event_threshold`
/// (strictly), and only if one of them has `CONTACT_FORCE_EVENTS` active.
///
/// The handler gets `&self` and must be `Sync`, hence the `Mutex`.
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct ContactForces {
    /// Only pairs with this collider in them count; `None` counts every pair.
    only: Option<ColliderHandle>,
    /// Zeroed at every step: nothing to save.
    #[serde(skip)]
    total_n: Mutex<f64>,
}

impl ContactForces {
    /// Counts every pair that reports.
    pub(crate) fn all() -> Self {
        Self { only: None, total_n: Mutex::new(0.0) }
    }

    /// Counts only the pairs `collider` is in.
    pub(crate) fn involving(collider: ColliderHandle) -> Self {
        Self { only: Some(collider), total_n: Mutex::new(0.0) }
    }

    /// Steps `world` and returns the contact force summed over that step, N.
    pub(crate) fn step(&self, world: &mut PhysicsWorld) -> f64 {
        *self.total_n.lock().expect("contact forces") = 0.0;
        world.step_with_events(&(), self);
        *self.total_n.lock().expect("contact forces")
    }
}

impl EventHandler for ContactForces {
    fn handle_collision_event(&self, _: &RigidBodySet, _: &ColliderSet, _: CollisionEvent, _: Option<&ContactPair>) {}

    fn handle_contact_force_event(
        &self,
        _dt: Real,
        _: &RigidBodySet,
        _: &ColliderSet,
        pair: &ContactPair,
        total_force_magnitude: Real,
    ) {
        if self.only.is_none_or(|c| pair.collider1 == c || pair.collider2 == c) {
            *self.total_n.lock().expect("contact forces") += total_force_magnitude;
        }
    }

    fn handle_soft_body_tear_event(&self, _: &SoftBodySet, _: &SoftBodyTearEvent) {}
}
