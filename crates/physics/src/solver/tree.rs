//! Linear-time solve of a tree island (an articulated-body elimination in maximal coordinates).
//!
//! Applies to an island whose joints (hinges and fixed joints, all with their six rows) form a tree over
//! the bodies (at most one joint to the static world) and whose other nodes (contacts) each touch one
//! body and the static world. The three anchor rows of every joint keep their CFM exactly (rcssserver3d:
//! the world CFM 1e-5; their compliance, the same order as the contacts', decides how a standing robot's
//! weight splits over its soles). The three angular rows are treated as hard: their CFM (1e-5 on the
//! two alignment rows, 1e-8 on the motor and stop rows) would change the solution by about
//! `CFM * torque` in the constraint velocities, below anything the recordings resolve (the fidelity
//! scenarios agree with the general solver to the printed digits). A joint whose sixth row (motor or
//! stop) is free holds its bodies at a prescribed relative angular velocity; one whose sixth row is
//! clamped leaves one rotation free. Contacts keep their CFM exactly.
//!
//! Every joint's Jacobian has the form `J_a = [[I, S_a], [0, P]]`, `J_b = -[[I, S_b], [0, P]]` (rows:
//! three anchor rows, then two alignment rows and the motor/stop row, whose angular parts `P` are
//! orthonormal), so `J_child^-1 J_parent = -[[I, T], [0, I]]` with `T = S_parent - S_child` is a pure
//! spatial shift, and the anchor rows' compliance `J_c^-1 C J_c^-T` is `diag(c, 0)`: a compliance of
//! the child's translation. Eliminating a child body and its joint softens the child's accumulated
//! inertia `D` to `(D^-1 + diag(c, 0))^-1` (Woodbury, a 3x3 inverse), projects it off the free axis
//! when the sixth row is clamped, and adds `X^T D X` to the parent, all with 3x3 products. Children
//! come before parents; the root body's 6x6 system is solved by Cholesky; the back substitution gives
//! every body's constraint acceleration and every free row's force.

// Index loops mirror the formulas (rows of a node, entries of the 6x6 root block).
#![allow(clippy::needless_range_loop)]

use super::ConstraintNode;
use super::active_set::RowState;
use crate::{Mat3, Vec3};

/// A symmetric 6x6 block `[[a, b], [b^T, c]]` (linear rows first).
#[derive(Debug, Clone, Copy)]
struct Sym6 {
    a: Mat3,
    b: Mat3,
    c: Mat3,
}

impl Sym6 {
    /// `D v` for `v = (lin, ang)`.
    fn mul(&self, l: &Vec3, w: &Vec3) -> (Vec3, Vec3) {
        (self.a * l + self.b * w, self.b.tr_mul(l) + self.c * w)
    }

    /// `D += k v v^T`.
    #[inline(always)]
    fn add_outer(&mut self, k: f64, l: &Vec3, w: &Vec3) {
        let kl = l * k;
        let kw = w * k;
        self.a += kl * l.transpose();
        self.b += kl * w.transpose();
        self.c += kw * w.transpose();
    }

