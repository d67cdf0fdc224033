//! Sparse block LDL^T of a symmetric quasi-definite matrix whose blocks are all 6x6.
//!
//! Nodes are bodies (positive definite pivots) and constraint nodes (negative definite pivots). The
//! elimination order is a greedy minimum-degree order (deterministic ties by index): on a tree it takes
//! leaves first and produces no fill-in; on a graph with cycles (a ball touching both feet) it records
//! the fill it creates.

use nalgebra::{Matrix6, Vector6};

pub(crate) type M6 = Matrix6<f64>;
pub(crate) type V6 = Vector6<f64>;

/// Where the update of one pair of later neighbours goes.
#[derive(Debug, Clone, Copy)]
enum Target {
    /// The pivot block of a node.
    Diag(usize),
    /// An off-diagonal block slot.
    Block(usize),
}

/// The symbolic factorisation: order, later neighbours and update targets.
#[derive(Debug, Clone, Default)]
pub(crate) struct Structure {
    pub order: Vec<usize>,
    /// For node k (by index): first slot and number of its later neighbours.
    pub span: Vec<(usize, usize)>,
    /// Neighbour node of each slot.
    pub slot_node: Vec<usize>,
    /// For node k: range into `updates`.
    update_span: Vec<(usize, usize)>,
    /// (slot of the left factor, slot of the right factor, target).
    updates: Vec<(usize, usize, Target)>,
}

impl Structure {
    /// Build the structure of `n` nodes with the given undirected edges (no duplicates needed).
    pub fn build(&mut self, n: usize, edges: &[(usize, usize)]) {
        let mut adj: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(u, v) in edges {
            if u != v {
                adj[u].push(v);
                adj[v].push(u);
            }
        }
        for a in adj.iter_mut() {
            a.sort_unstable();
            a.dedup();
        }
        let mut eliminated = vec![false; n];
        let mut pos = vec![usize::MAX; n];
        self.order.clear();
        let mut later: Vec<Vec<usize>> = vec![Vec::new(); n];
        for step in 0..n {
            // Minimum current degree, ties by index.
            let mut best = usize::MAX;
            let mut best_deg = usize::MAX;
            for (k, a) in adj.iter().enumerate() {
                if !eliminated[k] && a.len() < best_deg {
                    best_deg = a.len();
                    best = k;
                }
            }
            let k = best;
            eliminated[k] = true;
            pos[k] = step;
            self.order.push(k);
            let nbrs = std::mem::take(&mut adj[k]);
            for &i in &nbrs {
                adj[i].retain(|&x| x != k);
            }
            // Fill: the remaining neighbours become a clique.
            for (x, &i) in nbrs.iter().enumerate() {
                for &j in &nbrs[x + 1..] {
                    if let Err(p) = adj[i].binary_search(&j) {
                        adj[i].insert(p, j);
                    }
                    if let Err(p) = adj[j].binary_search(&i) {
                        adj[j].insert(p, i);
                    }
                }
            }
            later[k] = nbrs;
        }
        // Sort each later-neighbour list by elimination position and lay out the slots.
        self.span.clear();
        self.slot_node.clear();
        self.span.resize(n, (0, 0));
        for k in 0..n {
            later[k].sort_unstable_by_key(|&i| pos[i]);
            self.span[k] = (self.slot_node.len(), later[k].len());
            self.slot_node.extend_from_slice(&later[k]);
        }
        self.update_span.clear();
        self.update_span.resize(n, (0, 0));
        self.updates.clear();
        for k in 0..n {
            let (s0, len) = self.span[k];
            let start = self.updates.len();
            for x in 0..len {
                let i = self.slot_node[s0 + x];
                self.updates.push((s0 + x, s0 + x, Target::Diag(i)));
                for y in x + 1..len {
                    let j = self.slot_node[s0 + y];
                    // i is eliminated before j, so the block (i, j) lives among i's slots.
                    let (si, li) = self.span[i];
                    let slot = (si..si + li)
                        .find(|&s| self.slot_node[s] == j)
                        .unwrap_or(usize::MAX);
                    if slot != usize::MAX {
                        self.updates.push((s0 + x, s0 + y, Target::Block(slot)));
                    }
                }
            }
            self.update_span[k] = (start, self.updates.len() - start);
        }
    }

    /// Slot of the block between `k` and its later neighbour `i`.
    pub fn slot(&self, k: usize, i: usize) -> Option<usize> {
        let (s0, len) = self.span[k];
        (s0..s0 + len).find(|&s| self.slot_node[s] == i)
    }
}

/// Numeric values: pivot blocks (then their inverses) and off-diagonal blocks (then the factors
/// `X = D_k^-1 H_ki`).
#[derive(Debug, Clone, Default)]
pub(crate) struct Factor {
    pub diag: Vec<M6>,
    pub blocks: Vec<M6>,
    /// +1 for positive definite pivots (bodies), -1 for negative definite ones (constraints).
    pub sign: Vec<f64>,
    scratch: Vec<M6>,
}

