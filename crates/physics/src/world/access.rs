//! Reading and changing a world between steps: bodies, hinges, geoms and contacts.
//!
//! Every call here that moves something changes the state only, except `set_hinge_stops`, which
//! changes the model (a joint's description).

use super::World;
use crate::body::BodyState;
use crate::joint::{Hinge, Joint, JointKind};
use crate::{BodyId, Contact, ContactFeedback, GeomId, HingeDesc, Iso3, JointId, Vec3};

impl World {
    fn body(&self, b: BodyId) -> Option<&BodyState> {
        self.state.bodies.get(b.index())
    }

    fn hinge(&self, j: JointId) -> Option<(&Hinge, &BodyState, Option<&BodyState>)> {
        let joint = self.model.joints.get(j.index())?;
        let JointKind::Hinge(h) = &joint.kind else {
            return None;
        };
        let a = self.state.bodies.get(joint.body_a)?;
        let b = joint.body_b.and_then(|b| self.state.bodies.get(b));
        Some((h, a, b))
    }

    /// Set a hinge's motor target velocity (rad/s; ODE's `dParamVel`). A non-zero target wakes those of
    /// the joint's bodies that sleep (an auto-disabled robot starts moving when commanded), as
    /// rcssserver3d's HingeEffector enables its body only when it is disabled: an awake body keeps its
    /// idle count, so a robot that has been still long enough still falls asleep at the start of this
    /// step (ODE tests for auto-disable before it builds the islands) and the command first acts a step
    /// later. Unknown or fixed joints are ignored.
    pub fn set_hinge_velocity(&mut self, j: JointId, target_rad_per_s: f64) {
        let Some(joint) = self.model.joints.get(j.index()) else {
            return;
        };
        if let JointKind::Hinge(_) = &joint.kind {
            self.state.motor_velocities[j.index()] = target_rad_per_s;
            if !target_rad_per_s.is_finite() {
                self.state.check_motor_velocities = true;
            }
            if target_rad_per_s != 0.0 {
                let (a, b) = (joint.body_a, joint.body_b);
                for body in [Some(a), b].into_iter().flatten() {
                    if let Some(body) = self.state.bodies.get_mut(body)
                        && !body.enabled
                    {
                        body.wake();
                    }
                }
            }
        }
    }

    /// The commanded motor velocity of a hinge (0 for unknown joints).
    pub fn hinge_velocity(&self, j: JointId) -> f64 {
        self.hinge(j)
            .map_or(0.0, |_| self.state.motor_velocities[j.index()])
    }

    /// The hinge angle in radians like `dJointGetHingeAngle` (0 for unknown joints).
    pub fn hinge_angle(&self, j: JointId) -> f64 {
        self.state
            .hinge_angles
            .get(j.index())
            .copied()
            .unwrap_or(0.0)
    }

    /// The hinge angle rate in rad/s like `dJointGetHingeAngleRate` (0 for unknown joints).
    pub fn hinge_rate(&self, j: JointId) -> f64 {
        self.hinge(j).map_or(0.0, |(h, a, b)| h.rate(a, b))
    }

    /// The hinge's description as created (stops, motor limits).
    pub fn hinge_desc(&self, j: JointId) -> Option<HingeDesc> {
        self.hinge(j).map(|(h, _, _)| h.desc)
    }

    /// Change a hinge's stops (rad). This changes the model: a state restored later keeps them.
    pub fn set_hinge_stops(&mut self, j: JointId, lo: f64, hi: f64) {
        let is_hinge = matches!(
            self.model.joints.get(j.index()),
            Some(Joint {
                kind: JointKind::Hinge(_),
                ..
            })
        );
        if !is_hinge {
            return;
        }
        let (model, _) = self.model_mut();
        if let JointKind::Hinge(h) = &mut model.joints[j.index()].kind {
            h.desc.lo_stop = lo;
            h.desc.hi_stop = hi;
        }
    }

    /// The world axis of a hinge as its body a carries it.
    pub fn hinge_axis(&self, j: JointId) -> Vec3 {
        self.hinge(j).map_or(Vec3::z(), |(h, a, _)| h.world_axis(a))
    }

    /// Pose of a body's centre-of-mass frame (identity for unknown ids).
    pub fn body_pose(&self, b: BodyId) -> Iso3 {
        self.body(b).map_or(Iso3::identity(), BodyState::pose)
    }

    /// Move a body (teleport). Wakes it.
    pub fn set_body_pose(&mut self, b: BodyId, pose: Iso3) {
        self.place_body(b, pose);
        if let Some(body) = self.state.bodies.get_mut(b.index()) {
            body.wake();
        }
    }

    /// Move a body as ODE's `dBodySetPosition` and `dBodySetRotation` do: its geoms follow, but a sleeping
    /// body stays asleep (frozen at the new pose until something wakes it) and an awake one keeps its idle
    /// count. rcssserver3d moves agents this way (`SoccerBase::MoveAgent`, `MoveAndRotateAgent`: beam,
    /// the trainer's agent commands, the referee's repositioning), so a robot moved while at rest stays
    /// where it is put, in the air if need be, until a hinge command wakes it.
    pub fn place_body(&mut self, b: BodyId, pose: Iso3) {
        let (model, state) = (&*self.model, &mut self.state);
        if let Some(body) = state.bodies.get_mut(b.index()) {
            body.pos = pose.translation.vector;
            body.rot = pose.rotation;
            body.touched = true;
            state.refresh_hinge_angles_of(model, b.index());
            // Geom poses are kept current (the step updates those of the bodies it moved).
            for gi in 0..model.geoms.len() {
                if model.geoms[gi].body == Some(b) {
                    state.update_geom_pose(model, gi);
                }
            }
        }
    }

