//! Primitive contact tests: shape-plane, sphere-sphere, sphere-box, capsule-sphere, capsule-capsule and
//! capsule-box. Normals point into the first shape.

use super::RawContact;
use crate::{Iso3, Shape, Vec3};

/// Contacts of any bounded shape with the half-space `n . p <= d` (plane pose `plane_pose` applied),
/// appended to `out`.
pub(crate) fn shape_plane(
    shape: &Shape,
    pose: &Iso3,
    normal: &Vec3,
    d: f64,
    plane_pose: &Iso3,
    out: &mut Vec<RawContact>,
) {
    let len = normal.norm();
    if len.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return;
    }
    // The plane in world coordinates.
    let n = plane_pose.rotation * (normal / len);
    let d = d / len + n.dot(&plane_pose.translation.vector);
    match *shape {
        Shape::Plane { .. } => {}
        Shape::Sphere { radius } => {
            let c = pose.translation.vector;
            let depth = d - n.dot(&c) + radius;
            if depth >= 0.0 {
                out.push(RawContact {
                    point: c - n * radius,
                    normal: n,
                    depth,
                });
            }
        }
        Shape::Box { half_extents } => {
            // ODE's dCollideBoxPlane: the deepest corner, then the corners reached from it along the
            // side with the smallest projection on the normal, along the next smallest, and along both:
            // the four corners of the face turned most towards the plane, never the far face (a box
            // deeper than its thickness still gets the bottom face only). Depths fall in that order, so
            // the points with negative depth are dropped.
            let r = pose.rotation.to_rotation_matrix();
            let c = pose.translation.vector;
            let axes = [r * Vec3::x(), r * Vec3::y(), r * Vec3::z()];
            let a: [f64; 3] = std::array::from_fn(|i| 2.0 * half_extents[i] * n.dot(&axes[i]));
            let b: [f64; 3] = a.map(f64::abs);
            let mut deepest = c;
            for i in 0..3 {
                let step = axes[i] * half_extents[i];
                deepest += if a[i] > 0.0 { -step } else { step };
            }
            let depth = d - n.dot(&c) + 0.5 * (b[0] + b[1] + b[2]);
            if depth >= 0.0 {
                // Sides sorted by projected length (stable: ties keep axis order).
                let mut order = [0usize, 1, 2];
                order.sort_by(|&i, &j| b[i].total_cmp(&b[j]));
                let along = |i: usize| -> Vec3 {
                    let side = axes[i] * (2.0 * half_extents[i]);
                    if a[i] > 0.0 { side } else { -side }
                };
                let (s1, s2) = (order[0], order[1]);
                let candidates = [
                    (deepest, depth),
                    (deepest + along(s1), depth - b[s1]),
                    (deepest + along(s2), depth - b[s2]),
                    (deepest + along(s1) + along(s2), depth - b[s1] - b[s2]),
                ];
                for (point, depth) in candidates {
                    if depth >= 0.0 {
                        out.push(RawContact {
                            point,
                            normal: n,
                            depth,
                        });
                    }
                }
            }
        }
        Shape::Capsule {
            radius,
            half_length,
        } => {
            let axis = pose.rotation * Vec3::z();
            let c = pose.translation.vector;
            for end in [c + axis * half_length, c - axis * half_length] {
                let depth = d - n.dot(&end) + radius;
                if depth >= 0.0 {
                    out.push(RawContact {
                        point: end - n * radius,
                        normal: n,
                        depth,
                    });
                }
            }
        }
    }
}

/// Sphere a against sphere b.
pub(crate) fn sphere_sphere(ca: &Vec3, ra: f64, cb: &Vec3, rb: f64) -> Option<RawContact> {
    let delta = ca - cb;
    let dist = delta.norm();
    let depth = ra + rb - dist;
    if depth < 0.0 {
        return None;
    }
    let n = if dist > 1e-12 {
        delta / dist
    } else {
        Vec3::z()
    };
    Some(RawContact {
        point: cb + n * (rb - 0.5 * depth),
        normal: n,
        depth,
    })
}

