//! Box-box contacts by the separating-axis test with face clipping (the approach of ODE's `dBoxBox`):
//! a face axis gives up to four points of the incident face clipped to the reference face, an edge axis
//! gives one point between the two closest edges.

use super::{RawContact, reduce};
use crate::{Iso3, Mat3, Vec3};

/// Contacts of box a against box b, normals pointing into a.
pub(crate) fn box_box(pa: &Iso3, ea: &Vec3, pb: &Iso3, eb: &Vec3) -> Vec<RawContact> {
    let ra: Mat3 = *pa.rotation.to_rotation_matrix().matrix();
    let rb: Mat3 = *pb.rotation.to_rotation_matrix().matrix();
    let ca = pa.translation.vector;
    let cb = pb.translation.vector;
    let delta = ca - cb;
    let proj = |r: &Mat3, e: &Vec3, l: &Vec3| -> f64 {
        e.x * r.column(0).dot(l).abs()
            + e.y * r.column(1).dot(l).abs()
            + e.z * r.column(2).dot(l).abs()
    };
    // Best axis: (overlap, normal from b to a, kind) where kind 0..3 face of a, 3..6 face of b, 6.. edges.
    let mut best: Option<(f64, Vec3, usize)> = None;
    let mut consider = |l: Vec3, kind: usize, bias: f64| -> bool {
        let len = l.norm();
        if len < 1e-9 {
            return true;
        }
        let l = l / len;
        let overlap = proj(&ra, ea, &l) + proj(&rb, eb, &l) - l.dot(&delta).abs();
        if overlap < 0.0 {
            return false;
        }
        let n = if l.dot(&delta) >= 0.0 { l } else { -l };
        let score = overlap * bias;
        if best.is_none_or(|(s, _, _)| score < s) {
            best = Some((score, n, kind));
        }
        true
    };
    for i in 0..3 {
        if !consider(ra.column(i).into_owned(), i, 1.0) {
            return Vec::new();
        }
    }
    for i in 0..3 {
        if !consider(rb.column(i).into_owned(), 3 + i, 1.0) {
            return Vec::new();
        }
    }
    for i in 0..3 {
        for j in 0..3 {
            // Edge axes are taken only when clearly better than a face (as ODE prefers faces).
            let l = ra.column(i).cross(&rb.column(j));
            if !consider(l, 6 + 3 * i + j, 1.05) {
                return Vec::new();
            }
        }
    }
    let Some((_, n, kind)) = best else {
        return Vec::new();
    };
    if kind < 6 {
        // Reference face on b (outward normal +n, towards a) or on a (outward normal -n, towards b).
        let points = if kind >= 3 {
            clip_faces(&rb, &cb, eb, &ra, &ca, ea, &n)
        } else {
            clip_faces(&ra, &ca, ea, &rb, &cb, eb, &(-n))
        };
        let contacts = points
            .into_iter()
            .map(|(p, depth)| RawContact {
                point: p,
                normal: n,
                depth,
            })
            .collect();
        reduce(contacts, 4)
    } else {
        let i = (kind - 6) / 3;
        let j = (kind - 6) % 3;
        // The edge of a parallel to its axis i closest to b, and the edge of b closest to a.
        let mut pa_edge = ca;
        for k in 0..3 {
            if k != i {
                let s = if ra.column(k).dot(&n) > 0.0 {
                    -1.0
                } else {
                    1.0
                };
                pa_edge += ra.column(k) * (ea[k] * s);
            }
        }
        let mut pb_edge = cb;
        for k in 0..3 {
            if k != j {
                let s = if rb.column(k).dot(&n) > 0.0 {
                    1.0
                } else {
                    -1.0
                };
                pb_edge += rb.column(k) * (eb[k] * s);
            }
        }
        let da = ra.column(i).into_owned();
        let db = rb.column(j).into_owned();
        // Closest points of the two infinite lines, clamped to the edges.
        let r = pa_edge - pb_edge;
        let b = da.dot(&db);
        let denom = 1.0 - b * b;
        let (mut s, mut t) = (0.0, 0.0);
        if denom > 1e-12 {
            s = (b * db.dot(&r) - da.dot(&r)) / denom;
            t = (db.dot(&r) - b * da.dot(&r)) / denom;
        }
        let s = s.clamp(-ea[i], ea[i]);
        let t = t.clamp(-eb[j], eb[j]);
        let qa = pa_edge + da * s;
        let qb = pb_edge + db * t;
        let depth = (qb - qa).dot(&n).max(0.0);
        vec![RawContact {
            point: 0.5 * (qa + qb),
            normal: n,
            depth,
        }]
    }
}

/// Clip the incident box's face most opposed to `m` against the reference box's face with outward
/// normal `m`; return the clipped points below the reference face with their depths.
fn clip_faces(
    rr: &Mat3,
    cr: &Vec3,
    er: &Vec3,
    ri: &Mat3,
    ci: &Vec3,
    ei: &Vec3,
    m: &Vec3,
) -> Vec<(Vec3, f64)> {
    // Reference face: axis of the reference box most aligned with m.
    let mut ref_axis = 0;
    let mut best = -1.0;
    for k in 0..3 {
        let d = rr.column(k).dot(m).abs();
        if d > best {
            best = d;
            ref_axis = k;
        }
    }
    let ref_sign = if rr.column(ref_axis).dot(m) >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let ref_normal = rr.column(ref_axis) * ref_sign;
    let ref_offset = ref_normal.dot(cr) + er[ref_axis];
    // Incident face: the face of the other box most anti-parallel to the reference normal.
    let mut inc_axis = 0;
    let mut best = -1.0;
    for k in 0..3 {
        let d = ri.column(k).dot(&ref_normal).abs();
        if d > best {
            best = d;
            inc_axis = k;
        }
    }
    let inc_sign = if ri.column(inc_axis).dot(&ref_normal) > 0.0 {
        -1.0
    } else {
        1.0
    };
    let inc_centre = ci + ri.column(inc_axis) * (ei[inc_axis] * inc_sign);
    let (u, v) = ((inc_axis + 1) % 3, (inc_axis + 2) % 3);
    let du = ri.column(u) * ei[u];
    let dv = ri.column(v) * ei[v];
    let mut poly = vec![
        inc_centre + du + dv,
        inc_centre - du + dv,
        inc_centre - du - dv,
        inc_centre + du - dv,
    ];
    // Clip against the four side planes of the reference face.
    for k in 0..3 {
        if k == ref_axis {
            continue;
        }
        let side = rr.column(k).into_owned();
        let c = side.dot(cr);
        for (dir, limit) in [(side, c + er[k]), (-side, -(c - er[k]))] {
            poly = clip_polygon(&poly, &dir, limit);
            if poly.is_empty() {
                return Vec::new();
            }
        }
    }
    poly.into_iter()
        .filter_map(|p| {
            let depth = ref_offset - ref_normal.dot(&p);
            (depth >= 0.0).then_some((p, depth))
        })
        .collect()
}

/// Keep the part of a convex polygon with `dir . p <= limit` (Sutherland-Hodgman).
fn clip_polygon(poly: &[Vec3], dir: &Vec3, limit: f64) -> Vec<Vec3> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let p = poly[i];
        let q = poly[(i + 1) % poly.len()];
        let dp = dir.dot(&p) - limit;
        let dq = dir.dot(&q) - limit;
        if dp <= 0.0 {
            out.push(p);
        }
        if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
            let t = dp / (dp - dq);
            out.push(p + (q - p) * t);
        }
    }
    out
}
