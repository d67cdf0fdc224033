//! The predicates before the scene: the environment header of a full state (field, rules and the
//! play-mode names) and the game-state report (`GameStateItem`) of every message: the time
//! always, the team names once known, half, scores and play mode when they change.

use sexp::Writer;

use crate::config::SimConfig;
use crate::game::GameState;
use crate::play_mode::{ALL_PLAY_MODES, PlayMode};

/// Writes the environment predicates of a full state (without the surrounding parentheses).
pub fn write_environment(config: &SimConfig, w: &mut Writer) {
    let values = [
        ("FieldLength", config.field_length),
        ("FieldWidth", config.field_width),
        ("FieldHeight", config.field_height),
        ("GoalWidth", config.goal_width),
        ("GoalDepth", config.goal_depth),
        ("GoalHeight", config.goal_height),
        ("BorderSize", config.border_size),
        ("FreeKickDistance", config.free_kick_distance),
        ("WaitBeforeKickOff", config.wait_before_kick_off),
        ("AgentRadius", config.agent_radius),
        ("BallRadius", config.ball_radius),
        ("BallMass", config.ball_mass),
        ("RuleGoalPauseTime", config.rule_goal_pause_time),
        ("RuleKickInPauseTime", config.rule_kick_in_pause_time),
        ("RuleHalfTime", config.rule_half_time),
        ("PassModeMinOppBallDist", config.pass_mode_min_opp_ball_dist),
        ("PassModeDuration", config.pass_mode_duration),
    ];
    for (name, value) in values {
        // The original keeps these as floats.
        w.open(name).g6(value as f32 as f64).close();
    }
    w.open("play_modes");
    for mode in ALL_PLAY_MODES {
        w.atom(mode.name());
    }
    w.close();
}

/// What one monitor was last told about the game.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GameReport {
    team_sent: [bool; 2],
    half: Option<u8>,
    score: [Option<u32>; 2],
    play_mode: Option<PlayMode>,
}

impl GameReport {
    /// Forget everything sent: the next report repeats all predicates (a full state).
    pub fn reset(&mut self) {
        *self = GameReport::default();
    }

    /// Writes `(time T)` and whatever changed since the last report.
    pub fn write(&mut self, game: &GameState, w: &mut Writer) {
        w.open("time").g6(game.game_time as f32 as f64).close();
        for (k, predicate) in ["team_left", "team_right"].iter().enumerate() {
            let name = game.team_names[k].as_deref().unwrap_or("");
            if !self.team_sent[k] && !name.is_empty() {
                w.open(predicate).atom(name).close();
                self.team_sent[k] = true;
            }
        }
        if self.half != Some(game.half) {
            w.open("half").int(game.half as i64).close();
            self.half = Some(game.half);
        }
        for (k, predicate) in ["score_left", "score_right"].iter().enumerate() {
            if self.score[k] != Some(game.score[k]) {
                w.open(predicate).int(game.score[k] as i64).close();
                self.score[k] = Some(game.score[k]);
            }
        }
        if self.play_mode != Some(game.play_mode) {
            w.open("play_mode")
                .int(game.play_mode.number() as i64)
                .close();
            self.play_mode = Some(game.play_mode);
        }
    }
}
