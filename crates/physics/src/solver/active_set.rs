//! Primal active-set solution of the boxed LCP of one island.
//!
//! Starting from a feasible force vector (clamped rows at their bounds, the rest at zero) and a guess of
//! the clamped set (last step's, when the row still exists), each iteration solves the equality problem
//! of the free rows exactly; if the solution leaves the box, it steps to the first bound it meets and
//! clamps that row; otherwise it releases the clamped row whose multiplier has the wrong sign. For a
//! strictly convex QP this ends at the unique LCP solution, the one ODE's Dantzig pivoting finds.

use super::ConstraintNode;
use super::ldl::{BuildScratch, Factor, M6, Structure, V6};
use super::tree::TreeSolver;
use crate::{Mat3, Vec3};

/// What the solver needs of a body: mass, world inertia, velocity (linear, angular) and the
/// acceleration its external force gives, `M^-1 f`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct IslandBody {
    pub mass: f64,
    pub inertia: Mat3,
    pub vel: V6,
    /// `M^-1 f_ext`, computed once (the solver's right-hand side and the integration both use it).
    pub free_acc: V6,
}

/// Whether a row is solved for or held at a bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum RowState {
    /// Solved for (constraint holds with equality).
    #[default]
    Free,
    /// Held at its lower bound.
    Lo,
    /// Held at its upper bound.
    Hi,
}

/// Reusable buffers of the island solver.
#[derive(Debug, Default)]
pub(crate) struct Workspace {
    factor: Factor,
    b: Vec<V6>,
    cfm_h: Vec<V6>,
    rhs: Vec<V6>,
    trial: Vec<[f64; 6]>,
    /// The forces to take if the trial point is feasible: the free rows' trial forces clamped to
    /// their bounds, the clamped rows' forces as they are (filled by the trial pass).
    accepted: Vec<[f64; 6]>,
    edges: Vec<(usize, usize)>,
    dirty: Vec<usize>,
    /// Recently used structures keyed by node count and edge list (a robot standing on the same
    /// contacts reuses its elimination order from step to step).
    cache: Vec<CachedStructure>,
    cache_next: usize,
    build_scratch: BuildScratch,
    tree: TreeSolver,
}

const CACHE_SIZE: usize = 24;

/// A structure with its key: node count and edge list.
type CachedStructure = (usize, Vec<(usize, usize)>, Structure);

impl Workspace {
    /// The tree solver's buffers (the tests switch its modes).
    #[cfg(test)]
    pub(crate) fn tree_mut(&mut self) -> &mut TreeSolver {
        &mut self.tree
    }

    /// The cache index of the structure for `n` nodes and the current edges (built if new).
    fn load_structure(&mut self, n: usize) -> usize {
        if let Some(hit) = self
            .cache
            .iter()
            .position(|(cn, ce, _)| *cn == n && *ce == self.edges)
        {
            return hit;
        }
        if self.cache.len() < CACHE_SIZE {
            let mut structure = Structure::default();
            structure.build_with(n, &self.edges, &mut self.build_scratch);
            self.cache.push((n, self.edges.clone(), structure));
            self.cache.len() - 1
        } else {
            // Rebuild the oldest entry in place, keeping its buffers.
            let slot = self.cache_next;
            let entry = &mut self.cache[slot];
            entry.0 = n;
            entry.1.clear();
            entry.1.extend_from_slice(&self.edges);
            entry.2.build_with(n, &self.edges, &mut self.build_scratch);
            self.cache_next = (self.cache_next + 1) % CACHE_SIZE;
            slot
        }
    }
}

/// The outcome of one island solve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Outcome {
    pub factorizations: usize,
    pub capped: bool,
}

