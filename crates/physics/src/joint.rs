//! Joints: hinge (with velocity motor and stops, like ODE's `dxJointLimitMotor`) and fixed.

use crate::body::BodyState as Body;
use crate::solver::{ConstraintNode, Row};
use crate::{BodyId, Mat3, Point3, Quat, Vec3};

/// Description of a hinge joint. [`HingeDesc::new`] fills in rcssserver3d's `hingejoint.rsg` values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HingeDesc {
    /// The first body (ODE's body1, the child part in rcssserver3d's models).
    pub body_a: BodyId,
    /// The second body (the parent), or `None` to attach to the static world.
    pub body_b: Option<BodyId>,
    /// Anchor in world coordinates at creation.
    pub anchor: Point3,
    /// Axis in world coordinates at creation (normalised on creation).
    pub axis: Vec3,
    /// Low stop (rad); `-inf` for none.
    pub lo_stop: f64,
    /// High stop (rad); `+inf` for none.
    pub hi_stop: f64,
    /// ERP of the stop row (rcssserver3d 0.8).
    pub stop_erp: f64,
    /// CFM of the stop row (1e-8).
    pub stop_cfm: f64,
    /// CFM of the motor row while not at a stop (ODE's `dParamCFM`; 1e-8). The five rows that keep the
    /// hinge together use the world CFM, as in ODE.
    pub cfm: f64,
    /// Fraction of `max_force` applied when the motor drives away from a stop (ODE's fudge factor; 1e-5).
    pub fudge_factor: f64,
    /// Motor force limit (ODE's `dParamFMax`; 10 N m). Zero disables the motor.
    pub max_force: f64,
    /// Restitution at the stops (ODE's `dParamBounce`; rcssserver3d sets 1).
    pub stop_bounce: f64,
}

impl HingeDesc {
    /// A hinge with rcssserver3d's joint parameters and no stops.
    pub fn new(body_a: BodyId, body_b: Option<BodyId>, anchor: Point3, axis: Vec3) -> HingeDesc {
        HingeDesc {
            body_a,
            body_b,
            anchor,
            axis,
            lo_stop: f64::NEG_INFINITY,
            hi_stop: f64::INFINITY,
            stop_erp: 0.8,
            stop_cfm: 1e-8,
            cfm: 1e-8,
            fudge_factor: 1e-5,
            max_force: 10.0,
            stop_bounce: 1.0,
        }
    }
}

/// A hinge's geometry and parameters, stored in body frames.
#[derive(Debug, Clone)]
pub(crate) struct Hinge {
    pub desc: HingeDesc,
    /// Anchor in body a's frame.
    pub anchor_a: Vec3,
    /// Anchor in body b's frame (world if static).
    pub anchor_b: Vec3,
    /// Axis in body a's frame.
    pub axis_a: Vec3,
    /// Axis in body b's frame (world if static).
    pub axis_b: Vec3,
    /// Inverse of the orientation of a relative to b at creation (the angle needs only the inverse).
    pub rel0_inv: Quat,
}

/// The scalars of a hinge's motor/stop row.
#[derive(Debug, Clone, Copy)]
struct LimotRow {
    c: f64,
    cfm: f64,
    lo: f64,
    hi: f64,
}

/// The rate of the relative rotation of `a` against `b` (or the world) about the world `axis`.
fn rate_about(axis: &Vec3, a: &Body, b: Option<&Body>) -> f64 {
    let mut w = a.ang_vel;
    if let Some(b) = b {
        w -= b.ang_vel;
    }
    axis.dot(&w)
}

/// A fixed joint: keeps body a at its creation pose relative to body b (or the world).
#[derive(Debug, Clone)]
pub(crate) struct Fixed {
    /// Body a's origin in body b's frame (world if static).
    pub anchor_b: Vec3,
    /// Orientation of a relative to b at creation.
    pub rel0: Quat,
}

/// The kinds of joints.
#[derive(Debug, Clone)]
pub(crate) enum JointKind {
    Hinge(Box<Hinge>),
    Fixed(Fixed),
}

