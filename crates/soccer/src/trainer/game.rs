//! `(playMode MODE)`, `(kickOff Left|Right|None)`, `(time T)`, `(score (left L)(right R))`.

use sexp::List;

use super::TrainerContext;
use protocol::{PlayMode, Side};

/// `(playMode MODE)`: a play mode by its wire name (case-sensitive), or the unknown name.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SetPlayMode(Result<PlayMode, String>);

impl SetPlayMode {
    pub(crate) fn parse(list: &List<'_, '_>) -> Self {
        let name = list.atom_arg(0).and_then(|a| a.as_str()).unwrap_or("");
        SetPlayMode(PlayMode::from_name(name).ok_or_else(|| name.to_string()))
    }

    /// Sets the play mode.
    pub(crate) fn apply(self, ctx: &mut TrainerContext<'_>) {
        match self.0 {
            Ok(mode) => ctx.game.set_play_mode(mode),
            Err(name) => ctx.warn(&format!("unknown play mode {name:?} ignored")),
        }
    }
}

/// `(kickOff TEAM)`: a side, `None` (the team whose turn it is), or the unknown name.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct KickOff(Result<Option<Side>, String>);

impl KickOff {
    pub(crate) fn parse(list: &List<'_, '_>) -> Self {
        let name = list.atom_arg(0).and_then(|a| a.as_str()).unwrap_or("");
        KickOff(Side::from_trainer_name(name).ok_or_else(|| name.to_string()))
    }

    /// A kick-off for the named team, or the team whose turn it is for `None`.
    pub(crate) fn apply(self, ctx: &mut TrainerContext<'_>) {
        match self.0 {
            Ok(side) => ctx.game.kick_off(side),
            Err(name) => ctx.warn(&format!("kickOff needs Left, Right or None, not {name:?}")),
        }
    }
}

/// `(time T)`: the game time, if it is a finite number >= 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SetTime(Option<f64>);

impl SetTime {
    pub(crate) fn parse(list: &List<'_, '_>) -> Self {
        SetTime(
            list.atom_arg(0)
                .and_then(|a| a.as_f64())
                .filter(|t| *t >= 0.0 && t.is_finite()),
        )
    }

    /// Sets the game time.
    pub(crate) fn apply(self, ctx: &mut TrainerContext<'_>) {
        match self.0 {
            Some(t) => ctx.game.game_time = t,
            None => ctx.warn("time needs a number >= 0"),
        }
    }
}

/// `(score (left L)(right R))`: both scores, if both are given and >= 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SetScore(Option<[u32; 2]>);

impl SetScore {
    pub(crate) fn parse(list: &List<'_, '_>) -> Self {
        let read = |name| {
            list.value_of(name)
                .and_then(|a| a.as_i32())
                .filter(|v| *v >= 0)
        };
        SetScore(match (read("left"), read("right")) {
            (Some(l), Some(r)) => Some([l as u32, r as u32]),
            _ => None,
        })
    }

    /// Sets both scores.
    pub(crate) fn apply(self, ctx: &mut TrainerContext<'_>) {
        match self.0 {
            Some(score) => ctx.game.score = score,
            None => ctx.warn("score needs (left L) and (right R), both >= 0"),
        }
    }
}