    /// `D += X^T E X` with `X = -[[I, T], [0, I]]` and `T = [t]x` (`T v = t x v`): the blocks
    /// `A`, `A T + B` and `T^T A T + T^T B + B^T T + C`, each product with `T` a cross product
    /// (`v^T T = (v x t)^T`, `T^T v = v x t`).
    #[inline(always)]
    fn add_shifted(&mut self, e: &Sym6, t: &Vec3) {
        let row = |m: &Mat3, i: usize| Vec3::new(m[(i, 0)], m[(i, 1)], m[(i, 2)]);
        let col = |m: &Mat3, j: usize| Vec3::new(m[(0, j)], m[(1, j)], m[(2, j)]);
        // Rows of A T + B.
        let at = [
            row(&e.a, 0).cross(t) + row(&e.b, 0),
            row(&e.a, 1).cross(t) + row(&e.b, 1),
            row(&e.a, 2).cross(t) + row(&e.b, 2),
        ];
        // Columns of T^T (A T + B) and of T^T B.
        let at_col = |j: usize| Vec3::new(at[0][j], at[1][j], at[2][j]);
        let tat = [at_col(0).cross(t), at_col(1).cross(t), at_col(2).cross(t)];
        let tb = [
            col(&e.b, 0).cross(t),
            col(&e.b, 1).cross(t),
            col(&e.b, 2).cross(t),
        ];
        // C' = T^T (A T + B) + (T^T B)^T + C, symmetric in exact arithmetic; made symmetric in
        // floating point too.
        let entry = |i: usize, j: usize| tat[j][i] + tb[i][j] + e.c[(i, j)];
        let (c01, c02, c12) = (
            (entry(0, 1) + entry(1, 0)) * 0.5,
            (entry(0, 2) + entry(2, 0)) * 0.5,
            (entry(1, 2) + entry(2, 1)) * 0.5,
        );
        self.c += Mat3::new(
            entry(0, 0),
            c01,
            c02,
            c01,
            entry(1, 1),
            c12,
            c02,
            c12,
            entry(2, 2),
        );
        self.b += Mat3::from_rows(&[at[0].transpose(), at[1].transpose(), at[2].transpose()]);
        self.a += e.a;
    }

    /// The full 6x6 array (column-major `m[col][row]`).
    fn to_cols(self) -> [[f64; 6]; 6] {
        let mut m = [[0.0; 6]; 6];
        for i in 0..3 {
            for j in 0..3 {
                m[j][i] = self.a[(i, j)];
                m[j + 3][i] = self.b[(i, j)];
                m[j][i + 3] = self.b[(j, i)];
                m[j + 3][i + 3] = self.c[(i, j)];
            }
        }
        m
    }
}

/// One joint of the tree with its child and parent body.
#[derive(Debug, Clone, Copy)]
struct Edge {
    /// Constraint node index.
    node: usize,
    /// The body eliminated into the joint (island-local).
    child: usize,
    /// The other body, `None` for the static world.
    parent: Option<usize>,
    /// +1 if the child is the node's body a, -1 if it is body b.
    sigma: f64,
    /// `S` of the child side, a cross product: `S_child v = s_child x v`.
    s_child: Vec3,
    /// `T = S_parent - S_child` likewise: `T v = t x v`.
    t: Vec3,
}

/// What the elimination of one joint leaves for the back substitution.
#[derive(Debug, Clone, Copy)]
struct EdgeTerms {
    /// `J_child^-1 b` (with the sixth row's target left out when it is clamped).
    u: (Vec3, Vec3),
    /// Clamped sixth row: the free motion `s`, `g = D s`, `d = s^T D s`, and `eta`.
    free_axis: Option<FreeAxis>,
}

#[derive(Debug, Clone, Copy)]
struct FreeAxis {
    s: (Vec3, Vec3),
    g: (Vec3, Vec3),
    d: f64,
    eta: f64,
}

/// The elimination layout of one island shape.
#[derive(Debug, Clone, Default)]
struct Layout {
    /// The joint tree this layout is for (body count; per joint node: its index and bodies); empty if
    /// the last shape seen did not have the tree form. The contacts are not part of it: `leaves` is
    /// collected anew on every `prepare`.
    key: Vec<(usize, usize, usize)>,
    edges: Vec<Edge>,
    /// Bodies in breadth-first order from the root (parents before children).
    order: Vec<usize>,
    /// Per body: its edge towards the root, or `usize::MAX` for the root.
    parent_edge: Vec<usize>,
    /// Nodes that are leaves on one body (contacts with the static world).
    leaves: Vec<usize>,
    /// True when the world is the root (a joint to the static world).
    world_root: bool,
}

/// Layouts kept besides the current one (a robot's island and the ball's alternate within a step).
const STASHED_LAYOUTS: usize = 4;