/// `M^-1 J^T lambda` per body: from the last solve when it produced `lambda` (the normal case: the
/// solver's buffer itself), else recomputed from `lambda` into `out` (after hitting the iteration
/// cap) with `inv_mass_times(k, f)`, body `k`'s `M^-1 f` (the island bodies carry no inverse
/// inertia: only this rare case needs one).
pub(crate) fn constraint_accelerations<'a>(
    bodies: &[IslandBody],
    inv_mass_times: impl Fn(usize, &V6) -> V6,
    nodes: &[ConstraintNode],
    lambda: &[[f64; 6]],
    ws: &'a Workspace,
    outcome: &Outcome,
    out: &'a mut Vec<V6>,
) -> &'a [V6] {
    if !outcome.capped && ws.rhs.len() >= bodies.len() {
        return &ws.rhs[..bodies.len()];
    }
    out.clear();
    out.resize(bodies.len(), V6::zeros());
    let mut force = vec![V6::zeros(); bodies.len()];
    for (k, node) in nodes.iter().enumerate() {
        let lam = V6::from_column_slice(&lambda[k]);
        force[node.a] += node.ja.tr_mul(&lam);
        if let Some(b) = node.b {
            force[b] += node.jb.tr_mul(&lam);
        }
    }
    for k in 0..bodies.len() {
        out[k] = inv_mass_times(k, &force[k]);
    }
    out
}

/// Row `r` of `J v`, summed over the columns in order as nalgebra's matrix-vector product sums them
/// (column by column: `J_r0 v_0 + J_r1 v_1 + ...`), so the result is bit-identical to `(J * v)[r]`.
fn row_times(j: &M6, r: usize, v: &V6) -> f64 {
    let mut s = j[(r, 0)] * v[0];
    for c in 1..6 {
        s += j[(r, c)] * v[c];
    }
    s
}

/// `J_a x_a + J_b x_b` for a joint node in the form the tree solver relies on (`solver/tree/`):
/// `J_a = [[I, S_a], [0, P]]`, `J_b = -[[I, S_b], [0, P]]` with skew `S v = s x v`, so two cross
/// products and one 3x3 product instead of two dense 6x6 products.
fn rigid_times(node: &ConstraintNode, xa: &V6, xb: Option<&V6>) -> V6 {
    let skew = |m: &M6| Vec3::new(m[(2, 4)], m[(0, 5)], m[(1, 3)]);
    let split = |x: &V6| (Vec3::new(x[0], x[1], x[2]), Vec3::new(x[3], x[4], x[5]));
    let (al, aw) = split(xa);
    let mut lin = al + skew(&node.ja).cross(&aw);
    let mut ang = aw;
    if let Some(xb) = xb {
        let (bl, bw) = split(xb);
        // The anchor rows of J_b hold -S_b.
        lin -= bl - skew(&node.jb).cross(&bw);
        ang -= bw;
    }
    let p = node.ja.fixed_view::<3, 3>(3, 3);
    let pa = p * ang;
    V6::new(lin.x, lin.y, lin.z, pa.x, pa.y, pa.z)
}

/// `v.clamp(lo, hi)` for bounds with `lo <= hi` (every row's: see `joint.rs` and `rows.rs`), without
/// `f64::clamp`'s check of that (a panic path in the hot loop); a NaN `v` stays NaN as there.
#[inline(always)]
fn clamp(v: f64, lo: f64, hi: f64) -> f64 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

fn bound_of(node: &ConstraintNode, r: usize, state: RowState) -> f64 {
    match state {
        RowState::Free => 0.0,
        RowState::Lo => node.lo[r],
        RowState::Hi => node.hi[r],
    }
}

