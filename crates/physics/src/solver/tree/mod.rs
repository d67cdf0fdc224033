//! Linear-time solve of a tree island (an articulated-body elimination in maximal coordinates).
//!
//! Applies to an island whose joints (hinges and fixed joints, all with their six rows) form a tree over
//! the bodies (at most one joint to the static world) and whose other nodes (contacts) each touch one
//! body and the static world. Every row keeps its CFM exactly, as ODE's does: the anchor rows' (rcssserver3d:
//! the world CFM 1e-5; their compliance, the same order as the contacts', decides how a standing robot's
//! weight splits over its soles) and the angular rows' (1e-5 on the two alignment rows, 1e-8 on the motor
//! and stop rows: small, but treating them as hard turned the fast hip yaw-pitch recording P3 at a contact
//! decided by 0.06 mm, docs/physics.md). A joint whose sixth row (motor or stop) is free holds its bodies
//! at a prescribed relative angular velocity, up to that row's compliance; one whose sixth row is clamped
//! leaves one rotation free. Contacts keep their CFM exactly.
//!
//! Every joint's Jacobian has the form `J_a = [[I, S_a], [0, P]]`, `J_b = -[[I, S_b], [0, P]]` (rows:
//! three anchor rows, then two alignment rows and the motor/stop row, whose angular parts `P` are
//! orthonormal; `S v = s x v` with `s` the body's centre of mass minus the anchor). The elimination
//! describes each body's motion at its reference point, the anchor of the joint to its parent (the
//! root body's centre of mass when it has none): with `Z = [[I, [rho]x], [0, I]]` (`rho` the centre
//! minus the reference point) the body's mass matrix is `Z^-T M Z^-1`, its rows' Jacobians `J Z^-1`, and
//! a child's joint reads `J_c = sigma [[I, 0], [0, P]]`. So `J_child^-1 J_parent = -[[I, T], [0, I]]`
//! is a pure spatial shift (`T = [t]x`, `t` the parent side's `s` about the parent's reference point),
//! and the rows' compliance `K = J_c^-1 C J_c^-T` is `diag(c, 0)` for the anchor rows (a compliance of
//! the child's translation) plus `c_r u_r u_r^T` for each angular row `r`, with `u_r = (0, p_r)` the
//! rotation about the row's direction through the anchor. Eliminating a child body and its joint
//! softens the child's accumulated inertia `D` to `(D^-1 + K)^-1` (Woodbury with a 3x3 inverse for the
//! anchor rows, then one Sherman-Morrison update per angular row in the system), projects it off the
//! free axis when the sixth row is clamped (which is exact after the softening: the free axis carries no
//! compliance), and adds `X^T D X` to the parent, all with 3x3 products. A contact (a leaf) acts at one
//! point, so its rows together are their linear parts shifted there. Children come before parents; the
//! root body's 6x6 system is solved by Cholesky; the back substitution gives every body's constraint
//! acceleration (taken back to its centre of mass) and every free row's force.
//!
//! `layout` checks the tree form and lays out the elimination (cached per island shape),
//! `eliminate` folds children into parents and substitutes back; the root's 6x6 solve uses the dense
//! Cholesky of `dense.rs` that the block LDL^T shares.

mod eliminate;
mod layout;
#[cfg(test)]
mod tests;

use super::ConstraintNode;
use super::active_set::RowState;
use crate::Vec3;
use eliminate::{EdgeTerms, Sym6};
use layout::Layout;

/// Layouts kept besides the current one (a robot's island and the ball's alternate within a step).
const STASHED_LAYOUTS: usize = 4;

/// Reusable buffers of the tree solve.
#[derive(Debug, Default)]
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
    /// Solve every active-set iteration in full, never partially (the tests compare the two).
    #[cfg(test)]
    pub(crate) full_solves_only: bool,
    /// Partial re-solves done (the tests check that there were some to compare).
    #[cfg(test)]
    pub(crate) partial_resolves: usize,
}

impl TreeSolver {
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
        bodies: &[crate::solver::IslandBody],
        nodes: &[ConstraintNode],
        states: &[[RowState; 6]],
        b: &[crate::solver::ldl::V6],
        cfm_h: &[crate::solver::ldl::V6],
        resolve: bool,
        out: &mut Vec<crate::solver::ldl::V6>,
    ) -> bool {
        let nb = bodies.len();
        let incremental = resolve
            && self.last_valid
            && self.last_states.len() == nodes.len()
            && self.pivot.len() == nb
            && self.terms.len() == self.layout.edges.len();
        #[cfg(test)]
        let incremental = incremental && !self.full_solves_only;
        #[cfg(test)]
        {
            self.partial_resolves += usize::from(incremental);
        }
        self.last_valid = false;
        self.mark_dirty(nodes, states, incremental);
        let ok = self.eliminate_and_substitute(bodies, nodes, states, b, cfm_h, incremental, out);
        if ok {
            self.last_states.clear();
            self.last_states.extend_from_slice(states);
            self.last_valid = true;
        }
        ok
    }
}
