//! The world: data sets (bodies, geoms, joints) and the one `step` that advances them.
//!
//! `step(h)` does, in this order (ODE's `dWorldStep` as rcssserver3d calls it):
//! 1. validate the state (non-finite -> error, the world is poisoned);
//! 2. collision detection: geom poses, broad phase, filtering, contact manifolds;
//! 3. auto-disable of bodies that have been idle (ODE's defaults);
//! 4. islands of bodies connected by joints and contacts; disabled islands are not stepped;
//! 5. per island: external forces (gravity, drag, user forces, explicit gyroscopic torque), constraint
//!    rows (joints, contacts), the boxed LCP, velocity update `v += h M^-1 (f_ext + J^T lambda)`, then
//!    position and quaternion update with the new velocities;
//! 6. contact force feedback, clearing of force accumulators, a final finiteness check.

use crate::body::Body;
use crate::collision::{self, Contact, ContactFeedback, RawContact};
use crate::joint::{Fixed, Hinge, Joint, JointKind, plane_space};
use crate::solver::{
    ConstraintNode, IslandBody, Row, RowState, SolverStats, constraint_accelerations, solve_island,
};
use crate::{
    BodyDesc, BodyId, GeomDesc, GeomId, HingeDesc, Iso3, JointId, Mat3, PhysicsError, Quat,
    SurfaceParams, Vec3, WorldParams,
};
use nalgebra::Vector6;

type V6 = Vector6<f64>;

#[derive(Debug, Clone)]
struct Geom {
    desc: GeomDesc,
    pose: Iso3,
    /// ODE's `dGeomEnable`/`dGeomDisable`: a disabled geom collides with nothing.
    enabled: bool,
}

/// What a constraint node stands for, to route its forces back.
#[derive(Debug, Clone, Copy)]
enum NodeOrigin {
    Joint(usize),
    /// Contact index, and whether the node's body a is the contact's geom a's body.
    Contact(usize, bool),
}

/// Key of a contact row set for warm starting: (geom a, geom b, index within the pair).
type ContactKey = (u32, u32, u32);

/// A simulated world. `Clone` takes a full snapshot; stepping is bit-deterministic.
#[derive(Debug, Clone)]
pub struct World {
    params: WorldParams,
    bodies: Vec<Body>,
    geoms: Vec<Geom>,
    joints: Vec<Joint>,
    /// Per body: the bodies joined to it by a joint (sorted), which it never collides with.
    connected: Vec<Vec<u32>>,
    contacts: Vec<Contact>,
    /// The contacts of each geom (indices into `contacts`, in contact order), so that a geom's
    /// contacts are found without scanning all of them (every robot reads its feet's each cycle).
    contacts_by_geom: Grouped,
    contact_keys: Vec<ContactKey>,
    contact_surfaces: Vec<SurfaceParams>,
    joint_states: Vec<[RowState; 6]>,
    /// Hinge angles at the current poses (0 for fixed joints), refreshed after every step and every
    /// teleport: the step's stop test and `hinge_angle` share one computation.
    hinge_angles: Vec<f64>,
    contact_states: Vec<(ContactKey, [RowState; 6])>,
    poisoned: bool,
    /// A motor velocity was set to a non-finite value since the last step (the step reports it).
    check_motor_velocities: bool,
    time: f64,
    stats: SolverStats,
    scratch: Scratch,
}

/// Buffers reused from step to step.
#[derive(Debug, Clone, Default)]
struct Scratch {
    ws: crate::solver::Workspace,
    raw: Vec<RawContact>,
    parent: Vec<usize>,
    island_of: Vec<usize>,
    local: Vec<usize>,
    island: IslandScratch,
    pairs: Vec<(usize, usize)>,
    /// Bounding boxes of the bounded geoms in last step's sweep order (nearly sorted again this step),
    /// and the geom count they were built for.
    boxes: Vec<(Vec3, Vec3, usize)>,
    boxes_for_geoms: usize,
    unbounded: Vec<usize>,
    attached: Vec<bool>,
    islands: IslandLists,
    /// Next step's contact warm-start states, filled while this step's are read.
    contact_states_next: Vec<(ContactKey, [RowState; 6])>,
}

/// Bodies, joints and contacts grouped by island (each list in index order), reused across steps.
#[derive(Debug, Clone, Default)]
struct IslandLists {
    /// Island of each body, numbered in order of the island's smallest body.
    body_island: Vec<usize>,
    /// Island number of each union-find root.
    root_slot: Vec<usize>,
    members: Grouped,
    joints: Grouped,
    contacts: Grouped,
}

/// Items grouped by key with a stable counting sort: group g is `items[start[g]..start[g + 1]]`.
#[derive(Debug, Clone, Default)]
struct Grouped {
    start: Vec<usize>,
    items: Vec<usize>,
    fill: Vec<usize>,
}

impl Grouped {
    /// Group `(key, item)` pairs (keys below `groups`), keeping the given order within a group.
    fn build(&mut self, groups: usize, pairs: impl Iterator<Item = (usize, usize)> + Clone) {
        self.start.clear();
        self.start.resize(groups + 1, 0);
        for (g, _) in pairs.clone() {
            self.start[g + 1] += 1;
        }
        for g in 0..groups {
            self.start[g + 1] += self.start[g];
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..groups]);
        self.items.clear();
        self.items.resize(self.start[groups], 0);
        for (g, item) in pairs {
            self.items[self.fill[g]] = item;
            self.fill[g] += 1;
        }
    }

    /// The items of group `g`.
    fn group(&self, g: usize) -> &[usize] {
        &self.items[self.start[g]..self.start[g + 1]]
    }
}