/// A joint between body a and body b (or the world).
#[derive(Debug, Clone)]
pub(crate) struct Joint {
    pub body_a: usize,
    pub body_b: Option<usize>,
    pub kind: JointKind,
}

/// Orientation of a relative to b (a's rotation expressed in b's frame; a's world rotation if b is static).
fn relative_rotation(a: &Body, b: Option<&Body>) -> Quat {
    match b {
        Some(b) => b.rot.inverse() * a.rot,
        None => a.rot,
    }
}

/// ODE's `dPlaneSpace`: two unit vectors perpendicular to `n` and to each other.
pub(crate) fn plane_space(n: &Vec3) -> (Vec3, Vec3) {
    if n.z.abs() > std::f64::consts::FRAC_1_SQRT_2 {
        let a = n.y * n.y + n.z * n.z;
        let k = 1.0 / a.sqrt();
        let p = Vec3::new(0.0, -n.z * k, n.y * k);
        let q = Vec3::new(a * k, -n.x * p.z, n.x * p.y);
        (p, q)
    } else {
        let a = n.x * n.x + n.y * n.y;
        let k = 1.0 / a.sqrt();
        let p = Vec3::new(-n.y * k, n.x * k, 0.0);
        let q = Vec3::new(-n.z * p.y, n.z * p.x, a * k);
        (p, q)
    }
}

fn skew_cross_row(r: &Vec3, dir: &Vec3) -> Vec3 {
    // The angular Jacobian of a point velocity along `dir`: (w x r) . dir = w . (r x dir).
    r.cross(dir)
}

impl Hinge {
    pub fn new(desc: HingeDesc, a: &Body, b: Option<&Body>) -> Hinge {
        let axis = desc.axis.try_normalize(1e-12).unwrap_or_else(Vec3::z);
        let anchor = desc.anchor.coords;
        let anchor_a = a.rot.inverse() * (anchor - a.pos);
        let axis_a = a.rot.inverse() * axis;
        let (anchor_b, axis_b) = match b {
            Some(b) => (b.rot.inverse() * (anchor - b.pos), b.rot.inverse() * axis),
            None => (anchor, axis),
        };
        Hinge {
            desc,
            anchor_a,
            anchor_b,
            axis_a,
            axis_b,
            rel0_inv: relative_rotation(a, b).inverse(),
        }
    }

    /// The hinge angle like `dJointGetHingeAngle`: rotation of a relative to b about the axis since
    /// creation, in (-pi, pi].
    pub fn angle(&self, a: &Body, b: Option<&Body>) -> f64 {
        let delta = relative_rotation(a, b) * self.rel0_inv;
        let q = delta.quaternion();
        let (mut s, mut v) = (q.w, q.imag());
        // Pick the representative whose vector part points along the axis (ODE does the same).
        if v.dot(&self.axis_b) < 0.0 {
            s = -s;
            v = -v;
        }
        let mut theta = 2.0 * v.norm().atan2(s);
        if theta > std::f64::consts::PI {
            theta -= 2.0 * std::f64::consts::PI;
        }
        theta
    }

    /// The world axis as body a carries it.
    pub fn world_axis(&self, a: &Body) -> Vec3 {
        a.rot * self.axis_a
    }

    /// The hinge rate like `dJointGetHingeAngleRate`.
    pub fn rate(&self, a: &Body, b: Option<&Body>) -> f64 {
        rate_about(&self.world_axis(a), a, b)
    }