/// The inverse of a definite 6x6 block (`sign` tells which), or `None` if it is not definite even after
/// a tiny regularisation.
fn definite_inverse(d: &M6, sign: f64) -> Option<M6> {
    let m = d * sign;
    if let Some(c) = m.cholesky() {
        return Some(c.inverse() * sign);
    }
    let reg = 1e-12 * (1.0 + m.trace().abs());
    let m2 = m + M6::identity() * reg;
    m2.cholesky().map(|c| c.inverse() * sign)
}

impl Factor {
    /// Reset to `n` nodes and `slots` zero blocks.
    pub fn reset(&mut self, n: usize, slots: usize) {
        self.diag.clear();
        self.diag.resize(n, M6::zeros());
        self.blocks.clear();
        self.blocks.resize(slots, M6::zeros());
        self.sign.clear();
        self.sign.resize(n, 1.0);
    }

    /// Factorise in place. Returns false if a pivot is not definite.
    pub fn factorize(&mut self, s: &Structure) -> bool {
        for &k in &s.order {
            let Some(dinv) = definite_inverse(&self.diag[k], self.sign[k]) else {
                return false;
            };
            self.diag[k] = dinv;
            let (s0, len) = s.span[k];
            self.scratch.clear();
            for x in 0..len {
                let xk = dinv * self.blocks[s0 + x];
                self.scratch.push(xk);
            }
            let (u0, ulen) = s.update_span[k];
            for &(left, right, target) in &s.updates[u0..u0 + ulen] {
                let upd = self.blocks[left].transpose() * self.scratch[right - s0];
                match target {
                    Target::Diag(i) => self.diag[i] -= upd,
                    Target::Block(slot) => self.blocks[slot] -= upd,
                }
            }
            for x in 0..len {
                self.blocks[s0 + x] = self.scratch[x];
            }
        }
        true
    }

    /// Solve `H x = r` in place with the factorisation.
    pub fn solve(&self, s: &Structure, r: &mut [V6]) {
        for &k in &s.order {
            let (s0, len) = s.span[k];
            let rk = r[k];
            for x in 0..len {
                let i = s.slot_node[s0 + x];
                r[i] -= self.blocks[s0 + x].transpose() * rk;
            }
            r[k] = self.diag[k] * rk;
        }
        for &k in s.order.iter().rev() {
            let (s0, len) = s.span[k];
            let mut xk = r[k];
            for x in 0..len {
                let i = s.slot_node[s0 + x];
                xk -= self.blocks[s0 + x] * r[i];
            }
            r[k] = xk;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain body-constraint-body-constraint with a cycle-closing edge: the sparse solve must agree
    /// with a dense solve of the same matrix.
    #[test]
    fn sparse_solve_matches_dense_solve() {
        let n = 4;
        let edges = [(0, 1), (1, 2), (2, 3), (3, 0)];
        let mut s = Structure::default();
        s.build(n, &edges);
        let mut f = Factor::default();
        let slots = s.slot_node.len();
        f.reset(n, slots);
        // Quasi-definite: nodes 0, 2 positive, 1, 3 negative.
        let mut dense = nalgebra::DMatrix::<f64>::zeros(24, 24);
        let val = |a: usize, b: usize, r: usize, c: usize| -> f64 {
            ((a * 31 + b * 17 + r * 7 + c * 3) % 11) as f64 / 11.0 - 0.5
        };
        for k in 0..n {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            f.sign[k] = sign;
            let mut d = M6::identity() * 3.0;
            for r in 0..6 {
                for c in 0..6 {
                    d[(r, c)] += 0.1 * (val(k, k, r, c) + val(k, k, c, r));
                }
            }
            f.diag[k] = d * sign;
            dense
                .view_mut((6 * k, 6 * k), (6, 6))
                .copy_from(&(d * sign));
        }
        for &(u, v) in &edges {
            let mut b = M6::zeros();
            for r in 0..6 {
                for c in 0..6 {
                    b[(r, c)] = val(u, v, r, c);
                }
            }
            dense.view_mut((6 * u, 6 * v), (6, 6)).copy_from(&b);
            dense
                .view_mut((6 * v, 6 * u), (6, 6))
                .copy_from(&b.transpose());
            if let Some(slot) = s.slot(u, v) {
                f.blocks[slot] = b;
            } else if let Some(slot) = s.slot(v, u) {
                f.blocks[slot] = b.transpose();
            } else {
                panic!("edge without a slot");
            }
        }
        assert!(f.factorize(&s));
        let mut r: Vec<V6> = (0..n)
            .map(|k| V6::from_fn(|i, _| (k * 6 + i) as f64 * 0.1 - 1.0))
            .collect();
        let rhs = nalgebra::DVector::from_fn(24, |i, _| r[i / 6][i % 6]);
        f.solve(&s, &mut r);
        let x = dense.lu().solve(&rhs).expect("dense matrix is regular");
        for i in 0..24 {
            assert!((x[i] - r[i / 6][i % 6]).abs() < 1e-10, "component {i}");
        }
    }
}
