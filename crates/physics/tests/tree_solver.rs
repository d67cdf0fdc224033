//! The tree solver (`WorldParams::tree_solver`, the default: articulated elimination, every joint row
//! with its CFM) solves the same LCP as the general block LDL^T, with rcssserver3d's CFM and with (almost)
//! none, to rounding: the two give the same motion, and split a standing robot's weight the same way.

mod common;

use common::nao_like::{self, STANDING_TORSO_Z};
use common::*;
use physics::{BodyDesc, HingeDesc, MassProps, Vec3, World, WorldParams, na};

/// World parameters with a negligible world CFM (the hinges' own CFM is 1e-8), awake bodies.
fn stiff_params(tree_solver: bool) -> WorldParams {
    WorldParams {
        cfm: 1e-10,
        tree_solver,
        ..awake_params()
    }
}

/// Every joint of the robot under a velocity chirp: motors saturate and stops are hit, so the
/// active set clamps motor and stop rows (the articulated case with a free axis).
#[test]
fn tree_solver_matches_the_general_solver_on_a_robot_under_a_chirp() {
    for cfm in [1e-10, 1e-5] {
        robot_under_a_chirp_moves_alike(cfm);
    }
}

fn robot_under_a_chirp_moves_alike(cfm: f64) {
    let mut runs = Vec::new();
    for tree in [false, true] {
        let mut world = World::new(WorldParams {
            cfm,
            ..stiff_params(tree)
        });
        add_ground(&mut world);
        let robot = nao_like::build(&mut world, Vec3::new(0.0, 0.0, STANDING_TORSO_Z + 0.002), 1);
        // A second island (a ball rolling 2 m away), so that the solver's layouts of the two alternate.
        let (ball, _) = add_ball(&mut world, Vec3::new(2.0, 0.0, BALL_RADIUS));
        world.set_body_velocity(ball, Vec3::new(0.5, 0.0, 0.0), Vec3::zeros());
        let mut extra_iterations = 0;
        for s in 0..60 {
            let t = s as f64 * 0.02;
            for (k, &j) in robot.joints.iter().enumerate() {
                let f = 0.5 + 0.1 * k as f64;
                world.set_hinge_velocity(j, 3.0 * (2.0 * std::f64::consts::PI * f * t).sin());
            }
            world.step(0.02).unwrap();
            extra_iterations += world.stats().factorizations - world.stats().islands;
        }
        assert!(extra_iterations > 0, "the chirp must change the active set");
        let angles: Vec<f64> = robot.joints.iter().map(|&j| world.hinge_angle(j)).collect();
        let positions: Vec<Vec3> = robot
            .bodies
            .iter()
            .chain(std::iter::once(&ball))
            .map(|&b| world.body_pose(b).translation.vector)
            .collect();
        runs.push((angles, positions));
    }
    let (general, tree) = (&runs[0], &runs[1]);
    for (k, (a, b)) in general.0.iter().zip(&tree.0).enumerate() {
        assert!(
            (a - b).abs().to_degrees() < 1e-6,
            "CFM {cfm}, joint {k}: {} vs {} deg",
            a.to_degrees(),
            b.to_degrees()
        );
    }
    for (k, (a, b)) in general.1.iter().zip(&tree.1).enumerate() {
        assert!((a - b).norm() < 1e-8, "CFM {cfm}, body {k}: {a} vs {b}");
    }
    assert_ne!(
        general, tree,
        "two eliminations never agree to the bit: the tree path ran"
    );
}

