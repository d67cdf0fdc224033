//! Row assembly: the constraint nodes of one island's joints and contacts, and their warm starts.

use super::islands::Island;
use crate::collision::Contact;
use crate::joint::{JointKind, plane_space};
use crate::model::Model;
use crate::solver::{ConstraintNode, Row, RowState};
use crate::state::{ContactKey, State};
use crate::{Mat3, SurfaceParams, Vec3};

/// What a constraint node stands for, to route its forces back.
#[derive(Debug, Clone, Copy)]
pub(super) enum NodeOrigin {
    Joint(usize),
    /// Contact index, and whether the node's body a is the contact's geom a's body.
    Contact(usize, bool),
}

/// The island's nodes as the solver takes them, with where each came from.
pub(super) struct Assembly<'a> {
    /// Reused node buffer; the first `used` nodes are this island's.
    pub nodes: &'a mut Vec<ConstraintNode>,
    pub origins: &'a mut Vec<NodeOrigin>,
    /// Per island body: the torque of motors pushing away from a stop.
    pub extra_torque: &'a mut Vec<Vec3>,
}

/// Fill the constraint nodes of the island's joints, then of its contacts (in that order, each in
/// index order), given each island body's rotation matrix `rots`. Returns the number of nodes used.
pub(super) fn assemble(
    model: &Model,
    state: &State,
    island: &Island,
    surfaces: &[SurfaceParams],
    rots: &[Mat3],
    fps: f64,
    out: Assembly,
) -> usize {
    let erp = model.params.erp;
    let cfm = model.params.cfm;
    let Assembly {
        nodes,
        origins,
        extra_torque,
    } = out;
    let local = island.local;
    // Nodes are reused in place (a node is 800 bytes; clearing and pushing would zero each anew).
    let mut used = 0;
    origins.clear();
    extra_torque.clear();
    extra_torque.resize(island.bodies.len(), Vec3::zeros());
    for &ji in island.joints {
        let joint = &model.joints[ji];
        let a = &state.bodies[joint.body_a];
        let b = joint.body_b.map(|b| &state.bodies[b]);
        let node = next_node(
            nodes,
            &mut used,
            local[joint.body_a],
            joint.body_b.map(|b| local[b]),
        );
        node.rigid = true;
        match &joint.kind {
            JointKind::Hinge(hinge) => {
                let angle = state.hinge_angles[ji];
                let velocity = state.motor_velocities[ji];
                let rot_a = &rots[local[joint.body_a]];
                let b = b.map(|b| (b, &rots[local[joint.body_b.unwrap_or(0)]]));
                if let Some(t) = hinge.rows(velocity, a, rot_a, b, angle, fps, erp, cfm, node) {
                    extra_torque[local[joint.body_a]] += t;
                    if let Some(bb) = joint.body_b {
                        extra_torque[local[bb]] -= t;
                    }
                }
            }
            JointKind::Fixed(fixed) => fixed.rows(a, b, fps, erp, cfm, node),
        }
        node.finish();
        origins.push(NodeOrigin::Joint(ji));
    }
    for &ci in island.contacts {
        let c = &state.contacts[ci];
        let (ba, bb) = island.contact_bodies[ci];
        // Body a of the node must be dynamic; flip the normal if geom a is static.
        let (na, nbody, normal, a_is_geom_a) = match (ba, bb) {
            (Some(a), b) => (a, b, c.normal, true),
            (None, Some(b)) => (b, None, -c.normal, false),
            (None, None) => continue,
        };
        let surface = &surfaces[ci];
        let node = next_node(nodes, &mut used, local[na], nbody.map(|b| local[b]));
        contact_rows(model, state, c, surface, na, nbody, &normal, fps, node);
        origins.push(NodeOrigin::Contact(ci, a_is_geom_a));
    }
    used
}