/// Reusable buffers of the tree solve.
#[derive(Debug, Clone, Default)]
pub(crate) struct TreeSolver {
    layout: Layout,
    stash: Vec<Layout>,
    stash_next: usize,
    /// Per body: start of its incident joint nodes in `incident` (counting sort).
    incident_start: Vec<usize>,
    incident: Vec<usize>,
    fill: Vec<usize>,
    /// Per body: accumulated pivot and right-hand side.
    pivot: Vec<Sym6>,
    rhs: Vec<(Vec3, Vec3)>,
    terms: Vec<EdgeTerms>,
    /// Per body: its constraint acceleration.
    x: Vec<(Vec3, Vec3)>,
    /// The row states of the last solve, and whether that solve's per-body and per-edge terms are
    /// still valid for the current layout and right-hand sides (a re-solve within one active-set run).
    last_states: Vec<[RowState; 6]>,
    last_valid: bool,
    /// Per body: whether its subtree changed since the last solve (redo its elimination).
    dirty: Vec<bool>,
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

fn split(v: &super::ldl::V6) -> (Vec3, Vec3) {
    (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]))
}

impl TreeSolver {
    /// Check that the island has the tree form this solver handles and lay out the elimination.
    /// Joint nodes are those with `rigid` set.
    pub fn prepare(&mut self, nb: usize, nodes: &[ConstraintNode]) -> bool {
        self.last_valid = false;
        // The anchor rows' CFM is either positive (softened exactly) or zero (hard) on all three rows.
        for n in nodes.iter().filter(|n| n.rigid) {
            let c = &n.cfm;
            let soft = c[0] > 0.0
                && c[1] > 0.0
                && c[2] > 0.0
                && c[0].is_finite()
                && c[1].is_finite()
                && c[2].is_finite();
            let hard = c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0;
            if n.len != 6 || !(soft || hard) {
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
        for edge in self.layout.edges.iter_mut() {
            match Self::edge(&nodes[edge.node], edge.node, edge.child, edge.parent) {
                Some(e) => *edge = e,
                None => return false,
            }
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
        self.layout.order.len() == nb
    }

    /// The contact nodes as leaves: each on one body and the static world, with a positive CFM on
    /// every row (false otherwise).
    fn collect_leaves(nodes: &[ConstraintNode], leaves: &mut Vec<usize>) -> bool {
        leaves.clear();
        for (ci, node) in nodes.iter().enumerate().filter(|(_, n)| !n.rigid) {
            if node.b.is_some() || !node.cfm[..node.len.min(6)].iter().all(|&c| c > 0.0) {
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
            t: s_parent - s_child,
        })
    }

    /// Solve the equality system of the current free rows (the layout of `Factor::solve`'s result):
    /// `out[k]` for body `k` is its constraint acceleration `M^-1 J^T lambda` (clamped rows included),
    /// `out[nb + c]` the forces of node `c`'s free rows. `b` holds the rows' right-hand sides and
    /// `cfm_h` the leaves' `CFM/h`. Returns false if the root pivot is not positive definite.
    ///
    /// With `resolve` (a later active-set iteration of the same island and step: same layout, `b` and
    /// `cfm_h`, only some row states changed), only the bodies whose subtree holds a changed node are
    /// eliminated again; the others keep their terms of the last solve. Every quantity is computed
    /// by the same operations in the same order as in a full solve, so the result is bit-identical.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        bodies: &[super::IslandBody],
        nodes: &[ConstraintNode],
        states: &[[RowState; 6]],
        b: &[super::ldl::V6],
        cfm_h: &[super::ldl::V6],
        resolve: bool,
        out: &mut Vec<super::ldl::V6>,
    ) -> bool {
        let nb = bodies.len();
        let incremental = resolve
            && self.last_valid
            && self.last_states.len() == nodes.len()
            && self.pivot.len() == nb
            && self.terms.len() == self.layout.edges.len();
        #[cfg(test)]
        let mut full_solver = incremental.then(|| self.clone());
        self.last_valid = false;
        self.mark_dirty(nodes, states, incremental);
        let ok = self.eliminate_and_substitute(bodies, nodes, states, b, cfm_h, incremental, out);
        // Unit tests check every partial re-solve against a full solve, to the bit.
        #[cfg(test)]
        if let Some(full) = full_solver.as_mut() {
            let mut full_out = Vec::new();
            full.mark_dirty(nodes, states, false);
            let full_ok = full.eliminate_and_substitute(
                bodies,
                nodes,
                states,
                b,
                cfm_h,
                false,
                &mut full_out,
            );
            assert_eq!(ok, full_ok);
            if ok {
                assert_eq!(out.len(), full_out.len());
                for (p, q) in out.iter().zip(&full_out) {
                    assert!(
                        p.iter()
                            .zip(q.iter())
                            .all(|(x, y)| x.to_bits() == y.to_bits())
                    );
                }
                tests::RESOLVES_CHECKED.with(|c| c.set(c.get() + 1));
            }
        }
        if ok {
            self.last_states.clear();
            self.last_states.extend_from_slice(states);
            self.last_valid = true;
        }
        ok
    }

    /// Mark the bodies to eliminate again: all of them for a full solve, else the bodies of the nodes
    /// whose row states changed since the last solve and their ancestors.
    fn mark_dirty(
        &mut self,
        nodes: &[ConstraintNode],
        states: &[[RowState; 6]],
        incremental: bool,
    ) {
        let nb = self.layout.parent_edge.len();
        self.dirty.clear();
        self.dirty.resize(nb, !incremental);
        if !incremental {
            return;
        }
        for (ci, node) in nodes.iter().enumerate() {
            if states[ci] == self.last_states[ci] {
                continue;
            }
            for body in [Some(node.a), node.b].into_iter().flatten() {
                let mut at = body;
                loop {
                    self.dirty[at] = true;
                    let e = self.layout.parent_edge[at];
                    if e == usize::MAX {
                        break;
                    }
                    match self.layout.edges[e].parent {
                        Some(p) => at = p,
                        None => break,
                    }
                }
            }
        }
    }

    /// The elimination of the dirty bodies and the full back substitution (see `solve`).
    #[allow(clippy::too_many_arguments)]
    fn eliminate_and_substitute(
        &mut self,
        bodies: &[super::IslandBody],
        nodes: &[ConstraintNode],
        states: &[[RowState; 6]],
        b: &[super::ldl::V6],
        cfm_h: &[super::ldl::V6],
        incremental: bool,
        out: &mut Vec<super::ldl::V6>,
    ) -> bool {
        let nb = bodies.len();
        let TreeSolver {
            layout,
            pivot,
            rhs,
            terms,
            x,
            dirty,
            ..
        } = self;
        let Layout {
            edges,
            order,
            parent_edge,
            leaves,
            world_root,
            ..
        } = layout;
        // A full solve refills the buffers (a robot's island and the ball's alternate: resizing would
        // first write zeros over the other island's length); a re-solve rewrites its dirty bodies.
        if !incremental {
            pivot.clear();
            rhs.clear();
        }
        for (k, body) in bodies.iter().enumerate() {
            if !dirty[k] {
                continue;
            }
            let mut a = Mat3::zeros();
            a[(0, 0)] = body.mass;
            a[(1, 1)] = body.mass;
            a[(2, 2)] = body.mass;
            let d = Sym6 {
                a,
                b: Mat3::zeros(),
                c: body.inertia,
            };
            if incremental {
                pivot[k] = d;
                rhs[k] = (Vec3::zeros(), Vec3::zeros());
            } else {
                pivot.push(d);
                rhs.push((Vec3::zeros(), Vec3::zeros()));
            }
        }
        // Clamped rows' known forces J^T lambda on the bodies.
        for (node, st) in nodes.iter().zip(states) {
            // Most nodes have no clamped row: one comparison of the six states skips them.
            if *st == [RowState::Free; 6] {
                continue;
            }
            for r in 0..node.len.min(6) {
                let lam = match st[r] {
                    RowState::Free => continue,
                    RowState::Lo => node.lo[r],
                    RowState::Hi => node.hi[r],
                };
                if dirty[node.a] {
                    add_row(&mut rhs[node.a], &node.ja, r, lam);
                }
                if let Some(bb) = node.b.filter(|&bb| dirty[bb]) {
                    add_row(&mut rhs[bb], &node.jb, r, lam);
                }
            }
        }
        // Leaves: (M + J^T (C/h)^-1 J) x = r + J^T (C/h)^-1 b on their body.
        for &ci in leaves.iter() {
            let node = &nodes[ci];
            let k = node.a;
            if !dirty[k] {
                continue;
            }
            for r in 0..node.len {
                if states[ci][r] != RowState::Free {
                    continue;
                }
                let w = 1.0 / cfm_h[ci][r];
                let (l, g) = row_of(&node.ja, r);
                pivot[k].add_outer(w, &l, &g);
                let f = w * b[ci][r];
                rhs[k].0 += l * f;
                rhs[k].1 += g * f;
            }
        }
        // Children before parents: fold each child and its joint into the parent.
        // A full solve writes every edge's terms (every child is dirty), so they need no clearing.
        terms.resize(
            edges.len(),
            EdgeTerms {
                u: (Vec3::zeros(), Vec3::zeros()),
                free_axis: None,
            },
        );
        for &child in order.iter().rev() {
            let e = parent_edge[child];
            if e == usize::MAX {
                continue;
            }
            let edge = &edges[e];
            if !dirty[child] {
                // Unchanged subtree: the child's softened pivot and right-hand side and the edge's
                // terms are the last solve's. A changed parent takes it in again, by the same
                // operations as below (so bit for bit the same contribution).
                if let Some(p) = edge.parent.filter(|&p| dirty[p]) {
                    let te = &terms[e];
                    let d_c = &pivot[child];
                    let r_c = rhs[child];
                    let (du_l, du_a) = d_c.mul(&te.u.0, &te.u.1);
                    let mut e_l = du_l - r_c.0;
                    let mut e_a = du_a - r_c.1;
                    let mut art = *d_c;
                    if let Some(fa) = &te.free_axis {
                        art.add_outer(-1.0 / fa.d, &fa.g.0, &fa.g.1);
                        e_l += fa.g.0 * fa.eta;
                        e_a += fa.g.1 * fa.eta;
                    }
                    pivot[p].add_shifted(&art, &edge.t);
                    let r = &mut rhs[p];
                    r.0 -= e_l;
                    r.1 -= e_l.cross(&edge.t) + e_a;
                }
                continue;
            }
            let node = &nodes[edge.node];
            let clamped = states[edge.node][5] != RowState::Free;
            let mut bj = b[edge.node];
            if clamped {
                bj[5] = 0.0;
            }
            let (bl, ba) = split(&bj);
            // u = J_c^-1 b = sigma (b_l - S_c P^T b_a, P^T b_a).
            // P: the orthonormal angular block of the joint's rows 3..6 (body a's sign).
            let pb = node.ja.fixed_view::<3, 3>(3, 3).tr_mul(&ba);
            let u = ((bl - edge.s_child.cross(&pb)) * edge.sigma, pb * edge.sigma);
            // The anchor rows keep their CFM: the child as the joint sees it, (D^-1 + K)^-1 with
            // K = J_c^-1 C J_c^-T = diag(c_0, c_1, c_2, 0, 0, 0) (a translation of the child moves the
            // anchor rows only), by Woodbury with a 3x3 inverse; the back substitution undoes it.
            let c_anchor = Vec3::new(
                cfm_h[edge.node][0],
                cfm_h[edge.node][1],
                cfm_h[edge.node][2],
            );
            if c_anchor != Vec3::zeros() && !soften(&mut pivot[child], &mut rhs[child], &c_anchor) {
                return false;
            }
            let d_c = &pivot[child];
            let r_c = rhs[child];
            let (du_l, du_a) = d_c.mul(&u.0, &u.1);
            let mut e_l = du_l - r_c.0;
            let mut e_a = du_a - r_c.1;
            let mut projected = None;
            let mut free_axis = None;
            if clamped {
                // The free rotation about the axis through the anchor: s = J_c^-1 e_6.
                let ax = Vec3::new(node.ja[(5, 3)], node.ja[(5, 4)], node.ja[(5, 5)]);
                let s = (-(edge.s_child.cross(&ax)), ax);
                let g = d_c.mul(&s.0, &s.1);
                let d = s.0.dot(&g.0) + s.1.dot(&g.1);
                if !(d > 0.0 && d.is_finite()) {
                    return false;
                }
                let sr = s.0.dot(&r_c.0) + s.1.dot(&r_c.1);
                let gu = g.0.dot(&u.0) + g.1.dot(&u.1);
                let eta = (sr - gu) / d;
                let mut art = *d_c;
                art.add_outer(-1.0 / d, &g.0, &g.1);
                projected = Some(art);
                // e = D u - r + g eta.
                e_l += g.0 * eta;
                e_a += g.1 * eta;
                free_axis = Some(FreeAxis { s, g, d, eta });
            }
            terms[e] = EdgeTerms { u, free_axis };
            if let Some(p) = edge.parent {
                let art = projected.unwrap_or(*d_c);
                pivot[p].add_shifted(&art, &edge.t);
                // r_p += X^T e = -(e_l, T^T e_l + e_a).
                let r = &mut rhs[p];
                r.0 -= e_l;
                r.1 -= e_l.cross(&edge.t) + e_a;
            }
        }
        // Every entry of `out` and `x` is written below before it is read (each body is the root
        // or the child of one edge, each node an edge or a leaf), so old contents need no clearing.
        out.resize(nb + nodes.len(), super::ldl::V6::zeros());
        x.resize(nb, (Vec3::zeros(), Vec3::zeros()));
        // Root solve.
        if !*world_root {
            let root = order[0];
            let Some(sol) = solve_spd(&pivot[root], &rhs[root]) else {
                return false;
            };
            x[root] = sol;
        }
        // Parents before children: each body's acceleration and its joint's forces.
        for &child in order.iter() {
            let e = parent_edge[child];
            if e == usize::MAX {
                continue;
            }
            let edge = &edges[e];
            let terms = &terms[e];
            // X x_p = -(x_l + T x_a, x_a).
            let (xl, xa) = match edge.parent {
                Some(p) => {
                    let (pl, pa) = x[p];
                    (-(pl + edge.t.cross(&pa)), -pa)
                }
                None => (Vec3::zeros(), Vec3::zeros()),
            };
            let mut cl = terms.u.0 - xl;
            let mut ca = terms.u.1 - xa;
            if let Some(fa) = &terms.free_axis {
                let q = fa.eta + (fa.g.0.dot(&xl) + fa.g.1.dot(&xa)) / fa.d;
                cl += fa.s.0 * q;
                ca += fa.s.1 * q;
            }
            // lambda = J_c^-T (D_c x_c - r_c) = sigma (y_l, P (y_a - S_c^T y_l)), with the child's
            // softened pivot and right-hand side (the projection off a free axis went to the parent
            // only), and (cl, ca) the acceleration the hard rows give.
            let (dl, da) = pivot[child].mul(&cl, &ca);
            let yl = dl - rhs[child].0;
            let ya = da - rhs[child].1;
            // The anchor rows' compliance: x_c = y_c - K mu.
            let c_anchor = Vec3::new(
                cfm_h[edge.node][0],
                cfm_h[edge.node][1],
                cfm_h[edge.node][2],
            );
            x[child] = (cl - c_anchor.component_mul(&yl), ca);
            let p = nodes[edge.node].ja.fixed_view::<3, 3>(3, 3);
            let la = p * (ya - yl.cross(&edge.s_child)) * edge.sigma;
            let ll = yl * edge.sigma;
            let mut lam = super::ldl::V6::new(ll.x, ll.y, ll.z, la.x, la.y, la.z);
            if terms.free_axis.is_some() {
                lam[5] = 0.0;
            }
            out[nb + edge.node] = lam;
        }
        // Leaves: lambda = (b - J x) / (C/h) on free rows.
        for &ci in leaves.iter() {
            let node = &nodes[ci];
            let (xl, xa) = x[node.a];
            let mut lam = super::ldl::V6::zeros();
            for r in 0..node.len {
                if states[ci][r] != RowState::Free {
                    continue;
                }
                let (l, g) = row_of(&node.ja, r);
                lam[r] = (b[ci][r] - l.dot(&xl) - g.dot(&xa)) / cfm_h[ci][r];
            }
            out[nb + ci] = lam;
        }
        for (k, (l, a)) in x.iter().enumerate() {
            out[k] = super::ldl::V6::new(l.x, l.y, l.z, a.x, a.y, a.z);
        }
        true
    }
}

/// Replace a child's pivot `D` and right-hand side `r` by `(D^-1 + K)^-1` and `(I + D K)^-1 r` for
/// `K = diag(c, 0)` (a compliance of the child's translation): `D - W W^T` and `r - W y` with
/// `V = D [I; 0]`, `G = diag(1/c) + D_ll = L L^T` (3x3 Cholesky), `W = V L^-T` and `L y = r_l`; the
/// symmetric blocks are computed once per entry pair. False if `G` is not positive definite.
fn soften(d: &mut Sym6, r: &mut (Vec3, Vec3), c: &Vec3) -> bool {
    let a = &d.a;
    let g00 = a[(0, 0)] + 1.0 / c[0];
    let g11 = a[(1, 1)] + 1.0 / c[1];
    let g22 = a[(2, 2)] + 1.0 / c[2];
    if !(g00 > 0.0 && g00.is_finite()) {
        return false;
    }
    let l00 = g00.sqrt();
    let i00 = 1.0 / l00;
    let l10 = a[(1, 0)] * i00;
    let l20 = a[(2, 0)] * i00;
    let p11 = g11 - l10 * l10;
    if !(p11 > 0.0 && p11.is_finite()) {
        return false;
    }
    let l11 = p11.sqrt();
    let i11 = 1.0 / l11;
    let l21 = (a[(2, 1)] - l20 * l10) * i11;
    let p22 = g22 - l20 * l20 - l21 * l21;
    if !(p22 > 0.0 && p22.is_finite()) {
        return false;
    }
    let l22 = p22.sqrt();
    // Forward substitution L w = v with the pivots' reciprocals (three divisions, not one per entry).
    let i22 = 1.0 / l22;
    let fwd = |v0: f64, v1: f64, v2: f64| -> [f64; 3] {
        let w0 = v0 * i00;
        let w1 = (v1 - l10 * w0) * i11;
        let w2 = (v2 - l20 * w0 - l21 * w1) * i22;
        [w0, w1, w2]
    };
    let dot = |x: &[f64; 3], y: &[f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    // Rows of W: the linear rows of V are the rows of D_ll, the angular ones the columns of D_la.
    let b = &d.b;
    let w = [
        fwd(a[(0, 0)], a[(0, 1)], a[(0, 2)]),
        fwd(a[(1, 0)], a[(1, 1)], a[(1, 2)]),
        fwd(a[(2, 0)], a[(2, 1)], a[(2, 2)]),
        fwd(b[(0, 0)], b[(1, 0)], b[(2, 0)]),
        fwd(b[(0, 1)], b[(1, 1)], b[(2, 1)]),
        fwd(b[(0, 2)], b[(1, 2)], b[(2, 2)]),
    ];
    let y = fwd(r.0.x, r.0.y, r.0.z);
    for i in 0..3 {
        r.0[i] -= dot(&w[i], &y);
        r.1[i] -= dot(&w[3 + i], &y);
    }
    // D -= W W^T, each symmetric pair once.
    for i in 0..3 {
        for j in 0..3 {
            d.b[(i, j)] -= dot(&w[i], &w[3 + j]);
        }
        for j in i..3 {
            let va = d.a[(i, j)] - dot(&w[i], &w[j]);
            d.a[(i, j)] = va;
            d.a[(j, i)] = va;
            let vc = d.c[(i, j)] - dot(&w[3 + i], &w[3 + j]);
            d.c[(i, j)] = vc;
            d.c[(j, i)] = vc;
        }
    }
    true
}

/// Row `r` of a Jacobian block as (linear, angular) parts.
fn row_of(j: &nalgebra::Matrix6<f64>, r: usize) -> (Vec3, Vec3) {
    (
        Vec3::new(j[(r, 0)], j[(r, 1)], j[(r, 2)]),
        Vec3::new(j[(r, 3)], j[(r, 4)], j[(r, 5)]),
    )
}

/// `v += lam * (row r of J)^T`.
fn add_row(v: &mut (Vec3, Vec3), j: &nalgebra::Matrix6<f64>, r: usize, lam: f64) {
    let (l, g) = row_of(j, r);
    v.0 += l * lam;
    v.1 += g * lam;
}

/// Solve `D x = r` for a symmetric positive definite 6x6 `D` (Cholesky; each column divides once,
/// by its pivot's reciprocal).
fn solve_spd(d: &Sym6, r: &(Vec3, Vec3)) -> Option<(Vec3, Vec3)> {
    let mut m = d.to_cols();
    let mut inv = [0.0; 6];
    // Lower Cholesky, column by column (m[col][row]).
    for j in 0..6 {
        let mut dj = m[j][j];
        for k in 0..j {
            dj -= m[k][j] * m[k][j];
        }
        if !(dj > 0.0 && dj.is_finite()) {
            return None;
        }
        let l = dj.sqrt();
        let il = 1.0 / l;
        m[j][j] = l;
        inv[j] = il;
        for i in j + 1..6 {
            let mut v = m[j][i];
            for k in 0..j {
                v -= m[k][i] * m[k][j];
            }
            m[j][i] = v * il;
        }
    }
    let mut y = [r.0.x, r.0.y, r.0.z, r.1.x, r.1.y, r.1.z];
    for i in 0..6 {
        let mut v = y[i];
        for k in 0..i {
            v -= m[k][i] * y[k];
        }
        y[i] = v * inv[i];
    }
    for i in (0..6).rev() {
        let mut v = y[i];
        for k in i + 1..6 {
            v -= m[i][k] * y[k];
        }
        y[i] = v * inv[i];
    }
    Some((Vec3::new(y[0], y[1], y[2]), Vec3::new(y[3], y[4], y[5])))
}

#[cfg(test)]
pub(crate) mod tests {
    use crate::{BodyDesc, GeomDesc, HingeDesc, MassProps, Shape, Vec3, World, WorldParams, na};
    use std::cell::Cell;

    thread_local! {
        /// Partial re-solves that were compared with a full solve (see `TreeSolver::solve`).
        pub(crate) static RESOLVES_CHECKED: Cell<usize> = const { Cell::new(0) };
    }

    /// A chain of driven links over the ground, either hinged to the static world (the world is the
    /// root) or lying free (the root body's 6x6 solve): motor limits, stops and contacts change the
    /// active set, and every partial re-solve must equal a full one bit for bit.
    fn run_chain(hinged_to_world: bool) -> usize {
        let before = RESOLVES_CHECKED.with(|c| c.get());
        let mut world = World::new(WorldParams {
            auto_disable: None,
            ..WorldParams::default()
        });
        world.add_geom(GeomDesc::static_geom(Shape::Plane {
            normal: Vec3::z(),
            d: 0.0,
        }));
        let z = if hinged_to_world { 0.1 } else { 0.03 };
        let mut parent = None;
        let mut joints = Vec::new();
        for k in 0..4 {
            let x0 = 0.2 * k as f64;
            let half = Vec3::new(0.1, 0.02, 0.02);
            let body = world.add_body(BodyDesc::new(
                na::Isometry3::translation(x0 + 0.1, 0.0, z),
                MassProps::cuboid(0.5, half),
            ));
            world.add_geom(GeomDesc::attached(body, Shape::Box { half_extents: half }));
            if hinged_to_world || parent.is_some() {
                let mut desc = HingeDesc::new(body, parent, na::Point3::new(x0, 0.0, z), Vec3::y());
                desc.max_force = 1.5;
                desc.lo_stop = -0.6;
                desc.hi_stop = 0.6;
                joints.push(world.add_hinge(desc));
            }
            parent = Some(body);
        }
        for s in 0..150 {
            for (k, &j) in joints.iter().enumerate() {
                let v = if (s / 25 + k) % 2 == 0 { 3.0 } else { -3.0 };
                world.set_hinge_velocity(j, v);
            }
            world.step(0.02).unwrap();
        }
        RESOLVES_CHECKED.with(|c| c.get()) - before
    }

    #[test]
    fn partial_resolves_equal_full_solves_with_the_world_as_root() {
        assert!(
            run_chain(true) > 10,
            "the active set must change within steps"
        );
    }

    #[test]
    fn partial_resolves_equal_full_solves_with_a_free_root_body() {
        assert!(
            run_chain(false) > 10,
            "the active set must change within steps"
        );
    }
}