    /// Linear velocity of a body's centre of mass.
    pub fn body_linvel(&self, b: BodyId) -> Vec3 {
        self.body(b).map_or(Vec3::zeros(), |x| x.lin_vel)
    }

    /// Angular velocity of a body (world frame).
    pub fn body_angvel(&self, b: BodyId) -> Vec3 {
        self.body(b).map_or(Vec3::zeros(), |x| x.ang_vel)
    }

    /// Set a body's linear and angular velocity. Wakes it.
    pub fn set_body_velocity(&mut self, b: BodyId, lin: Vec3, ang: Vec3) {
        if let Some(body) = self.state.bodies.get_mut(b.index()) {
            body.lin_vel = lin;
            body.ang_vel = ang;
            body.touched = true;
            body.wake();
        }
    }

    /// Stop a body as ODE's `dBodySetLinearVel` and `dBodySetAngularVel` with zeros do: without waking it
    /// (see [`World::place_body`]).
    pub fn stop_body(&mut self, b: BodyId) {
        if let Some(body) = self.state.bodies.get_mut(b.index()) {
            body.lin_vel = Vec3::zeros();
            body.ang_vel = Vec3::zeros();
            body.touched = true;
        }
    }

    /// Mass of a body (0 for unknown ids).
    pub fn body_mass(&self, b: BodyId) -> f64 {
        self.model.bodies.get(b.index()).map_or(0.0, |x| x.mass)
    }

    /// Add a force at the centre of mass for the next step (cleared after it).
    pub fn add_force(&mut self, b: BodyId, f: Vec3) {
        if let Some(body) = self.state.bodies.get_mut(b.index()) {
            body.force += f;
            body.touched = true;
        }
    }

    /// Add a torque (world frame) for the next step.
    pub fn add_torque(&mut self, b: BodyId, t: Vec3) {
        if let Some(body) = self.state.bodies.get_mut(b.index()) {
            body.torque += t;
            body.touched = true;
        }
    }

    /// Add a force applied at a world point for the next step.
    pub fn add_force_at_point(&mut self, b: BodyId, f: Vec3, point: crate::Point3) {
        if let Some(body) = self.state.bodies.get_mut(b.index()) {
            body.force += f;
            body.torque += (point.coords - body.pos).cross(&f);
            body.touched = true;
        }
    }

    /// Whether a body is awake (not auto-disabled).
    pub fn body_enabled(&self, b: BodyId) -> bool {
        self.body(b).is_some_and(|x| x.enabled)
    }

    /// Put a body to sleep (ODE's `dBodyDisable`): it is not stepped until something wakes it (an awake
    /// body joining its island, a pose, a velocity or a non-zero hinge command). Velocities are kept.
    pub fn disable_body(&mut self, b: BodyId) {
        if let Some(body) = self.state.bodies.get_mut(b.index()) {
            body.enabled = false;
        }
    }

    /// Switch a geom's collisions on or off (ODE's `dGeomEnable`/`dGeomDisable`); with the bodies put to
    /// sleep this takes a robot out of the game without removing anything.
    pub fn set_geom_enabled(&mut self, g: GeomId, enabled: bool) {
        if let Some(slot) = self.state.geom_enabled.get_mut(g.index()) {
            *slot = enabled;
        }
    }

    /// Whether a geom takes part in collisions.
    pub fn geom_enabled(&self, g: GeomId) -> bool {
        self.state
            .geom_enabled
            .get(g.index())
            .copied()
            .unwrap_or(false)
    }

    /// Wake a body up.
    pub fn enable_body(&mut self, b: BodyId) {
        if let Some(body) = self.state.bodies.get_mut(b.index()) {
            body.wake();
        }
    }

    /// World pose of a geom as of the last step (or creation).
    pub fn geom_pose(&self, g: GeomId) -> Iso3 {
        self.state
            .geom_poses
            .get(g.index())
            .copied()
            .unwrap_or(Iso3::identity())
    }

    /// The body a geom is attached to.
    pub fn geom_body(&self, g: GeomId) -> Option<BodyId> {
        self.model.geoms.get(g.index()).and_then(|x| x.body)
    }

    /// All contacts of the last step with their forces.
    pub fn contacts(&self) -> &[Contact] {
        &self.state.contacts
    }

    /// The contacts of the last step that involve geom `g`, with the force applied on `g`.
    pub fn geom_contacts(&self, g: GeomId) -> impl Iterator<Item = ContactFeedback> + '_ {
        let by_geom = &self.state.contacts_by_geom;
        let own: &[usize] = if g.index() < by_geom.groups() {
            by_geom.group(g.index())
        } else {
            &[]
        };
        own.iter().filter_map(move |&ci| {
            let c = &self.state.contacts[ci];
            if c.geom_a == g {
                Some(ContactFeedback {
                    point: c.point,
                    force: c.force_on_a,
                    other: c.geom_b,
                })
            } else if c.geom_b == g {
                Some(ContactFeedback {
                    point: c.point,
                    force: -c.force_on_a,
                    other: c.geom_a,
                })
            } else {
                None
            }
        })
    }
}
