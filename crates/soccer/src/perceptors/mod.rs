//! Perceptors: the agent's message, one file per predicate. Which ones a robot has is its model's
//! data (`nao::RobotModel::perceptors`); for the NAO the message reads, in the original's order,
//! `time GS [hear] GYR ACC HJ(hj1) HJ(hj2) [See] HJ(arms) HJ(legs with FRP before the joint of the
//! foot or toe it sits on)`.
//!
//! Each perceptor computes its readings once and hands them to a [`PerceptSink`] (`sink.rs`): the
//! text writer (what a socket carries) or a [`TypedPercept`] (an in-process client's typed values,
//! equal to what the text says).

mod frp;
mod game_state;
mod hear;
mod inertial;
mod joints;
mod sink;
mod time;
pub mod vision;

pub use hear::{Heard, hear_direction};
pub use sink::{FootReading, GameStateReading, PerceptSink, TypedPercept};
pub use vision::{PlayerView, VisionNoise};

use nao::{PerceptorKind, RobotModel};
use physics::{Vec3, World};
use rand_chacha::ChaCha8Rng;

use crate::agent::AgentSlot;
use crate::config::SimConfig;
use crate::field::FieldMarks;
use crate::game::GameState;

/// Vision is sent in every third perceptor cycle, starting with the first.
pub const VISION_INTERVAL: u64 = 3;

/// What every agent's perceptors read this cycle.
pub struct WorldView<'a> {
    /// The physics world after the step.
    pub world: &'a World,
    /// Simulation time after the step (s).
    pub time: f64,
    /// The game.
    pub game: &'a GameState,
    /// The configuration.
    pub config: &'a SimConfig,
    /// Landmarks and lines.
    pub marks: &'a FieldMarks,
    /// Ball centre.
    pub ball: Vec3,
    /// The players others can see.
    pub players: &'a [PlayerView],
    /// This cycle's messages.
    pub heard: &'a [Heard],
}

/// Writes the message for `agent` into `out` (a text writer or a typed percept, cleared by the
/// caller). Agents without a robot get nothing.
///
/// Which perceptors there are comes from the robot's model (`nao::RobotModel::perceptors`, the
/// joints' `HJ`, the feet's `FRP`); their order is the original's walk of the robot's scene graph:
/// the torso's perceptors as declared, then for each joint the `FRP` of the part it moves, its
/// `HJ`, and the other perceptors on that part (the camera after `hj2`).
pub fn write_percept(
    view: &WorldView<'_>,
    agent: &mut AgentSlot,
    rng: &mut ChaCha8Rng,
    out: &mut impl PerceptSink,
) {
    let Some(model) = agent.body.as_ref().map(|b| b.robot.model()) else {
        return;
    };
    let with_vision = agent.perceptor_cycle.is_multiple_of(VISION_INTERVAL);
    for (index, perceptor) in model.perceptors().iter().enumerate() {
        if model.parent_joint(perceptor.body).is_none() {
            write_perceptor(view, agent, model, index, with_vision, rng, out);
        }
    }
    for (joint_index, joint) in model.joints().iter().enumerate() {
        if let Some(body) = agent.body.as_ref() {
            for (frp_index, sensor) in model.frps().iter().enumerate() {
                if sensor.body == joint.child {
                    frp::write(out, &body.robot, frp_index);
                }
            }
            joints::write(out, view.world, &body.robot, joint_index);
        }
        for (index, perceptor) in model.perceptors().iter().enumerate() {
            if perceptor.body == joint.child {
                write_perceptor(view, agent, model, index, with_vision, rng, out);
            }
        }
    }
}

