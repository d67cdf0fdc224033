//! Collision shapes and geom descriptions.

use crate::{BodyId, CollisionGroup, Iso3, SurfaceParams, Vec3};

/// A collision shape in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// The half-space `normal . p <= d` (ODE plane `(a, b, c, d)`); only static. `normal` need not be unit.
    Plane {
        /// Outward normal.
        normal: Vec3,
        /// Offset along the normal.
        d: f64,
    },
    /// A box centred on the frame origin.
    Box {
        /// Half the side lengths along x, y, z.
        half_extents: Vec3,
    },
    /// A sphere centred on the frame origin.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A capsule along the local z axis: a segment of length `2 half_length` swept by a sphere.
    Capsule {
        /// Radius of the swept sphere.
        radius: f64,
        /// Half the length of the cylinder part (without the caps).
        half_length: f64,
    },
}

/// Description of a collision geom.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeomDesc {
    /// The body carrying the geom; `None` for static geometry (planes, goal boxes).
    pub body: Option<BodyId>,
    /// The shape.
    pub shape: Shape,
    /// Pose relative to the body's frame (centre of mass), or the world pose for static geoms.
    pub offset: Iso3,
    /// Contact surface parameters.
    pub surface: SurfaceParams,
    /// Collision group (same non-zero group: never collide).
    pub group: CollisionGroup,
    /// ODE-style category bits of this geom.
    pub category_bits: u32,
    /// ODE-style collide bits: a pair is tested if either geom's category meets the other's collide bits
    /// (ODE's rule).
    pub collide_bits: u32,
}

impl GeomDesc {
    /// A static geom at the identity pose with default surface, group and bits.
    pub fn static_geom(shape: Shape) -> GeomDesc {
        GeomDesc {
            body: None,
            shape,
            offset: Iso3::identity(),
            surface: SurfaceParams::default(),
            group: CollisionGroup::NONE,
            category_bits: u32::MAX,
            collide_bits: u32::MAX,
        }
    }

    /// A geom on `body` at the body's centre with default surface, group and bits.
    pub fn attached(body: BodyId, shape: Shape) -> GeomDesc {
        GeomDesc {
            body: Some(body),
            ..GeomDesc::static_geom(shape)
        }
    }
}