    /// Fill the constraint rows for one step (ODE's hinge `getInfo2` plus `addLimot`) given the motor's
    /// commanded `velocity` (rad/s, part of the state), the current hinge angle and the bodies'
    /// rotation matrices (computed once per step for all of an island's
    /// uses). Returns the torque to add to body a (body b gets its negative) when the motor pushes
    /// away from a stop.
    #[allow(clippy::too_many_arguments)]
    pub fn rows(
        &self,
        velocity: f64,
        a: &Body,
        rot_a: &Mat3,
        b: Option<(&Body, &Mat3)>,
        angle: f64,
        fps: f64,
        erp: f64,
        world_cfm: f64,
        node: &mut ConstraintNode,
    ) -> Option<Vec3> {
        let k = fps * erp;
        let inf = f64::INFINITY;
        let r1 = rot_a * self.anchor_a;
        let (r2, p2) = match b {
            Some((b, rot_b)) => (rot_b * self.anchor_b, b.pos),
            None => (Vec3::zeros(), self.anchor_b),
        };
        let err = (p2 + r2) - (a.pos + r1);
        let ax1 = rot_a * self.axis_a;
        let ax2 = match b {
            Some((_, rot_b)) => rot_b * self.axis_b,
            None => self.axis_b,
        };
        let (p, q) = plane_space(&ax1);
        let u = ax1.cross(&ax2);
        let (limot, extra_torque) =
            self.limot_row(velocity, a, b.map(|(b, _)| b), angle, &ax1, fps);
        // Rows: three anchor rows (J_a = (e_i, r1 x e_i), J_b = -(e_i, r2 x e_i)), two alignment
        // rows about p and q, and the motor/stop row about the axis (zero if there is none). The
        // blocks are written whole rather than row by row (the joints' rows are most of an island's).
        let axis = if limot.is_some() { ax1 } else { Vec3::zeros() };
        let has_b = b.is_some();
        let constants = Some((has_b, world_cfm.to_bits()));
        if node.hinge_constants != constants {
            // The parts that stay from step to step (see `ConstraintNode::hinge_constants`).
            node.ja = nalgebra::Matrix6::zeros();
            node.jb = nalgebra::Matrix6::zeros();
            for i in 0..3 {
                node.ja[(i, i)] = 1.0;
                if has_b {
                    node.jb[(i, i)] = -1.0;
                }
            }
            node.cfm[..5].fill(world_cfm);
            node.lo[..5].fill(-inf);
            node.hi[..5].fill(inf);
            node.hinge_constants = constants;
        }
        // The angular columns: S = [r x e_i] on the anchor rows, then p, q and the axis (zero if
        // there is no motor/stop row); body b's are the negatives with r2. Each column is written
        // whole (the blocks are column-major: `data.0[c][r]` is row r of column c).
        let ja = &mut node.ja.data.0;
        ja[3] = [0.0, -r1.z, r1.y, p.x, q.x, axis.x];
        ja[4] = [r1.z, 0.0, -r1.x, p.y, q.y, axis.y];
        ja[5] = [-r1.y, r1.x, 0.0, p.z, q.z, axis.z];
        if has_b {
            let jb = &mut node.jb.data.0;
            jb[3] = [-0.0, r2.z, -r2.y, -p.x, -q.x, -axis.x];
            jb[4] = [-r2.z, -0.0, r2.x, -p.y, -q.y, -axis.y];
            jb[5] = [r2.y, -r2.x, -0.0, -p.z, -q.z, -axis.z];
        }
        let row5 = limot.unwrap_or(LimotRow {
            c: 0.0,
            cfm: 1.0,
            lo: 0.0,
            hi: 0.0,
        });
        node.c = [
            k * err.x,
            k * err.y,
            k * err.z,
            k * u.dot(&p),
            k * u.dot(&q),
            row5.c,
        ];
        node.cfm[5] = row5.cfm;
        node.lo[5] = row5.lo;
        node.hi[5] = row5.hi;
        node.len = if limot.is_some() { 6 } else { 5 };
        extra_torque
    }