/// Writes perceptor `index` of `model` (the model of `agent`'s robot).
fn write_perceptor(
    view: &WorldView<'_>,
    agent: &mut AgentSlot,
    model: &'static RobotModel,
    index: usize,
    with_vision: bool,
    rng: &mut ChaCha8Rng,
    out: &mut impl PerceptSink,
) {
    let perceptor = &model.perceptors()[index];
    let name = perceptor.name.as_deref().unwrap_or_default();
    match perceptor.kind {
        PerceptorKind::Time => time::write(out, view.time),
        PerceptorKind::GameState => game_state::write(out, view, agent),
        PerceptorKind::Hear => hear::write(out, view, agent),
        PerceptorKind::Gyro => {
            if let Some(body) = agent.body.as_ref() {
                inertial::write_gyro(out, view.world, &body.robot, name, perceptor.body);
            }
        }
        PerceptorKind::Accelerometer => {
            // Its reading is the robot's accelerometer with the same rank among the model's.
            let rank = model.perceptors()[..index]
                .iter()
                .filter(|p| p.kind == PerceptorKind::Accelerometer)
                .count();
            if let Some(body) = agent.body.as_ref() {
                inertial::write_accelerometer(out, &body.robot, name, rank);
            }
        }
        PerceptorKind::Vision => {
            if with_vision && let Some(body) = agent.body.as_ref() {
                vision::write(out, view, agent.id, agent.side, body, perceptor.body, rng);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::Body;
    use crate::ids::AgentId;
    use physics::{CollisionGroup, Iso3, WorldParams};
    use rand::SeedableRng;

    /// The predicate names of one message (with the `n` of those that carry one).
    fn predicates(message: &[u8]) -> Vec<String> {
        sexp::parse(message)
            .doc
            .lists()
            .map(|l| {
                let name = l.name().unwrap_or("?");
                match l.value_of("n").and_then(|a| a.as_str()) {
                    Some(n) => format!("{name} {n}"),
                    None => name.to_string(),
                }
            })
            .collect()
    }

    /// The first message of a standing robot of `model`, with vision due.
    fn message_of(model: &'static RobotModel) -> Vec<String> {
        let config = SimConfig::default();
        let mut world = World::new(WorldParams::default());
        crate::field::add_ground(&mut world);
        let pose = Iso3::from_parts(Vec3::new(-3.0, 0.0, 0.4).into(), nao::upright(0.0));
        let robot = nao::Robot::build(&mut world, model, pose, CollisionGroup(1));
        let mut agent = AgentSlot::new(AgentId(1));
        agent.body = Some(Body {
            robot,
            calibration: Vec3::zeros(),
            freeze: None,
        });
        let (marks, game) = (FieldMarks::new(&config), GameState::default());
        let view = WorldView {
            world: &world,
            time: 0.0,
            game: &game,
            config: &config,
            marks: &marks,
            ball: Vec3::new(0.0, 0.0, 0.042),
            players: &[],
            heard: &[],
        };
        let mut out = sexp::Writer::new();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        write_percept(&view, &mut agent, &mut rng, &mut out);
        predicates(out.as_bytes())
    }

    #[test]
    fn the_nao_declares_the_original_message() {
        let names = message_of(nao::robot_model(0).unwrap());
        assert_eq!(
            names[..7],
            [
                "time",
                "GS",
                "GYR torso",
                "ACC torso",
                "HJ hj1",
                "HJ hj2",
                "See"
            ]
        );
        assert_eq!(names.len(), 7 + 20, "{names:?}");
    }

    #[test]
    fn a_robot_type_gets_the_perceptors_its_model_declares() {
        // Type 0 with an accelerometer named `imu` and a camera on the torso, no gyroscope.
        let text = include_str!("../../../nao/models/nao_type0.toml")
            .replacen(
                "kind = \"gyro\"\nname = \"torso\"",
                "kind = \"accelerometer\"\nname = \"imu\"",
                1,
            )
            .replacen(
                "kind = \"vision\"\nbody = \"head\"",
                "kind = \"vision\"\nbody = \"torso\"",
                1,
            );
        let model = Box::leak(Box::new(RobotModel::from_toml_str(&text).unwrap()));
        let names = message_of(model);
        assert_eq!(
            names[..6],
            ["time", "GS", "ACC imu", "ACC torso", "See", "HJ hj1"],
            "{names:?}"
        );
        assert!(!names.iter().any(|n| n.starts_with("GYR")));
    }
}
