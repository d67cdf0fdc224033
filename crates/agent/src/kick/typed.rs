//! The in-process door's fast read: a [`KickPercept`] from the simulation's typed percept
//! (`soccer::perceptors::TypedPercept`, the values the text would carry, rounded as printed)
//! instead of parsing text. The joints and force sensors are matched by the names
//! [`KickPercept::parse`] matches, once, when the door is built; the result equals parsing the
//! text, bit for bit (`tests/kick_typed.rs` checks it over random runs).

use soccer::perceptors::TypedPercept;

use super::percept::{FOOT_SENSORS, FootReading, KickPercept, foot_slot, head_slot};
use crate::percept::Polar;
use crate::vocab::RobotType;

/// Where a joint's reading goes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum JointSlot {
    /// `hj1`, `hj2`.
    Head(usize),
    /// A leg joint, by its place in [`RobotType::leg_joints`].
    Leg(usize),
    /// Not read (the arms).
    Unread,
}

/// The map from a robot model's joints and force sensors to a [`KickPercept`]'s fields.
#[derive(Clone, Debug)]
pub struct TypedReader {
    /// By the model's joint index.
    joints: Vec<JointSlot>,
    /// By the model's force sensor index: the slot in [`KickPercept::feet`].
    feet: Vec<Option<usize>>,
}

impl TypedReader {
    /// The map for a robot model with these joint perceptor names (`HJ`'s `n`, in the model's
    /// joint order) and force sensor names (`FRP`'s `n`, in the model's order).
    pub fn new<'a>(
        joints: impl IntoIterator<Item = &'a str>,
        force_sensors: impl IntoIterator<Item = &'a str>,
    ) -> TypedReader {
        let robot = RobotType::TOES;
        let joints = joints
            .into_iter()
            .map(|name| {
                let name = name.as_bytes();
                if let Some(k) = head_slot(name) {
                    JointSlot::Head(k)
                } else {
                    robot
                        .leg_index(name)
                        .map_or(JointSlot::Unread, JointSlot::Leg)
                }
            })
            .collect();
        let feet = force_sensors
            .into_iter()
            .map(|name| foot_slot(name.as_bytes()))
            .collect();
        TypedReader { joints, feet }
    }

    /// Replaces `out` with what the message `typed` says, as [`KickPercept::parse`] of its text
    /// would (the last `GYR` and `ACC` count, as there).
    pub fn read(&self, typed: &TypedPercept, out: &mut KickPercept) {
        *out = KickPercept {
            time: typed.time,
            play_mode: typed.game.map(|(_, mode)| mode),
            gyr: typed.gyros.last().map(|g| g.1).unwrap_or_default(),
            acc: typed.accelerometers.last().map(|a| a.1).unwrap_or_default(),
            vision: typed.vision,
            ball: typed.ball.map(|[d, h, v]| Polar {
                distance: d,
                horizontal: h,
                vertical: v,
            }),
            ..KickPercept::default()
        };
        for (angle, slot) in typed.joints.iter().zip(&self.joints) {
            let Some(angle) = *angle else { continue };
            match *slot {
                JointSlot::Head(k) => out.head[k] = angle,
                JointSlot::Leg(k) => {
                    out.legs[k] = angle;
                    out.legs_seen += 1;
                }
                JointSlot::Unread => {}
            }
        }
        for (reading, slot) in typed.feet.iter().zip(&self.feet) {
            if let (Some(r), Some(k)) = (reading, slot)
                && *k < FOOT_SENSORS
            {
                out.feet[*k] = Some(FootReading {
                    centre: r.centre,
                    force: r.force,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use soccer::ALL_PLAY_MODES;

    use crate::vocab::PlayMode;

    #[test]
    fn play_modes_read_from_their_names_are_themselves() {
        // The typed read copies the mode; the text parse looks its name up.
        for mode in ALL_PLAY_MODES {
            assert_eq!(PlayMode::from_name(mode.name()), Some(mode));
        }
    }
}