/// Buffers of one island's step, reused across islands and steps.
#[derive(Debug, Clone, Default)]
struct IslandScratch {
    nodes: Vec<ConstraintNode>,
    origins: Vec<NodeOrigin>,
    extra_torque: Vec<Vec3>,
    bodies: Vec<IslandBody>,
    lambda: Vec<[f64; 6]>,
    constraint_force: Vec<V6>,
    states: Vec<[RowState; 6]>,
    /// Rotation matrix of each island body (island-local), computed once for the joint rows and the
    /// world inertias.
    rots: Vec<Mat3>,
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let ra = find(parent, a);
    let rb = find(parent, b);
    // The smaller index becomes the root, so island order never depends on insertion order.
    if ra < rb {
        parent[rb] = ra;
    } else if rb < ra {
        parent[ra] = rb;
    }
}

impl World {
    /// An empty world.
    pub fn new(params: WorldParams) -> World {
        World {
            params,
            bodies: Vec::new(),
            geoms: Vec::new(),
            joints: Vec::new(),
            connected: Vec::new(),
            contacts: Vec::new(),
            contacts_by_geom: Grouped::default(),
            contact_keys: Vec::new(),
            contact_surfaces: Vec::new(),
            joint_states: Vec::new(),
            hinge_angles: Vec::new(),
            contact_states: Vec::new(),
            poisoned: false,
            check_motor_velocities: false,
            time: 0.0,
            stats: SolverStats::default(),
            scratch: Scratch::default(),
        }
    }

    /// The world's parameters.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }

    /// Simulated time (sum of the step sizes so far).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Solver counters of the last step.
    pub fn stats(&self) -> SolverStats {
        self.stats
    }

    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    /// Number of geoms.
    pub fn geom_count(&self) -> usize {
        self.geoms.len()
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.joints.len()
    }

    /// True once a non-finite state was detected; the world then refuses to step.
    pub fn is_poisoned(&self) -> bool {
        self.poisoned
    }

    /// Add a rigid body (awake, at rest).
    pub fn add_body(&mut self, desc: BodyDesc) -> BodyId {
        self.bodies.push(Body::from_desc(&desc));
        self.connected.push(Vec::new());
        BodyId((self.bodies.len() - 1) as u32)
    }

    /// Add a collision geom. A geom whose body id is unknown becomes static.
    pub fn add_geom(&mut self, mut desc: GeomDesc) -> GeomId {
        if desc.body.is_some_and(|b| b.index() >= self.bodies.len()) {
            desc.body = None;
        }
        self.geoms.push(Geom {
            desc,
            pose: desc.offset,
            enabled: true,
        });
        self.update_geom_pose(self.geoms.len() - 1);
        GeomId((self.geoms.len() - 1) as u32)
    }

    fn body(&self, b: BodyId) -> Option<&Body> {
        self.bodies.get(b.index())
    }

    fn static_body() -> Body {
        Body::from_desc(&BodyDesc::new(
            Iso3::identity(),
            crate::MassProps::sphere(1.0, 1.0),
        ))
    }

    fn connect(&mut self, a: usize, b: Option<usize>) {
        if let Some(b) = b {
            for (x, y) in [(a, b), (b, a)] {
                let list = &mut self.connected[x];
                if let Err(p) = list.binary_search(&(y as u32)) {
                    list.insert(p, y as u32);
                }
            }
        }
    }

    /// Add a hinge joint. Anchor and axis are taken in world coordinates at the current poses. A hinge
    /// naming an unknown body is kept but never acts.
    pub fn add_hinge(&mut self, desc: HingeDesc) -> JointId {
        let fallback = Self::static_body();
        let a = self.body(desc.body_a).unwrap_or(&fallback);
        let b = desc.body_b.and_then(|b| self.body(b));
        let hinge = Hinge::new(desc, a, b);
        let body_b = desc.body_b.map(|b| b.index());
        self.push_joint(
            desc.body_a.index(),
            body_b,
            JointKind::Hinge(Box::new(hinge)),
        )
    }

    /// Add a fixed joint holding body a at its current pose relative to body b (or the world).
    pub fn add_fixed(&mut self, body_a: BodyId, body_b: Option<BodyId>) -> JointId {
        let fallback = Self::static_body();
        let a = self.body(body_a).unwrap_or(&fallback);
        let b = body_b.and_then(|b| self.body(b));
        let fixed = Fixed::new(a, b);
        self.push_joint(
            body_a.index(),
            body_b.map(|b| b.index()),
            JointKind::Fixed(fixed),
        )
    }

    fn push_joint(&mut self, a: usize, b: Option<usize>, kind: JointKind) -> JointId {
        let valid = a < self.bodies.len() && b.is_none_or(|b| b < self.bodies.len() && b != a);
        let (a, b) = if valid { (a, b) } else { (usize::MAX, None) };
        if valid {
            self.connect(a, b);
        }
        self.joints.push(Joint {
            body_a: a,
            body_b: b,
            kind,
        });
        self.joint_states.push([RowState::Free; 6]);
        self.hinge_angles.push(0.0);
        self.refresh_hinge_angle(self.joints.len() - 1);
        JointId((self.joints.len() - 1) as u32)
    }

    fn hinge(&self, j: JointId) -> Option<(&Hinge, &Body, Option<&Body>)> {
        let joint = self.joints.get(j.index())?;
        let JointKind::Hinge(h) = &joint.kind else {
            return None;
        };
        let a = self.bodies.get(joint.body_a)?;
        let b = joint.body_b.and_then(|b| self.bodies.get(b));
        Some((h, a, b))
    }

