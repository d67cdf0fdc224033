//! The 21 play modes, in the original's order, with their wire names and numbers.

use std::fmt;

use crate::Side;

/// The 21 play modes in the original's order (the number is the monitor's `play_mode`).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)] // the names are the documentation
pub enum PlayMode {
    BeforeKickOff = 0,
    KickOffLeft,
    KickOffRight,
    PlayOn,
    KickInLeft,
    KickInRight,
    CornerKickLeft,
    CornerKickRight,
    GoalKickLeft,
    GoalKickRight,
    OffsideLeft,
    OffsideRight,
    GameOver,
    GoalLeft,
    GoalRight,
    FreeKickLeft,
    FreeKickRight,
    DirectFreeKickLeft,
    DirectFreeKickRight,
    PassLeft,
    PassRight,
}

/// Wire names in enum order.
const NAMES: [&str; 21] = [
    "BeforeKickOff",
    "KickOff_Left",
    "KickOff_Right",
    "PlayOn",
    "KickIn_Left",
    "KickIn_Right",
    "corner_kick_left",
    "corner_kick_right",
    "goal_kick_left",
    "goal_kick_right",
    "offside_left",
    "offside_right",
    "GameOver",
    "Goal_Left",
    "Goal_Right",
    "free_kick_left",
    "free_kick_right",
    "direct_free_kick_left",
    "direct_free_kick_right",
    "pass_left",
    "pass_right",
];

/// Every play mode in enum order.
pub const ALL_PLAY_MODES: [PlayMode; 21] = [
    PlayMode::BeforeKickOff,
    PlayMode::KickOffLeft,
    PlayMode::KickOffRight,
    PlayMode::PlayOn,
    PlayMode::KickInLeft,
    PlayMode::KickInRight,
    PlayMode::CornerKickLeft,
    PlayMode::CornerKickRight,
    PlayMode::GoalKickLeft,
    PlayMode::GoalKickRight,
    PlayMode::OffsideLeft,
    PlayMode::OffsideRight,
    PlayMode::GameOver,
    PlayMode::GoalLeft,
    PlayMode::GoalRight,
    PlayMode::FreeKickLeft,
    PlayMode::FreeKickRight,
    PlayMode::DirectFreeKickLeft,
    PlayMode::DirectFreeKickRight,
    PlayMode::PassLeft,
    PlayMode::PassRight,
];

impl PlayMode {
    /// The wire name (`GS pm`, trainer `playMode`).
    pub fn name(self) -> &'static str {
        NAMES[self as usize]
    }

    /// The number the monitor's `play_mode` carries.
    pub fn number(self) -> u8 {
        self as u8
    }

    /// The mode with this wire name (case-sensitive, as the original).
    pub fn from_name(name: &str) -> Option<PlayMode> {
        NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| ALL_PLAY_MODES[i])
    }

    /// The kick-off mode of `side`.
    pub fn kick_off(side: Side) -> PlayMode {
        match side {
            Side::Left => PlayMode::KickOffLeft,
            Side::Right => PlayMode::KickOffRight,
        }
    }

    /// Modes in which `beam` is executed.
    pub fn allows_beam(self) -> bool {
        matches!(
            self,
            PlayMode::BeforeKickOff | PlayMode::GoalLeft | PlayMode::GoalRight
        )
    }

    /// Modes in which the game clock stands still.
    pub fn clock_stopped(self) -> bool {
        matches!(self, PlayMode::BeforeKickOff | PlayMode::GameOver)
    }
}

impl fmt::Display for PlayMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_numbers_round_trip() {
        for (i, mode) in ALL_PLAY_MODES.iter().enumerate() {
            assert_eq!(mode.number() as usize, i);
            assert_eq!(PlayMode::from_name(mode.name()), Some(*mode));
        }
        assert_eq!(PlayMode::from_name("playon"), None);
        assert_eq!(PlayMode::CornerKickLeft.name(), "corner_kick_left");
        assert_eq!(PlayMode::PassRight.number(), 20);
        assert_eq!(PlayMode::GoalLeft.to_string(), "Goal_Left");
        assert_eq!(PlayMode::kick_off(Side::Right), PlayMode::KickOffRight);
    }
}
