//! The state of the game itself: play mode, clocks, score and teams.

use protocol::{PlayMode, Side};

/// The kinds of foul, numbered as the monitor's `(foul IDX TYPE TEAM UNUM)` reports them.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum FoulKind {
    /// Too many players near the ball (off with the original's defaults).
    Crowding = 0,
    /// A touch group larger than `MaxTouchGroupSize`.
    Touching = 1,
    /// Too many defenders in their own penalty area.
    IllegalDefence = 2,
    /// Too many attackers in the opponents' penalty area (not refereed by the original's rules).
    IllegalAttack = 3,
    /// Fallen for too long.
    Incapable = 4,
    /// The kick-off taker touched the ball twice.
    KickOff = 5,
    /// Running into an opponent.
    Charging = 6,
    /// The robot's own parts interpenetrated.
    SelfCollision = 7,
}

/// A foul as the referee recorded it.
#[derive(Clone, Debug, PartialEq)]
pub struct FoulRecord {
    /// Running number from 0.
    pub index: u32,
    /// What happened.
    pub kind: FoulKind,
    /// The offender's team.
    pub side: Side,
    /// The offender's uniform number.
    pub unum: u32,
}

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
    /// The team that kicks off the first half when no team is named (left, unless a coin toss
    /// chose).
    pub next_kick_off: Side,
    /// How many agents of each team asked for an initial position (for the automatic layout).
    pub init_positions_given: [u32; 2],
    /// Seconds spent in BeforeKickOff with agents on the field (the automatic kick-off waits
    /// `WaitBeforeKickOff` of it); the game clock stands meanwhile.
    pub lead_time: f64,
    /// The team that kicked off the first half (the other one kicks off the second).
    pub first_half_kick_off: Option<Side>,
    /// Every foul so far, in order (monitors are sent the new ones).
    pub fouls: Vec<FoulRecord>,
    /// Per team: seconds left during which a goal after its pass mode needs the ball cleared to
    /// score (reported to monitors as `pass_mode_score_wait_left/right`).
    pub pass_mode_score_wait: [Option<f64>; 2],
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
            lead_time: 0.0,
            first_half_kick_off: None,
            fouls: Vec::new(),
            pass_mode_score_wait: [None, None],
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

    /// The kick-off: `side`, or by the half rule when `None` (the first half's team is
    /// [`GameState::next_kick_off`], the second half's the other one).
    pub fn kick_off(&mut self, side: Option<Side>) {
        let side = side.unwrap_or_else(|| self.half_kick_off_team());
        if self.first_half_kick_off.is_none() && self.half == 1 {
            self.first_half_kick_off = Some(side);
        }
        self.set_play_mode(PlayMode::kick_off(side));
    }

    /// The team that kicks off the current half (when no team is named).
    pub fn half_kick_off_team(&self) -> Side {
        match (self.half, self.first_half_kick_off) {
            (1, _) | (_, None) => self.next_kick_off,
            (_, Some(first)) => first.opponent(),
        }
    }

    /// Seconds since the play mode last changed.
    pub fn mode_time(&self) -> f64 {
        self.game_time - self.mode_changed_at
    }

    /// Records a foul and returns it.
    pub fn record_foul(&mut self, kind: FoulKind, side: Side, unum: u32) -> &FoulRecord {
        let index = self.fouls.len() as u32;
        tracing::info!(?kind, side = side.percept_name(), unum, "foul");
        self.fouls.push(FoulRecord {
            index,
            kind,
            side,
            unum,
        });
        &self.fouls[index as usize]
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
        assert_eq!(game.half_kick_off_team(), Side::Left);
        game.half = 2;
        assert_eq!(game.half_kick_off_team(), Side::Right);
        game.advance_clock(0.02);
        assert!((game.game_time - 0.02).abs() < 1e-12);
    }
}
