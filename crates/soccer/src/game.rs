//! The state of the game itself: play mode, clocks, score and teams.

use crate::play_mode::{PlayMode, Side};

/// Play mode, game time, half, score and team names.
#[derive(Clone, Debug, PartialEq)]
pub struct GameState {
    /// The current play mode.
    pub play_mode: PlayMode,
    /// Game time when the play mode last changed (s).
    pub mode_changed_at: f64,
    /// Game time (s); stands still in BeforeKickOff and GameOver.
    pub game_time: f64,
    /// Half 1 or 2.
    pub half: u8,
    /// Goals of the left and the right team.
    pub score: [u32; 2],
    /// Team names, left and right, once claimed by an `init`.
    pub team_names: [Option<String>; 2],
    /// The team that kicks off next.
    pub next_kick_off: Side,
    /// How many agents of each team asked for an initial position (for the automatic layout).
    pub init_positions_given: [u32; 2],
}

impl Default for GameState {
    fn default() -> Self {
        GameState {
            play_mode: PlayMode::BeforeKickOff,
            mode_changed_at: 0.0,
            game_time: 0.0,
            half: 1,
            score: [0, 0],
            team_names: [None, None],
            next_kick_off: Side::Left,
            init_positions_given: [0, 0],
        }
    }
}

impl GameState {
    /// Changes the play mode (and records when).
    pub fn set_play_mode(&mut self, mode: PlayMode) {
        if mode != self.play_mode {
            tracing::debug!(from = self.play_mode.name(), to = mode.name(), "play mode");
        }
        self.play_mode = mode;
        self.mode_changed_at = self.game_time;
    }

    /// The side whose team is called `name`, claiming a free side for a new name (left first).
    /// `None` when both sides are taken by other names.
    pub fn claim_side(&mut self, name: &str) -> Option<Side> {
        for side in [Side::Left, Side::Right] {
            if self.team_names[side.index()].as_deref() == Some(name) {
                return Some(side);
            }
        }
        for side in [Side::Left, Side::Right] {
            if self.team_names[side.index()].is_none() {
                self.team_names[side.index()] = Some(name.to_string());
                return Some(side);
            }
        }
        None
    }

    /// The kick-off: `side`, or the team whose turn it is when `None`.
    pub fn kick_off(&mut self, side: Option<Side>) {
        let side = side.unwrap_or(self.next_kick_off);
        self.set_play_mode(PlayMode::kick_off(side));
        self.next_kick_off = side.opponent();
    }

    /// Advances the game clock by one cycle where it runs.
    pub fn advance_clock(&mut self, dt: f64) {
        if !self.play_mode.clock_stopped() {
            self.game_time += dt;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sides_are_claimed_by_arrival_and_a_third_name_fails() {
        let mut game = GameState::default();
        assert_eq!(game.claim_side("A"), Some(Side::Left));
        assert_eq!(game.claim_side("B"), Some(Side::Right));
        assert_eq!(game.claim_side("A"), Some(Side::Left));
        assert_eq!(game.claim_side("C"), None);
    }

    #[test]
    fn the_clock_stands_before_kick_off() {
        let mut game = GameState::default();
        game.advance_clock(0.02);
        assert_eq!(game.game_time, 0.0);
        game.kick_off(None);
        assert_eq!(game.play_mode, PlayMode::KickOffLeft);
        assert_eq!(game.next_kick_off, Side::Right);
        game.advance_clock(0.02);
        assert!((game.game_time - 0.02).abs() < 1e-12);
    }
}
