//! The model: what stepping never changes (parameters, mass properties, shapes, joint descriptions).
//!
//! As MuJoCo's `mjModel` or rapier's body, collider and joint sets, the model is built once (the
//! `World::add_*` calls) and then only read by the step. A [`crate::World`] shares it behind an `Arc`,
//! so a snapshot of a world copies its [`crate::State`] and a pointer, never the model.

use crate::body::BodyModel;
use crate::joint::Joint;
use crate::{GeomDesc, WorldParams};
use std::sync::atomic::{AtomicU64, Ordering};

/// What a world is made of: its parameters, bodies' mass properties, geoms and joints.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) params: WorldParams,
    pub(crate) bodies: Vec<BodyModel>,
    pub(crate) geoms: Vec<GeomDesc>,
    pub(crate) joints: Vec<Joint>,
    /// Per body: the bodies joined to it by a joint (sorted), which it never collides with.
    pub(crate) connected: Vec<Vec<u32>>,
    /// Per body: the smallest body of its joint component (the bodies joined to it through joints,
    /// directly or not). This is the union-find forest of the joints alone, each body pointing at
    /// its root, so a step only has to join the contacts' bodies to it.
    pub(crate) joint_root: Vec<usize>,
    /// A number no other geom set has had (taken anew from a process-wide counter whenever a geom is
    /// added): a [`crate::Stepper`]'s broad-phase order is reused only for the geoms it was built for.
    pub(crate) geoms_id: u64,
    /// Likewise for the joint set (a new number whenever a joint is added): a stepper keeps its
    /// grouping of the joints by island while the joints and the islands stay the same.
    pub(crate) joints_id: u64,
}

/// Source of [`Model::geoms_id`] and [`Model::joints_id`].
static NEXT_SET_ID: AtomicU64 = AtomicU64::new(1);

/// A fresh geom-set or joint-set number.
pub(crate) fn fresh_set_id() -> u64 {
    NEXT_SET_ID.fetch_add(1, Ordering::Relaxed)
}

impl Model {
    /// An empty model.
    pub(crate) fn new(params: WorldParams) -> Model {
        Model {
            params,
            bodies: Vec::new(),
            geoms: Vec::new(),
            joints: Vec::new(),
            connected: Vec::new(),
            joint_root: Vec::new(),
            geoms_id: fresh_set_id(),
            joints_id: fresh_set_id(),
        }
    }

    /// The world's parameters.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }

    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    /// Number of geoms.
    pub fn geom_count(&self) -> usize {
        self.geoms.len()
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.joints.len()
    }

    /// The index of the body carrying geom `gi`, if it is not static.
    pub(crate) fn geom_body_index(&self, gi: usize) -> Option<usize> {
        self.geoms[gi].body.map(|b| b.index())
    }
}
