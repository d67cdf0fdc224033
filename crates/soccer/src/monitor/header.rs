//! The predicates before the scene: the environment header of a full state (field, rules and the
//! play-mode names) and the game-state report (`GameStateItem`) of every message: the time
//! always, the team names once known, half, scores and play mode when they change.

use sexp::Writer;

use crate::config::SimConfig;
use crate::game::GameState;
use protocol::{ALL_PLAY_MODES, PlayMode};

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
    /// Fouls reported so far (a full state does not repeat old fouls).
    fouls_sent: usize,
}

impl GameReport {
    /// Forget everything sent: the next report repeats all predicates (a full state).
    pub fn reset(&mut self) {
        *self = GameReport {
            fouls_sent: self.fouls_sent,
            ..GameReport::default()
        };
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
        for (k, predicate) in ["pass_mode_score_wait_left", "pass_mode_score_wait_right"]
            .iter()
            .enumerate()
        {
            if let Some(left) = game.pass_mode_score_wait[k] {
                w.open(predicate).g6(left as f32 as f64).close();
            }
        }
        for foul in game.fouls.iter().skip(self.fouls_sent) {
            // Teams as the original's TTeamIndex: 1 left, 2 right.
            w.open("foul")
                .int(foul.index as i64)
                .int(foul.kind as i64)
                .int(foul.side.index() as i64 + 1)
                .int(foul.unum as i64)
                .close();
        }
        self.fouls_sent = game.fouls.len();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(r: &mut GameReport, game: &GameState) -> String {
        let mut w = Writer::new();
        r.write(game, &mut w);
        String::from_utf8(w.into_inner()).unwrap()
    }

    #[test]
    fn predicates_go_out_once_and_again_on_change_or_reset() {
        let mut game = GameState::default();
        let mut r = GameReport::default();
        assert_eq!(
            report(&mut r, &game),
            "(time 0)(half 1)(score_left 0)(score_right 0)(play_mode 0)"
        );
        assert_eq!(report(&mut r, &game), "(time 0)");
        game.team_names[0] = Some("Test".into());
        game.score = [2, 0];
        game.game_time = 2.44;
        game.set_play_mode(PlayMode::PlayOn);
        assert_eq!(
            report(&mut r, &game),
            "(time 2.44)(team_left Test)(score_left 2)(play_mode 3)"
        );
        assert_eq!(report(&mut r, &game), "(time 2.44)");
        r.reset();
        assert_eq!(
            report(&mut r, &game),
            "(time 2.44)(team_left Test)(half 1)(score_left 2)(score_right 0)(play_mode 3)"
        );
    }

    #[test]
    fn fouls_are_reported_once_and_pass_mode_waits_while_they_last() {
        let mut game = GameState::default();
        let mut r = GameReport::default();
        report(&mut r, &game);
        game.record_foul(crate::game::FoulKind::Incapable, crate::Side::Right, 7);
        game.pass_mode_score_wait[0] = Some(8.5);
        assert_eq!(
            report(&mut r, &game),
            "(time 0)(pass_mode_score_wait_left 8.5)(foul 0 4 2 7)"
        );
        game.pass_mode_score_wait[0] = None;
        assert_eq!(report(&mut r, &game), "(time 0)");
        r.reset();
        assert!(!report(&mut r, &game).contains("foul"));
    }

    #[test]
    fn the_environment_lists_the_rules_and_all_play_modes() {
        let mut w = Writer::new();
        write_environment(&SimConfig::default(), &mut w);
        let text = String::from_utf8(w.into_inner()).unwrap();
        assert!(text.starts_with("(FieldLength 30)(FieldWidth 20)(FieldHeight 40)(GoalWidth 2.1)"));
        assert!(text.contains("(BallMass 0.026)(RuleGoalPauseTime 3)"));
        assert!(text.ends_with("direct_free_kick_right pass_left pass_right)"));
        assert_eq!(text.matches(' ').count(), 17 + 21);
    }
}
