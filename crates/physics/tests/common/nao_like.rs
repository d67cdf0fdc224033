//! A NAO-like robot for the physics tests and benchmark: the body and joint layout of rcssserver3d's
//! type 0 (numbers from nao_model.md), built directly with the physics API. The official robot models
//! live in the `nao` crate; this copy only exercises the engine with the same structure.
#![allow(dead_code)]
// The hip yaw axis is (-0.7071, 0, 0.7071) in the model tables; we keep the table's number.
#![allow(clippy::approx_constant)]

use physics::{
    BodyDesc, BodyId, CollisionGroup, GeomDesc, GeomId, HingeDesc, JointId, MassProps, Shape,
    SurfaceParams, Vec3, World, na,
};

/// Shape of a part: box lengths, sphere radius (no collider) or a capsule.
enum Part {
    Box(f64, f64, f64),
    Sphere(f64, bool),
    Capsule(f64, f64),
}

/// (name, shape, mass, centre relative to the torso).
const BODIES: [(&str, Part, f64, [f64; 3]); 22] = [
    ("torso", Part::Box(0.1, 0.1, 0.18), 1.2171, [0.0, 0.0, 0.0]),
    ("neck", Part::Capsule(0.015, 0.08), 0.05, [0.0, 0.0, 0.09]),
    ("head", Part::Sphere(0.065, true), 0.35, [0.0, 0.0, 0.155]),
    (
        "rshoulder",
        Part::Sphere(0.01, false),
        0.07,
        [0.098, 0.0, 0.075],
    ),
    (
        "rupperarm",
        Part::Box(0.07, 0.08, 0.06),
        0.15,
        [0.108, 0.02, 0.075],
    ),
    (
        "relbow",
        Part::Sphere(0.01, false),
        0.035,
        [0.098, 0.09, 0.084],
    ),
    (
        "rlowerarm",
        Part::Box(0.05, 0.11, 0.05),
        0.2,
        [0.098, 0.14, 0.084],
    ),
    (
        "lshoulder",
        Part::Sphere(0.01, false),
        0.07,
        [-0.098, 0.0, 0.075],
    ),
    (
        "lupperarm",
        Part::Box(0.07, 0.08, 0.06),
        0.15,
        [-0.108, 0.02, 0.075],
    ),
    (
        "lelbow",
        Part::Sphere(0.01, false),
        0.035,
        [-0.098, 0.09, 0.084],
    ),
    (
        "llowerarm",
        Part::Box(0.05, 0.11, 0.05),
        0.2,
        [-0.098, 0.14, 0.084],
    ),
    (
        "rhip1",
        Part::Sphere(0.01, false),
        0.09,
        [0.055, -0.01, -0.115],
    ),
    (
        "rhip2",
        Part::Sphere(0.01, false),
        0.125,
        [0.055, -0.01, -0.115],
    ),
    (
        "rthigh",
        Part::Box(0.07, 0.07, 0.14),
        0.275,
        [0.055, 0.0, -0.155],
    ),
    (
        "rshank",
        Part::Box(0.08, 0.07, 0.11),
        0.225,
        [0.055, 0.005, -0.28],
    ),
    (
        "rankle",
        Part::Sphere(0.01, false),
        0.125,
        [0.055, -0.005, -0.335],
    ),
    (
        "rfoot",
        Part::Box(0.08, 0.16, 0.02),
        0.2,
        [0.055, 0.025, -0.375],
    ),
    (
        "lhip1",
        Part::Sphere(0.01, false),
        0.09,
        [-0.055, -0.01, -0.115],
    ),
    (
        "lhip2",
        Part::Sphere(0.01, false),
        0.125,
        [-0.055, -0.01, -0.115],
    ),
    (
        "lthigh",
        Part::Box(0.07, 0.07, 0.14),
        0.275,
        [-0.055, 0.0, -0.155],
    ),
    (
        "lshank",
        Part::Box(0.08, 0.07, 0.11),
        0.225,
        [-0.055, 0.005, -0.28],
    ),
    (
        "lankle",
        Part::Sphere(0.01, false),
        0.125,
        [-0.055, -0.005, -0.335],
    ),
];

/// The foot is the last right-leg part; its index in `BODIES`.
pub const RFOOT: usize = 16;

/// (child, parent, anchor rel. torso, axis, min deg, max deg).
type JointRow = (usize, usize, [f64; 3], [f64; 3], f64, f64);

