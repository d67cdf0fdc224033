//! The elimination layout of a tree island: the tree form check, the joint tree from the root, and
//! the contacts as leaves, kept per island shape (a robot's and the ball's come back every step).

use super::{STASHED_LAYOUTS, TreeSolver};
use crate::Vec3;
use crate::solver::ConstraintNode;

/// One joint of the tree with its child and parent body.
#[derive(Debug, Clone, Copy)]
pub(super) struct Edge {
    /// Constraint node index.
    pub(super) node: usize,
    /// The body eliminated into the joint (island-local).
    pub(super) child: usize,
    /// The other body, `None` for the static world.
    pub(super) parent: Option<usize>,
    /// +1 if the child is the node's body a, -1 if it is body b.
    pub(super) sigma: f64,
    /// `S` of the child side, a cross product: `S_child v = s_child x v` (the child's centre of mass
    /// minus the anchor). It is the child's reference shift: the elimination describes the child's
    /// motion at this joint's anchor, where `S_child` vanishes.
    pub(super) s_child: Vec3,
    /// `S` of the parent side likewise, about the parent's reference point (its own joint's anchor,
    /// or its centre of mass at the root): `T v = t x v`, so that `J_child^-1 J_parent` is
    /// `-[[I, T], [0, I]]` in reference coordinates. Set by `Layout::set_reference_shifts`.
    pub(super) t: Vec3,
    /// `S_parent` about the parent's centre of mass (what `t` is made from).
    s_parent: Vec3,
}

/// The elimination layout of one island shape.
#[derive(Debug, Clone, Default)]
pub(super) struct Layout {
    /// The joint tree this layout is for (body count; per joint node: its index and bodies); empty if
    /// the last shape seen did not have the tree form. The contacts are not part of it: `leaves` is
    /// collected anew on every `prepare`.
    pub(super) key: Vec<(usize, usize, usize)>,
    pub(super) edges: Vec<Edge>,
    /// Bodies in breadth-first order from the root (parents before children).
    pub(super) order: Vec<usize>,
    /// Per body: its edge towards the root, or `usize::MAX` for the root.
    pub(super) parent_edge: Vec<usize>,
    /// Nodes that are leaves on one body (contacts with the static world).
    pub(super) leaves: Vec<usize>,
    /// True when the world is the root (a joint to the static world).
    pub(super) world_root: bool,
}

impl Layout {
    /// The reference shift of body `k` (its centre of mass minus its reference point): its parent
    /// joint's `s_child`, zero for a root body without one.
    pub(super) fn reference_shift(&self, k: usize) -> Vec3 {
        match self.parent_edge[k] {
            usize::MAX => Vec3::zeros(),
            e => self.edges[e].s_child,
        }
    }

    /// Every edge's `t`: its parent side's `S` about the parent's reference point.
    fn set_reference_shifts(&mut self) {
        for e in 0..self.edges.len() {
            let edge = self.edges[e];
            let parent_shift = edge
                .parent
                .map_or(Vec3::zeros(), |p| self.reference_shift(p));
            self.edges[e].t = edge.s_parent - parent_shift;
        }
    }
}

/// The vector `s` of the anchor rows' angular block `S = [s]x` (`S v = s x v`; rows 0..3, columns
/// 3..6 of a joint Jacobian), or `None` if the block is not skew-symmetric.
fn skew_vector(j: &nalgebra::Matrix6<f64>) -> Option<Vec3> {
    let m = |r: usize, c: usize| j[(r, c + 3)];
    let skew = m(0, 0) == 0.0
        && m(1, 1) == 0.0
        && m(2, 2) == 0.0
        && m(0, 1) == -m(1, 0)
        && m(0, 2) == -m(2, 0)
        && m(1, 2) == -m(2, 1);
    skew.then(|| Vec3::new(m(2, 1), m(0, 2), m(1, 0)))
}

