//! Geometric queries outside a step: how deeply two shapes interpenetrate (used by the
//! soccer referee's self-collision test, where a robot's own parts never collide in the world).

use crate::collision::{self, RawContact};
use crate::{Iso3, Shape};

/// The deepest penetration (m) between two shapes at their poses, or `None` if they do not
/// touch. Planes are not supported (they give `None`).
pub fn penetration_depth(a: &Shape, pose_a: &Iso3, b: &Shape, pose_b: &Iso3) -> Option<f64> {
    if matches!(a, Shape::Plane { .. }) || matches!(b, Shape::Plane { .. }) {
        return None;
    }
    let mut contacts: Vec<RawContact> = Vec::new();
    collision::collide(a, pose_a, b, pose_b, 4, &mut contacts);
    contacts.iter().map(|c| c.depth).reduce(f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    #[test]
    fn overlapping_boxes_report_their_depth_and_apart_ones_none() {
        let unit = Shape::Box {
            half_extents: Vec3::new(0.5, 0.5, 0.5),
        };
        let here = Iso3::identity();
        let depth = penetration_depth(&unit, &here, &unit, &Iso3::translation(0.9, 0.0, 0.0));
        assert!((depth.expect("they overlap") - 0.1).abs() < 1e-9);
        assert_eq!(
            penetration_depth(&unit, &here, &unit, &Iso3::translation(1.2, 0.0, 0.0)),
            None
        );
        let ball = Shape::Sphere { radius: 0.2 };
        let depth = penetration_depth(&ball, &Iso3::translation(0.0, 0.0, 0.6), &unit, &here);
        assert!((depth.expect("the sphere dips in") - 0.1).abs() < 1e-9);
    }
}
