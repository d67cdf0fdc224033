//! One agent's subtree as the original's `nao_hetero.rsg` builds it: the agent's own identity
//! frame, then one frame per body (the body's world pose) holding that body's appearance:
//! model meshes (`models/naobody<T>.obj`, ...) with the team and number materials, or unit
//! spheres and capsules for the small parts.

use nao::{BodyModel, Robot, Shape};

use super::scene::{IDENTITY, Material, Matrix, Mesh, Node, Pose, Visibility};

/// The rotation of the body and head meshes inside their body frame (`setLocalRotation -90 0 180`
/// of `nao_hetero.rsg` and `naoneckhead.rsg`, as the original's float matrix).
const MESH_ROTATION: Matrix = [
    -1.0,
    3.82137e-15,
    8.74228e-08,
    -0.0,
    8.74228e-08,
    4.37114e-08,
    1.0,
    0.0,
    0.0,
    1.0,
    -4.37114e-08,
    0.0,
    0.0,
    0.0,
    0.0,
    1.0,
];

/// The length of the whole foot (foot plus toe) that the foot mesh is modelled at (m).
const TOTAL_FOOT_LENGTH: f64 = 0.16;

/// The subtree of an agent connected without a robot yet: its frame alone.
pub fn empty_agent() -> Node {
    Node::transform(Pose::Fixed(IDENTITY), Vec::new())
}

/// The subtree of an agent with `robot`.
pub fn robot_agent(robot: &Robot) -> Node {
    let model = robot.model();
    let robot_type = model.robot_type();
    let bodies = model.bodies();
    let children = bodies
        .iter()
        .zip(robot.bodies())
        .map(|(part, &body)| {
            Node::transform(Pose::Body(body), appearance(part, bodies, robot_type))
        })
        .collect();
    Node::transform(Pose::Fixed(IDENTITY), children)
}

fn materials(list: &[Material]) -> Vec<Material> {
    list.to_vec()
}

fn named(name: &str) -> Material {
    Material::Named(name.to_string())
}

/// The materials of a type-specific mesh: the hetero types 0..3 carry a `matType<T>` group, type 4's
/// meshes do not (as the recordings show for types 0 and 4).
fn typed(robot_type: u8, mut list: Vec<Material>) -> Vec<Material> {
    if robot_type < 4 {
        list.insert(list.len() - 1, named(&format!("matType{robot_type}")));
    }
    list
}

fn model_mesh(load: String, scale: [f32; 3], materials: Vec<Material>) -> Node {
    Node::mesh(Mesh {
        single_material: false,
        visibility: Visibility::Fixed(true),
        transparent: false,
        load,
        params: Vec::new(),
        scale,
        materials,
    })
}

fn shape_mesh(load: &str, params: Vec<f32>, scale: [f32; 3], material: &str) -> Node {
    Node::mesh(Mesh {
        single_material: true,
        visibility: Visibility::Fixed(true),
        transparent: false,
        load: load.to_string(),
        params,
        scale,
        materials: vec![named(material)],
    })
}

/// A number as the scene files' `(eval ...)` hands it on: printed with 6 significant digits.
fn eval_result(value: f64) -> f64 {
    format!("{value:.5e}").parse().unwrap_or(value)
}

fn box_x(part: &BodyModel) -> f64 {
    match part.shape {
        Shape::Box([x, _, _]) => x,
        _ => 0.0,
    }
}

fn box_size(parts: &[BodyModel], name: &str) -> [f64; 3] {
    parts
        .iter()
        .find(|p| p.name == name)
        .and_then(|p| match p.shape {
            Shape::Box(size) => Some(size),
            _ => None,
        })
        .unwrap_or([0.0; 3])
}