/// Solve the island's LCP. `states` and `lambda` are per node and row; on entry `states` holds the guess
/// (rows whose guessed bound is infinite are treated as free), on exit the final clamped set and forces.
/// Returns `None` if the system is singular beyond repair (only with zero CFM and redundant rows).
pub(crate) fn solve_island(
    bodies: &[IslandBody],
    nodes: &[ConstraintNode],
    h: f64,
    states: &mut [[RowState; 6]],
    lambda: &mut [[f64; 6]],
    tree_solver: bool,
    ws: &mut Workspace,
) -> Option<Outcome> {
    let nb = bodies.len();
    let nc = nodes.len();
    let n = nb + nc;
    let inv_h = 1.0 / h;
    // A tree island takes the articulated elimination.
    let tree = tree_solver && ws.tree.prepare(nb, nodes);
    ws.b.clear();
    ws.cfm_h.clear();
    ws.edges.clear();
    // Unconstrained accelerations v/h + M^-1 f of every body.
    ws.rhs.clear();
    ws.rhs
        .extend(bodies.iter().map(|b| b.vel * inv_h + b.free_acc));
    let mut bmax: f64 = 0.0;
    for (ci, node) in nodes.iter().enumerate() {
        // b = c/h - J (v/h + M^-1 f).
        let mut b = V6::from_column_slice(&node.c) * inv_h;
        if tree && node.rigid {
            b -= rigid_times(node, &ws.rhs[node.a], node.b.map(|bi| &ws.rhs[bi]));
        } else {
            b -= node.ja * ws.rhs[node.a];
            if let Some(bi) = node.b {
                b -= node.jb * ws.rhs[bi];
            }
        }
        let mut cfm = V6::from_element(1.0);
        let len = node.len.min(6);
        // Feasible start: clamped rows at their bound, free rows at zero. A guessed bound that is
        // infinite (or a row now unbounded there) starts free, as do the padding rows. The node's
        // states and forces are written whole (a loop over the padding rows alone became three
        // `memset` calls).
        let guess = states[ci];
        let mut st = [RowState::Free; 6];
        let mut lam = [0.0; 6];
        for r in 0..6 {
            if r < len {
                cfm[r] = node.cfm[r] * inv_h;
                // `f64::max` as a comparison (bmax is never NaN, so a NaN `b` is skipped either
                // way); `max` spends eight instructions on NaN handling.
                let mag = b[r].abs();
                if mag > bmax {
                    bmax = mag;
                }
                // A free guess starts free at zero (as `st` and `lam` hold already).
                let bound = match guess[r] {
                    RowState::Free => continue,
                    RowState::Lo => node.lo[r],
                    RowState::Hi => node.hi[r],
                };
                if bound.is_finite() {
                    st[r] = guess[r];
                    lam[r] = bound;
                }
            } else {
                b[r] = 0.0;
            }
        }
        states[ci] = st;
        lambda[ci] = lam;
        ws.b.push(b);
        ws.cfm_h.push(cfm);
        if !tree {
            ws.edges.push((nb + ci, node.a));
            if let Some(bi) = node.b {
                ws.edges.push((nb + ci, bi));
            }
        }
    }
    let structure_index = if tree { 0 } else { ws.load_structure(n) };
    let tol_w = 1e-10 * (1.0 + bmax);
    let max_iter = 4 * 6 * nc + 20;
    let mut factorizations = 0;
    let mut changed: Option<usize> = None;
    // Every trial entry is written before it is read (rows below `len`), so old values may stay.
    // Grown only: an island with fewer nodes uses the first `nc` (a robot's island and the ball's
    // alternate every step).
    if ws.trial.len() < nc {
        ws.trial.resize(nc, [0.0; 6]);
        ws.accepted.resize(nc, [0.0; 6]);
    }
    loop {
        if factorizations >= max_iter {
            return Some(Outcome {
                factorizations,
                capped: true,
            });
        }
        factorizations += 1;
        let incremental = if factorizations > 1 { changed } else { None };
        let solved = if tree {
            let Workspace {
                tree,
                b,
                cfm_h,
                rhs,
                ..
            } = ws;
            tree.solve(bodies, nodes, states, b, cfm_h, factorizations > 1, rhs)
        } else {
            assemble_and_solve(bodies, nodes, states, ws, nb, structure_index, incremental)
        };
        if !solved {
            return None;
        }
        // Newton point of the free rows, and what to take if it turns out feasible (one pass).
        let mut alpha = 1.0;
        let mut blocking: Option<(usize, usize, RowState)> = None;
        let mut any_clamped = false;
        let rows = nodes.iter().zip(states.iter()).zip(lambda.iter());
        let targets = ws.trial[..nc].iter_mut().zip(&ws.rhs[nb..]);
        let rows = rows.zip(targets).zip(ws.accepted[..nc].iter_mut());
        for (ci, ((((node, st), lam), (trial, out)), accepted)) in rows.enumerate() {
            let mut take = *lam;
            for r in 0..node.len.min(6) {
                if st[r] != RowState::Free {
                    trial[r] = lam[r];
                    any_clamped = true;
                    continue;
                }
                let target = out[r];
                trial[r] = target;
                let (lo, hi) = (node.lo[r], node.hi[r]);
                if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                    // An unbounded row (most joint rows) never blocks and clamps to itself:
                    // neither test below can hold, whatever `cur` and `target` are.
                    take[r] = target;
                    continue;
                }
                take[r] = clamp(target, lo, hi);
                let cur = lam[r];
                let slack = 1e-12 * (1.0 + cur.abs());
                if target < lo - slack {
                    let a = (lo - cur) / (target - cur);
                    if a < alpha {
                        alpha = a;
                        blocking = Some((ci, r, RowState::Lo));
                    }
                } else if target > hi + slack {
                    let a = (hi - cur) / (target - cur);
                    if a < alpha {
                        alpha = a;
                        blocking = Some((ci, r, RowState::Hi));
                    }
                }
            }
            *accepted = take;
        }
        if let Some((bc, br, bstate)) = blocking {
            let alpha = alpha.clamp(0.0, 1.0);
            let rows = nodes.iter().zip(states.iter());
            for ((node, st), (lam, trial)) in rows.zip(lambda.iter_mut().zip(&ws.trial)) {
                for r in 0..node.len.min(6) {
                    if st[r] == RowState::Free {
                        let v = lam[r] + alpha * (trial[r] - lam[r]);
                        lam[r] = clamp(v, node.lo[r], node.hi[r]);
                    }
                }
            }
            states[bc][br] = bstate;
            lambda[bc][br] = bound_of(&nodes[bc], br, bstate);
            changed = Some(bc);
            continue;
        }
        // The Newton point is feasible: take it, then check the clamped rows' multipliers.
        lambda[..nc].copy_from_slice(&ws.accepted[..nc]);
        if !any_clamped {
            return Some(Outcome {
                factorizations,
                capped: false,
            });
        }
        let mut worst = tol_w;
        let mut release: Option<(usize, usize)> = None;
        for (ci, node) in nodes.iter().enumerate() {
            // Rows beyond `len` are always free, so this is "no clamped row".
            if states[ci] == [RowState::Free; 6] {
                continue;
            }
            // w = J x + C/h lambda - b on this node's clamped rows.
            for r in 0..node.len {
                let state = states[ci][r];
                if state == RowState::Free {
                    continue;
                }
                let mut jx = row_times(&node.ja, r, &ws.rhs[node.a]);
                if let Some(bi) = node.b {
                    jx += row_times(&node.jb, r, &ws.rhs[bi]);
                }
                let w = jx + ws.cfm_h[ci][r] * lambda[ci][r] - ws.b[ci][r];
                let violation = match state {
                    RowState::Lo => -w,
                    RowState::Hi => w,
                    RowState::Free => 0.0,
                };
                if violation > worst {
                    worst = violation;
                    release = Some((ci, r));
                }
            }
        }
        match release {
            Some((ci, r)) => {
                states[ci][r] = RowState::Free;
                changed = Some(ci);
            }
            None => {
                return Some(Outcome {
                    factorizations,
                    capped: false,
                });
            }
        }
    }
}

