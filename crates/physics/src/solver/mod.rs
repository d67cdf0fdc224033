//! The constraint solver of one island: rows, the boxed LCP and its solution.
//!
//! The LCP is ODE's: `(J M^-1 J^T + C/h) lambda = b + w` with `b = c/h - J (v/h + M^-1 f_ext)`,
//! `lo <= lambda <= hi` and complementarity between `lambda` and `w`. Every row has a positive CFM, so
//! the matrix is positive definite and the LCP is a strictly convex box-constrained QP with one solution,
//! the one ODE's Dantzig solver finds. We find it with a primal active-set method (exact up to rounding)
//! whose linear solves use a sparse block LDL^T factorisation of the augmented system
//! `[[M, -J^T], [-J, -C/h]]` (Baraff's linear-time formulation): for a robot's joint tree there is no
//! fill-in, so a solve costs time linear in the number of bodies.

mod active_set;
mod dense;
mod ldl;
mod tree;

pub(crate) use active_set::{
    IslandBody, RowState, Workspace, constraint_accelerations, solve_island,
};

/// Counters of the last step, for benchmarks and diagnostics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SolverStats {
    /// Islands stepped.
    pub islands: usize,
    /// Constraint rows in all stepped islands.
    pub rows: usize,
    /// Factorisations (active-set iterations) summed over islands.
    pub factorizations: usize,
    /// Islands whose active-set iteration hit the iteration cap (the result is feasible but may be
    /// slightly off the exact LCP solution).
    pub capped: usize,
}

/// One constraint row: Jacobian on body a and body b (linear then angular), target velocity `c`,
/// constraint force mixing and force bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Row {
    pub ja: [f64; 6],
    pub jb: [f64; 6],
    pub c: f64,
    pub cfm: f64,
    pub lo: f64,
    pub hi: f64,
}

impl Row {
    /// An unbounded row with zero Jacobian and target.
    pub fn equality(cfm: f64) -> Row {
        Row {
            ja: [0.0; 6],
            jb: [0.0; 6],
            c: 0.0,
            cfm,
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
        }
    }

    /// Set the Jacobian on body a.
    pub fn set_a(&mut self, lin: &crate::Vec3, ang: &crate::Vec3) {
        self.ja = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
    }

    /// Set the Jacobian on body b.
    pub fn set_b(&mut self, lin: &crate::Vec3, ang: &crate::Vec3) {
        self.jb = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
    }
}

/// Up to six rows acting on the same one or two bodies (a joint, or one contact point), stored as the
/// solver uses them: Jacobian blocks with one row per constraint row (unused rows zero).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ConstraintNode {
    /// Jacobian on body a (row r = constraint row r; columns linear then angular).
    pub ja: nalgebra::Matrix6<f64>,
    /// Jacobian on body b (zero if b is the static world).
    pub jb: nalgebra::Matrix6<f64>,
    /// Target velocities.
    pub c: [f64; 6],
    /// Constraint force mixing of each row.
    pub cfm: [f64; 6],
    /// Lower force bounds.
    pub lo: [f64; 6],
    /// Upper force bounds.
    pub hi: [f64; 6],
    /// Number of rows in use.
    pub len: usize,
    /// Island-local index of body a.
    pub a: usize,
    /// Island-local index of body b, if it is not the static world.
    pub b: Option<usize>,
    /// A hinge or fixed joint: six rows `J_a = [[I, S_a], [0, P]]`, `J_b = -[[I, S_b], [0, P]]` with
    /// an orthonormal `P` (three anchor rows along x, y, z, then three angular rows; for a hinge the
    /// sixth is the motor or stop row about the axis). The tree solver relies on this form.
    pub rigid: bool,
    /// `Some((has_b, world_cfm bits))` while the node holds what [`crate::joint::Hinge`]'s rows keep
    /// from step to step: the linear columns `[I; 0]` on body a and `-[I; 0]` (or zero, and a zero
    /// angular block, without body b) on body b, and rows 0..5's CFM and infinite bounds. A hinge
    /// writing into the node it had last step then writes only what changes; every other row write
    /// (`push`) clears it.
    pub hinge_constants: Option<(bool, u64)>,
    /// A contact's point relative to body a's centre of mass, when every row acts there (the angular
    /// part of each row on body a is `point_a x` its linear part): the tree solver takes such a node's
    /// rows on its body together. `None` for every other node.
    pub point_a: Option<crate::Vec3>,
}

impl ConstraintNode {
    pub fn new(a: usize, b: Option<usize>) -> ConstraintNode {
        ConstraintNode {
            ja: nalgebra::Matrix6::zeros(),
            jb: nalgebra::Matrix6::zeros(),
            c: [0.0; 6],
            cfm: [1.0; 6],
            lo: [0.0; 6],
            hi: [0.0; 6],
            len: 0,
            a,
            b,
            rigid: false,
            hinge_constants: None,
            point_a: None,
        }
    }

    /// Make a used node ready for new rows on bodies `a` and `b` without rewriting its blocks (every
    /// row `push` writes is written whole; `finish` clears the rest).
    pub fn reuse(&mut self, a: usize, b: Option<usize>) {
        self.len = 0;
        self.a = a;
        self.b = b;
        self.rigid = false;
        self.point_a = None;
    }

    /// Clear the rows beyond `len` to what `new` holds (the solver relies on zero padding rows).
    pub fn finish(&mut self) {
        for r in self.len..6 {
            for j in 0..6 {
                self.ja[(r, j)] = 0.0;
                self.jb[(r, j)] = 0.0;
            }
            self.c[r] = 0.0;
            self.cfm[r] = 1.0;
            self.lo[r] = 0.0;
            self.hi[r] = 0.0;
        }
    }

    /// Set the node's rows to `rows` (at most six) and its padding rows to what `new` holds, as
    /// pushing each row and then `finish` would, but writing each block whole.
    #[inline(always)]
    pub fn set_rows(&mut self, rows: &[Row]) {
        self.hinge_constants = None;
        let mut ja = [[0.0; 6]; 6];
        let mut jb = [[0.0; 6]; 6];
        let (mut c, mut cfm, mut lo, mut hi) = ([0.0; 6], [1.0; 6], [0.0; 6], [0.0; 6]);
        let rows = &rows[..rows.len().min(6)];
        for (r, row) in rows.iter().enumerate() {
            for j in 0..6 {
                ja[j][r] = row.ja[j];
                jb[j][r] = row.jb[j];
            }
            c[r] = row.c;
            cfm[r] = row.cfm;
            lo[r] = row.lo;
            hi[r] = row.hi;
        }
        self.ja.data.0 = ja;
        self.jb.data.0 = jb;
        (self.c, self.cfm, self.lo, self.hi) = (c, cfm, lo, hi);
        self.len = rows.len();
    }

    /// Append a row (silently ignored beyond six; callers never produce more).
    pub fn push(&mut self, row: Row) {
        self.hinge_constants = None;
        let r = self.len;
        if r >= 6 {
            return;
        }
        for j in 0..6 {
            self.ja[(r, j)] = row.ja[j];
            self.jb[(r, j)] = row.jb[j];
        }
        self.c[r] = row.c;
        self.cfm[r] = row.cfm;
        self.lo[r] = row.lo;
        self.hi[r] = row.hi;
        self.len += 1;
    }
}
