//! `(GS [(unum N) (team left|right)] [(sl L) (sr R)] (t T) (pm MODE))`.

use super::{GameStateReading, PerceptSink, WorldView};
use crate::agent::AgentSlot;

/// Writes the game state; unum and team only in the first message after the team was assigned.
pub fn write(out: &mut impl PerceptSink, view: &WorldView<'_>, agent: &mut AgentSlot) {
    let game = view.game;
    let mut unum_team = None;
    if agent.announce_team
        && let Some(side) = agent.side
    {
        unum_team = Some((agent.unum, side.percept_name()));
        agent.announce_team = false;
    }
    out.game_state(&GameStateReading {
        unum_team,
        score: view.config.report_score.then_some(game.score),
        time: game.game_time as f32,
        play_mode: game.play_mode,
    });
}
