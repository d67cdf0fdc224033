//! The fixed part of the original's scene (`soccer.rsg`, `goal.rsg`, the field lines and flags)
//! as the monitor sees it: 35 top-level nodes, then the ball as node 35 (tools such as
//! magmaChallenge look the ball up there) and the agents from node 36.

use physics::BodyId;

use super::scene::{IDENTITY, Kind, Material, Matrix, Mesh, Node, Pose, Visibility, translation};
use crate::config::SimConfig;

/// The index of the ball among the top-level nodes.
pub const BALL_NODE: usize = 35;

/// The field and skybox meshes' rotation (`setLocalRotation -90 0 180` as float matrices).
const FIELD_ROTATION: Matrix = [
    -1.0,
    -8.74228e-08,
    -3.82137e-15,
    0.0,
    0.0,
    -4.37114e-08,
    1.0,
    0.0,
    -8.74228e-08,
    1.0,
    4.37114e-08,
    -0.0,
    0.0,
    0.0,
    0.0,
    1.0,
];

/// The goal mesh's rotation inside the goal frame.
const GOAL_MESH_ROTATION: Matrix = [
    -4.37114e-08,
    1.0,
    4.37114e-08,
    0.0,
    0.0,
    -4.37114e-08,
    1.0,
    0.0,
    1.0,
    4.37114e-08,
    1.91069e-15,
    0.0,
    0.0,
    0.0,
    0.0,
    1.0,
];

/// The right goal's half turn about z.
const HALF_TURN: Matrix = [
    -1.0,
    -8.74228e-08,
    -0.0,
    -0.0,
    8.74228e-08,
    -1.0,
    0.0,
    0.0,
    0.0,
    0.0,
    1.0,
    0.0,
    0.0,
    0.0,
    0.0,
    1.0,
];

/// Goal bars are this thick (the collider boxes of `goal.rsg` sit half of it outside the goal).
const BAR: f64 = 0.04;

fn named(names: &[&str]) -> Vec<Material> {
    names
        .iter()
        .map(|n| Material::Named(n.to_string()))
        .collect()
}

fn static_mesh(load: &str, scale: [f32; 3], materials: &[&str], transparent: bool) -> Node {
    Node::mesh(Mesh {
        single_material: false,
        visibility: Visibility::Fixed(true),
        transparent,
        load: load.to_string(),
        params: Vec::new(),
        scale,
        materials: named(materials),
    })
}

fn unit_box(scale: [f32; 3], material: &str) -> Node {
    Node::mesh(Mesh {
        single_material: true,
        visibility: Visibility::Fixed(true),
        transparent: false,
        load: "StdUnitBox".to_string(),
        params: Vec::new(),
        scale,
        materials: named(&[material]),
    })
}

fn with_translation(mut m: Matrix, x: f64, y: f64, z: f64) -> Matrix {
    m[12] = x as f32;
    m[13] = y as f32;
    m[14] = z as f32;
    m
}

fn fixed(m: Matrix, children: Vec<Node>) -> Node {
    Node::transform(Pose::Fixed(m), children)
}

fn at(x: f64, y: f64, z: f64) -> Node {
    fixed(translation(x as f32, y as f32, z as f32), Vec::new())
}

/// One goal: its frame, the net mesh, the four collider frames and the two post-top flags.
fn goal(config: &SimConfig, left: bool) -> Node {
    let (depth, width, height) = (config.goal_depth, config.goal_width, config.goal_height);
    let x = config.field_length / 2.0 + depth / 2.0;
    let frame = if left {
        translation(-x as f32, 0.0, (height / 2.0) as f32)
    } else {
        with_translation(HALF_TURN, x, 0.0, height / 2.0)
    };
    let (mesh, colour) = if left {
        ("models/leftsoccergoal.obj", "yellow")
    } else {
        ("models/rightsoccergoal.obj", "sky-blue")
    };
    let grow = 2.0 * BAR;
    let net = static_mesh(
        mesh,
        [
            (width + grow) as f32,
            (height + grow) as f32,
            (depth + grow) as f32,
        ],
        &["naogoalnet", colour],
        true,
    );
    let side = width / 2.0 + BAR / 2.0;
    fixed(
        frame,
        vec![
            fixed(
                with_translation(GOAL_MESH_ROTATION, depth / 2.0, 0.0, -height / 2.0),
                vec![net],
            ),
            at(0.0, -side, 0.0),
            at(0.0, side, 0.0),
            at(-(depth / 2.0 - BAR / 2.0), 0.0, 0.0),
            at(0.0, 0.0, height / 2.0 + BAR / 2.0),
            at(depth / 2.0, width / 2.0, height / 2.0),
            at(depth / 2.0, -width / 2.0, height / 2.0),
        ],
    )
}

/// The 36 top-level nodes before the agents: lights, field, skybox, goals, border walls, corner
/// flags, the 21 field lines, and the ball (following `ball`).
pub fn field_nodes(config: &SimConfig, ball: BodyId) -> Vec<Node> {
    let light = |x: f32, y: f32, ambient: f32| {
        fixed(
            translation(x, y, 10.0),
            vec![Node::new(
                Kind::Light([
                    [1.0, 1.0, 1.0, 1.0],
                    [ambient, ambient, ambient, 1.0],
                    [0.1, 0.1, 0.1, 1.0],
                ]),
                Vec::new(),
            )],
        )
    };
    let sky: Vec<String> = (1..=6)
        .map(|k| format!("Material_skyrender_{k:04}.tif"))
        .collect();
    let sky: Vec<&str> = sky.iter().map(String::as_str).collect();
    let (hl, hw) = (config.field_length / 2.0, config.field_width / 2.0);
    let mut nodes = vec![
        light(-10.0, 10.0, 0.8),
        light(10.0, -10.0, 0.0),
        fixed(
            FIELD_ROTATION,
            vec![static_mesh(
                "models/naosoccerfield.obj",
                [2.5, 1.0, 2.5],
                &["None_rcs-naofield.png"],
                false,
            )],
        ),
        fixed(
            FIELD_ROTATION,
            vec![static_mesh(
                "models/skybox.obj",
                [10.0, 10.0, 10.0],
                &sky,
                false,
            )],
        ),
        goal(config, true),
        goal(config, false),
        // The border walls stand far outside the field.
        fixed(
            translation(-24.99, 0.0, 0.0),
            vec![unit_box([1.0, 51.0, 1.0], "matGrey")],
        ),
        fixed(
            translation(24.99, 0.0, 0.0),
            vec![unit_box([1.0, 51.0, 1.0], "matGrey")],
        ),
        fixed(
            translation(0.0, 25.0, 0.0),
            vec![unit_box([50.98, 1.0, 1.0], "matGrey")],
        ),
        fixed(
            translation(0.0, -25.0, 0.0),
            vec![unit_box([50.98, 1.0, 1.0], "matGrey")],
        ),
        at(-hl, hw, 0.0),
        at(-hl, -hw, 0.0),
        at(hl, hw, 0.0),
        at(hl, -hw, 0.0),
    ];
    // The field lines are drawn by the monitor from the header; their frames are identities.
    nodes.extend((0..21).map(|_| fixed(IDENTITY, Vec::new())));
    let r = config.ball_radius as f32;
    nodes.push(Node::transform(
        Pose::Body(ball),
        vec![static_mesh(
            "models/soccerball.obj",
            [r, r, r],
            &["soccerball_rcs-soccerball.png"],
            false,
        )],
    ));
    debug_assert_eq!(nodes.len(), BALL_NODE + 1);
    nodes
}