/// A chain hanging from the static world (the world is the tree's root), motors driven beyond their
/// force limit.
#[test]
fn tree_solver_matches_the_general_solver_on_a_chain_hinged_to_the_world() {
    let mut runs = Vec::new();
    // Stiff general, stiff tree, then both with the default world CFM 1e-5.
    for (tree, cfm) in [(false, 1e-10), (true, 1e-10), (false, 1e-5), (true, 1e-5)] {
        let mut world = World::new(WorldParams {
            cfm,
            ..stiff_params(tree)
        });
        let mut bodies = Vec::new();
        let mut joints = Vec::new();
        let mut parent = None;
        for k in 0..4 {
            let x0 = 0.2 * k as f64;
            let b = world.add_body(BodyDesc::new(
                na::Isometry3::translation(x0 + 0.1, 0.0, 0.0),
                MassProps::cuboid(0.5, Vec3::new(0.1, 0.01, 0.01)),
            ));
            let mut desc = HingeDesc::new(b, parent, na::Point3::new(x0, 0.0, 0.0), Vec3::y());
            desc.max_force = 0.5;
            desc.lo_stop = -0.6;
            desc.hi_stop = 0.6;
            joints.push(world.add_hinge(desc));
            bodies.push(b);
            parent = Some(b);
        }
        for s in 0..100 {
            for (k, &j) in joints.iter().enumerate() {
                let v = if (s / 20 + k) % 2 == 0 { 2.0 } else { -2.0 };
                world.set_hinge_velocity(j, v);
            }
            world.step(0.01).unwrap();
        }
        let state: Vec<(Vec3, Vec3)> = bodies
            .iter()
            .map(|&b| (world.body_pose(b).translation.vector, world.body_linvel(b)))
            .collect();
        runs.push(state);
    }
    for (general, tree) in [(&runs[0], &runs[1]), (&runs[2], &runs[3])] {
        for (k, (a, b)) in general.iter().zip(tree).enumerate() {
            assert!(
                (a.0 - b.0).norm() < 1e-7,
                "body {k} position: {} vs {}",
                a.0,
                b.0
            );
            assert!(
                (a.1 - b.1).norm() < 1e-6,
                "body {k} velocity: {} vs {}",
                a.1,
                b.1
            );
        }
    }
    // Two different eliminations never agree to the bit: this shows that the tree path really ran.
    assert_ne!(runs[2], runs[3], "the tree path must have run");
    // It moved (the comparison is not of two resting chains).
    let start = Vec3::new(0.7, 0.0, 0.0);
    assert!(
        (runs[0][3].0 - start).norm() > 0.05,
        "chain end {}",
        runs[0][3].0
    );
}

/// A fixed joint in the tree (its rows have `P = I`): a driven link with a block welded to it.
#[test]
fn tree_solver_matches_the_general_solver_with_a_fixed_joint() {
    let mut runs = Vec::new();
    for (tree, cfm) in [(false, 1e-10), (true, 1e-10), (false, 1e-5), (true, 1e-5)] {
        let mut world = World::new(WorldParams {
            cfm,
            ..stiff_params(tree)
        });
        let link = world.add_body(BodyDesc::new(
            na::Isometry3::translation(0.1, 0.0, 0.0),
            MassProps::cuboid(0.5, Vec3::new(0.1, 0.01, 0.01)),
        ));
        let block = world.add_body(BodyDesc::new(
            na::Isometry3::translation(0.25, 0.0, 0.02),
            MassProps::cuboid(0.3, Vec3::new(0.03, 0.03, 0.03)),
        ));
        let mut desc = HingeDesc::new(link, None, na::Point3::origin(), Vec3::y());
        desc.max_force = 0.8;
        let hinge = world.add_hinge(desc);
        world.add_fixed(block, Some(link));
        for s in 0..80 {
            world.set_hinge_velocity(hinge, if s < 40 { 3.0 } else { -3.0 });
            world.step(0.01).unwrap();
        }
        runs.push(world.body_pose(block).translation.vector);
    }
    for (general, tree) in [(runs[0], runs[1]), (runs[2], runs[3])] {
        assert!((general - tree).norm() < 1e-7, "{general} vs {tree}");
    }
    // Two different eliminations never agree to the bit: this shows the tree path ran.
    assert_ne!(runs[2], runs[3], "the tree path must have run");
    assert!(
        (runs[0] - Vec3::new(0.25, 0.0, 0.02)).norm() > 0.02,
        "it moved"
    );
}

/// With rcssserver3d's CFM (1e-5 on every joint row) the joint rows' compliance decides how a standing
/// robot's weight splits over its eight sole contacts: the same in both solvers.
#[test]
fn tree_solver_splits_a_standing_robots_weight_like_the_general_solver() {
    let mut runs = Vec::new();
    for tree in [false, true] {
        let mut world = World::new(WorldParams {
            tree_solver: tree,
            ..awake_params()
        });
        add_ground(&mut world);
        let robot = nao_like::build(&mut world, Vec3::new(0.0, 0.0, STANDING_TORSO_Z + 0.005), 1);
        for _ in 0..60 {
            world.step(0.02).unwrap();
        }
        let forces: Vec<Vec3> = robot
            .feet
            .iter()
            .flat_map(|&f| world.geom_contacts(f).map(|c| c.force).collect::<Vec<_>>())
            .collect();
        runs.push(forces);
    }
    assert_eq!(runs[0].len(), 8, "four corners per sole");
    assert_eq!(runs[0].len(), runs[1].len());
    let weight = nao_like::total_mass() * 9.81;
    for (k, (a, b)) in runs[0].iter().zip(&runs[1]).enumerate() {
        assert!(
            (a - b).norm() < 1e-9 * weight,
            "contact {k}: {a} vs {b} (weight {weight} N)"
        );
    }
}
