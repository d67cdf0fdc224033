//! `(GS [(unum N) (team left|right)] [(sl L) (sr R)] (t T) (pm MODE))`.

use sexp::Writer;

use super::WorldView;
use crate::agent::AgentSlot;

/// Writes the game state; unum and team only in the first message after the team was assigned.
pub fn write(out: &mut Writer, view: &WorldView<'_>, agent: &mut AgentSlot) {
    let game = view.game;
    out.open("GS");
    if agent.announce_team
        && let Some(side) = agent.side
    {
        out.child("unum").int(agent.unum as i64).close();
        out.child("team").atom(side.percept_name()).close();
        agent.announce_team = false;
    }
    if view.config.report_score {
        out.child("sl").int(game.score[0] as i64).close();
        out.child("sr").int(game.score[1] as i64).close();
    }
    out.child("t").fixed2(game.game_time as f32).close();
    out.child("pm").atom(game.play_mode.name()).close();
    out.close();
}