/// Build the augmented system `[[M, -J^T], [-J, -C/h]]` for the current clamped set, factorise and
/// solve it. On return `ws.rhs` holds, per body, `x = M^-1 J^T lambda` (all rows) and, per constraint
/// node, the free rows' forces. With `changed = Some(node)` after an earlier factorisation of the same
/// island, and a tree structure, only the changed constraint node, its children and its ancestors are
/// refactorised (bit-identical to a full factorisation: same operations in the same order).
fn assemble_and_solve(
    bodies: &[IslandBody],
    nodes: &[ConstraintNode],
    states: &[[RowState; 6]],
    ws: &mut Workspace,
    nb: usize,
    structure_index: usize,
    changed: Option<usize>,
) -> bool {
    let structure = &ws.cache[structure_index].2;
    let n = nb + nodes.len();
    match changed {
        Some(ci) if structure.tree => {
            // Dirty: the node, the nodes eliminated into it, and its ancestors.
            let k = nb + ci;
            let mut dirty = std::mem::take(&mut ws.dirty);
            dirty.clear();
            let (c0, clen) = structure.child_span[k];
            dirty.extend_from_slice(&structure.child_nodes[c0..c0 + clen]);
            let mut at = k;
            loop {
                dirty.push(at);
                let (s0, len) = structure.span[at];
                if len == 0 {
                    break;
                }
                at = structure.slot_node[s0];
            }
            dirty.sort_unstable_by_key(|&d| structure.pos[d]);
            for &d in &dirty {
                if d < nb {
                    pivot_body(&mut ws.factor, d, &bodies[d]);
                    let (s0, len) = structure.span[d];
                    if len == 1 {
                        let p = structure.slot_node[s0] - nb;
                        edge_block(structure, &mut ws.factor, &nodes[p], &states[p], nb + p, d);
                    }
                } else {
                    let c = d - nb;
                    pivot_constraint(&mut ws.factor, d, &nodes[c], &states[c], &ws.cfm_h[c]);
                    let (s0, len) = structure.span[d];
                    if len == 1 {
                        let body = structure.slot_node[s0];
                        edge_block(structure, &mut ws.factor, &nodes[c], &states[c], d, body);
                    }
                }
            }
            let ok = ws.factor.refactor(structure, &dirty);
            ws.dirty = dirty;
            if !ok {
                return false;
            }
        }
        _ => {
            ws.factor.reset(n, structure);
            for (k, body) in bodies.iter().enumerate() {
                pivot_body(&mut ws.factor, k, body);
            }
            for (ci, node) in nodes.iter().enumerate() {
                let k = nb + ci;
                pivot_constraint(&mut ws.factor, k, node, &states[ci], &ws.cfm_h[ci]);
                edge_block(structure, &mut ws.factor, node, &states[ci], k, node.a);
                if let Some(bi) = node.b {
                    edge_block(structure, &mut ws.factor, node, &states[ci], k, bi);
                }
            }
            if !ws.factor.factorize(structure) {
                return false;
            }
        }
    }
    assemble_rhs(nodes, states, ws, nb, n);
    let structure = &ws.cache[structure_index].2;
    ws.factor.solve(structure, &mut ws.rhs);
    true
}

