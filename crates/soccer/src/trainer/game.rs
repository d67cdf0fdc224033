//! `(playMode MODE)`, `(kickOff Left|Right|None)`, `(time T)`, `(score (left L)(right R))`.

use sexp::List;

use crate::play_mode::{PlayMode, Side};
use crate::simulation::SimState;

/// Sets the play mode by its wire name (case-sensitive).
pub fn play_mode(state: &mut SimState, list: &List<'_, '_>) {
    let name = list.atom_arg(0).and_then(|a| a.as_str()).unwrap_or("");
    match PlayMode::from_name(name) {
        Some(mode) => state.game.set_play_mode(mode),
        None => tracing::warn!(mode = name, "unknown play mode ignored"),
    }
}

/// A kick-off for the named team, or the team whose turn it is for `None`.
pub fn kick_off(state: &mut SimState, list: &List<'_, '_>) {
    let name = list.atom_arg(0).and_then(|a| a.as_str()).unwrap_or("");
    match Side::from_trainer_name(name) {
        Some(side) => state.game.kick_off(side),
        None => tracing::warn!(team = name, "kickOff needs Left, Right or None"),
    }
}

/// Sets the game time (T >= 0).
pub fn time(state: &mut SimState, list: &List<'_, '_>) {
    match list.atom_arg(0).and_then(|a| a.as_f64()) {
        Some(t) if t >= 0.0 && t.is_finite() => state.game.game_time = t,
        _ => tracing::warn!("time needs a number >= 0"),
    }
}

/// Sets both scores (both >= 0 required).
pub fn score(state: &mut SimState, list: &List<'_, '_>) {
    let read = |name| {
        list.value_of(name)
            .and_then(|a| a.as_i32())
            .filter(|v| *v >= 0)
    };
    match (read("left"), read("right")) {
        (Some(l), Some(r)) => state.game.score = [l as u32, r as u32],
        _ => tracing::warn!("score needs (left L) and (right R), both >= 0"),
    }
}
