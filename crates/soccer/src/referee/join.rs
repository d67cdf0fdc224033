//! The join rules of `init`: which side a team gets, the uniform number, the heterogeneous
//! robot-type limits, and the automatic initial position (`GameStateAspect` and
//! `SoccerRuleAspect` in the original). They read the game and the teammates, never the physics.

use physics::Vec3;

use crate::agent::AgentSlot;
use crate::config::SimConfig;
use crate::game::GameState;
use protocol::Side;

/// Where a successful `init` puts a player.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Joined {
    /// Its team.
    pub side: Side,
    /// Its uniform number.
    pub unum: u32,
    /// The torso position of its automatic initial place.
    pub position: Vec3,
    /// Its world yaw (rad): facing the opponents' goal.
    pub yaw: f64,
}

/// Admits a robot of `robot_type` asking for `team` and uniform number `wanted` (0 = lowest
/// free), given the agents already connected: the side by team name (left first), the number,
/// the type limits, then the `k`-th automatic initial position of its side. On failure the
/// reason, and the game is unchanged but for a side newly claimed by the team name (as the
/// original).
pub(crate) fn join(
    game: &mut GameState,
    agents: &[AgentSlot],
    config: &SimConfig,
    robot_type: u8,
    wanted: u32,
    team: &str,
) -> Result<Joined, String> {
    let side = game
        .claim_side(team)
        .ok_or_else(|| format!("both sides are taken; team {team:?} cannot join"))?;
    let mates: Vec<&AgentSlot> = agents.iter().filter(|a| a.side == Some(side)).collect();
    let unum = choose_unum(&mates, wanted, config.max_players_per_team)?;
    check_robot_types(&mates, robot_type, config)?;
    let k = game.init_positions_given[side.index()];
    game.init_positions_given[side.index()] += 1;
    let yaw = if side == Side::Left { -90.0f64 } else { 90.0 };
    Ok(Joined {
        side,
        unum,
        position: initial_position(config, side, k),
        yaw: yaw.to_radians(),
    })
}

/// The automatic initial position of the `k`-th agent of a team (`GameStateAspect`).
pub(crate) fn initial_position(config: &SimConfig, side: Side, k: u32) -> Vec3 {
    let r = config.agent_radius;
    let top = config.field_width / 2.0 - 2.0 * r;
    let per_column = ((top + config.field_width / 2.0) / (3.0 * r)).floor() as u32 + 1;
    let column = k / per_column;
    let row = k % per_column;
    let x = -config.field_length / 2.0 + 2.0 * r + column as f64 * 2.0 * r;
    let y = top - row as f64 * 3.0 * r;
    Vec3::new(x * side.sign(), y, r)
}

/// The uniform number for a player asking for `wanted` (0 = the lowest free) in a team of
/// `mates`, at most `max` players.
pub(crate) fn choose_unum(mates: &[&AgentSlot], wanted: u32, max: u32) -> Result<u32, String> {
    let taken = |n: u32| mates.iter().any(|a| a.unum == n);
    if mates.len() as u32 >= max {
        return Err(format!("the team already has {max} players"));
    }
    if wanted == 0 {
        return (1..=max)
            .find(|n| !taken(*n))
            .ok_or_else(|| "no free uniform number".to_string());
    }
    if wanted > max {
        return Err(format!("uniform number {wanted} is over {max}"));
    }
    if taken(wanted) {
        return Err(format!("uniform number {wanted} is taken"));
    }
    Ok(wanted)
}

/// The heterogeneous-robot rules: at most MaxRobotTypeCount of one type, at most
/// MaxSumTwoRobotTypes for the two most used types, and a full team uses at least
/// MinRobotTypesCount types.
pub(crate) fn check_robot_types(
    mates: &[&AgentSlot],
    robot_type: u8,
    config: &SimConfig,
) -> Result<(), String> {
    let mut counts = [0u32; nao::ROBOT_TYPE_COUNT as usize];
    for mate in mates {
        if let Some(body) = &mate.body {
            counts[body.robot.model().robot_type() as usize] += 1;
        }
    }
    counts[robot_type as usize] += 1;
    if counts[robot_type as usize] > config.max_robot_type_count {
        return Err(format!(
            "more than {} robots of type {robot_type}",
            config.max_robot_type_count
        ));
    }
    let mut sorted = counts;
    sorted.sort_unstable_by(|a, b| b.cmp(a));
    if sorted[0] + sorted[1] > config.max_sum_two_robot_types {
        return Err(format!(
            "the two most used types exceed {}",
            config.max_sum_two_robot_types
        ));
    }
    let players: u32 = counts.iter().sum();
    let types = counts.iter().filter(|c| **c > 0).count() as u32;
    if players == config.max_players_per_team && types < config.min_robot_types_count {
        return Err(format!(
            "a full team needs at least {} robot types",
            config.min_robot_types_count
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ids::AgentId;

    fn mate(unum: u32) -> AgentSlot {
        let mut slot = AgentSlot::new(AgentId(unum));
        slot.side = Some(Side::Left);
        slot.unum = unum;
        slot
    }

    #[test]
    fn uniform_numbers_lowest_free_or_as_asked() {
        let (a, b) = (mate(1), mate(3));
        let mates = [&a, &b];
        assert_eq!(choose_unum(&mates, 0, 11), Ok(2));
        assert_eq!(choose_unum(&mates, 5, 11), Ok(5));
        assert!(choose_unum(&mates, 3, 11).is_err());
        assert!(choose_unum(&mates, 12, 11).is_err());
        assert!(choose_unum(&mates, 0, 2).is_err());
    }

    #[test]
    fn initial_positions_fill_columns_on_the_own_half() {
        let c = SimConfig::default();
        let first = initial_position(&c, Side::Left, 0);
        let second = initial_position(&c, Side::Left, 1);
        assert!(first.x < 0.0 && first.y > second.y && first.x == second.x);
        assert_eq!(initial_position(&c, Side::Right, 0).x, -first.x);
    }
}
