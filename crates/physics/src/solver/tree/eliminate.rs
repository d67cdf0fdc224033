//! Elimination and back substitution of a laid-out tree island (see the module notes of `tree`).

// Index loops mirror the formulas (rows of a node, entries of the 6x6 root block).
#![allow(clippy::needless_range_loop)]

use super::TreeSolver;
use super::layout::Layout;
use crate::solver::ConstraintNode;
use crate::solver::active_set::RowState;
use crate::solver::dense::{self, positive_finite};
use crate::{Mat3, Vec3};

/// A symmetric 6x6 block `[[a, b], [b^T, c]]` (linear rows first).
#[derive(Debug, Clone, Copy)]
pub(super) struct Sym6 {
    a: Mat3,
    b: Mat3,
    c: Mat3,
}

impl Sym6 {
    /// `D v` for `v = (lin, ang)`.
    #[inline(always)]
    fn mul(&self, l: &Vec3, w: &Vec3) -> (Vec3, Vec3) {
        (self.a * l + self.b * w, self.b.tr_mul(l) + self.c * w)
    }

    /// `D (0, p)`: the rotation's column combination (`(B p, C p)`).
    #[inline(always)]
    fn mul_rotation(&self, p: &Vec3) -> (Vec3, Vec3) {
        (self.b * p, self.c * p)
    }