/// Where a sphere-box contact lies when the sphere's centre is inside the box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum InsidePoint {
    /// At the sphere's centre, as ODE 0.16's `dCollideSphereBox` puts it (the sphere-box pair).
    Centre,
    /// On the nearest face (the capsule-box test, which samples the capsule's segment with spheres).
    Face,
}

/// Sphere (centre `c`, radius `r`) against a box at `pose` with half extents `e`.
///
/// Like ODE's `dCollideSphereBox`: outside the box the point is the box's point closest to the centre; with
/// the centre inside (a fast foot can take the ball's centre past the face in one 0.02 s step) the normal is
/// the nearest face's, pointing away from the box centre (`-` on a tie at the centre plane, ODE's `t > 0`
/// test), the depth is the radius plus the centre's distance to that face, and the point is chosen by
/// `inside`.
pub(crate) fn sphere_box(
    c: &Vec3,
    r: f64,
    pose: &Iso3,
    e: &Vec3,
    inside: InsidePoint,
) -> Option<RawContact> {
    let local = pose.inverse_transform_vector(&(c - pose.translation.vector));
    let clamped = Vec3::new(
        local.x.clamp(-e.x, e.x),
        local.y.clamp(-e.y, e.y),
        local.z.clamp(-e.z, e.z),
    );
    let outside = clamped != local;
    if outside {
        let delta = local - clamped;
        let dist = delta.norm();
        if dist > r {
            return None;
        }
        let n_local = if dist > 1e-12 {
            delta / dist
        } else {
            Vec3::z()
        };
        Some(RawContact {
            point: pose.transform_point(&clamped.into()).coords,
            normal: pose.rotation * n_local,
            depth: r - dist,
        })
    } else {
        // Centre inside: push out through the nearest face.
        let gaps = [
            e.x - local.x.abs(),
            e.y - local.y.abs(),
            e.z - local.z.abs(),
        ];
        let mut axis = 0;
        for i in 1..3 {
            if gaps[i] < gaps[axis] {
                axis = i;
            }
        }
        let mut n_local = Vec3::zeros();
        let sign = match inside {
            InsidePoint::Centre if local[axis] > 0.0 => 1.0,
            InsidePoint::Centre => -1.0,
            InsidePoint::Face if local[axis] >= 0.0 => 1.0,
            InsidePoint::Face => -1.0,
        };
        n_local[axis] = sign;
        let point = match inside {
            // ODE: "contact position = sphere center". The friction rows then act through the ball's
            // centre and give it no spin; the foot's lever arm reaches the centre.
            InsidePoint::Centre => *c,
            InsidePoint::Face => {
                let mut on_face = local;
                on_face[axis] = e[axis] * sign;
                pose.transform_point(&on_face.into()).coords
            }
        };
        Some(RawContact {
            point,
            normal: pose.rotation * n_local,
            depth: r + gaps[axis],
        })
    }
}

/// The segment of a capsule (end points) at `pose`.
fn segment(pose: &Iso3, half_length: f64) -> (Vec3, Vec3) {
    let axis = pose.rotation * Vec3::z();
    let c = pose.translation.vector;
    (c - axis * half_length, c + axis * half_length)
}

/// Parameter in [0, 1] of the point of segment p0-p1 closest to `q`.
fn closest_on_segment(p0: &Vec3, p1: &Vec3, q: &Vec3) -> f64 {
    let d = p1 - p0;
    let dd = d.norm_squared();
    if dd <= 1e-24 {
        return 0.0;
    }
    ((q - p0).dot(&d) / dd).clamp(0.0, 1.0)
}

/// Capsule a against a sphere.
pub(crate) fn capsule_sphere(
    pose: &Iso3,
    radius: f64,
    half_length: f64,
    c: &Vec3,
    rs: f64,
) -> Option<RawContact> {
    let (p0, p1) = segment(pose, half_length);
    let t = closest_on_segment(&p0, &p1, c);
    sphere_sphere(&(p0 + (p1 - p0) * t), radius, c, rs)
}