/// The joints of the table but the left ankle roll (added in `build`).
const JOINTS: [JointRow; 21] = [
    (1, 0, [0.0, 0.0, 0.09], [0.0, 0.0, 1.0], -120.0, 120.0),
    (2, 1, [0.0, 0.0, 0.15], [1.0, 0.0, 0.0], -45.0, 45.0),
    (3, 0, [0.098, 0.0, 0.075], [1.0, 0.0, 0.0], -120.0, 120.0),
    (4, 3, [0.098, 0.0, 0.075], [0.0, 0.0, 1.0], -95.0, 1.0),
    (5, 4, [0.098, 0.09, 0.084], [0.0, 1.0, 0.0], -120.0, 120.0),
    (6, 5, [0.098, 0.09, 0.084], [0.0, 0.0, 1.0], -1.0, 90.0),
    (7, 0, [-0.098, 0.0, 0.075], [1.0, 0.0, 0.0], -120.0, 120.0),
    (8, 7, [-0.098, 0.0, 0.075], [0.0, 0.0, 1.0], -1.0, 95.0),
    (9, 8, [-0.098, 0.09, 0.084], [0.0, 1.0, 0.0], -120.0, 120.0),
    (10, 9, [-0.098, 0.09, 0.084], [0.0, 0.0, 1.0], -90.0, 1.0),
    (
        11,
        0,
        [0.055, -0.01, -0.115],
        [-0.7071, 0.0, 0.7071],
        -90.0,
        1.0,
    ),
    (12, 11, [0.055, -0.01, -0.115], [0.0, 1.0, 0.0], -45.0, 25.0),
    (
        13,
        12,
        [0.055, -0.01, -0.115],
        [1.0, 0.0, 0.0],
        -25.0,
        100.0,
    ),
    (
        14,
        13,
        [0.055, -0.005, -0.235],
        [1.0, 0.0, 0.0],
        -130.0,
        1.0,
    ),
    (
        15,
        14,
        [0.055, -0.005, -0.335],
        [1.0, 0.0, 0.0],
        -45.0,
        75.0,
    ),
    (16, 15, [0.055, -0.005, -0.34], [0.0, 1.0, 0.0], -25.0, 45.0),
    (
        17,
        0,
        [-0.055, -0.01, -0.115],
        [-0.7071, 0.0, -0.7071],
        -90.0,
        1.0,
    ),
    (
        18,
        17,
        [-0.055, -0.01, -0.115],
        [0.0, 1.0, 0.0],
        -25.0,
        45.0,
    ),
    (
        19,
        18,
        [-0.055, -0.01, -0.115],
        [1.0, 0.0, 0.0],
        -25.0,
        100.0,
    ),
    (
        20,
        19,
        [-0.055, -0.005, -0.235],
        [1.0, 0.0, 0.0],
        -130.0,
        1.0,
    ),
    (
        21,
        20,
        [-0.055, -0.005, -0.335],
        [1.0, 0.0, 0.0],
        -45.0,
        75.0,
    ),
];

/// A built robot.
pub struct NaoLike {
    /// Bodies in table order (the left foot last).
    pub bodies: Vec<BodyId>,
    /// Joints in table order (the left ankle roll last).
    pub joints: Vec<JointId>,
    /// The foot geoms (right, left).
    pub feet: [GeomId; 2],
}

/// Torso height at which the soles touch z = 0.
pub const STANDING_TORSO_Z: f64 = 0.385;

fn part_geom(part: &Part) -> (MassProps, Option<Shape>) {
    match *part {
        Part::Box(x, y, z) => {
            let half = Vec3::new(x / 2.0, y / 2.0, z / 2.0);
            (
                MassProps::cuboid(1.0, half),
                Some(Shape::Box { half_extents: half }),
            )
        }
        Part::Sphere(r, collider) => (
            MassProps::sphere(1.0, r),
            collider.then_some(Shape::Sphere { radius: r }),
        ),
        Part::Capsule(r, len) => (
            MassProps::capsule(1.0, r, len / 2.0),
            Some(Shape::Capsule {
                radius: r,
                half_length: len / 2.0,
            }),
        ),
    }
}

/// Build the robot with its torso centre at `origin`, all joint angles zero, in collision `group`.
pub fn build(world: &mut World, origin: Vec3, group: u32) -> NaoLike {
    let mut bodies = Vec::new();
    let mut geoms = Vec::new();
    let all = BODIES.iter().chain(std::iter::once(&(
        "lfoot",
        Part::Box(0.08, 0.16, 0.02),
        0.2,
        [-0.055, 0.025, -0.375],
    )));
    for (_, part, mass, pos) in all {
        let (unit, shape) = part_geom(part);
        let p = origin + Vec3::new(pos[0], pos[1], pos[2]);
        let mut desc = BodyDesc::new(
            na::Isometry3::translation(p.x, p.y, p.z),
            MassProps {
                mass: *mass,
                inertia: unit.inertia * *mass,
            },
        );
        desc.linear_drag = 0.01;
        desc.angular_drag = 0.01;
        desc.group = CollisionGroup(group);
        let body = world.add_body(desc);
        bodies.push(body);
        if let Some(shape) = shape {
            let mut g = GeomDesc::attached(body, shape);
            g.surface = SurfaceParams::rcss_robot();
            g.group = CollisionGroup(group);
            geoms.push((bodies.len() - 1, world.add_geom(g)));
        }
    }
    let mut joints = Vec::new();
    let all_joints = JOINTS.iter().copied().chain(std::iter::once((
        22,
        21,
        [-0.055, -0.005, -0.34],
        [0.0, 1.0, 0.0],
        -45.0,
        25.0,
    )));
    for (child, parent, anchor, axis, lo, hi) in all_joints {
        let a = origin + Vec3::new(anchor[0], anchor[1], anchor[2]);
        let mut desc = HingeDesc::new(
            bodies[child],
            Some(bodies[parent]),
            a.into(),
            Vec3::new(axis[0], axis[1], axis[2]),
        );
        desc.lo_stop = lo.to_radians();
        desc.hi_stop = hi.to_radians();
        joints.push(world.add_hinge(desc));
    }
    let foot = |i: usize| geoms.iter().find(|g| g.0 == i).map(|g| g.1);
    let feet = [
        foot(RFOOT).expect("right foot has a collider"),
        foot(22).expect("left foot has a collider"),
    ];
    NaoLike {
        bodies,
        joints,
        feet,
    }
}

/// Total mass of the table (type 0: 4.6071 kg).
pub fn total_mass() -> f64 {
    BODIES.iter().map(|b| b.2).sum::<f64>() + 0.2
}
