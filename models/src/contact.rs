//! The contact forces of one Rapier step, as both models report them.

use std::sync::atomic::{AtomicU64, Ordering};

use rapier3d_f64::prelude::*;

/// Sums Rapier's contact-force events over one step.
///
/// Each event's `total_force_magnitude` is the pair's summed normal impulse
/// (the magnitudes over its contact points, not their vector sum) divided by
/// dt, so the total is a force in N and `total · dt` the step's impulse.
/// Rapier reports only pairs above a collider's `contact_force_event_threshold`
/// (strictly), and only if one of them has `CONTACT_FORCE_EVENTS` active.
///
/// The handler gets `&self` and must be `Sync`. The sum is an `f64`'s bits
/// in an atomic, not a `Mutex`: locking twice a step cost ≈1.7 % of a BEAR
/// step, where a relaxed atomic costs nothing on its uncontended path (the
/// pipeline reports from one thread, so the sum's order, and its bits, are
/// the same).
#[derive(serde::Serialize, serde::Deserialize)]
pub(crate) struct ContactForces {
    /// Only pairs with this collider in them count; `None` counts every pair.
    only: Option<ColliderHandle>,
    /// Zeroed at every step: nothing to save.
    #[serde(skip)]
    total_n_bits: AtomicU64,
}

impl ContactForces {
    /// Counts every pair that reports.
    pub(crate) fn all() -> Self {
        Self { only: None, total_n_bits: AtomicU64::new(0f64.to_bits()) }
    }

    /// Counts only the pairs `collider` is in.
    pub(crate) fn involving(collider: ColliderHandle) -> Self {
        Self { only: Some(collider), total_n_bits: AtomicU64::new(0f64.to_bits()) }
    }

    /// Steps `world` and returns the contact force summed over that step, N.
    pub(crate) fn step(&self, world: &mut PhysicsWorld) -> f64 {
        self.total_n_bits.store(0f64.to_bits(), Ordering::Relaxed);
        world.step_with_events(&(), self);
        f64::from_bits(self.total_n_bits.load(Ordering::Relaxed))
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
            let add = |bits: u64| Some((f64::from_bits(bits) + total_force_magnitude).to_bits());
            // Never fails: the closure always returns Some.
            let _ = self.total_n_bits.fetch_update(Ordering::Relaxed, Ordering::Relaxed, add);
        }
    }

    fn handle_soft_body_tear_event(&self, _: &SoftBodySet, _: &SoftBodyTearEvent) {}
}
