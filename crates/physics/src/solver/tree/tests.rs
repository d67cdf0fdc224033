//! The tree solver's partial re-solves against full solves: a world stepped with partial re-solves
//! (later active-set iterations eliminate only the changed subtrees again) must equal, bit for bit
//! and at every step, the same world stepped with every iteration solved in full.

use crate::{
    BodyDesc, BodyId, GeomDesc, HingeDesc, MassProps, Shape, Vec3, World, WorldParams, na,
};

/// A chain of driven links over the ground, either hinged to the static world (the world is the
/// root) or lying free (the root body's 6x6 solve): motor limits, stops and contacts change the
/// active set within steps.
fn chain(hinged_to_world: bool) -> (World, Vec<crate::JointId>) {
    let mut world = World::new(WorldParams {
        auto_disable: None,
        ..WorldParams::default()
    });
    world.add_geom(GeomDesc::static_geom(Shape::Plane {
        normal: Vec3::z(),
        d: 0.0,
    }));
    let z = if hinged_to_world { 0.1 } else { 0.03 };
    let mut parent = None;
    let mut joints = Vec::new();
    for k in 0..4 {
        let x0 = 0.2 * k as f64;
        let half = Vec3::new(0.1, 0.02, 0.02);
        let body = world.add_body(BodyDesc::new(
            na::Isometry3::translation(x0 + 0.1, 0.0, z),
            MassProps::cuboid(0.5, half),
        ));
        world.add_geom(GeomDesc::attached(body, Shape::Box { half_extents: half }));
        if hinged_to_world || parent.is_some() {
            let mut desc = HingeDesc::new(body, parent, na::Point3::new(x0, 0.0, z), Vec3::y());
            desc.max_force = 1.5;
            desc.lo_stop = -0.6;
            desc.hi_stop = 0.6;
            joints.push(world.add_hinge(desc));
        }
        parent = Some(body);
    }
    (world, joints)
}

/// Every body's pose and velocity bits, and every contact force's.
fn bits(world: &World) -> Vec<u64> {
    let mut out = Vec::new();
    for i in 0..world.body_count() {
        let b = BodyId::from_index(i);
        let p = world.body_pose(b);
        let v = [world.body_linvel(b), world.body_angvel(b)];
        let numbers = p.translation.vector.iter().chain(p.rotation.coords.iter());
        out.extend(numbers.chain(v.iter().flatten()).map(|x| x.to_bits()));
    }
    for c in world.contacts() {
        out.extend(c.force_on_a.iter().map(|x| x.to_bits()));
    }
    out
}

/// Steps the chain with partial re-solves and with full solves only, comparing every step; returns
/// the number of partial re-solves that were compared.
fn compare(hinged_to_world: bool) -> usize {
    let (mut partial, joints) = chain(hinged_to_world);
    let (mut full, _) = chain(hinged_to_world);
    full.stepper_mut()
        .workspace_mut()
        .tree_mut()
        .full_solves_only = true;
    for s in 0..150 {
        for (k, &j) in joints.iter().enumerate() {
            let v = if (s / 25 + k) % 2 == 0 { 3.0 } else { -3.0 };
            partial.set_hinge_velocity(j, v);
            full.set_hinge_velocity(j, v);
        }
        partial.step(0.02).unwrap();
        full.step(0.02).unwrap();
        assert_eq!(bits(&partial), bits(&full), "step {s}");
    }
    assert_eq!(
        full.stepper_mut()
            .workspace_mut()
            .tree_mut()
            .partial_resolves,
        0
    );
    partial
        .stepper_mut()
        .workspace_mut()
        .tree_mut()
        .partial_resolves
}

#[test]
fn partial_resolves_equal_full_solves_with_the_world_as_root() {
    assert!(
        compare(true) > 10,
        "the active set must change within steps"
    );
}

#[test]
fn partial_resolves_equal_full_solves_with_a_free_root_body() {
    assert!(
        compare(false) > 10,
        "the active set must change within steps"
    );
}

/// A contact on one body as the stepper writes it: a normal row and two friction rows at one point.
fn contact_node(says_its_point: bool) -> crate::solver::ConstraintNode {
    let mut node = crate::solver::ConstraintNode::new(0, None);
    let r = Vec3::new(0.1, -0.05, -0.2);
    for dir in [Vec3::z(), Vec3::x(), Vec3::y()] {
        let mut row = crate::solver::Row::equality(1e-5);
        row.set_a(&dir, &r.cross(&dir));
        node.push(row);
    }
    node.finish();
    node.point_a = says_its_point.then_some(r);
    node
}

#[test]
fn a_leaf_is_taken_only_when_its_rows_act_at_one_point() {
    let mut solver = super::TreeSolver::default();
    assert!(solver.prepare(1, &[contact_node(true)]));
    assert!(
        !solver.prepare(1, &[contact_node(false)]),
        "a leaf without a point must send the island to the general solver"
    );
}
