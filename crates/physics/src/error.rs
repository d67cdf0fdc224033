//! Errors reported by the world.

use thiserror::Error;

/// What can go wrong when building or stepping a world. None of these ever panics.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PhysicsError {
    /// A body's state (or a force, a pose, a velocity) became NaN or infinite. The world is poisoned and
    /// refuses to step until it is rebuilt or restored from a clone.
    #[error("non-finite physics state: {0}")]
    NonFinite(String),
    /// The world is poisoned by an earlier non-finite state.
    #[error("the world holds a non-finite state from an earlier step and cannot step further")]
    Poisoned,
    /// A body has a mass or inertia that cannot be simulated (not positive and finite).
    #[error("invalid body: {0}")]
    InvalidBody(String),
    /// The step size is not a positive finite number.
    #[error("invalid step size {0} (must be positive and finite)")]
    InvalidStep(f64),
}