    /// Set a hinge's motor target velocity (rad/s; ODE's `dParamVel`). A non-zero target wakes the
    /// joint's bodies (an auto-disabled robot starts moving when commanded). Unknown or fixed joints are
    /// ignored.
    pub fn set_hinge_velocity(&mut self, j: JointId, target_rad_per_s: f64) {
        let Some(joint) = self.joints.get_mut(j.index()) else {
            return;
        };
        if let JointKind::Hinge(h) = &mut joint.kind {
            h.velocity = target_rad_per_s;
            if !target_rad_per_s.is_finite() {
                self.check_motor_velocities = true;
            }
            if target_rad_per_s != 0.0 {
                let (a, b) = (joint.body_a, joint.body_b);
                for body in [Some(a), b].into_iter().flatten() {
                    if let Some(body) = self.bodies.get_mut(body) {
                        wake(body);
                    }
                }
            }
        }
    }

    /// The commanded motor velocity of a hinge (0 for unknown joints).
    pub fn hinge_velocity(&self, j: JointId) -> f64 {
        self.hinge(j).map_or(0.0, |(h, _, _)| h.velocity)
    }

    /// The hinge angle in radians like `dJointGetHingeAngle` (0 for unknown joints).
    pub fn hinge_angle(&self, j: JointId) -> f64 {
        self.hinge_angles.get(j.index()).copied().unwrap_or(0.0)
    }

    fn refresh_hinge_angle(&mut self, ji: usize) {
        let angle = match self.joints.get(ji) {
            Some(Joint {
                body_a,
                body_b,
                kind: JointKind::Hinge(h),
            }) => match self.bodies.get(*body_a) {
                Some(a) => h.angle(a, body_b.and_then(|b| self.bodies.get(b))),
                None => 0.0,
            },
            _ => 0.0,
        };
        if let Some(slot) = self.hinge_angles.get_mut(ji) {
            *slot = angle;
        }
    }

    /// Refresh the angles of the hinges attached to body `b` (after it was teleported). Only
    /// these can have changed; the others keep their cached angles (a trainer holding the ball in
    /// place every cycle must not cost an `atan2` per hinge of every robot).
    fn refresh_hinge_angles_of(&mut self, b: usize) {
        for ji in 0..self.joints.len() {
            let j = &self.joints[ji];
            if j.body_a == b || j.body_b == Some(b) {
                self.refresh_hinge_angle(ji);
            }
        }
    }

    /// Refresh the angles of hinges with an awake body (sleeping bodies did not move this step).
    fn refresh_moving_hinge_angles(&mut self) {
        for ji in 0..self.joints.len() {
            let j = &self.joints[ji];
            let awake = |b: usize| self.bodies.get(b).is_some_and(|x| x.enabled);
            if awake(j.body_a) || j.body_b.is_some_and(awake) {
                self.refresh_hinge_angle(ji);
            }
        }
    }

    /// The hinge angle rate in rad/s like `dJointGetHingeAngleRate` (0 for unknown joints).
    pub fn hinge_rate(&self, j: JointId) -> f64 {
        self.hinge(j).map_or(0.0, |(h, a, b)| h.rate(a, b))
    }

    /// The hinge's description as created (stops, motor limits).
    pub fn hinge_desc(&self, j: JointId) -> Option<HingeDesc> {
        self.hinge(j).map(|(h, _, _)| h.desc)
    }