    /// The motor/stop row about `ax1` (its target, CFM and bounds; `None` for a free, unpowered
    /// hinge) and the torque on body a when the motor pushes away from a stop.
    fn limot_row(
        &self,
        velocity: f64,
        a: &Body,
        b: Option<&Body>,
        angle: f64,
        ax1: &Vec3,
        fps: f64,
    ) -> (Option<LimotRow>, Option<Vec3>) {
        let d = &self.desc;
        // 0: free, 1: at or below the low stop, 2: at or above the high stop.
        let (limit, limit_err) = if d.lo_stop <= d.hi_stop {
            if angle <= d.lo_stop {
                (1, angle - d.lo_stop)
            } else if angle >= d.hi_stop {
                (2, angle - d.hi_stop)
            } else {
                (0, 0.0)
            }
        } else {
            (0, 0.0)
        };
        let mut powered = d.max_force > 0.0;
        if limit == 0 && !powered {
            return (None, None);
        }
        if limit != 0 && d.lo_stop == d.hi_stop {
            powered = false;
        }
        let mut row = LimotRow {
            c: 0.0,
            cfm: d.cfm,
            lo: f64::NEG_INFINITY,
            hi: f64::INFINITY,
        };
        let mut extra_torque = None;
        if powered {
            if limit == 0 {
                row.c = velocity;
                row.lo = -d.max_force;
                row.hi = d.max_force;
            } else {
                // At a stop and powered: one row cannot be both limit and motor, so (like ODE) apply the
                // motor force directly, only a fudge fraction of it when driving away from the stop.
                let vel = velocity;
                let mut fm = d.max_force;
                if vel > 0.0 || (vel == 0.0 && limit == 2) {
                    fm = -fm;
                }
                if (limit == 1 && vel > 0.0) || (limit == 2 && vel < 0.0) {
                    fm *= d.fudge_factor;
                }
                extra_torque = Some(-fm * ax1);
            }
        }
        if limit != 0 {
            row.c = -fps * d.stop_erp * limit_err;
            row.cfm = d.stop_cfm;
            if d.lo_stop == d.hi_stop {
                row.lo = f64::NEG_INFINITY;
                row.hi = f64::INFINITY;
            } else {
                if limit == 1 {
                    row.lo = 0.0;
                    row.hi = f64::INFINITY;
                } else {
                    row.lo = f64::NEG_INFINITY;
                    row.hi = 0.0;
                }
                if d.stop_bounce > 0.0 {
                    let vel = rate_about(ax1, a, b);
                    if limit == 1 && vel < 0.0 {
                        row.c = row.c.max(-d.stop_bounce * vel);
                    } else if limit == 2 && vel > 0.0 {
                        row.c = row.c.min(-d.stop_bounce * vel);
                    }
                }
            }
        }
        (Some(row), extra_torque)
    }
}

impl Fixed {
    pub fn new(a: &Body, b: Option<&Body>) -> Fixed {
        let anchor_b = match b {
            Some(b) => b.rot.inverse() * (a.pos - b.pos),
            None => a.pos,
        };
        Fixed {
            anchor_b,
            rel0: relative_rotation(a, b),
        }
    }

    /// Six rows: three keep a's origin on its anchor, three keep the relative orientation.
    pub fn rows(
        &self,
        a: &Body,
        b: Option<&Body>,
        fps: f64,
        erp: f64,
        world_cfm: f64,
        node: &mut ConstraintNode,
    ) {
        let k = fps * erp;
        let (r2, p2) = match b {
            Some(b) => (b.rot * self.anchor_b, b.pos),
            None => (Vec3::zeros(), self.anchor_b),
        };
        let err = (p2 + r2) - a.pos;
        for (i, dir) in [Vec3::x(), Vec3::y(), Vec3::z()].iter().enumerate() {
            let mut row = Row::equality(world_cfm);
            row.set_a(dir, &Vec3::zeros());
            if b.is_some() {
                row.set_b(&-dir, &-skew_cross_row(&r2, dir));
            }
            row.c = k * err[i];
            node.push(row);
        }
        // Orientation error of a (world frame): actual * desired^-1.
        let desired = match b {
            Some(b) => b.rot * self.rel0,
            None => self.rel0,
        };
        let e = (a.rot * desired.inverse()).into_inner();
        let sign = if e.w < 0.0 { -1.0 } else { 1.0 };
        let rot_err = e.imag() * (2.0 * sign);
        for (i, dir) in [Vec3::x(), Vec3::y(), Vec3::z()].iter().enumerate() {
            let mut row = Row::equality(world_cfm);
            row.set_a(&Vec3::zeros(), dir);
            if b.is_some() {
                row.set_b(&Vec3::zeros(), &-dir);
            }
            row.c = -k * rot_err[i];
            node.push(row);
        }
    }
}