/// The visual children of one body frame.
fn appearance(part: &BodyModel, parts: &[BodyModel], robot_type: u8) -> Vec<Node> {
    let name = part.name.as_str();
    let uniform = |s: f64| [s as f32; 3];
    let team_white = || materials(&[Material::Team, named("naowhite")]);
    // Limb names start with their side (`r`/`l`): `rupperarm`, `lfoot`, ...
    let (side, limb) = name.split_at_checked(1).unwrap_or(("", name));
    match name {
        "torso" => vec![
            Node::transform(
                Pose::Fixed(MESH_ROTATION),
                vec![model_mesh(
                    format!("models/naobody{robot_type}.obj"),
                    uniform(box_x(part)),
                    typed(
                        robot_type,
                        vec![Material::Number, Material::Team, named("naowhite")],
                    ),
                )],
            ),
            // The trainer's selection marker (under the agent state), hidden until selected.
            Node::transform(
                Pose::Fixed(IDENTITY),
                vec![Node::mesh(Mesh {
                    single_material: true,
                    visibility: Visibility::WhenSelected,
                    transparent: true,
                    load: "StdUnitCylinder".to_string(),
                    params: vec![1.0, 1.0],
                    scale: [0.2, 0.2, 0.02],
                    materials: vec![named("matSelect")],
                })],
            ),
        ],
        "neck" => match part.shape {
            Shape::Capsule { radius, length } => vec![shape_mesh(
                "StdCapsule",
                vec![radius as f32, length as f32],
                [1.0; 3],
                "matDarkGrey",
            )],
            _ => Vec::new(),
        },
        "head" => vec![Node::transform(
            Pose::Fixed(MESH_ROTATION),
            vec![model_mesh(
                "models/naohead.obj".to_string(),
                [0.1; 3],
                materials(&[
                    Material::Team,
                    named("naoblack"),
                    named("naogrey"),
                    named("naowhite"),
                ]),
            )],
        )],
        _ => match limb {
            "shoulder" | "elbow" | "hip1" | "hip2" | "ankle" => {
                let radius = match part.shape {
                    Shape::Sphere { radius } => radius,
                    _ => 0.0,
                };
                let colour = if name.ends_with("ankle") {
                    "matRed"
                } else {
                    "matYellow"
                };
                vec![shape_mesh(
                    "StdUnitSphere",
                    Vec::new(),
                    uniform(radius),
                    colour,
                )]
            }
            "upperarm" => vec![model_mesh(
                format!("models/{side}upperarm{robot_type}.obj"),
                uniform(box_x(part)),
                typed(robot_type, team_white()),
            )],
            "lowerarm" => vec![model_mesh(
                format!("models/{side}lowerarm.obj"),
                uniform(box_x(part)),
                team_white(),
            )],
            "thigh" => {
                // Only the right thigh carries the uniform number.
                let mut list = team_white();
                if side == "r" {
                    list.insert(0, Material::Number);
                }
                vec![model_mesh(
                    format!("models/{side}thigh.obj"),
                    uniform(box_x(part)),
                    list,
                )]
            }
            "shank" => vec![model_mesh(
                format!("models/{side}shank{robot_type}.obj"),
                uniform(box_x(part)),
                typed(robot_type, team_white()),
            )],
            "foot" => {
                let [x, y, _] = box_size(parts, name).map(eval_result);
                let ratio = eval_result(y / TOTAL_FOOT_LENGTH);
                vec![model_mesh(
                    format!("models/{side}foot.obj"),
                    [x as f32, eval_result(x * ratio) as f32, x as f32],
                    team_white(),
                )]
            }
            "toe" => {
                let foot = box_size(parts, &format!("{side}foot")).map(eval_result);
                let toe = box_size(parts, name).map(eval_result);
                let scaled = |t: f64, f: f64| eval_result(foot[0] * eval_result(t / f)) as f32;
                vec![model_mesh(
                    format!("models/{side}foot.obj"),
                    [
                        foot[0] as f32,
                        scaled(toe[1], foot[1]),
                        scaled(toe[2], foot[2]),
                    ],
                    team_white(),
                )]
            }
            _ => Vec::new(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monitor::scene::{Kind, WriteContext, write_full};
    use physics::{CollisionGroup, Iso3, World, WorldParams};
    use sexp::Writer;

    fn full_text(robot_type: u8, team: Option<(crate::Side, u32)>) -> String {
        let mut world = World::new(WorldParams::default());
        let model = nao::robot_model(robot_type).unwrap();
        let robot = Robot::build(&mut world, model, Iso3::identity(), CollisionGroup(1));
        let mut node = robot_agent(&robot);
        assert_eq!(
            node.children.len(),
            model.bodies().len(),
            "one frame per body"
        );
        assert!(matches!(node.kind, Kind::Transform(Pose::Fixed(m)) if m == IDENTITY));
        let mut w = Writer::new();
        let ctx = WriteContext {
            world: &world,
            team,
            selected: false,
        };
        write_full(&mut node, &ctx, &mut w);
        String::from_utf8(w.into_inner()).unwrap()
    }

    #[test]
    fn type_0_has_its_meshes_and_the_type_material_and_no_toes() {
        let text = full_text(0, None);
        assert!(text.contains("(load models/naobody0.obj) (sSc 0.1 0.1 0.1)(resetMaterials matNum matTeam matType0 naowhite)"));
        assert!(text.contains("(load models/rshank0.obj) (sSc 0.08 0.08 0.08)(resetMaterials matTeam matType0 naowhite)"));
        assert!(text.contains(
            "(load models/lfoot.obj) (sSc 0.08 0.08 0.08)(resetMaterials matTeam naowhite)"
        ));
        assert_eq!(text.matches("foot.obj").count(), 2, "no toe meshes");
    }

    #[test]
    fn type_4_feet_are_scaled_to_foot_and_toe_and_team_materials_follow_init() {
        let text = full_text(4, Some((crate::Side::Right, 7)));
        assert!(text.contains("(load models/rfoot.obj) (sSc 0.08 0.062241 0.08)"));
        assert!(text.contains("(load models/rfoot.obj) (sSc 0.08 0.0228259 0.04)"));
        assert!(text.contains("(resetMaterials matNum7 matRight naowhite)"));
        assert!(!text.contains("matTeam") && !text.contains("matType"));
        // Only the right thigh shows the number.
        assert!(text.contains("(load models/rthigh.obj) (sSc 0.07 0.07 0.07)(resetMaterials matNum7 matRight naowhite)"));
        assert!(text.contains(
            "(load models/lthigh.obj) (sSc 0.07 0.07 0.07)(resetMaterials matRight naowhite)"
        ));
    }
}