/// Right-hand side of the augmented system: `-b` on free rows; the clamped rows' known forces
/// `J^T lambda` on the bodies.
fn assemble_rhs(
    nodes: &[ConstraintNode],
    states: &[[RowState; 6]],
    ws: &mut Workspace,
    nb: usize,
    n: usize,
) {
    ws.rhs.clear();
    ws.rhs.resize(n, V6::zeros());
    for (ci, node) in nodes.iter().enumerate() {
        let st = &states[ci];
        let mut r_c = V6::zeros();
        let mut lam = V6::zeros();
        let mut clamped = false;
        for r in 0..node.len {
            if st[r] == RowState::Free {
                r_c[r] = -ws.b[ci][r];
            } else {
                lam[r] = bound_of(node, r, st[r]);
                clamped = true;
            }
        }
        ws.rhs[nb + ci] = r_c;
        if clamped {
            ws.rhs[node.a] += node.ja.tr_mul(&lam);
            if let Some(bi) = node.b {
                ws.rhs[bi] += node.jb.tr_mul(&lam);
            }
        }
    }
}

/// The pivot block of body node `k`: its mass matrix in world axes.
fn pivot_body(factor: &mut Factor, k: usize, body: &IslandBody) {
    let d = &mut factor.diag[k];
    *d = M6::zeros();
    d[(0, 0)] = body.mass;
    d[(1, 1)] = body.mass;
    d[(2, 2)] = body.mass;
    d.fixed_view_mut::<3, 3>(3, 3).copy_from(&body.inertia);
    factor.sign[k] = 1.0;
    factor.dim[k] = 6;
}

