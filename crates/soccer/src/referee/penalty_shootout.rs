//! The penalty shootout rule (`PenaltyShootout`): the right team defends, and its goalie must stay
//! in its penalty area. The referee scores the goal this rule finds and ends the shootout.

use super::pitch::Pitch;
use super::situation::Situation;
use protocol::Side;

/// Whether a right-team player's torso is outside its penalty area forward or sideways (behind
/// the goal line does not count, as in the original, which tests only the area's front and sides).
pub(super) fn goalie_left_its_area(pitch: &Pitch, situation: &Situation) -> bool {
    let area = pitch.penalty_area(Side::Right);
    situation.players.iter().any(|p| {
        p.side == Side::Right
            && (p.torso.x < area.min[0] || p.torso.y < area.min[1] || p.torso.y > area.max[1])
    })
}
