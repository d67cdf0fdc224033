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
}

impl GeomId {
    /// The index of this geom in creation order.
    pub fn index(self) -> usize {
        self.0 as usize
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
