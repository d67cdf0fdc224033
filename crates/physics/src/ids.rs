//! Typed handles into a [`crate::World`].

/// Handle of a rigid body (index into the world's bodies, stable for the world's life).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BodyId(pub(crate) u32);

/// Handle of a collision geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct GeomId(pub(crate) u32);

/// Handle of a joint (hinge or fixed).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct JointId(pub(crate) u32);

impl BodyId {
    /// The index of this body in creation order.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The id of the body created `index`-th (ids out of range are tolerated by every accessor).
    pub fn from_index(index: usize) -> BodyId {
        BodyId(index as u32)
    }
}

impl GeomId {
    /// The index of this geom in creation order.
    pub fn index(self) -> usize {
        self.0 as usize
    }

    /// The id of the geom created `index`-th.
    pub fn from_index(index: usize) -> GeomId {
        GeomId(index as u32)
    }
}

impl JointId {
    /// The index of this joint in creation order.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Collision group: geoms that share a non-zero group never collide with each other (one robot is one
/// group, like rcssserver3d's robot sub-space with inner collisions disabled). Group 0 collides with all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct CollisionGroup(pub u32);

impl CollisionGroup {
    /// The group that collides with everything.
    pub const NONE: CollisionGroup = CollisionGroup(0);
}