/// The pivot block of constraint node `k`: `-CFM/h` on free rows, a decoupled `-1` on clamped and
/// padding rows.
fn pivot_constraint(
    factor: &mut Factor,
    k: usize,
    node: &ConstraintNode,
    st: &[RowState; 6],
    cfm_h: &V6,
) {
    let d = &mut factor.diag[k];
    *d = M6::zeros();
    for r in 0..6 {
        d[(r, r)] = if r < node.len && st[r] == RowState::Free {
            -cfm_h[r]
        } else {
            -1.0
        };
    }
    factor.sign[k] = -1.0;
    factor.dim[k] = node.len;
}

/// The coupling block between constraint node `node` (augmented index `k`) and `body`, with the
/// clamped rows left out.
fn edge_block(
    structure: &Structure,
    factor: &mut Factor,
    node: &ConstraintNode,
    st: &[RowState; 6],
    k: usize,
    body: usize,
) {
    let j = if body == node.a { &node.ja } else { &node.jb };
    let mut keep = [false; 6];
    let mut all_free = true;
    for r in 0..node.len {
        keep[r] = st[r] == RowState::Free;
        all_free &= keep[r];
    }
    if all_free {
        // Padding rows of J are zero, so negating them gives the same (negated) zeros as masking.
        keep = [true; 6];
    }
    place_block(structure, factor, k, body, j, &keep);
}

/// Put the coupling between constraint node `k` and body `body` into its slot. The slot stores the
/// transpose of `H_ki`: `-J^T` if the constraint is eliminated first, `-J` if the body is. Rows of
/// `J` not kept (clamped) are zero (plain loops: the generic matrix expressions cost several times
/// more).
fn place_block(
    structure: &Structure,
    factor: &mut Factor,
    k: usize,
    body: usize,
    j: &M6,
    keep: &[bool; 6],
) {
    let src = &j.data.0;
    // A left-out row is written as the negated zero, exactly as negating a zeroed row.
    let pick = |keep: bool, v: f64| -> f64 { -(if keep { v } else { 0.0 }) };
    if keep.iter().all(|&x| x) {
        if let Some(slot) = structure.slot(k, body) {
            let dst = &mut factor.blocks[slot].data.0;
            for c in 0..6 {
                for r in 0..6 {
                    dst[c][r] = -src[r][c];
                }
            }
        } else if let Some(slot) = structure.slot(body, k) {
            let dst = &mut factor.blocks[slot].data.0;
            for c in 0..6 {
                for r in 0..6 {
                    dst[c][r] = -src[c][r];
                }
            }
        }
        return;
    }
    if let Some(slot) = structure.slot(k, body) {
        let dst = &mut factor.blocks[slot].data.0;
        for c in 0..6 {
            let kc = keep[c];
            for r in 0..6 {
                dst[c][r] = pick(kc, src[r][c]);
            }
        }
    } else if let Some(slot) = structure.slot(body, k) {
        let dst = &mut factor.blocks[slot].data.0;
        for c in 0..6 {
            for r in 0..6 {
                dst[c][r] = pick(keep[r], src[c][r]);
            }
        }
    }
}
