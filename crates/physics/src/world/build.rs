//! Building a world: bodies, geoms and joints enter the model, with their first state beside.

use super::World;
use crate::body::{BodyModel, BodyState};
use crate::joint::{Fixed, Hinge, Joint, JointKind};
use crate::model::{Model, fresh_set_id};
use crate::solver::RowState;
use crate::{BodyDesc, BodyId, GeomDesc, GeomId, HingeDesc, Iso3, JointId};

/// The stand-in for a joint's unknown body a (the static world's frame).
fn static_body() -> BodyState {
    BodyState::from_desc(&BodyDesc::new(
        Iso3::identity(),
        crate::MassProps::sphere(1.0, 1.0),
    ))
}

/// Record that bodies `a` and `b` are joined (they never collide, and they share an island).
fn connect(model: &mut Model, a: usize, b: Option<usize>) {
    if let Some(b) = b {
        // Merge the two joint components under the smaller root (the smallest body of both).
        let (ra, rb) = (model.joint_root[a], model.joint_root[b]);
        let (keep, gone) = (ra.min(rb), ra.max(rb));
        for r in model.joint_root.iter_mut() {
            if *r == gone {
                *r = keep;
            }
        }
        for (x, y) in [(a, b), (b, a)] {
            let list = &mut model.connected[x];
            if let Err(p) = list.binary_search(&(y as u32)) {
                list.insert(p, y as u32);
            }
        }
    }
}

impl World {
    /// Add a rigid body (awake, at rest).
    pub fn add_body(&mut self, desc: BodyDesc) -> BodyId {
        let (model, state) = self.model_mut();
        model.bodies.push(BodyModel::from_desc(&desc));
        model.connected.push(Vec::new());
        model.joint_root.push(model.joint_root.len());
        state.bodies.push(BodyState::from_desc(&desc));
        BodyId((model.bodies.len() - 1) as u32)
    }

    /// Add a collision geom. A geom whose body id is unknown becomes static.
    pub fn add_geom(&mut self, mut desc: GeomDesc) -> GeomId {
        let (model, state) = self.model_mut();
        if desc.body.is_some_and(|b| b.index() >= model.bodies.len()) {
            desc.body = None;
        }
        model.geoms.push(desc);
        model.geoms_id = fresh_set_id();
        state.geom_poses.push(desc.offset);
        state.geom_enabled.push(true);
        let gi = model.geoms.len() - 1;
        state.update_geom_pose(model, gi);
        GeomId(gi as u32)
    }

    /// Add a hinge joint. Anchor and axis are taken in world coordinates at the current poses. A hinge
    /// naming an unknown body is kept but never acts.
    pub fn add_hinge(&mut self, desc: HingeDesc) -> JointId {
        let fallback = static_body();
        let bodies = &self.state.bodies;
        let a = bodies.get(desc.body_a.index()).unwrap_or(&fallback);
        let b = desc.body_b.and_then(|b| bodies.get(b.index()));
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
        let fallback = static_body();
        let bodies = &self.state.bodies;
        let a = bodies.get(body_a.index()).unwrap_or(&fallback);
        let b = body_b.and_then(|b| bodies.get(b.index()));
        let fixed = Fixed::new(a, b);
        self.push_joint(
            body_a.index(),
            body_b.map(|b| b.index()),
            JointKind::Fixed(fixed),
        )
    }

    fn push_joint(&mut self, a: usize, b: Option<usize>, kind: JointKind) -> JointId {
        let (model, state) = self.model_mut();
        let valid = a < model.bodies.len() && b.is_none_or(|b| b < model.bodies.len() && b != a);
        let (a, b) = if valid { (a, b) } else { (usize::MAX, None) };
        if valid {
            connect(model, a, b);
        }
        model.joints_id = fresh_set_id();
        model.joints.push(Joint {
            body_a: a,
            body_b: b,
            kind,
        });
        state.joint_states.push([RowState::Free; 6]);
        state.motor_velocities.push(0.0);
        state.hinge_angles.push(0.0);
        let ji = model.joints.len() - 1;
        state.refresh_hinge_angle(model, ji);
        JointId(ji as u32)
    }
}

#[cfg(test)]
mod tests {
    use crate::{BodyDesc, HingeDesc, Iso3, MassProps, Point3, Vec3, World, WorldParams};

    /// The joint components the islands start from: each body's root is the smallest body joined
    /// to it, also when a joint merges two components whose roots are not its bodies.
    #[test]
    fn joint_roots_are_the_smallest_body_of_each_joint_component() {
        let mut world = World::new(WorldParams::default());
        let bodies: Vec<_> = (0..6)
            .map(|i| {
                let pose = Iso3::translation(i as f64, 0.0, 0.0);
                world.add_body(BodyDesc::new(pose, MassProps::sphere(1.0, 0.1)))
            })
            .collect();
        let hinge = |a: usize, b: Option<usize>| {
            HingeDesc::new(bodies[a], b.map(|b| bodies[b]), Point3::origin(), Vec3::z())
        };
        for (a, b) in [(3, Some(4)), (2, Some(1)), (4, Some(2)), (0, None)] {
            world.add_hinge(hinge(a, b));
        }
        assert_eq!(world.model().joint_root, vec![0, 1, 1, 1, 1, 5]);
    }
}
