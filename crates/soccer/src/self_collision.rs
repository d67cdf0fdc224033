//! The self-collision test of the automatic referee: a robot's own parts never collide in the
//! physics world (one collision group per robot), so the referee looks for parts that overlap by
//! more than `SelfCollisionsTolerance` itself. It measures the overlap as the original does:
//!
//! - only **box** colliders take part (torso, arms, thighs, shanks, feet, toes; the head's sphere and
//!   the neck's capsule never do), and every pair of them is tested except those the model exempts
//!   (`addNotCollideWithColliderName`: thigh-torso, shank-thigh, foot-shank, toe-foot). Arms are not
//!   exempt from the torso or from each other;
//! - two boxes collide when no separating-axis test separates them, over the 15 axes of two boxes
//!   (each box's three axes and the nine cross products of one box's axes with the other's), where an
//!   axis separates when the distance of the centres projected on it, *plus the tolerance*, exceeds
//!   the boxes' projected half-extents. The cross products are not normalised, so along an edge-edge
//!   axis the tolerance counts `1 / |a x b|` times more, and two boxes with a pair of parallel axes
//!   (an arm swinging in the thigh's plane, for one) are always separated. That makes the original
//!   far more lenient than a true penetration depth, and it is the rule agents were tuned against.

use std::sync::OnceLock;

use nao::{Collider, Robot, RobotModel};
use physics::{Iso3, Vec3, World};

/// The pairs of parts (body indices) of a model that the referee tests: box colliders, minus the
/// pairs the model exempts.
fn candidate_pairs(model: &RobotModel) -> Vec<(usize, usize)> {
    let bodies = model.bodies();
    let is_box = |i: usize| {
        !matches!(bodies[i].collider, Collider::None)
            && matches!(bodies[i].shape, nao::Shape::Box(_))
    };
    let exempt = |a: usize, b: usize| {
        bodies[a].self_collision_exempt.contains(&b) || bodies[b].self_collision_exempt.contains(&a)
    };
    let mut pairs = Vec::new();
    for a in (0..bodies.len()).filter(|&i| is_box(i)) {
        for b in (a + 1..bodies.len()).filter(|&j| is_box(j)) {
            if !exempt(a, b) {
                pairs.push((a, b));
            }
        }
    }
    pairs
}

