//! A NAO placed in a `physics::World`: the builder and the [`Robot`] view of its state.
//!
//! The robot's moving state lives in the world (bodies, joints); [`Robot`] holds the handles, the commanded
//! motor velocities and the accelerometer's memory. It is cheap to clone together with the world.

use crate::model::{Collider, PerceptorKind, RobotModel, Shape};
use physics::{
    BodyDesc, BodyId, CollisionGroup, GeomDesc, GeomId, HingeDesc, Iso3, JointId, MassProps,
    Point3, Quat, SurfaceParams, Vec3, World,
};

/// The torso centre height at which `beam` puts a robot (rcssserver3d's `AgentRadius`).
pub const BEAM_HEIGHT: f64 = 0.4;

/// A force resistance perceptor value: force centre and total force, both in the foot frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrpValue {
    /// Force-weighted centre of the contact points (m, foot frame).
    pub centre: Vec3,
    /// Sum of the contact forces acting on the foot (N, foot frame).
    pub force: Vec3,
}

/// The contacts of one foot during a step, summed up for its FRP.
#[derive(Debug, Clone, Copy, Default)]
struct ContactSum {
    force: Vec3,
    weighted_points: Vec3,
    weight: f64,
    points: Vec3,
    count: usize,
}

impl ContactSum {
    fn add(&mut self, point: Vec3, force: Vec3) {
        let magnitude = force.norm();
        self.force += force;
        self.weighted_points += point * magnitude;
        self.weight += magnitude;
        self.points += point;
        self.count += 1;
    }

    /// The FRP value in the frame of the foot at `foot`: force-weighted centre (the plain mean if every force is
    /// zero) and total force; `None` without contacts.
    fn value(&self, foot: &Iso3) -> Option<FrpValue> {
        if self.count == 0 {
            return None;
        }
        let centre = if self.weight > 0.0 {
            self.weighted_points / self.weight
        } else {
            self.points / self.count as f64
        };
        Some(FrpValue {
            centre: foot.inverse_transform_point(&Point3::from(centre)).coords,
            force: foot.rotation.inverse() * self.force,
        })
    }
}

/// One robot in a world: body, geom and joint handles in model order, plus the effector and sensor state.
#[derive(Debug, Clone)]
pub struct Robot {
    model: &'static RobotModel,
    group: CollisionGroup,
    bodies: Vec<BodyId>,
    geoms: Vec<Option<GeomId>>,
    joints: Vec<JointId>,
    /// The velocity each motor currently holds (rad/s); it persists until a command changes it.
    motor_velocity: Vec<f64>,
    /// The accelerometers the model declares, in declaration order.
    accelerometers: Vec<Accelerometer>,
    /// The last FRP values in model order (see [`Robot::update_force_sensors`]).
    frp_values: Vec<Option<FrpValue>>,
}

/// One accelerometer's memory.
#[derive(Debug, Clone, Copy)]
struct Accelerometer {
    /// The body it sits on (index into the model's bodies).
    body: usize,
    /// The body's velocity at the previous update (world frame).
    previous_velocity: Vec3,
    /// The last reading (body frame, m/s²).
    reading: Vec3,
}

/// The world rotation of a torso standing upright and facing along `yaw` (the robot frame's y axis is its
/// forward direction, so yaw 0 faces world +y as in the original's construction pose).
pub fn upright(yaw: f64) -> Quat {
    Quat::from_axis_angle(&Vec3::z_axis(), yaw)
}

fn mass_props(shape: &Shape, mass: f64) -> MassProps {
    match *shape {
        Shape::Box([x, y, z]) => MassProps::r#box(mass, Vec3::new(x, y, z) * 0.5),
        Shape::Sphere { radius } => MassProps::sphere(mass, radius),
        Shape::Capsule { radius, length } => MassProps::capsule(mass, radius, length * 0.5),
    }
}

