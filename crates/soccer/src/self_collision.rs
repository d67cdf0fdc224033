//! The self-collision test of the automatic referee: a robot's own parts never collide in the
//! physics world (one collision group per robot), so the referee looks for parts that
//! interpenetrate by more than `SelfCollisionsTolerance` itself. Parts next to each other in the
//! joint tree (directly or through mass-only parts without a collider, such as the hip between
//! torso and thigh) are never counted, as the original's `addNotCollideWithColliderName` pairs
//! and joints exclude them.

use std::sync::OnceLock;

use nao::{Collider, Robot, RobotModel};
use physics::{Iso3, Shape, Vec3, World, penetration_depth};

/// The pairs of parts (body indices) of a model that can self-collide.
fn candidate_pairs(model: &RobotModel) -> Vec<(usize, usize)> {
    let bodies = model.bodies();
    let has_collider = |i: usize| !matches!(bodies[i].collider, Collider::None);
    let mut links = vec![Vec::new(); bodies.len()];
    for joint in model.joints() {
        links[joint.child].push(joint.parent);
        links[joint.parent].push(joint.child);
    }
    let mut pairs = Vec::new();
    for a in (0..bodies.len()).filter(|&i| has_collider(i)) {
        // Collider parts reachable from `a` through mass-only parts are its neighbours.
        let mut neighbours = Vec::new();
        let mut seen = vec![false; bodies.len()];
        let mut queue = vec![a];
        seen[a] = true;
        while let Some(i) = queue.pop() {
            for &j in &links[i] {
                if seen[j] {
                    continue;
                }
                seen[j] = true;
                if has_collider(j) {
                    neighbours.push(j);
                } else {
                    queue.push(j);
                }
            }
        }
        for b in (a + 1..bodies.len()).filter(|&j| has_collider(j)) {
            if !neighbours.contains(&b) {
                pairs.push((a, b));
            }
        }
    }
    pairs
}

/// The candidate pairs of robot type `robot_type`, computed once.
fn pairs_of(model: &RobotModel) -> &'static [(usize, usize)] {
    static PAIRS: OnceLock<Vec<Vec<(usize, usize)>>> = OnceLock::new();
    let all = PAIRS.get_or_init(|| {
        (0..nao::ROBOT_TYPE_COUNT)
            .map(|t| nao::robot_model(t).map(candidate_pairs).unwrap_or_default())
            .collect()
    });
    all.get(model.robot_type() as usize)
        .map(Vec::as_slice)
        .unwrap_or(&[])
}

/// Half the extents of the world-axis box around `shape` at `pose`.
fn aabb_half_extents(shape: &Shape, pose: &Iso3) -> Vec3 {
    let r = pose.rotation.to_rotation_matrix();
    let m = r.matrix();
    match shape {
        Shape::Box { half_extents } => m.abs() * half_extents,
        Shape::Sphere { radius } => Vec3::repeat(*radius),
        Shape::Capsule {
            radius,
            half_length,
        } => m.column(2).abs() * *half_length + Vec3::repeat(*radius),
        Shape::Plane { .. } => Vec3::repeat(f64::INFINITY),
    }
}