    /// A body's mass matrix about a reference point `rho` away from its centre of mass
    /// (`rho` = centre minus reference): `Z^-T diag(m, I) Z^-1` with `Z^-1 = [[I, -R], [0, I]]`,
    /// `R = [rho]x`, i.e. `[[m, -m R], [m R, I - m R R]]`, `-R R = |rho|^2 - rho rho^T`.
    fn body_about(mass: f64, inertia: &Mat3, rho: &Vec3) -> Sym6 {
        let mut a = Mat3::zeros();
        a[(0, 0)] = mass;
        a[(1, 1)] = mass;
        a[(2, 2)] = mass;
        let mr = rho * mass;
        // -m R: (-m R)_{ij} with R = [[0, -z, y], [z, 0, -x], [-y, x, 0]].
        let b = Mat3::new(0.0, mr.z, -mr.y, -mr.z, 0.0, mr.x, mr.y, -mr.x, 0.0);
        let rr = rho.dot(rho);
        let mut c = *inertia;
        for i in 0..3 {
            for j in i..3 {
                let v = c[(i, j)] + if i == j { mass * rr } else { 0.0 } - mr[i] * rho[j];
                c[(i, j)] = v;
                c[(j, i)] = v;
            }
        }
        Sym6 { a, b, c }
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

    /// `D += X^T [[L, 0], [0, 0]] X` (`add_shifted` of a block with only its linear part `L`,
    /// symmetric): the blocks `L`, `L T` and `T^T L T`.
    #[inline(always)]
    fn add_linear_shifted(&mut self, l: &Mat3, t: &Vec3) {
        let row = |m: &Mat3, i: usize| Vec3::new(m[(i, 0)], m[(i, 1)], m[(i, 2)]);
        // Rows of L T, then the columns of T^T L T.
        let lt = [row(l, 0).cross(t), row(l, 1).cross(t), row(l, 2).cross(t)];
        let lt_col = |j: usize| Vec3::new(lt[0][j], lt[1][j], lt[2][j]);
        let tlt = [lt_col(0).cross(t), lt_col(1).cross(t), lt_col(2).cross(t)];
        for i in 0..3 {
            for j in i..3 {
                let v = self.c[(i, j)] + (tlt[j][i] + tlt[i][j]) * 0.5;
                self.c[(i, j)] = v;
                self.c[(j, i)] = v;
            }
        }
        self.b += Mat3::from_rows(&[lt[0].transpose(), lt[1].transpose(), lt[2].transpose()]);
        self.a += l;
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

/// What the elimination of one joint leaves for the back substitution.
#[derive(Debug, Clone, Copy)]
pub(super) struct EdgeTerms {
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

fn split(v: &crate::solver::ldl::V6) -> (Vec3, Vec3) {
    (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]))
}

impl TreeSolver {
    /// Mark the bodies to eliminate again: all of them for a full solve, else the bodies of the nodes
    /// whose row states changed since the last solve and their ancestors.
    pub(super) fn mark_dirty(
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
    pub(super) fn eliminate_and_substitute(
        &mut self,
        bodies: &[crate::solver::IslandBody],
        nodes: &[ConstraintNode],
        states: &[[RowState; 6]],
        b: &[crate::solver::ldl::V6],
        cfm_h: &[crate::solver::ldl::V6],
        incremental: bool,
        out: &mut Vec<crate::solver::ldl::V6>,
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
        let layout: &Layout = layout;
        let Layout {
            edges,
            order,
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
            let d = Sym6::body_about(body.mass, &body.inertia, &layout.reference_shift(k));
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
        // Those forces about each body's reference point: Z^-T (f, tau) = (f, tau + rho x f).
        for (k, r) in rhs.iter_mut().enumerate() {
            if dirty[k] {
                r.1 += layout.reference_shift(k).cross(&r.0);
            }
        }
        // Leaves: (M + J^T (C/h)^-1 J) x = r + J^T (C/h)^-1 b on their body.
        for &ci in leaves.iter() {
            let node = &nodes[ci];
            let k = node.a;
            if !dirty[k] {
                continue;
            }
            // Every row acts at one point `q` (about the reference point; the layout admits no other
            // leaf): the rows' sum is that of their linear parts `L = sum w l l^T` shifted to `q`,
            // X^T [[L, 0], [0, 0]] X with `T = [-q]x`, and the right-hand side `(f, q x f)` with
            // `f = sum w b l`.
            let q = leaf_point(node, layout.reference_shift(k));
            let mut lin = Mat3::zeros();
            let mut f = Vec3::zeros();
            for r in 0..node.len {
                if states[ci][r] != RowState::Free {
                    continue;
                }
                let w = 1.0 / cfm_h[ci][r];
                let l = Vec3::new(node.ja[(r, 0)], node.ja[(r, 1)], node.ja[(r, 2)]);
                add_outer_sym3(&mut lin, w, &l);
                f += l * (w * b[ci][r]);
            }
            pivot[k].add_linear_shifted(&lin, &-q);
            rhs[k].0 += f;
            rhs[k].1 += q.cross(&f);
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
        // The edges are in breadth-first order (layout), so backwards every child comes before
        // its parent.
        for (e, edge) in edges.iter().enumerate().rev() {
            let child = edge.child;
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
            // u = J_c^-1 b = sigma (b_l, P^T b_a) about the anchor (where S_c vanishes).
            // P: the orthonormal angular block of the joint's rows 3..6 (body a's sign).
            let pb = node.ja.fixed_view::<3, 3>(3, 3).tr_mul(&ba);
            let u = (bl * edge.sigma, pb * edge.sigma);
            // Every row keeps its CFM: the child as the joint sees it is (D^-1 + K)^-1 with
            // K = J_c^-1 C J_c^-T. The anchor rows' part is diag(c_0, c_1, c_2, 0, 0, 0) (a translation
            // of the child moves the anchor rows only), by Woodbury with a 3x3 inverse; the back
            // substitution undoes it.
            let c_anchor = Vec3::new(
                cfm_h[edge.node][0],
                cfm_h[edge.node][1],
                cfm_h[edge.node][2],
            );
            if c_anchor != Vec3::zeros()
                && !soften_translation(&mut pivot[child], &mut rhs[child], &c_anchor)
            {
                return false;
            }
            // The angular rows keep theirs too (ODE gives every row its CFM): one rank-one
            // softening each, along a pure rotation about the anchor.
            for r in angular_rows(clamped) {
                let c = cfm_h[edge.node][r];
                if c != 0.0
                    && !soften_rotation(&mut pivot[child], &mut rhs[child], c, &row_axis(node, r))
                {
                    return false;
                }
            }
            let d_c = &pivot[child];
            let r_c = rhs[child];
            let (du_l, du_a) = d_c.mul(&u.0, &u.1);
            let mut e_l = du_l - r_c.0;
            let mut e_a = du_a - r_c.1;
            let mut projected = None;
            let mut free_axis = None;
            if clamped {
                // The free rotation about the axis through the anchor: s = J_c^-1 e_6 = (0, axis).
                let ax = row_axis(node, 5);
                let s = (Vec3::zeros(), ax);
                let g = d_c.mul_rotation(&ax);
                let d = ax.dot(&g.1);
                if !positive_finite(d) {
                    return false;
                }
                let sr = ax.dot(&r_c.1);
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
        out.resize(nb + nodes.len(), crate::solver::ldl::V6::zeros());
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
        for (edge, terms) in edges.iter().zip(terms.iter()) {
            let child = edge.child;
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
            // The rows' compliance: x_c = y_c - K mu, K = diag(c_anchor, 0) + sum_r c_r u_r u_r^T.
            let c_anchor = Vec3::new(
                cfm_h[edge.node][0],
                cfm_h[edge.node][1],
                cfm_h[edge.node][2],
            );
            let mut xc = (cl - c_anchor.component_mul(&yl), ca);
            let node = &nodes[edge.node];
            for r in angular_rows(terms.free_axis.is_some()) {
                let c = cfm_h[edge.node][r];
                if c != 0.0 {
                    let p = row_axis(node, r);
                    xc.1 -= p * (c * p.dot(&ya));
                }
            }
            x[child] = xc;
            let p = node.ja.fixed_view::<3, 3>(3, 3);
            let la = p * ya * edge.sigma;
            let ll = yl * edge.sigma;
            let mut lam = crate::solver::ldl::V6::new(ll.x, ll.y, ll.z, la.x, la.y, la.z);
            if terms.free_axis.is_some() {
                lam[5] = 0.0;
            }
            out[nb + edge.node] = lam;
        }
        // Leaves: lambda = (b - J x) / (C/h) on free rows.
        for &ci in leaves.iter() {
            let node = &nodes[ci];
            let (xl, xa) = x[node.a];
            // J x at the leaf's point: l . (x_l + x_a x q) for every row.
            let v = xl + xa.cross(&leaf_point(node, layout.reference_shift(node.a)));
            let mut lam = crate::solver::ldl::V6::zeros();
            for r in 0..node.len {
                if states[ci][r] != RowState::Free {
                    continue;
                }
                let l = Vec3::new(node.ja[(r, 0)], node.ja[(r, 1)], node.ja[(r, 2)]);
                lam[r] = (b[ci][r] - l.dot(&v)) / cfm_h[ci][r];
            }
            out[nb + ci] = lam;
        }
        // Back from reference coordinates: x = Z^-1 x'' = (x_l - rho x x_a, x_a).
        for (k, (l, a)) in x.iter().enumerate() {
            let l = l - layout.reference_shift(k).cross(a);
            out[k] = crate::solver::ldl::V6::new(l.x, l.y, l.z, a.x, a.y, a.z);
        }
        true
    }
}

/// Replace a child's pivot `D` and right-hand side `r` by `(D^-1 + K)^-1` and `(I + D K)^-1 r` for
/// `K = diag(c, 0)` (a compliance of the child's translation), by Woodbury: `D - V M^-1 V^T` and
/// `r - V M^-1 r_l` with `V = D [I; 0]` (the translation columns of `D`) and `M = diag(1/c) + D_ll`.
/// `M^-1` is the adjugate over the determinant: one division, where a Cholesky factor chains three
/// square roots and three divisions (the elimination waits on that chain more than on its arithmetic,
/// docs/benchmarks.md). False unless `M` is positive definite (Sylvester's criterion: its leading
/// minors positive). The symmetric blocks of the update are computed once per entry pair.
fn soften_translation(d: &mut Sym6, r: &mut (Vec3, Vec3), c: &Vec3) -> bool {
    let (a, b) = (&d.a, &d.b);
    // Rows of V: the rows of D_ll, then the columns of D_la.
    let v = [
        [a[(0, 0)], a[(0, 1)], a[(0, 2)]],
        [a[(1, 0)], a[(1, 1)], a[(1, 2)]],
        [a[(2, 0)], a[(2, 1)], a[(2, 2)]],
        [b[(0, 0)], b[(1, 0)], b[(2, 0)]],
        [b[(0, 1)], b[(1, 1)], b[(2, 1)]],
        [b[(0, 2)], b[(1, 2)], b[(2, 2)]],
    ];
    let (m00, m01, m02) = (a[(0, 0)] + 1.0 / c[0], a[(0, 1)], a[(0, 2)]);
    let (m11, m12, m22) = (a[(1, 1)] + 1.0 / c[1], a[(1, 2)], a[(2, 2)] + 1.0 / c[2]);
    let utr = [r.0.x, r.0.y, r.0.z];
    let c00 = m11 * m22 - m12 * m12;
    let c01 = m02 * m12 - m01 * m22;
    let c02 = m01 * m12 - m02 * m11;
    let c11 = m00 * m22 - m02 * m02;
    let c12 = m01 * m02 - m00 * m12;
    let c22 = m00 * m11 - m01 * m01;
    let det = m00 * c00 + m01 * c01 + m02 * c02;
    if !(positive_finite(m00) && positive_finite(c22) && positive_finite(det)) {
        return false;
    }
    let inv = 1.0 / det;
    let mi = [
        [c00 * inv, c01 * inv, c02 * inv],
        [c01 * inv, c11 * inv, c12 * inv],
        [c02 * inv, c12 * inv, c22 * inv],
    ];
    let dot = |x: &[f64; 3], y: &[f64; 3]| x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
    // H = V M^-1, row by row (M^-1 symmetric: row i of H is M^-1 times row i of V).
    let h = v.map(|vi| [dot(&mi[0], &vi), dot(&mi[1], &vi), dot(&mi[2], &vi)]);
    let y = [dot(&mi[0], &utr), dot(&mi[1], &utr), dot(&mi[2], &utr)];
    for i in 0..3 {
        r.0[i] -= dot(&v[i], &y);
        r.1[i] -= dot(&v[3 + i], &y);
    }
    for i in 0..3 {
        for j in 0..3 {
            d.b[(i, j)] -= dot(&h[i], &v[3 + j]);
        }
        for j in i..3 {
            let va = d.a[(i, j)] - dot(&h[i], &v[j]);
            d.a[(i, j)] = va;
            d.a[(j, i)] = va;
            let vc = d.c[(i, j)] - dot(&h[3 + i], &v[3 + j]);
            d.c[(i, j)] = vc;
            d.c[(j, i)] = vc;
        }
    }
    true
}

/// The angular rows of a joint that are in the system: the alignment rows always, the sixth (motor
/// or stop) row unless it is clamped, when its force is known. Each adds `c_r u_r u_r^T` to the
/// joint's compliance (`c_r` its CFM/h, `u_r` [`angular_row_motion`]); the elimination and the back
/// substitution take the same rows from here.
fn angular_rows(clamped: bool) -> std::ops::Range<usize> {
    3..if clamped { 5 } else { 6 }
}

/// The direction `p_r` of angular row `r` (3..6; body a's sign): about the anchor, the motion that
/// moves row `r` alone is the rotation `(0, p_r)` (`J_c^-1 e_r` up to the sign `sigma`, which a
/// compliance `c u u^T` does not see).
fn row_axis(node: &ConstraintNode, r: usize) -> Vec3 {
    Vec3::new(node.ja[(r, 3)], node.ja[(r, 4)], node.ja[(r, 5)])
}

/// Replace a child's pivot `D` and right-hand side `r` by `(D^-1 + c u u^T)^-1` and
/// `(I + c D u u^T)^-1 r` for the rotation `u = (0, p)` (Sherman-Morrison): with `g = D u`,
/// `D - g g^T / (1/c + u^T g)` and `r - g (u^T r) / (1/c + u^T g)`; the symmetric blocks' entries
/// once per pair. False if the denominator is not positive.
#[inline(always)]
fn soften_rotation(d: &mut Sym6, r: &mut (Vec3, Vec3), c: f64, p: &Vec3) -> bool {
    let g = d.mul_rotation(p);
    let den = 1.0 / c + p.dot(&g.1);
    if !positive_finite(den) {
        return false;
    }
    let inv = 1.0 / den;
    let k = p.dot(&r.1) * inv;
    r.0 -= g.0 * k;
    r.1 -= g.1 * k;
    let (gl, ga) = (g.0 * inv, g.1 * inv);
    for i in 0..3 {
        for j in 0..3 {
            d.b[(i, j)] -= gl[i] * g.1[j];
        }
        for j in i..3 {
            let va = d.a[(i, j)] - gl[i] * g.0[j];
            d.a[(i, j)] = va;
            d.a[(j, i)] = va;
            let vc = d.c[(i, j)] - ga[i] * g.1[j];
            d.c[(i, j)] = vc;
            d.c[(j, i)] = vc;
        }
    }
    true
}

/// `m += k l l^T` for a symmetric `m`, each pair once.
#[inline(always)]
fn add_outer_sym3(m: &mut Mat3, k: f64, l: &Vec3) {
    let kl = l * k;
    for i in 0..3 {
        for j in i..3 {
            let v = m[(i, j)] + kl[i] * l[j];
            m[(i, j)] = v;
            m[(j, i)] = v;
        }
    }
}

/// Row `r` of a Jacobian block as (linear, angular) parts.
fn row_of(j: &nalgebra::Matrix6<f64>, r: usize) -> (Vec3, Vec3) {
    (
        Vec3::new(j[(r, 0)], j[(r, 1)], j[(r, 2)]),
        Vec3::new(j[(r, 3)], j[(r, 4)], j[(r, 5)]),
    )
}

/// A leaf's point about its body's reference point: `point_a` (relative to the centre of mass) plus
/// the body's reference shift `rho` (the centre minus the reference point). The layout admits only
/// leaves with a point.
fn leaf_point(node: &ConstraintNode, rho: Vec3) -> Vec3 {
    node.point_a.unwrap_or_default() + rho
}

/// `v += lam * (row r of J)^T`.
fn add_row(v: &mut (Vec3, Vec3), j: &nalgebra::Matrix6<f64>, r: usize, lam: f64) {
    let (l, g) = row_of(j, r);
    v.0 += l * lam;
    v.1 += g * lam;
}

/// Solve `D x = r` for a symmetric positive definite 6x6 `D` (the dense Cholesky with reciprocal
/// pivots, then the two triangular solves).
fn solve_spd(d: &Sym6, r: &(Vec3, Vec3)) -> Option<(Vec3, Vec3)> {
    let mut m = d.to_cols();
    if !dense::cholesky(&mut m, 1.0) {
        return None;
    }
    let mut y = [r.0.x, r.0.y, r.0.z, r.1.x, r.1.y, r.1.z];
    dense::lower_solve(&m, &mut y);
    dense::upper_solve(&m, &mut y);
    Some((Vec3::new(y[0], y[1], y[2]), Vec3::new(y[3], y[4], y[5])))
}