impl TreeSolver {
    /// Check that the island has the tree form this solver handles and lay out the elimination.
    /// Joint nodes are those with `rigid` set.
    pub fn prepare(&mut self, nb: usize, nodes: &[ConstraintNode]) -> bool {
        self.last_valid = false;
        // The anchor rows' CFM is either positive (softened exactly) or zero (hard) on all three rows.
        for n in nodes.iter().filter(|n| n.rigid) {
            let c = &n.cfm;
            // (For a positive number, finite is below infinity: two comparisons where `is_finite`
            // takes integer work.)
            let inf = f64::INFINITY;
            let soft =
                c[0] > 0.0 && c[1] > 0.0 && c[2] > 0.0 && c[0] < inf && c[1] < inf && c[2] < inf;
            let hard = c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0;
            // Each angular row is softened on its own (a rank-one update), so any CFM >= 0 will do.
            let angular = c[3] >= 0.0 && c[4] >= 0.0 && c[5] >= 0.0 && c[3] + c[4] + c[5] < inf;
            if n.len != 6 || !(soft || hard) || !angular {
                return false;
            }
        }
        // The joint tree's shape: the contacts (leaves) change from step to step while the joints
        // stay. The same islands (a robot's, the ball's) come back every step: compare the layouts'
        // keys with the nodes directly before building a key.
        if Self::same_tree(&self.layout.key, nb, nodes) {
            return self.refresh_layout(nodes);
        }
        if let Some(hit) = self
            .stash
            .iter()
            .position(|l| Self::same_tree(&l.key, nb, nodes))
        {
            // The current layout goes where the hit was, kept for when its island comes back.
            std::mem::swap(&mut self.layout, &mut self.stash[hit]);
            return self.refresh_layout(nodes);
        }
        if !self.layout.key.is_empty() {
            // Keep the current layout for when its island comes back.
            let evicted = if self.stash.len() < STASHED_LAYOUTS {
                self.stash.push(Layout::default());
                self.stash.len() - 1
            } else {
                self.stash_next = (self.stash_next + 1) % STASHED_LAYOUTS;
                self.stash_next
            };
            std::mem::swap(&mut self.layout, &mut self.stash[evicted]);
        }
        self.layout.key.clear();
        if !self.build_layout(nb, nodes) {
            return false;
        }
        self.layout.key.push((nb, usize::MAX, usize::MAX));
        self.layout.key.extend(
            nodes
                .iter()
                .enumerate()
                .filter(|(_, n)| n.rigid)
                .map(|(ci, n)| (ci, n.a, n.b.unwrap_or(usize::MAX))),
        );
        true
    }

    /// Whether `key` is the key of this island's joint tree: its body count, then per joint node its
    /// index and bodies.
    fn same_tree(key: &[(usize, usize, usize)], nb: usize, nodes: &[ConstraintNode]) -> bool {
        if key.first() != Some(&(nb, usize::MAX, usize::MAX)) {
            return false;
        }
        let mut k = 1;
        for (ci, n) in nodes.iter().enumerate() {
            if !n.rigid {
                continue;
            }
            if key.get(k) != Some(&(ci, n.a, n.b.unwrap_or(usize::MAX))) {
                return false;
            }
            k += 1;
        }
        k == key.len()
    }

    /// Same joint tree as the current layout: only the joints' geometry and the contacts changed.
    fn refresh_layout(&mut self, nodes: &[ConstraintNode]) -> bool {
        if !Self::collect_leaves(nodes, &mut self.layout.leaves) {
            self.layout.leaves.clear();
            return false;
        }
        // Breadth-first: a parent's edge is refreshed before its children's, whose `t` reads the
        // parent's reference shift.
        let layout = &mut self.layout;
        for e in 0..layout.edges.len() {
            let edge = layout.edges[e];
            let Some(fresh) = Self::edge(&nodes[edge.node], edge.node, edge.child, edge.parent)
            else {
                return false;
            };
            layout.edges[e] = fresh;
            let parent_shift = edge
                .parent
                .map_or(Vec3::zeros(), |p| layout.reference_shift(p));
            layout.edges[e].t = fresh.s_parent - parent_shift;
        }
        true
    }