/// Closest points (parameters s, t in [0, 1]) of two segments.
fn closest_segments(p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3) -> (f64, f64) {
    let d1 = p1 - p0;
    let d2 = q1 - q0;
    let r = p0 - q0;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    if a <= 1e-24 && e <= 1e-24 {
        return (0.0, 0.0);
    }
    if a <= 1e-24 {
        return (0.0, (f / e).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if e <= 1e-24 {
        return ((-c / a).clamp(0.0, 1.0), 0.0);
    }
    let b = d1.dot(&d2);
    let denom = a * e - b * b;
    let mut s = if denom > 1e-18 {
        ((b * f - c * e) / denom).clamp(0.0, 1.0)
    } else {
        0.5
    };
    let mut t = (b * s + f) / e;
    if t < 0.0 {
        t = 0.0;
        s = (-c / a).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((b - c) / a).clamp(0.0, 1.0);
    }
    (s, t)
}

/// Capsule a against capsule b.
pub(crate) fn capsule_capsule(
    pa: &Iso3,
    ra: f64,
    ha: f64,
    pb: &Iso3,
    rb: f64,
    hb: f64,
) -> Option<RawContact> {
    let (a0, a1) = segment(pa, ha);
    let (b0, b1) = segment(pb, hb);
    let (s, t) = closest_segments(&a0, &a1, &b0, &b1);
    sphere_sphere(&(a0 + (a1 - a0) * s), ra, &(b0 + (b1 - b0) * t), rb)
}

/// Distance from `q` to the box at `pose` (0 inside).
fn box_distance(q: &Vec3, pose: &Iso3, e: &Vec3) -> f64 {
    let local = pose.inverse_transform_vector(&(q - pose.translation.vector));
    let out = Vec3::new(
        (local.x.abs() - e.x).max(0.0),
        (local.y.abs() - e.y).max(0.0),
        (local.z.abs() - e.z).max(0.0),
    );
    let inside = (local.x.abs() - e.x)
        .max(local.y.abs() - e.y)
        .max(local.z.abs() - e.z);
    if inside < 0.0 { inside } else { out.norm() }
}

/// Capsule a against a box: the deepest point of the segment, plus the end caps when they touch too
/// (so a capsule lying on a face gets two contacts, as in ODE).
pub(crate) fn capsule_box(
    pose: &Iso3,
    radius: f64,
    half_length: f64,
    bpose: &Iso3,
    e: &Vec3,
) -> Vec<RawContact> {
    let (p0, p1) = segment(pose, half_length);
    let at = |t: f64| p0 + (p1 - p0) * t;
    // The signed distance is convex along the segment: golden-section search for its minimum.
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let g = 0.618_033_988_749_894_9;
    let mut x1 = hi - g * (hi - lo);
    let mut x2 = lo + g * (hi - lo);
    let mut f1 = box_distance(&at(x1), bpose, e);
    let mut f2 = box_distance(&at(x2), bpose, e);
    for _ in 0..40 {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = box_distance(&at(x1), bpose, e);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = box_distance(&at(x2), bpose, e);
        }
    }
    let mut t_best = 0.5 * (lo + hi);
    for t in [0.0, 1.0] {
        if box_distance(&at(t), bpose, e) < box_distance(&at(t_best), bpose, e) {
            t_best = t;
        }
    }
    let mut out = Vec::new();
    if let Some(c) = sphere_box(&at(t_best), radius, bpose, e, InsidePoint::Face) {
        out.push(c);
    }
    for t in [0.0, 1.0] {
        if (t - t_best).abs() > 0.1
            && let Some(c) = sphere_box(&at(t), radius, bpose, e, InsidePoint::Face)
        {
            out.push(c);
        }
    }
    out
}
