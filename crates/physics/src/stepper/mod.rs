//! The stepper: ODE's `dWorldStep` over a [`Model`] and a [`State`], with reusable buffers only.
//!
//! As rapier's physics pipeline, a [`Stepper`] owns no state: its buffers and caches (broad-phase
//! order, island lists, constraint nodes, the solver's factorisations and tree layouts) are rebuilt
//! or checked against their keys on every step, so a step gives the same bits with a fresh stepper,
//! a warm one, or one that last stepped another world. `step(h)` does, in this order:
//! 1. validate what changed since the last step (non-finite -> error, the state is poisoned);
//! 2. collision detection: broad phase (`broad_phase`), contact manifolds (`collide`);
//! 3. auto-disable of bodies that have been idle (`sleeping`, ODE's defaults);
//! 4. islands of bodies connected by joints and contacts; sleeping islands are not stepped
//!    (`islands`);
//! 5. per island: constraint rows of joints and contacts (`rows`), external forces, the boxed LCP,
//!    velocity update `v += h M^-1 (f_ext + J^T lambda)`, then position and quaternion update with
//!    the new velocities (`integrate`);
//! 6. contact force feedback, clearing of force accumulators, moved geoms and hinge angles, a final
//!    finiteness check (`validate`).

mod broad_phase;
mod collide;
mod integrate;
mod islands;
mod rows;
mod sleeping;
mod validate;

use crate::collision::RawContact;
use crate::model::Model;
use crate::solver::{RowState, SolverStats, Workspace};
use crate::state::{ContactKey, State};
use crate::{PhysicsError, SurfaceParams, Vec3};
use islands::{IslandLists, IslandScratch};

/// The bodies of a contact's geoms a and b (`None` for a static geom).
type ContactBodies = (Option<usize>, Option<usize>);

/// Buffers reused from step to step; never part of a snapshot. A world steps with its own
/// ([`crate::World::stepper_mut`] moves one between worlds or keeps it across a restore).
#[derive(Debug, Default)]
pub struct Stepper {
    ws: Workspace,
    raw: Vec<RawContact>,
    /// This step's contacts' warm-start keys, mixed surfaces and bodies (`None`: a static geom),
    /// parallel to `State::contacts`.
    contact_keys: Vec<ContactKey>,
    contact_surfaces: Vec<SurfaceParams>,
    contact_bodies: Vec<ContactBodies>,
    parent: Vec<usize>,
    island_of: Vec<usize>,
    local: Vec<usize>,
    island: IslandScratch,
    pairs: Vec<(usize, usize)>,
    /// Bounding boxes of the bounded geoms in last step's sweep order (nearly sorted again this step),
    /// and the geom set (`Model::geoms_id`) they were built for.
    boxes: Vec<(Vec3, Vec3, usize)>,
    boxes_for_geoms: Option<u64>,
    unbounded: Vec<usize>,
    attached: Vec<bool>,
    islands: IslandLists,
    /// Next step's contact warm-start states, filled while this step's are read.
    contact_states_next: Vec<(ContactKey, [RowState; 6])>,
}

impl Stepper {
    /// A stepper with empty buffers (they grow on the first step).
    pub fn new() -> Stepper {
        Stepper::default()
    }

    /// The island solver's buffers (the tests switch its modes).
    #[cfg(test)]
    pub(crate) fn workspace_mut(&mut self) -> &mut Workspace {
        &mut self.ws
    }

    /// Advance `state` by `h` seconds under `model` (rcssserver3d: 0.02; `state` must be of
    /// `model`, as `World` keeps them). On a non-finite state the state is poisoned and every later
    /// call returns an error.
    pub(crate) fn step(
        &mut self,
        model: &Model,
        state: &mut State,
        h: f64,
    ) -> Result<(), PhysicsError> {
        if state.poisoned {
            return Err(PhysicsError::Poisoned);
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(PhysicsError::InvalidStep(h));
        }
        validate::before_step(model, state)?;
        self.collide(model, state);
        self.auto_disable(model, state, h);
        state.stats = SolverStats::default();
        self.step_islands(model, state, h)?;
        validate::after_step(model, state, h)
    }
}