fn vec3(v: [f64; 3]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

impl Robot {
    /// Builds `model` in `world` with all joint angles zero and the torso at `torso_pose` (robot frame: x right,
    /// y forward, z up). All its geoms share `group`, so the robot's parts never collide with each other; pick
    /// a distinct non-zero group per robot.
    pub fn build(
        world: &mut World,
        model: &'static RobotModel,
        torso_pose: Iso3,
        group: CollisionGroup,
    ) -> Robot {
        Self::build_with(world, model, torso_pose, group, false)
    }

    /// As [`Robot::build`], with every part's world position rounded to `float` before the joints are
    /// made, as the original's scene graph creates the bodies (`salt::Vector3f` world transforms handed to
    /// `dBodySetPosition`); the joints are then anchored to those positions (ODE stores each anchor relative
    /// to its body at creation), so the robot starts without joint errors, as in the original.
    pub fn build_single(
        world: &mut World,
        model: &'static RobotModel,
        torso_pose: Iso3,
        group: CollisionGroup,
    ) -> Robot {
        Self::build_with(world, model, torso_pose, group, true)
    }

    fn build_with(
        world: &mut World,
        model: &'static RobotModel,
        torso_pose: Iso3,
        group: CollisionGroup,
        single: bool,
    ) -> Robot {
        let drag = model.drag();
        let surface = SurfaceParams {
            soft_erp: Some(model.surface().soft_erp),
            soft_cfm: Some(model.surface().soft_cfm),
            slip: Some(model.surface().slip),
            ..SurfaceParams::default()
        };
        let mut bodies = Vec::with_capacity(model.bodies().len());
        let mut geoms = Vec::with_capacity(model.bodies().len());
        for part in model.bodies() {
            let mut pose = torso_pose
                * Iso3::translation(part.position[0], part.position[1], part.position[2]);
            if single {
                pose.translation.vector = pose.translation.vector.map(|x| f64::from(x as f32));
            }
            let mut desc = BodyDesc::new(pose, mass_props(&part.shape, part.mass));
            desc.linear_drag = drag.linear;
            desc.angular_drag = drag.angular;
            desc.group = group;
            let body = world.add_body(desc);
            let geom = (part.collider != Collider::None).then(|| {
                let mut g = GeomDesc::attached(body, part.shape.collider());
                g.surface = surface;
                g.group = group;
                world.add_geom(g)
            });
            bodies.push(body);
            geoms.push(geom);
        }
        let hinge = model.hinge();
        let joints = model
            .joints()
            .iter()
            .map(|j| {
                let anchor = torso_pose * Point3::from(vec3(j.anchor));
                let axis = torso_pose.rotation * vec3(j.unit_axis());
                let mut desc =
                    HingeDesc::new(bodies[j.child], Some(bodies[j.parent]), anchor, axis);
                desc.lo_stop = j.min_rad();
                desc.hi_stop = j.max_rad();
                desc.stop_erp = hinge.stop_erp;
                desc.stop_cfm = hinge.stop_cfm;
                desc.cfm = hinge.cfm;
                desc.fudge_factor = hinge.fudge_factor;
                desc.max_force = hinge.max_force;
                desc.stop_bounce = hinge.stop_bounce;
                world.add_hinge(desc)
            })
            .collect();
        Robot {
            model,
            group,
            bodies,
            geoms,
            joints,
            motor_velocity: vec![0.0; model.joints().len()],
            accelerometers: model
                .perceptors_of(PerceptorKind::Accelerometer)
                .map(|p| Accelerometer {
                    body: p.body,
                    previous_velocity: Vec3::zeros(),
                    reading: Vec3::zeros(),
                })
                .collect(),
            frp_values: vec![None; model.frps().len()],
        }
    }

    /// The robot's model.
    pub fn model(&self) -> &'static RobotModel {
        self.model
    }

    /// The collision group all of the robot's geoms share.
    pub fn group(&self) -> CollisionGroup {
        self.group
    }

    /// Body handles in model order (index 0 is the torso).
    pub fn bodies(&self) -> &[BodyId] {
        &self.bodies
    }

    /// Collider handles in model order (`None` for parts without a collider).
    pub fn geoms(&self) -> &[Option<GeomId>] {
        &self.geoms
    }

    /// Joint handles in model (perceptor) order.
    pub fn joints(&self) -> &[JointId] {
        &self.joints
    }

    /// The torso body.
    pub fn torso(&self) -> BodyId {
        self.bodies[0]
    }

    /// The torso pose in the world (its frame is the robot frame: x right, y forward, z up).
    pub fn torso_pose(&self, world: &World) -> Iso3 {
        world.body_pose(self.torso())
    }

    /// Angle of joint `index` in degrees, as `HJ` reports it (ODE's hinge angle of child relative to parent).
    pub fn joint_angle_deg(&self, world: &World, index: usize) -> f64 {
        world.hinge_angle(self.joints[index]).to_degrees()
    }

    /// All joint angles in degrees, in perceptor order.
    pub fn joint_angles_deg(&self, world: &World) -> Vec<f64> {
        (0..self.joints.len())
            .map(|i| self.joint_angle_deg(world, i))
            .collect()
    }

    /// The velocity motor `index` currently holds (rad/s).
    pub fn motor_velocity(&self, index: usize) -> f64 {
        self.motor_velocity[index]
    }

    /// Applies a hinge effector command as rcssserver3d's HingeEffector does: the velocity (rad/s) is clamped
    /// to the joint's max speed and applied only while the joint is strictly inside its stops; at or beyond a
    /// stop the command is ignored and the previous velocity stays. A non-zero command wakes the joint's
    /// child body if it sleeps, also at a stop, and leaves an awake robot's idle count alone (so a robot
    /// that falls asleep in this very step ignores it, as in the original). A non-finite value counts as
    /// 0. Returns whether the command took effect.
    pub fn command_joint_velocity(
        &mut self,
        world: &mut World,
        index: usize,
        velocity: f64,
    ) -> bool {
        let Some(joint) = self.model.joints().get(index) else {
            return false;
        };
        let velocity = if velocity.is_finite() { velocity } else { 0.0 };
        let velocity = velocity.clamp(-joint.max_speed, joint.max_speed);
        let angle = world.hinge_angle(self.joints[index]);
        if !(angle > joint.min_rad() && angle < joint.max_rad()) {
            // The original still enables the joint's first body (the child) when it sleeps and the
            // command is not zero, although the velocity stays as it was.
            let child = self.bodies[joint.child];
            if velocity != 0.0 && !world.body_enabled(child) {
                world.enable_body(child);
            }
            return false;
        }
        self.motor_velocity[index] = velocity;
        world.set_hinge_velocity(self.joints[index], velocity);
        true
    }

    /// [`Self::command_joint_velocity`] by effector name (`he1`, `rle3`, ...); unknown names are ignored.
    pub fn command_effector(&mut self, world: &mut World, effector: &str, velocity: f64) -> bool {
        match self.model.joint_by_effector(effector) {
            Some(index) => self.command_joint_velocity(world, index, velocity),
            None => false,
        }
    }

    /// Updates the accelerometers from their bodies' velocities: `(v - v_prev)/dt - g`, rotated into the body
    /// frame. Call it once per cycle before the physics step, as the original does in its PrePhysicsUpdate (so
    /// the reading lags the state by one step).
    pub fn update_accelerometer(&mut self, world: &World, dt: f64, gravity: Vec3) {
        for acc in &mut self.accelerometers {
            let body = self.bodies[acc.body];
            let velocity = world.body_linvel(body);
            let world_acc = (velocity - acc.previous_velocity) / dt - gravity;
            acc.reading = world.body_pose(body).rotation.inverse() * world_acc;
            acc.previous_velocity = velocity;
        }
    }

    /// The last reading of the first accelerometer (`ACC`, m/s², in its body's frame: the torso's on the
    /// NAO); zero if the model declares none.
    pub fn accelerometer(&self) -> Vec3 {
        self.accelerometer_reading(0).unwrap_or_else(Vec3::zeros)
    }

    /// The last reading of accelerometer `index` (in the model's declaration order of accelerometers).
    pub fn accelerometer_reading(&self, index: usize) -> Option<Vec3> {
        self.accelerometers.get(index).map(|a| a.reading)
    }

    /// The torso angular velocity in the torso frame in deg/s (`GYR` on the NAO).
    pub fn gyro_deg(&self, world: &World) -> Vec3 {
        self.gyro_deg_of(world, 0)
    }

    /// The angular velocity of body `body` (index into the model's bodies) in its own frame, deg/s.
    pub fn gyro_deg_of(&self, world: &World, body: usize) -> Vec3 {
        let id = self.bodies[body];
        let omega = world.body_pose(id).rotation.inverse() * world.body_angvel(id);
        omega.map(f64::to_degrees)
    }

    /// Reads the force resistance perceptors from the contacts of the last step. Call it once after each step.
    ///
    /// A foot whose body the world has auto-disabled keeps touching the ground but is not stepped, so its
    /// contact forces are not recomputed; the original then reports the last forces it computed (ODE leaves the
    /// joint feedback untouched), and so do we.
    ///
    /// Contacts with the geoms in `unfelt` are not counted. In SimSpark only the first geom of an ODE pair
    /// runs its contact handler (`ContactJointHandler` is not a symmetric handler), and only a foot's own
    /// handler attaches the contact joint's feedback to its perceptor. ODE's hash space gives the pair
    /// first to the geom whose bounding box sits at the lower hash level, so the ball (0.084 m across, level
    /// -3) comes first against any part of a robot (whose space spans 0.25 m or more, level -1 or above),
    /// and its handler makes that contact: the foot pushes the ball, but its FRP reads nothing of it. Against
    /// the ground plane (infinite, ODE's "big boxes", tested last with the robot part first) and the goals
    /// (a larger space) the foot comes first and feels them. Pass the ball's geom here.
    pub fn update_force_sensors(&mut self, world: &World, unfelt: &[GeomId]) {
        let frps = self.model.frps();
        // Sleeping feet are scanned too: a robot moved while asleep stays asleep (`World::place_body`), and a
        // foot lifted off the ground that way loses its reading, as in the original, whose contact list
        // is rebuilt by every collision pass while the forces of a sleeping foot's contacts stay as they were.
        // Each sensor's contacts through the world's per-geom index (in contact order, so the sums
        // are the same as over a scan of all contacts, which cost every robot the whole field's).
        for (index, frp) in frps.iter().enumerate() {
            let mut sum = ContactSum::default();
            if let Some(g) = self.geoms[frp.body] {
                for contact in world.geom_contacts(g) {
                    if !unfelt.contains(&contact.other) {
                        sum.add(contact.point.coords, contact.force);
                    }
                }
            }
            let body = self.bodies[frp.body];
            let fresh = sum.value(&world.body_pose(body));
            self.frp_values[index] = match (fresh, self.frp_values[index]) {
                (Some(_), Some(stale)) if !world.body_enabled(body) => Some(stale),
                (fresh, _) => fresh,
            };
        }
    }

    /// Force resistance perceptor `index` (model order: rf, lf, then rf1, lf1 on type 4) as of the last
    /// [`Robot::update_force_sensors`]: the force-weighted centre and the sum of the contact forces on that
    /// foot, in the foot frame; `None` when the foot touches nothing (the original then sends no `FRP`).
    pub fn frp(&self, index: usize) -> Option<FrpValue> {
        self.frp_values.get(index).copied().flatten()
    }

    /// Total mass of the robot's bodies in the world (kg).
    pub fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }

    /// Keeps the torso's drag of the current velocities for the next step, as the original does when an
    /// effector moves the robot: SimSpark runs `PrePhysicsUpdate` depth first in scene order
    /// (`BaseNode::PrePhysicsUpdate`), and in `nao_hetero.rsg` the torso's `DragController` (F = -linear v,
    /// tau = -angular w, `DragController::PrePhysicsUpdateInternal`, added to ODE's force accumulator) comes
    /// before the agent's effectors (`init`, `beam`), every other part's after them. So the torso carries the
    /// drag of its velocity before the placement into the step after it (moving a body leaves ODE's
    /// accumulated force alone), while the other parts see their zeroed velocities. Call it just before the
    /// placement.
    pub fn keep_torso_drag(&self, world: &mut World) {
        let torso = self.torso();
        let drag = self.model.drag();
        let (v, w) = (world.body_linvel(torso), world.body_angvel(torso));
        world.add_force(torso, -v * drag.linear);
        world.add_torque(torso, -w * drag.angular);
    }

    /// Moves the whole robot as the original's `SoccerBase::MoveAndRotateAgent` does, in its single
    /// precision (see [`crate::single`]): the torso to `position`, turned to the world yaw `angle_deg`
    /// (degrees; `beam`'s angle plus -90 for the left team), every body kept relative to it as read in
    /// `float`, all velocities zero.
    pub fn move_and_rotate_single(&self, world: &mut World, position: [f32; 3], angle_deg: f32) {
        let poses: Vec<Iso3> = self.bodies.iter().map(|&b| world.body_pose(b)).collect();
        let moved = crate::single::move_and_rotate(&poses, 0, position, angle_deg);
        // Like `move_upright`, the original's move wakes nothing (ODE's bare setters).
        for (&body, pose) in self.bodies.iter().zip(moved) {
            world.place_body(body, pose);
            world.stop_body(body);
        }
    }

    /// Moves the whole robot rigidly so that the torso stands upright at `position` facing `yaw` (world yaw of
    /// the robot frame), keeping all joint angles and zeroing every velocity, as `beam` and the trainer's agent
    /// move do in the original (`SoccerBase::MoveAndRotateAgent`). Like it, the move wakes nothing
    /// ([`World::place_body`]): a robot at rest stays asleep where it is put until a command wakes it.
    pub fn move_upright(&self, world: &mut World, position: Vec3, yaw: f64) {
        let target = Iso3::from_parts(position.into(), upright(yaw));
        let relative = target * self.torso_pose(world).inverse();
        self.move_rigidly(world, relative);
    }

    /// Moves the whole robot rigidly without turning it so that its torso is at `torso`, zeroing every
    /// velocity and waking nothing, as the original's `SoccerBase::MoveAgent` (the trainer's `agent (pos
    /// ...)`, the referee's repositioning).
    pub fn move_to(&self, world: &mut World, torso: Vec3) {
        let shift = torso - self.torso_pose(world).translation.vector;
        self.move_rigidly(world, Iso3::translation(shift.x, shift.y, shift.z));
    }

    /// Applies the rigid move `relative` to every body and stops it, waking nothing (the original's
    /// agent moves: ODE's bare setters, no `dBodyEnable`).
    fn move_rigidly(&self, world: &mut World, relative: Iso3) {
        for &body in &self.bodies {
            let pose = relative * world.body_pose(body);
            world.place_body(body, pose);
            world.stop_body(body);
        }
    }
}
