//! Rigid bodies: description, model (mass properties) and state (pose, velocity, forces, sleep).

use crate::{CollisionGroup, Iso3, MassProps, Mat3, Quat, Vec3};

/// Description of a rigid body. The body frame is at the centre of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDesc {
    /// Initial pose of the centre-of-mass frame in the world.
    pub pose: Iso3,
    /// Total mass (kg); must be positive.
    pub mass: f64,
    /// Inertia about the centre of mass in the body frame (kg m^2).
    pub inertia: Mat3,
    /// Linear drag coefficient c: a force -c v is applied each step (rcssserver3d's DragController).
    pub linear_drag: f64,
    /// Angular drag coefficient: a torque -c w is applied each step.
    pub angular_drag: f64,
    /// Collision group of the body (informational; geoms carry their own group for filtering).
    pub group: CollisionGroup,
}

impl BodyDesc {
    /// A body at `pose` with the given mass properties, no drag and no group.
    pub fn new(pose: Iso3, mass: MassProps) -> BodyDesc {
        BodyDesc {
            pose,
            mass: mass.mass,
            inertia: mass.inertia,
            linear_drag: 0.0,
            angular_drag: 0.0,
            group: CollisionGroup::NONE,
        }
    }
}

/// What a body is: mass properties and drag, fixed once the body is added (part of the model).
#[derive(Debug, Clone)]
pub(crate) struct BodyModel {
    pub mass: f64,
    pub inertia: Mat3,
    pub inv_inertia: Mat3,
    pub linear_drag: f64,
    pub angular_drag: f64,
    /// The inertia is finite, symmetric and positive definite (checked once at creation).
    pub inertia_valid: bool,
}

/// Where a body is and how it moves (part of the state).
#[derive(Debug, Clone)]
pub(crate) struct BodyState {
    pub pos: Vec3,
    pub rot: Quat,
    pub lin_vel: Vec3,
    pub ang_vel: Vec3,
    pub force: Vec3,
    pub torque: Vec3,
    pub enabled: bool,
    pub idle_steps: u32,
    pub idle_time: f64,
    /// Set by every change from outside the step (creation, pose, velocity, force): the next step
    /// checks this body's state for finiteness. Every other body's state came out of a step that
    /// checked it, so the step need not look at it again.
    pub touched: bool,
}

impl BodyModel {
    pub fn from_desc(desc: &BodyDesc) -> BodyModel {
        let i = desc.inertia;
        let symmetric = (i - i.transpose()).norm() <= 1e-12 * i.norm();
        let inertia_valid = i.iter().all(|x| x.is_finite()) && symmetric && i.cholesky().is_some();
        // An invalid inertia is reported by the first step; keep a harmless inverse until then.
        let inv_inertia = if inertia_valid {
            i.try_inverse().unwrap_or_else(Mat3::zeros)
        } else {
            Mat3::zeros()
        };
        BodyModel {
            mass: desc.mass,
            inertia: desc.inertia,
            inv_inertia,
            linear_drag: desc.linear_drag,
            angular_drag: desc.angular_drag,
            inertia_valid,
        }
    }
}

impl BodyState {
    /// A body at its description's pose, awake and at rest.
    pub fn from_desc(desc: &BodyDesc) -> BodyState {
        BodyState {
            pos: desc.pose.translation.vector,
            rot: desc.pose.rotation,
            lin_vel: Vec3::zeros(),
            ang_vel: Vec3::zeros(),
            force: Vec3::zeros(),
            torque: Vec3::zeros(),
            enabled: true,
            idle_steps: 0,
            idle_time: 0.0,
            touched: true,
        }
    }

    pub fn pose(&self) -> Iso3 {
        Iso3::from_parts(self.pos.into(), self.rot)
    }

    /// True if every number of the state is finite.
    pub fn is_finite(&self) -> bool {
        let (p, q, v, w) = (&self.pos, &self.rot.coords, &self.lin_vel, &self.ang_vel);
        let (f, t) = (&self.force, &self.torque);
        all_finite(&[
            p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z, f.x, f.y, f.z, t.x,
            t.y, t.z,
        ])
    }

    /// True if force and torque are finite.
    pub fn forces_finite(&self) -> bool {
        let (f, t) = (&self.force, &self.torque);
        all_finite(&[f.x, f.y, f.z, t.x, t.y, t.z])
    }

    /// Wake the body (ODE's `dBodyEnable`): it is stepped again, its idle count starts over.
    pub fn wake(&mut self) {
        // A sleeping body was last checked with its forces only; check all of it before it moves.
        if !self.enabled {
            self.touched = true;
        }
        self.enabled = true;
        self.idle_steps = 0;
        self.idle_time = 0.0;
    }

    /// Wake the body as ODE's island walk does (`dxProcessIslands` clears only the disabled flag of a
    /// sleeping body joined to an awake one): it is stepped with its island, but its idle count goes
    /// on. So a body that is still idle at the start of the next step is frozen again (its velocities
    /// zeroed) before the walk wakes it once more, until it moves faster than the thresholds; only
    /// [`BodyState::wake`] (`dBodyEnable`) starts the count over.
    pub fn wake_in_island(&mut self) {
        if !self.enabled {
            self.touched = true;
        }
        self.enabled = true;
    }
}

/// True if every number is finite, without a branch per number: `x * 0` is zero for a finite `x`
/// and NaN for an infinite or NaN one, and a NaN survives any sum. The products are summed in four
/// independent lanes (the order does not matter for the answer), which the compiler can pack two
/// to an instruction.
#[inline(always)]
fn all_finite(xs: &[f64]) -> bool {
    let mut lanes = [0.0; 4];
    for (i, &x) in xs.iter().enumerate() {
        lanes[i % 4] += x * 0.0;
    }
    (lanes[0] + lanes[1]) + (lanes[2] + lanes[3]) == 0.0
}
