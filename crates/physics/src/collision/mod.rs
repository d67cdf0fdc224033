//! Collision detection: broad phase, filtering and the narrow-phase dispatch to the primitive tests.

mod boxes;
mod primitives;

use crate::{GeomId, Iso3, Point3, Shape, Vec3};

/// A contact point of the last step (ODE's `dContactGeom` plus the force the solver found).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The first geom of the pair (lower index).
    pub geom_a: GeomId,
    /// The second geom of the pair.
    pub geom_b: GeomId,
    /// Contact position in world coordinates.
    pub point: Point3,
    /// Unit normal pointing from geom b into geom a (the direction a is pushed).
    pub normal: Vec3,
    /// Penetration depth (m), non-negative.
    pub depth: f64,
    /// Constraint force applied on geom a's body by this contact (world frame); geom b receives the
    /// negative.
    pub force_on_a: Vec3,
}

/// Force and position of one contact as one geom feels it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactFeedback {
    /// Contact position in world coordinates.
    pub point: Point3,
    /// Force applied on the geom asked about (world frame).
    pub force: Vec3,
    /// The other geom of the pair.
    pub other: GeomId,
}

/// A contact from a primitive test: normal pointing into the first shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RawContact {
    pub point: Vec3,
    pub normal: Vec3,
    pub depth: f64,
}

/// Axis-aligned bounding box of a shape at a pose; `None` for unbounded shapes (planes).
pub(crate) fn aabb(shape: &Shape, pose: &Iso3) -> Option<(Vec3, Vec3)> {
    let c = pose.translation.vector;
    let half = match *shape {
        Shape::Plane { .. } => return None,
        Shape::Sphere { radius } => Vec3::from_element(radius),
        Shape::Box { half_extents } => {
            let r = pose.rotation.to_rotation_matrix();
            let m = r.matrix().abs();
            m * half_extents
        }
        Shape::Capsule {
            radius,
            half_length,
        } => {
            let axis = pose.rotation * Vec3::z();
            axis.abs() * half_length + Vec3::from_element(radius)
        }
    };
    Some((c - half, c + half))
}

/// Whether a plane (a [`Shape::Plane`] at `plane_pose`; false for any other shape) lies clearly below
/// the bounding box `lo..hi`: the box's lowest point along the plane's normal is more than a
/// micrometre above it. The shape inside the box reaches no lower than the box, and the plane test
/// reports a contact only at a depth >= 0, so such a pair has no contact and the narrow phase can skip
/// it (a robot's upper body against the ground). Non-finite numbers never skip.
pub(crate) fn plane_clear_of_box(plane: &WorldPlane, lo: &Vec3, hi: &Vec3) -> bool {
    let c = (lo + hi) * 0.5;
    let half = (hi - lo) * 0.5;
    let lowest = plane.normal.dot(&c) - plane.normal.abs().dot(&half);
    lowest > plane.d + 1e-6
}

/// A plane geom's unit normal and offset in world coordinates (`normal . p <= d` inside).
#[derive(Debug, Clone, Copy)]
pub(crate) struct WorldPlane {
    pub normal: Vec3,
    pub d: f64,
}

impl WorldPlane {
    /// The world plane of a [`Shape::Plane`] at `pose`, as the plane test computes it; `None` for other
    /// shapes and degenerate normals.
    pub(crate) fn of(shape: &Shape, pose: &Iso3) -> Option<WorldPlane> {
        let Shape::Plane { normal, d } = *shape else {
            return None;
        };
        let len = normal.norm();
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let n = pose.rotation * (normal / len);
        Some(WorldPlane {
            normal: n,
            d: d / len + n.dot(&pose.translation.vector),
        })
    }
}

/// Contacts between two shapes at their world poses, normals pointing into the first. At most `max`,
/// appended to `out` (each test writes into it: a contact list per pair would be an allocation).
pub(crate) fn collide(
    sa: &Shape,
    pa: &Iso3,
    sb: &Shape,
    pb: &Iso3,
    max: usize,
    out: &mut Vec<RawContact>,
) {
    use primitives::*;
    let start = out.len();
    // Whether the test took the shapes swapped (its normals point into the second shape then).
    let swapped = match (sa, sb) {
        (Shape::Plane { .. }, Shape::Plane { .. }) => false,
        (_, Shape::Plane { normal, d }) => {
            shape_plane(sa, pa, normal, *d, pb, out);
            false
        }
        (Shape::Plane { normal, d }, _) => {
            shape_plane(sb, pb, normal, *d, pa, out);
            true
        }
        (Shape::Sphere { radius: ra }, Shape::Sphere { radius: rb }) => {
            out.extend(sphere_sphere(
                &pa.translation.vector,
                *ra,
                &pb.translation.vector,
                *rb,
            ));
            false
        }
        (Shape::Sphere { radius }, Shape::Box { half_extents }) => {
            out.extend(sphere_box(
                &pa.translation.vector,
                *radius,
                pb,
                half_extents,
                InsidePoint::Centre,
            ));
            false
        }
        (Shape::Box { half_extents }, Shape::Sphere { radius }) => {
            out.extend(sphere_box(
                &pb.translation.vector,
                *radius,
                pa,
                half_extents,
                InsidePoint::Centre,
            ));
            true
        }
        (
            Shape::Capsule {
                radius,
                half_length,
            },
            Shape::Sphere { radius: rs },
        ) => {
            out.extend(capsule_sphere(
                pa,
                *radius,
                *half_length,
                &pb.translation.vector,
                *rs,
            ));
            false
        }
        (
            Shape::Sphere { radius: rs },
            Shape::Capsule {
                radius,
                half_length,
            },
        ) => {
            out.extend(capsule_sphere(
                pb,
                *radius,
                *half_length,
                &pa.translation.vector,
                *rs,
            ));
            true
        }
        (
            Shape::Capsule {
                radius,
                half_length,
            },
            Shape::Box { half_extents },
        ) => {
            out.extend(capsule_box(pa, *radius, *half_length, pb, half_extents));
            false
        }
        (
            Shape::Box { half_extents },
            Shape::Capsule {
                radius,
                half_length,
            },
        ) => {
            out.extend(capsule_box(pb, *radius, *half_length, pa, half_extents));
            true
        }
        (
            Shape::Capsule {
                radius: r1,
                half_length: h1,
            },
            Shape::Capsule {
                radius: r2,
                half_length: h2,
            },
        ) => {
            out.extend(capsule_capsule(pa, *r1, *h1, pb, *r2, *h2));
            false
        }
        (Shape::Box { half_extents: ea }, Shape::Box { half_extents: eb }) => {
            out.extend(boxes::box_box(pa, ea, pb, eb));
            false
        }
    };
    // The first `max` found (flipping a normal does not depend on which are kept).
    out.truncate(start + max);
    if swapped {
        for c in &mut out[start..] {
            c.normal = -c.normal;
        }
    }
    // Never hand a non-finite contact to the solver.
    let mut i = start;
    while i < out.len() {
        let c = &out[i];
        let ok = c.point.iter().all(|x| x.is_finite())
            && c.normal.iter().all(|x| x.is_finite())
            && c.depth.is_finite();
        if ok {
            i += 1;
        } else {
            out.remove(i);
        }
    }
}