    /// Change a hinge's stops (rad).
    pub fn set_hinge_stops(&mut self, j: JointId, lo: f64, hi: f64) {
        if let Some(Joint {
            kind: JointKind::Hinge(h),
            ..
        }) = self.joints.get_mut(j.index())
        {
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
        self.body(b).map_or(Iso3::identity(), Body::pose)
    }

    /// Move a body (teleport). Wakes it.
    pub fn set_body_pose(&mut self, b: BodyId, pose: Iso3) {
        if let Some(body) = self.bodies.get_mut(b.index()) {
            body.pos = pose.translation.vector;
            body.rot = pose.rotation;
            body.touched = true;
            wake(body);
            self.refresh_hinge_angles_of(b.index());
            // Geom poses are kept current (the step updates those of the bodies it moved).
            for gi in 0..self.geoms.len() {
                if self.geoms[gi].desc.body == Some(b) {
                    self.update_geom_pose(gi);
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
        if let Some(body) = self.bodies.get_mut(b.index()) {
            body.lin_vel = lin;
            body.ang_vel = ang;
            body.touched = true;
            wake(body);
        }
    }

    /// Mass of a body (0 for unknown ids).
    pub fn body_mass(&self, b: BodyId) -> f64 {
        self.body(b).map_or(0.0, |x| x.mass)
    }

    /// Add a force at the centre of mass for the next step (cleared after it).
    pub fn add_force(&mut self, b: BodyId, f: Vec3) {
        if let Some(body) = self.bodies.get_mut(b.index()) {
            body.force += f;
            body.touched = true;
        }
    }

    /// Add a torque (world frame) for the next step.
    pub fn add_torque(&mut self, b: BodyId, t: Vec3) {
        if let Some(body) = self.bodies.get_mut(b.index()) {
            body.torque += t;
            body.touched = true;
        }
    }

    /// Add a force applied at a world point for the next step.
    pub fn add_force_at_point(&mut self, b: BodyId, f: Vec3, point: crate::Point3) {
        if let Some(body) = self.bodies.get_mut(b.index()) {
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
        if let Some(body) = self.bodies.get_mut(b.index()) {
            body.enabled = false;
        }
    }

    /// Switch a geom's collisions on or off (ODE's `dGeomEnable`/`dGeomDisable`); with the bodies put to
    /// sleep this takes a robot out of the game without removing anything.
    pub fn set_geom_enabled(&mut self, g: GeomId, enabled: bool) {
        if let Some(geom) = self.geoms.get_mut(g.index()) {
            geom.enabled = enabled;
        }
    }

    /// Whether a geom takes part in collisions.
    pub fn geom_enabled(&self, g: GeomId) -> bool {
        self.geoms.get(g.index()).is_some_and(|x| x.enabled)
    }

    /// Wake a body up.
    pub fn enable_body(&mut self, b: BodyId) {
        if let Some(body) = self.bodies.get_mut(b.index()) {
            wake(body);
        }
    }

    /// World pose of a geom as of the last step (or creation).
    pub fn geom_pose(&self, g: GeomId) -> Iso3 {
        self.geoms
            .get(g.index())
            .map_or(Iso3::identity(), |x| x.pose)
    }

    /// The body a geom is attached to.
    pub fn geom_body(&self, g: GeomId) -> Option<BodyId> {
        self.geoms.get(g.index()).and_then(|x| x.desc.body)
    }

    /// All contacts of the last step with their forces.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// The contacts of the last step that involve geom `g`, with the force applied on `g`.
    pub fn geom_contacts(&self, g: GeomId) -> impl Iterator<Item = ContactFeedback> + '_ {
        let own: &[usize] = if g.index() + 1 < self.contacts_by_geom.start.len() {
            self.contacts_by_geom.group(g.index())
        } else {
            &[]
        };
        own.iter().filter_map(move |&ci| {
            let c = &self.contacts[ci];
            if c.geom_a == g {
                Some(ContactFeedback {
                    point: c.point,
                    force: c.force_on_a,
                })
            } else if c.geom_b == g {
                Some(ContactFeedback {
                    point: c.point,
                    force: -c.force_on_a,
                })
            } else {
                None
            }
        })
    }

    fn update_geom_pose(&mut self, gi: usize) {
        let g = &mut self.geoms[gi];
        g.pose = match g.desc.body.and_then(|b| self.bodies.get(b.index())) {
            Some(body) => body.pose() * g.desc.offset,
            None => g.desc.offset,
        };
    }

    fn poison(&mut self, what: String) -> PhysicsError {
        self.poisoned = true;
        PhysicsError::NonFinite(what)
    }

    /// Check what changed since the last step: the bodies created or changed from outside (a step
    /// leaves every body it moved checked, and a body it did not move unchanged) and, after a
    /// non-finite motor command, the motor velocities.
    fn validate(&mut self) -> Result<(), PhysicsError> {
        // One pass: check each touched body and clear its flag (after an error the world is
        // poisoned, so flags left set do not matter).
        let mut bad = None;
        for (i, b) in self.bodies.iter_mut().enumerate() {
            if !b.touched {
                continue;
            }
            let finite = if b.enabled {
                b.is_finite()
            } else {
                b.forces_finite()
            };
            if !(b.mass > 0.0 && b.mass.is_finite() && b.inertia_valid && finite) {
                bad = Some(i);
                break;
            }
            b.touched = false;
        }
        if let Some(i) = bad {
            let b = &self.bodies[i];
            self.poisoned = true;
            return Err(if !(b.mass > 0.0 && b.mass.is_finite()) {
                PhysicsError::InvalidBody(format!(
                    "body {i} has mass {} (must be positive and finite)",
                    b.mass
                ))
            } else if !b.inertia_valid {
                PhysicsError::InvalidBody(format!(
                    "body {i} has an inertia that is not symmetric positive definite: {:?}",
                    b.inertia
                ))
            } else {
                PhysicsError::NonFinite(format!("body {i} state before the step"))
            });
        }
        if !self.check_motor_velocities {
            return Ok(());
        }
        for (i, j) in self.joints.iter().enumerate() {
            if let JointKind::Hinge(h) = &j.kind
                && !h.velocity.is_finite()
            {
                return Err(self.poison(format!("joint {i} motor velocity")));
            }
        }
        self.check_motor_velocities = false;
        Ok(())
    }

    /// Advance the world by `h` seconds (rcssserver3d: 0.02). On a non-finite state the world is
    /// poisoned and every later call returns an error.
    pub fn step(&mut self, h: f64) -> Result<(), PhysicsError> {
        if self.poisoned {
            return Err(PhysicsError::Poisoned);
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(PhysicsError::InvalidStep(h));
        }
        self.validate()?;
        self.collide();
        self.auto_disable(h);
        self.stats = SolverStats::default();
        self.step_islands(h)?;
        // One pass: clear the force accumulators and find the first stepped body that came out
        // non-finite (sleeping bodies were not stepped, and were checked before the step).
        let mut bad = None;
        for (i, b) in self.bodies.iter_mut().enumerate() {
            b.force = Vec3::zeros();
            b.torque = Vec3::zeros();
            if bad.is_none() && b.enabled && !b.is_finite() {
                bad = Some(i);
            }
        }
        // Only the stepped (awake) bodies moved; static geoms and sleeping bodies keep their poses.
        for gi in 0..self.geoms.len() {
            let moved = self.geoms[gi]
                .desc
                .body
                .is_some_and(|b| self.bodies[b.index()].enabled);
            if moved {
                self.update_geom_pose(gi);
            }
        }
        self.refresh_moving_hinge_angles();
        self.time += h;
        match bad {
            Some(i) => Err(self.poison(format!("body {i} after the step"))),
            None => Ok(()),
        }
    }

    fn may_collide(&self, ga: &Geom, gb: &Geom) -> bool {
        if !ga.enabled || !gb.enabled {
            return false;
        }
        let (da, db) = (&ga.desc, &gb.desc);
        if da.body.is_none() && db.body.is_none() {
            return false;
        }
        if da.body.is_some() && da.body == db.body {
            return false;
        }
        if da.group != crate::CollisionGroup::NONE && da.group == db.group {
            return false;
        }
        // ODE's test: skip only if neither category meets the other's collide bits.
        if da.category_bits & db.collide_bits == 0 && db.category_bits & da.collide_bits == 0 {
            return false;
        }
        if let (Some(a), Some(b)) = (da.body, db.body) {
            if self.connected[a.index()]
                .binary_search(&(b.index() as u32))
                .is_ok()
            {
                return false;
            }
            // Two sleeping bodies need no contact (ODE skips pairs of disabled bodies).
            if !self.bodies[a.index()].enabled && !self.bodies[b.index()].enabled {
                return false;
            }
        }
        true
    }

    /// Contacts of the current poses. Geom poses are current already: the last step updated those
    /// of the bodies it moved, and a teleport updates the moved body's.
    fn collide(&mut self) {
        self.contacts.clear();
        self.contact_keys.clear();
        self.contact_surfaces.clear();
        let pairs = self.candidate_pairs();
        let max = self.params.max_contacts_per_pair.min(16);
        let mut raw = std::mem::take(&mut self.scratch.raw);
        for &(i, j) in &pairs {
            let (ga, gb) = (&self.geoms[i], &self.geoms[j]);
            raw.clear();
            collision::collide(
                &ga.desc.shape,
                &ga.pose,
                &gb.desc.shape,
                &gb.pose,
                max,
                &mut raw,
            );
            if raw.is_empty() {
                continue;
            }
            let surface = SurfaceParams::mix(&ga.desc.surface, &gb.desc.surface);
            for (k, c) in raw.iter().enumerate() {
                self.contacts.push(Contact {
                    geom_a: GeomId(i as u32),
                    geom_b: GeomId(j as u32),
                    point: c.point.into(),
                    normal: c.normal,
                    depth: c.depth.max(0.0),
                    force_on_a: Vec3::zeros(),
                });
                self.contact_keys.push((i as u32, j as u32, k as u32));
                self.contact_surfaces.push(surface);
            }
        }
        self.scratch.raw = raw;
        self.scratch.pairs = pairs;
        let contacts = &self.contacts;
        self.contacts_by_geom.build(
            self.geoms.len(),
            contacts
                .iter()
                .enumerate()
                .flat_map(|(ci, c)| [(c.geom_a.index(), ci), (c.geom_b.index(), ci)]),
        );
    }

    /// Geom pairs that pass the filters and whose bounding boxes overlap, sorted by (a, b) so the
    /// contact order does not depend on the broad phase. Sort-and-sweep along x for bounded geoms;
    /// unbounded ones (planes) are paired with every bounded geom.
    fn candidate_pairs(&mut self) -> Vec<(usize, usize)> {
        let mut pairs = std::mem::take(&mut self.scratch.pairs);
        pairs.clear();
        let mut boxes = std::mem::take(&mut self.scratch.boxes);
        let mut unbounded = std::mem::take(&mut self.scratch.unbounded);
        if self.scratch.boxes_for_geoms == self.geoms.len() {
            // Same geoms as last step: refresh the boxes in last step's order.
            for (lo, hi, i) in boxes.iter_mut() {
                let g = &self.geoms[*i];
                if let Some((l, h)) = collision::aabb(&g.desc.shape, &g.pose) {
                    (*lo, *hi) = (l, h);
                }
            }
        } else {
            boxes.clear();
            unbounded.clear();
            for (i, g) in self.geoms.iter().enumerate() {
                match collision::aabb(&g.desc.shape, &g.pose) {
                    Some((lo, hi)) => boxes.push((lo, hi, i)),
                    None => unbounded.push(i),
                }
            }
            self.scratch.boxes_for_geoms = self.geoms.len();
        }
        // Sweep along the horizontal axis with the larger spread (robots standing in a row share x).
        let spread = |k: usize| {
            let (lo, hi) = boxes
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), b| {
                    (lo.min(b.0[k]), hi.max(b.0[k]))
                });
            hi - lo
        };
        let axis = if spread(1) > spread(0) { 1 } else { 0 };
        let (o1, o2) = if axis == 0 { (1, 2) } else { (0, 2) };
        // Sorted by (low end, geom index), a total order, so the result does not depend on the order
        // the boxes come in; they come in last step's order, so an insertion sort has little to do.
        insertion_sort_by(&mut boxes, |a, b| {
            a.0[axis].total_cmp(&b.0[axis]).then(a.2.cmp(&b.2))
        });
        for (k, &(lo_a, hi_a, ia)) in boxes.iter().enumerate() {
            for &(lo_b, hi_b, ib) in &boxes[k + 1..] {
                if lo_b[axis] > hi_a[axis] {
                    break;
                }
                if lo_a[o1] > hi_b[o1]
                    || lo_b[o1] > hi_a[o1]
                    || lo_a[o2] > hi_b[o2]
                    || lo_b[o2] > hi_a[o2]
                {
                    continue;
                }
                let (i, j) = if ia < ib { (ia, ib) } else { (ib, ia) };
                if self.may_collide(&self.geoms[i], &self.geoms[j]) {
                    pairs.push((i, j));
                }
            }
        }
        for &u in &unbounded {
            let plane = collision::WorldPlane::of(&self.geoms[u].desc.shape, &self.geoms[u].pose);
            for &(lo, hi, ib) in &boxes {
                if plane.is_some_and(|p| collision::plane_clear_of_box(&p, &lo, &hi)) {
                    continue;
                }
                let (i, j) = if u < ib { (u, ib) } else { (ib, u) };
                if self.may_collide(&self.geoms[i], &self.geoms[j]) {
                    pairs.push((i, j));
                }
            }
        }
        pairs.sort_unstable();
        self.scratch.boxes = boxes;
        self.scratch.unbounded = unbounded;
        pairs
    }

    fn auto_disable(&mut self, h: f64) {
        let Some(ad) = self.params.auto_disable else {
            return;
        };
        let lin2 = ad.linear_threshold * ad.linear_threshold;
        let ang2 = ad.angular_threshold * ad.angular_threshold;
        // ODE never freezes a body in mid-air: only bodies attached to a joint or touching something
        // this step are considered.
        let mut attached = std::mem::take(&mut self.scratch.attached);
        attached.clear();
        attached.resize(self.bodies.len(), false);
        for j in &self.joints {
            if j.body_a != usize::MAX {
                attached[j.body_a] = true;
                if let Some(b) = j.body_b {
                    attached[b] = true;
                }
            }
        }
        for ci in 0..self.contacts.len() {
            let (a, b) = self.contact_bodies(ci);
            for body in [a, b].into_iter().flatten() {
                attached[body] = true;
            }
        }
        for (b, &attached) in self.bodies.iter_mut().zip(attached.iter()) {
            if !b.enabled || !attached {
                continue;
            }
            let idle = b.lin_vel.norm_squared() <= lin2 && b.ang_vel.norm_squared() <= ang2;
            if idle {
                b.idle_steps += 1;
                b.idle_time += h;
            } else {
                b.idle_steps = 0;
                b.idle_time = 0.0;
            }
            if b.idle_steps >= ad.idle_steps && b.idle_time >= ad.idle_time {
                b.enabled = false;
                b.lin_vel = Vec3::zeros();
                b.ang_vel = Vec3::zeros();
            }
        }
        self.scratch.attached = attached;
    }

    fn contact_bodies(&self, ci: usize) -> (Option<usize>, Option<usize>) {
        let c = &self.contacts[ci];
        let ba = self.geoms[c.geom_a.index()].desc.body.map(|b| b.index());
        let bb = self.geoms[c.geom_b.index()].desc.body.map(|b| b.index());
        (ba, bb)
    }

    fn step_islands(&mut self, h: f64) -> Result<(), PhysicsError> {
        let nb = self.bodies.len();
        let mut parent = std::mem::take(&mut self.scratch.parent);
        parent.clear();
        parent.extend(0..nb);
        for j in &self.joints {
            if j.body_a == usize::MAX {
                continue;
            }
            if let Some(b) = j.body_b {
                union(&mut parent, j.body_a, b);
            }
        }
        for ci in 0..self.contacts.len() {
            if let (Some(a), Some(b)) = self.contact_bodies(ci) {
                union(&mut parent, a, b);
            }
        }
        // Island members in body order; islands in order of their smallest body.
        let mut island_of = std::mem::take(&mut self.scratch.island_of);
        island_of.clear();
        island_of.extend((0..nb).map(|i| find(&mut parent, i)));
        let mut lists = std::mem::take(&mut self.scratch.islands);
        lists.root_slot.clear();
        lists.root_slot.resize(nb, usize::MAX);
        lists.body_island.clear();
        let mut island_count = 0;
        for &r in island_of.iter() {
            if lists.root_slot[r] == usize::MAX {
                lists.root_slot[r] = island_count;
                island_count += 1;
            }
            lists.body_island.push(lists.root_slot[r]);
        }
        let body_island = &lists.body_island;
        lists
            .members
            .build(island_count, body_island.iter().copied().zip(0..nb));
        lists.joints.build(
            island_count,
            self.joints
                .iter()
                .enumerate()
                .filter(|(_, j)| j.body_a != usize::MAX)
                .map(|(ji, j)| (body_island[j.body_a], ji)),
        );
        let geoms = &self.geoms;
        lists.contacts.build(
            island_count,
            self.contacts.iter().enumerate().filter_map(|(ci, c)| {
                let ba = geoms[c.geom_a.index()].desc.body.map(|b| b.index());
                let bb = geoms[c.geom_b.index()].desc.body.map(|b| b.index());
                ba.or(bb).map(|body| (body_island[body], ci))
            }),
        );
        let mut new_contact_states = std::mem::take(&mut self.scratch.contact_states_next);
        new_contact_states.clear();
        let mut local = std::mem::take(&mut self.scratch.local);
        local.clear();
        local.resize(nb, usize::MAX);
        let mut result = Ok(());
        for isl in 0..island_count {
            let bodies = lists.members.group(isl);
            if !bodies.iter().any(|&b| self.bodies[b].enabled) {
                continue;
            }
            for &b in bodies {
                if !self.bodies[b].enabled {
                    wake(&mut self.bodies[b]);
                }
            }
            for (k, &b) in bodies.iter().enumerate() {
                local[b] = k;
            }
            if let Err(e) = self.step_island(
                h,
                bodies,
                lists.joints.group(isl),
                lists.contacts.group(isl),
                &local,
                &mut new_contact_states,
            ) {
                result = Err(e);
                break;
            }
        }
        new_contact_states.sort_unstable_by_key(|x| x.0);
        self.scratch.contact_states_next =
            std::mem::replace(&mut self.contact_states, new_contact_states);
        self.scratch.islands = lists;
        self.scratch.parent = parent;
        self.scratch.island_of = island_of;
        self.scratch.local = local;
        result
    }

    fn step_island(
        &mut self,
        h: f64,
        bodies: &[usize],
        joints: &[usize],
        contacts: &[usize],
        local: &[usize],
        new_contact_states: &mut Vec<(ContactKey, [RowState; 6])>,
    ) -> Result<(), PhysicsError> {
        let mut scratch = std::mem::take(&mut self.scratch.island);
        let result = self.step_island_with(
            h,
            bodies,
            joints,
            contacts,
            local,
            new_contact_states,
            &mut scratch,
        );
        self.scratch.island = scratch;
        result
    }

    #[allow(clippy::too_many_arguments)]
    fn step_island_with(
        &mut self,
        h: f64,
        bodies: &[usize],
        joints: &[usize],
        contacts: &[usize],
        local: &[usize],
        new_contact_states: &mut Vec<(ContactKey, [RowState; 6])>,
        scratch: &mut IslandScratch,
    ) -> Result<(), PhysicsError> {
        let fps = 1.0 / h;
        let erp = self.params.erp;
        let cfm = self.params.cfm;
        let IslandScratch {
            nodes,
            origins,
            extra_torque,
            bodies: island_bodies,
            lambda,
            constraint_force,
            states,
            rots,
        } = scratch;
        rots.clear();
        for &bi in bodies {
            rots.push(self.bodies[bi].rot.to_rotation_matrix().into_inner());
        }
        // Nodes are reused in place (a node is 800 bytes; clearing and pushing would zero each anew).
        let mut used = 0;
        origins.clear();
        extra_torque.clear();
        extra_torque.resize(bodies.len(), Vec3::zeros());
        for &ji in joints {
            let joint = &self.joints[ji];
            let a = &self.bodies[joint.body_a];
            let b = joint.body_b.map(|b| &self.bodies[b]);
            let node = next_node(
                nodes,
                &mut used,
                local[joint.body_a],
                joint.body_b.map(|b| local[b]),
            );
            node.rigid = true;
            match &joint.kind {
                JointKind::Hinge(hinge) => {
                    let angle = self.hinge_angles[ji];
                    let rot_a = &rots[local[joint.body_a]];
                    let b = b.map(|b| (b, &rots[local[joint.body_b.unwrap_or(0)]]));
                    if let Some(t) = hinge.rows(a, rot_a, b, angle, fps, erp, cfm, node) {
                        extra_torque[local[joint.body_a]] += t;
                        if let Some(bb) = joint.body_b {
                            extra_torque[local[bb]] -= t;
                        }
                    }
                }
                JointKind::Fixed(fixed) => fixed.rows(a, b, fps, erp, cfm, node),
            }
            node.finish();
            origins.push(NodeOrigin::Joint(ji));
        }
        for &ci in contacts {
            let (ba, bb) = self.contact_bodies(ci);
            let c = &self.contacts[ci];
            // Body a of the node must be dynamic; flip the normal if geom a is static.
            let (na, nbody, normal, a_is_geom_a) = match (ba, bb) {
                (Some(a), b) => (a, b, c.normal, true),
                (None, Some(b)) => (b, None, -c.normal, false),
                (None, None) => continue,
            };
            let surface = &self.contact_surfaces[ci];
            let node = next_node(nodes, &mut used, local[na], nbody.map(|b| local[b]));
            self.contact_rows(c, surface, na, nbody, &normal, fps, node);
            node.finish();
            origins.push(NodeOrigin::Contact(ci, a_is_geom_a));
        }
        // External forces: user forces, gravity, drag, gyroscopic torque, motor-at-stop torques.
        let gravity = self.params.gravity;
        let gyro = self.params.gyroscopic;
        island_bodies.clear();
        for (k, &bi) in bodies.iter().enumerate() {
            island_bodies.push(island_body(
                &self.bodies[bi],
                &rots[k],
                &extra_torque[k],
                gravity,
                gyro,
            ));
        }
        let nodes = &nodes[..used];
        // The solver sets every force of `lambda` and `constraint_accelerations` every entry of
        // `constraint_force`; an island without constraints gets none.
        lambda.resize(nodes.len(), [0.0; 6]);
        if nodes.is_empty() {
            constraint_force.clear();
            constraint_force.resize(bodies.len(), V6::zeros());
        } else {
            states.clear();
            for o in origins.iter() {
                states.push(match *o {
                    NodeOrigin::Joint(ji) => self.joint_states[ji],
                    NodeOrigin::Contact(ci, _) => {
                        let key = self.contact_keys[ci];
                        self.contact_states
                            .binary_search_by_key(&key, |x| x.0)
                            .map_or([RowState::Free; 6], |p| self.contact_states[p].1)
                    }
                });
            }
            let outcome = solve_island(
                island_bodies,
                nodes,
                h,
                states,
                lambda,
                self.params.tree_solver,
                &mut self.scratch.ws,
            )
            .ok_or_else(|| {
                self.poisoned = true;
                PhysicsError::NonFinite("singular constraint system".into())
            })?;
            self.stats.islands += 1;
            self.stats.rows += nodes.iter().map(|n| n.len).sum::<usize>();
            self.stats.factorizations += outcome.factorizations;
            self.stats.capped += usize::from(outcome.capped);
            let all_bodies = &self.bodies;
            let inv_mass_times = |k: usize, f: &V6| {
                let (lin, ang) = (f.fixed_rows::<3>(0).into(), f.fixed_rows::<3>(3).into());
                inv_mass_times(&all_bodies[bodies[k]], &rots[k], &lin, &ang)
            };
            constraint_accelerations(
                island_bodies,
                inv_mass_times,
                nodes,
                lambda,
                &self.scratch.ws,
                &outcome,
                constraint_force,
            );
            for (k, node) in nodes.iter().enumerate() {
                match origins[k] {
                    NodeOrigin::Joint(ji) => self.joint_states[ji] = states[k],
                    NodeOrigin::Contact(ci, a_is_geom_a) => {
                        // Linear part of J_a^T lambda: the force this contact puts on body a.
                        let mut lin = Vec3::zeros();
                        for (r, lam) in lambda[k].iter().enumerate().take(node.len) {
                            for j in 0..3 {
                                lin[j] += node.ja[(r, j)] * lam;
                            }
                        }
                        self.contacts[ci].force_on_a = if a_is_geom_a { lin } else { -lin };
                        new_contact_states.push((self.contact_keys[ci], states[k]));
                    }
                }
            }
        }
        // Semi-implicit Euler: velocities first, then positions with the new velocities.
        for (k, &bi) in bodies.iter().enumerate() {
            let ib = &island_bodies[k];
            // v += h M^-1 (f_ext + J^T lambda), the constraint part as the solver computed it.
            let acc = ib.free_acc + constraint_force[k];
            let b = &mut self.bodies[bi];
            b.lin_vel += Vec3::new(acc[0], acc[1], acc[2]) * h;
            b.ang_vel += Vec3::new(acc[3], acc[4], acc[5]) * h;
            integrate_pose(b, h);
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn contact_rows(
        &self,
        c: &Contact,
        surface: &SurfaceParams,
        a: usize,
        b: Option<usize>,
        normal: &Vec3,
        fps: f64,
        node: &mut ConstraintNode,
    ) {
        let ba = &self.bodies[a];
        let bb = b.map(|b| &self.bodies[b]);
        let p = c.point.coords;
        let ra = p - ba.pos;
        let rb = bb.map(|x| p - x.pos);
        let make = |dir: &Vec3, cfm: f64| -> Row {
            let mut row = Row::equality(cfm);
            row.set_a(dir, &ra.cross(dir));
            if let Some(rb) = &rb {
                row.set_b(&-dir, &-rb.cross(dir));
            }
            row
        };
        let world_cfm = self.params.cfm;
        let erp = surface.soft_erp.unwrap_or(self.params.erp);
        let mut n_row = make(normal, surface.soft_cfm.unwrap_or(world_cfm));
        n_row.lo = 0.0;
        n_row.hi = f64::INFINITY;
        let depth = (c.depth - self.params.contact_surface_layer).max(0.0);
        n_row.c = fps * erp * depth;
        if let Some((bounce, bounce_vel)) = surface.bounce {
            // Approach speed along the normal at the start of the step.
            let mut outgoing = normal.dot(&(ba.lin_vel + ba.ang_vel.cross(&ra)));
            if let (Some(bb), Some(rb)) = (bb, &rb) {
                outgoing -= normal.dot(&(bb.lin_vel + bb.ang_vel.cross(rb)));
            }
            if bounce_vel >= 0.0 && -outgoing > bounce_vel {
                n_row.c = n_row.c.max(-bounce * outgoing);
            }
        }
        node.push(n_row);
        let (t1, t2) = plane_space(normal);
        let slip = surface.slip.unwrap_or(world_cfm);
        let mu = surface.mu.max(0.0);
        for t in [t1, t2] {
            let mut row = make(&t, slip);
            row.lo = -mu;
            row.hi = mu;
            node.push(row);
        }
    }
}

/// The next constraint node of the island's buffer: a used one made ready in place, or a new one.
fn next_node<'a>(
    nodes: &'a mut Vec<ConstraintNode>,
    used: &mut usize,
    a: usize,
    b: Option<usize>,
) -> &'a mut ConstraintNode {
    if *used < nodes.len() {
        nodes[*used].reuse(a, b);
    } else {
        nodes.push(ConstraintNode::new(a, b));
    }
    *used += 1;
    &mut nodes[*used - 1]
}

fn wake(body: &mut Body) {
    // A sleeping body was last checked with its forces only; check all of it before it moves.
    if !body.enabled {
        body.touched = true;
    }
    body.enabled = true;
    body.idle_steps = 0;
    body.idle_time = 0.0;
}

/// What the solver needs of body `b`: its world inertia, velocity and `M^-1 f` of the external
/// forces (user forces, gravity, drag, the explicit gyroscopic torque, motor-at-stop torques).
#[inline(always)]
fn island_body(b: &Body, r: &Mat3, extra_torque: &Vec3, gravity: Vec3, gyro: bool) -> IslandBody {
    let inertia = world_inertia(r, &b.inertia);
    let f = b.force + gravity * b.mass - b.lin_vel * b.linear_drag;
    let mut t = b.torque - b.ang_vel * b.angular_drag + extra_torque;
    if gyro {
        t -= b.ang_vel.cross(&(inertia * b.ang_vel));
    }
    IslandBody {
        mass: b.mass,
        inertia,
        free_acc: inv_mass_times(b, r, &f, &t),
        vel: V6::new(
            b.lin_vel.x,
            b.lin_vel.y,
            b.lin_vel.z,
            b.ang_vel.x,
            b.ang_vel.y,
            b.ang_vel.z,
        ),
    }
}

/// `M^-1 (f, t)` for body `b` with rotation matrix `r`, through the body frame: cheaper than
/// forming the world inverse inertia.
#[inline(always)]
fn inv_mass_times(b: &Body, r: &Mat3, f: &Vec3, t: &Vec3) -> V6 {
    let lin = f / b.mass;
    let ang = r * (b.inv_inertia * r.tr_mul(t));
    V6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// Sort `v` by `cmp` with an insertion sort: linear time on nearly sorted input (the broad phase's
/// boxes in last step's order).
fn insertion_sort_by<T: Copy>(v: &mut [T], mut cmp: impl FnMut(&T, &T) -> std::cmp::Ordering) {
    for k in 1..v.len() {
        let x = v[k];
        let mut at = k;
        while at > 0 && cmp(&v[at - 1], &x) == std::cmp::Ordering::Greater {
            v[at] = v[at - 1];
            at -= 1;
        }
        v[at] = x;
    }
}

/// The world inertia `R I R^T`, each symmetric pair of entries computed once (so it is exactly
/// symmetric).
fn world_inertia(r: &Mat3, body_inertia: &Mat3) -> Mat3 {
    let ri = r * body_inertia;
    let e = |i: usize, j: usize| {
        ri[(i, 0)] * r[(j, 0)] + ri[(i, 1)] * r[(j, 1)] + ri[(i, 2)] * r[(j, 2)]
    };
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Mat3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// Position and orientation update with the (new) velocities, like ODE's `dxStepBody` without finite
/// rotation mode: `q += h/2 [0, w] q`, then normalise.
fn integrate_pose(b: &mut Body, h: f64) {
    b.pos += b.lin_vel * h;
    let w = b.ang_vel;
    let q = b.rot.into_inner();
    let wq = nalgebra::Quaternion::new(0.0, w.x, w.y, w.z) * q;
    let next = q + wq * (0.5 * h);
    b.rot = Quat::new_normalize(next);
}
