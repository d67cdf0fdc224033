//! Moving players out of places they may not be (the original's `ClearPlayers`): out of a circle
//! around the ball at set pieces, out of an area (the opponents' half before a kick-off, the
//! penalty area at a goal kick).

use physics::Vec3;

use super::pitch::Area;
use super::situation::{Order, PlayerSnapshot};
use protocol::Side;

/// Players of `side` closer than `radius` to `centre` (on the ground) are moved radially to
/// `move_to` from it; one standing on the centre itself steps back towards its own goal.
pub fn clear_circle(
    players: &[PlayerSnapshot],
    side: Side,
    centre: &Vec3,
    radius: f64,
    move_to: f64,
    orders: &mut Vec<Order>,
) {
    for p in players.iter().filter(|p| p.side == side) {
        let mut offset = Vec3::new(p.torso.x - centre.x, p.torso.y - centre.y, 0.0);
        let distance = offset.norm();
        if distance >= radius {
            continue;
        }
        if distance < 1e-9 {
            offset = Vec3::new(-side.sign(), 0.0, 0.0);
        } else {
            offset /= distance;
        }
        let target = Vec3::new(
            centre.x + offset.x * move_to,
            centre.y + offset.y * move_to,
            p.torso.z,
        );
        orders.push(Order::MovePlayer {
            agent: p.agent,
            torso: target,
        });
    }
}

/// Players of `side` inside `area` are moved out of it towards their own goal, `move_dist`
/// beyond its edge.
pub fn clear_area(
    players: &[PlayerSnapshot],
    side: Side,
    area: &Area,
    move_dist: f64,
    orders: &mut Vec<Order>,
) {
    for p in players.iter().filter(|p| p.side == side) {
        if !area.contains(&p.torso) {
            continue;
        }
        let x = match side {
            Side::Left => area.min[0] - move_dist,
            Side::Right => area.max[0] + move_dist,
        };
        orders.push(Order::MovePlayer {
            agent: p.agent,
            torso: Vec3::new(x, p.torso.y, p.torso.z),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::AgentId;

    fn player(id: u32, side: Side, x: f64, y: f64) -> PlayerSnapshot {
        PlayerSnapshot::standing(id, side, x, y)
    }

    #[test]
    fn only_the_named_team_inside_the_circle_moves_out_radially() {
        let players = [
            player(1, Side::Right, 1.0, 0.0),
            player(2, Side::Right, 3.0, 0.0),
            player(3, Side::Left, 0.5, 0.0),
        ];
        let mut orders = Vec::new();
        clear_circle(&players, Side::Right, &Vec3::zeros(), 2.0, 2.5, &mut orders);
        assert_eq!(
            orders,
            vec![Order::MovePlayer {
                agent: AgentId(1),
                torso: Vec3::new(2.5, 0.0, 0.35)
            }]
        );
    }

    #[test]
    fn a_player_in_an_area_steps_out_towards_its_own_goal() {
        let area = Area {
            min: [0.0, -20.0],
            max: [25.0, 20.0],
        };
        let players = [
            player(1, Side::Left, 4.0, 1.0),
            player(2, Side::Left, -1.0, 0.0),
        ];
        let mut orders = Vec::new();
        clear_area(&players, Side::Left, &area, 2.5, &mut orders);
        assert_eq!(
            orders,
            vec![Order::MovePlayer {
                agent: AgentId(1),
                torso: Vec3::new(-2.5, 1.0, 0.35)
            }]
        );
    }
}