/// Pick at most `max` of `points` (deepest first, then greedily the farthest from those picked), the
/// way ODE keeps a spread-out manifold.
pub(crate) fn reduce(mut points: Vec<RawContact>, max: usize) -> Vec<RawContact> {
    if points.len() <= max {
        return points;
    }
    let mut picked = Vec::with_capacity(max);
    let mut deepest = 0;
    for (i, p) in points.iter().enumerate() {
        if p.depth > points[deepest].depth {
            deepest = i;
        }
    }
    picked.push(points.swap_remove(deepest));
    while picked.len() < max && !points.is_empty() {
        let mut best = 0;
        let mut best_d = -1.0;
        for (i, p) in points.iter().enumerate() {
            let d = picked
                .iter()
                .map(|q: &RawContact| (q.point - p.point).norm_squared())
                .fold(f64::INFINITY, f64::min);
            if d > best_d {
                best_d = d;
                best = i;
            }
        }
        picked.push(points.swap_remove(best));
    }
    picked
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The broad phase's plane prefilter skips a box only where the plane test finds no contact.
    #[test]
    fn plane_prefilter_skips_only_boxes_clear_of_the_plane() {
        let plane = Shape::Plane {
            normal: Vec3::new(0.0, 0.0, 2.0),
            d: 0.0,
        };
        let world_plane = WorldPlane::of(&plane, &Iso3::identity()).unwrap();
        let cube = Shape::Box {
            half_extents: Vec3::new(0.05, 0.05, 0.05),
        };
        for (z, clear) in [(0.2, true), (0.0502, true), (0.05, false), (0.049, false)] {
            let pose = Iso3::translation(1.0, -2.0, z);
            let (lo, hi) = aabb(&cube, &pose).unwrap();
            assert_eq!(plane_clear_of_box(&world_plane, &lo, &hi), clear, "z = {z}");
            let mut out = Vec::new();
            collide(&cube, &pose, &plane, &Iso3::identity(), 4, &mut out);
            if clear {
                assert!(
                    out.is_empty(),
                    "a skipped box must have no contact (z = {z})"
                );
            }
        }
        let nan = Vec3::new(f64::NAN, 0.0, 0.0);
        assert!(!plane_clear_of_box(&world_plane, &nan, &nan));
        assert!(WorldPlane::of(&cube, &Iso3::identity()).is_none());
    }

    /// ODE's `dCollideSphereBox` with the centre inside the box: normal of the nearest face, depth radius
    /// plus the distance to it, point at the sphere's centre; outside, the box's closest point.
    #[test]
    fn sphere_centre_inside_a_box_gives_odes_contact() {
        let cube = Shape::Box {
            half_extents: Vec3::new(0.08, 0.04, 0.01),
        };
        let ball = Shape::Sphere { radius: 0.042 };
        let box_pose = Iso3::translation(1.0, 0.0, 0.5);
        let centre = Vec3::new(1.07, 0.01, 0.502);
        let mut out = Vec::new();
        collide(
            &ball,
            &Iso3::translation(centre.x, centre.y, centre.z),
            &cube,
            &box_pose,
            4,
            &mut out,
        );
        assert_eq!(out.len(), 1);
        // The nearest face is +z (0.008 away; the +x face is 0.01 away).
        let c = &out[0];
        assert!((c.point - centre).norm() < 1e-12, "point {:?}", c.point);
        assert!(
            (c.depth - (0.042 + 0.008)).abs() < 1e-12,
            "depth {}",
            c.depth
        );
        assert!(
            (c.normal.z.abs() - 1.0).abs() < 1e-12,
            "normal {:?}",
            c.normal
        );
        // Outside the box: the box's closest point, depth radius minus distance.
        out.clear();
        collide(
            &ball,
            &Iso3::translation(1.11, 0.0, 0.5),
            &cube,
            &box_pose,
            4,
            &mut out,
        );
        assert_eq!(out.len(), 1);
        assert!((out[0].point - Vec3::new(1.08, 0.0, 0.5)).norm() < 1e-12);
        assert!((out[0].depth - 0.012).abs() < 1e-12);
    }
}