    /// `prepare` for a new island shape: check the tree form and lay out the elimination.
    fn build_layout(&mut self, nb: usize, nodes: &[ConstraintNode]) -> bool {
        self.layout.edges.clear();
        if !Self::collect_leaves(nodes, &mut self.layout.leaves) {
            return false;
        }
        let mut world_joints = 0;
        let mut body_joints = 0;
        for node in nodes.iter().filter(|n| n.rigid) {
            if node.len != 6 {
                return false;
            }
            match node.b {
                Some(b) if b != node.a => body_joints += 1,
                Some(_) => return false,
                None => world_joints += 1,
            }
        }
        if nb == 0 || world_joints > 1 || body_joints + 1 != nb {
            return false;
        }
        // Incident joint nodes per body (counting sort, node order kept).
        self.incident_start.clear();
        self.incident_start.resize(nb + 1, 0);
        for node in nodes.iter().filter(|n| n.rigid) {
            self.incident_start[node.a + 1] += 1;
            if let Some(b) = node.b {
                self.incident_start[b + 1] += 1;
            }
        }
        for k in 0..nb {
            self.incident_start[k + 1] += self.incident_start[k];
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.incident_start[..nb]);
        self.incident.clear();
        self.incident.resize(self.incident_start[nb], 0);
        for (ci, node) in nodes.iter().enumerate().filter(|(_, n)| n.rigid) {
            self.incident[self.fill[node.a]] = ci;
            self.fill[node.a] += 1;
            if let Some(b) = node.b {
                self.incident[self.fill[b]] = ci;
                self.fill[b] += 1;
            }
        }
        // Root: the body joined to the world, else the first body.
        self.layout.parent_edge.clear();
        self.layout.parent_edge.resize(nb, usize::MAX);
        self.layout.order.clear();
        let world_joint = nodes.iter().position(|n| n.rigid && n.b.is_none());
        self.layout.world_root = world_joint.is_some();
        let root = match world_joint {
            Some(ci) => {
                let node = &nodes[ci];
                self.layout.parent_edge[node.a] = self.layout.edges.len();
                let Some(edge) = Self::edge(node, ci, node.a, None) else {
                    return false;
                };
                self.layout.edges.push(edge);
                node.a
            }
            None => 0,
        };
        let mut visited = std::mem::take(&mut self.fill);
        visited.clear();
        visited.resize(nb, 0);
        visited[root] = 1;
        self.layout.order.push(root);
        let mut head = 0;
        while head < self.layout.order.len() {
            let k = self.layout.order[head];
            head += 1;
            for x in self.incident_start[k]..self.incident_start[k + 1] {
                let ci = self.incident[x];
                let node = &nodes[ci];
                let Some(nbody) = node.b else {
                    continue;
                };
                let other = if node.a == k { nbody } else { node.a };
                if visited[other] != 0 {
                    continue;
                }
                visited[other] = 1;
                self.layout.parent_edge[other] = self.layout.edges.len();
                let Some(edge) = Self::edge(node, ci, other, Some(k)) else {
                    self.fill = visited;
                    return false;
                };
                self.layout.edges.push(edge);
                self.layout.order.push(other);
            }
        }
        self.fill = visited;
        // With nb - 1 body joints, reaching every body means the joints form a spanning tree.
        if self.layout.order.len() != nb {
            return false;
        }
        self.layout.set_reference_shifts();
        true
    }

    /// The contact nodes as leaves: each on one body and the static world, all its rows acting at
    /// one point (`point_a`), with a positive CFM on every row (false otherwise).
    fn collect_leaves(nodes: &[ConstraintNode], leaves: &mut Vec<usize>) -> bool {
        leaves.clear();
        for (ci, node) in nodes.iter().enumerate().filter(|(_, n)| !n.rigid) {
            let on_one_point = node.point_a.is_some();
            if node.b.is_some()
                || !on_one_point
                || !node.cfm[..node.len.min(6)].iter().all(|&c| c > 0.0)
            {
                return false;
            }
            leaves.push(ci);
        }
        true
    }

    /// The edge of joint node `ci`, or `None` if its anchor rows' angular blocks are not cross
    /// products (`S v = s x v`, a skew-symmetric `S`; every hinge and fixed joint has them).
    fn edge(node: &ConstraintNode, ci: usize, child: usize, parent: Option<usize>) -> Option<Edge> {
        let s_a = skew_vector(&node.ja)?;
        let s_b = -skew_vector(&node.jb)?;
        let (sigma, s_child, s_parent) = if child == node.a {
            (1.0, s_a, s_b)
        } else {
            (-1.0, s_b, s_a)
        };
        Some(Edge {
            node: ci,
            child,
            parent,
            sigma,
            s_child,
            t: Vec3::zeros(),
            s_parent,
        })
    }
}
