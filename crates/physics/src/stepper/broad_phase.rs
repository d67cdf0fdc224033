//! Broad phase: the geom pairs worth a narrow-phase test (filters, then overlapping bounding boxes).

use super::Stepper;
use crate::collision;
use crate::model::Model;
use crate::state::State;

/// Whether geoms `i` and `j` may touch: both enabled, not static both, not on one body, not in one
/// group, ODE's category and collide bits, not joined by a joint, not two sleeping bodies.
fn may_collide(model: &Model, state: &State, i: usize, j: usize) -> bool {
    if !state.geom_enabled[i] || !state.geom_enabled[j] {
        return false;
    }
    let (da, db) = (&model.geoms[i], &model.geoms[j]);
    if da.body.is_none() && db.body.is_none() {
        return false;
    }
    if da.body.is_some() && da.body == db.body {
        return false;
    }
    if da.group != crate::CollisionGroup::NONE && da.group == db.group {
        return false;
    }
    // ODE's test: skip only if neither category meets the other's collide bits.
    if da.category_bits & db.collide_bits == 0 && db.category_bits & da.collide_bits == 0 {
        return false;
    }
    if let (Some(a), Some(b)) = (da.body, db.body) {
        if model.connected[a.index()]
            .binary_search(&(b.index() as u32))
            .is_ok()
        {
            return false;
        }
        // Two sleeping bodies need no contact (ODE skips pairs of disabled bodies).
        if !state.bodies[a.index()].enabled && !state.bodies[b.index()].enabled {
            return false;
        }
    }
    true
}

impl Stepper {
    /// Geom pairs that pass the filters and whose bounding boxes overlap, sorted by (a, b) so the
    /// contact order does not depend on the broad phase. Sort-and-sweep along x for bounded geoms;
    /// unbounded ones (planes) are paired with every bounded geom.
    pub(super) fn candidate_pairs(&mut self, model: &Model, state: &State) -> Vec<(usize, usize)> {
        let mut pairs = std::mem::take(&mut self.pairs);
        pairs.clear();
        let mut boxes = std::mem::take(&mut self.boxes);
        let mut unbounded = std::mem::take(&mut self.unbounded);
        let geoms = &model.geoms;
        let poses = &state.geom_poses;
        if self.boxes_for_geoms == Some(model.geoms_id) {
            // Same geoms as last step: refresh the boxes in last step's order.
            for (lo, hi, i) in boxes.iter_mut() {
                if let Some((l, h)) = collision::aabb(&geoms[*i].shape, &poses[*i]) {
                    (*lo, *hi) = (l, h);
                }
            }
        } else {
            boxes.clear();
            unbounded.clear();
            for (i, (g, pose)) in geoms.iter().zip(poses).enumerate() {
                match collision::aabb(&g.shape, pose) {
                    Some((lo, hi)) => boxes.push((lo, hi, i)),
                    None => unbounded.push(i),
                }
            }
            self.boxes_for_geoms = Some(model.geoms_id);
        }
        // Sweep along the horizontal axis with the larger spread (robots standing in a row share x),
        // both spreads taken in one pass.
        let (mut lo_x, mut hi_x) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut lo_y, mut hi_y) = (f64::INFINITY, f64::NEG_INFINITY);
        for b in boxes.iter() {
            lo_x = lo_x.min(b.0.x);
            hi_x = hi_x.max(b.0.x);
            lo_y = lo_y.min(b.0.y);
            hi_y = hi_y.max(b.0.y);
        }
        let axis = if hi_y - lo_y > hi_x - lo_x { 1 } else { 0 };
        let (o1, o2) = if axis == 0 { (1, 2) } else { (0, 2) };
        // Sorted by (low end, geom index), a total order, so the result does not depend on the order
        // the boxes come in; they come in last step's order, so an insertion sort has little to do.
        insertion_sort_by(&mut boxes, |a, b| {
            a.0[axis].total_cmp(&b.0[axis]).then(a.2.cmp(&b.2))
        });
        for (k, &(lo_a, hi_a, ia)) in boxes.iter().enumerate() {
            for &(lo_b, hi_b, ib) in &boxes[k + 1..] {
                if lo_b[axis] > hi_a[axis] {
                    break;
                }
                if lo_a[o1] > hi_b[o1]
                    || lo_b[o1] > hi_a[o1]
                    || lo_a[o2] > hi_b[o2]
                    || lo_b[o2] > hi_a[o2]
                {
                    continue;
                }
                let (i, j) = if ia < ib { (ia, ib) } else { (ib, ia) };
                if may_collide(model, state, i, j) {
                    pairs.push((i, j));
                }
            }
        }
        for &u in &unbounded {
            let plane = collision::WorldPlane::of(&geoms[u].shape, &poses[u]);
            for &(lo, hi, ib) in &boxes {
                if plane.is_some_and(|p| collision::plane_clear_of_box(&p, &lo, &hi)) {
                    continue;
                }
                let (i, j) = if u < ib { (u, ib) } else { (ib, u) };
                if may_collide(model, state, i, j) {
                    pairs.push((i, j));
                }
            }
        }
        pairs.sort_unstable();
        self.boxes = boxes;
        self.unbounded = unbounded;
        pairs
    }
}

/// Sort `v` by `cmp` with an insertion sort: linear time on nearly sorted input (the broad phase's
/// boxes in last step's order).
fn insertion_sort_by<T: Copy>(v: &mut [T], mut cmp: impl FnMut(&T, &T) -> std::cmp::Ordering) {
    for k in 1..v.len() {
        // In place already (the common case): nothing to move.
        if cmp(&v[k - 1], &v[k]) != std::cmp::Ordering::Greater {
            continue;
        }
        let x = v[k];
        let mut at = k;
        while at > 0 && cmp(&v[at - 1], &x) == std::cmp::Ordering::Greater {
            v[at] = v[at - 1];
            at -= 1;
        }
        v[at] = x;
    }
}