/// Each node's first guess of its rows' states: a joint's from the last step, a contact's from the
/// last step's contact with the same key, else all free.
pub(super) fn warm_starts(
    state: &State,
    keys: &[ContactKey],
    origins: &[NodeOrigin],
    states: &mut Vec<[RowState; 6]>,
) {
    states.clear();
    let last = &state.contact_states;
    // The island's contacts come in index order, whose keys increase (pairs in order, then the
    // index within the pair), and the last step's states are sorted by key: one merge walk finds
    // them. A key below the last one (never, but cheap to allow) starts the walk over.
    let mut at = 0;
    let mut prev = None;
    for o in origins.iter() {
        states.push(match *o {
            NodeOrigin::Joint(ji) => state.joint_states[ji],
            NodeOrigin::Contact(ci, _) => {
                let key = keys[ci];
                if prev.is_some_and(|p| key < p) {
                    at = 0;
                }
                prev = Some(key);
                while at < last.len() && last[at].0 < key {
                    at += 1;
                }
                match last.get(at) {
                    Some(&(k, s)) if k == key => s,
                    _ => [RowState::Free; 6],
                }
            }
        });
    }
}

/// The next constraint node of the island's buffer: a used one made ready in place, or a new one.
fn next_node<'a>(
    nodes: &'a mut Vec<ConstraintNode>,
    used: &mut usize,
    a: usize,
    b: Option<usize>,
) -> &'a mut ConstraintNode {
    if *used < nodes.len() {
        nodes[*used].reuse(a, b);
    } else {
        nodes.push(ConstraintNode::new(a, b));
    }
    *used += 1;
    &mut nodes[*used - 1]
}

/// A contact's three rows on body `a` (dynamic) and `b`: the normal row (soft ERP/CFM, the
/// surface layer, bounce) and two friction rows bounded by `mu` with the slip as CFM (the node's
/// rows set whole, padding rows included).
#[allow(clippy::too_many_arguments)]
fn contact_rows(
    model: &Model,
    state: &State,
    c: &Contact,
    surface: &SurfaceParams,
    a: usize,
    b: Option<usize>,
    normal: &Vec3,
    fps: f64,
    node: &mut ConstraintNode,
) {
    let ba = &state.bodies[a];
    let bb = b.map(|b| &state.bodies[b]);
    let p = c.point.coords;
    let ra = p - ba.pos;
    let rb = bb.map(|x| p - x.pos);
    let make = |dir: &Vec3, cfm: f64| -> Row {
        let mut row = Row::equality(cfm);
        row.set_a(dir, &ra.cross(dir));
        if let Some(rb) = &rb {
            row.set_b(&-dir, &-rb.cross(dir));
        }
        row
    };
    let world_cfm = model.params.cfm;
    let erp = surface.soft_erp.unwrap_or(model.params.erp);
    let mut n_row = make(normal, surface.soft_cfm.unwrap_or(world_cfm));
    n_row.lo = 0.0;
    n_row.hi = f64::INFINITY;
    let depth = (c.depth - model.params.contact_surface_layer).max(0.0);
    n_row.c = fps * erp * depth;
    if let Some((bounce, bounce_vel)) = surface.bounce {
        // Approach speed along the normal at the start of the step.
        let mut outgoing = normal.dot(&(ba.lin_vel + ba.ang_vel.cross(&ra)));
        if let (Some(bb), Some(rb)) = (bb, &rb) {
            outgoing -= normal.dot(&(bb.lin_vel + bb.ang_vel.cross(rb)));
        }
        if bounce_vel >= 0.0 && -outgoing > bounce_vel {
            n_row.c = n_row.c.max(-bounce * outgoing);
        }
    }
    let (t1, t2) = plane_space(normal);
    let slip = surface.slip.unwrap_or(world_cfm);
    let mu = surface.mu.max(0.0);
    let friction = |t: &Vec3| {
        let mut row = make(t, slip);
        row.lo = -mu;
        row.hi = mu;
        row
    };
    node.set_rows(&[n_row, friction(&t1), friction(&t2)]);
    node.point_a = Some(ra);
}