/// Whether two boxes (half extents, pose) overlap by more than `tolerance` along each of the 15
/// separating axes, the axes measured as the original does (cross products not normalised).
fn boxes_overlap(ha: &Vec3, pa: &Iso3, hb: &Vec3, pb: &Iso3, tolerance: f64) -> bool {
    let ra = pa.rotation.to_rotation_matrix();
    let rb = pb.rotation.to_rotation_matrix();
    let axes_a = [
        ra.matrix().column(0).into_owned(),
        ra.matrix().column(1).into_owned(),
        ra.matrix().column(2).into_owned(),
    ];
    let axes_b = [
        rb.matrix().column(0).into_owned(),
        rb.matrix().column(1).into_owned(),
        rb.matrix().column(2).into_owned(),
    ];
    let offset = pb.translation.vector - pa.translation.vector;
    let separates = |axis: &Vec3| {
        let reach: f64 = (0..3)
            .map(|k| (axes_a[k] * ha[k]).dot(axis).abs() + (axes_b[k] * hb[k]).dot(axis).abs())
            .sum();
        offset.dot(axis).abs() + tolerance > reach
    };
    let face_axes = axes_a.iter().chain(&axes_b);
    if face_axes.into_iter().any(separates) {
        return false;
    }
    !axes_a
        .iter()
        .any(|a| axes_b.iter().any(|b| separates(&a.cross(b))))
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

/// The joints (indices into the model's joints) to freeze for the robot's self-collisions
/// deeper than `tolerance`: the freeze lists of both parts of every such pair. Empty when the
/// robot does not collide with itself.
pub fn self_collision_freezes(world: &World, robot: &Robot, tolerance: f64) -> Vec<usize> {
    let model = robot.model();
    let bodies = model.bodies();
    // Each box's half extents and pose, once: the colliders sit at their bodies' centres (and body
    // poses are current even right after a move, when the geoms' are updated only by the next step).
    let parts: Vec<Option<(Vec3, Iso3)>> = bodies
        .iter()
        .zip(robot.bodies())
        .map(|(part, &body)| match part.shape {
            nao::Shape::Box(size) => Some((Vec3::from(size) * 0.5, world.body_pose(body))),
            _ => None,
        })
        .collect();
    let mut joints = Vec::new();
    for &(a, b) in pairs_of(model) {
        let (Some((ha, pa)), Some((hb, pb))) = (&parts[a], &parts[b]) else {
            continue;
        };
        // Boxes farther apart than their bounding spheres do not touch (no separating-axis test
        // can fail then, whatever the tolerance): rules out most pairs.
        let gap = (pa.translation.vector - pb.translation.vector).norm();
        if gap > ha.norm() + hb.norm() {
            continue;
        }
        if boxes_overlap(ha, pa, hb, pb, tolerance) {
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
    fn boxes_and_their_exemptions_make_the_candidates() {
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
        assert!(
            has("torso", "rupperarm"),
            "arms are not exempt from the torso"
        );
        assert!(has("rupperarm", "rlowerarm"), "nor from each other");
        assert!(!has("head", "rlowerarm"), "the head is a sphere");
        assert!(!has("neck", "torso"), "the neck is a capsule");
        let toes = nao::robot_model(4).unwrap();
        let index4 = |name: &str| toes.body_index(name).unwrap();
        let (f, t) = (index4("rfoot"), index4("rtoe"));
        assert!(!pairs_of(toes).contains(&(f.min(t), f.max(t))));
    }

    fn rotation(roll: f64, pitch: f64, yaw: f64) -> Iso3 {
        Iso3::from_parts(
            Vec3::zeros().into(),
            physics::Quat::from_euler_angles(roll, pitch, yaw),
        )
    }

    #[test]
    fn aligned_boxes_never_collide_however_deep_as_in_the_original() {
        let half = Vec3::new(0.035, 0.035, 0.07);
        let a = Iso3::identity();
        let b = Iso3::translation(0.01, 0.0, 0.0);
        assert!(!boxes_overlap(&half, &a, &half, &b, 0.04));
        // With no tolerance the degenerate axes do not separate, and the overlap counts.
        assert!(boxes_overlap(&half, &a, &half, &b, 0.0));
    }

    #[test]
    fn skewed_boxes_collide_only_beyond_the_tolerance() {
        let half = Vec3::new(0.035, 0.035, 0.07);
        let a = rotation(0.3, 0.2, 0.1);
        let mut b = rotation(-0.4, 0.5, 0.7);
        assert!(boxes_overlap(&half, &a, &half, &b, 0.04), "concentric");
        b.translation.vector = Vec3::new(0.3, 0.0, 0.0);
        assert!(!boxes_overlap(&half, &a, &half, &b, 0.0), "far apart");
        // Somewhere between, the overlap passes the tolerance: the test is monotonic in the gap.
        let overlaps: Vec<bool> = (0..60)
            .map(|i| {
                b.translation.vector = Vec3::new(0.005 * i as f64, 0.0, 0.0);
                boxes_overlap(&half, &a, &half, &b, 0.04)
            })
            .collect();
        let first_clear = overlaps.iter().position(|o| !o).unwrap();
        assert!(first_clear > 0 && overlaps[first_clear..].iter().all(|o| !o));
        let loose: usize = (0..60)
            .filter(|&i| {
                b.translation.vector = Vec3::new(0.005 * i as f64, 0.0, 0.0);
                boxes_overlap(&half, &a, &half, &b, 0.0)
            })
            .count();
        assert!(loose > first_clear, "a tolerance makes the test stricter");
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
        // Turned, so that no axis of one thigh is parallel to one of the other's.
        let mut turned = rotation(0.4, 0.3, 0.5);
        turned.translation.vector = Vec3::new(target.x, target.y + 0.01, target.z);
        world.set_body_pose(left, turned);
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
        // Side by side and parallel, the same overlap is no foul in the original's measure.
        world.set_body_pose(
            left,
            physics::Iso3::translation(target.x, target.y + 0.01, target.z),
        );
        assert!(self_collision_freezes(&world, &robot, 0.04).is_empty());
    }
}
