//! Carrying out the referee's [`Order`]s on the physics world (the rules only say what to do).

use nao::Robot;
use physics::{Iso3, Vec3, World};

use super::Order;
use crate::agent::{AgentSlot, JointFreeze};
use crate::ball::Ball;
use crate::ids::AgentId;

/// Carries out the referee's orders.
pub(crate) fn apply_orders(
    world: &mut World,
    ball: &Ball,
    agents: &mut [AgentSlot],
    orders: &[Order],
) {
    fn robot_of(agents: &[AgentSlot], agent: AgentId) -> Option<&Robot> {
        agents
            .iter()
            .find(|a| a.id == agent)
            .and_then(|a| a.body.as_ref())
            .map(|b| &b.robot)
    }
    for order in orders {
        match order {
            Order::FreezeJoints {
                agent,
                joints,
                frozen_cycles,
                thaw_cycles,
            } => {
                if let Some(body) = agents
                    .iter_mut()
                    .find(|a| a.id == *agent)
                    .and_then(|a| a.body.as_mut())
                {
                    body.freeze = Some(JointFreeze {
                        joints: joints.clone(),
                        elapsed: 0,
                        frozen_cycles: *frozen_cycles,
                        thaw_cycles: *thaw_cycles,
                    });
                }
            }
            Order::PlaceBall(p) => {
                world.set_body_pose(ball.body, Iso3::translation(p.x, p.y, p.z));
                world.set_body_velocity(ball.body, Vec3::zeros(), Vec3::zeros());
                world.enable_body(ball.body);
            }
            // The original moves agents without enabling their bodies (`SoccerBase::MoveAgent`,
            // `MoveAndRotateAgent`): a robot at rest stays asleep where it is put.
            Order::MovePlayer { agent, torso } => {
                if let Some(robot) = robot_of(agents, *agent) {
                    robot.move_to(world, *torso);
                }
            }
            Order::Reposition { agent, torso, yaw } => {
                if let Some(robot) = robot_of(agents, *agent) {
                    robot.move_upright(world, *torso, *yaw);
                }
            }
        }
    }
}