/// The joints (indices into the model's joints) to freeze for the robot's self-collisions
/// deeper than `tolerance`: the freeze lists of both parts of every such pair. Empty when the
/// robot does not collide with itself.
pub fn self_collision_freezes(world: &World, robot: &Robot, tolerance: f64) -> Vec<usize> {
    let model = robot.model();
    let bodies = model.bodies();
    // Each collider's shape, pose and world-axis box, once: the colliders sit at their bodies'
    // centres (and body poses are current even right after a move, when the geoms' are updated
    // only by the next step).
    let parts: Vec<Option<(Shape, Iso3, Vec3)>> = bodies
        .iter()
        .zip(robot.bodies())
        .zip(robot.geoms())
        .map(|((part, &body), geom)| {
            geom.map(|_| {
                let shape = part.shape.collider();
                let pose = world.body_pose(body);
                let reach = aabb_half_extents(&shape, &pose);
                (shape, pose, reach)
            })
        })
        .collect();
    let mut joints = Vec::new();
    for &(a, b) in pairs_of(model) {
        let (Some((sa, pa, ra)), Some((sb, pb, rb))) = (&parts[a], &parts[b]) else {
            continue;
        };
        // Two convex shapes that interpenetrate by `tolerance` overlap by at least that much
        // along every axis, so their world-axis boxes must too: a cheap test that rules out
        // almost every pair.
        let reach = ra + rb;
        let gap = (pa.translation.vector - pb.translation.vector).abs();
        if (0..3).any(|k| gap[k] > reach[k] - tolerance) {
            continue;
        }
        if penetration_depth(sa, pa, sb, pb).is_some_and(|d| d > tolerance) {
            tracing::debug!(a = bodies[a].name, b = bodies[b].name, "self-collision");
            for &j in bodies[a]
                .self_collision_freezes
                .iter()
                .chain(&bodies[b].self_collision_freezes)
            {
                if !joints.contains(&j) {
                    joints.push(j);
                }
            }
        }
    }
    joints.sort_unstable();
    joints
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_in_the_joint_tree_are_never_candidates() {
        let model = nao::robot_model(0).unwrap();
        let index = |name: &str| model.body_index(name).unwrap();
        let pairs = pairs_of(model);
        let has = |a: &str, b: &str| {
            let (i, j) = (index(a).min(index(b)), index(a).max(index(b)));
            pairs.contains(&(i, j))
        };
        assert!(!has("torso", "rthigh"), "through the hips");
        assert!(!has("rthigh", "rshank"));
        assert!(!has("rshank", "rfoot"), "through the ankle");
        assert!(has("rfoot", "lfoot"));
        assert!(has("rthigh", "lthigh"));
        assert!(has("rlowerarm", "rthigh"));
    }

    #[test]
    fn a_robot_standing_in_its_zero_pose_does_not_collide_with_itself() {
        for robot_type in 0..nao::ROBOT_TYPE_COUNT {
            let model = nao::robot_model(robot_type).unwrap();
            let mut world = World::new(physics::WorldParams::default());
            let pose = physics::Iso3::from_parts(
                physics::Vec3::new(0.0, 0.0, 0.4).into(),
                nao::upright(0.0),
            );
            let robot = Robot::build(&mut world, model, pose, physics::CollisionGroup(1));
            assert!(
                self_collision_freezes(&world, &robot, 0.04).is_empty(),
                "type {robot_type}"
            );
        }
    }

    #[test]
    fn thighs_inside_each_other_freeze_both_legs() {
        let model = nao::robot_model(0).unwrap();
        let mut world = World::new(physics::WorldParams::default());
        let pose =
            physics::Iso3::from_parts(physics::Vec3::new(0.0, 0.0, 0.4).into(), nao::upright(0.0));
        let robot = Robot::build(&mut world, model, pose, physics::CollisionGroup(1));
        // Push the left thigh half into the right one.
        let right = robot.bodies()[model.body_index("rthigh").unwrap()];
        let left = robot.bodies()[model.body_index("lthigh").unwrap()];
        let target = world.body_pose(right).translation.vector;
        world.set_body_pose(
            left,
            physics::Iso3::translation(target.x, target.y + 0.01, target.z),
        );
        let frozen = self_collision_freezes(&world, &robot, 0.04);
        let effectors: Vec<&str> = frozen
            .iter()
            .map(|&j| model.joints()[j].effector.as_str())
            .collect();
        assert!(
            effectors.contains(&"rle1") && effectors.contains(&"lle6"),
            "{effectors:?}"
        );
        assert!(!effectors.iter().any(|e| e.contains("ae")), "{effectors:?}");
    }
}
