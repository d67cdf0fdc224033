//! Team sides.

use std::fmt;

/// A team side.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Side {
    /// The left team (attacks +x).
    Left,
    /// The right team (attacks -x).
    Right,
}

impl Side {
    /// The other side.
    pub fn opponent(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }

    /// `left` / `right`, as the `GS` percept prints it.
    pub fn percept_name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }

    /// The side of a `GS (team ...)` value.
    pub fn from_percept_name(name: &str) -> Option<Side> {
        match name {
            "left" => Some(Side::Left),
            "right" => Some(Side::Right),
            _ => None,
        }
    }

    /// The trainer's team names: `Left`, `Right`, and `None` for no side.
    pub fn from_trainer_name(name: &str) -> Option<Option<Side>> {
        match name {
            "Left" => Some(Some(Side::Left)),
            "Right" => Some(Some(Side::Right)),
            "None" => Some(None),
            _ => None,
        }
    }

    /// Index 0 (left) or 1 (right).
    pub fn index(self) -> usize {
        self as usize
    }

    /// +1 for the left team, -1 for the right: the x direction it attacks.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.percept_name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_sides_oppose() {
        for side in [Side::Left, Side::Right] {
            assert_eq!(Side::from_percept_name(side.percept_name()), Some(side));
            assert_eq!(side.opponent().opponent(), side);
            assert_ne!(side.opponent(), side);
            assert_eq!(side.sign(), -side.opponent().sign());
        }
        assert_eq!(
            Side::from_percept_name("Left"),
            None,
            "GS names are lower case"
        );
        assert_eq!(Side::from_trainer_name("Left"), Some(Some(Side::Left)));
        assert_eq!(Side::from_trainer_name("None"), Some(None));
        assert_eq!(
            Side::from_trainer_name("left"),
            None,
            "trainer names are capitalised"
        );
        assert_eq!(Side::Right.index(), 1);
    }
}
